"""Water velocity field: currents and Airy waves acting through relative-velocity damping and the
inertial (Froude-Krylov + added-mass) force (Tugal spec section 4)."""

import math

import numpy as np
import pytest

import marinesmc
from marinesmc.kinematics import Rzyx
from tests.helpers import scenario

NEUTRAL = {"model": "bluerov2_heavy", "params": {"volume": 0.0135}}  # B = W


def test_still_water_equals_no_environment():
    base = dict(scenario("bluerov2_heavy", initial={"nu": [0.3, 0.1, -0.2, 0.1, 0.0, 0.2]}))
    a = marinesmc.simulate(base)
    b = marinesmc.simulate(dict(base, environment={"kind": "current", "current": [0.0, 0.0, 0.0]}))
    # the moving-water path splits C(nu) nu into C_RB(nu) nu + C_A(nu_r) nu_r: equal up to rounding
    np.testing.assert_allclose(a.eta, b.eta, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(a.nu, b.nu, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(b.disturbance, 0.0, atol=1e-12)


def test_a_body_at_rest_in_a_uniform_current_feels_nothing():
    """Fossen's relative-velocity model: a neutrally buoyant body drifting with a uniform current is at rest
    relative to the water, so no hydrodynamic force acts (no Munk moment from the added mass: psi stays 0)."""
    sc = scenario("bluerov2_heavy", vehicle={"model": "bluerov2_heavy", "params": {"volume": 0.0135, "zB": 0.0}},
                  controller={"kind": "none"}, timing={"duration": 20.0, "plant_rate_hz": 1000, "control_rate_hz": 100},
                  environment={"kind": "current", "current": [0.3, 0.2, 0.0]}, initial={"nu": [0.3, 0.2, 0, 0, 0, 0]})
    r = marinesmc.simulate(sc)
    assert np.max(np.abs(r.eta[:, 3:])) < 1e-9
    np.testing.assert_allclose(r.nu, np.tile([0.3, 0.2, 0, 0, 0, 0], (r.nu.shape[0], 1)), atol=1e-9)
    np.testing.assert_allclose(r.eta[-1, :2], [0.3 * 20.0, 0.2 * 20.0], atol=1e-9)


def test_free_vehicle_drifts_with_the_current():
    sc = scenario("bluerov2_heavy", vehicle=NEUTRAL, controller={"kind": "none"},
                  timing={"duration": 60.0, "plant_rate_hz": 200, "control_rate_hz": 20},
                  environment={"kind": "current", "current": [0.3, -0.2, 0.0]})
    r = marinesmc.simulate(sc)
    v_earth = (r.eta[-1, :3] - r.eta[-201, :3]) / 10.0
    np.testing.assert_allclose(v_earth, [0.3, -0.2, 0.0], atol=0.005)


def _progressive(a, w, k, t, x, z, direction=1.0):
    """Deep-water Airy wave of amplitude a travelling along direction * x: water velocity and its
    local time derivative (earth frame, z down), written out independently of the kernels."""
    ph = k * direction * x - w * t
    e = a * w * math.exp(-k * z)
    vw = np.array([direction * e * math.cos(ph), 0.0, -e * math.sin(ph)])
    aw = np.array([direction * e * w * math.sin(ph), 0.0, e * w * math.cos(ph)])
    return vw, aw


def _wave_wrench(p, H, T, t, eta, nu, g=9.81, standing_at=None):
    """Independent numpy form of the wave wrench (translational part): a progressive wave of
    height H, or (standing_at = x_a) the standing wave made of two opposite progressive waves of
    amplitude H/4 each, whose antinode lies at x_a."""
    a, w = H / 2, 2 * math.pi / T
    k = w * w / g
    x, z = eta[0], eta[2]
    if standing_at is None:
        vw, aw = _progressive(a, w, k, t, x, z)
    else:  # the pair's elevation: (H/2) cos(k(x - x_a)) cos(w t)
        v1, a1 = _progressive(a / 2, w, k, t, x - standing_at, z, 1.0)
        v2, a2 = _progressive(a / 2, w, k, t, x - standing_at, z, -1.0)
        vw, aw = v1 + v2, a1 + a2
    R = Rzyx(*eta[3:])
    vw, aw = R.T @ vw, R.T @ aw  # water velocity and acceleration in the body frame
    Dl = -np.array([p[k_] for k_ in ("X_u", "Y_v", "Z_w")])
    Dq = -np.array([p[k_] for k_ in ("X_uu", "Y_vv", "Z_ww")])
    MA = -np.array([p[k_] for k_ in ("X_udot", "Y_vdot", "Z_wdot")])  # diagonal added mass
    nur = nu[:3] - vw
    w = nu[3:]
    # what a still-water model misses (Fossen's relative-velocity model, diagonal M_A): damping at nu_r, the
    # added-mass Coriolis C_A(nu_r) nu_r instead of C_A(nu) nu (translational part w x M_A (nu - nu_r)), the
    # added mass on nu_c_dot = R^T a_w - w x R^T v_w, and Froude-Krylov rho V R^T a_w
    return ((Dl + Dq * np.abs(nu[:3])) * nu[:3] - (Dl + Dq * np.abs(nur)) * nur + np.cross(w, MA * vw)
            + MA * (aw - np.cross(w, vw)) + 1000.0 * p["volume"] * aw)


def test_progressive_wave_wrench_matches_an_independent_formula():
    sc = scenario("bluerov2_heavy", vehicle=NEUTRAL, initial={"eta": [0, 0, 1.0, 0, 0, 0]},
                  timing={"duration": 6.0, "plant_rate_hz": 1000, "control_rate_hz": 50},
                  reference={"kind": "constant", "value": {"z": 1.0}},
                  controller={"kind": "pid", "kp": [300, 300, 300, 0, 0, 20], "kd": [200, 200, 200, 0, 0, 5]},
                  environment={"kind": "airy_progressive", "height": 0.4, "period": 2.0})
    r = marinesmc.simulate(sc)
    v = marinesmc.vehicles.build_vehicle("bluerov2_heavy", params=NEUTRAL["params"])
    assert np.max(np.abs(r.eta[:, 4])) > 1e-3  # the waves pitch the vehicle: attitude matters here
    for k in (10, 77, 150, 299):
        expect = _wave_wrench(v.params, 0.4, 2.0, r.t[k], r.eta[k], r.nu[k])
        np.testing.assert_allclose(r.disturbance[k, :3], expect, rtol=1e-9, atol=1e-9)
    # the surge force oscillates at the wave frequency with the inertial amplitude m_fk a w^2 e^-kz
    fx = r.disturbance[r.t > 2, 0]
    a, w = 0.2, math.pi
    mfk = 1000 * 0.0135 + 6.36
    assert np.max(np.abs(fx)) == pytest.approx(mfk * a * w * w * math.exp(-(w * w / 9.81) * 1.0), rel=0.25)


def test_standing_wave_amplitude_ramps_in():
    sc = scenario("bluerov2_heavy", vehicle=NEUTRAL, initial={"eta": [0, 0, 1.0, 0, 0, 0]},
                  timing={"duration": 30.0, "plant_rate_hz": 500, "control_rate_hz": 50},
                  reference={"kind": "constant", "value": {"z": 1.0}},
                  controller={"kind": "pid", "kp": [300, 300, 300, 0, 0, 20], "kd": [200, 200, 200, 0, 0, 5]},
                  environment={"kind": "airy_standing", "height": 0.45, "period": 2.0, "ramp": 20.0})
    r = marinesmc.simulate(sc)
    fz = np.abs(r.disturbance[:, 2])
    early, mid, late = (fz[(r.t > a) & (r.t < b)].max() for a, b in ((2, 4), (9, 11), (24, 28)))
    assert early < mid < late
    assert mid == pytest.approx(0.5 * late, rel=0.15)  # amplitude ~ t/20 until 20 s
    assert np.max(np.abs(r.disturbance[:, 0])) < 1e-9  # no horizontal water motion at the antinode


@pytest.mark.parametrize("x_a", [0.0, 0.7, 1.5613])  # antinode, in between, a node (quarter wavelength)
def test_standing_wave_is_two_opposite_progressive_waves(x_a):
    sc = scenario("bluerov2_heavy", vehicle=NEUTRAL, initial={"eta": [0, 0, 1.0, 0, 0, 0]},
                  timing={"duration": 6.0, "plant_rate_hz": 1000, "control_rate_hz": 50},
                  reference={"kind": "constant", "value": {"z": 1.0}},
                  controller={"kind": "pid", "kp": [300, 300, 300, 0, 0, 20], "kd": [200, 200, 200, 0, 0, 5]},
                  environment={"kind": "airy_standing", "height": 0.45, "period": 2.0, "antinode_x": x_a})
    r = marinesmc.simulate(sc)
    v = marinesmc.vehicles.build_vehicle("bluerov2_heavy", params=NEUTRAL["params"])
    for k in (10, 77, 150, 299):
        expect = _wave_wrench(v.params, 0.45, 2.0, r.t[k], r.eta[k], r.nu[k], standing_at=x_a)
        np.testing.assert_allclose(r.disturbance[k, :3], expect, rtol=1e-9, atol=1e-9)
    fx, fz = (np.max(np.abs(r.disturbance[r.t > 2, i])) for i in (0, 2))
    if x_a == 0.0:
        assert fx < 1e-9 < fz  # antinode: the water moves vertically only
    elif x_a > 1.5:
        assert fz < 0.05 * fx  # node: horizontally only (up to the vehicle's own small surge)


def test_environment_bad_input():
    with pytest.raises(marinesmc.ScenarioError, match="environment.kind") as ei:  # a surface vessel: currents only
        marinesmc.simulate(scenario("cybership2", environment={"kind": "airy_progressive", "current": [0.1, 0, 0]}))
    assert "allowed: none, current" in ei.value.message
    with pytest.raises(marinesmc.ScenarioError, match="environment.kind") as ei:  # no water field at all
        marinesmc.simulate(scenario("hydrofoil_liu2019", environment={"kind": "current", "current": [0.1, 0, 0]}))
    assert "allowed: none" in ei.value.message
    with pytest.raises(marinesmc.ScenarioError, match="environment.current"):
        marinesmc.simulate(scenario("bluerov2_heavy", environment={"kind": "current", "current": [0.1]}))
