#!/usr/bin/env python3
"""Camera accuracy and time of roomlayout's global alignment beside DUSt3R's own
(`PointCloudOptimizer` of the PyPI package mini-dust3r, the authors' alignment) on the
same pairs.npz files, scored against the files' gt_world_from_cam.

    pip install torch mini-dust3r
    roomlayout synth --out /tmp/ds --scenes 8 --seed 3
    for r in /tmp/ds/scene_*/2D_rendering/*; do roomlayout pairs "$r" --out "$r/pairs.npz"; done
    python3 tools/compare_alignment.py --roomlayout target/release/roomlayout /tmp/ds/scene_*/2D_rendering/*/pairs.npz

Both see exactly the same pair predictions. DUSt3R runs as the Plane-DUSt3R evaluation
does (init "mst", Adam lr 0.01, cosine schedule; --niter, 300 by default as in DUSt3R's
demo; the paper's evaluation uses 150). Errors are relative rotation errors over all view
pairs (degrees) and the angle between relative translation directions.
"""

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time

import numpy as np


def relative_errors(predicted, truth):
    """Per view pair i<j: (rotation error deg, translation direction error deg)."""
    out = []
    n = len(truth)
    for i in range(n):
        for j in range(i + 1, n):
            rel = lambda m: np.linalg.inv(m[i]) @ m[j]
            a, b = rel(predicted), rel(truth)
            r = a[:3, :3].T @ b[:3, :3]
            rot = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(r) - 1) / 2))))
            ta, tb = a[:3, 3], b[:3, 3]
            na, nb = np.linalg.norm(ta), np.linalg.norm(tb)
            if na < 1e-12 or nb < 1e-12:
                trans = 180.0
            else:
                trans = math.degrees(math.acos(max(-1.0, min(1.0, float(ta @ tb / (na * nb))))))
            out.append((rot, trans))
    return out


def dust3r_scene(data, niter):
    """DUSt3R's PointCloudOptimizer run on a pairs.npz's arrays (init mst, Adam lr 0.01,
    cosine schedule); returns the optimised scene and the seconds it took."""
    import torch
    from mini_dust3r.cloud_opt import GlobalAlignerMode, global_aligner

    i1 = data["view1_idx"].astype(np.int64)
    i2 = data["view2_idx"].astype(np.int64)
    h, w = data["pred1_pts3d"].shape[1:3]
    shape = torch.tensor([[h, w]] * len(i1))
    result = {
        "view1": {"idx": i1.tolist(), "true_shape": shape},
        "view2": {"idx": i2.tolist(), "true_shape": shape},
        "pred1": {"pts3d": torch.from_numpy(data["pred1_pts3d"]).float(),
                  "conf": torch.from_numpy(data["pred1_conf"]).float()},
        "pred2": {"pts3d_in_other_view": torch.from_numpy(data["pred2_pts3d"]).float(),
                  "conf": torch.from_numpy(data["pred2_conf"]).float()},
    }
    torch.manual_seed(0)
    started = time.perf_counter()
    scene = global_aligner(result, device="cpu", mode=GlobalAlignerMode.PointCloudOptimizer, verbose=False)
    scene.compute_global_alignment(init="mst", niter=niter, schedule="cosine", lr=0.01)
    return scene, time.perf_counter() - started


def dust3r_align(data, niter):
    scene, seconds = dust3r_scene(data, niter)
    return scene.get_im_poses().detach().cpu().numpy(), seconds


def roomlayout_align(binary, path):
    with tempfile.NamedTemporaryFile(suffix=".json") as report:
        started = time.perf_counter()
        subprocess.run([binary, "align", path, "--json", report.name], check=True,
                       stdout=subprocess.DEVNULL)
        seconds = time.perf_counter() - started
        with open(report.name) as f:
            result = json.load(f)
    poses = np.array([np.array(m, dtype=float) for m in result["world_from_cam"]])
    return poses, result.get("seconds", seconds)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("pairs", nargs="+", help="pairs.npz files with gt_world_from_cam")
    parser.add_argument("--roomlayout", default="target/release/roomlayout")
    parser.add_argument("--niter", type=int, default=300)
    parser.add_argument("--json", help="write the per-file figures here")
    parser.add_argument("--pixel-stride", type=int, default=1,
                        help="keep every N-th pixel of the pointmaps in both directions (both "
                             "aligners see the same cut file), for pairs too many for DUSt3R's "
                             "optimiser at full size on a CPU")
    args = parser.parse_args()
    rows = []
    scratch = tempfile.TemporaryDirectory()
    for source in args.pairs:
        path = source
        data = dict(np.load(path))
        if "gt_world_from_cam" not in data:
            sys.exit(f"{path}: no gt_world_from_cam to score against")
        if args.pixel_stride > 1:
            k = args.pixel_stride
            data = {name: (np.ascontiguousarray(a[:, k // 2::k, k // 2::k])
                           if name.startswith("pred") else a)
                    for name, a in data.items()}
            path = f"{scratch.name}/{len(rows)}.npz"
            np.savez(path, **data)
        truth = data["gt_world_from_cam"].astype(float)
        ours, our_s = roomlayout_align(args.roomlayout, path)
        theirs, their_s = dust3r_align(data, args.niter)
        e_ours, e_theirs = relative_errors(ours, truth), relative_errors(theirs, truth)
        row = {
            "file": source,
            "views": len(truth),
            "ours_rotation_deg": float(np.mean([e[0] for e in e_ours])),
            "ours_translation_deg": float(np.mean([e[1] for e in e_ours])),
            "ours_seconds": our_s,
            "dust3r_rotation_deg": float(np.mean([e[0] for e in e_theirs])),
            "dust3r_translation_deg": float(np.mean([e[1] for e in e_theirs])),
            "dust3r_seconds": their_s,
            "pairs_ours": e_ours,
            "pairs_dust3r": e_theirs,
        }
        rows.append(row)
        print(f"{source}: {row['views']} views | ours rot {row['ours_rotation_deg']:.2f}° "
              f"trans {row['ours_translation_deg']:.2f}° {our_s:.2f} s | DUSt3R GA rot "
              f"{row['dust3r_rotation_deg']:.2f}° trans {row['dust3r_translation_deg']:.2f}° {their_s:.1f} s",
              flush=True)
    pooled = lambda key, k: float(np.mean([e[k] for r in rows for e in r[key]]))
    rra = lambda key: float(np.mean([e[0] < 15 for r in rows for e in r[key]]))
    print(f"\nall {sum(len(r['pairs_ours']) for r in rows)} view pairs of {len(rows)} files:")
    print(f"  roomlayout align: mean rotation {pooled('pairs_ours', 0):.3f}°, translation "
          f"{pooled('pairs_ours', 1):.3f}°, RRA@15 {rra('pairs_ours'):.3f}, "
          f"{sum(r['ours_seconds'] for r in rows):.1f} s")
    print(f"  DUSt3R GA ({args.niter} it): mean rotation {pooled('pairs_dust3r', 0):.3f}°, translation "
          f"{pooled('pairs_dust3r', 1):.3f}°, RRA@15 {rra('pairs_dust3r'):.3f}, "
          f"{sum(r['dust3r_seconds'] for r in rows):.1f} s")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
