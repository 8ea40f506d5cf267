"""Building blocks of Liu et al. 2019: wave spectra and their discretisation, the NDOB, the
complementary sliding-mode family."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

import marinesmc
from marinesmc.stages import waves as W
from tests.helpers import scenario


def test_discretised_m0_equals_band_integral_and_hs2_over_16():
    Hs = 1.5
    comp = W.discretise("pm_ittc", Hs, speed=22.9, chi=math.radians(45))
    band = quad(lambda w: W.pierson_moskowitz_ittc(np.array([w]), Hs)[0], 0.1, 1.5)[0]
    full = quad(lambda w: W.pierson_moskowitz_ittc(np.array([w]), Hs)[0], 1e-3, 60.0, limit=400)[0]
    assert comp.m0() == pytest.approx(band, rel=0.01)
    # the ITTC constants (A = 8.1e-3 g^2, B = 3.11/Hs^2) give m0 = Hs^2/16 to 0.3 %
    assert full == pytest.approx(Hs * Hs / 16, rel=0.003)
    # band-truncation error of the paper's 0.1-1.5 rad/s band for Hs = 1.5 m: 24 % of m0 is cut off
    assert band / full == pytest.approx(0.761, abs=0.005)


def test_long_record_variance_matches_m0():
    comp = W.discretise("pm_ittc", 1.5, speed=22.9, chi=math.radians(135), seed=3)
    t = np.arange(0.0, 20000.0, 0.37)
    assert np.var(comp.elevation(t)) == pytest.approx(comp.m0(), rel=0.05)


def test_jonswap_gamma_one_is_pierson_moskowitz():
    w = np.linspace(0.05, 4.0, 400)
    np.testing.assert_array_equal(W.jonswap(w, 2.0, 7.0, 1.0), W.pierson_moskowitz(w, 2.0, 7.0))
    m0 = quad(lambda x: W.jonswap(np.array([x]), 2.0, 7.0, 3.3)[0], 1e-3, 60.0, limit=400)[0]
    assert m0 == pytest.approx(2.0 ** 2 / 16, rel=0.03)  # DNV normalisation is approximate


def test_encounter_frequency_and_seeded_phases():
    c1 = W.discretise("pm_ittc", 1.5, speed=22.9, chi=math.radians(45), seed=0)
    c2 = W.discretise("pm_ittc", 1.5, speed=22.9, chi=math.radians(45), seed=0)
    np.testing.assert_array_equal(c1.eps, c2.eps)
    np.testing.assert_allclose(c1.omega_e, c1.omega ** 2 / 9.81 * 22.9 * math.cos(math.radians(45)) - c1.omega)
    i = int(np.argmin(np.abs(c1.omega - 0.6)))
    assert abs(c1.omega_e[i]) < 0.05  # near omega = 0.61 rad/s the components are quasi-static (spec 4)
    assert len(c1.a) == 35 and c1.omega[0] == pytest.approx(0.12) and c1.omega[-1] == pytest.approx(1.48)


def test_ndob_is_a_first_order_filter_of_the_disturbance():
    """d_hat_dot = L (d - d_hat): a 10 N surge step at t = 1 s gives 10 (1 - exp(-L (t - 1)))."""
    sc = scenario("zhou2024_rov", timing={"duration": 3.0, "plant_rate_hz": 1000, "control_rate_hz": 1000},
                  disturbance={"channels": {"x": {"offset": 10.0, "t_on": 1.0}}},
                  controller={"kind": "pid", "kp": [100] * 6, "kd": [60] * 6},
                  observer={"kind": "ndob", "L": [5.0, 5, 5, 5, 5, 5]})
    r = marinesmc.simulate(sc)
    after = r.t > 1.0
    expect = 10.0 * (1 - np.exp(-5.0 * (r.t[after] - 1.0)))
    assert np.max(np.abs(r.disturbance_estimate[after, 0] - expect)) < 0.1
    assert np.max(np.abs(r.disturbance_estimate[:, 1:])) < 1e-6


def _heave_scenario(variant, observer=True):
    return scenario("zhou2024_rov", timing={"duration": 30.0, "plant_rate_hz": 1000, "control_rate_hz": 1000},
                    reference={"kind": "constant", "value": {"z": 1.0}},
                    disturbance={"channels": {"z": {"offset": 10.0, "amplitude": 20.0, "frequency": 0.5}}},
                    controller={"kind": "complementary_smc", "variant": variant, "eta": [1.0] * 6, "K": [0.5] * 6},
                    observer={"kind": "ndob", "L": [10.0] * 6} if observer else {"kind": "none"})


def test_complementary_smc_and_ndob_on_the_rov_heave_axis():
    """The observer and the complementary SMC work on any vehicle: the 6-DOF ROV's heave under a
    20 N wave-like force; the observer-based variants reject it far better than plain CSMC."""
    res = {v: marinesmc.simulate(_heave_scenario(v, v != "csmc")) for v in ("csmc", "csmc_ndob", "macsmc_ndob")}
    late = {v: np.abs(r.error()[r.t >= 15, 2]).max() for v, r in res.items()}
    assert late["csmc_ndob"] < 1e-3 and late["macsmc_ndob"] < 0.012  # measured 4.2e-4 and 5.9e-3 m
    assert late["csmc_ndob"] < 0.2 * late["csmc"]
    r = res["csmc_ndob"]
    err = r.disturbance_estimate[r.t >= 5, 2] - r.disturbance[r.t >= 5, 2]
    assert np.sqrt(np.mean(err ** 2)) < 1.5  # N, first-order lag of 20 N at 0.5 rad/s with L = 10


def test_macsmc_adaptive_gain_grows_without_leakage_and_is_bounded_with_it():
    """Liu spec A-3: mu_hat_dot >= 2 beta M ||P|| > 0, so the literal law grows at least linearly."""
    lit = marinesmc.simulate(_heave_scenario("macsmc_ndob"))
    mu = lit.internals["mu_hat"]
    normP = 1 / (2 * 10.0)
    assert np.all(np.diff(mu) > 0)
    assert mu[-1] >= 30.0 * 2 * 0.01 * 1.0 * normP * 0.999
    sc = _heave_scenario("macsmc_ndob")
    sc["controller"]["leakage"] = 1.0
    leak = marinesmc.simulate(sc).internals["mu_hat"]
    assert leak[-1] < mu[-1] and abs(leak[-1] - leak[-5000]) < 1e-3


def test_macsmc_needs_the_ndob():
    sc = _heave_scenario("macsmc_ndob", observer=False)
    with pytest.raises(marinesmc.ScenarioError, match="observer.kind"):
        marinesmc.simulate(sc)
