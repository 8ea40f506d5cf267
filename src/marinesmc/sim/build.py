"""Build a validated scenario into the arrays of the compiled closed loop (:func:`build` -> :class:`Built`):
the orchestrator. Each stage compiles its own section (``build_*`` in :mod:`marinesmc.stages`), the controller
and observer pack their specs through their blocks, and the memory a run will take is checked first.
:mod:`marinesmc.sim.runner` runs what this builds (``simulate``).
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import platform
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from marinesmc import blocks
from marinesmc._version import __version__
from marinesmc.blocks import BlockContext, ControllerBlock, ObserverBlock, Packed, per_dof
from marinesmc.errors import ScenarioError
from marinesmc.scenario.schema import Scenario
from marinesmc.stages.actuators import build_limits, build_rates
from marinesmc.stages.avoidance import build_avoidance
from marinesmc.stages.disturbance import CompiledDisturbance, build_disturbance
from marinesmc.stages.environment import build_environment
from marinesmc.stages.faults import CompiledFaults, compile_faults
from marinesmc.stages.guidance import build_guidance
from marinesmc.stages.reference import CompiledReference, build_reference
from marinesmc.stages.sensors import build_sensors
from marinesmc.stages.thrusters import build_thrusters
from marinesmc.vehicles import Vehicle, build_vehicle, perturbed
from marinesmc.vehicles.models import kinematics_matrix


def _f8(a: np.ndarray) -> np.ndarray:
    """A block's packed array as the loop takes it: float64, C-contiguous, one-dimensional."""
    out = np.ascontiguousarray(np.asarray(a, dtype=np.float64))
    if out.ndim != 1:
        raise ValueError(f"a packed block array must be one-dimensional, got shape {out.shape}")
    return out


@dataclass
class Built:
    """Everything the compiled loop needs, built once from a scenario."""

    scenario: Scenario
    plant: Vehicle
    nominal: Vehicle
    dt: float
    n_sub: int
    n_steps: int
    reference: CompiledReference
    disturbance: CompiledDisturbance
    x0: np.ndarray
    controller: ControllerBlock
    ctrl_params: np.ndarray
    ctrl_state: np.ndarray
    internal_names: list[str]
    ctrl_packed: Packed
    observer: ObserverBlock
    obs_params: np.ndarray
    obs_state: np.ndarray
    u_lo: np.ndarray
    u_hi: np.ndarray
    delay_eta: int
    delay_nu: int
    delay_u: int
    lag_a: float
    rate: np.ndarray
    thruster_params: np.ndarray
    thruster_names: list[str]
    env_params: np.ndarray
    #: (n_steps + 1, 2) uint8, 1 where the eta / nu sample is lost (empty: no dropout)
    dropout: np.ndarray
    noise_eta: np.ndarray
    noise_nu: np.ndarray
    apf_params: np.ndarray
    apf_obstacles: np.ndarray
    obstacle_names: list[str]
    #: path-following guidance parameters (empty: none; see marinesmc.stages.guidance)
    guidance_params: np.ndarray
    #: the fault events resolved into the loop's arrays (see marinesmc.stages.faults)
    faults: CompiledFaults
    #: the controller's model of the thruster chain (empty: none), from which the control update computes the
    #: deliverable wrench (marinesmc.stages.thrusters.deliverable): the plant's chain with the dead band the
    #: compensator assumes and the thrust lag discretised at the control period
    ctrl_chain: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def Tc(self) -> float:
        """The control period (s): ``n_sub`` plant steps of ``dt``."""
        return self.dt * self.n_sub


#: a run logged every log_every-th step (log_every > 1) logs at least this many intervals
MIN_LOGGED = 10

#: default memory budget of one run (GiB): the log, noise, dropouts and delay lines it allocates
DEFAULT_MAX_MEMORY_GIB = 4.0


def memory_budget() -> float:
    """The memory budget of one run in bytes: ``$MARINESMC_MAX_MEMORY_GIB`` (set by the command line's
    ``--max-memory``, inherited by worker processes) or :data:`DEFAULT_MAX_MEMORY_GIB`."""
    raw = os.environ.get("MARINESMC_MAX_MEMORY_GIB", "")
    try:
        gib = float(raw) if raw else DEFAULT_MAX_MEMORY_GIB
    except ValueError:
        raise ScenarioError("--max-memory", f"must be a number of GiB, got {raw!r}") from None
    if not (gib > 0 and math.isfinite(gib)):
        raise ScenarioError("--max-memory", f"must be a positive number of GiB, got {raw!r}")
    return gib * 2**30


def run_memory(sc: Scenario, n: int, n_u: int, n_steps: int) -> tuple[float, str]:
    """(bytes, largest item) a run allocates up front for n_steps control steps: the log (and the
    Result's copy of it), measurement noise, dropouts and delay lines. Computed in floats, so any
    size can be judged."""
    a = sc.actuators
    n_thr = 8 if a.thrusters is not None else 0
    rows = float(n_steps) / sc.timing.log_every + 1.0
    width = 1 + 7 * n + 2 * n_u + 16 + n_thr  # t, x, r, measurements, inputs, d, d_hat, internals, thrusters
    items = {
        "timing.duration": 2.0 * rows * width * 8.0,
        "sensors.noise": (n_steps + 1.0) * n * 8.0 * ((1 if sc.sensors.noise.eta else 0)
                                                      + (1 if sc.sensors.noise.nu else 0)),
        "sensors.dropout": (n_steps + 1.0) * 2.0 * (1 if (sc.sensors.dropout.eta or sc.sensors.dropout.nu) else 0),
        "sensors.delay.eta": (sc.sensors.delay.eta + 2.0) * n * 8.0,
        "sensors.delay.nu": (sc.sensors.delay.nu + 2.0) * n * 8.0,
        "actuators.delay": (a.delay + 2.0) * n_u * 8.0,
    }
    Tc = 1.0 / sc.timing.control_rate_hz
    for j, f in enumerate(sc.faults or ()):
        kind = getattr(f, "kind", "")
        if kind == "delay_jitter":  # the delay lines lengthen by the largest extra delay; one draw per step
            extra = max(float(f.max_delay), 0.0) / Tc + 2.0
            items[f"faults.{j}.max_delay"] = extra * n * 8.0 * len(f.signals) + (n_steps + 1.0) * 8.0
        elif kind == "sensor_outliers":
            items[f"faults.{j}"] = (n_steps + 1.0) * 8.0 * 2
    return sum(items.values()), max(items, key=items.get)


def check_memory(sc: Scenario, n: int, n_u: int, n_steps: int) -> None:
    """Refuse a run whose up-front allocations exceed :func:`memory_budget` (before any is made)."""
    need, field = run_memory(sc, n, n_u, n_steps)
    budget = memory_budget()
    if need > budget:
        raise ScenarioError(field, f"the run needs about {need / 2**30:.3g} GiB ({n_steps} control steps), above "
                                   f"the memory budget of {budget / 2**30:.3g} GiB (raise it with --max-memory)")


@contextmanager
def _numeric(field: str):
    """Numbers computed from the scenario while building: an overflow or an undefined value (1e306
    times a mass, inf - inf) is bad input naming ``field``, never a numpy warning and a NaN."""
    try:
        with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
            yield
    except (FloatingPointError, OverflowError, ZeroDivisionError) as exc:
        raise ScenarioError(field, f"a value derived from it overflows or is undefined ({exc}); check its "
                                   "magnitude") from None


def build(sc: Scenario) -> Built:
    """Resolve a validated scenario into the arrays of the compiled loop."""
    with _numeric("scenario"):
        return _build(sc)


def _build(sc: Scenario) -> Built:
    v = sc.vehicle
    with _numeric("vehicle"):
        nominal = build_vehicle(v.model, v.variant, v.params, v.options)
        plant = perturbed(nominal, v.mismatch.scale, v.mismatch.factors)
        for veh, what in ((nominal, "params"), (plant, "mismatch")):
            if not np.all(np.isfinite(veh.pack())):
                raise ScenarioError(f"vehicle.{what}", "gives a model with non-finite coefficients")
    info = nominal.info
    names = info.dof
    n = len(names)

    tm = sc.timing
    ratio = tm.plant_rate_hz / tm.control_rate_hz
    n_sub = int(round(ratio))
    if n_sub < 1 or abs(ratio - n_sub) > 1e-9 * ratio:
        raise ScenarioError(
            "timing.control_rate_hz",
            f"must divide timing.plant_rate_hz exactly ({tm.plant_rate_hz:g} Hz / {tm.control_rate_hz:g} Hz "
            f"= {ratio:.6g} plant steps per control step)",
        )
    dt = 1.0 / tm.plant_rate_hz
    steps = tm.duration * tm.control_rate_hz
    if not math.isfinite(steps) or steps * n_sub > 2e9:
        raise ScenarioError("timing.duration", f"{tm.duration:g} s at {tm.plant_rate_hz:g} Hz is more than 2e9 "
                                               "plant steps")
    n_steps = int(round(steps))
    if n_steps < 1:
        raise ScenarioError("timing.duration", f"shorter than one control period ({1 / tm.control_rate_hz:g} s)")
    if tm.log_every > 1 and n_steps // tm.log_every < MIN_LOGGED:  # metrics from a handful of samples are not
        # the run's metrics
        raise ScenarioError("timing.log_every", f"logs {n_steps // tm.log_every + 1} samples of the run's {n_steps} "
                            f"control steps; the metrics need at least {MIN_LOGGED + 1}: at most log_every = "
                            f"{max(1, n_steps // MIN_LOGGED)}")
    check_memory(sc, n, len(info.inputs), n_steps)
    if sc.metrics.channels is not None:
        for c in sc.metrics.channels:
            if c not in names:
                raise ScenarioError("metrics.channels", f"unknown channel {c!r}; allowed: {', '.join(names)}")

    with _numeric("reference"):
        ref = build_reference(sc.reference, nominal, sc.timing.duration)
    with _numeric("disturbance"):
        dist = build_disturbance(sc.disturbance, plant, sc.seed)  # the true plant's coefficients map waves to forces

    eta0 = per_dof(sc.initial.eta, names, "initial.eta", keys="dof")
    nu0 = per_dof(sc.initial.nu, info.vel, "initial.nu", keys="vel")
    if sc.initial.from_reference:
        if sc.initial.eta is not None or sc.initial.nu is not None:
            raise ScenarioError("initial.from_reference", "cannot be combined with initial.eta or initial.nu")
        R, Rd, _ = ref.evaluate(np.array([0.0]))
        eta0 = R[0]
        nu0 = np.linalg.solve(kinematics_matrix(nominal, eta0), Rd[0])
    x0 = np.concatenate([eta0, nu0])
    pitch = nominal.structure.pitch
    if pitch >= 0 and abs(math.cos(eta0[pitch])) < 1e-6:
        raise ScenarioError(f"initial.eta.{names[pitch]}", "pitch at the Euler singularity (|cos(theta)| < 1e-6)")

    guided = sc.guidance is not None
    ctl_names = controlled_names(nominal, guided)
    active = _controlled(sc.controller.dofs, nominal, ctl_names, guided)  # before the gains (keyed by these names)
    # controller and observer: the registered blocks pack their specs (see marinesmc.blocks)
    ctx = BlockContext(vehicle=nominal, dof=ctl_names, vel=info.vel, inputs=info.inputs, Tc=dt * n_sub,
                       control_rate_hz=tm.control_rate_hz, n_steps=n_steps, observer=sc.observer)
    cblock = blocks.controller(sc.controller.kind)
    oblock = blocks.observer(sc.observer.kind)
    try:
        with _numeric("controller"):
            cpk = cblock.pack(sc.controller, ctx)
        with _numeric("observer"):
            opk = oblock.pack(sc.observer, ctx)
    except MemoryError:
        raise ScenarioError("timing.duration", f"the controller's state for {n_steps} steps does not fit in "
                                               "memory") from None

    # actuators
    inputs = info.inputs
    a = sc.actuators
    u_lo, u_hi = build_limits(a, inputs, active)
    tp = tc = np.zeros(0)
    thruster_names: list[str] = []
    if a.thrusters is None:
        for fld in ("allocation_weights", "thrust_rate_limit"):
            if getattr(a, fld):
                raise ScenarioError(f"actuators.{fld}", "needs a thruster chain (actuators.thrusters)")
        if a.allocation != "pinv":
            raise ScenarioError("actuators.allocation", "allocates thrusts: it needs a thruster chain "
                                "(actuators.thrusters); allowed without one: pinv")
    if a.thrusters is not None:
        with _numeric("actuators.thrusters"):
            tp, tc, thruster_names = build_thrusters(a.thrusters, nominal, dt, active, ctl_names, Tc=dt * n_sub,
                                                     allocation=a.allocation, weights=a.allocation_weights,
                                                     rate=a.thrust_rate_limit)
        if a.thrusters.lag != "none" and (a.time_constant > 0 or a.rate_limit):
            raise ScenarioError("actuators.thrusters.lag", "cannot be combined with actuators.time_constant or "
                                "actuators.rate_limit (the thrusters' own lag is the actuator dynamics)")
    rate = build_rates(a, inputs)

    # sensors
    with _numeric("sensors.noise"):
        noise_eta, noise_nu, drop = build_sensors(sc.sensors, names, info.vel, n_steps, sc.seed)
    faults = compile_faults(sc.faults, dof=names, vel=info.vel, inputs=inputs, thruster_names=thruster_names,
                            n_steps=n_steps, Tc=dt * n_sub, seed=sc.seed, delay_eta=sc.sensors.delay.eta,
                            delay_nu=sc.sensors.delay.nu)

    return Built(
        scenario=sc, plant=plant, nominal=nominal, dt=dt, n_sub=n_sub, n_steps=n_steps,
        reference=ref, disturbance=dist, x0=x0,
        controller=cblock, ctrl_params=_f8(cpk.params), ctrl_state=_f8(cpk.state), internal_names=list(cpk.internals),
        ctrl_packed=cpk, observer=oblock, obs_params=_f8(opk.params), obs_state=_f8(opk.state),
        u_lo=u_lo, u_hi=u_hi,
        delay_eta=sc.sensors.delay.eta, delay_nu=sc.sensors.delay.nu, delay_u=a.delay,
        lag_a=math.exp(-dt / a.time_constant) if a.time_constant > 0 else 0.0,
        rate=rate, thruster_params=tp, thruster_names=thruster_names, ctrl_chain=tc,
        env_params=_env(sc, plant),
        noise_eta=noise_eta, noise_nu=noise_nu, dropout=drop, faults=faults,
        guidance_params=build_guidance(sc.guidance, nominal, sc.avoidance is not None),
        **build_avoidance(sc.avoidance, nominal, ref),
    )


def _env(sc: Scenario, plant: Vehicle) -> np.ndarray:
    with _numeric("environment"):
        return build_environment(sc.environment, plant)


def controlled_names(veh: Vehicle, guided: bool) -> list[str]:
    """The names of the DOFs as the controller sees them: the vehicle's, with x and y named by their speeds
    (u, v) under guidance, whose controller tracks the speeds along the path (see marinesmc.stages.guidance)."""
    return list(veh.info.controlled(guided))


def _controlled(dofs: list[str] | None, veh: Vehicle, names: list[str], guided: bool) -> np.ndarray | None:
    """The input channels of ``controller.dofs`` (None: all), given the DOF names the controller sees
    (:func:`controlled_names`). One channel per DOF is needed (a body wrench: X acts on x, ..., N on psi).
    With guidance the controller tracks the surge and sway speeds, not x and y: they are named u and v."""
    if dofs is None:
        return None
    if not veh.structure.body_frame or len(veh.info.inputs) != len(names):
        raise ScenarioError("controller.dofs", f"needs a vehicle with one input per DOF (a body wrench); "
                            f"{veh.model} has inputs {', '.join(veh.info.inputs)}")
    bad = [d for d in dofs if d not in names]
    if bad or not dofs or len(set(dofs)) != len(dofs):
        hint = ""
        if bad and guided and bad[0] in ("x", "y"):
            hint = f"with guidance the controller tracks the speed {names[veh.info.dof.index(bad[0])]}, not " \
                   f"{bad[0]}; "
        elif bad and not guided and bad[0] in veh.info.vel and bad[0] not in veh.info.dof:
            hint = f"{bad[0]} (a speed) is controlled only with a [guidance] section; "
        elif bad:
            hint = f"{bad[0]} is unknown; "
        raise ScenarioError("controller.dofs", f"{hint}give distinct DOF names; allowed: {', '.join(names)}")
    return np.array([d in dofs for d in names])


def in_water(sc: Scenario) -> bool:
    """Whether a scenario's plant is in a water velocity field (its structure's water kernels then run)."""
    return sc.environment.kind != "none"


def provenance(b: Built, wall: float) -> dict[str, Any]:
    """The provenance record of a run built as ``b`` that took ``wall`` s: the scenario, seed and options,
    package and library versions, machine, creation time (UTC), vehicle, timing, blocks, plugins (with
    SHA-256) and the fault schedule."""
    import numba

    sc = b.scenario
    return {
        "scenario": sc.to_dict(),
        "seed": sc.seed,
        "options": dict(sc.options),
        "package": "marinesmc",
        "package_version": __version__,
        "numba_version": numba.__version__,
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "machine": f"{platform.system()} {platform.machine()} ({platform.node()})",
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "wall_time_s": wall,
        "vehicle": {
            "name": sc.vehicle.name or b.nominal.model,
            "file": sc.vehicle.file,
            "file_sha256": sc.vehicle.file_sha256,
            "model": b.nominal.model,
            "variant": b.nominal.variant,
            "options": dict(b.nominal.options),
            "nominal_params": dict(b.nominal.params),
            "plant_params": dict(b.plant.params),
        },
        "timing": {"plant_dt_s": b.dt, "control_dt_s": b.Tc, "plant_steps_per_control": b.n_sub,
                   "control_steps": b.n_steps},
        "disturbance_frame_logged": "body" if b.nominal.structure.body_frame else "generalised",
        "blocks": {role: _block_provenance(blk) for role, blk in (("controller", b.controller),
                                                                 ("observer", b.observer))},
        "plugins": [{"path": p, "sha256": blocks.file_sha256(p)} for p in sc.plugins],
        "faults": b.faults.schedule,
    }


def _block_provenance(blk: blocks.Block) -> dict[str, Any]:
    """Which block ran: its kind, module, source file and the file's SHA-256."""
    f, h = blocks.module_source(blk.module)
    return {"kind": blk.kind, "module": blk.module, "file": f, "sha256": h}


