#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each, one after the other, on one core.
#
#   scripts/fuzz.sh SECONDS [TARGET...]
#
# Needs the nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`). Seeds are made
# from crates/crepuscular/assets/ by fuzz/make_seeds.py into fuzz/corpus/<target>/ (ignored by git); libFuzzer
# adds what it finds there. A crash, a run over 1 s (-timeout=1) or over 1 GB of RSS
# (-rss_limit_mb=1024) stops that target and leaves the input in fuzz/artifacts/<target>/;
# the script goes on with the next target and exits non-zero at the end if any target failed.
# The 1 s timeout is wall-clock time: on a busy machine, a low priority (`nice`) can starve the
# fuzzer long enough for a spurious timeout; rerun such an input alone (`cargo +nightly fuzz run
# TARGET fuzz/artifacts/TARGET/timeout-...`) before taking it for a hang.
# The handle_api target (the `Volumetrics` calls on lavapipe) gets its own limits: -timeout=60
# (an input's first frame builds the passes: up to seconds on lavapipe), -rss_limit_mb=2048 (the
# Vulkan driver, LLVM and ASan's quarantine come on top of the inputs' GPU memory, which its
# decoded budgets cap at 64 MiB) and no leak detection (lavapipe leaves allocations at exit).
# Each target's log is $FUZZ_LOGS/<target>.log (default fuzz/logs); its last lines give
# executions, coverage and peak RSS. With -jobs=1 libFuzzer runs the fuzzing in one child
# process that logs to fuzz-0.log; that log is appended to the target's log.
set -u
cd "$(dirname "$0")/.."

if [ $# -lt 1 ]; then
    echo "usage: $0 SECONDS [TARGET...]" >&2
    exit 2
fi
seconds=$1
shift
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    targets=(scene obj ply_ascii ply_binary ply_gz stl gltf glb handle_api)
fi

python3 fuzz/make_seeds.py || exit 1
cargo +nightly fuzz build --release || exit 1
logs=${FUZZ_LOGS:-fuzz/logs}
mkdir -p "$logs"
failed=()
for target in "${targets[@]}"; do
    echo "== $target: $seconds s"
    start=$(date +%s)
    case $target in
        handle_api) limits=(-rss_limit_mb=2048 -timeout=60) asan=detect_leaks=0 ;;
        *) limits=(-rss_limit_mb=1024 -timeout=1) asan=${ASAN_OPTIONS:-} ;;
    esac
    ASAN_OPTIONS=$asan cargo +nightly fuzz run --release "$target" "fuzz/corpus/$target" -- \
        -max_total_time="$seconds" "${limits[@]}" -jobs=1 -workers=1 -print_final_stats=1 \
        >"$logs/$target.log" 2>&1
    status=$?
    if [ -f fuzz-0.log ]; then
        { echo "== fuzz-0.log (the job's own output)"; cat fuzz-0.log; } >>"$logs/$target.log"
        rm -f fuzz-0.log
    fi
    end=$(date +%s)
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$logs/$target.log" | grep -o '[0-9]*$' | tail -1)
    echo "   $target: exit $status, $((end - start)) s, ${execs:-?} executions"
    if [ $status -ne 0 ]; then
        failed+=("$target")
        grep -E 'ERROR|SUMMARY|artifact_prefix|Test unit written' "$logs/$target.log" | head -5
    fi
done
if [ ${#failed[@]} -ne 0 ]; then
    echo "findings in: ${failed[*]} (inputs in fuzz/artifacts/)"
    exit 1
fi
echo "no findings"
