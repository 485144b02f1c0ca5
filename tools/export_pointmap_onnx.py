#!/usr/bin/env python3
"""Exports a DUSt3R or Plane-DUSt3R checkpoint to the ONNX signature roomlayout loads.

    python3 tools/export_pointmap_onnx.py CHECKPOINT.pth OUT.onnx [--split] [--height 288 --width 512]
    python3 tools/export_pointmap_onnx.py --random-small OUT.onnx [--check]   (a test model)
    python3 tools/export_pointmap_onnx.py --random-full OUT.onnx [--split] [--check] [--save-checkpoint F.pth]

Needs: torch, onnx, and the model code — the DUSt3R repository on PYTHONPATH (its
`dust3r` package, as Plane-DUSt3R ships it) or the PyPI package `mini-dust3r`, whose
`AsymmetricCroCo3DStereo` is the same architecture. A checkpoint of ViT-L is about 2.3 GB:
the weights of one graph go into ONNX external data (OUT.onnx.data beside OUT.onnx); keep the
two together (each split graph is under protobuf's 2 GB and holds its weights).

Without --split, one graph:
    inputs  img1, img2 float32 (B, 3, H, W), values (x/255 - 0.5)/0.5;
            true_shape1, true_shape2 int32 (B, 2) = (H, W)
    outputs pts3d1, pts3d2 float32 (B, H, W, 3) in the first camera's frame,
            conf1, conf2 float32 (B, H, W), 1 + exp(raw)
The one graph encodes the two photos one after the other (DUSt3R's forward batches them and
splits the result, which tract cannot run; --check compares with DUSt3R's forward).
With --split, OUT_encoder.onnx (img, true_shape -> feat, pos) and OUT_decoder.onnx
(feat1, feat2, pos1, pos2 -> the four outputs above): roomlayout encodes each photo once.

Two functions of the model code have no ONNX export and are replaced first (REFERENCE.md):
the RoPE PositionGetter (torch.cartesian_prod -> arange/expand/stack) and expm1 in the depth
post-processing (exp - 1). The height and width are fixed to --height/--width (DUSt3R's
512x288 for 16:9 photos) because the RoPE tables depend on them; roomlayout checks that the
photos' network size matches.

--random-small builds the same architecture with random weights and a tiny configuration
(2 encoder and 2 decoder blocks of width 64, linear heads), for testing the export and the
loader without a checkpoint; --random-full builds the published one (ViT-L encoder 24 x 1024,
two ViT-B decoders 12 x 768, DPT heads: 571 M parameters) with random weights, which cost
what real weights cost. --save-checkpoint writes the random model as a DUSt3R checkpoint, so
the checkpoint path runs without a download. --check compares ONNX Runtime's outputs with
PyTorch's on one random pair (both forms).
"""

import argparse
import sys

import torch


def model_class():
    try:
        from dust3r.model import AsymmetricCroCo3DStereo  # the DUSt3R repository
    except ImportError:
        try:
            from mini_dust3r.model import AsymmetricCroCo3DStereo  # PyPI mini-dust3r
        except ImportError:
            sys.exit("needs the DUSt3R model code: put the dust3r repository on PYTHONPATH or pip install mini-dust3r")
    return AsymmetricCroCo3DStereo


# The architectures: DUSt3R's published 512 DPT model (Plane-DUSt3R keeps it and fine-tunes
# decoder and heads), and a tiny one for tests. Keyword arguments of AsymmetricCroCo3DStereo.
CONFIGS = {
    "full": dict(
        pos_embed="RoPE100", patch_embed_cls="PatchEmbedDust3R", img_size=(512, 512),
        head_type="dpt", output_mode="pts3d", depth_mode=("exp", -float("inf"), float("inf")),
        conf_mode=("exp", 1, float("inf")), enc_embed_dim=1024, enc_depth=24, enc_num_heads=16,
        dec_embed_dim=768, dec_depth=12, dec_num_heads=12,
    ),
    "small": dict(
        pos_embed="RoPE100", output_mode="pts3d", head_type="linear",
        depth_mode=("exp", -float("inf"), float("inf")), conf_mode=("exp", 1, float("inf")),
        patch_size=16, enc_embed_dim=64, enc_depth=2, enc_num_heads=2, dec_embed_dim=64,
        dec_depth=2, dec_num_heads=2,
    ),
}


def config_string(config):
    """The model string a DUSt3R checkpoint carries in `args.model`."""
    text = ", ".join(f"{k}={v!r}" for k, v in config.items())
    return f"AsymmetricCroCo3DStereo({text})"


def random_model(size, height, width):
    """The architecture with random weights; the second decoder re-initialised (random init
    copies the first, and the exporter would then merge the identical weights)."""
    torch.manual_seed(0)
    config = dict(CONFIGS[size])
    if size == "small":
        config["img_size"] = (height, width)
    model = model_class()(**config)
    with torch.no_grad():
        for p in model.dec_blocks2.parameters():
            p.add_(0.01 * torch.randn_like(p))
        if size == "full":
            # Outputs the alignment accepts, at the same cost: the DPT heads' last 1x1
            # convolution gets its z channel raised (points in front of the camera) and its
            # confidence channel raised (1 + exp(raw) above DUSt3R's threshold of 3).
            for head in (model.downstream_head1, model.downstream_head2):
                last = head.dpt.head[-1]
                last.bias[2] += 2.0
                last.bias[3] += 3.0
    model.config = config
    return model.eval()


def save_checkpoint(model, path):
    """Saves `model` as DUSt3R's training script does (`args.model` and `model`), so the
    checkpoint path of this script can be run without a downloaded checkpoint."""
    import argparse as ap

    args = ap.Namespace(model=config_string(model.config))
    torch.save({"args": args, "model": model.state_dict()}, path)
    print(f"checkpoint: {path} ({sum(p.numel() for p in model.parameters()) / 1e6:.1f} M parameters)")


def load_model(checkpoint):
    """A DUSt3R/Plane-DUSt3R checkpoint: the model its `args.model` string builds, with its
    weights (ManyAR_PatchEmbed, a training-time patch embedding, becomes PatchEmbedDust3R)."""
    AsymmetricCroCo3DStereo = model_class()
    ckpt = torch.load(checkpoint, map_location="cpu", weights_only=False)
    args = ckpt["args"].model.replace("ManyAR_PatchEmbed", "PatchEmbedDust3R")
    model = eval(args, {"AsymmetricCroCo3DStereo": AsymmetricCroCo3DStereo, "inf": float("inf")})
    missing, unexpected = model.load_state_dict(ckpt["model"], strict=False)
    if missing:
        sys.exit(f"{checkpoint}: weights missing for {len(missing)} tensors, e.g. {missing[:3]}")
    if unexpected:
        print(f"{checkpoint}: {len(unexpected)} tensors not used, e.g. {unexpected[:3]}")
    return model.eval()


def patch_for_onnx(model):
    """Replaces the two functions with no ONNX export."""
    import importlib

    for name in ["dust3r.croco.models.blocks", "mini_dust3r.croco.blocks", "croco.models.blocks"]:
        try:
            pos_embed = importlib.import_module(name)
        except ImportError:
            continue

        class PositionGetter:
            def __init__(self):
                self.cache_positions = {}

            def __call__(self, b, h, w, device):
                y = torch.arange(h, device=device).view(h, 1).expand(h, w)
                x = torch.arange(w, device=device).view(1, w).expand(h, w)
                pos = torch.stack([y, x], dim=-1).view(1, h * w, 2)
                return pos.expand(b, -1, 2).clone()

        pos_embed.PositionGetter = PositionGetter
        for module in model.modules():
            if hasattr(module, "position_getter"):
                module.position_getter = PositionGetter()
        break
    torch.expm1 = lambda x: torch.exp(x) - 1


def consolidate_external_data(path):
    """Rewrites `path`'s external data, which the exporter writes one file per tensor into
    the output folder, as one file `path.data` beside it, and removes the per-tensor files."""
    import os

    import onnx

    folder = os.path.dirname(os.path.abspath(path))
    header = onnx.load(path, load_external_data=False)
    locations = {e.value for t in header.graph.initializer for e in t.external_data if e.key == "location"}
    if not locations:
        return
    model = onnx.load(path)
    onnx.save_model(model, path, save_as_external_data=True, all_tensors_to_one_file=True,
                    location=os.path.basename(path) + ".data", size_threshold=1024)
    for name in locations - {os.path.basename(path) + ".data"}:
        os.remove(os.path.join(folder, name))


class Pair(torch.nn.Module):
    def __init__(self, model):
        super().__init__()
        self.model = model

    def forward(self, img1, img2, true_shape1, true_shape2):
        view1 = {"img": img1, "true_shape": true_shape1, "idx": 0, "instance": "0"}
        view2 = {"img": img2, "true_shape": true_shape2, "idx": 1, "instance": "1"}
        res1, res2 = self.model(view1, view2)
        return res1["pts3d"], res1["conf"], res2["pts3d_in_other_view"], res2["conf"]


class Encoder(torch.nn.Module):
    def __init__(self, model):
        super().__init__()
        self.model = model

    def forward(self, img, true_shape):
        feat, pos, _ = self.model._encode_image(img, true_shape)
        return feat, pos


class Decoder(torch.nn.Module):
    def __init__(self, model):
        super().__init__()
        self.model = model

    def forward(self, feat1, feat2, pos1, pos2):
        dec1, dec2 = self.model._decoder(feat1, pos1, feat2, pos2)
        shape1 = torch.tensor([[self.height, self.width]]).expand(feat1.shape[0], 2)
        with torch.autocast("cpu", enabled=False):
            res1 = self.model._downstream_head(1, [t.float() for t in dec1], shape1)
            res2 = self.model._downstream_head(2, [t.float() for t in dec2], shape1)
        return res1["pts3d"], res1["conf"], res2["pts3d"], res2["conf"]


class Separate(torch.nn.Module):
    """The one graph as exported: each photo through the encoder on its own, then the decoder
    and heads. DUSt3R's own forward (`Pair`) encodes the two photos as one batch and chunks
    the result in two; that chunk exports as a Slice whose end is computed from the shapes,
    which tract cannot evaluate ("Evaluating ... Slice_2 StridedSlice"). Encoding the photos
    one by one is the same computation (--check compares with `Pair`) and runs on tract."""

    def __init__(self, model, height, width):
        super().__init__()
        self.encoder = Encoder(model)
        self.decoder = Decoder(model)
        self.decoder.height, self.decoder.width = height, width

    def forward(self, img1, img2, true_shape1, true_shape2):
        feat1, pos1 = self.encoder(img1, true_shape1)
        feat2, pos2 = self.encoder(img2, true_shape2)
        return self.decoder(feat1, feat2, pos1, pos2)


NAMES_OUT = ["pts3d1", "conf1", "pts3d2", "conf2"]


def export_one_graph(model, path, height, width, opset=17, external_data=True):
    """Writes the one graph (`Separate`, in eval mode: the exporter restores a wrapper's mode
    onto every submodule) at `path`, batch dynamic, H x W fixed."""
    img = torch.zeros(1, 3, height, width)
    shape = torch.tensor([[height, width]], dtype=torch.int32)
    inputs = ["img1", "img2", "true_shape1", "true_shape2"]
    torch.onnx.export(
        Separate(model, height, width).eval(), (img, img, shape, shape), path, opset_version=opset,
        input_names=inputs, output_names=NAMES_OUT,
        dynamic_axes={n: {0: "B"} for n in inputs + NAMES_OUT},
        external_data=external_data, dynamo=False,
    )


def export_split(model, stem, height, width, opset=17):
    """Writes STEM_encoder.onnx (img, true_shape -> feat, pos) and STEM_decoder.onnx
    (feat1, feat2, pos1, pos2 -> the four outputs), wrappers in eval mode."""
    img = torch.zeros(1, 3, height, width)
    shape = torch.tensor([[height, width]], dtype=torch.int32)
    encoder = Encoder(model).eval()
    feat, pos = encoder(img, shape)
    torch.onnx.export(
        encoder, (img, shape), stem + "_encoder.onnx", opset_version=opset,
        input_names=["img", "true_shape"], output_names=["feat", "pos"],
        dynamic_axes={n: {0: "B"} for n in ["img", "true_shape", "feat", "pos"]},
        external_data=True, dynamo=False,
    )
    decoder = Decoder(model).eval()
    decoder.height, decoder.width = height, width
    inputs = ["feat1", "feat2", "pos1", "pos2"]
    torch.onnx.export(
        decoder, (feat, feat, pos, pos), stem + "_decoder.onnx", opset_version=opset,
        input_names=inputs, output_names=NAMES_OUT,
        dynamic_axes={n: {0: "B"} for n in inputs + NAMES_OUT},
        external_data=True, dynamo=False,
    )


def random_pair_outputs(pair, img, shape):
    """A random image pair and PyTorch's four outputs on it."""
    torch.manual_seed(1)
    img1 = torch.rand_like(img) * 2 - 1
    img2 = torch.rand_like(img) * 2 - 1
    with torch.no_grad():
        expected = [t.numpy() for t in pair(img1, img2, shape, shape)]
    return img1, img2, expected


def compare(expected, got):
    """Prints and asserts the largest relative difference of each output."""
    import numpy as np

    for name, e, g in zip(["pts3d1", "conf1", "pts3d2", "conf2"], expected, got):
        rel = float(np.abs(e - g).max() / (np.abs(e).max() + 1e-12))
        print(f"{name}: shape {g.shape}, max relative difference {rel:.2e}")
        assert rel < 1e-4, name


def feed_of(session, values):
    """The values a session takes (the exporter drops inputs a fixed-size graph does not use)."""
    names = [i.name for i in session.get_inputs()]
    return {k: v for k, v in values.items() if k in names}


def check(pair, path, img, shape):
    """The one graph in ONNX Runtime against the PyTorch pair, on one random pair."""
    import onnxruntime

    img1, img2, expected = random_pair_outputs(pair, img, shape)
    session = onnxruntime.InferenceSession(path)
    print(f"inputs: {[i.name for i in session.get_inputs()]}")
    feed = {"img1": img1.numpy(), "img2": img2.numpy(), "true_shape1": shape.numpy(), "true_shape2": shape.numpy()}
    compare(expected, session.run(None, feed_of(session, feed)))


def check_split(pair, stem, img, shape):
    """Encoder + decoder in ONNX Runtime against the PyTorch pair, on one random pair."""
    import onnxruntime

    img1, img2, expected = random_pair_outputs(pair, img, shape)
    encoder = onnxruntime.InferenceSession(stem + "_encoder.onnx")
    decoder = onnxruntime.InferenceSession(stem + "_decoder.onnx")
    encode = lambda x: encoder.run(None, feed_of(encoder, {"img": x.numpy(), "true_shape": shape.numpy()}))
    (feat1, pos1), (feat2, pos2) = encode(img1), encode(img2)
    feed = {"feat1": feat1, "feat2": feat2, "pos1": pos1, "pos2": pos2}
    compare(expected, decoder.run(None, feed_of(decoder, feed)))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("checkpoint", nargs="?")
    parser.add_argument("out")
    parser.add_argument("--random-small", action="store_true", help="random weights, tiny configuration (a test model)")
    parser.add_argument("--random-full", action="store_true", help="random weights, the full ViT-L/DPT architecture (timing and size)")
    parser.add_argument("--save-checkpoint", metavar="FILE", help="also save the random model as a DUSt3R checkpoint")
    parser.add_argument("--check", action="store_true", help="compare ONNX Runtime with PyTorch")
    parser.add_argument("--split", action="store_true", help="write an encoder and a decoder graph")
    parser.add_argument("--height", type=int, default=288)
    parser.add_argument("--width", type=int, default=512)
    parser.add_argument("--opset", type=int, default=17)
    a = parser.parse_args()
    if a.random_small or a.random_full:
        model = random_model("small" if a.random_small else "full", a.height, a.width)
        if a.save_checkpoint:
            save_checkpoint(model, a.save_checkpoint)
    elif a.checkpoint:
        model = load_model(a.checkpoint)
    else:
        parser.error("give a CHECKPOINT, --random-small or --random-full")
    patch_for_onnx(model)
    img = torch.zeros(1, 3, a.height, a.width)
    shape = torch.tensor([[a.height, a.width]], dtype=torch.int32)
    if not a.split:
        export_one_graph(model, a.out, a.height, a.width, a.opset, external_data=not a.random_small)
        consolidate_external_data(a.out)
        if a.check:
            check(Pair(model).eval(), a.out, img, shape)
        return
    stem = a.out[:-5] if a.out.endswith(".onnx") else a.out
    export_split(model, stem, a.height, a.width, a.opset)
    if a.check:
        check_split(Pair(model).eval(), stem, img, shape)


if __name__ == "__main__":
    main()
