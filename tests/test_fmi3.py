"""The FMI 3.0 FMUs (target/fmu/fmi3) from outside, with FMPy 0.3.32: they validate, the closed loop
through FMU3Slave in cosim's order equals the FMI 2.0 loop bit for bit, FMU state survives
serialization, directional and adjoint derivatives agree with finite differences, and a careless
importer gets an error with a reason, never a crash. (The plant as Model Exchange under CVode against
its exact step: test_plant.py, for both versions.)"""
import pathlib
import zipfile

import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model, FMU3Slave, fmi3LogMessageCallback
from fmpy.validation import validate_fmu
from sphere import as_ssp2, coupled_loop, swapped_ssp

STATES = ["x", "y", "psi", "beta", "phi"]
INPUTS = ["motor1_speed", "motor2_speed", "slip_vx", "slip_vy"]


def unzipped(fmu, directory):
    with zipfile.ZipFile(fmu) as z:
        z.extractall(directory)
    return str(directory)


class Log:
    """An fmi3LogMessageCallback that keeps (status, category, message)."""

    def __init__(self):
        self.lines = []
        self.callback = fmi3LogMessageCallback(
            lambda _env, status, category, message: self.lines.append(
                (status, category.decode(), message.decode())))

    def text(self):
        return "\n".join(m for _, _, m in self.lines)


def slave(fmu, tmp_path, name="s", log=None, **instantiate):
    md = read_model_description(fmu)
    s = FMU3Slave(guid=md.guid, unzipDirectory=unzipped(fmu, tmp_path / name),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate(logMessage=log.callback if log else None, **instantiate)
    return s, {v.name: v.valueReference for v in md.modelVariables}


@pytest.mark.parametrize("model", ["SpherePlant", "SphereController"])
def test_validates_against_the_schema_and_fmpys_rules(model, plant3_fmu, controller3_fmu):
    fmu = plant3_fmu if model == "SpherePlant" else controller3_fmu
    assert validate_fmu(fmu) == []
    md = read_model_description(fmu, validate=True)
    assert md.fmiVersion == "3.0" and md.coSimulation.modelIdentifier == model
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    names = {v.name: v for v in md.modelVariables}
    assert names["time"].causality == "independent"
    if model == "SpherePlant":
        assert md.modelExchange is not None
        assert [e.variable.name for e in md.eventIndicators] == ["eventIndicator0", "eventIndicator1"]
        assert [d.variable.derivative.name for d in md.derivatives] == STATES
        assert all(names[n].type == "Float64" for n in STATES + INPUTS)
    else:
        assert md.modelExchange is None
        assert names["trajectory"].type == "Int32"


def test_cosim_finds_no_broken_rule_in_our_fmi3_fmus(cosim, plant3_fmu, controller3_fmu, clocked3_fmu):
    """cosim's FMI 3.0 rules checks agree with `fmpy validate`: nothing to warn about in ours."""
    import subprocess
    for fmu in (plant3_fmu, controller3_fmu, clocked3_fmu):
        p = subprocess.run([cosim, "inspect", fmu], capture_output=True, text=True, check=True)
        assert "rule)" not in p.stdout, p.stdout


def test_value_references_are_unique_and_the_float64_ones_are_the_fmi2_ones(plant_fmu, plant3_fmu,
                                                                              controller_fmu, controller3_fmu):
    for fmi2, fmi3 in [(plant_fmu, plant3_fmu), (controller_fmu, controller3_fmu)]:
        two = {v.name: (v.type, v.valueReference) for v in read_model_description(fmi2).modelVariables}
        three = {v.name: (v.type, v.valueReference) for v in read_model_description(fmi3).modelVariables}
        assert len({vr for _, vr in three.values()}) == len(three)
        for name, (ty, vr) in two.items():
            assert three[name][0] == {"Real": "Float64", "Integer": "Int32"}[ty]
            if ty == "Real":
                assert three[name][1] == vr


@pytest.mark.parametrize("name", ["line", "circle"])
def test_the_closed_loop_through_fmu3slave_equals_the_fmi2_loop_bit_for_bit(
        plant_fmu, controller_fmu, plant3_fmu, controller3_fmu, tmp_path, name):
    fmi2 = coupled_loop(plant_fmu, controller_fmu, tmp_path / "fmi2", name)
    fmi3 = coupled_loop(plant3_fmu, controller3_fmu, tmp_path / "fmi3", name)
    assert len(fmi3) == len(fmi2) > 1000
    assert fmi3 == fmi2


def test_single_fmus_simulate_as_their_fmi2_versions(plant_fmu, plant3_fmu, controller_fmu, controller3_fmu):
    start = dict(motor1_speed=1.0, motor2_speed=0.2, psi0=0.3)
    outputs = STATES
    two = simulate_fmu(plant_fmu, stop_time=5.0, output_interval=0.01, start_values=start, output=outputs)
    three = simulate_fmu(plant3_fmu, stop_time=5.0, output_interval=0.01, start_values=start, output=outputs)
    assert (two == three).all()
    two = simulate_fmu(controller_fmu, stop_time=2.0, output_interval=0.01)
    three = simulate_fmu(controller3_fmu, stop_time=2.0, output_interval=0.01)
    assert (two == three).all()


def test_fmu_state_survives_serialization_and_continues_identically(plant3_fmu, tmp_path):
    s, vr = slave(plant3_fmu, tmp_path)
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    s.setFloat64([vr["motor1_speed"], vr["motor2_speed"]], [1.5, 0.1])
    t, h = 0.0, 0.01
    for _ in range(100):
        s.doStep(t, h)
        t += h
    state = s.getFMUState()
    data = s.serializeFMUState(state)
    s.freeFMUState(state)
    first = []
    for _ in range(100):
        s.doStep(t + h * len(first), h)
        first.append(s.getFloat64([vr[n] for n in STATES]))
    restored = s.deserializeFMUState(data)
    s.setFMUState(restored)
    s.freeFMUState(restored)
    again = []
    for k in range(100):
        s.doStep(t + h * k, h)
        again.append(s.getFloat64([vr[n] for n in STATES]))
    assert again == first
    assert s.getFloat64([vr["time"]]) == [pytest.approx(t + 100 * h)]
    s.terminate()
    s.freeInstance()


def test_directional_and_adjoint_derivatives_agree_with_finite_differences(plant3_fmu, tmp_path):
    md = read_model_description(plant3_fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    m = FMU3Model(guid=md.guid, unzipDirectory=unzipped(plant3_fmu, tmp_path / "me"),
                  modelIdentifier="SpherePlant", instanceName="me")
    m.instantiate()
    m.enterInitializationMode(startTime=0.0)
    m.setFloat64([vr[n] for n in INPUTS], [1.3, 0.2, 0.01, -0.02])
    m.exitInitializationMode()
    m.updateDiscreteStates()
    m.enterContinuousTimeMode()
    from ctypes import c_double
    x = (c_double * 5)()
    m.getContinuousStates(x, 5)
    x[2], x[3] = 0.7, 0.4
    m.setContinuousStates(x, 5)
    derivatives = [vr[f"der({n})"] for n in STATES]
    knowns = [vr[n] for n in STATES] + [vr[n] for n in INPUTS]

    def f(states, inputs):
        m.setContinuousStates((c_double * 5)(*states), 5)
        m.setFloat64([vr[n] for n in INPUTS], inputs)
        dx = (c_double * 5)()
        m.getContinuousStateDerivatives(dx, 5)
        return list(dx)

    base_x, base_u = list(x), [1.3, 0.2, 0.01, -0.02]
    columns = []
    for j, known in enumerate(knowns):
        seed = [1.0 if i == j else 0.0 for i in range(len(knowns))]
        columns.append(m.getDirectionalDerivative(derivatives, knowns, seed))
        # Central differences of the derivatives with respect to that known.
        eps = 1e-6
        up_x, up_u, down_x, down_u = list(base_x), list(base_u), list(base_x), list(base_u)
        if j < 5:
            up_x[j] += eps
            down_x[j] -= eps
        else:
            up_u[j - 5] += eps
            down_u[j - 5] -= eps
        numeric = [(a - b) / (2 * eps) for a, b in zip(f(up_x, up_u), f(down_x, down_u))]
        f(base_x, base_u)
        assert columns[-1] == pytest.approx(numeric, abs=1e-7), known
    # The adjoint with a unit seed on unknown i is row i of the same Jacobian.
    for i in range(len(derivatives)):
        seed = [1.0 if k == i else 0.0 for k in range(len(derivatives))]
        row = m.getAdjointDerivative(derivatives, knowns, seed, nSensitivity=len(knowns))
        assert row == pytest.approx([c[i] for c in columns], abs=1e-15)
    m.terminate()
    m.freeInstance()


def test_a_wrong_instantiation_token_is_refused_with_a_reason(plant3_fmu, tmp_path):
    log = Log()
    s = FMU3Slave(guid="{00000000-0000-0000-0000-000000000000}",
                  unzipDirectory=unzipped(plant3_fmu, tmp_path / "t"), modelIdentifier="SpherePlant",
                  instanceName="t")
    with pytest.raises(Exception):
        s.instantiate(logMessage=log.callback)
    assert "does not match this binary" in log.text()


def test_event_mode_asked_of_a_co_simulation_without_it_is_refused(controller3_fmu, tmp_path):
    log = Log()
    with pytest.raises(Exception):
        slave(controller3_fmu, tmp_path, log=log, eventModeUsed=True)
    assert 'hasEventMode="false"' in log.text()


def test_careless_calls_return_errors_with_reasons_and_the_instance_stays_usable(plant3_fmu, tmp_path):
    log = Log()
    s, vr = slave(plant3_fmu, tmp_path, log=log)
    with pytest.raises(FMICallException):
        s.doStep(0.0, 0.01)  # before initialization
    assert "illegal call in state Instantiated" in log.text()
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    for call, expected in [
        (lambda: s.setFloat64([vr["motor1_speed"]], [float("nan")]), "must be finite"),
        (lambda: s.setFloat64([vr["x"]], [1.0]), "computed by the FMU"),
        (lambda: s.setFloat64([vr["time"]], [1.0]), "`time`, not a settable Float64 variable"),
        # A batch is refused whole: the input before the bad value reference keeps its value.
        (lambda: s.setFloat64([vr["motor1_speed"], vr["time"]], [7.0, 1.0]), "`time`, not a settable"),
        (lambda: s.getFloat64([999]), "value reference 999 is no variable of this FMU"),
        (lambda: s.getInt32([vr["x"]]), "is the Float64 variable `x`, not a Int32 variable"),
        (lambda: s.getBoolean([vr["x"]]), "not a Boolean variable"),
        (lambda: s.doStep(5.0, 0.01), "does not match the instance's time"),
        (lambda: s.doStep(0.0, -1.0), "must be positive and finite"),
        (lambda: s.enterEventMode(), "illegal call in state Step Mode"),
        (lambda: s.enterStepMode(), 'hasEventMode="false"'),
        (lambda: s.setClock([0], [True]), "this FMU has no clocks"),
    ]:
        with pytest.raises(FMICallException):
            call()
        assert expected in log.text(), (expected, log.text())
    assert s.getFloat64([vr["motor1_speed"]]) != [7.0]
    # Still stepping normally after all that.
    s.setFloat64([vr["motor1_speed"]], [1.0])
    s.doStep(0.0, 0.01)
    assert s.getFloat64([vr["time"]]) == [0.01]
    # Reals and `time` in one read: the Reals as read alone, in the order asked.
    x = s.getFloat64([vr["x"]])
    assert s.getFloat64([vr["time"], vr["x"], vr["time"]]) == [0.01, *x, 0.01]
    s.terminate()
    s.freeInstance()


@pytest.mark.parametrize("trajectory", [1, 2])
def test_cosim_runs_the_fmi3_system_and_mixed_systems_as_the_fmi2_one(
        cosim, plant_fmu, controller_fmu, plant3_fmu, controller3_fmu, tmp_path, trajectory):
    """cosim imports FMI 3.0 Co-Simulation: fmi3/SphereRobot.ssp, the same system as SSP 2.0, and
    the FMI 2.0 system with one of its FMUs swapped for the FMI 3.0 one (either way round), give the
    FMI 2.0 system's CSV byte for byte (line and circle, 6,000 steps)."""
    import subprocess
    fmi2 = pathlib.Path(plant_fmu).parent / "SphereRobot.ssp"
    systems = {
        "fmi3": pathlib.Path(plant3_fmu).parent / "SphereRobot.ssp",
        "plant3": swapped_ssp(fmi2, {"resources/SpherePlant.fmu": plant3_fmu}, tmp_path / "plant3.ssp"),
        "controller3": swapped_ssp(fmi2, {"resources/SphereController.fmu": controller3_fmu},
                                   tmp_path / "controller3.ssp"),
        # SSP 2.0 as OMSimulator 3 writes it: FMI 3.0 connector and parameter types.
        "ssp2": swapped_ssp(pathlib.Path(plant3_fmu).parent / "SphereRobot.ssp", {}, tmp_path / "ssp2.ssp",
                            ssd=as_ssp2),
    }

    def run(ssp, name):
        out = tmp_path / f"{name}.csv"
        subprocess.run([cosim, "-q", "run", str(ssp), "--stop", "60", "--step", "0.01", "--out", str(out),
                        "--set", f"controller.trajectory={trajectory}"], check=True, stdout=subprocess.DEVNULL)
        return out.read_bytes()

    expected = run(fmi2, "fmi2")
    assert expected.count(b"\n") == 6002
    for name, ssp in systems.items():
        assert run(ssp, name) == expected, name
