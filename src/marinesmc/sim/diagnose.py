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
import os
import re
import sys
import tempfile
import textwrap
from pathlib import Path
from typing import Any

from marinesmc._cache import CACHE_DIR
from marinesmc.errors import ScenarioError

#: numba's names of Python's operators, in the user's spelling
_OPS = {"add": "+", "iadd": "+=", "sub": "-", "isub": "-=", "mul": "*", "imul": "*=", "truediv": "/", "itruediv": "/=",
        "floordiv": "//", "mod": "%", "pow": "**", "neg": "unary -", "pos": "unary +", "lt": "<", "le": "<=",
        "gt": ">", "ge": ">=", "eq": "==", "ne": "!=", "setitem": "[...] =", "getitem": "[...]"}
#: colour codes numba may add to its text (NUMBA_COLOR_SCHEME)
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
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
    """numba's whole text in a log file of this user's cache folder (the same failure, the same file; None
    where none can be written)."""
    key = hashlib.sha256(re.sub(r"0x[0-9a-fA-F]+", "0x", text).encode()).hexdigest()[:12]
    for d in (Path(CACHE_DIR) / "errors", Path(tempfile.gettempdir()) / f"marinesmc-errors-{_uid()}"):
        try:
            d.mkdir(mode=0o700, parents=True, exist_ok=True)
            if d.is_symlink() or (hasattr(os, "getuid") and d.stat().st_uid != os.getuid()):
                continue
            path = d / f"{stem}-{key}.log"
            path.write_text(text, encoding="utf-8")
            return path
        except OSError:
            continue
    return None


def _uid() -> int:
    return os.getuid() if hasattr(os, "getuid") else 0


def _user_functions(kernels: list[Any]) -> dict[Path, dict[str, Any]]:
    """The compiled functions of the users' modules that define ``kernels`` (their helpers included), by file
    and name."""
    out: dict[Path, dict[str, Any]] = {}
    for fn in kernels:
        if not _is_users(fn):
            continue
        mod = sys.modules.get(getattr(getattr(fn, "py_func", fn), "__module__", "") or "")
        members = [fn] + [v for v in vars(mod).values() if hasattr(v, "py_func")] if mod is not None else [fn]
        for f in members:
            if not _is_users(f):
                continue
            src = _source_of(f)
            if src is not None:
                out.setdefault(src[0], {})[getattr(f, "py_func", f).__name__] = f
    return out


def _containing(funcs: dict[str, Any], line: int) -> Any:
    """The function of one file whose source holds ``line``, or None."""
    for f in funcs.values():
        src = _source_of(f)
        if src is not None and src[1] <= line < src[1] + len(src[2]):
            return f
    return None


def block_compile_error(exc: BaseException, kernels: list[Any]) -> ScenarioError | None:
    """The bad-input error for numba's ``exc`` while it compiled ``kernels`` (a block's step, output, update),
    where the text names a line of a user's file, or a name that a user's function reads; None otherwise (then
    the error is the package's own and is raised as it is)."""
    text = _ANSI.sub("", str(exc))
    files = _user_functions(kernels)
    if not files:
        return None
    where: tuple[Path, int] | None = None
    name_error = re.search(r"NameError: name '(\w+)' is not defined", text)
    if name_error:  # numba names the call, not the line: the function it was typing when the name was read
        callee = re.search(r"CPUDispatcher\(<function (\w+) at (0x[0-9a-fA-F]+)>", text[name_error.end():])
        for path, funcs in files.items():
            f = funcs.get(callee.group(1)) if callee else None
            if f is not None and id(getattr(f, "py_func", f)) != int(callee.group(2), 16):
                f = None  # a function of the same name elsewhere (a package block's own step)
            line = _line_of_name(_source_of(f), name_error.group(1)) if f is not None else None
            if line is not None:
                where = (path, line)
                break
    if where is None:
        for path, line in _locations(text):  # the innermost location in one of the users' files
            resolved = path.resolve()  # numba writes some paths relative to the working directory
            if resolved in files:
                where = (resolved, line)
                break
    if where is None:
        return None
    path, line = where
    fn = _containing(files[path], line)
    src_line, params = "", []
    if fn is not None:
        _, first, lines = _source_of(fn)
        src_line = lines[line - first]
        params = list(inspect.signature(getattr(fn, "py_func", fn)).parameters)
    words, hint = _in_words(text, src_line, params)
    log = _log(f"{type(exc).__name__}: {text}", path.stem)
    tail = f"; numba's full message: {log}" if log is not None else ""
    return ScenarioError(f"{path}:{line}", f"{words}\n  hint: {hint}{tail}")
