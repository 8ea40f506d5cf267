"""Compiled controllers and observers, dispatched on integer kinds.

Interface shared by every controller kernel: given the measured pose ``eta`` and velocity
``nu`` (delayed and noisy, as the controller sees them), the reference ``r, rd, rdd`` (earth
frame), the disturbance estimate ``dhat`` (frame of ``nu``; zero without observer) and the
controller's nominal vehicle parameters ``pn``, write the plant input ``u`` and the
controller's internals. ``cs`` is the controller's persistent state (float64 array). The loop
passes ``J = J(eta)`` and ``nn = n(eta, nu)`` of the nominal model already evaluated at the
measurement, shared by controller and observer.

Controller kinds
----------------
``CTRL_NONE`` : u = 0 (open loop).
``CTRL_OPEN`` : scheduled input u(t) = sum of constant and cosine terms per input channel,
               evaluated at the control instants (so the plant sees it zero-order held).
               Parameters: the term rows of :mod:`marinesmc.disturbance`, flattened (m x 7).
``CTRL_SMC``  : sliding-mode control on the linear surface s = Gamma e + e_dot (e = eta_d - eta),
               equivalent control from the nominal model plus a reaching law (Zhou & Mu 2024):
               tau = n(eta, nu) + M J^-1 (Gamma e_dot + eta_dd_d - J_dot nu + rho(s)) - d_hat,
               u = B_u^-1 tau, so that the nominal closed loop is s_dot = -rho(s).
               Parameters: ``[Gamma, k, alpha, beta, mu, eps, phi](n) + [law, use_tanh, s0_floor]``;
               the fast law uses max(|s0|, s0_floor) as its scale (s0_floor = 0: literal law);
               state: ``[s0(n), initialised]``; internals: s (n), f(s) (n).
``CTRL_COMPLEMENTARY``: complementary sliding surfaces (Liu et al. 2019, spec 3.2-3.4) on
               e = eta - eta_d (actual minus desired), for any model eta_dd = f + B u + d:
               S_m = e_dot + 2 eta e + eta^2 int(e) [+ lambda d_hat], S_h = e_dot - eta^2 int(e)
               [+ lambda d_hat], sigma = S_m + S_h; the law gives a desired acceleration v and
               tau = n + M J^-1 (v - J_dot nu), u = B_u^-1 tau. d_hat is the observer's estimate
               mapped to eta-acceleration (J M^-1 d_hat).
               Parameters ``[eta_g, K](n) + [variant, lam, eps, beta, M, normP, normLamL, normIlamL, k1,
               eps_sigma, leak, eta_sm]``; state ``[int_e(n), mu_hat, init]``; internals sigma (n), mu_hat.
``CTRL_SMC_TDE``: SMC with time-delay estimation (Tugal et al. 2022 eq. 2), earth frame, e = eta_r - eta:
               s = Kp e + Ki int(e) + Kd e_dot,
               tau_eta = Mb (eta_dd_r + Kd^-1 (Kp e_dot + Ki e + s/mu + Ups tanh(s/beta)))
                         + k_s (tau_eta(t-L) - Mb eta_dd(t-L)),
               Ups(t) = delta (Ups(t-L) + Kd delta_d + Kd delta_c) / (Mb - delta), L = one control
               period; eta_dd(t-L) is the backward difference of the measured J nu, optionally
               low-passed (first order, exact discretisation a = exp(-2 pi f_c L); a = 0: raw).
               tau = J^T tau_eta, u = B_u^-1 tau. DOFs with Kd = 0 get no force (roll and pitch
               left passive). Parameters ``[Kp, Ki, Kd, Mb](n) + [mu, beta, k_s, delta, delta_d,
               delta_c, a]``; state ``[int_e, Ups, tau_prev, etadot_1, etadot_2](n) + [steps] +
               [eta_dd_f](n)``; internals s (n), Ups (n), the eta_dd(t-L) estimate used (n).
``CTRL_FONTSMC``: adaptive fractional-order nonsingular fast terminal SMC (Tan et al. 2025, spec 3.2-3.3),
               e = eta - eta_d (actual minus desired), per DOF:
               s = e_dot + c1 D^(lam1-1)[sig^(p/q)(e)] + c2 I^(lam2)[sig^phi(e)]  (G-L, RL type),
               F = backward difference of the two fractional terms (F_0 = 0, the consistency rule),
               tau = n(eta, nu) + M J^-1 (eta_dd_d - F - J_dot nu) - d_hat + map(tau_r),
               tau_r = -m1 sgn(s) - m2 s - (n1 + n2 |e| + n3 |e_dot| + chi) sgn(s),
               n1' = eta1 |s|, n2' = eta2 |e||s|, n3' = eta3 |e_dot||s|; map = J^T (REACH_R),
               M J^-1 (REACH_MR) or identity (REACH_LITERAL). Parameters
               ``[c1, c2, m1, m2, eta1, eta2, eta3, phi_b](n) + [p/q, phi, chi, mode, L, N, n_chunks, B] + h^-alpha(2n)
               + chunks (n_chunks x 5, see fractional.gl_groups) + reversed G-L weights per distinct order
               (L each)``; state ``[n1, n2, n3, T1_prev, T2_prev](n) + [k] + scratch (4n) + far sums (2n x B) +
               histories (2n x N)``; full memory (L = N) is summed in blocks of B steps; internals s, n1, n2,
               n3 (n each).
``CTRL_NTSMC``: nonsingular terminal SMC (Feng-Yu-Man), e = eta - eta_d: s = e + sig^gamma(e_dot)/beta,
               tau = n + M J^-1 (eta_dd_d - (beta/gamma) sig^(2-gamma)(e_dot) - J_dot nu) - d_hat
               + map(-k_n sgn(s) - k2 s). Parameters ``[beta, gamma, k_n, k2, phi_b](n) + [mode]``; internals s.
               Both terminal SMCs replace sgn(s) by sat(s/phi_b) where a boundary layer phi_b > 0 is given.
``CTRL_BACKSTEPPING``: Fossen's vectorial backstepping, z1 = e = eta - eta_d, alpha1 = eta_d' - K1 z1,
               nu_r = J^-1 alpha1, z2 = nu - nu_r, nu_r' = J^-1 (alpha1' - J_dot nu_r),
               tau = M nu_r' + C(nu) nu_r + D(nu) nu_r + g(eta) - J^T z1 - K2 z2 - d_hat.
               Parameters ``[K1, K2](n)``; state: scratch (3 n); internals z2 (n).
``CTRL_PID``  : earth-frame PID with anti-windup, mapped to the body by J^T and to the plant
               input by B_u^-1. Parameter layout (n = number of DOF):
               ``[kp(n), ki(n), kd(n), i_max(n)]``; state: the error integral (n).

Anti-windup: conditional integration (the integral of a DOF is frozen while any input channel
saturates and the error would grow the integral further) plus a clamp |integral| <= i_max.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..disturbance import dist_eval
from ..kinematics import wrap_pi
from ..vehicles.kernels import (
    cd_mul,
    input_map,
    input_map_inv,
    kin_Jdot,
    kin_Jdot_nu_J,
    kin_Jinv_mul_J,
    mass_inv_mul,
    mass_mul,
    restoring,
)
from .fractional import gl_far3, gl_near3, gl_sum3

CTRL_NONE = 0
CTRL_PID = 1
CTRL_OPEN = 2
CTRL_SMC = 3
CTRL_COMPLEMENTARY = 4
CTRL_SMC_TDE = 5
CTRL_FONTSMC = 6
CTRL_NTSMC = 7
CTRL_BACKSTEPPING = 8

#: where the reaching term tau_r of CTRL_FONTSMC / CTRL_NTSMC enters (Tan spec A-3)
REACH_R = 0  # tau += J^T tau_r (force units, earth axes rotated to the body; default)
REACH_MR = 1  # tau += M J^-1 tau_r (acceleration units; what the Lyapunov proof assumes)
REACH_LITERAL = 2  # tau += tau_r (eq. 23 as printed; frame-inconsistent)

#: variants of CTRL_COMPLEMENTARY (Liu et al. 2019)
COMP_CSMC = 0  # complementary SMC with K sgn(sigma)
COMP_CSMC_NDOB = 1  # ... plus the disturbance estimate
COMP_MACSMC_NDOB = 2  # modified adaptive complementary SMC with lambda d_hat in the surfaces

#: reaching laws rho(s) of CTRL_SMC
LAW_FAST = 0  # Zhou eq. 29/37: f(s) k sgn(s) [+ k tanh(s)]
LAW_EXPONENTIAL = 1  # eps s + k sgn(s)  (Zhou eq. 19)
LAW_CONSTANT = 2  # k sgn(s)

OBS_NONE = 0
OBS_FDO = 1
OBS_NDOB = 2


@njit(cache=True, inline="always")
def sgn(x: float) -> float:
    """Sign with sgn(0) = 0."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@njit(cache=True, inline="always")
def switch(x: float, phi: float) -> float:
    """sgn(x), or the saturation sat(x/phi) inside a boundary layer of half-width phi > 0."""
    if phi <= 0.0:
        return sgn(x)
    y = x / phi
    if y > 1.0:
        return 1.0
    if y < -1.0:
        return -1.0
    return y


@njit(cache=True, inline="always")
def sig(x: float, a: float) -> float:
    """sig^a(x) = sgn(x) |x|^a."""
    if a == 2.0:
        return x * abs(x)
    if a == 1.0:
        return x
    return sgn(x) * abs(x) ** a


@njit(cache=True, inline="always")
def fast_gain(s: float, s0: float, alpha: float, beta: float, mu: float) -> float:
    """f(s) of the fast reaching law (Zhou & Mu 2024 eq. 29, spec 3.1):
    f = (mu|s0| + |s|) / ((alpha + beta) mu |s0| + alpha |s|); 0 where mu|s0| + |s| = 0."""
    num = mu * abs(s0) + abs(s)
    if num == 0.0:
        return 0.0
    return num / ((alpha + beta) * mu * abs(s0) + alpha * abs(s))


@njit(cache=True, inline="always")
def reaching(law: int, use_tanh: bool, s: float, s0: float, k: float, alpha: float, beta: float, mu: float,
             eps: float, phi: float) -> float:
    """rho(s) such that the nominal closed loop is s_dot = -rho(s)."""
    return reaching_f(law, use_tanh, s, fast_gain(s, s0, alpha, beta, mu) if law == LAW_FAST else 0.0,
                      k, eps, phi)


@njit(cache=True, inline="always")
def reaching_f(law: int, use_tanh: bool, s: float, f: float, k: float, eps: float, phi: float) -> float:
    """rho(s) given the fast law's gain f = f(s) (ignored by the other laws)."""
    if law == LAW_FAST:
        r = f * k * switch(s, phi)
        if use_tanh:
            r += k * np.tanh(s)
        return r
    if law == LAW_EXPONENTIAL:
        return eps * s + k * switch(s, phi)
    return k * switch(s, phi)


@njit(cache=True, inline="always")
def _tracking(i: int, eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray, ang: np.ndarray,
              J: np.ndarray) -> tuple[float, float]:
    """(eta_i - r_i, (J nu)_i - rd_i): actual minus desired pose (angles wrapped) and its rate."""
    e = eta[i] - r[i]
    if ang[i] != 0:
        e = wrap_pi(e)
    etadot = 0.0
    for j in range(eta.shape[0]):
        etadot += J[i, j] * nu[j]
    return e, etadot - rd[i]


@njit(cache=True, inline="always")
def earth_to_input(kind: int, pn: np.ndarray, J: np.ndarray, tau_eta: np.ndarray, w: np.ndarray,
                   u: np.ndarray) -> None:
    """u = B_u^-1 J^T tau_eta: an earth-frame generalised force as the plant input (w: scratch)."""
    n = tau_eta.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += J[j, i] * tau_eta[j]
        w[i] = acc
    input_map_inv(kind, pn, w, u)


@njit(cache=True, inline="always")
def _model_force(kind: int, pn: np.ndarray, J: np.ndarray, a: np.ndarray, w: np.ndarray, out: np.ndarray) -> None:
    """out = M J^-1 a (a: an earth-frame acceleration less J_dot nu); w: scratch."""
    kin_Jinv_mul_J(kind, J, a, w)
    mass_mul(kind, pn, w, out)


@njit(cache=True)
def pid_step(
    kind: int, pn: np.ndarray, cp: np.ndarray, cs: np.ndarray, Tc: float,
    eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray,
    ang: np.ndarray, u_lo: np.ndarray, u_hi: np.ndarray,
    u: np.ndarray, internals: np.ndarray, J: np.ndarray, e: np.ndarray, ed: np.ndarray,
    w1: np.ndarray,
) -> None:
    n = eta.shape[0]
    for i in range(n):
        ei, edi = _tracking(i, eta, nu, r, rd, ang, J)
        e[i] = -ei  # desired minus actual
        ed[i] = -edi
    # earth-frame generalised force, then the plant input
    for i in range(n):
        ed[i] = cp[i] * e[i] + cp[n + i] * cs[i] + cp[2 * n + i] * ed[i]
    earth_to_input(kind, pn, J, ed, w1, u)
    saturated = False
    for i in range(u.shape[0]):
        if u[i] > u_hi[i] or u[i] < u_lo[i]:
            saturated = True
    for i in range(n):
        grow = e[i] * cs[i] > 0.0 or cs[i] == 0.0
        if not (saturated and grow):
            cs[i] += Tc * e[i]
        lim = cp[3 * n + i]
        if cs[i] > lim:
            cs[i] = lim
        elif cs[i] < -lim:
            cs[i] = -lim
        internals[i] = cs[i]


@njit(cache=True)
def smc_step(
    kind: int, pn: np.ndarray, cp: np.ndarray, cs: np.ndarray,
    eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray, dhat: np.ndarray,
    ang: np.ndarray, u: np.ndarray, internals: np.ndarray,
    J: np.ndarray, nn: np.ndarray, w1: np.ndarray, w2: np.ndarray, w3: np.ndarray,
) -> None:
    n = eta.shape[0]
    law = int(cp[7 * n])
    use_tanh = cp[7 * n + 1] != 0.0
    s0_floor = cp[7 * n + 2]
    kin_Jdot_nu_J(kind, nu, J, w3)  # w3 = J_dot nu
    first = cs[n] == 0.0
    for i in range(n):
        e, ed = _tracking(i, eta, nu, r, rd, ang, J)
        e, ed = -e, -ed  # Zhou's convention: desired minus actual
        gam, k = cp[i], cp[n + i]
        s = gam * e + ed
        if first:
            cs[i] = max(abs(s), s0_floor)
        f = fast_gain(s, cs[i], cp[2 * n + i], cp[3 * n + i], cp[4 * n + i]) if law == LAW_FAST else 0.0
        rho = reaching_f(law, use_tanh, s, f, k, cp[5 * n + i], cp[6 * n + i])
        w1[i] = gam * ed + rdd[i] - w3[i] + rho
        internals[i] = s
        internals[n + i] = f
    if first:
        cs[n] = 1.0
    _model_force(kind, pn, J, w1, w2, w3)
    for i in range(n):
        w1[i] = nn[i] + w3[i] - dhat[i]
    input_map_inv(kind, pn, w1, u)


@njit(cache=True)
def complementary_step(
    kind: int, pn: np.ndarray, cp: np.ndarray, cs: np.ndarray, Tc: float,
    eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray, dhat: np.ndarray,
    ang: np.ndarray, u: np.ndarray, internals: np.ndarray,
    J: np.ndarray, nn: np.ndarray, w1: np.ndarray, w2: np.ndarray, w3: np.ndarray,
) -> None:
    n = eta.shape[0]
    o = 2 * n
    variant = int(cp[o])
    lam, eps, beta, Mb = cp[o + 1], cp[o + 2], cp[o + 3], cp[o + 4]
    normP, normLamL, normIlamL, k1 = cp[o + 5], cp[o + 6], cp[o + 7], cp[o + 8]
    eps_sigma, leak = cp[o + 9], cp[o + 10]
    eta_sm = cp[o + 11] != 0.0  # A-4 flagged variant: eta*S_m in place of sigma+ (S_m' eta sigma)
    mu_hat = cs[n]
    # disturbance estimate as an eta-acceleration: J M^-1 d_hat  (w2)
    mass_inv_mul(kind, pn, dhat, w1)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += J[i, j] * w1[j]
        w2[i] = acc
    kin_Jdot_nu_J(kind, nu, J, w3)  # J_dot nu
    use_dh = 1.0 if variant != COMP_CSMC else 0.0
    lam_s = lam if variant == COMP_MACSMC_NDOB else 0.0
    ss = 0.0
    X = 0.0
    # pass 1: errors, surfaces, sigma; w1 <- 2 eta e_dot + eta^2 e (per DOF)
    for i in range(n):
        e, ed = _tracking(i, eta, nu, r, rd, ang, J)
        g = cp[i]
        Sm = ed + 2.0 * g * e + g * g * cs[i] + lam_s * w2[i]
        Sh = ed - g * g * cs[i] + lam_s * w2[i]
        sig_i = Sm + Sh
        internals[i] = sig_i
        ss += sig_i * sig_i
        X += (0.0 if eta_sm else Sm * g * sig_i) + 2.0 * lam_s * Sh * g * w2[i]
        w1[i] = 2.0 * g * ed + g * g * e
        if eta_sm:
            w1[i] += g * Sm
        u[i] = e  # u is free scratch until the end: keep e for the integral and pass 2
    norm_s = np.sqrt(ss)
    # pass 2: desired eta-acceleration v (into w1)
    for i in range(n):
        sig_i = internals[i]
        g = cp[i]
        if variant == COMP_MACSMC_NDOB:
            sp = sig_i / (ss + eps_sigma)
            extra = w2[i] + sp * X + sp * mu_hat * (normLamL * norm_s + 2.0 * k1 * eps + 2.0 * normP * Mb) \
                + mu_hat * np.tanh(sig_i / eps)
        else:
            # (eta/2)(S_g - S_c) = eta^2 e + eta^3 int(e), S_g - S_c = 2 eta e + 2 eta^2 int(e)
            extra = g * g * u[i] + g * g * g * cs[i] + use_dh * w2[i] + cp[n + i] * sgn(sig_i)
        w1[i] = rdd[i] - w1[i] - extra - w3[i]
    # integral of e, adaptive gain
    for i in range(n):
        cs[i] += Tc * u[i]
    if variant == COMP_MACSMC_NDOB:
        cs[n] = mu_hat + Tc * (beta * (normIlamL * norm_s + 2.0 * Mb * normP) - leak * mu_hat)
    internals[n] = cs[n]
    # tau = n + M J^-1 (v - J_dot nu), u = B_u^-1 tau
    _model_force(kind, pn, J, w1, w2, w3)
    for i in range(n):
        w1[i] = nn[i] + w3[i]
    input_map_inv(kind, pn, w1, u)


@njit(cache=True)
def smc_tde_step(
    kind: int, pn: np.ndarray, cp: np.ndarray, cs: np.ndarray, Tc: float,
    eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray,
    ang: np.ndarray, u: np.ndarray, internals: np.ndarray, J: np.ndarray, w1: np.ndarray, w2: np.ndarray,
) -> None:
    n = eta.shape[0]
    mu, beta, ks = cp[4 * n], cp[4 * n + 1], cp[4 * n + 2]
    delta, dd, dc, a_f = cp[4 * n + 3], cp[4 * n + 4], cp[4 * n + 5], cp[4 * n + 6]
    steps = cs[5 * n]
    for i in range(n):
        e, ed = _tracking(i, eta, nu, r, rd, ang, J)
        e, ed = -e, -ed  # e = eta_r - eta
        Kp, Ki, Kd, Mb = cp[i], cp[n + i], cp[2 * n + i], cp[3 * n + i]
        etadot = ed + rd[i]  # measured (J nu)_i
        # eta_dd(t - L): backward difference of the last two measured earth-frame velocities
        acc_prev = (cs[3 * n + i] - cs[4 * n + i]) / Tc if steps >= 2 else 0.0
        if a_f > 0.0:  # first-order low-pass of the estimate, state starts at eta_dd(-L) = 0
            acc_prev = a_f * cs[5 * n + 1 + i] + (1.0 - a_f) * acc_prev
            cs[5 * n + 1 + i] = acc_prev
        internals[2 * n + i] = acc_prev
        if Kd == 0.0:
            w1[i] = 0.0
            internals[i] = 0.0
        else:
            s = Kp * e + Ki * cs[i] + Kd * ed
            ups = cs[n + i]
            tau_i = Mb * (rdd[i] + (Kp * ed + Ki * e + s / mu + ups * np.tanh(s / beta)) / Kd) \
                + ks * (cs[2 * n + i] - Mb * acc_prev)
            w1[i] = tau_i
            internals[i] = s
            cs[n + i] = delta * (ups + Kd * dd + Kd * dc) / (Mb - delta)
            cs[i] += Tc * e
        internals[n + i] = cs[n + i]
        cs[2 * n + i] = w1[i]
        cs[4 * n + i] = cs[3 * n + i]
        cs[3 * n + i] = etadot
    cs[5 * n] = steps + 1.0
    earth_to_input(kind, pn, J, w1, w2, u)


@njit(cache=True, inline="always")
def _reach_map(mode: int, kind: int, pn: np.ndarray, J: np.ndarray, tr: np.ndarray, w: np.ndarray,
               out: np.ndarray) -> None:
    """out = the body-frame force of the reaching term tau_r (see REACH_*); w: scratch."""
    n = tr.shape[0]
    if mode == REACH_R:
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += J[j, i] * tr[j]
            out[i] = acc
    elif mode == REACH_MR:
        kin_Jinv_mul_J(kind, J, tr, w)
        mass_mul(kind, pn, w, out)
    else:
        for i in range(n):
            out[i] = tr[i]


@njit(cache=True)
def fontsmc_step(
    kind: int, pn: np.ndarray, cp: np.ndarray, cs: np.ndarray, Tc: float,
    eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray, dhat: np.ndarray,
    ang: np.ndarray, u: np.ndarray, internals: np.ndarray,
    J: np.ndarray, nn: np.ndarray, w1: np.ndarray, w2: np.ndarray, w3: np.ndarray,
) -> None:
    n = eta.shape[0]
    b = 8 * n  # per-DOF gains, then the boundary layers phi_b (n)
    pq, phi, chi, mode = cp[b], cp[b + 1], cp[b + 2], int(cp[b + 3])
    nw, N, n_chunks, B = int(cp[b + 4]), int(cp[b + 5]), int(cp[b + 6]), int(cp[b + 7])
    so = b + 8  # h^-alpha per fractional term m (m < n: first term of DOF m, else second of DOF m - n)
    go = so + 2 * n  # chunks [count, m0, m1, m2, weight offset]
    wo = go + 5 * n_chunks  # reversed weights per distinct order
    k = int(cs[5 * n])
    kk = k if k < N else N - 1
    sums = 5 * n + 1
    eo = sums + 2 * n
    fo = eo + 2 * n  # full memory: far-history part of the current block's sums, term m at fo + m*B
    ho = fo + 2 * n * B  # histories, term m at ho + m*N
    blocked = nw >= N
    q0 = (kk // B) * B if blocked else 0
    rb = kk - q0  # position in the block
    for i in range(n):
        e, ed = _tracking(i, eta, nu, r, rd, ang, J)
        cs[eo + i] = e
        cs[eo + n + i] = ed
        cs[ho + i * N + kk] = sig(e, pq)
        cs[ho + (n + i) * N + kk] = sig(e, phi)
    for g in range(n_chunks):
        row = go + 5 * g
        cnt = int(cp[row])
        m0, m1, m2 = int(cp[row + 1]), int(cp[row + 2]), int(cp[row + 3])
        woff = wo + int(cp[row + 4])
        if blocked:
            if rb == 0:
                gl_far3(cs, ho + m0 * N, ho + m1 * N, ho + m2 * N, q0, cp, woff, nw, B, cs, fo + m0 * B,
                        fo + m1 * B, fo + m2 * B)
            x, y, z = gl_near3(cs, ho + m0 * N, ho + m1 * N, ho + m2 * N, q0, kk, cp, woff, nw)
            x += cs[fo + m0 * B + rb]
            y += cs[fo + m1 * B + rb]
            z += cs[fo + m2 * B + rb]
        else:
            x, y, z = gl_sum3(cs, ho + m0 * N, ho + m1 * N, ho + m2 * N, kk, cp, woff, nw)
        cs[sums + m0] = x
        if cnt > 1:
            cs[sums + m1] = y
        if cnt > 2:
            cs[sums + m2] = z
    kin_Jdot_nu_J(kind, nu, J, w3)  # J_dot nu
    for i in range(n):
        e, ed = cs[eo + i], cs[eo + n + i]
        c1, c2, m1, m2 = cp[i], cp[n + i], cp[2 * n + i], cp[3 * n + i]
        T1 = c1 * cp[so + i] * cs[sums + i]
        T2 = c2 * cp[so + n + i] * cs[sums + n + i]
        F = 0.0 if k == 0 else (T1 + T2 - cs[3 * n + i] - cs[4 * n + i]) / Tc
        cs[3 * n + i] = T1
        cs[4 * n + i] = T2
        s = ed + T1 + T2
        n1, n2, n3 = cs[i], cs[n + i], cs[2 * n + i]
        u[i] = -m2 * s - (m1 + n1 + n2 * abs(e) + n3 * abs(ed) + chi) * switch(s, cp[7 * n + i])  # tau_r
        w1[i] = rdd[i] - F - w3[i]
        internals[i] = s
        internals[n + i] = n1
        internals[2 * n + i] = n2
        internals[3 * n + i] = n3
        cs[i] = n1 + Tc * cp[4 * n + i] * abs(s)
        cs[n + i] = n2 + Tc * cp[5 * n + i] * abs(e) * abs(s)
        cs[2 * n + i] = n3 + Tc * cp[6 * n + i] * abs(ed) * abs(s)
    cs[5 * n] = k + 1.0
    _model_force(kind, pn, J, w1, w2, w3)  # w3 = M J^-1 (eta_dd_d - F - J_dot nu)
    _reach_map(mode, kind, pn, J, u, w2, w1)  # w1 = mapped tau_r
    for i in range(n):
        w2[i] = nn[i] + w3[i] - dhat[i] + w1[i]
    input_map_inv(kind, pn, w2, u)


@njit(cache=True)
def ntsmc_step(
    kind: int, pn: np.ndarray, cp: np.ndarray,
    eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray, dhat: np.ndarray,
    ang: np.ndarray, u: np.ndarray, internals: np.ndarray,
    J: np.ndarray, nn: np.ndarray, w1: np.ndarray, w2: np.ndarray, w3: np.ndarray,
) -> None:
    n = eta.shape[0]
    mode = int(cp[5 * n])
    kin_Jdot_nu_J(kind, nu, J, w3)
    for i in range(n):
        e, ed = _tracking(i, eta, nu, r, rd, ang, J)
        beta, gam, kn, k2 = cp[i], cp[n + i], cp[2 * n + i], cp[3 * n + i]
        s = e + sig(ed, gam) / beta
        internals[i] = s
        u[i] = -kn * switch(s, cp[4 * n + i]) - k2 * s
        w1[i] = rdd[i] - beta / gam * sig(ed, 2.0 - gam) - w3[i]
    _model_force(kind, pn, J, w1, w2, w3)
    _reach_map(mode, kind, pn, J, u, w2, w1)
    for i in range(n):
        w2[i] = nn[i] + w3[i] - dhat[i] + w1[i]
    input_map_inv(kind, pn, w2, u)


@njit(cache=True)
def backstepping_step(
    kind: int, pn: np.ndarray, cp: np.ndarray, cs: np.ndarray,
    eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray, dhat: np.ndarray,
    ang: np.ndarray, u: np.ndarray, internals: np.ndarray,
    J: np.ndarray, Jd: np.ndarray, w1: np.ndarray, w2: np.ndarray, w3: np.ndarray,
) -> None:
    """Jd: n x n scratch; cs: scratch of 3n (nu_r, z1, g). Allocation-free: an allocating kernel
    reachable from the loop made every run about 30 % slower (measured)."""
    n = eta.shape[0]
    for i in range(n):
        e, ed = _tracking(i, eta, nu, r, rd, ang, J)
        K1 = cp[i]
        cs[n + i] = e  # z1
        w1[i] = rd[i] - K1 * e  # alpha1
        w2[i] = rdd[i] - K1 * ed  # alpha1_dot
    nur = cs[0:n]
    kin_Jinv_mul_J(kind, J, w1, nur)  # nu_r = J^-1 alpha1
    kin_Jdot(kind, eta, nu, Jd)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += Jd[i, j] * nur[j]
        w2[i] -= acc  # alpha1_dot - J_dot nu_r
    _model_force(kind, pn, J, w2, w1, w3)  # M nu_r_dot, nu_r_dot = J^-1 (alpha1_dot - J_dot nu_r)
    cd_mul(kind, pn, nu, nur, w1)  # (C(nu) + D(nu)) nu_r
    g = cs[2 * n:3 * n]
    restoring(kind, pn, eta, g)
    for i in range(n):
        acc = w3[i] + w1[i] + g[i] - dhat[i]
        for j in range(n):
            acc -= J[j, i] * cs[n + j]
        z2 = nu[i] - nur[i]
        internals[i] = z2
        w2[i] = acc - cp[n + i] * z2
    input_map_inv(kind, pn, w2, u)


@njit(cache=True)
def controller_step(
    ck: int, kind: int, pn: np.ndarray, cp: np.ndarray, cs: np.ndarray, t: float, Tc: float,
    eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray,
    dhat: np.ndarray, ang: np.ndarray, u_lo: np.ndarray, u_hi: np.ndarray,
    u: np.ndarray, internals: np.ndarray,
    J: np.ndarray, nn: np.ndarray, w1: np.ndarray, w2: np.ndarray, w3: np.ndarray,
) -> None:
    """Dispatch one control update; see the module docstring for the interface.

    ``J`` and ``nn`` hold J(eta) and n(eta, nu) (read only); ``w1..w3`` (n) are scratch."""
    if ck == CTRL_PID:
        pid_step(kind, pn, cp, cs, Tc, eta, nu, r, rd, ang, u_lo, u_hi, u, internals, J, w1, w2, w3)
    elif ck == CTRL_SMC:
        smc_step(kind, pn, cp, cs, eta, nu, r, rd, rdd, dhat, ang, u, internals, J, nn, w1, w2, w3)
    elif ck == CTRL_COMPLEMENTARY:
        complementary_step(kind, pn, cp, cs, Tc, eta, nu, r, rd, rdd, dhat, ang, u, internals, J, nn, w1, w2, w3)
    elif ck == CTRL_SMC_TDE:
        smc_tde_step(kind, pn, cp, cs, Tc, eta, nu, r, rd, rdd, ang, u, internals, J, w1, w2)
    elif ck == CTRL_OPEN:
        m = cp.shape[0] // 7
        dist_eval(t, cp[: m * 7].reshape((m, 7)), np.zeros(0), np.zeros((0, u.shape[0])), u)
    else:
        for i in range(u.shape[0]):
            u[i] = 0.0


@njit(cache=True)
def controller_step_ext(
    ck: int, kind: int, pn: np.ndarray, cp: np.ndarray, cs: np.ndarray, t: float, Tc: float,
    eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray,
    dhat: np.ndarray, ang: np.ndarray, u_lo: np.ndarray, u_hi: np.ndarray,
    u: np.ndarray, internals: np.ndarray,
    J: np.ndarray, nn: np.ndarray, w1: np.ndarray, w2: np.ndarray, w3: np.ndarray, Ws: np.ndarray,
) -> None:
    """The controllers of kind >= CTRL_FONTSMC (Tan et al. 2025), same interface as
    :func:`controller_step` plus ``Ws``, an n x n scratch matrix. A second entry point so that the
    two dispatchers compile in parallel in a cold start (see :mod:`marinesmc._warm`)."""
    if ck == CTRL_FONTSMC:
        fontsmc_step(kind, pn, cp, cs, Tc, eta, nu, r, rd, rdd, dhat, ang, u, internals, J, nn, w1, w2, w3)
    elif ck == CTRL_NTSMC:
        ntsmc_step(kind, pn, cp, eta, nu, r, rd, rdd, dhat, ang, u, internals, J, nn, w1, w2, w3)
    elif ck == CTRL_BACKSTEPPING:
        backstepping_step(kind, pn, cp, cs, eta, nu, r, rd, rdd, dhat, ang, u, internals, J, Ws, w1, w2, w3)
    else:
        for i in range(u.shape[0]):
            u[i] = 0.0


@njit(cache=True, inline="always")
def _fdo_estimate(op: np.ndarray, os: np.ndarray, kind: int, pn: np.ndarray, nu: np.ndarray,
                  dhat: np.ndarray, Mnu: np.ndarray) -> None:
    n = nu.shape[0]
    if os[n] == 0.0:  # first call: Upsilon(0) = M nu(0), so E(0) = 0 and w_hat(0) = 0
        mass_mul(kind, pn, nu, os[:n])
        os[n] = 1.0
    delta, zeta = op[4 * n], op[4 * n + 1]
    mass_mul(kind, pn, nu, Mnu)
    for i in range(n):
        E = Mnu[i] - os[i]
        dhat[i] = op[i] * E + op[n + i] * sgn(E) + op[2 * n + i] * sig(E, delta) + op[3 * n + i] * sig(E, zeta)


@njit(cache=True)
def observer_output(ok: int, op: np.ndarray, os: np.ndarray, kind: int, pn: np.ndarray,
                    eta: np.ndarray, nu: np.ndarray, dhat: np.ndarray, w1: np.ndarray) -> None:
    """Disturbance estimate (frame of nu) from the observer state and the current measurement.

    ``OBS_NDOB``: nonlinear disturbance observer (Liu et al. 2019 eq. 19-21; Chen-type, the same
    as Tan et al.'s NLDO): d_hat = p + L M nu, parameters ``L(n)``, state ``[p(n), init]``.
    ``OBS_FDO``: fixed-time disturbance observer (Zhou & Mu 2024 eq. 41-44, spec 3.3):
    E = M nu - Upsilon, w_hat = Z1 E + Z2 sgn(E) + Z3 sig^delta(E) + Z4 sig^zeta(E).
    Parameters ``[Z1, Z2, Z3, Z4](n) + [delta, zeta, include_g]``; state ``[Upsilon(n), init]``.
    """
    if ok == OBS_FDO:
        _fdo_estimate(op, os, kind, pn, nu, dhat, w1)
    elif ok == OBS_NDOB:
        n = nu.shape[0]
        mass_mul(kind, pn, nu, w1)
        if os[n] == 0.0:  # p(0) = -L M nu(0): d_hat(0) = 0
            for i in range(n):
                os[i] = -op[i] * w1[i]
            os[n] = 1.0
        for i in range(n):
            dhat[i] = os[i] + op[i] * w1[i]
    else:
        for i in range(dhat.shape[0]):
            dhat[i] = 0.0


@njit(cache=True)
def observer_update(ok: int, op: np.ndarray, os: np.ndarray, kind: int, pn: np.ndarray, Tc: float,
                    eta: np.ndarray, nu: np.ndarray, u: np.ndarray, dhat: np.ndarray, nn: np.ndarray,
                    tau: np.ndarray, g: np.ndarray) -> None:
    """Advance the observer state by one control period (explicit Euler) with the input u sent.

    ``nn`` = n(eta, nu) of the nominal model (read only).
    ``OBS_FDO``: Upsilon_dot = B_u u - n(eta, nu) + w_hat, with n = C nu + D nu + g; the flag
    include_g = 0 drops g (the literal printed form, spec A-6).
    """
    if ok == OBS_FDO:
        n = nu.shape[0]
        input_map(kind, pn, u, tau)
        if op[4 * n + 2] == 0.0:
            restoring(kind, pn, eta, g)
        else:
            for i in range(n):
                g[i] = 0.0
        for i in range(n):
            os[i] += Tc * (tau[i] - (nn[i] - g[i]) + dhat[i])
    elif ok == OBS_NDOB:
        # p_dot = -L p - L (B_u u - n + L M nu)  =>  d_hat_dot = L (d - d_hat)
        n = nu.shape[0]
        input_map(kind, pn, u, tau)
        mass_mul(kind, pn, nu, g)
        for i in range(n):
            L = op[i]
            os[i] += Tc * (-L * os[i] - L * (tau[i] - nn[i] + L * g[i]))
