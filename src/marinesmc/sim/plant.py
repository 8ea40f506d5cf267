"""A simulated vehicle driven from outside, one control period at a time.

    plant = marinesmc.Plant("tugal2022-circle.pid")         # any scenario: vehicle, waves, sensors, actuators
    ctrl = marinesmc.Controller.from_scenario("tugal2022-circle.pid")
    m = plant.reset()                                       # the measurement at t = 0
    while not plant.done:
        cmd = ctrl.step(m.t, m.eta, m.nu)
        m = plant.step(cmd.tau_limited)                     # or plant.step(cmd.pwm) with input="pwm"
    last = ctrl.step(m.t, m.eta, m.nu)                      # the command at the final instant
    result = plant.result(final_command=last.tau_limited)   # a Result with simulate()'s samples

``Plant`` is the scenario's closed loop with the controller taken out: the same compiled loop steps
the same vehicle in the same disturbance, measures it through the same sensor model (delay, noise,
dropout, faults, seeded identically) and applies the command through the same actuators (delay, lag,
rate limit, thruster chain). The MAVLink simulator (:mod:`marinesmc.bridges.mavlink`) and the Gymnasium
environment (:mod:`marinesmc.bridges.gym`) are built on it.

**Timing.** :meth:`step` holds the command over one control period ``Tc`` and returns the
measurement that the controller has at the next control instant. Fed the commands of
:class:`~marinesmc.sim.runtime.Controller` this reproduces the scenario's offline run (to rounding):

- a measurement with a sensor delay of d >= 1 samples is the loop's own, taken with d - 1 samples of
  delay one period earlier, which is the sample a loop with delay d reads now;
- a measurement without delay, noise, dropout or faults (and a measured, not differenced, velocity)
  is the true state now;
- any other measurement (no delay but noise, dropout, faults or differencing) is one period late:
  ``Plant.latency`` says so per signal and the provenance records it;
- with delay jitter (a ``delay_jitter`` fault) the jitter is drawn at the loop's own reads, one period
  early: ``Plant.inexact`` and the provenance say so.

Under path-following guidance the logged ``eta_ref`` is the scenario's reference, not the guidance's
(which the controller computes); the provenance says so.

**Inputs.** ``input="wrench"`` (default): the command is the plant input (body wrench in N, N m, or
the vehicle's input channels) and goes through the scenario's actuators as a controller's would.
``input="pwm"``: the command is one PWM pulse width per thruster (us, the order of
``Plant.thrusters``), turned into thrust by the scenario's thruster model (plant dead band, forward
and reverse maxima; the quadratic model by its normalised command) and into the wrench by T, then
delayed (``actuators.delay``) and lagged or rate limited like any input. Thrust dynamics
(``thrusters.lag``) and thruster faults act inside the allocation chain and are refused there.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from marinesmc.errors import ScenarioError
from marinesmc.sim.result import Result


@dataclass(frozen=True)
class Measurement:
    """What the vehicle's sensors deliver at time ``t`` (s, scenario time): ``eta`` the pose (earth
    frame, NED: m, rad), ``nu`` the body velocity (m/s, rad/s)."""

    t: float
    eta: np.ndarray
    nu: np.ndarray


class Plant:
    """The vehicle, environment, sensors and actuators of a scenario, stepped by :meth:`step`."""

    def __init__(self, scenario: Any, overrides: dict[str, Any] | None = None, input: str = "wrench"):
        from marinesmc.scenario.ids import load_scenario
        from marinesmc.scenario.schema import Scenario
        from marinesmc.sim.build import build

        if input not in ("wrench", "pwm"):
            raise ScenarioError("input", f"must be wrench or pwm, got {input!r}")
        sc = scenario if isinstance(scenario, Scenario) and not overrides else load_scenario(scenario, overrides)
        if sc.fleet is not None:
            raise ScenarioError("fleet", "a Plant is one vehicle: give one vessel's scenario")
        self.scenario = sc
        self.input = input
        d = sc.to_dict()
        de, dn = sc.sensors.delay.eta, sc.sensors.delay.nu
        # the controller's DOFs decide the thruster allocation (an underactuated vehicle allocates only those);
        # under guidance they are named by the speeds along the path (u, v for x, y): the same channels
        dofs = sc.controller.dofs
        if dofs is not None and sc.guidance is not None:
            from marinesmc.vehicles import model_info

            info = model_info(sc.vehicle.model)
            speed = {v: p for p, v in zip(info.dof, info.vel, strict=True) if p in ("x", "y")}
            dofs = [speed.get(x, x) for x in dofs]
        d["controller"] = {"kind": "external", "dofs": dofs}
        d["observer"] = {"kind": "none"}
        d["guidance"] = None  # path following belongs to the controller
        d["sensors"]["delay"] = {"eta": max(de - 1, 0), "nu": max(dn - 1, 0)}
        inner = load_scenario(d)
        b = build(inner)
        #: where the measurements are not those of the scenario's own loop, and why (empty: they are)
        self.inexact: list[str] = []
        if any(f.kind == "delay_jitter" for f in sc.faults):
            self.inexact.append("delay_jitter: the loop draws the jitter at its own (one period earlier) reads")
        s = sc.sensors

        def faulted(sig: str) -> bool:  # a sensor fault or a delay jitter on this signal
            for f in sc.faults:
                if f.kind == "delay_jitter" and sig in f.signals:
                    return True
                if f.kind.startswith("sensor_"):
                    chans = [f.channels] if isinstance(f.channels, str) else f.channels
                    if any(c.split(".")[0] == sig for c in chans):
                        return True
            return False

        ideal_eta = not (s.noise.eta or s.dropout.eta or faulted("eta"))
        ideal_nu = not (s.noise.nu or s.dropout.nu or faulted("nu") or s.velocity == "differenced")
        #: how late each measurement is compared with the scenario's own loop (control periods)
        self.latency = {"eta": 0 if de >= 1 or ideal_eta else 1, "nu": 0 if dn >= 1 or ideal_nu else 1}
        self._truth = (de == 0 and ideal_eta, dn == 0 and ideal_nu)
        self.thrusters = tuple(b.thruster_names)
        n_u = len(b.nominal.info.inputs)
        if input == "pwm":
            if not self.thrusters:
                raise ScenarioError("input", "pwm needs a thruster chain (actuators.thrusters); this scenario "
                                             "takes the plant input itself: use input='wrench'")
            th = sc.actuators.thrusters
            if th.lag != "none":
                raise ScenarioError("actuators.thrusters.lag", "must be none with PWM input (the thrust dynamics "
                                                               "act inside the allocation chain)")
            from marinesmc.stages.faults import ActuatorFault

            bad = [f.kind for f in sc.faults if isinstance(f, ActuatorFault)]
            if bad:
                raise ScenarioError("faults", f"{bad[0]} acts inside the allocation chain: not with PWM input")
            self._tp = b.thruster_params.copy()
            # the plant takes the wrench the thrusters deliver: no allocation, no limits on it
            b = dataclasses.replace(b, thruster_params=np.zeros(0), thruster_names=[], ctrl_chain=np.zeros(0),
                                    u_lo=np.full(n_u, -np.inf), u_hi=np.full(n_u, np.inf))
            self._w = np.zeros(n_u)
            self._f = np.zeros(len(self.thrusters))
        self._built = b
        self.dof = b.nominal.info.dof
        self.vel = b.nominal.info.vel
        self.inputs = b.nominal.info.inputs
        self.Tc = b.Tc
        self.n_steps = b.n_steps
        self.n = b.nominal.n
        self._n_u = n_u
        self.reset()
        self._run.compiled()  # compiled (or loaded) now, not at the first step
        if input == "pwm":
            from marinesmc.stages.thrusters import thrust_wrench_of_pwm

            thrust_wrench_of_pwm(self._tp, np.full(len(self.thrusters), 1500.0), self._f, self._w)

    @property
    def built(self) -> Any:
        """The built blocks of the plant's loop (:class:`marinesmc.sim.build.Built`; its controller is the
        outside one)."""
        return self._built

    @property
    def command_size(self) -> int:
        """Values per command: one per input channel (wrench) or per thruster (pwm)."""
        return len(self.thrusters) if self.input == "pwm" else self._n_u

    @property
    def t(self) -> float:
        """Scenario time of the next control instant (s)."""
        return self.k * self.Tc

    @property
    def done(self) -> bool:
        """True once the scenario's duration is reached (no further step)."""
        return self.k >= self.n_steps

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The true (eta, nu) now (earth-frame pose, body velocity)."""
        x = self._run.x
        return x[:self.n].copy(), x[self.n:].copy()

    def reset(self) -> Measurement:
        """Back to the scenario's initial state (the same seeded noise, waves and faults); returns the
        measurement at t = 0."""
        from marinesmc.sim.runner import Runner

        b = self._built
        self._run = Runner(b)
        self.k = 0
        n = self.n
        x0 = b.x0
        eta = x0[:n].copy()
        nu = x0[n:].copy()
        if b.noise_eta.shape[0]:
            eta += b.noise_eta[0]
        if b.noise_nu.shape[0]:
            nu += b.noise_nu[0]
        if b.faults.sensors:  # faults active at t = 0 (on a copy of their state: the loop starts its own)
            from marinesmc.stages.faults import sensor_faults

            sensor_faults(0, 0.0, b.faults.fp, b.faults.fs.copy(), b.faults.rnd, eta, nu)
        self._commands: list[np.ndarray] = []
        self._meas: list[tuple[np.ndarray, np.ndarray]] = [(eta, nu)]
        self._final_logged = False
        return Measurement(0.0, eta.copy(), nu.copy())

    def step(self, command: Any) -> Measurement:
        """Hold ``command`` (plant input, or PWM per thruster in us) over one control period; return the
        measurement at the next control instant. Raises NumericalError where the plant fails, ValueError
        on a command of the wrong size or not finite, RuntimeError past the scenario's duration."""
        if self.done:
            raise RuntimeError(f"the scenario ends at {self.n_steps * self.Tc:g} s: reset() starts again")
        c = self._command(command)
        self._commands.append(c.copy())
        run = self._run
        n_u, n = self._n_u, self.n
        self._hold(c)
        run.step(self.k, self.k + 1)
        self.k += 1
        # the block's copy of the loop's measurement, or the true state where the sensor is ideal
        eta = (run.x[:n] if self._truth[0] else run.cs[n_u:n_u + n]).copy()
        nu = (run.x[n:] if self._truth[1] else run.cs[n_u + n:n_u + 2 * n]).copy()
        self._meas.append((eta, nu))
        return Measurement(self.k * self.Tc, eta.copy(), nu.copy())

    def _command(self, command: Any) -> np.ndarray:
        """A command as float64, checked: its size (one value per input channel, or per thruster for PWM) and
        finite values (ValueError otherwise)."""
        c = np.asarray(command, dtype=np.float64).reshape(-1)
        if c.shape[0] != self.command_size:
            what = f"PWM per thruster ({', '.join(self.thrusters)})" if self.input == "pwm" else \
                f"one per input channel ({', '.join(self.inputs)})"
            raise ValueError(f"a command has {self.command_size} values, {what}; got {c.shape[0]}")
        if not np.all(np.isfinite(c)):
            raise ValueError(f"the command is not finite: {c.tolist()}")
        return c

    def _hold(self, c: np.ndarray) -> None:
        """Hand the command to the loop's outside controller (PWM through the thruster model first)."""
        n_u = self._n_u
        if self.input == "pwm":
            from marinesmc.stages.thrusters import thrust_wrench_of_pwm

            thrust_wrench_of_pwm(self._tp, c, self._f, self._w)
            self._run.cs[:n_u] = self._w
        else:
            self._run.cs[:n_u] = c

    def result(self, final_command: Any = None) -> Result:
        """The run so far as a :class:`Result`: the true state, the scenario's reference, the
        measurement the controller had at each control instant (``eta_meas``, ``nu_meas``), the plant
        input the loop received (``tau_cmd``; with PWM input the thrusters' wrench) and delivered
        (``tau_applied``), the true disturbance; with PWM input the PWM per thruster as internals
        ``thruster.pwm.<name>``. Rows are the control instants 0 .. k-1 of the k steps taken (every
        ``timing.log_every``-th) and, once the run is :attr:`done`, the final instant too, as in
        :func:`marinesmc.simulate`: there the command is ``final_command`` (the controller's command at
        the last measurement, which no step holds; default: the last command held again, which the
        provenance records). The final instant is logged once: a later ``final_command`` is ignored."""
        if self.done and not self._final_logged and self.k > 0:
            c = self._commands[-1] if final_command is None else self._command(final_command)
            self._commands.append(c.copy())
            self._final_command = "given" if final_command is not None else "the last command held again"
            self._hold(c)
            self._run.step(self.n_steps, self.n_steps + 1)
            self._final_logged = True
        res = self._run.result()
        rows = res.t.shape[0]
        every = self.scenario.timing.log_every
        idx = np.arange(rows) * every
        eta_m = np.array([self._meas[i][0] for i in idx])
        nu_m = np.array([self._meas[i][1] for i in idx])
        internals = dict(res.internals)
        if self.input == "pwm":
            cmds = np.array(self._commands).reshape(-1, len(self.thrusters))
            for j, nm in enumerate(self.thrusters):
                internals[f"thruster.pwm.{nm}"] = cmds[idx, j].copy()
        prov = dict(res.provenance)
        prov["scenario"] = self.scenario.to_dict()
        prov["plant"] = {"input": self.input, "latency_periods": dict(self.latency), "inexact": list(self.inexact),
                         "eta_ref": "the scenario's reference" + (
                             " (not the path-following guidance's: that belongs to the controller)"
                             if self.scenario.guidance is not None else ""),
                         "loop_scenario": self._built.scenario.to_dict(), "steps": self.k,
                         "final_command": self._final_command if self._final_logged else None}
        return dataclasses.replace(res, eta_meas=eta_m, nu_meas=nu_m, internals=internals, provenance=prov)


def plant_from(scenario: Any, overrides: dict[str, Any] | None = None, input: str | None = None) -> Plant:
    """A Plant whose input is the scenario's natural command: PWM with a thruster chain (unless
    ``input`` says otherwise), the plant input without."""
    from marinesmc.scenario.ids import load_scenario
    from marinesmc.scenario.schema import Scenario

    sc = scenario if isinstance(scenario, Scenario) and not overrides else load_scenario(scenario, overrides)
    if input is None:
        input = "pwm" if sc.actuators.thrusters is not None and sc.actuators.thrusters.lag == "none" else "wrench"
    return Plant(sc, input=input)

