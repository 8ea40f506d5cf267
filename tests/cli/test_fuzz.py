"""Property: whatever a shipped scenario is mutated into, `marinesmc run` ends with exit 0, 1 or 2, says
what went wrong in one line without a traceback, prints no warning, and writes nothing non-finite.

Hypothesis mutates one field of a shipped scenario (a new value of any type, a deleted field, an unknown
field), written as a JSON file or given as a `--set` override. The seed is fixed (derandomised), so every
CI run tries the same 300 examples; runs are short (0.05 s of simulated time, a 50 MB memory budget)."""

from __future__ import annotations

import contextlib
import io
import json
import math
import shutil
import warnings
from pathlib import Path
from typing import Any

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import marinesmc  # noqa: E402
from marinesmc.cli import main  # noqa: E402

BASES = ("rov6-pid-station", "bluerov2-pid-circle", "cybership2-pid-circle", "hydrofoil-pid-track",
         "zhou2024-case2.fsmc-fdo", "tugal2022-circle.smc-tde", "tan2025-s2.afonftsmc",
         "otter-ilos-pid", "faults-bluerov2.pid-thruster-loss", "allocation-bluerov2.pid-constrained")
SHORT = {"timing.duration": 0.05}


def _base(sid: str) -> dict[str, Any]:
    d = marinesmc.load_scenario(sid, SHORT).to_dict()
    d.pop("plugins", None)
    for f in d.get("faults") or []:  # within the short run
        f["start"] = min(f.get("start", 0.0), 0.02)
    return d


@pytest.fixture(scope="module")
def bases() -> dict[str, dict[str, Any]]:
    out = {sid: _base(sid) for sid in BASES}
    for sid in BASES:  # compiled (or loaded) once here, not inside the examples
        marinesmc.simulate(out[sid])
    return out


def _leaves(d: Any, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every path into ``d`` (keys, and list indices as strings), a key with dots in it kept whole."""
    out = []
    if isinstance(d, dict):
        for k, v in d.items():
            out += _leaves(v, (*prefix, str(k)))
    elif isinstance(d, list) and d:
        for i, v in enumerate(d[:3]):
            out += _leaves(v, (*prefix, str(i)))
    if prefix:
        out.append(prefix)
    return out


def _mutate(d: dict[str, Any], path: tuple[str, ...], op: str, value: Any) -> dict[str, Any]:
    d = json.loads(json.dumps(d))
    parts = list(path)
    node: Any = d
    for p in parts[:-1]:
        node = node[int(p)] if isinstance(node, list) else node[p]
    last: Any = int(parts[-1]) if isinstance(node, list) else parts[-1]
    if op == "delete":
        del node[last]
    elif op == "unknown" and isinstance(node, dict):
        node[f"{last}_x"] = value
    else:
        node[last] = value
    return d


NASTY = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1, 0.5, -0.0, 1e308, -1e308, 5e-324, 2**63, 10**30, 1e9, 12345.678]),
    st.integers(-(10**6), 10**6),
    st.booleans(),
    st.none(),
    st.text(max_size=12),
    st.lists(st.floats(-10, 10), max_size=7),
    st.dictionaries(st.sampled_from(["x", "y", "psi", "kind", "a", ""]), st.floats(-5, 5), max_size=3),
)


def _finite_json(path: Path) -> None:
    def bad(c: str) -> None:
        raise AssertionError(f"{path.name} holds {c}")

    json.loads(path.read_text(encoding="utf-8"), parse_constant=bad)


def _check_outputs(out: Path) -> None:
    import numpy as np
    import pyarrow.parquet as pq

    for p in out.glob("*.json"):
        _finite_json(p)
    for p in out.glob("*.parquet"):
        t = pq.read_table(p)
        for name in t.column_names:
            assert np.all(np.isfinite(t.column(name).to_numpy())), f"{p.name}: {name} not finite"


def _run(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stderr(err), \
            contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("always")
        rc = main(argv)
    shown = [w for w in caught if issubclass(w.category, RuntimeWarning | UserWarning)]
    assert not shown, f"warnings: {[str(w.message) for w in shown]}"
    return rc, err.getvalue()


#: every property's settings: fixed examples (derandomised, no database), no deadline
SETTINGS = dict(deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                       HealthCheck.data_too_large])


def _ends_cleanly(rc: int, err: str, out: Path) -> None:
    """Exit 0, 1 or 2; no traceback; nothing printed on success, else one ``error:`` line; the outputs
    finite."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc in (0, 1, 2), (rc, err)
    assert "Traceback" not in err, err
    if rc == 0:
        assert not lines, err
    else:
        assert len(lines) == 1 and lines[0].startswith("error: "), err
    if out.exists():
        _check_outputs(out)


@settings(max_examples=300, **SETTINGS)
@pytest.mark.slow
@given(data=st.data())
def test_any_mutation_ends_cleanly(bases, tmp_path_factory, data):
    sid = data.draw(st.sampled_from(BASES), label="base")
    base = bases[sid]
    path = data.draw(st.sampled_from(sorted(_leaves(base))), label="path")
    op = data.draw(st.sampled_from(["replace", "replace", "replace", "delete", "unknown"]), label="op")
    value = data.draw(NASTY, label="value")
    out = Path(tmp_path_factory.getbasetemp()) / "fuzz-out"
    shutil.rmtree(out, ignore_errors=True)
    via_set = op == "replace" and all("." not in p for p in path) and data.draw(st.booleans(), label="via --set")
    if via_set:  # the same mutation as a command-line override (a TOML literal; none for None, NaN, inf)
        literal = json.dumps(value)
        if value is None or (isinstance(value, float) and not math.isfinite(value)):
            literal = "nan" if value is not None and math.isnan(value) else ("inf" if value else "''")
        argv = ["run", sid, "--set", "timing.duration=0.05", "--set", f"{'.'.join(path)}={literal}"]
    else:
        f = Path(tmp_path_factory.getbasetemp()) / "fuzz.json"
        f.write_text(json.dumps(_mutate(base, path, op, value)), encoding="utf-8")
        argv = ["run", str(f)]
    _ends_cleanly(*_run([*argv, "--max-memory", "0.05", "--out", str(out)]), out)


#: a vehicle file (the examples' user ROV, as JSON) and a study with variants, a sweep and Monte Carlo draws
#: around it: the other files a user writes
STUDY = {"name": "fz", "base": "s.json", "variants": [{"name": "a", "set": {}},
                                                     {"name": "b", "set": {"controller.kp.x": 20.0}}],
         "sweep": {"controller.kd.x": [1.0, 2.0]},
         "monte_carlo": {"runs": 2, "seed": 1, "vary": {"controller.kp.y": {"uniform": [1.0, 2.0]}}}}


@pytest.fixture(scope="module")
def files() -> dict[str, dict[str, Any]]:
    import tomllib

    root = Path(__file__).resolve().parents[2]
    veh = tomllib.loads((root / "examples" / "my_rov.toml").read_text())
    sc = {"name": "fzv", "vehicle": {"file": "v.json"}, "timing": {"duration": 0.05, "plant_rate_hz": 500.0,
                                                                    "control_rate_hz": 50.0},
          "reference": {"kind": "constant", "value": {"x": 1.0}},
          "controller": {"kind": "pid", "kp": {"x": 10.0, "y": 10.0}, "kd": {"x": 5.0}}}
    return {"vehicle": veh, "study": STUDY, "scenario": sc}


@settings(max_examples=80, **SETTINGS)
@pytest.mark.slow
@given(data=st.data())
def test_any_mutation_of_a_vehicle_file_or_a_study_ends_cleanly(files, tmp_path_factory, data):
    which = data.draw(st.sampled_from(["vehicle", "study"]), label="file")
    base = files[which]
    path = data.draw(st.sampled_from(sorted(_leaves(base))), label="path")
    op = data.draw(st.sampled_from(["replace", "replace", "delete", "unknown"]), label="op")
    value = data.draw(NASTY, label="value")
    d = Path(tmp_path_factory.getbasetemp()) / "fuzz-files"
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir()
    out = d / "out"
    vehicle = _mutate(base, path, op, value) if which == "vehicle" else files["vehicle"]
    study = _mutate(base, path, op, value) if which == "study" else files["study"]
    (d / "v.json").write_text(json.dumps(vehicle), encoding="utf-8")
    (d / "s.json").write_text(json.dumps(files["scenario"]), encoding="utf-8")
    (d / "st.json").write_text(json.dumps(study), encoding="utf-8")
    argv = ["run", str(d / "s.json")] if which == "vehicle" else ["reproduce", str(d / "st.json"), "--jobs", "1"]
    _ends_cleanly(*_run([*argv, "--max-memory", "0.05", "--out", str(out)]), out)
