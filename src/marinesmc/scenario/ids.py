"""Ids: the built-in scenarios and studies shipped inside the package (``data/``), and the one place that
tells what an id names (:func:`classify`) and loads it: :func:`load_scenario`, :func:`load_study`,
:func:`load_runs`.

An id is a scenario or study file (``.toml``, ``.yaml``, ``.yml``, ``.json``), a built-in scenario, a built-in
study, or ``STUDY.VARIANT`` (one run of a built-in study). A study's base may itself be a scenario id, so
:func:`load_study` and :func:`load_scenario` may call each other, here and nowhere else.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import ValidationError

from marinesmc._io import read_file
from marinesmc.errors import ScenarioError, validation_error
from marinesmc.scenario.load import plugins_from_here, resolve, scenario_from_owned
from marinesmc.scenario.schema import Scenario
from marinesmc.scenario.studies import Study, expand

_DATA = Path(__file__).resolve().parent.parent / "data"
#: the file formats of scenarios and studies
FORMATS = (".toml", ".yaml", ".yml", ".json")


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
    """Ids of the built-in scenarios, sorted."""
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


@dataclass(frozen=True)
class Ident:
    """What an id names: ``kind`` "file" (a scenario or study file of the user's), "scenario" or "study" (built
    in), or "variant" (``study.variant`` of a built-in study); ``path`` the file; ``variant`` the variant's name."""

    kind: Literal["file", "scenario", "study", "variant"]
    path: Path
    name: str
    variant: str | None = None


def classify(ident: str | Path, files_first: bool = True) -> Ident | None:
    """What ``ident`` names, or None. With ``files_first`` (how a scenario or study is loaded) a name with a file
    suffix, or of anything that exists, is a file before it is a built-in id; without it (how ``reproduce``
    reads its ids) a built-in scenario or study comes first and a file must be a regular file. ``STUDY.VARIANT``
    is a variant only where no file or built-in id of that name comes before it."""
    t = str(ident)
    p = Path(ident)
    if files_first and (p.suffix.lower() in FORMATS or p.exists()):
        return Ident("file", p, t)
    bp, sp = builtin_path(t), builtin_study_path(t)
    if sp is not None and (bp is None or not files_first):  # reproduce's order: studies, then scenarios
        return Ident("study", sp, t)
    if bp is not None:
        return Ident("scenario", bp, t)
    if not files_first:
        return Ident("file", p, t) if p.is_file() else None
    if "." in t:
        study, variant = t.split(".", 1)
        sp = builtin_study_path(study)
        if sp is not None:
            return Ident("variant", sp, study, variant)
    return None


def _file(p: Path) -> tuple[dict[str, Any], Path]:
    if not p.exists():
        raise ScenarioError("file", f"cannot read {p}: no such file")
    return read_file(p), p.resolve().parent


def load_scenario(name_or_path: str | Path | dict[str, Any] | Scenario,
                  overrides: dict[str, Any] | None = None) -> Scenario:
    """Load a scenario from a built-in id (``STUDY.VARIANT`` included), a TOML/YAML/JSON file or plain data,
    with ``overrides``: dotted paths to values, e.g. ``{"timing.duration": 50}`` (s); plugin paths among them
    are relative to the working directory."""
    overrides = plugins_from_here(overrides)
    base_dir = None
    if isinstance(name_or_path, Scenario):
        data = name_or_path.to_dict()
    elif isinstance(name_or_path, dict):
        data = name_or_path
    else:
        it = classify(name_or_path)
        if it is None:
            raise ScenarioError(
                "scenario", f"{str(name_or_path)!r} is neither a file nor a built-in id (see 'marinesmc list')"
            )
        if it.kind == "study":
            raise ScenarioError("scenario", f"{it.name!r} is a study; use load_study or a variant id "
                                "STUDY.VARIANT")
        if it.kind == "variant":
            for sc in load_study(it.name, overrides, variant=it.variant):
                return sc
            names = ", ".join(v.name for v in study_info(it.name).variants)
            raise ScenarioError("scenario", f"study {it.name!r} has no variant {it.variant!r}; allowed: {names}")
        if it.kind == "file":
            data, base_dir = _file(it.path)
        else:
            data, base_dir = read_file(it.path), it.path.parent
    return scenario_from_owned(resolve(data, overrides), base_dir)  # resolve's copy is its own


def load_study(name_or_path: str | Path, overrides: dict[str, Any] | None = None,
               variant: str | None = None) -> list[Scenario]:
    """The scenarios of a study (a built-in study id or a study file): its base with each variant's overrides
    (then ``overrides``, plugin paths among them relative to the working directory); with ``variant`` only that
    one (so that ``overrides`` need only fit it)."""
    overrides = plugins_from_here(overrides)
    it = classify(name_or_path)
    study = builtin_study_path(str(name_or_path))
    if it is not None and it.kind == "file":
        data, base_dir = _file(it.path)
    elif study is not None:
        data, base_dir = read_file(study), study.parent
    else:
        raise ScenarioError("study", f"{str(name_or_path)!r} is neither a file nor a built-in study id")
    try:
        st = Study.model_validate(data)
    except ValidationError as exc:
        raise validation_error(exc, Study, tags_of=Scenario) from None
    if isinstance(st.base, str):  # a file beside the study, else any scenario id
        bpath = base_dir / st.base
        base = read_file(bpath) if bpath.exists() else load_scenario(st.base).to_dict()
    else:
        base = st.base
    return expand(st, base, base_dir, overrides, variant)


def load_runs(ident: str | Path, overrides: dict[str, Any] | None = None) -> list[Scenario] | None:
    """The scenarios an id names: every run of a built-in study, a built-in scenario, or a study or scenario
    file of the user's (a file with ``variants`` is a study); None where it names none of them (a
    ``STUDY.VARIANT`` id names one run: :func:`load_scenario`)."""
    it = classify(ident, files_first=False)
    if it is None:
        return None
    if it.kind == "study":
        return load_study(it.name, overrides)
    if it.kind == "scenario":
        return [load_scenario(it.name, overrides)]
    data = read_file(it.path)
    return load_study(it.path, overrides) if "variants" in data else [load_scenario(it.path, overrides)]


def study_info(name: str) -> Study:
    """The validated study file of a built-in study (its variants unexpanded)."""
    bp = builtin_study_path(name)
    if bp is None:
        raise ScenarioError("study", f"{name!r} is not a built-in study")
    return Study.model_validate(read_file(bp))
