"""Build the blocks of a scenario and run the compiled closed loop.

``simulate(scenario) -> Result`` is a pure function of plain data: no global state, seeded
randomness only, so the same scenario gives bit-identical arrays in any process.
"""

from __future__ import annotations

import datetime as _dt
import math
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .controllers import kernels as CK
from .disturbance import FRAME_BODY, FRAME_EARTH, CompiledDisturbance
from .errors import NumericalError, ScenarioError
from .loop import FAIL_REASONS, log_layout, run_loop
from .reference import HEADING_TANGENT, CompiledReference
from .result import Result
from .scenario import Scenario, load_scenario
from .vehicles import Vehicle, build_vehicle, perturbed
from .vehicles import kernels as VK

_BIG = 1e300


def per_dof(value: Any, names: tuple[str, ...], field: str, default: float = 0.0) -> np.ndarray:
    """A per-DOF value (dict keyed by name, full list, or scalar) as an array in DOF order."""
    n = len(names)
    if value is None:
        return np.full(n, default, dtype=float)
    if isinstance(value, int | float):
        return np.full(n, float(value))
    if isinstance(value, list | tuple):
        if len(value) != n:
            raise ScenarioError(field, f"needs {n} values ({', '.join(names)}), got {len(value)}")
        return np.asarray(value, dtype=float)
    out = np.full(n, default, dtype=float)
    for k, v in value.items():
        if k not in names:
            raise ScenarioError(f"{field}.{k}", f"unknown channel; allowed: {', '.join(names)}")
        out[names.index(k)] = float(v)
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
    ctrl_kind: int
    ctrl_params: np.ndarray
    ctrl_state: np.ndarray
    internal_names: list[str]
    obs_kind: int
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
    noise_eta: np.ndarray
    noise_nu: np.ndarray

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
    if ref.heading == HEADING_TANGENT:
        ref.ix, ref.iy, ref.ipsi = idx["x"], idx["y"], idx["psi"]
    return ref


def _add_channels(dist: CompiledDisturbance, channels: dict, names: tuple[str, ...], field: str) -> None:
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
    _add_channels(dist, spec.channels, names, "disturbance.channels")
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
    from . import waves as W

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
    D = p[VK.H2_D:VK.H2_D + 4].reshape(2, 2)
    for ch, amp, om, ph in W.liu2019_foil_map(comp, x_a=w.foil_x[0], x_b=w.foil_x[1], depth_a=w.foil_depth[0],
                                              depth_b=w.foil_depth[1], a1=veh.params["a1"], b4=veh.params["b4"],
                                              D=D):
        dist.cos(ch, amp, om, ph)


def _build_thrusters(spec, veh: Vehicle) -> tuple[np.ndarray, list[str]]:
    from . import thrusters as TH

    if veh.kind != VK.RIGID6:
        raise ScenarioError("actuators.thrusters", f"thruster allocation needs a 6-DOF vehicle, not {veh.model}")
    if spec.layout == "bluerov2_heavy":
        pos, dirs = TH.BLUEROV2_HEAVY_POSITIONS, TH.BLUEROV2_HEAVY_DIRECTIONS
    else:
        if not spec.positions or not spec.directions:
            raise ScenarioError("actuators.thrusters.positions", "a custom layout needs positions and directions")
        pos, dirs = spec.positions, spec.directions
    try:
        T = TH.allocation_matrix(pos, dirs)
    except ValueError as exc:
        raise ScenarioError("actuators.thrusters.positions", str(exc)) from None
    if np.linalg.matrix_rank(T) < 6:
        raise ScenarioError("actuators.thrusters", f"allocation matrix has rank {np.linalg.matrix_rank(T)} < 6")
    for fld in ("deadband_us", "plant_deadband_us"):
        lo, hi = getattr(spec, fld)
        if not 1100 < lo <= 1500 <= hi < 1900:
            raise ScenarioError(f"actuators.thrusters.{fld}", "needs 1100 < low <= 1500 <= high < 1900 (us)")
    model = TH.MODEL_T200 if spec.model == "t200" else TH.MODEL_IDEAL
    tp = TH.pack(T, spec.f_max, model, tuple(spec.deadband_us), tuple(spec.plant_deadband_us))
    return tp, [f"T{i + 1}" for i in range(T.shape[1])]


def _build_environment(spec, plant: Vehicle) -> np.ndarray:
    if spec.kind == "none":
        return np.zeros(0)
    if plant.kind != VK.RIGID6:
        raise ScenarioError("environment.kind", f"a water velocity field needs a 6-DOF vehicle, not {plant.model}")
    if len(spec.current) != 3:
        raise ScenarioError("environment.current", f"needs 3 values (north, east, down), got {len(spec.current)}")
    kind = {"current": VK.ENV_CURRENT, "airy_progressive": VK.ENV_AIRY_PROGRESSIVE,
            "airy_standing": VK.ENV_AIRY_STANDING}[spec.kind]
    w = 2 * math.pi / spec.period
    p = plant.pack()
    rho_vol = p[VK.R6_B] / plant.params["g"]  # displaced mass rho * volume (kg)
    madd = [-plant.params[k] for k in ("X_udot", "Y_vdot", "Z_wdot")]
    ep = np.zeros(VK.ENV_LEN)
    ep[:5] = [kind, spec.height / 2, w, w * w / spec.g, spec.ramp]
    ep[5:8] = spec.current
    ep[8:11] = [rho_vol + m for m in madd]
    return ep


def build(sc: Scenario) -> Built:
    """Resolve a validated scenario into the arrays of the compiled loop."""
    v = sc.vehicle
    nominal = build_vehicle(v.model, v.variant, v.params, v.options)
    plant = perturbed(nominal, v.mismatch.scale, v.mismatch.factors)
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
    n_steps = int(round(tm.duration * tm.control_rate_hz))
    if n_steps < 1:
        raise ScenarioError("timing.duration", f"shorter than one control period ({1 / tm.control_rate_hz:g} s)")
    if n_steps * n_sub > 2_000_000_000:
        raise ScenarioError("timing.duration", "too many plant steps (> 2e9)")

    ref = build_reference(sc, nominal)
    dist = build_disturbance(sc, plant)  # the true plant's coefficients map waves to forces

    eta0 = per_dof(sc.initial.eta, names, "initial.eta")
    nu0 = per_dof(sc.initial.nu, info.vel, "initial.nu")
    if sc.initial.from_reference:
        if sc.initial.eta is not None or sc.initial.nu is not None:
            raise ScenarioError("initial.from_reference", "cannot be combined with initial.eta or initial.nu")
        R, Rd, _ = ref.evaluate(np.array([0.0]))
        eta0 = R[0]
        J = np.zeros((n, n))
        VK.kin_J(nominal.kind, eta0, J)
        nu0 = np.linalg.solve(J, Rd[0])
    x0 = np.concatenate([eta0, nu0])
    if nominal.kind == VK.RIGID6 and abs(math.cos(eta0[4])) < 1e-6:
        raise ScenarioError("initial.eta.theta", "pitch at the Euler singularity (|cos(theta)| < 1e-6)")

    # controller
    c = sc.controller
    internal_names: list[str] = []
    if c.kind == "pid":
        kp = per_dof(c.kp, names, "controller.kp")
        ki = per_dof(c.ki, names, "controller.ki")
        kd = per_dof(c.kd, names, "controller.kd")
        imax = per_dof(c.i_max, names, "controller.i_max", default=_BIG)
        if np.any(imax <= 0):
            raise ScenarioError("controller.i_max", "must be > 0")
        cp = np.concatenate([kp, ki, kd, imax])
        cs = np.zeros(n)
        ck = CK.CTRL_PID
        internal_names = [f"integral.{nm}" for nm in names]
    elif c.kind == "open_loop":
        sched = CompiledDisturbance(len(info.inputs))
        _add_channels(sched, c.channels, info.inputs, "controller.channels")
        cp = sched.arrays()[1].ravel().copy()
        cs = np.zeros(0)
        ck = CK.CTRL_OPEN
    elif c.kind == "smc":
        law = {"fast": CK.LAW_FAST, "exponential": CK.LAW_EXPONENTIAL, "constant": CK.LAW_CONSTANT}[c.law]
        vals = {f: per_dof(getattr(c, f), names, f"controller.{f}")
                for f in ("gamma", "k", "alpha", "beta", "mu", "eps", "boundary_layer")}
        if c.law == "fast":
            active = vals["k"] != 0
            for f in ("alpha", "beta", "mu"):
                if np.any(vals[f][active] <= 0):
                    raise ScenarioError(f"controller.{f}", "must be > 0 for every DOF with k != 0 (fast law)")
        if np.any(vals["boundary_layer"] < 0):
            raise ScenarioError("controller.boundary_layer", "must be >= 0")
        cp = np.concatenate([vals[f] for f in ("gamma", "k", "alpha", "beta", "mu", "eps", "boundary_layer")]
                            + [np.array([law, 1.0 if c.tanh_term else 0.0, c.s0_floor])])
        cs = np.zeros(n + 1)
        ck = CK.CTRL_SMC
        internal_names = [f"s.{nm}" for nm in names] + [f"f.{nm}" for nm in names]
    elif c.kind == "complementary_smc":
        variant = {"csmc": CK.COMP_CSMC, "csmc_ndob": CK.COMP_CSMC_NDOB, "macsmc_ndob": CK.COMP_MACSMC_NDOB}[
            c.variant]
        eg = per_dof(c.eta, names, "controller.eta")
        Kg = per_dof(c.K, names, "controller.K")
        if np.any(eg < 0):
            raise ScenarioError("controller.eta", "must be >= 0")
        normP = normLamL = normIlamL = 0.0
        if c.variant != "csmc":
            if sc.observer.kind != "ndob":
                raise ScenarioError("observer.kind", f"controller variant {c.variant} needs the ndob observer")
            L = per_dof(sc.observer.L, names, "observer.L")
            if np.any(L <= 0):
                raise ScenarioError("observer.L", "must be > 0 for every DOF")
            normP = float(np.max(1.0 / (2.0 * L)))  # P = Q/(2L) with Q = I (Liu spec 3.1)
            normLamL = c.lam * float(np.max(L))
            normIlamL = 1.0 + c.lam * float(np.max(L))
        cp = np.concatenate([eg, Kg, np.array([variant, c.lam, c.eps, c.beta, c.M_bound, normP, normLamL,
                                               normIlamL, c.k1, c.eps_sigma, c.leakage,
                                               1.0 if c.x_term == "eta_sm" else 0.0])])
        cs = np.zeros(n + 2)
        cs[n] = c.mu0
        ck = CK.CTRL_COMPLEMENTARY
        internal_names = [f"sigma.{nm}" for nm in names] + ["mu_hat"]
    elif c.kind == "smc_tde":
        kp, ki, kd = (per_dof(getattr(c, f), names, f"controller.{f}") for f in ("kp", "ki", "kd"))
        mbar = per_dof(c.mbar, names, "controller.mbar")
        active = kd != 0
        if np.any(mbar[active] <= c.delta):
            raise ScenarioError("controller.mbar", f"must exceed delta = {c.delta:g} for every DOF with kd != 0")
        cp = np.concatenate([kp, ki, kd, mbar, np.array([c.mu, c.beta, c.k_s, c.delta, c.delta_d, c.delta_c])])
        cs = np.zeros(5 * n + 1)
        ck = CK.CTRL_SMC_TDE
        internal_names = [f"s.{nm}" for nm in names] + [f"upsilon.{nm}" for nm in names]
    else:
        cp = np.zeros(0)
        cs = np.zeros(0)
        ck = CK.CTRL_NONE

    # observer
    o = sc.observer
    if o.kind == "fdo":
        zs = [per_dof(getattr(o, f), names, f"observer.{f}") for f in ("z1", "z2", "z3", "z4")]
        op = np.concatenate(zs + [np.array([o.delta, o.zeta, 1.0 if o.include_g else 0.0])])
        os_ = np.zeros(n + 1)
        ok = CK.OBS_FDO
    elif o.kind == "ndob":
        op = per_dof(o.L, names, "observer.L")
        if np.any(op <= 0):
            raise ScenarioError("observer.L", "must be > 0 for every DOF")
        os_ = np.zeros(n + 1)
        ok = CK.OBS_NDOB
    else:
        op = np.zeros(0)
        os_ = np.zeros(0)
        ok = CK.OBS_NONE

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
    tp = np.zeros(0)
    thruster_names: list[str] = []
    if a.thrusters is not None:
        tp, thruster_names = _build_thrusters(a.thrusters, nominal)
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
    streams = np.random.SeedSequence(sc.seed).spawn(2)
    noise_eta = np.zeros((0, n))
    noise_nu = np.zeros((0, n))
    if np.any(s_eta > 0):
        noise_eta = np.random.default_rng(streams[0]).standard_normal((n_steps + 1, n)) * s_eta
    if np.any(s_nu > 0):
        noise_nu = np.random.default_rng(streams[1]).standard_normal((n_steps + 1, n)) * s_nu

    return Built(
        scenario=sc, plant=plant, nominal=nominal, dt=dt, n_sub=n_sub, n_steps=n_steps,
        reference=ref, disturbance=dist, x0=x0,
        ctrl_kind=ck, ctrl_params=cp, ctrl_state=cs, internal_names=internal_names,
        obs_kind=ok, obs_params=op, obs_state=os_,
        u_lo=u_lo, u_hi=u_hi,
        delay_eta=sc.sensors.delay.eta, delay_nu=sc.sensors.delay.nu, delay_u=a.delay,
        lag_a=math.exp(-dt / a.time_constant) if a.time_constant > 0 else 0.0,
        rate=rate, thruster_params=tp, thruster_names=thruster_names,
        env_params=_build_environment(sc.environment, plant),
        noise_eta=noise_eta, noise_nu=noise_nu,
    )


ProgressFn = Callable[[int, int], None]


def run_built(b: Built, progress: ProgressFn | None = None, chunks: int = 1) -> Result:
    """Run the compiled loop on built blocks; raises NumericalError on failure."""
    sc = b.scenario
    nom = b.nominal
    n = nom.n
    n_u = len(nom.info.inputs)
    n_int = len(b.internal_names)
    log_every = sc.timing.log_every
    n_rows = b.n_steps // log_every + 1
    log_meas = bool(b.delay_eta or b.delay_nu or b.noise_eta.shape[0] or b.noise_nu.shape[0])
    log_dhat = b.obs_kind != CK.OBS_NONE
    n_thr = len(b.thruster_names)
    layout = log_layout(n, n_u, n_int, log_meas, log_dhat, n_thr)
    width = max(stop for _, stop in layout.values())
    log = np.zeros((n_rows, width))
    x = b.x0.astype(np.float64).copy()
    cs = b.ctrl_state.astype(np.float64).copy()
    os_ = b.obs_state.astype(np.float64).copy()
    status = np.zeros(3, dtype=np.int64)
    fail = np.zeros(1 + 2 * n)
    buf_eta = np.zeros((b.delay_eta + 1, n))
    buf_nu = np.zeros((b.delay_nu + 1, n))
    buf_u = np.zeros((b.delay_u + 1, n_u))
    u_lag = np.zeros(n_u)
    u_rl = np.zeros(n_u)
    ref_args = b.reference.arrays()
    d_frame, d_terms, d_tab_t, d_tab_y = b.disturbance.arrays()
    ang = np.asarray(nom.info.angles, dtype=np.int64)
    p_plant = b.plant.pack()
    p_nom = nom.pack()
    total = b.n_steps + 1
    edges = np.linspace(0, total, max(1, chunks) + 1).astype(np.int64)
    t0 = time.perf_counter()
    for c0, c1 in zip(edges[:-1], edges[1:], strict=True):
        if c1 <= c0:
            continue
        run_loop(
            int(c0), int(c1), b.n_steps, b.dt, b.n_sub,
            nom.kind, p_plant, p_nom, x,
            *ref_args,
            d_frame, d_terms, d_tab_t, d_tab_y,
            ang, buf_eta, buf_nu, b.noise_eta, b.noise_nu,
            b.u_lo, b.u_hi, buf_u, b.lag_a, u_lag, b.rate * b.dt, u_rl, b.thruster_params, b.env_params,
            b.ctrl_kind, b.ctrl_params, cs,
            b.obs_kind, b.obs_params, os_,
            log_every, log, n_int, log_meas, log_dhat, sc.timing.max_abs_state,
            status, fail,
        )
        if status[0] != 0:
            names = [f"eta.{d}" for d in nom.info.dof] + [f"nu.{d}" for d in nom.info.vel]
            state = {nm: float(v) for nm, v in zip(names, fail[1:], strict=True)}
            raise NumericalError(FAIL_REASONS[int(status[0])], float(fail[0]), state, sc.name)
        if progress is not None:
            progress(int(c1), total)
    wall = time.perf_counter() - t0
    rows = int(status[2])
    log = log[:rows]
    arrays = {name: log[:, a:b_] for name, (a, b_) in layout.items() if name not in ("internals", "thrusters")}
    arrays["t"] = arrays["t"][:, 0].copy()
    internals = {nm: log[:, layout["internals"][0] + i].copy() for i, nm in enumerate(b.internal_names)}
    for i, nm in enumerate(b.thruster_names):  # unclipped normalised command per thruster
        internals[f"thruster.u.{nm}"] = log[:, layout["thrusters"][0] + i].copy()
    if not log_dhat:
        arrays["disturbance_estimate"] = None
    if not log_meas:  # the controller saw the true state: measurement = state, exactly
        arrays["eta_meas"] = arrays["eta"].copy()
        arrays["nu_meas"] = arrays["nu"].copy()
    for k, v in arrays.items():
        if v is not None:
            arrays[k] = np.ascontiguousarray(v)
    prov = provenance(b, wall)
    return Result(
        dof=nom.info.dof, inputs=nom.info.inputs, vel=nom.info.vel,
        dof_units=nom.info.dof_units, input_units=nom.info.input_units,
        angles=nom.info.angles,
        t=arrays["t"], eta=arrays["eta"], nu=arrays["nu"], eta_ref=arrays["eta_ref"],
        eta_meas=arrays["eta_meas"], nu_meas=arrays["nu_meas"],
        tau_cmd=arrays["tau_cmd"], tau_applied=arrays["tau_applied"],
        disturbance=arrays["disturbance"], disturbance_estimate=arrays["disturbance_estimate"],
        internals=internals, provenance=prov,
    )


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
            "model": b.nominal.model,
            "variant": b.nominal.variant,
            "options": dict(b.nominal.options),
            "nominal_params": dict(b.nominal.params),
            "plant_params": dict(b.plant.params),
        },
        "timing": {"plant_dt_s": b.dt, "control_dt_s": b.Tc, "plant_steps_per_control": b.n_sub,
                   "control_steps": b.n_steps},
        "disturbance_frame_logged": "body" if b.nominal.kind != VK.HYDROFOIL2 else "generalised",
    }


def simulate(scenario: Scenario | str | Path | dict[str, Any], overrides: dict[str, Any] | None = None,
             progress: ProgressFn | None = None, chunks: int = 1) -> Result:
    """Simulate one scenario (a Scenario, a built-in id, a file path or plain data).

    Raises :class:`~marinesmc.errors.ScenarioError` on bad input and
    :class:`~marinesmc.errors.NumericalError` when the run fails numerically.
    """
    if not isinstance(scenario, Scenario) or overrides:
        scenario = load_scenario(scenario, overrides)
    b = build(scenario)
    return run_built(b, progress=progress, chunks=chunks)
