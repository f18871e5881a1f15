"""SphereController from the outside, as an FMPy user loads it."""
import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from sphere import open_slave

INPUTS = ["x", "y", "psi", "beta", "x_ref_in", "y_ref_in", "psi_ref_in", "beta_ref_in",
          "dx_ref_in", "dy_ref_in", "dpsi_ref_in", "dbeta_ref_in"]


def test_validates_with_no_problems(controller_fmu):
    assert validate_fmu(controller_fmu) == []
    md = read_model_description(controller_fmu, validate=True)
    assert md.coSimulation.modelIdentifier == "SphereController"


def test_model_structure_declares_the_feedthrough(controller_fmu):
    md = read_model_description(controller_fmu)
    deps = {o.variable.name: {d.name for d in o.dependencies} for o in md.outputs}
    assert deps["motor1_speed"] == set(INPUTS) and deps["motor2_speed"] == set(INPUTS)
    assert deps["e_x"] == {"x", "x_ref_in"}
    assert deps["position_error"] == {"x", "y", "x_ref_in", "y_ref_in"}
    assert deps["x_ref"] == {"x_ref_in"}
    v = {sv.name: sv for sv in md.modelVariables}
    assert v["trajectory"].type == "Integer" and int(v["trajectory"].start) == 2
    assert v["noise_seed"].type == "Integer" and int(v["noise_seed"].start) == 1


def test_simulate_external_reference_gives_the_expected_commands(controller_fmu):
    # A line along x at 0.3 m/s, measured exactly on it: zero error, so the command is the
    # feed-forward u = [v / R, 0] and the limited speed ramps up at motor1_max_accel = 5 rad/s^2.
    stop, h = 1.0, 0.01
    t = np.array([0.0, stop])
    fields = [("time", float)] + [(n, float) for n in INPUTS]
    table = np.zeros(2, dtype=fields)
    table["time"] = t
    table["x"] = table["x_ref_in"] = 0.3 * t
    table["psi"] = table["psi_ref_in"] = math.pi / 2
    table["dx_ref_in"] = 0.3
    result = simulate_fmu(controller_fmu, fmi_type="CoSimulation", stop_time=stop, step_size=h,
                          output_interval=h, input=table, start_values={"trajectory": 0},
                          output=["motor1_speed_cmd", "motor2_speed_cmd", "motor1_speed", "motor2_speed",
                                  "position_error", "x_ref"])
    assert result["motor1_speed_cmd"] == pytest.approx(1.0, abs=1e-12)
    assert result["motor2_speed_cmd"] == pytest.approx(0.0, abs=1e-12)
    assert result["position_error"] == pytest.approx(0.0, abs=1e-12)
    # FMPy records after fmi2DoStep without setting new inputs: the row at t_{k+1} shows the held
    # sample k, whose speed is min(5 t_k, 1).
    expected = [min(5.0 * max(tk - h, 0.0), 1.0) for tk in result["time"]]
    assert result["motor1_speed"] == pytest.approx(expected, abs=1e-9)
    assert result["motor2_speed"] == pytest.approx(0.0, abs=1e-15)


def test_invalid_parameters_are_named(controller_fmu, tmp_path):
    messages = []
    fmu, vr = open_slave(controller_fmu, tmp_path, "SphereController", "c", messages)
    md = read_model_description(controller_fmu)
    ivr = {v.name: v.valueReference for v in md.modelVariables if v.type == "Integer"}
    with pytest.raises(FMICallException):
        fmu.setReal([vr["A"]], [-1.0])
    assert "`A` = -1 rejected" in messages[-1][2]
    with pytest.raises(FMICallException):
        fmu.setInteger([ivr["trajectory"]], [7])
    assert "trajectory = 7 is unknown" in messages[-1][2]
    fmu.setReal([vr["fbeta"]], [1.0])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    assert any(s == 1 and "fbeta = 1 <= fy = 1.5" in m for s, _, m in messages), messages
    fmu.terminate()
    fmu.freeInstance()
