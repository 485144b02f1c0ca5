#!/usr/bin/env python3
"""How far a quantized split pointmap network is from its fp32 original: both run on the
first pair of a photo folder (DUSt3R's preprocessing, mini-dust3r's load_images), the
relative point difference |X_q - X| / |X| over all pixels of both outputs (median, 95th
percentile), and the confidences' median relative difference. With two layout.json files
(fp32 and quantized runs of `roomlayout run`) it also prints the change of the
relative rotation of every view pair (as compare_alignment.py measures pose errors).

    python3 tools/compare_quantized.py ENC.onnx DEC.onnx ENC_Q.onnx DEC_Q.onnx PHOTO_DIR [A/layout.json B/layout.json]
    python3 tools/compare_quantized.py --cameras A/layout.json B/layout.json
"""

import json
import sys

import os

import numpy as np
import onnxruntime as ort

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_alignment import relative_errors  # noqa: E402


def run(encoder, decoder, img1, img2):
    enc = ort.InferenceSession(encoder)
    dec = ort.InferenceSession(decoder)
    names = [i.name for i in enc.get_inputs()]
    shape = np.array([[img1.shape[2], img1.shape[3]]], np.int32)
    encode = lambda x: enc.run(None, {k: v for k, v in {"img": x, "true_shape": shape}.items() if k in names})
    (f1, p1), (f2, p2) = encode(img1), encode(img2)
    return dec.run(None, {"feat1": f1, "feat2": f2, "pos1": p1, "pos2": p2})


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--cameras":
        print_camera_change(*sys.argv[2:4])
        return
    enc, dec, enc_q, dec_q, photos = sys.argv[1:6]
    from mini_dust3r.utils.image import load_images

    images = load_images(photos, size=512, verbose=False)
    img1, img2 = images[0]["img"].numpy(), images[1]["img"].numpy()
    reference = run(enc, dec, img1, img2)
    quantized = run(enc_q, dec_q, img1, img2)
    rel = []
    for k in (0, 2):
        x, q = reference[k].reshape(-1, 3), quantized[k].reshape(-1, 3)
        rel.append(np.linalg.norm(q - x, axis=1) / np.maximum(np.linalg.norm(x, axis=1), 1e-12))
    rel = np.concatenate(rel)
    conf = np.concatenate([np.abs(quantized[k] - reference[k]).ravel() / reference[k].ravel() for k in (1, 3)])
    print(f"points: median relative difference {np.median(rel):.4f}, 95th percentile {np.percentile(rel, 95):.4f}")
    print(f"confidence: median relative difference {np.median(conf):.4f}")
    if len(sys.argv) > 7:
        print_camera_change(*sys.argv[6:8])


def print_camera_change(fp32_layout, quantized_layout):
    """The change of every view pair's relative rotation between two runs' cameras."""
    changes = [rot for rot, _ in relative_errors(camera_poses(quantized_layout), camera_poses(fp32_layout))]
    print(f"camera rotation change over all view pairs, degrees: mean {np.mean(changes):.2f}, "
          f"min {min(changes):.2f}, max {max(changes):.2f}")


def camera_poses(layout_json):
    with open(layout_json) as f:
        return np.array([np.array(c["world_from_cam"], dtype=float) for c in json.load(f)["cameras"]])

if __name__ == "__main__":
    main()
