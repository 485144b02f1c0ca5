#!/usr/bin/env bash
# Runs the AFL++ fuzzer on the readers (fuzz/README.md).
#
#   fuzz/campaign.sh --execs 1000000 [TARGET...]   the campaign (README's figures)
#   fuzz/campaign.sh --seconds 30 [TARGET...]      CI's smoke run, two targets at a time
#
# Without targets, all of them. Each target starts from fuzz/corpus/TARGET and writes its
# findings to $FUZZ_FINDINGS/TARGET (default target/afl/findings; CI's smoke run uses
# target/afl/smoke, so it never wipes a campaign's); a line per target gives the executions, crashes
# and hangs (an input taking over 1 s), and the script fails if any crash or hang was
# found. An input running over FUZZ_TIMEOUT_MS (default 1000) is a hang; CI's unoptimised
# smoke build allows 10 000. Needs `cargo install cargo-afl` (which builds AFL++ with the C
# compiler).
set -euo pipefail
cd "$(dirname "$0")/.."

limit=()
parallel=1
case "${1:-}" in
    --execs) limit=(-E "$2"); shift 2 ;;
    --seconds) limit=(-V "$2"); parallel=2; shift 2 ;;
    *) echo "usage: $0 --execs N | --seconds S [TARGET...]" >&2; exit 2 ;;
esac
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    targets=(camera_pose models_json session layout_file plane_detection annotation
             view_layout pairs_npz dust3r_output image room colmap_binary colmap_text realestate10k)
    if [ "${FUZZ_NO_ONNX:-0}" != 1 ]; then targets+=(onnx_model); fi
fi

# FUZZ_BINARY: a harness built before (skips the build); FUZZ_PROFILE: the cargo profile
# to build it with (CI's `fuzz-smoke` compiles unoptimised, which is faster to build);
# FUZZ_NO_ONNX=1: build without the `onnx_model` target (no tract or ort to instrument).
export CARGO_TARGET_DIR=target/afl
profile=${FUZZ_PROFILE:-release}
binary=${FUZZ_BINARY:-}
if [ -z "$binary" ]; then
    features=()
    if [ "${FUZZ_NO_ONNX:-0}" = 1 ]; then features=(--no-default-features); fi
    cargo afl build --profile "$profile" -p roomlayout-fuzz --bin fuzz_reader "${features[@]}"
    binary=target/afl/$profile/fuzz_reader
fi

export AFL_NO_UI=1 AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_NO_AFFINITY=1
export AFL_SKIP_CRASHES=1 AFL_QUIET=1

fuzz_one() {
    local target=$1 out=${FUZZ_FINDINGS:-target/afl/findings}/$1
    rm -rf "$out"
    mkdir -p "$out"
    local started=$SECONDS
    cargo afl fuzz -i "fuzz/corpus/$target" -o "$out" -t "${FUZZ_TIMEOUT_MS:-1000}" -m 4096 "${limit[@]}" \
        -- "$binary" "$target" > "$out/afl.log" 2>&1 || {
        echo "$target: afl-fuzz failed:" >&2
        tail -20 "$out/afl.log" >&2
        return 1
    }
    local stats=$out/default/fuzzer_stats
    local execs crashes hangs
    execs=$(awk -F' *: *' '$1=="execs_done"{print $2}' "$stats")
    crashes=$(awk -F' *: *' '$1=="saved_crashes"{print $2}' "$stats")
    hangs=$(awk -F' *: *' '$1=="saved_hangs"{print $2}' "$stats")
    echo "$target: $execs executions in $((SECONDS - started)) s, $crashes crashes, $hangs hangs"
    [ "$crashes" = 0 ] && [ "$hangs" = 0 ]
}

status=0
running=0
for target in "${targets[@]}"; do
    if [ "$parallel" -gt 1 ]; then
        fuzz_one "$target" &
        running=$((running + 1))
        if [ "$running" -ge "$parallel" ]; then
            wait -n || status=1
            running=$((running - 1))
        fi
    else
        fuzz_one "$target" || status=1
    fi
done
while [ "$running" -gt 0 ]; do
    wait -n || status=1
    running=$((running - 1))
done
exit $status
