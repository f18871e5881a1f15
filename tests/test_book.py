"""The manual's examples work: every command of a `console` block in the book (docs/book/*.md) and
in README.md is run as a user would type it, from a folder that sees the repository's target/
(the packaged FMUs) and docs/ (the examples' files), with `cosim` the master built by the tests. A command that needs the
third-party test data names a file of it as `thirdparty/DATASET/FILE` (found as every test finds
it, skipped by name without it).
The book itself is built by ./test.sh (sphinx-build -W: a broken link fails)."""
import os
import pathlib
import re
import shlex
import subprocess

import pytest

from conftest import ROOT
from thirdparty_data import thirdparty

PAGES = sorted((ROOT / "docs" / "book").glob("*.md")) + [ROOT / "README.md"]


def console_commands(page: pathlib.Path):
    """(line number, command) of every `$ ` line in the page's ```console blocks."""
    found, inside = [], False
    for number, line in enumerate(page.read_text().splitlines(), 1):
        if line.startswith("```"):
            inside = line.strip() == "```console" if not inside else False
            continue
        if inside and line.startswith("$ "):
            found.append((number, line[2:].strip()))
    return found


EXAMPLES = [(page, number, command) for page in PAGES for number, command in console_commands(page)]


def test_the_manual_has_runnable_examples():
    assert len(EXAMPLES) >= 8, EXAMPLES


@pytest.mark.parametrize("page,number,command", EXAMPLES,
                         ids=[f"{p.name}:{n}" for p, n, _ in EXAMPLES])
def test_an_example_runs(page, number, command, cosim, plant_fmu, tmp_path):
    words = shlex.split(command)
    assert words[0] == "cosim", f"{page.name}:{number}: examples are cosim commands: {command}"
    words = [str(thirdparty(w[len("thirdparty/"):])) if w.startswith("thirdparty/") else w for w in words]
    for shared in ("target", "docs"):
        (tmp_path / shared).symlink_to(ROOT / shared)
    result = subprocess.run([cosim, *words[1:]], cwd=tmp_path, capture_output=True, text=True,
                            timeout=120, env={**os.environ, "NO_COLOR": "1"})
    assert result.returncode == 0, f"{page.name}:{number}: {command}\n{result.stderr}"
    # What an example writes lands in the folder it ran in, as the text says.
    for out in re.findall(r"--out(?:-dir)? (\S+)", command):
        assert (tmp_path / out).exists(), f"{page.name}:{number}: {out} not written"
