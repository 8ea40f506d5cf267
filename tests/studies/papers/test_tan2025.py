"""Tan et al. 2025: AFONFTSMC, NLDO, baselines, potential field and fleets (spec defaults)."""

import numpy as np
import pytest

import marinesmc
from marinesmc.analysis.metrics import compute_metrics, fleet_metrics
from marinesmc.errors import NumericalError, ScenarioError
from marinesmc.sim.runner import simulate_fleet
from tests.helpers import scenario


def _m(sc):
    return {(r["metric"], r["channel"]): r["value"] for r in compute_metrics(marinesmc.simulate(sc))}


@pytest.fixture(scope="module")
def s1():
    return {sc.variant: _m(sc) for sc in marinesmc.load_study("tan2025-s1")}


@pytest.fixture(scope="module")
def s2():
    return {sc.variant: _m(sc) for sc in marinesmc.load_study("tan2025-s2")}


def test_s1_afonftsmc_position_rmse_below_ntsmc(s1):
    a, b = s1["afonftsmc"], s1["ntsmc"]
    assert a[("ss_position_rmse", "xy")] < 0.9 * b[("ss_position_rmse", "xy")]
    assert a[("position_rmse", "xy")] < b[("position_rmse", "xy")]


def test_s1_chattering_claim_does_not_hold(s1):
    """The paper says AFONFTSMC chatters less than NTSMC; with the spec's gains it chatters more in
    every channel (both switch with sgn at about the same gain; NTSMC's surface switches less often)."""
    for ch in ("X", "Y", "N"):
        assert s1["afonftsmc"][("chattering", ch)] > s1["ntsmc"][("chattering", ch)]


def test_s1_with_equal_boundary_layers_afonftsmc_chatters_less(s1):
    """With sat(s/0.05) in both controllers (spec A-8 variant) the chattering claim holds in the sum
    over inputs, and AFONFTSMC still tracks better; chattering drops by two orders of magnitude."""
    a, b = s1["afonftsmc-bl"], s1["ntsmc-bl"]
    tv = {k: sum(m[("chattering", ch)] for ch in ("X", "Y", "N")) for k, m in (("a", a), ("b", b))}
    assert tv["a"] < 0.7 * tv["b"]
    assert a[("ss_position_rmse", "xy")] < b[("ss_position_rmse", "xy")]
    assert tv["a"] < 0.01 * sum(s1["afonftsmc"][("chattering", ch)] for ch in ("X", "Y", "N"))


def test_s2_afonftsmc_beats_backstepping_and_observer_helps(s2):
    a = s2["afonftsmc"][("ss_position_rmse", "xy")]
    assert a < 0.2 * s2["backstepping"][("ss_position_rmse", "xy")]
    assert a < 0.5 * s2["afonftsmc-no-nldo"][("ss_position_rmse", "xy")]
    # spec A-3 (iii) numbers from its throw-away script: 0.09 vs 0.52 m RMSE x with / without NLDO
    assert s2["afonftsmc"][("ss_rmse", "x")] == pytest.approx(0.09, abs=0.02)
    assert s2["afonftsmc-no-nldo"][("ss_rmse", "x")] == pytest.approx(0.52, abs=0.06)
    # the NLDO tracks the 8/6/2 N lumped disturbance to within 10 %
    for ch, amp in (("x", 8.0), ("y", 6.0), ("psi", 2.0)):
        assert s2["afonftsmc"][("estimate_rmse", ch)] < 0.1 * amp


def test_literal_reaching_mode_diverges_on_figure_eight():
    sc = marinesmc.load_scenario("tan2025-reaching.literal")
    with pytest.raises(NumericalError, match="diverged"):
        marinesmc.simulate(sc)


def test_short_memory_changes_the_result():
    """A 1 s window changes the closed loop (it is not a free speed-up): the RMSE differs by > 50 %."""
    full = _m(marinesmc.load_scenario("tan2025-s2.afonftsmc"))
    short = _m(marinesmc.load_scenario("tan2025-memory.window-1s"))
    a, b = full[("ss_position_rmse", "xy")], short[("ss_position_rmse", "xy")]
    assert abs(a - b) / a > 0.5


def test_afonftsmc_and_nldo_on_the_6dof_rov_in_x_y_psi():
    """The controller and the observer are generic: on the Zhou ROV, a planar sinusoidal path in
    x, y, psi with depth and roll/pitch held, under a body-frame disturbance, tracks to < 5 cm."""
    six = {k: [v[0], v[1], 1.0, 1.0, 1.0, v[2]] for k, v in
           {"c1": [0.5, 0.5, 2.0], "c2": [0.2, 0.2, 1.0], "m1": [20.0, 20.0, 5.0], "m2": [5.0, 5.0, 2.0]}.items()}
    sc = scenario(
        "zhou2024_rov",
        timing={"duration": 40.0, "plant_rate_hz": 1000, "control_rate_hz": 100},
        reference={"kind": "sinusoids", "channels": {"x": {"rate": 0.2}, "y": {"terms": [{"amplitude": 1.0,
                                                                                           "frequency": 0.1}]},
                                                     "psi": {"terms": [{"amplitude": 0.3, "frequency": 0.1}]}}},
        initial={"eta": [0.3, -0.2, 0.0, 0.0, 0.0, 0.1]},
        disturbance={"channels": {"x": {"amplitude": 20.0, "frequency": 0.3}, "y": {"offset": 15.0},
                                  "psi": {"amplitude": 5.0, "frequency": 0.2}}},
        controller={"kind": "afonftsmc", **six, "lambda1": [0.99, 0.99, 0.99, 0.99, 0.99, 0.01],
                    "lambda2": [0.99, 0.99, 0.99, 0.99, 0.99, 0.01], "chi": 1.0},
        observer={"kind": "ndob", "L": 5.0},
        metrics={"steady_state_window": [20.0, 40.0]},
    )
    m = _m(sc)
    for ch in ("x", "y", "z"):
        assert m[("ss_rmse", ch)] < 0.05
    assert m[("ss_rmse", "psi")] < 0.02 and m[("ss_rmse", "phi")] < 0.02
    assert m[("estimate_rmse", "y")] < 3.0  # 15 N constant


def test_ntsmc_and_backstepping_run_on_the_rov():
    for c in ({"kind": "ntsmc", "k_n": 100.0, "k2": 100.0}, {"kind": "backstepping", "K1": 0.5, "K2": 50.0}):
        sc = scenario("zhou2024_rov", timing={"duration": 20.0, "plant_rate_hz": 1000, "control_rate_hz": 100},
                      reference={"kind": "step", "value": {"x": 1.0, "psi": 0.3}}, controller=c,
                      metrics={"steady_state_window": [15.0, 20.0]})
        m = _m(sc)
        assert m[("ss_rmse", "x")] < 0.02 and m[("ss_rmse", "psi")] < 0.01


@pytest.fixture(scope="module")
def s3():
    sc = marinesmc.load_scenario("tan2025-s3.afonftsmc")
    res = simulate_fleet(sc)
    recs = [r for x in res for r in compute_metrics(x)] + fleet_metrics(res)
    return sc, res, recs


@pytest.mark.slow
def test_s3_positive_clearance_everywhere(s3):
    sc, res, recs = s3
    cl = [r for r in recs if r["metric"] == "min_clearance"]
    assert len(cl) == 2 * (6 + 1)  # 6 obstacles and the other vessel, per vessel
    assert all(r["value"] > 0.5 for r in cl), [(r["scenario"], r["channel"], r["value"]) for r in cl]
    # the boats do come close: both force USV1 off its path by more than 2 m
    dev = [r["value"] for r in recs if r["metric"] == "max_deviation" and r["scenario"].endswith("USV1")]
    assert sum(d > 2.0 for d in dev) >= 2


def test_s3_recovers_within_25_s_after_each_avoidance(s3):
    _, _, recs = s3
    rec = [r for r in recs if r["metric"] == "recovery_time"]
    assert len(rec) >= 4
    assert all(r["value"] is not None and r["value"] < 25.0 for r in rec)


def test_s3_reference_is_consistent_and_provenance_names_vessels(s3):
    sc, res, _ = s3
    assert [r.provenance["scenario"]["name"] for r in res] == ["tan2025-s3.afonftsmc.USV1",
                                                               "tan2025-s3.afonftsmc.USV2"]
    r = res[0]
    # eta_ref's velocity is what the filter supplies: its finite difference matches within the step
    v = np.gradient(r.eta_ref[:, 0], r.t)
    assert np.max(np.abs(v)) < 2.0
    assert r.provenance["scenario"]["options"]["fleet"]["vessels"] == ["USV1", "USV2"]


@pytest.mark.slow
def test_plain_khatib_field_lets_the_boats_through():
    """With circulation 0 (the plain field of the spec) the filter drags the reference through a boat
    that crosses the path at the vessel's point: a collision (negative clearance)."""
    sc = marinesmc.load_scenario("tan2025-s3.afonftsmc", {"avoidance.circulation": 0.0})
    res = simulate_fleet(sc)
    cl = {r["channel"]: r["value"] for r in compute_metrics(res[0]) if r["metric"] == "min_clearance"}
    assert cl["boat-1"] < 0 or cl["boat-2"] < 0


def test_two_vessels_head_on_avoid_each_other():
    """Two vessels on opposite courses on one line: without sharing positions they collide; as
    moving obstacles of each other they pass with positive clearance."""
    base = {
        "name": "head-on", "vehicle": {"model": "cybership2"},
        "timing": {"duration": 60.0, "plant_rate_hz": 100, "control_rate_hz": 100},
        "reference": {"kind": "path", "waypoints": [[0.0, 0.0], [30.0, 0.0]], "closed": False, "speed": 0.5},
        "initial": {"from_reference": True},
        "controller": {"kind": "afonftsmc", "c1": [0.5, 0.5, 4.4], "c2": [0.1, 0.1, 3.7], "m1": [2.6, 2.6, 16.1],
                       "m2": [0.5, 0.5, 0.9], "lambda1": [0.99, 0.99, 0.01], "lambda2": [0.99, 0.99, 0.01]},
        "avoidance": {"obstacles": []},
        "fleet": {"vessels": [{"name": "A"}, {"name": "B", "set": {
            "reference.waypoints": [[30.0, 0.0], [0.0, 0.0]]}}]},
    }
    sep = {}
    for share in (False, True):
        sc = marinesmc.load_scenario(base, {"fleet.others_as_obstacles": share})
        res = simulate_fleet(sc)
        sep[share] = [r for r in fleet_metrics(res)][0]["value"]
    assert sep[False] < 0 < sep[True]


def test_bad_inputs_name_the_field():
    with pytest.raises(ScenarioError, match="controller.lambda1"):
        marinesmc.simulate(marinesmc.load_scenario("tan2025-s1.afonftsmc", {"controller.lambda1": [1.5, 0.99, 0.01]}))
    with pytest.raises(ScenarioError, match="preset.reaching_mode"):
        marinesmc.load_scenario({"name": "x", "preset": {"name": "tan2025", "reaching_mode": "sideways"}})
    with pytest.raises(ScenarioError, match="reference.waypoints"):
        marinesmc.simulate(scenario("cybership2", reference={"kind": "path", "waypoints": [[0, 0], [1, 0], [1, 1]],
                                                             "corner_radius": 5.0, "speed": 1.0}))
    with pytest.raises(ScenarioError, match="fleet"):
        marinesmc.simulate(marinesmc.load_scenario("tan2025-s3.afonftsmc"))
    with pytest.raises(ScenarioError, match="avoidance"):
        marinesmc.simulate(scenario("hydrofoil_liu2019", avoidance={"obstacles": []}))


@pytest.mark.parametrize("model", ["zhou2024_rov", "bluerov2_heavy", "cybership2"])
def test_cd_mul_equals_the_matrices(model, rng):
    """(C(nu) + D(nu)) v of the allocation-free kernel equals the product with the matrices."""
    from marinesmc.vehicles import base as VB
    from marinesmc.vehicles import build_vehicle

    v = build_vehicle(model)
    st, p, n = v.structure, v.pack(), v.n
    MX, VC = VB.model_view(p, st)
    out = np.zeros(n)
    for _ in range(5):
        nu, x = rng.standard_normal(n), rng.standard_normal(n)
        st.model(p, np.zeros(n), nu, VB.NEED_CD | VB.NEED_G, MX, VC)
        C, D = MX[VB.MX_C], MX[VB.MX_D]
        VB.cd_mul(MX, x, out)
        np.testing.assert_allclose(out, (C + D) @ x, rtol=1e-12, atol=1e-12)
        # the plant's and the controllers' n(eta, nu) (no matrices formed) is the same C, D at nu
        np.testing.assert_allclose(VC[VB.VC_N], (C + D) @ nu + VC[VB.VC_G], rtol=1e-12, atol=1e-12)
