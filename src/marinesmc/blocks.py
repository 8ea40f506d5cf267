"""Blocks by name: the registry of controllers and observers, and the plugins that add to it.

A **block** is one module holding three things (see ``controllers/pid.py`` for the shortest one, and
``docs/extending/controller.md`` for a walk through a plugin):

1. its **spec**: a pydantic model with ``kind: Literal["<name>"]``, the fields a scenario gives
   under ``[controller]`` (or ``[observer]``), in SI units and radians;
2. its **packing** ``pack(spec, ctx) -> Packed``: the spec and the vehicle (``ctx``, a
   :class:`BlockContext`) become a flat float64 parameter array, the initial state array and the
   names of the internals it logs, with their units where it knows them (``internal_units``; the helpers
   :func:`controlled_units` and :func:`unit_times_s` build them from the vehicle's);
3. its **compiled step** (numba ``@njit(cache=True)``), with the one signature its block type shares.

and a call that registers it by name: :func:`register_controller` or :func:`register_observer`.

Controller step (all arrays float64 and C-contiguous unless noted)::

    step(cp, cs, t, Tc, ang, eta, nu, r, rd, rdd, dhat, u_lo, u_hi, MX, VC, u, internals, w1, w2, w3, W)
        -> None

``cp`` the packed parameters (read only), ``cs`` the state (read/write, persists between steps),
``t`` the time (s), ``Tc`` the control period (s), ``ang`` (int64) 1 where a DOF is an angle,
``eta``/``nu`` the measured pose (earth frame, NED, zyx Euler angles) and body velocity, ``r, rd,
rdd`` the reference and its first two time derivatives (earth frame), ``dhat`` the observer's
disturbance estimate (frame of ``nu``; zero without an observer), ``u_lo, u_hi`` the input limits.
``MX`` and ``VC`` are the nominal model at the measurement (read only; :mod:`marinesmc.vehicles.base`):
``MX[MX_J]`` = J(eta), ``VC[VC_N]`` = n(eta, nu) = C nu + D nu + g, and the helpers ``mass_mul``,
``input_map_inv``, ``jinv_mul``, ``jdot_nu`` (``jdot_mul``, ``cd_mul``, ``VC[VC_G]`` where the block
is registered with ``needs=("jdot", "cd", "g")``), so a controller runs on every vehicle. Write the plant
input (body wrench, or the vehicle's input channels) into ``u`` and what is worth plotting into
``internals``. ``w1..w3`` (n) and ``W`` (n x n) are scratch. Nothing may be allocated.

Observer output and update::

    output(op, os, MX, VC, eta, nu, dhat, w1) -> None          # write dhat (frame of nu)
    update(op, os, MX, VC, Tc, eta, nu, u, dhat, w1, w2) -> None   # advance os by Tc

``update`` is called after the controller with ``u`` = the **deliverable** input (see below).

Four signals, in the plant-input units (body wrench N, N m, or the vehicle's input channels):

* **commanded** ``u_cmd``: what the controller's step wrote (logged as ``tau_cmd``);
* **limited**: after the per-channel limits ``[u_lo, u_hi]`` and, with a thruster chain, the
  per-thruster limits of the allocation (the allocated thrust demands mapped back, T f): where nothing
  saturates it *is* the commanded input, bit for bit;
* **deliverable**: what the controller's model of its actuators delivers for it: allocation,
  per-thruster limits, dead zone, thrust curve and the thrust lag's output from the controller's own
  lag state (:func:`marinesmc.stages.thrusters.deliverable`; logged as ``tau_deliverable``). Without a
  thruster chain it is the limited input. Faults the controller does not know of are not in it: to the
  controller they are a disturbance, which is what an observer estimates;
* **applied**: what the plant received (after the actuation delay, faults, the true dead band and the
  lags; logged as ``tau_applied``). Without delay, faults or a model mismatch it equals the deliverable.

Controller feedback (optional, ``register_controller(..., feedback=...)``; same module as the step)::

    feedback(cp, cs, Tc, MX, u_cmd, u_lim, u_dlv, internals, w1) -> None

called once per step, after the step, with the nominal model ``MX`` of the step, the commanded, limited
and deliverable input (n_u each) and a scratch n-vector ``w1``: the place for anti-windup (``u_lim !=
u_cmd`` is exact saturation: see ``controllers/pid.py``) and for whatever a controller remembers of the
input it applied (a time-delay estimate: ``controllers/smc_tde.py``). It may write ``cs`` and
``internals``; nothing may be allocated.

Plugins: a scenario's ``plugins = ["my_block.py"]`` (paths relative to the scenario file) are imported
before it is validated, and so are the modules of the ``marinesmc.blocks`` entry-point group of any
installed package. Importing a plugin runs its ``register_*`` calls. Each plugin file is recorded in
the result's provenance with its SHA-256.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, WrapValidator
from pydantic_core import PydanticCustomError

from marinesmc._io import note_input
from marinesmc.errors import ScenarioError

#: what a block may ask the vehicle's nominal model for beyond J, J^-1, n and J_dot nu (bit flags; the
#: vehicle structures compute only what the run's blocks need)
NEED_JDOT = 1
NEED_CD = 2
NEED_G = 4
NEEDS = {"jdot": NEED_JDOT, "cd": NEED_CD, "g": NEED_G}

#: what the names of a per-DOF value are, by the kind of its keys: the DOFs as the controller sees them ("ctrl":
#: x and y named u and v under guidance), the vehicle's DOFs, its velocities, its input channels, its thrusters
PER_DOF_KEYS = {"ctrl": "DOF", "dof": "DOF", "vel": "velocity", "input": "input channel", "thruster": "thruster"}
#: the key of the validation context under which a scenario gives the names of its per-DOF values, by kind
#: (see :func:`per_dof_type`)
PER_DOF_CONTEXT = "per_dof_names"


def per_dof_forms(names: tuple[str, ...] | list[str] | None, keys: str = "ctrl", scalar: bool = False,
                  listed: bool = True) -> str:
    """The forms a per-DOF value accepts, for its errors: one number (where ``scalar``), a list of n values in
    order (where ``listed``) and a table by name, naming n and the names where they are known."""
    word = PER_DOF_KEYS[keys]
    if names:
        ns = ", ".join(names)
        lst = f"a list of {len(names)} values (in the order {ns})"
        tbl = f"a table by {word} name (any of {ns}; the others take the default)"
    else:
        lst = f"a list of one value per {word}, in order"
        tbl = f"a table by {word} name"
    forms = (["one number"] if scalar else []) + ([lst] if listed else []) + [tbl]
    return ", ".join(forms[:-1]) + " or " + forms[-1]


def _per_dof_check(keys: str, scalar: bool, listed: bool) -> Callable[[Any, Any, ValidationInfo], Any]:
    def check(value: Any, handler: Any, info: ValidationInfo) -> Any:
        try:
            return handler(value)
        except ValidationError as exc:
            names = ((info.context or {}).get(PER_DOF_CONTEXT) or {}).get(keys)
            forms = per_dof_forms(names, keys, scalar, listed)
            kind = "dict" if isinstance(value, dict) else "list" if isinstance(value, list) and listed else None
            # the form is right where the union member of the value's own type fails on one of its items: say which
            errs = [e for e in exc.errors() if kind and e["loc"] and str(e["loc"][0]).startswith(kind)]
            if errs and len(errs[0]["loc"]) > 1:
                e = errs[0]
                item = e["loc"][1]
                where = f"{item!r}" if kind == "dict" else f"value {item}"
                got = repr(e.get("input"))
                msg = f"{where}: {e['msg']} (got {got if len(got) <= 40 else got[:37] + '...'}); takes {forms}"
            else:
                msg = ("got an empty list; " if isinstance(value, list) and not value else "") + f"takes {forms}"
            raise PydanticCustomError("per_dof", "{message}", {"message": msg}) from None
    return check


@dataclass(frozen=True)
class PerDofForm:
    """The mark of a per-DOF field in its annotation (:func:`per_dof_type` puts it there): what its names are
    (``keys``, see :data:`PER_DOF_KEYS`), whether one number stands for all (``scalar``) and whether a list in
    order is taken (``listed``). The field reference and ``marinesmc describe`` read it."""

    keys: str
    scalar: bool
    listed: bool


def per_dof_type(item: Any = float, keys: str = "ctrl", scalar: bool = False, listed: bool = True) -> Any:
    """The type of a per-DOF field: a table of ``item`` keyed by name (the missing take the field's default), a
    list of ``item`` in order (where ``listed``) or one ``item`` for all (where ``scalar``). ``keys`` says what the
    names are (:data:`PER_DOF_KEYS`). A value of none of these forms is an error that names every form, with
    the names where the validation context gives them (``context={PER_DOF_CONTEXT: {keys: names}}``, as
    a scenario's loading does)."""
    lst = Annotated[list[item], Field(min_length=1)]
    members: tuple[Any, ...] = (dict[str, item],) + ((lst,) if listed else ()) + ((item,) if scalar else ())
    union = members[0]
    for m in members[1:]:
        union = union | m
    return Annotated[union, WrapValidator(_per_dof_check(keys, scalar, listed)), PerDofForm(keys, scalar, listed)]


#: a per-DOF value: a table keyed by DOF name (missing DOFs take the default) or a full list in DOF order
PerDof = per_dof_type()
#: ... or one number for every DOF
PerDofOrScalar = per_dof_type(scalar=True)
#: a per-DOF value of the vehicle's pose, keyed by its DOF names (the scenario's reference, initial pose, noise)
PerPose = per_dof_type(keys="dof")
#: a per-velocity value, keyed by the names of the vehicle's velocities (initial velocity, noise)
PerVelocity = per_dof_type(keys="vel")


class BlockSpec(BaseModel):
    """Base of every block spec: unknown fields are refused, NaN and inf too. As in a scenario section, each
    field has a docstring below it (its meaning) and, where it is a number, a :class:`~marinesmc.sections.Unit`."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_default=True, strict=True, frozen=True,
                              use_attribute_docstrings=True)
    kind: str
    """The registered name of the block (``marinesmc describe KIND`` lists its fields)."""


class ControllerSpec(BlockSpec):
    """Base of a controller's spec. ``dofs``: the DOFs it controls (default: all); on the others the
    command is zero and the vehicle is passive there (a thruster layout need only actuate ``dofs``)."""

    dofs: list[str] | None = None
    """The DOFs it controls, by name (default: all); elsewhere the command is zero."""


class ObserverSpec(BlockSpec):
    """Base of an observer's spec."""


@dataclass(frozen=True)
class BlockContext:
    """What a block's packing may use: the nominal vehicle the controller knows and the timing.

    ``dof`` names the pose DOFs (eta), ``vel`` the velocity components (nu), ``inputs`` the plant
    input channels; ``Tc`` is the control period (s), ``control_rate_hz`` its inverse as the scenario
    gives it, and ``n_steps`` the number of control steps of the run (the step is called n_steps + 1
    times). ``observer`` is the scenario's observer spec (a
    controller that needs a particular observer checks it here)."""

    vehicle: Any
    dof: tuple[str, ...]
    vel: tuple[str, ...]
    inputs: tuple[str, ...]
    Tc: float
    control_rate_hz: float
    n_steps: int
    observer: Any = None

    @property
    def n(self) -> int:
        """The number of pose DOFs (the length of eta)."""
        return len(self.dof)


@dataclass
class Packed:
    """A packed block: parameters (read by the kernel only), initial state, internals' names and units.

    ``internal_units``: the unit of each internal, in the order of ``internals`` (SI strings as
    :meth:`marinesmc.sim.result.Result.column_units` writes them: ``m/s``, ``N*m``, ``1`` dimensionless);
    ``""`` (or a list shorter than ``internals``) where the block does not know it, e.g. a surface whose
    unit depends on how its gains are read. The units reach the result's Parquet field metadata and the
    CSV export's header.

    ``capacity``: how many steps the state can take (None: unbounded); ``rebase(cp, cs)`` makes room
    for more (a fractional controller's window moves to the front of its history). A runtime
    :class:`~marinesmc.sim.runtime.Controller` calls it when the capacity is reached, and refuses to go on
    where there is none."""

    params: np.ndarray
    state: np.ndarray
    internals: list[str] = field(default_factory=list)
    capacity: int | None = None
    rebase: Callable[[np.ndarray, np.ndarray], int] | None = None
    #: the reason a state cannot be rebased (shown when the capacity is exhausted)
    unbounded: str = ""
    #: the unit of each internal ("": not known; see the class docstring)
    internal_units: list[str] = field(default_factory=list)

    def units_by_name(self) -> dict[str, str]:
        """``{internal name: unit}`` for the internals whose unit the block declared (non-empty)."""
        return {nm: u for nm, u in zip(self.internals, self.internal_units, strict=False) if u}


@dataclass(frozen=True, kw_only=True)
class Block:
    """A registered block: its name, spec, packing and the module that defines its kernels."""

    kind: str
    spec: type[BlockSpec]
    pack: Callable[[Any, BlockContext], Packed]
    module: str
    #: what the block reads of the nominal model beyond J, J^-1, n and J_dot nu (see NEEDS)
    needs: tuple[str, ...] = ()

    @property
    def need_mask(self) -> int:
        """``needs`` as the bit flags of :data:`NEEDS` (NEED_JDOT | NEED_CD | NEED_G), 0 for none."""
        m = 0
        for k in self.needs:
            m |= NEEDS[k]
        return m


@dataclass(frozen=True, kw_only=True)
class ControllerBlock(Block):
    """A registered controller: a :class:`Block` with its compiled ``step`` kernel (the controller step
    signature of the module docstring)."""

    step: Any
    #: the optional feedback kernel (see the module docstring): None where the controller has none
    feedback: Any = None


@dataclass(frozen=True, kw_only=True)
class ObserverBlock(Block):
    """A registered observer: a :class:`Block` with its compiled ``output`` kernel (writes the disturbance
    estimate dhat, frame of nu) and ``update`` kernel (advances the observer state by Tc)."""

    output: Any
    update: Any
    #: False for the "none" observer: no estimate is logged
    estimates: bool = True


_CONTROLLERS: dict[str, ControllerBlock] = {}
_OBSERVERS: dict[str, ObserverBlock] = {}
#: absolute plugin path -> sha256 of its source, in load order
_PLUGINS: dict[str, str] = {}
_ENTRY_POINTS_LOADED = False


def _spec_kind(spec: type[BaseModel], kind: str, what: str) -> None:
    import typing

    f = spec.model_fields.get("kind")
    tags = typing.get_args(f.annotation) if f is not None else ()
    if tags != (kind,):
        raise TypeError(f"{what} {kind!r}: its spec {spec.__name__} needs the field kind: Literal[{kind!r}]")


def _check_name(kind: str, table: dict, what: str, module: str) -> None:
    if not isinstance(kind, str) or not kind.replace("_", "").isalnum():
        raise TypeError(f"{what} name {kind!r}: use letters, digits and underscores")
    old = table.get(kind)
    if old is not None and old.module != module:
        raise ValueError(f"{what} {kind!r} is already registered by {old.module}")


def _check_needs(kind: str, needs: Any, what: str) -> tuple[str, ...]:
    needs = tuple(needs)
    bad = [k for k in needs if k not in NEEDS]
    if bad:
        raise ValueError(f"{what} {kind!r}: unknown needs {bad}; allowed: {', '.join(NEEDS)}")
    return needs


#: the arguments of each kernel a block registers (module docstring), by block type and kernel
KERNEL_ARGS = {
    ("controller", "step"): "cp, cs, t, Tc, ang, eta, nu, r, rd, rdd, dhat, u_lo, u_hi, MX, VC, u, internals, w1, w2, "
                            "w3, W",
    ("controller", "feedback"): "cp, cs, Tc, MX, u_cmd, u_lim, u_dlv, internals, w1",
    ("observer", "output"): "op, os, MX, VC, eta, nu, dhat, w1",
    ("observer", "update"): "op, os, MX, VC, Tc, eta, nu, u, dhat, w1, w2",
}


class KernelSignatureError(TypeError):
    """A block's kernel that does not take the arguments of its block type; ``filename`` and ``lineno`` name its
    ``def`` line."""

    def __init__(self, msg: str, filename: str | None = None, lineno: int | None = None):
        super().__init__(msg)
        self.filename = filename
        self.lineno = lineno


def _check_arity(what: str, kind: str, name: str, fn: Any) -> None:
    """A kernel that cannot take the arguments it will be called with is refused at registration (numba would
    say so at compile time, in a hundred lines)."""
    import inspect

    want = KERNEL_ARGS[(what, name)]
    n_want = len(want.split(", "))
    try:
        params = inspect.signature(fn.py_func).parameters.values()
    except (TypeError, ValueError):
        return
    n = len(params)
    variadic = any(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD, p.KEYWORD_ONLY) for p in params)
    if n != n_want or variadic:
        code = fn.py_func.__code__
        line = code.co_firstlineno  # the first decorator's line: move on to the def
        try:
            src, start = inspect.getsourcelines(fn.py_func)
            line = start + next(i for i, ln in enumerate(src) if ln.lstrip().startswith("def "))
        except (OSError, TypeError, StopIteration):
            pass
        raise KernelSignatureError(f"{what} {kind!r}: {name} takes {n} arguments{' (not all positional)' * variadic}; "
                                   f"a {what} {name} takes {n_want}: ({want})", code.co_filename, line)


def register_controller(kind: str, spec: type[ControllerSpec], pack: Callable[[Any, BlockContext], Packed],
                        step: Any, needs: tuple[str, ...] = (), feedback: Any = None) -> ControllerBlock:
    """Register a controller under ``kind`` (the name a scenario's ``controller.kind`` gives). ``needs``:
    what it reads of the nominal model beyond J, J^-1, n and J_dot nu ("jdot", "cd", "g"). ``feedback``: an
    optional kernel told, after each step, what the actuators make of the command (module docstring)."""
    module = getattr(step, "py_func", step).__module__
    _check_name(kind, _CONTROLLERS, "controller", module)
    _spec_kind(spec, kind, "controller")
    for nm, f in (("step", step), ("feedback", feedback)):
        if f is not None and not hasattr(f, "py_func"):
            raise TypeError(f"controller {kind!r}: {nm} must be a numba @njit function")
    if feedback is not None and feedback.py_func.__module__ != module:
        raise TypeError(f"controller {kind!r}: feedback must be defined in the module of its step ({module})")
    _check_arity("controller", kind, "step", step)
    if feedback is not None:
        _check_arity("controller", kind, "feedback", feedback)
    blk = ControllerBlock(kind=kind, spec=spec, pack=pack, module=module, step=step, feedback=feedback,
                          needs=_check_needs(kind, needs, "controller"))
    _CONTROLLERS[kind] = blk
    return blk


def register_observer(kind: str, spec: type[ObserverSpec], pack: Callable[[Any, BlockContext], Packed],
                      output: Any, update: Any, estimates: bool = True, needs: tuple[str, ...] = ()) -> ObserverBlock:
    """Register an observer under ``kind`` (the name a scenario's ``observer.kind`` gives)."""
    module = getattr(output, "py_func", output).__module__
    _check_name(kind, _OBSERVERS, "observer", module)
    _spec_kind(spec, kind, "observer")
    for nm, f in (("output", output), ("update", update)):
        if not hasattr(f, "py_func"):
            raise TypeError(f"observer {kind!r}: {nm} must be a numba @njit function")
        _check_arity("observer", kind, nm, f)
    blk = ObserverBlock(kind=kind, spec=spec, pack=pack, module=module, output=output, update=update,
                        estimates=estimates, needs=_check_needs(kind, needs, "observer"))
    _OBSERVERS[kind] = blk
    return blk


def controllers() -> dict[str, ControllerBlock]:
    """The registered controllers by name (built-ins, entry points, plugins loaded so far)."""
    load_entry_points()
    return dict(_CONTROLLERS)


def observers() -> dict[str, ObserverBlock]:
    """The registered observers by name (built-ins, entry points, plugins loaded so far)."""
    load_entry_points()
    return dict(_OBSERVERS)


def _lookup(table: dict[str, Any], what: str, kind: Any, field_name: str) -> Any:
    """The block registered as ``kind`` in ``table``; an unknown name is a ScenarioError naming the allowed ones."""
    load_entry_points()
    blk = table.get(kind) if isinstance(kind, str) else None
    if blk is None:
        raise ScenarioError(field_name, f"unknown {what} {kind!r}; registered: {', '.join(sorted(table))}"
                            f" (a plugin's {what} needs plugins = [\"file.py\"] in the scenario)")
    return blk


def controller(kind: str, field_name: str = "controller.kind") -> ControllerBlock:
    """The controller registered as ``kind``; an unknown name is a ScenarioError naming the allowed ones."""
    return _lookup(_CONTROLLERS, "controller", kind, field_name)


def observer(kind: str, field_name: str = "observer.kind") -> ObserverBlock:
    """The observer registered as ``kind``; an unknown name is a ScenarioError naming the allowed ones."""
    return _lookup(_OBSERVERS, "observer", kind, field_name)


def per_dof(value: Any, names: tuple[str, ...] | list[str], field: str, default: float = 0.0, keys: str = "ctrl",
            scalar: bool = False, listed: bool = True) -> np.ndarray:
    """A per-DOF value (dict keyed by name, full list, or scalar) as an array in the order of ``names``; a list of
    the wrong length or an unknown name is a ScenarioError that names every form the field takes (``keys``,
    ``scalar``, ``listed``: as its :func:`per_dof_type`)."""
    n = len(names)
    if value is None:
        return np.full(n, default, dtype=float)
    if isinstance(value, int | float):
        return np.full(n, float(value))
    if isinstance(value, list | tuple):
        if len(value) != n:
            got = f"{len(value)} value{'' if len(value) == 1 else 's'}"
            raise ScenarioError(field, f"got {got}; takes {per_dof_forms(names, keys, scalar, listed)}")
        return np.asarray(value, dtype=float)
    out = np.full(n, default, dtype=float)
    for k, v in value.items():
        if k not in names:
            raise ScenarioError(f"{field}.{k}", f"unknown {PER_DOF_KEYS[keys]} name; {field} takes "
                                f"{per_dof_forms(names, keys, scalar, listed)}")
        out[names.index(k)] = float(v)
    return out


# ------------------------------------------------------------------------------ plugins
#: unit suffixes by power of the second (see unit_times_s)
_S_POWERS = {1: "*s", 0: "", -1: "/s", -2: "/s^2", -3: "/s^3"}


def unit_times_s(unit: str, power: int) -> str:
    """``unit`` multiplied by s^``power``: ``unit_times_s("m", -1) == "m/s"``, ``("m/s", -1) -> "m/s^2"``,
    ``("rad", 1) -> "rad*s"``, ``("m/s", 1) -> "m"``; "" where ``unit`` is "" or the result would leave
    s^-3 .. s^1 (units written base*s, base, base/s, base/s^2, base/s^3)."""
    if not unit:
        return ""
    base, have = unit, 0
    for p, suffix in _S_POWERS.items():
        if p and unit.endswith(suffix) and len(unit) > len(suffix):
            base, have = unit[:-len(suffix)], p
            break
    want = have + power
    return base + _S_POWERS[want] if want in _S_POWERS else ""


def controlled_units(ctx: BlockContext) -> tuple[str, ...]:
    """The unit of each pose coordinate the controller sees (``ctx.dof``): the vehicle's pose unit (m, rad);
    for a DOF named by its speed (u, v under path-following guidance, whose coordinate is the distance
    travelled, xi = int u dt) the speed's unit times s (m); "" where the vehicle names none."""
    info = getattr(ctx.vehicle, "info", None)
    units: dict[str, str] = {}
    if info is not None:
        units.update((v, unit_times_s(u, 1)) for v, u in zip(info.vel, info.vel_units, strict=False))
        units.update(zip(info.dof, info.dof_units, strict=False))
    return tuple(units.get(d, "") for d in ctx.dof)


def velocity_units(ctx: BlockContext) -> tuple[str, ...]:
    """The unit of each velocity component (``ctx.vel``: m/s, rad/s; "" where the vehicle names none)."""
    info = getattr(ctx.vehicle, "info", None)
    units = dict(zip(info.vel, info.vel_units, strict=False)) if info is not None else {}
    return tuple(units.get(v, "") for v in ctx.vel)


def file_sha256(path: str | Path) -> str:
    """The SHA-256 of the file's bytes, as a hex string."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def plugin_module_name(path: str | Path) -> str:
    """The module name a plugin file is imported under: its stem plus the hash of its absolute path, so
    two plugins of the same file name do not collide."""
    p = Path(path).resolve()
    h = hashlib.sha256(str(p).encode()).hexdigest()[:12]
    stem = "".join(c if c.isalnum() else "_" for c in p.stem)
    return f"marinesmc_plugin_{stem}_{h}"


def load_plugin(path: str | Path, field_name: str = "plugins") -> str:
    """Import a plugin file once (its register_* calls run); return its SHA-256. A file that changed
    since it was imported in this process is an error (restart the process to load the new version)."""
    p = Path(path).resolve()
    key = str(p)
    if not p.is_file():
        raise ScenarioError(field_name, f"plugin file {path} not found")
    if p.suffix != ".py":
        raise ScenarioError(field_name, f"plugin {path} must be a Python file (.py)")
    digest = file_sha256(p)
    if key in _PLUGINS:
        if _PLUGINS[key] != digest:
            raise ScenarioError(field_name, f"plugin {path} changed since it was loaded in this process; restart")
        return digest
    load_entry_points()
    name = plugin_module_name(p)
    spec = importlib.util.spec_from_file_location(name, p)
    if spec is None or spec.loader is None:  # pragma: no cover - a .py file always has a loader
        raise ScenarioError(field_name, f"cannot import plugin {path}")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except ScenarioError:
        sys.modules.pop(name, None)
        raise
    except (Exception, SystemExit, KeyboardInterrupt) as exc:  # a plugin that exits or is interrupted at import
        # is bad input too: its command would otherwise end with that plugin's exit code and nothing written
        sys.modules.pop(name, None)
        raise ScenarioError(field_name, f"plugin failed to import: {_import_failure(exc, p)}") from None
    _PLUGINS[key] = digest
    note_input(p)
    return digest


def _import_failure(exc: BaseException, path: Path) -> str:
    """An exception raised while importing the plugin ``path``, in one line that names the plugin's file and line:
    a syntax error where it is (in the plugin or in a file it imports), any other error at the innermost frame
    of the plugin's own file."""
    words = (exc.msg if isinstance(exc, SyntaxError) and exc.msg else str(exc).splitlines()[0] if str(exc) else "")
    if isinstance(exc, SystemExit):
        words = f"the plugin called sys.exit({exc.code!r}) while it was imported"
    elif isinstance(exc, KeyboardInterrupt):
        words = "interrupted while it was imported"
    if isinstance(exc, SyntaxError | KernelSignatureError) and exc.filename and exc.lineno:
        return f"{Path(exc.filename).resolve()}:{exc.lineno}: {type(exc).__name__}: {words}"
    line = None
    tb = exc.__traceback__
    while tb is not None:
        if Path(tb.tb_frame.f_code.co_filename).resolve() == path:
            line = tb.tb_lineno
        tb = tb.tb_next
    return f"{path}{f':{line}' if line is not None else ''}: {type(exc).__name__}: {words}"


def load_entry_points() -> None:
    """Import the modules of the ``marinesmc.blocks`` entry-point group (once per process)."""
    global _ENTRY_POINTS_LOADED
    if _ENTRY_POINTS_LOADED:
        return
    _ENTRY_POINTS_LOADED = True
    from importlib.metadata import entry_points

    for ep in entry_points(group="marinesmc.blocks"):
        try:
            ep.load()
        except Exception as exc:
            words = str(exc).splitlines()[0] if str(exc) else ""
            raise ScenarioError("plugins", f"entry point {ep.name} ({ep.value}) failed to load: "
                                f"{type(exc).__name__}: {words}") from None


def loaded_plugins() -> dict[str, str]:
    """Plugin files imported in this process: absolute path -> SHA-256."""
    return dict(_PLUGINS)


def module_source(module: str) -> tuple[str | None, str | None]:
    """(file, sha256) of the module that defines a block; (None, None) where it has no file."""
    mod = sys.modules.get(module)
    f = getattr(mod, "__file__", None)
    if not f:
        return None, None
    return f, file_sha256(f)
