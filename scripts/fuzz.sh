#!/usr/bin/env bash
# Coverage-guided fuzzing with cargo fuzz (libFuzzer) on the stable toolchain: both FMUs through
# their exported functions, the master's loaders (model descriptions, SSD/SSV/SSM, archives) and
# the isolation protocol's decoder (requests and replies).
#   scripts/fuzz.sh [SECONDS] [--asan] [--runs N]
# Each target first replays its committed corpus (fuzz/corpus/TARGET), then fuzzes for SECONDS
# (default 30) or N executions; new inputs go to target/fuzz-corpus/, so the repo stays clean.
# Without --asan: no sanitizer (-s none), which stable supports as is. --asan adds AddressSanitizer
# with LeakSanitizer; stable rustc ships its runtime but gates the flag, so RUSTC_BOOTSTRAP=1.
# Fails on any crash, panic, timeout or sanitizer report.
source "$(dirname "$0")/env.sh"
cd "$ROOT"
ensure_rust

seconds=30 sanitizer=none runs=""
while [ $# -gt 0 ]; do
    case "$1" in
        --asan) sanitizer=address ;;
        --runs) runs="$2"; shift ;;
        *) seconds="$1" ;;
    esac
    shift
done

TOOLS="$ROOT/target/tools"
CARGO_FUZZ_VERSION=0.13.2
if ! "$TOOLS/bin/cargo-fuzz" --version 2>/dev/null | grep -q "$CARGO_FUZZ_VERSION"; then
    step "installing cargo-fuzz $CARGO_FUZZ_VERSION into target/tools"
    cargo install -q --locked --root "$TOOLS" cargo-fuzz --version "$CARGO_FUZZ_VERSION"
fi
export PATH="$TOOLS/bin:$PATH"
[ "$sanitizer" = address ] && export RUSTC_BOOTSTRAP=1
# The targets are glue over fuzz-harness (linted with the workspace): their build treats warnings
# as errors instead (cargo fuzz adds its own flags to these).
export RUSTFLAGS="${RUSTFLAGS:-} -D warnings"

limit="-max_total_time=$seconds"
[ -n "$runs" ] && limit="-runs=$runs"
# The loaders also start from the third-party FMUs' model descriptions (read, not copied in).
mkdir -p target/fuzz-corpus/loaders
"${PYTHON:-python3}" scripts/loader_seeds.py --thirdparty target/fuzz-corpus/loaders
# A unit's time limit: a hang still fails the run, but a valid slow input must not. Long runs drive
# the plant's angles towards 1e300, whose trigonometry (argument reduction, with coverage
# instrumentation) took 6.3 s for one input of 64 ops on a loaded two-core machine; at 10 s that
# failed a run that found nothing wrong.
unit_timeout=60
for target in plant controller plant3 controller3 controller_clocked3 loaders protocol; do
    step "fuzzing $target ($sanitizer sanitizer, ${runs:-$seconds s})"
    mkdir -p "target/fuzz-corpus/$target"
    log="target/fuzz-$target.log"
    (cd fuzz && cargo fuzz run -s "$sanitizer" "$target" \
        "$ROOT/target/fuzz-corpus/$target" "corpus/$target" -- \
        "$limit" -timeout="$unit_timeout" -rss_limit_mb=4096 -close_fd_mask=2 -print_final_stats=1) > "$log" 2>&1 || {
        tail -60 "$log" >&2
        echo "fuzzing $target failed: see $log" >&2
        exit 1
    }
    grep -E "INITED|DONE" "$log" | sed 's/^/  /'
    grep -E "stat::(number_of_executed_units|average_exec_per_sec)" "$log" | sed 's/^/  /'
done
