"""Build the blocks of a scenario and run the compiled closed loop.

``simulate(scenario) -> Result`` is a pure function of plain data: no global state, seeded
randomness only, so the same scenario gives bit-identical arrays in any process.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import platform
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from marinesmc import blocks
from marinesmc._version import __version__
from marinesmc.blocks import BlockContext, ControllerBlock, ObserverBlock, Packed, per_dof
from marinesmc.errors import NumericalError, ScenarioError
from marinesmc.scenario.load import Scenario, load_scenario
from marinesmc.sim.loop import FAIL_REASONS, log_layout
from marinesmc.sim.result import Result
from marinesmc.stages.disturbance import FRAME_BODY, FRAME_EARTH, CompiledDisturbance
from marinesmc.stages.faults import CompiledFaults, compile_faults
from marinesmc.stages.reference import HEADING_TANGENT, CompiledReference
from marinesmc.vehicles import Vehicle, build_vehicle, hydrofoil2, perturbed
from marinesmc.vehicles.base import model_view

_BIG = 1e300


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
    #: path-following guidance parameters (empty: none; see marinesmc.guidance)
    guidance_params: np.ndarray
    #: the fault events resolved into the loop's arrays (see marinesmc.faults)
    faults: CompiledFaults

    @property
    def Tc(self) -> float:
        return self.dt * self.n_sub


def _window(t_on: float | None, t_off: float | None) -> tuple[float, float]:
    return (-math.inf if t_on is None else t_on, math.inf if t_off is None else t_off)


def build_reference(sc: Scenario, veh: Vehicle) -> CompiledReference:
    names = veh.info.dof
    n = len(names)
    ref = CompiledReference(n)
    spec = sc.reference
    kind = spec.kind
    idx = {nm: i for i, nm in enumerate(names)}

    def need(*dofs: str) -> None:
        missing = [d for d in dofs if d not in idx]
        if missing:
            raise ScenarioError(
                "reference.kind", f"{kind!r} needs DOF {', '.join(missing)}; {veh.model} has {', '.join(names)}"
            )

    if kind == "constant":
        v = per_dof(spec.value, names, "reference.value")
        for i in range(n):
            ref.poly(i, v[i])
    elif kind == "step":
        v = per_dof(spec.value, names, "reference.value")
        v0 = per_dof(spec.initial, names, "reference.initial")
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
        tt = np.arange(0.0, sc.timing.duration + 4 * step, step)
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


def add_channels(dist: CompiledDisturbance, channels: dict, names: tuple[str, ...], field: str) -> None:
    for ch, c in channels.items():
        if ch not in names:
            raise ScenarioError(f"{field}.{ch}", f"unknown channel; allowed: {', '.join(names)}")
        i = names.index(ch)
        w = _window(c.t_on, c.t_off)
        if c.offset != 0.0:
            dist.const(i, c.offset, *w)
        if c.amplitude != 0.0:
            ph = c.phase - (math.pi / 2 if c.function == "sin" else 0.0)
            dist.cos(i, c.amplitude, c.frequency, ph, *w)
        for term in c.terms:
            tw = _window(term.t_on if term.t_on is not None else c.t_on,
                         term.t_off if term.t_off is not None else c.t_off)
            ph = term.phase - (math.pi / 2 if term.function == "sin" else 0.0)
            dist.cos(i, term.amplitude, term.frequency, ph, *tw)


def build_disturbance(sc: Scenario, veh: Vehicle) -> CompiledDisturbance:
    names = veh.info.dof
    spec = sc.disturbance
    dist = CompiledDisturbance(len(names), FRAME_EARTH if spec.frame == "earth" else FRAME_BODY)
    add_channels(dist, spec.channels, names, "disturbance.channels")
    if spec.waves is not None:
        _add_waves(dist, sc, veh)
    if spec.table is not None:
        tab = spec.table
        y = np.zeros((len(tab.t), len(names)))
        for ch, v in tab.values.items():
            if ch not in names:
                raise ScenarioError(f"disturbance.table.values.{ch}", f"unknown channel; allowed: {', '.join(names)}")
            y[:, names.index(ch)] = v
        dist.table(np.asarray(tab.t, float), y)
    return dist


def _add_waves(dist: CompiledDisturbance, sc: Scenario, veh: Vehicle) -> None:
    """Expand the irregular sea into cosine terms of the disturbance (time-only, frame of nu)."""
    from marinesmc.stages import waves as W

    w = sc.disturbance.waves
    if w.map == "liu2019_foil":
        if veh.model != "hydrofoil_liu2019":
            raise ScenarioError("disturbance.waves.map",
                                f"liu2019_foil needs vehicle hydrofoil_liu2019, not {veh.model}")
        if len(w.foil_x) != 2 or len(w.foil_depth) != 2 or w.foil_x[0] == w.foil_x[1]:
            raise ScenarioError("disturbance.waves.foil_x", "needs two distinct foil positions (aft, bow)")
    speed = w.speed if w.speed is not None else veh.params.get("U_e", 0.0)
    try:
        comp = W.discretise(w.spectrum, w.Hs, Tp=w.Tp, gamma=w.gamma, omega_lo=w.omega_lo, omega_hi=w.omega_hi,
                            d_omega=w.d_omega, speed=speed, chi=math.radians(w.chi_deg),
                            seed=sc.seed if w.seed is None else w.seed)
    except ValueError as exc:
        raise ScenarioError("disturbance.waves.d_omega", str(exc)) from None
    p = veh.pack()
    D = p[hydrofoil2.H2_D:hydrofoil2.H2_D + 4].reshape(2, 2)
    for ch, amp, om, ph in W.liu2019_foil_map(comp, x_a=w.foil_x[0], x_b=w.foil_x[1], depth_a=w.foil_depth[0],
                                              depth_b=w.foil_depth[1], a1=veh.params["a1"], b4=veh.params["b4"],
                                              D=D):
        dist.cos(ch, amp, om, ph)


def _build_thrusters(spec, veh: Vehicle, dt: float, active: np.ndarray | None = None,
                     names: list[str] | None = None) -> tuple[np.ndarray, list[str]]:
    from marinesmc.stages import thrusters as TH

    inputs = veh.info.inputs
    if not (veh.structure.body_frame and inputs and all(c in TH.WRENCH for c in inputs)
            and len(set(inputs)) == len(inputs)):
        raise ScenarioError("actuators.thrusters", f"thruster allocation needs a vehicle whose inputs are body-wrench "
                            f"channels ({', '.join(TH.WRENCH)}); {veh.model} has {', '.join(inputs)}")
    if spec.layout == "bluerov2_heavy":
        if len(inputs) != 6:
            raise ScenarioError("actuators.thrusters.layout", f"bluerov2_heavy is a 6-DOF layout; {veh.model} takes "
                                f"{', '.join(inputs)}: give layout = custom with positions and directions")
        pos, dirs = TH.BLUEROV2_HEAVY_POSITIONS, TH.BLUEROV2_HEAVY_DIRECTIONS
    else:
        if not spec.positions or not spec.directions:
            raise ScenarioError("actuators.thrusters.positions", "a custom layout needs positions and directions")
        pos, dirs = spec.positions, spec.directions
    try:
        T = TH.allocation_matrix(pos, dirs)[[TH.WRENCH.index(c) for c in inputs]]
    except ValueError as exc:
        fld = "directions" if "direction" in str(exc) else "positions"
        raise ScenarioError(f"actuators.thrusters.{fld}", str(exc)) from None
    nr = T.shape[0]
    act = np.ones(nr, dtype=bool) if active is None else active
    rank = np.linalg.matrix_rank(T[act])
    if rank < int(np.sum(act)):
        dof = names or veh.info.dof
        # a DOF is not independently controllable where dropping it leaves the rank unchanged
        weak = [dof[i] for i in np.flatnonzero(act)
                if np.linalg.matrix_rank(T[act & (np.arange(nr) != i)]) == rank]
        asked = "every DOF" if active is None else "controller.dofs"
        raise ScenarioError("actuators.thrusters", f"the layout cannot act on {', '.join(weak)} independently "
                            f"(allocation rank {rank} < {int(np.sum(act))} for {asked}); set controller.dofs to the "
                            f"DOFs it controls")
    for fld in ("deadband_us", "plant_deadband_us"):
        lo, hi = getattr(spec, fld)
        if not 1100 < lo <= 1500 <= hi < 1900:
            raise ScenarioError(f"actuators.thrusters.{fld}", "needs 1100 < low <= 1500 <= high < 1900 (us)")
    model = {"ideal": TH.MODEL_IDEAL, "t200": TH.MODEL_T200, "quadratic": TH.MODEL_QUADRATIC}[spec.model]
    m = T.shape[1]
    maxima = []
    for fld in ("forward_max", "reverse_max"):
        v = getattr(spec, fld)
        if isinstance(v, list) and len(v) != m:
            raise ScenarioError(f"actuators.thrusters.{fld}", f"needs one value per thruster ({m}), got {len(v)}")
        if v is not None and spec.model == "t200":
            raise ScenarioError(f"actuators.thrusters.{fld}", "the t200 model has its own thrust curve; allowed "
                                "with model = ideal or quadratic")
        maxima.append(v)
    if spec.model == "quadratic" and spec.k_thrust is None:
        raise ScenarioError("actuators.thrusters.k_thrust", "model = quadratic needs the thrust coefficient k "
                            "(N s^2/rad^2): T = k n|n|")
    for fld in ("k_thrust", "k_thrust_reverse"):
        if spec.model != "quadratic" and getattr(spec, fld) is not None:
            raise ScenarioError(f"actuators.thrusters.{fld}", "only with model = quadratic")
    lag = None
    if spec.lag == "t200":
        lag = (TH.LAG_T200, TH.lag_discretised(dt=dt))
    elif spec.lag == "first_order":
        if spec.model != "quadratic" or spec.time_constant is None:
            raise ScenarioError("actuators.thrusters.lag", "first_order lags the propeller speed: it needs model "
                                "= quadratic and time_constant (s)")
        lag = (TH.LAG_SPEED, TH.speed_lag(spec.time_constant, dt))
    if spec.time_constant is not None and spec.lag != "first_order":
        raise ScenarioError("actuators.thrusters.time_constant", "only with lag = first_order")
    tp = TH.pack(T, spec.f_max, model, tuple(spec.deadband_us), tuple(spec.plant_deadband_us),
                 thrust_max=tuple(maxima), active=active, k=spec.k_thrust or 0.0, lag=lag,
                 k_reverse=spec.k_thrust_reverse)
    return tp, [f"T{i + 1}" for i in range(T.shape[1])]


def _build_environment(spec, plant: Vehicle) -> np.ndarray:
    if spec.kind == "none":
        return np.zeros(0)
    st = plant.structure
    if not st.water or st.environment is None:
        raise ScenarioError("environment.kind", f"{plant.model} ({st.name}) takes no water velocity field; "
                            "allowed: none")
    if len(spec.current) != 3:
        raise ScenarioError("environment.current", f"needs 3 values (north, east, down), got {len(spec.current)}")
    return st.environment(spec, plant.pack())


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
    check_memory(sc, n, len(info.inputs), n_steps)
    if sc.metrics.channels is not None:
        for c in sc.metrics.channels:
            if c not in names:
                raise ScenarioError("metrics.channels", f"unknown channel {c!r}; allowed: {', '.join(names)}")

    with _numeric("reference"):
        ref = build_reference(sc, nominal)
    with _numeric("disturbance"):
        dist = build_disturbance(sc, plant)  # the true plant's coefficients map waves to forces

    eta0 = per_dof(sc.initial.eta, names, "initial.eta")
    nu0 = per_dof(sc.initial.nu, info.vel, "initial.nu")
    if sc.initial.from_reference:
        if sc.initial.eta is not None or sc.initial.nu is not None:
            raise ScenarioError("initial.from_reference", "cannot be combined with initial.eta or initial.nu")
        R, Rd, _ = ref.evaluate(np.array([0.0]))
        eta0 = R[0]
        nu0 = np.linalg.solve(_kinematics(nominal, eta0), Rd[0])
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
    u_lo = np.full(len(inputs), -np.inf)
    u_hi = np.full(len(inputs), np.inf)
    if a.limit:
        lim = per_dof(a.limit, inputs, "actuators.limit", default=np.inf)
        u_lo, u_hi = -lim, lim
    for side, arr, fld in (("lower", u_lo, a.lower), ("upper", u_hi, a.upper)):
        for k, val in fld.items():
            if k not in inputs:
                raise ScenarioError(f"actuators.{side}.{k}", f"unknown input channel; allowed: {', '.join(inputs)}")
            arr[inputs.index(k)] = val
    if np.any(u_lo >= u_hi):
        raise ScenarioError("actuators", "every lower limit must be below its upper limit")
    if active is not None:  # a passive channel: limits [0, 0], and the control update zeroes its command
        u_lo[~active] = 0.0
        u_hi[~active] = 0.0
    tp = np.zeros(0)
    thruster_names: list[str] = []
    if a.thrusters is not None:
        with _numeric("actuators.thrusters"):
            tp, thruster_names = _build_thrusters(a.thrusters, nominal, dt, active, ctl_names)
        if a.thrusters.lag != "none" and (a.time_constant > 0 or a.rate_limit):
            raise ScenarioError("actuators.thrusters.lag", "cannot be combined with actuators.time_constant or "
                                "actuators.rate_limit (the thrusters' own lag is the actuator dynamics)")
    rate = np.full(len(inputs), np.inf)
    for k, val in a.rate_limit.items():
        if k not in inputs:
            raise ScenarioError(f"actuators.rate_limit.{k}", f"unknown input channel; allowed: {', '.join(inputs)}")
        rate[inputs.index(k)] = val

    # sensors
    ns = sc.sensors.noise
    s_eta = per_dof(ns.eta, names, "sensors.noise.eta")
    s_nu = per_dof(ns.nu, info.vel, "sensors.noise.nu")
    if np.any(s_eta < 0) or np.any(s_nu < 0):
        raise ScenarioError("sensors.noise", "standard deviations must be >= 0")
    if sc.sensors.velocity == "differenced" and (sc.sensors.delay.nu or np.any(s_nu > 0)):
        raise ScenarioError("sensors.velocity", "a differenced velocity comes from the delayed, noisy pose: "
                                                "leave sensors.delay.nu and sensors.noise.nu unset")
    streams = np.random.SeedSequence(sc.seed).spawn(3)  # noise eta, noise nu, dropouts (children by index)
    noise_eta = np.zeros((0, n))
    noise_nu = np.zeros((0, n))
    with _numeric("sensors.noise"):
        if np.any(s_eta > 0):
            noise_eta = np.random.default_rng(streams[0]).standard_normal((n_steps + 1, n)) * s_eta
        if np.any(s_nu > 0):
            noise_nu = np.random.default_rng(streams[1]).standard_normal((n_steps + 1, n)) * s_nu
    dp = sc.sensors.dropout
    drop = np.zeros((0, 2), dtype=np.uint8)
    if dp.eta > 0 or dp.nu > 0:  # 1: the sample of that signal (eta, nu) is lost; never the first one
        drop = (np.random.default_rng(streams[2]).uniform(size=(n_steps + 1, 2)) < [dp.eta, dp.nu]).astype(np.uint8)
        drop[0] = 0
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
        rate=rate, thruster_params=tp, thruster_names=thruster_names,
        env_params=_env(sc, plant),
        noise_eta=noise_eta, noise_nu=noise_nu, dropout=drop, faults=faults,
        guidance_params=build_guidance(sc, nominal),
        **build_avoidance(sc, nominal, ref),
    )


def _env(sc: Scenario, plant: Vehicle) -> np.ndarray:
    with _numeric("environment"):
        return _build_environment(sc.environment, plant)


def build_avoidance(sc: Scenario, veh: Vehicle, ref: CompiledReference) -> dict[str, Any]:
    from marinesmc.stages.avoidance import OBSTACLE_COLS, obstacle_rows

    a = sc.avoidance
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


def build_guidance(sc: Scenario, veh: Vehicle) -> np.ndarray:
    """The packed guidance of a scenario (empty without one); checks that the vehicle has x, y and psi with
    kinematics that keep translation and rotation apart (the controller's path coordinates need it)."""
    from marinesmc.stages import guidance as G
    from marinesmc.vehicles.base import N_MX

    g = sc.guidance
    if g is None:
        return np.zeros(0)
    names = veh.info.dof
    if not all(d in names for d in ("x", "y", "psi")) or not veh.structure.body_frame:
        raise ScenarioError("guidance", f"path following needs a vehicle with DOF x, y and psi and body-frame "
                            f"velocities; {veh.model} has {', '.join(names)}")
    if sc.avoidance is not None:
        raise ScenarioError("guidance", "cannot be combined with avoidance (both move the x, y reference)")
    ix, iy, ipsi = names.index("x"), names.index("y"), names.index("psi")
    iz = names.index("z") if "z" in names else -1
    trans = [i for i in (ix, iy, iz) if i >= 0]
    rot = [i for i in range(veh.n) if i not in trans]
    MX = np.zeros((N_MX, veh.n, veh.n))
    for eta in np.random.default_rng(0).uniform(-1.0, 1.0, (3, veh.n)):
        J = _kinematics(veh, eta, MX)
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
    return G.pack(g.law, wp, g.lookahead, gain, g.switch_distance, g.speed, g.speed_time_constant, g.heading_omega,
                  g.heading_zeta, rmax, ix, iy, iz, ipsi)


ProgressFn = Callable[[int, int], None]

_ENTRIES: dict[tuple, Any] = {}


def controlled_names(veh: Vehicle, guided: bool) -> list[str]:
    """The names of the DOFs as the controller sees them: the vehicle's, with x and y named by their speeds
    (u, v) under guidance, whose controller tracks the speeds along the path (see marinesmc.guidance)."""
    names = list(veh.info.dof)
    if guided:
        for d in ("x", "y"):
            if d in names:
                names[names.index(d)] = veh.info.vel[veh.info.dof.index(d)]
    return names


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


def _kinematics(veh: Vehicle, eta: np.ndarray, MX: np.ndarray | None = None) -> np.ndarray:
    """J(eta) of a vehicle (its structure's compiled kinematics), a view into ``MX`` (N_MX x n x n; a new
    buffer where not given)."""
    from marinesmc.vehicles.base import MX_J, N_MX

    if MX is None:
        MX = np.zeros((N_MX, veh.n, veh.n))
    veh.structure.kinematics(np.ascontiguousarray(eta, dtype=np.float64), MX)
    return MX[MX_J]


def _layout_key(v: Any) -> Any:
    """What numba's type of a loop argument depends on, read cheaply: for an array its dtype, dimensions,
    contiguity, alignment and writability; for a named tuple its class and its fields' keys; for a bool, int
    or float its Python type. None where that is not enough to tell (then numba.typeof decides)."""
    if isinstance(v, np.ndarray):
        f = v.flags
        return (v.dtype.str, v.ndim, f.c_contiguous, f.f_contiguous, f.aligned, f.writeable)
    if isinstance(v, tuple):
        keys = [_layout_key(x) for x in v]
        return None if any(k is None for k in keys) else (type(v), *keys)
    if type(v) in (bool, float) or (type(v) is int and -(2 ** 63) <= v < 2 ** 63):
        return type(v)
    return None


def loop_entry(groups: tuple) -> Any:
    """The compiled loop for the types of its input groups (compiled or loaded from the numba cache once
    per process; the control update is a function pointer, so one loop serves every block). A run whose
    groups have the layout of an earlier run's reuses its entry without asking numba for their types."""
    import numba

    from marinesmc.sim.loop import FUNCTION_TYPES, run_loop

    key = _layout_key(groups)
    entry = _ENTRIES.get(key) if key is not None else None
    if entry is not None:
        return entry
    sig = (numba.types.int64, numba.types.int64) + FUNCTION_TYPES + tuple(numba.typeof(g) for g in groups)
    entry = _ENTRIES.get(sig)
    if entry is None:
        entry = run_loop.compile(sig)
        _ENTRIES[sig] = entry
    if key is not None:
        _ENTRIES[key] = entry
    return entry


class _Runner:
    """The loop's arrays for one built scenario, stepped in chunks of control steps."""

    def __init__(self, b: Built, extra_obstacles: int = 0):
        from marinesmc.stages.avoidance import AS_LEN, OBSTACLE_COLS
        from marinesmc.stages.guidance import GS_LEN, LOG_NAMES

        self.b = b
        sc = b.scenario
        nom = b.nominal
        n = nom.n
        n_u = len(nom.info.inputs)
        self.n_int = len(b.internal_names)
        self.log_every = sc.timing.log_every
        n_rows = b.n_steps // self.log_every + 1
        self.log_meas = bool(b.delay_eta or b.delay_nu or b.noise_eta.shape[0] or b.noise_nu.shape[0]
                             or sc.sensors.velocity == "differenced" or b.dropout.shape[0] or b.faults.sensors)
        self.log_dhat = b.observer.estimates
        self.n_thrust = len(b.thruster_names) if b.faults.log_thrust else 0
        self.n_guid = len(LOG_NAMES) if b.guidance_params.shape[0] else 0
        self.layout = log_layout(n, n_u, self.n_int, self.log_meas, self.log_dhat, len(b.thruster_names),
                                 self.n_thrust, self.n_guid)
        width = max(stop for _, stop in self.layout.values())
        self.log = np.zeros((n_rows, width))
        self.x = b.x0.astype(np.float64).copy()
        self.cs = b.ctrl_state.astype(np.float64).copy()
        self.os = b.obs_state.astype(np.float64).copy()
        self.status = np.zeros(3, dtype=np.int64)
        self.fail = np.zeros(1 + 2 * n)
        self.buf_eta = np.zeros((b.delay_eta + 1 + b.faults.extra_eta, n))  # + the delay jitter's longest
        self.buf_nu = np.zeros((b.delay_nu + 1 + b.faults.extra_nu, n))
        self.fault_state = b.faults.fs.copy()
        self.buf_u = np.zeros((b.delay_u + 1, n_u))
        self.u_lag = np.zeros(n_u)
        self.u_rl = np.zeros(n_u)
        self.ref_args = b.reference.arrays()
        self.dist_args = b.disturbance.arrays()
        self.ang = np.asarray(nom.info.angles, dtype=np.int64)
        self.p_plant = b.plant.pack()
        self.p_nom = nom.pack()
        self.MX, self.VC = model_view(self.p_nom, nom.structure)  # the nominal model's constant rows filled
        self.du_max = b.rate * b.dt
        # obstacles: the scenario's, then rows that a fleet driver refreshes (other vessels)
        obs = b.apf_obstacles
        self.n_fixed_obstacles = obs.shape[0]
        # (simulate_fleet fills the extra rows before the first step)
        self.obstacles = np.ascontiguousarray(np.vstack([obs, np.zeros((extra_obstacles, OBSTACLE_COLS))]))
        self.apf_state = np.zeros(AS_LEN)
        self.guidance_state = np.zeros(GS_LEN if self.n_guid else 0)
        n_thr = len(b.thruster_names)
        self.thr_x = np.zeros(3 * n_thr)  # thruster lag states (used only with a lag)
        # previous measured pose, for a velocity differenced from it (empty: velocity measured)
        self.vel_st = np.zeros(n if sc.sensors.velocity == "differenced" else 0)
        self.wall = 0.0
        self.total = b.n_steps + 1
        self._compiled: tuple | None = None

    def groups(self) -> tuple:
        """The loop's named input groups (see :mod:`marinesmc.sim.loop`), views of this runner's arrays."""
        from marinesmc.sim import loop as L

        b = self.b
        sc = b.scenario
        n = b.nominal.n
        terms, tab_t, tab_c, tab_mask, heading, ix, iy, ipsi = self.ref_args
        return (
            L.Timing(int(b.n_steps), float(b.dt), int(b.n_sub), int(self.log_every),
                     float(sc.timing.max_abs_state)),
            L.Plant(self.p_plant, self.p_nom, self.x, self.ang, b.env_params, self.MX, self.VC),
            L.Reference(terms, tab_t, tab_c, tab_mask, int(heading), int(ix), int(iy), int(ipsi), b.apf_params,
                        self.obstacles, self.apf_state, b.guidance_params, self.guidance_state),
            L.Disturbance(*self.dist_args),
            L.Sensors(self.buf_eta, self.buf_nu, b.noise_eta, b.noise_nu, b.dropout, self.vel_st),
            L.Actuators(b.u_lo, b.u_hi, self.buf_u, float(b.lag_a), self.u_lag, self.du_max, self.u_rl,
                        b.thruster_params, self.thr_x),
            L.Blocks(b.ctrl_params, self.cs, b.obs_params, self.os, int(self.n_int),
                     int(b.controller.need_mask | b.observer.need_mask)),
            L.Faults(b.faults.fp, self.fault_state, b.faults.rnd, bool(self.n_thrust)),
            L.Log(self.log, bool(self.log_meas), bool(self.log_dhat), self.status, self.fail),
            L.scratch(n, int(b.n_sub), int(self.dist_args[1].shape[0]), int(b.u_lo.shape[0]),
                      int(b.thruster_params[0]) if b.thruster_params.shape[0] else 0, int(self.n_int)),
        )

    def _loop(self) -> tuple:
        """(compiled loop, its function pointers, the loop's named input groups), built on first use."""
        if self._compiled is None:
            from marinesmc.sim import loop as L
            from marinesmc.sim import warm as _warm
            from marinesmc.sim.control import control_update

            b = self.b
            groups = self.groups()
            stages = L.stages(b.faults.fp, b.thruster_params, b.apf_params)
            helper = _warm.start_beside_loop(b, stages) if not _ENTRIES else None
            try:
                entry = loop_entry(groups)
                if helper is not None:
                    helper.join()
            finally:  # interrupted: the helper ends first (a finished one is only reaped)
                if helper is not None:
                    from marinesmc._pool import end_processes

                    end_processes([helper])
            from marinesmc.stages.guidance import GUIDE_SIG, guidance_apply, guidance_none
            from marinesmc.vehicles.base import kernels

            guide = guidance_apply if b.guidance_params.shape[0] else guidance_none
            L.ensure_compiled(guide, GUIDE_SIG)
            L.compile_stages(stages)
            self._compiled = (entry, (control_update(b.controller, b.observer),
                                      *kernels(b.nominal.structure, in_water(b.scenario)), guide, *stages), groups)
        return self._compiled

    def step(self, k0: int, k1: int) -> None:
        """Run control steps k0 .. k1-1 (0 <= k0 <= k1 <= n_steps + 1: step n_steps logs the final state);
        raise NumericalError on failure."""
        b = self.b
        if not 0 <= k0 <= k1 <= b.n_steps + 1:  # the compiled loop does not check: its log has n_steps + 1 rows
            raise ValueError(f"control steps {k0} .. {k1} outside 0 .. {b.n_steps + 1}")
        t0 = time.perf_counter()
        entry, kernels, groups = self._loop()
        for a in groups[-1]:  # the scratch arrays (loop.Scratch, the last group) start at zero in every call
            a.fill(0.0)
        try:
            entry(int(k0), int(k1), *kernels, *groups)
        except ArithmeticError as exc:  # a compiled kernel divided by zero (numba raises, never writes NaN)
            self.status[0] = -1
            self.fail[0] = int(self.status[1]) * b.Tc
            self.fail[1:] = self.x
            reason = (f"{type(exc).__name__} in a compiled block (controller, observer, guidance, vehicle or an "
                      f"optional stage): {exc}")
        else:
            reason = FAIL_REASONS.get(int(self.status[0]), "")
        self.wall += time.perf_counter() - t0
        if self.status[0] != 0:
            nom = b.nominal
            names = [f"eta.{d}" for d in nom.info.dof] + [f"nu.{d}" for d in nom.info.vel]
            state = {nm: float(v) for nm, v in zip(names, self.fail[1:], strict=True)}
            raise NumericalError(reason, float(self.fail[0]), state, b.scenario.name)

    def result(self) -> Result:
        b = self.b
        nom = b.nominal
        layout = self.layout
        log = self.log[:int(self.status[2])]
        arrays = {name: log[:, a:b_] for name, (a, b_) in layout.items()
                  if name not in ("internals", "thrusters", "thrust_cmd", "thrust", "guidance")}
        arrays["t"] = arrays["t"][:, 0].copy()
        internals = {nm: log[:, layout["internals"][0] + i].copy() for i, nm in enumerate(b.internal_names)}
        for i, nm in enumerate(b.thruster_names):  # unclipped normalised command per thruster
            internals[f"thruster.u.{nm}"] = log[:, layout["thrusters"][0] + i].copy()
        if self.n_thrust:  # with thruster faults: the chain's thrust and the delivered thrust (N)
            for i, nm in enumerate(b.thruster_names):
                internals[f"thruster.thrust_cmd.{nm}"] = log[:, layout["thrust_cmd"][0] + i].copy()
                internals[f"thruster.thrust.{nm}"] = log[:, layout["thrust"][0] + i].copy()
        if self.n_guid:  # the path-following signals (see marinesmc.guidance)
            from marinesmc.stages.guidance import LOG_NAMES

            for i, nm in enumerate(LOG_NAMES):
                internals[f"guidance.{nm}"] = log[:, layout["guidance"][0] + i].copy()
        if not self.log_dhat:
            arrays["disturbance_estimate"] = None
        if not self.log_meas:  # the controller saw the true state: measurement = state, exactly
            arrays["eta_meas"] = arrays["eta"].copy()
            arrays["nu_meas"] = arrays["nu"].copy()
        for k, v in arrays.items():
            if v is not None:
                arrays[k] = np.ascontiguousarray(v)
        return Result(
            dof=nom.info.dof, inputs=nom.info.inputs, vel=nom.info.vel,
            dof_units=nom.info.dof_units, input_units=nom.info.input_units,
            angles=nom.info.angles,
            t=arrays["t"], eta=arrays["eta"], nu=arrays["nu"], eta_ref=arrays["eta_ref"],
            eta_meas=arrays["eta_meas"], nu_meas=arrays["nu_meas"],
            tau_cmd=arrays["tau_cmd"], tau_applied=arrays["tau_applied"],
            disturbance=arrays["disturbance"], disturbance_estimate=arrays["disturbance_estimate"],
            internals=internals, provenance=provenance(b, self.wall),
            faults=b.faults.flags(log.shape[0], self.log_every),
        )


def run_built(b: Built, progress: ProgressFn | None = None, chunks: int = 1) -> Result:
    """Run the compiled loop on built blocks; raises NumericalError on failure."""
    if b.scenario.fleet is not None:
        raise ScenarioError("fleet", "a fleet scenario gives one result per vessel: use simulate_fleet")
    run = _Runner(b)
    edges = np.linspace(0, run.total, max(1, chunks) + 1).astype(np.int64)
    for c0, c1 in zip(edges[:-1], edges[1:], strict=True):
        if c1 <= c0:
            continue
        run.step(int(c0), int(c1))
        if progress is not None:
            progress(int(c1), run.total)
    return run.result()


def fleet_scenarios(sc: Scenario) -> list[Scenario]:
    """One scenario per vessel of a fleet: the base without ``fleet``, plus the vessel's overrides;
    named ``<scenario>.<vessel>``."""
    from marinesmc.scenario.load import apply_overrides, scenario_from_dict

    if sc.fleet is None:
        return [sc]
    base = sc.to_dict()
    fleet = base.pop("fleet")
    names = set()
    out = []
    for i, v in enumerate(sc.fleet.vessels):
        if v.name in names:
            raise ScenarioError(f"fleet.vessels.{i}.name", f"duplicate vessel name {v.name!r}")
        names.add(v.name)
        d = apply_overrides(base, v.set)
        d["name"] = f"{sc.name}.{v.name}"
        d.setdefault("options", {})
        d["options"] = {**d["options"], "fleet": {"scenario": sc.name, "vessel": v.name,
                                                  "vessels": [w.name for w in sc.fleet.vessels],
                                                  "others_as_obstacles": fleet["others_as_obstacles"],
                                                  "vessel_radius": fleet["vessel_radius"],
                                                  "exchange_period": fleet["exchange_period"]}}
        try:
            vs = scenario_from_dict(d)
        except ScenarioError as exc:
            raise ScenarioError(f"fleet.vessels.{i}.set ({exc.field})", exc.message) from None
        if vs.fleet is not None:
            raise ScenarioError(f"fleet.vessels.{i}.set", "a vessel cannot hold a fleet")
        out.append(vs)
    ref = out[0]
    for i, vs in enumerate(out[1:], start=1):
        if vs.timing != ref.timing:
            raise ScenarioError(f"fleet.vessels.{i}.set", "every vessel must share the timing section")
    return out


def simulate_fleet(scenario: Scenario | str | Path | dict[str, Any], overrides: dict[str, Any] | None = None
                   ) -> list[Result]:
    """Simulate the vessels of a fleet scenario in lockstep; one Result per vessel.

    Every ``exchange_period`` each vessel's potential field learns the others' positions and
    earth-frame velocities (as moving obstacles of radius ``vessel_radius``); in between the loop
    extrapolates them at constant velocity. Metrics of clearance between vessels are added by
    :func:`fleet_metrics`."""
    if not isinstance(scenario, Scenario) or overrides:
        scenario = load_scenario(scenario, overrides)
    if scenario.fleet is None:
        return [simulate(scenario)]
    fl = scenario.fleet
    scs = fleet_scenarios(scenario)
    builts = [build(s) for s in scs]
    m = len(builts)
    share = fl.others_as_obstacles and m > 1
    if share:
        for i, b in enumerate(builts):
            if b.apf_params.shape[0] == 0:
                raise ScenarioError("fleet.others_as_obstacles", f"vessel {scs[i].name} has no avoidance section")
            if "x" not in b.nominal.info.dof or "y" not in b.nominal.info.dof:
                raise ScenarioError("fleet.others_as_obstacles", "needs vessels with DOF x and y")
    runs = [_Runner(b, extra_obstacles=m - 1 if share else 0) for b in builts]
    Tc = builts[0].Tc
    every = 1 if fl.exchange_period is None else max(1, int(round(fl.exchange_period / Tc)))
    total = runs[0].total
    # per vessel: its nominal vehicle, DOF count, indices of x and y, a kinematics buffer
    kin = [(r.b.nominal, r.b.nominal.n, r.b.nominal.info.dof.index("x"), r.b.nominal.info.dof.index("y"),
            np.zeros_like(r.MX)) for r in runs] if share else []
    for k0 in range(0, total, every):
        k1 = min(total, k0 + every)
        if share:
            states = []
            for r, (veh, n, ix, iy, MX) in zip(runs, kin, strict=True):
                vel = _kinematics(veh, r.x[:n], MX) @ r.x[n:]  # earth-frame velocity
                states.append((r.x[ix], r.x[iy], vel[ix], vel[iy]))
            for i, r in enumerate(runs):
                row = r.n_fixed_obstacles
                for j in range(m):
                    if j == i:
                        continue
                    px, py, vx, vy = states[j]
                    r.obstacles[row, :] = [px, py, vx, vy, fl.vessel_radius, k0 * Tc]
                    row += 1
        for r in runs:
            r.step(k0, k1)
    return [r.result() for r in runs]


def provenance(b: Built, wall: float) -> dict[str, Any]:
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


def simulate(scenario: Scenario | str | Path | dict[str, Any], overrides: dict[str, Any] | None = None,
             progress: ProgressFn | None = None, chunks: int = 1) -> Result:
    """Simulate one scenario (a Scenario, a built-in id, a file path or plain data).

    Raises :class:`~marinesmc.errors.ScenarioError` on bad input and
    :class:`~marinesmc.errors.NumericalError` when the run fails numerically.
    """
    if not isinstance(scenario, Scenario) or overrides:
        scenario = load_scenario(scenario, overrides)
    if scenario.fleet is not None:
        raise ScenarioError("fleet", "a fleet scenario gives one result per vessel: use simulate_fleet")
    b = build(scenario)
    return run_built(b, progress=progress, chunks=chunks)
