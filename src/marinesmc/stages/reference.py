"""Reference trajectories eta_d(t) with analytic first, second and third derivatives.

A reference is compiled into a term table plus an optional cubic-spline table, evaluated by
:func:`ref_eval` inside the loop. Every reference is in the earth frame, in the units of the
vehicle's ``eta`` (m, rad).

Term rows ``[dof, kind, a, b, c, t_on, t_off, t0]``, each active for ``t_on <= t < t_off``:

* ``POLY`` : a + b*tau + c*tau**2 with tau = t - t0, t0 = t_on or 0 when t_on = -inf
  (constant, step, ramp);
* ``SIN``  : a*sin(b*t + c) (amplitude a, angular frequency b in rad/s, phase c in rad).

The per-DOF tabulated part is a C2 cubic spline (scipy ``CubicSpline``, not-a-knot) whose value
and derivatives are exact derivatives of the interpolant; outside the table's time span it holds
the end value with zero derivatives. ``heading = TANGENT`` replaces psi_d by atan2(y_d', x_d')
(the direction of motion), with its rate and acceleration from the analytic derivatives.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from numba import njit
from pydantic import Field

from marinesmc.blocks import PerPose, per_dof
from marinesmc.errors import ScenarioError
from marinesmc.sections import PosFloat, Section, Unit
from marinesmc.vehicles.models import Vehicle

POLY = 0
SIN = 1

HEADING_NONE = 0
HEADING_TANGENT = 1


@njit(cache=True, _nrt=False)
def table_segment(tab_t: np.ndarray, t: float) -> int:
    """The last i with tab_t[i] <= t in the increasing times tab_t (s), -1 if none: for a finite t what
    ``np.searchsorted(tab_t, t, side="right") - 1`` gives (NaN gives -1), by a plain binary search (numba compiles
    np.searchsorted's generic implementation in half a second; this in a tenth of it)."""
    lo = 0
    hi = tab_t.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if tab_t[mid] <= t:
            lo = mid + 1
        else:
            hi = mid
    return lo - 1


@njit(cache=True, inline="always", _nrt=False)
def ref_eval(
    t: float,
    terms: np.ndarray,
    tab_t: np.ndarray,
    tab_c: np.ndarray,
    tab_mask: np.ndarray,
    heading: int,
    ix: int,
    iy: int,
    ipsi: int,
    r: np.ndarray,
    rd: np.ndarray,
    rdd: np.ndarray,
) -> None:
    """Fill r, rd, rdd with eta_d(t) and its first two time derivatives."""
    n = r.shape[0]
    jerk_x = 0.0
    jerk_y = 0.0
    for i in range(n):
        r[i] = 0.0
        rd[i] = 0.0
        rdd[i] = 0.0
    last_ph = math.nan
    s = 0.0
    co = 1.0
    for k in range(terms.shape[0]):
        t_on = terms[k, 5]
        if t < t_on or t >= terms[k, 6]:
            continue
        i = int(terms[k, 0])
        a, b, c = terms[k, 2], terms[k, 3], terms[k, 4]
        j = 0.0
        if int(terms[k, 1]) == POLY:
            tau = t - terms[k, 7]
            r[i] += a + b * tau + c * tau * tau
            rd[i] += b + 2.0 * c * tau
            rdd[i] += 2.0 * c
        else:
            ph = b * t + c
            if ph != last_ph:  # terms sharing a phase (same frequency and offset) share the trig
                s, co = math.sin(ph), math.cos(ph)
                last_ph = ph
            r[i] += a * s
            rd[i] += a * b * co
            rdd[i] -= a * b * b * s
            j = -a * b * b * b * co
        if i == ix:
            jerk_x += j
        elif i == iy:
            jerk_y += j
    nk = tab_t.shape[0]
    if nk > 1:
        if t <= tab_t[0]:
            seg = 0
            dtau = 0.0
            hold = True
        elif t >= tab_t[nk - 1]:
            seg = nk - 2
            dtau = tab_t[nk - 1] - tab_t[nk - 2]
            hold = True
        else:
            seg = table_segment(tab_t, t)
            dtau = t - tab_t[seg]
            hold = False
        for i in range(n):
            if tab_mask[i] == 0:
                continue
            c0, c1, c2, c3 = tab_c[0, seg, i], tab_c[1, seg, i], tab_c[2, seg, i], tab_c[3, seg, i]
            r[i] += ((c0 * dtau + c1) * dtau + c2) * dtau + c3
            if not hold:
                rd[i] += (3.0 * c0 * dtau + 2.0 * c1) * dtau + c2
                rdd[i] += 6.0 * c0 * dtau + 2.0 * c1
                if i == ix:
                    jerk_x += 6.0 * c0
                elif i == iy:
                    jerk_y += 6.0 * c0
    if heading == HEADING_TANGENT:
        xd, yd = rd[ix], rd[iy]
        xdd, ydd = rdd[ix], rdd[iy]
        v2 = xd * xd + yd * yd
        if v2 > 1e-12:
            r[ipsi] = math.atan2(yd, xd)
            num = xd * ydd - yd * xdd
            rd[ipsi] = num / v2
            numd = xd * jerk_y - yd * jerk_x
            v2d = 2.0 * (xd * xdd + yd * ydd)
            rdd[ipsi] = (numd * v2 - num * v2d) / (v2 * v2)
        else:
            rd[ipsi] = 0.0
            rdd[ipsi] = 0.0


class CompiledReference:
    """Arrays handed to :func:`ref_eval` (built from a scenario's ``reference`` section)."""

    def __init__(self, n: int):
        self.n = n
        self.terms: list[list[float]] = []
        self.tab_t = np.zeros(0)
        self.tab_c = np.zeros((4, 0, n))
        self.tab_mask = np.zeros(n, dtype=np.int64)
        self.heading = HEADING_NONE
        self.ix, self.iy, self.ipsi = -1, -1, -1

    def poly(self, i: int, a: float, b: float = 0.0, c: float = 0.0,
             t_on: float = -np.inf, t_off: float = np.inf) -> None:
        """Add a + b*tau + c*tau**2 on DOF ``i`` (units of eta: m or rad, per s, per s^2), tau = t - t0 with
        t0 = t_on (0 when t_on = -inf), active for t_on <= t < t_off (s)."""
        t0 = t_on if np.isfinite(t_on) else 0.0
        self.terms.append([i, POLY, a, b, c, t_on, t_off, t0])

    def sin(self, i: int, amplitude: float, omega: float, phase: float,
            t_on: float = -np.inf, t_off: float = np.inf) -> None:
        """Add ``amplitude * sin(omega t + phase)`` on DOF ``i`` (amplitude m or rad, omega rad/s, phase rad),
        active for t_on <= t < t_off (s)."""
        self.terms.append([i, SIN, amplitude, omega, phase, t_on, t_off, 0.0])

    def table(self, t: np.ndarray, values: dict[int, np.ndarray]) -> None:
        """Set the tabulated part: times ``t`` (s, increasing) and samples per DOF index (m or rad), stored as
        not-a-knot cubic-spline coefficients (a straight line for two samples); replaces any earlier table."""
        from scipy.interpolate import CubicSpline

        t = np.asarray(t, float)
        c = np.zeros((4, len(t) - 1, self.n))
        for i, y in values.items():
            if len(t) == 2:
                # a straight line: CubicSpline needs >= 2 points and gives a linear piece here
                c[2, 0, i] = (y[1] - y[0]) / (t[1] - t[0])
                c[3, 0, i] = y[0]
            else:
                cs = CubicSpline(t, np.asarray(y, float), bc_type="not-a-knot")
                c[:, :, i] = cs.c
            self.tab_mask[i] = 1
        self.tab_t = t
        self.tab_c = c

    def arrays(self) -> tuple:
        """The arguments of :func:`ref_eval` before ``r, rd, rdd``: term rows (m x 8), table times, spline
        coefficients (4 x segments x n), table mask, heading mode and the indices of x, y, psi (-1: none)."""
        terms = np.array(self.terms, dtype=np.float64).reshape(-1, 8)
        return (
            np.ascontiguousarray(terms),
            np.ascontiguousarray(self.tab_t, dtype=np.float64),
            np.ascontiguousarray(self.tab_c, dtype=np.float64),
            np.ascontiguousarray(self.tab_mask, dtype=np.int64),
            int(self.heading), int(self.ix), int(self.iy), int(self.ipsi),
        )

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """eta_d, its rate and acceleration at the times t (for plots and tests)."""
        args = self.arrays()
        t = np.atleast_1d(np.asarray(t, float))
        R = np.zeros((len(t), self.n))
        Rd = np.zeros_like(R)
        Rdd = np.zeros_like(R)
        r, rd, rdd = np.zeros(self.n), np.zeros(self.n), np.zeros(self.n)
        for k, tk in enumerate(t):
            ref_eval(float(tk), *args, r, rd, rdd)
            R[k], Rd[k], Rdd[k] = r, rd, rdd
        return R, Rd, Rdd


# ---- the scenario's [reference] section
class SinTerm(Section):
    """One sinusoid of a reference channel: amplitude*sin(frequency*t + phase), amplitude in the DOF's unit
    (m or rad), frequency in rad/s, phase in rad."""

    amplitude: Annotated[float, Unit("{dof}")]
    """Amplitude of the sinusoid, in the unit of the channel's DOF."""
    frequency: Annotated[float, Unit("rad/s")]
    """Angular frequency (not Hz) of the sinusoid."""
    phase: Annotated[float, Unit("rad")] = 0.0
    """Phase of the sinusoid at t = 0."""


#: the most spline knots a path reference is sampled at (one per 0.5 m of path, at least 20 a second)
MAX_PATH_KNOTS = 5e6


class RefChannel(Section):
    """offset + rate*t + sum(amplitude*sin(frequency*t + phase))."""

    offset: Annotated[float, Unit("{dof}")] = 0.0
    """Constant part of the channel's reference (its value at t = 0 without sinusoids)."""
    rate: Annotated[float, Unit("{dof}/s")] = 0.0
    """Constant rate of change of the channel's reference (a ramp from t = 0)."""
    terms: list[SinTerm] = []
    """The sinusoids added to the offset and ramp (none by default)."""


class RefConstant(Section):
    """Constant reference: eta_d = ``value`` per DOF (m, rad; missing DOFs 0), earth frame."""

    kind: Literal["constant"]
    """Selects this reference: ``"constant"``."""
    value: Annotated[PerPose, Unit("{dof}")] = {}
    """The constant pose eta_d per DOF (earth frame); DOFs not given are 0."""


class RefStep(Section):
    """Step reference: eta_d = ``initial`` (m, rad; default 0) before ``time`` (s), ``value`` from then on,
    per DOF in the earth frame."""

    kind: Literal["step"]
    """Selects this reference: ``"step"``."""
    value: Annotated[PerPose, Unit("{dof}")]
    """The pose eta_d per DOF from ``time`` on (earth frame); DOFs not given are 0."""
    initial: Annotated[PerPose, Unit("{dof}")] = {}
    """The pose eta_d per DOF before ``time`` (earth frame); DOFs not given are 0."""
    time: Annotated[float, Unit("s")] = 0.0
    """The instant of the step, from ``initial`` to ``value``."""


class RefSinusoids(Section):
    """Sum-of-sinusoids reference: a :class:`RefChannel` per DOF name (earth frame, m, rad); with
    ``heading = "tangent"`` psi_d follows the direction of motion atan2(y_d', x_d')."""

    kind: Literal["sinusoids"]
    """Selects this reference: ``"sinusoids"``."""
    channels: dict[str, RefChannel]
    """One channel (offset, ramp and sinusoids) per DOF name of the vehicle; DOFs not named stay at 0."""
    heading: Literal["none", "tangent"] = "none"
    """``"none"``: psi_d is the psi channel (0 if not given); ``"tangent"``: psi_d = atan2(y_d', x_d'), the
    direction of motion of the reference (needs DOFs x, y and psi)."""


class RefCircle(Section):
    """Horizontal circle: x = cx + R cos(w t + ph), y = cy + R sin(w t + ph); w > 0 is clockwise
    seen from above in NED (x north, y east)."""

    kind: Literal["circle"]
    """Selects this reference: ``"circle"``."""
    center: Annotated[list[float], Unit("m")] = [0.0, 0.0]
    """Centre (x, y) of the circle in the NED earth frame."""
    radius: Annotated[PosFloat, Unit("m")]
    """Radius R of the circle."""
    omega: Annotated[float, Unit("rad/s")]
    """Angular rate w about the centre, non-zero; w > 0 runs north to east (clockwise seen from above)."""
    phase: Annotated[float, Unit("rad")] = 0.0
    """Angle ph of the start point (t = 0) seen from the centre, from north (x) towards east (y)."""
    depth: Annotated[float, Unit("m")] = 0.0
    """Constant z_d (NED, positive down) where the vehicle has DOF z."""
    heading: Literal["tangent", "fixed"] = "tangent"
    """``"tangent"``: psi_d along the direction of motion, turning at ``omega``; ``"fixed"``: psi_d = ``psi``."""
    psi: Annotated[float, Unit("rad")] = 0.0
    """Constant heading psi_d with ``heading = "fixed"`` (from north towards east); unused with ``"tangent"``."""


class RefHelix(Section):
    """Circle plus a constant vertical rate: z = z0 + climb_rate*t (NED, positive down)."""

    kind: Literal["helix"]
    """Selects this reference: ``"helix"`` (needs DOF z)."""
    center: Annotated[list[float], Unit("m")] = [0.0, 0.0]
    """Centre (x, y) of the horizontal circle in the NED earth frame."""
    radius: Annotated[PosFloat, Unit("m")]
    """Radius R of the horizontal circle."""
    omega: Annotated[float, Unit("rad/s")]
    """Angular rate w about the centre, non-zero; w > 0 runs north to east (clockwise seen from above)."""
    phase: Annotated[float, Unit("rad")] = 0.0
    """Angle ph of the start point (t = 0) seen from the centre, from north (x) towards east (y)."""
    z0: Annotated[float, Unit("m")] = 0.0
    """z_d at t = 0 (NED, positive down)."""
    climb_rate: Annotated[float, Unit("m/s")]
    """Constant rate of z_d (NED, positive down: a positive value descends)."""
    heading: Literal["tangent", "fixed"] = "tangent"
    """``"tangent"``: psi_d along the horizontal direction of motion, turning at ``omega``; ``"fixed"``: psi_d =
    ``psi``."""
    psi: Annotated[float, Unit("rad")] = 0.0
    """Constant heading psi_d with ``heading = "fixed"`` (from north towards east); unused with ``"tangent"``."""


class RefTable(Section):
    """Tabulated reference: times t (s, strictly increasing) and per-DOF values, or a CSV file
    with a header row ``t,<dof>,...``. Interpolated by a C2 cubic spline."""

    kind: Literal["table"]
    """Selects this reference: ``"table"``."""
    t: Annotated[list[float] | None, Unit("s")] = None
    """Sample times, strictly increasing, at least 2; outside their span the end values are held."""
    values: Annotated[dict[str, list[float]] | None, Unit("{dof}")] = None
    """Samples of eta_d per DOF name (earth frame), one per time in ``t``; DOFs not named stay at 0."""
    file: str | None = None
    """A CSV file (path relative to the scenario file) with header ``t,<dof>,...``, read instead of ``t`` and
    ``values``."""
    heading: Literal["none", "tangent"] = "none"
    """``"none"``: psi_d from the table (0 if not given); ``"tangent"``: psi_d = atan2(y_d', x_d'), the direction
    of motion of the reference (needs DOFs x, y and psi)."""


class RefPath(Section):
    """A horizontal path through ``waypoints`` (x, y in m, earth frame) with circular corners of
    radius ``corner_radius`` (m), traversed at constant ``speed`` (m/s) from arc length ``start`` (m)
    at t = 0, heading along the path. ``closed`` joins the last waypoint to the first; an open path
    ends at its last point."""

    kind: Literal["path"]
    """Selects this reference: ``"path"``."""
    waypoints: Annotated[list[list[float]], Unit("m")]
    """The path's corners, each [x, y] in the NED earth frame (at least 2; 3 for a closed path)."""
    corner_radius: Annotated[float, Field(ge=0), Unit("m")] = 0.0
    """Radius of the circular arcs that round each corner (0: sharp corners)."""
    speed: Annotated[PosFloat, Unit("m/s")]
    """Constant speed of the reference point along the path."""
    start: Annotated[float, Unit("m")] = 0.0
    """Arc length of the reference point at t = 0 (closed path: from the end of the first corner's arc; open:
    from the first waypoint)."""
    closed: bool = True
    """True: the path joins the last waypoint back to the first and repeats; False: it stops at the last one."""
    depth: Annotated[float, Unit("m")] = 0.0
    """Constant z_d (NED, positive down) where the vehicle has DOF z."""


Reference = Annotated[
    RefConstant | RefStep | RefSinusoids | RefCircle | RefHelix | RefTable | RefPath, Field(discriminator="kind")
]


# ---- compile: section + vehicle -> arrays
def window(t_on: float | None, t_off: float | None) -> tuple[float, float]:
    """The switching window (s) of a term: from ``t_on`` (None: always on) to ``t_off`` (None: never off)."""
    return (-math.inf if t_on is None else t_on, math.inf if t_off is None else t_off)


def build_reference(spec: Reference, veh: Vehicle, duration: float) -> CompiledReference:
    """Compile a scenario's ``[reference]`` section for a vehicle into the loop's terms and tables; a path
    reference is tabulated over ``duration`` (s, the run's) and a little beyond."""
    names = veh.info.dof
    n = len(names)
    ref = CompiledReference(n)
    kind = spec.kind
    idx = {nm: i for i, nm in enumerate(names)}

    def need(*dofs: str) -> None:
        missing = [d for d in dofs if d not in idx]
        if missing:
            raise ScenarioError(
                "reference.kind", f"{kind!r} needs DOF {', '.join(missing)}; {veh.model} has {', '.join(names)}"
            )

    if kind == "constant":
        v = per_dof(spec.value, names, "reference.value", keys="dof")
        for i in range(n):
            ref.poly(i, v[i])
    elif kind == "step":
        v = per_dof(spec.value, names, "reference.value", keys="dof")
        v0 = per_dof(spec.initial, names, "reference.initial", keys="dof")
        for i in range(n):
            ref.poly(i, v0[i], t_off=spec.time)
            ref.poly(i, v[i], t_on=spec.time)
    elif kind == "sinusoids":
        for ch, c in spec.channels.items():
            if ch not in idx:
                raise ScenarioError(f"reference.channels.{ch}", f"unknown channel; allowed: {', '.join(names)}")
            i = idx[ch]
            ref.poly(i, c.offset, c.rate)
            for term in c.terms:
                ref.sin(i, term.amplitude, term.frequency, term.phase)
        if spec.heading == "tangent":
            need("x", "y", "psi")
            ref.heading = HEADING_TANGENT
    elif kind in ("circle", "helix"):
        need("x", "y")
        if len(spec.center) != 2:
            raise ScenarioError("reference.center", f"needs 2 values (x, y), got {len(spec.center)}")
        if spec.omega == 0:
            raise ScenarioError("reference.omega", "must be non-zero (rad/s)")
        ix, iy = idx["x"], idx["y"]
        ref.poly(ix, spec.center[0])
        ref.sin(ix, spec.radius, spec.omega, spec.phase + math.pi / 2)
        ref.poly(iy, spec.center[1])
        ref.sin(iy, spec.radius, spec.omega, spec.phase)
        if "z" in idx:
            if kind == "circle":
                ref.poly(idx["z"], spec.depth)
            else:
                ref.poly(idx["z"], spec.z0, spec.climb_rate)
        elif kind == "helix":
            raise ScenarioError("reference.kind", f"helix needs DOF z; {veh.model} has {', '.join(names)}")
        if "psi" in idx:
            if spec.heading == "tangent":
                psi0 = math.atan2(math.sin(spec.phase + math.copysign(math.pi / 2, spec.omega)),
                                  math.cos(spec.phase + math.copysign(math.pi / 2, spec.omega)))
                ref.poly(idx["psi"], psi0, spec.omega)
            else:
                ref.poly(idx["psi"], spec.psi)
    elif kind == "table":
        values = {}
        for ch, v in spec.values.items():
            if ch not in idx:
                raise ScenarioError(f"reference.values.{ch}", f"unknown channel; allowed: {', '.join(names)}")
            values[idx[ch]] = np.asarray(v, float)
        ref.table(np.asarray(spec.t, float), values)
        if spec.heading == "tangent":
            need("x", "y", "psi")
            ref.heading = HEADING_TANGENT
    elif kind == "path":
        need("x", "y")
        from marinesmc.stages.paths import RoundedPath

        try:
            path = RoundedPath(spec.waypoints, spec.corner_radius, spec.closed)
        except ValueError as exc:
            raise ScenarioError("reference.waypoints", str(exc)) from None
        step = min(0.05, 0.5 / spec.speed)  # at most 0.5 m between spline knots
        knots = (duration + 4 * step) / step
        if not knots <= MAX_PATH_KNOTS:
            raise ScenarioError("reference.speed", f"{spec.speed:g} m/s over {duration:g} s is {knots:.3g} spline "
                                f"knots (one per 0.5 m of path), above {MAX_PATH_KNOTS:.0e}: give a lower speed or "
                                f"a shorter duration")
        tt = np.arange(0.0, duration + 4 * step, step)
        px, py = path.point(spec.start + spec.speed * tt)
        values = {idx["x"]: px, idx["y"]: py}
        if "z" in idx:
            values[idx["z"]] = np.full_like(tt, spec.depth)
        ref.table(tt, values)
        if "psi" in idx:
            ref.heading = HEADING_TANGENT
    if ref.heading == HEADING_TANGENT:
        ref.ix, ref.iy, ref.ipsi = idx["x"], idx["y"], idx["psi"]
    return ref
