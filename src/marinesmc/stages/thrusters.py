"""Thrusters: allocation, normalisation, saturation, PWM, inverse dead zone and thruster models.

Chain (Tugal et al. 2022, spec 1 and 3.4), applied to the body wrench tau (N, N*m) each control
step after the actuation delay:

    f = T^+ tau                        thrust demand per thruster (N), T^+ = T^T (T T^T)^-1 (with
                                       controller.dofs: the pseudo-inverse of the controlled rows)
    u = f / f_max, clipped to [-1, 1]  normalised command (saturation events are logged)
    v = 1500 + 400 u                   PWM command (us), range 1100-1900
    pwm = inverse dead zone(v)         b_r + (v - b0)/s_r (v > b0), b_l + (v - b0)/s_l (v < b0)
    thrust = thruster model(pwm)       ideal: dead band + linear to the thruster's forward / reverse
                                       maximum at 1900/1100 us; t200: von Benzon polynomial F(V),
                                       V = (pwm - 1500)/400; quadratic: T = k n|n| in the propeller
                                       speed n, commanded n = sgn(f) sqrt(|f|/k) with f clipped to the
                                       thruster's [-reverse, forward] maximum (u = f / that maximum)
    tau_delivered = T thrust           what the plant receives (logged as tau_applied)

T = [d_i; r_i x d_i] in R^{6 x m} from thruster positions r_i and unit directions d_i (body
frame, NED: x forward, y starboard, z down). A vehicle whose inputs are some of the body wrench's six
channels (a surface vessel's X, Y, N) takes those rows of T: its wrench has ``nr`` rows.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from numba import njit, types
from pydantic import Field

from marinesmc.blocks import per_dof
from marinesmc.errors import ScenarioError
from marinesmc.sections import PosFloat, Section, Unit
from marinesmc.vehicles.models import Vehicle

MODEL_IDEAL = 0
MODEL_T200 = 1
MODEL_QUADRATIC = 2
#: thrust dynamics (head entry TP_LAG): none, the T200 3rd-order lag on thrust, a first-order lag on the
#: propeller speed of the quadratic model (n_dot = (n_cmd - n) / time_constant)
LAG_NONE = 0
LAG_T200 = 1
LAG_SPEED = 2

#: BlueROV2 Heavy (von Benzon et al. 2022 via two public ports; docs/reproductions/vehicles.md c), body frame, m
BLUEROV2_HEAVY_POSITIONS = (
    (0.156, 0.111, 0.085), (0.156, -0.111, 0.085), (-0.156, 0.111, 0.085), (-0.156, -0.111, 0.085),
    (0.12, 0.218, 0.0), (0.12, -0.218, 0.0), (-0.12, 0.218, 0.0), (-0.12, -0.218, 0.0),
)
_S = 1.0 / math.sqrt(2.0)
BLUEROV2_HEAVY_DIRECTIONS = (
    (_S, -_S, 0.0), (_S, _S, 0.0), (-_S, -_S, 0.0), (-_S, _S, 0.0),
    (0.0, 0.0, -1.0), (0.0, 0.0, -1.0), (0.0, 0.0, -1.0), (0.0, 0.0, -1.0),
)

#: allocation (head entry TP_ALLOC): the clipped pseudo-inverse, or the constrained least-squares allocation
ALLOC_PINV = 0
ALLOC_CONSTRAINED = 1
ALLOCATIONS = {"pinv": ALLOC_PINV, "constrained": ALLOC_CONSTRAINED}

# packed layout: [m, f_max, model, b0, b_r, b_l, s_r, s_l, p_r, p_l, F_fwd, F_rev, lag, k, nr, k_rev, alloc,
#                 offset of the allocation block, T (nr m), T+ (m nr), F_fwd per thruster (m), F_rev per thruster (m)]
# + the lag's block (LAG_LEN values) where lag != LAG_NONE: T200 [Ad (3x3), Bd (3), C (3), D]; speed lag
#   [a = exp(-dt / time_constant), 0, ...]
# + with constrained allocation, its block: [H = T^T W T + eps I (m m), T^T W (m nr), largest thrust change per
#   control step (m; inf: none), the weights W (nr)]
TP_HEAD = 18
TP_LAG = 12
TP_K = 13
#: rows of the wrench (6 for a 6-DOF body; 3 for a surface vessel's X, Y, N)
TP_NR = 14
#: the quadratic model's thrust coefficient in reverse (N s^2/rad^2)
TP_KREV = 15
#: the six channels of a body wrench, in the order of the rows of T
WRENCH = ("X", "Y", "Z", "K", "M", "N")
LAG_LEN = 16
#: the allocation (ALLOC_PINV, ALLOC_CONSTRAINED) and the offset of its block (0: none)
TP_ALLOC = 16
TP_OA = 17
#: the allocation state that follows the lag states (3 per thruster) in a chain's state array: the thrust
#: each thruster was last allocated (N), for the rate limits of constrained allocation
XS_PER_THRUSTER = 4

#: T200 thrust lag H(s) = (6136 s + 108700)/(s^3 + 89 s^2 + 9258 s + 108700) (von Benzon eq. 19 via a
#: secondary source, docs/reproductions/vehicles.md, section c); unit DC gain
T200_LAG_NUM = (6136.0, 108700.0)
T200_LAG_DEN = (1.0, 89.0, 9258.0, 108700.0)


def lag_discretised(num=T200_LAG_NUM, den=T200_LAG_DEN, dt: float = 1e-3) -> np.ndarray:
    """Exact zero-order-hold discretisation (step dt, s) of a strictly proper 3rd-order lag
    (b1 s + b0)/(s^3 + a2 s^2 + a1 s + a0), controllable canonical form: [Ad (9), Bd (3), C (3), D]."""
    from scipy.linalg import expm

    b1, b0 = num
    _, a2, a1, a0 = den
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-a0, -a1, -a2]])
    M = np.zeros((4, 4))
    M[:3, :3] = A * dt
    M[:3, 3] = np.array([0.0, 0.0, 1.0]) * dt
    E = expm(M)
    return np.concatenate([E[:3, :3].ravel(), E[:3, 3], [b0, b1, 0.0], [0.0]])


def allocation_matrix(positions, directions) -> np.ndarray:
    """T = [d_i; r_i x d_i] (6 x m)."""
    r = np.asarray(positions, float)
    d = np.asarray(directions, float)
    if r.shape != d.shape or r.ndim != 2 or r.shape[1] != 3:
        raise ValueError("positions and directions must both be m x 3")
    norm = np.linalg.norm(d, axis=1, keepdims=True)
    for i, v in enumerate(norm[:, 0]):
        if not v > 1e-9:
            raise ValueError(f"direction {i} has zero length; give a nonzero body-frame vector")
    d = d / norm
    return np.vstack([d.T, np.cross(r, d).T])


def pack(T: np.ndarray, f_max: float, model: int, deadband=(1475.0, 1525.0), plant_deadband=(1475.0, 1525.0),
         thrust_max=(None, None), active: np.ndarray | None = None, k: float = 0.0,
         lag: tuple[int, np.ndarray] | None = None, k_reverse: float | None = None, allocation: int = ALLOC_PINV,
         weights: np.ndarray | None = None, max_step: np.ndarray | None = None) -> np.ndarray:
    """Parameters of :func:`thrusters_apply`; thrust_max = (forward, reverse) maximum thrust (N, one number
    or one per thruster; default f_max) of the ideal and quadratic models; ``k`` the quadratic model's
    thrust coefficient (N s^2/rad^2), ``k_reverse`` in reverse (default k); ``lag`` (kind, block) the thrust
    dynamics. T has one row per wrench channel of the vehicle (6, or fewer: see :data:`WRENCH`).
    ``active``: the wrench channels that are allocated (default: all six); then T+ is the pseudo-inverse
    of those rows of T, so the thrusts produce them exactly and the passive channels get what follows.
    ``allocation`` ALLOC_CONSTRAINED: :func:`allocate_constrained` with the wrench weights ``weights`` (one per
    row of T; a passive channel's is 0) and the largest change of each thruster's thrust per control step
    ``max_step`` (N; inf: none)."""
    nr, m = T.shape
    if active is None or np.all(active):
        Tp = T.T @ np.linalg.inv(T @ T.T)
    else:
        Tp = np.zeros((m, T.shape[0]))
        Tp[:, active] = np.linalg.pinv(T[active, :])
    b_l, b_r = deadband
    p_l, p_r = plant_deadband
    Ff = np.broadcast_to(np.asarray(f_max if thrust_max[0] is None else thrust_max[0], float), (m,))
    Fr = np.broadcast_to(np.asarray(f_max if thrust_max[1] is None else thrust_max[1], float), (m,))
    kind, block = lag if lag is not None else (LAG_NONE, np.zeros(0))
    alloc_block = np.zeros(0)
    if allocation == ALLOC_CONSTRAINED:
        w = np.ones(nr) if weights is None else np.asarray(weights, float)
        if active is not None:
            w = np.where(active, w, 0.0)
        TW = T.T * w  # T^T W (m x nr)
        G = TW @ T
        # a small ridge: among allocations of the same weighted wrench error, the one of least thrust
        eps = 1e-9 * max(float(np.trace(G)) / m, 1e-300)
        H = G + eps * np.eye(m)
        step = np.full(m, np.inf) if max_step is None else np.broadcast_to(np.asarray(max_step, float), (m,))
        alloc_block = np.concatenate([H.ravel(), TW.ravel(), step, w])
    o_alloc = TP_HEAD + 2 * nr * m + 2 * m + block.shape[0] if allocation == ALLOC_CONSTRAINED else 0
    head = [m, f_max, model, 1500.0, b_r, b_l, 400.0 / (1900.0 - b_r), 400.0 / (b_l - 1100.0), p_r, p_l, Ff[0], Fr[0],
            kind, k, nr, k if k_reverse is None else k_reverse, allocation, o_alloc]
    return np.concatenate([np.array(head, float), T.ravel(), Tp.ravel(), Ff, Fr, block, alloc_block])


def speed_lag(time_constant: float, dt: float) -> np.ndarray:
    """The block of the first-order propeller-speed lag, exact per plant step dt (s)."""
    out = np.zeros(LAG_LEN)
    out[0] = math.exp(-dt / time_constant)
    return out


@njit(cache=True, _nrt=False)
def inverse_dead_zone(v: float, b0: float, b_r: float, b_l: float, s_r: float, s_l: float) -> float:
    """Tao & Kokotovic inverse dead zone on a PWM command v (us)."""
    if v > b0:
        return b_r + (v - b0) / s_r
    if v < b0:
        return b_l + (v - b0) / s_l
    return b0


@njit(cache=True, _nrt=False)
def thrust_of_pwm(pwm: float, model: int, p_r: float, p_l: float, F_fwd: float, F_rev: float) -> float:
    """Thrust (N) of one thruster at a PWM input (us) (ideal and t200 models)."""
    if model == MODEL_T200:
        V = (pwm - 1500.0) / 400.0
        V2 = V * V
        return V * (8.9 + V2 * (176.0 + V2 * (-404.1 + V2 * (389.9 - 140.3 * V2))))
    if pwm > p_r:
        return F_fwd * (pwm - p_r) / (1900.0 - p_r)
    if pwm < p_l:
        return F_rev * (pwm - p_l) / (p_l - 1100.0)
    return 0.0


@njit(cache=True, _nrt=False)
def allocate_constrained(tp: np.ndarray, tau: np.ndarray, lo: np.ndarray, hi: np.ndarray, f: np.ndarray,
                         ws: np.ndarray) -> None:
    """Constrained allocation: the thrusts f (N) that minimise the weighted wrench error (T f - tau)^T W (T f -
    tau) + eps |f|^2 under lo <= f <= hi (per thruster, N), by a primal active-set method on the free thrusts
    (a Cholesky solve of at most m x m per iteration; finite for this strictly convex problem). ``f`` on entry
    is the start (clipped into the box), on return the minimiser. ``ws``: scratch of at least (m + 6) x m.
    Allocates nothing."""
    m = int(tp[0])
    nr = int(tp[TP_NR])
    oH = int(tp[TP_OA])
    oTW = oH + m * m
    L = ws
    g, c, st, fi = ws[m], ws[m + 1], ws[m + 2], ws[m + 3]
    gmax = 0.0
    for j in range(m):
        acc = 0.0
        for i in range(nr):
            acc += tp[oTW + j * nr + i] * tau[i]
        g[j] = acc
        gmax = max(gmax, abs(acc))
        v = f[j]
        st[j] = 0.0
        if v <= lo[j]:
            v = lo[j]
            st[j] = -1.0
        elif v >= hi[j]:
            v = hi[j]
            st[j] = 1.0
        f[j] = v
    tol = 1e-12 * (gmax + 1.0)
    for _ in range(8 * m + 8):
        nf = 0
        for j in range(m):
            if st[j] == 0.0:
                fi[nf] = j
                nf += 1
        # the minimiser over the free thrusts, the others held at their bounds: H_FF c = g_F - H_FB f_B
        for a in range(nf):
            ja = int(fi[a])
            r = g[ja]
            for jb in range(m):
                if st[jb] != 0.0:
                    r -= tp[oH + ja * m + jb] * f[jb]
            c[a] = r
        for a in range(nf):
            ja = int(fi[a])
            for b in range(a + 1):
                s_ = tp[oH + ja * m + int(fi[b])]
                for q in range(b):
                    s_ -= L[a, q] * L[b, q]
                if a == b:
                    L[a, a] = math.sqrt(s_) if s_ > 0.0 else 1e-300
                else:
                    L[a, b] = s_ / L[b, b]
        for a in range(nf):
            s_ = c[a]
            for q in range(a):
                s_ -= L[a, q] * c[q]
            c[a] = s_ / L[a, a]
        for a in range(nf - 1, -1, -1):
            s_ = c[a]
            for q in range(a + 1, nf):
                s_ -= L[q, a] * c[q]
            c[a] = s_ / L[a, a]
        # move towards it as far as the box lets: the first bound met joins the active set
        alpha = 1.0
        blk = -1
        side = 0.0
        for a in range(nf):
            j = int(fi[a])
            d = c[a] - f[j]
            if c[a] > hi[j] and d > 0.0:
                al = (hi[j] - f[j]) / d
                if al < alpha:
                    alpha, blk, side = al, j, 1.0
            elif c[a] < lo[j] and d < 0.0:
                al = (lo[j] - f[j]) / d
                if al < alpha:
                    alpha, blk, side = al, j, -1.0
        for a in range(nf):
            j = int(fi[a])
            f[j] = c[a] if blk < 0 else f[j] + alpha * (c[a] - f[j])
        if blk >= 0:
            f[blk] = hi[blk] if side > 0.0 else lo[blk]
            st[blk] = side
            continue
        # the minimum on this face: free the bound whose multiplier has the wrong sign by the most
        worst = tol
        wj = -1
        for j in range(m):
            if st[j] != 0.0 and hi[j] > lo[j]:
                gr = -g[j]
                for q in range(m):
                    gr += tp[oH + j * m + q] * f[q]
                viol = -gr if st[j] < 0.0 else gr
                if viol > worst:
                    worst = viol
                    wj = j
        if wj < 0:
            return
        st[wj] = 0.0


@njit(cache=True, _nrt=False)
def thrusters_apply(tp: np.ndarray, tau: np.ndarray, out: np.ndarray, u_raw: np.ndarray, f_cmd: np.ndarray,
                    pwm_out: np.ndarray, xs: np.ndarray, ws: np.ndarray) -> bool:
    """Map a body wrench through the thruster chain; out = delivered wrench (without lag), u_raw =
    unclipped normalised commands (the pseudo-inverse's demand; with constrained allocation the allocated
    command, within [-1, 1]), f_cmd = static thrust per thruster (N),
    pwm_out = the PWM command sent to each thruster (us, after the inverse dead zone); xs[3 m + j] = the
    thrust allocated to thruster j (N; with constrained allocation also the start of its rate limit), ``ws``
    scratch ((m + 6) x m). Returns True if any thruster's demand was limited (saturated, or held by its rate
    limit) so that the wrench is not met; with constrained allocation, a wrench that the other thrusters meet
    within 1e-6 (weighted, relative) is not limited."""
    m = int(tp[0])
    nr = int(tp[TP_NR])
    f_max, model = tp[1], int(tp[2])
    b0, b_r, b_l, s_r, s_l = tp[3], tp[4], tp[5], tp[6], tp[7]
    p_r, p_l = tp[8], tp[9]
    oT = TP_HEAD
    oP = TP_HEAD + nr * m
    oF = TP_HEAD + 2 * nr * m
    oX = 3 * m
    for i in range(nr):
        out[i] = 0.0
    sat = False
    # the pseudo-inverse's demand, normalised and clipped (kept in pwm_out until the PWM is known)
    for j in range(m):
        f = 0.0
        for i in range(nr):
            f += tp[oP + j * nr + i] * tau[i]
        F_fwd, F_rev = tp[oF + j], tp[oF + m + j]
        if model == MODEL_QUADRATIC:  # normalised by this thruster's maximum in the thrust's direction
            u = f / F_fwd if f >= 0.0 else f / F_rev
        else:
            u = f / f_max
        u_raw[j] = u
        if u > 1.0:
            u = 1.0
            sat = True
        elif u < -1.0:
            u = -1.0
            sat = True
        pwm_out[j] = u
    if int(tp[TP_ALLOC]) == ALLOC_CONSTRAINED:
        oA = int(tp[TP_OA])
        lo, hi, fa = ws[m + 4], ws[m + 5], f_cmd
        for j in range(m):
            F_fwd, F_rev = (tp[oF + j], tp[oF + m + j]) if model == MODEL_QUADRATIC else (f_max, f_max)
            lo[j], hi[j] = -F_rev, F_fwd
            step = tp[oA + m * m + m * nr + j]
            if step < 1e300:  # the rate limit: within step of the last allocation
                lo[j] = max(lo[j], xs[oX + j] - step)
                hi[j] = min(hi[j], xs[oX + j] + step)
            fa[j] = u_raw[j] * (F_fwd if u_raw[j] >= 0.0 else F_rev) if model == MODEL_QUADRATIC else u_raw[j] * f_max
            if fa[j] < lo[j] or fa[j] > hi[j]:
                sat = True
        if sat:
            allocate_constrained(tp, tau, lo, hi, fa, ws)
            # the allocation may meet the wrench exactly with the other thrusters: then nothing was limited
            oW = oA + m * m + m * nr + m
            err = 0.0
            ref = 0.0
            for i in range(nr):
                ti = 0.0
                for j in range(m):
                    ti += tp[oT + i * m + j] * fa[j]
                err += tp[oW + i] * (ti - tau[i]) * (ti - tau[i])
                ref += tp[oW + i] * tau[i] * tau[i]
            if err <= 1e-12 * ref:
                sat = False
            for j in range(m):
                F_fwd, F_rev = (tp[oF + j], tp[oF + m + j]) if model == MODEL_QUADRATIC else (f_max, f_max)
                u = fa[j] / F_fwd if fa[j] >= 0.0 else fa[j] / F_rev
                u = min(max(u, -1.0), 1.0)
                pwm_out[j] = u
                u_raw[j] = u  # what is commanded: the allocation (within range), not the pseudo-inverse's demand
    for j in range(m):
        u = pwm_out[j]
        F_fwd, F_rev = tp[oF + j], tp[oF + m + j]
        if model == MODEL_QUADRATIC:  # the speed command delivers the clipped thrust exactly (static)
            pwm = 1500.0 + 400.0 * u
            thrust = u * F_fwd if u >= 0.0 else u * F_rev
            pwm_out[j] = pwm
            f_cmd[j] = thrust
            xs[oX + j] = thrust
            for i in range(nr):
                out[i] += tp[oT + i * m + j] * thrust
            continue
        xs[oX + j] = u * f_max
        pwm = inverse_dead_zone(1500.0 + 400.0 * u, b0, b_r, b_l, s_r, s_l)
        pwm_out[j] = pwm
        thrust = thrust_of_pwm(pwm, model, p_r, p_l, F_fwd, F_rev)
        f_cmd[j] = thrust
        for i in range(nr):
            out[i] += tp[oT + i * m + j] * thrust
    return sat


@njit(cache=True, _nrt=False)
def deliverable(tc: np.ndarray, xs: np.ndarray, u: np.ndarray, u_lim: np.ndarray, u_dlv: np.ndarray,
                f: np.ndarray, u_raw: np.ndarray, pwm: np.ndarray, ws: np.ndarray) -> None:
    """What the controller knows its actuators make of the limited command ``u`` (plant-input units): the
    limited wrench ``u_lim`` (the allocated thrust demands T f_alloc; ``u`` itself where no thruster is
    limited) and the deliverable wrench ``u_dlv`` (the chain ``tc``, see :func:`controller_chain`: allocation,
    per-thruster limits, dead zone, thrust curve, and the thrust lag's output now from the controller's own lag
    state in ``xs``, which then moves one control period). Without a thruster chain (``tc`` empty) both are
    ``u``. ``f``, ``u_raw``, ``pwm`` (m) and ``ws`` ((m + 6) x m) are scratch. Faults are not in it: what the
    controller does not know of is a disturbance to it."""
    n_u = u.shape[0]
    if tc.shape[0] == 0:
        for i in range(n_u):
            u_lim[i] = u[i]
            u_dlv[i] = u[i]
        return
    sat = thrusters_apply(tc, u, u_dlv, u_raw, f, pwm, xs, ws)
    m = int(tc[0])
    nr = int(tc[TP_NR])
    if sat:
        for i in range(nr):
            acc = 0.0
            for j in range(m):
                acc += tc[TP_HEAD + i * m + j] * xs[3 * m + j]
            u_lim[i] = acc
    else:
        for i in range(n_u):
            u_lim[i] = u[i]
    if int(tc[TP_LAG]) != LAG_NONE:
        thruster_lag_output(tc, f, xs, u_dlv, True)


@njit(cache=True, _nrt=False)
def thruster_lag_output(tp: np.ndarray, f_cmd: np.ndarray, xs: np.ndarray, out: np.ndarray, advance: bool) -> None:
    """Delivered wrench out = T y with the lagged thrusts; with ``advance`` the lag states move one plant
    step (exact for a demand held over it). T200 lag: y_j = C x_j + D f_j, x_j <- Ad x_j + Bd f_j. Speed lag
    of the quadratic model: y_j = k n_j |n_j|, n_j <- n_cmd + (n_j - n_cmd) a with n_cmd = sgn(f) sqrt(|f|/k)
    (k the reverse coefficient where the thrust or the speed is negative)."""
    m = int(tp[0])
    nr = int(tp[TP_NR])
    oT = TP_HEAD
    oL = TP_HEAD + 2 * nr * m + 2 * m
    for i in range(nr):
        out[i] = 0.0
    if int(tp[TP_LAG]) == LAG_SPEED:
        k, k_rev, a = tp[TP_K], tp[TP_KREV], tp[oL]
        for j in range(m):
            n = xs[3 * j]
            y = (k if n >= 0.0 else k_rev) * n * abs(n)
            for i in range(nr):
                out[i] += tp[oT + i * m + j] * y
            if advance:
                f = f_cmd[j]
                n_cmd = math.sqrt(f / k) if f >= 0.0 else -math.sqrt(-f / k_rev)
                xs[3 * j] = n_cmd + (n - n_cmd) * a
        return
    for j in range(m):
        x0, x1, x2 = xs[3 * j], xs[3 * j + 1], xs[3 * j + 2]
        f = f_cmd[j]
        y = tp[oL + 12] * x0 + tp[oL + 13] * x1 + tp[oL + 14] * x2 + tp[oL + 15] * f
        for i in range(nr):
            out[i] += tp[oT + i * m + j] * y
        if advance:
            for r in range(3):
                xs[3 * j + r] = tp[oL + 3 * r] * x0 + tp[oL + 3 * r + 1] * x1 + tp[oL + 3 * r + 2] * x2 \
                    + tp[oL + 9 + r] * f


# ---- the loop's thruster stages: function pointers of these signatures (marinesmc.sim.loop.run_loop), the kernels
# above where a scenario has a thruster chain (and a thruster lag), else the no-ops below (never called)
_f8 = types.float64[::1]
#: thrusters_apply(tp, tau, out, u_raw, f_cmd, pwm_out, xs, ws) -> limited
APPLY_SIG = types.boolean(_f8, _f8, _f8, _f8, _f8, _f8, _f8, types.float64[:, ::1])
#: thruster_lag_output(tp, f_cmd, xs, out, advance)
LAG_SIG = types.void(_f8, _f8, _f8, _f8, types.boolean)


@njit(cache=True, _nrt=False)
def thrusters_none(tp, tau, out, u_raw, f_cmd, pwm_out, xs, ws):
    """No thruster chain: the loop's thruster pointer where a scenario has none (never called)."""
    return False


@njit(cache=True, _nrt=False)
def thruster_lag_none(tp, f_cmd, xs, out, advance):
    """No thruster lag: the loop's thruster-lag pointer where a scenario has none (never called)."""


@njit(cache=True, _nrt=False)
def thrust_wrench_of_pwm(tp: np.ndarray, pwm: np.ndarray, f_out: np.ndarray, out: np.ndarray) -> None:
    """The second half of the chain, from outside it: the static thrust of each thruster at the PWM pulse
    width it is given (us; f_out, N) and the wrench T f they deliver (out). The quadratic model takes
    the normalised command u = (pwm - 1500)/400, clipped to [-1, 1], as the chain sends it; the others
    a pulse width clipped to the ESC's 1100-1900 us."""
    m = int(tp[0])
    nr = int(tp[TP_NR])
    model = int(tp[2])
    p_r, p_l = tp[8], tp[9]
    oT = TP_HEAD
    oF = TP_HEAD + 2 * nr * m
    for i in range(nr):
        out[i] = 0.0
    for j in range(m):
        F_fwd, F_rev = tp[oF + j], tp[oF + m + j]
        if model == MODEL_QUADRATIC:
            u = min(max((pwm[j] - 1500.0) / 400.0, -1.0), 1.0)
            thrust = u * F_fwd if u >= 0.0 else u * F_rev
        else:
            thrust = thrust_of_pwm(min(max(pwm[j], 1100.0), 1900.0), model, p_r, p_l, F_fwd, F_rev)
        f_out[j] = thrust
        for i in range(nr):
            out[i] += tp[oT + i * m + j] * thrust


def pwm_of_commands(u: np.ndarray, spec: dict) -> np.ndarray:
    """The PWM pulse widths (us) the chain sends for normalised thruster commands ``u`` as the loop logs
    them (``thruster.u.<name>``, before clipping), from a scenario's ``actuators.thrusters`` table (plain
    data): u clipped to [-1, 1], v = 1500 + 400 u, then the inverse dead zone with the compensator's dead
    band ``deadband_us`` (the quadratic model sends v itself). The same arithmetic as
    :func:`thrusters_apply`, vectorised for I/O."""
    v = 1500.0 + 400.0 * np.clip(np.asarray(u, dtype=float), -1.0, 1.0)
    if spec.get("model") == "quadratic":
        return v
    b_l, b_r = (float(x) for x in spec.get("deadband_us", (1475.0, 1525.0)))
    s_r, s_l = 400.0 / (1900.0 - b_r), 400.0 / (b_l - 1100.0)
    return np.where(v > 1500.0, b_r + (v - 1500.0) / s_r, np.where(v < 1500.0, b_l + (v - 1500.0) / s_l, 1500.0))


# ---- the scenario's [actuators.thrusters] section
class ThrusterSpec(Section):
    """Thruster allocation chain (see :mod:`marinesmc.stages.thrusters`): ``layout`` bluerov2_heavy or
    custom ``positions``/``directions`` (body frame, m; x, y, z each, also on a surface vessel, whose
    inputs X, Y, N take those rows of the wrench); ``f_max`` normalisation thrust (N);
    ``model`` ideal (dead band + linear) or t200 (von Benzon polynomial); ``deadband_us`` the
    compensator's dead band, ``plant_deadband_us`` the thrusters' own (a mismatch option)."""

    layout: Literal["bluerov2_heavy", "custom"] = "bluerov2_heavy"
    """``"bluerov2_heavy"``: the BlueROV2 Heavy's eight thrusters (6-DOF vehicles only); ``"custom"``: the given
    ``positions`` and ``directions``."""
    positions: Annotated[list[list[float]] | None, Unit("m")] = None
    """Custom layout: each thruster's position [x, y, z] in the body frame (x forward, y starboard, z down)."""
    directions: Annotated[list[list[float]] | None, Unit("1")] = None
    """Custom layout: each thruster's thrust direction [x, y, z] in the body frame (any nonzero length; normalised)."""
    f_max: Annotated[PosFloat, Unit("N")] = 40.0
    """Thrust that normalises each demand, u = f / f_max clipped to [-1, 1] (the quadratic model: by
    ``forward_max`` / ``reverse_max``); the default of both maxima."""
    model: Literal["ideal", "t200", "quadratic"] = "ideal"
    """Thrust curve: ``"ideal"`` dead band + linear, ``"t200"`` the von Benzon polynomial, ``"quadratic"`` T = k n|n|
    in the propeller speed n (rad/s; needs ``k_thrust``)."""
    forward_max: Annotated[PosFloat | list[PosFloat] | None, Unit("N")] = None
    """Largest forward thrust of the ideal and quadratic models (one number or one per thruster); default ``f_max``."""
    reverse_max: Annotated[PosFloat | list[PosFloat] | None, Unit("N")] = None
    """Largest reverse thrust (positive) of the ideal and quadratic models (one number or one per thruster);
    default ``f_max``."""
    k_thrust: Annotated[PosFloat | None, Unit("N*s^2/rad^2")] = None
    """Thrust coefficient k of the quadratic model, T = k n|n| with n the propeller speed; required there."""
    k_thrust_reverse: Annotated[PosFloat | None, Unit("N*s^2/rad^2")] = None
    """Thrust coefficient of the quadratic model in reverse (n < 0); default ``k_thrust``."""
    deadband_us: Annotated[list[float], Field(min_length=2, max_length=2), Unit("us")] = [1475.0, 1525.0]
    """[low, high] PWM pulse widths of the dead band that the controller's inverse dead zone compensates."""
    plant_deadband_us: Annotated[list[float], Field(min_length=2, max_length=2), Unit("us")] = [1475.0, 1525.0]
    """[low, high] PWM pulse widths of the thrusters' own dead band (differs from ``deadband_us`` for a mismatch)."""
    lag: Literal["none", "t200", "first_order"] = "none"
    """Thrust dynamics per thruster: ``"none"``; ``"t200"`` the 3rd-order T200 lag (von Benzon eq. 19);
    ``"first_order"`` (quadratic model) a first-order lag of the propeller speed with ``time_constant``."""
    time_constant: Annotated[PosFloat | None, Unit("s")] = None
    """Time constant of the propeller-speed lag, with ``lag = "first_order"`` only."""

# ---- compile: section + vehicle -> arrays
def build_thrusters(spec: ThrusterSpec, veh: Vehicle, dt: float, active: np.ndarray | None = None,
                    names: list[str] | None = None, Tc: float | None = None, allocation: str = "pinv",
                    weights: dict[str, float] | list[float] | None = None,
                    rate: dict[str, float] | float | None = None) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Compile the ``[actuators.thrusters]`` section for a vehicle with body-wrench inputs: the packed thruster
    chain (:func:`pack`) of the plant, the controller's model of it (:func:`controller_chain`) and the thruster
    names T1, T2, ...; ``dt`` the plant step (s), ``Tc`` the control period (s, default dt), ``active`` the
    controlled input channels, ``names`` the DOF names the controller sees (for errors). ``allocation``
    ("pinv" or "constrained", the scenario's ``actuators.allocation``), ``weights`` (per wrench channel, the
    scenario's ``actuators.allocation_weights``) and ``rate`` (N/s per thruster, ``actuators.thrust_rate_limit``)
    choose the allocation."""
    inputs = veh.info.inputs
    if not (veh.structure.body_frame and inputs and all(c in WRENCH for c in inputs)
            and len(set(inputs)) == len(inputs)):
        raise ScenarioError("actuators.thrusters", f"thruster allocation needs a vehicle whose inputs are body-wrench "
                            f"channels ({', '.join(WRENCH)}); {veh.model} has {', '.join(inputs)}")
    if spec.layout == "bluerov2_heavy":
        if len(inputs) != 6:
            raise ScenarioError("actuators.thrusters.layout", f"bluerov2_heavy is a 6-DOF layout; {veh.model} takes "
                                f"{', '.join(inputs)}: give layout = custom with positions and directions")
        pos, dirs = BLUEROV2_HEAVY_POSITIONS, BLUEROV2_HEAVY_DIRECTIONS
    else:
        if not spec.positions or not spec.directions:
            raise ScenarioError("actuators.thrusters.positions", "a custom layout needs positions and directions")
        pos, dirs = spec.positions, spec.directions
    try:
        T = allocation_matrix(pos, dirs)[[WRENCH.index(c) for c in inputs]]
    except ValueError as exc:
        fld = "directions" if "direction" in str(exc) else "positions"
        raise ScenarioError(f"actuators.thrusters.{fld}", str(exc)) from None
    nr = T.shape[0]
    act = np.ones(nr, dtype=bool) if active is None else active
    rank = np.linalg.matrix_rank(T[act])
    if rank < int(np.sum(act)):
        dof = names or veh.info.dof
        # a DOF is not independently controllable where dropping it leaves the rank unchanged
        weak = [dof[i] for i in np.flatnonzero(act)
                if np.linalg.matrix_rank(T[act & (np.arange(nr) != i)]) == rank]
        asked = "every DOF" if active is None else "controller.dofs"
        raise ScenarioError("actuators.thrusters", f"the layout cannot act on {', '.join(weak)} independently "
                            f"(allocation rank {rank} < {int(np.sum(act))} for {asked}); set controller.dofs to the "
                            f"DOFs it controls")
    for fld in ("deadband_us", "plant_deadband_us"):
        lo, hi = getattr(spec, fld)
        if not 1100 < lo <= 1500 <= hi < 1900:
            raise ScenarioError(f"actuators.thrusters.{fld}", "needs 1100 < low <= 1500 <= high < 1900 (us)")
    model = {"ideal": MODEL_IDEAL, "t200": MODEL_T200, "quadratic": MODEL_QUADRATIC}[spec.model]
    m = T.shape[1]
    maxima = []
    for fld in ("forward_max", "reverse_max"):
        v = getattr(spec, fld)
        if isinstance(v, list) and len(v) != m:
            raise ScenarioError(f"actuators.thrusters.{fld}", f"needs one value per thruster ({m}), got {len(v)}")
        if v is not None and spec.model == "t200":
            raise ScenarioError(f"actuators.thrusters.{fld}", "the t200 model has its own thrust curve; allowed "
                                "with model = ideal or quadratic")
        maxima.append(v)
    if spec.model == "quadratic" and spec.k_thrust is None:
        raise ScenarioError("actuators.thrusters.k_thrust", "model = quadratic needs the thrust coefficient k "
                            "(N s^2/rad^2): T = k n|n|")
    for fld in ("k_thrust", "k_thrust_reverse"):
        if spec.model != "quadratic" and getattr(spec, fld) is not None:
            raise ScenarioError(f"actuators.thrusters.{fld}", "only with model = quadratic")
    if spec.lag == "first_order":
        if spec.model != "quadratic" or spec.time_constant is None:
            raise ScenarioError("actuators.thrusters.lag", "first_order lags the propeller speed: it needs model "
                                "= quadratic and time_constant (s)")
    if spec.time_constant is not None and spec.lag != "first_order":
        raise ScenarioError("actuators.thrusters.time_constant", "only with lag = first_order")
    thr_names = [f"T{i + 1}" for i in range(m)]
    Tc = dt if Tc is None else Tc
    alloc = ALLOCATIONS[allocation]
    w = None
    step = None
    if alloc == ALLOC_CONSTRAINED and spec.model != "quadratic" and any(v is not None for v in maxima):
        raise ScenarioError("actuators.allocation", "constrained allocation bounds each thrust by f_max: with "
                            "forward_max / reverse_max allowed only for model = quadratic")
    if alloc == ALLOC_CONSTRAINED:
        w = per_dof(weights if weights is not None else {}, inputs, "actuators.allocation_weights", default=1.0,
                    keys="input", scalar=True)
        if np.any(w < 0) or not np.any(w[act] > 0):
            raise ScenarioError("actuators.allocation_weights", "needs weights >= 0, at least one of a controlled "
                                "channel > 0")
        r = rate if rate is not None else {}
        step = Tc * per_dof(r, thr_names, "actuators.thrust_rate_limit", default=np.inf, keys="thruster",
                            scalar=True, listed=False)
        if np.any(step <= 0):
            raise ScenarioError("actuators.thrust_rate_limit", "needs rates > 0 (N/s)")
    else:
        for fld, v in (("allocation_weights", weights), ("thrust_rate_limit", rate)):
            if v:
                raise ScenarioError(f"actuators.{fld}", "only with actuators.allocation = \"constrained\"")

    def packed(plant_band: tuple[float, float], lag_dt: float) -> np.ndarray:
        lag = None
        if spec.lag == "t200":
            lag = (LAG_T200, lag_discretised(dt=lag_dt))
        elif spec.lag == "first_order":
            lag = (LAG_SPEED, speed_lag(spec.time_constant, lag_dt))
        return pack(T, spec.f_max, model, tuple(spec.deadband_us), plant_band, thrust_max=tuple(maxima),
                    active=active, k=spec.k_thrust or 0.0, lag=lag, k_reverse=spec.k_thrust_reverse,
                    allocation=alloc, weights=w, max_step=step)

    tp = packed(tuple(spec.plant_deadband_us), dt)
    # the controller's model: the dead band it compensates is the thrusters' own, its lag steps one period
    return tp, packed(tuple(spec.deadband_us), Tc), thr_names
