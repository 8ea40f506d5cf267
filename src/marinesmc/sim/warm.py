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

from collections.abc import Iterable
from typing import Any

from marinesmc.sim.precompile import compile_guidance, compile_vehicle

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

Combo = tuple[str, str, tuple[str, ...], bool]  # controller kind, observer kind, plugin files, a thruster chain


def compile_loop() -> str:
    """Compile (or load) the loop alone, for the warm-up scenario's argument types (in a worker)."""
    from marinesmc.scenario.ids import load_scenario
    from marinesmc.sim.build import build
    from marinesmc.sim.runner import Runner, loop_entry

    loop_entry(Runner(build(load_scenario(WARM_SCENARIO))).groups())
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

    from marinesmc.stages.faults import FAULT_CODES, fault_flags

    need: set[int] = set()
    for sc in scenarios:
        rows = np.array([[FAULT_CODES[f.kind]] for f in sc.faults or ()], dtype=float).reshape(-1, 1)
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


def compile_controls(combos: list[Combo]) -> str:
    """Compile (or load) the control updates of (controller, observer, plugins) combinations."""
    from marinesmc import blocks
    from marinesmc.sim.control import control_update

    for ck, ok, plugins, chain in combos:
        for p in plugins:
            blocks.load_plugin(p)
        control_update(blocks.controller(ck), blocks.observer(ok), chain)
    return "controls"


def structures_of(scenarios: Iterable) -> list[tuple[str, tuple[str, ...], bool]]:
    """The distinct (vehicle structure, plugins, in a water field) of validated scenarios (plant and
    nominal model share one structure)."""
    from marinesmc.sim.build import in_water
    from marinesmc.vehicles.base import model_info

    return list(dict.fromkeys((model_info(sc.vehicle.model).structure, tuple(sc.plugins), in_water(sc))
                              for sc in scenarios))


def combos_of(scenarios: Iterable) -> list[Combo]:
    """The distinct (controller, observer, plugins, thruster chain) combinations of validated scenarios."""
    out: dict[Combo, None] = {}
    for sc in scenarios:
        out[(sc.controller.kind, sc.observer.kind, tuple(sc.plugins), sc.actuators.thrusters is not None)] = None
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


