"""SpherePlant from the outside, as an FMPy user loads it."""
import math
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from fmpy.fmi1 import FMICallException

from sphere import capturing_callbacks, constant_inputs_closed_form, open_slave

OUTPUTS = ["x", "y", "psi", "beta", "phi"]


def test_validates_with_no_problems(plant_either):
    assert validate_fmu(plant_either) == []
    # Schema validation against the FMI 2.0 or 3.0 XSD that FMPy ships.
    md = read_model_description(plant_either, validate=True)
    assert md.coSimulation.modelIdentifier == "SpherePlant"
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


def test_variables_and_defaults_follow_the_spec(plant_fmu):
    md = read_model_description(plant_fmu)
    v = {sv.name: sv for sv in md.modelVariables}
    defaults = dict(R=0.3, beta_max=1.2, x0=0, y0=0, psi0=0, beta0=0, phi0=0)
    for name, start in defaults.items():
        assert v[name].causality == "parameter" and v[name].variability == "fixed"
        assert v[name].initial == "exact" and float(v[name].start) == start
    for name in ["motor1_speed", "motor2_speed", "slip_vx", "slip_vy"]:
        assert v[name].causality == "input" and float(v[name].start) == 0.0
    assert [o.variable.name for o in md.outputs] == OUTPUTS
    # No output depends on an input: the plant has no direct feedthrough.
    assert all(o.dependencies == [] for o in md.outputs)
    assert v["motor1_speed"].unit == "rad/s" and v["x"].unit == "m"


def test_archive_layout_and_exports(plant_either, tmp_path):
    fmi3 = read_model_description(plant_either).fmiVersion == "3.0"
    binary = f"binaries/{'x86_64-linux' if fmi3 else 'linux64'}/SpherePlant.so"
    with zipfile.ZipFile(plant_either) as z:
        names = set(z.namelist())
        assert {"modelDescription.xml", binary, "documentation/index.html"} <= names
        z.extractall(tmp_path)
        assert "J(p)" in z.read("documentation/index.html").decode()
    if shutil.which("nm"):
        out = subprocess.run(["nm", "-D", "--defined-only", str(tmp_path / binary)],
                             capture_output=True, text=True, check=True).stdout
        symbols = {line.split()[2] for line in out.splitlines() if len(line.split()) == 3}
        # One binary serves both versions: every FMI 2.0 and every FMI 3.0 function, nothing else.
        assert sum(s.startswith("fmi2") for s in symbols) == 44
        assert sum(s.startswith("fmi3") for s in symbols) == 75 and len(symbols) == 44 + 75


@pytest.mark.parametrize("u1,u2,beta0", [(1.0, 0.0, 0.3), (2.0, 0.0, 0.0), (1.5, 0.05, -0.2)])
def test_simulate_with_input_table_matches_closed_form(plant_fmu, u1, u2, beta0):
    stop = 10.0
    signals = np.array([(0.0, u1, u2), (stop, u1, u2)],
                       dtype=[("time", np.float64), ("motor1_speed", np.float64), ("motor2_speed", np.float64)])
    start = dict(psi0=0.4, beta0=beta0, x0=1.0, y0=-1.0)
    result = simulate_fmu(plant_fmu, fmi_type="CoSimulation", start_time=0.0, stop_time=stop, step_size=0.01,
                          output_interval=0.1, input=signals, start_values=start, output=OUTPUTS)
    for row in result[::10]:
        expected = constant_inputs_closed_form(row["time"], u1, u2, **start)
        for name in ["psi", "beta", "phi"]:
            assert row[name] == pytest.approx(expected[name], abs=1e-12)
        if expected["x"] is not None:
            assert row["x"] == pytest.approx(expected["x"], abs=1e-12)
            assert row["y"] == pytest.approx(expected["y"], abs=1e-12)


def instantiate(plant_fmu, tmp_path, name="plant"):
    return open_slave(plant_fmu, tmp_path, "SpherePlant", name)


def drive(fmu, vr, k0, n, h=0.01):
    rows = []
    for k in range(k0, k0 + n):
        t = k * h
        fmu.setReal([vr["motor1_speed"], vr["motor2_speed"]], [1.0 + math.sin(t), 0.2 * math.cos(t)])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        rows.append(fmu.getReal([vr[n] for n in OUTPUTS]))
    return rows


def test_fmu2slave_state_get_set_serialize_and_reset(plant_fmu, tmp_path):
    fmu, vr = instantiate(plant_fmu, tmp_path)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    drive(fmu, vr, 0, 100)
    state = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(state)
    ahead = drive(fmu, vr, 100, 300)
    fmu.setFMUstate(state)
    assert drive(fmu, vr, 100, 300) == ahead
    fmu.freeFMUstate(state)
    # The serialized state restores in another instance and continues identically.
    other, _ = instantiate(plant_fmu, tmp_path, "other")
    restored = other.deSerializeFMUstate(blob)
    other.setFMUstate(restored)
    assert drive(other, vr, 100, 300) == ahead
    other.freeFMUstate(restored)
    other.terminate()
    other.freeInstance()
    # Reset and reuse the same instance for a second run with other parameters.
    fmu.reset()
    fmu.setReal([vr["x0"]], [5.0])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    assert fmu.getReal([vr["x"]]) == [5.0]
    fmu.terminate()
    fmu.freeInstance()


def test_bad_input_is_refused_with_a_message(plant_fmu, tmp_path):
    messages = []
    fmu, vr = open_slave(plant_fmu, tmp_path, "SpherePlant", "bad", messages)

    def refused(call, expect):
        messages.clear()
        with pytest.raises(FMICallException):
            call()
        assert any(expect in m for _, _, m in messages), messages

    refused(lambda: fmu.setReal([vr["R"]], [-1.0]), "`R` = -1 rejected: R must be > 0")
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    refused(lambda: fmu.setReal([vr["motor1_speed"]], [float("nan")]), "`motor1_speed` = NaN rejected")
    refused(lambda: fmu.doStep(currentCommunicationPoint=1.0, communicationStepSize=0.1),
            "currentCommunicationPoint 1 does not match the instance's time 0")
    refused(lambda: fmu.setReal([vr["beta_max"]], [1.0]), "fixed parameter `beta_max` cannot be set")
    refused(lambda: fmu.getReal([999]), "unknown Real value reference 999")
    refused(lambda: fmu.enterInitializationMode(), "illegal call in state stepComplete")
    # Still usable after the refusals.
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
    assert fmu.getReal([vr["R"]]) == [0.3]
    fmu.terminate()
    fmu.freeInstance()


def test_instantiate_refuses_a_wrong_guid(plant_fmu, tmp_path):
    import zipfile
    from fmpy.fmi2 import FMU2Slave
    with zipfile.ZipFile(plant_fmu) as z:
        z.extractall(tmp_path / "g")
    messages = []
    fmu = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=str(tmp_path / "g"),
                    modelIdentifier="SpherePlant", instanceName="g")
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(callbacks=capturing_callbacks(messages), loggingOn=True)
    assert any("does not match this binary" in m for _, _, m in messages), messages


def test_model_exchange_is_declared_with_derivatives_and_event_indicators(plant_fmu):
    md = read_model_description(plant_fmu, validate=True)
    assert md.modelExchange.modelIdentifier == "SpherePlant"
    assert md.modelExchange.providesDirectionalDerivative
    assert md.numberOfEventIndicators == 2
    assert [d.variable.name for d in md.derivatives] == [f"der({n})" for n in OUTPUTS]
    assert [d.variable.derivative.name for d in md.derivatives] == OUTPUTS
    deps = {d.variable.name: sorted(v.name for v in d.dependencies) for d in md.derivatives}
    assert deps["der(psi)"] == ["beta", "motor1_speed"]
    assert deps["der(beta)"] == ["motor2_speed"]


@pytest.mark.parametrize("u1,u2,beta0", [(1.0, 0.0, 0.3), (2.0, 0.0, 0.0), (1.5, 0.05, -0.2)])
def test_model_exchange_with_cvode_matches_the_closed_form(plant_either, u1, u2, beta0):
    stop = 10.0
    start = dict(psi0=0.4, beta0=beta0, x0=1.0, y0=-1.0, motor1_speed=u1, motor2_speed=u2)
    result = simulate_fmu(plant_either, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                          stop_time=stop, output_interval=0.1, start_values=start, output=OUTPUTS)
    geometry = {k: v for k, v in start.items() if not k.startswith("motor")}
    for row in result[::10]:
        expected = constant_inputs_closed_form(row["time"], u1, u2, **geometry)
        for name in OUTPUTS:
            if expected[name] is not None:
                assert row[name] == pytest.approx(expected[name], abs=1e-7), (name, row["time"])


def test_model_exchange_reaches_and_leaves_the_stop_as_the_exact_step_does(plant_either):
    # Lean from 1.0 at 0.2 rad/s: the stop (1.2) at t = 1 s, held, left when the drive reverses at 3 s.
    signals = np.array([(0.0, 1.5, 0.2), (3.0, 1.5, 0.2), (3.0, 1.5, -0.3), (6.0, 1.5, -0.3)],
                       dtype=[("time", np.float64), ("motor1_speed", np.float64), ("motor2_speed", np.float64)])
    common = dict(stop_time=6.0, output_interval=0.01, input=signals, output=OUTPUTS,
                  start_values=dict(beta0=1.0, psi0=0.3))
    me = simulate_fmu(plant_either, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10, **common)
    cs = simulate_fmu(plant_either, fmi_type="CoSimulation", step_size=0.01, **common)
    at = lambda r, t: r[np.argmin(abs(r["time"] - t))]
    assert at(me, 0.5)["beta"] == pytest.approx(1.1, abs=1e-9)
    assert at(me, 2.0)["beta"] == 1.2 and at(me, 2.99)["beta"] == 1.2, "held at the stop, no chattering"
    assert at(me, 4.0)["beta"] == pytest.approx(1.2 - 0.3, abs=1e-8), "left at once when the drive reversed"
    # CS advances exactly; the event-located ME solution agrees at every common output point.
    for row in cs:
        other = at(me, row["time"])
        if abs(other["time"] - row["time"]) < 1e-9 and abs(row["time"] - 3.0) > 1e-9:
            for name in OUTPUTS:
                assert other[name] == pytest.approx(row[name], abs=1e-7), (name, row["time"])
