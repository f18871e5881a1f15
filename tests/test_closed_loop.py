"""Both FMUs coupled in a Python loop with FMPy's FMU2Slave, in the paper's order (SPEC section 7),
checked against the paper's claims (SPEC section 6)."""
import math

import pytest
from fmpy import read_model_description

from sphere import open_slave

SCENARIOS = {
    "line": dict(controller=dict(trajectory=1, line_heading=math.pi / 4, line_speed=0.3,
                                 fx=1.0, fy=1.0, fpsi=4.0, fbeta=3.0),
                 plant=dict(x0=-0.5 * math.sin(math.pi / 4), y0=0.5 * math.cos(math.pi / 4),
                            psi0=3 * math.pi / 4 - 0.3),
                 stop=120.0),
    "circle": dict(controller=dict(trajectory=2, circle_radius=2.0, circle_rate=0.15),
                   plant=dict(x0=2.5, y0=0.0, psi0=math.pi + 0.3), stop=300.0),
}
MEASURED = ["x", "y", "psi", "beta"]
MOTORS = ["motor1_speed", "motor2_speed"]


def set_start(fmu, fmu_path, values):
    md = read_model_description(fmu_path)
    kinds = {v.name: (v.type, v.valueReference) for v in md.modelVariables}
    for name, value in values.items():
        kind, vr = kinds[name]
        if kind == "Integer":
            fmu.setInteger([vr], [int(value)])
        else:
            fmu.setReal([vr], [float(value)])


def run(plant_fmu, controller_fmu, tmp_path, name, noise_sigma=0.0, h=0.01):
    spec = SCENARIOS[name]
    plant, pvr = open_slave(plant_fmu, tmp_path, "SpherePlant", f"plant-{name}-{noise_sigma}")
    ctrl, cvr = open_slave(controller_fmu, tmp_path, "SphereController", f"ctrl-{name}-{noise_sigma}")
    set_start(plant, plant_fmu, spec["plant"])
    set_start(ctrl, controller_fmu, dict(spec["controller"], noise_sigma=noise_sigma, noise_seed=1))
    for fmu in (plant, ctrl):
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
    n = round(spec["stop"] / h)
    rows = []
    for k in range(n + 1):
        t = k * h
        q = plant.getReal([pvr[v] for v in MEASURED])
        ctrl.setReal([cvr[v] for v in MEASURED], q)
        u = ctrl.getReal([cvr[v] for v in MOTORS])
        rows.append((t, ctrl.getReal([cvr["position_error"]])[0], *u))
        if k == n:
            break
        plant.setReal([pvr[v] for v in MOTORS], u)
        ctrl.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        plant.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    for fmu in (plant, ctrl):
        fmu.terminate()
        fmu.freeInstance()
    return rows


def metrics(rows, h=0.01):
    stop = rows[-1][0]
    steady = [r for r in rows if r[0] >= stop / 2]
    accel = [max(abs(b[i] - a[i]) / h for a, b in zip(rows, rows[1:])) for i in (2, 3)]
    return dict(steady_max_position_error=max(r[1] for r in steady),
                max_abs_motor1_speed=max(abs(r[2]) for r in rows),
                max_abs_motor2_speed=max(abs(r[3]) for r in rows),
                max_abs_motor1_accel=accel[0], max_abs_motor2_accel=accel[1])


def assert_motor_limits(m):
    assert m["max_abs_motor1_speed"] <= 3.0 + 1e-12 and m["max_abs_motor2_speed"] <= 1.0 + 1e-12
    assert m["max_abs_motor1_accel"] <= 5.0 + 1e-9 and m["max_abs_motor2_accel"] <= 2.0 + 1e-9


@pytest.mark.parametrize("name,claim", [("line", 0.035), ("circle", 0.03)])
def test_paper_claims_hold(plant_fmu, controller_fmu, tmp_path, name, claim):
    m = metrics(run(plant_fmu, controller_fmu, tmp_path, name))
    print(name, m)
    assert m["steady_max_position_error"] < claim
    assert_motor_limits(m)


@pytest.mark.parametrize("name", ["line", "circle"])
def test_noisy_runs_stay_finite_and_bounded(plant_fmu, controller_fmu, tmp_path, name):
    rows = run(plant_fmu, controller_fmu, tmp_path, name, noise_sigma=0.1)
    assert all(math.isfinite(v) for r in rows for v in r)
    m = metrics(rows)
    print(name, "noise 0.1", m)
    assert m["steady_max_position_error"] < 0.5
    assert_motor_limits(m)
