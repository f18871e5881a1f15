"""Shared fixtures: the packaged FMUs under target/fmu (built on demand)."""
import pathlib
import sys
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_DIR = ROOT / "target" / "fmu"


def fmu_path(model_identifier: str) -> pathlib.Path:
    path = FMU_DIR / f"{model_identifier}.fmu"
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
def cosim() -> str:
    """The master's binary, built in release mode when missing."""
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
