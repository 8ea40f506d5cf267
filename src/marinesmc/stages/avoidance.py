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
from typing import Annotated, Any, Literal

import numpy as np
from numba import njit, types
from pydantic import Field

from marinesmc.errors import ScenarioError
from marinesmc.sections import PosFloat, Section, Unit
from marinesmc.stages.reference import CompiledReference
from marinesmc.vehicles.models import Vehicle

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


# ---- the scenario's [avoidance] section
class Obstacle(Section):
    """A circular obstacle in the horizontal plane: at ``position`` (x, y, m) at time ``time`` (s),
    moving at constant ``velocity`` (m/s, earth frame); ``radius`` in m."""

    name: str = ""
    """A label for the obstacle in logs and plots ("": ``obstacle<n>``, n its place in the list from 1)."""
    position: Annotated[list[float], Unit("m")]
    """Centre (x, y) of the obstacle in the NED earth frame at ``time``."""
    radius: Annotated[PosFloat, Unit("m")]
    """Radius of the obstacle's circle; clearances are measured from its edge."""
    velocity: Annotated[list[float], Unit("m/s")] = [0.0, 0.0]
    """Constant velocity (x, y) of the obstacle's centre in the NED earth frame ([0, 0]: static)."""
    time: Annotated[float, Unit("s")] = 0.0
    """The instant t0 at which the centre is at ``position``."""


class AvoidanceSpec(Section):
    """Artificial potential field on the reference (see :mod:`marinesmc.stages.avoidance`): influence distance
    ``influence`` (rho0, m), gain ``gain`` (k_rep, m^3), offset clipped to ``max_offset`` (m),
    filtered by a second-order filter (``filter_omega`` rad/s, ``filter_zeta``); ``min_clearance``
    floors rho in the push (m); ``circulation`` adds a tangential push that leads the reference around
    an obstacle (see :mod:`marinesmc.stages.avoidance`)."""

    method: Literal["apf"] = "apf"
    """The avoidance method: ``"apf"``, Khatib's artificial potential field acting on the reference."""
    influence: Annotated[PosFloat, Unit("m")] = 5.0
    """Influence distance rho0: an obstacle pushes only while its clearance from the reference point is below it."""
    gain: Annotated[PosFloat, Unit("m^4")] = 20.0
    """Repulsive gain k_rep: the push is k_rep (1/rho - 1/rho0) / rho^2, an offset in m."""
    max_offset: Annotated[PosFloat, Unit("m")] = 4.0
    """Largest magnitude of the summed push Delta (the offset target of the filter)."""
    filter_omega: Annotated[PosFloat, Unit("rad/s")] = 1.0
    """Natural frequency omega of the second-order filter that takes the reference offset to the push."""
    filter_zeta: Annotated[PosFloat, Unit("1")] = 1.0
    """Damping ratio zeta of the offset filter (1: critically damped)."""
    min_clearance: Annotated[PosFloat, Unit("m")] = 0.05
    """Floor rho_min on the clearance rho in the push, which keeps it finite at and inside an obstacle's edge."""
    circulation: Annotated[float, Field(ge=0), Unit("1")] = 1.0
    """Tangential push as a fraction kappa of the radial one, towards the side the reference already passes on
    (0: the plain Khatib field)."""
    obstacles: list[Obstacle] = []
    """The circular obstacles, static or moving at constant velocity."""


# ---- compile: section + vehicle -> arrays
def build_avoidance(a: AvoidanceSpec | None, veh: Vehicle, ref: CompiledReference) -> dict[str, Any]:
    """The loop's potential-field arrays of an ``[avoidance]`` section (empty without one): its parameters,
    the obstacle rows and names; points ``ref`` at the x, y (and psi) DOF that the field moves."""
    if a is None:
        return {"apf_params": np.zeros(0), "apf_obstacles": np.zeros((0, OBSTACLE_COLS)), "obstacle_names": []}
    names = veh.info.dof
    if "x" not in names or "y" not in names:
        raise ScenarioError("avoidance", f"potential-field avoidance needs DOF x and y; {veh.model} has "
                            f"{', '.join(names)}")
    for j, ob in enumerate(a.obstacles):
        for fld in ("position", "velocity"):
            if len(getattr(ob, fld)) != 2:
                raise ScenarioError(f"avoidance.obstacles.{j}.{fld}", "needs 2 values (x, y)")
    ref.ix, ref.iy = names.index("x"), names.index("y")
    if "psi" in names:
        ref.ipsi = names.index("psi")
    ap = np.array([a.influence, a.gain, a.max_offset, a.filter_omega, a.filter_zeta, a.min_clearance, a.circulation])
    return {"apf_params": ap, "apf_obstacles": obstacle_rows(a.obstacles),
            "obstacle_names": [ob.name or f"obstacle{j + 1}" for j, ob in enumerate(a.obstacles)]}
