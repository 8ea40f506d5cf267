"""The package's import graph, imports inside functions included: no cycle, no module that imports the package
face, no private name taken from another package, and the layers contract of pyproject.toml (import-linter)."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "src" / "marinesmc"


def module_names(pkg: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package at ``pkg``."""
    out = {}
    for p in sorted(pkg.rglob("*.py")):
        parts = list(p.relative_to(pkg.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _absolute(mod: str, is_pkg: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph(pkg: Path) -> tuple[dict[str, set[str]], list[tuple[str, str, str]]]:
    """(module -> the package's modules it imports, anywhere in its file; the (importer, module, name) of every
    ``from X import _name`` where ``_name`` is not a module)."""
    mods = module_names(pkg)
    root = pkg.name
    edges: dict[str, set[str]] = {m: set() for m in mods}
    private: list[tuple[str, str, str]] = []
    for mod, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):  # every import, at the top or inside a function
            if isinstance(node, ast.ImportFrom):
                target = _absolute(mod, path.name == "__init__.py", node)
                if target != root and not target.startswith(root + "."):
                    continue
                for a in node.names:
                    sub = f"{target}.{a.name}"
                    if sub in mods:
                        edges[mod].add(sub)
                    else:
                        edges[mod].add(target)
                        if a.name.startswith("_") and not a.name.startswith("__"):
                            private.append((mod, target, a.name))
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name == root or a.name.startswith(root + "."):
                        edges[mod].add(a.name)
    return edges, private


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One import cycle as a list of modules (the first repeated at the end), or None."""
    state: dict[str, int] = {}  # 1: on the path, 2: done
    for start in sorted(edges):
        if state.get(start):
            continue
        path = [start]
        stack = [iter(sorted(edges.get(start, ())))]
        state[start] = 1
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                stack.pop()
                continue
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if not state.get(nxt) and nxt in edges:
                state[nxt] = 1
                path.append(nxt)
                stack.append(iter(sorted(edges[nxt])))
    return None


def _package_of(mod: str, mods: dict[str, Path]) -> str:
    """The package a module belongs to (a package's own __init__ belongs to the package itself)."""
    return mod if mods[mod].name == "__init__.py" else mod.rsplit(".", 1)[0]


def test_the_package_has_no_import_cycle():
    edges, _ = import_graph(PACKAGE)
    assert find_cycle(edges) is None, " -> ".join(find_cycle(edges) or [])


def test_no_module_imports_the_package_face():
    edges, _ = import_graph(PACKAGE)
    importers = sorted(m for m, ts in edges.items() if "marinesmc" in ts and m != "marinesmc")
    assert importers == [], f"these import marinesmc/__init__.py: {importers}"


def test_no_private_name_crosses_a_package_boundary():
    _, private = import_graph(PACKAGE)
    mods = module_names(PACKAGE)
    crossing = [(m, t, n) for m, t, n in private if _package_of(m, mods) != _package_of(t, mods)]
    assert crossing == []


def _fixture_package(tmp: Path, back_import: bool) -> Path:
    pkg = tmp / "pkg"
    (pkg / "low").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "low" / "__init__.py").write_text("")
    (pkg / "low" / "base.py").write_text("X = 1\n")
    (pkg / "high.py").write_text("from pkg.low.base import X\n\n\ndef f():\n    return X\n")
    if back_import:  # a lazy back-import, the kind a top-level scan would miss
        (pkg / "low" / "base.py").write_text("X = 1\n\n\ndef g():\n    from ..high import f\n\n    return f()\n")
    return pkg


def test_the_cycle_test_catches_a_back_import_inside_a_function(tmp_path):
    assert find_cycle(import_graph(_fixture_package(tmp_path / "clean", False))[0]) is None
    cycle = find_cycle(import_graph(_fixture_package(tmp_path / "cyclic", True))[0])
    assert cycle is not None and set(cycle) == {"pkg.high", "pkg.low.base"}


def test_the_graph_sees_every_kind_of_import(tmp_path):
    pkg = tmp_path / "p"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("_hidden = 1\n")
    (pkg / "b.py").write_text("import p.a\nfrom . import a\nfrom .a import _hidden\n")
    edges, private = import_graph(pkg)
    assert edges["p.b"] == {"p.a"}
    assert private == [("p.b", "p.a", "_hidden")]


@pytest.mark.slow
def test_the_layers_contract_holds():
    """import-linter's layers contract ([tool.importlinter] in pyproject.toml): cli, bridges, studies,
    analysis, sim, scenario | observers, controllers, stages, vehicles, foundations."""
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which("lint-imports")
    if exe is None:
        pytest.skip("import-linter is not installed (pip install -e '.[test]')")
    out = subprocess.run([exe, "--config", str(ROOT / "pyproject.toml")], cwd=ROOT, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
