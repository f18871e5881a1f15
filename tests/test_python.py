"""The Python package (cosim-python, imported as sphere_cosim): simulate gives `cosim run`'s numbers
bit for bit, Simulation steps a system from Python with the same exchange and checks, inspect
describes, errors are CosimError with cosim's message, Ctrl-C stops a run between steps, the GIL is
released while FMUs run, and sweeps give the same rows on threads and on a Dask cluster."""
import csv
import math
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import sphere_cosim
from sphere_cosim import CosimError
from thirdparty_data import thirdparty

ROOT = pathlib.Path(__file__).resolve().parent.parent
SSP = ROOT / "target" / "fmu" / "SphereRobot.ssp"
REFERENCE = ["BouncingBall", "Dahlquist", "Feedthrough", "Stair", "VanDerPol", "Resource"]
REFERENCE3 = REFERENCE + ["StateSpace", "Clocks"]  # Roberts: stopTime 1e8 (test_stiff.py runs it)


def cli_csv(cosim, system, tmp_path, *args):
    out = tmp_path / "cli.csv"
    subprocess.run([cosim, "-q", "run", str(system), "--out", str(out), *map(str, args)], check=True)
    with open(out, newline="") as f:
        return list(csv.reader(f))


def assert_same_as_csv(result, table):
    """Every column of the CLI's CSV in the array, bit for bit (the CSV's numbers read back exactly)."""
    header, rows = table[0], table[1:]
    assert list(result.dtype.names) == header
    assert len(result) == len(rows)
    for j, name in enumerate(header):
        column = result[name]
        if column.dtype == object:
            assert list(column) == [r[j] for r in rows], name
            continue
        want = np.array([float(r[j]) for r in rows])
        got = column.astype(np.float64)
        same = (got == want) | (np.isnan(got) & np.isnan(want))
        assert same.all(), f"{name}: first difference at row {int(np.argmin(same))}"


@pytest.mark.parametrize("scenario", [1, 2], ids=["line", "circle"])
def test_simulate_gives_the_cli_numbers_bit_for_bit_on_sphere_robot(cosim, tmp_path, scenario):
    table = cli_csv(cosim, SSP, tmp_path, "--stop", 20, "--step", 0.01, "--set", f"controller.trajectory={scenario}")
    result = sphere_cosim.simulate(SSP, stop_time=20, step_size=0.01, start_values={"controller.trajectory": scenario})
    assert result.dtype["plant.x"] == np.float64
    assert result["time"][-1] == 20.0
    assert_same_as_csv(result, table)


@pytest.mark.parametrize("version,name", [("2", n) for n in REFERENCE] + [("3", n) for n in REFERENCE3])
def test_simulate_gives_the_cli_numbers_on_every_reference_fmu(cosim, tmp_path, version, name):
    fmu = thirdparty(f"reference-fmus{'' if version == '2' else '-3'}/{name}.fmu")
    table = cli_csv(cosim, fmu, tmp_path)
    result = sphere_cosim.simulate(fmu)
    assert_same_as_csv(result, table)


def test_types_are_numpy_types_by_fmi_type(tmp_path):
    ball = sphere_cosim.simulate(thirdparty("reference-fmus-3/Stair.fmu"), stop_time=3)
    assert ball.dtype["counter"] == np.int64
    assert (ball["counter"][0], ball["counter"][-1]) == (1, 4)  # one count a second
    model = sphere_cosim.inspect(thirdparty("reference-fmus/Feedthrough.fmu"))
    kinds = {v.name: v.type for v in model.variables}
    assert kinds["Boolean_input"] == "Boolean" and kinds["String_input"] == "String"
    fed = sphere_cosim.simulate(thirdparty("reference-fmus/Feedthrough.fmu"), stop_time=0.1,
                                output=["Boolean_output", "Int32_output"],
                                start_values={"Boolean_input": True, "Int32_input": 7})
    assert fed.dtype["Boolean_output"] == np.bool_ and bool(fed["Boolean_output"][-1])
    assert fed["Int32_output"][-1] == 7


def test_stepping_from_python_matches_the_run_and_reads_and_writes_by_name():
    whole = sphere_cosim.simulate(SSP, stop_time=2, step_size=0.01)
    with sphere_cosim.Simulation(SSP, stop_time=2, step_size=0.01) as sim:
        sim.initialize()
        assert sim.time == 0.0 and sim.get("plant.x") == 2.5
        assert sim.step_until(1.0)
        assert abs(sim.time - 1.0) < 1e-12
        # Between points an FMU's value is the one the next exchange sends.
        x = sim.get("plant.x")
        while sim.step():
            pass
        assert sim.finished and sim.time == 2.0
        stepped = sim.result()
    assert_same_as_csv(stepped, [list(whole.dtype.names)] + [[repr(v) for v in row] for row in whole.tolist()])
    assert x == whole["plant.x"][100]
    # A connected input would be overwritten by the next exchange: refused by name.
    sim = sphere_cosim.Simulation(SSP, stop_time=1, step_size=0.01)
    sim.initialize()
    with pytest.raises(CosimError, match="plant.motor1_speed: a connection feeds it"):
        sim.set("plant.motor1_speed", 1.0)
    with pytest.raises(CosimError, match="only inputs and tunable parameters"):
        sim.set("plant.x0", 1.0)
    with pytest.raises(CosimError, match="unknown variable `plant.nope`"):
        sim.get("plant.nope")
    sim.terminate()


def test_a_python_controller_drives_an_fmu_between_steps():
    """A proportional controller in Python holding Feedthrough's Float64 output at 1: the value set
    before a step is the one read after it."""
    fmu = thirdparty("reference-fmus/Feedthrough.fmu")
    sim = sphere_cosim.Simulation(fmu, stop_time=1, step_size=0.1, output=["Float64_continuous_output"])
    sim.initialize()
    u = 0.0
    while True:
        y = sim.get("Float64_continuous_output")
        u += 0.5 * (1.0 - y)
        sim.set("Float64_continuous_input", u)
        if not sim.step():
            break
    assert abs(sim.get("Float64_continuous_output") - 1.0) < 2e-3
    assert len(sim.result()) == 11
    sim.terminate()


def test_inspect_gives_a_systems_components_connections_starts_and_order():
    system = sphere_cosim.inspect(SSP)
    assert [c.name for c in system.components] == ["plant", "controller"]
    assert system.components[0].model.model_identifier == "SpherePlant"
    assert ("controller.motor1_speed", "plant.motor1_speed") in [(c.start, c.end) for c in system.connections]
    assert any(s.name == "plant.x0" and s.value == "2.5" for s in system.start_values)
    assert [s.instances for s in system.order] == [["plant"], ["controller"]]
    assert not any(s.is_loop for s in system.order)


def test_errors_are_cosim_errors_with_cosims_message():
    with pytest.raises(CosimError, match="unknown variable `plant.nope`") as caught:
        sphere_cosim.simulate(SSP, stop_time=1, start_values={"plant.nope": 1})
    assert "SpherePlant has:" in caught.value.message
    with pytest.raises(CosimError, match="unknown keyword argument `stop`"):
        sphere_cosim.Simulation(SSP, stop=1)
    with pytest.raises(CosimError, match="nothing.ssp does not exist"):
        sphere_cosim.simulate(ROOT / "nothing.ssp")


def test_an_isolated_crash_is_a_cosim_error_naming_the_fmu_the_call_and_the_time(tmp_path_factory):
    from test_isolation import CRASHY_XML, SEGFAULT
    from made_fmus import build_library, pack
    folder = tmp_path_factory.mktemp("crashy")
    crashy = pack(build_library("crashy.c", folder, "Crashy"), CRASHY_XML, folder, "Crashy", fmi_version="2.0")
    with pytest.raises(CosimError) as caught:
        sphere_cosim.simulate(crashy, step_size=0.01, start_values={"fault": SEGFAULT}, isolate=True)
    e = caught.value
    assert "fmi2DoStep at t = 1 failed" in e.message and "SIGSEGV" in e.message, e.message
    assert (e.instance, e.function, e.time) == ("Crashy", "fmi2DoStep", 1.0)
    # The interpreter survived, and a run after it works.
    assert sphere_cosim.simulate(SSP, stop_time=0.1)["time"][-1] == 0.1


def test_ctrl_c_stops_a_run_between_steps(tmp_path):
    script = tmp_path / "long.py"
    script.write_text(
        "import sys, sphere_cosim\n"
        "print('started', flush=True)\n"
        "try:\n"
        f"    sphere_cosim.simulate({str(SSP)!r}, stop_time=1e5, step_size=0.001, output=[])\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(3)\n")
    p = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.0)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=20)
    assert p.returncode == 3 and "interrupted" in out
    assert time.monotonic() - sent < 5


def test_the_gil_is_released_while_fmus_run():
    ticks = []
    done = threading.Event()

    def run():
        # About 0.3 s of stepping (0.5 us a step): long against the main thread's 1 ms ticks.
        sphere_cosim.simulate(SSP, stop_time=600, step_size=0.001, output=[])
        done.set()

    t = threading.Thread(target=run)
    t.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    t.join()
    # The main thread ran all along (with the GIL held by the run it would have ticked once or twice).
    assert len(ticks) > 50, len(ticks)


def dahlquist_cases(n):
    return [{"k": 0.5 + i / n} for i in range(n)]


def test_a_sweep_gives_each_cases_own_run_in_the_cases_order():
    fmu = thirdparty("reference-fmus/Dahlquist.fmu")
    cases = dahlquist_cases(12)
    one = sphere_cosim.sweep(fmu, cases, jobs=1, stop_time=2)
    two = sphere_cosim.sweep(fmu, cases, jobs=3, stop_time=2)
    assert one.equals(two)
    assert list(one["status"]) == ["ok"] * 12
    for i in (0, 7, 11):
        alone = sphere_cosim.simulate(fmu, stop_time=2, start_values=cases[i])
        assert one["x"].iloc[i] == alone["x"][-1]
    peak = sphere_cosim.sweep(fmu, cases[:3], stop_time=2, reduce=np.min)
    assert peak["x"].iloc[0] == sphere_cosim.simulate(fmu, stop_time=2, start_values=cases[0])["x"].min()


def test_a_failing_case_is_a_row_and_the_others_run():
    import pandas as pd
    fmu = thirdparty("reference-fmus/Dahlquist.fmu")
    cases = pd.DataFrame({"k": [1.0, 2.0, 3.0], "nope": [math.nan, 1.0, math.nan]}, index=["a", "b", "c"])
    result = sphere_cosim.sweep(fmu, cases, stop_time=1)
    assert list(result.index) == ["a", "b", "c"]
    assert list(result["status"]) == ["ok", "error", "ok"]
    assert "unknown variable `Dahlquist.nope`" in result.loc["b", "message"]
    assert result.loc["c", "x"] == sphere_cosim.simulate(fmu, stop_time=1, start_values={"k": 3.0})["x"][-1]


@pytest.mark.slow
def test_a_dask_sweep_of_200_cases_gives_the_local_result_exactly():
    from dask.distributed import Client, LocalCluster
    fmu = thirdparty("reference-fmus/Dahlquist.fmu")
    cases = dahlquist_cases(200)
    local = sphere_cosim.sweep(fmu, cases, stop_time=2, jobs=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        distributed = sphere_cosim.sweep(fmu, cases, stop_time=2, client=client)
    assert list(local["status"]) == ["ok"] * 200
    assert distributed.equals(local)


@pytest.mark.slow
def test_the_readmes_example_runs(tmp_path):
    """The README's Python example as a user runs it from the repository (a Dask cluster of its own)."""
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## `cosim` from Python"):]
    code = section[section.index("```python\n") + len("```python\n"):]
    code = code[:code.index("```")]
    (tmp_path / "target").symlink_to(ROOT / "target")
    script = tmp_path / "example.py"
    script.write_text("if __name__ == '__main__':\n" + "".join(f"    {line}\n" for line in code.splitlines())
                      + "    print(table.to_string())\n")
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, MPLBACKEND="Agg"))
    assert p.returncode == 0, p.stderr[-3000:]
    assert (tmp_path / "path.png").stat().st_size > 10_000
    lines = p.stdout.strip().splitlines()
    assert len(lines) == 10 and all(" ok " in line for line in lines[1:]), p.stdout


def test_a_sweep_of_an_fmu_allowed_once_per_process_runs_its_cases_one_at_a_time(tmp_path):
    """tests/c/burner.c counts the instances alive in the process: with canBeInstantiatedOnlyOncePerProcess
    the threads of a sweep never hold two at once (two Simulations alive at once show that the count tells)."""
    from made_fmus import burner_fmu
    once = burner_fmu(tmp_path / "once", once=True)
    many = burner_fmu(tmp_path / "many")
    cases = [{"k": 1 + i / 10, "work": 50} for i in range(8)]
    solo = sphere_cosim.sweep(once, cases, jobs=2, stop_time=0.1, step_size=0.01, output=["peers", "y"])
    assert list(solo["status"]) == ["ok"] * 8 and set(solo["peers"]) == {0.0}
    assert solo.equals(sphere_cosim.sweep(once, cases, jobs=1, stop_time=0.1, step_size=0.01, output=["peers", "y"]))
    # The count tells: two instances alive at once see each other.
    first = sphere_cosim.Simulation(many, stop_time=0.1, step_size=0.01, output=["peers"])
    second = sphere_cosim.Simulation(many, stop_time=0.1, step_size=0.01, output=["peers"])
    first.initialize(), second.initialize()
    assert (first.get("peers"), second.get("peers")) == (0.0, 1.0)
    first.terminate(), second.terminate()


@pytest.mark.parametrize("folder", ["reference-fmus", "reference-fmus-3"])
def test_inputs_set_between_steps_of_a_model_exchange_fmu_are_an_event(folder):
    """Feedthrough as Model Exchange: discrete inputs may be set in Event Mode only (the Reference FMUs
    refuse them in Continuous-Time Mode: "Illegal call sequence"), so a set between steps is an event at
    that time, as an exchange's; the outputs follow from the next point on."""
    fmu = thirdparty(f"{folder}/Feedthrough.fmu")
    sim = sphere_cosim.Simulation(fmu, interface="me", stop_time=1, step_size=0.25,
                                  output=["Float64_continuous_output", "Int32_output"])
    sim.initialize()
    for k, u in enumerate([0.5, -2.0, 3.25, 7.0]):
        sim.set("Float64_continuous_input", u)
        sim.set("Int32_input", k + 10)
        sim.step()
        assert (sim.get("Float64_continuous_output"), sim.get("Int32_output")) == (u, k + 10), k
    sim.terminate()
    assert list(sim.result()["Float64_continuous_output"]) == [0.5, -2.0, 3.25, 7.0, 7.0]
    assert list(sim.result()["Int32_output"]) == [10, 11, 12, 13, 13]


def test_inputs_set_between_steps_drive_a_model_exchange_plant_as_they_drive_the_exact_step(plant_fmu):
    """The sphere plant as Model Exchange and as Co-Simulation (its exact step), motors set from Python at
    every point: the same path within the solver's tolerance."""
    def path(interface):
        sim = sphere_cosim.Simulation(plant_fmu, interface=interface, relative_tolerance=1e-10, stop_time=2,
                                      step_size=0.1, output=["x", "y", "psi"])
        sim.initialize()
        k = 0
        while True:
            sim.set("motor1_speed", 1.0 + 0.5 * math.sin(k))
            sim.set("motor2_speed", 0.8 * math.cos(2 * k))
            k += 1
            if not sim.step():
                break
        sim.terminate()
        return sim.result()
    me, cs = path("me"), path("cs")
    assert len(me) == len(cs) == 21
    for v in ("x", "y", "psi"):
        assert np.max(np.abs(me[v] - cs[v])) < 1e-7, v
