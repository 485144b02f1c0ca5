#!/usr/bin/env python3
"""Exports the NonCuboid plane detector (HRNet-W32) to the ONNX signature roomlayout loads.

    python3 tools/export_detector_onnx.py CHECKPOINT.pth OUT.onnx [--noncuboid PATH]

Needs: torch, onnx, and NonCuboid's model code (its repository on PYTHONPATH or given with
--noncuboid; it is not on PyPI). The graph:
    input   image float32 (1, 3, 384, 640): the photo resized to 640x360, ImageNet mean/std,
            zero-padded at the bottom to 384 rows
    outputs plane_center (1, 3, 96, 160) logits (wall, floor, ceiling), plane_offset (1, 2, …),
            plane_wh (1, 2, …), and, if the model has them, plane_params_pixelwise (1, 4, …),
            plane_params_instance (1, 4, …), line_region (1, 1, …), line_params (1, 2, …)
roomlayout applies the sigmoids and decodes the peaks itself (REFERENCE.md), so the heads
are exported raw. Not run on this project's machines (no torch, no weights); the test model
tests/models/detector.onnx (tools/make_test_models.py) has the same signature.
"""

import argparse
import sys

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


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("checkpoint")
    parser.add_argument("out")
    parser.add_argument("--noncuboid", help="path of the NonCuboid repository")
    parser.add_argument("--opset", type=int, default=17)
    a = parser.parse_args()
    if a.noncuboid:
        sys.path.insert(0, a.noncuboid)
    try:
        from models.detector import Detector  # NonCuboid's model
    except ImportError:
        sys.exit("needs NonCuboid's model code: --noncuboid PATH or its repository on PYTHONPATH")
    model = Detector()
    state = torch.load(a.checkpoint, map_location="cpu", weights_only=False)
    model.load_state_dict(state.get("state_dict", state), strict=False)
    model.eval()
    image = torch.zeros(1, 3, 384, 640)
    with torch.no_grad():
        out = model(image)
    out = out[0] if isinstance(out, (list, tuple)) else out
    names = [n for n in HEADS if n in out]
    missing = [n for n in HEADS[:3] if n not in names]
    if missing:
        sys.exit(f"the model has no {missing} head(s): not the NonCuboid detector roomlayout expects")
    torch.onnx.export(
        Heads(model, names), (image,), a.out, opset_version=a.opset,
        input_names=["image"], output_names=names, dynamo=False,
    )
    print(f"wrote {a.out}: heads {', '.join(names)}")


if __name__ == "__main__":
    main()
