#!/usr/bin/env python3
"""The house rules of ARCHITECTURE.md, checked against the code.

1. No two source files import each other, directly or around a ring: for every crate of the
   workspace (and the fuzz workspace), each file's `use` paths and inline paths (`crate::`,
   `super::`, `self::`, a child module's name) are resolved to the file that defines the module,
   and the file graph must have no cycle.
2. Each crate uses only what its row of the crate table allows: the crates named in backticks in
   the "must not use" column are not among its dependencies (normal and build; ours followed
   through our other crates, a third-party crate as a direct dependency: what the crate's own code
   can call), and the crates of ours it depends on are all named in "may use (ours)".

Prints every violation and exits with 1 where there is one. `--graph` prints the file graph;
`--root DIR` checks another workspace (the tests plant violations in a small one).
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if "--root" in sys.argv:
    ROOT = Path(sys.argv[sys.argv.index("--root") + 1]).resolve()
ARCHITECTURE = ROOT / "ARCHITECTURE.md"

# ---------------------------------------------------------------- Rust source, read just enough


def strip_comments_and_strings(text: str) -> str:
    """The code without comments, string and char literals (their contents could look like paths)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if text.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif text.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                else:
                    i += 1
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            hashes = re.match(r'r(#*)"', text[i:]).group(1)
            end = text.find('"' + hashes, i + 2 + len(hashes))
            i = n if end < 0 else end + 1 + len(hashes)
            out.append('""')
        elif c == '"':
            i += 1
            while i < n and text[i] != '"':
                i += 2 if text[i] == "\\" else 1
            i += 1
            out.append('""')
        elif c == "'" and re.match(r"'(\\.[^']*|[^\\'])'", text[i:i + 12]):
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:])
            i += len(m.group(0))
        else:
            out.append(c)
            i += 1
    return "".join(out)


def use_paths(code: str) -> list[tuple[int, list[str]]]:
    """Every path a `use` statement names, its braces expanded, with where it stands."""
    paths = []
    for m in re.finditer(r"\buse\s+([^;]+);", code):
        paths.extend((m.start(), p) for p in expand(m.group(1).strip()))
    return paths


def inline_modules(code: str) -> list[tuple[int, int, str]]:
    """The `mod name { ... }` blocks of a file: (start, end, name)."""
    spans = []
    for m in re.finditer(r"\bmod\s+(\w+)\s*\{", code):
        depth, i = 1, m.end()
        while i < len(code) and depth:
            depth += {"{": 1, "}": -1}.get(code[i], 0)
            i += 1
        spans.append((m.start(), i, m.group(1)))
    return spans


def expand(tree: str) -> list[list[str]]:
    tree = re.sub(r"\s+as\s+\w+", "", tree)
    tree = re.sub(r"\s+", "", tree)
    if tree.startswith("::"):
        tree = tree[2:]
    brace = tree.find("{")
    if brace < 0:
        return [[s for s in tree.split("::") if s]]
    prefix = tree[:brace].rstrip(":")
    body = tree[brace + 1:tree.rfind("}")]
    parts, depth, start = [], 0, 0
    for i, c in enumerate(body):
        if c == "{":
            depth += 1
        elif c == "}":
            depth -= 1
        elif c == "," and depth == 0:
            parts.append(body[start:i])
            start = i + 1
    parts.append(body[start:])
    out = []
    for p in parts:
        if not p:
            continue
        for tail in expand(p):
            out.append(([s for s in prefix.split("::") if s]) + tail)
    return out


INLINE = re.compile(r"(?<![\w:$])((?:crate|super|self)(?:::\w+)+)")
CHILD_INLINE = r"(?<![\w:$]){name}::\w+"


class Crate:
    def __init__(self, name: str, roots: list[Path]):
        self.name = name
        self.files: dict[Path, tuple[str, ...]] = {}  # file -> module path
        self.modules: dict[tuple[str, ...], Path] = {}
        self.children: dict[Path, set[str]] = {}
        for root in roots:
            self.walk(root, ())

    def walk(self, file: Path, module: tuple[str, ...]) -> None:
        if file in self.files:
            return
        self.files[file] = module
        self.modules[module] = file
        code = strip_comments_and_strings(file.read_text(encoding="utf-8"))
        self.children[file] = set()
        # `mod name;` with a file of its own (inline `mod name { ... }` stays in this file).
        base = file.parent if file.name in ("mod.rs", "lib.rs", "main.rs") else file.with_suffix("")
        for m in re.finditer(r"^\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*;", code, re.M):
            child = m.group(1)
            for candidate in (base / f"{child}.rs", base / child / "mod.rs"):
                if candidate.exists():
                    self.children[file].add(child)
                    self.walk(candidate, module + (child,))
                    break

    def target(self, file: Path, inline: list[str], segments: list[str]) -> Path | None:
        """The file a path from `file` (inside its inline modules `inline`) leads to: its deepest
        module that has a file."""
        module = list(self.files[file]) + inline
        if not segments:
            return None
        head = segments[0]
        if head == "crate":
            module, rest = [], segments[1:]
        elif head in ("super", "self"):
            rest = segments
            while rest and rest[0] in ("super", "self"):
                if rest[0] == "super":
                    if not module:
                        return None
                    module.pop()
                rest = rest[1:]
        elif head in self.children.get(file, ()) and not inline:
            rest = segments
        else:
            return None  # another crate, std, or an item of this file
        found = self.modules.get(tuple(module))
        for s in rest:
            module.append(s)
            if tuple(module) in self.modules:
                found = self.modules[tuple(module)]
            else:
                break
        return found

    def edges(self) -> dict[Path, set[Path]]:
        graph: dict[Path, set[Path]] = {}
        for file in self.files:
            code = strip_comments_and_strings(file.read_text(encoding="utf-8"))
            spans = inline_modules(code)
            base = self.files[file]
            for _, _, name in spans:
                self.modules.setdefault(base + (name,), file)
            paths = use_paths(code)
            paths += [(m.start(), m.group(1).split("::")) for m in INLINE.finditer(code)]
            for child in self.children[file]:
                for m in re.finditer(CHILD_INLINE.format(name=re.escape(child)), code):
                    paths.append((m.start(), m.group(0).split("::")))
            targets = set()
            for at, p in paths:
                inline = [name for start, end, name in spans if start <= at < end]
                t = self.target(file, inline, p)
                if t is not None and t != file:
                    targets.add(t)
            graph[file] = targets
        return graph


def cycles(graph: dict[Path, set[Path]]) -> list[list[Path]]:
    """The strongly connected components of more than one file (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def ring(component: list[Path], graph: dict[Path, set[Path]]) -> list[Path]:
    """One concrete ring through the component, for the message."""
    members = set(component)
    start = component[0]
    path, seen = [start], {start}
    while True:
        nxt = sorted(w for w in graph[path[-1]] if w in members)
        back = [w for w in nxt if w in seen]
        if back:
            return path[path.index(back[0]):] + [back[0]]
        fresh = [w for w in nxt if w not in seen]
        if not fresh:
            return path
        path.append(fresh[0])
        seen.add(fresh[0])


# ---------------------------------------------------------------- crates and their rows


def manifests() -> list[Path]:
    ws = tomllib.loads((ROOT / "Cargo.toml").read_text())
    found = [ROOT / m / "Cargo.toml" for m in ws["workspace"]["members"]]
    if (ROOT / "fuzz" / "Cargo.toml").exists():
        found.append(ROOT / "fuzz" / "Cargo.toml")
    return found


def crate_roots(manifest: Path, data: dict) -> list[Path]:
    base = manifest.parent
    roots = []
    lib = data.get("lib", {}).get("path", "src/lib.rs")
    if (base / lib).exists():
        roots.append(base / lib)
    for b in data.get("bin", []):
        roots.append(base / b["path"])
    if data.get("package", {}).get("autobins", True):
        if (base / "src/main.rs").exists():
            roots.append(base / "src/main.rs")
        bins = base / "src" / "bin"
        if bins.is_dir():
            roots += sorted(bins.glob("*.rs")) + sorted(bins.glob("*/main.rs"))
    for kind in ("tests", "benches", "examples", "fuzz_targets"):
        d = base / kind
        if d.is_dir():
            roots += sorted(d.glob("*.rs"))
    return sorted(set(roots))


def dependencies(data: dict) -> set[str]:
    deps = set()
    for table in ("dependencies", "build-dependencies"):
        deps |= set(data.get(table, {}))
    return deps


def rules() -> dict[str, tuple[set[str], set[str]]]:
    """crate -> (may use (ours), must not use), the crates named in backticks in each column."""
    table = {}
    for line in ARCHITECTURE.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 4 or not cells[0].startswith("`"):
            continue
        names = re.findall(r"`([\w-]+)`", cells[0])
        if not names:
            continue
        may = set(re.findall(r"`([\w-]+)`", cells[2]))
        must_not = set(re.findall(r"`([\w-]+)`", cells[3]))
        for name in names:
            table[name] = (may, must_not)
    return table


def main() -> int:
    problems = []
    show_graph = "--graph" in sys.argv
    crates = {}
    for manifest in manifests():
        data = tomllib.loads(manifest.read_text())
        name = data["package"]["name"]
        crates[name] = (manifest, data)
        crate = Crate(name, crate_roots(manifest, data))
        graph = crate.edges()
        if show_graph:
            for f, ts in sorted(graph.items()):
                for t in sorted(ts):
                    print(f"{name}: {f.relative_to(ROOT)} -> {t.relative_to(ROOT)}")
        for component in cycles(graph):
            shown = " -> ".join(str(p.relative_to(ROOT)) for p in ring(component, graph))
            problems.append(f"{name}: files import each other: {shown}")

    ours = set(crates)
    table = rules()
    for name, (manifest, data) in sorted(crates.items()):
        row_name = "fuzz" if manifest.parent.name == "fuzz" else name
        if row_name not in table:
            problems.append(f"{name}: no row in ARCHITECTURE.md's crate table")
            continue
        may, must_not = table[row_name]
        direct = dependencies(data)
        for dep in sorted(direct & ours - may):
            problems.append(f"{name} depends on `{dep}`, which its row does not list under \"may use (ours)\"")
        # What it reaches through our crates.
        reached, todo = set(direct), [d for d in direct if d in ours]
        while todo:
            d = todo.pop()
            for dd in dependencies(crates[d][1]):
                if dd not in reached:
                    reached.add(dd)
                    if dd in ours:
                        todo.append(dd)
        for dep in sorted((reached & must_not & ours) | (direct & must_not)):
            how = "directly" if dep in direct else "through our crates"
            problems.append(f"{name} uses `{dep}` ({how}), which its row lists under \"must not use\"")

    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} violation(s) of ARCHITECTURE.md")
        return 1
    print(f"ARCHITECTURE.md holds: {len(crates)} crates, no file cycles, no forbidden dependency")
    return 0


if __name__ == "__main__":
    sys.exit(main())
