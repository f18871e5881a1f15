"""The FMUs on every platform they carry a binary for, as users there load them.

One test program (platform-check, Rust, built by `build-tools test-program`) drives the binaries
through their C ABI: built for linux64 it loads binaries/linux64/*.so natively, built for win64 it
loads binaries/win64/*.dll under wine, and built against glibc 2.17 it runs inside a Debian 11
root (glibc 2.31). Its outputs are text, compared byte for byte across platforms.
"""
import os
import pathlib
import re
import shutil
import subprocess
import zipfile

import pytest

from conftest import ROOT

# wine and a Debian 11 root: not in ./test.sh --quick.
pytestmark = pytest.mark.slow

PROGRAMS = ROOT / "target" / "platform-check"
WINE = pathlib.Path("/usr/lib/wine/wine64")  # Debian's wine64 keeps its loader off PATH
WINE_PREFIX = ROOT / "target" / "wine"
OLD_ROOT = ROOT / "target" / "bullseye"
MODELS = ("SpherePlant", "SphereController")
GLIBC_FLOOR = (2, 17)
# What every Windows since 7 has; nothing of mingw's (libgcc_s_seh-1.dll, libwinpthread-1.dll).
SYSTEM_DLLS = {"kernel32.dll", "advapi32.dll", "msvcrt.dll", "ntdll.dll", "userenv.dll",
               "ws2_32.dll", "bcrypt.dll", "bcryptprimitives.dll"}


def program(platform: str) -> pathlib.Path:
    exe = PROGRAMS / platform / ("platform-check.exe" if platform == "win64" else "platform-check")
    if not exe.exists():
        subprocess.run(["cargo", "run", "--release", "-q", "-p", "build-tools", "--", "test-program"],
                       cwd=ROOT, check=True)
    return exe


@pytest.fixture(scope="session")
def fmu_dirs(plant_fmu, controller_fmu, tmp_path_factory):
    """Both FMUs unpacked, as an importer unpacks them (a path with a space, as on Windows)."""
    out = tmp_path_factory.mktemp("unpacked") / "with space"
    dirs = {}
    for fmu in (plant_fmu, controller_fmu):
        name = pathlib.Path(fmu).stem
        with zipfile.ZipFile(fmu) as z:
            z.extractall(out / name)
        dirs[name] = out / name
    return dirs


@pytest.fixture(scope="session")
def wine_env():
    """A wine prefix of our own under target/ (made once, ~15 s, no display needed)."""
    assert WINE.exists(), "wine64 is not installed (./test.sh installs it with apt-get)"
    env = dict(os.environ, WINEPREFIX=str(WINE_PREFIX), WINEDEBUG="-all")
    if not (WINE_PREFIX / "system.reg").exists():
        subprocess.run([str(WINE), "wineboot", "-i"], env=env, check=True, capture_output=True)
    return env


def run(platform, args, wine_env=None, cwd=None):
    exe = program(platform)
    command = [str(WINE), str(exe)] if platform == "win64" else [str(exe)]
    result = subprocess.run(command + [str(a) for a in args], env=wine_env if platform == "win64" else None,
                            cwd=cwd, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, f"{platform}: {result.stderr}"
    return result


def circle(platform, dirs, out, *extra, wine_env=None):
    run(platform, ["circle", dirs["SpherePlant"], dirs["SphereController"], out, *extra], wine_env)
    return out.read_text()


def test_each_fmu_carries_both_binaries(plant_fmu, controller_fmu):
    for fmu in (plant_fmu, controller_fmu):
        name = pathlib.Path(fmu).stem
        names = set(zipfile.ZipFile(fmu).namelist())
        assert {f"binaries/linux64/{name}.so", f"binaries/win64/{name}.dll"} <= names


def test_the_clocked_controller_carries_both_binaries_with_the_fmi3_functions_only(clocked3_fmu, tmp_path):
    name = "SphereControllerClocked"
    with zipfile.ZipFile(clocked3_fmu) as z:
        assert {f"binaries/x86_64-linux/{name}.so", f"binaries/x86_64-windows/{name}.dll"} <= set(z.namelist())
        z.extractall(tmp_path)
    table = subprocess.run(["objdump", "-T", str(tmp_path / "binaries/x86_64-linux" / f"{name}.so")],
                           capture_output=True, text=True, check=True).stdout
    versions = {tuple(int(p) for p in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)", table)}
    assert versions and max(versions) <= GLIBC_FLOOR
    dump = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(tmp_path / "binaries/x86_64-windows" / f"{name}.dll")],
                          capture_output=True, text=True, check=True).stdout
    imports = {m.lower() for m in re.findall(r"DLL Name: (\S+)", dump)}
    assert imports and imports <= SYSTEM_DLLS
    exports = dump.split("[Ordinal/Name Pointer] Table")[1].split("\n\n")[0]
    # Clocks are FMI 3.0 only: no fmi2 function in this binary.
    assert len(set(re.findall(r"\]\s+(fmi3\w+)", exports))) == 75
    assert len(re.findall(r"\]\s+\S+", exports)) == 75


def test_linux_binaries_need_at_most_glibc_2_17(fmu_dirs):
    for name, d in fmu_dirs.items():
        table = subprocess.run(["objdump", "-T", str(d / "binaries/linux64" / f"{name}.so")],
                               capture_output=True, text=True, check=True).stdout
        versions = {tuple(int(p) for p in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)", table)}
        assert versions and max(versions) <= GLIBC_FLOOR, f"{name} needs glibc {max(versions)}"


def test_windows_binaries_export_the_fmi2_and_fmi3_functions_and_import_only_system_dlls(fmu_dirs):
    for name, d in fmu_dirs.items():
        dump = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(d / "binaries/win64" / f"{name}.dll")],
                              capture_output=True, text=True, check=True).stdout
        imports = {m.lower() for m in re.findall(r"DLL Name: (\S+)", dump)}
        assert imports and imports <= SYSTEM_DLLS, f"{name} imports {imports - SYSTEM_DLLS}"
        table = dump.split("[Ordinal/Name Pointer] Table")[1].split("\n\n")[0]
        # One DLL serves the FMI 2.0 and the FMI 3.0 FMU: 44 + 75 functions, nothing else.
        fmi2 = set(re.findall(r"\]\s+(fmi2\w+)", table))
        fmi3 = set(re.findall(r"\]\s+(fmi3\w+)", table))
        assert len(fmi2) == 44 and len(fmi3) == 75 and len(re.findall(r"\]\s+\S+", table)) == 44 + 75


def test_circle_through_the_dlls_equals_the_linux_run_bit_for_bit(fmu_dirs, wine_env, tmp_path):
    linux = circle("linux64", fmu_dirs, tmp_path / "linux.csv")
    windows = circle("win64", fmu_dirs, tmp_path / "windows.csv", wine_env=wine_env)
    assert linux.count("\n") == 30002  # header, t = 0 .. 300 s at 0.01 s
    assert windows == linux


def test_state_machine_and_hostile_calls_answer_alike_on_both_platforms(fmu_dirs, wine_env, tmp_path):
    for name, d in fmu_dirs.items():
        run("linux64", ["table", d, tmp_path / f"{name}-linux.txt"])
        run("win64", ["table", d, tmp_path / f"{name}-windows.txt"], wine_env)
        linux = (tmp_path / f"{name}-linux.txt").read_text()
        assert linux.count("\n") == 4 * 30 + 20
        assert "illegal call in state instantiated" in linux
        assert (tmp_path / f"{name}-windows.txt").read_text() == linux


def test_fmu_state_saved_on_one_platform_continues_on_the_other(fmu_dirs, wine_env, tmp_path):
    k = 15000  # t = 150 s of 300
    full = circle("linux64", fmu_dirs, tmp_path / "full.csv", "--save-at", k, tmp_path / "linux.state")
    circle("win64", fmu_dirs, tmp_path / "w.csv", "--save-at", k, tmp_path / "windows.state", wine_env=wine_env)
    assert (tmp_path / "linux.state").read_bytes() == (tmp_path / "windows.state").read_bytes()
    tail = full.splitlines()[1 + k:]
    on_windows = circle("win64", fmu_dirs, tmp_path / "lw.csv", "--restore", k, tmp_path / "linux.state",
                        wine_env=wine_env)
    on_linux = circle("linux64", fmu_dirs, tmp_path / "wl.csv", "--restore", k, tmp_path / "windows.state")
    assert on_windows.splitlines()[1:] == tail
    assert on_linux.splitlines()[1:] == tail


def debian_mirror() -> str:
    """The Debian mirror this machine's apt uses (so no host name is written into the repo)."""
    for source in [pathlib.Path("/etc/apt/sources.list"), *pathlib.Path("/etc/apt/sources.list.d").glob("*")]:
        if not source.is_file():
            continue
        text = source.read_text()
        found = re.search(r"^URIs:\s*(\S+/debian)\s*$", text, re.M) or \
            re.search(r"^deb\s+(?:\[[^]]*\]\s+)?(\S+/debian)\s", text, re.M)
        if found:
            return found.group(1)
    pytest.fail("no Debian mirror in /etc/apt: cannot debootstrap a bullseye root")


def as_root() -> list:
    """debootstrap and chroot need root: directly, or through sudo."""
    if os.geteuid() == 0:
        return []
    assert shutil.which("sudo"), "debootstrap and chroot need root or sudo"
    return ["sudo", "-n"]


@pytest.fixture(scope="session")
def old_root():
    """A minimal Debian 11 (glibc 2.31) root under target/, made once with debootstrap (~30 s)."""
    assert shutil.which("debootstrap") or pathlib.Path("/usr/sbin/debootstrap").exists(), \
        "debootstrap is not installed (./test.sh installs it)"
    if not (OLD_ROOT / "etc" / "debian_version").exists():
        subprocess.run(as_root() + ["rm", "-rf", str(OLD_ROOT)], check=True)
        subprocess.run(as_root() + ["debootstrap", "--variant=minbase", "bullseye", str(OLD_ROOT),
                                    debian_mirror()], check=True, capture_output=True)
    return OLD_ROOT


ZIG_VENV = ROOT / "target" / "tools" / "zig-venv"


@pytest.fixture(scope="session")
def old_glibc_c_importer(tmp_path_factory) -> pathlib.Path:
    """tests/c/cycles.c compiled by zig against glibc 2.17 (zig is the packager's linker)."""
    python = ZIG_VENV / "bin" / "python"
    assert python.exists(), "target/tools/zig-venv is missing: the packager installs it"
    exe = tmp_path_factory.mktemp("c217") / "cycles"
    subprocess.run([str(python), "-m", "ziglang", "cc", "-target", "x86_64-linux-gnu.2.17", "-O2",
                    "-o", str(exe), str(ROOT / "tests" / "c" / "cycles.c"), "-ldl"], check=True)
    return exe


def test_linux_binaries_load_and_step_on_glibc_2_31(old_root, fmu_dirs, old_glibc_c_importer, tmp_path):
    libc = subprocess.run(as_root() + ["chroot", str(old_root), "/lib/x86_64-linux-gnu/libc.so.6"],
                          capture_output=True, text=True)
    assert "release version 2.31" in libc.stdout
    inside = old_root / "check"
    subprocess.run(as_root() + ["rm", "-rf", str(inside)], check=True)
    subprocess.run(as_root() + ["mkdir", "-m", "777", str(inside)], check=True)
    shutil.copy(program("linux64"), inside / "platform-check")
    for name, d in fmu_dirs.items():
        shutil.copytree(d, inside / name)
    shutil.copy(old_glibc_c_importer, inside / "cycles")
    chroot = as_root() + ["chroot", str(old_root), "/check/platform-check"]
    for name in MODELS:
        subprocess.run(chroot + ["table", f"/check/{name}", f"/check/{name}.txt"], check=True, capture_output=True)
        # The small C importer: dlopen, 100 instantiate/step/free cycles and 100 state cycles.
        guid = re.search(r'guid="([^"]+)"', (inside / name / "modelDescription.xml").read_text()).group(1)
        c = subprocess.run(as_root() + ["chroot", str(old_root), "/check/cycles", f"/check/{name}/binaries/linux64/{name}.so",
                            guid, f"file:///check/{name}/resources", "100"], capture_output=True, text=True)
        assert c.returncode == 0 and "100 cycles" in c.stdout, f"{name}: {c.stdout} {c.stderr}"
    subprocess.run(chroot + ["circle", "/check/SpherePlant", "/check/SphereController", "/check/circle.csv"],
                   check=True, capture_output=True)
    here = circle("linux64", fmu_dirs, tmp_path / "here.csv")
    assert (inside / "circle.csv").read_text() == here
