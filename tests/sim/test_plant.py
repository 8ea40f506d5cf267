"""Plant: a scenario's vehicle stepped from outside reproduces the scenario's own closed loop when fed the
runtime Controller's commands, with either input; bad commands are refused."""

from __future__ import annotations

import numpy as np
import pytest

import marinesmc as m
from marinesmc.errors import ScenarioError
from marinesmc.scenario.ids import load_runs


def _tugal(duration: float = 2.0) -> m.Scenario:
    sc = next(s for s in load_runs("tugal2022-circle") if s.name.endswith(".smc-tde"))
    return m.load_scenario(sc.to_dict(), {"timing.duration": duration})


def _drive(plant: m.Plant, sc: m.Scenario, pwm: bool = False) -> m.Result:
    ctrl = m.Controller.from_scenario(sc)
    meas = plant.reset()
    while not plant.done:
        cmd = ctrl.step(meas.t, meas.eta, meas.nu)
        meas = plant.step(cmd.pwm if pwm else cmd.tau_limited)
    last = ctrl.step(meas.t, meas.eta, meas.nu)  # the command at the final instant, which simulate logs too
    return plant.result(final_command=last.pwm if pwm else last.tau_limited)


@pytest.mark.parametrize("pwm", [False, True])
def test_controller_on_plant_equals_the_offline_run(pwm):
    """Tugal's SMC-TDE (8 thrusters, waves, a 6-sample pose delay): bit for bit the offline run, whether the
    plant takes the wrench or each thruster's PWM."""
    sc = _tugal()
    off = m.simulate(sc)
    res = _drive(m.Plant(sc, input="pwm" if pwm else "wrench"), sc, pwm)
    k = res.t.shape[0]
    assert k == off.t.shape[0]  # every control instant, the final state included
    for name in ("eta", "nu", "eta_meas", "nu_meas", "tau_applied", "disturbance"):
        np.testing.assert_array_equal(getattr(res, name), getattr(off, name)[:k], err_msg=name)
    if pwm:
        assert sum(k.startswith("thruster.pwm.") for k in res.internals) == 8
    assert res.provenance["plant"]["latency_periods"] == {"eta": 0, "nu": 0}
    assert res.provenance["plant"]["loop_scenario"]["sensors"]["delay"]["eta"] == 5  # one less: the exchange


def test_guided_underactuated_vehicle():
    """The Otter under ILOS guidance (two propellers, controller.dofs = u, psi): the same as offline."""
    sc = m.load_scenario("otter-ilos-pid", {"timing.duration": 3.0})
    off = m.simulate(sc)
    res = _drive(m.Plant(sc), sc)
    np.testing.assert_array_equal(res.eta, off.eta[:res.t.shape[0]])


def test_noisy_measurement_without_delay_is_one_period_late():
    sc = m.load_scenario("bluerov2-pid-circle", {"timing.duration": 1.0, "sensors.noise.eta": {"x": 0.01}})
    p = m.Plant(sc)
    assert p.latency == {"eta": 1, "nu": 0}


def test_bad_commands_and_inputs():
    sc = _tugal(0.2)
    with pytest.raises(ScenarioError, match="input"):
        m.Plant(sc, input="thrust")
    with pytest.raises(ScenarioError, match="thruster chain"):
        m.Plant(m.load_scenario("bluerov2-pid-circle"), input="pwm")
    p = m.Plant(sc, input="pwm")
    p.reset()
    with pytest.raises(ValueError, match="8 values"):
        p.step(np.full(6, 1500.0))
    with pytest.raises(ValueError, match="not finite"):
        p.step(np.full(8, np.nan))
    while not p.done:
        p.step(np.full(8, 1500.0))
    with pytest.raises(RuntimeError, match="reset"):
        p.step(np.full(8, 1500.0))
    assert p.k == p.n_steps == 6


def test_pwm_thrust_matches_the_chain():
    """thrust_wrench_of_pwm gives the thrust and wrench that the loop's chain delivers at the PWM it sends."""
    from marinesmc.sim.build import build
    from marinesmc.stages.thrusters import thrust_wrench_of_pwm, thrusters_apply

    b = build(_tugal(0.2))
    tp = b.thruster_params
    rng = np.random.default_rng(1)
    for _ in range(20):
        tau = rng.normal(0, 40, 6)
        w, u, f, pwm = np.zeros(6), np.zeros(8), np.zeros(8), np.zeros(8)
        thrusters_apply(tp, tau, w, u, f, pwm, np.zeros(32), np.zeros((14, 8)))
        w2, f2 = np.zeros(6), np.zeros(8)
        thrust_wrench_of_pwm(tp, pwm, f2, w2)
        np.testing.assert_allclose(f2, f, rtol=0, atol=1e-12)
        np.testing.assert_allclose(w2, w, rtol=0, atol=1e-10)


def test_a_sensor_fault_from_t0_is_in_the_first_measurement():
    """A sensor bias active from t = 0 (with a pose delay): the Plant's measurements, the first included, are
    the loop's, and so is the run."""
    sc = m.load_scenario("bluerov2-pid-circle", {"timing.duration": 1.0, "sensors.delay.eta": 2, "faults": [
        {"kind": "sensor_bias", "channels": ["eta.x"], "bias": 0.5, "start": 0.0}]})
    off = m.simulate(sc)
    res = _drive(m.Plant(sc), sc)
    np.testing.assert_array_equal(res.eta_meas, off.eta_meas[:res.t.shape[0]])
    np.testing.assert_array_equal(res.eta, off.eta[:res.t.shape[0]])


def test_delay_jitter_is_flagged_inexact():
    sc = m.load_scenario("bluerov2-pid-circle", {"timing.duration": 1.0, "sensors.delay.eta": 3, "faults": [
        {"kind": "delay_jitter", "signals": ["eta"], "max_delay": 0.1, "start": 0.0}]})
    p = m.Plant(sc)
    assert p.inexact and "delay_jitter" in p.inexact[0]
    p.reset()
    p.step(np.zeros(6))
    assert p.result().provenance["plant"]["inexact"] == p.inexact


def test_an_earth_frame_disturbance_replays_bit_for_bit():
    """A sinusoid in the earth frame that switches on mid-run, and one from the start: the Plant (one loop call
    per control period) takes the very same disturbance phases as the offline run (one call)."""
    sc = m.load_scenario("bluerov2-pid-circle", {"timing.duration": 3.0, "disturbance": {
        "frame": "earth", "channels": {"x": {"amplitude": 4.0, "frequency": 2.0, "t_on": 1.0},
                                       "y": {"amplitude": 3.0, "frequency": 1.0}}}})
    off = m.simulate(sc)
    res = _drive(m.Plant(sc), sc)
    k = res.t.shape[0]
    assert np.any(off.disturbance[:k] != 0.0)
    for name in ("eta", "nu", "tau_applied", "disturbance"):
        np.testing.assert_array_equal(getattr(res, name), getattr(off, name)[:k], err_msg=name)


def test_the_result_has_simulates_samples_and_says_what_the_final_command_was():
    sc = m.load_scenario("bluerov2-pid-circle", {"timing.duration": 0.5})
    off = m.simulate(sc)
    p = m.Plant(sc)
    p.reset()
    while not p.done:
        p.step(np.zeros(p.command_size))
    part = p.result()
    assert part.t.shape[0] == off.t.shape[0] and part.t[-1] == off.t[-1]
    assert part.provenance["plant"]["final_command"] == "the last command held again"
    again = p.result(final_command=np.ones(p.command_size))  # logged once: the later command is ignored
    np.testing.assert_array_equal(again.tau_cmd, part.tau_cmd)
