#!/usr/bin/env python3
"""Run a `cosim sweep` case table on a Dask cluster.

The table is split into contiguous chunks by the Python package's `sphere_cosim.distribute` (what its
`sweep(client=...)` runs on); each Dask task runs `cosim sweep` on one chunk (so a worker loads the
FMUs once per chunk and reuses them through fmi2Reset) and returns its result rows; the rows are
gathered in the table's order into one CSV with the same columns, byte for byte, as a local `cosim
sweep` of the whole table. The sphere's metrics are the command's (`cosim sweep`); for any other
system, use `sphere_cosim.sweep` itself.

    python scripts/dask_sweep.py CASES.csv --out RESULTS.csv                   # LocalCluster, 2 workers
    python scripts/dask_sweep.py CASES.csv --out RESULTS.csv --scheduler tcp://HOST:8786
    python scripts/dask_sweep.py CASES.csv --out RESULTS.csv --isolate --timeout 60   # vendor FMUs

With --isolate a case whose FMU crashes or hangs is `crashed` or `timeout` in its row, and the rest of
its chunk runs on.

With a remote scheduler, every worker needs the cosim binary and the .ssp at the given paths (a shared
file system, or the same checkout built on each machine).
"""
import argparse
import csv
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def run_chunk(rows: list, cosim: str, ssp: str, header: list, extra: tuple = ()) -> list:
    """Runs on a Dask worker: one `cosim sweep` over these rows (with `extra` options, such as
    --isolate); returns its result rows."""
    with tempfile.TemporaryDirectory(prefix="dask-sweep") as tmp:
        cases = pathlib.Path(tmp) / "cases.csv"
        with open(cases, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            w.writerows(rows)
        out = pathlib.Path(tmp) / "results.csv"
        done = subprocess.run([cosim, "-q", "sweep", str(cases), "--out", str(out), "--jobs", "1", "--ssp", ssp,
                               *extra], capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"cosim sweep failed on a chunk: {done.stderr.strip()}")
        return out.read_text().splitlines(keepends=True)


def sweep(cases: pathlib.Path, out: pathlib.Path, client, cosim: str, ssp: str, chunks: int,
          extra: tuple = ()) -> float:
    import sphere_cosim
    with open(cases, newline="") as f:
        table = list(csv.reader(f))
    header, rows = table[0], [r for r in table[1:] if r]
    started = time.perf_counter()
    parts = sphere_cosim.distribute(client, rows, run_chunk, cosim, ssp, header, tuple(extra), parts=chunks)
    seconds = time.perf_counter() - started
    with open(out, "w", newline="") as f:
        f.write(parts[0][0])
        for part in parts:
            f.writelines(part[1:])
    return seconds


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("cases", type=pathlib.Path)
    p.add_argument("--out", type=pathlib.Path, required=True)
    p.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--chunks", type=int, default=0, help="number of chunks (default: 2 per worker)")
    p.add_argument("--cosim", default=os.environ.get("COSIM_BINARY") or str(ROOT / "target" / "release" / "cosim"))
    p.add_argument("--ssp", default=str(ROOT / "target" / "fmu" / "SphereRobot.ssp"))
    p.add_argument("--isolate", action="store_true",
                   help="every FMU in a worker process of its own: a case whose FMU crashes is `crashed`")
    p.add_argument("--timeout", type=float, help="with --isolate: what one FMI call may take, in s")
    args = p.parse_args(argv)
    from dask.distributed import Client, LocalCluster
    if args.scheduler:
        client = Client(args.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        workers = max(1, len(client.scheduler_info()["workers"]))
        chunks = args.chunks or 2 * workers
        extra = (["--isolate"] if args.isolate else []) + (["--timeout", str(args.timeout)] if args.timeout else [])
        seconds = sweep(args.cases, args.out, client, args.cosim, args.ssp, chunks, extra)
        print(f"{args.cases}: {chunks} chunks on {workers} Dask workers in {seconds:.2f} s -> {args.out}")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
