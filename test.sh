#!/usr/bin/env bash
# Every test: formatting, lints, packaging, the Rust unit, FMI-level and master tests (the fuzz
# corpus replay among them), 30 s of fuzzing per target, the book, then pytest (FMPy, the master
# against an FMPy loop, libcosim, valgrind, wine, a Debian 11 root). Installs what is missing first.
# Fails when a test runner collects no test.
#   ./test.sh           everything (what CI runs)
#   ./test.sh --quick   between commits, on a warm build: fmt, clippy, the Rust tests, the book,
#                       the fast pytest set (linux64 only, no fuzzing, no tests marked slow)
#
# Two chains of builds run side by side, each in build folders of its own, so that neither core
# idles while the other links: the lints and the tests' build (target/debug), and the packaging with
# the cross-platform test program (target/release, target/linux64, target/win64) followed by the
# fuzzers' instrumented build (fuzz/target) and their runs, which go on beside pytest.
source "$(dirname "$0")/scripts/env.sh"
cd "$ROOT"
quick=0
case "${1:-}" in
    --quick) quick=1 ;;
    "") ;;
    *) echo "usage: ./test.sh [--quick]" >&2; exit 2 ;;
esac
ensure_rust
# The Python environment downloads beside the first compiles; then the Python package builds.
ensure_venv_and_package() {
    ensure_venv
    install_python_package
}
background venv ensure_venv_and_package

# The packaged FMUs (the master's tests and pytest use them) and, for the full run, the Debian
# packages of the win64 build and of the platform tests, and the cross-platform test program; then
# (target/prepare/packaged marks that the tests may start) a short coverage-guided run per FMU (the
# long runs are in RELIABILITY.md).
PACKAGED="$ROOT/target/prepare/packaged"
rm -f "$PACKAGED"
release_builds() {
    if [ "$quick" = 1 ]; then
        package_fmus --platforms linux64
        touch "$PACKAGED"
        return
    fi
    debian_packages_ahead
    package_fmus
    step "building the cross-platform test program (linux64 and win64)"
    cargo run --release -q -p build-tools -- test-program
    touch "$PACKAGED"
    step "fuzzing, ${FUZZ_SECONDS:-30} s per target"
    bash scripts/fuzz.sh "${FUZZ_SECONDS:-30}"
}

# Until the packaging is done (its job may go on fuzzing); its log if it failed.
await_packaging() {
    local pid="${PREPARING[release]}"
    while [ ! -e "$PACKAGED" ]; do
        if ! kill -0 "$pid" 2>/dev/null; then
            await release
            echo "the packaging ended without packaging the FMUs" >&2
            exit 1
        fi
        sleep 1
    done
}

step "cargo fmt --check"
cargo fmt --all -- --check
cargo fmt --manifest-path fuzz/Cargo.toml -- --check

step "packaging the FMUs and fuzzing (background: the log is shown at the end)"
background release release_builds

step "cargo clippy (warnings are errors)"
# The fuzz targets are glue over fuzz-harness, which is linted here; their own build treats
# warnings as errors (scripts/fuzz.sh).
cargo clippy --workspace --all-targets -q -- -D warnings

ensure_testdata

step "building the Rust tests"
cargo test --workspace --no-run -q

await_packaging

step "cargo test"
mkdir -p target
cargo test --workspace 2>&1 | tee target/cargo-test.log
passed=$(grep -E '^test result: ok\.' target/cargo-test.log | awk '{s += $4} END {print s + 0}')
[ "$passed" -gt 0 ] || { echo "cargo test ran no test" >&2; exit 1; }

await venv

step "the book (docs/book -> target/book)"
"$VENV/bin/sphinx-build" -W -q -b html docs/book target/book

step "pytest with FMPy"
# The master the tests run: the one `cargo test` built (the release build is ./run.sh's).
export COSIM_BINARY="$ROOT/target/debug/cosim"
marks=()
[ "$quick" = 1 ] && marks=(-m "not slow")
set +e
"$VENV/bin/python" -m pytest tests -q -rs -p no:cacheprovider --durations=15 "${marks[@]}"
rc=$?
set -e
[ "$rc" = 5 ] && { echo "pytest collected no test" >&2; exit 1; }
[ "$rc" = 0 ] || exit "$rc"
await release
echo
skipped=$(grep -c '^SKIPPED ' target/cargo-test.log || true)
echo "all tests passed: $passed Rust tests ($skipped skipped for missing test data), pytest above"
grep '^SKIPPED ' target/cargo-test.log || true
