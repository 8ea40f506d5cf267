"""Registry of the built-in scenarios and studies shipped inside the package (``data/``)."""

from __future__ import annotations

import tomllib
from pathlib import Path

_DATA = Path(__file__).resolve().parent.parent / "data"


def _ids(sub: str) -> dict[str, Path]:
    d = _DATA / sub
    return {p.stem: p for p in sorted(d.glob("*.toml"))}


def builtin_path(name: str) -> Path | None:
    """Path of a built-in scenario file, or None."""
    return _ids("scenarios").get(name)


def builtin_study_path(name: str) -> Path | None:
    """Path of a built-in study file, or None."""
    return _ids("studies").get(name)


def builtin_scenarios() -> list[str]:
    return list(_ids("scenarios"))


def builtin_studies(default_only: bool = False) -> list[str]:
    """Ids of the built-in studies; with ``default_only`` those that ``marinesmc reproduce`` runs
    without arguments (a study file with ``default = false`` runs only when named)."""
    ids = _ids("studies")
    if not default_only:
        return list(ids)
    return [k for k, p in ids.items() if tomllib.loads(p.read_text(encoding="utf-8")).get("default", True)]


def describe(name: str) -> tuple[str, str]:
    """(kind, description) of a built-in id: kind is 'scenario' or 'study'."""
    p = builtin_path(name)
    kind = "scenario"
    if p is None:
        p = builtin_study_path(name)
        kind = "study"
    if p is None:
        raise KeyError(name)
    data = tomllib.loads(p.read_text(encoding="utf-8"))
    return kind, str(data.get("description", ""))
