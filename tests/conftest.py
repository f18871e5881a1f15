"""Shared fixtures: the packaged FMUs under target/fmu (built on demand)."""
import pathlib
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
