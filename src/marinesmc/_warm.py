"""Compile the closed loop and the scenarios' control updates into the numba cache, in parallel.

The loop is compiled once for every controller and observer (it calls the control update through a
function pointer, see :mod:`marinesmc.control`); each combination of controller and observer has a small
control update of its own. From an empty cache, one worker process compiles the loop while the other
compiles the control updates the runs will need; afterwards every process loads them from the cache.
With a warm cache this costs only the loads.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterable
from typing import Any

#: a tiny scenario that exercises every optional block, so that every array the loop takes is real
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
    """Compile (or load) the loop with the warm-up scenario's argument types (in a worker)."""
    from .scenario import load_scenario
    from .simulate import _Runner, build

    _Runner(build(load_scenario(WARM_SCENARIO)))._loop()
    return "loop"


def compile_controls(combos: list[Combo]) -> str:
    """Compile (or load) the control updates of (controller, observer, plugins) combinations."""
    from . import blocks
    from .control import control_update

    for ck, ok, plugins in combos:
        for p in plugins:
            blocks.load_plugin(p)
        control_update(blocks.controller(ck), blocks.observer(ok))
    return "controls"


def combos_of(scenarios: Iterable) -> list[Combo]:
    """The distinct (controller, observer, plugins) combinations of validated scenarios."""
    out: dict[Combo, None] = {}
    for sc in scenarios:
        out[(sc.controller.kind, sc.observer.kind, tuple(sc.plugins))] = None
    return list(out)


def warm_up(jobs: int = 1, scenarios: Iterable | None = None, pool: Any = None) -> None:
    """Make sure the loop and the scenarios' control updates are compiled and cached (see the module
    docstring). With ``jobs >= 2`` they compile side by side in two worker processes (the loop in one,
    the control updates shared out as tasks), in ``pool`` if given (its workers then keep them loaded
    for the runs that follow), else in a pool of their own; this process then loads nothing."""
    combos = combos_of(scenarios or [])
    if jobs < 2:
        compile_loop()
        compile_controls(combos)
        return

    def run(p: Any) -> None:  # the worker that finishes first takes the rest (the first control update
        # also compiles the kernels they share)
        futs = [p.submit(compile_loop)] + [p.submit(compile_controls, [c]) for c in combos]
        for f in futs:
            f.result()

    if pool is not None:
        run(pool)
        return
    from ._pool import process_pool

    with process_pool(2) as own:
        run(own)


def _cached(dispatcher: Any) -> bool:
    """Whether a numba dispatcher has an index in the on-disk cache (True where that cannot be told)."""
    try:
        return os.path.exists(dispatcher._cache._cache_file._index_path)
    except AttributeError:  # another numba layout: behave as with a warm cache
        return True


def _compile_beside(structure: str, cb: Any, ob: Any) -> None:
    """In the forked helper: the vehicle structure's kernels (the loop's largest callees), then the
    control update."""
    from ._pool import _worker_init
    from .control import control_update
    from .vehicles.base import KIN_SIG, MODEL_SIG, RK4_SIG, TRUTH_SIG
    from .vehicles.base import structure as vstructure

    _worker_init()  # Ctrl-C is the parent's; end with the parent
    try:
        st = vstructure(structure)
        for fn, sig in ((st.rk4_step, RK4_SIG), (st.model, MODEL_SIG), (st.truth, TRUTH_SIG),
                        (st.kinematics, KIN_SIG)):
            fn.compile(sig)
        control_update(cb, ob)
    except Exception:  # noqa: BLE001 - the parent compiles whatever is missing itself
        os._exit(1)


def start_beside_loop(built: Any) -> Any:
    """From an empty cache, the first run of a process compiles its loop here while a forked helper
    compiles the vehicle's kernels and the control update into the cache (the loop calls them through
    function pointers, so its own compile does not wait for them). Returns the helper process (join it
    before loading the control update), or None where the loop is cached already or processes cannot be
    forked."""
    from .loop import run_loop

    if _cached(run_loop) or "fork" not in multiprocessing.get_all_start_methods():
        return None
    proc = multiprocessing.get_context("fork").Process(target=_compile_beside,
                                                       args=(built.nominal.info.structure, built.controller,
                                                             built.observer),
                                                       daemon=True)
    proc.start()
    return proc
