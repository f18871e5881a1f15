"""ARCHITECTURE.md's rules hold for the code (scripts/architecture.py), and the checker finds the
violations it exists for: files importing each other and a crate using one its row forbids."""
import pathlib
import subprocess
import sys
import textwrap

ROOT = pathlib.Path(__file__).resolve().parent.parent
CHECK = ROOT / "scripts" / "architecture.py"


def check(root: pathlib.Path | None = None) -> subprocess.CompletedProcess:
    args = [sys.executable, str(CHECK)] + (["--root", str(root)] if root else [])
    return subprocess.run(args, capture_output=True, text=True)


def test_the_house_keeps_its_rules():
    result = check()
    assert result.returncode == 0, result.stdout + result.stderr
    assert "no file cycles, no forbidden dependency" in result.stdout


def write(path: pathlib.Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text))


def small_workspace(tmp_path: pathlib.Path, engine_deps: str, engine_files: dict[str, str]) -> pathlib.Path:
    write(tmp_path / "Cargo.toml", '[workspace]\nmembers = ["engine", "robot"]\n')
    write(tmp_path / "ARCHITECTURE.md", """\
        | crate | owns | may use (ours) | must not use |
        |---|---|---|---|
        | `engine` | the engine | nothing | the robot: `robot`, plotting (`plotters`) |
        | `robot` | the robot | nothing | |
        """)
    write(tmp_path / "engine" / "Cargo.toml", f'[package]\nname = "engine"\n\n[dependencies]\n{engine_deps}')
    write(tmp_path / "robot" / "Cargo.toml", '[package]\nname = "robot"\n')
    write(tmp_path / "robot" / "src" / "lib.rs", "pub fn roll() {}\n")
    for name, text in engine_files.items():
        write(tmp_path / "engine" / "src" / name, text)
    return tmp_path


CLEAN = {
    "lib.rs": "pub mod a;\npub mod b;\nmod c;\n",
    "a.rs": "use crate::b::B;\npub struct A(B);\n",
    "b.rs": "// crate::a::A named in a comment is no import\npub struct B;\nconst S: &str = \"super::a\";\n",
    "c.rs": "use super::a::A;\n#[cfg(test)]\nmod tests {\n    use super::*;\n}\n",
}


def test_a_clean_workspace_passes(tmp_path):
    result = check(small_workspace(tmp_path, "", CLEAN))
    assert result.returncode == 0, result.stdout


def test_files_importing_each_other_are_named(tmp_path):
    files = dict(CLEAN)
    files["b.rs"] = "use crate::a::A;\npub struct B;\n"
    result = check(small_workspace(tmp_path, "", files))
    assert result.returncode == 1
    assert "engine: files import each other: engine/src/a.rs -> engine/src/b.rs -> engine/src/a.rs" in result.stdout


def test_a_ring_through_a_parent_and_its_child_is_named(tmp_path):
    files = dict(CLEAN)
    files["lib.rs"] = "pub mod a;\npub mod b;\nmod c;\npub mod d;\n"
    files["d.rs"] = "mod inner;\npub use inner::Item;\npub struct Helper;\n"
    files["d/inner.rs"] = "use super::{Helper};\npub struct Item(Helper);\n"
    result = check(small_workspace(tmp_path, "", files))
    assert result.returncode == 1
    assert "engine/src/d/inner.rs -> engine/src/d.rs -> engine/src/d/inner.rs" in result.stdout


def test_a_forbidden_crate_is_named(tmp_path):
    deps = 'robot = { path = "../robot" }\nplotters = "0.3"\n'
    result = check(small_workspace(tmp_path, deps, CLEAN))
    assert result.returncode == 1
    assert "engine uses `robot` (directly), which its row lists under \"must not use\"" in result.stdout
    assert "engine uses `plotters` (directly)" in result.stdout
    assert "engine depends on `robot`, which its row does not list under \"may use (ours)\"" in result.stdout
