#!/usr/bin/env python3
"""Times the split pointmap graphs in ONNX Runtime alone: loading each, one encoder run per
image and one decoder-and-heads run per pair at batch 1 and 2 (random inputs; twice each,
the second run reported as well).

    python3 tools/time_pointmap_onnx.py ENCODER.onnx DECODER.onnx [--height 288 --width 512]
"""

import argparse
import time

import numpy as np
import onnxruntime as ort


def timed(label, run):
    started = time.perf_counter()
    result = run()
    print(f"{label}: {time.perf_counter() - started:.2f} s")
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("encoder")
    parser.add_argument("decoder")
    parser.add_argument("--height", type=int, default=288)
    parser.add_argument("--width", type=int, default=512)
    a = parser.parse_args()
    encoder = timed("load encoder", lambda: ort.InferenceSession(a.encoder))
    decoder = timed("load decoder", lambda: ort.InferenceSession(a.decoder))
    img = np.random.default_rng(0).random((1, 3, a.height, a.width), dtype=np.float32) * 2 - 1
    feed = {"img": img, "true_shape": np.array([[a.height, a.width]], np.int32)}
    names = [i.name for i in encoder.get_inputs()]
    feed = {k: v for k, v in feed.items() if k in names}
    for k in range(2):
        feat, pos = timed(f"encoder, one image (run {k + 1})", lambda: encoder.run(None, feed))
    for batch in (1, 2):
        f, p = np.repeat(feat, batch, 0), np.repeat(pos, batch, 0)
        for k in range(2):
            timed(f"decoder, batch of {batch} pair(s) (run {k + 1})",
                  lambda: decoder.run(None, {"feat1": f, "feat2": f, "pos1": p, "pos2": p}))


if __name__ == "__main__":
    main()
