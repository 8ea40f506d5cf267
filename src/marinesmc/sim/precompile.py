"""Compiling the kernels a run calls through function pointers: a vehicle structure's kernels, the guidance,
and, from an empty cache, everything the first run of a process needs, compiled in a forked helper beside the
loop's own compile (:func:`start_beside_loop`). :mod:`marinesmc.sim.warm` compiles whole studies ahead."""

from __future__ import annotations

import multiprocessing
import os
from typing import Any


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


def _cached(dispatcher: Any) -> bool:
    """Whether a numba dispatcher has an index in the on-disk cache (True where that cannot be told)."""
    try:
        return os.path.exists(dispatcher._cache._cache_file._index_path)
    except AttributeError:  # another numba layout: behave as with a warm cache
        return True


def _compile_beside(structure: str, water: bool, cb: Any, ob: Any, guided: bool, stages: tuple,
                    chain: bool = False) -> None:
    """In the forked helper: the vehicle structure's kernels (the loop's largest callees), the control update,
    the loop's optional stages (and the guidance, if the run has one)."""
    from marinesmc._pool import worker_init
    from marinesmc.sim.control import control_update
    from marinesmc.sim.loop import compile_stages

    worker_init()  # Ctrl-C is the parent's; end with the parent
    try:
        compile_vehicle(structure, water=water)
        control_update(cb, ob, chain)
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
                                                             built.guidance_params.shape[0] > 0, stages,
                                                             built.ctrl_chain.shape[0] > 0),
                                                       daemon=True)
    proc.start()
    return proc
