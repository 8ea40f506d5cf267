"""Run scenarios: :func:`simulate` (one scenario), :func:`simulate_fleet` (the vessels of a fleet in lockstep) and
:func:`run_built`, on a :class:`Runner` that holds the compiled loop's arrays for one built scenario, steps it
in chunks of control steps and turns its log into a :class:`~marinesmc.sim.result.Result`."""

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from marinesmc.errors import NumericalError, ScenarioError
from marinesmc.scenario.ids import load_scenario
from marinesmc.scenario.load import fleet_scenarios
from marinesmc.scenario.schema import Scenario
from marinesmc.sim import precompile
from marinesmc.sim.build import Built, build, in_water, provenance
from marinesmc.sim.loop import FAIL_REASONS, log_layout
from marinesmc.sim.result import Result
from marinesmc.stages.thrusters import XS_PER_THRUSTER
from marinesmc.vehicles.base import model_view
from marinesmc.vehicles.models import kinematics_matrix

ProgressFn = Callable[[int, int], None]


_ENTRIES: dict[tuple, Any] = {}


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


def loop_failure(b: Built, status: np.ndarray, fail: np.ndarray, x: np.ndarray,
                 exc: BaseException | None = None) -> NumericalError:
    """The NumericalError of a loop that stopped: from its status and failure state (see
    :mod:`marinesmc.sim.loop`), or from ``exc``, an ArithmeticError a compiled kernel raised (then the status is set
    to -1 and the failure state to the last good state ``x`` at the step under way)."""
    if exc is not None:
        status[0] = -1
        fail[0] = int(status[1]) * b.Tc
        fail[1:] = x
        reason = (f"{type(exc).__name__} in a compiled block (controller, observer, guidance, vehicle or an "
                  f"optional stage): {exc}")
    else:
        reason = FAIL_REASONS.get(int(status[0]), "")
    nom = b.nominal
    names = [f"eta.{d}" for d in nom.info.dof] + [f"nu.{d}" for d in nom.info.vel]
    state = {nm: float(v) for nm, v in zip(names, fail[1:], strict=True)}
    return NumericalError(reason, float(fail[0]), state, b.scenario.name)


class Runner:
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
        # the cosine terms' phases, advanced by rotation between exact evaluations every 256 control steps: kept
        # between calls, so that a run in chunks (a fleet's exchanges, a Plant's steps) equals one run bit for bit
        self.dist_trig = np.zeros((self.dist_args[1].shape[0], 2))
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
        # the chain's state: thruster lag states (used only with a lag) and the last allocation
        self.thr_x = np.zeros(XS_PER_THRUSTER * n_thr)
        # the controller's model of it: its own lag states and allocation (marinesmc.stages.thrusters.deliverable)
        self.chain_x = np.zeros(XS_PER_THRUSTER * n_thr if b.ctrl_chain.shape[0] else 0)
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
            L.Disturbance(*self.dist_args, self.dist_trig),
            L.Sensors(self.buf_eta, self.buf_nu, b.noise_eta, b.noise_nu, b.dropout, self.vel_st),
            L.Actuators(b.u_lo, b.u_hi, self.buf_u, float(b.lag_a), self.u_lag, self.du_max, self.u_rl,
                        b.thruster_params, self.thr_x),
            L.Blocks(b.ctrl_params, self.cs, b.obs_params, self.os, int(self.n_int),
                     int(b.controller.need_mask | b.observer.need_mask), b.ctrl_chain, self.chain_x),
            L.Faults(b.faults.fp, self.fault_state, b.faults.rnd, bool(self.n_thrust)),
            L.Log(self.log, bool(self.log_meas), bool(self.log_dhat), self.status, self.fail),
            L.scratch(n, int(b.n_sub), int(self.dist_args[1].shape[0]), int(b.u_lo.shape[0]),
                      int(b.thruster_params[0]) if b.thruster_params.shape[0] else 0, int(self.n_int)),
        )

    def compiled(self) -> tuple:
        """(compiled loop, its function pointers, the loop's named input groups), built on first use."""
        if self._compiled is None:
            from marinesmc.sim import loop as L
            from marinesmc.sim.control import control_update

            b = self.b
            groups = self.groups()
            stages = L.stages(b.faults.fp, b.thruster_params, b.apf_params)
            helper = precompile.start_beside_loop(b, stages) if not _ENTRIES else None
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
            self._compiled = (entry, (control_update(b.controller, b.observer, b.ctrl_chain.shape[0] > 0),
                                      *kernels(b.nominal.structure, in_water(b.scenario)), guide, *stages), groups)
        return self._compiled

    def step(self, k0: int, k1: int) -> None:
        """Run control steps k0 .. k1-1 (0 <= k0 <= k1 <= n_steps + 1: step n_steps logs the final state);
        raise NumericalError on failure."""
        b = self.b
        if not 0 <= k0 <= k1 <= b.n_steps + 1:  # the compiled loop does not check: its log has n_steps + 1 rows
            raise ValueError(f"control steps {k0} .. {k1} outside 0 .. {b.n_steps + 1}")
        t0 = time.perf_counter()
        entry, kernels, groups = self.compiled()
        for a in groups[-1]:  # the scratch arrays (loop.Scratch, the last group) start at zero in every call
            a.fill(0.0)
        try:
            entry(int(k0), int(k1), *kernels, *groups)
        except ArithmeticError as exc:  # a compiled kernel divided by zero (numba raises, never writes NaN)
            self.wall += time.perf_counter() - t0
            raise loop_failure(b, self.status, self.fail, self.x, exc) from None
        self.wall += time.perf_counter() - t0
        if self.status[0] != 0:
            raise loop_failure(b, self.status, self.fail, self.x)

    def result(self) -> Result:
        """The :class:`~marinesmc.sim.result.Result` of the steps run so far: the logged rows split into the
        time, state, reference, measurement, input, disturbance and internal series, with the provenance."""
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
        if self.n_guid:  # the path-following signals (see marinesmc.stages.guidance)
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
            tau_cmd=arrays["tau_cmd"], tau_applied=arrays["tau_applied"], tau_deliverable=arrays["tau_deliverable"],
            disturbance=arrays["disturbance"], disturbance_estimate=arrays["disturbance_estimate"],
            internals=internals, provenance=provenance(b, self.wall),
            faults=b.faults.flags(log.shape[0], self.log_every), internal_units=b.ctrl_packed.units_by_name(),
        )


def run_built(b: Built, progress: ProgressFn | None = None, chunks: int = 1) -> Result:
    """Run the compiled loop on built blocks; raises NumericalError on failure."""
    if b.scenario.fleet is not None:
        raise ScenarioError("fleet", "a fleet scenario gives one result per vessel: use simulate_fleet")
    run = Runner(b)
    edges = np.linspace(0, run.total, max(1, chunks) + 1).astype(np.int64)
    for c0, c1 in zip(edges[:-1], edges[1:], strict=True):
        if c1 <= c0:
            continue
        run.step(int(c0), int(c1))
        if progress is not None:
            progress(int(c1), run.total)
    return run.result()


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
    runs = [Runner(b, extra_obstacles=m - 1 if share else 0) for b in builts]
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
                vel = kinematics_matrix(veh, r.x[:n], MX) @ r.x[n:]  # earth-frame velocity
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
