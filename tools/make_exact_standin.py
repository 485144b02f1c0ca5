#!/usr/bin/env python3
"""An exact stand-in for the pointmap network, as an ONNX model, for one Structured3D room.

The model has the inputs and outputs roomlayout's ONNX loader expects of DUSt3R (one graph:
img1, img2 float32 (B, 3, 288, 512) -> pts3d1, pts3d2 (B, 288, 512, 3), conf1, conf2
(B, 288, 512)), and gives, for any pair of the room's photos, the exact pointmaps of the
room's layout planes: X^{i,i} in camera i's OpenCV frame and X^{j,i} moved into it, in
DUSt3R's pixel convention (pixel x's ray through x - W/2), with a constant confidence. It
recognises which photo it was given by the mean of each channel over a 4 x 8 grid of
blocks of the preprocessed photo (the network input), compared with the same means
computed here from the room's photos: so the whole ONNX path (loading, DUSt3R's
preprocessing, batching, decoding, alignment, planes from the pointmaps) runs on inputs
whose exact answer is known.

Everything comes from the room's own files: camera_pose.txt (the camera), layout.json
(each plane's visible_mask polygons, normal and offset in the camera frame, millimetres)
and rgb_rawlight.png (the photo). Pixels no plane covers take the nearest plane pixel's
plane along their own ray (a network answers everywhere).

    python3 tools/make_exact_standin.py ROOM OUT.onnx [--cache DIR]
    roomlayout run ROOM --backend onnx --pointmap-model OUT.onnx
    roomlayout run DIR            # the authors' cache format (with --cache)

With --cache DIR it also writes the room in the authors' cached f1/f2 format
(REFERENCE.md): dust3r_output.npz (the same exact pointmaps fused in the world frame of the
first camera, its poses camera-to-world, every pixel confident) and plane_detection.json
(each visible plane's box, from its visible_mask, in 1280x720 photo pixels, score 1).

ROOM is scene_XXXXX/2D_rendering/<roomID>. Needs numpy, opencv-python-headless, onnx.
"""

import argparse
import glob
import json
import os
import sys

import cv2
import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

W, H = 512, 288  # DUSt3R's input for 16:9 photos
GRID = (4, 8)  # signature blocks (rows, columns)
CONFIDENCE = 10.0


def camera(pose_file):
    """camera_pose.txt -> (R, eye, fx, fy) with x_cv = R (p - eye) in metres, OpenCV axes,
    the focal lengths in photo pixels for a photo of the given fovs (half-angles)."""
    v = np.loadtxt(pose_file).reshape(-1)
    eye, look, up = v[:3] / 1000.0, v[3:6], v[6:9]
    w = look / np.linalg.norm(look)
    u = np.cross(w, up / np.linalg.norm(up))
    u /= np.linalg.norm(u)
    y_up = -np.cross(w, u)
    rotation = np.stack([u, -y_up, w])  # rows: x right, y down, z forward
    return rotation, eye, v[9], v[10]


def preprocess(photo_bgr):
    """The network input as roomlayout makes it: long edge 512, centre crop to multiples
    of 16, (x/255 - 0.5)/0.5, RGB, channels first."""
    h, w = photo_bgr.shape[:2]
    scale = 512.0 / max(h, w)
    nw, nh = round(w * scale), round(h * scale)
    resized = cv2.resize(photo_bgr, (nw, nh), interpolation=cv2.INTER_LANCZOS4)
    cw, ch = nw // 16 * 16, nh // 16 * 16
    x0, y0 = (nw - cw) // 2, (nh - ch) // 2
    crop = resized[y0 : y0 + ch, x0 : x0 + cw, ::-1].astype(np.float32)
    if (cw, ch) != (W, H):
        sys.exit(f"photo of {w}x{h} becomes {cw}x{ch}, this stand-in is for {W}x{H}")
    return ((crop / 255.0 - 0.5) / 0.5).transpose(2, 0, 1), scale, (x0, y0)


def signature(chw):
    rows, cols = GRID
    c, h, w = chw.shape
    return chw.reshape(c, rows, h // rows, cols, w // cols).mean(axis=(2, 4)).reshape(-1)


def plane_pointmap(view_dir, photo_size, scale, offset):
    """The exact plane points (H, W, 3) of one view in its OpenCV camera frame."""
    rotation, eye, xfov, yfov = camera(os.path.join(view_dir, "camera_pose.txt"))
    pw, ph = photo_size
    fx, fy = (pw / 2) / np.tan(xfov), (ph / 2) / np.tan(yfov)
    # At the network's resolution, in DUSt3R's convention: pixel x's ray through x - W/2.
    f_net = fx * scale
    with open(os.path.join(view_dir, "layout.json")) as f:
        layout = json.load(f)
    junctions = np.array([j["coordinate"] for j in layout["junctions"]], float).reshape(-1, 2)
    label = -np.ones((ph, pw), np.int32)
    planes = []
    for plane in layout["planes"]:
        if not plane["visible_mask"]:
            continue
        mask = np.zeros((ph, pw), np.uint8)
        for polygon in plane["visible_mask"]:
            cv2.fillPoly(mask, [np.round(junctions[polygon]).astype(np.int32)], 1)
        label[mask > 0] = len(planes)
        # layout.json: camera frame with y up, offset in millimetres.
        normal = np.array(plane["normal"], float) * np.array([1.0, -1.0, 1.0])
        planes.append((normal, plane["offset"] / 1000.0))
    if not planes:
        sys.exit(f"{view_dir}: layout.json has no visible plane")
    # Each network pixel takes the label at its centre in the photo.
    xs = np.arange(W)
    ys = np.arange(H)
    px = np.clip(((xs + 0.5 + offset[0]) / scale).astype(int), 0, pw - 1)
    py = np.clip(((ys + 0.5 + offset[1]) / scale).astype(int), 0, ph - 1)
    net_label = label[np.ix_(py, px)]
    holes = (net_label < 0).astype(np.uint8)
    if holes.any():  # unlabelled pixels take the nearest labelled pixel's plane
        # Every labelled (zero) pixel gets its own label, numbered from 1 in scan order.
        _, nearest = cv2.distanceTransformWithLabels(
            holes, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL
        )
        labelled = np.argwhere(holes == 0)
        source = labelled[nearest[holes > 0] - 1]
        net_label[holes > 0] = net_label[source[:, 0], source[:, 1]]
    uu, vv = np.meshgrid(xs - W / 2.0, ys - H / 2.0)
    rays = np.stack([uu / f_net, vv / f_net, np.ones_like(uu)], -1)
    depth = np.zeros((H, W))
    for k, (normal, d) in enumerate(planes):
        sel = net_label == k
        denominator = rays[sel] @ normal
        depth[sel] = -d / np.where(np.abs(denominator) < 1e-9, 1e-9, denominator)
    if (depth <= 0).any():
        depth = np.where(depth <= 0, np.median(depth[depth > 0]), depth)
    boxes = []
    for k, plane in enumerate(p for p in layout["planes"] if p["visible_mask"]):
        ys_k, xs_k = np.nonzero(label == k)
        if len(xs_k) == 0:
            continue
        cls = {"wall": 0, "floor": 1, "ceiling": 2}.get(plane["type"])
        if cls is None:
            continue
        sx, sy = 1280.0 / pw, 720.0 / ph
        boxes.append([xs_k.min() * sx, ys_k.min() * sy, (xs_k.max() + 1) * sx, (ys_k.max() + 1) * sy, 1.0, cls])
    return (rays * depth[..., None]).astype(np.float32), rotation, eye, boxes


def constant(name, array):
    return helper.make_node("Constant", [], [name], value=numpy_helper.from_array(array, name + "_v"))


def build(views, out):
    n = len(views)
    signatures = np.stack([v["signature"] for v in views]).astype(np.float32)  # (N, S)
    own = np.stack([v["points"] for v in views])  # (N, H, W, 3)
    # cam_i_from_cam_j per (i, j): x_i = R x_j + t.
    rot = np.zeros((n * n, 3, 3), np.float32)
    shift = np.zeros((n * n, 1, 3), np.float32)
    for i, a in enumerate(views):
        for j, b in enumerate(views):
            r = a["rotation"] @ b["rotation"].T
            t = a["rotation"] @ (b["eye"] - a["eye"])
            rot[i * n + j] = r.T  # row vectors: x_i^T = x_j^T R^T + t^T
            shift[i * n + j, 0] = t
    rows, cols = GRID
    nodes = [
        constant("signatures", signatures[None]),  # (1, N, S)
        constant("own", own),
        constant("rot", rot),
        constant("shift", shift),
        constant("grid_shape", np.array([-1, 3, rows, H // rows, cols, W // cols], np.int64)),
        constant("flat_shape", np.array([0, 1, -1], np.int64)),
        constant("points_shape", np.array([-1, H * W, 3], np.int64)),
        constant("out_shape", np.array([-1, H, W, 3], np.int64)),
        constant("n", np.array([n], np.int64)),
        constant("axis2", np.array([2], np.int64)),
        constant("conf_value", np.array([CONFIDENCE], np.float32)),
    ]
    for k in ("1", "2"):
        img = "img" + k
        nodes += [
            helper.make_node("Reshape", [img, "grid_shape"], ["grid" + k]),
            helper.make_node("ReduceMean", ["grid" + k], ["means" + k], axes=[3, 5], keepdims=0),
            helper.make_node("Reshape", ["means" + k, "flat_shape"], ["sig" + k]),  # (B, 1, S)
            helper.make_node("Sub", ["sig" + k, "signatures"], ["diff" + k]),
            helper.make_node("Mul", ["diff" + k, "diff" + k], ["sq" + k]),
            helper.make_node("ReduceSum", ["sq" + k, "axis2"], ["dist" + k], keepdims=0),
            helper.make_node("ArgMin", ["dist" + k], ["view" + k], axis=1, keepdims=0),  # (B)
            # A confidence of the input's shape: 0 * mean + CONFIDENCE per pixel.
            helper.make_node("ReduceMean", [img], ["chan" + k], axes=[1], keepdims=0),
            helper.make_node("Mul", ["chan" + k, "zero"], ["zeros" + k]),
            helper.make_node("Add", ["zeros" + k, "conf_value"], ["conf" + k]),
        ]
    nodes.insert(0, constant("zero", np.array([0.0], np.float32)))
    nodes += [
        helper.make_node("Gather", ["own", "view1"], ["pts3d1"], axis=0),
        helper.make_node("Gather", ["own", "view2"], ["own2"], axis=0),
        helper.make_node("Reshape", ["own2", "points_shape"], ["own2_flat"]),
        helper.make_node("Mul", ["view1", "n"], ["row"]),
        helper.make_node("Add", ["row", "view2"], ["pair"]),
        helper.make_node("Gather", ["rot", "pair"], ["pair_rot"], axis=0),
        helper.make_node("Gather", ["shift", "pair"], ["pair_shift"], axis=0),
        helper.make_node("MatMul", ["own2_flat", "pair_rot"], ["moved"]),
        helper.make_node("Add", ["moved", "pair_shift"], ["moved_t"]),
        helper.make_node("Reshape", ["moved_t", "out_shape"], ["pts3d2"]),
    ]
    inputs = [helper.make_tensor_value_info(f"img{k}", TensorProto.FLOAT, ["B", 3, H, W]) for k in "12"]
    outputs = [helper.make_tensor_value_info(f"pts3d{k}", TensorProto.FLOAT, ["B", H, W, 3]) for k in "12"]
    outputs += [helper.make_tensor_value_info(f"conf{k}", TensorProto.FLOAT, ["B", H, W]) for k in "12"]
    graph = helper.make_graph(nodes, "exact_standin", inputs, outputs)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, out)


def write_cache(views, folder):
    """The authors' cache: world = the first camera's OpenCV frame."""
    os.makedirs(folder, exist_ok=True)
    r0, e0 = views[0]["rotation"], views[0]["eye"]
    pts, poses = [], []
    for v in views:
        # world (cam 0) from cam v: x0 = R0 (R_v^T x_v + e_v - e0)
        r = r0 @ v["rotation"].T
        t = r0 @ (v["eye"] - e0)
        pts.append(v["points"] @ r.T + t)
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = r, t
        poses.append(pose)
    np.savez(
        os.path.join(folder, "dust3r_output.npz"),
        pts3d=np.stack(pts).astype(np.float32),
        poses=np.stack(poses).astype(np.float32),
        confidence=np.ones((len(views), H, W), bool),
    )
    detections = {}
    for k, v in enumerate(views):
        detections[str(k)] = {
            "plane": [b for b in v["boxes"] if b[5] == 0],
            "floor": [b for b in v["boxes"] if b[5] == 1],
            "ceiling": [b for b in v["boxes"] if b[5] == 2],
            "commons": [],
            "line": [],
        }
    with open(os.path.join(folder, "plane_detection.json"), "w") as f:
        json.dump(detections, f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("room", help="scene_XXXXX/2D_rendering/<roomID>")
    ap.add_argument("out", help="the ONNX file to write")
    ap.add_argument("--cache", help="also write the room in the authors' cache format into this folder")
    args = ap.parse_args()
    dirs = sorted(
        glob.glob(os.path.join(args.room, "perspective", "full", "*")),
        key=lambda p: int(os.path.basename(p)) if os.path.basename(p).isdigit() else 0,
    )
    if len(dirs) < 2:
        ap.error(f"{args.room}: fewer than two views under perspective/full/")
    views = []
    for d in dirs:
        photo = cv2.imread(os.path.join(d, "rgb_rawlight.png"))
        if photo is None:
            ap.error(f"{d}: no readable rgb_rawlight.png")
        chw, scale, offset = preprocess(photo)
        points, rotation, eye, boxes = plane_pointmap(d, (photo.shape[1], photo.shape[0]), scale, offset)
        views.append(dict(signature=signature(chw), points=points, rotation=rotation, eye=eye, boxes=boxes))
    sigs = np.stack([v["signature"] for v in views])
    gaps = [np.linalg.norm(sigs[i] - sigs[j]) for i in range(len(views)) for j in range(i)]
    if min(gaps) < 1e-3:
        # Exit status 3: the room is fine, but no network could tell these photos apart.
        print(f"{args.room}: two photos look alike to the stand-in's signature", file=sys.stderr)
        sys.exit(3)
    build(views, args.out)
    print(f"{args.out}: {len(views)} views, exact plane pointmaps at {W}x{H}")
    if args.cache:
        write_cache(views, args.cache)
        print(f"{args.cache}: dust3r_output.npz and plane_detection.json")


if __name__ == "__main__":
    main()
