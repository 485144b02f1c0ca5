#!/usr/bin/env python3
"""Writes tests/dust3r/: mini-dust3r's inference() output for a small random DUSt3R.

Usage (by hand, where torch and mini-dust3r are installed; CI only reads the files):
  pip install torch mini-dust3r==0.1.2
  python3 tools/make_dust3r_fixture.py ../shared/fixtures/structured3d/scene_40000 tests/dust3r

The model is DUSt3R's architecture (AsymmetricCroCo3DStereo: RoPE100, linear heads,
pts3d with exp depth and exp confidence) at a small size with seeded random weights, so
its pointmaps mean nothing, but inference()'s output has every key, type and layout the
real one has. The room's three photos are loaded as DUSt3R's loader does (ImgNorm),
downsized to 64x48 so the files stay small, paired as DUSt3R's demo pairs them
(make_pairs, complete graph, symmetrised) and run through inference(). It writes:

  inference_output.pth   torch.save(output): what tools/dust3r_to_pairs.py reads
  expected_pairs.npz     the same tensors as torch itself reads them (numpy), for the test
"""
import pathlib
import sys

import numpy as np
import PIL.Image
import torch
from mini_dust3r.image_pairs import make_pairs
from mini_dust3r.inference import inference
from mini_dust3r.model import AsymmetricCroCo3DStereo
from mini_dust3r.utils.image import ImgNorm

WIDTH, HEIGHT = 64, 48


def main():
    room, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    photos = sorted(room.glob("2D_rendering/*/perspective/full/*/rgb_rawlight.png"))
    if len(photos) < 2:
        sys.exit(f"{room}: expected Structured3D photos (2D_rendering/*/perspective/full/*/rgb_rawlight.png)")
    torch.manual_seed(0)
    model = AsymmetricCroCo3DStereo(
        img_size=(WIDTH, WIDTH), patch_size=16, enc_embed_dim=64, enc_depth=2, enc_num_heads=4,
        dec_embed_dim=64, dec_depth=2, dec_num_heads=4, pos_embed="RoPE100", head_type="linear",
        output_mode="pts3d", depth_mode=("exp", -float("inf"), float("inf")),
        conf_mode=("exp", 1, float("inf")), landscape_only=False,
    ).eval()
    images = []
    for index, path in enumerate(photos):
        photo = PIL.Image.open(path).convert("RGB").resize((WIDTH, HEIGHT), PIL.Image.LANCZOS)
        images.append(dict(img=ImgNorm(photo)[None], true_shape=np.int32([[HEIGHT, WIDTH]]),
                           idx=index, instance=str(index)))
    pairs = make_pairs(images, scene_graph="complete", prefilter=None, symmetrize=True)
    output = inference(pairs, model, "cpu", batch_size=1, verbose=False)
    out.mkdir(parents=True, exist_ok=True)
    torch.save(output, out / "inference_output.pth")
    np.savez_compressed(
        out / "expected_pairs.npz",
        view1_idx=np.asarray(output["view1"]["idx"], dtype=np.int64),
        view2_idx=np.asarray(output["view2"]["idx"], dtype=np.int64),
        pred1_pts3d=output["pred1"]["pts3d"].numpy(),
        pred2_pts3d=output["pred2"]["pts3d_in_other_view"].numpy(),
        pred1_conf=output["pred1"]["conf"].numpy(),
        pred2_conf=output["pred2"]["conf"].numpy(),
    )
    print(f"{len(pairs)} pairs of {len(images)} photos at {WIDTH}x{HEIGHT} written to {out}")


if __name__ == "__main__":
    main()
