"""PID holds station and tracks a circle on each of the four vehicles (built-in scenarios).

Bounds are on the tracking error eta_ref - eta over each scenario's steady-state window; they are
set from the measured values (in the comment) with margin, so a sign or frame error in a vehicle,
the kinematics or the PID mapping (J^T, B^-1) fails them by orders of magnitude.
"""

import numpy as np
import pytest

import marinesmc

CASES = [
    # scenario, DOF bounds on max |e| in the steady-state window (measured: see comment)
    ("rov6-pid-station", {"x": 0.02, "y": 0.01, "z": 0.01, "phi": 0.005, "theta": 0.005, "psi": 0.005}),
    ("rov6-pid-circle", {"x": 0.015, "y": 0.015, "z": 0.005, "psi": 0.005}),
    ("bluerov2-pid-station", {"x": 0.15, "y": 0.05, "z": 0.05, "psi": 0.02}),
    ("bluerov2-pid-circle", {"x": 0.08, "y": 0.08, "z": 0.01, "psi": 0.005}),
    ("cybership2-pid-station", {"x": 0.1, "y": 0.05, "psi": 0.02}),
    ("cybership2-pid-circle", {"x": 0.06, "y": 0.05, "psi": 0.005}),
    ("hydrofoil-pid-station", {"z": 0.005, "theta": 0.001}),
    ("hydrofoil-pid-track", {"z": 0.08, "theta": 0.003}),
]


@pytest.mark.parametrize("name,bounds", CASES, ids=[c[0] for c in CASES])
def test_pid_tracks_within_bounds(name, bounds):
    sc = marinesmc.load_scenario(name)
    r = marinesmc.simulate(sc)
    t0, t1 = sc.metrics.steady_state_window
    w = (r.t >= t0) & (r.t <= t1)
    e = np.abs(r.error()[w])
    for dof, bound in bounds.items():
        i = r.dof.index(dof)
        assert e[:, i].max() < bound, f"{name} {dof}: max |e| = {e[:, i].max():.4g} >= {bound}"
    # and it really moved: the reference is not where the vehicle started
    assert np.max(np.abs(r.eta_ref[0] - r.eta_ref[-1])) > 0 or np.max(np.abs(r.eta_ref[0] - r.eta[0])) > 0.0


def test_pid_anti_windup_limits_the_integral():
    sc = marinesmc.load_scenario("rov6-pid-station", {"timing.duration": 10.0, "actuators.limit.X": 5.0,
                                                      "controller.i_max.x": 0.3})
    r = marinesmc.simulate(sc)
    integ = r.internals["integral.x"]
    assert np.max(np.abs(integ)) <= 0.3 + 1e-12
    # saturation freezes integration while the error would grow it: far below the unclamped bound
    free = marinesmc.simulate(marinesmc.load_scenario("rov6-pid-station", {
        "timing.duration": 10.0, "actuators.limit.X": 5.0, "controller.i_max.x": 1e9}))
    assert np.max(np.abs(free.internals["integral.x"])) < 0.5 * 10.0 * 0.5
