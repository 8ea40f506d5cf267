"""Gymnasium environments: learn a residual on top of a scenario's controller (``marinesmc[gym]``).

    import gymnasium
    import marinesmc.bridges.gym                                    # registers marinesmc/Tracking-v0
    env = gymnasium.make("marinesmc/Tracking-v0")                   # the default scenario (below)
    env = gymnasium.make("marinesmc/Tracking-v0", scenario="bluerov2-pid-circle")
    # or, without the import: gymnasium.make("marinesmc.bridges.gym:marinesmc/Tracking-v0", scenario=...)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

    envs = marinesmc.bridges.gym.TrackingVectorEnv("tugal2022-circle.smc-tde", num_envs=8)
    # or gymnasium.make_vec("marinesmc/Tracking-v0", num_envs=8, scenario=...) (the same class): copies of one
    # scenario are stepped in one compiled call per step (envs.batched), equal bit for bit to single ones
    venv = marinesmc.bridges.gym.sb3_vec_env("bluerov2-6t-pid-circle", 32)   # Stable-Baselines3's VecEnv API

:class:`TrackingEnv` wraps any scenario (a built-in id, a study run ``STUDY.VARIANT``, a file, plain
data or a :class:`~marinesmc.scenario.load.Scenario`, plus dotted overrides) as one episode: the scenario's
vehicle, environment, sensors and actuators (a :class:`~marinesmc.sim.plant.Plant`) stepped once per
control period ``Tc``, its own controller and observer (a :class:`~marinesmc.sim.runtime.Controller`, the
*base controller*) computing a command at each instant, and the agent adding a residual to it.

**Default scenario.** Like every registered Gymnasium environment, ``gymnasium.make("marinesmc/Tracking-v0")``
(and ``make_vec``, ``TrackingEnv()``, ``TrackingVectorEnv()``) builds without arguments: the scenario is then
:data:`DEFAULT_SCENARIO`, the built-in ``bluerov2-6t-pid-circle`` (the standard 6-thruster BlueROV2 from the
shipped vehicle file ``bluerov2``, 1 m circle at 0.5 m depth, PID on x, y, z, psi at 30 Hz, plant at 990 Hz,
62.8 s: 1884 steps an episode). It is small and fast (no waves, no sensor delay) and has a thruster chain, so
the residual goes through allocation, thruster saturation and PWM; its roll and pitch are passive, so their
action entries have scale 0 (``residual_scale`` K = M = 0).

**Action** (``Box(-1, 1, (n_u,), float32)``, ``n_u`` the plant's input channels ``env.inputs``, e.g.
X, Y, Z, K, M, N): a normalised residual ``a``, clipped to [-1, 1], times ``residual_scale`` per
channel (units of the plant input: N, N m, or the vehicle's own inputs). The plant receives
``tau = tau_base + a * residual_scale`` where ``tau_base`` is the base controller's ``tau_limited``
(``base="none"``: no base controller, ``tau_base = 0`` and the action is the whole input). The plant
applies the sum through the scenario's actuators exactly as it would the controller's command:
delay, lag, rate limit, the per-channel limits and, with a thruster chain, allocation, thruster
saturation, PWM and thrust model (the Plant takes the wrench, so the residual goes through the
allocation). The default ``residual_scale`` is the most the actuators can deliver per channel: the
limit ``max(|lower|, |upper|)`` of ``actuators.limit``/``lower``/``upper`` where both are finite, else
(with a thruster chain) ``sum_j |T_ij| F_max,j``, the wrench of all thrusters at full thrust (113 N in
surge for the BlueROV2 Heavy, the same as the shipped limit); a channel with neither needs an explicit
``residual_scale`` (a ScenarioError says which). A passive channel (limits [0, 0]) has scale 0.

**Observation** (``Box(-inf, inf, (3 n,), dtype)``, float32 by default; names in ``env.obs_names``),
from what the controller has at control instant t::

    [ e_1 .. e_n,          e = eta_ref(t) - eta_meas(t), earth frame (NED, m / rad), angles wrapped to [-pi, pi)
      nu_1 .. nu_n,        nu_meas(t), the measured body velocity (m/s, rad/s)
      d_1 .. d_n ]         d_hat(t), the base controller's disturbance estimate (frame of nu; zeros without
                           an observer or with base="none")

``eta_ref`` is the reference the base controller tracked at t (a potential field's shift and a
path-following scenario's logged reference included); with ``base="none"`` the scenario's reference
(``Controller.reference``; path-following guidance then is refused). The measurements are the sensor
model's (delay, noise, dropout, faults), so the agent sees what the controller sees; as with any
:class:`~marinesmc.sim.plant.Plant`, a signal with noise, dropout, faults or differencing but no delay
arrives one period later than in the offline loop (``env.plant.latency``), a delayed or ideal one
exactly as there. The observation that ends an episode at the scenario's duration takes ``eta_ref``
from ``Controller.reference`` and the last d_hat (no control update is made past the scenario's end).

**Reward** (from the true pose, not the measurement), after the step to instant t:

    r = -sum_i w_i wrap(eta_ref,i(t) - eta_i(t))^2 - action_weight * sum_j a_j^2

with ``a`` the clipped normalised action, ``weights`` w (default 1 for the scenario's
``metrics.channels``, or for every DOF where it names none, 0 for the others; a number, a list of n or
a table by DOF name) and ``action_weight`` 0.01 by default.

**Episode end.** ``terminated`` where the plant fails numerically (NumericalError, or a base command
that is not finite; the observation is then the last good one) or the true error of a DOF that is not
an angle exceeds ``max_error`` (10 m by default; None: no bound); then the reward also loses
``failure_penalty``: by default ``(steps left + 1) * c_max``, with ``c_max = sum_lin w_i max_error^2 +
sum_ang w_i pi^2 + action_weight n_u`` the most a step at the bound can cost (max_error taken as 10 m
where it is None), so that ending an episode early never pays. ``truncated`` at the scenario's
duration or after ``max_episode_steps`` steps, whichever comes first.

**Seeding.** ``reset(seed=s)`` runs the scenario with its ``seed`` set to s (its measurement noise,
dropouts, random faults and wave phases), so that episode equals
``marinesmc.simulate(load_scenario(scenario, {"seed": s}))`` with a zero action (where the Plant
measures as the loop does, see above); ``reset()`` the first
time runs the scenario's own seed (the offline run), and later draws the next scenario seed from
``env.np_random`` (reproducible after a seeded reset, as Gymnasium expects). ``info["scenario_seed"]``
says which. Plants are built once per seed and kept (the last ``cache_size``, 8 by default); the
base controller is built once (it does not depend on the seed).

**The base controller's observer is not told of the residual.** The control update saturates and hands
its own ``tau_limited`` to its observer inside one compiled call, so the observer (and a time-delay
estimate, which keeps the controller's own last command) attributes the residual's effect to the
disturbance: d_hat in the observation shows it, and such a base controller partly cancels a constant
residual over time. Use ``overrides={"observer": {"kind": "none"}}`` (or another controller through
``overrides``) where that matters.

**info**: ``t`` (s), ``eta``/``nu`` the true state, ``eta_meas``/``nu_meas``, ``eta_ref``,
``tau_base`` the base command ``tau_limited`` for the next step (zeros with base="none"; from step on,
``residual`` and ``tau`` the input just sent), ``scenario_seed``; ``failure`` (a message) where the
plant failed. ``env.plant.result()`` is the episode so far as a :class:`~marinesmc.sim.result.Result`.

``gymnasium.make`` adds Gymnasium's usual wrappers (order enforcing, the passive checker; ``TimeLimit``
where ``max_episode_steps`` is given to ``make``); ``gymnasium.make_vec`` uses
:class:`TrackingVectorEnv` (``vectorization_mode="sync"`` gives Gymnasium's SyncVectorEnv instead).
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.vector import AutoresetMode, VectorEnv
    from gymnasium.vector.utils import batch_space
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("marinesmc.bridges.gym needs Gymnasium: pip install 'marinesmc[gym]'") from exc

from marinesmc.blocks import PER_DOF_KEYS, per_dof_forms
from marinesmc.errors import NumericalError, ScenarioError

__all__ = ["DEFAULT_SCENARIO", "ENV_ID", "TrackingEnv", "TrackingVectorEnv", "default_residual_scale",
           "env_steps_per_second", "sb3_vec_env"]

#: the id registered on import
ENV_ID = "marinesmc/Tracking-v0"
#: the built-in scenario an environment made without ``scenario`` runs: the 6-thruster BlueROV2 on a 1 m circle
#: (PID at 30 Hz, thruster chain, no waves; see the module's description)
DEFAULT_SCENARIO = "bluerov2-6t-pid-circle"

_TWO_PI = 2.0 * math.pi


def _wrap(e: np.ndarray, ang: tuple[int, ...]) -> np.ndarray:
    """e with the entries at ``ang`` wrapped to [-pi, pi), in place (short vectors: a plain loop is fastest)."""
    for i in ang:
        e[i] = (e[i] + math.pi) % _TWO_PI - math.pi
    return e


def default_residual_scale(built: Any) -> np.ndarray:
    """Per input channel, the most the actuators can deliver: ``max(|lower|, |upper|)`` of finite limits,
    else the thrusters' wrench at full thrust ``sum_j |T_ij| max(F_fwd,j, F_rev,j)``; NaN where neither
    is known (``built``: :func:`marinesmc.sim.build.build`'s result)."""
    from marinesmc.stages.thrusters import TP_HEAD, TP_NR

    lo, hi = built.u_lo, built.u_hi
    n_u = lo.shape[0]
    scale = np.full(n_u, np.nan)
    finite = np.isfinite(lo) & np.isfinite(hi)
    scale[finite] = np.maximum(np.abs(lo[finite]), np.abs(hi[finite]))
    tp = built.thruster_params
    if tp.shape[0]:
        m, nr = int(tp[0]), int(tp[TP_NR])
        T = tp[TP_HEAD:TP_HEAD + nr * m].reshape(nr, m)
        oF = TP_HEAD + 2 * nr * m
        fmax = np.maximum(tp[oF:oF + m], tp[oF + m:oF + 2 * m])
        thr = np.abs(T) @ fmax
        k = min(nr, n_u)
        fill = ~finite[:k]
        scale[:k][fill] = thr[fill]
    return scale


def _per_channel(value: Any, names: tuple[str, ...], field: str, default: np.ndarray, keys: str) -> np.ndarray:
    """A number, a sequence of len(names) or a table by name (the rest from ``default``); the values
    given must be finite and >= 0. ``keys``: what the names are (marinesmc.blocks.PER_DOF_KEYS)."""
    n = len(names)
    out = default.copy()
    given = np.zeros(n, dtype=bool)
    forms = per_dof_forms(names, keys, scalar=True)
    if isinstance(value, dict):
        for k, v in value.items():
            if k not in names:
                raise ScenarioError(f"{field}.{k}", f"unknown {PER_DOF_KEYS[keys]} name; {field} takes {forms}")
            try:
                out[names.index(k)] = float(v)
            except (TypeError, ValueError):
                raise ScenarioError(f"{field}.{k}", f"must be a number, got {v!r}; {field} takes {forms}") from None
            given[names.index(k)] = True
    elif value is not None:
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise ScenarioError(field, f"takes {forms}; got {value!r}") from None
        if arr.ndim == 0:
            out[:] = float(arr)
        elif arr.shape == (n,):
            out[:] = arr
        else:
            raise ScenarioError(field, f"got {arr.size} values; takes {forms}")
        given[:] = True
    bad = [names[i] for i in range(n) if given[i] and not (math.isfinite(out[i]) and out[i] >= 0.0)]
    if bad:
        raise ScenarioError(field, f"must be finite and >= 0; not for {', '.join(bad)}")
    return out


class TrackingEnv(gymnasium.Env):
    """A scenario as a Gymnasium environment: residual input on the scenario's controller, tracking-error
    observation (see the module's description for the spaces, reward, seeding and episode end).

    Parameters: ``scenario`` (id, path, dict or Scenario; default :data:`DEFAULT_SCENARIO`), ``overrides``
    (dotted paths), ``base``
    ("scenario": the scenario's controller and observer; "none"/None: no base controller),
    ``residual_scale`` (per input channel: a number, n_u numbers or a table by channel; default the
    actuators' limits), ``weights`` (per DOF), ``action_weight``, ``max_error`` (m; None: no bound),
    ``failure_penalty`` (None: automatic), ``max_episode_steps``, ``dtype`` (of the observation),
    ``cache_size`` (plants kept, one per scenario seed)."""

    metadata = {"render_modes": []}

    def __init__(self, scenario: Any = DEFAULT_SCENARIO, overrides: dict[str, Any] | None = None, *,
                 base: str | None = "scenario",
                 residual_scale: Any = None, weights: Any = None, action_weight: float = 0.01,
                 max_error: float | None = 10.0, failure_penalty: float | None = None,
                 max_episode_steps: int | None = None, dtype: Any = np.float32, cache_size: int = 8,
                 render_mode: str | None = None):
        from marinesmc.scenario.ids import load_scenario
        from marinesmc.scenario.schema import Scenario
        from marinesmc.sim.plant import Plant
        from marinesmc.sim.runtime import Controller

        super().__init__()
        if render_mode is not None:
            raise ScenarioError("render_mode", f"this environment does not render; got {render_mode!r}")
        if base not in ("scenario", "none", None):
            raise ScenarioError("base", f"must be 'scenario' (the scenario's controller) or 'none', got {base!r}")
        self.base = "none" if base is None else base
        sc = scenario if isinstance(scenario, Scenario) and not overrides else load_scenario(scenario, overrides)
        if sc.fleet is not None:
            raise ScenarioError("fleet", "an environment is one vehicle: give one vessel's scenario")
        if self.base == "none" and sc.guidance is not None:
            raise ScenarioError("base", "path-following guidance makes its reference inside the controller: "
                                        "base='none' needs a scenario without [guidance]")
        self.scenario = sc
        dt = np.dtype(dtype)
        if dt not in (np.float32, np.float64):
            raise ScenarioError("dtype", f"must be float32 or float64, got {dt}")
        if max_episode_steps is not None and (not float(max_episode_steps).is_integer() or max_episode_steps < 1):
            raise ScenarioError("max_episode_steps", f"must be a whole number >= 1 or None, got {max_episode_steps!r}")
        if int(cache_size) < 1:
            raise ScenarioError("cache_size", f"must be >= 1, got {cache_size!r}")
        self._cache_size = int(cache_size)
        plant = Plant(sc)  # the scenario's own seed: the first episode of reset() without seed
        self._plants: OrderedDict[int, Any] = OrderedDict([(sc.seed, plant)])
        self.controller = Controller.from_scenario(sc, duration=sc.timing.duration)
        self.plant = plant
        self.dof, self.vel, self.inputs = plant.dof, plant.vel, plant.inputs
        self.Tc = plant.Tc
        n, n_u = len(self.dof), len(self.inputs)
        self._n = n
        b = plant.built
        self._ang = np.asarray(b.nominal.info.angles, dtype=bool)
        self._ang_i = tuple(int(i) for i in np.flatnonzero(self._ang))
        self._lin_i = tuple(int(i) for i in np.flatnonzero(~self._ang))
        derived = default_residual_scale(b)
        scale = _per_channel(residual_scale, self.inputs, "residual_scale", derived, "input")
        missing = [self.inputs[i] for i in range(n_u) if math.isnan(scale[i])]
        if missing:
            raise ScenarioError("residual_scale", f"no actuator limit or thruster chain bounds channel(s) "
                                f"{', '.join(missing)}: give residual_scale ("
                                f"{per_dof_forms(self.inputs, 'input', scalar=True)})")
        #: residual per unit action, per input channel (units of the plant input)
        self.residual_scale = scale
        scale.setflags(write=False)
        if weights is None:
            chans = sc.metrics.channels
            w = np.array([1.0 if chans is None or d in chans else 0.0 for d in self.dof])
        else:
            w = _per_channel(weights, self.dof, "weights", np.zeros(n), "dof")
        #: weight of each DOF's squared tracking error in the reward
        self.weights = w
        w.setflags(write=False)
        self._w = w.tolist()
        if not (math.isfinite(action_weight) and action_weight >= 0):
            raise ScenarioError("action_weight", f"must be finite and >= 0, got {action_weight!r}")
        self.action_weight = float(action_weight)
        if max_error is not None and not (math.isfinite(max_error) and max_error > 0):
            raise ScenarioError("max_error", f"must be > 0 (m) or None, got {max_error!r}")
        self.max_error = None if max_error is None else float(max_error)
        bound = 10.0 if max_error is None else float(max_error)
        #: the most one step can cost at the error bound (the automatic failure penalty per step left)
        self.step_cost_bound = float(w[~self._ang].sum() * bound ** 2 + w[self._ang].sum() * math.pi ** 2
                                     + self.action_weight * n_u)
        if failure_penalty is not None and not (math.isfinite(failure_penalty) and failure_penalty >= 0):
            raise ScenarioError("failure_penalty", f"must be finite and >= 0 or None, got {failure_penalty!r}")
        self.failure_penalty = None if failure_penalty is None else float(failure_penalty)
        #: steps in an episode: the scenario's duration, or max_episode_steps where fewer
        self.max_steps = plant.n_steps if max_episode_steps is None else min(plant.n_steps, int(max_episode_steps))
        self._dtype = dt
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n_u,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(3 * n,), dtype=dt)
        #: the name of each observation entry: e.<dof>, nu.<vel>, dhat.<vel>
        self.obs_names = tuple([f"e.{d}" for d in self.dof] + [f"nu.{v}" for v in self.vel]
                               + [f"dhat.{v}" for v in self.vel])
        self._seed: int | None = None
        self._k = 0
        self._over = True
        self._zeros_u = np.zeros(n_u)
        self._zeros_n = np.zeros(n)

    # -- helpers ---------------------------------------------------------------------------------------
    def _plant_for(self, seed: int) -> Any:
        from marinesmc.scenario.ids import load_scenario
        from marinesmc.sim.plant import Plant

        p = self._plants.get(seed)
        if p is None:
            p = Plant(load_scenario(self.scenario, {"seed": int(seed)}))
            self._plants[seed] = p
            while len(self._plants) > self._cache_size:
                self._plants.popitem(last=False)
        else:
            self._plants.move_to_end(seed)
        return p

    def _control(self, m: Any, last: bool) -> None:
        """The base command, reference and d_hat at measurement m (``last``: no control update)."""
        c = self.controller
        if self.base == "none" or last:
            r = c.reference(m.t)[0].copy()
            if self.base == "none":
                self._tau_base = self._zeros_u
            self._ref = r
            return
        cmd = c.step(m.t, m.eta, m.nu)
        self._tau_base = cmd.tau_limited
        self._ref = c.tracked_reference  # the reference this update tracked (potential field, guidance included)
        self._dhat = c.disturbance_estimate

    def _observe(self, m: Any) -> np.ndarray:
        n = self._n
        o = np.empty(3 * n, dtype=self._dtype)
        o[:n] = _wrap(self._ref - m.eta, self._ang_i)
        o[n:2 * n] = m.nu
        o[2 * n:] = self._dhat
        return o

    def _info(self, m: Any, eta: np.ndarray | None = None, nu: np.ndarray | None = None) -> dict[str, Any]:
        if eta is None:
            eta, nu = self.plant.state
        return {"t": float(m.t), "eta": eta, "nu": nu, "eta_meas": m.eta.copy(), "nu_meas": m.nu.copy(),
                "eta_ref": self._ref.copy(), "tau_base": np.array(self._tau_base, dtype=np.float64),
                "scenario_seed": int(self._seed)}

    def _penalty(self) -> float:
        if self.failure_penalty is not None:
            return self.failure_penalty
        return (self.max_steps - self._k + 1) * self.step_cost_bound

    # -- Gymnasium API -------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: ``seed`` sets the scenario's seed (see the module's description); ``options``
        is accepted and not used."""
        if seed is not None and int(seed) < 0:
            raise ScenarioError("seed", f"must be >= 0, got {seed}")
        super().reset(seed=seed)
        if seed is not None:
            sc_seed = int(seed)
        elif self._seed is None:
            sc_seed = self.scenario.seed
        else:
            sc_seed = int(self.np_random.integers(0, 2 ** 32))
        self._seed = sc_seed
        self.plant = self._plant_for(sc_seed)
        m = self.plant.reset()
        self.controller.reset()
        self._dhat = self._zeros_n
        self._k = 0
        self._over = False
        self._tau_base = self._zeros_u
        try:
            self._control(m, last=False)
        except FloatingPointError as exc:  # a base controller that fails at once: nothing to learn here
            raise NumericalError(str(exc), 0.0, {}, self.scenario.name) from exc
        self._m = m
        self._obs = self._observe(m)
        return self._obs.copy(), self._info(m)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Add the residual ``action`` (normalised, clipped to [-1, 1]) to the base command and hold it over
        one control period. A wrong shape or a value that is not finite is a ValueError; a step after the
        episode ended (without reset) a RuntimeError."""
        if self._over:
            raise RuntimeError("the episode has ended (or never started): call reset()")
        a = np.asarray(action, dtype=np.float64)
        n_u = self.residual_scale.shape[0]
        if a.shape != (n_u,):
            raise ValueError(f"an action has {n_u} values, one per input channel ({', '.join(self.inputs)}); "
                             f"got shape {a.shape}")
        vals = a.tolist()  # a plain loop over a few values beats numpy's per-call cost here
        cost_a = 0.0
        for j, v in enumerate(vals):
            if not math.isfinite(v):
                raise ValueError(f"the action is not finite: {vals}")
            if v > 1.0 or v < -1.0:
                vals[j] = v = 1.0 if v > 1.0 else -1.0
            cost_a += v * v
        residual = np.array(vals) * self.residual_scale
        tau = self._tau_base + residual
        cost_a *= self.action_weight
        try:
            m = self.plant.step(tau)
        except NumericalError as exc:
            return self._fail(str(exc), residual, tau)
        self._k += 1
        last = self.plant.done
        truncated = last or self._k >= self.max_steps
        try:
            self._control(m, last=last)
        except FloatingPointError as exc:
            return self._fail(str(exc), residual, tau)
        eta, nu = self.plant.state
        e = _wrap(self._ref - eta, self._ang_i).tolist()
        w = self._w
        reward = -cost_a
        for i in range(self._n):
            reward -= w[i] * e[i] * e[i]
        terminated = False
        bound = self.max_error
        if bound is not None and any(abs(e[i]) > bound for i in self._lin_i):
            terminated = True
            reward -= self._penalty()
            truncated = False
        self._m = m
        obs = self._observe(m)
        self._obs = obs
        self._over = terminated or truncated
        info = self._info(m, eta, nu)
        info["residual"] = residual
        info["tau"] = tau
        return obs.copy(), reward, terminated, truncated, info

    def _fail(self, why: str, residual: np.ndarray, tau: np.ndarray) -> tuple[Any, ...]:
        self._over = True
        self._k += 1
        m = self._m
        info = {"t": float(m.t), "eta": np.full(self._n, np.nan), "nu": np.full(self._n, np.nan),
                "eta_meas": m.eta.copy(), "nu_meas": m.nu.copy(), "eta_ref": self._ref.copy(),
                "tau_base": np.array(self._tau_base, dtype=np.float64), "scenario_seed": int(self._seed),
                "residual": residual, "tau": tau, "failure": why}
        return self._obs.copy(), -self._penalty(), True, False, info

    def render(self) -> None:
        """Nothing to render (``render_modes`` is empty); plot ``env.plant.result()`` instead."""
        return None


class TrackingVectorEnv(VectorEnv):
    """N :class:`TrackingEnv` stepped together, with batched observations, rewards and flags.

    ``scenario``: one scenario (default :data:`DEFAULT_SCENARIO`; ``num_envs`` copies: reset(seed=s) gives
    copy i the seed s + i, as Gymnasium's vector environments do) or a list of scenarios with equal spaces
    (``num_envs`` then 1, None or the list's length); every other keyword goes to each TrackingEnv.
    ``autoreset_mode``: next step (default; the step after an episode ends resets that copy and returns its
    first observation with reward 0), same step (reset at once, the final observation and info in ``info["final_obs"]``,
    ``info["final_info"]``) or disabled (reset it with ``reset(options={"reset_mask": mask})``). Infos
    are batched as Gymnasium's: one array per key and a mask ``_key``.

    **Batched stepping** (``batched``: None, the default, where the copies allow it; True: required, a ScenarioError
    says why not; False: never). Copies that share one structure (one vehicle structure, controller, observer and
    stages, equal array shapes, timing and environment settings: copies of one scenario, whatever their seeds) are
    stepped in one compiled call per step (:class:`marinesmc.sim.lockstep.Lockstep`): per copy the residual added,
    the plant's period, the measurement and the base controller's update, with the rewards, flags, observations and
    infos computed for all copies at once, equal bit for bit to stepping each :class:`TrackingEnv`. ``env.batched``
    says which way it runs. Resets go through each copy's own TrackingEnv (``env.envs``: their scenarios, seeds and
    spaces); in batched mode their ``plant`` and ``controller`` hold the episode's start, not its progress
    (``env.envs[i].plant.result()`` is not kept: step a TrackingEnv, or ``batched=False``, for an episode's Result).
    Without batching each step runs the copies one after the other in this process; ``env.envs`` are then the live
    copies.

    For both cores of a machine, run one vector environment per process (e.g. Stable-Baselines3's
    ``SubprocVecEnv`` of two :func:`sb3_vec_env` halves, or two training processes)."""

    def __init__(self, scenario: Any = DEFAULT_SCENARIO, num_envs: int | None = None,
                 overrides: dict[str, Any] | None = None, *,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP, batched: bool | None = None,
                 **kwargs: Any):
        super().__init__()
        if isinstance(scenario, (list, tuple)):
            if not scenario:
                raise ScenarioError("scenario", "an empty list: give at least one scenario")
            if num_envs not in (None, 1, len(scenario)):
                raise ScenarioError("num_envs", f"is {num_envs}, but {len(scenario)} scenarios were given")
            scs = list(scenario)
        else:
            if num_envs is None:
                num_envs = 1
            if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
                raise ScenarioError("num_envs", f"must be a whole number >= 1, got {num_envs!r}")
            scs = [scenario] * int(num_envs)
        try:
            self.autoreset_mode = autoreset_mode if isinstance(autoreset_mode, AutoresetMode) \
                else AutoresetMode(autoreset_mode)
        except ValueError:
            raise ScenarioError("autoreset_mode", f"must be one of {', '.join(m.value for m in AutoresetMode)}, "
                                                  f"got {autoreset_mode!r}") from None
        first = TrackingEnv(scs[0], overrides, **kwargs)
        self.envs = [first]
        for s in scs[1:]:  # copies of one scenario: loaded once
            self.envs.append(TrackingEnv(first.scenario, None, **kwargs) if s is scs[0] else
                             TrackingEnv(s, overrides, **kwargs))
        for i, e in enumerate(self.envs):
            if e.observation_space != first.observation_space or e.action_space != first.action_space \
                    or e.obs_names != first.obs_names:
                raise ScenarioError("scenario", f"run {i} ({e.scenario.name}) has other spaces than run 0 "
                                    f"({first.scenario.name}): {e.obs_names} vs {first.obs_names}")
        self.num_envs = len(self.envs)
        self.metadata = {**TrackingEnv.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = None
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.obs_names = first.obs_names
        N = self.num_envs
        self._obs = np.zeros((N, *self.single_observation_space.shape), dtype=self.single_observation_space.dtype)
        self._rewards = np.zeros(N)
        self._terminations = np.zeros(N, dtype=bool)
        self._truncations = np.zeros(N, dtype=bool)
        self._autoreset = np.zeros(N, dtype=bool)
        if batched not in (None, True, False):
            raise ScenarioError("batched", f"must be True, False or None (where the copies allow it), got {batched!r}")
        why = self._unbatchable() if batched is not False else "batched=False"
        if batched and why is not None:
            raise ScenarioError("batched", f"these copies cannot be stepped in one call: {why}")
        #: whether the copies are stepped in one compiled call (see the class's description)
        self.batched = why is None
        self._lock: Any = None
        if self.batched:
            self._init_batched()

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every copy (or those of ``options["reset_mask"]``); ``seed``: None, an int s (copy i gets
        s + i) or one seed (or None) per copy."""
        N = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * N
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(N)]
        else:
            seeds = list(seed)
            if len(seeds) != N:
                raise ValueError(f"{len(seeds)} seeds for {N} environments")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(N, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (N,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({N},) with a True value")
        got: list[dict[str, Any] | None] = [None] * N
        for i in np.flatnonzero(mask):
            o, got[i] = self.envs[i].reset(seed=seeds[i], options=options)
            self._obs[i] = o
            if self.batched:
                self._take(int(i))
        infos = self._batch(got)
        self._terminations[mask] = False
        self._truncations[mask] = False
        self._autoreset[mask] = False
        return self._obs.copy(), infos

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One step of every copy (``actions``: shape (num_envs, n_u)), with autoreset as ``autoreset_mode``."""
        a = np.asarray(actions, dtype=np.float64)
        N = self.num_envs
        if a.shape != (N, *self.single_action_space.shape):
            raise ValueError(f"actions need shape {(N, *self.single_action_space.shape)}, got {a.shape}")
        if self.batched:
            return self._step_batched(a)
        got: list[dict[str, Any] | None] = [None] * N
        final: list[dict[str, Any] | None] = [None] * N
        mode = self.autoreset_mode
        for i, env in enumerate(self.envs):
            if mode == AutoresetMode.NEXT_STEP and self._autoreset[i]:
                o, info = env.reset()
                r, term, trunc = 0.0, False, False
            else:
                if mode == AutoresetMode.DISABLED and self._autoreset[i]:
                    raise RuntimeError(f"environment {i} has ended: reset it (options={{'reset_mask': ...}})")
                o, r, term, trunc, info = env.step(a[i])
                if mode == AutoresetMode.SAME_STEP and (term or trunc):
                    final[i] = {"final_obs": o, "final_info": info}
                    o, info = env.reset()
            self._obs[i] = o
            self._rewards[i] = r
            self._terminations[i] = term
            self._truncations[i] = trunc
            got[i] = info
        infos = self._batch(got)
        for i, f in enumerate(final):
            if f is not None:
                infos = self._add_info(infos, f, i)
        self._autoreset = self._terminations | self._truncations
        return (self._obs.copy(), self._rewards.copy(), self._terminations.copy(), self._truncations.copy(),
                infos)

    # -- batched stepping ------------------------------------------------------------------------------------
    def _unbatchable(self) -> str | None:
        """Why the copies cannot be stepped in one call (None: they can)."""
        from marinesmc.sim.lockstep import incompatible

        e0 = self.envs[0]
        for i, e in enumerate(self.envs):
            same = (e.base == e0.base and e.max_steps == e0.max_steps and e._dtype == e0._dtype
                    and e.action_weight == e0.action_weight and e.max_error == e0.max_error
                    and e.failure_penalty == e0.failure_penalty and e.step_cost_bound == e0.step_cost_bound
                    and np.array_equal(e.weights, e0.weights) and np.array_equal(e.residual_scale, e0.residual_scale)
                    and e._ang_i == e0._ang_i)
            if not same:
                return f"copy {i} has other environment settings than copy 0"
        return incompatible([e.plant for e in self.envs], [e.controller for e in self.envs])

    def _init_batched(self) -> None:
        from marinesmc.sim.lockstep import Lockstep

        e0 = self.envs[0]
        N, n, n_u = self.num_envs, e0._n, len(e0.inputs)
        self._lock = Lockstep([e.plant for e in self.envs], [e.controller for e in self.envs],
                              control=e0.base != "none")
        self._k = np.zeros(N, dtype=np.int64)
        self._over = np.ones(N, dtype=bool)  # no episode under way until reset()
        self._seeds = np.zeros(N, dtype=np.int64)
        self._tau_base = np.zeros((N, n_u))
        self._ref = np.zeros((N, n))
        self._dhat = np.zeros((N, n))
        self._m_t = np.zeros(N)
        self._m_eta = np.zeros((N, n))
        self._m_nu = np.zeros((N, n))
        self._last_obs = np.zeros((N, 3 * n), dtype=e0._dtype)
        self._w_cols = e0._w
        self._lin = np.asarray(e0._lin_i, dtype=np.int64)

    def _take(self, i: int) -> None:
        """Copy i has just been reset through its TrackingEnv: the lockstep and the episode state take it in."""
        e = self.envs[i]
        self._lock.load(i, e.plant, e.controller)
        self._k[i] = e._k
        self._over[i] = e._over
        self._seeds[i] = e._seed
        self._tau_base[i] = e._tau_base
        self._ref[i] = e._ref
        self._dhat[i] = e._dhat
        self._m_t[i] = e._m.t
        self._m_eta[i] = e._m.eta
        self._m_nu[i] = e._m.nu
        self._last_obs[i] = e._obs

    def _reset_one(self, i: int) -> tuple[np.ndarray, dict[str, Any]]:
        o, info = self.envs[i].reset()
        self._take(i)
        return o, info

    def _penalty(self, k: np.ndarray) -> np.ndarray:
        e0 = self.envs[0]
        if e0.failure_penalty is not None:
            return np.full(k.shape[0], e0.failure_penalty)
        return (e0.max_steps - k + 1) * e0.step_cost_bound

    def _step_batched(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One step of every copy in one compiled call (see the class's description)."""
        from marinesmc.sim.lockstep import CONTROL_NOT_FINITE, PLANT_FAILED, STEPPED

        e0 = self.envs[0]
        N, n = self.num_envs, e0._n
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and self._autoreset.any():
            i = int(np.flatnonzero(self._autoreset)[0])
            raise RuntimeError(f"environment {i} has ended: reset it (options={{'reset_mask': ...}})")
        fresh = self._autoreset if mode == AutoresetMode.NEXT_STEP else np.zeros(N, dtype=bool)
        run = ~fresh
        if (self._over & run).any():
            raise RuntimeError("the episode has ended (or never started): call reset()")
        if not np.isfinite(a[run]).all():
            i = int(np.flatnonzero(run & ~np.isfinite(a).all(axis=1))[0])
            raise ValueError(f"the action of environment {i} is not finite: {a[i].tolist()}")
        idx = np.flatnonzero(run)
        # the residual and its cost, per copy in the order TrackingEnv.step sums them
        v = np.clip(a, -1.0, 1.0)
        cost = np.zeros(N)
        for j in range(v.shape[1]):
            cost = cost + v[:, j] * v[:, j]
        cost = cost * e0.action_weight
        residual = v * e0.residual_scale
        tau = self._tau_base + residual
        lock = self._lock
        status = lock.step(idx, tau)
        ok = status == STEPPED
        bad = np.flatnonzero((status == PLANT_FAILED) | (status == CONTROL_NOT_FINITE))
        self._k[ok] += 1
        last = lock.ks >= lock.n_steps
        base = e0.base != "none"
        upd = ok & ~last & base
        n_u = tau.shape[1]
        self._tau_base[upd] = lock.out[upd, n_u:2 * n_u]
        self._ref[ok] = lock.reference[ok]
        if base:
            self._dhat[upd] = lock.disturbance_estimate[upd]
        x = lock.x
        eta, nu = x[:, :n], x[:, n:]
        err = self._ref - eta
        for q in e0._ang_i:
            err[:, q] = (err[:, q] + math.pi) % _TWO_PI - math.pi
        reward = -cost
        w = self._w_cols
        for q in range(n):
            reward = reward - w[q] * err[:, q] * err[:, q]
        trunc = last | (self._k >= e0.max_steps)
        term = np.zeros(N, dtype=bool)
        if e0.max_error is not None and self._lin.shape[0]:
            term = (np.abs(err[:, self._lin]) > e0.max_error).any(axis=1) & ok
            reward = np.where(term, reward - self._penalty(self._k), reward)
            trunc = trunc & ~term
        obs = np.empty((N, 3 * n), dtype=e0._dtype)
        meas_eta, meas_nu = lock.meas_eta, lock.meas_nu
        e_obs = self._ref - meas_eta
        for q in e0._ang_i:
            e_obs[:, q] = (e_obs[:, q] + math.pi) % _TWO_PI - math.pi
        obs[:, :n] = e_obs
        obs[:, n:2 * n] = meas_nu
        obs[:, 2 * n:] = self._dhat
        t = lock.ks * e0.Tc
        # the episode state of the copies stepped well
        self._m_t[ok] = t[ok]
        self._m_eta[ok] = meas_eta[ok]
        self._m_nu[ok] = meas_nu[ok]
        self._last_obs[ok] = obs[ok]
        infos: dict[str, Any] = {}
        keys = ("t", "eta", "nu", "eta_meas", "nu_meas", "eta_ref", "tau_base", "scenario_seed", "residual", "tau")
        arrays = {"t": np.where(ok, t, 0.0), "eta": eta.copy(), "nu": nu.copy(), "eta_meas": meas_eta.copy(),
                  "nu_meas": meas_nu.copy(), "eta_ref": self._ref.copy(), "tau_base": self._tau_base.copy(),
                  "scenario_seed": self._seeds.copy(), "residual": residual, "tau": tau}
        mask = ok.copy()
        failures: dict[int, str] = {}
        for i in bad.tolist():  # as TrackingEnv._fail: the last good observation, the penalty, the reason
            if status[i] == PLANT_FAILED:
                why = str(lock.failure(i, self.envs[i].plant.built))
            else:
                self._k[i] += 1
                why = (f"the controller's input is not finite at t = {float(t[i]):g} s: "
                       f"{lock.out[i, :n_u].tolist()}")
            self._k[i] += 1
            failures[i] = why
            obs[i] = self._last_obs[i]
            reward[i] = -self._penalty(self._k[i:i + 1])[0]
            term[i], trunc[i] = True, False
            arrays["t"][i] = self._m_t[i]
            arrays["eta"][i] = np.nan
            arrays["nu"][i] = np.nan
            arrays["eta_meas"][i] = self._m_eta[i]
            arrays["nu_meas"][i] = self._m_nu[i]
            arrays["eta_ref"][i] = self._ref[i]
            arrays["tau_base"][i] = self._tau_base[i]
            mask[i] = True
        self._over |= term | trunc
        if mode == AutoresetMode.SAME_STEP:
            ended = np.flatnonzero(run & (term | trunc)).tolist()
        else:
            ended = []
        finals: dict[int, dict[str, Any]] = {}
        for i in ended:  # reset at once: the step's observation and info go to final_obs, final_info
            finals[i] = {"final_obs": obs[i].copy(), "final_info": self._one_info(arrays, i, failures.get(i))}
        rinfo: dict[int, dict[str, Any]] = {}
        for i in np.flatnonzero(fresh).tolist() + ended:
            o, rinfo[i] = self._reset_one(i)
            obs[i] = o
            if i in failures:
                del failures[i]
        for i in np.flatnonzero(fresh).tolist():
            reward[i], term[i], trunc[i] = 0.0, False, False
        step_mask = mask.copy()
        for i, info in rinfo.items():
            step_mask[i] = False
            for k in keys[:8]:
                arrays[k][i] = info[k]
        present = mask | np.isin(np.arange(N), list(rinfo))
        for k in keys:
            if k in ("residual", "tau"):
                if not step_mask.any():
                    continue
                a_k = arrays[k]
                a_k[~step_mask] = 0.0
                infos[k], infos[f"_{k}"] = a_k, step_mask.copy()
            else:
                a_k = arrays[k]
                a_k[~present] = 0
                infos[k], infos[f"_{k}"] = a_k, present.copy()
        if failures:
            fa = np.full(N, None, dtype=object)
            fm = np.zeros(N, dtype=bool)
            for i, why in failures.items():
                fa[i], fm[i] = why, True
            infos["failure"], infos["_failure"] = fa, fm
        for i, f in finals.items():
            infos = self._add_info(infos, f, i)
        self._obs = obs
        self._rewards = reward
        self._terminations = term
        self._truncations = trunc
        self._autoreset = term | trunc
        return obs.copy(), reward.copy(), term.copy(), trunc.copy(), infos

    def _one_info(self, arrays: dict[str, np.ndarray], i: int, failure: str | None) -> dict[str, Any]:
        """Copy i's info of this step as TrackingEnv.step gives it."""
        info: dict[str, Any] = {"t": float(arrays["t"][i])}
        for k in ("eta", "nu", "eta_meas", "nu_meas", "eta_ref", "tau_base"):
            info[k] = arrays[k][i].copy()
        info["scenario_seed"] = int(arrays["scenario_seed"][i])
        info["residual"] = arrays["residual"][i].copy()
        info["tau"] = arrays["tau"][i].copy()
        if failure is not None:
            info["failure"] = failure
        return info

    def _batch(self, infos: list[dict[str, Any] | None]) -> dict[str, Any]:
        """The per-copy infos as Gymnasium batches them (``VectorEnv._add_info``: per key an array over the
        copies and a mask ``_key``), built per key at once."""
        N = self.num_envs
        keys: dict[str, None] = {}
        for d in infos:
            if d:
                keys.update(dict.fromkeys(d))
        out: dict[str, Any] = {}
        for key in keys:
            idx = [i for i, d in enumerate(infos) if d and key in d]
            first = infos[idx[0]][key]
            if isinstance(first, dict):
                arr: Any = self._batch([d[key] if d and key in d else None for d in infos])
            else:
                if isinstance(first, np.ndarray):
                    arr = np.zeros((N, *first.shape), dtype=first.dtype)
                elif type(first) in (int, float, bool) or isinstance(first, np.number):
                    arr = np.zeros(N, dtype=type(first))
                else:
                    arr = np.full(N, None, dtype=object)
                for i in idx:
                    arr[i] = infos[i][key]
            mask = np.zeros(N, dtype=bool)
            mask[idx] = True
            out[key] = arr
            out[f"_{key}"] = mask
        return out

    def close_extras(self, **kwargs: Any) -> None:
        """Close every copy (``env.envs``); called by :meth:`VectorEnv.close`."""
        for e in self.envs:
            e.close()


def _throughput_worker(scenario: Any, num_envs: int, seconds: float, batched: bool | None, start: Any,
                       out: Any) -> None:
    """One process of :func:`env_steps_per_second`: warm up, wait for the others, step for ``seconds``."""
    venv = TrackingVectorEnv(scenario, num_envs, batched=batched)
    venv.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, size=(64, *venv.action_space.shape))
    for k in range(20):
        venv.step(acts[k % 64])
    start.wait()
    steps, t0 = 0, time.perf_counter()
    while True:
        for k in range(16):
            venv.step(acts[(steps + k) % 64])
        steps += 16
        dt = time.perf_counter() - t0
        if dt >= seconds:
            break
    out.put((steps * num_envs / dt, venv.batched))


def env_steps_per_second(scenario: Any = "bluerov2-pid-circle", num_envs: int = 64, processes: int = 1,
                         seconds: float = 3.0, batched: bool | None = None) -> tuple[float, bool]:
    """Environment steps per second of ``num_envs`` copies of a scenario with random actions, split over
    ``processes`` processes (one :class:`TrackingVectorEnv` of ``num_envs / processes`` copies each, all stepping at
    once after their warm-up); (the sum of their rates, whether they ran batched). A benchmark, printed by
    ``marinesmc bench``."""
    import multiprocessing as mp

    if processes < 1 or num_envs % processes:
        raise ValueError(f"num_envs ({num_envs}) must split evenly over processes ({processes})")
    ctx = mp.get_context("spawn")
    start = ctx.Barrier(processes)
    out = ctx.Queue()
    procs = [ctx.Process(target=_throughput_worker, args=(scenario, num_envs // processes, seconds, batched, start,
                                                          out)) for _ in range(processes)]
    for p in procs:
        p.start()
    try:
        got = [out.get(timeout=600) for _ in procs]
    finally:
        for p in procs:
            p.join(timeout=10)
            if p.is_alive():
                p.terminate()
    return float(sum(r for r, _ in got)), all(b for _, b in got)


_SB3_CLASS: Any = None


def _sb3_class() -> Any:
    """The Stable-Baselines3 adapter class (defined on first use: SB3 is an optional dependency)."""
    global _SB3_CLASS
    if _SB3_CLASS is not None:
        return _SB3_CLASS
    try:
        from stable_baselines3.common.vec_env import VecEnv as SB3VecEnv
    except ImportError as exc:
        raise ImportError("sb3_vec_env needs Stable-Baselines3: pip install 'marinesmc[sb3]'") from exc

    class TrackingSB3VecEnv(SB3VecEnv):
        """A :class:`TrackingVectorEnv` (same-step autoreset) behind Stable-Baselines3's ``VecEnv`` API: ``reset()``
        gives the observations, ``step`` the observations, rewards (float32), dones (terminated or truncated) and one
        info dict per copy, with ``terminal_observation`` and ``TimeLimit.truncated`` where an episode ended (the
        copy is then reset at once, its reset info in ``reset_infos``), as SB3's own ``DummyVecEnv`` does."""

        def __init__(self, venv: TrackingVectorEnv):
            self.venv = venv
            super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
            self._actions: np.ndarray | None = None

        def reset(self) -> np.ndarray:
            seeds = list(self._seeds)
            opts = self._options[0] if self._options and self._options[0] else None
            obs, info = self.venv.reset(seed=None if all(x is None for x in seeds) else seeds, options=opts)
            self.reset_infos = _unbatch(info, self.num_envs)
            self._reset_seeds()
            self._reset_options()
            return obs

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = np.asarray(actions)

        def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
            obs, rew, term, trunc, info = self.venv.step(self._actions)
            done = term | trunc
            infos = _unbatch(info, self.num_envs)
            finals = info.get("final_info")
            for i in np.flatnonzero(done).tolist():
                self.reset_infos[i] = infos[i]
                infos[i] = dict(_unbatch(finals, self.num_envs)[i]) if finals is not None else {}
                infos[i]["terminal_observation"] = info["final_obs"][i]
            for i in range(self.num_envs):
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            return obs, rew.astype(np.float32), done, infos

        def close(self) -> None:
            self.venv.close()

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            return [getattr(self.venv.envs[i], attr_name) for i in self._get_indices(indices)]

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            for i in self._get_indices(indices):
                setattr(self.venv.envs[i], attr_name, value)

        def env_method(self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
                       ) -> list[Any]:
            return [getattr(self.venv.envs[i], method_name)(*method_args, **method_kwargs)
                    for i in self._get_indices(indices)]

        def env_is_wrapped(self, wrapper_class: Any, indices: Any = None) -> list[bool]:
            return [False for _ in self._get_indices(indices)]

    _SB3_CLASS = TrackingSB3VecEnv
    return _SB3_CLASS


def _unbatch(info: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """Gymnasium's batched info (an array and a mask ``_key`` per key) as one dict per copy."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for k, v in info.items():
        if k.startswith("_") or k in ("final_obs", "final_info"):
            continue
        mask = info.get(f"_{k}")
        for i in range(n):
            if mask is None or mask[i]:
                out[i][k] = _unbatch(v, n)[i] if isinstance(v, dict) else v[i]
    return out


def sb3_vec_env(scenario: Any = DEFAULT_SCENARIO, num_envs: int = 8, overrides: dict[str, Any] | None = None,
                **kwargs: Any) -> Any:
    """``num_envs`` copies of a scenario as a Stable-Baselines3 ``VecEnv`` (``marinesmc[sb3]``): a
    :class:`TrackingVectorEnv` (batched where the copies allow it, same-step autoreset; keywords as there)
    behind SB3's API, e.g. ``PPO("MlpPolicy", sb3_vec_env("bluerov2-6t-pid-circle", 32))``. ``venv.venv`` is the
    vector environment; ``venv.seed(s)`` seeds copy i with s + i at the next ``reset()``."""
    if "autoreset_mode" in kwargs:
        raise ScenarioError("autoreset_mode", "a Stable-Baselines3 VecEnv resets an ended copy at once (same step)")
    return _sb3_class()(TrackingVectorEnv(scenario, num_envs, overrides, autoreset_mode=AutoresetMode.SAME_STEP,
                                          **kwargs))


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="marinesmc.bridges.gym:TrackingEnv",
                       vector_entry_point="marinesmc.bridges.gym:TrackingVectorEnv")
