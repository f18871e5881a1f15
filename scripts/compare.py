#!/usr/bin/env python3
"""Time the same co-simulation (circle, SphereRobot.ssp, Gauss-Seidel or parallel as each tool does)
with our master, an FMPy FMU2Slave loop and libcosim, in one run, and write BENCHMARKS.md.

Run by hand after ./run.sh (the FMUs and cosim must be built) and `cargo bench` (for the per-step
criterion medians):  .venv/bin/python scripts/compare.py [--repeats 5]
"""
import argparse
import json
import math
import os
import pathlib
import platform
import re
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
FMU = ROOT / "target" / "fmu"
COSIM = pathlib.Path(os.environ.get("COSIM_BINARY") or ROOT / "target" / "release" / "cosim")


def ours(stop, h):
    # Pinned like libcosim; nothing recorded (no --out), as the FMPy loop and libcosim record nothing.
    out = subprocess.run(["taskset", "-c", "0", str(COSIM), "run", str(FMU / "SphereRobot.ssp"), "--stop",
                          str(stop), "--step", str(h)], capture_output=True, text=True, check=True).stdout
    return float(re.search(r"in (\d+) ns per step", out).group(1))


def fmpy_loop(stop, h):
    import tempfile
    from sphere import open_slave
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        plant, pv = open_slave(str(FMU / "SpherePlant.fmu"), tmp, "SpherePlant", "p")
        ctrl, cv = open_slave(str(FMU / "SphereController.fmu"), tmp, "SphereController", "c")
        for f in (plant, ctrl):
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
            f.exitInitializationMode()
        q_p, q_c = [pv[v] for v in ("x", "y", "psi", "beta")], [cv[v] for v in ("x", "y", "psi", "beta")]
        u_c, u_p = [cv["motor1_speed"], cv["motor2_speed"]], [pv["motor1_speed"], pv["motor2_speed"]]
        n = round(stop / h)
        started = time.perf_counter()
        for k in range(n):
            t = k * h
            ctrl.setReal(q_c, plant.getReal(q_p))
            plant.setReal(u_p, ctrl.getReal(u_c))
            ctrl.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            plant.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        elapsed = time.perf_counter() - started
        for f in (plant, ctrl):
            f.terminate()
            f.freeInstance()
    return elapsed / n * 1e9


LIBCOSIM = """
import sys, time
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
log_output_level(CosimLogLevel.ERROR)
stop, h = float(sys.argv[2]), float(sys.argv[3])
ex = CosimExecution.from_ssp_file(ssp_path=sys.argv[1], step_size=round(h * 1e9))
started = time.perf_counter()
ex.simulate_until(target_time=round(stop * 1e9))
print((time.perf_counter() - started) / round(stop / h) * 1e9)
"""


def libcosim(stop, h):
    # Pinned to one CPU: unpinned, libcosim's thread hand-offs dominate on this 2-core machine.
    out = subprocess.run(["taskset", "-c", "0", sys.executable, "-c", LIBCOSIM, str(FMU / "SphereRobot.ssp"),
                          str(stop), str(h)], capture_output=True, text=True, check=True).stdout
    return float(out.strip().splitlines()[-1])


def criterion_medians():
    rows = []
    for est in sorted((ROOT / "target" / "criterion").glob("**/new/estimates.json")):
        bench = est.parent.parent.relative_to(ROOT / "target" / "criterion")
        median = json.loads(est.read_text())["median"]["point_estimate"]
        rows.append((str(bench), median))
    return rows


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=7)
    args = p.parse_args()
    table = []
    for h in (0.01, 0.001):
        # The Python loop at h = 0.001 runs 30 s of the scenario: ns per step is what is compared.
        # Ours runs 3x10^5 steps at both h: a 7 ms run is dominated by its warm-up (cold caches and
        # branch predictors after the previous tool's process).
        stops = {"ours": 3000.0 if h == 0.01 else 300.0, "fmpy": 300.0 if h == 0.01 else 30.0, "libcosim": 300.0}
        tools = (("ours", ours), ("fmpy", fmpy_loop), ("libcosim", libcosim))
        samples = {name: [] for name, _ in tools}
        # Round robin: this VM's speed drifts over minutes, and drift then affects all tools alike.
        for _ in range(args.repeats):
            for name, fn in tools:
                # Let the kernel finish cleaning up after the previous process (it works on CPU 0 too).
                time.sleep(1.0)
                samples[name].append(fn(stops[name], h))
        results = {name: statistics.median(v) for name, v in samples.items()}
        for name, v in samples.items():
            print(f"h={h} {name}: median {results[name]:.0f} ns/step over {len(v)} runs "
                  f"(min {min(v):.0f}, max {max(v):.0f})", flush=True)
        table.append((h, results))
    import fmpy
    import libcosimpy
    rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    lines = [
        "# Benchmarks",
        "",
        "Written by `scripts/compare.py` (run by hand; not part of CI's pass/fail).",
        "",
        f"Machine: {os.cpu_count()} CPUs, {cpu}; {platform.platform()}. {rustc}; Python {platform.python_version()}, "
        f"FMPy {fmpy.__version__}, libcosimpy {getattr(libcosimpy, '__version__', '0.0.6')}.",
        "",
        "Method: the `circle` system of `target/fmu/SphereRobot.ssp` (plant + controller), median of 7 runs (taken",
        "round robin across the tools, since this VM's speed drifts over minutes) of",
        "the stepping loop alone (loading excluded), nothing recorded by any tool. Ours: `cosim run` without `--out`",
        "(its own loop timing), pinned to one CPU with `taskset -c 0` like libcosim.",
        "FMPy: a Python loop over `FMU2Slave` in the same order (Gauss-Seidel). libcosim: `simulate_until` on the",
        "SSP through libcosimpy, pinned to one CPU with `taskset -c 0` (it steps FMUs in parallel).",
        "",
        "| h [s] | ours [ns/step] | FMPy loop [ns/step] | libcosim [ns/step] | FMPy / ours | libcosim / ours |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for h, r in table:
        lines.append(f"| {h} | {r['ours']:.0f} | {r['fmpy']:.0f} | {r['libcosim']:.0f} | "
                     f"{r['fmpy'] / r['ours']:.1f}x | {r['libcosim'] / r['ours']:.1f}x |")
    crit = criterion_medians()
    if crit:
        lines += ["", "## Criterion medians (`cargo bench`)", "", "| benchmark | median [ns] |", "|---|---:|"]
        lines += [f"| {name} | {median:.1f} |" for name, median in crit]
    # A hand-written analysis after the tables is kept when the tables are regenerated.
    path = ROOT / "BENCHMARKS.md"
    kept = ""
    if path.exists() and "\n## Where the time goes" in path.read_text():
        kept = path.read_text()[path.read_text().index("\n## Where the time goes"):]
    path.write_text("\n".join(lines) + "\n" + kept)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
