#!/usr/bin/env python3
"""Stiff and non-stiff Model Exchange FMUs, cosim's solvers against FMPy's CVODE, in one run:
steps, Jacobian evaluations, derivative evaluations, wall time (median of round-robin rounds) and
the error of the final state against FMPy's CVODE at rtol 1e-10. Prints a Markdown table for
BENCHMARKS.md. Run by hand (not part of the tests):

    python scripts/bench_stiff.py [--rounds 5]

Cases: the Reference FMU Roberts (FMI 3.0, to its stop time 1e8 s at its tolerance 1e-4),
VanDerPol with mu = 1,000 (FMI 3.0, stiff, two periods: 3,000 s at 1e-6), and our plant (FMI 2.0,
not stiff, 60 s with the motors driven at 1 and 0.05 rad/s, at 1e-6). cosim is the release build
(target/release/cosim, or $COSIM_BINARY); every run records the same output points FMPy does."""
import argparse
import csv
import os
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import testdata  # noqa: E402

COSIM = pathlib.Path(os.environ.get("COSIM_BINARY") or ROOT / "target" / "release" / "cosim")


def located(path):
    found, why = testdata.locate(path)[path]
    if found is None:
        sys.exit(f"{path}: {why}")
    return found


CASES = [
    # name, FMU, stop, rtol, start values, variables compared, cosim's solvers
    ("Roberts", lambda: located("reference-fmus-3/Roberts.fmu"), 1e8, 1e-4, {}, ["y1", "y2", "y3"],
     ["bdf", "auto"]),
    ("VanDerPol mu = 1000", lambda: located("reference-fmus-3/VanDerPol.fmu"), 3000.0, 1e-6, {"mu": 1000.0},
     ["x0", "x1"], ["bdf", "auto", "dopri5"]),
    ("SpherePlant", lambda: str(ROOT / "target" / "fmu" / "SpherePlant.fmu"), 60.0, 1e-6,
     {"motor1_speed": 1.0, "motor2_speed": 0.05}, ["x", "y", "psi", "beta"], ["auto", "bdf"]),
]


def counting_cvode():
    """FMPy's CVODE solver, keeping each instance so that its counters can be read after a run."""
    import ctypes

    import fmpy.sundials as sundials
    from fmpy.sundials.cvode import sundials_cvode
    made = []

    names = ("CVodeGetNumSteps", "CVodeGetNumRhsEvals", "CVodeGetNumJacEvals", "CVodeGetNumLinRhsEvals")

    def read(solver):
        value = ctypes.c_long()
        found = {}
        for name in names:
            f = getattr(sundials_cvode, name)
            f.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_long)]
            f(solver.cvode_mem, ctypes.byref(value))
            found[name] = value.value
        return found

    class Counting(sundials.CVodeSolver):
        # FMPy allows 500 steps per output interval: too few for a reference at rtol 1e-10.
        max_steps = None

        def __init__(self, *args, **kwargs):
            if Counting.max_steps:
                kwargs["maxNumSteps"] = Counting.max_steps
            super().__init__(*args, **kwargs)
            self.before = dict.fromkeys(names, 0)
            made.append(self)

        def reset(self, time):
            # CVodeReInit (after each event) sets the counters to zero: keep what they had.
            for name, value in read(self).items():
                self.before[name] += value
            super().reset(time)

    def counts():
        s = made[-1]
        found = {name: value + s.before[name] for name, value in read(s).items()}
        made.clear()
        return found

    sundials.CVodeSolver = Counting
    return counts, Counting


def fmpy_run(fmu, stop, rtol, starts, variables):
    from fmpy import simulate_fmu
    started = time.perf_counter()
    r = simulate_fmu(fmu, fmi_type="ModelExchange", stop_time=stop, relative_tolerance=rtol,
                     start_values=starts, output=variables)
    seconds = time.perf_counter() - started
    return seconds, {v: float(r[v][-1]) for v in variables}


def cosim_run(fmu, stop, rtol, starts, variables, solver, out):
    command = [str(COSIM), "run", fmu, "--interface", "me", "--stop", repr(stop), "--rtol", repr(rtol),
               "--solver", solver, "--out", str(out)]
    for name, value in starts.items():
        command += ["--set", f"{name}={value}"]
    started = time.perf_counter()
    p = subprocess.run(command, capture_output=True, text=True, check=True)
    seconds = time.perf_counter() - started
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    last = dict(zip(rows[0], map(float, rows[-1])))
    report = re.search(r": Model Exchange, (.*)", p.stdout).group(1)
    numbers = {
        "steps": int(re.search(r"(\d+) steps", report).group(1)),
        "jacobians": int(m.group(1)) if (m := re.search(r"(\d+) Jacobians", report)) else 0,
        # Derivative evaluations for finite-difference Jacobians count as evaluations, as CVODE's do.
        "evaluations": int(re.search(r"(\d+) derivative evaluations", report).group(1))
        + (int(m.group(1)) if (m := re.search(r"finite differences[^:]*: (\d+) calls", report)) else 0),
        "method": report.split(":")[0],
    }
    return seconds, {v: last[v] for v in variables}, numbers


def error(found, reference):
    return max(abs(found[v] - reference[v]) / max(abs(reference[v]), 1e-300) for v in reference)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=5)
    a = p.parse_args()
    counts, solver_class = counting_cvode()
    lines = ["| model | solver | steps | Jacobians | derivative evaluations | max relative error at the end | median time [s] | times [s] |",
             "|---|---|---:|---:|---:|---:|---:|---|"]
    with tempfile.TemporaryDirectory() as tmp:
        for name, fmu_of, stop, rtol, starts, variables, solvers in CASES:
            fmu = fmu_of()
            solver_class.max_steps = 10_000_000
            _, reference = fmpy_run(fmu, stop, 1e-10, starts, variables)
            solver_class.max_steps = None
            counts()
            times = {s: [] for s in ["CVODE (FMPy)"] + solvers}
            last = {}
            for _ in range(a.rounds):
                seconds, found = fmpy_run(fmu, stop, rtol, starts, variables)
                c = counts()
                times["CVODE (FMPy)"].append(seconds)
                last["CVODE (FMPy)"] = (found, {"steps": c["CVodeGetNumSteps"], "jacobians": c["CVodeGetNumJacEvals"],
                                                "evaluations": c["CVodeGetNumRhsEvals"] + c["CVodeGetNumLinRhsEvals"],
                                                "method": "BDF"})
                for solver in solvers:
                    seconds, found, numbers = cosim_run(fmu, stop, rtol, starts, variables, solver,
                                                        pathlib.Path(tmp) / "out.csv")
                    times[solver].append(seconds)
                    last[solver] = (found, numbers)
            for solver, runs in times.items():
                found, numbers = last[solver]
                method = numbers["method"]
                if (m := re.match(r"BDF \(from Dormand-Prince 5\(4\), stiff at t = (\S+)\)", method)):
                    method = f"BDF from t = {float(m.group(1)):.3g}"
                label = solver if solver.startswith("CVODE") else f"cosim --solver {solver} ({method})"
                lines.append(f"| {name} (rtol {rtol:g}, to {stop:g} s) | {label} | {numbers['steps']:,} | "
                             f"{numbers['jacobians']:,} | {numbers['evaluations']:,} | {error(found, reference):.1e} | "
                             f"{statistics.median(runs):.3f} | {', '.join(f'{t:.3f}' for t in runs)} |")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
