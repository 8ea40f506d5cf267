"""SMC with time-delay estimation (Tugal et al. 2022 eq. 2) as a general controller."""

import numpy as np
import pytest

import marinesmc
from tests.helpers import scenario

TABLE1 = {"kp": {"x": 50, "y": 50, "z": 110, "psi": 0.1}, "ki": {"x": 5, "y": 5, "z": 2, "psi": 0.1},
          "kd": {"x": 150, "y": 150, "z": 350, "psi": 0.5}, "mbar": {"x": 1.5, "y": 1.5, "z": 3, "psi": 0.1}}


def test_upsilon_reaches_its_fixed_point_and_circle_is_tracked():
    """Ups* = delta Kd (delta_d + delta_c) / (Mb - 2 delta) = (30.04, 30.04, 35.02, 1.531) (Tugal spec 3.1)."""
    r = marinesmc.simulate("bluerov2-pid-circle", {"controller": {"kind": "smc_tde", **TABLE1}})
    for d, ups in (("x", 30.04), ("y", 30.04), ("z", 35.02), ("psi", 1.531)):
        assert r.internals[f"upsilon.{d}"][-1] == pytest.approx(ups, abs=5e-3)
    e = np.abs(r.error()[r.t > 10])
    assert e[:, 0].max() < 0.05 and e[:, 1].max() < 0.05 and e[:, 2].max() < 0.01 and e[:, 5].max() < 0.005
    # roll and pitch are left passive: no earth-frame force is asked there
    assert np.all(r.internals["s.phi"] == 0) and np.all(r.internals["s.theta"] == 0)


def _rov(ks):
    return scenario("zhou2024_rov", timing={"duration": 60.0, "plant_rate_hz": 1000, "control_rate_hz": 50},
                    reference={"kind": "circle", "radius": 2.0, "omega": 0.1, "depth": 1.0},
                    initial={"from_reference": True},
                    disturbance={"channels": {"x": {"offset": 10.0, "amplitude": 5.0, "frequency": 0.5}}},
                    controller={"kind": "smc_tde", "kp": [20] * 6, "ki": [2] * 6, "kd": [60] * 6, "mbar": [4] * 6,
                                "k_s": ks})


def test_time_delay_estimate_compensates_unmodelled_inertia_on_the_rov():
    """On the Zhou ROV (true surge inertia 40.75 kg, Mb = 4) with a 10 + 5 cos(0.5 t) N surge force,
    weighting the TDE term more (k_s 0 -> 0.2 -> 0.6) lowers the tracking error (0.030 -> 0.024 -> 0.011 m)."""
    err = [np.abs(marinesmc.simulate(_rov(ks)).error()[:, 0][-2000:]).max() for ks in (0.0, 0.2, 0.6)]
    assert err[0] > err[1] > err[2]
    assert err[2] < 0.5 * err[0]


def test_acceleration_estimate_filter_is_a_first_order_low_pass():
    """Spec 3.3: the eta_dd(t - L) estimate low-passed at f_c: with k_s = 0 the estimate does not act,
    so filtered and raw runs share one trajectory and the filtered estimate is the exact first-order
    recursion y_k = a y_(k-1) + (1 - a) x_k, a = exp(-2 pi f_c L), of the raw one."""
    base = {"controller": {"kind": "smc_tde", **TABLE1, "k_s": 0.0}, "timing.duration": 10.0, "output.every": 1,
            "sensors.noise.nu": {"u": 0.01, "w": 0.01}}
    raw = marinesmc.simulate("bluerov2-pid-circle", base)
    filt = marinesmc.simulate("bluerov2-pid-circle", {**base, "controller.accel_filter_hz": 5.0})
    np.testing.assert_array_equal(raw.eta, filt.eta)
    rate = raw.provenance["scenario"]["timing"]["control_rate_hz"]
    assert len(raw.t) == int(round(10.0 * rate)) + 1  # one logged row per control step
    a = np.exp(-2 * np.pi * 5.0 / rate)
    for d in ("x", "z"):
        x, y = raw.internals[f"eta_dd_est.{d}"][:-1], filt.internals[f"eta_dd_est.{d}"][:-1]
        y_ref, acc = np.zeros_like(x), 0.0
        for k, xk in enumerate(x):
            acc = a * acc + (1 - a) * xk
            y_ref[k] = acc
        np.testing.assert_allclose(y, y_ref, rtol=1e-12, atol=1e-12)
        # differenced white noise through the filter: std ratio (1 - a) / sqrt(1 + a) (0.56 at 5 Hz, 30 Hz)
        ratio = np.std(y[len(y) // 2:]) / np.std(x[len(x) // 2:])
        assert ratio == pytest.approx((1 - a) / np.sqrt(1 + a), rel=0.1)


def test_smc_tde_bad_input():
    bad = dict(TABLE1, mbar={"x": 0.0005, "y": 1.5, "z": 3, "psi": 0.1})
    with pytest.raises(marinesmc.ScenarioError, match="controller.mbar"):
        marinesmc.simulate("bluerov2-pid-circle", {"controller": {"kind": "smc_tde", **bad}})
    with pytest.raises(marinesmc.ScenarioError, match="controller.k_s"):
        marinesmc.load_scenario("bluerov2-pid-circle", {"controller": {"kind": "smc_tde", **TABLE1, "k_s": 1.5}})
