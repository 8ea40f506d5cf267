"""The deliverable wrench: what the controller's model of its thrusters makes of its command reaches its
observer and its anti-windup; faults it does not know of stay a disturbance to it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import marinesmc

ROOT = Path(__file__).resolve().parents[2]

#: the examples' 6-thruster ROV (three horizontal thrusters for X, Y, N; three vertical for Z, K, M) with thrusters
#: of 10 N: it cannot deliver the surge that FSMC asks for against a constant 8 N surge disturbance
WEAK_SURGE = ROOT / "examples" / "weak-surge.toml"



def _saturated(res) -> np.ndarray:
    u = np.column_stack([v for k, v in res.internals.items() if k.startswith("thruster.u.")])
    return (np.abs(u) > 1.0).any(axis=1)


@pytest.mark.slow
def test_the_observer_of_a_saturated_vehicle_estimates_the_true_disturbance():
    """FSMC commands more surge than the thrusters deliver; fed the deliverable wrench, the FDO's estimate
    (averaged over its chatter) is the true 8 N in surge and about zero elsewhere. Fed the limited command it
    was 14 N in surge and -32 N in heave, where nothing disturbs."""
    res = marinesmc.simulate(WEAK_SURGE)
    late = res.t > 10.0
    assert _saturated(res)[late].mean() > 0.9  # the case is a saturated one
    assert np.abs(res.tau_cmd[late, 0]).max() > 1.1 * np.abs(res.tau_deliverable[late, 0]).max()
    d = res.disturbance[late].mean(axis=0)
    dhat = res.disturbance_estimate[late].mean(axis=0)
    assert d[0] == pytest.approx(8.0)
    assert 0.5 * d[0] <= dhat[0] <= 2.0 * d[0]
    assert np.all(np.abs(dhat[1:]) < 0.25 * d[0]), dhat


def test_without_unknowns_the_deliverable_wrench_is_the_applied_one():
    """No actuation delay, fault or dead-band mismatch: what the controller's model of the chain delivers is
    what the plant receives, bit for bit for the ideal thruster model without lag."""
    res = marinesmc.simulate("bluerov2-6t-pid-circle", {"timing.duration": 5.0})
    assert np.array_equal(res.tau_deliverable, res.tau_applied)


@pytest.mark.slow
def test_the_deliverable_follows_the_thrust_lag_the_controller_knows():
    """T200 thrusters with their 3rd-order lag: the controller's lag model, stepped once per control period,
    gives the thrust the plant's (stepped per plant step) delivers, to rounding."""
    res = marinesmc.simulate("tugal2022-extreme.smc-tde-t200-lag-H0.9", {"timing.duration": 5.0,
                                                                         "timing.log_every": 1})
    scale = np.abs(res.tau_applied).max()
    assert scale > 1.0
    np.testing.assert_allclose(res.tau_deliverable, res.tau_applied, rtol=0, atol=1e-9 * scale)
    assert not np.array_equal(res.tau_deliverable, res.tau_cmd)  # the T200 curve is not the identity


def test_a_fault_the_controller_does_not_know_of_stays_out_of_the_deliverable():
    over = {"timing.duration": 6.0, "faults": [{"kind": "thruster_loss", "thruster": "T1", "start": 3.0}]}
    res = marinesmc.simulate("bluerov2-6t-pid-circle", over)
    before, after = res.t < 3.0, res.t > 3.1
    assert np.array_equal(res.tau_deliverable[before], res.tau_applied[before])
    assert np.abs(res.tau_deliverable[after] - res.tau_applied[after]).max() > 1e-3


#: the 6-thruster BlueROV2 holding station, PID without an integral clamp; T1 lost at 20 s, then a yaw moment
#: of 26 N m from 22 to 35 s: the nominal chain delivers 30 N m, the plant without T1 about 17
THRUSTER_LOSS = {"faults": [{"kind": "thruster_loss", "thruster": "T1", "start": 20.0}], "controller.i_max": None,
                 "reference": {"kind": "constant", "value": {"z": 0.5}},
                 "disturbance": {"channels": {"psi": {"amplitude": 26.0, "t_on": 22.0, "t_off": 35.0}}},
                 "timing.duration": 60.0, "metrics.steady_state_window": [10.0, 60.0]}


@pytest.mark.slow
def test_after_a_thruster_loss_the_pid_integral_stays_bounded_and_recovers():
    """The heading integral stops where the thrusters saturate (it reached 4.1 rad s, and -2.9 when the moment
    ended, with the saturation of actuators.limit only), and the heading is back within 0.05 rad 15 s after
    the moment ends (21 s before)."""
    res = marinesmc.simulate("bluerov2-6t-pid-circle", THRUSTER_LOSS)
    integral = res.internals["integral.psi"]
    sat = _saturated(res)
    assert sat[(res.t > 22.0) & (res.t < 35.0)].sum() > 20  # the thrusters do saturate
    assert np.abs(integral).max() < 2.0
    # conditional integration: while saturated, the integral never grows in magnitude
    k = np.flatnonzero(sat[1:] & (integral[1:] * integral[:-1] > 0.0)) + 1
    assert k.size > 20
    assert np.all(np.abs(integral[k]) <= np.abs(integral[k - 1]))
    e = res.error()[:, 5]
    assert np.abs(e[res.t >= 50.0]).max() < 0.05


@pytest.mark.slow
def test_a_plain_pid_winds_up_where_the_conditional_one_stops():
    plain = marinesmc.simulate("bluerov2-6t-pid-circle", {**THRUSTER_LOSS, "controller.anti_windup": "none"})
    assert np.abs(plain.internals["integral.psi"]).max() > 3.0
