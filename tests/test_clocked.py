"""SphereControllerClocked.fmu (target/fmu/fmi3) from outside, with FMPy 0.3.32's FMU3Model: it
validates, its clock's interval is the parameter sample_period, and a sampled-data loop that ticks
the clock (the plant a Co-Simulation FMU stepping from tick to tick) takes the samples of the FMI 2.0
loop bit for bit, at the default period and at another one. A Co-Simulation importer and an access
outside a tick are refused with the reason."""
import pathlib
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import (FMU3Model, FMU3Slave, fmi3Float64, fmi3IntervalChanged, fmi3IntervalQualifier,
                       fmi3IntervalUnchanged, fmi3LogMessageCallback, fmi3ValueReference)
from fmpy.validation import validate_fmu
from made_fmus import build_fmu, with_description
from thirdparty_data import thirdparty
from sphere import MEASURED, MOTORS, SCENARIOS, as_ssp2, coupled_loop, open_slave, set_start, swapped_ssp


class Log:
    def __init__(self):
        self.lines = []
        self.callback = fmi3LogMessageCallback(
            lambda _env, status, category, message: self.lines.append(message.decode()))


def model(fmu, directory, name="ctrl", log=None):
    md = read_model_description(fmu)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(directory / name)
    m = FMU3Model(guid=md.guid, unzipDirectory=str(directory / name),
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName=name)
    m.instantiate(logMessage=log.callback if log else None)
    return m, md, {v.name: v.valueReference for v in md.modelVariables}


def interval(m, clock):
    vrs = (fmi3ValueReference * 1)(clock)
    t, q = (fmi3Float64 * 1)(), (fmi3IntervalQualifier * 1)()
    m.getIntervalDecimal(vrs, t, q)
    return t[0], q[0]


def clocked_loop(plant_fmu, clocked3_fmu, tmp_path, name, sample_period=None):
    """The paper's zero-delay loop with the controller's samples taken at the ticks of its clock:
    at each tick, in Event Mode, activate the clock, give it the plant's state, read the commands,
    commit the sample; the plant steps to the next tick. The interval comes from the FMU. Rows as
    coupled_loop's. The ticks are at the times the FMI 2.0 controller's instance reaches (t + h
    from the previous communication point), so that both take their samples at the same times."""
    spec = SCENARIOS[name]
    plant, pvr = open_slave(plant_fmu, tmp_path, "SpherePlant", f"plant-{name}")
    ctrl, _, cvr = model(clocked3_fmu, tmp_path, f"clocked-{name}")
    set_start(plant, plant_fmu, spec["plant"])
    for key, value in dict(spec["controller"], noise_sigma=0.0, noise_seed=1).items():
        (ctrl.setInt32 if key == "trajectory" or key == "noise_seed" else ctrl.setFloat64)(
            [cvr[key]], [value])
    if sample_period is not None:
        ctrl.setFloat64([cvr["sample_period"]], [sample_period])
    plant.setupExperiment(startTime=0.0)
    plant.enterInitializationMode()
    plant.exitInitializationMode()
    ctrl.enterInitializationMode(startTime=0.0)
    h, qualifier = interval(ctrl, cvr["sample"])
    assert qualifier == fmi3IntervalChanged
    ctrl.exitInitializationMode()  # into Event Mode: the first tick is at the start time
    assert interval(ctrl, cvr["sample"]) == (h, fmi3IntervalUnchanged)
    n = round(spec["stop"] / h)
    rows, tick = [], 0.0
    for k in range(n + 1):
        t = k * h
        if k > 0:
            ctrl.setTime(tick)
            ctrl.enterEventMode()
        q = plant.getReal([pvr[v] for v in MEASURED])
        ctrl.setClock([cvr["sample"]], [True])
        ctrl.setFloat64([cvr[v] for v in MEASURED], q)
        u = ctrl.getFloat64([cvr[v] for v in MOTORS])
        rows.append((t, ctrl.getFloat64([cvr["position_error"]])[0], *u))
        need_update, terminate, *_ = ctrl.updateDiscreteStates()
        assert not need_update and not terminate
        ctrl.enterContinuousTimeMode()
        if k == n:
            break
        plant.setReal([pvr[v] for v in MOTORS], u)
        plant.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        tick = t + h
    ctrl.terminate()
    ctrl.freeInstance()
    plant.terminate()
    plant.freeInstance()
    return rows


def test_validates_and_declares_its_clock(clocked3_fmu):
    assert validate_fmu(clocked3_fmu) == []
    md = read_model_description(clocked3_fmu, validate=True)
    assert md.fmiVersion == "3.0" and md.coSimulation is None
    assert md.modelExchange.modelIdentifier == "SphereControllerClocked"
    names = {v.name: v for v in md.modelVariables}
    clock = names["sample"]
    assert (clock.type, clock.causality, clock.intervalVariability) == ("Clock", "input", "fixed")
    for v in md.modelVariables:
        if v.causality in ("input", "output") and v.type != "Clock":
            assert v.variability == "discrete" and [c.name for c in v.clocks] == ["sample"], v.name
    assert names["sample_period"].causality == "parameter" and names["sample_period"].start == "0.01"
    page = zipfile.ZipFile(clocked3_fmu).read("documentation/index.html").decode()
    assert "FMI 3.0 Model Exchange, instantiation token" in page and "Which FMU for which importer" in page


@pytest.mark.parametrize("name", ["line", "circle"])
def test_the_clocked_loop_takes_the_fmi2_loops_samples_bit_for_bit(plant_fmu, controller_fmu, clocked3_fmu,
                                                                    tmp_path, name):
    fmi2 = coupled_loop(plant_fmu, controller_fmu, tmp_path / "fmi2", name)
    clocked = clocked_loop(plant_fmu, clocked3_fmu, tmp_path / "clocked", name)
    assert len(clocked) == len(fmi2) > 10000
    assert clocked == fmi2


def test_the_sample_period_is_the_parameter(plant_fmu, controller_fmu, clocked3_fmu, tmp_path):
    fmi2 = coupled_loop(plant_fmu, controller_fmu, tmp_path / "fmi2", "line", h=0.02)
    clocked = clocked_loop(plant_fmu, clocked3_fmu, tmp_path / "clocked", "line", sample_period=0.02)
    assert len(clocked) == len(fmi2) == 6001
    assert clocked == fmi2


def test_co_simulation_is_refused_with_a_reason(clocked3_fmu, tmp_path):
    md = read_model_description(clocked3_fmu)
    with zipfile.ZipFile(clocked3_fmu) as z:
        z.extractall(tmp_path / "cs")
    log = Log()
    s = FMU3Slave(guid=md.guid, unzipDirectory=str(tmp_path / "cs"), modelIdentifier="SphereControllerClocked",
                  instanceName="cs")
    with pytest.raises(Exception):
        s.instantiate(logMessage=log.callback)
    assert any("Model Exchange FMU only" in line and "clocked by `sample`" in line for line in log.lines), log.lines


def test_a_clocked_output_outside_a_tick_is_refused_and_the_instance_goes_on(clocked3_fmu, tmp_path):
    log = Log()
    m, _, vr = model(clocked3_fmu, tmp_path, log=log)
    m.enterInitializationMode(startTime=0.0)
    m.exitInitializationMode()
    with pytest.raises(FMICallException):
        m.getFloat64([vr["motor1_speed"]])
    assert "clocked by `sample`" in log.lines[-1]
    with pytest.raises(FMICallException):
        m.setFloat64([vr["sample_period"]], [0.05])
    assert "sample_period" in log.lines[-1]
    m.setClock([vr["sample"]], [True])
    m.setFloat64([vr[v] for v in MEASURED], [2.5, 0.0, 3.4, 0.0])
    assert all(abs(u) < 10 for u in m.getFloat64([vr[v] for v in MOTORS]))
    m.updateDiscreteStates()
    m.enterContinuousTimeMode()
    m.terminate()
    m.freeInstance()


def test_the_interval_and_shift_are_read_in_initialization_mode(clocked3_fmu, tmp_path):
    m, md, vr = model(clocked3_fmu, tmp_path)
    m.enterInitializationMode(startTime=0.0)
    assert interval(m, vr["sample"]) == (0.01, fmi3IntervalChanged)
    shifts = (fmi3Float64 * 1)(9.0)
    m.getShiftDecimal((fmi3ValueReference * 1)(vr["sample"]), shifts)
    assert shifts[0] == 0.0
    m.exitInitializationMode()
    m.terminate()
    m.freeInstance()


def csv_rows(path):
    import csv
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], {round(float(r[0]), 9): [float(v) for v in r[1:]] for r in rows[1:]}


def with_clock_connector(text):
    """SSP 2.0 with the controller's clock declared as a connector (`ssc:Clock`)."""
    marker = '<ssd:Component name="controller"'
    head, tail = text.split(marker)
    tail = tail.replace("<ssd:Connectors>", '<ssd:Connectors>\n<ssd:Connector name="sample" kind="input"><ssc:Clock/>'
                        '</ssd:Connector>', 1)
    return as_ssp2(head + marker + tail)


@pytest.mark.parametrize("plant,step,period,ssp2", [("cs", 0.1, 0.01, False), ("me", 0.1, 0.01, False),
                                                    ("cs", 0.025, 0.01, False), ("cs", 0.1, 0.02, True),
                                                    ("me", 0.005, 0.01, True)])
def test_cosim_ticks_the_clock_at_any_communication_step(cosim, plant_fmu, plant3_fmu, clocked3_fmu, tmp_path,
                                                         plant, step, period, ssp2):
    """cosim activates the clocked controller's clock at its ticks (each one an exchange point of
    the whole system, between communication points too): the FMI 3.0 plant (Co-Simulation, or Model
    Exchange at rtol 1e-10) with the clocked controller at a communication step of 0.1 s (or 0.025,
    or 0.005) equals the FMI 2.0 loop stepped at the sample period, within 1e-7 m at every
    communication point; between ticks the commands hold their last sample. Also as SSP 2.0 with
    the clock declared as an `ssc:Clock` connector."""
    import subprocess
    fmi3 = pathlib.Path(plant3_fmu).parent / "SphereRobot.ssp"
    clocked = swapped_ssp(fmi3, {"resources/SphereController.fmu": clocked3_fmu}, tmp_path / "clocked.ssp",
                          ssd=with_clock_connector if ssp2 else None)
    out = tmp_path / "clocked.csv"
    p = subprocess.run([cosim, "run", str(clocked), "--stop", "30", "--step", repr(step), "--out", str(out),
                        "--interface", f"plant={plant}", "--rtol", "1e-10",
                        "--set", f"controller.sample_period={period}"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    reference = tmp_path / "fmi2.csv"
    subprocess.run([cosim, "-q", "run", str(pathlib.Path(plant_fmu).parent / "SphereRobot.ssp"), "--stop", "30",
                    "--step", repr(period), "--out", str(reference)], check=True, capture_output=True)
    header, ours = csv_rows(out)
    theirs_header, theirs = csv_rows(reference)
    assert header == theirs_header and len(ours) == round(30 / step) + 1
    common = [t for t in ours if t in theirs]
    assert len(common) >= 301, len(common)
    for column in ("plant.x", "plant.y", "controller.motor1_speed", "controller.motor2_speed"):
        i = header.index(column) - 1
        worst = max(abs(ours[t][i] - theirs[t][i]) for t in common)
        assert worst < 1e-7, (column, worst)
    if step < period:
        # Between ticks the commands hold: equal at the two points inside one sample.
        i = header.index("controller.motor1_speed") - 1
        assert ours[round(10 * period + step, 9)][i] == ours[round(10 * period, 9)][i]


def test_a_clocked_variable_of_a_co_simulation_run_is_refused_by_name(cosim, tmp_path):
    """FMI 3.0 Co-Simulation without Event Mode cannot activate clocks: its clocked variables are
    not exchanged (not recorded by default), and naming one says why. The Reference FMU
    Feedthrough with one of its outputs declared clocked and its Event Mode taken away stands in
    for such an FMU."""
    import subprocess
    fmu = with_description(thirdparty("reference-fmus-3/Feedthrough.fmu"), tmp_path / "Feedthrough.fmu",
                           lambda xml: xml.replace(
                               '<Float64 name="time"',
                               '<Clock name="tick" valueReference="100" causality="input" '
                               'intervalVariability="constant" intervalDecimal="0.5"/>\n<Float64 name="time"').replace(
                               'name="Float64_discrete_output" valueReference="10" causality="output" '
                               'variability="discrete"',
                               'name="Float64_discrete_output" valueReference="10" causality="output" '
                               'variability="discrete" clocks="100"').replace('hasEventMode="true"',
                                                                              'hasEventMode="false"'))
    p = subprocess.run([cosim, "inspect", str(fmu)], capture_output=True, text=True, check=True)
    assert "- tick (input clock, periodic, interval 0.5 s, shift 0 s): clocks Float64_discrete_output" in p.stdout
    out = tmp_path / "o.csv"
    p = subprocess.run([cosim, "run", str(fmu), "--out", str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "Float64_discrete_output" not in out.read_text().splitlines()[0]
    assert "Float64_discrete_output (clocked; the FMU has no Event Mode in Co-Simulation" in p.stderr
    p = subprocess.run([cosim, "run", str(fmu), "--record", "Float64_discrete_output", "--out", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 1
    assert "`Feedthrough.Float64_discrete_output` (Feedthrough) is clocked; the FMU has no Event Mode" in p.stderr


TICKER_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Ticker" instantiationToken="{ticker}">
  <ModelExchange modelIdentifier="Ticker"/>
  <CoSimulation modelIdentifier="Ticker" canHandleVariableCommunicationStepSize="true" hasEventMode="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Clock name="every" valueReference="1" causality="input" intervalVariability="constant" intervalDecimal="0.3"
           shiftDecimal="0.1"/>
    <Clock name="tunable" valueReference="2" causality="input" intervalVariability="tunable"/>
    <Clock name="countdown" valueReference="3" causality="input" intervalVariability="countdown"/>
    <Float64 name="period" valueReference="10" causality="parameter" variability="fixed" start="0.25"/>
    <Int32 name="count_every" valueReference="21" causality="output" variability="discrete" clocks="1"/>
    <Int32 name="count_tunable" valueReference="22" causality="output" variability="discrete" clocks="2"/>
    <Int32 name="count_countdown" valueReference="23" causality="output" variability="discrete" clocks="3"/>
    <Float64 name="stamp_every" valueReference="31" causality="output" variability="discrete" clocks="1"/>
    <Float64 name="stamp_tunable" valueReference="32" causality="output" variability="discrete" clocks="2"/>
    <Float64 name="stamp_countdown" valueReference="33" causality="output" variability="discrete" clocks="3"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="21" dependencies=""/><Output valueReference="22" dependencies=""/>
    <Output valueReference="23" dependencies=""/><Output valueReference="31" dependencies=""/>
    <Output valueReference="32" dependencies=""/><Output valueReference="33" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>"""


@pytest.fixture(scope="module")
def ticker_fmu(tmp_path_factory):
    """tests/c/ticker.c: constant, tunable and countdown input clocks, each counting its ticks;
    Model Exchange, and Co-Simulation with Event Mode."""
    return str(build_fmu("ticker.c", TICKER_XML, tmp_path_factory.mktemp("ticker"), "Ticker"))


def ticker_ticks(stop, period=0.25):
    """When the ticker's clocks tick, as the FMI 3.0 rules for each kind say."""
    every = [0.1 + k * 0.3 for k in range(100) if 0.1 + k * 0.3 <= stop + 1e-9]
    tunable = [k * period for k in range(3)]
    tunable += [2 * period + k * period / 2 for k in range(1, 100) if 2 * period + k * period / 2 <= stop + 1e-9]
    countdown, t, k = [], 0.1, 1
    while t <= stop + 1e-9:
        countdown.append(t)
        k += 1
        t += k / 10
    return {"every": every, "tunable": tunable, "countdown": countdown}


@pytest.mark.parametrize("interface", ["me", "cs"])
@pytest.mark.parametrize("step", [0.5, 0.05, 0.7])
def test_constant_tunable_and_countdown_clocks_tick_when_their_kinds_say(cosim, ticker_fmu, tmp_path, step,
                                                                         interface):
    """Each clock is activated at its own ticks, whatever the communication step: a constant one
    at shift + k * interval from the description; a tunable one at the interval the FMU gives in
    Initialization Mode and, after the FMU changes it at a tick, at the new interval from there; a
    countdown one when the FMU says at each tick. Between ticks the clocked outputs hold. The same
    in Model Exchange and in Co-Simulation, which cosim runs in Event Mode because of the clocks
    (the FMU refuses Event Mode calls otherwise, and a step that does not start where the last
    one ended)."""
    import subprocess
    out = tmp_path / "ticks.csv"
    p = subprocess.run([cosim, "run", ticker_fmu, "--stop", "2", "--step", repr(step), "--out", str(out),
                        "--interface", interface], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    header, rows = csv_rows(out)
    ticks = ticker_ticks(2.0)
    assert ticks["countdown"][:4] == pytest.approx([0.1, 0.3, 0.6, 1.0])
    for name, times in ticks.items():
        count, stamp = header.index(f"count_{name}") - 1, header.index(f"stamp_{name}") - 1
        for t, row in rows.items():
            done = [x for x in times if x <= t + 1e-12]
            assert row[count] == len(done), (name, t)
            assert row[stamp] == pytest.approx(done[-1] if done else 0.0, abs=1e-12), (name, t)
    assert len(rows) == round(2 / step) + 1 or step == 0.7
