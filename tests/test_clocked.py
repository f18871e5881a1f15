"""SphereControllerClocked.fmu (target/fmu/fmi3) from outside, with FMPy 0.3.32's FMU3Model: it
validates, its clock's interval is the parameter sample_period, and a sampled-data loop that ticks
the clock (the plant a Co-Simulation FMU stepping from tick to tick) takes the samples of the FMI 2.0
loop bit for bit, at the default period and at another one. A Co-Simulation importer and an access
outside a tick are refused with the reason."""
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import (FMU3Model, FMU3Slave, fmi3Float64, fmi3IntervalChanged, fmi3IntervalQualifier,
                       fmi3IntervalUnchanged, fmi3LogMessageCallback, fmi3ValueReference)
from fmpy.validation import validate_fmu
from sphere import MEASURED, MOTORS, SCENARIOS, coupled_loop, open_slave, set_start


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
