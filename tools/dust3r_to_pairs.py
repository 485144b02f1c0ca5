#!/usr/bin/env python3
"""DUSt3R / MASt3R pair predictions to roomlayout's pairs.npz.

Usage:
  python3 tools/dust3r_to_pairs.py OUTPUT.pth pairs.npz [--focal PX]

OUTPUT is what `dust3r.inference.inference(pairs, model, device)` returns (MASt3R's is the
same for these keys), saved with `torch.save(output, "OUTPUT.pth")`, or the same dict
pickled with its tensors as numpy arrays (`OUTPUT.pkl`). A torch file (the zip format
torch.save writes since torch 1.6) is read without torch: its pickle may hold only
tensors, dicts, lists, tuples, strings and numbers (no other class is built, so no code
in the file runs); an older torch file is read with torch where it is installed.

  view1["idx"], view2["idx"]      (P,) the photos' indices of each ordered pair
  pred1["pts3d"]                  (P, H, W, 3) view1's points in view1's camera frame
  pred2["pts3d_in_other_view"]    (P, H, W, 3) view2's points, also in view1's frame
  pred1["conf"], pred2["conf"]    (P, H, W) confidences (1 + exp)

pairs.npz (docs/formats.md, "pairs.npz") gets view1_idx, view2_idx, pred1_pts3d,
pred2_pts3d, pred1_conf, pred2_conf (float32), and focal_px when --focal is given. DUSt3R's
camera frame is OpenCV's (x right, y down, z forward), as roomlayout's; nothing is turned.
Every photo must be the first view of some pair (DUSt3R's symmetrised pair list does that).
"""
import argparse
import collections
import pickle
import sys
import zipfile

import numpy as np

# torch's storage classes, as torch.save names them, and their numpy types.
STORAGE_DTYPES = {
    "DoubleStorage": np.float64, "FloatStorage": np.float32, "HalfStorage": np.float16,
    "LongStorage": np.int64, "IntStorage": np.int32, "ShortStorage": np.int16,
    "CharStorage": np.int8, "ByteStorage": np.uint8, "BoolStorage": np.bool_,
}


class StorageType:
    """A torch storage class named in a pickle, standing for its numpy dtype."""

    def __init__(self, name):
        self.name = name
        self.dtype = STORAGE_DTYPES[name]


def rebuild_tensor(storage, offset, size, stride, *_rest):
    """torch._utils._rebuild_tensor_v2: a strided view of a storage, copied to an array."""
    itemsize = storage.dtype.itemsize
    view = np.lib.stride_tricks.as_strided(
        storage[offset:], shape=tuple(size), strides=tuple(s * itemsize for s in stride))
    return np.array(view)


class TorchZipUnpickler(pickle.Unpickler):
    """Reads a torch.save zip's data.pkl with its tensors as numpy arrays."""

    def __init__(self, file, archive, prefix, byteorder):
        super().__init__(file)
        self.archive, self.prefix, self.byteorder = archive, prefix, byteorder

    def find_class(self, module, name):
        if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
            return rebuild_tensor
        if module == "torch" and name in STORAGE_DTYPES:
            return StorageType(name)
        if (module, name) == ("collections", "OrderedDict"):
            return collections.OrderedDict
        if (module, name) == ("torch", "Size"):
            return tuple
        raise pickle.UnpicklingError(
            f"{module}.{name}: not a tensor or plain data (inference()'s output holds only those)")

    def persistent_load(self, pid):
        if not (isinstance(pid, tuple) and len(pid) == 5 and pid[0] == "storage"):
            raise pickle.UnpicklingError(f"unexpected persistent id {pid!r}")
        _, storage_type, key, _location, count = pid
        data = self.archive.read(f"{self.prefix}/data/{key}")
        dtype = np.dtype(storage_type.dtype).newbyteorder("<" if self.byteorder == "little" else ">")
        storage = np.frombuffer(data, dtype=dtype, count=count)
        return storage.astype(storage.dtype.newbyteorder("="))


def load_torch_zip(path):
    """A torch.save zip file's object, its tensors as numpy arrays, without torch."""
    with zipfile.ZipFile(path) as archive:
        pickles = [n for n in archive.namelist() if n.endswith("/data.pkl")]
        if len(pickles) != 1:
            sys.exit(f"{path}: a torch zip file holds one */data.pkl, found {len(pickles)}")
        prefix = pickles[0][: -len("/data.pkl")]
        names = set(archive.namelist())
        byteorder = "little"
        if f"{prefix}/byteorder" in names:
            byteorder = archive.read(f"{prefix}/byteorder").decode().strip()
        with archive.open(pickles[0]) as data:
            try:
                return TorchZipUnpickler(data, archive, prefix, byteorder).load()
            except (pickle.UnpicklingError, KeyError) as error:
                sys.exit(f"{path}: {error}")


def as_array(value, name):
    """A tensor, a list of tensors or numbers, or an array, as a numpy array."""
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    elif isinstance(value, (list, tuple)):
        value = [v.detach().cpu().numpy() if hasattr(v, "detach") else v for v in value]
    array = np.asarray(value)
    if array.dtype == object:
        sys.exit(f"{name}: expected numbers, found {type(value).__name__}")
    return array


def load(path):
    if path.endswith((".pkl", ".pickle")):
        with open(path, "rb") as f:
            return pickle.load(f)
    if zipfile.is_zipfile(path):
        return load_torch_zip(path)
    try:
        import torch
    except ImportError:
        sys.exit(f"{path}: not a torch zip file; reading an older torch file needs torch (pip install torch), or pickle the dict with numpy arrays as OUTPUT.pkl")
    return torch.load(path, map_location="cpu", weights_only=False)


def convert(output, focal=None):
    """The pairs.npz arrays of an inference() output dict."""
    for key in ("view1", "view2", "pred1", "pred2"):
        if key not in output:
            sys.exit(f"expected inference()'s output with view1, view2, pred1, pred2; missing {key}")
    first = as_array(output["view1"]["idx"], "view1.idx").astype(np.int64).reshape(-1)
    second = as_array(output["view2"]["idx"], "view2.idx").astype(np.int64).reshape(-1)
    pts1 = as_array(output["pred1"]["pts3d"], "pred1.pts3d").astype(np.float32)
    other = output["pred2"].get("pts3d_in_other_view")
    if other is None:
        sys.exit("pred2 has no pts3d_in_other_view: expected DUSt3R's or MASt3R's inference() output")
    pts2 = as_array(other, "pred2.pts3d_in_other_view").astype(np.float32)
    conf1 = as_array(output["pred1"]["conf"], "pred1.conf").astype(np.float32)
    conf2 = as_array(output["pred2"]["conf"], "pred2.conf").astype(np.float32)
    count = len(first)
    for name, array, dims in (("pred1.pts3d", pts1, 4), ("pred2.pts3d_in_other_view", pts2, 4),
                              ("pred1.conf", conf1, 3), ("pred2.conf", conf2, 3)):
        if array.ndim != dims or array.shape[0] != count:
            sys.exit(f"{name}: expected {count} pairs of {dims}-d arrays, found shape {array.shape}")
    if len(second) != count:
        sys.exit(f"view2.idx: {len(second)} pairs, view1.idx {count}")
    arrays = {
        "view1_idx": first,
        "view2_idx": second,
        "pred1_pts3d": np.ascontiguousarray(pts1),
        "pred2_pts3d": np.ascontiguousarray(pts2),
        "pred1_conf": np.ascontiguousarray(conf1),
        "pred2_conf": np.ascontiguousarray(conf2),
    }
    if focal is not None:
        arrays["focal_px"] = np.float64(focal)
    return arrays


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("output", help="inference()'s output: .pth (torch.save) or .pkl (numpy arrays)")
    parser.add_argument("pairs", help="the pairs.npz to write")
    parser.add_argument("--focal", type=float, help="every photo's focal length, pixels of the pointmap")
    args = parser.parse_args()
    arrays = convert(load(args.output), args.focal)
    np.savez_compressed(args.pairs, **arrays)
    views = len(set(arrays["view1_idx"].tolist()) | set(arrays["view2_idx"].tolist()))
    print(f"{args.pairs}: {len(arrays['view1_idx'])} pairs of {views} photos, "
          f"{arrays['pred1_pts3d'].shape[2]}x{arrays['pred1_pts3d'].shape[1]} pointmaps")


if __name__ == "__main__":
    main()
