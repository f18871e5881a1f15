"""FMI 3.0 Co-Simulation with Event Mode: cosim instantiates an FMU that has it with eventModeUsed
and earlyReturnAllowed (`--event-mode`, or on its own where the FMU has clocks), lets fmi3DoStep
stop at each of the FMU's events, handles the event there (fmi3EnterEventMode, the discrete-state
update until it settles, fmi3EnterStepMode) and steps on to the communication point. Checked
against an FMPy FMU3Slave loop making those calls, and against the same FMU run without Event
Mode (the FMU handling its events itself)."""
import csv
import subprocess

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

from made_fmus import build_fmu
from test_thirdparty import grid
from thirdparty_data import thirdparty


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def settle(slave):
    """The event iteration: the update until it asks for no other round; whether to terminate."""
    for _ in range(100):
        again, terminate, *_ = slave.updateDiscreteStates()
        if terminate:
            return True
        if not again:
            return False
    raise AssertionError("the event iteration did not settle")


def fmpy_event_mode_loop(fmu, tmp_path, stop, h, columns):
    """An FMPy FMU3Slave in Event Mode with early return, making cosim's calls: the initial event
    iteration, then per communication step fmi3DoStep until the point is reached, each event
    handled where the FMU stopped. Returns the rows cosim records, and the events seen."""
    md = read_model_description(fmu)
    variables = {v.name: v for v in md.modelVariables}
    slave = FMU3Slave(guid=md.instantiationToken, unzipDirectory=extract(fmu, unzipdir=str(tmp_path / "fmpy")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=md.modelName)
    slave.instantiate(eventModeUsed=True, earlyReturnAllowed=True)
    tolerance = md.defaultExperiment.tolerance if md.defaultExperiment else None
    slave.enterInitializationMode(tolerance=float(tolerance) if tolerance else None, startTime=0.0, stopTime=stop)
    slave.exitInitializationMode()
    assert not settle(slave)
    slave.enterStepMode()

    def row(t):
        values = []
        for name in columns:
            v = variables[name]
            get = getattr(slave, "getInt64" if v.type == "Enumeration" else f"get{v.type}")
            values.append(float(get([v.valueReference])[0]))
        return [t] + values

    times, steps = grid(stop, h)
    rows, events = [row(times[0])], []
    for k, (t, step) in enumerate(zip(times, steps)):
        now, end = t, t + step
        while True:
            event, terminate, early, last = slave.doStep(now, end - now)
            reached = last if early else end
            # cosim takes a stop within a rounding error of an end as that end.
            for edge in (end, now):
                if abs(reached - edge) <= 1e-12 * max(abs(reached), abs(edge), 1.0):
                    reached = edge
                    break
            if terminate:
                break
            if event:
                events.append(reached)
                slave.enterEventMode()
                # A terminating event ends the run after this point, as terminateSimulation from
                # fmi3DoStep does.
                terminate = settle(slave)
                if terminate:
                    break
                slave.enterStepMode()
            if reached >= end:
                break
            now = reached
        rows.append(row(times[k + 1]))
        if terminate:
            break
    slave.terminate()
    slave.freeInstance()
    return rows, events


def run(cosim, fmu, out, stop, h, *extra):
    p = subprocess.run([cosim, "-vv", "run", fmu, "--stop", repr(stop), "--step", repr(h), "--out", str(out),
                        *extra], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    header, rows = read_csv(out)
    return header, [[float(x) for x in r] for r in rows], p.stderr


@pytest.mark.parametrize("name,stop,h", [("BouncingBall", 3.0, 0.1), ("BouncingBall", 3.0, 0.25),
                                          ("Stair", 12.0, 0.5), ("Stair", 12.0, 0.3)])
def test_event_mode_equals_an_fmpy_loop_in_event_mode(cosim, tmp_path, name, stop, h):
    """Bit for bit with the FMPy loop at every point, and every event the FMU returned early for
    handled by cosim at the time the FMU stopped (its debug log lists them)."""
    fmu = thirdparty(f"reference-fmus-3/{name}.fmu")
    header, ours, log = run(cosim, fmu, tmp_path / "ours.csv", stop, h, "--event-mode")
    theirs, events = fmpy_event_mode_loop(fmu, tmp_path, stop, h, header[1:])
    assert events, "the FMU never asked for event handling: nothing was tested"
    assert ours == theirs
    handled = [float(line.rsplit("t = ", 1)[1]) for line in log.splitlines() if ": event at t = " in line]
    assert handled == events


@pytest.mark.parametrize("name,stop,h", [("BouncingBall", 3.0, 0.1), ("Stair", 12.0, 0.5)])
def test_event_mode_gives_the_numbers_the_fmu_gives_handling_its_events_itself(cosim, tmp_path, name, stop, h):
    """The Reference FMUs do in Event Mode what they do inside fmi3DoStep without it: the same
    numbers either way, and by default (no --event-mode) no event is handled by cosim."""
    fmu = thirdparty(f"reference-fmus-3/{name}.fmu")
    header, with_events, _ = run(cosim, fmu, tmp_path / "e.csv", stop, h, "--event-mode")
    header2, without, log = run(cosim, fmu, tmp_path / "n.csv", stop, h)
    assert header == header2 and with_events == without
    assert ": event at t = " not in log


def test_event_mode_asked_of_an_fmu_without_it_is_warned_and_the_fmu_runs_as_it_can(cosim, tmp_path):
    """Dahlquist has no Event Mode in Co-Simulation: --event-mode says so by name and the FMU runs
    as FMPy runs it, with the numbers of a run without the flag."""
    fmu = thirdparty("reference-fmus-3/Dahlquist.fmu")
    p = subprocess.run([cosim, "run", fmu, "--stop", "2", "--step", "0.1", "--out", str(tmp_path / "a.csv"),
                        "--event-mode"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "Event Mode asked for, but the FMU has none in Co-Simulation" in p.stderr
    inspect = subprocess.run([cosim, "inspect", fmu], capture_output=True, text=True, check=True).stdout
    assert "FMI 3.0 Co-Simulation: hasEventMode=false" in inspect
    inspect = subprocess.run([cosim, "inspect", thirdparty("reference-fmus-3/BouncingBall.fmu")],
                             capture_output=True, text=True, check=True).stdout
    assert "FMI 3.0 Co-Simulation: hasEventMode=true" in inspect
    subprocess.run([cosim, "-q", "run", fmu, "--stop", "2", "--step", "0.1", "--out", str(tmp_path / "b.csv")],
                   check=True)
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()


BELL_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Bell" instantiationToken="{bell}">
  <CoSimulation modelIdentifier="Bell" canHandleVariableCommunicationStepSize="true" hasEventMode="true"
                mightReturnEarlyFromDoStep="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="period" valueReference="1" causality="parameter" variability="fixed" start="0.35"/>
    <Int32 name="rings" valueReference="2" causality="output" variability="discrete"/>
    <Float64 name="last_ring" valueReference="3" causality="output" variability="discrete"/>
    <Int32 name="fault" valueReference="4" causality="parameter" variability="fixed" start="0"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="2"/><Output valueReference="3"/></ModelStructure>
</fmiModelDescription>"""


@pytest.fixture(scope="module")
def bell_fmu(tmp_path_factory):
    """tests/c/bell.c: rings every 0.35 s, returning early from fmi3DoStep at each ring."""
    return str(build_fmu("bell.c", BELL_XML, tmp_path_factory.mktemp("bell"), "Bell"))


@pytest.mark.parametrize("step", [0.1, 0.5, 1.0, 0.7])
@pytest.mark.parametrize("event_mode", [True, False])
def test_each_early_return_is_handled_where_the_fmu_stopped(cosim, bell_fmu, tmp_path, step, event_mode):
    """Every ring at k x 0.35 s is counted at its own time whatever the communication step, one or
    several rings inside a step or one on its end: cosim enters Event Mode at the
    lastSuccessfulTime the FMU stopped at, and steps on from there (the FMU refuses a step from
    elsewhere, or with a ring left unhandled). Without Event Mode the FMU rings by itself, with
    the same numbers."""
    extra = ["--event-mode"] if event_mode else []
    header, rows, log = run(cosim, bell_fmu, tmp_path / "bell.csv", 3.5, step, *extra)
    rings, last = header.index("rings"), header.index("last_ring")
    for r in rows:
        k = sum(1 for j in range(1, 20) if j * 0.35 <= r[0] + 1e-12)
        # A ring within a rounding error of a communication point is rung there.
        assert r[rings] == k and r[last] == pytest.approx(k * 0.35, abs=1e-12), r
    handled = [float(line.rsplit("t = ", 1)[1]) for line in log.splitlines() if ": event at t = " in line]
    assert handled == pytest.approx([k * 0.35 for k in range(1, 11)] if event_mode else [], abs=1e-12)


@pytest.mark.parametrize("fault,message", [
    (1, "Bell (Bell): fmi3DoStep from t = 0.30000000000000004 to 0.4 returned early with lastSuccessfulTime = 1.4, "
        "outside the step"),
    (2, "Bell (Bell): fmi3DoStep returned early at t = 0.30000000000000004 100 times in a row without advancing"),
])
def test_an_early_return_out_of_place_stops_the_run_naming_the_fmu(cosim, bell_fmu, tmp_path, fault, message):
    """A lastSuccessfulTime past the step's end, or early returns that never advance, end the run
    with the FMU and the time named, the rows so far kept."""
    out = tmp_path / "bell.csv"
    p = subprocess.run([cosim, "run", bell_fmu, "--stop", "2", "--step", "0.1", "--out", str(out), "--event-mode",
                        "--set", f"fault={fault}"], capture_output=True, text=True)
    assert p.returncode == 1 and message in p.stderr, p.stderr
    header, rows = read_csv(out)
    assert float(rows[-1][0]) == pytest.approx(0.3)
