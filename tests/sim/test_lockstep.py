"""Lockstep: N copies of a Plant and a Controller stepped in one compiled call equal each copy stepped alone, bit for
bit; copies that cannot share one call are refused with the reason."""

from __future__ import annotations

import numpy as np
import pytest

import marinesmc
from marinesmc.sim.lockstep import NOT_STEPPED, PLANT_FAILED, STEPPED, Lockstep, incompatible
from marinesmc.sim.plant import Plant
from marinesmc.sim.runtime import Controller

NOISY = {"timing.duration": 1.0, "sensors.noise.eta": {"x": 0.01}, "sensors.noise.nu": {"u": 0.005}}


def _copies(scenario, seeds):
    plants = [Plant(marinesmc.load_scenario(scenario, {"seed": s})) for s in seeds]
    ctrls = [Controller.from_scenario(scenario, duration=plants[0].scenario.timing.duration) for _ in seeds]
    first = []
    for p, c in zip(plants, ctrls, strict=True):
        m = p.reset()
        c.reset()
        first.append(c.step(m.t, m.eta, m.nu).tau_limited)
    return plants, ctrls, np.array(first)


@pytest.mark.parametrize("scenario", ["bluerov2-6t-pid-circle", "bluerov2-pid-circle"])
def test_lockstep_equals_each_plant_and_controller_stepped_alone(scenario):
    sc = marinesmc.load_scenario(scenario, NOISY)
    seeds = [3, 4, 5, 6]
    plants, ctrls, tau = _copies(sc, seeds)
    ref_p, ref_c, tau_ref = _copies(sc, seeds)
    np.testing.assert_array_equal(tau, tau_ref)
    lock = Lockstep(plants, ctrls)
    n_u = lock.n_u
    rng = np.random.default_rng(0)
    for k in range(lock.n_steps):
        idx = np.flatnonzero(rng.random(4) < 0.8) if k % 7 == 3 else np.arange(4)  # some copies wait a step
        tau = tau + rng.normal(0.0, 2.0, tau.shape)
        status = lock.step(idx, tau)
        for i in range(4):
            if i not in idx:
                assert status[i] == NOT_STEPPED
                continue
            assert status[i] == STEPPED
            m = ref_p[i].step(tau[i])
            np.testing.assert_array_equal(lock.meas_eta[i], m.eta)
            np.testing.assert_array_equal(lock.meas_nu[i], m.nu)
            np.testing.assert_array_equal(lock.x[i], np.concatenate(ref_p[i].state))
            if ref_p[i].done:  # past the end: the reference alone, as Controller.reference gives it
                np.testing.assert_array_equal(lock.reference[i], ref_c[i].reference(m.t)[0])
                continue
            cmd = ref_c[i].step(m.t, m.eta, m.nu)
            np.testing.assert_array_equal(lock.out[i, :n_u], cmd.tau)
            np.testing.assert_array_equal(lock.out[i, n_u:2 * n_u], cmd.tau_limited)
            np.testing.assert_array_equal(lock.reference[i], ref_c[i].tracked_reference)
            np.testing.assert_array_equal(lock.disturbance_estimate[i], ref_c[i].disturbance_estimate)
        if lock.ks.max() >= lock.n_steps:
            break
    assert lock.ks.max() == lock.n_steps
    with pytest.raises(ValueError, match="ended"):
        lock.step(np.array([int(np.argmax(lock.ks))]), tau)
    # a copy taken in again after its reset starts over, and equals a fresh copy
    m = plants[0].reset()
    ctrls[0].reset()
    ctrls[0].step(m.t, m.eta, m.nu)
    lock.load(0, plants[0], ctrls[0])
    assert lock.ks[0] == 0
    again = Plant(marinesmc.load_scenario(sc, {"seed": 3}))
    again.reset()
    lock.step(np.array([0]), tau)
    m = again.step(tau[0])
    np.testing.assert_array_equal(lock.x[0], np.concatenate(again.state))
    np.testing.assert_array_equal(lock.meas_eta[0], m.eta)


def test_a_failing_plant_and_a_command_that_is_not_finite_are_reported_per_copy():
    sc = marinesmc.load_scenario("bluerov2-pid-circle", {"timing.duration": 1.0, "timing.max_abs_state": 2.0,
                                                         "actuators.limit.X": 1e6})
    plants, ctrls, tau = _copies(sc, [0, 1, 2])
    lock = Lockstep(plants, ctrls)
    tau[1, 0] = 1e6  # copy 1 is pushed past max_abs_state
    for _ in range(40):
        status = lock.step(np.array([0, 1, 2]), tau)
        if status[1] != STEPPED:
            break
    assert status[1] == PLANT_FAILED and status[0] == STEPPED and status[2] == STEPPED
    err = lock.failure(1, plants[1].built)
    alone = Plant(marinesmc.load_scenario(sc, {"seed": 1}))
    alone.reset()
    with pytest.raises(marinesmc.NumericalError) as exc:
        for _ in range(40):
            alone.step(tau[1])
    assert str(err) == str(exc.value)


def test_copies_that_cannot_share_one_call_are_refused_with_the_reason():
    a, ca, _ = _copies(marinesmc.load_scenario("bluerov2-pid-circle", NOISY), [0])
    b, cb, _ = _copies(marinesmc.load_scenario("rov6-pid-station", {"timing.duration": 1.0}), [0])
    why = incompatible(a + b, ca + cb)
    assert why is not None and "copy 1" in why
    with pytest.raises(ValueError, match="cannot be stepped together"):
        Lockstep(a + b, ca + cb)
    assert incompatible(a, []) is not None
    pwm = Plant(marinesmc.load_scenario("bluerov2-6t-pid-circle", {"timing.duration": 1.0}), input="pwm")
    assert "PWM" in incompatible([pwm], ca)
