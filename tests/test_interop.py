"""Third-party tools on our FMUs and SphereRobot.ssp, checked against our master (cosim)."""
import csv
import pathlib
import shutil
import subprocess
import sys
import zipfile

import pytest

from sphere import SCENARIOS

# libcosim and the container FMU: not in ./test.sh --quick.
pytestmark = pytest.mark.slow

CONNECTIONS = [("plant", v, "controller", v) for v in ("x", "y", "psi", "beta")] + \
              [("controller", v, "plant", v) for v in ("motor1_speed", "motor2_speed")]
COMPARED = ["plant.x", "plant.y", "plant.psi", "controller.motor1_speed", "controller.motor2_speed",
            "controller.position_error"]


def cosim_columns(cosim, system, stop, out, *extra):
    subprocess.run([cosim, "-q", "run", str(system), "--stop", str(stop), "--out", str(out),
                    "--record", ",".join(COMPARED), *extra], check=True, capture_output=True)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def scenario_sets(name):
    return [a for inst in ("plant", "controller") for var, value in SCENARIOS[name][inst].items()
            for a in ("--set", f"{inst}.{var}={value!r}")]


# ---- libcosim -------------------------------------------------------------------------------

def libcosim_run(execution, stop, h=0.01):
    """Values of COMPARED at every whole second, sampled after libcosim reached that time."""
    from libcosimpy.CosimObserver import CosimObserver
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    refs = {name: {v.name.decode(): v.reference for v in execution.slave_variables(i)} for name, i in index.items()}
    samples = []
    for second in range(1, int(stop) + 1):
        assert execution.simulate_until(target_time=second * 1_000_000_000)
        row = []
        for column in COMPARED:
            instance, var = column.split(".")
            row.append(observer.last_real_values(index[instance], [refs[instance][var]])[0])
        samples.append((second, row))
    return samples


def assert_same_as_jacobi(samples, ours, h=0.01):
    worst = 0.0
    for second, row in samples:
        k = round(second / h)
        assert ours["time"][k] == pytest.approx(second)
        worst = max(worst, max(abs(a - ours[c][k]) for a, c in zip(row, COMPARED)))
    print("max |libcosim - cosim --jacobi|", worst)
    assert worst <= 1e-9


@pytest.fixture(scope="module")
def quiet_libcosim():
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    # libcosim logs every FMI call by default.
    log_output_level(CosimLogLevel.WARNING)


def test_libcosim_runs_our_ssp_like_our_jacobi_mode(cosim, plant_fmu, quiet_libcosim, tmp_path):
    from libcosimpy.CosimExecution import CosimExecution
    ssp = pathlib.Path(plant_fmu).parent / "SphereRobot.ssp"
    execution = CosimExecution.from_ssp_file(ssp_path=str(ssp), step_size=10_000_000)
    samples = libcosim_run(execution, 300)
    ours = cosim_columns(cosim, ssp, 300, tmp_path / "j.csv", "--jacobi")
    assert_same_as_jacobi(samples, ours)
    # libcosim steps in parallel (one step of delay): still on the circle's claim.
    assert max(r[5] for s, r in samples if s >= 150) < 0.03


def test_libcosim_system_built_through_its_api(cosim, plant_fmu, controller_fmu, quiet_libcosim, tmp_path):
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimSlave import CosimLocalSlave
    execution = CosimExecution.from_step_size(step_size=10_000_000)
    index, refs = {}, {}
    for name, path in (("plant", plant_fmu), ("controller", controller_fmu)):
        index[name] = execution.add_local_slave(CosimLocalSlave(fmu_path=path, instance_name=name))
        refs[name] = {v.name: (v.valueReference, v.type) for v in read_model_description(path).modelVariables}
    for instance in ("plant", "controller"):
        for var, value in SCENARIOS["line"][instance].items():
            vr, kind = refs[instance][var]
            if kind == "Integer":
                execution.integer_initial_value(index[instance], vr, int(value))
            else:
                execution.real_initial_value(index[instance], vr, float(value))
    for a, av, b, bv in CONNECTIONS:
        execution.connect_real_variables(index[a], refs[a][av][0], index[b], refs[b][bv][0])
    samples = libcosim_run(execution, 120)
    ours = cosim_columns(cosim, pathlib.Path(plant_fmu).parent / "SphereRobot.ssp", 120, tmp_path / "l.csv",
                         "--jacobi", *scenario_sets("line"))
    assert_same_as_jacobi(samples, ours)


# ---- FMU Manipulation Toolbox ---------------------------------------------------------------

def toolbox(name):
    return str(pathlib.Path(sys.executable).parent / name)


@pytest.mark.parametrize("fmu", ["plant_fmu", "controller_fmu"])
def test_fmutool_check_is_clean(fmu, request):
    result = subprocess.run([toolbox("fmutool"), "-input", request.getfixturevalue(fmu), "-check"],
                            capture_output=True, text=True)
    log = result.stdout + result.stderr
    assert result.returncode == 0, log
    assert "No semantic error" in log and "compliant with FMI-2.0" in log, log
    assert "ERROR" not in log and "WARNING" not in log, log


def test_fmucontainer_of_both_fmus_matches_our_master(cosim, plant_fmu, controller_fmu, tmp_path):
    # fmucontainer reads the SSP's structure but not its ParameterBindings (the container starts
    # from the FMUs' defaults), so the comparison run has no start values either.
    work = tmp_path / "container"
    work.mkdir()
    shutil.copy(pathlib.Path(plant_fmu).parent / "SphereRobot.ssp", work / "SphereRobot.ssp")
    result = subprocess.run([toolbox("fmucontainer"), "-container", "SphereRobot.ssp:0.01", "-fmu-directory", str(work)],
                            cwd=work, capture_output=True, text=True)
    assert (work / "SphereRobot.fmu").exists(), result.stdout + result.stderr
    # fmucontainer 2.0's binary segfaults in its own fmi2Instantiate when the process has already loaded
    # and freed many other FMU libraries (after the earlier tests of this suite; never on its own), so
    # the container is simulated in a fresh process, as a tool would load it.
    script = ("import json, sys\nfrom fmpy import simulate_fmu\n"
              "r = simulate_fmu(sys.argv[1], stop_time=60, step_size=0.01, output_interval=0.01,\n"
              "                 output=['sphereplant.x', 'sphereplant.y', 'spherecontroller.motor1_speed'])\n"
              "print(json.dumps([list(map(float, row)) for row in r]))\n")
    done = subprocess.run([sys.executable, "-c", script, str(work / "SphereRobot.fmu")], capture_output=True,
                          text=True, check=True)
    import json
    rows = [dict(zip(["time", "sphereplant.x", "sphereplant.y", "spherecontroller.motor1_speed"], r))
            for r in json.loads(done.stdout.strip().splitlines()[-1])]
    bare = tmp_path / "bare.ssd"
    bare.write_text(
        '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'version="1.0" name="B"><ssd:System name="B"><ssd:Elements>'
        f'<ssd:Component name="plant" source="{plant_fmu}"/><ssd:Component name="controller" source="{controller_fmu}"/>'
        '</ssd:Elements><ssd:Connections>' + "".join(
            f'<ssd:Connection startElement="{a}" startConnector="{av}" endElement="{b}" endConnector="{bv}"/>'
            for a, av, b, bv in CONNECTIONS) + '</ssd:Connections></ssd:System></ssd:SystemStructureDescription>')
    ours = cosim_columns(cosim, bare, 60, tmp_path / "b.csv", "--jacobi")
    assert len(rows) == len(ours["time"])
    worst = max(max(abs(r["sphereplant.x"] - ours["plant.x"][k]), abs(r["sphereplant.y"] - ours["plant.y"][k]),
                    abs(r["spherecontroller.motor1_speed"] - ours["controller.motor1_speed"][k]))
                for k, r in enumerate(rows))
    print("max |container - cosim --jacobi|", worst)
    assert worst <= 1e-9


# ---- Schemas --------------------------------------------------------------------------------

def test_ssd_validates_against_the_ssp_schema(plant_fmu):
    from lxml import etree
    import fmpy
    schema_dir = pathlib.Path(fmpy.__file__).parent / "ssp" / "schema"
    schema = etree.XMLSchema(etree.parse(str(schema_dir / "SystemStructureDescription.xsd")))
    with zipfile.ZipFile(pathlib.Path(plant_fmu).parent / "SphereRobot.ssp") as z:
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
        assert sorted(z.namelist()) == ["SystemStructure.ssd", "resources/SphereController.fmu",
                                        "resources/SpherePlant.fmu"]
    assert schema.validate(ssd), schema.error_log
    assert b"Enumeration" not in etree.tostring(ssd)
