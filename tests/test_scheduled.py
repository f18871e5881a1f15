"""FMI 3.0 Scheduled Execution through cosim: the Reference FMU Clocks (v0.0.41; the one public
Scheduled Execution FMU) against an FMPy FMU3ScheduledExecution loop that makes the calls the
standard describes: at each tick, the model partitions due in priority order
(fmi3ActivateModelPartition), after each the output clock (fmi3GetClock) and the countdown clock's
interval (fmi3GetIntervalDecimal: a changed interval of 0 runs its partition at once). The
FMU's own schedule: inClock1 every second from 0, inClock2 triggered, inClock3 a countdown whose
interval inClock1's partition sets at t = 4, outClock ticking when the total of ticks is a multiple
of 5. cosim triggers inClock2 from another FMU's output clock (tests/c/relay.c), and Clocks's
outClock triggers a relay's input clock."""
import csv
import math
import subprocess
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.fmi3 import FMU3ScheduledExecution, fmi3Float64, fmi3IntervalChanged, fmi3IntervalQualifier, \
    fmi3ValueReference
from test_clock_links import RELAY_XML
from made_fmus import build_fmu
from test_model_exchange import write_ssd
from thirdparty_data import thirdparty

COUNTS = ["inClock1Ticks", "inClock2Ticks", "inClock3Ticks", "totalInClockTicks", "result2", "output3"]


@pytest.fixture(scope="module")
def clocks_fmu():
    return thirdparty("reference-fmus-3/Clocks.fmu")


@pytest.fixture(scope="module")
def relay_fmu(tmp_path_factory):
    return str(build_fmu("relay.c", RELAY_XML, tmp_path_factory.mktemp("relay"), "Relay"))


def fmpy_loop(fmu, tmp_path, stop=10, clock2=()):
    """Rows (t, counts...) at t = 0, 1, ..., stop, and the times outClock ticked; inClock2 ticks at
    the times in `clock2`."""
    md = read_model_description(fmu)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path / "fmpy")
    s = FMU3ScheduledExecution(guid=md.guid, unzipDirectory=str(tmp_path / "fmpy"),
                               modelIdentifier=md.scheduledExecution.modelIdentifier, instanceName="Clocks")
    s.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    rows, out_ticks = [], []
    countdown = (fmi3ValueReference * 1)(vr["inClock3"])
    for k in range(stop + 1):
        t = float(k)
        partitions = [vr["inClock1"]] + ([vr["inClock2"]] if t in clock2 else [])
        while partitions:
            s.activateModelPartition(partitions.pop(0), t)
            if s.getClock([vr["outClock"]])[0]:
                out_ticks.append(t)
            interval, qualifier = (fmi3Float64 * 1)(), (fmi3IntervalQualifier * 1)()
            s.getIntervalDecimal(countdown, interval, qualifier)
            if qualifier[0] == fmi3IntervalChanged and interval[0] == 0.0:
                partitions.append(vr["inClock3"])
        rows.append((t, *s.getInt32([vr[n] for n in COUNTS])))
    s.terminate()
    s.freeInstance()
    return rows, out_ticks


def table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(x) for x in r] for r in rows[1:]]


def run(cosim, model, out, *extra):
    p = subprocess.run([cosim, "-vv", "run", str(model), "--out", str(out), *extra], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout + p.stderr


def test_cosim_runs_the_clocks_fmu_as_an_fmpy_scheduled_execution_loop_bit_for_bit(cosim, clocks_fmu, tmp_path):
    """`cosim run Clocks.fmu` (its default experiment: 10 s, step 1 s) runs the partitions at the
    ticks, inClock3's once at t = 4 after inClock1's; every count equals the FMPy loop's."""
    out = tmp_path / "clocks.csv"
    log = run(cosim, clocks_fmu, out)
    header, rows = table(out)
    expected, out_ticks = fmpy_loop(clocks_fmu, tmp_path)
    assert header[1:] == COUNTS
    assert [tuple(r) for r in rows] == [tuple(float(x) for x in e) for e in expected]
    assert rows[4][COUNTS.index("inClock3Ticks") + 1] == 1 and rows[3][COUNTS.index("inClock3Ticks") + 1] == 0
    assert "model partition of clock 1003 at t = 4" in log
    assert out_ticks  # the loop saw the output clock tick (cosim reads it the same way)


@pytest.mark.parametrize("step", ["0.3", "2.5"])
def test_ticks_between_communication_points_run_there_and_values_hold(cosim, clocks_fmu, tmp_path, step):
    """At other steps the partitions still run at whole seconds: each row holds the counts of the
    last tick at or before it."""
    out = tmp_path / "clocks.csv"
    run(cosim, clocks_fmu, out, "--step", step)
    _, rows = table(out)
    expected, _ = fmpy_loop(clocks_fmu, tmp_path)
    assert len(rows) == math.ceil(10 / float(step) - 1e-9) + 1 and rows[-1][0] == 10.0
    for row in rows:
        last = expected[int(row[0] + 1e-9)]
        assert tuple(row[1:]) == tuple(float(x) for x in last[1:]), row[0]


def test_an_output_clock_of_another_fmu_triggers_inclock2_and_outclock_triggers_a_relay(cosim, clocks_fmu,
                                                                                       relay_fmu, tmp_path):
    """A relay ticking every second (Co-Simulation with Event Mode) triggers Clocks's inClock2 at
    1, 2, ..., 10: its partition runs after inClock1's (priority 1 after 0), as in the FMPy loop with
    inClock2 at those times. Clocks's outClock triggers relay b, which counts its ticks at the
    times the loop saw outClock tick."""
    connections = (
        '<ssd:Connection startElement="a" startConnector="out" endElement="clocks" endConnector="inClock2"/>'
        '<ssd:Connection startElement="clocks" startConnector="outClock" endElement="b" endConnector="in"/>')
    ssd = write_ssd(tmp_path / "se.ssd", [("a", relay_fmu, "CoSimulation", {"period": ("Real", 1.0)}),
                                          ("clocks", clocks_fmu, "ScheduledExecution", {}),
                                          ("b", relay_fmu, "ModelExchange", {})],
                    connections)
    out = tmp_path / "se.csv"
    log = run(cosim, ssd, out, "--stop", "10", "--step", "1")
    header, rows = table(out)
    expected, out_ticks = fmpy_loop(clocks_fmu, tmp_path, clock2={float(k) for k in range(1, 11)})
    for row, want in zip(rows, expected):
        assert [row[header.index(f"clocks.{n}")] for n in COUNTS] == [float(x) for x in want[1:]], row[0]
        assert row[header.index("b.count")] == len([x for x in out_ticks if x <= row[0]]), row[0]
        assert row[header.index("b.received_at")] == max([x for x in out_ticks if x <= row[0]], default=0.0)
    assert expected[-1][COUNTS.index("inClock2Ticks") + 1] == 10
    assert "clock tick a.out -> clocks.inClock2" in log and "clock tick clocks.outClock -> b.in" in log


def test_inspect_names_the_interface_and_other_interfaces_are_refused_by_name(cosim, clocks_fmu, relay_fmu,
                                                                             tmp_path):
    p = subprocess.run([cosim, "inspect", clocks_fmu], capture_output=True, text=True, check=True)
    assert p.stdout.startswith("Clocks (Clocks), FMI 3.0 Scheduled Execution\n")
    assert "- inClock3 (input clock, countdown): clocks totalInClockTicks, output3" in p.stdout
    p = subprocess.run([cosim, "run", clocks_fmu, "--interface", "cs", "--out", str(tmp_path / "x.csv")],
                       capture_output=True, text=True)
    assert p.returncode == 1 and "has no <CoSimulation> element: it offers ScheduledExecution only" in p.stderr, \
        p.stderr
    p = subprocess.run([cosim, "run", relay_fmu, "--interface", "se", "--out", str(tmp_path / "x.csv")],
                       capture_output=True, text=True)
    assert p.returncode == 1 and "has no <ScheduledExecution> element" in p.stderr, p.stderr
