"""Paper presets: named, validated option sets that expand into explicit scenario sections.

A scenario may carry ``[preset] name = "zhou2024" ...``. At load time the preset's options
are validated, expanded into the vehicle, timing, reference, disturbance, controller, observer,
metrics and paper_values sections, and every choice (each spec ambiguity A-n included) is
recorded under ``options``. Sections the scenario gives itself are merged over the expansion
(the file wins). The resolved scenario no longer holds the preset: it is fully explicit.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from marinesmc.errors import ScenarioError

Expander = Callable[[dict[str, Any]], dict[str, Any]]


def _registry() -> dict[str, Expander]:
    from marinesmc.studies.papers import liu2019, tan2025, tugal2022, zhou2024

    return {"zhou2024": zhou2024.expand, "liu2019": liu2019.expand, "tugal2022": tugal2022.expand,
            "tan2025": tan2025.expand}


def expand_preset(preset: dict[str, Any]) -> dict[str, Any]:
    """Expand a preset table into scenario sections."""
    if not isinstance(preset, dict):
        raise ScenarioError("preset", "must be a table with at least a name")
    reg = _registry()
    name = preset.get("name")
    if name not in reg:
        raise ScenarioError("preset.name", f"unknown preset {name!r}; allowed: {', '.join(sorted(reg))}")
    return reg[name](preset)


def paper_module(name: str):
    """The module of a paper preset (with its ``figures(results, outdir)``), or None."""
    import importlib

    if name not in _registry():
        return None
    return importlib.import_module(f"{__name__}.{name}")


def validate_preset(model: type, preset: dict[str, Any]):
    """Validate a preset table with its pydantic model; errors name the field as preset.<field>."""
    from pydantic import ValidationError

    try:
        return model.model_validate(preset)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(x) for x in err["loc"])
        msg = "unknown option" if err["type"] == "extra_forbidden" else err["msg"]
        raise ScenarioError(f"preset.{loc}", msg) from None


def deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over`` merged into ``base`` recursively (tables merge, everything else replaces)."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out
