#!/usr/bin/env python3
"""Exports the NonCuboid plane detector (HRNet-W32) to the ONNX signature roomlayout loads.

    python3 tools/export_detector_onnx.py OUT.onnx --noncuboid PATH --checkpoint CHECKPOINT.pth
    python3 tools/export_detector_onnx.py OUT.onnx --noncuboid PATH --random [--save-checkpoint F]
    ... --check    # compares ONNX Runtime with PyTorch on one random image

Needs torch and onnx (onnxruntime for --check), and NonCuboid's model code: a clone of
https://github.com/CYang0515/NonCuboidRoom given with --noncuboid (it is not on PyPI).
Only its four model files are imported (models/detector.py, heads.py, hrnet.py, hr_cfg.py),
not its package __init__, which pulls in its training and evaluation code. hrnet.py imports
two weight initialisers and a checkpoint loader from mmcv 1.x; when mmcv is not installed,
stand-ins for those three are put in its place (the initialisers do what mmcv's do; the
loader is never called, since the backbone is built without an ImageNet checkpoint).

--random builds the network with its own random initialisation, its batch norms' running
statistics set from random images (see calibrate_batch_norms): random weights cost what the
published ones cost, so this times and sizes the real detector without the download.
--save-checkpoint writes that model's state dict, so the --checkpoint path can be tested.

The graph:
    input   image float32 (1, 3, 384, 640): the photo resized to 640x360, ImageNet mean/std,
            zero-padded at the bottom to 384 rows
    outputs plane_center (1, 3, 96, 160) logits (wall, floor, ceiling), plane_offset (1, 2, …),
            plane_wh (1, 2, …), and, if the model has them, plane_params_pixelwise (1, 4, …),
            plane_params_instance (1, 4, …), line_region (1, 1, …), line_params (1, 2, …)
roomlayout applies the sigmoids and decodes the peaks itself (REFERENCE.md), so the heads
are exported raw.
"""

import argparse
import importlib
import os
import sys
import time
import types

import torch

HEADS = [
    "plane_center",
    "plane_offset",
    "plane_wh",
    "plane_params_pixelwise",
    "plane_params_instance",
    "line_region",
    "line_params",
]


class Heads(torch.nn.Module):
    def __init__(self, model, names):
        super().__init__()
        self.model = model
        self.names = names

    def forward(self, image):
        out = self.model(image)
        if isinstance(out, (list, tuple)):
            out = out[0]
        return tuple(out[n] for n in self.names)


def mmcv_stand_ins():
    """mmcv.cnn.{constant_init, kaiming_init} and mmcv.runner.load_checkpoint, as mmcv 1.x
    defines the two initialisers; the loader refuses, since nothing here loads ImageNet
    weights through it."""

    def constant_init(module, val, bias=0):
        if getattr(module, "weight", None) is not None:
            torch.nn.init.constant_(module.weight, val)
        if getattr(module, "bias", None) is not None:
            torch.nn.init.constant_(module.bias, bias)

    def kaiming_init(module, a=0, mode="fan_out", nonlinearity="relu", bias=0, distribution="normal"):
        if distribution == "uniform":
            torch.nn.init.kaiming_uniform_(module.weight, a=a, mode=mode, nonlinearity=nonlinearity)
        else:
            torch.nn.init.kaiming_normal_(module.weight, a=a, mode=mode, nonlinearity=nonlinearity)
        if getattr(module, "bias", None) is not None:
            torch.nn.init.constant_(module.bias, bias)

    def load_checkpoint(*args, **kwargs):
        raise RuntimeError("the mmcv stand-in loads no checkpoints: install mmcv 1.x to load ImageNet weights")

    mmcv = types.ModuleType("mmcv")
    cnn = types.ModuleType("mmcv.cnn")
    runner = types.ModuleType("mmcv.runner")
    cnn.constant_init, cnn.kaiming_init = constant_init, kaiming_init
    runner.load_checkpoint = load_checkpoint
    mmcv.cnn, mmcv.runner = cnn, runner
    sys.modules.update({"mmcv": mmcv, "mmcv.cnn": cnn, "mmcv.runner": runner})


def calibrate_batch_norms(model, batches=4):
    """Sets the batch norms' running statistics from random images (a cumulative average over
    `batches` forward passes in training mode). Fresh statistics (mean 0, variance 1) do not
    normalise at all, and through HRNet's depth the activations of a random network then grow
    until float32 loses them; calibrated, the random network's activations keep the scale a
    trained one has, at the same cost."""
    for module in model.modules():
        if isinstance(module, torch.nn.modules.batchnorm._BatchNorm):
            module.reset_running_stats()
            module.momentum = None
    model.train()
    generator = torch.Generator().manual_seed(12345)
    with torch.no_grad():
        for _ in range(batches):
            model(torch.randn(2, 3, 384, 640, generator=generator))
    for module in model.modules():
        if isinstance(module, torch.nn.modules.batchnorm._BatchNorm):
            module.momentum = 0.1  # PyTorch's default again, as a trained checkpoint has
    model.eval()


def noncuboid_detector(repo):
    """NonCuboid's Detector class from its clone at `repo`, without its package __init__."""
    models_dir = os.path.join(repo, "models")
    if not os.path.isfile(os.path.join(models_dir, "detector.py")):
        sys.exit(f"{repo}: no models/detector.py; --noncuboid must name a clone of "
                 "https://github.com/CYang0515/NonCuboidRoom")
    try:
        importlib.import_module("mmcv.cnn")
        importlib.import_module("mmcv.runner")
    except ImportError:
        mmcv_stand_ins()
    package = types.ModuleType("models")
    package.__path__ = [models_dir]
    sys.modules["models"] = package
    return importlib.import_module("models.detector").Detector


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out")
    parser.add_argument("--noncuboid", required=True, help="path of a NonCuboidRoom clone")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--checkpoint", help="the trained weights (a state dict, or a dict with state_dict)")
    source.add_argument("--random", action="store_true", help="the architecture with random weights")
    parser.add_argument("--seed", type=int, default=0, help="seed of --random's weights")
    parser.add_argument("--save-checkpoint", help="with --random: also write its state dict here")
    parser.add_argument("--check", action="store_true", help="compare ONNX Runtime with PyTorch")
    parser.add_argument("--opset", type=int, default=17)
    a = parser.parse_args()
    if a.save_checkpoint and not a.random:
        sys.exit("--save-checkpoint goes with --random")
    Detector = noncuboid_detector(a.noncuboid)
    torch.manual_seed(a.seed)
    model = Detector()
    if a.random:
        calibrate_batch_norms(model)
    if a.checkpoint:
        state = torch.load(a.checkpoint, map_location="cpu", weights_only=False)
        state = state.get("state_dict", state) if isinstance(state, dict) else state
        state = {k.removeprefix("module."): v for k, v in state.items()}
        missing, unexpected = model.load_state_dict(state, strict=False)
        if missing:
            sys.exit(f"{a.checkpoint}: not NonCuboid's detector weights; {len(missing)} missing, "
                     f"e.g. {missing[:3]}")
        if unexpected:
            print(f"{a.checkpoint}: ignoring {len(unexpected)} unexpected keys, e.g. {unexpected[:3]}")
    if a.save_checkpoint:
        torch.save({"state_dict": model.state_dict()}, a.save_checkpoint)
        print(f"wrote {a.save_checkpoint}")
    model.eval()
    parameters = sum(p.numel() for p in model.parameters())
    image = torch.zeros(1, 3, 384, 640)
    with torch.no_grad():
        out = model(image)
    out = out[0] if isinstance(out, (list, tuple)) else out
    names = [n for n in HEADS if n in out]
    missing = [n for n in HEADS[:3] if n not in names]
    if missing:
        sys.exit(f"the model has no {missing} head(s): not the NonCuboid detector roomlayout expects")
    # The wrapper in eval mode: the exporter restores the wrapper's mode onto every submodule
    # afterwards, and a fresh module is in training mode (batch norms on batch statistics).
    heads = Heads(model, names).eval()
    start = time.perf_counter()
    torch.onnx.export(
        heads, (image,), a.out, opset_version=a.opset,
        input_names=["image"], output_names=names, dynamo=False,
    )
    print(f"wrote {a.out}: {parameters / 1e6:.1f} M parameters, {os.path.getsize(a.out) / 1e6:.1f} MB, "
          f"heads {', '.join(names)} ({time.perf_counter() - start:.1f} s)")
    if a.check:
        import numpy as np
        import onnxruntime

        torch.manual_seed(a.seed + 1)
        probe = torch.randn(1, 3, 384, 640)
        with torch.no_grad():
            expected = heads(probe)
        session = onnxruntime.InferenceSession(a.out, providers=["CPUExecutionProvider"])
        got = session.run(names, {"image": probe.numpy()})
        worst = 0.0
        for name, e, g in zip(names, expected, got):
            e = e.numpy()
            scale = max(float(np.abs(e).max()), 1e-6)
            worst = max(worst, float(np.abs(e - g).max()) / scale)
        print(f"check: max difference to PyTorch over the heads, relative to each head's "
              f"largest value: {worst:.2e}")
        if worst > 1e-3:
            sys.exit("check failed: ONNX Runtime and PyTorch disagree")


if __name__ == "__main__":
    main()
