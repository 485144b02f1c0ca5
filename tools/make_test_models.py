#!/usr/bin/env python3
"""Builds the tiny ONNX test models under tests/models/ (needs only `pip install onnx`).

They have exactly the input and output names, ranks and dtypes roomlayout expects of the
real networks (see the README, "ONNX models"), and outputs that are known functions of
their inputs, so the tests can check the whole path: load, preprocess, run, decode,
align, layout.

pointmap_pair.onnx (one graph, dynamic batch and size):
    img1, img2          float32 (B, 3, H, W), DUSt3R-normalised pixels (x - 0.5) / 0.5
    true_shape1, true_shape2  int32 (B, 2), (H, W)
 -> pts3d1, pts3d2      float32 (B, H, W, 3): the same box room for both views, seen from a
                        camera at the origin with focal 0.6 W px and the principal point at
                        (W/2, H/2): floor y = +1.4, ceiling y = -1.3, walls x = -2.0,
                        x = +2.5 and z = 4.0 (OpenCV axes, "metres")
    conf1, conf2        float32 (B, H, W): 5 + the view's normalised red channel, so a test
                        can check the preprocessing pixel by pixel

pointmap_encoder.onnx + pointmap_decoder.onnx (the split variant):
    encoder: img float32 (B, 3, H, W), true_shape int32 (B, 2) -> feat (B, 3, H, W) = img,
             pos int32 (B, 2) = true_shape
    decoder: feat1, feat2, pos1, pos2 -> pts3d1, conf1, pts3d2, conf2 as above

detector.onnx (NonCuboid's heads at stride 4; the parameter and line heads left out):
    image               float32 (1, 3, 384, 640), ImageNet-normalised 640x360, zero-padded
 -> plane_center        float32 (1, 3, 96, 160) logits: walls, floor, ceiling
    plane_offset, plane_wh  float32 (1, 2, 96, 160), feature pixels
    with peaks for the box room's back wall, left wall and floor (see detector_graph)

Wrong models, for the error messages: wrong_names.onnx (inputs x1, x2), wrong_rank.onnx
(img1 of rank 3), wrong_dtype.onnx (img1 int64), missing_output.onnx (no conf2).

Run: python3 tools/make_test_models.py [OUT_DIR]   (default tests/models)
"""

import os
import sys

import onnx
from onnx import TensorProto, helper

OPSET = 17
IR_VERSION = 8


def const(name, values, dtype=TensorProto.FLOAT, dims=None):
    dims = [len(values)] if dims is None else dims
    return helper.make_node(
        "Constant", [], [name], value=helper.make_tensor(name + "_value", dtype, dims, values)
    )


def room_nodes(img, true_shape, pts, conf, prefix):
    """Nodes computing the box-room pointmap of `img`'s size and its confidence."""
    p = prefix
    n = []
    n.append(helper.make_node("Shape", [img], [p + "shape"]))
    n.append(const(p + "i0", [0], TensorProto.INT64, []))
    n.append(const(p + "i1", [1], TensorProto.INT64, []))
    n.append(const(p + "i2", [2], TensorProto.INT64, []))
    n.append(const(p + "i3", [3], TensorProto.INT64, []))
    n.append(helper.make_node("Gather", [p + "shape", p + "i2"], [p + "H"], axis=0))
    n.append(helper.make_node("Gather", [p + "shape", p + "i3"], [p + "W"], axis=0))
    n.append(helper.make_node("Range", [p + "i0", p + "H", p + "i1"], [p + "ys_i"]))
    n.append(helper.make_node("Range", [p + "i0", p + "W", p + "i1"], [p + "xs_i"]))
    n.append(helper.make_node("Cast", [p + "ys_i"], [p + "ys"], to=TensorProto.FLOAT))
    n.append(helper.make_node("Cast", [p + "xs_i"], [p + "xs"], to=TensorProto.FLOAT))
    n.append(helper.make_node("Cast", [p + "H"], [p + "Hf"], to=TensorProto.FLOAT))
    n.append(helper.make_node("Cast", [p + "W"], [p + "Wf"], to=TensorProto.FLOAT))
    n.append(const(p + "half", [0.5], dims=[]))
    n.append(const(p + "fscale", [0.6], dims=[]))
    n.append(helper.make_node("Mul", [p + "Wf", p + "fscale"], [p + "f"]))
    n.append(helper.make_node("Mul", [p + "Wf", p + "half"], [p + "cx"]))
    n.append(helper.make_node("Mul", [p + "Hf", p + "half"], [p + "cy"]))
    # Rays: rx (1, W), ry (H, 1).
    n.append(helper.make_node("Sub", [p + "xs", p + "cx"], [p + "dx"]))
    n.append(helper.make_node("Div", [p + "dx", p + "f"], [p + "rx1"]))
    n.append(helper.make_node("Sub", [p + "ys", p + "cy"], [p + "dy"]))
    n.append(helper.make_node("Div", [p + "dy", p + "f"], [p + "ry1"]))
    n.append(const(p + "ax0", [0], TensorProto.INT64))
    n.append(const(p + "ax1", [1], TensorProto.INT64))
    n.append(helper.make_node("Unsqueeze", [p + "rx1", p + "ax0"], [p + "rx"]))
    n.append(helper.make_node("Unsqueeze", [p + "ry1", p + "ax1"], [p + "ry"]))
    # Distances along the ray to each plane (a large value where the plane is behind).
    n.append(const(p + "eps", [1e-6], dims=[]))
    n.append(const(p + "neps", [-1e-6], dims=[]))
    n.append(const(p + "big", [1e6], dims=[]))
    for name, ray, offset, sign in [
        ("floor", "ry", 1.4, 1),
        ("ceil", "ry", -1.3, -1),
        ("left", "rx", -2.0, -1),
        ("right", "rx", 2.5, 1),
    ]:
        n.append(const(p + name + "_d", [offset], dims=[]))
        if sign > 0:
            n.append(helper.make_node("Max", [p + ray, p + "eps"], [p + name + "_r"]))
            n.append(helper.make_node("Greater", [p + ray, p + "eps"], [p + name + "_ok"]))
        else:
            n.append(helper.make_node("Min", [p + ray, p + "neps"], [p + name + "_r"]))
            n.append(helper.make_node("Less", [p + ray, p + "neps"], [p + name + "_ok"]))
        n.append(helper.make_node("Div", [p + name + "_d", p + name + "_r"], [p + name + "_t0"]))
        n.append(
            helper.make_node("Where", [p + name + "_ok", p + name + "_t0", p + "big"], [p + name + "_t"])
        )
    n.append(const(p + "back", [4.0], dims=[]))
    n.append(
        helper.make_node(
            "Min",
            [p + "floor_t", p + "ceil_t", p + "left_t", p + "right_t", p + "back"],
            [p + "t"],
        )
    )  # (H, W)
    n.append(helper.make_node("Mul", [p + "t", p + "rx"], [p + "X"]))
    n.append(helper.make_node("Mul", [p + "t", p + "ry"], [p + "Y"]))
    n.append(helper.make_node("Mul", [p + "t", p + "t"], [p + "tt"]))
    n.append(helper.make_node("Div", [p + "tt", p + "t"], [p + "Z"]))
    n.append(const(p + "axl", [-1], TensorProto.INT64))
    for c in "XYZ":
        n.append(helper.make_node("Unsqueeze", [p + c, p + "axl"], [p + c + "u"]))
    n.append(helper.make_node("Concat", [p + "Xu", p + "Yu", p + "Zu"], [p + "xyz"], axis=-1))
    # Batch: broadcast (H, W, 3) against ones (B, 1, 1, 1) derived from the input.
    n.append(helper.make_node("ReduceMean", [img], [p + "mean"], axes=[1, 2, 3], keepdims=1))
    n.append(const(p + "zero", [0.0], dims=[]))
    n.append(const(p + "one", [1.0], dims=[]))
    n.append(helper.make_node("Mul", [p + "mean", p + "zero"], [p + "mean0"]))
    n.append(helper.make_node("Add", [p + "mean0", p + "one"], [p + "ones"]))
    n.append(helper.make_node("Mul", [p + "ones", p + "xyz"], [pts]))
    # Confidence: 5 + red channel (+ 0 · true_shape, so the input is used).
    n.append(helper.make_node("Gather", [img, p + "i0"], [p + "red"], axis=1))
    n.append(const(p + "five", [5.0], dims=[]))
    n.append(helper.make_node("Cast", [true_shape], [p + "ts_f"], to=TensorProto.FLOAT))
    n.append(const(p + "axes1", [1], TensorProto.INT64))
    n.append(helper.make_node("ReduceSum", [p + "ts_f", p + "axes1"], [p + "ts_sum"], keepdims=1))
    n.append(helper.make_node("Mul", [p + "ts_sum", p + "zero"], [p + "ts0"]))
    n.append(helper.make_node("Unsqueeze", [p + "ts0", p + "axl"], [p + "ts0u"]))  # (B, 1, 1)
    n.append(helper.make_node("Add", [p + "red", p + "five"], [p + "conf0"]))
    n.append(helper.make_node("Add", [p + "conf0", p + "ts0u"], [conf]))
    return n


def image_input(name, dtype=TensorProto.FLOAT, shape=("B", 3, "H", "W")):
    return helper.make_tensor_value_info(name, dtype, list(shape))


def shape_input(name):
    return helper.make_tensor_value_info(name, TensorProto.INT32, ["B", 2])


def pts_output(name):
    return helper.make_tensor_value_info(name, TensorProto.FLOAT, ["B", "H", "W", 3])


def conf_output(name):
    return helper.make_tensor_value_info(name, TensorProto.FLOAT, ["B", "H", "W"])


def save(graph, path):
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)])
    model.ir_version = IR_VERSION
    onnx.checker.check_model(model)
    onnx.save(model, path)
    print(f"{path}: {os.path.getsize(path)} bytes")


def pair_graph(name, a, b, sa, sb):
    nodes = room_nodes(a, sa, "pts3d1", "conf1", "v1_") + room_nodes(b, sb, "pts3d2", "conf2", "v2_")
    return helper.make_graph(
        nodes,
        name,
        [image_input(a), image_input(b), shape_input(sa), shape_input(sb)],
        [pts_output("pts3d1"), conf_output("conf1"), pts_output("pts3d2"), conf_output("conf2")],
    )


def detector_graph():
    """NonCuboid's heads for a 640x360 photo padded to 384x640, stride 4 (96x160 maps):
    peaks (logit 6) for two walls and a floor, ceiling logits -8 + 0 * mean(image); zero
    offsets; each pixel's box size is its nearest peak's. The boxes, in feature pixels
    (centre x, centre y, w, h): back wall (86, 46, 108, 64), left wall (16, 45, 32, 90),
    floor (80, 84, 160, 12): the test pointmap model's back and left walls and floor."""
    peaks = [(86.0, 46.0, 108.0, 64.0, 0), (16.0, 45.0, 32.0, 90.0, 0), (80.0, 84.0, 160.0, 12.0, 1)]
    n = []
    n.append(const("xs_i", list(range(160)), TensorProto.INT64))
    n.append(const("ys_i", list(range(96)), TensorProto.INT64))
    n.append(helper.make_node("Cast", ["xs_i"], ["xs0"], to=TensorProto.FLOAT))
    n.append(helper.make_node("Cast", ["ys_i"], ["ys0"], to=TensorProto.FLOAT))
    n.append(const("shape_x", [1, 1, 1, 160], TensorProto.INT64))
    n.append(const("shape_y", [1, 1, 96, 1], TensorProto.INT64))
    n.append(helper.make_node("Reshape", ["xs0", "shape_x"], ["xs"]))
    n.append(helper.make_node("Reshape", ["ys0", "shape_y"], ["ys"]))
    n.append(const("six", [6.0], dims=[]))
    for k, (px, py, _, _, _) in enumerate(peaks):
        n.append(const(f"px{k}", [px], dims=[]))
        n.append(const(f"py{k}", [py], dims=[]))
        n.append(helper.make_node("Sub", ["xs", f"px{k}"], [f"dx{k}"]))
        n.append(helper.make_node("Sub", ["ys", f"py{k}"], [f"dy{k}"]))
        n.append(helper.make_node("Mul", [f"dx{k}", f"dx{k}"], [f"dx2_{k}"]))
        n.append(helper.make_node("Mul", [f"dy{k}", f"dy{k}"], [f"dy2_{k}"]))
        n.append(helper.make_node("Add", [f"dx2_{k}", f"dy2_{k}"], [f"d{k}"]))  # (1, 1, 96, 160)
        n.append(helper.make_node("Sub", ["six", f"d{k}"], [f"g{k}"]))
    n.append(helper.make_node("Max", ["g0", "g1"], ["wall"]))
    n.append(helper.make_node("ReduceMean", ["image"], ["mean"], axes=[1, 2, 3], keepdims=1))
    n.append(const("zero", [0.0], dims=[]))
    n.append(const("minus8", [-8.0], dims=[]))
    n.append(helper.make_node("Mul", ["mean", "zero"], ["mean0"]))
    n.append(helper.make_node("Mul", ["g0", "zero"], ["zeros"]))  # (1, 1, 96, 160)
    n.append(helper.make_node("Add", ["zeros", "mean0"], ["zeros_m"]))
    n.append(helper.make_node("Add", ["zeros_m", "minus8"], ["ceiling"]))
    n.append(helper.make_node("Concat", ["wall", "g2", "ceiling"], ["plane_center"], axis=1))
    n.append(helper.make_node("Concat", ["zeros", "zeros"], ["plane_offset"], axis=1))
    # Box size of the nearest peak.
    for k, (_, _, w, h, _) in enumerate(peaks):
        n.append(const(f"wh{k}", [w, h], dims=[1, 2, 1, 1]))
        n.append(helper.make_node("Add", ["zeros", f"wh{k}"], [f"whmap{k}"]))  # (1, 2, 96, 160)
    n.append(helper.make_node("Less", ["d0", "d1"], ["c01"]))
    n.append(helper.make_node("Less", ["d0", "d2"], ["c02"]))
    n.append(helper.make_node("And", ["c01", "c02"], ["near0"]))
    n.append(helper.make_node("Less", ["d1", "d2"], ["near1"]))
    n.append(helper.make_node("Where", ["near1", "whmap1", "whmap2"], ["wh12"]))
    n.append(helper.make_node("Where", ["near0", "whmap0", "wh12"], ["plane_wh"]))
    head = lambda name, c: helper.make_tensor_value_info(name, TensorProto.FLOAT, [1, c, 96, 160])
    return helper.make_graph(
        n,
        "detector",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, 384, 640])],
        [head("plane_center", 3), head("plane_offset", 2), head("plane_wh", 2)],
    )


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join("tests", "models")
    os.makedirs(out, exist_ok=True)
    save(pair_graph("pointmap_pair", "img1", "img2", "true_shape1", "true_shape2"),
         os.path.join(out, "pointmap_pair.onnx"))
    encoder = helper.make_graph(
        [helper.make_node("Identity", ["img"], ["feat"]), helper.make_node("Identity", ["true_shape"], ["pos"])],
        "pointmap_encoder",
        [image_input("img"), shape_input("true_shape")],
        [image_input("feat"), shape_input("pos")],
    )
    save(encoder, os.path.join(out, "pointmap_encoder.onnx"))
    save(pair_graph("pointmap_decoder", "feat1", "feat2", "pos1", "pos2"),
         os.path.join(out, "pointmap_decoder.onnx"))

    save(detector_graph(), os.path.join(out, "detector.onnx"))

    def wrong(name, inputs, outputs):
        nodes = [helper.make_node("Cast", [i.name], [o.name], to=TensorProto.FLOAT) for i, o in zip(inputs, outputs)]
        save(helper.make_graph(nodes, name, inputs, outputs), os.path.join(out, name + ".onnx"))

    four_out = [pts_output("pts3d1"), conf_output("conf1"), pts_output("pts3d2"), conf_output("conf2")]
    wrong("wrong_names", [image_input("x1"), image_input("x2")], four_out[:2])
    wrong("wrong_rank", [image_input("img1", shape=("B", 3, "H")), image_input("img2")], four_out[:2])
    wrong("wrong_dtype", [image_input("img1", TensorProto.INT64), image_input("img2")], four_out[:2])
    wrong("missing_output", [image_input("img1"), image_input("img2")], [pts_output("pts3d1"), pts_output("pts3d2")])


if __name__ == "__main__":
    main()
