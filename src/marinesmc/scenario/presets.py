"""Presets: named, validated option sets that expand into explicit scenario sections, registered by name.

A scenario may carry ``[preset] name = "zhou2024" ...``. At load time the preset's options are validated,
expanded into the vehicle, timing, reference, disturbance, controller, observer, metrics and paper_values
sections, and every choice (each spec ambiguity A-n included) is recorded under ``options``. Sections the
scenario gives itself are merged over the expansion (the file wins). The resolved scenario no longer holds
the preset: it is fully explicit.

Each paper module (:mod:`marinesmc.studies.papers`) registers its preset with :func:`register_preset`; the
package face imports them, so a preset is looked up here by its name alone.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pydantic import BaseModel, ValidationError

from marinesmc.errors import ScenarioError

#: a preset's expansion: the preset table (``name`` and its options) -> scenario sections
Expander = Callable[[dict[str, Any]], dict[str, Any]]

_PRESETS: dict[str, Expander] = {}


def register_preset(name: str, expand: Expander) -> Expander:
    """Register ``expand`` as the preset ``name`` (what a scenario's ``preset.name`` gives)."""
    old = _PRESETS.get(name)
    if old is not None and old.__module__ != expand.__module__:
        raise ValueError(f"preset {name!r} is already registered by {old.__module__}")
    _PRESETS[name] = expand
    return expand


def presets() -> dict[str, Expander]:
    """The registered presets by name."""
    return dict(_PRESETS)


def expand_preset(preset: dict[str, Any]) -> dict[str, Any]:
    """Expand a preset table into scenario sections (an unknown name is bad input naming the registered ones)."""
    if not isinstance(preset, dict):
        raise ScenarioError("preset", "must be a table with at least a name")
    name = preset.get("name")
    if name not in _PRESETS:
        raise ScenarioError("preset.name", f"unknown preset {name!r}; allowed: {', '.join(sorted(_PRESETS))}")
    return _PRESETS[name](preset)


def validate_preset(model: type[BaseModel], preset: dict[str, Any]) -> Any:
    """Validate a preset table with its pydantic model; errors name the field as preset.<field>."""
    try:
        return model.model_validate(preset)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(x) for x in err["loc"])
        msg = "unknown option" if err["type"] == "extra_forbidden" else err["msg"]
        raise ScenarioError(f"preset.{loc}", msg) from None
