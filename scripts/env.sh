# Sourced by run.sh and test.sh: installs what a fresh machine lacks, and says so.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"

step() { printf '\n==> %s\n' "$*"; }

# Installed, not merely known: a package removed but not purged still answers `dpkg -s`.
installed() { [ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null)" = "install ok installed" ]; }

apt_updated=0
# need_apt_all PACKAGE...: the missing ones in one apt-get call, each named. Waits for the dpkg
# lock: the background preparation may be installing at the same time.
need_apt_all() {
    local missing=() p
    for p in "$@"; do installed "$p" || missing+=("$p"); done
    [ "${#missing[@]}" -gt 0 ] || return 0
    echo "installing ${missing[*]} (apt-get)"
    if [ "$apt_updated" = 0 ]; then
        $SUDO apt-get update -qq -o DPkg::Lock::Timeout=600
        apt_updated=1
    fi
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq -o DPkg::Lock::Timeout=600 "${missing[@]}" >/dev/null
}

# need_apt PACKAGE [COMMAND]: install a Debian package when it (or its command) is missing.
need_apt() {
    local package="$1" command="${2:-}"
    if [ -n "$command" ] && command -v "$command" >/dev/null 2>&1; then return 0; fi
    need_apt_all "$package"
}

# What the cross-platform tests run the binaries with: wine for win64 (tests/test_platforms.py),
# a Debian 11 root by debootstrap for the linux64 binaries' old-glibc run.
PLATFORM_TEST_PACKAGES=(wine64 debootstrap)

# Preparation that does not compile runs in the background while the first compile does; `await`
# shows its output (target/prepare/NAME.log) and fails when it failed.
declare -A PREPARING=()
# A failing step still lets the background jobs finish (an apt-get is not cut off half way).
trap 'wait' EXIT
background() {
    local name="$1"
    shift
    mkdir -p "$ROOT/target/prepare"
    ("$@") >"$ROOT/target/prepare/$name.log" 2>&1 &
    PREPARING[$name]=$!
}
await() {
    local name="$1" pid="${PREPARING[$1]:-}"
    [ -n "$pid" ] || return 0
    unset "PREPARING[$name]"
    if wait "$pid"; then
        cat "$ROOT/target/prepare/$name.log"
    else
        cat "$ROOT/target/prepare/$name.log" >&2
        echo "preparation '$name' failed (log: target/prepare/$name.log)" >&2
        exit 1
    fi
}

# Every Debian package the packaging and the platform tests need, in one apt-get call: the win64
# toolchain (build-tools/debian-windows-packages.txt) and the platform tests' wine and debootstrap.
debian_packages_ahead() {
    step "installing the Debian packages of the win64 build and the platform tests"
    need_apt_all $(grep -v '^#' "$ROOT/build-tools/debian-windows-packages.txt" | cut -f1) "${PLATFORM_TEST_PACKAGES[@]}"
}

SUDO=""
if [ "$(id -u)" != 0 ] && command -v sudo >/dev/null 2>&1; then SUDO="sudo"; fi

ensure_rust() {
    # rustup's toolchain first: the packager installs Debian's cargo/rustc into /usr/bin for the win64
    # build only, and calls those by absolute path.
    local rustup_bin="${CARGO_HOME:-$HOME/.cargo}/bin"
    if [ -x "$rustup_bin/cargo" ]; then export PATH="$rustup_bin:$PATH"; fi
    command -v cargo >/dev/null 2>&1 || { echo "cargo not found: install the stable Rust toolchain (rustup)" >&2; exit 1; }
    need_apt binutils nm        # nm, objdump: the packager checks the exported symbols
    need_apt libclang-dev       # the fmi crate (the master's FMU import) runs bindgen
    need_apt fonts-dejavu-core  # the font of the plots
    need_apt valgrind valgrind  # memcheck of the FMU binaries (tests/test_memory.py)
    need_apt gcc gcc            # the C importer of tests/c
}

# The pinned Python test environment in .venv, rebuilt when tests/requirements.txt changes.
ensure_venv() {
    local stamp="$VENV/.requirements.sha256" want
    want="$(sha256sum "$ROOT/tests/requirements.txt" | cut -d' ' -f1)"
    if [ -x "$VENV/bin/python" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then return 0; fi
    step "creating the Python test environment in .venv (pinned: tests/requirements.txt)"
    python3 -m venv "$VENV" 2>/dev/null || { need_apt python3-venv; python3 -m venv "$VENV"; }
    "$VENV/bin/pip" install -q --upgrade pip
    "$VENV/bin/pip" install -q -r "$ROOT/tests/requirements.txt"
    echo "$want" > "$stamp"
}

# The Python package (cosim-python, imported as sphere_cosim) built by maturin into .venv: what
# `pip install ./cosim-python` does for a user. Its own build folder, so that it builds beside the
# packaging instead of waiting for its lock.
install_python_package() {
    step "building and installing the Python package (cosim-python -> .venv)"
    CARGO_TARGET_DIR="$ROOT/target/python" "$VENV/bin/pip" install -q --force-reinstall --no-deps "$ROOT/cosim-python"
    "$VENV/bin/python" -c "import sphere_cosim"
}

# The third-party test FMUs: found ($SPHERE_FMU_TESTDATA, ../shared/thirdparty, the cache
# target/testdata) or fetched from upstream into the cache (cargo run -p testdata -- fetch). Without
# them the tests that need them are skipped by name; under CI (CI=true) that is a failure.
ensure_testdata() {
    step "third-party test data (testdata status; fetch what is missing)"
    if cargo run -q -p testdata -- fetch --missing; then return 0; fi
    if [ "${CI:-}" = true ] || [ "${CI:-}" = 1 ]; then
        echo "third-party test data missing and CI=true: failing (see README, Test data)" >&2
        exit 1
    fi
    echo "third-party test data missing: the tests that need it will be reported as skipped"
}

# The paper's four scenarios through the master: CSV, PNG plots, metrics.md.
run_paper() {
    step "running the paper's scenarios with the co-simulation master into ${1:-results}/"
    cargo run --release -q -p experiments --bin cosim -- paper --out-dir "${1:-results}"
}

# package_fmus [--platforms linux64]: the FMUs and SphereRobot.ssp into target/fmu.
package_fmus() {
    step "packaging the FMUs into target/fmu $*"
    cargo run --release -q -p build-tools -- package "$@"
}
