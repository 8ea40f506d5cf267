"""Scenario loading: built-ins, overrides, YAML, studies."""

import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

import marinesmc
from marinesmc.errors import ScenarioError
from marinesmc.scenario.ids import builtin_scenarios, builtin_studies
from marinesmc.scenario.load import apply_overrides, parse_set


@pytest.mark.parametrize("name", builtin_scenarios())
def test_every_builtin_scenario_validates_and_builds(name):
    sc = marinesmc.load_scenario(name)
    assert sc.name == name and sc.description
    marinesmc.build(sc)


def test_overrides_dotted_paths():
    sc = marinesmc.load_scenario("rov6-pid-station", {"disturbance.channels.x.amplitude": 30,
                                                      "controller.kp.x": 12.5, "timing.duration": 3})
    assert sc.disturbance.channels["x"].amplitude == 30
    assert sc.controller.kp["x"] == 12.5 and sc.timing.duration == 3
    # new nested tables are created
    sc = marinesmc.load_scenario("rov6-pid-station", {"disturbance.channels.psi.offset": 2.0})
    assert sc.disturbance.channels["psi"].offset == 2.0
    d = apply_overrides({"a": [{"b": 1}]}, {"a.0.b": 2})
    assert d == {"a": [{"b": 2}]}
    with pytest.raises(ScenarioError, match="a.3"):
        apply_overrides({"a": [1]}, {"a.3": 2})


def test_parse_set_values():
    assert parse_set(["a=1", "b=2.5", "c=[1, 2]", "d=word", "e=true", "f.g=\"s\""]) == {
        "a": 1, "b": 2.5, "c": [1, 2], "d": "word", "e": True, "f.g": "s"}


def test_yaml_equals_toml(tmp_path):
    import yaml

    d = marinesmc.load_scenario("cybership2-pid-station").to_dict()
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(d))
    assert marinesmc.load_scenario(f).to_dict() == d


def test_studies_differ_only_where_the_variants_say():
    assert set(builtin_studies()) >= {"rov6-pid-mismatch", "bluerov2-pid-delay"}
    scs = marinesmc.load_study("bluerov2-pid-delay")
    assert [s.name for s in scs] == ["bluerov2-pid-delay.no-delay", "bluerov2-pid-delay.pose-delay-200ms",
                                     "bluerov2-pid-delay.full-delay-200ms"]
    base = marinesmc.load_scenario("bluerov2-pid-circle").to_dict()
    for s in scs:
        d = s.to_dict()
        assert d["study"] == "bluerov2-pid-delay"
        diff = {k for k in d if d[k] != base[k]}
        assert diff <= {"name", "study", "variant", "sensors", "description", "output"}
        assert s.output.rate_hz == 10.0 and s.output.every is None  # the study's stored rate (study-wide set)
    delays = [(s.sensors.delay.eta, s.sensors.delay.nu) for s in scs]
    assert delays == [(0, 0), (6, 0), (6, 6)]


def test_mismatch_study_runs_and_is_ordered():
    res = [marinesmc.simulate(s, {"timing.duration": 20.0}) for s in marinesmc.load_study("rov6-pid-mismatch")]
    scales = [r.provenance["scenario"]["vehicle"]["mismatch"]["scale"] for r in res]
    assert scales == [0.8, 1.0, 1.2]
    # heavier plant, same gains: slower response, so a larger error early on
    early = [np.abs(r.error()[:2000, 0]).mean() for r in res]
    assert early[0] < early[1] < early[2]


def test_load_study_errors():
    with pytest.raises(ScenarioError, match="study"):
        marinesmc.load_study("no-such-study")
    with pytest.raises(ScenarioError, match="is a study"):
        marinesmc.load_scenario("rov6-pid-mismatch")


def test_study_variant_ids_load_with_preset_overrides():
    sc = marinesmc.load_scenario("zhou2024-case2.csmc", {"preset.phase_units": "rad", "timing.duration": 5.0})
    assert sc.name == "zhou2024-case2.csmc" and sc.options["controller_label"] == "CSMC"
    assert sc.disturbance.channels["x"].phase == -120.0 and sc.timing.duration == 5.0
    with pytest.raises(ScenarioError, match="no variant"):
        marinesmc.load_scenario("zhou2024-case2.pid")


def test_study_variant_overrides_apply_to_that_variant_only():
    """STUDY.VARIANT with an override that only the selected variant's controller has (n0 exists for
    AFONFTSMC, not for the study's NTSMC variant) loads; a bad value still names the field."""
    import marinesmc
    from marinesmc.errors import ScenarioError

    sc = marinesmc.load_scenario("tan2025-s1.afonftsmc", {"controller.n0": [0.1, 0.2, 0.3]})
    assert sc.variant == "afonftsmc" and sc.controller.n0 == [0.1, 0.2, 0.3]
    with pytest.raises(ScenarioError, match="controller.n0"):
        marinesmc.simulate(marinesmc.load_scenario("tan2025-s1.afonftsmc", {"controller.n0": [1.0, 2.0]}))


def _guide(page: str) -> str:
    """The text of a user-guide page, docs/guide/<page>.md (the examples the README used to hold)."""
    return (Path(__file__).resolve().parents[2] / "docs" / "guide" / f"{page}.md").read_text()


def test_guide_scenario_example_loads_and_runs():
    """The scenario file shown in docs/guide/scenarios.md is valid and runs (shortened to 2 s)."""
    block = re.search(r"## A scenario file\s+```toml\n(.*?)```", _guide("scenarios"), re.S)
    assert block, "docs/guide/scenarios.md has no scenario example"
    data = tomllib.loads(block.group(1))
    sc = marinesmc.load_scenario(data)
    assert sc.environment.kind == "airy_standing" and sc.controller.kind == "pid"
    r = marinesmc.simulate(data, {"timing.duration": 2.0})
    assert np.all(np.isfinite(r.eta)) and r.t[-1] == pytest.approx(2.0)


@pytest.mark.slow
def test_readme_python_example_runs(tmp_path, monkeypatch):
    """The README's Python example runs as written (in a scratch directory)."""
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert blocks
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    for code in blocks:
        exec(compile(code, "README.md", "exec"), ns)  # noqa: S102 - the README's own example
    assert (tmp_path / "run.parquet").exists()
    np.testing.assert_array_equal(ns["same"].eta, ns["res"].eta)
    assert ns["usv1"].name.endswith("USV1") and ns["usv2"].name.endswith("USV2")


def test_guide_monte_carlo_example_loads(tmp_path):
    """The Monte Carlo study shown in docs/guide/studies.md is valid: 2 variants x 20 draws."""
    block = re.search(r"## Monte Carlo studies.*?```toml\n(.*?)```", _guide("studies"), re.S)
    assert block, "docs/guide/studies.md has no Monte Carlo example"
    f = tmp_path / "my-robustness.toml"
    f.write_text(block.group(1))
    scs = marinesmc.load_study(f)
    assert len(scs) == 40 and scs[0].name == "my-robustness.pid-mc00"
    assert {sc.options["monte_carlo"]["draw"]["preset.wave_height"] for sc in scs[:20]} == {
        sc.options["monte_carlo"]["draw"]["preset.wave_height"] for sc in scs[20:]}


@pytest.mark.parametrize("name", ["tugal2022-circle.smc-tde", "rov6-pid-station", "tan2025-s2.afonftsmc"])
def test_loading_plain_data_leaves_the_callers_data_as_it_was(name):
    """Plain data (a resolved scenario's, a preset's) is copied once on load: validating it, expanding its preset
    and applying overrides change only the copy, so the same dict loads again to the same scenario."""
    import copy
    import json

    from marinesmc.scenario.load import scenario_from_dict

    def same(x, y):
        return json.dumps(x.to_dict(), sort_keys=True, default=str) == json.dumps(y.to_dict(), sort_keys=True,
                                                                                  default=str)

    base = marinesmc.load_scenario(name)
    data = base.to_dict()
    before = copy.deepcopy(data)
    a = marinesmc.load_scenario(data, {"timing.duration": 1.0})
    assert data == before and a.timing.duration == 1.0 != base.timing.duration
    assert same(scenario_from_dict(data), base) and data == before
    assert same(marinesmc.load_scenario(data), base) and data == before
    raw = {"preset": {"name": "tugal2022", "experiment": "circle"}, "name": "p"}
    before = copy.deepcopy(raw)
    sc = marinesmc.load_scenario(raw, {"preset.controller": "pid"})
    assert raw == before and sc.controller.kind == "pid"
    assert scenario_from_dict(raw).name == "p" and raw == before
