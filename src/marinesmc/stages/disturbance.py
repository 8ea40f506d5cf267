"""External disturbances: per-channel sums of sinusoids, constants/steps and tables.

The disturbance ``d`` enters the plant as ``M nu_dot + n = B_u u + d``. Channels are named by
the vehicle's DOF (``x``, ``y``, ``z``, ``phi``, ``theta``, ``psi``): in the body frame channel
``x`` is the surge force X (N), ``phi`` the roll moment K (N*m), and so on; for the hydrofoil
the channels ``z``, ``theta`` are generalised accelerations (m/s^2, rad/s^2).

A disturbance given in the earth frame is a generalised earth-frame force tau_eta and is mapped
into the body by ``d = J(eta)^T tau_eta`` (power-consistent). The ground truth logged by the
simulator is always the body-frame ``d`` that reached the plant.

Term rows ``[channel, kind, a, b, c, t_on, t_off]``, active for ``t_on <= t < t_off``:
``CONST``: a; ``COS``: a*cos(b*t + c) (b in rad/s, c in rad). Tables are linearly interpolated
and zero outside their time span.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from marinesmc.stages.reference import table_segment

CONST = 0
COS = 1

FRAME_BODY = 0
FRAME_EARTH = 1


@njit(cache=True, _nrt=False)
def dist_eval(t: float, terms: np.ndarray, tab_t: np.ndarray, tab_y: np.ndarray, out: np.ndarray) -> None:
    """Fill out with the disturbance at time t in the frame it was given in."""
    n = out.shape[0]
    for i in range(n):
        out[i] = 0.0
    last_ph = math.nan
    c = 1.0
    for k in range(terms.shape[0]):
        if t < terms[k, 5] or t >= terms[k, 6]:
            continue
        i = int(terms[k, 0])
        if int(terms[k, 1]) == CONST:
            out[i] += terms[k, 2]
        else:
            ph = terms[k, 3] * t + terms[k, 4]
            if ph != last_ph:  # consecutive terms with the same phase share the cosine
                c = math.cos(ph)
                last_ph = ph
            out[i] += terms[k, 2] * c
    nk = tab_t.shape[0]
    if nk > 1 and t >= tab_t[0] and t <= tab_t[nk - 1]:
        seg = table_segment(tab_t, t)
        if seg > nk - 2:
            seg = nk - 2
        w = (t - tab_t[seg]) / (tab_t[seg + 1] - tab_t[seg])
        for i in range(n):
            out[i] += (1.0 - w) * tab_y[seg, i] + w * tab_y[seg + 1, i]


class CompiledDisturbance:
    """Arrays handed to :func:`dist_eval` (built from a scenario's ``disturbance`` section)."""

    def __init__(self, n: int, frame: int = FRAME_BODY):
        self.n = n
        self.frame = frame
        self.terms: list[list[float]] = []
        self.tab_t = np.zeros(0)
        self.tab_y = np.zeros((0, n))

    def const(self, i: int, value: float, t_on: float = -np.inf, t_off: float = np.inf) -> None:
        self.terms.append([i, CONST, value, 0.0, 0.0, t_on, t_off])

    def cos(self, i: int, amplitude: float, omega: float, phase: float,
            t_on: float = -np.inf, t_off: float = np.inf) -> None:
        self.terms.append([i, COS, amplitude, omega, phase, t_on, t_off])

    def table(self, t: np.ndarray, y: np.ndarray) -> None:
        self.tab_t = np.asarray(t, float)
        self.tab_y = np.asarray(y, float).reshape(len(self.tab_t), self.n)

    def arrays(self) -> tuple:
        terms = np.array(self.terms, dtype=np.float64).reshape(-1, 7)
        return (
            int(self.frame),
            np.ascontiguousarray(terms),
            np.ascontiguousarray(self.tab_t, dtype=np.float64),
            np.ascontiguousarray(self.tab_y, dtype=np.float64),
        )

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        """The disturbance at times t, in its own frame (for plots and tests)."""
        _, terms, tt, ty = self.arrays()
        t = np.atleast_1d(np.asarray(t, float))
        out = np.zeros((len(t), self.n))
        w = np.zeros(self.n)
        for k, tk in enumerate(t):
            dist_eval(float(tk), terms, tt, ty, w)
            out[k] = w
        return out
