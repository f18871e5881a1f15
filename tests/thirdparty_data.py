"""Third-party test files for the Python tests, found by the testdata crate's rules (see
scripts/testdata.py): a test without them is skipped by name with the reason and the fetch command,
and fails instead under CI (CI=true)."""
import os
import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "scripts"))
import testdata  # noqa: E402

_found = {}


def thirdparty(path):
    """The absolute path of a dataset-relative file such as reference-fmus/Feedthrough.fmu."""
    if path not in _found:
        _found.update(testdata.locate(path))
    found, why = _found[path]
    if found is None:
        # The test's own name in the reason, so that `pytest -rs` lists every skipped test.
        test = os.environ.get("PYTEST_CURRENT_TEST", "").rsplit(" ", 1)[0]
        why = f"{test}: {why}" if test else why
        if testdata.required_strictly():
            pytest.fail(f"{why} (CI=true: test data is required)")
        pytest.skip(why)
    return found
