#!/usr/bin/env bash
# The photo path on an NVIDIA GPU: roomlayout with ONNX Runtime's CUDA provider beside
# PyTorch on CUDA, on the full-size pointmap network with random weights.
#
#   bash tools/gpu_check.sh [PHOTO_DIR] [ROOMLAYOUT_BINARY]
#
# It first checks what it needs and names what is missing:
#   - an NVIDIA GPU (nvidia-smi);
#   - python3 with torch built with CUDA, onnx and mini-dust3r (the PyTorch side and the export);
#   - the onnxruntime-gpu package, whose CUDA provider library roomlayout's native runtime
#     loads (pip install onnxruntime-gpu; roomlayout finds the library through the package).
# Then it makes the full-size files (tools/full_models.sh --split), a 5-photo synthetic
# room when no PHOTO_DIR is given, and prints the times of both sides. The parts whose
# prerequisites are there run; the others are reported as skipped, and it exits 1 if any was.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
photos="${1:-}"
binary="${2:-$here/../target/release/roomlayout}"
missing=0
say() { printf '%s\n' "$*"; }
if command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi -L >/dev/null 2>&1; then
    say "gpu: $(nvidia-smi -L | head -1)"
else
    say "missing: an NVIDIA GPU (nvidia-smi -L fails)"; missing=1
fi
torch_cuda=0
if python3 -c "import torch, sys; sys.exit(0 if torch.cuda.is_available() else 1)" 2>/dev/null; then
    say "torch: $(python3 -c 'import torch; print(torch.__version__, "CUDA", torch.version.cuda)')"; torch_cuda=1
else
    say "missing: torch with CUDA (python3 -c 'import torch; torch.cuda.is_available()' is not True)"; missing=1
fi
for module in onnx mini_dust3r; do
    python3 -c "import $module" 2>/dev/null || { say "missing: the Python package $module"; missing=1; }
done
ort_cuda=0
if python3 -c "import onnxruntime as o, sys; sys.exit(0 if 'CUDAExecutionProvider' in o.get_available_providers() else 1)" 2>/dev/null; then
    say "onnxruntime: $(python3 -c 'import onnxruntime as o; print(o.__version__, o.get_available_providers())')"; ort_cuda=1
else
    say "missing: onnxruntime-gpu (ONNX Runtime's CUDAExecutionProvider is not available; pip install onnxruntime-gpu)"; missing=1
fi
[ -x "$binary" ] || { say "missing: the roomlayout binary at $binary (cargo build --release)"; missing=1; }
python3 -c "import torch, onnx, mini_dust3r" 2>/dev/null || { say "cannot make the models without torch, onnx and mini-dust3r: stopping"; exit 1; }
files="$(bash "$here/full_models.sh" --split)" || { say "making the full-size models failed"; exit 1; }
say "$files"
encoder="$(printf '%s\n' "$files" | sed -n 's/^encoder: //p')"
decoder="$(printf '%s\n' "$files" | sed -n 's/^decoder: //p')"
checkpoint="$(dirname "$encoder")/random_full_checkpoint.pth"
if [ -z "$photos" ]; then
    work="$(mktemp -d)"
    "$binary" synth --out "$work/ds" --scenes 1 --seed 11 --views 5 >/dev/null || { say "synth failed"; exit 1; }
    mkdir -p "$work/photos"; i=0
    for d in "$work"/ds/scene_00000/2D_rendering/*/perspective/full/*/; do cp "$d/rgb_rawlight.png" "$work/photos/view$i.png"; i=$((i + 1)); done
    photos="$work/photos"
fi
if [ "$torch_cuda" = 1 ]; then
    say "== PyTorch on CUDA"
    python3 "$here/bench_pytorch_photos.py" "$checkpoint" "$photos" --device cuda 2>&1 | grep -v Warning | tail -4
else
    say "skipped: PyTorch on CUDA"
fi
if [ "$ort_cuda" = 1 ] && [ -x "$binary" ]; then
    say "== roomlayout on ONNX Runtime's CUDA provider"
    "$binary" models --pointmap-model "$encoder" --pointmap-decoder "$decoder" --runtime native --execution-provider cuda
    /usr/bin/time -v "$binary" run "$photos" --backend onnx --runtime native --execution-provider cuda \
        --pointmap-model "$encoder" --pointmap-decoder "$decoder" --out "$(mktemp -d)" 2>&1 \
        | grep -E "time by stage|wrote|error|Elapsed|Maximum resident"
else
    say "skipped: roomlayout on CUDA"
fi
exit "$missing"
