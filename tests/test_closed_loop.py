"""Both FMUs coupled in a Python loop with FMPy's FMU2Slave, in the paper's order (SPEC section 7),
checked against the paper's claims (SPEC section 6)."""
import math

import pytest

from sphere import coupled_loop as run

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
