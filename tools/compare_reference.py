#!/usr/bin/env python3
"""roomlayout beside the authors' pipeline on the same files.

For every Structured3D-format room given (e.g. made by `roomlayout synth`):
1. `roomlayout pairs ROOM` writes the oracle's pair predictions (pairs.npz) and its
   detector's regions as NonCuboid boxes (plane_detection.json), at the chosen noise.
2. The authors' f2 post-processing: DUSt3R's global alignment (`PointCloudOptimizer` of
   PyPI mini-dust3r; init mst, Adam lr 0.01, cosine, 150 iterations as Plane-DUSt3R's
   evaluation) on those pairs, written as their cache (dust3r_output.npz).
3. The authors' f3: `plane_merge` of justacar/Plane-DUSt3R's plane_merge_planedust3r.py
   (arbitrary-scale thresholds, as their evaluation) on that cache and the boxes.
4. roomlayout on the same inputs: the whole pipeline on the room (the same oracle pairs and
   regions, our alignment), the pairs-only path on pairs.npz (regions from the pointmaps),
   and our f3 on the authors' aligned cache (their alignment, our f3).
5. Every layout is scored by `roomlayout score` (the evaluator `eval` uses), and camera
   rotation errors over all view pairs are computed against the room's cameras.

Needs: pip install torch mini-dust3r open3d matplotlib; a checkout of
justacar/Plane-DUSt3R (--plane-dust3r DIR, holding plane_merge_planedust3r.py and utils.py).

    roomlayout synth --out /tmp/cmp --scenes 8 --seed 3
    python3 tools/compare_reference.py --roomlayout target/release/roomlayout \\
        --plane-dust3r /tmp/planedust3r --work /tmp/cmp-work /tmp/cmp/scene_*/2D_rendering/*

With --peer-pairs LEVEL the pairs are the peer error model's instead of the oracle's
(../shared/tools/peer_pairs.py ROOM pairs.npz --level LEVEL --seed N, N the room's scene
number): roomlayout from those pairs alone (regions from the pointmaps, our alignment),
DUSt3R's alignment of the same file with our f3 and with the authors' f3 (both on the
oracle's NonCuboid-like boxes of step 1, which their f3 needs); the whole-room run on the
oracle's own pairs is left out, its input being another file.
"""

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time

import numpy as np

os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_alignment import dust3r_scene, relative_errors  # noqa: E402

KEYS = ["5deg_0.10m", "10deg_0.15m", "15deg_0.20m", "30deg_0.40m"]


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def rotation_errors(poses, truth):
    return [rot for rot, _ in relative_errors(poses, truth)]


def dust3r_alignment(pairs, niter):
    """DUSt3R's alignment of the pairs as the authors' cache (dust3r_output.npz)."""
    scene, seconds = dust3r_scene(pairs, niter)
    return {
        "pts3d": np.stack([p.detach().cpu().numpy() for p in scene.get_pts3d()]).astype(np.float32),
        "poses": scene.get_im_poses().detach().cpu().numpy().astype(np.float32),
        "confidence": np.stack([m.detach().cpu().numpy() for m in scene.get_masks()]),
    }, seconds


def score(binary, room, layout_json, out_json):
    run([binary, "score", room, layout_json, "--json", out_json])
    with open(out_json) as f:
        return json.load(f)


def layout_poses(layout_json):
    with open(layout_json) as f:
        value = json.load(f)
    return np.array([np.array(c["world_from_cam"], dtype=float) for c in value["cameras"]])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("rooms", nargs="+", help="Structured3D room folders")
    parser.add_argument("--roomlayout", default="target/release/roomlayout")
    parser.add_argument("--plane-dust3r", required=True, help="checkout of justacar/Plane-DUSt3R")
    parser.add_argument("--work", required=True, help="folder for the intermediate files")
    parser.add_argument("--noise", default="realistic", help="roomlayout's --noise")
    parser.add_argument("--seed", default="0")
    parser.add_argument("--niter", type=int, default=150)
    parser.add_argument("--json", help="write the per-room figures here")
    parser.add_argument("--reuse-alignment", action="store_true",
                        help="reuse a room's DUSt3R alignment from an earlier run in the same --work "
                             "when it was made from identical pair arrays (checked by SHA-256); its "
                             "recorded seconds are reported")
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: torch's default)")
    parser.add_argument("--peer-pairs", type=float, default=None, metavar="LEVEL",
                        help="the pairs from the peer error model at this level (see above)")
    parser.add_argument("--peer-tool", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                            "..", "..", "shared", "tools", "peer_pairs.py"),
                        help="the peer error model's script")
    args = parser.parse_args()
    if args.threads > 0:
        import torch
        torch.set_num_threads(args.threads)
    sys.path.insert(0, args.plane_dust3r)
    from plane_merge_planedust3r import plane_merge  # the authors' f3

    methods = ["ours", "ours_pairs_only", "dust3r_ga+our_f3", "dust3r_ga+their_f3"]
    if args.peer_pairs is not None:
        methods.remove("ours")
    totals = {m: {"tp": [0] * 4, "pred": 0, "gt": 0, "rot": [], "seconds": 0.0, "failed": 0} for m in methods}
    rows = []
    noise = ["--noise", args.noise, "--seed", args.seed]
    for index, room in enumerate(args.rooms):
        work = os.path.join(args.work, f"room{index:03d}")
        os.makedirs(work, exist_ok=True)
        pairs_path = os.path.join(work, "pairs.npz")
        run([args.roomlayout, "pairs", room, "--out", pairs_path,
             "--detections", os.path.join(work, "plane_detection.json")] + noise)
        if args.peer_pairs is not None:
            scene = os.path.basename(os.path.dirname(os.path.dirname(os.path.abspath(room))))
            run([sys.executable, args.peer_tool, room, pairs_path, "--level", str(args.peer_pairs),
                 "--seed", str(int(scene.split("_")[-1]))])
        pairs = dict(np.load(pairs_path))
        truth = pairs["gt_world_from_cam"].astype(float)
        row = {"room": room}

        def record(method, layout_json, seconds):
            s = score(args.roomlayout, room, layout_json, os.path.join(work, f"{method}.score.json"))
            t = totals[method]
            t["tp"] = [a + b for a, b in zip(t["tp"], s["true_positives"])]
            t["pred"] += s["predicted_planes"]
            t["gt"] += s["gt_planes"]
            rot = rotation_errors(layout_poses(layout_json), truth)
            t["rot"] += rot
            t["seconds"] += seconds
            row[method] = {"score": s, "rotation_deg": rot, "seconds": seconds}

        def failed(method, error):
            # A failed room counts with nothing found.
            t = totals[method]
            t["failed"] += 1
            s = score(args.roomlayout, room, os.path.join(work, "empty.json"), os.path.join(work, "gt.score.json"))
            t["gt"] += s["gt_planes"]
            row[method] = {"error": str(error)}

        with open(os.path.join(work, "empty.json"), "w") as f:
            json.dump({"cameras": [{"world_from_cam": m.tolist()} for m in truth], "planes": []}, f)
        for method, cmd in [
            ("ours", [args.roomlayout, "run", room] + noise),
            ("ours_pairs_only", [args.roomlayout, "run", pairs_path]),
        ]:
            if method not in methods:
                continue
            out = os.path.join(work, method)
            started = time.perf_counter()
            try:
                run(cmd + ["--out", out])
                record(method, os.path.join(out, "layout.json"), time.perf_counter() - started)
            except subprocess.CalledProcessError as e:
                failed(method, e.stderr.strip().splitlines()[-1:] or e)
        cache_dir = os.path.join(work, "reference")
        os.makedirs(cache_dir, exist_ok=True)
        # The digest of the arrays, not of the file: a zip records its write time.
        digest = hashlib.sha256()
        for key in sorted(pairs):
            digest.update(key.encode())
            digest.update(np.ascontiguousarray(pairs[key]).tobytes())
        pairs_digest = digest.hexdigest()
        stamp_path = os.path.join(cache_dir, "alignment_stamp.json")
        stamp = None
        if args.reuse_alignment and os.path.exists(stamp_path):
            with open(stamp_path) as f:
                stamp = json.load(f)
            if stamp.get("pairs_sha256") != pairs_digest or stamp.get("niter") != args.niter:
                stamp = None
        if stamp is not None:
            cache = dict(np.load(os.path.join(cache_dir, "dust3r_output.npz")))
            ga_seconds = stamp["seconds"]
        else:
            cache, ga_seconds = dust3r_alignment(pairs, args.niter)
            np.savez(os.path.join(cache_dir, "dust3r_output.npz"), **cache)
            with open(stamp_path, "w") as f:
                json.dump({"pairs_sha256": pairs_digest, "niter": args.niter, "seconds": ga_seconds}, f)
        os.replace(os.path.join(work, "plane_detection.json"), os.path.join(cache_dir, "plane_detection.json"))
        with open(os.path.join(cache_dir, "plane_detection.json")) as f:
            detection = json.load(f)
        out = os.path.join(work, "dust3r_ga+our_f3")
        started = time.perf_counter()
        try:
            run([args.roomlayout, "run", cache_dir, "--out", out])
            record("dust3r_ga+our_f3", os.path.join(out, "layout.json"), ga_seconds + time.perf_counter() - started)
        except subprocess.CalledProcessError as e:
            failed("dust3r_ga+our_f3", e.stderr.strip().splitlines()[-1:] or e)
        started = time.perf_counter()
        try:
            nodes = plane_merge(cache, detection, metric=False)
            planes = [{"normal": n["pparam"][:3], "offset": n["pparam"][3]} for n in nodes["global_plane_info"]]
            for key in ("floor_pparam", "ceiling_pparam"):
                if nodes[key]:
                    planes.append({"normal": nodes[key][:3], "offset": nodes[key][3]})
            theirs = os.path.join(work, "theirs.json")
            with open(theirs, "w") as f:
                json.dump({"cameras": [{"world_from_cam": m.tolist()} for m in cache["poses"].astype(float)],
                           "planes": planes}, f)
            record("dust3r_ga+their_f3", theirs, ga_seconds + time.perf_counter() - started)
        except Exception as e:  # their code's failure on a room is counted, not hidden
            failed("dust3r_ga+their_f3", repr(e))
        rows.append(row)
        line = f"{room}: " + " | ".join(
            f"{m} " + (f"P/R {row[m]['score']['plane_precision']['10deg_0.15m']:.2f}/"
                       f"{row[m]['score']['plane_recall']['10deg_0.15m']:.2f} "
                       f"rot {np.mean(row[m]['rotation_deg']):.2f}°" if "score" in row[m] else "failed")
            for m in methods)
        print(line, flush=True)

    pairs_from = "oracle" if args.peer_pairs is None else f"peer_pairs.py level {args.peer_pairs:g}"
    print(f"\n{len(rows)} rooms, pairs from the {pairs_from}, noise {args.noise}, seed {args.seed}; "
          "failed rooms count with nothing found")
    print("| pipeline | P / R 5°, 0.10 m | P / R 10°, 0.15 m | P / R 15°, 0.20 m | P / R 30°, 0.40 m "
          "| mean rotation error | RRA@15 | failed | time |")
    print("|---|---|---|---|---|---|---|---|---|")
    for m in methods:
        t = totals[m]
        cells = [f"{tp / max(t['pred'], 1):.3f} / {tp / max(t['gt'], 1):.3f}" for tp in t["tp"]]
        rot = np.mean(t["rot"]) if t["rot"] else float("nan")
        rra = np.mean([r < 15 for r in t["rot"]]) if t["rot"] else float("nan")
        print(f"| {m} | " + " | ".join(cells) + f" | {rot:.2f}° | {rra:.3f} | {t['failed']} | {t['seconds']:.1f} s |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rows": rows, "totals": totals}, f, indent=1, default=float)


if __name__ == "__main__":
    main()
