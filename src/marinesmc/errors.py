"""Error types: bad input (exit code 2) and numerical failure (exit code 1), and the one formatting of a
pydantic validation error as bad input (:func:`validation_error`)."""

from __future__ import annotations

import difflib
import re
import typing
from typing import Any

from pydantic import BaseModel, ValidationError


class ScenarioError(ValueError):
    """Bad input. ``field`` is the dotted path of the offending field (``timing.plant_rate_hz``)."""

    def __init__(self, field: str, message: str):
        # one line, whatever a user's key or value holds: control characters (a newline in a key) are escaped
        self.field = _one_line(str(field))
        self.message = _one_line(str(message))
        super().__init__(f"{self.field}: {self.message}")

    def __reduce__(self):  # picklable, so that a worker process can report it
        return (type(self), (self.field, self.message))


def _one_line(text: str) -> str:
    """``text`` with its control characters (newlines, tabs, escapes) written as Python escapes."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class NumericalError(RuntimeError):
    """The simulation failed numerically (NaN, divergence, singular attitude).

    ``t`` is the simulated time (s) of the failure and ``state`` the plant state there.
    """

    def __init__(self, reason: str, t: float, state: dict[str, float], scenario: str = ""):
        self.reason = reason
        self.t = t
        self.state = state
        self.scenario = scenario
        st = ", ".join(f"{k}={v:.6g}" for k, v in state.items())
        where = f" in {scenario}" if scenario else ""
        super().__init__(f"numerical failure{where} at t={t:.4f} s: {reason}; state: {st}")

    def __reduce__(self):
        return (type(self), (self.reason, self.t, self.state, self.scenario))


class SearchError(RuntimeError):
    """A search (tuning) that found no finite objective value in any trial (exit code 1)."""


class LinkError(RuntimeError):
    """A vehicle link failed: no answer, a refused command, or a vehicle not set up for the bridge (exit code 1)."""


# ---------------------------------------------------------------------------------- validation errors
#: the names pydantic gives the members of a union (dict[str,float], list[constrained-float], ...): never a field
_TYPE_TAG = re.compile(r"^(dict|list|tuple|set|frozenset|str|int|float|bool|none|union|literal|nullable|chain|"
                       r"constrained-[\w-]+|function-[\w-]+|json-or-python|is-instance|lax-or-strict|tagged-union)"
                       r"(\[.*\])?$")


def _models_in(t: Any) -> list[type[BaseModel]]:
    if isinstance(t, type) and issubclass(t, BaseModel):
        return [t]
    return [m for a in typing.get_args(t) for m in _models_in(a)]


def union_tags(model: type[BaseModel]) -> dict[str, set[str]]:
    """The ``kind`` tags of each field of ``model`` that is a union of two or more models told apart by a
    ``kind`` literal (pydantic puts the tag into an error's path: ``reference.circle.radius``)."""
    out: dict[str, set[str]] = {}
    for name, f in model.model_fields.items():
        members = _models_in(f.annotation)
        if len(members) < 2:
            continue
        tags = set()
        for m in members:
            k = m.model_fields.get("kind")
            args = typing.get_args(k.annotation) if k is not None else ()
            if len(args) == 1 and isinstance(args[0], str):
                tags.add(args[0])
        if tags:
            out[name] = tags
    return out


def allowed_fields(model: type[BaseModel], loc: tuple) -> list[str] | None:
    """Field names allowed at ``loc`` (the path of an unknown field), where they can be resolved."""
    cur: Any = model
    for part in loc[:-1]:
        if not (isinstance(cur, type) and issubclass(cur, BaseModel)):
            return None
        if part not in cur.model_fields:  # e.g. the tag of a discriminated union: not resolved
            return None
        ann = cur.model_fields[part].annotation
        args = [a for a in typing.get_args(ann) if isinstance(a, type) and issubclass(a, BaseModel)]
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            cur = ann
        elif len(args) == 1:
            cur = args[0]
        else:
            return None
    if isinstance(cur, type) and issubclass(cur, BaseModel):
        return list(cur.model_fields)
    return None


def _user_loc(loc: tuple) -> list[str]:
    """An error's path in the user's own names (pydantic's union member tags dropped)."""
    return [str(p) for p in loc if not (isinstance(p, str) and _TYPE_TAG.match(p))]


def _member_fits(err: dict[str, Any]) -> int:
    """0 where the error comes from the union member of the input's own type (a list given for a
    ``dict | list`` field: the list member's complaint is the useful one), else 1."""
    tags = [p for p in err["loc"] if isinstance(p, str) and _TYPE_TAG.match(p)]
    inp = err.get("input")
    kind = "list" if isinstance(inp, list) else "dict" if isinstance(inp, dict) else None
    return 0 if kind and tags and tags[-1].startswith(kind) else 1


_TAGS: dict[type, dict[str, set[str]]] = {}


def validation_error(exc: ValidationError, model: type[BaseModel] | None = None,
                     tags_of: type[BaseModel] | None = None) -> ScenarioError:
    """One :class:`ScenarioError` for a pydantic error: the field in the user's dotted names and the allowed
    values or fields. ``model``: the model validated (to list the fields allowed where one is unknown);
    ``tags_of``: the model whose discriminated unions put their tags into the path (default ``model``)."""
    errors = exc.errors()
    # a misspelt field also makes the real one "missing": report the misspelling first; of a union's
    # members, the one of the input's type
    errors.sort(key=lambda e: (0 if e["type"] == "extra_forbidden" else 1, _member_fits(e)))
    err = errors[0]
    parts = _user_loc(err["loc"])
    src = tags_of or model
    tags = {}
    if src is not None:
        if src not in _TAGS:
            _TAGS[src] = union_tags(src)
        tags = _TAGS[src]
    # pydantic puts the tag of a discriminated union into the path (reference.circle.radius): drop it
    if len(parts) > 1 and parts[0] in tags and parts[1] in tags[parts[0]]:
        del parts[1]
    loc = ".".join(parts)
    msg = err["msg"]
    if err["type"] == "extra_forbidden":
        msg = "unknown field"
        allowed = allowed_fields(model, tuple(err["loc"])) if model is not None else None
        if allowed:
            close = difflib.get_close_matches(str(err["loc"][-1]), allowed, n=1)
            msg += f" (did you mean {close[0]!r}?)" if close else f"; allowed: {', '.join(allowed)}"
    elif err["type"] == "missing":
        msg = "required field is missing"
    elif err["type"] == "value_error":  # a model's own check: its message without pydantic's prefix
        msg = msg.removeprefix("Value error, ")
    elif err["type"] in ("union_tag_invalid", "union_tag_not_found"):
        ctx = err.get("ctx", {})
        msg = f"kind must be one of {ctx.get('expected_tags', '')}"
    elif err["type"] == "string_pattern_mismatch" and parts and parts[-1] == "name":
        msg = "letters, digits and . _ + - = , only, not starting with a dot"
    inp = err.get("input")
    if err["type"] not in ("missing", "extra_forbidden") and not isinstance(inp, dict | list) and inp is not None:
        got = repr(inp)
        msg += f" (got {got if len(got) <= 60 else got[:57] + '...'})"
    return ScenarioError(loc or "scenario", msg)
