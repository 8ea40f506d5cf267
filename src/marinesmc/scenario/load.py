"""From plain data to a validated :class:`~marinesmc.scenario.schema.Scenario`: dotted-path overrides
(:func:`apply_overrides`, :func:`parse_set` for ``--set``), paper presets expanded (:func:`resolve`), plugin
files imported, CSV tables read, and a fleet split into one scenario per vessel (:func:`fleet_scenarios`).
Which file or id a scenario comes from is :mod:`marinesmc.scenario.ids`' business.

Units: SI and radians everywhere in a scenario, except where a field name ends in ``_deg``.
"""

from __future__ import annotations

import copy
import csv
import io
import json
import tomllib
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from marinesmc import blocks
from marinesmc._io import MAX_TABLE_BYTES, check_depth, read_limited
from marinesmc.errors import ScenarioError, validation_error
from marinesmc.scenario.presets import expand_preset
from marinesmc.scenario.schema import Scenario, block_spec
from marinesmc.stages.faults import validate_faults
from marinesmc.stages.thrusters import BLUEROV2_HEAVY_POSITIONS

# ------------------------------------------------------------------------------ loading
#: the largest resolved scenario (as JSON, tables inlined): every result file embeds it, and a Parquet
#: footer beyond some 64 MB cannot be read back
MAX_SCENARIO_BYTES = 16 * 2**20

#: overrides that replace another field: setting one drops the other (they exclude each other; of two in one
#: set of overrides, the later wins: a study's ``set``, then a variant's, a sweep point, a draw, the user's)
_REPLACES = {("output", "every"): ("output", "rate_hz"), ("output", "rate_hz"): ("output", "every")}


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any] | None) -> dict[str, Any]:
    """Return a copy of ``data`` with dotted-path overrides applied (``a.b.0.c = v``)."""
    out = copy.deepcopy(data)
    for key, value in (overrides or {}).items():
        parts = [p for p in str(key).split(".")]
        if not key or any(p == "" for p in parts):
            raise ScenarioError(str(key), "override path must be dotted names like timing.duration")
        node: Any = out
        for i, part in enumerate(parts):
            last = i == len(parts) - 1
            if isinstance(node, list):
                try:
                    idx = int(part)
                    node[idx]
                except (ValueError, IndexError):
                    raise ScenarioError(
                        ".".join(parts[: i + 1]), f"list index {part!r} out of range (length {len(node)})"
                    ) from None
                if last:
                    node[idx] = value
                else:
                    node = node[idx]
            elif isinstance(node, dict):
                if last:
                    node[part] = value
                    other = _REPLACES.get(tuple(parts))
                    if other is not None:  # the pair's other member gives way to the later override (a study's
                        node.pop(other[-1], None)  # set, a variant's, the user's --set: in that order)
                else:
                    if part not in node or node[part] is None:
                        node[part] = {}
                    node = node[part]
            else:
                raise ScenarioError(".".join(parts[:i]), "is a value, it has no fields to set")
    return out


def _fix_loc(data: dict[str, Any]) -> None:
    """Normalise fields that pydantic's discriminated union of references reports awkwardly."""
    val = data.get("reference")
    if isinstance(val, dict) and "kind" not in val:
        raise ScenarioError("reference.kind", "required field is missing")


def _kinds(d: dict[str, Any]) -> tuple[Any, Any]:
    """(controller kind, observer kind) of plain scenario data."""
    c, o = d.get("controller"), d.get("observer")
    return (c.get("kind") if isinstance(c, dict) else c, o.get("kind", "none") if isinstance(o, dict) else o)


def resolve(data: dict[str, Any], overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Apply overrides and expand a paper preset: ``preset.*`` overrides act on the preset before
    it expands, all others on the expanded scenario.

    Merging with a preset: a section the file gives itself (``[reference]``, ``[timing]``, ...)
    replaces the preset's section of that name whole; only ``options`` merges key by key (it records
    the preset's choices). To change one field of a preset's section, use a dotted override
    (``--set timing.duration=50``, a study's ``set``). Where the controller or observer kind ends up
    other than the preset's, the preset's controller label is dropped (the records then carry the
    kind), unless ``options.controller_label`` is given too."""
    overrides = overrides or {}
    pre = {k: v for k, v in overrides.items() if str(k) == "preset" or str(k).startswith("preset.")}
    post = {k: v for k, v in overrides.items() if k not in pre}
    data = apply_overrides(data, pre) if pre else data  # the caller's data is copied below, not changed here
    if "preset" not in data:
        return apply_overrides(data, post)
    data = dict(data)
    own_opts = data.get("options")
    preset = data.pop("preset")
    expanded = expand_preset(preset)
    own_veh, pre_veh = data.get("vehicle"), expanded.get("vehicle")
    if isinstance(own_veh, dict) and isinstance(pre_veh, dict) and (
            own_veh.get("model", pre_veh.get("model")) != pre_veh.get("model") or "file" in own_veh):
        # its options, paper values and claims describe its own vehicle
        name = preset.get("name") if isinstance(preset, dict) else preset
        raise ScenarioError("vehicle.model", f"the {name} preset is for vehicle {pre_veh.get('model')}: its options "
                            f"and paper values would describe a run they do not apply to; give that vehicle, or "
                            f"drop the preset and write the scenario's sections yourself")
    merged = {**expanded, **data}
    if isinstance(expanded.get("options"), dict) and isinstance(own_opts, dict):
        merged["options"] = {**expanded["options"], **own_opts}
    out = apply_overrides(merged, post)
    opts = out.get("options")
    label_given = (isinstance(own_opts, dict) and "controller_label" in own_opts) or any(
        str(k) in ("options", "options.controller_label") for k in post)
    if isinstance(opts, dict) and "controller_label" in opts and not label_given and _kinds(out) != _kinds(expanded):
        out["options"] = {k: v for k, v in opts.items() if k != "controller_label"}
    return out


def scenario_from_dict(data: dict[str, Any], base_dir: Path | None = None) -> Scenario:
    """Validate plain data into a :class:`Scenario` (tables read from files are inlined); ``data`` is not
    changed."""
    return scenario_from_owned(resolve(data) if "preset" in data else copy.deepcopy(data), base_dir)


def scenario_from_owned(data: dict[str, Any], base_dir: Path | None = None) -> Scenario:
    """:func:`scenario_from_dict` of data the caller hands over (such as :func:`resolve`'s fresh copy): it is
    validated, and changed, in place (a preset expanded, tables inlined), without a copy first."""
    if "preset" in data:
        data = resolve(data)
    _fix_loc(data)
    check_depth(data)
    _inline_table_files(data, base_dir)
    from marinesmc.vehicles import files as vehicle_files

    vehicle_files.inline(data, base_dir)
    try:
        size = len(json.dumps(data, default=str))
    except (TypeError, ValueError, RecursionError):
        size = 0  # not JSON-like: pydantic names the field below
    if size > MAX_SCENARIO_BYTES:
        raise ScenarioError("scenario", f"is {size / 2**20:.1f} MiB as JSON (tables included); at most "
                                        f"{MAX_SCENARIO_BYTES // 2**20} MiB, since every result file embeds it")
    python_object_file(data, base_dir)
    load_plugins(data, base_dir)
    context = {blocks.PER_DOF_CONTEXT: per_dof_names(data)}  # so that a per-DOF value's errors name its names
    for sect in ("controller", "observer"):  # validated by their blocks, with the blocks' own field names
        if sect in data:
            data[sect] = block_spec(sect, data[sect], context)
    if "faults" in data:  # validated per event by the model of its kind (errors name faults.<i>.<field>)
        data["faults"] = validate_faults(data["faults"])
    try:
        sc = Scenario.model_validate(data, context=context)
    except ValidationError as exc:
        raise validation_error(exc, Scenario) from None
    _check_tables(sc)
    return sc


def plugins_from_here(overrides: dict[str, Any] | None) -> dict[str, Any] | None:
    """``overrides`` with their plugin paths (``plugins``, ``plugins.N``, a Python controller's file in
    ``controller.object``) made absolute against the working
    directory: plugins given on the command line or in code are relative to where the command runs, those in a
    file to that file (:func:`load_plugins`)."""
    if not overrides:
        return overrides

    def here(p: Any) -> Any:
        return str(Path(p).absolute()) if isinstance(p, str) and p and not Path(p).is_absolute() else p

    out = dict(overrides)
    for k, v in overrides.items():
        if k == "plugins" and isinstance(v, list):
            out[k] = [here(p) for p in v]
        elif k.startswith("plugins.") and k[len("plugins."):].isdigit():
            out[k] = here(v)
        elif k == "controller.object" and isinstance(v, str) and v.rpartition(":")[0].endswith(".py"):
            where, _, name = v.rpartition(":")
            out[k] = f"{here(where)}:{name}"
        elif k == "controller" and isinstance(v, dict) and isinstance(v.get("object"), str):
            where, _, name = v["object"].rpartition(":")
            if where.endswith(".py"):
                out[k] = {**v, "object": f"{here(where)}:{name}"}
    return out


def per_dof_names(data: dict[str, Any]) -> dict[str, tuple[str, ...]]:
    """The names the per-DOF values of plain scenario data (its vehicle file read) are keyed by, by the kind of
    name (:data:`marinesmc.blocks.PER_DOF_KEYS`): the controller's DOFs (x, y named u, v under guidance), the
    vehicle's DOFs, velocities and input channels, and the thrusters T1, T2, ...; empty where the vehicle's
    model is not known (its own error comes later)."""
    from marinesmc.vehicles import MODELS

    veh = data.get("vehicle")
    info = MODELS.get(veh.get("model")) if isinstance(veh, dict) and isinstance(veh.get("model"), str) else None
    if info is None:
        return {}
    out = {"ctrl": info.controlled(data.get("guidance") is not None), "dof": info.dof, "vel": info.vel,
           "input": info.inputs}
    act = data.get("actuators")
    thr = act.get("thrusters") if isinstance(act, dict) else None
    if isinstance(thr, dict):
        pos = thr.get("positions") if thr.get("layout", "bluerov2_heavy") == "custom" else BLUEROV2_HEAVY_POSITIONS
        if isinstance(pos, list | tuple) and pos:
            out["thruster"] = tuple(f"T{i + 1}" for i in range(len(pos)))
    return out


def python_object_file(data: dict[str, Any], base_dir: Path | None) -> None:
    """A Python controller given by a file (``controller.object = "my_mpc.py:MPC"``): the file made absolute
    against ``base_dir`` (the scenario file's folder) and added to ``plugins``, so that it is imported, hashed into
    the provenance and found again by any process, like a plugin file."""
    ctrl = data.get("controller")
    if not isinstance(ctrl, dict) or ctrl.get("kind") != "python" or not isinstance(ctrl.get("object"), str):
        return
    where, sep, name = ctrl["object"].rpartition(":")
    if not sep or not where.endswith(".py"):
        return  # a module by name, or a malformed value the spec refuses
    path = Path(where)
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    if not path.is_file():
        raise ScenarioError("controller.object", f"file {where} not found (a file is relative to the scenario file, "
                                                 "or on the command line to the working directory)")
    path = path.resolve()
    data["controller"] = {**ctrl, "object": f"{path}:{name}"}
    plugins = data.get("plugins")
    if isinstance(plugins, list) and str(path) not in plugins:
        data["plugins"] = [*plugins, str(path)]
    elif plugins is None:
        data["plugins"] = [str(path)]


def load_plugins(data: dict[str, Any], base_dir: Path | None) -> None:
    """Import the plugin files a scenario names (relative to ``base_dir``, the scenario file's folder) and
    store their absolute paths in ``data["plugins"]``, so that any process can load them again."""
    plugins = data.get("plugins")
    if plugins is None:
        return
    if not isinstance(plugins, list) or not all(isinstance(p, str) and p for p in plugins):
        raise ScenarioError("plugins", "must be a list of file paths (strings)")
    out = []
    for i, p in enumerate(plugins):
        path = Path(p)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
        blocks.load_plugin(path, f"plugins.{i}")
        out.append(str(path.resolve()))
    data["plugins"] = out


def _read_csv_table(path: Path, field: str) -> tuple[list[float], dict[str, list[float]]]:
    text = read_limited(path, field, MAX_TABLE_BYTES)
    rows = list(csv.reader(io.StringIO(text)))
    rows = [r for r in rows if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 3:
        raise ScenarioError(field, f"{path}: need a header row and at least 2 data rows")
    header = [h.strip() for h in rows[0]]
    if header[0] != "t":
        raise ScenarioError(field, f"{path}: first column must be 't' (s), got {header[0]!r}")
    dup = next((h for i, h in enumerate(header) if h in header[:i]), None)
    if dup is not None:  # which one would count? neither, silently
        raise ScenarioError(field, f"{path}: column {dup!r} appears twice in the header")
    if "" in header:
        raise ScenarioError(field, f"{path}: a column of the header has no name")
    cols: list[list[float]] = [[] for _ in header]
    for ln, r in enumerate(rows[1:], start=2):
        if len(r) != len(header):
            raise ScenarioError(field, f"{path}: line {ln} has {len(r)} columns, header has {len(header)}")
        for j, v in enumerate(r):
            try:
                cols[j].append(float(v))
            except ValueError:
                raise ScenarioError(field, f"{path}: line {ln}, column {header[j]!r}: {v!r} is not a number") from None
    return cols[0], {h: c for h, c in zip(header[1:], cols[1:], strict=True)}


def _inline_table_files(data: dict[str, Any], base_dir: Path | None) -> None:
    """Read the CSV files of tables (reference, disturbance.table) into ``data`` before validation."""
    ref = data.get("reference")
    dist = data.get("disturbance")
    for obj, field in ((ref if isinstance(ref, dict) and ref.get("kind") == "table" else None, "reference"),
                       (dist.get("table") if isinstance(dist, dict) else None, "disturbance.table")):
        if not isinstance(obj, dict) or obj.get("file") is None:
            continue
        if not isinstance(obj["file"], str) or not obj["file"]:
            raise ScenarioError(f"{field}.file", "must be a file path (string)")
        if obj.get("t") is not None or obj.get("values") is not None:
            raise ScenarioError(f"{field}.file", "give either file or t/values, not both")
        p = Path(obj["file"])
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        obj["t"], obj["values"] = _read_csv_table(p, f"{field}.file")
        del obj["file"]


def _check_tables(sc: Scenario) -> None:
    for obj, field in ((sc.reference, "reference"), (sc.disturbance.table, "disturbance.table")):
        if obj is None or not hasattr(obj, "file") or (field == "reference" and obj.kind != "table"):
            continue
        if obj.t is None or obj.values is None:
            raise ScenarioError(field, "a table needs t and values (or file)")
        t = obj.t
        if len(t) < 2:
            raise ScenarioError(f"{field}.t", "needs at least 2 samples")
        for i in range(1, len(t)):
            if not t[i] > t[i - 1]:
                raise ScenarioError(f"{field}.t", f"times must be strictly increasing (t[{i}] = {t[i]} "
                                    f"after t[{i - 1}] = {t[i - 1]})")
        for k, v in obj.values.items():
            if len(v) != len(t):
                raise ScenarioError(f"{field}.values.{k}", f"has {len(v)} samples, t has {len(t)}")


def parse_set(items: list[str]) -> dict[str, Any]:
    """Parse CLI ``--set key=value`` items; values are TOML literals, else plain strings."""
    out: dict[str, Any] = {}
    for item in items:
        if "\n" in item or "\r" in item:
            raise ScenarioError("--set", f"one key=value per --set, without line breaks; got {item[:60]!r}")
        if "=" not in item:
            raise ScenarioError("--set", f"expected key=value, got {item!r}")
        key, raw = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ScenarioError("--set", f"empty key in {item!r}")
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw
        except (ValueError, RecursionError):  # an integer of thousands of digits, deep nesting
            raise ScenarioError(key, f"cannot read the value {raw[:40]!r}...") from None
        check_depth(value, key)
        out[key] = value
    for a, b in _REPLACES.items():  # one of a pair per command line: the later would silently win
        if ".".join(a) in out and ".".join(b) in out:
            raise ScenarioError("--set", f"give {'.'.join(a)} or {'.'.join(b)}, not both")
    return out


def fleet_scenarios(sc: Scenario) -> list[Scenario]:
    """One scenario per vessel of a fleet: the base without ``fleet``, plus the vessel's overrides;
    named ``<scenario>.<vessel>``."""
    if sc.fleet is None:
        return [sc]
    base = sc.to_dict()
    fleet = base.pop("fleet")
    names = set()
    out = []
    for i, v in enumerate(sc.fleet.vessels):
        if v.name in names:
            raise ScenarioError(f"fleet.vessels.{i}.name", f"duplicate vessel name {v.name!r}")
        names.add(v.name)
        d = apply_overrides(base, v.set)
        d["name"] = f"{sc.name}.{v.name}"
        d.setdefault("options", {})
        d["options"] = {**d["options"], "fleet": {"scenario": sc.name, "vessel": v.name,
                                                  "vessels": [w.name for w in sc.fleet.vessels],
                                                  "others_as_obstacles": fleet["others_as_obstacles"],
                                                  "vessel_radius": fleet["vessel_radius"],
                                                  "exchange_period": fleet["exchange_period"]}}
        try:
            vs = scenario_from_dict(d)
        except ScenarioError as exc:
            raise ScenarioError(f"fleet.vessels.{i}.set ({exc.field})", exc.message) from None
        if vs.fleet is not None:
            raise ScenarioError(f"fleet.vessels.{i}.set", "a vessel cannot hold a fleet")
        out.append(vs)
    ref = out[0]
    for i, vs in enumerate(out[1:], start=1):
        if vs.timing != ref.timing:
            raise ScenarioError(f"fleet.vessels.{i}.set", "every vessel must share the timing section")
    return out
