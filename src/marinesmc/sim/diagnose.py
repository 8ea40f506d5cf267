"""A user's block that does not compile is bad input: numba's error, read back to the user's own file and line.

numba reports a typing error in a block as a long text about the generated control update that calls it. A
block of the package's own never fails to compile; a plugin's (a file named in a scenario's ``plugins``, or an
entry point's module) may. :func:`block_compile_error` turns numba's text into a :class:`ScenarioError` of at
most three lines: the plugin file and line of the mistake, the mistake in words, and a hint with the path of
a log file that keeps numba's whole text.
"""

from __future__ import annotations

import ast
import hashlib
import inspect
import re
import tempfile
import textwrap
from pathlib import Path
from typing import Any

from marinesmc.errors import ScenarioError

#: numba's names of Python's operators, in the user's spelling
_OPS = {"add": "+", "iadd": "+=", "sub": "-", "isub": "-=", "mul": "*", "imul": "*=", "truediv": "/", "itruediv": "/=",
        "floordiv": "//", "mod": "%", "pow": "**", "neg": "unary -", "pos": "unary +", "lt": "<", "le": "<=",
        "gt": ">", "ge": ">=", "eq": "==", "ne": "!=", "setitem": "[...] =", "getitem": "[...]"}
#: the arguments of the kernels a block defines that are numbers (every other argument is an array)
_SCALARS = {"t", "Tc"}


def _is_users(fn: Any) -> bool:
    module = getattr(getattr(fn, "py_func", fn), "__module__", "") or ""
    return not module.startswith("marinesmc.")


def _source_of(fn: Any) -> tuple[Path, int, list[str]] | None:
    py = getattr(fn, "py_func", fn)
    try:
        lines, first = inspect.getsourcelines(py)
        return Path(inspect.getsourcefile(py) or "").resolve(), first, lines
    except (OSError, TypeError):
        return None


def _locations(text: str) -> list[tuple[Path, int]]:
    """Every (file, line) numba's text names, innermost first."""
    out = []
    for m in re.finditer(r" at (/\S+?\.py) \((\d+)\)|File \"([^\"]+\.py)\", line (\d+)", text):
        path, line = (m.group(1), m.group(2)) if m.group(1) else (m.group(3), m.group(4))
        out.append((Path(path), int(line)))
    return out


def _line_of_name(src: tuple[Path, int, list[str]], name: str) -> int | None:
    """The first line of a function's source that reads the global ``name``."""
    path, first, lines = src
    try:
        tree = ast.parse(textwrap.dedent("".join(lines)))
    except SyntaxError:
        return None
    hits = [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Name) and n.id == name]
    return first + min(hits) - 1 if hits else None


def _bare_arrays(line: str, params: list[str]) -> list[str]:
    """The array arguments of the kernel that a source line uses whole (not indexed, not passed on)."""
    arrays = [p for p in params if p not in _SCALARS]
    try:
        tree = ast.parse(line.strip())
    except SyntaxError:
        return []
    used, indexed = [], set()
    for n in ast.walk(tree):
        if isinstance(n, ast.Subscript) and isinstance(n.value, ast.Name):
            indexed.add(id(n.value))
        if isinstance(n, ast.Call):
            indexed.update(id(a) for a in n.args)
            indexed.add(id(n.func))
        if isinstance(n, ast.Assign | ast.AugAssign):
            for tgt in (n.targets if isinstance(n, ast.Assign) else [n.target]):
                for m in ast.walk(tgt):
                    if isinstance(m, ast.Name):
                        indexed.add(id(m))
        if isinstance(n, ast.Attribute):
            indexed.add(id(n.value))
    for n in ast.walk(tree):
        if isinstance(n, ast.Name) and n.id in arrays and id(n) not in indexed and n.id not in used:
            used.append(n.id)
    return used


def _in_words(text: str, line: str, params: list[str]) -> tuple[str, str]:
    """(the mistake in words, a hint) from numba's text and the source line it names."""
    m = re.search(r"NameError: name '(\w+)' is not defined", text)
    if m:
        return (f"`{m.group(1)}` is not defined",
                "define or import it in the plugin file (a kernel reads the module's globals when it compiles)")
    m = re.search(r"Unknown attribute '(\w+)' of type ([^\n]+)", text)
    if m:
        return (f"`.{m.group(1)}` is not an attribute of {m.group(2).strip()}",
                "numba supports only part of numpy's attributes on arrays")
    m = re.search(r"No implementation of function Function\(<[^>]*?(?:function|method) (\w+)>\) found for signature:"
                  r"\s*\n\s*\n?\s*>>> (\w+)\(([^\n]*)\)", text)
    if m:
        op, args = _OPS.get(m.group(1), m.group(1)), m.group(3)
        bare = _bare_arrays(line, params) if "array(" in args else []
        if bare:
            names = ", ".join(f"`{b}`" for b in bare)
            return (f"{names} {'is an array' if len(bare) == 1 else 'are arrays'} where a number is expected",
                    f"index it ({bare[0]}[i]) or reduce it (a loop, or np.sum)")
        return f"`{op}` is not defined for ({args})", "check the types of the values on that line"
    m = re.search(r"Cannot unify ([^\n]+)", text)
    if m:
        return (f"a variable takes two types: {m.group(1).strip()}",
                "give each variable one type on every path (e.g. 0.0 rather than 0 for a float)")
    first = next((ln.strip() for ln in text.splitlines() if ln.strip() and not ln.startswith("Failed in")), "")
    return (first[:160] or "numba cannot compile it", "see numba's text in the log file")


def _log(text: str, stem: str) -> Path | None:
    """numba's whole text in a log file (None where none can be written)."""
    d = Path(tempfile.gettempdir()) / "marinesmc-errors"
    try:
        d.mkdir(parents=True, exist_ok=True)
        path = d / f"{stem}-{hashlib.sha256(text.encode()).hexdigest()[:12]}.log"
        path.write_text(text, encoding="utf-8")
        return path
    except OSError:
        return None


def block_compile_error(exc: BaseException, kernels: list[Any]) -> ScenarioError | None:
    """The bad-input error for numba's ``exc`` while it compiled ``kernels`` (a block's step, output, update),
    where one of them is a user's and the text names a line of its file or a name it reads; None otherwise
    (then the error is the package's own and is raised as it is)."""
    text = str(exc)
    users = [(fn, src) for fn in kernels if _is_users(fn) and (src := _source_of(fn)) is not None]
    if not users:
        return None
    files = {src[0]: (fn, src) for fn, src in users}
    where: tuple[Path, int] | None = None
    for path, line in _locations(text):  # the innermost location in one of the user's files
        hit = next((p for p in files if p == path.resolve() or (not path.is_absolute() and p.name == path.name)), None)
        if hit is not None:
            where = (hit, line)
            break
    if where is None:
        m = re.search(r"NameError: name '(\w+)' is not defined", text)
        for p, (_, src) in files.items():
            line = _line_of_name(src, m.group(1)) if m else None
            if line is not None:
                where = (p, line)
                break
    if where is None:
        return None
    path, line = where
    fn, (_, first, lines) = files[path]
    src_line = lines[line - first] if 0 <= line - first < len(lines) else ""
    params = list(inspect.signature(getattr(fn, "py_func", fn)).parameters)
    words, hint = _in_words(text, src_line, params)
    log = _log(f"{type(exc).__name__}: {text}", path.stem)
    tail = f"; numba's full message: {log}" if log is not None else ""
    return ScenarioError(f"{path}:{line}", f"{words}\n  hint: {hint}{tail}")
