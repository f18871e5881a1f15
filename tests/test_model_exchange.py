"""cosim running Model Exchange FMUs: the Reference FMUs against FMPy's CVode, our plant as ME
against its own exact Co-Simulation step, the closed loop with an ME plant, the interface choice
(SSP implementation, --interface) and FMUs that misbehave."""
import csv
import math
import pathlib
import re
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu
from made_fmus import build_fmu
from thirdparty_data import thirdparty

ROOT = pathlib.Path(__file__).resolve().parent.parent
HEAD = ('<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="T">'
        '<ssd:System name="T"><ssd:Elements>')


def reference(name, folder="reference-fmus"):
    """A Reference FMU: `reference-fmus` holds the FMI 2.0 ones, `reference-fmus-3` the FMI 3.0 ones."""
    return thirdparty(f"{folder}/{name}.fmu")


BOTH = pytest.mark.parametrize("folder", ["reference-fmus", "reference-fmus-3"])


def write_ssd(path, components, connections=""):
    """components: [(name, fmu, implementation or None, {var: (type, value)})]."""
    s = HEAD
    for name, fmu, implementation, starts in components:
        attr = f' implementation="{implementation}"' if implementation else ""
        s += f'<ssd:Component name="{name}" source="{fmu}"{attr}>'
        if starts:
            s += ('<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
                  '<ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>')
            for var, (ty, value) in starts.items():
                s += f'<ssv:Parameter name="{var}"><ssv:{ty} value="{value}"/></ssv:Parameter>'
            s += '</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>'
        s += '</ssd:Component>'
    s += f'</ssd:Elements><ssd:Connections>{connections}</ssd:Connections></ssd:System></ssd:SystemStructureDescription>'
    path.write_text(s)
    return path


def run(cosim, ssd, out, stop, step, *extra, check=True):
    p = subprocess.run([cosim, "-v", "run", str(ssd), "--stop", repr(stop), "--step", repr(step), "--out", str(out),
                        *extra], capture_output=True, text=True)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}


def simulated(system, stop, step, **settings):
    """The run's columns through the Python package (its numbers are `cosim run`'s bit for bit:
    test_python.py), as `columns` reads them from the CSV."""
    import sphere_cosim
    result = sphere_cosim.simulate(system, stop_time=stop, step_size=step, **settings)
    return {name: result[name].astype(float) for name in result.dtype.names}


def on_grid(result, times):
    """FMPy's rows at the output points (after an event at one, the row after it)."""
    picked = []
    for t in times:
        hits = np.nonzero(np.abs(result["time"] - t) < 1e-9)[0]
        assert len(hits), f"FMPy has no row at t = {t}"
        picked.append(result[hits[-1]])
    return picked


RTOL = 1e-8


@BOTH
@pytest.mark.parametrize("name,variables,stop", [
    ("Dahlquist", ["x"], 10.0),
    ("VanDerPol", ["x0", "x1"], 20.0),
    ("BouncingBall", ["h", "v"], 3.0),
])
def test_reference_fmus_agree_with_fmpy_cvode(cosim, tmp_path, name, variables, stop, folder):
    fmu = reference(name, folder)
    ssd = write_ssd(tmp_path / "s.ssd", [("m", fmu, "ModelExchange", {})])
    p = run(cosim, ssd, tmp_path / "out.csv", stop, 0.1, "--rtol", repr(RTOL))
    assert "m: Model Exchange, Dormand-Prince 5(4)" in p.stdout
    ours = columns(tmp_path / "out.csv")
    # CVode's global error on these is 10^2..10^3 times its rtol (measured: VanDerPol at rtol 1e-8
    # is 6e-6 off), ours about 25 times: the reference runs at a tolerance 1000 times tighter.
    theirs = simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode",
                          relative_tolerance=RTOL / 1000, stop_time=stop, output_interval=0.1, output=variables)
    rows = on_grid(theirs, ours["time"])
    for v in variables:
        expected = np.array([r[v] for r in rows])
        bound = 50 * RTOL * np.maximum(1.0, np.abs(expected))
        worst = np.max(np.abs(ours[f"m.{v}"] - expected) / bound)
        assert worst <= 1.0, f"{name}.{v}: {worst:.2f} of the bound 50 rtol"


def test_array_states_integrate_as_fmpy_cvode_does(cosim, tmp_path):
    """FMI 3.0 StateSpace as Model Exchange: its three states are one array (counted by the FMU),
    its output an array recorded per element; within 50 x rtol of CVode at rtol/1000."""
    fmu = reference("StateSpace", "reference-fmus-3")
    ssd = write_ssd(tmp_path / "s.ssd", [("m", fmu, "ModelExchange", {})])
    ours = simulated(ssd, 10.0, 1.0, relative_tolerance=RTOL)
    theirs = simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", relative_tolerance=RTOL / 1000,
                          stop_time=10.0, output_interval=1.0)
    rows = on_grid(theirs, ours["time"])
    for i in range(3):
        expected = np.array([r["y"][i] for r in rows])
        worst = np.max(np.abs(ours[f"m.y[{i + 1}]"] - expected) / (50 * RTOL * np.maximum(1.0, np.abs(expected))))
        assert worst <= 1.0, (i, worst)


@BOTH
def test_bouncing_ball_bounces_when_fmpy_and_the_closed_form_say(cosim, tmp_path, folder):
    ball = reference("BouncingBall", folder)
    ssd = write_ssd(tmp_path / "s.ssd", [("ball", ball, "ModelExchange", {})])
    p = run(cosim, ssd, tmp_path / "out.csv", 2.5, 0.1, "--rtol", "1e-8")
    ours = [float(t) for t in re.findall(r"ball: state event at t = (\S+)", p.stderr)]
    theirs = simulate_fmu(ball, fmi_type="ModelExchange", solver="CVode",
                          relative_tolerance=1e-10, stop_time=2.5, output_interval=0.1, record_events=True)
    times = theirs["time"]
    events = sorted({times[i] for i in range(1, len(times)) if times[i] == times[i - 1]})
    assert len(ours) == len(events) >= 8
    assert np.max(np.abs(np.array(ours) - np.array(events))) < 1e-6
    # Free fall from 1 m, then each flight 0.7 times as fast (g = 9.81).
    first = math.sqrt(2 / 9.81)
    assert abs(ours[0] - first) < 1e-9
    assert abs(ours[1] - (first + 2 * 0.7 * math.sqrt(2 * 9.81) / 9.81)) < 1e-8


@BOTH
def test_stair_steps_exactly_at_its_time_events(cosim, tmp_path, folder):
    stair = reference("Stair", folder)
    ssd = write_ssd(tmp_path / "s.ssd", [("s", stair, "ModelExchange", {})])
    ours = simulated(ssd, 10.0, 0.25)
    theirs = simulate_fmu(stair, fmi_type="ModelExchange", stop_time=10.0, output_interval=0.25)
    assert list(ours["s.counter"]) == [r["counter"] for r in on_grid(theirs, ours["time"])]
    # The counter steps at every whole second, exactly there.
    assert list(ours["s.counter"]) == [min(int(t) + 1, 10) for t in ours["time"]]


def plant_and_stair(tmp_path, implementation):
    """The plant's steer input from Stair's counter (1, 2, 3 ... each second), 0.65 - 0.2 counter
    rad/s: from beta0 = 0.9 the lean reaches the stop 1.2 at t = 2/3, is held while the drive
    pushes, leaves it when the drive reverses at t = 3 and falls to 0.7 by t = 5."""
    plant = ROOT / "target" / "fmu" / "SpherePlant.fmu"
    starts = {"beta0": ("Real", "0.9"), "psi0": ("Real", "0.3"), "motor1_speed": ("Real", "1.5")}
    link = ('<ssd:Connection startElement="stair" startConnector="counter" endElement="plant" endConnector="motor2_speed">'
            '<ssc:LinearTransformation xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" factor="-0.2" offset="0.65"/>'
            '</ssd:Connection>')
    return write_ssd(tmp_path / f"{implementation}.ssd",
                     [("stair", reference("Stair"), None, {}), ("plant", plant, implementation, starts)], link)


@pytest.mark.parametrize("solver", ["auto", "bdf"])
def test_the_plant_as_model_exchange_matches_its_exact_step(cosim, plant_fmu, tmp_path, solver):
    run(cosim, plant_and_stair(tmp_path, "CoSimulation"), tmp_path / "cs.csv", 5.0, 0.05)
    p = run(cosim, plant_and_stair(tmp_path, "ModelExchange"), tmp_path / "me.csv", 5.0, 0.05, "--rtol", "1e-8",
            "--solver", solver)
    # Dormand-Prince's global error is about 25 x rtol here; BDF's, restarted at every input change
    # of this non-stiff model, 20-150 x rtol (as CVODE's in FMPy: 100-1300 x rtol on VanDerPol).
    bound = 10 * 1e-8
    if solver == "bdf":
        # The plant gives its exact Jacobian (fmi2GetDirectionalDerivative).
        assert "plant: Model Exchange, BDF:" in p.stdout and "directional derivatives" in p.stdout, p.stdout
        bound = 1000 * 1e-8
    cs, me = columns(tmp_path / "cs.csv"), columns(tmp_path / "me.csv")
    for v in ["x", "y", "psi", "beta", "phi"]:
        scale = np.maximum(1.0, np.abs(cs[f"plant.{v}"]))
        assert np.max(np.abs(me[f"plant.{v}"] - cs[f"plant.{v}"]) / scale) < bound, v
    stops = [float(t) for t in re.findall(r"plant: state event at t = (\S+)", p.stderr)]
    assert len(stops) == 1 and abs(stops[0] - 2 / 3) < 1e-9, stops
    t, beta = me["time"], me["plant.beta"]
    held = (t >= 2 / 3) & (t <= 3.0)
    assert np.all(beta[held] == 1.2), "held at the stop without chattering"
    assert beta[np.argmin(abs(t - 3.05))] == pytest.approx(1.2 - 0.15 * 0.05, abs=1e-9), "left at t = 3"
    assert beta[-1] == pytest.approx(0.7, abs=1e-9)


@pytest.mark.parametrize("fmi", ["", "fmi3"])
def test_the_closed_loop_with_a_model_exchange_plant_equals_the_all_cs_loop(cosim, plant_fmu, plant3_fmu, tmp_path,
                                                                           fmi):
    ssp = ROOT / "target" / "fmu" / fmi / "SphereRobot.ssp"
    cs = simulated(ssp, 60.0, 0.01, relative_tolerance=1e-10)
    me = simulated(ssp, 60.0, 0.01, relative_tolerance=1e-10, interface={"plant": "me"})
    assert len(cs["time"]) == len(me["time"]) == 6001
    for v in ["plant.x", "plant.y"]:
        assert 0 < np.max(np.abs(cs[v] - me[v])) < 1e-7, v  # not 0: the solver's, not the exact step
    inspect = subprocess.run([cosim, "inspect", str(ssp), "--interface", "plant=me"], capture_output=True,
                             text=True, check=True).stdout
    assert "plant: SpherePlant (SpherePlant.fmu), --interface ModelExchange, runs as ModelExchange" in inspect
    assert "controller: SphereController (SphereController.fmu), implementation any, runs as CoSimulation" in inspect


def test_the_interface_follows_the_ssp_implementation_and_the_command_line(cosim, controller_fmu, tmp_path):
    vdp = reference("VanDerPol")
    me = write_ssd(tmp_path / "me.ssd", [("m", vdp, "ModelExchange", {})])
    run_me = run(cosim, me, tmp_path / "me.csv", 20.0, 0.1)
    run_cs = run(cosim, me, tmp_path / "cs.csv", 20.0, 0.1, "--interface", "m=cs")
    assert "Model Exchange" in run_me.stdout and "Model Exchange" not in run_cs.stdout
    # The CS side is the FMU's own fixed-step Euler: visibly different from the integrated ME result.
    assert np.max(np.abs(columns(tmp_path / "me.csv")["m.x0"] - columns(tmp_path / "cs.csv")["m.x0"])) > 0.05
    any_ssd = write_ssd(tmp_path / "any.ssd", [("m", vdp, None, {})])
    assert "Model Exchange" not in run(cosim, any_ssd, tmp_path / "any.csv", 1.0, 0.1).stdout
    assert "Model Exchange" in run(cosim, any_ssd, tmp_path / "any.csv", 1.0, 0.1, "--interface", "m=me").stdout
    ctrl = write_ssd(tmp_path / "c.ssd", [("c", controller_fmu, "ModelExchange", {})])
    p = run(cosim, ctrl, tmp_path / "c.csv", 1.0, 0.1, check=False)
    assert p.returncode == 1 and "has no <ModelExchange> element: it offers CoSimulation only" in p.stderr
    p = run(cosim, any_ssd, tmp_path / "x.csv", 1.0, 0.1, "--interface", "nobody=me", check=False)
    assert p.returncode == 1 and "unknown instance `nobody`" in p.stderr
    p = run(cosim, any_ssd, tmp_path / "x.csv", 1.0, 0.1, "--interface", "m=both", check=False)
    assert p.returncode == 2 and "not an interface" in p.stderr


BAD_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="BadME" guid="{bad}" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="BadME"/>
  <ModelVariables>
    <ScalarVariable name="fault" valueReference="0" causality="parameter" variability="fixed"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="2"><Real derivative="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2"/></Outputs>
    <Derivatives><Unknown index="3" dependencies="2"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>"""


@pytest.fixture(scope="module")
def bad_me_fmu(tmp_path_factory):
    return str(build_fmu("bad_me.c", BAD_XML, tmp_path_factory.mktemp("bad"), "BadME", fmi_version="2.0"))


@pytest.mark.parametrize("fault,message", [
    (1, r"bad \(BadME\): fmi2GetDerivatives at t = 0\.5\S* returned der\(x\) = NaN: the derivatives must be finite"),
    (2, r"bad \(BadME\): fmi2NewDiscreteStates at t = 0\.693147\d*: the event iteration did not settle in 100 rounds"),
    (3, r"bad \(BadME\): fmi2CompletedIntegratorStep at t = 0\.5\d* failed: fmi2Error"),
])
def test_a_bad_model_exchange_fmu_stops_the_run_naming_the_fmu_the_time_and_the_call(cosim, bad_me_fmu, tmp_path,
                                                                                       fault, message):
    ssd = write_ssd(tmp_path / "s.ssd", [("bad", bad_me_fmu, "ModelExchange", {"fault": ("Integer", str(fault))})])
    p = run(cosim, ssd, tmp_path / "out.csv", 2.0, 0.5, check=False)
    assert p.returncode == 1, p.stderr
    assert re.search(message, p.stderr), p.stderr
    assert "panicked" not in p.stderr
    # It behaves without the fault: x = exp(-t), the indicator crossed at ln 2.
    ssd = write_ssd(tmp_path / "ok.ssd", [("bad", bad_me_fmu, "ModelExchange", {})])
    ok = run(cosim, ssd, tmp_path / "ok.csv", 2.0, 0.5, "--rtol", "1e-10")
    assert re.search(r"bad: state event at t = 0\.69314718", ok.stderr)
    assert columns(tmp_path / "ok.csv")["bad.x"][-1] == pytest.approx(math.exp(-2.0), rel=1e-5)


def test_a_step_event_asked_by_fmi2_completed_integrator_step_runs_the_event_iteration(cosim, bad_me_fmu, tmp_path):
    # Fault 4: at its first completed step from t = 1 on it asks for an event and doubles x there, so
    # x = 2 exp(-t) afterwards, wherever the step ended.
    ssd = write_ssd(tmp_path / "s.ssd", [("bad", bad_me_fmu, "ModelExchange", {"fault": ("Integer", "4")})])
    p = subprocess.run([cosim, "-vv", "run", str(ssd), "--stop", "2", "--step", "0.5", "--rtol", "1e-10",
                        "--out", str(tmp_path / "out.csv")], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert re.search(r"bad: step event at t = 1\b", p.stderr), p.stderr
    x = columns(tmp_path / "out.csv")["bad.x"]
    assert x[1] == pytest.approx(math.exp(-0.5), rel=1e-8)
    assert x[2] == pytest.approx(2 * math.exp(-1.0), rel=1e-8), "the event at t = 1 is in the row of t = 1"
    assert x[-1] == pytest.approx(2 * math.exp(-2.0), rel=1e-8)


def test_the_absolute_tolerance_is_honoured(cosim, tmp_path):
    ssd = write_ssd(tmp_path / "s.ssd", [("m", reference("Dahlquist"), "ModelExchange", {})])
    errors = []
    for atol in ["1e-3", "1e-10"]:
        p = run(cosim, ssd, tmp_path / "out.csv", 10.0, 1.0, "--rtol", "1e-10", "--atol", atol)
        steps = int(re.search(r"(\d+) steps \(", p.stdout).group(1))
        out = columns(tmp_path / "out.csv")
        errors.append((steps, np.max(np.abs(out["m.x"] - np.exp(-out["time"])))))
    (loose_steps, loose), (tight_steps, tight) = errors
    assert loose_steps < tight_steps and tight < 1e-9 < loose, errors
    p = run(cosim, ssd, tmp_path / "out.csv", 1.0, 0.5, "--atol=0", check=False)
    assert p.returncode == 2 and "not a positive number" in p.stderr
