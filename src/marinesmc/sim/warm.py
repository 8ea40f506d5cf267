"""Compile the closed loop, the vehicles' kernels and the control updates into the numba cache, in parallel.

The loop is compiled once for every vehicle, controller and observer: it calls the vehicle structure's
kernels (:mod:`marinesmc.vehicles.base`), the control update (:mod:`marinesmc.sim.control`), the guidance and the
optional stages (faults, thrusters, potential field: :func:`marinesmc.sim.loop.stages`) through function pointers.
Each vehicle structure, each combination of controller and observer and each stage is a small compile of its
own, made only where the runs use it (the stages' no-ops always: nearly every run takes some). From an empty
cache, one worker process compiles the loop while the other compiles the kernels the runs will need;
afterwards every process loads them from the cache. With a warm cache this costs only the loads.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterable
from typing import Any

#: a tiny scenario with every optional group filled (waves, obstacles, thrusters with lag), so that the loop is
#: compiled for the argument types every run gives it
WARM_SCENARIO = {
    "name": "warm-up", "vehicle": {"model": "bluerov2_heavy"},
    "timing": {"duration": 0.01, "plant_rate_hz": 1000, "control_rate_hz": 1000},
    "reference": {"kind": "circle", "radius": 1.0, "omega": 0.1},
    "environment": {"kind": "airy_progressive", "height": 0.1},
    "avoidance": {"obstacles": [{"position": [5.0, 5.0], "radius": 0.5}]},
    "actuators": {"thrusters": {"lag": "t200"}},
    "controller": {"kind": "pid", "kp": {"x": 1.0}},
}

Combo = tuple[str, str, tuple[str, ...]]  # controller kind, observer kind, plugin files


def compile_loop() -> str:
    """Compile (or load) the loop alone, for the warm-up scenario's argument types (in a worker)."""
    from marinesmc.scenario.load import load_scenario
    from marinesmc.sim.build import _Runner, build, loop_entry

    loop_entry(_Runner(build(load_scenario(WARM_SCENARIO))).groups())
    return "loop"


def compile_stage_kernels(needed: Iterable[int] = range(6)) -> str:
    """Compile (or load) the loop's optional stages: every no-op, the kernels of the stages ``needed``
    (indices into :data:`marinesmc.sim.loop.STAGE_SIGS`, see :func:`stages_of`), and the no-guidance pointer."""
    from marinesmc.sim.loop import ALL_STAGES, STAGE_SIGS
    from marinesmc.stages.guidance import GUIDE_SIG, guidance_none

    needed = set(needed)
    for i, ((kernel, noop), sig) in enumerate(zip(ALL_STAGES, STAGE_SIGS, strict=True)):
        noop.compile(sig)
        if i in needed:
            kernel.compile(sig)
    guidance_none.compile(GUIDE_SIG)
    return "stages"


def stages_of(scenarios: Iterable) -> tuple[int, ...]:
    """The optional stages (indices into :data:`marinesmc.sim.loop.STAGE_SIGS`) whose kernels validated scenarios
    use, read off their sections: sensor faults, command loss, thruster (or channel) faults, a thruster chain,
    its lag, avoidance. A stage missed here is compiled by the first run that needs it."""
    import numpy as np

    from marinesmc.stages.faults import _CODES, fault_flags

    need: set[int] = set()
    for sc in scenarios:
        rows = np.array([[_CODES[f.kind]] for f in sc.faults or ()], dtype=float).reshape(-1, 1)
        sensor, _, command, actuator = fault_flags.py_func(rows)  # the loop's own reading of the fault kinds
        need.update(i for i, u in enumerate((sensor, command, actuator)) if u)
        th = sc.actuators.thrusters
        if th is not None:
            need.add(3)
            if th.lag != "none":
                need.add(4)
        if sc.avoidance is not None:
            need.add(5)
    return tuple(sorted(need))


def compile_vehicle(structure: str, plugins: tuple[str, ...] = (), water: bool = False) -> str:
    """Compile (or load) a vehicle structure's four kernels for the loop's function-pointer signatures
    (``water``: those for a run in a water velocity field; ``plugins``: files to import first, where a
    plugin registers the structure)."""
    from marinesmc import blocks
    from marinesmc.vehicles.base import KIN_SIG, MODEL_SIG, RK4_SIG, TRUTH_SIG, kernels
    from marinesmc.vehicles.base import structure as vstructure

    for p in plugins:
        blocks.load_plugin(p)
    rk4_step, model, kinematics, truth = kernels(vstructure(structure), water)
    for fn, sig in ((rk4_step, RK4_SIG), (model, MODEL_SIG), (truth, TRUTH_SIG), (kinematics, KIN_SIG)):
        fn.compile(sig)
    return structure


def compile_guidance() -> str:
    """Compile (or load) the path-following guidance kernel for the loop's function-pointer signature."""
    from marinesmc.stages.guidance import GUIDE_SIG, guidance_apply

    guidance_apply.compile(GUIDE_SIG)
    return "guidance"


def compile_controls(combos: list[Combo]) -> str:
    """Compile (or load) the control updates of (controller, observer, plugins) combinations."""
    from marinesmc import blocks
    from marinesmc.sim.control import control_update

    for ck, ok, plugins in combos:
        for p in plugins:
            blocks.load_plugin(p)
        control_update(blocks.controller(ck), blocks.observer(ok))
    return "controls"


def structures_of(scenarios: Iterable) -> list[tuple[str, tuple[str, ...], bool]]:
    """The distinct (vehicle structure, plugins, in a water field) of validated scenarios (plant and
    nominal model share one structure)."""
    from marinesmc.sim.build import in_water
    from marinesmc.vehicles.base import model_info

    return list(dict.fromkeys((model_info(sc.vehicle.model).structure, tuple(sc.plugins), in_water(sc))
                              for sc in scenarios))


def combos_of(scenarios: Iterable) -> list[Combo]:
    """The distinct (controller, observer, plugins) combinations of validated scenarios."""
    out: dict[Combo, None] = {}
    for sc in scenarios:
        out[(sc.controller.kind, sc.observer.kind, tuple(sc.plugins))] = None
    return list(out)


def warm_up(jobs: int = 1, scenarios: Iterable | None = None, pool: Any = None) -> None:
    """Make sure the loop and the scenarios' vehicle kernels, control updates, stages and guidance are
    compiled and cached (see the module docstring). With ``jobs >= 2`` they compile side by side in two
    worker processes (the loop in one, the rest shared out as tasks), in ``pool`` if given (its workers then
    keep them loaded for the runs that follow), else in a pool of their own; this process then loads nothing."""
    scenarios = list(scenarios or [])
    combos = combos_of(scenarios)
    structures = structures_of(scenarios)
    guided = any(getattr(sc, "guidance", None) is not None for sc in scenarios)
    needed = stages_of(scenarios)
    if jobs < 2:
        compile_loop()
        compile_stage_kernels(needed)
        for st, plugins, water in structures:
            compile_vehicle(st, plugins, water)
        if guided:
            compile_guidance()
        compile_controls(combos)
        return

    # one task per controller (with its observers): its step is compiled once, not in two workers at once
    by_controller: dict[tuple[str, tuple[str, ...]], list[Combo]] = {}
    for c in combos:
        by_controller.setdefault((c[0], c[2]), []).append(c)

    def run(p: Any) -> None:  # the worker that finishes first takes the rest (the first control update
        # also compiles the kernels they share)
        futs = ([p.submit(compile_loop)] + [p.submit(compile_vehicle, st, pl, w) for st, pl, w in structures]
                + [p.submit(compile_stage_kernels, needed)] + ([p.submit(compile_guidance)] if guided else [])
                + [p.submit(compile_controls, group) for group in by_controller.values()])
        for f in futs:
            f.result()

    if pool is not None:
        run(pool)
        return
    from marinesmc._pool import process_pool

    with process_pool(2) as own:
        run(own)


def _cached(dispatcher: Any) -> bool:
    """Whether a numba dispatcher has an index in the on-disk cache (True where that cannot be told)."""
    try:
        return os.path.exists(dispatcher._cache._cache_file._index_path)
    except AttributeError:  # another numba layout: behave as with a warm cache
        return True


def _compile_beside(structure: str, water: bool, cb: Any, ob: Any, guided: bool, stages: tuple) -> None:
    """In the forked helper: the vehicle structure's kernels (the loop's largest callees), the control update,
    the loop's optional stages (and the guidance, if the run has one)."""
    from marinesmc._pool import _worker_init
    from marinesmc.sim.control import control_update
    from marinesmc.sim.loop import compile_stages

    _worker_init()  # Ctrl-C is the parent's; end with the parent
    try:
        compile_vehicle(structure, water=water)
        control_update(cb, ob)
        compile_stages(stages)
        if guided:
            compile_guidance()
    except Exception:  # noqa: BLE001 - the parent compiles whatever is missing itself
        os._exit(1)


def start_beside_loop(built: Any, stages: tuple) -> Any:
    """From an empty cache, the first run of a process compiles its loop here while a forked helper
    compiles the vehicle's kernels, the control update and the run's optional ``stages`` (see
    :func:`marinesmc.sim.loop.stages`) into the cache (the loop calls them through function pointers, so its own
    compile does not wait for them). Returns the helper process (join it before loading the control update),
    or None where the loop is cached already or processes cannot be forked."""
    from marinesmc.sim.build import in_water
    from marinesmc.sim.loop import run_loop

    if _cached(run_loop) or "fork" not in multiprocessing.get_all_start_methods():
        return None
    proc = multiprocessing.get_context("fork").Process(target=_compile_beside,
                                                       args=(built.nominal.info.structure, in_water(built.scenario),
                                                             built.controller, built.observer,
                                                             built.guidance_params.shape[0] > 0, stages),
                                                       daemon=True)
    proc.start()
    return proc
