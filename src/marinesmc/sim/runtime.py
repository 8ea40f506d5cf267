"""A controller to run on a real vehicle: the scenario's controller and observer, stepped by hand.

    ctrl = marinesmc.Controller.from_scenario("bluerov2-pid-circle")
    ctrl.reset()
    while running:                                  # e.g. at 30 Hz
        eta, nu = read_navigation()                 # NED pose (m, rad), body velocity (m/s, rad/s)
        cmd = ctrl.step(t, eta, nu)                 # ref defaults to the scenario's reference at t
        send(cmd.pwm if cmd.pwm is not None else cmd.tau)

``step`` calls the same compiled control update as the simulator's loop (:mod:`marinesmc.sim.control`):
fed the measurements the loop logged, it returns the loop's commands bit for bit. Call it once per
control period ``Tc`` of the scenario (``1 / timing.control_rate_hz``): the observer and the integral
and fractional terms advance by Tc per call. Memory is bounded for a run of any length: a fractional
controller keeps its window; full fractional memory is refused without a ``duration``.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass
from typing import Any

import numpy as np

from marinesmc.errors import ScenarioError

#: the arguments of the compiled one-call step (:func:`marinesmc.sim.control.runtime_step`) after
#: ``(t, eta_in, nu_in, own_ref)``, by the names of its parameters: the control period Tc (s), the nominal model's
#: packed parameters and need mask, the angle flags, the controller's copies of the measurement (NED pose: m, rad;
#: body velocity: m/s, rad/s) and reference (earth frame), the blocks' parameters and state, the input limits and
#: commands (units of the inputs), the disturbance estimate (frame of nu), the internals, the nominal model's
#: matrices and vectors and scratch, the reference's terms and table, the potential field and guidance parameters
#: and state, the thruster chain's parameters, state and outputs, the controller's model of that chain, the limited
#: and deliverable input, the chains' scratch and ``out`` (see :class:`Controller`)
ControllerArgs = namedtuple(
    "ControllerArgs", "Tc pn need ang eta nu r rd rdd cp cs op os u_lo u_hi u_cmd u_sat dhat internals MX VC W Ws "
    "ref_terms ref_tab_t ref_tab_c ref_tab_mask heading ix iy ipsi ap apf_obs apf_st gp gst eta_g tp w6 u_raw f_thr "
    "pwm xs tc tcx u_lim u_dlv Wt out")


@dataclass(frozen=True)
class Command:
    """One control update's output.

    ``tau``: the controller's plant input before saturation (body wrench: N, N m, or the vehicle's
    input channels); ``tau_limited``: after the per-channel limits (what is sent); ``tau_deliverable``: what
    the controller's model of its actuators delivers for it (the input its observer and anti-windup were
    given: with thrusters, after allocation, per-thruster limits, dead zone, thrust curve and lag; else
    ``tau_limited``). With thrusters: ``thrust`` (N per thruster, from the thruster model at the PWM sent), ``u``
    (normalised command per thruster, clipped to [-1, 1]), ``u_raw`` (before clipping) and ``pwm``
    (us, after the inverse dead zone); otherwise None. ``internals``: the controller's logged
    internals by name (surface values, adaptive gains, ...)."""

    t: float
    tau: np.ndarray
    tau_limited: np.ndarray
    thrust: np.ndarray | None
    u: np.ndarray | None
    u_raw: np.ndarray | None
    pwm: np.ndarray | None
    internals: dict[str, float]
    tau_deliverable: np.ndarray | None = None


class Controller:
    """The controller and observer of a scenario as an object with ``reset`` and ``step``."""

    def __init__(self, built: Any, duration: float | None = None):
        from marinesmc.sim.control import runtime_step

        b = built
        self._b = b
        nom = b.nominal
        self.scenario = b.scenario
        self.dof = nom.info.dof
        self.inputs = nom.info.inputs
        self.Tc = b.Tc
        self.n = nom.n
        pk = b.ctrl_packed
        if pk.capacity is not None and pk.rebase is None and duration is None:
            raise ScenarioError("controller", f"{pk.unbounded or 'the controller state grows with every step'}; "
                                "or give Controller.from_scenario(..., duration=T) for a run of at most T s")
        self._capacity = pk.capacity
        self._rebase = pk.rebase
        self._fn = runtime_step(b.controller, b.observer, nom.structure, guided=b.guidance_params.shape[0] > 0,
                                chain=b.ctrl_chain.shape[0] > 0)
        self._need = int(b.controller.need_mask | b.observer.need_mask)
        self._pn = nom.pack()
        self._ang = np.asarray(nom.info.angles, dtype=np.int64)
        self._u_lo, self._u_hi = b.u_lo, b.u_hi
        n, n_u = self.n, len(self.inputs)
        self._eta = np.zeros(n)
        self._nu = np.zeros(n)
        self._r, self._rd, self._rdd = np.zeros(n), np.zeros(n), np.zeros(n)
        self._u_cmd, self._u_sat = np.zeros(n_u), np.zeros(n_u)
        self._dhat = np.zeros(n)
        self._internals = np.zeros(max(1, len(b.internal_names)))
        from marinesmc.vehicles.base import model_view

        self._MX, self._VC = model_view(self._pn, nom.structure)
        self._W, self._Ws = np.zeros((5, n)), np.zeros((n, n))
        self._ref = b.reference.arrays()
        self._apf = b.apf_params
        self._gp = b.guidance_params
        self._eta_g = np.zeros(n)
        self._tp = b.thruster_params
        m = len(b.thruster_names)
        self.thrusters = tuple(b.thruster_names)
        self._w6 = np.zeros(n_u)
        self._thr = (np.zeros(max(m, 1)), np.zeros(max(m, 1)), np.zeros(max(m, 1)))
        self._m = m
        self._u_lim, self._u_dlv = np.zeros(n_u), np.zeros(n_u)
        self._Wt = np.zeros((m + 9, max(m, 1)))  # the thruster chains' scratch
        self._names = tuple(b.internal_names)
        # out = [tau, tau_limited, tau_deliverable, thrust, u, u_raw, pwm, internals] (see
        # marinesmc.sim.control.runtime_step)
        self._out = np.zeros(3 * n_u + 4 * m + len(self._names))
        self.reset()

    @classmethod
    def from_scenario(cls, scenario: Any, overrides: dict[str, Any] | None = None,
                      duration: float | None = None) -> Controller:
        """Build from a Scenario, a built-in id, a file path or plain data (plus dotted overrides).
        ``duration`` (s) bounds a controller whose state grows without bound (full fractional memory)."""
        from marinesmc.scenario.ids import load_scenario
        from marinesmc.scenario.schema import Scenario
        from marinesmc.sim.build import build

        if not isinstance(scenario, Scenario) or overrides or duration is not None:
            over = dict(overrides or {})
            if duration is not None:
                over["timing.duration"] = float(duration)
            scenario = load_scenario(scenario, over or None)
        return cls(build(scenario), duration=duration)

    def reset(self, t0: float = 0.0) -> None:
        """Start again: the controller's and observer's initial state (the observer initialises itself
        from the first measurement), the reference filter of a potential field, step count zero.

        ``t0`` (s) is the time on the caller's clock at which the scenario starts: :meth:`step` and
        :meth:`reference` take times on that clock and evaluate the scenario at ``t - t0`` (so
        ``reset(time.monotonic())`` lets a loop pass ``time.monotonic()`` itself)."""
        if not math.isfinite(t0):
            raise ValueError(f"t0 must be a finite time in seconds, got {t0}")
        from marinesmc.stages.avoidance import AS_LEN

        b = self._b
        self._cs = b.ctrl_state.copy()
        self._os = b.obs_state.copy()
        self._apf_state = np.zeros(AS_LEN)
        self._obstacles = np.ascontiguousarray(b.apf_obstacles.copy())
        from marinesmc.stages.guidance import GS_LEN

        self._gst = np.zeros(GS_LEN if self._gp.shape[0] else 0)
        from marinesmc.stages.thrusters import XS_PER_THRUSTER

        # the chain's state (its last allocation) and the controller's model of it (lag states, allocation)
        self._xs = np.zeros(XS_PER_THRUSTER * self._m)
        self._chain_x = np.zeros(XS_PER_THRUSTER * self._m if b.ctrl_chain.shape[0] else 0)
        self._t0 = float(t0)
        self._last_t = -math.inf
        self._steps = 0
        terms, tab_t, tab_c, tab_mask, heading, ix, iy, ipsi = self._ref
        f_thr, u_raw, pwm = self._thr
        self._head = ControllerArgs(
            self.Tc, self._pn, self._need, self._ang, self._eta, self._nu, self._r, self._rd, self._rdd,
            b.ctrl_params, self._cs, b.obs_params, self._os, self._u_lo, self._u_hi, self._u_cmd, self._u_sat,
            self._dhat, self._internals, self._MX, self._VC, self._W, self._Ws, terms, tab_t, tab_c, tab_mask,
            heading, ix, iy, ipsi, self._apf, self._obstacles, self._apf_state, self._gp, self._gst, self._eta_g,
            self._tp, self._w6, u_raw, f_thr, pwm, self._xs, b.ctrl_chain, self._chain_x, self._u_lim, self._u_dlv,
            self._Wt, self._out)


    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The scenario's reference (eta_d, eta_d', eta_d'') at time t (s, the caller's clock; scenario
        time t - t0 of :meth:`reset`), shifted by the potential field where the scenario has one (which
        advances its filter by one period). A time that is not finite is a ValueError."""
        from marinesmc.stages.avoidance import apf_apply
        from marinesmc.stages.reference import ref_eval

        if not math.isfinite(float(t)):
            raise ValueError(f"reference time t = {t} s must be finite")
        t = float(t) - self._t0
        terms, tab_t, tab_c, tab_mask, heading, ix, iy, ipsi = self._ref
        ref_eval(float(t), terms, tab_t, tab_c, tab_mask, heading, ix, iy, ipsi, self._r, self._rd, self._rdd)
        if self._apf.shape[0] > 0:
            apf_apply(float(t), self.Tc, self._apf, self._obstacles, self._apf_state, heading, ix, iy, ipsi,
                      self._r, self._rd, self._rdd)
        return self._r, self._rd, self._rdd

    def step(self, t: float, eta: Any, nu: Any, ref: Any = None) -> Command:
        """One control update at time t (s, the caller's clock: scenario time t - t0 of :meth:`reset`)
        from the measured pose ``eta`` (NED, zyx Euler angles: m, rad) and body velocity ``nu`` (m/s,
        rad/s). ``ref``: None (the scenario's reference at t), a pose eta_d, or a tuple (eta_d, eta_d',
        eta_d'') in the earth frame. A time that is not finite, or earlier than the last step's, is a
        ValueError (the controller's state assumes one period Tc between steps)."""
        t = float(t)
        if not math.isfinite(t) or t < self._last_t:
            raise ValueError(f"step time t = {t} s must be finite and not before the last step's "
                             f"({self._last_t} s); reset() starts again")
        n = self.n
        e = np.ascontiguousarray(eta, dtype=np.float64)
        v = np.ascontiguousarray(nu, dtype=np.float64)
        if e.shape != (n,) or v.shape != (n,):
            raise ValueError(f"eta and nu need {n} values each ({', '.join(self.dof)}); got {e.shape}, {v.shape}")
        if ref is not None and self._gp.shape[0]:
            raise ValueError("this scenario's guidance makes the reference from the path: step() takes no ref")
        if ref is not None:
            if isinstance(ref, tuple):
                self._r[:], self._rd[:], self._rdd[:] = (np.asarray(x, dtype=np.float64) for x in ref)
            else:
                self._r[:] = np.asarray(ref, dtype=np.float64)
                self._rd[:] = 0.0
                self._rdd[:] = 0.0
        if self._capacity is not None and self._steps >= self._capacity:
            if self._rebase is None:
                raise RuntimeError(f"the controller's state is sized for {self._capacity} steps "
                                   f"({self._capacity * self.Tc:g} s); build it with a longer duration")
            self._steps = int(self._rebase(self._b.ctrl_params, self._cs))  # the block's step count after it
        finite = self._fn(t - self._t0, e, v, ref is not None, *self._head)
        self._last_t = t
        self._steps += 1
        out = self._out.copy()
        n_u = self._u_cmd.shape[0]
        if not finite:
            raise FloatingPointError(f"the controller's input is not finite at t = {t:g} s: {out[:n_u].tolist()}")
        m = self._m
        c = 3 * n_u
        thrust = u = u_raw = pwm = None
        if m:
            thrust, u, u_raw, pwm = (out[c + i * m:c + (i + 1) * m] for i in range(4))
            c += 4 * m
        return Command(t, out[:n_u], out[n_u:2 * n_u], thrust, u, u_raw, pwm,
                       dict(zip(self._names, out[c:].tolist(), strict=True)), out[2 * n_u:3 * n_u])

    @property
    def guidance(self) -> dict[str, float]:
        """The path-following signals of the last step (see marinesmc.stages.guidance.LOG_NAMES; empty without
        guidance): cross_track (m), along_track (m), segment, los_angle (rad), speed_ref (m/s), integral."""
        from marinesmc.stages.guidance import LOG_NAMES, LOG_STATE

        if not self._gp.shape[0]:
            return {}
        return {nm: float(self._gst[i]) for nm, i in zip(LOG_NAMES, LOG_STATE, strict=True)}

    @property
    def built(self) -> Any:
        """The controller's built blocks (:class:`marinesmc.sim.build.Built`): its scenario, its input limits
        ``u_lo``/``u_hi`` (units of the inputs), parameters and potential field."""
        return self._b

    @property
    def tracked_reference(self) -> np.ndarray:
        """The reference eta_d the last step tracked (earth frame: m, rad), after the potential field and the
        guidance; a copy."""
        return self._r.copy()

    @property
    def disturbance_estimate(self) -> np.ndarray:
        """The observer's last estimate d_hat (frame of nu; zeros without an observer)."""
        return self._dhat.copy()
