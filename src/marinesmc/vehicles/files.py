"""Vehicle files: a vehicle described entirely by data, in TOML or YAML.

A scenario names one with ``vehicle.file``: a path relative to the scenario file, or the name of a file
shipped in ``marinesmc/data/vehicles/`` (``marinesmc vehicles`` lists them). The file gives::

    name = "my_rov"                  # the vehicle's name (recorded in every result)
    model = "fossen6"                # a registered model: fossen6 takes matrices, a named one its own set
    description = "..."
    source = "where the numbers come from"
    [params]                         # SI units, SNAME signs where a named model is used
    m = 13.5
    I_g = [[0.26, 0, 0], [0, 0.23, 0], [0, 0, 0.37]]     # or [0.26, 0.23, 0.37]
    M_A = [...]                      # 6x6 (or 6 values: the diagonal), and D_l, D_q, r_g, r_b, ...
    [options]
    [thrusters]                      # optional: the vehicle's thrusters (fields of actuators.thrusters)
    layout = "custom"
    positions = [[0.15, 0.1, 0.0], ...]      # m, body frame
    directions = [[1.0, 0.0, 0.0], ...]      # unit thrust directions, body frame

The file is read when the scenario is loaded: its model, parameters and options become the scenario's
``vehicle`` section (a scenario's own ``vehicle.params`` entries override the file's) and its thrusters
the scenario's ``actuators.thrusters`` (key by key under the scenario's own entries); its path and
SHA-256 are kept there, so that the resolved scenario needs no file and every result records it.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from marinesmc.errors import ScenarioError

SHIPPED_DIR = Path(__file__).resolve().parent.parent / "data" / "vehicles"
KEYS = ("name", "model", "variant", "description", "source", "params", "options", "thrusters")


def shipped() -> dict[str, Path]:
    """The vehicle files shipped with the package, by name (file stem)."""
    out: dict[str, Path] = {}
    for p in sorted(SHIPPED_DIR.glob("*")):
        if p.suffix.lower() in (".toml", ".yaml", ".yml"):
            out[p.stem] = p
    return out


def find(value: Any, base_dir: Path | None, field: str = "vehicle.file") -> Path:
    """The file a scenario's ``vehicle.file`` names: a shipped name, or a path (relative to ``base_dir``)."""
    if not isinstance(value, str) or not value:
        raise ScenarioError(field, "must be a file path or the name of a shipped vehicle file (a string)")
    ship = shipped()
    p = Path(value)
    if value in ship and p.suffix == "" and len(p.parts) == 1:
        return ship[value]
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    if not p.is_file():
        raise ScenarioError(field, f"vehicle file {value} not found (shipped: {', '.join(ship) or 'none'})")
    if p.suffix.lower() not in (".toml", ".yaml", ".yml", ".json"):
        raise ScenarioError(field, f"vehicle file {value} must be .toml, .yaml or .json")
    return p.resolve()


def read(path: Path, field: str = "vehicle.file") -> tuple[dict[str, Any], str]:
    """(contents, SHA-256) of a vehicle file; unknown keys and a missing model are one-line errors."""
    from marinesmc._io import parse_text, read_limited

    text = read_limited(path, field)
    data = parse_text(text, path.suffix.lower(), str(path), field)
    if not isinstance(data, dict):
        raise ScenarioError(field, f"{path} must hold a table/mapping at the top level")
    for k in data:
        if k not in KEYS:
            raise ScenarioError(f"{field}.{k}", f"unknown key in {path.name}; allowed: {', '.join(KEYS)}")
    if not isinstance(data.get("model"), str):
        raise ScenarioError(f"{field}.model", f"{path.name} needs model = \"fossen6\" (or a registered model)")
    for k in ("params", "options", "thrusters"):
        if not isinstance(data.get(k, {}), dict):
            raise ScenarioError(f"{field}.{k}", f"must be a table in {path.name}")
    return data, hashlib.sha256(text.encode("utf-8")).hexdigest()


def inline(data: dict[str, Any], base_dir: Path | None) -> None:
    """Replace a scenario's ``vehicle.file`` by the file's contents (in place; see the module docstring)."""
    veh = data.get("vehicle")
    if not isinstance(veh, dict) or veh.get("file") is None or veh.get("file_sha256") is not None:
        return  # no file, or read already (a resolved scenario carries its contents)
    path = find(veh["file"], base_dir)
    fd, sha = read(path)
    for k in ("model", "variant"):
        if veh.get(k) is not None and fd.get(k) is not None and veh[k] != fd[k]:
            raise ScenarioError(f"vehicle.{k}", f"{veh[k]!r} differs from {fd[k]!r} of the vehicle file "
                                f"{path.name}; give it in one place")
        if veh.get(k) is None and fd.get(k) is not None:
            veh[k] = fd[k]
    veh["params"] = {**fd.get("params", {}), **(veh.get("params") or {})}
    veh["options"] = {**fd.get("options", {}), **(veh.get("options") or {})}
    if veh.get("name") is None:
        veh["name"] = fd.get("name", path.stem)
    veh["file"] = str(path)
    veh["file_sha256"] = sha
    if fd.get("thrusters"):
        act = data.setdefault("actuators", {})
        if not isinstance(act, dict):
            raise ScenarioError("actuators", "must be a table")
        own = act.get("thrusters") or {}
        if not isinstance(own, dict):
            raise ScenarioError("actuators.thrusters", "must be a table")
        act["thrusters"] = {**fd["thrusters"], **own}
