"""The Rust master (cosim) against an FMPy loop, and on a third-party FMU."""
import csv
import math
import subprocess

import pytest

from sphere import SCENARIOS, coupled_loop

RECORD = "controller.position_error,controller.motor1_speed,controller.motor2_speed"


def read(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]


def cosim_run(cosim, system, out, stop, *extra, step=0.01, env=None):
    subprocess.run([cosim, "-q", "run", str(system), "--stop", str(stop), "--step", str(step), "--out", str(out),
                    *extra], check=True, env=env)
    return read(out)


def python_host_env():
    """pythonfmu's wrapper library expects libpython in the process (it is made for Python hosts such
    as FMPy) and imports pythonfmu: a native master preloads libpython and points at the venv."""
    import os
    import site
    import sys
    import sysconfig
    env = dict(os.environ)
    env["LD_PRELOAD"] = os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDLIBRARY"))
    env["PYTHONPATH"] = os.pathsep.join(site.getsitepackages() + [os.path.dirname(__file__)])
    env["PYTHONHOME"] = sys.base_prefix
    return env


@pytest.mark.parametrize("name", ["line", "circle"])
def test_master_equals_an_fmpy_loop_to_1e12(cosim, plant_fmu, controller_fmu, tmp_path, name):
    spec = SCENARIOS[name]
    sets = []
    for instance in ("plant", "controller"):
        for var, value in spec[instance].items():
            sets += ["--set", f"{instance}.{var}={value!r}"]
    header, rows = cosim_run(cosim, pathlib_ssp(plant_fmu), tmp_path / "m.csv", spec["stop"], "--record", RECORD, *sets)
    assert header == ["time"] + RECORD.split(",")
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


def test_third_party_drift_fmu_moves_the_plant_exactly(cosim, plant_fmu, drift_fmu, tmp_path):
    h, stop, vx, vy, shear = 0.01, 10.0, 0.02, -0.01, 0.1
    header, rows = cosim_run(cosim, drift_system(tmp_path, plant_fmu, drift_fmu), tmp_path / "d.csv", stop,
                             "--set", f"drift.shear={shear}", "--record", "plant.x,plant.y,drift.slip_vx",
                             env=python_host_env())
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


def test_controller_rejects_the_third_party_drift(cosim, plant_fmu, controller_fmu, drift_fmu, tmp_path):
    spec = SCENARIOS["line"]
    sets = []
    for instance in ("plant", "controller"):
        for var, value in spec[instance].items():
            sets += ["--set", f"{instance}.{var}={value!r}"]
    header, rows = cosim_run(cosim, drift_system(tmp_path, plant_fmu, drift_fmu, controller_fmu), tmp_path / "c.csv",
                             120, "--record", "controller.position_error,plant.x", *sets, env=python_host_env())
    steady = [r[1] for r in rows if r[0] >= 60]
    mean = sum(steady) / len(steady)
    # The shunting neurons act as a proportional gain of about F B / A = 0.1 1/s on small errors
    # (fx = fy = 1, A = 10, B = 1), so a constant drift d leaves a steady error near |d| / 0.1.
    predicted = math.hypot(0.02, -0.01) / 0.1
    print(f"line with a {math.hypot(0.02, -0.01):.4f} m/s drift: steady mean position error {mean:.4f} m, predicted {predicted:.4f} m")
    assert all(math.isfinite(v) for r in rows for v in r)
    assert abs(mean - predicted) < 0.1 * predicted
    assert max(steady) - min(steady) < 0.02, "settled"
