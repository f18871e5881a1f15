#!/usr/bin/env python3
"""Parallel stepping and scale, in one run, round robin, printed as Markdown for BENCHMARKS.md.

1. Threads: 8 compute-bound FMUs (tests/c/burner.c, about 1.5 ms a step for all 8 here), as 8 independent
   instances in Gauss-Seidel order and as a ring under --jacobi, at --threads 1 and 2; and
   target/fmu/SphereRobot.ssp (two light FMUs) with the default threads against --threads 1.
2. Scale: systems of N = 10, 100, 1000 instances (scripts/systems.py: a chain of Reference Feedthrough
   FMUs and N/2 sphere plant-controller pairs), each run by `cosim run --jacobi` (default threads), by
   libcosim (libcosimpy, its fixed-step algorithm with its thread pool) and by an FMPy loop (FMU2Slave,
   the same Jacobi exchange), each about 2x10^5 FMU-steps (at least 200 steps): load time (cosim's:
   the process's wall time less its stepping loop; the others' measured inside Python, without the
   interpreter's start), peak resident memory, ns per FMU per step; the growth
   exponent of each fitted over N; a log-log plot (PNG).

Usage: python3 scripts/bench_parallel.py [--rounds 5] [--part threads|scale|both] [--plot FILE.png]
(after `cargo build --release -p experiments` and `cargo run --release -p build-tools -- package`; the
Reference FMUs from testdata for the chain)."""
import argparse
import math
import os
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
COSIM = pathlib.Path(os.environ.get("COSIM_BINARY") or ROOT / "target" / "release" / "cosim")
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "scripts"))
import systems  # noqa: E402
from made_fmus import burner_fmu  # noqa: E402

PER_STEP = re.compile(r"in (\d+) ns per step")


def run_measured(command):
    """(wall s, peak RSS in MB, stderr, stdout) of one process. The RSS is GNU time's: the forked
    copy of this (large) Python process before its exec would count in a wait4 of our own."""
    started = time.perf_counter()
    p = subprocess.run(["/usr/bin/time", "-f", "peak-rss-kb=%M", *map(str, command)], capture_output=True,
                       text=True)
    wall = time.perf_counter() - started
    if p.returncode:
        raise SystemExit(f"{' '.join(map(str, command[:4]))} failed: {p.stderr[-2000:]}")
    rss = int(re.findall(r"peak-rss-kb=(\d+)", p.stderr)[-1]) / 1024
    return wall, rss, p.stderr, p.stdout


def cosim(system, stop, h, *extra):
    """(ns per step, wall s, peak RSS MB) of `cosim run`."""
    wall, rss, err, out = run_measured([COSIM, "run", str(system), "--stop", repr(stop), "--step", repr(h),
                                      *map(str, extra)])
    found = PER_STEP.search(out + err)
    if not found:
        raise SystemExit(f"cosim run {system} printed no time per step: {err[-2000:]}")
    return int(found.group(1)), wall, rss


def threads_part(rounds, work):
    folder = pathlib.Path(work) / "burner"
    fmu = burner_fmu(folder)
    names = [f"b{i}" for i in range(8)]
    starts = lambda i: f'<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet ' \
        f'version="1.0" name="p"><ssv:Parameters><ssv:Parameter name="k"><ssv:Real value="{1 + i / 10}"/>' \
        f'</ssv:Parameter><ssv:Parameter name="work"><ssv:Integer value="45000"/></ssv:Parameter>' \
        f'</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>'
    head = ('<?xml version="1.0" encoding="UTF-8"?><ssd:SystemStructureDescription '
            'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
            'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="b">'
            '<ssd:System name="b"><ssd:Elements>')
    elements = "".join(f'<ssd:Component name="{n}" source="{fmu}">{starts(i)}</ssd:Component>'
                       for i, n in enumerate(names))
    ring = "".join(f'<ssd:Connection startElement="{a}" startConnector="y" endElement="{b}" endConnector="u"/>'
                   for a, b in zip(names, names[1:] + names[:1]))
    tail = '</ssd:Connections></ssd:System></ssd:SystemStructureDescription>'
    (folder / "free.ssd").write_text(head + elements + "</ssd:Elements><ssd:Connections>" + tail)
    (folder / "ring.ssd").write_text(head + elements + "</ssd:Elements><ssd:Connections>" + ring + tail)
    sphere = ROOT / "target/fmu/SphereRobot.ssp"
    cases = {
        ("8 independent, Gauss-Seidel", 1): (folder / "free.ssd", 1.0, 0.01, "--threads", 1),
        ("8 independent, Gauss-Seidel", 2): (folder / "free.ssd", 1.0, 0.01, "--threads", 2),
        ("8 in a ring, --jacobi", 1): (folder / "ring.ssd", 1.0, 0.01, "--jacobi", "--threads", 1),
        ("8 in a ring, --jacobi", 2): (folder / "ring.ssd", 1.0, 0.01, "--jacobi", "--threads", 2),
        ("SphereRobot.ssp circle, h = 0.001", 1): (sphere, 300.0, 0.001, "--threads", 1),
        ("SphereRobot.ssp circle, h = 0.001", "default"): (sphere, 300.0, 0.001),
        ("SphereRobot.ssp circle, h = 0.001", 2): (sphere, 300.0, 0.001, "--threads", 2),
    }
    samples = {k: [] for k in cases}
    for _ in range(rounds):
        for k, (system, stop, h, *extra) in cases.items():
            samples[k].append(cosim(system, stop, h, *extra)[0])
    median = {k: statistics.median(v) for k, v in samples.items()}
    lines = ["| system | --threads | ns per step (median) | min-max | speed-up over --threads 1 |",
             "|---|---:|---:|---:|---:|"]
    for (name, threads), m in median.items():
        v = samples[(name, threads)]
        lines.append(f"| {name} | {threads} | {m:,.0f} | {min(v):,}-{max(v):,} | "
                     f"{median[(name, 1)] / m:.2f}x |")
    return lines


LIBCOSIM = """
import sys, time
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
log_output_level(CosimLogLevel.ERROR)
stop, h = float(sys.argv[2]), float(sys.argv[3])
started = time.perf_counter()
ex = CosimExecution.from_ssp_file(ssp_path=sys.argv[1], step_size=round(h * 1e9))
loaded = time.perf_counter()
ex.simulate_until(target_time=round(stop * 1e9))
print(loaded - started, (time.perf_counter() - loaded) / round(stop / h) * 1e9)
"""

FMPY = """
import sys, time, xml.etree.ElementTree as ET, pathlib
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
ssd, stop, h = pathlib.Path(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
started = time.perf_counter()
root = ET.parse(ssd).getroot()
unpacked, slaves, described = {}, {}, {}
for c in root.iterfind(".//ssd:Component", NS):
    source = str(ssd.parent / c.get("source"))
    if source not in unpacked:
        unpacked[source] = (extract(source), read_model_description(source))
    folder, md = unpacked[source]
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=c.get("name"))
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    for p in c.iterfind(".//ssv:Parameter", NS):
        value = p[0]
        if value.tag.endswith("Real"):
            s.setReal([vrs[p.get("name")]], [float(value.get("value"))])
        else:
            s.setInteger([vrs[p.get("name")]], [int(value.get("value"))])
    slaves[c.get("name")], described[c.get("name")] = s, vrs
links = [(slaves[k.get("startElement")], described[k.get("startElement")][k.get("startConnector")],
          slaves[k.get("endElement")], described[k.get("endElement")][k.get("endConnector")])
         for k in root.iterfind(".//ssd:Connection", NS)]
for s in slaves.values():
    s.enterInitializationMode()
    s.exitInitializationMode()
loaded = time.perf_counter()
n = round(stop / h)
for k in range(n):
    values = [a.getReal([o])[0] for a, o, _, _ in links]
    for (_, _, b, i), v in zip(links, values):
        b.setReal([i], [v])
    for s in slaves.values():
        s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
print(loaded - started, (time.perf_counter() - loaded) / n * 1e9)
"""


def scale_part(rounds, work, sizes, plot):
    tools = ("cosim", "libcosim", "FMPy loop")
    kinds = [k for k in ("chain", "sphere") if k != "chain" or reference_fmus_found()]
    systems_of = {}
    for kind in kinds:
        for n in sizes:
            folder = pathlib.Path(work) / f"{kind}{n}"
            systems_of[(kind, n)] = systems.make(kind, n, folder / "SystemStructure.ssd")
    h = 0.01
    samples = {}
    for _ in range(rounds):
        for (kind, n), ssd in systems_of.items():
            # About 2x10^5 FMU-steps each, at least 200 steps: a short run is its warm-up.
            stop = max(200, 200_000 // n) * h
            for tool in tools:
                if tool == "cosim":
                    per_step, wall, rss = cosim(ssd, stop, h, "--jacobi")
                    load = wall - per_step * round(stop / h) * 1e-9
                else:
                    script = LIBCOSIM if tool == "libcosim" else FMPY
                    target = ssd.parent if tool == "libcosim" else ssd
                    wall, rss, _, out = run_measured([sys.executable, "-c", script, str(target), repr(stop), repr(h)])
                    load, per_step = map(float, out.split()[-2:])
                samples.setdefault((kind, n, tool), []).append((load, rss, per_step / n))
    rows = {k: tuple(statistics.median(s[i] for s in v) for i in range(3)) for k, v in samples.items()}
    lines = ["| system | N | tool | load [s] | peak RSS [MB] | ns per FMU-step | tool / cosim per FMU-step |",
             "|---|---:|---|---:|---:|---:|---:|"]
    for (kind, n, tool), (load, rss, per) in rows.items():
        ratio = per / rows[(kind, n, "cosim")][2]
        lines.append(f"| {kind} | {n:,} | {tool} | {load:.3f} | {rss:.0f} | {per:,.0f} | {ratio:.1f}x |")
    lines += ["", "Growth exponents (slope of log value over log N, N = " + ", ".join(map(str, sizes))
              + "; 1 is linear; per FMU-step the exponent of the whole step minus 1):", "",
              "| system | tool | load | peak RSS | whole step |", "|---|---|---:|---:|---:|"]
    for kind in kinds:
        for tool in tools:
            ys = [rows[(kind, n, tool)] for n in sizes]
            fit = lambda i, scale: slope([math.log(n) for n in sizes],
                                         [math.log(y[i] * (n if scale else 1)) for y, n in zip(ys, sizes)])
            lines.append(f"| {kind} | {tool} | {fit(0, False):.2f} | {fit(1, False):.2f} | {fit(2, True):.2f} |")
    if plot:
        draw(rows, kinds, tools, sizes, plot)
        lines += ["", f"![ns per FMU-step over N]({pathlib.Path(plot).name})"]
    return lines


def reference_fmus_found():
    import testdata
    return testdata.locate("reference-fmus/Feedthrough.fmu")["reference-fmus/Feedthrough.fmu"][0] is not None


def slope(xs, ys):
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)


def draw(rows, kinds, tools, sizes, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (i, label) in zip(axes, ((2, "ns per FMU-step"), (0, "load [s]"))):
        for kind in kinds:
            for tool in tools:
                ax.loglog(sizes, [rows[(kind, n, tool)][i] for n in sizes], marker="o", label=f"{tool}, {kind}")
        ax.set_xlabel("instances N")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--part", choices=("threads", "scale", "both"), default="both")
    p.add_argument("--sizes", default="10,100,1000")
    p.add_argument("--plot", type=pathlib.Path)
    args = p.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-parallel") as work:
        if args.part in ("threads", "both"):
            print("\n".join(threads_part(args.rounds, work)), flush=True)
            print()
        if args.part in ("scale", "both"):
            sizes = [int(s) for s in args.sizes.split(",")]
            print("\n".join(scale_part(args.rounds, work, sizes, args.plot)), flush=True)


if __name__ == "__main__":
    main()
