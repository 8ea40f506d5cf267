"""Grünwald–Letnikov operators: analytic cases, first-order convergence, reductions, memory."""

import math

import numpy as np
import pytest

from marinesmc.controllers.fractional import gl_groups, gl_series, gl_sum, gl_sum3, gl_weights, memory_samples


def _err(alpha, k, h, T=1.0):
    t = np.arange(0.0, T + h / 2, h)
    d = gl_series(t ** k, alpha, h)
    exact = math.gamma(k + 1) / math.gamma(k + 1 - alpha) * t[-1] ** (k - alpha)
    return abs(d[-1] - exact) / abs(exact)


@pytest.mark.parametrize("alpha,k", [(0.5, 1), (0.99, 2), (0.01, 1), (0.3, 2), (-0.5, 1), (-0.99, 2)])
def test_derivative_of_power_matches_gamma_formula_and_converges_first_order(alpha, k):
    """D^alpha t^k = Gamma(k+1)/Gamma(k+1-alpha) t^(k-alpha): error below 2 % at h = 1e-3, and halving
    h halves it (observed order between 0.8 and 1.2, G-L's first order)."""
    e1, e2 = _err(alpha, k, 2e-3), _err(alpha, k, 1e-3)
    assert e2 < 0.02
    order = math.log2(e1 / e2)
    assert 0.8 < order < 1.2


@pytest.mark.parametrize("lam", [0.25, 0.5, 0.99])
def test_integral_of_constant(lam):
    """I^lam c = c t^lam / Gamma(1 + lam), within 1 % at h = 1e-3 and first order in h."""
    def err(h):
        t = np.arange(0.0, 2.0 + h / 2, h)
        v = gl_series(np.full_like(t, 3.0), -lam, h)
        exact = 3.0 * t[-1] ** lam / math.gamma(1 + lam)
        return abs(v[-1] - exact) / exact
    e1, e2 = err(2e-3), err(1e-3)
    assert e2 < 0.01
    assert 0.8 < math.log2(e1 / e2) < 1.2


def test_order_one_is_backward_difference_and_minus_one_is_rectangle_rule(rng):
    f = rng.standard_normal(200)
    h = 0.01
    d = gl_series(f, 1.0, h)
    np.testing.assert_allclose(d[1:], (f[1:] - f[:-1]) / h, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(d[0], f[0] / h)
    i = gl_series(f, -1.0, h)
    np.testing.assert_allclose(i, h * np.cumsum(f), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(gl_series(f, 0.0, h), f)


def test_weights_recurrence_is_binomial():
    from scipy.special import binom

    w = gl_weights(0.37, 8)
    np.testing.assert_allclose(w, [(-1) ** j * binom(0.37, j) for j in range(8)], rtol=1e-12)


def test_consistency_rule_weights_are_backward_differences():
    """w^(alpha) = nabla w^(alpha-1): the backward difference of the s-term series is G-L of the next order."""
    a = 0.99
    w1, w0 = gl_weights(a, 50), gl_weights(a - 1, 50)
    np.testing.assert_allclose(w1, np.diff(np.concatenate([[0.0], w0])), atol=1e-14)


def test_short_memory_window_truncates_the_sum(rng):
    f = rng.standard_normal(300)
    h = 0.01
    full = gl_series(f, -0.5, h)
    win = gl_series(f, -0.5, h, memory=0.5)  # 51 samples
    L = memory_samples(0.5, h, 300)
    assert L == 51
    w = gl_weights(-0.5, L)
    k = 250
    np.testing.assert_allclose(win[k], h ** 0.5 * np.dot(w, f[k - L + 1:k + 1][::-1]), rtol=1e-12)
    np.testing.assert_allclose(win[:L], full[:L], rtol=1e-12)
    assert abs(win[k] - full[k]) > 1e-6


def test_fused_sums_match_single_sums(rng):
    N = 40
    hist = rng.standard_normal(3 * N)
    orders = np.array([-0.01, -0.99, -0.01, -0.99, -0.01, -0.5])
    rows, wr = gl_groups(orders, N)
    assert rows[:, 0].sum() == 6 and len(rows) == 3
    k = 33
    x, y, z = gl_sum3(hist, 0, N, 2 * N, k, wr, 0, N)
    for v, off in ((x, 0), (y, N), (z, 2 * N)):
        assert v == pytest.approx(gl_sum(hist, off, k, wr, 0, N), rel=1e-12)


def test_bad_step_is_refused():
    with pytest.raises(ValueError, match="h must be"):
        gl_series(np.ones(3), 0.5, 0.0)


def test_blocked_full_memory_sum_equals_the_direct_sum(rng):
    """The controller's full-memory path (far part once per block + near part per step) gives the
    same sums as the direct G-L sum, to rounding."""
    from marinesmc.controllers.fractional import gl_far3, gl_near3

    N, B = 256, 32
    hist = rng.standard_normal(3 * N)
    _, wr = gl_groups(np.array([-0.99, -0.99, -0.99]), N)
    far = np.zeros(3 * B)
    for k in range(N):
        q0 = (k // B) * B
        if k == q0:
            gl_far3(hist, 0, N, 2 * N, q0, wr, 0, N, B, far, 0, B, 2 * B)
        x, y, z = gl_near3(hist, 0, N, 2 * N, q0, k, wr, 0, N)
        got = np.array([x + far[k - q0], y + far[B + k - q0], z + far[2 * B + k - q0]])
        np.testing.assert_allclose(got, gl_sum3(hist, 0, N, 2 * N, k, wr, 0, N), rtol=1e-11, atol=1e-12)
