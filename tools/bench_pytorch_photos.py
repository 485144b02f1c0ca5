#!/usr/bin/env python3
"""The PyTorch photo path users run today, timed: DUSt3R's inference on every pair of a
photo folder (PyPI mini-dust3r, batch 1) and DUSt3R's global alignment on the result
(PointCloudOptimizer, init mst, Adam lr 0.01, cosine schedule). The model is built from a
DUSt3R checkpoint (for the published architecture with random weights, the one
tools/full_models.sh saves), so it costs what the real network costs.

    python3 tools/bench_pytorch_photos.py CHECKPOINT.pth PHOTO_DIR [--graph complete] [--niter 150] [--threads N] [--device cuda]

Prints one line per stage and a JSON summary on the last line.
"""

import argparse
import json
import os
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from export_pointmap_onnx import load_model  # noqa: E402


def peak_rss_gib():
    """The process's peak resident memory (Linux VmHWM), GiB."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 2**20
    return float("nan")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("checkpoint")
    parser.add_argument("photos")
    parser.add_argument("--graph", default="complete", help="DUSt3R scene graph: complete, swin-K, oneref-ID")
    parser.add_argument("--niter", type=int, default=150, help="alignment iterations (150 as Plane-DUSt3R's evaluation)")
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: torch's default)")
    parser.add_argument("--device", default="cpu", help="cpu or cuda")
    a = parser.parse_args()
    if a.threads:
        torch.set_num_threads(a.threads)
    from mini_dust3r.cloud_opt import GlobalAlignerMode, global_aligner
    from mini_dust3r.image_pairs import make_pairs
    from mini_dust3r.inference import inference
    from mini_dust3r.utils.image import load_images

    started = time.perf_counter()
    model = load_model(a.checkpoint).to(a.device)
    load_s = time.perf_counter() - started
    print(f"load model: {load_s:.1f} s")
    images = load_images(a.photos, size=512, verbose=False)
    pairs = make_pairs(images, scene_graph=a.graph, symmetrize=True)
    started = time.perf_counter()
    with torch.no_grad():
        output = inference(pairs, model, a.device, batch_size=1, verbose=False)
    inference_s = time.perf_counter() - started
    print(f"inference: {len(pairs)} pairs in {inference_s:.1f} s ({inference_s / len(pairs):.2f} s a pair)")
    torch.manual_seed(0)
    started = time.perf_counter()
    scene = global_aligner(output, device=a.device, mode=GlobalAlignerMode.PointCloudOptimizer, verbose=False)
    scene.compute_global_alignment(init="mst", niter=a.niter, schedule="cosine", lr=0.01)
    align_s = time.perf_counter() - started
    print(f"global alignment: {a.niter} iterations in {align_s:.1f} s")
    summary = {
        "photos": len(images),
        "pairs": len(pairs),
        "load_s": load_s,
        "inference_s": inference_s,
        "align_s": align_s,
        "total_s": inference_s + align_s,
        "peak_rss_gib": peak_rss_gib(),
        "threads": torch.get_num_threads(),
        "device": a.device,
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
