"""Monte Carlo studies: seeded draws per run (common to all variants), naming and provenance,
statistics over the runs, the command line and the report section."""

import json
import textwrap

import numpy as np
import pytest

import marinesmc
from marinesmc.analysis.metrics import monte_carlo_group, monte_carlo_run, summarize
from marinesmc.cli import main
from marinesmc.scenario.ids import builtin_studies

STUDY = textwrap.dedent("""
    name = "mc-test"
    [base]
    name = "b"
    [base.vehicle]
    model = "cybership2"
    [base.timing]
    duration = 2.0
    plant_rate_hz = 100
    control_rate_hz = 100
    [base.reference]
    kind = "constant"
    value = { x = 1.0 }
    [base.controller]
    kind = "pid"
    kp = { x = 40 }
    kd = { x = 60 }
    [base.sensors.noise]
    eta = { x = 0.01 }
    [[variants]]
    name = "soft"
    [[variants]]
    name = "stiff"
    set = { "controller.kp.x" = 80.0 }
    [monte_carlo]
    runs = RUNS
    seed = 7
    [monte_carlo.vary]
    "vehicle.mismatch.scale" = { uniform = [0.8, 1.2] }
    "controller.kd.x" = { loguniform = [30.0, 120.0] }
    "reference.value.x" = { normal = [1.0, 0.1] }
    "timing.duration" = { choice = [1.0, 2.0] }
    "controller.ki.x" = { integers = [0, 5] }
""")


def _study(tmp_path, runs=4, text=STUDY):
    f = tmp_path / f"mc{runs}.toml"
    f.write_text(text.replace("RUNS", str(runs)))
    return f


def _draws(scs):
    return {sc.variant: sc.options["monte_carlo"]["draw"] for sc in scs}


def test_draws_are_seeded_shared_by_variants_and_independent_of_the_run_count(tmp_path):
    four, eight = marinesmc.load_study(_study(tmp_path, 4)), marinesmc.load_study(_study(tmp_path, 8))
    assert [sc.variant for sc in four] == [f"{v}-mc{i}" for v in ("soft", "stiff") for i in range(4)]
    assert [sc.name for sc in eight][:2] == ["mc-test.soft-mc0", "mc-test.soft-mc1"]
    d4, d8 = _draws(four), _draws(eight)
    for i in range(4):  # the longer study repeats the shorter one's runs; variants share the draw
        assert d4[f"soft-mc{i}"] == d8[f"soft-mc{i}"] == d4[f"stiff-mc{i}"]
    assert d4 == _draws(marinesmc.load_study(_study(tmp_path, 4)))  # reproducible
    for sc in eight:
        d = sc.options["monte_carlo"]["draw"]
        assert 0.8 <= d["vehicle.mismatch.scale"] <= 1.2 and 30.0 <= d["controller.kd.x"] <= 120.0
        assert d["timing.duration"] in (1.0, 2.0) and d["controller.ki.x"] in range(5)
        # the draw is applied, on top of the variant's own overrides
        assert sc.vehicle.mismatch.scale == d["vehicle.mismatch.scale"] and sc.seed == d["seed"]
        assert sc.controller.kd["x"] == d["controller.kd.x"]
        assert sc.controller.kp["x"] == (80.0 if sc.variant.startswith("stiff") else 40.0)
        assert sc.options["monte_carlo"]["vary"]["controller.kd.x"] == {"loguniform": [30.0, 120.0]}
    assert len({sc.seed for sc in eight}) == 8  # reseeded: a new noise seed per run
    one = marinesmc.load_study(_study(tmp_path, 4), variant="stiff-mc2")
    assert [sc.variant for sc in one] == ["stiff-mc2"] and _draws(one)["stiff-mc2"] == d4["stiff-mc2"]


def test_distributions_have_the_right_moments():
    from marinesmc.scenario.studies import MonteCarloSpec, monte_carlo_draws

    mc = MonteCarloSpec.model_validate({"runs": 4000, "seed": 1, "reseed": False, "vary": {
        "u": {"uniform": [2.0, 4.0]}, "n": {"normal": [1.0, 0.5]}, "l": {"loguniform": [1.0, 100.0]},
        "k": {"integers": [0, 4]}, "c": {"choice": ["a", "b"]}}})
    d = monte_carlo_draws(mc)
    col = {k: [x[k] for x in d] for k in d[0]}
    assert "seed" not in d[0]
    assert np.mean(col["u"]) == pytest.approx(3.0, abs=0.05) and np.var(col["u"]) == pytest.approx(1 / 3, rel=0.08)
    assert np.mean(col["n"]) == pytest.approx(1.0, abs=0.03) and np.std(col["n"]) == pytest.approx(0.5, rel=0.05)
    assert np.mean(np.log10(col["l"])) == pytest.approx(1.0, abs=0.05)  # uniform in log between 0 and 2
    assert set(col["k"]) == {0, 1, 2, 3} and set(col["c"]) == {"a", "b"}
    assert np.mean([c == "a" for c in col["c"]]) == pytest.approx(0.5, abs=0.03)


@pytest.mark.parametrize("vary,field", [
    ('"x" = { uniform = [2.0, 1.0] }', "monte_carlo.vary.x"),
    ('"x" = { normal = [1.0, -1.0] }', "monte_carlo.vary.x"),
    ('"x" = { loguniform = [0.0, 1.0] }', "monte_carlo.vary.x"),
    ('"x" = { uniform = [0.0, 1.0], normal = [0.0, 1.0] }', "monte_carlo.vary.x"),
    ('"x" = { gamma = [1.0, 1.0] }', "monte_carlo.vary.x.gamma"),
    ('"x" = { choice = [] }', "monte_carlo.vary.x"),
])
def test_bad_distributions_name_the_field(tmp_path, vary, field):
    text = STUDY.split("[monte_carlo.vary]")[0] + "[monte_carlo.vary]\n" + vary + "\n"
    with pytest.raises(marinesmc.ScenarioError, match=field.replace(".", r"\.")):
        marinesmc.load_study(_study(tmp_path, 3, text))


def test_bad_run_count(tmp_path):
    with pytest.raises(marinesmc.ScenarioError, match=r"monte_carlo\.runs"):
        marinesmc.load_study(_study(tmp_path, 0))


def _rec(sc, metric, value, channel="x"):
    return {"scenario": sc, "controller": "PID", "metric": metric, "channel": channel, "value": value, "unit": "m",
            "paper_value": None}


def test_summarize_statistics_missing_values_and_failed_runs():
    vals = [0.3, 0.1, 0.4, 0.15, 0.9]
    recs = [_rec(f"s.a-mc{i}", "rmse", v) for i, v in enumerate(vals)]
    recs += [_rec("s.a-mc5", "failed_at", 12.5, "t")]  # a run that failed: no rmse record
    recs += [_rec("s.a-mc1", "settling_time", None), _rec("s.a-mc2", "settling_time", 3.0)]
    recs += [_rec("s.plain", "rmse", 99.0)]  # not a Monte Carlo run: ignored
    out = {(g["group"], g["metric"]): g for g in summarize(recs)}
    g = out[("s.a", "rmse")]
    assert (g["n"], g["n_missing"]) == (6, 1)
    assert g["mean"] == pytest.approx(np.mean(vals)) and g["std"] == pytest.approx(np.std(vals, ddof=1))
    assert (g["min"], g["max"]) == (0.1, 0.9) and g["p50"] == pytest.approx(0.3)
    assert g["p05"] == pytest.approx(np.percentile(vals, 5)) and g["p95"] == pytest.approx(np.percentile(vals, 95))
    assert g["values"] == [[i, v] for i, v in enumerate(vals)]
    s = out[("s.a", "settling_time")]
    assert (s["n"], s["n_missing"], s["mean"]) == (6, 5, 3.0)
    assert ("s.plain", "rmse") not in out and not any(k[1] == "failed_at" for k in out)
    assert monte_carlo_group("st.v-mc012") == "st.v" and monte_carlo_run("st.v-mc012") == 12
    assert monte_carlo_group("st.v-mcx") is None and monte_carlo_run("tan2025-s1.afonftsmc") is None


def test_reproduce_a_monte_carlo_study_file(tmp_path, capsys):
    f = _study(tmp_path, 3)
    rc = main(["reproduce", str(f), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 0, err
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())["groups"]
    groups = {(g["group"], g["metric"], g["channel"]): g for g in summary}
    assert groups[("mc-test.soft", "rmse", "x")]["n"] == 3
    page = (tmp_path / "o" / "index.html").read_text()
    assert 'id="montecarlo"' in page and "mc-test (3 runs per variant)" in page
    assert "soft &lt; stiff" in page  # the paired comparison over the shared draws
    # the scenario files record the draw
    sc = json.loads((tmp_path / "o" / "mc-test.stiff-mc1.scenario.json").read_text())
    assert sc["options"]["monte_carlo"]["run"] == 1 and sc["options"]["monte_carlo"]["variant"] == "stiff"


def test_reproduce_without_series_writes_no_parquet(tmp_path, capsys):
    rc = main(["reproduce", str(_study(tmp_path, 2)), "--no-series", "--jobs", "1", "--out", str(tmp_path / "o")])
    assert rc == 0, capsys.readouterr().err
    assert not list((tmp_path / "o").glob("*.parquet"))
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert len(doc["runs"]) == 4 and all(r["file"] is None for r in doc["runs"])
    assert (tmp_path / "o" / "summary.json").exists() and (tmp_path / "o" / "index.html").exists()


def test_monte_carlo_studies_run_only_when_named(capsys):
    default = builtin_studies(default_only=True)
    assert {"liu2019-waves-mc", "tugal2022-circle-mc"} <= set(builtin_studies()) - set(default)
    assert "liu2019-chi45" in default
    assert main(["list"]) == 0
    lines = dict(ln.split("\t")[:2] for ln in capsys.readouterr().out.splitlines())
    assert lines["liu2019-waves-mc"] == "study (run when named)" and lines["liu2019-chi45"] == "study"


def test_tugal_circle_smc_tde_beats_pid_over_draws():
    """The first three draws of tugal2022-circle-mc (plant scale, wave, noise): SMC-TDE's error norm
    is below PID's in each (20 of 20 in the full study)."""
    scs = {sc.variant: sc for sc in marinesmc.load_study("tugal2022-circle-mc")}
    for i in range(3):
        e = {}
        for c in ("pid", "smc-tde"):
            recs = marinesmc.compute_metrics(marinesmc.simulate(scs[f"{c}-mc{i:02d}"]))
            e[c] = next(r["value"] for r in recs if r["metric"] == "error_norm")
        assert e["smc-tde"] < e["pid"], (i, e)


def test_run_many_in_processes_is_bit_identical_to_serial_and_keeps_failures(tmp_path):
    """A study run in a process pool gives the same records, bit for bit, as in this process; a
    numerical failure becomes a failed_at record without stopping the other runs."""
    scs = marinesmc.load_study(_study(tmp_path, 3))
    bad = marinesmc.load_scenario(scs[0].to_dict(), {"name": "diverges", "timing.max_abs_state": 1e-3})
    serial = marinesmc.run_many([*scs, bad], jobs=1, keep_results=True)
    pooled = marinesmc.run_many([*scs, bad], jobs=2)
    assert serial.records == pooled.records and pooled.results is None
    assert list(serial.failures) == list(pooled.failures) == ["diverges"]
    assert [r for r in serial.records if r["scenario"] == "diverges"][0]["metric"] == "failed_at"
    direct = marinesmc.simulate(scs[4])
    np.testing.assert_array_equal(serial.results[4][0].eta, direct.eta)
    assert [r for r in serial.records if r["scenario"] == scs[4].name] == marinesmc.compute_metrics(direct)
    stats = {(g["group"], g["metric"], g["channel"]): g for g in summarize(pooled.records)}
    assert stats[("mc-test.stiff", "rmse", "x")]["n"] == 3
