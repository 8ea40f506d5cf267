"""Helpers shared by the built-in controllers: switching functions, the fast reaching law, tracking
errors and the maps from an earth-frame force or acceleration to the plant input.

All are small numba kernels (inlined into the controller that calls them); a plugin may use them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from marinesmc.kinematics import wrap_pi
from marinesmc.vehicles.base import MX_J, input_map_inv, jinv_mul, mass_mul

#: where the reaching term tau_r of the terminal SMCs enters (Tan spec A-3)
REACH_R = 0  # tau += J^T tau_r (force units, earth axes rotated to the body; default)
REACH_MR = 1  # tau += M J^-1 tau_r (acceleration units; what the Lyapunov proof assumes)
REACH_LITERAL = 2  # tau += tau_r (eq. 23 as printed; frame-inconsistent)
REACH_MODES = {"R": REACH_R, "MR": REACH_MR, "literal": REACH_LITERAL}

#: reaching laws rho(s) of the smc controller
LAW_FAST = 0  # Zhou eq. 29/37: f(s) k sgn(s) [+ k tanh(s)]
LAW_EXPONENTIAL = 1  # eps s + k sgn(s)  (Zhou eq. 19)
LAW_CONSTANT = 2  # k sgn(s)


@njit(cache=True, inline="always", _nrt=False)
def sgn(x: float) -> float:
    """Sign with sgn(0) = 0."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@njit(cache=True, inline="always", _nrt=False)
def differs(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether the vectors ``a`` and ``b`` differ in any entry, bit for bit (a controller's feedback: the
    limited input ``u_lim`` differs from the command ``u_cmd`` exactly where the actuators limited it)."""
    for i in range(a.shape[0]):
        if a[i] != b[i]:
            return True
    return False


@njit(cache=True, inline="always", _nrt=False)
def conditional_add(x: float, dx: float, limited: bool) -> float:
    """Conditional integration (anti-windup): x + dx, but x itself while ``limited`` where dx would grow |x|
    (or x is 0)."""
    if limited and (dx * x > 0.0 or x == 0.0):
        return x
    return x + dx


@njit(cache=True, inline="always", _nrt=False)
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


@njit(cache=True, inline="always", _nrt=False)
def sig(x: float, a: float) -> float:
    """sig^a(x) = sgn(x) |x|^a."""
    if a == 2.0:
        return x * abs(x)
    if a == 1.0:
        return x
    return sgn(x) * abs(x) ** a


@njit(cache=True, inline="always", _nrt=False)
def fast_gain(s: float, s0: float, alpha: float, beta: float, mu: float) -> float:
    """f(s) of the fast reaching law (Zhou & Mu 2024 eq. 29, spec 3.1):
    f = (mu|s0| + |s|) / ((alpha + beta) mu |s0| + alpha |s|); 0 where mu|s0| + |s| = 0."""
    num = mu * abs(s0) + abs(s)
    if num == 0.0:
        return 0.0
    return num / ((alpha + beta) * mu * abs(s0) + alpha * abs(s))


@njit(cache=True, _nrt=False)
def reaching(law: int, use_tanh: bool, s: float, s0: float, k: float, alpha: float, beta: float, mu: float,
             eps: float, phi: float) -> float:
    """rho(s) such that the nominal closed loop is s_dot = -rho(s)."""
    return reaching_f(law, use_tanh, s, fast_gain(s, s0, alpha, beta, mu) if law == LAW_FAST else 0.0,
                      k, eps, phi)


@njit(cache=True, _nrt=False)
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


@njit(cache=True, _nrt=False)
def tracking(i: int, eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray, ang: np.ndarray,
              J: np.ndarray) -> tuple[float, float]:
    """(eta_i - r_i, (J nu)_i - rd_i): actual minus desired pose (angles wrapped) and its rate."""
    e = eta[i] - r[i]
    if ang[i] != 0:
        e = wrap_pi(e)
    etadot = 0.0
    for j in range(eta.shape[0]):
        etadot += J[i, j] * nu[j]
    return e, etadot - rd[i]


@njit(cache=True, _nrt=False)
def earth_to_input(MX: np.ndarray, tau_eta: np.ndarray, w: np.ndarray, u: np.ndarray) -> None:
    """u = B_u^-1 J^T tau_eta: an earth-frame generalised force as the plant input (w: scratch)."""
    n = tau_eta.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += MX[MX_J, j, i] * tau_eta[j]
        w[i] = acc
    input_map_inv(MX, w, u)


@njit(cache=True, inline="always", _nrt=False)
def model_force(MX: np.ndarray, a: np.ndarray, w: np.ndarray, out: np.ndarray) -> None:
    """out = M J^-1 a (a: an earth-frame acceleration less J_dot nu); w: scratch."""
    jinv_mul(MX, a, w)
    mass_mul(MX, w, out)


@njit(cache=True, _nrt=False)
def reach_map(mode: int, MX: np.ndarray, tr: np.ndarray, w: np.ndarray, out: np.ndarray) -> None:
    """out = the body-frame force of the reaching term tau_r (see REACH_*); w: scratch."""
    n = tr.shape[0]
    if mode == REACH_R:
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += MX[MX_J, j, i] * tr[j]
            out[i] = acc
    elif mode == REACH_MR:
        jinv_mul(MX, tr, w)
        mass_mul(MX, w, out)
    else:
        for i in range(n):
            out[i] = tr[i]
