"""Path-following guidance: line-of-sight laws on a straight-line path through waypoints.

The ``[guidance]`` section turns a pose-tracking controller into a path follower for a vessel that need
not be fully actuated (Fossen 2021, ch. 12). At every control instant, from the measured position:

* **Path.** Segment k runs from waypoint k to waypoint k+1 (NED, m), at path angle
  pi_p = atan2(dy, dx). Along-track and cross-track errors:
  x_e = (x - x_k) cos pi_p + (y - y_k) sin pi_p and y_e = -(x - x_k) sin pi_p + (y - y_k) cos pi_p
  (y_e > 0: starboard of the path). The next segment starts once x_e >= L_k - R, within R
  (``switch_distance``) of the segment's end. The integral or adaptive state then restarts at 0, because
  it estimates a crab angle that belongs to one leg.
* **End of the path** (``end``). The end counts as reached once x_e >= L - R on the last segment, and stays
  reached. Then:
  - hold (the default): station keeping at the last waypoint. The controller's pose references become the
    waypoint in the body frame, xi_d = xi + e_x and zeta_d = zeta + e_y with
    (e_x, e_y) = R(psi)^T (p_wp - p) (m), at zero speed. The heading aims at the waypoint, or directly away
    from it (astern) where that is nearer the last heading target, while the vessel is farther than R from
    it; within R the heading target is held. So an underactuated vessel, which cannot push sideways, turns
    towards the waypoint and closes on it with its surge. The integral state is held.
  - stop: the speed target becomes 0 (through the same speed filter; at once where
    ``speed_time_constant`` = 0), the heading target the last leg's course pi_p; the integral state is held.
  - continue: the last segment continues past the last waypoint (the vessel runs on).
* **Heading laws.**
  - los:  chi = pi_p - atan(y_e / Delta) (Delta the lookahead distance, m).
  - ilos: chi = pi_p - atan((y_e + kappa y_int) / Delta), with
    y_int_dot = Delta y_e / (Delta^2 + (y_e + kappa y_int)^2). This is integral LOS, Fossen 2021
    eq. 12.108-12.110, with K_p = 1/Delta and K_i = kappa K_p (kappa in m/s).
  - alos: chi = pi_p - beta_hat - atan(y_e / Delta), with
    beta_hat_dot = gamma Delta y_e / sqrt(Delta^2 + y_e^2). This is adaptive LOS (Fossen 2023,
    "An adaptive line-of-sight (ALOS) guidance law for path following of aircraft and marine craft");
    beta_hat estimates the crab angle, and gamma is in rad/(m s).
* **Heading reference.** psi_d, r_d and a_d come from Fossen's 3rd-order reference model, driven by chi
  (taken within pi of psi_d):
  psi_d''' = w^3 (chi - psi_d) - (2 zeta + 1) w^2 psi_d' - (2 zeta + 1) w psi_d''.
  It is integrated by forward Euler at the control period, and |r_d| is clipped to ``max_yaw_rate``.
* **Speed reference.** u_d moves to ``speed`` by a first-order filter (``speed_time_constant``, s); to 0 after
  the end of the path with ``end = "stop"``.
* **Coordinates the controller sees.** The controller tracks the surge *speed*, not a position: its pose
  has x and y replaced by the body distances travelled, xi = int u dt and zeta = int v dt. The kinematics
  rows of x and y become unit rows (xi_dot = u, zeta_dot = v), so J, J^-1, J_dot and J_dot nu are modified
  to match. Against xi_d = int u_d dt, a pose controller's proportional term becomes integral action on the
  speed error, and its derivative term acts on the speed error. The sway reference is zeta_d = zeta,
  v_d = 0: a controlled sway is only damped. Other DOFs (depth, roll, pitch) keep the scenario's
  ``reference``. Name the controlled DOFs by velocity for x and y (``controller.dofs = ["u", "psi"]``).

For the log, the reference of x and y is the path point nearest the vessel on its segment, so that
eta_ref - eta in (x, y) is the cross-track offset and ``position_rmse`` is the RMS cross-track distance; once
a ``hold`` has begun it is the last waypoint. Internals ``guidance.*``: cross_track y_e (m), along_track x_e
(m), segment k, los_angle chi (rad; the heading target, also after the end), speed_ref u_d (m/s),
integral (y_int in s for ILOS, beta_hat in rad for ALOS).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from numba import njit, types
from pydantic import Field, model_validator

from marinesmc.errors import ScenarioError
from marinesmc.kinematics import wrap_pi
from marinesmc.sections import PosFloat, Section, Unit
from marinesmc.vehicles.base import MX_J, MX_JDOT, MX_JINV, N_MX, VC_JDOT_NU
from marinesmc.vehicles.models import Vehicle, kinematics_matrix

LAW_LOS = 0
LAW_ILOS = 1
LAW_ALOS = 2
LAWS = {"los": LAW_LOS, "ilos": LAW_ILOS, "alos": LAW_ALOS}
#: what the vessel does at the end of the path (parameter G_END)
END_CONTINUE = 0
END_HOLD = 1
END_STOP = 2
ENDS = {"continue": END_CONTINUE, "hold": END_HOLD, "stop": END_STOP}

# parameters: header, then the waypoints (x0, y0, x1, y1, ...)
G_LAW, G_DELTA, G_GAIN, G_R, G_U, G_TU, G_WN, G_ZETA, G_RMAX, G_IX, G_IY, G_IZ, G_IPSI, G_NWP, G_END = range(15)
G_HEAD = 15
# state (GS_END: 1 once the end of the path is reached)
(GS_INIT, GS_K, GS_INT, GS_XI, GS_ZETA, GS_PSI, GS_R, GS_A, GS_U, GS_XID, GS_UP, GS_VP, GS_YE, GS_XE, GS_CHI,
 GS_PX, GS_PY, GS_UD, GS_INTD, GS_END) = range(20)
GS_LEN = 20
#: the logged guidance signals (internals ``guidance.<name>``), the state entries they come from, their units;
#: u_d and the integral state as the controller used them at this instant (before their update)
LOG_NAMES = ("cross_track", "along_track", "segment", "los_angle", "speed_ref", "integral")
LOG_STATE = (GS_YE, GS_XE, GS_K, GS_CHI, GS_UD, GS_INTD)
LOG_UNITS = ("m", "m", "1", "rad", "m/s", "")
#: the unit of the logged ``integral`` per law (ILOS: y_int in s; ALOS: beta_hat in rad; LOS: unused, 0)
INTEGRAL_UNITS = {"ilos": "s", "alos": "rad", "los": "1"}


def log_units(law: str | None) -> dict[str, str]:
    """``{"guidance.<name>": unit}`` of the logged guidance signals under ``law`` (los, ilos, alos; None or
    another: the integral's unit unknown, "")."""
    units = dict(zip(LOG_NAMES, LOG_UNITS, strict=True))
    units["integral"] = INTEGRAL_UNITS.get(law or "", "")
    return {f"guidance.{nm}": u for nm, u in units.items()}


_f8 = types.float64[::1]
#: signature of the guidance kernel the loop calls through a function pointer (guidance_apply, or
#: guidance_none without a [guidance] section, so a run without guidance compiles none of it)
GUIDE_SIG = types.boolean(types.float64, _f8, _f8, _f8, _f8, _f8, _f8, _f8, _f8, types.float64[:, :, ::1],
                          types.float64[:, ::1])
GUIDE_TYPE = types.FunctionType(GUIDE_SIG)


def pack(law: str, waypoints: np.ndarray, lookahead: float, gain: float, switch_distance: float, speed: float,
         speed_time_constant: float, omega: float, zeta: float, max_yaw_rate: float, ix: int, iy: int, iz: int,
         ipsi: int, end: str = "hold") -> np.ndarray:
    """The parameters of :func:`guidance_apply` (waypoints: m x 2, NED, m; indices of x, y, z (-1: none) and
    psi in eta; ``end`` what the vessel does at the end of the path: hold, stop or continue)."""
    wp = np.ascontiguousarray(waypoints, dtype=np.float64)
    head = [LAWS[law], lookahead, gain, switch_distance, speed, speed_time_constant, omega, zeta, max_yaw_rate,
            ix, iy, iz, ipsi, wp.shape[0], ENDS[end]]
    return np.concatenate([np.array(head, dtype=np.float64), wp.ravel()])


@njit(cache=True, _nrt=False)
def guidance_apply(Tc, gp, gs, eta, nu, eta_c, r, rd, rdd, MX, VC):
    """One guidance step at the measurement (eta, nu): eta_c = the controller's pose (x, y replaced by xi,
    zeta), r, rd, rdd of x, y and psi the path-following references, MX and VC (the nominal model at the
    measurement) changed to the kinematics of eta_c; the state gs moves on one control period Tc (s). Returns
    True (the signature of :data:`GUIDE_SIG`)."""
    ix, iy, iz, ipsi = int(gp[G_IX]), int(gp[G_IY]), int(gp[G_IZ]), int(gp[G_IPSI])
    n = eta.shape[0]
    if gs[GS_INIT] == 0.0:
        gs[GS_INIT] = 1.0
        gs[GS_K] = 0.0
        gs[GS_INT] = 0.0
        gs[GS_XI] = 0.0
        gs[GS_ZETA] = 0.0
        gs[GS_PSI] = eta[ipsi]
        gs[GS_R] = nu[ipsi]
        gs[GS_A] = 0.0
        gs[GS_U] = nu[ix] if gp[G_TU] > 0.0 else gp[G_U]
        gs[GS_XID] = 0.0
        gs[GS_END] = 0.0
    else:  # the body distances travelled since the start (trapezoidal rule on the measured velocity)
        gs[GS_XI] += 0.5 * Tc * (gs[GS_UP] + nu[ix])
        gs[GS_ZETA] += 0.5 * Tc * (gs[GS_VP] + nu[iy])
    gs[GS_UP] = nu[ix]
    gs[GS_VP] = nu[iy]
    # ---- path geometry and the LOS angle
    m = int(gp[G_NWP])
    o = G_HEAD
    wx, wy = gp[o + 2 * m - 2], gp[o + 2 * m - 1]  # the last waypoint
    k = int(gs[GS_K])
    x, y = eta[ix], eta[iy]
    while True:
        x0, y0 = gp[o + 2 * k], gp[o + 2 * k + 1]
        dx, dy = gp[o + 2 * k + 2] - x0, gp[o + 2 * k + 3] - y0
        seg = math.sqrt(dx * dx + dy * dy)
        c, s = dx / seg, dy / seg
        xe = (x - x0) * c + (y - y0) * s
        if k < m - 2 and xe >= seg - gp[G_R]:
            k += 1
            gs[GS_INT] = 0.0
            continue
        break
    gs[GS_K] = k
    ye = -(x - x0) * s + (y - y0) * c
    pi_p = math.atan2(dy, dx)
    law = int(gp[G_LAW])
    delta, gain = gp[G_DELTA], gp[G_GAIN]
    gs[GS_INTD] = gs[GS_INT]
    end = int(gp[G_END])
    if end != END_CONTINUE and gs[GS_END] == 0.0 and k == m - 2 and xe >= seg - gp[G_R]:
        gs[GS_END] = 1.0  # the end of the path is reached: from now on hold or stop
    ended = gs[GS_END] != 0.0
    if ended and end == END_HOLD:  # aim at the last waypoint (or away from it, astern), nearer the last target
        chi = gs[GS_CHI]
        if math.sqrt((wx - x) * (wx - x) + (wy - y) * (wy - y)) > gp[G_R]:
            aim = math.atan2(wy - y, wx - x)
            if abs(wrap_pi(aim - chi)) > 0.5 * math.pi:
                aim += math.pi
            chi = aim
    elif ended:  # stop: along the last leg's course
        chi = pi_p
    elif law == LAW_ILOS:
        q = ye + gain * gs[GS_INT]
        chi = pi_p - math.atan(q / delta)
        gs[GS_INT] += Tc * delta * ye / (delta * delta + q * q)
    elif law == LAW_ALOS:
        chi = pi_p - gs[GS_INT] - math.atan(ye / delta)
        gs[GS_INT] += Tc * gain * delta * ye / math.sqrt(delta * delta + ye * ye)
    else:
        chi = pi_p - math.atan(ye / delta)
    gs[GS_YE] = ye
    gs[GS_XE] = xe
    gs[GS_CHI] = wrap_pi(chi)
    gs[GS_PX] = x0 + xe * c
    gs[GS_PY] = y0 + xe * s
    # ---- references (the reference model's and the speed filter's current values), then their update
    psi_d, r_d, a_d = gs[GS_PSI], gs[GS_R], gs[GS_A]
    tu = gp[G_TU]
    u_target = gp[G_U]
    if ended:  # hold and stop: the speed target is 0 (at once without a speed filter, and under hold)
        u_target = 0.0
        if tu <= 0.0 or end == END_HOLD:
            gs[GS_U] = 0.0
    u_d = gs[GS_U]
    gs[GS_UD] = u_d
    du = (u_target - u_d) / tu if tu > 0.0 else 0.0
    r[ix] = gs[GS_XID]
    rd[ix] = u_d
    rdd[ix] = du
    r[iy] = gs[GS_ZETA]
    rd[iy] = 0.0
    rdd[iy] = 0.0
    if ended and end == END_HOLD:  # the waypoint in the body frame, from the measured heading, at zero speed
        cp, sp = math.cos(eta[ipsi]), math.sin(eta[ipsi])
        r[ix] = gs[GS_XI] + cp * (wx - x) + sp * (wy - y)
        r[iy] = gs[GS_ZETA] - sp * (wx - x) + cp * (wy - y)
        gs[GS_PX] = wx
        gs[GS_PY] = wy
    r[ipsi] = psi_d
    rd[ipsi] = r_d
    rdd[ipsi] = a_d
    w, z = gp[G_WN], gp[G_ZETA]
    target = psi_d + wrap_pi(chi - psi_d)
    jerk = w * w * w * (target - psi_d) - (2.0 * z + 1.0) * w * w * r_d - (2.0 * z + 1.0) * w * a_d
    gs[GS_PSI] = psi_d + Tc * r_d
    rn = r_d + Tc * a_d
    rmax = gp[G_RMAX]
    gs[GS_R] = min(max(rn, -rmax), rmax)
    gs[GS_A] = a_d + Tc * jerk
    u_new = u_d + Tc * du
    gs[GS_XID] += 0.5 * Tc * (u_d + u_new)
    gs[GS_U] = u_new
    # ---- the controller's pose and kinematics: xi_dot = u, zeta_dot = v
    for i in range(n):
        eta_c[i] = eta[i]
    eta_c[ix] = gs[GS_XI]
    eta_c[iy] = gs[GS_ZETA]
    J, Ji, Jd = MX[MX_J], MX[MX_JINV], MX[MX_JDOT]
    if iz >= 0:  # the depth row keeps R's third row: its inverse row follows from the unit rows above it
        rzz = J[iz, iz]
        Ji[iz, ix] = -J[iz, ix] / rzz
        Ji[iz, iy] = -J[iz, iy] / rzz
        Ji[iz, iz] = 1.0 / rzz
    for row in (ix, iy):
        for j in range(n):
            J[row, j] = 0.0
            Ji[row, j] = 0.0
            Jd[row, j] = 0.0
        J[row, row] = 1.0
        Ji[row, row] = 1.0
        VC[VC_JDOT_NU, row] = 0.0
    return True


@njit(cache=True, _nrt=False)
def guidance_none(Tc, gp, gs, eta, nu, eta_c, r, rd, rdd, MX, VC):
    """No guidance: the loop's guidance pointer where a scenario has none (never called)."""
    return True


@njit(cache=True, _nrt=False)
def guidance_log_ref(gp, gs, r):
    """The logged reference of x and y: the path point nearest the vessel on its segment."""
    r[int(gp[G_IX])] = gs[GS_PX]
    r[int(gp[G_IY])] = gs[GS_PY]


# ---- the scenario's [guidance] section
class GuidanceSpec(Section):
    """Path following by line of sight (see :mod:`marinesmc.stages.guidance`): a straight-line path through
    ``waypoints`` ([x, y] each, NED, m), a heading law (los, ilos, alos) with lookahead distance
    ``lookahead`` (Delta, m), the ILOS integral gain ``kappa`` (m/s) or the ALOS adaptation gain ``gamma``
    (rad/(m s)), the next segment once within ``switch_distance`` (m) of a segment's end, the surge speed
    ``speed`` (m/s) reached through a first-order filter of ``speed_time_constant`` (s; 0: at once), and
    the heading through Fossen's 3rd-order reference model (``heading_omega`` rad/s, ``heading_zeta``,
    yaw rate clipped to ``max_yaw_rate`` rad/s), and at the ``end`` of the path (within ``switch_distance`` of
    the last waypoint) hold, stop or continue. The controller then tracks the surge speed and the
    heading: name its DOFs by velocity for x and y, e.g. ``controller.dofs = ["u", "psi"]``."""

    law: Literal["los", "ilos", "alos"] = "ilos"
    """The heading law: ``"los"`` plain line of sight; ``"ilos"`` integral LOS (gain ``kappa``); ``"alos"``
    adaptive LOS, which estimates the crab angle (gain ``gamma``)."""
    waypoints: Annotated[list[Annotated[list[float], Field(min_length=2, max_length=2)]], Field(min_length=2),
                         Unit("m")]
    """The path's waypoints, each [x, y] in the NED earth frame, joined by straight segments (at least 2)."""
    speed: Annotated[PosFloat, Unit("m/s")]
    """The surge speed u_d (body x) the vessel is to hold along the path."""
    lookahead: Annotated[PosFloat, Unit("m")] = 10.0
    """The lookahead distance Delta of the LOS law: shorter turns onto the path more sharply."""
    kappa: Annotated[float, Field(ge=0), Unit("m/s")] = 0.0
    """The ILOS integral gain (K_i = kappa / Delta); must be > 0 with ``law = "ilos"`` and 0 otherwise."""
    gamma: Annotated[float, Field(ge=0), Unit("rad/(m*s)")] = 0.0
    """The ALOS adaptation gain of the crab-angle estimate; must be > 0 with ``law = "alos"`` and 0 otherwise."""
    switch_distance: Annotated[float, Field(ge=0), Unit("m")] = 5.0
    """Distance R: the next segment (or the end of the path) starts once the along-track position is within R of
    the segment's end; under ``end = "hold"`` the heading target is held within R of the last waypoint."""
    speed_time_constant: Annotated[float, Field(ge=0), Unit("s")] = 5.0
    """Time constant of the first-order filter that takes u_d to ``speed`` (0: at once, no filter)."""
    heading_omega: Annotated[PosFloat, Unit("rad/s")] = 0.5
    """Natural frequency w of the 3rd-order heading reference model driven by the LOS angle."""
    heading_zeta: Annotated[PosFloat, Unit("1")] = 1.0
    """Relative damping ratio zeta of the heading reference model."""
    max_yaw_rate: Annotated[PosFloat | None, Unit("rad/s")] = None
    """Limit on the magnitude of the reference yaw rate r_d (None: no limit)."""
    end: Literal["hold", "stop", "continue"] = "hold"
    """At the path's end (within ``switch_distance`` of the last waypoint on the last segment): ``"hold"`` keeps
    station at the last waypoint; ``"stop"`` filters u_d to 0 on the last leg's course; ``"continue"`` runs on."""

    @model_validator(mode="after")
    def _gains(self) -> GuidanceSpec:
        other = {"ilos": "kappa", "alos": "gamma", "los": "none"}[self.law]
        if self.law != "ilos" and self.kappa != 0.0:
            raise ValueError(f"kappa is the ILOS gain; law = {self.law} takes {other}")
        if self.law != "alos" and self.gamma != 0.0:
            raise ValueError(f"gamma is the ALOS gain; law = {self.law} takes {other}")
        return self


# ---- compile: section + vehicle -> arrays
def build_guidance(g: GuidanceSpec | None, veh: Vehicle, avoidance: bool = False) -> np.ndarray:
    """The packed guidance of a ``[guidance]`` section (empty without one; ``avoidance``: the scenario
    has an ``[avoidance]`` section, which guidance cannot be combined with); checks that the vehicle has x, y and
    psi with kinematics that keep translation and rotation apart (the controller's path coordinates need it)."""
    if g is None:
        return np.zeros(0)
    names = veh.info.dof
    if not all(d in names for d in ("x", "y", "psi")) or not veh.structure.body_frame:
        raise ScenarioError("guidance", f"path following needs a vehicle with DOF x, y and psi and body-frame "
                            f"velocities; {veh.model} has {', '.join(names)}")
    if avoidance:
        raise ScenarioError("guidance", "cannot be combined with avoidance (both move the x, y reference)")
    ix, iy, ipsi = names.index("x"), names.index("y"), names.index("psi")
    iz = names.index("z") if "z" in names else -1
    trans = [i for i in (ix, iy, iz) if i >= 0]
    rot = [i for i in range(veh.n) if i not in trans]
    MX = np.zeros((N_MX, veh.n, veh.n))
    for eta in np.random.default_rng(0).uniform(-1.0, 1.0, (3, veh.n)):
        J = kinematics_matrix(veh, eta, MX)
        if np.any(J[np.ix_(trans, rot)]) or np.any(J[np.ix_(rot, trans)]):
            raise ScenarioError("guidance", f"path following needs kinematics that keep translation and rotation "
                                f"apart; {veh.model}'s J couples them")
    wp = np.asarray(g.waypoints, dtype=np.float64)
    if not np.all(np.isfinite(wp)):
        raise ScenarioError("guidance.waypoints", "must be finite numbers (m)")
    for j in range(len(wp) - 1):
        if not np.hypot(*(wp[j + 1] - wp[j])) > 1e-9:
            raise ScenarioError(f"guidance.waypoints.{j + 1}", "repeats the waypoint before it (a segment needs a "
                                "length)")
    if g.law == "ilos" and g.kappa == 0.0:
        raise ScenarioError("guidance.kappa", "law = ilos needs its integral gain kappa > 0 (m/s; 0 is plain los)")
    if g.law == "alos" and g.gamma == 0.0:
        raise ScenarioError("guidance.gamma", "law = alos needs its adaptation gain gamma > 0 (rad/(m s))")
    gain = g.kappa if g.law == "ilos" else g.gamma
    rmax = math.inf if g.max_yaw_rate is None else g.max_yaw_rate
    return pack(g.law, wp, g.lookahead, gain, g.switch_distance, g.speed, g.speed_time_constant, g.heading_omega,
                g.heading_zeta, rmax, ix, iy, iz, ipsi, g.end)
