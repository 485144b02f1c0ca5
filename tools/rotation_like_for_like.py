#!/usr/bin/env python3
"""Rotation errors of one run over many photos of a room, like for like against the
complete graph of 10 photos: the room's photos are cut into consecutive sets of 10, each
set is copied into a scene of its own and run with `--graph complete`, and the relative
rotation errors of the big run's cameras and of those small runs' cameras are pooled over
the same photo pairs (the 45 pairs of each set), against the files' camera_pose.txt.

    roomlayout synth --out /tmp/v200 --views 200 --size 640x360 --focal 381 --shapes rectangle,l
    roomlayout run /tmp/v200 --out /tmp/o200
    python3 tools/rotation_like_for_like.py --roomlayout target/release/roomlayout \
        /tmp/v200/scene_00000 /tmp/o200/layout.json

Prints mean, median, 95th percentile and maximum (degrees) for: the complete graphs of the
sets, the big run on the same pairs, and the big run over all its photo pairs. Needs numpy.
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np


def world_from_cam_rotations(room_dir):
    """Per view folder name: the rotation world_from_cam (OpenCV camera axes) of its
    camera_pose.txt (Structured3D: eye, view direction, up; REFERENCE.md)."""
    base = os.path.join(room_dir, "perspective", "full")
    rotations = {}
    for view in os.listdir(base):
        with open(os.path.join(base, view, "camera_pose.txt")) as f:
            values = [float(x) for x in f.read().split()]
        forward = np.array(values[3:6])
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, np.array(values[6:9]))
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        rotations[view] = np.stack([right, down, forward]).T
    return rotations


def layout_rotations(path):
    """Per view name (the part after the room's '/'): world_from_cam's rotation."""
    with open(path) as f:
        cameras = json.load(f)["cameras"]
    return {c["name"].split("/")[-1]: np.array(c["world_from_cam"])[:3, :3] for c in cameras}


def angle_deg(rotation):
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(rotation) - 1.0) / 2.0))))


def pair_errors(predicted, truth, views):
    """Relative rotation error (degrees) of every pair of `views`."""
    out = []
    for a, i in enumerate(views):
        for j in views[a + 1:]:
            estimated = predicted[i].T @ predicted[j]
            actual = truth[i].T @ truth[j]
            out.append(angle_deg(estimated.T @ actual))
    return out


def summary(errors):
    e = np.array(errors)
    return (f"{len(e):6d} pairs: mean {e.mean():.3f}°, median {np.median(e):.3f}°, "
            f"95 % {np.percentile(e, 95):.3f}°, max {e.max():.3f}°")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene", help="the Structured3D scene folder of one room")
    parser.add_argument("layout", help="the big run's layout.json")
    parser.add_argument("--roomlayout", default="roomlayout", help="the binary")
    parser.add_argument("--set-size", type=int, default=10)
    args = parser.parse_args()

    rooms = os.listdir(os.path.join(args.scene, "2D_rendering"))
    if len(rooms) != 1:
        sys.exit(f"{args.scene}: expected one room under 2D_rendering, found {len(rooms)}")
    room = rooms[0]
    room_dir = os.path.join(args.scene, "2D_rendering", room)
    truth = world_from_cam_rotations(room_dir)
    big = layout_rotations(args.layout)
    views = sorted(big, key=lambda v: (len(v), v))
    missing = [v for v in views if v not in truth]
    if missing:
        sys.exit(f"{args.layout}: views {missing[:5]} are not in {room_dir}")
    sets = [views[k:k + args.set_size] for k in range(0, len(views) - args.set_size + 1, args.set_size)]
    small_errors, big_errors = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k, subset in enumerate(sets):
            scene = os.path.join(tmp, f"set{k}", "scene_00000")
            full = os.path.join(scene, "2D_rendering", room, "perspective", "full")
            os.makedirs(full)
            shutil.copy(os.path.join(args.scene, "annotation_3d.json"), scene)
            for v in subset:
                shutil.copytree(os.path.join(room_dir, "perspective", "full", v), os.path.join(full, v))
            out = os.path.join(tmp, f"out{k}")
            subprocess.run([args.roomlayout, "run", os.path.dirname(scene), "--graph", "complete",
                            "--out", out], check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
            small = layout_rotations(os.path.join(out, "layout.json"))
            small_errors += pair_errors(small, truth, subset)
            big_errors += pair_errors(big, truth, subset)
            print(f"set {k + 1}/{len(sets)} done", file=sys.stderr)
    print(f"complete graphs of {len(sets)} sets of {args.set_size}: {summary(small_errors)}")
    print(f"the big run, same pairs:            {summary(big_errors)}")
    print(f"the big run, all {len(views)} photos:       {summary(pair_errors(big, truth, views))}")


if __name__ == "__main__":
    main()
