"""The newcomer's first commands: one FMU run alone (`cosim run MODEL.fmu`, as `fmpy simulate`),
the tolerance each Co-Simulation FMU gets, files of the wrong kind, and model descriptions that
break FMI 2.0's rules (warnings, --strict errors, refusals where no reading is sound)."""
import csv
import pathlib
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from made_fmus import build_library, pack
from thirdparty_data import thirdparty

ROOT = pathlib.Path(__file__).resolve().parent.parent

TOLERANT_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Tolerant" guid="{{tolerant}}" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Tolerant" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"{tolerance}/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="tolerance" valueReference="1" causality="output"><Real/></ScalarVariable>{extra}
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/><Unknown index="2"/></Outputs></ModelStructure>
</fmiModelDescription>"""


@pytest.fixture(scope="module")
def tolerant_library(tmp_path_factory):
    """tests/c/tolerant.c built once: an FMU whose result depends on the tolerance it gets."""
    return build_library("tolerant.c", tmp_path_factory.mktemp("tolerant"), "Tolerant")


def tolerant_fmu(library, folder, tolerance=None, extra=""):
    xml = TOLERANT_XML.format(tolerance=f' tolerance="{tolerance}"' if tolerance else "", extra=extra)
    return pack(library, xml, folder, "Tolerant", fmi_version="2.0")


def cosim_run(cosim, *args, check=True):
    p = subprocess.run([cosim, "run", *map(str, args)], capture_output=True, text=True)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def test_the_model_tolerance_reaches_a_co_simulation_fmu_and_rtol_overrides_it(cosim, tolerant_library, tmp_path):
    fmu = tolerant_fmu(tolerant_library, tmp_path, tolerance="1e-3")
    p = cosim_run(cosim, fmu, "--out", tmp_path / "a.csv")
    assert "Tolerant: relative tolerance 0.001 (its DefaultExperiment)" in p.stdout, p.stdout
    header, a = read(tmp_path / "a.csv")
    assert header == ["time", "x", "tolerance"]
    assert np.all(a[:, 2] == 1e-3)
    # FMPy passes the model's tolerance too: the same numbers.
    theirs = simulate_fmu(str(fmu), fmi_type="CoSimulation")
    assert np.array_equal(theirs["time"], a[:, 0])
    assert np.array_equal(theirs["x"], a[:, 1])
    assert abs(a[-1, 1] - np.exp(-1.0)) < 1e-3

    p = cosim_run(cosim, fmu, "--out", tmp_path / "b.csv", "--rtol", "0.02")
    assert "Tolerant: relative tolerance 0.02 (--rtol)" in p.stdout, p.stdout
    _, b = read(tmp_path / "b.csv")
    assert np.all(b[:, 2] == 0.02)
    assert abs(b[-1, 1] - a[-1, 1]) > 1e-4, "the result depends on the tolerance"

    (tmp_path / "none").mkdir()
    plain = tolerant_fmu(tolerant_library, tmp_path / "none")
    p = cosim_run(cosim, plain, "--out", tmp_path / "c.csv")
    assert "Tolerant: no tolerance (none declared; toleranceDefined = false: the FMU keeps its own)" in p.stdout
    _, c = read(tmp_path / "c.csv")
    assert np.all(c[:, 2] == 0.0)
    assert c[-1, 1] == pytest.approx(0.9 ** 10, rel=1e-12)


def test_one_fmu_runs_alone_as_fmpy_simulate_runs_it(cosim, tmp_path):
    ball = thirdparty("reference-fmus/BouncingBall.fmu")
    p = cosim_run(cosim, ball, "--out", tmp_path / "ball.csv")
    header, ours = read(tmp_path / "ball.csv")
    theirs = simulate_fmu(ball, fmi_type="CoSimulation")
    # Start, stop and step from the DefaultExperiment (3 s, 0.01 s), every output, bare names.
    assert header == ["time"] + list(theirs.dtype.names[1:]), (header, theirs.dtype.names)
    assert ours[-1, 0] == 3.0 and len(ours) == 301
    for i, name in enumerate(header):
        assert np.array_equal(ours[:, i], theirs[name]), name
    assert "BouncingBall: no tolerance" in p.stdout

    # --set and --record by the bare names; --interface without an instance.
    cosim_run(cosim, ball, "--out", tmp_path / "e.csv", "--set", "e=0.5", "--record", "h,v,e", "--stop", "1")
    header, e = read(tmp_path / "e.csv")
    assert header == ["time", "h", "v", "e"]
    assert np.all(e[:, 3] == 0.5) and e[-1, 0] == 1.0
    theirs = simulate_fmu(ball, fmi_type="CoSimulation", stop_time=1.0, start_values={"e": 0.5})
    assert np.array_equal(e[:, 1], theirs["h"])
    p = cosim_run(cosim, ball, "--out", tmp_path / "me.csv", "--interface", "me", "--stop", "1")
    assert "BouncingBall: Model Exchange" in p.stdout, p.stdout

    # VanDerPol says 20 s in steps of 0.01: FMPy doubles the interval to stay within 1000 steps.
    vdp = thirdparty("reference-fmus/VanDerPol.fmu")
    cosim_run(cosim, vdp, "--out", tmp_path / "vdp.csv")
    _, v = read(tmp_path / "vdp.csv")
    theirs = simulate_fmu(vdp, fmi_type="CoSimulation")
    assert len(v) == len(theirs) == 1001
    assert np.array_equal(v[:, 1], theirs["x0"])


def test_cosim_inspect_shows_one_fmu_with_its_default_experiment(cosim, tolerant_library, tmp_path):
    fmu = tolerant_fmu(tolerant_library, tmp_path, tolerance="1e-3")
    p = subprocess.run([cosim, "inspect", str(fmu)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "default experiment: start 0, stop 1, step 0.1, tolerance 0.001" in p.stdout, p.stdout


def test_a_file_of_the_wrong_kind_is_named_for_what_it_is(cosim, plant_fmu, tmp_path):
    def refused(args, message):
        p = subprocess.run([cosim, *map(str, args)], capture_output=True, text=True)
        assert p.returncode == 1, p.stderr
        assert message in p.stderr, p.stderr
        assert "panicked" not in p.stderr and "internal error" not in p.stderr

    empty_zip = tmp_path / "model.fmu"
    with zipfile.ZipFile(empty_zip, "w") as z:
        z.writestr("readme.txt", "no model here")
    refused(["run", empty_zip], "is a zip archive with neither modelDescription.xml (an FMU) nor "
                                "SystemStructure.ssd (an SSP archive) at its root")
    blob = tmp_path / "system.ssd"
    blob.write_bytes(bytes(range(256)))
    refused(["run", blob], "is binary data, neither XML nor a zip archive")
    refused(["inspect", blob], "is binary data, neither XML nor a zip archive")
    # An FMU where a system is expected, and a system where an FMU is expected.
    cases = tmp_path / "cases.csv"
    cases.write_text("case,scenario\na,line\n")
    refused(["sweep", cases, "--out", tmp_path / "r.csv", "--ssp", plant_fmu],
            "is an FMU (a zip archive with modelDescription.xml), not a system: expected an SSP archive")
    inner = tmp_path / "inner.ssd"
    inner.write_text('<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
                     'version="1.0" name="i"><ssd:System name="i"/></ssd:SystemStructureDescription>')
    outer = tmp_path / "outer.ssd"
    outer.write_text('<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
                     'version="1.0" name="o"><ssd:System name="o"><ssd:Elements>'
                     '<ssd:Component name="c" source="inner.ssd"/></ssd:Elements></ssd:System>'
                     '</ssd:SystemStructureDescription>')
    refused(["run", outer, "--stop", "1"],
            "component c: " + str(inner) + " is an SSD file (XML, <ssd:SystemStructureDescription>), not an FMU")
    md = tmp_path / "modelDescription.xml"
    md.write_text('<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"/>')
    refused(["run", md], "is a bare model description")


BROKEN_PARAMETER = ('\n    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="constant">'
                    '<Real start="1"/></ScalarVariable>')
BROKEN_INTEGER = ('\n    <ScalarVariable name="n" valueReference="3" causality="local" variability="continuous">'
                  '<Integer start="0" /></ScalarVariable>')
BROKEN_INPUT = ('\n    <ScalarVariable name="u" valueReference="4" causality="input" variability="fixed">'
                '<Real start="0"/></ScalarVariable>')


def test_fmi2_rule_violations_warn_fail_under_strict_and_refuse_without_a_sound_reading(
        cosim, tolerant_library, tmp_path):
    fmu = tolerant_fmu(tolerant_library, tmp_path, extra=BROKEN_PARAMETER + BROKEN_INTEGER)
    p = cosim_run(cosim, fmu, "--out", tmp_path / "w.csv")
    assert ('Tolerant (' + str(fmu) + '): variable `k`: causality="parameter" with variability="constant" '
            'is not allowed') in p.stderr, p.stderr
    assert "variable `n`: Integer variables are never continuous (FMI 2.0, 2.2.7); read as discrete" in p.stderr
    _, rows = read(tmp_path / "w.csv")
    assert rows[-1, 1] == pytest.approx(0.9 ** 10, rel=1e-12), "the FMU ran"
    # A constant cannot be set, however it is declared.
    p = cosim_run(cosim, fmu, "--set", "k=2", check=False)
    assert p.returncode == 1 and "start value Tolerant.k" in p.stderr and "constant" in p.stderr, p.stderr

    p = cosim_run(cosim, fmu, "--strict", check=False)
    assert p.returncode == 1, p.stderr
    assert 'variable `k`: causality="parameter" with variability="constant" is not allowed' in p.stderr
    assert "(--strict)" in p.stderr

    (tmp_path / "input").mkdir()
    refused = tolerant_fmu(tolerant_library, tmp_path / "input", extra=BROKEN_INPUT)
    p = cosim_run(cosim, refused, check=False)
    assert p.returncode == 1, p.stderr
    assert "cannot be read soundly" in p.stderr
    assert 'variable `u`: causality="input" with variability="fixed" is not allowed' in p.stderr
    p = subprocess.run([cosim, "inspect", str(fmu)], capture_output=True, text=True)
    assert "warning (FMI 2.0 rule): variable `k`" in p.stdout, p.stdout
