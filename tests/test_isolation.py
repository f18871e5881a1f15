"""FMUs out of the master's process (`--isolate`, `--remote`): an isolated run writes the
in-process CSV byte for byte; a worker that crashes, exits, hangs past --timeout or is killed ends
the run with one message naming the instance, the model, the call, the time and what happened, and
every row computed before it is kept; no worker outlives its master; sweeps go on past crashed
cases; `cosim serve` runs instances for a master on another host (here: loopback)."""
import csv
import os
import pathlib
import re
import signal
import subprocess
import time
import zipfile

import pytest
from made_fmus import build_library, pack
from test_model_exchange import write_ssd
from thirdparty_data import thirdparty

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU = ROOT / "target" / "fmu"

CRASHY_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Crashy" guid="{crashy}" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Crashy" canHandleVariableCommunicationStepSize="true"
                canBeInstantiatedOnlyOncePerProcess="true"/>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="exact">
      <Real start="1"/></ScalarVariable>
    <ScalarVariable name="fault" valueReference="1" causality="parameter" variability="fixed"><Integer start="0"/>
      </ScalarVariable>
    <ScalarVariable name="at" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/>
      </ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1" dependencies=""/></Outputs></ModelStructure>
</fmiModelDescription>"""

SEGFAULT, ABORT, EXIT, HANG, LOG_THEN_SEGFAULT, CHATTER = 1, 2, 3, 4, 5, 6

# The same binary with its String variables declared: `text` out, `size` its length, `inbox` in.
CHATTY_XML = CRASHY_XML.replace('modelName="Crashy"', 'modelName="Chatty"').replace(
    "</ModelVariables>",
    """<ScalarVariable name="text" valueReference="3" causality="output" variability="discrete"><String/>
      </ScalarVariable>
    <ScalarVariable name="size" valueReference="4" causality="parameter" variability="fixed"><Integer start="0"/>
      </ScalarVariable>
    <ScalarVariable name="inbox" valueReference="5" causality="input" variability="discrete"><String start=""/>
      </ScalarVariable>
  </ModelVariables>""").replace('<Unknown index="1" dependencies=""/>',
                               '<Unknown index="1" dependencies=""/><Unknown index="4" dependencies=""/>')


@pytest.fixture(scope="module")
def chatty(tmp_path_factory):
    """tests/c/crashy.c with its String variables declared."""
    folder = tmp_path_factory.mktemp("chatty")
    return pack(build_library("crashy.c", folder, "Crashy"), CHATTY_XML, folder, "Crashy", fmi_version="2.0")


@pytest.fixture(scope="module")
def crashy(tmp_path_factory):
    """tests/c/crashy.c: fails inside the first fmi2DoStep from t = `at` (1 s) as `fault` says."""
    folder = tmp_path_factory.mktemp("crashy")
    return pack(build_library("crashy.c", folder, "Crashy"), CRASHY_XML, folder, "Crashy", fmi_version="2.0")


def run(cosim, *args, timeout=120):
    return subprocess.run([cosim, "run", *map(str, args)], capture_output=True, text=True, timeout=timeout)


def rows(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def children(pid):
    """The processes whose parent is `pid`."""
    found = []
    for entry in pathlib.Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            # The command may hold spaces and parentheses: the parent follows the last ')'.
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def alive(pid):
    try:
        state = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def wait_for(condition, seconds=20):
    until = time.monotonic() + seconds
    while time.monotonic() < until:
        if condition():
            return True
        time.sleep(0.05)
    return False


@pytest.mark.parametrize("fault,extra,says", [
    (SEGFAULT, [], "the worker process was killed by SIGSEGV (segmentation fault: an invalid memory access)"),
    (ABORT, [], "the worker process was killed by SIGABRT (abort)"),
    (EXIT, [], "the worker process exited with status 3"),
    (HANG, ["--timeout", "3"], "it did not return within 3 s (--timeout): the worker process was killed"),
    (LOG_THEN_SEGFAULT, [], "the worker process was killed by SIGSEGV"),
], ids=["segfault", "abort", "exit", "hang", "logs-then-segfault"])
def test_a_fault_in_an_isolated_fmu_ends_the_run_with_one_message_and_every_row_kept(cosim, crashy, tmp_path, fault,
                                                                                     extra, says):
    out = tmp_path / "run.csv"
    p = run(cosim, crashy, "--step", "0.01", "--set", f"fault={fault}", "--out", out, "--isolate", *extra)
    assert p.returncode == 1, p.stderr
    errors = [line for line in p.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, p.stderr
    assert "Crashy (Crashy): fmi2DoStep at t = 1 failed: " + says in errors[0], p.stderr
    assert f"the rows computed so far are in {out}" in errors[0]
    table = rows(out)
    # t = 0 ... 1: every point before the step that failed.
    assert len(table) == 102 and float(table[-1][0]) == 1.0, table[-3:]
    if fault == LOG_THEN_SEGFAULT:
        assert "the FMU logged:\n    [WARN] [logStatusWarning] about to crash at t = 1" in p.stderr, p.stderr
    else:
        assert "(the FMU logged nothing)" in p.stderr


def test_a_worker_killed_from_outside_is_a_fault_and_named_so(cosim, crashy, tmp_path):
    out = tmp_path / "run.csv"
    master = subprocess.Popen([cosim, "run", str(crashy), "--set", f"fault={HANG}", "--out", str(out), "--isolate"],
                              stderr=subprocess.PIPE, text=True)
    try:
        assert wait_for(lambda: children(master.pid)), "no worker started"
        (worker,) = children(master.pid)
        # Wait until it hangs in its step at t = 1 (it then takes its whole CPU).
        time.sleep(1.0)
        os.kill(worker, signal.SIGKILL)
        _, stderr = master.communicate(timeout=30)
    finally:
        master.kill()
    assert master.returncode == 1, stderr
    assert "Crashy (Crashy): fmi2DoStep at t = 1 failed: the worker process was killed by SIGKILL (killed)" in stderr
    assert len(rows(out)) == 102


@pytest.mark.parametrize("fault,status,says", [
    (SEGFAULT, -signal.SIGSEGV, "cosim: Crashy crashed in fmi2DoStep at t = 1: SIGSEGV (segmentation fault"),
    (ABORT, -signal.SIGABRT, "cosim: Crashy crashed in fmi2DoStep at t = 1: SIGABRT (abort)"),
    (EXIT, 3, "cosim: Crashy called exit() in fmi2DoStep at t = 1"),
], ids=["segfault", "abort", "exit"])
def test_without_isolation_a_crash_still_says_where_and_that_isolation_survives_it(cosim, crashy, tmp_path, fault,
                                                                                   status, says):
    p = run(cosim, crashy, "--set", f"fault={fault}", "--out", tmp_path / "run.csv")
    # The process dies as the FMU made it die: the signal (or the exit status) is the master's.
    assert p.returncode == status, p.stderr
    (line,) = [line for line in p.stderr.splitlines() if line.startswith("cosim: ")]
    assert line.startswith(says) and "with --isolate" in line, line


def test_no_worker_outlives_its_master_even_when_the_master_is_killed(cosim, crashy, tmp_path):
    ssd = write_ssd(tmp_path / "two.ssd", [("a", crashy, None, {"fault": ("Integer", HANG)}),
                                           ("b", FMU / "SpherePlant.fmu", None, {})])
    master = subprocess.Popen([cosim, "run", str(ssd), "--stop", "2", "--step", "0.01", "--isolate"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert wait_for(lambda: len(children(master.pid)) == 2), children(master.pid)
        workers = children(master.pid)
        time.sleep(0.5)
        master.send_signal(signal.SIGKILL)
        master.wait(timeout=10)
    finally:
        master.kill()
    assert wait_for(lambda: not any(alive(w) for w in workers), seconds=10), [w for w in workers if alive(w)]


def test_a_run_that_ends_normally_leaves_no_worker_behind(cosim, tmp_path):
    master = subprocess.Popen([cosim, "-q", "run", str(FMU / "SphereRobot.ssp"), "--stop", "1", "--step", "0.01",
                               "--isolate", "--out", str(tmp_path / "run.csv")])
    seen = set()
    while master.poll() is None:
        seen.update(children(master.pid))
        time.sleep(0.01)
    assert master.returncode == 0
    assert not [w for w in seen if alive(w)]


def test_an_fmu_allowed_once_per_process_runs_twice_with_each_instance_in_a_worker(cosim, crashy, tmp_path):
    ssd = write_ssd(tmp_path / "twice.ssd", [("a", crashy, None, {}), ("b", crashy, None, {})])
    p = run(cosim, ssd, "--stop", "0.5", "--step", "0.1", "--out", tmp_path / "in.csv")
    assert p.returncode == 1 and 'canBeInstantiatedOnlyOncePerProcess="true"' in p.stderr, p.stderr
    # One in this process and one in a worker is as good as one in each.
    for isolate in (["--isolate"], ["--isolate", "b"]):
        p = run(cosim, ssd, "--stop", "0.5", "--step", "0.1", "--out", tmp_path / "iso.csv", *isolate)
        assert p.returncode == 0, p.stderr
        table = rows(tmp_path / "iso.csv")
        assert table[0] == ["time", "a.x", "b.x"] and len(table) == 7
        assert all(r[1] == r[2] for r in table[1:])
    p = run(cosim, ssd, "--stop", "0.5", "--isolate", "c")
    assert p.returncode == 1 and "--isolate/--remote" in p.stderr and "c" in p.stderr, p.stderr


def same_csv(cosim, system, tmp_path, *extra, isolate=("--isolate",)):
    """`cosim run` of `system` in process and isolated: byte for byte the same CSV."""
    here, there = tmp_path / "here.csv", tmp_path / "there.csv"
    for out, more in ((here, []), (there, list(isolate))):
        p = subprocess.run([cosim, "-q", "run", str(system), "--out", str(out), *map(str, extra), *more],
                           capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr
    assert here.read_bytes() == there.read_bytes()
    return here


REFERENCE_2 = ["BouncingBall", "Dahlquist", "Feedthrough", "Resource", "Stair", "VanDerPol"]
REFERENCE_3 = REFERENCE_2 + ["Clocks", "StateSpace"]


@pytest.mark.parametrize("folder,name", [("reference-fmus", n) for n in REFERENCE_2]
                         + [("reference-fmus-3", n) for n in REFERENCE_3])
def test_every_reference_fmu_isolated_writes_the_in_process_csv(cosim, tmp_path, folder, name):
    fmu = thirdparty(f"{folder}/{name}.fmu")
    same_csv(cosim, fmu, tmp_path, "--stop", "3")


@pytest.mark.parametrize("folder,name,interface", [
    ("reference-fmus", "BouncingBall", "me"), ("reference-fmus", "VanDerPol", "me"),
    ("reference-fmus-3", "BouncingBall", "me"), ("reference-fmus-3", "Dahlquist", "me"),
    ("reference-fmus-3", "Clocks", "se"),
])
def test_model_exchange_and_scheduled_execution_isolated_write_the_in_process_csv(cosim, tmp_path, folder, name,
                                                                                  interface):
    """The solver stays in the master and its calls go to the worker (Model Exchange); the clocks'
    partitions are activated in the worker (Scheduled Execution)."""
    fmu = thirdparty(f"{folder}/{name}.fmu")
    same_csv(cosim, fmu, tmp_path, "--stop", "3", "--interface", f"{name}={interface}")


def test_roberts_stiff_isolated_writes_the_in_process_csv(cosim, tmp_path):
    fmu = thirdparty("reference-fmus-3/Roberts.fmu")
    same_csv(cosim, fmu, tmp_path, "--stop", "40", "--step", "4", "--interface", "Roberts=me", "--solver", "bdf")


@pytest.mark.parametrize("system", [FMU / "SphereRobot.ssp", FMU / "fmi3" / "SphereRobot.ssp"], ids=["fmi2", "fmi3"])
@pytest.mark.parametrize("isolate", [("--isolate",), ("--isolate", "plant")], ids=["both", "plant"])
def test_the_sphere_robot_isolated_writes_the_in_process_csv(cosim, tmp_path, system, isolate):
    here = same_csv(cosim, system, tmp_path, "--stop", "2", "--step", "0.01", isolate=isolate)
    assert len(rows(here)) == 202


def test_a_mixed_fmi2_fmi3_chain_with_the_middle_fmu_isolated_writes_the_in_process_csv(cosim, tmp_path):
    ft2 = thirdparty("reference-fmus/Feedthrough.fmu")
    ft3 = thirdparty("reference-fmus-3/Feedthrough.fmu")
    connections = "".join(
        f'<ssd:Connection startElement="{a}" startConnector="{o}" endElement="{b}" endConnector="{i}"/>'
        for a, b in (("a", "b"), ("b", "c"))
        for o, i in (("Float64_continuous_output", "Float64_continuous_input"), ("Int32_output", "Int32_input"),
                     ("Boolean_output", "Boolean_input"), ("String_output", "String_input")))
    starts = {"Float64_continuous_input": ("Real", 0.5), "Int32_input": ("Integer", 7),
              "String_input": ("String", "through a worker")}
    ssd = write_ssd(tmp_path / "chain.ssd", [("a", ft2, None, starts), ("b", ft3, None, {}), ("c", ft2, None, {})],
                    connections)
    here = same_csv(cosim, ssd, tmp_path, "--stop", "1", "--step", "0.1", isolate=("--isolate", "b"))
    assert "through a worker" in here.read_text()


def sweep_system(crashy, folder):
    """SphereRobot.ssp with a Crashy beside plant and controller (unconnected): a case sets its fault."""
    ssp = folder / "WithCrashy.ssp"
    with zipfile.ZipFile(FMU / "SphereRobot.ssp") as src, zipfile.ZipFile(ssp, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "SystemStructure.ssd":
                data = data.decode().replace(
                    "<ssd:Elements>",
                    '<ssd:Elements><ssd:Component name="crashy" source="resources/Crashy.fmu"/>', 1).encode()
            dst.writestr(item, data)
        dst.write(crashy, "resources/Crashy.fmu")
    return ssp


def write_cases(path, faults):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "scenario", "stop", "step", "controller.fbeta", "crashy.fault"])
        for k, fault in enumerate(faults):
            w.writerow([f"c{k:02d}", "circle" if k % 2 else "line", "2", "0.01", 4 + k * 0.05, fault])
    return path


def read_results(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_a_sweep_of_fifty_cases_goes_on_past_three_crashes_and_a_hang(cosim, crashy, tmp_path):
    ssp = sweep_system(crashy, tmp_path)
    faults = [0] * 50
    faults[3], faults[17], faults[31], faults[40] = SEGFAULT, ABORT, EXIT, HANG
    cases = write_cases(tmp_path / "cases.csv", faults)
    p = subprocess.run([cosim, "-q", "sweep", str(cases), "--out", str(tmp_path / "iso.csv"), "--ssp", str(ssp),
                        "--jobs", "2", "--isolate", "--timeout", "5"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    results = read_results(tmp_path / "iso.csv")
    assert [r["case"] for r in results] == [f"c{k:02d}" for k in range(50)]
    status = {r["case"]: r["status"] for r in results}
    assert [c for c, s in status.items() if s != "ok"] == ["c03", "c17", "c31", "c40"], (status, results)
    assert (status["c03"], status["c17"], status["c31"], status["c40"]) == ("crashed", "crashed", "crashed", "timeout")
    messages = {r["case"]: r["message"] for r in results}
    assert "crashy (Crashy): fmi2DoStep at t = 1 failed: the worker process was killed by SIGSEGV" in messages["c03"]
    assert "exited with status 3" in messages["c31"] and "within 5 s (--timeout)" in messages["c40"]
    # The cases that ran are as they are in process (faults off: the same metrics, digit for digit).
    clean = write_cases(tmp_path / "clean.csv", [0] * 50)
    subprocess.run([cosim, "-q", "sweep", str(clean), "--out", str(tmp_path / "in.csv"), "--ssp", str(ssp),
                    "--jobs", "2"], check=True, timeout=600)
    here = {r["case"]: r for r in read_results(tmp_path / "in.csv")}
    for r in results:
        if r["status"] == "ok":
            assert r == here[r["case"]]


def serve(cosim, token, *extra):
    """`cosim serve` on a free loopback port: the process and its address."""
    env = dict(os.environ, COSIM_TOKEN=token)
    server = subprocess.Popen([cosim, "serve", "--listen", "127.0.0.1:0", *extra], stderr=subprocess.PIPE, text=True,
                              env=env)
    line = server.stderr.readline()
    found = re.search(r"serving FMU instances on (\S+)", line)
    assert found, line
    return server, found.group(1)


def test_a_remote_instance_through_cosim_serve_writes_the_in_process_csv(cosim, tmp_path):
    server, address = serve(cosim, "s3cret")
    try:
        env = dict(os.environ, COSIM_TOKEN="s3cret")
        system = FMU / "SphereRobot.ssp"
        for out, extra in ((tmp_path / "here.csv", []), (tmp_path / "remote.csv", ["--remote", f"plant={address}"])):
            subprocess.run([cosim, "-q", "run", str(system), "--stop", "2", "--step", "0.01", "--out", str(out),
                            *extra], check=True, env=env, timeout=120)
        assert (tmp_path / "here.csv").read_bytes() == (tmp_path / "remote.csv").read_bytes()
        # A master without the host's token is turned away, by name.
        env["COSIM_TOKEN"] = "wrong"
        p = subprocess.run([cosim, "run", str(system), "--stop", "0.1", "--remote", f"plant={address}"],
                           capture_output=True, text=True, env=env, timeout=60)
        assert p.returncode == 1 and "the token is not this host's" in p.stderr, p.stderr
    finally:
        server.kill()
        server.wait()


def test_a_lost_connection_to_a_remote_instance_is_a_fault_with_every_row_kept(cosim, crashy, tmp_path):
    server, address = serve(cosim, "t0ken")
    try:
        out = tmp_path / "run.csv"
        master = subprocess.Popen([cosim, "run", str(crashy), "--set", f"fault={HANG}", "--out", str(out),
                                   "--remote", f"Crashy={address}"], stderr=subprocess.PIPE, text=True,
                                  env=dict(os.environ, COSIM_TOKEN="t0ken"))
        assert wait_for(lambda: children(server.pid)), "the server started no worker"
        time.sleep(1.0)
        for worker in children(server.pid):
            os.kill(worker, signal.SIGKILL)
        _, stderr = master.communicate(timeout=30)
        assert master.returncode == 1, stderr
        assert f"Crashy (Crashy): fmi2DoStep at t = 1 failed: the connection to {address} was lost" in stderr
        assert len(rows(out)) == 102
    finally:
        server.kill()
        server.wait()


def test_cosim_serve_needs_a_token_from_the_environment(cosim):
    env = {k: v for k, v in os.environ.items() if k != "COSIM_TOKEN"}
    p = subprocess.run([cosim, "serve", "--listen", "127.0.0.1:0"], capture_output=True, text=True, env=env,
                       timeout=30)
    assert p.returncode == 1 and "COSIM_TOKEN" in p.stderr, p.stderr


@pytest.mark.slow
def test_a_worker_running_the_plant_under_valgrind_has_no_errors(cosim, tmp_path):
    log = tmp_path / "valgrind.%p.log"
    env = dict(os.environ, COSIM_WORKER_WRAPPER=f"valgrind --error-exitcode=99 --leak-check=full "
                                                f"--errors-for-leak-kinds=definite --log-file={log}")
    here = tmp_path / "here.csv"
    subprocess.run([cosim, "-q", "run", str(FMU / "SphereRobot.ssp"), "--stop", "0.2", "--step", "0.01", "--out",
                    str(here)], check=True, timeout=120)
    out = tmp_path / "valgrind.csv"
    subprocess.run([cosim, "-q", "run", str(FMU / "SphereRobot.ssp"), "--stop", "0.2", "--step", "0.01", "--out",
                    str(out), "--isolate", "plant"], check=True, env=env, timeout=600)
    assert out.read_bytes() == here.read_bytes()
    (report,) = tmp_path.glob("valgrind.*.log")
    text = report.read_text()
    assert "ERROR SUMMARY: 0 errors" in text, text[-3000:]
    assert "definitely lost: 0 bytes" in text or "no leaks are possible" in text, text[-3000:]


@pytest.mark.slow
def test_the_dask_sweep_with_isolate_goes_on_past_a_crash_and_a_hang(cosim, crashy, tmp_path):
    from dask.distributed import Client, LocalCluster
    from test_dask_sweep import load_driver
    ssp = sweep_system(crashy, tmp_path)
    faults = [0, SEGFAULT, 0, 0, HANG, 0]
    cases = write_cases(tmp_path / "cases.csv", faults)
    local = tmp_path / "local.csv"
    subprocess.run([cosim, "-q", "sweep", str(cases), "--out", str(local), "--ssp", str(ssp), "--jobs", "1",
                    "--isolate", "--timeout", "5"], check=True, timeout=300)
    distributed = tmp_path / "dask.csv"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        load_driver().sweep(cases, distributed, client, cosim, str(ssp), 3, ["--isolate", "--timeout", "5"])
    results = read_results(distributed)
    assert [r["status"] for r in results] == ["ok", "crashed", "ok", "ok", "timeout", "ok"]
    # Each chunk's cases as the local sweep has them (a message names the worker's own files, so
    # only the cases that ran are compared whole).
    here = read_results(local)
    assert [r for r in results if r["status"] == "ok"] == [r for r in here if r["status"] == "ok"]


@pytest.mark.parametrize("transport", ["ring", "pipes"])
def test_a_large_set_while_the_worker_logs_a_lot_does_not_deadlock(cosim, chatty, tmp_path, transport):
    """An FMI 2.0 step is sent without waiting for its reply. b's next input (300 kB, more than
    either channel holds) is set while b's step logs 320 kB: sent at once, each side would wait
    for the other to read. Nothing reads b's outputs (no --out), so nothing else waits first."""
    ssd = write_ssd(tmp_path / "talk.ssd",
                    [("a", chatty, None, {"size": ("Integer", 300_000)}),
                     ("b", chatty, None, {"fault": ("Integer", CHATTER), "at": ("Real", 0.0)})],
                    '<ssd:Connection startElement="a" startConnector="text" endElement="b" endConnector="inbox"/>')
    p = subprocess.run([cosim, "-q", "run", str(ssd), "--stop", "0.05", "--step", "0.01", "--isolate",
                        "--timeout", "20"], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "COSIM_TRANSPORT": transport})
    assert p.returncode == 0, p.stderr[-2000:]


def test_a_timeout_too_long_for_a_duration_is_refused_by_name(cosim, crashy):
    p = subprocess.run([cosim, "run", str(crashy), "--isolate", "--timeout", "1e300"], capture_output=True, text=True)
    assert p.returncode != 0 and "--timeout 1e300: too long" in p.stderr and "panicked" not in p.stderr, p.stderr
