"""Compile the kernels into the on-disk numba cache, in parallel where there are two or more cores.

Compiling the closed loop from an empty cache takes most of a cold ``marinesmc reproduce``. The
loop calls a few large kernels (controllers, observers, plant, reference, disturbance, thrusters)
that numba compiles one after the other. Here two worker processes compile those callees with the
argument types of the loop and store them in the cache; the parent then compiles ``run_loop``,
which loads its callees from the cache instead of compiling them. With a warm cache this is a
no-op (the loop's cache index is found).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: a tiny scenario that exercises every optional block, so that every array the loop passes is real
WARM_SCENARIO = {
    "name": "warm-up", "vehicle": {"model": "bluerov2_heavy"},
    "timing": {"duration": 0.01, "plant_rate_hz": 1000, "control_rate_hz": 1000},
    "reference": {"kind": "circle", "radius": 1.0, "omega": 0.1},
    "environment": {"kind": "airy_progressive", "height": 0.1},
    "avoidance": {"obstacles": [{"position": [5.0, 5.0], "radius": 0.5}]},
    "actuators": {"thrusters": {"lag": "t200"}},
    "controller": {"kind": "pid", "kp": {"x": 1.0}},
}


def _tiny_runner():
    from .scenario import load_scenario
    from .simulate import _Runner, build

    return _Runner(build(load_scenario(WARM_SCENARIO)))


def compile_part(part: str) -> str:
    """Compile one group of the loop's callees with the loop's argument types (in a worker)."""
    r = _tiny_runner()
    b = r.b
    n = b.nominal.n
    z = np.zeros(n)
    J = np.eye(n)
    kind = int(b.nominal.kind)
    from .controllers.kernels import controller_step, controller_step_ext, observer_output, observer_update

    w = [np.zeros(n) for _ in range(8)]
    internals = np.zeros(max(1, r.n_int))
    if part == "control":  # the larger controllers (Tan et al.) and the observers
        controller_step_ext(0, kind, r.p_nom, b.ctrl_params, r.cs, 0.0, 0.01, z, z, z, z, z, z, r.ang,
                            b.u_lo, b.u_hi, w[0], internals, J, z, w[1], w[2], w[3], J.copy())
        observer_output(int(b.obs_kind), b.obs_params, r.os, kind, r.p_nom, z, z, w[0], w[1])
        observer_update(int(b.obs_kind), b.obs_params, r.os, kind, r.p_nom, 0.01, z, z, z, w[0], z, w[1], w[2])
    else:  # the other controllers, plant, reference, disturbance, avoidance, thrusters
        from .apf import apf_apply
        from .loop import _dist_stages
        from .reference import ref_eval
        from .thrusters import thruster_lag_output, thrusters_apply
        from .vehicles.kernels import env_wrench, n_terms_J, plant_deriv

        controller_step(int(b.ctrl_kind), kind, r.p_nom, b.ctrl_params, r.cs, 0.0, 0.01, z, z, z, z, z, z, r.ang,
                        b.u_lo, b.u_hi, w[0], internals, J, z, w[1], w[2], w[3])
        x = np.zeros(2 * n)
        plant_deriv(kind, r.p_plant, x, z, z, np.zeros(2 * n), J, w[1], w[2], w[3], w[4], 0.0, b.env_params, w[5],
                    np.zeros(3), np.zeros(3))
        n_terms_J(kind, r.p_nom, z, z, J, w[0])
        env_wrench(r.p_plant, b.env_params, 0.0, x, w[0], J, w[1], w[2], np.zeros(3), np.zeros(3))
        ref_eval(0.0, *r.ref_args, w[0], w[1], w[2])
        apf_apply(0.0, 0.01, b.apf_params, r.obstacles, r.apf_state, int(r.ref_args[4]), int(r.ref_args[5]),
                  int(r.ref_args[6]), int(r.ref_args[7]), w[0], w[1], w[2])
        _, d_terms, d_tab_t, d_tab_y = r.dist_args
        _dist_stages(0.0, 0.01, 1, d_terms, d_tab_t, d_tab_y, w[0], np.zeros((3, n)), np.zeros((len(d_terms), 2)),
                     np.zeros((len(d_terms), 2)), True)
        tp = b.thruster_params
        m = len(b.thruster_names)
        thrusters_apply(tp, w[0], w[1], np.zeros(m), np.zeros(m))
        thruster_lag_output(tp, np.zeros(m), r.thr_x, w[0], False)
    return part


def _loop_cached() -> bool:
    from ._cache import CACHE_DIR

    return any(Path(CACHE_DIR).rglob("loop.run_loop-*.nbi"))


def warm_up(jobs: int = 1) -> None:
    """Make sure the closed loop is compiled and cached (see the module docstring)."""
    if jobs >= 2 and not _loop_cached():
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=2) as pool:
            list(pool.map(compile_part, ["control", "plant"]))
    from .simulate import simulate

    simulate(WARM_SCENARIO)
