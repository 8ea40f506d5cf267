"""Horizontal paths: polylines with circular corners, parametrised by arc length (m, earth frame)."""

from __future__ import annotations

import math

import numpy as np


class RoundedPath:
    """Straight segments through ``waypoints`` (x, y) joined by arcs of radius ``radius`` tangent
    to both segments. For a closed path s = 0 lies where the arc of the first waypoint ends (the
    start of the first straight); for an open path at the first waypoint."""

    def __init__(self, waypoints: list[list[float]], radius: float = 0.0, closed: bool = True):
        P = np.asarray(waypoints, dtype=float)
        if P.ndim != 2 or P.shape[1] != 2 or len(P) < 2:
            raise ValueError("needs at least 2 waypoints of 2 coordinates (x, y)")
        if closed and len(P) < 3:
            raise ValueError("a closed path needs at least 3 waypoints")
        seg = np.diff(np.vstack([P, P[:1]]) if closed else P, axis=0)
        lens = np.hypot(seg[:, 0], seg[:, 1])
        if np.any(lens < 1e-9):
            raise ValueError("consecutive waypoints must differ")
        u = seg / lens[:, None]
        m = len(P)
        corners = range(m) if closed else range(1, m - 1)
        # per corner i: tangent length d_i, turn angle, arc centre
        d = np.zeros(m)
        turn = np.zeros(m)
        for i in corners:
            a, b = u[i - 1], u[i % len(u)]
            ang = math.atan2(a[0] * b[1] - a[1] * b[0], float(a @ b))
            turn[i] = ang
            d[i] = radius * math.tan(abs(ang) / 2.0)
        pieces = []  # (kind, length, data)
        nseg = len(u)
        for k in range(nseg):
            i0, i1 = k, (k + 1) % m
            start = P[i0] + d[i0] * u[k]
            straight = lens[k] - d[i0] - d[i1]
            if straight < -1e-9:
                raise ValueError(f"corner radius {radius} m too large for segment {k} ({lens[k]:.3g} m)")
            pieces.append(("line", max(straight, 0.0), (start, u[k])))
            if (closed or i1 < m - 1) and abs(turn[i1]) > 1e-12 and radius > 0:
                a = u[k]
                sgn = 1.0 if turn[i1] > 0 else -1.0
                nrm = np.array([-a[1], a[0]]) * sgn  # towards the centre
                p_in = P[i1] - d[i1] * a
                centre = p_in + radius * nrm
                phi0 = math.atan2(p_in[1] - centre[1], p_in[0] - centre[0])
                pieces.append(("arc", radius * abs(turn[i1]), (centre, phi0, sgn)))
        self.radius = radius
        self.closed = closed
        self.pieces = pieces
        self.lengths = np.array([p[1] for p in pieces])
        self.edges = np.concatenate([[0.0], np.cumsum(self.lengths)])
        self.length = float(self.edges[-1])

    def point(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) at arc lengths s (m); closed paths wrap, open ones clamp to their ends."""
        s = np.asarray(s, dtype=float)
        s = np.mod(s, self.length) if self.closed else np.clip(s, 0.0, self.length)
        x = np.empty_like(s)
        y = np.empty_like(s)
        idx = np.clip(np.searchsorted(self.edges, s, side="right") - 1, 0, len(self.pieces) - 1)
        for k, (kind, _, data) in enumerate(self.pieces):
            sel = idx == k
            if not np.any(sel):
                continue
            ds = s[sel] - self.edges[k]
            if kind == "line":
                p0, a = data
                x[sel] = p0[0] + a[0] * ds
                y[sel] = p0[1] + a[1] * ds
            else:
                c, phi0, sgn = data
                phi = phi0 + sgn * ds / self.radius
                x[sel] = c[0] + self.radius * np.cos(phi)
                y[sel] = c[1] + self.radius * np.sin(phi)
        return x, y
