"""Artificial potential field (Khatib 1986) acting on the reference, with static and moving obstacles.

The reference point of a vessel, p_ref = p_d + delta (earth frame, m), is repelled by every
obstacle j whose clearance rho_j = ||p_ref - p_j(t)|| - r_j is below the influence distance rho0:

    Delta = sum_j k_rep (1/rho_j - 1/rho0) rho_j^-2 (p_ref - p_j)/||p_ref - p_j||,  ||Delta|| <= max_offset,

(rho_j is floored at rho_min so the push stays finite) and the offset follows it through a
critically damped second-order filter (omega, zeta):

    delta'' = omega^2 (Delta - delta) - 2 zeta omega delta'.

The filter is the attractive potential: it pulls the reference back onto the nominal path once
the obstacle is passed. The controller gets p_d + delta, p_d' + delta', p_d'' + delta'' (so
position, velocity and acceleration are consistent) and, with a tangent heading, the heading of
the filtered velocity. Because Delta is evaluated at the (filtered) reference point rather than
at the nominal one, the reference cannot jump through an obstacle that crosses the path.

Obstacles are rows ``[x0, y0, vx, vy, radius, t0]``: position (x0 + vx (t - t0), y0 + vy (t - t0)).
Other vessels of a fleet are rows that the fleet driver refreshes from their state.
A circulation term kappa adds the push rotated by 90 degrees towards the side the reference is
already moving to (relative to the obstacle), so that a reference whose nominal point passes
behind an obstacle is led around it instead of being pulled through it by the filter (kappa = 0:
the plain Khatib field; measured: with kappa = 0 both S3 boat encounters end in a collision).

Parameters ``[rho0, k_rep, max_offset, omega, zeta, rho_min, kappa]``; state
``[delta_x, delta_y, delta_x', delta_y', psi_rate_prev, active_prev]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

AS_LEN = 6
OBSTACLE_COLS = 6


@njit(cache=True, _nrt=False)
def apf_push(t: float, px: float, py: float, vx: float, vy: float, ap: np.ndarray, obs: np.ndarray
             ) -> tuple[float, float]:
    """The clipped repulsive offset Delta (m) at the point (px, py), moving at (vx, vy), at time t."""
    rho0, k_rep, dmax, rho_min, kappa = ap[0], ap[1], ap[2], ap[5], ap[6]
    fx = 0.0
    fy = 0.0
    for j in range(obs.shape[0]):
        ox = obs[j, 0] + obs[j, 2] * (t - obs[j, 5])
        oy = obs[j, 1] + obs[j, 3] * (t - obs[j, 5])
        dx = px - ox
        dy = py - oy
        dist = math.sqrt(dx * dx + dy * dy)
        rho = dist - obs[j, 4]
        if rho < rho0 and dist > 1e-12:
            rr = rho if rho > rho_min else rho_min
            mag = k_rep * (1.0 / rr - 1.0 / rho0) / (rr * rr)
            nx = dx / dist
            ny = dy / dist
            # circulation: the tangent that agrees with the point's motion relative to the obstacle
            tx, ty = -ny, nx
            if tx * (vx - obs[j, 2]) + ty * (vy - obs[j, 3]) < 0.0:
                tx, ty = ny, -nx
            fx += mag * (nx + kappa * tx)
            fy += mag * (ny + kappa * ty)
    norm = math.sqrt(fx * fx + fy * fy)
    if norm > dmax:
        fx *= dmax / norm
        fy *= dmax / norm
    return fx, fy


@njit(cache=True, _nrt=False)
def apf_apply(t: float, Tc: float, ap: np.ndarray, obs: np.ndarray, st: np.ndarray, heading: int,
              ix: int, iy: int, ipsi: int, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray) -> None:
    """Shift the reference (r, rd, rdd, earth frame) by the filtered APF offset and advance the filter
    by one control period Tc."""
    omega, zeta = ap[3], ap[4]
    fx, fy = apf_push(t, r[ix] + st[0], r[iy] + st[1], rd[ix] + st[2], rd[iy] + st[3], ap, obs)
    ax = omega * omega * (fx - st[0]) - 2.0 * zeta * omega * st[2]
    ay = omega * omega * (fy - st[1]) - 2.0 * zeta * omega * st[3]
    active = abs(st[0]) + abs(st[1]) + abs(st[2]) + abs(st[3]) + abs(ax) + abs(ay) > 1e-12
    if active:
        r[ix] += st[0]
        r[iy] += st[1]
        rd[ix] += st[2]
        rd[iy] += st[3]
        rdd[ix] += ax
        rdd[iy] += ay
        if heading == 1:
            xd, yd, xdd, ydd = rd[ix], rd[iy], rdd[ix], rdd[iy]
            v2 = xd * xd + yd * yd
            if v2 > 1e-12:
                r[ipsi] = math.atan2(yd, xd)
                rate = (xd * ydd - yd * xdd) / v2
                acc = (rate - st[4]) / Tc if st[5] != 0.0 else 0.0
                rd[ipsi] = rate
                rdd[ipsi] = acc
    if heading == 1:
        st[4] = rd[ipsi]
    st[5] = 1.0 if active else 0.0
    # semi-implicit Euler on the control grid
    st[2] += Tc * ax
    st[3] += Tc * ay
    st[0] += Tc * st[2]
    st[1] += Tc * st[3]


#: the loop's avoidance stage: a function pointer of this signature (marinesmc.sim.loop.run_loop), apf_apply where a
#: scenario has obstacles, else apf_none (never called): apf_apply(t, Tc, ap, obs, st, heading, ix, iy, ipsi, r,
#: rd, rdd)
APF_SIG = types.void(types.float64, types.float64, types.float64[::1], types.float64[:, ::1], types.float64[::1],
                     types.int64, types.int64, types.int64, types.int64, types.float64[::1], types.float64[::1],
                     types.float64[::1])


@njit(cache=True, _nrt=False)
def apf_none(t, Tc, ap, obs, st, heading, ix, iy, ipsi, r, rd, rdd):
    """No avoidance: the loop's potential-field pointer where a scenario has no obstacles (never called)."""


def obstacle_rows(obstacles) -> np.ndarray:
    """Obstacle rows ``[x0, y0, vx, vy, radius, t0]`` from obstacle tables (the ``avoidance.obstacles``
    entries of a scenario, as dicts or as validated models)."""
    rows = []
    for ob in obstacles:
        d = ob if isinstance(ob, dict) else ob.model_dump()
        rows.append([*d["position"], *d["velocity"], d["radius"], d["time"]])
    return np.asarray(rows, dtype=float).reshape(-1, OBSTACLE_COLS)


def obstacle_positions(t, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centres (x, y) of each obstacle row at the times t: arrays of shape t.shape + (n_obstacles,)."""
    t = np.asarray(t, dtype=float)[..., None]
    return obs[:, 0] + obs[:, 2] * (t - obs[:, 5]), obs[:, 1] + obs[:, 3] * (t - obs[:, 5])


def clearances(t: np.ndarray, x: np.ndarray, y: np.ndarray, obs: np.ndarray) -> np.ndarray:
    """Clearance (m) of the points (x, y)(t) from each obstacle row: shape (len(t), n_obstacles)."""
    obs = np.asarray(obs, float).reshape(-1, OBSTACLE_COLS)
    ox, oy = obstacle_positions(t, obs)
    return np.hypot(x[:, None] - ox, y[:, None] - oy) - obs[None, :, 4]
