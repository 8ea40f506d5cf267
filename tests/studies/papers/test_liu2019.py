"""Liu et al. 2019 cases: what the reproduction shows under the spec's defaults.

Holds: MACSMC-NDOB robust to a +10 % plant perturbation; NDOB L1 better than L2; MACSMC-NDOB
chatters far less than CSMC-NDOB with small flap angles. Does not hold (reported, not tuned away):
the ordering MACSMC-NDOB < CSMC-NDOB < CSMC, because with the spec's K = 3 (A-7) the sgn baselines
reach a near-ideal sliding mode by bang-bang flap motion.
"""

import math

import numpy as np
import pytest

import marinesmc
from marinesmc.analysis.metrics import compute_metrics


def _m(res):
    return {(r["metric"], r["channel"]): r for r in compute_metrics(res)}


@pytest.fixture(scope="module")
def chi45():
    return {sc.variant: marinesmc.simulate(sc) for sc in marinesmc.load_study("liu2019-chi45")}


@pytest.mark.slow
def test_wave_disturbance_magnitude(chi45):
    """The assumed foil map gives std(D W)_heave of about 1.4 m/s^2 (Liu spec section 4)."""
    r = chi45["macsmc-ndob-nominal"]
    assert np.std(r.disturbance[:, 0]) == pytest.approx(1.4, rel=0.1)
    assert 0.05 < np.std(r.disturbance[:, 1]) < 0.5


def test_macsmc_ndob_robust_to_perturbation(chi45):
    nom, per = _m(chi45["macsmc-ndob-nominal"]), _m(chi45["macsmc-ndob-perturbed"])
    for key in (("ss_rmse", "z"), ("ss_rmse", "theta"), ("ss_mae", "z"), ("ss_mae", "theta")):
        assert per[key]["value"] == pytest.approx(nom[key]["value"], rel=0.10), key


def test_units_and_paper_values(chi45):
    m = _m(chi45["macsmc-ndob-nominal"])
    assert m[("ss_rmse", "theta")]["unit"] == "deg" and m[("ss_rmse", "z")]["unit"] == "m"
    assert m[("ss_rmse", "z")]["paper_value"] == 0.0607 and m[("ss_mae", "theta")]["paper_value"] == 0.1580
    assert _m(chi45["csmc-perturbed"])[("ss_rmse", "theta")]["paper_value"] == 0.6091
    assert m[("max_abs_input", "delta_e")]["unit"] == "deg"


def test_macsmc_chatters_less_and_keeps_flaps_small(chi45):
    a, b = _m(chi45["macsmc-ndob-nominal"]), _m(chi45["csmc-ndob-nominal"])
    for ch in ("delta_e", "delta_f"):
        assert a[("chattering", ch)]["value"] < 1e-2 * b[("chattering", ch)]["value"]
        assert a[("max_abs_input", ch)]["value"] < 10.0  # deg: "a few degrees" (spec section 5)
        assert b[("max_abs_input", ch)]["value"] > 25.0  # the sgn baseline is bang-bang


def test_published_ordering_does_not_hold_with_spec_baseline_gain(chi45):
    """With K = 3 > |D W| the CSMC-NDOB rejects the waves almost ideally: its heave error is below
    MACSMC-NDOB's, whose lambda d_hat term offsets its own sliding manifold (A-2); plain CSMC is
    worst in heave. The paper's ordering MACSMC-NDOB < CSMC-NDOB < CSMC is therefore not reproduced."""
    m = {v: _m(r) for v, r in chi45.items()}
    z = {c: m[f"{c}-nominal"][("ss_rmse", "z")]["value"] for c in ("macsmc-ndob", "csmc-ndob", "csmc")}
    assert z["csmc-ndob"] < z["macsmc-ndob"] < z["csmc"]
    th = {c: m[f"{c}-nominal"][("ss_rmse", "theta")]["value"] for c in ("macsmc-ndob", "csmc-ndob", "csmc")}
    assert th["macsmc-ndob"] > max(th["csmc-ndob"], th["csmc"])
    # started with the baselines' robust gain (mu_hat(0) = K = 3), MACSMC-NDOB still trails in pitch
    # while its surfaces carry lambda d_hat; without it (lambda = 0) it leads in both channels
    rg = {sc.variant: _m(marinesmc.simulate(sc)) for sc in marinesmc.load_study("liu2019-robust-gain")}
    assert rg["macsmc-ndob-mu3"][("ss_rmse", "theta")]["value"] > th["csmc-ndob"]
    assert rg["macsmc-ndob-mu3-lambda0"][("ss_rmse", "theta")]["value"] < th["csmc-ndob"]
    assert rg["macsmc-ndob-mu3-lambda0"][("ss_rmse", "z")]["value"] < z["csmc-ndob"]


def test_sampled_and_servo_limited_baselines_lose_their_heave_lead():
    """Readings beyond the spec's ideal 1 kHz sgn: sampled at 20 Hz the sgn baselines
    chatter at the sampling period and the heave ordering MACSMC-NDOB < CSMC-NDOB < CSMC holds
    (RMSE and mean |e|, nominal and perturbed) while MACSMC-NDOB's pitch RMSE stays 3-10 % above
    CSMC-NDOB's; with a 60 deg/s flap servo at 100 Hz MACSMC-NDOB has the lowest heave and pitch
    errors, but the two rate-limited baselines coincide and at 30 deg/s the pitch ranking turns."""
    rate = {sc.variant: _m(marinesmc.simulate(sc)) for sc in marinesmc.load_study("liu2019-control-rate")}
    for q in ("nominal", "perturbed"):
        for metric in ("ss_rmse", "ss_mae"):
            z = [rate[f"{c}-{q}"][(metric, "z")]["value"] for c in ("macsmc-ndob", "csmc-ndob", "csmc")]
            assert z[0] < z[1] < z[2], (q, metric, z)
        th = [rate[f"{c}-{q}"][("ss_rmse", "theta")]["value"] for c in ("macsmc-ndob", "csmc-ndob", "csmc")]
        assert th[1] < th[0] < 1.1 * th[1] and th[0] < th[2] / 3
    servo = {sc.variant: _m(marinesmc.simulate(sc)) for sc in marinesmc.load_study("liu2019-flap-servo")}
    for ch in ("z", "theta"):
        best = servo["macsmc-ndob-60dps"][("ss_rmse", ch)]["value"]
        assert best < servo["csmc-ndob-60dps"][("ss_rmse", ch)]["value"]
        assert servo["csmc-ndob-60dps"][("ss_rmse", ch)]["value"] == pytest.approx(
            servo["csmc-60dps"][("ss_rmse", ch)]["value"], rel=1e-6)
    th30 = {c: servo[f"{c}-30dps"][("ss_rmse", "theta")]["value"] for c in ("macsmc-ndob", "csmc-ndob")}
    assert th30["csmc-ndob"] < th30["macsmc-ndob"]
    for c in ("csmc-ndob", "csmc"):  # the servo bounds the flap motion
        assert servo[f"{c}-60dps"][("max_abs_input", "delta_e")]["value"] <= 25.0 + 1e-9


@pytest.mark.parametrize("chi", [45, 135])
def test_ndob_L1_estimates_better_than_L2(chi):
    err = {}
    for sc in marinesmc.load_study("liu2019-observer"):
        if not sc.variant.startswith(f"chi{chi}-"):
            continue
        r = marinesmc.simulate(sc)
        w = r.t >= 10
        err[sc.variant.split("-")[1]] = np.sqrt(np.mean((r.disturbance[w] - r.disturbance_estimate[w]) ** 2, axis=0))
    assert np.all(err["L1"] < err["L2"]), err


def test_preset_options_recorded_and_validated():
    sc = marinesmc.load_scenario("liu2019-chi135.csmc-perturbed")
    assert sc.options["ambiguities"]["A-7"]["K"] == 3.0
    assert sc.disturbance.waves.chi_deg == 135.0
    assert sc.vehicle.mismatch.factors["a5"] == pytest.approx(1.1)
    rnd = marinesmc.load_scenario("liu2019-chi45.macsmc-ndob-perturbed", {"preset.perturbation_signs": "random"})
    f = rnd.vehicle.mismatch.factors
    assert {round(v, 6) for v in f.values()} == {0.9, 1.1}
    with pytest.raises(marinesmc.ScenarioError, match="preset.observer_gains"):
        marinesmc.load_scenario("liu2019-chi45.csmc-nominal", {"preset.observer_gains": "L9"})
    with pytest.raises(marinesmc.ScenarioError, match="disturbance.waves.map"):
        marinesmc.simulate({"name": "w", "vehicle": {"model": "cybership2"}, "timing": {"duration": 1.0},
                            "controller": {"kind": "none"}, "disturbance": {"waves": {"Hs": 1.0}}})
    assert math.isclose(sc.disturbance.waves.Hs, 1.5)


def test_eta_sm_variant_a4_changes_the_law_but_not_the_ordering(chi45):
    """A-4's flagged variant (eta S_m instead of sigma+ S_m' eta sigma) removes the cross-channel
    coupling: pitch error drops (0.025 -> 0.018 deg measured) but stays above CSMC-NDOB's."""
    base = _m(chi45["macsmc-ndob-nominal"])
    sc = marinesmc.load_scenario("liu2019-chi45.macsmc-ndob-nominal", {"controller.x_term": "eta_sm"})
    r = marinesmc.simulate(sc)
    alt = _m(r)
    assert alt[("ss_rmse", "theta")]["value"] < 0.9 * base[("ss_rmse", "theta")]["value"]
    assert alt[("ss_rmse", "theta")]["value"] > _m(chi45["csmc-ndob-nominal"])[("ss_rmse", "theta")]["value"]
    assert r.provenance["scenario"]["controller"]["x_term"] == "eta_sm"
