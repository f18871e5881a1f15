#!/usr/bin/env python3
"""The cost of isolation (issue 30): ns per coupled step of SphereRobot.ssp at h = 0.001 in
process, with the plant in a worker, with both FMUs in workers, and the same over plain pipes
instead of the shared-memory rings. Round robin: each round runs every mode once, so drift of
the machine falls on all of them alike; medians and ratios to the in-process median of the same
run. A mode's ns per step is `cosim run`'s own timing of its stepping loop (no --out, as the
benchmark at the top of BENCHMARKS.md; loading and worker start excluded), unpinned: the workers
need cores of their own. Prints a Markdown table for BENCHMARKS.md. Run by hand (not part of the
tests):

    python scripts/bench_isolation.py [--rounds 7] [--stop 20]

cosim is the release build (target/release/cosim, or $COSIM_BINARY); the system is the
packaged target/fmu/SphereRobot.ssp (build it with ./run.sh or cargo run -p build-tools)."""
import argparse
import os
import re
import pathlib
import statistics
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
COSIM = pathlib.Path(os.environ.get("COSIM_BINARY") or ROOT / "target" / "release" / "cosim")
SYSTEM = ROOT / "target" / "fmu" / "SphereRobot.ssp"
STEP = 0.001

MODES = [
    # name, extra arguments, environment
    ("in process", [], {}),
    ("--isolate plant", ["--isolate", "plant"], {}),
    ("--isolate (both)", ["--isolate"], {}),
    ("--isolate plant, pipes", ["--isolate", "plant"], {"COSIM_TRANSPORT": "pipes"}),
    ("--isolate (both), pipes", ["--isolate"], {"COSIM_TRANSPORT": "pipes"}),
]


def ns_per_step(stop, extra, env):
    command = [str(COSIM), "run", str(SYSTEM), "--stop", str(stop), "--step", str(STEP), *extra]
    done = subprocess.run(command, check=True, env={**os.environ, **env}, capture_output=True, text=True)
    found = re.search(r"in (\d+) ns per step", done.stdout + done.stderr)
    if found is None:
        sys.exit(f"no loop timing in the output of {' '.join(command)}:\n{done.stderr}")
    return int(found.group(1))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--stop", type=float, default=20.0, help="stop time (s)")
    args = parser.parse_args()
    for needed in (COSIM, SYSTEM):
        if not needed.exists():
            sys.exit(f"{needed} is missing")
    per_step = {name: [] for name, _, _ in MODES}
    for _ in range(args.rounds):
        for name, extra, env in MODES:
            per_step[name].append(ns_per_step(args.stop, extra, env))
    base = statistics.median(per_step["in process"])
    print(f"{os.cpu_count()} cores, {args.rounds} rounds of {round(args.stop / STEP):,} steps\n")
    print("| mode | ns per step (median) | min | max | x in process |")
    print("|---|---:|---:|---:|---:|")
    for name, _, _ in MODES:
        values = per_step[name]
        median = statistics.median(values)
        print(f"| {name} | {median:,.0f} | {min(values):,.0f} | {max(values):,.0f} | {median / base:.1f} |")


if __name__ == "__main__":
    main()
