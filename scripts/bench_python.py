#!/usr/bin/env python3
"""The circle at h = 0.001 from Python: sphere_cosim.simulate against the FMPy FMU2Slave loop of the
tests (tests/sphere.py, the paper's order) and the `cosim run` command, round robin in one run;
medians and ratios.

    .venv/bin/python scripts/bench_python.py [--rounds 5] [--stop 20]
"""
import argparse
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
FMU = ROOT / "target" / "fmu"


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--stop", type=float, default=20.0)
    parser.add_argument("--cosim", default=str(ROOT / "target" / "release" / "cosim"))
    args = parser.parse_args()
    import sphere
    import sphere_cosim
    h, stop = 0.001, args.stop
    sphere.SCENARIOS["bench"] = dict(sphere.SCENARIOS["circle"], stop=stop)
    ssp = FMU / "SphereRobot.ssp"

    def package():
        sphere_cosim.simulate(ssp, stop_time=stop, step_size=h,
                              output=["controller.position_error", "controller.motor1_speed",
                                      "controller.motor2_speed"])

    def command():
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run([args.cosim, "-q", "run", str(ssp), "--stop", str(stop), "--step", str(h), "--out",
                            f"{tmp}/o.csv", "--record",
                            "controller.position_error,controller.motor1_speed,controller.motor2_speed"],
                           check=True)

    def fmpy_loop():
        with tempfile.TemporaryDirectory() as tmp:
            sphere.coupled_loop(str(FMU / "SpherePlant.fmu"), str(FMU / "SphereController.fmu"),
                                pathlib.Path(tmp), "bench", h=h)

    runs = {"sphere_cosim.simulate": package, "cosim run": command, "FMPy FMU2Slave loop": fmpy_loop}
    times = {name: [] for name in runs}
    for _ in range(args.rounds):
        for name, run in runs.items():
            started = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - started)
    steps = round(stop / h)
    base = statistics.median(times["FMPy FMU2Slave loop"])
    print(f"circle, h = {h}, {steps} steps, {args.rounds} rounds round robin (medians):")
    for name, t in times.items():
        m = statistics.median(t)
        print(f"  {name:24s} {m:8.3f} s  {m / steps * 1e6:8.2f} us/step  FMPy loop / this = {base / m:6.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
