#!/usr/bin/env python3
"""Builds tests/models/dust3r_small/: DUSt3R's real architecture in its tiny random
configuration (tools/export_pointmap_onnx.py --random-small: the same RoPE, patch embedding,
cross-attention decoder and heads as the published network, 2 blocks of width 64) exported in
both forms, two 512x288 photos, and what DUSt3R's own PyTorch forward predicts on them, so the
tests can check that each runtime (native ONNX Runtime and tract) runs the exported real
architecture from photos to the same pointmaps.

    python3 tools/make_architecture_fixture.py [OUT_DIR]   (default tests/models/dust3r_small)

Needs torch, onnx, numpy, Pillow and mini-dust3r. Writes:
    pointmap.onnx, pointmap_encoder.onnx, pointmap_decoder.onnx
    photo0.png, photo1.png       512x288, so DUSt3R's preprocessing is only the normalisation
    expected.json                {"stride": S, "height", "width", "pairs": [{"first", "second",
                                 "pts3d1", "conf1", "pts3d2", "conf2"}]}: every S-th pixel in
                                 both directions, row-major, pts3d as [x, y, z]
"""

import json
import os
import sys

import numpy as np
import torch
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from export_pointmap_onnx import Pair, export_one_graph, export_split, patch_for_onnx, random_model  # noqa: E402

HEIGHT, WIDTH, STRIDE = 288, 512, 16
PAIRS = [(0, 1), (1, 0)]


def photo(seed):
    """A photo with structure at several scales (blocks, gradients), the same every time."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:HEIGHT, 0:WIDTH]
    blocks = rng.integers(0, 256, size=(HEIGHT // 32 + 1, WIDTH // 32 + 1, 3))[y // 32, x // 32]
    ramp = np.stack([x * 255 // WIDTH, y * 255 // HEIGHT, (x + y) * 255 // (WIDTH + HEIGHT)], axis=-1)
    return ((blocks + ramp) // 2).astype(np.uint8)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join("tests", "models", "dust3r_small")
    os.makedirs(out, exist_ok=True)
    photos = [photo(seed) for seed in (1, 2)]
    for i, p in enumerate(photos):
        Image.fromarray(p).save(os.path.join(out, f"photo{i}.png"))
    model = random_model("small", HEIGHT, WIDTH)
    patch_for_onnx(model)
    export_one_graph(model, os.path.join(out, "pointmap.onnx"), HEIGHT, WIDTH, external_data=False)
    export_split(model, os.path.join(out, "pointmap"), HEIGHT, WIDTH)
    shape = torch.tensor([[HEIGHT, WIDTH]], dtype=torch.int32)
    names = ["pts3d1", "conf1", "pts3d2", "conf2"]
    # DUSt3R's own forward on the photos as its preprocessing makes them ((x/255 - 0.5)/0.5).
    tensors = [torch.from_numpy(p).permute(2, 0, 1)[None].float() / 255 * 2 - 1 for p in photos]
    pair = Pair(model).eval()
    expected = {"stride": STRIDE, "height": HEIGHT, "width": WIDTH, "pairs": []}
    with torch.no_grad():
        for i, j in PAIRS:
            outputs = pair(tensors[i], tensors[j], shape, shape)
            entry = {"first": i, "second": j}
            for name, value in zip(names, outputs):
                sampled = value[0, ::STRIDE, ::STRIDE].numpy().astype(np.float64)
                entry[name] = sampled.reshape(-1, 3).tolist() if name.startswith("pts") else sampled.reshape(-1).tolist()
            expected["pairs"].append(entry)
    with open(os.path.join(out, "expected.json"), "w") as f:
        json.dump(expected, f)
    for name in sorted(os.listdir(out)):
        print(f"{os.path.join(out, name)}: {os.path.getsize(os.path.join(out, name)) / 1e3:.0f} kB")


if __name__ == "__main__":
    main()
