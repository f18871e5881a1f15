"""Shared fixtures: the packaged FMUs under target/fmu (built on demand)."""
import os
import pathlib
import sys
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "slow: left out of ./test.sh --quick (wine, the Debian 11 root, valgrind, a Dask cluster, "
        "libcosim and the container FMU)")
FMU_DIR = ROOT / "target" / "fmu"


def fmu_path(model_identifier: str, fmi_version: str = "2.0") -> pathlib.Path:
    """A packaged FMU: FMI 2.0 under target/fmu, FMI 3.0 under target/fmu/fmi3."""
    folder = FMU_DIR / "fmi3" if fmi_version.startswith("3") else FMU_DIR
    path = folder / f"{model_identifier}.fmu"
    if not path.exists():
        subprocess.run(["cargo", "run", "--release", "-q", "-p", "build-tools", "--", "package"],
                       cwd=ROOT, check=True)
    return path


@pytest.fixture(scope="session")
def plant_fmu() -> str:
    return str(fmu_path("SpherePlant"))


@pytest.fixture(scope="session")
def controller_fmu() -> str:
    return str(fmu_path("SphereController"))


@pytest.fixture(scope="session")
def plant3_fmu() -> str:
    return str(fmu_path("SpherePlant", "3.0"))


@pytest.fixture(scope="session")
def controller3_fmu() -> str:
    return str(fmu_path("SphereController", "3.0"))


@pytest.fixture(scope="session")
def clocked3_fmu() -> str:
    """The controller sampling at the ticks of its clock: FMI 3.0 Model Exchange only."""
    return str(fmu_path("SphereControllerClocked", "3.0"))


@pytest.fixture(scope="session", params=["2.0", "3.0"])
def plant_either(request) -> str:
    """The plant as FMI 2.0 and as FMI 3.0: tests that hold for both versions."""
    return str(fmu_path("SpherePlant", request.param))


@pytest.fixture(scope="session")
def cosim() -> str:
    """The master's binary: $COSIM_BINARY (./test.sh passes the one its `cargo test` built), else
    the release build, made when missing."""
    if os.environ.get("COSIM_BINARY"):
        return os.environ["COSIM_BINARY"]
    path = ROOT / "target" / "release" / "cosim"
    if not path.exists():
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "experiments", "--bin", "cosim"], cwd=ROOT, check=True)
    return str(path)


@pytest.fixture(scope="session")
def drift_fmu(tmp_path_factory) -> str:
    """TerrainDrift.fmu, built with pythonfmu from tests/thirdparty/TerrainDrift.py."""
    out = tmp_path_factory.mktemp("drift")
    subprocess.run([str(pathlib.Path(sys.executable).parent / "pythonfmu"), "build", "-f",
                    str(ROOT / "tests" / "thirdparty" / "TerrainDrift.py"), "-d", str(out)], check=True)
    return str(out / "TerrainDrift.fmu")
