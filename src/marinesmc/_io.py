"""Atomic output: a file is written under a temporary name in its folder and renamed into place, so a
reader (or an interrupted run) sees either the whole new file, the old one, or none."""

from __future__ import annotations

import json
import os
import re
import stat
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

from marinesmc.errors import ScenarioError

#: the files the command under way read as inputs (scenario, study, vehicle, table, plugin, result): resolved
#: path -> (device, inode); recorded only while a command tracks them (:func:`track_inputs`)
_INPUTS: dict[str, tuple[int, int]] = {}
_TRACKING = [False]


def track_inputs(on: bool) -> None:
    """Start (``on``) or end recording the inputs of one command (the command line does, around each command);
    either way the record starts empty. Outside a command (the Python API) nothing is recorded."""
    _INPUTS.clear()
    _TRACKING[0] = bool(on)


def note_input(path: str | Path) -> None:
    """Remember ``path`` as one of the command's inputs: :func:`check_output` never lets an output replace it."""
    if not _TRACKING[0]:
        return
    try:
        st = os.stat(path)
        key = str(Path(path).resolve())
    except (OSError, RuntimeError):
        return
    _INPUTS[key] = (st.st_dev, st.st_ino)


def check_output(path: str | Path, field: str = "--out") -> Path:
    """``path`` as an output file: a new file, or an existing regular file that is none of this process's
    inputs (:func:`note_input`). A directory, a symbolic link, a device, a FIFO or a socket is refused by name
    (one-line ScenarioError naming ``field``), and so is an input."""
    p = Path(path)
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        return p
    except OSError as exc:
        raise ScenarioError(field, f"cannot write {p}: {exc.strerror or exc}") from None
    mode = st.st_mode
    if not stat.S_ISREG(mode):
        what = ("a directory" if stat.S_ISDIR(mode) else "a symbolic link" if stat.S_ISLNK(mode)
                else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                else "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
        raise ScenarioError(field, f"{p} is {what}: an output is written only as a new or a regular file")
    try:
        key = str(p.resolve())
    except (OSError, RuntimeError):
        key = str(p)
    if _INPUTS.get(key) == (st.st_dev, st.st_ino):  # the very file read (not one that took its inode since)
        raise ScenarioError(field, f"{p} is one of this command's inputs: write the output elsewhere")
    return p


@contextmanager
def atomic_path(path: str | Path, field: str = "--out") -> Iterator[Path]:
    """Yield a temporary path beside ``path`` (same suffix); on success it replaces ``path``, on any
    error (an interrupt included) it is removed. ``path`` must be a valid output (:func:`check_output`)."""
    path = check_output(path, field)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ScenarioError(field, f"cannot create {path.parent}: {exc.strerror or exc}") from None
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")  # see _TEMPORARY
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


#: the name of :func:`atomic_path`'s temporary file: ``.<stem>.<pid>.tmp<suffix>``
_TEMPORARY = re.compile(r"^\..+\.(\d+)\.tmp(\.[^.]*)?$")


def remove_stale_temporaries(folder: Path) -> None:
    """Remove the temporary files of :func:`atomic_path` that a killed process left in ``folder``: only those whose
    process is no longer running, so that no process still writing loses its file."""
    for f in folder.glob(".*.tmp*"):
        m = _TEMPORARY.match(f.name)
        if m is None:
            continue
        try:
            os.kill(int(m.group(1)), 0)
        except ProcessLookupError:
            f.unlink(missing_ok=True)
        except OSError:  # running, under another user
            continue


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


#: the largest scenario, study or vehicle file read (bytes); tables (CSV) may be larger
MAX_FILE_BYTES = 8 * 2**20


MAX_TABLE_BYTES = 16 * 2**20


#: the deepest nesting of tables and lists accepted in a scenario
MAX_DEPTH = 32


def read_limited(path: Path, field: str, limit: int = MAX_FILE_BYTES, note: bool = True) -> str:
    """The UTF-8 text of a regular file of at most ``limit`` bytes (bad input: a one-line ScenarioError), noted
    as an input of the command (:func:`note_input`) unless ``note`` is False (a file the command updates in
    place, such as the metrics it merges its runs into)."""
    try:
        if not path.is_file():
            what = "no such file" if not path.exists() else "not a regular file"
            raise ScenarioError(field, f"cannot read {path}: {what}")
        with open(path, "rb") as fh:
            raw = fh.read(limit + 1)
        if note:
            note_input(path)
    except OSError as exc:
        raise ScenarioError(field, f"cannot read {path}: {exc.strerror or exc}") from None
    if len(raw) > limit:
        raise ScenarioError(field, f"{path} is larger than {limit // 2**20} MiB")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(field, f"{path} is not UTF-8 text") from None


class _SafeYamlLoader(yaml.SafeLoader):
    """yaml.SafeLoader that refuses aliases (no expansion bombs) and duplicate keys."""

    def compose_node(self, parent, index):  # noqa: ANN001, ANN201 - PyYAML's interface
        if self.check_event(yaml.AliasEvent):
            ev = self.peek_event()
            raise yaml.YAMLError(f"aliases (*{ev.anchor}) are not allowed (line {ev.start_mark.line + 1})")
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):  # noqa: ANN001, ANN201
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, str | int | float | bool):  # a list or a mapping as a key: nothing names it
                raise yaml.YAMLError(f"a mapping key must be a string or a number, not a {type(key).__name__} "
                                     f"(line {key_node.start_mark.line + 1})")
            if key in seen:
                raise yaml.YAMLError(f"duplicate key {key!r} (line {key_node.start_mark.line + 1})")
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"duplicate key {k!r}")
        out[k] = v
    return out


def check_depth(data: Any, field: str = "scenario", limit: int = MAX_DEPTH) -> None:
    """Refuse tables and lists nested deeper than ``limit`` (iteratively: no recursion limit hit here)."""
    stack = [(data, 1)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, dict | list):
            if d > limit:
                raise ScenarioError(field, f"nested deeper than {limit} levels")
            stack.extend((v, d + 1) for v in (node.values() if isinstance(node, dict) else node))


def parse_text(text: str, suffix: str, where: str, field: str = "file") -> Any:
    """Parse TOML, YAML (safe, no aliases) or JSON text; duplicate keys, integers too long to read and
    nesting deeper than :data:`MAX_DEPTH` are refused."""
    try:
        if suffix in (".yaml", ".yml"):
            data = yaml.load(text, Loader=_SafeYamlLoader)  # noqa: S506 - a SafeLoader subclass
        elif suffix == ".json":
            data = json.loads(text, object_pairs_hook=_no_duplicates)
        elif suffix == ".toml":
            data = tomllib.loads(text)
        else:
            raise ScenarioError(field, f"{where}: unknown format {suffix!r}; allowed: .toml, .yaml, .yml, .json")
    except RecursionError:
        raise ScenarioError(field, f"{where} is nested deeper than {MAX_DEPTH} levels") from None
    except json.JSONDecodeError as exc:
        raise ScenarioError(field, f"{where} is not valid JSON: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(field, f"{where} is not valid TOML: {exc}") from None
    except yaml.YAMLError as exc:
        msg = " ".join(str(exc).split())
        raise ScenarioError(field, f"{where} is not valid YAML: {msg}") from None
    except ValueError as exc:  # a duplicate JSON key, an integer of thousands of digits
        raise ScenarioError(field, f"{where}: {' '.join(str(exc).split())[:200]}") from None
    check_depth(data, field)
    return data


def read_file(path: Path) -> dict[str, Any]:
    data = parse_text(read_limited(path, "file"), path.suffix.lower(), str(path))
    if not isinstance(data, dict):
        raise ScenarioError("file", f"{path} must hold a table/mapping at the top level")
    return data
