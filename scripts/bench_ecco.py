#!/usr/bin/env python3
"""ECCO on the OSP quarter truck (issue 33): the chassis and wheel positions at 0.5 s against a
fixed-step reference at 1e-5 s (Jacobi, one Euler step of the FMUs per communication step), as
error against the number of steps for fixed step, ECCO over a range of tolerances (the
configuration's minimum step 1e-5, and 1e-4), and ECCO with rollback; each ECCO run beside a fixed
step with as many steps. Writes the table (markdown) and a log-log plot.

    .venv/bin/python scripts/bench_ecco.py [--plot docs/book/ecco.png] [--json out.json]

Needs the quarter truck (../shared/thirdparty/osp-quarter-truck, or the testdata cache).
"""
import argparse
import contextlib
import json
import os
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import testdata  # noqa: E402

STOP = 0.5
POSITIONS = ["chassis.position", "wheel.position"]


def truck():
    found, why = testdata.locate("osp-quarter-truck/OspSystemStructure.xml")["osp-quarter-truck/OspSystemStructure.xml"]
    if found is None:
        sys.exit(why)
    return pathlib.Path(found).parent


@contextlib.contextmanager
def fmus_quiet():
    """The truck's FMUs print a banner and a summary to stdout on every run: not into the table."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
    try:
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def positions(system, **settings):
    import sphere_cosim
    with fmus_quiet():
        result = sphere_cosim.simulate(str(system), stop_time=STOP, output=POSITIONS, fmu_logging=False,
                                       **settings)
    return len(result) - 1, [float(result[-1][p]) for p in POSITIONS]


def fixed(system, steps):
    return positions(system, algorithm="fixed-step", step_size=STOP / steps)


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--plot", default=None)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    system = truck()
    _, reference = fixed(system, 50_000)

    def error(p):
        return [a - b for a, b in zip(p, reference)]

    rows = {"fixed": [], "ecco": [], "ecco-min-1e-4": [], "rollback": []}
    for steps in (100, 200, 500, 1000, 2000, 5000, 10_000, 20_000, 30_000, 40_000):
        n, p = fixed(system, steps)
        rows["fixed"].append({"steps": n, "error": error(p)})
    for tol in (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2):
        for kind, extra in (("ecco", {"min_step": 1e-5}), ("ecco-min-1e-4", {"min_step": 1e-4}),
                            ("rollback", {"min_step": 1e-5})):
            n, p = positions(system, ecco={"tolerance": tol, **extra}, rollback=kind == "rollback")
            _, same = fixed(system, n)
            rows[kind].append({"tolerance": tol, "steps": n, "error": error(p), "fixed_error": error(same)})
    print("| run | tolerance | steps | chassis error (m) | wheel error (m) | fixed step, as many steps: chassis | wheel | ECCO against it: chassis | wheel |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for kind in ("ecco", "ecco-min-1e-4", "rollback"):
        for r in rows[kind]:
            ratio = [abs(r["error"][i] / r["fixed_error"][i]) for i in range(2)]
            print(f"| {kind} | {r['tolerance']:.0e} | {r['steps']:,} | {r['error'][0]:+.2e} | {r['error'][1]:+.2e} | "
                  f"{r['fixed_error'][0]:+.2e} | {r['fixed_error'][1]:+.2e} | {100 * (ratio[0] - 1):+.0f} % | "
                  f"{100 * (ratio[1] - 1):+.0f} % |")
    for r in rows["fixed"]:
        print(f"| fixed | | {r['steps']:,} | {r['error'][0]:+.2e} | {r['error'][1]:+.2e} | | | | |")
    # The way of reading libcosim's run: its last point, past 0.5 s (libcosim ends a run
    # with the step that crosses the stop time), against the reference at 0.5 s. cosim's steps are
    # libcosim's, so its first point at or after 0.5 s of a longer run is that point.
    print()
    print("| as the issue read libcosim's run | steps | last point (s) | chassis error (m) | against fixed step's |")
    print("|---|---:|---:|---:|---:|")
    import sphere_cosim
    same_steps = {(1e-6, 1e-5): next(r for r in rows["ecco"] if r["tolerance"] == 1e-6),
                  (1e-4, 1e-4): next(r for r in rows["ecco-min-1e-4"] if r["tolerance"] == 1e-4)}
    for (tol, min_step), row in same_steps.items():
        fixed_error = abs(row["fixed_error"][0])
        with fmus_quiet():
            longer = sphere_cosim.simulate(str(system), stop_time=STOP + 0.01, output=POSITIONS, fmu_logging=False,
                                           ecco={"tolerance": tol, "min_step": min_step})
        k = next(i for i, t in enumerate(longer["time"]) if t >= STOP - 1e-12)
        e = float(longer[k]["chassis.position"]) - reference[0]
        print(f"| ECCO {tol:.0e}, minimum step {min_step:.0e} | {k:,} | {longer[k]['time']:.6f} | {e:+.2e} | "
              f"{100 * (abs(e) / fixed_error - 1):+.0f} % |")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps({"reference": reference, "rows": rows}, indent=1))
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=False)
        style = {"fixed": ("k-o", "fixed step"), "ecco": ("C0-s", "ECCO, minimum step 1e-5"),
                 "ecco-min-1e-4": ("C1-^", "ECCO, minimum step 1e-4"), "rollback": ("C2-d", "ECCO with rollback")}
        for i, name in enumerate(("chassis", "wheel")):
            ax = axes[i]
            for kind, (fmt, label) in style.items():
                pts = sorted((r["steps"], max(abs(r["error"][i]), 1e-16)) for r in rows[kind])
                ax.loglog([s for s, _ in pts], [e for _, e in pts], fmt, label=label, markersize=4)
            ax.set_xlabel("communication steps to 0.5 s")
            ax.set_ylabel(f"|{name} position - reference| at 0.5 s (m)")
            ax.set_title(f"quarter truck: {name}")
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
