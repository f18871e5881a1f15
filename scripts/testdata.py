"""The third-party test data for Python: asks the testdata crate's `locate` command (one set of rules
for the Rust and the Python tests: $SPHERE_FMU_TESTDATA, ../shared/thirdparty, the verified cache
target/testdata)."""
import json
import os
import pathlib
import shutil
import subprocess

ROOT = pathlib.Path(__file__).resolve().parent.parent
FETCH_COMMAND = "cargo run -p testdata -- fetch"


def locate(*paths):
    """{path: (absolute path or None, reason when missing)} for dataset-relative paths."""
    # The test profile's build, which ./test.sh makes first (cargo test builds its library anyway).
    command = ["cargo", "run", "-q", "-p", "testdata", "--", "locate", *paths]
    if shutil.which("cargo") is None:
        command = [str(ROOT / "target" / "debug" / "testdata"), "locate", *paths]
    out = subprocess.run(command, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    answer = json.loads(out)
    return {p: (a.get("path"), a.get("missing")) for p, a in answer.items()}


def required_strictly():
    """Under CI (CI=true) missing test data is a failure, elsewhere a skip."""
    return os.environ.get("CI") in ("true", "1")
