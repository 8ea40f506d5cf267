"""Every public name has a docstring (as python-control's docstrings_test checks): the modules, classes,
functions and methods of the public modules, and every name the package face exports."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import marinesmc

PACKAGE = Path(__file__).resolve().parents[2] / "src" / "marinesmc"


def public_modules() -> list[Path]:
    """The package's modules whose dotted path has no private part (``_io``, ``sim/_fcf`` are private)."""
    return [p for p in sorted(PACKAGE.rglob("*.py"))
            if not any(part.startswith("_") and part != "__init__.py" for part in p.relative_to(PACKAGE).parts)]


def missing_docstrings(path: Path, root: Path = PACKAGE.parent) -> list[str]:
    """The public names of one module file without a docstring: the module, its public functions and classes,
    and the public methods of its public classes (properties included); named relative to ``root``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    rel = path.relative_to(root)
    out = [] if ast.get_docstring(tree) else [f"{rel}: module"]
    for node in tree.body:
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef) or node.name.startswith("_"):
            continue
        if not ast.get_docstring(node):
            out.append(f"{rel}:{node.lineno} {node.name}")
        if isinstance(node, ast.ClassDef):
            for m in node.body:
                if (isinstance(m, ast.FunctionDef | ast.AsyncFunctionDef) and not m.name.startswith("_")
                        and not ast.get_docstring(m)):
                    out.append(f"{rel}:{m.lineno} {node.name}.{m.name}")
    return out


def test_every_public_name_has_a_docstring():
    missing = [m for p in public_modules() for m in missing_docstrings(p)]
    assert missing == [], f"{len(missing)} public names without a docstring:\n" + "\n".join(missing)


def test_every_name_of_the_package_face_has_a_docstring():
    bare = [n for n in marinesmc.__all__ if n != "__version__" and not inspect.getdoc(getattr(marinesmc, n))]
    assert bare == []


def test_the_check_finds_a_missing_docstring(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text('"""A module."""\n\n\ndef documented():\n    """Yes."""\n\n\ndef bare():\n    pass\n\n\n'
                     'class C:\n    """A class."""\n\n    def m(self):\n        pass\n\n    def _private(self):\n'
                     '        pass\n')
    found = missing_docstrings(probe, tmp_path)
    assert [x.split(" ", 1)[1] for x in found] == ["bare", "C.m"]
    probe.write_text("x = 1\n")
    assert missing_docstrings(probe, tmp_path) == ["probe.py: module"]
