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
from typing import Annotated, Literal

import numpy as np
from numba import njit
from pydantic import model_validator

from marinesmc.errors import ScenarioError
from marinesmc.sections import Section, Unit
from marinesmc.stages.reference import table_segment, window
from marinesmc.stages.waves import WaveSpec, wave_terms
from marinesmc.vehicles.models import Vehicle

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
        """Add a constant ``value`` on channel ``i`` (N, N m, or the channel's unit), active for
        t_on <= t < t_off (s)."""
        self.terms.append([i, CONST, value, 0.0, 0.0, t_on, t_off])

    def cos(self, i: int, amplitude: float, omega: float, phase: float,
            t_on: float = -np.inf, t_off: float = np.inf) -> None:
        """Add ``amplitude * cos(omega t + phase)`` on channel ``i`` (omega in rad/s, phase in rad), active for
        t_on <= t < t_off (s)."""
        self.terms.append([i, COS, amplitude, omega, phase, t_on, t_off])

    def table(self, t: np.ndarray, y: np.ndarray) -> None:
        """Set the table: sample times ``t`` (s, increasing) and values ``y`` (len(t) x n, one column per
        channel), linearly interpolated and zero outside [t[0], t[-1]]; replaces any earlier table."""
        self.tab_t = np.asarray(t, float)
        self.tab_y = np.asarray(y, float).reshape(len(self.tab_t), self.n)

    def arrays(self) -> tuple:
        """``(frame, terms, tab_t, tab_y)``: the frame flag (FRAME_BODY or FRAME_EARTH) and the contiguous
        float64 arrays :func:`dist_eval` takes (term rows m x 7, table times, table values)."""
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


# ---- the scenario's [disturbance] section
class DistTerm(Section):
    """One extra sinusoid of a disturbance channel: amplitude * f(frequency*t + phase), f = cos or sin, with
    amplitude in the channel's unit (N, N m, or m/s^2, rad/s^2), frequency in rad/s, phase in rad, active in
    [t_on, t_off) (s; None: the channel's window)."""

    amplitude: Annotated[float, Unit("{force}")]
    """Amplitude of this sinusoid, in the channel's generalised force (or acceleration) unit."""
    frequency: Annotated[float, Unit("rad/s")] = 0.0
    """Angular frequency omega of this sinusoid, amplitude * f(omega t + phase)."""
    phase: Annotated[float, Unit("rad")] = 0.0
    """Phase of this sinusoid at t = 0."""
    function: Literal["cos", "sin"] = "cos"
    """Waveform f of this sinusoid: ``"cos"`` cosine, ``"sin"`` sine."""
    t_on: Annotated[float | None, Unit("s")] = None
    """Time from which this term acts (inclusive); None: the channel's ``t_on``."""
    t_off: Annotated[float | None, Unit("s")] = None
    """Time at which this term stops (exclusive); None: the channel's ``t_off``."""

    @model_validator(mode="after")
    def _window(self) -> DistTerm:
        _check_window(self.t_on, self.t_off)
        return self


def _check_window(t_on: float | None, t_off: float | None) -> None:
    """A window [t_on, t_off) that holds no time would silently never apply: refused."""
    if t_on is not None and t_off is not None and not t_off > t_on:
        raise ValueError(f"t_off ({t_off:g} s) must be after t_on ({t_on:g} s)")


class DistChannel(Section):
    """offset + amplitude*f(frequency*t + phase) + sum(terms), with f = cos or sin, active in
    [t_on, t_off) (None = unbounded); each term may carry its own window."""

    offset: Annotated[float, Unit("{force}")] = 0.0
    """Constant part of the channel within its window (a step where ``t_on`` or ``t_off`` is set)."""
    amplitude: Annotated[float, Unit("{force}")] = 0.0
    """Amplitude of the channel's main sinusoid amplitude * f(frequency t + phase); 0: none."""
    frequency: Annotated[float, Unit("rad/s")] = 0.0
    """Angular frequency of the main sinusoid."""
    phase: Annotated[float, Unit("rad")] = 0.0
    """Phase of the main sinusoid at t = 0."""
    function: Literal["cos", "sin"] = "cos"
    """Waveform f of the main sinusoid: ``"cos"`` cosine, ``"sin"`` sine."""
    t_on: Annotated[float | None, Unit("s")] = None
    """Time from which the channel acts (inclusive); None: from the start."""
    t_off: Annotated[float | None, Unit("s")] = None
    """Time at which the channel stops (exclusive); None: never."""
    terms: list[DistTerm] = []
    """Further sinusoids added to the channel, each with its own amplitude, frequency, phase and window."""

    @model_validator(mode="after")
    def _window(self) -> DistChannel:
        _check_window(self.t_on, self.t_off)
        return self


class DistTable(Section):
    """A tabulated disturbance: sample times ``t`` (s, strictly increasing) and ``values`` per channel name (in
    the channel's unit), or a CSV ``file`` with a ``t`` column (read into t/values when the scenario loads);
    linearly interpolated, zero outside its time span."""

    t: Annotated[list[float] | None, Unit("s")] = None
    """Sample times of the table, strictly increasing."""
    values: Annotated[dict[str, list[float]] | None, Unit("{force}")] = None
    """Disturbance samples per channel name (DOF), one per sample time, in the channel's unit."""
    file: str | None = None
    """Path of a CSV file with a ``t`` column and one column per channel, read into ``t`` and ``values``."""


class DisturbanceSpec(Section):
    """The ``[disturbance]`` section: the external disturbance d on the plant, as per-DOF ``channels``
    (sinusoids and constants), an optional ``table`` and ``waves``, summed; given in the body frame (forces
    N, moments N m) or, with ``frame = "earth"``, as an earth-frame tau_eta mapped into the body by J^T."""

    frame: Literal["body", "earth"] = "body"
    """``"body"``: d is given in the body frame; ``"earth"``: given as an NED earth-frame tau_eta and mapped into
    the body by d = J(eta)^T tau_eta."""
    channels: dict[str, DistChannel] = {}
    """Constants, steps and sinusoids per channel, by the vehicle's DOF name (e.g. ``x``, ``psi``)."""
    table: DistTable | None = None
    """Tabulated disturbance, linearly interpolated and zero outside its time span."""
    waves: WaveSpec | None = None
    """Irregular sea from a wave spectrum, mapped to sinusoids on the channels and added to them."""


# ---- compile: section + vehicle -> arrays
def add_channels(dist: CompiledDisturbance, channels: dict, names: tuple[str, ...], field: str) -> None:
    """Add sinusoid and constant channels (``DistChannel`` by name; ``field`` names them in errors) to ``dist``."""
    for ch, c in channels.items():
        if ch not in names:
            raise ScenarioError(f"{field}.{ch}", f"unknown channel; allowed: {', '.join(names)}")
        i = names.index(ch)
        w = window(c.t_on, c.t_off)
        if c.offset != 0.0:
            dist.const(i, c.offset, *w)
        if c.amplitude != 0.0:
            ph = c.phase - (math.pi / 2 if c.function == "sin" else 0.0)
            dist.cos(i, c.amplitude, c.frequency, ph, *w)
        for term in c.terms:
            tw = window(term.t_on if term.t_on is not None else c.t_on,
                         term.t_off if term.t_off is not None else c.t_off)
            ph = term.phase - (math.pi / 2 if term.function == "sin" else 0.0)
            dist.cos(i, term.amplitude, term.frequency, ph, *tw)


def build_disturbance(spec: DisturbanceSpec, veh: Vehicle, seed: int) -> CompiledDisturbance:
    """Compile a scenario's ``[disturbance]`` section for the plant ``veh`` (whose coefficients map waves to
    forces; ``seed``: the scenario's, for the wave phases unless the waves give their own)."""
    names = veh.info.dof
    dist = CompiledDisturbance(len(names), FRAME_EARTH if spec.frame == "earth" else FRAME_BODY)
    add_channels(dist, spec.channels, names, "disturbance.channels")
    if spec.waves is not None:
        for ch, amp, om, ph in wave_terms(spec.waves, veh, seed):
            dist.cos(ch, amp, om, ph)
    if spec.table is not None:
        tab = spec.table
        y = np.zeros((len(tab.t), len(names)))
        for ch, v in tab.values.items():
            if ch not in names:
                raise ScenarioError(f"disturbance.table.values.{ch}", f"unknown channel; allowed: {', '.join(names)}")
            y[:, names.index(ch)] = v
        dist.table(np.asarray(tab.t, float), y)
    return dist
