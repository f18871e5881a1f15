"""Stiff Model Exchange FMUs: BDF, and `auto` moving to it, give the right numbers where the explicit
method cannot. The Reference FMU Roberts (Robertson's kinetics) at its own tolerance against FMPy's
CVODE at rtol 1e-10; a stiff linear system of our own (tests/c/stiff.c, eigenvalues -1 and -1e6)
against its exact solution at every output point, with each solver, the Jacobian from directional
derivatives and from finite differences."""
import csv
import math
import re
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu
from made_fmus import build_fmu
from thirdparty_data import thirdparty

ROBERTS_TIMES = [40.0, 4000.0, 4e5, 1e8]


def last_row(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return dict(zip(rows[0], map(float, rows[-1])))


def rows(path):
    with open(path, newline="") as f:
        table = list(csv.reader(f))
    return {name: np.array([float(r[i]) for r in table[1:]]) for i, name in enumerate(table[0])}


@pytest.fixture(scope="module")
def roberts():
    return thirdparty("reference-fmus-3/Roberts.fmu")


@pytest.fixture(scope="module")
def roberts_reference(roberts):
    """FMPy's CVODE at rtol 1e-10: y1, y2, y3 at each time. (FMPy allows CVODE 500 steps per
    output interval, too few at this tolerance: the test allows it as many as it takes.)"""
    import fmpy.sundials
    original = fmpy.sundials.CVodeSolver

    class Patient(original):
        def __init__(self, *args, **kwargs):
            kwargs["maxNumSteps"] = 10_000_000
            super().__init__(*args, **kwargs)

    fmpy.sundials.CVodeSolver = Patient
    try:
        found = {}
        for stop in ROBERTS_TIMES:
            r = simulate_fmu(roberts, fmi_type="ModelExchange", stop_time=stop, relative_tolerance=1e-10,
                             output=["y1", "y2", "y3"])
            found[stop] = {v: r[v][-1] for v in ("y1", "y2", "y3")}
        return found
    finally:
        fmpy.sundials.CVodeSolver = original


@pytest.mark.parametrize("solver", ["auto", "bdf"])
def test_roberts_at_its_own_tolerance_is_as_close_as_cvode_gets(cosim, roberts, roberts_reference, solver,
                                                                  tmp_path):
    for stop in ROBERTS_TIMES:
        out = tmp_path / f"{stop:g}.csv"
        p = subprocess.run([cosim, "run", roberts, "--interface", "me", "--stop", repr(stop), "--out", str(out),
                            "--solver", solver], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        ours = last_row(out)
        for v, exact in roberts_reference[stop].items():
            assert abs(ours[v] - exact) <= 2.5e-3 * abs(exact), f"{v} at t = {stop:g}: {ours[v]} against {exact}"
        steps = int(re.search(r"Roberts: Model Exchange, BDF[^:]*: (\d+) steps", p.stdout).group(1))
        # A few thousand steps to 1e8 s (Dormand-Prince needs millions to 4,000 s).
        assert steps < 5_000, p.stdout
        if solver == "auto":
            assert p.stderr.count("stiff at t =") == 1, p.stderr
            assert "BDF (from Dormand-Prince 5(4), stiff at t =" in p.stdout, p.stdout


STIFF_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Stiff" guid="{stiff}" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="Stiff" providesDirectionalDerivative="DIRECTIONAL"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="lambda1" valueReference="0" causality="parameter" variability="fixed"><Real start="-1"/></ScalarVariable>
    <ScalarVariable name="lambda2" valueReference="1" causality="parameter" variability="fixed"><Real start="-1e6"/></ScalarVariable>
    <ScalarVariable name="x1" valueReference="2" causality="output" initial="exact"><Real start="2"/></ScalarVariable>
    <ScalarVariable name="x2" valueReference="3" causality="output" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(x1)" valueReference="4"><Real derivative="3"/></ScalarVariable>
    <ScalarVariable name="der(x2)" valueReference="5"><Real derivative="4"/></ScalarVariable>
    <ScalarVariable name="calls" valueReference="6" causality="output" variability="discrete"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="3" dependencies=""/><Unknown index="4" dependencies=""/><Unknown index="7" dependencies=""/></Outputs>
    <Derivatives><Unknown index="5" dependencies="3 4"/><Unknown index="6" dependencies="3 4"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>"""


@pytest.fixture(scope="module", params=["true", "false"], ids=["directional", "differences"])
def stiff_fmu(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp("stiff")
    return str(build_fmu("stiff.c", STIFF_XML.replace("DIRECTIONAL", request.param), folder, "Stiff",
                         fmi_version="2.0")), request.param == "true"


def exact(t):
    slow, fast = np.exp(-t), np.exp(-1e6 * t)
    return slow + fast, slow - fast


@pytest.mark.parametrize("solver", ["dopri5", "bdf", "auto"])
def test_a_stiff_linear_system_is_within_its_tolerance_at_every_output_point(cosim, stiff_fmu, solver, tmp_path):
    fmu, directional = stiff_fmu
    # Dormand-Prince is held at h < 3.3e-6 by the fast mode: a shorter run keeps it cheap.
    stop = 0.2 if solver == "dopri5" else 1.0
    out = tmp_path / "stiff.csv"
    p = subprocess.run([cosim, "run", fmu, "--stop", repr(stop), "--step", "0.01", "--rtol", "1e-6",
                        "--solver", solver, "--out", str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    r = rows(out)
    x1, x2 = exact(r["time"])
    for ours, theirs in ((r["x1"], x1), (r["x2"], x2)):
        # The tolerance: rtol |x| + atol (atol = rtol x nominal 1), a few times over for the
        # global error.
        assert np.all(np.abs(ours - theirs) <= 10 * (1e-6 * np.abs(theirs) + 1e-6)), \
            np.max(np.abs(ours - theirs))
    report = re.search(r"Stiff: Model Exchange, (.*)", p.stdout).group(1)
    steps = int(re.search(r": (\d+) steps", report).group(1))
    if solver == "dopri5":
        assert steps > 50_000, report
        assert "its solver took" in p.stdout and "try --solver bdf" in p.stdout, p.stdout
    else:
        assert report.startswith("BDF"), report
        assert steps < 1_000, report
        assert ("directional derivatives" if directional else "finite differences") in report, report
        assert "its solver took" not in p.stdout
    assert (p.stderr.count("stiff at t =") == 1) == (solver == "auto"), p.stderr


def two_instances(path, fmu, a_method="bdf"):
    """Components a (its solver asked for by cosim's SSP annotation) and b (none asked for)."""
    annotation = ('<ssd:Annotations><ssc:Annotation type="org.sphere-fmu.cosim">'
                  f'<cosim:Solver xmlns:cosim="urn:sphere-fmu:cosim" method="{a_method}"/></ssc:Annotation></ssd:Annotations>')
    path.write_text(
        '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="T">'
        '<ssd:System name="T"><ssd:Elements>'
        f'<ssd:Component name="a" source="{fmu}">{annotation}</ssd:Component><ssd:Component name="b" source="{fmu}"/>'
        '</ssd:Elements></ssd:System></ssd:SystemStructureDescription>')
    return path


def test_the_solver_is_chosen_per_run_per_instance_and_in_the_system(cosim, stiff_fmu, tmp_path):
    fmu, _ = stiff_fmu
    ssd = two_instances(tmp_path / "two.ssd", fmu)

    def methods(*solver):
        p = subprocess.run([cosim, "run", str(ssd), "--stop", "0.05", "--step", "0.01", "--rtol", "1e-6", *solver],
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        return [re.search(rf"{i}: Model Exchange, (BDF|Dormand-Prince 5\(4\))", p.stdout).group(1) for i in "ab"]

    # The system's annotation beats the run's default; a per-instance choice beats both.
    assert methods("--solver", "dopri5") == ["BDF", "Dormand-Prince 5(4)"]
    assert methods("--solver", "dopri5", "--solver", "a=dopri5") == ["Dormand-Prince 5(4)"] * 2
    assert methods("--solver", "b=bdf") == ["BDF", "BDF"]
    base = [cosim, "run", str(ssd), "--stop", "0.05", "--step", "0.01"]
    p = subprocess.run(base + ["--solver", "nobody=bdf"], capture_output=True, text=True)
    assert p.returncode == 1 and "--solver" in p.stderr and "unknown instance `nobody`" in p.stderr, p.stderr
    p = subprocess.run(base + ["--solver", "radau"], capture_output=True, text=True)
    assert p.returncode == 2 and "`radau` is not a solver" in p.stderr, p.stderr
    bad = two_instances(tmp_path / "bad.ssd", fmu, "radau")
    p = subprocess.run([cosim, "run", str(bad), "--stop", "0.05", "--step", "0.01"], capture_output=True, text=True)
    assert p.returncode == 1 and 'component a: annotation org.sphere-fmu.cosim: <Solver method="radau">' in p.stderr, \
        p.stderr


def test_a_non_stiff_model_stays_explicit_under_auto(cosim, tmp_path):
    vdp = thirdparty("reference-fmus/VanDerPol.fmu")
    p = subprocess.run([cosim, "run", vdp, "--interface", "me", "--stop", "20", "--out", str(tmp_path / "v.csv")],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "VanDerPol: Model Exchange, Dormand-Prince 5(4):" in p.stdout and "stiff" not in p.stderr, p.stdout
    assert math.isfinite(last_row(tmp_path / "v.csv")["x0"])
