"""The plant as Model Exchange under FMPy's CVode against cosim, over the same inputs.

cosim runs the `circle` loop (60 s, h = 0.01) with the plant as CS and as ME (rtol 1e-8) and records
the controller's motor commands; FMPy then integrates the plant alone as ME with CVode (rtol 1e-8)
over those commands as a piecewise-constant input table (a time event at each change), and
simulate_fmu's wall time is divided by the 6000 communication steps. Median of --runs runs each.

Usage: .venv/bin/python scripts/bench_model_exchange.py [--runs 5]
"""
import argparse
import csv
import os
import pathlib
import statistics
import subprocess
import tempfile
import time

import numpy as np
from fmpy import simulate_fmu

ROOT = pathlib.Path(__file__).resolve().parent.parent
COSIM = pathlib.Path(os.environ.get("COSIM_BINARY") or ROOT / "target" / "release" / "cosim")
SSP = ROOT / "target" / "fmu" / "SphereRobot.ssp"
PLANT = ROOT / "target" / "fmu" / "SpherePlant.fmu"
STOP, H, RTOL = 60.0, 0.01, 1e-8


def cosim_ns_per_step(out, *extra):
    text = subprocess.run([str(COSIM), "run", str(SSP), "--stop", str(STOP), "--step", str(H), "--out", str(out),
                           "--rtol", str(RTOL), *extra], capture_output=True, text=True, check=True).stdout
    return float(text.split(" ns per step")[0].split(" in ")[-1])


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=5)
    runs = parser.parse_args().runs
    with tempfile.TemporaryDirectory() as d:
        d = pathlib.Path(d)
        cs = [cosim_ns_per_step(d / "cs.csv") for _ in range(runs)]
        me = [cosim_ns_per_step(d / "me.csv", "--interface", "plant=me") for _ in range(runs)]
        with open(d / "cs.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        # Held from t_k to t_{k+1}: two rows per step, the second just before the next change.
        signal = []
        for k, r in enumerate(rows[:-1]):
            u = (float(r["controller.motor1_speed"]), float(r["controller.motor2_speed"]))
            signal.append((float(r["time"]),) + u)
            signal.append((float(rows[k + 1]["time"]),) + u)
        table = np.array(signal, dtype=[("time", float), ("motor1_speed", float), ("motor2_speed", float)])
        # The loop's initial configuration (the SSP's start values) as the plant's parameters.
        start = {f"{n}0": float(rows[0][f"plant.{n}"]) for n in ["x", "y", "psi", "beta", "phi"]}
        fmpy = []
        for _ in range(runs):
            began = time.perf_counter()
            result = simulate_fmu(str(PLANT), fmi_type="ModelExchange", solver="CVode", relative_tolerance=RTOL,
                                  stop_time=STOP, output_interval=H, input=table, start_values=start,
                                  output=["x", "y"])
            fmpy.append((time.perf_counter() - began) * 1e9 / round(STOP / H))
        cs_x = np.array([float(r["plant.x"]) for r in rows])
        agree = np.max(np.abs(np.interp(np.array([float(r["time"]) for r in rows]), result["time"], result["x"]) - cs_x))
    m_cs, m_me, m_fmpy = (statistics.median(v) for v in (cs, me, fmpy))
    print(f"circle loop, 60 s at h = 0.01, rtol {RTOL}, median of {runs} runs (ns per communication step):")
    print(f"  cosim, plant as CS (exact step):       {m_cs:10.0f}")
    print(f"  cosim, plant as ME (Dormand-Prince):   {m_me:10.0f}  ({m_me / m_cs:.2f} x CS)")
    print(f"  FMPy, plant alone as ME (CVode):       {m_fmpy:10.0f}  ({m_fmpy / m_me:.0f} x cosim's ME loop)")
    print(f"  FMPy's x against the CS loop's x: {agree:.1e} m")


if __name__ == "__main__":
    main()
