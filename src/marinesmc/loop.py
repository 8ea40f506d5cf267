"""The compiled closed loop.

A digital controller meets a continuous plant: at every control instant t_k = k*Tc the loop

1. logs the true state (every ``log_every``-th instant),
2. measures eta, nu (plus seeded noise), passes them through per-signal delay lines,
3. evaluates the reference, asks the observer for its estimate, runs the controller,
4. saturates the input per channel, passes it through the actuation delay line and the
   optional first-order actuator lag (exact exponential update per plant step),
5. updates the observer with the input that was sent,
6. integrates the plant with fixed-step RK4 over ``n_sub`` plant steps (dt = Tc/n_sub) with the
   input held (zero-order hold); the disturbance is evaluated at every RK4 stage.

All state lives in arrays passed in, so a run can be split into chunks (progress bars) and a
user can drive the loop by hand. Nothing is allocated per step and the cost is linear in steps.

Status codes written to ``status[0]``: 0 ok, 1 non-finite state, 2 divergence (|x_i| above
``max_abs_state``), 3 singular attitude (theta reached or crossed +-pi/2), 4 non-finite control input.
On failure ``status[1]`` is the control step, ``fail[0]`` the time of the last good state and
``fail[1:]`` that state.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .controllers.kernels import controller_step, observer_output, observer_update
from .disturbance import FRAME_EARTH, dist_eval
from .reference import ref_eval
from .vehicles.kernels import attitude_ok, kin_J, plant_deriv

OK = 0
FAIL_NONFINITE = 1
FAIL_DIVERGED = 2
FAIL_SINGULAR = 3
FAIL_CONTROL = 4

FAIL_REASONS = {
    FAIL_NONFINITE: "state became non-finite (NaN or inf)",
    FAIL_DIVERGED: "state diverged (|x| above timing.max_abs_state)",
    FAIL_SINGULAR: "attitude reached the Euler-angle singularity (theta = +-pi/2)",
    FAIL_CONTROL: "control input became non-finite",
}


def log_layout(n: int, n_u: int, n_int: int) -> dict[str, tuple[int, int]]:
    """Column ranges of the log array: name -> (start, stop)."""
    names = [("t", 1), ("eta", n), ("nu", n), ("eta_ref", n), ("eta_meas", n), ("nu_meas", n),
             ("tau_cmd", n_u), ("tau_applied", n_u), ("disturbance", n), ("disturbance_estimate", n),
             ("internals", n_int)]
    out = {}
    c = 0
    for name, w in names:
        out[name] = (c, c + w)
        c += w
    return out


@njit(cache=True)
def _env_force(t, kind, x, n, d_frame, d_terms, d_tab_t, d_tab_y, J, tmp, d):
    dist_eval(t, d_terms, d_tab_t, d_tab_y, tmp)
    if d_frame == FRAME_EARTH:
        kin_J(kind, x[:n], J)
        for i in range(n):
            s = 0.0
            for j in range(n):
                s += J[j, i] * tmp[j]
            d[i] = s
    else:
        for i in range(n):
            d[i] = tmp[i]


@njit(cache=True)
def run_loop(
    k_start: int, k_stop: int, n_steps: int,
    dt: float, n_sub: int,
    kind: int, p_plant: np.ndarray, p_nom: np.ndarray, x: np.ndarray,
    ref_terms: np.ndarray, ref_tab_t: np.ndarray, ref_tab_c: np.ndarray, ref_tab_mask: np.ndarray,
    heading: int, ix: int, iy: int, ipsi: int,
    d_frame: int, d_terms: np.ndarray, d_tab_t: np.ndarray, d_tab_y: np.ndarray,
    ang: np.ndarray,
    buf_eta: np.ndarray, buf_nu: np.ndarray, noise_eta: np.ndarray, noise_nu: np.ndarray,
    u_lo: np.ndarray, u_hi: np.ndarray, buf_u: np.ndarray, lag_a: float, u_lag: np.ndarray,
    ck: int, cp: np.ndarray, cs: np.ndarray,
    ok: int, op: np.ndarray, os: np.ndarray,
    log_every: int, log: np.ndarray, n_int: int,
    max_abs_state: float,
    status: np.ndarray, fail: np.ndarray,
) -> None:
    """Run control steps k_start .. k_stop-1 (k = n_steps logs the final state only)."""
    n = x.shape[0] // 2
    nx = 2 * n
    n_u = u_lo.shape[0]
    Tc = dt * n_sub
    # scratch
    J = np.zeros((n, n))
    Jd = np.zeros((n, n))
    w1 = np.zeros(n)
    w2 = np.zeros(n)
    w3 = np.zeros(n)
    tmp = np.zeros(n)
    d = np.zeros(n)
    r = np.zeros(n)
    rd = np.zeros(n)
    rdd = np.zeros(n)
    eta_m = np.zeros(n)
    nu_m = np.zeros(n)
    dhat = np.zeros(n)
    u_cmd = np.zeros(n_u)
    u_sat = np.zeros(n_u)
    u_app = np.zeros(n_u)
    u_tgt = np.zeros(n_u)
    internals = np.zeros(max(n_int, 1))
    k1 = np.zeros(nx)
    k2 = np.zeros(nx)
    k3 = np.zeros(nx)
    k4 = np.zeros(nx)
    xt = np.zeros(nx)
    D_eta = buf_eta.shape[0]
    D_nu = buf_nu.shape[0]
    D_u = buf_u.shape[0]
    has_noise_eta = noise_eta.shape[0] > 0
    has_noise_nu = noise_nu.shape[0] > 0

    for k in range(k_start, k_stop):
        t = k * Tc
        # ---- measurement with delay lines (ring buffers prefilled with the first sample)
        for i in range(n):
            eta_m[i] = x[i]
            nu_m[i] = x[n + i]
            if has_noise_eta:
                eta_m[i] += noise_eta[k, i]
            if has_noise_nu:
                nu_m[i] += noise_nu[k, i]
        if k == 0:
            for j in range(D_eta):
                buf_eta[j, :] = eta_m
            for j in range(D_nu):
                buf_nu[j, :] = nu_m
        buf_eta[k % D_eta, :] = eta_m
        buf_nu[k % D_nu, :] = nu_m
        eta_m[:] = buf_eta[(k + 1) % D_eta, :]
        nu_m[:] = buf_nu[(k + 1) % D_nu, :]
        # ---- reference, observer, controller
        ref_eval(t, ref_terms, ref_tab_t, ref_tab_c, ref_tab_mask, heading, ix, iy, ipsi, r, rd, rdd)
        observer_output(ok, op, os, kind, p_nom, eta_m, nu_m, dhat)
        controller_step(ck, kind, p_nom, cp, cs, t, Tc, eta_m, nu_m, r, rd, rdd, dhat, ang, u_lo, u_hi,
                        u_cmd, internals, J, Jd, w1, w2, w3)
        bad_u = False
        for i in range(n_u):
            if not math.isfinite(u_cmd[i]):
                bad_u = True
            v = u_cmd[i]
            if v > u_hi[i]:
                v = u_hi[i]
            elif v < u_lo[i]:
                v = u_lo[i]
            u_sat[i] = v
        if bad_u:
            status[0] = 4
            status[1] = k
            fail[0] = t
            fail[1:1 + nx] = x
            return
        if k == 0:
            for j in range(D_u):
                buf_u[j, :] = 0.0
        buf_u[k % D_u, :] = u_sat
        u_app[:] = buf_u[(k + 1) % D_u, :]
        if lag_a > 0.0:  # first-order actuator lag: the plant sees the lag state
            u_tgt[:] = u_app
            u_app[:] = u_lag
        observer_update(ok, op, os, kind, p_nom, Tc, eta_m, nu_m, u_sat, dhat)
        # ---- log
        if k % log_every == 0:
            row = k // log_every
            _env_force(t, kind, x, n, d_frame, d_terms, d_tab_t, d_tab_y, J, tmp, d)
            c = 0
            log[row, c] = t
            c += 1
            for i in range(nx):
                log[row, c + i] = x[i]
            c += nx
            for i in range(n):
                log[row, c + i] = r[i]
                log[row, c + n + i] = eta_m[i]
                log[row, c + 2 * n + i] = nu_m[i]
            c += 3 * n
            for i in range(n_u):
                log[row, c + i] = u_cmd[i]
                log[row, c + n_u + i] = u_app[i]
            c += 2 * n_u
            for i in range(n):
                log[row, c + i] = d[i]
                log[row, c + n + i] = dhat[i]
            c += 2 * n
            for i in range(n_int):
                log[row, c + i] = internals[i]
            status[2] = row + 1
        if k >= n_steps:
            break
        # ---- plant: n_sub RK4 steps with the input held
        for sub in range(n_sub):
            ts = t + sub * dt
            if lag_a > 0.0:
                for i in range(n_u):
                    u_lag[i] = u_tgt[i] + (u_lag[i] - u_tgt[i]) * lag_a
                    u_app[i] = u_lag[i]
            _env_force(ts, kind, x, n, d_frame, d_terms, d_tab_t, d_tab_y, J, tmp, d)
            plant_deriv(kind, p_plant, x, u_app, d, k1, J, w1, w2)
            for i in range(nx):
                xt[i] = x[i] + 0.5 * dt * k1[i]
            _env_force(ts + 0.5 * dt, kind, xt, n, d_frame, d_terms, d_tab_t, d_tab_y, J, tmp, d)
            plant_deriv(kind, p_plant, xt, u_app, d, k2, J, w1, w2)
            for i in range(nx):
                xt[i] = x[i] + 0.5 * dt * k2[i]
            _env_force(ts + 0.5 * dt, kind, xt, n, d_frame, d_terms, d_tab_t, d_tab_y, J, tmp, d)
            plant_deriv(kind, p_plant, xt, u_app, d, k3, J, w1, w2)
            for i in range(nx):
                xt[i] = x[i] + dt * k3[i]
            _env_force(ts + dt, kind, xt, n, d_frame, d_terms, d_tab_t, d_tab_y, J, tmp, d)
            plant_deriv(kind, p_plant, xt, u_app, d, k4, J, w1, w2)
            code = 0
            for i in range(nx):
                xn = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                if not math.isfinite(xn):
                    code = 1
                elif abs(xn) > max_abs_state:
                    code = 2
                xt[i] = xn
            if code == 0 and not attitude_ok(kind, x[:n], xt[:n]):
                code = 3
            if code != 0:
                status[0] = code
                status[1] = k
                fail[0] = ts
                fail[1:1 + nx] = x
                return
            x[:] = xt
