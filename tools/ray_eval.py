#!/usr/bin/env python3
"""Evaluate a Structured3D-format dataset on a Ray cluster with the roomlayout binary.

One Ray task per room: task K of N runs `roomlayout eval DATASET --shard K/N --json PART`
(N is the number of rooms found, so each shard holds one room) and returns the partial
report's text, so the workers need the dataset and the binary but no shared output folder.
Failed tasks are retried; a progress bar counts the rooms; at the end
`roomlayout eval --merge-shards PART...` pools the parts exactly as one unsharded run would
and writes the report.

    python3 tools/ray_eval.py DATASET --binary target/release/roomlayout \
        --address 127.0.0.1:6379 --out report.json [--cpus 1] [--gpus 0] [--retries 2] \
        [-- EXTRA EVAL OPTIONS]

Without --address, Ray starts a local cluster of this machine.
"""

import argparse
import os
import subprocess
import sys
import tempfile

import ray


def count_rooms(dataset):
    """Rooms under a dataset root, a scene or a room (folders `2D_rendering/<room>`)."""
    if os.path.isdir(os.path.join(dataset, "perspective")):
        return 1
    rendering = os.path.join(dataset, "2D_rendering")
    if os.path.isdir(rendering):
        return sum(os.path.isdir(os.path.join(rendering, r)) for r in os.listdir(rendering))
    return sum(
        count_rooms(os.path.join(dataset, s))
        for s in sorted(os.listdir(dataset))
        if os.path.isdir(os.path.join(dataset, s))
    )


def evaluate_shard(binary, dataset, index, count, extra):
    """Runs one shard and returns its partial report (JSON text)."""
    with tempfile.TemporaryDirectory() as work:
        part = os.path.join(work, "part.json")
        done = subprocess.run(
            [binary, "eval", dataset, "--shard", f"{index}/{count}", "--json", part, *extra],
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            raise RuntimeError(
                f"shard {index}/{count}: {binary} eval exited with {done.returncode}: "
                f"{done.stderr.strip()[-2000:]}"
            )
        with open(part, encoding="utf-8") as f:
            return f.read()


def progress_bar(done, total):
    width = 40
    filled = width * done // max(total, 1)
    sys.stderr.write(f"\rray eval [{'=' * filled}{' ' * (width - filled)}] {done}/{total} rooms")
    sys.stderr.flush()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset", help="a Structured3D dataset root, scene or room")
    parser.add_argument("--binary", default="roomlayout", help="the roomlayout binary on every worker")
    parser.add_argument("--address", default=None, help="the Ray cluster (host:port); default: a local one")
    parser.add_argument("--out", required=True, help="where the merged report (JSON) goes")
    parser.add_argument("--parts", default=None, help="keep the partial reports in this folder")
    parser.add_argument("--cpus", type=float, default=1.0, help="CPUs per task")
    parser.add_argument("--gpus", type=float, default=0.0, help="GPUs per task")
    parser.add_argument("--retries", type=int, default=2, help="retries of a failed task")
    parser.add_argument("extra", nargs="*", help="options passed on to every `roomlayout eval` (after --)")
    args = parser.parse_args()

    dataset = os.path.abspath(args.dataset)
    binary = os.path.abspath(args.binary) if os.path.sep in args.binary else args.binary
    total = count_rooms(dataset)
    if total == 0:
        sys.exit(f"{dataset}: no rooms found")
    ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
    task = ray.remote(
        num_cpus=args.cpus, num_gpus=args.gpus, max_retries=args.retries, retry_exceptions=True
    )(evaluate_shard)
    pending = {task.remote(binary, dataset, k, total, args.extra): k for k in range(total)}
    parts = {}
    progress_bar(0, total)
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for ref in ready:
            k = pending.pop(ref)
            try:
                parts[k] = ray.get(ref)
            except Exception as e:  # a task that failed after its retries
                sys.stderr.write("\n")
                sys.exit(f"ray eval: room task {k} failed after {args.retries} retries: {e}")
            progress_bar(len(parts), total)
    sys.stderr.write("\n")
    ray.shutdown()

    keep = args.parts or tempfile.mkdtemp(prefix="roomlayout-parts-")
    os.makedirs(keep, exist_ok=True)
    paths = []
    for k in range(total):
        path = os.path.join(keep, f"part_{k:05d}.json")
        with open(path, "w", encoding="utf-8") as f:
            f.write(parts[k])
        paths.append(path)
    merged = subprocess.run([binary, "eval", "--merge-shards", *paths, "--json", args.out])
    sys.exit(merged.returncode)


if __name__ == "__main__":
    main()
