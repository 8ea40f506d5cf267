"""Compiled controllers and observers, dispatched on integer kinds.

Interface shared by every controller kernel: given the measured pose ``eta`` and velocity
``nu`` (delayed and noisy, as the controller sees them), the reference ``r, rd, rdd`` (earth
frame), the disturbance estimate ``dhat`` (frame of ``nu``; zero without observer) and the
controller's nominal vehicle parameters ``pn``, write the plant input ``u`` and the
controller's internals. ``cs`` is the controller's persistent state (float64 array).

Controller kinds
----------------
``CTRL_NONE`` : u = 0 (open loop).
``CTRL_OPEN`` : scheduled input u(t) = sum of constant and cosine terms per input channel,
               evaluated at the control instants (so the plant sees it zero-order held).
               Parameters: the term rows of :mod:`marinesmc.disturbance`, flattened (m x 7).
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
from ..vehicles.kernels import input_map_inv, kin_J

CTRL_NONE = 0
CTRL_PID = 1
CTRL_OPEN = 2

OBS_NONE = 0


@njit(cache=True)
def pid_step(
    kind: int, pn: np.ndarray, cp: np.ndarray, cs: np.ndarray, Tc: float,
    eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray,
    ang: np.ndarray, u_lo: np.ndarray, u_hi: np.ndarray,
    u: np.ndarray, internals: np.ndarray, J: np.ndarray, e: np.ndarray, ed: np.ndarray,
    w1: np.ndarray,
) -> None:
    n = eta.shape[0]
    kin_J(kind, eta, J)
    for i in range(n):
        ei = r[i] - eta[i]
        if ang[i] != 0:
            ei = wrap_pi(ei)
        e[i] = ei
        s = 0.0
        for j in range(n):
            s += J[i, j] * nu[j]
        ed[i] = rd[i] - s
    # earth-frame generalised force
    for i in range(n):
        ed[i] = cp[i] * e[i] + cp[n + i] * cs[i] + cp[2 * n + i] * ed[i]
    # body frame: J^T tau_eta
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += J[j, i] * ed[j]
        w1[i] = s
    input_map_inv(kind, pn, w1, u)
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
def controller_step(
    ck: int, kind: int, pn: np.ndarray, cp: np.ndarray, cs: np.ndarray, t: float, Tc: float,
    eta: np.ndarray, nu: np.ndarray, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray,
    dhat: np.ndarray, ang: np.ndarray, u_lo: np.ndarray, u_hi: np.ndarray,
    u: np.ndarray, internals: np.ndarray,
    J: np.ndarray, Jd: np.ndarray, w1: np.ndarray, w2: np.ndarray, w3: np.ndarray,
) -> None:
    """Dispatch one control update; see the module docstring for the interface."""
    if ck == CTRL_PID:
        pid_step(kind, pn, cp, cs, Tc, eta, nu, r, rd, ang, u_lo, u_hi, u, internals, J, w1, w2, w3)
    elif ck == CTRL_OPEN:
        m = cp.shape[0] // 7
        dist_eval(t, cp[: m * 7].reshape((m, 7)), np.zeros(0), np.zeros((0, u.shape[0])), u)
    else:
        for i in range(u.shape[0]):
            u[i] = 0.0


@njit(cache=True)
def observer_output(ok: int, op: np.ndarray, os: np.ndarray, kind: int, pn: np.ndarray,
                    eta: np.ndarray, nu: np.ndarray, dhat: np.ndarray) -> None:
    """Disturbance estimate from the observer state and the current measurement."""
    for i in range(dhat.shape[0]):
        dhat[i] = 0.0


@njit(cache=True)
def observer_update(ok: int, op: np.ndarray, os: np.ndarray, kind: int, pn: np.ndarray, Tc: float,
                    eta: np.ndarray, nu: np.ndarray, u: np.ndarray, dhat: np.ndarray) -> None:
    """Advance the observer state by one control period with the input u that was sent."""
    return
