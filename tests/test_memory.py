"""Memory: the FMU binaries, loaded with dlopen by small C importers (tests/c/cycles.c for the
FMI 2.0 functions, cycles3.c for the FMI 3.0 ones, Model Exchange included where offered), run
1,000 instantiate/initialise/step/free cycles and 1,000 get/serialize/deserialize/restore/free
state cycles under valgrind memcheck, then dlclose: no invalid access and no byte left allocated."""
import pathlib
import re
import shutil
import subprocess
import zipfile

import pytest
from fmpy import read_model_description

# valgrind: not in ./test.sh --quick.
pytestmark = pytest.mark.slow

ROOT = pathlib.Path(__file__).resolve().parent.parent
CYCLES = 1000


def build(tmp_path_factory, source: str) -> str:
    gcc = shutil.which("gcc")
    assert gcc, "gcc is needed to build the C importer"
    exe = tmp_path_factory.mktemp("c") / source.removesuffix(".c")
    subprocess.run([gcc, "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-o", str(exe),
                    str(ROOT / "tests" / "c" / source), "-ldl"], check=True)
    return str(exe)


@pytest.fixture(scope="module")
def importers(tmp_path_factory) -> dict:
    return {"2.0": build(tmp_path_factory, "cycles.c"), "3.0": build(tmp_path_factory, "cycles3.c"),
            "ticks": build(tmp_path_factory, "ticks3.c")}


def memcheck(importer, arguments):
    """valgrind memcheck of one importer run: its stdout, after the checks that nothing leaked."""
    valgrind = shutil.which("valgrind")
    assert valgrind, "valgrind is needed (Debian package valgrind)"
    run = subprocess.run([valgrind, "--error-exitcode=99", "--leak-check=full", "--show-leak-kinds=all",
                          "--errors-for-leak-kinds=all", importer, *arguments],
                         capture_output=True, text=True, timeout=600)
    report = run.stderr
    assert run.returncode == 0, report[-4000:]
    assert f"{CYCLES} cycles" in run.stdout
    assert "ERROR SUMMARY: 0 errors" in report, report[-4000:]
    assert "in use at exit: 0 bytes in 0 blocks" in report, report[-4000:]
    allocs, frees = map(lambda s: int(s.replace(",", "")),
                        re.search(r"total heap usage: ([\d,]+) allocs, ([\d,]+) frees", report).groups())
    assert allocs == frees and allocs > 10 * CYCLES
    print(f"{pathlib.Path(arguments[0]).name}: {allocs} allocations, all freed")
    return run.stdout


@pytest.mark.parametrize("fmu", ["plant_fmu", "controller_fmu", "plant3_fmu", "controller3_fmu"])
def test_cycles_under_valgrind_leave_nothing_behind(fmu, importers, request, tmp_path):
    path = request.getfixturevalue(fmu)
    md = read_model_description(path)
    with zipfile.ZipFile(path) as z:
        z.extractall(tmp_path)
    identifier = md.coSimulation.modelIdentifier
    if md.fmiVersion == "3.0":
        # FMI 3.0: a native resource path; the number of states for the Model Exchange cycles.
        binary = tmp_path / "binaries" / "x86_64-linux" / f"{identifier}.so"
        arguments = [str(binary), md.guid, f"{tmp_path / 'resources'}/", str(CYCLES),
                     str(len(md.derivatives) if md.modelExchange else 0)]
    else:
        binary = tmp_path / "binaries" / "linux64" / f"{identifier}.so"
        arguments = [str(binary), md.guid, tmp_path.as_uri(), str(CYCLES)]
    memcheck(importers[md.fmiVersion], arguments)


def test_ticks_of_the_clocked_controller_under_valgrind_leave_nothing_behind(clocked3_fmu, importers, tmp_path):
    md = read_model_description(clocked3_fmu)
    with zipfile.ZipFile(clocked3_fmu) as z:
        z.extractall(tmp_path)
    identifier = md.modelExchange.modelIdentifier
    vr = {v.name: v.valueReference for v in md.modelVariables}
    binary = tmp_path / "binaries" / "x86_64-linux" / f"{identifier}.so"
    assert [vr[n] - vr["x"] for n in ("x", "y", "psi", "beta")] == [0, 1, 2, 3]
    out = memcheck(importers["ticks"], [str(binary), md.guid, f"{tmp_path / 'resources'}/", str(CYCLES),
                                        str(vr["sample"]), str(vr["x"]), str(vr["motor1_speed"])])
    assert f"{CYCLES} cycles, {2 * CYCLES // 10} error messages" in out
