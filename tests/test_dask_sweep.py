"""The Dask driver gives the local sweep's rows, on a LocalCluster with 2 workers."""
import importlib.util
import pathlib
import subprocess
import time

import pytest

# a Dask cluster: not in ./test.sh --quick.
pytestmark = pytest.mark.slow

ROOT = pathlib.Path(__file__).resolve().parent.parent


def load_driver():
    spec = importlib.util.spec_from_file_location("dask_sweep", ROOT / "scripts" / "dask_sweep.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_dask_sweep_equals_local_sweep(cosim, plant_fmu, tmp_path):
    from dask.distributed import Client, LocalCluster
    ssp = str(pathlib.Path(plant_fmu).parent / "SphereRobot.ssp")
    cases = tmp_path / "cases.csv"
    lines = ["case,scenario,stop,controller.fbeta,controller.R,controller.fx,controller.fy"]
    lines += [f"fbeta-{b},line,60,{b},,," for b in (2, 3, 4, 5, 6)]
    lines += ["broken,line,60,,-1,,", "away,line,,,,-5,-5", "circle,circle,60,,,,"]
    cases.write_text("\n".join(lines) + "\n")
    local = tmp_path / "local.csv"
    started = time.perf_counter()
    subprocess.run([cosim, "-q", "sweep", str(cases), "--out", str(local), "--jobs", "2", "--ssp", ssp], check=True)
    local_seconds = time.perf_counter() - started
    driver = load_driver()
    distributed = tmp_path / "dask.csv"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        dask_seconds = driver.sweep(cases, distributed, client, cosim, ssp, chunks=3)
    print(f"local sweep {local_seconds:.2f} s, Dask (2 workers, cluster running) {dask_seconds:.2f} s")
    assert distributed.read_text() == local.read_text()
    rows = distributed.read_text().splitlines()
    assert [r.split(",")[1] for r in rows[1:]] == ["ok"] * 5 + ["error", "diverged", "ok"]
