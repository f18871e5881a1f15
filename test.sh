#!/usr/bin/env bash
# Every test: formatting, lints, packaging, the Rust unit, FMI-level and master tests, then pytest
# (FMPy, the master against an FMPy loop, a pythonfmu FMU). Installs what is missing first. Fails
# when a test runner collects no test.
source "$(dirname "$0")/scripts/env.sh"
cd "$ROOT"
ensure_rust
# Downloads and installs that compile nothing run beside the first compiles.
background apt debian_packages_ahead
background venv ensure_venv

step "cargo fmt --check"
cargo fmt --all -- --check
cargo fmt --manifest-path fuzz/Cargo.toml -- --check

step "cargo clippy (warnings are errors)"
cargo clippy --workspace --all-targets -q -- -D warnings
cargo clippy --manifest-path fuzz/Cargo.toml --all-targets -q -- -D warnings

ensure_testdata

# The master's tests and pytest use the packaged FMUs and the release cosim binary.
await apt
package_fmus
ensure_platform_tools
step "building the cross-platform test program (linux64 and win64)"
cargo run --release -q -p build-tools -- test-program
step "building the co-simulation master (release)"
cargo build --release -q -p experiments --bin cosim

step "cargo test"
mkdir -p target
cargo test --workspace 2>&1 | tee target/cargo-test.log
step "replaying the fuzz corpus (fuzz/tests)"
cargo test --release --manifest-path fuzz/Cargo.toml 2>&1 | tee -a target/cargo-test.log
passed=$(grep -E '^test result: ok\.' target/cargo-test.log | awk '{s += $4} END {print s + 0}')
[ "$passed" -gt 0 ] || { echo "cargo test ran no test" >&2; exit 1; }

# A short coverage-guided run per FMU; the long runs are in RELIABILITY.md.
bash scripts/fuzz.sh "${FUZZ_SECONDS:-30}"

await venv

step "pytest with FMPy"
set +e
"$VENV/bin/python" -m pytest tests -q -rs -p no:cacheprovider
rc=$?
set -e
[ "$rc" = 5 ] && { echo "pytest collected no test" >&2; exit 1; }
[ "$rc" = 0 ] || exit "$rc"
echo
skipped=$(grep -c '^SKIPPED ' target/cargo-test.log || true)
echo "all tests passed: $passed Rust tests ($skipped skipped for missing test data), pytest above"
grep '^SKIPPED ' target/cargo-test.log || true
