"""The master (through the Python package, whose numbers are `cosim run`'s bit for bit:
test_python.py) against an FMPy loop, and on a third-party FMU made with pythonfmu (which wants a
Python host: here it is the test's own interpreter)."""
import math

import pytest
import sphere_cosim

from sphere import SCENARIOS, coupled_loop

RECORD = ["controller.position_error", "controller.motor1_speed", "controller.motor2_speed"]


def simulate(system, stop, record, start_values=None, step=0.01):
    """The run's header and rows, as the CSV of `cosim run` would hold them."""
    result = sphere_cosim.simulate(system, stop_time=stop, step_size=step, output=record,
                                   start_values=start_values)
    return list(result.dtype.names), [list(map(float, r)) for r in result.tolist()]


def scenario_starts(spec):
    return {f"{instance}.{var}": value for instance in ("plant", "controller") for var, value in spec[instance].items()}


@pytest.mark.parametrize("name", ["line", "circle"])
def test_master_equals_an_fmpy_loop_to_1e12(plant_fmu, controller_fmu, tmp_path, name):
    spec = SCENARIOS[name]
    header, rows = simulate(pathlib_ssp(plant_fmu), spec["stop"], RECORD, scenario_starts(spec))
    assert header == ["time"] + RECORD
    python = coupled_loop(plant_fmu, controller_fmu, tmp_path, name)
    assert len(rows) == len(python)
    worst = max(abs(a - b) for r, p in zip(rows, python) for a, b in zip(r, p))
    print(name, "max |master - FMPy loop|", worst)
    assert worst <= 1e-12


def pathlib_ssp(plant_fmu):
    import pathlib
    return pathlib.Path(plant_fmu).parent / "SphereRobot.ssp"


def drift_system(tmp_path, plant_fmu, drift_fmu, controller_fmu=None):
    comps = [("plant", plant_fmu), ("drift", drift_fmu)] + ([("controller", controller_fmu)] if controller_fmu else [])
    conns = [("drift", "slip_vx", "plant", "slip_vx"), ("drift", "slip_vy", "plant", "slip_vy"), ("plant", "y", "drift", "y")]
    if controller_fmu:
        conns += [("plant", v, "controller", v) for v in ("x", "y", "psi", "beta")]
        conns += [("controller", v, "plant", v) for v in ("motor1_speed", "motor2_speed")]
    elements = "".join(f'<ssd:Component name="{n}" source="{p}"/>' for n, p in comps)
    links = "".join(f'<ssd:Connection startElement="{a}" startConnector="{av}" endElement="{b}" endConnector="{bv}"/>'
                    for a, av, b, bv in conns)
    path = tmp_path / "drift.ssd"
    path.write_text('<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
                    f'version="1.0" name="D"><ssd:System name="D"><ssd:Elements>{elements}</ssd:Elements>'
                    f'<ssd:Connections>{links}</ssd:Connections></ssd:System></ssd:SystemStructureDescription>')
    return path


def test_third_party_drift_fmu_moves_the_plant_exactly(plant_fmu, drift_fmu, tmp_path):
    h, stop, vx, vy, shear = 0.01, 10.0, 0.02, -0.01, 0.1
    header, rows = simulate(drift_system(tmp_path, plant_fmu, drift_fmu), stop, ["plant.x", "plant.y", "drift.slip_vx"],
                            {"drift.shear": shear})
    # The drift's outputs change in its doStep from the y it was given at the step's start, so the
    # plant's step k is driven by vx + shear * y_{k-1} (vx at k = 0); motors at rest.
    x = y = 0.0
    expected = []
    slip = vx
    for k in range(round(stop / h) + 1):
        expected.append((x, y))
        y_before = y
        x, y = x + h * slip, y + h * vy
        slip = vx + shear * y_before
    worst = max(abs(r[1] - e[0]) + abs(r[2] - e[1]) for r, e in zip(rows, expected))
    assert worst < 1e-12, worst
    # Continuous-time check: x(T) = vx T + shear vy T^2 / 2 = 0.15 m, up to the one-step lag.
    assert rows[-1][1] == pytest.approx(vx * stop + shear * vy * stop ** 2 / 2, abs=2e-3)


def test_controller_rejects_the_third_party_drift(plant_fmu, controller_fmu, drift_fmu, tmp_path):
    header, rows = simulate(drift_system(tmp_path, plant_fmu, drift_fmu, controller_fmu), 120,
                            ["controller.position_error", "plant.x"], scenario_starts(SCENARIOS["line"]))
    steady = [r[1] for r in rows if r[0] >= 60]
    mean = sum(steady) / len(steady)
    # The shunting neurons act as a proportional gain of about F B / A = 0.1 1/s on small errors
    # (fx = fy = 1, A = 10, B = 1), so a constant drift d leaves a steady error near |d| / 0.1.
    predicted = math.hypot(0.02, -0.01) / 0.1
    print(f"line with a {math.hypot(0.02, -0.01):.4f} m/s drift: steady mean position error {mean:.4f} m, predicted {predicted:.4f} m")
    assert all(math.isfinite(v) for r in rows for v in r)
    assert abs(mean - predicted) < 0.1 * predicted
    assert max(steady) - min(steady) < 0.02, "settled"
