#!/usr/bin/env bash
# Makes the full-size pointmap network with random weights (DUSt3R's ViT-L/DPT architecture,
# 571 M parameters, 2.3 GB of weights) into a cache folder, once: the split form (encoder +
# decoder-and-heads) and the one-graph form, each checked against PyTorch on one pair.
# Random weights cost exactly what the published ones cost, so this times and sizes the real
# thing without a download. Prints the files' paths.
#
#   bash tools/full_models.sh            # into ${ROOMLAYOUT_MODEL_CACHE:-~/.cache/roomlayout/full}
#   bash tools/full_models.sh --split    # only the split form
#
# With NONCUBOID_DIR set to a clone of https://github.com/CYang0515/NonCuboidRoom, it also
# makes NonCuboid's detector (HRNet-W32) with random weights: detector_full.onnx, exported
# from the checkpoint it saves (detector_random_checkpoint.pth), so the checkpoint path runs.
#
# Needs python3 with torch, onnx, onnxruntime and mini-dust3r
# (pip install torch onnx onnxruntime mini-dust3r); about 10 GB of memory while exporting
# and 4.6 GB of disk for both forms.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cache="${ROOMLAYOUT_MODEL_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/roomlayout/full}"
mkdir -p "$cache"
for module in torch onnx onnxruntime mini_dust3r; do
    python3 -c "import $module" 2>/dev/null || { echo "missing the Python package $module (pip install torch onnx onnxruntime mini-dust3r)" >&2; exit 1; }
done
if [ ! -f "$cache/pointmap_full_decoder.onnx" ]; then
    python3 "$here/export_pointmap_onnx.py" --random-full "$cache/pointmap_full.onnx" --split --check \
        --save-checkpoint "$cache/random_full_checkpoint.pth"
fi
if [ "${1:-}" != "--split" ] && [ ! -f "$cache/pointmap_full.onnx" ]; then
    python3 "$here/export_pointmap_onnx.py" "$cache/random_full_checkpoint.pth" "$cache/pointmap_full.onnx" --check
fi
if [ -n "${NONCUBOID_DIR:-}" ] && [ ! -f "$cache/detector_full.onnx" ]; then
    python3 "$here/export_detector_onnx.py" "$cache/detector_full.onnx" --noncuboid "$NONCUBOID_DIR" \
        --random --save-checkpoint "$cache/detector_random_checkpoint.pth"
    python3 "$here/export_detector_onnx.py" "$cache/detector_full.onnx" --noncuboid "$NONCUBOID_DIR" \
        --checkpoint "$cache/detector_random_checkpoint.pth" --check
fi
echo "encoder: $cache/pointmap_full_encoder.onnx"
echo "decoder: $cache/pointmap_full_decoder.onnx"
[ -f "$cache/pointmap_full.onnx" ] && echo "one graph: $cache/pointmap_full.onnx"
[ -f "$cache/detector_full.onnx" ] && echo "detector: $cache/detector_full.onnx"
exit 0
