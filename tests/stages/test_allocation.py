"""Constrained thrust allocation: the weighted least-squares wrench within each thruster's range (and its rate
limit), against scipy's bounded least squares; the clipped pseudo-inverse where nothing saturates."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

import marinesmc
from marinesmc.errors import ScenarioError
from marinesmc.stages import thrusters as TH

T8 = TH.allocation_matrix(TH.BLUEROV2_HEAVY_POSITIONS, TH.BLUEROV2_HEAVY_DIRECTIONS)


def _chain(tp: np.ndarray, tau: np.ndarray, xs: np.ndarray | None = None):
    m, nr = int(tp[0]), int(tp[TH.TP_NR])
    out, u_raw, f, pwm = np.zeros(nr), np.zeros(m), np.zeros(m), np.zeros(m)
    xs = np.zeros(TH.XS_PER_THRUSTER * m) if xs is None else xs
    sat = TH.thrusters_apply(tp, np.asarray(tau, float), out, u_raw, f, pwm, xs, np.zeros((m + 6, m)))
    return out, xs[3 * m:].copy(), sat, u_raw


def _reference(T, w, tau, lo, hi, eps):
    """scipy's bounded least squares of the same problem: min |W^1/2 (T f - tau)|^2 + eps |f|^2."""
    sw = np.sqrt(w)
    A = np.vstack([sw[:, None] * T, np.sqrt(eps) * np.eye(T.shape[1])])
    b = np.concatenate([sw * tau, np.zeros(T.shape[1])])
    return lsq_linear(A, b, bounds=(lo, hi), method="bvls", tol=1e-14).x


def _objective(T, w, tau, f, eps):
    r = T @ f - tau
    return float(np.sum(w * r * r) + eps * f @ f)


@pytest.mark.parametrize("seed", range(6))
def test_constrained_allocation_is_the_bounded_least_squares_solution(seed):
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.2, 5.0, 6)
    tp = TH.pack(T8, 40.0, TH.MODEL_IDEAL, allocation=TH.ALLOC_CONSTRAINED, weights=w)
    eps = tp[int(tp[TH.TP_OA]):][0] - (T8.T * w @ T8)[0, 0]  # the ridge the packing chose
    for _ in range(40):
        tau = rng.normal(0.0, [90.0, 90.0, 90.0, 15.0, 15.0, 25.0])
        out, f, sat, u_raw = _chain(tp, tau)
        assert np.all(np.abs(f) <= 40.0 + 1e-12)
        ref = _reference(T8, w, tau, np.full(8, -40.0), np.full(8, 40.0), eps)
        assert _objective(T8, w, tau, f, eps) <= _objective(T8, w, tau, ref, eps) * (1 + 1e-9) + 1e-9
        # the wrench is well determined (the thrusts only up to the tiny ridge along the layout's null space)
        np.testing.assert_allclose(T8 @ f, T8 @ ref, atol=1e-6)
        np.testing.assert_allclose(out, T8 @ f, atol=1e-9)  # the ideal model delivers the allocation
        # u_raw is what is commanded: the allocation, within range; limited only where the wrench is not met
        np.testing.assert_array_equal(u_raw, f / 40.0)
        r = T8 @ f - tau
        met = np.sum(w * r * r) <= 1e-12 * np.sum(w * tau * tau)
        assert sat == (not met)



def test_a_wrench_the_redundant_thrusters_meet_is_not_limited():
    """The pseudo-inverse asks 42.6 N of a 40 N thruster; the layout's redundancy meets the wrench within range:
    constrained allocation delivers it and says nothing was limited (an anti-windup stays out of the way)."""
    tau = np.array([-83.526, -13.536, -52.525, 8.011, 1.153, 6.257])
    assert np.abs(np.linalg.pinv(T8) @ tau).max() > 42.0
    out, f, sat, u_raw = _chain(TH.pack(T8, 40.0, TH.MODEL_IDEAL, allocation=TH.ALLOC_CONSTRAINED), tau)
    assert not sat and np.all(np.abs(u_raw) <= 1.0)
    np.testing.assert_allclose(out, tau, rtol=0, atol=1e-6)
    out_p, _, sat_p, _ = _chain(TH.pack(T8, 40.0, TH.MODEL_IDEAL), tau)
    assert sat_p and np.abs(out_p - tau).max() > 0.5


def test_where_nothing_saturates_constrained_is_the_pseudo_inverse_bit_for_bit():
    tp_p = TH.pack(T8, 40.0, TH.MODEL_T200)
    tp_c = TH.pack(T8, 40.0, TH.MODEL_T200, allocation=TH.ALLOC_CONSTRAINED, weights=np.arange(1.0, 7.0))
    rng = np.random.default_rng(3)
    for _ in range(50):
        tau = rng.normal(0.0, [10.0, 10.0, 10.0, 2.0, 2.0, 2.0])
        a, fa, sa, _ = _chain(tp_p, tau)
        b, fb, sb, _ = _chain(tp_c, tau)
        assert not sa and not sb
        assert np.array_equal(a, b) and np.array_equal(fa, fb)


def test_constrained_keeps_what_the_weights_put_first_and_beats_the_clipped_pseudo_inverse():
    """A surge demand far beyond the thrusters plus a small yaw moment: the clipped pseudo-inverse loses
    part of the yaw moment; weighted constrained allocation keeps it whole and errs less overall."""
    tau = np.array([400.0, 0.0, 0.0, 0.0, 0.0, 5.0])
    w = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1e4])
    out_p, _, sat_p, _ = _chain(TH.pack(T8, 40.0, TH.MODEL_IDEAL), tau)
    out_c, _, sat_c, _ = _chain(TH.pack(T8, 40.0, TH.MODEL_IDEAL, allocation=TH.ALLOC_CONSTRAINED, weights=w), tau)
    assert sat_p and sat_c
    assert abs(out_p[5]) < 1e-9  # every horizontal thruster clipped at +-40 N: the yaw moment is gone
    assert out_c[5] == pytest.approx(5.0, abs=0.2)
    err = lambda out: float(np.sum(w * (out - tau) ** 2))  # noqa: E731
    assert err(out_c) < err(out_p)


def test_the_thrust_rate_limit_holds_every_allocation_within_its_step_of_the_last():
    step = 2.0
    tp = TH.pack(T8, 40.0, TH.MODEL_IDEAL, allocation=TH.ALLOC_CONSTRAINED, max_step=np.full(8, step))
    xs = np.zeros(TH.XS_PER_THRUSTER * 8)
    prev = np.zeros(8)
    rng = np.random.default_rng(5)
    for k in range(200):
        tau = rng.normal(0.0, [60.0, 60.0, 60.0, 10.0, 10.0, 10.0]) if k % 50 < 25 else np.zeros(6)
        _, f, _, _ = _chain(tp, tau, xs)
        assert np.all(np.abs(f - prev) <= step * (1 + 1e-12))
        assert np.all(np.abs(f) <= 40.0 + 1e-12)
        prev = f


def test_quadratic_thrusters_are_bounded_by_their_own_forward_and_reverse_maxima():
    tp = TH.pack(T8, 40.0, TH.MODEL_QUADRATIC, thrust_max=(np.full(8, 30.0), np.full(8, 12.0)), k=0.01,
                 allocation=TH.ALLOC_CONSTRAINED)
    rng = np.random.default_rng(7)
    for _ in range(30):
        tau = rng.normal(0.0, [80.0, 80.0, 80.0, 10.0, 10.0, 10.0])
        _, f, _, _ = _chain(tp, tau)
        assert np.all(f <= 30.0 + 1e-12) and np.all(f >= -12.0 - 1e-12)
        eps = tp[int(tp[TH.TP_OA])] - (T8.T @ T8)[0, 0]
        ref = _reference(T8, np.ones(6), tau, np.full(8, -12.0), np.full(8, 30.0), eps)
        assert _objective(T8, np.ones(6), tau, f, eps) <= _objective(T8, np.ones(6), tau, ref, eps) * (1 + 1e-9) + 1e-9
        np.testing.assert_allclose(T8 @ f, T8 @ ref, atol=1e-6)


@pytest.mark.parametrize(("over", "field"), [
    ({"actuators.allocation": "constrained"}, "actuators.allocation"),
    ({"actuators.allocation_weights": {"X": 2.0}}, "actuators.allocation_weights"),
    ({"actuators.thrust_rate_limit": 100.0}, "actuators.thrust_rate_limit"),
])
def test_allocation_options_need_a_thruster_chain(over, field):
    with pytest.raises(ScenarioError) as e:
        marinesmc.build(marinesmc.load_scenario("rov6-pid-station", over))
    assert e.value.field == field


@pytest.mark.parametrize(("over", "field"), [
    ({"actuators.allocation_weights": {"X": 2.0}}, "actuators.allocation_weights"),
    ({"actuators.thrust_rate_limit": 100.0}, "actuators.thrust_rate_limit"),
    ({"actuators.allocation": "constrained", "actuators.allocation_weights": {"Q": 2.0}},
     "actuators.allocation_weights.Q"),
    ({"actuators.allocation": "constrained", "actuators.thrust_rate_limit": {"T9": 2.0}},
     "actuators.thrust_rate_limit.T9"),
    ({"actuators.allocation": "constrained", "actuators.allocation_weights": 0.0}, "actuators.allocation_weights"),
])
def test_allocation_options_are_checked(over, field):
    with pytest.raises(ScenarioError) as e:
        marinesmc.build(marinesmc.load_scenario("bluerov2-6t-pid-circle", over))
    assert e.value.field == field
