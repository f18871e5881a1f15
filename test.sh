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
# the cross-platform test program (target/release, target/linux64, target/win64). The fuzzers run
# beside pytest.
source "$(dirname "$0")/scripts/env.sh"
cd "$ROOT"
quick=0
case "${1:-}" in
    --quick) quick=1 ;;
    "") ;;
    *) echo "usage: ./test.sh [--quick]" >&2; exit 2 ;;
esac
ensure_rust
# The Python environment downloads beside the first compiles.
background venv ensure_venv

# The packaged FMUs (the master's tests and pytest use them) and, for the full run, the Debian
# packages of the win64 build and of the platform tests, and the cross-platform test program.
release_builds() {
    if [ "$quick" = 1 ]; then
        package_fmus --platforms linux64
        return
    fi
    debian_packages_ahead
    package_fmus
    step "building the cross-platform test program (linux64 and win64)"
    cargo run --release -q -p build-tools -- test-program
}

step "cargo fmt --check"
cargo fmt --all -- --check
cargo fmt --manifest-path fuzz/Cargo.toml -- --check

step "packaging the FMUs (background: its log is shown when the tests need it)"
background release release_builds

step "cargo clippy (warnings are errors)"
cargo clippy --workspace --all-targets -q -- -D warnings
# The fuzz workspace shares the product's build folder: its dependencies are the product's crates.
CARGO_TARGET_DIR="$ROOT/target" cargo clippy --manifest-path fuzz/Cargo.toml --all-targets -q -- -D warnings

ensure_testdata

step "building the Rust tests"
cargo test --workspace --no-run -q

await release

step "cargo test"
mkdir -p target
cargo test --workspace 2>&1 | tee target/cargo-test.log
passed=$(grep -E '^test result: ok\.' target/cargo-test.log | awk '{s += $4} END {print s + 0}')
[ "$passed" -gt 0 ] || { echo "cargo test ran no test" >&2; exit 1; }

# A short coverage-guided run per FMU (the long runs are in RELIABILITY.md), beside pytest: the
# fuzzers take one core, pytest mostly the other.
if [ "$quick" = 0 ]; then
    step "fuzzing, ${FUZZ_SECONDS:-30} s per target (background, beside pytest)"
    background fuzz bash scripts/fuzz.sh "${FUZZ_SECONDS:-30}"
fi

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
[ "$quick" = 1 ] || await fuzz
echo
skipped=$(grep -c '^SKIPPED ' target/cargo-test.log || true)
echo "all tests passed: $passed Rust tests ($skipped skipped for missing test data), pytest above"
grep '^SKIPPED ' target/cargo-test.log || true
