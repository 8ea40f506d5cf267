"""Thruster chain (Tugal et al. 2022 spec 1 and 3.4): allocation, saturation, PWM, dead zones."""

import math
import re

import numpy as np
import pytest

import marinesmc
from marinesmc.stages import thrusters as TH
from tests.helpers import scenario

T = TH.allocation_matrix(TH.BLUEROV2_HEAVY_POSITIONS, TH.BLUEROV2_HEAVY_DIRECTIONS)


def _apply(tau, tp=None):
    tp = TH.pack(T, 40.0, TH.MODEL_IDEAL) if tp is None else tp
    out, u = np.zeros(6), np.zeros(8)
    sat = TH.thrusters_apply(tp, np.asarray(tau, float), out, u, np.zeros(8), np.zeros(8), np.zeros(32),
                             np.zeros((14, 8)))
    return out, u * 40.0, sat


def test_allocation_matrix_matches_spec_and_has_full_rank():
    spec = np.array([[.7071, .7071, -.7071, -.7071, 0, 0, 0, 0], [-.7071, .7071, -.7071, .7071, 0, 0, 0, 0],
                     [0, 0, 0, 0, -1, -1, -1, -1], [.0601, -.0601, .0601, -.0601, -.218, .218, -.218, .218],
                     [.0601, .0601, -.0601, -.0601, .120, .120, -.120, -.120],
                     [-.1888, .1888, .1888, -.1888, 0, 0, 0, 0]])
    np.testing.assert_allclose(T, spec, atol=6e-5)
    assert np.linalg.matrix_rank(T) == 6
    Tp = T.T @ np.linalg.inv(T @ T.T)
    np.testing.assert_allclose(T @ Tp, np.eye(6), atol=1e-12)


def test_pure_wrenches_give_the_expected_patterns():
    out, f, _ = _apply([10, 0, 0, 0, 0, 0])  # surge: front pair forward, rear pair reversed (45 deg mounts)
    assert np.all(f[:2] > 0) and np.all(f[2:4] < 0) and np.allclose(np.abs(f[:4]), f[0])
    np.testing.assert_allclose(out, [10, 0, 0, 0, 0, 0], atol=1e-12)
    out, f, _ = _apply([0, 0, 10, 0, 0, 0])  # heave down: verticals (thrust up positive) push down
    np.testing.assert_allclose(f, [0, 0, 0, 0, -2.5, -2.5, -2.5, -2.5], atol=1e-12)
    out, f, _ = _apply([0, 0, 0, 0, 0, 1.0])  # yaw: horizontal pairs in opposition, verticals idle
    assert np.allclose(f[4:], 0, atol=1e-12) and f[0] < 0 < f[1] and f[2] > 0 > f[3]
    np.testing.assert_allclose(out, [0, 0, 0, 0, 0, 1.0], atol=1e-12)


def test_dead_zone_after_inverse_is_identity_outside_the_band():
    tp = TH.pack(T, 40.0, TH.MODEL_IDEAL)
    for u in np.r_[np.linspace(-1, -1e-6, 200), np.linspace(1e-6, 1, 200)]:
        pwm = TH.inverse_dead_zone(1500 + 400 * u, 1500.0, tp[4], tp[5], tp[6], tp[7])
        assert not 1475 < pwm < 1525
        assert TH.thrust_of_pwm(pwm, TH.MODEL_IDEAL, tp[8], tp[9], 40.0, 40.0) == pytest.approx(40 * u, abs=1e-9)
    assert TH.inverse_dead_zone(1900.0, 1500.0, tp[4], tp[5], tp[6], tp[7]) == pytest.approx(1900.0)
    assert TH.inverse_dead_zone(1100.0, 1500.0, tp[4], tp[5], tp[6], tp[7]) == pytest.approx(1100.0)


def test_t200_polynomial_end_points():
    assert TH.thrust_of_pwm(1900.0, TH.MODEL_T200, 0, 0, 0, 0) == pytest.approx(30.4, abs=0.05)
    assert TH.thrust_of_pwm(1100.0, TH.MODEL_T200, 0, 0, 0, 0) == pytest.approx(-30.4, abs=0.05)
    assert TH.thrust_of_pwm(1500.0, TH.MODEL_T200, 0, 0, 0, 0) == 0.0


def test_saturation_never_exceeds_the_thrust_limit_and_is_logged():
    sc = scenario("bluerov2_heavy", timing={"duration": 5.0, "plant_rate_hz": 990, "control_rate_hz": 30},
                  reference={"kind": "constant", "value": {"x": 3.0, "psi": 1.0}},
                  controller={"kind": "pid", "kp": {"x": 400, "psi": 50}, "kd": {"x": 100, "psi": 5}},
                  actuators={"thrusters": {"f_max": 40.0}})
    r = marinesmc.simulate(sc)
    u = np.column_stack([r.internals[f"thruster.u.T{i}"] for i in range(1, 9)])
    assert np.max(np.abs(u)) > 1.0  # the demand saturates
    thrust = 40.0 * np.clip(u, -1, 1)
    np.testing.assert_allclose(r.tau_applied, thrust @ T.T, atol=1e-9)  # delivered = T * clipped thrust
    assert np.max(np.abs(thrust)) <= 40.0
    m = {(x["metric"], x["channel"]): x["value"] for x in marinesmc.compute_metrics(r)}
    assert 0.0 < m[("saturation_fraction", "all")] < 1.0


def test_plant_deadband_mismatch_loses_small_thrust():
    tp = TH.pack(T, 40.0, TH.MODEL_IDEAL, plant_deadband=(1470.0, 1530.0))
    out, _, _ = _apply([0, 0, 0.5, 0, 0, 0], tp)  # 0.125 N per vertical: inside the wider plant band
    np.testing.assert_allclose(out, 0.0, atol=1e-12)


def test_thruster_bad_input():
    with pytest.raises(marinesmc.ScenarioError, match="actuators.thrusters"):
        marinesmc.simulate(scenario("cybership2", actuators={"thrusters": {}}))
    flat = {"layout": "custom", "positions": [[0, 0, 0]] * 4, "directions": [[1, 0, 0]] * 4}
    with pytest.raises(marinesmc.ScenarioError, match="rank"):
        marinesmc.simulate(scenario("bluerov2_heavy", actuators={"thrusters": flat}))
    with pytest.raises(marinesmc.ScenarioError, match="deadband_us"):
        marinesmc.simulate(scenario("bluerov2_heavy", actuators={"thrusters": {"deadband_us": [1525, 1475]}}))


def test_t200_lag_step_response_matches_the_transfer_function():
    """A 10 N surge step through the lagged chain: the delivered surge force follows the step response
    of H(s) = (6136 s + 108700)/(s^3 + 89 s^2 + 9258 s + 108700) (to 1 % of the step) and settles on
    the static value; without lag it is there at once."""
    from scipy import signal

    def run(lag):
        sc = scenario("bluerov2_heavy", timing={"duration": 0.6, "plant_rate_hz": 1000, "control_rate_hz": 1000},
                      controller={"kind": "open_loop", "channels": {"X": {"offset": 10.0}}},
                      actuators={"thrusters": {"lag": lag}})
        return marinesmc.simulate(sc)

    r0, r1 = run("none"), run("t200")
    np.testing.assert_allclose(r0.tau_applied[1:, 0], 10.0, rtol=1e-9)
    t, y = signal.step(signal.lti(list(TH.T200_LAG_NUM), list(TH.T200_LAG_DEN)), T=r1.t)
    np.testing.assert_allclose(r1.tau_applied[:, 0], 10.0 * y, atol=0.1)
    assert r1.tau_applied[0, 0] == 0.0 and abs(r1.tau_applied[-1, 0] - 10.0) < 0.05
    assert np.max(r1.tau_applied[:, 0]) < 10.5  # well damped: under 5 % overshoot


def test_thruster_lag_cannot_be_combined_with_another_actuator_lag():
    sc = scenario("bluerov2_heavy", actuators={"time_constant": 0.1, "thrusters": {"lag": "t200"}})
    with pytest.raises(marinesmc.ScenarioError, match="actuators.thrusters.lag"):
        marinesmc.simulate(sc)


def test_quadratic_thruster_with_a_first_order_speed_lag_follows_its_closed_form():
    """T = k n|n|, n_dot = (n_cmd - n) / tau: after N plant steps of a held demand f, n = n_cmd (1 - a^N),
    a = exp(-dt / tau), n_cmd = sqrt(f / k); the static map delivers the clipped demand exactly."""
    from marinesmc.stages import thrusters as TH

    T = TH.allocation_matrix([[0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]])
    active = np.array([True, False, False, False, False, False])
    k, tau_c, dt = 0.02, 0.15, 1e-3
    tp = TH.pack(T, 40.0, TH.MODEL_QUADRATIC, thrust_max=([30.0], [20.0]), active=active, k=k,
                 lag=(TH.LAG_SPEED, TH.speed_lag(tau_c, dt)))
    out, u_raw, f_cmd, pwm, xs, ws = np.zeros(6), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(4), np.zeros((7, 1))
    assert not TH.thrusters_apply(tp, np.array([12.0, 0, 0, 0, 0, 0]), out, u_raw, f_cmd, pwm, xs, ws)
    assert f_cmd[0] == pytest.approx(12.0, rel=1e-15) and u_raw[0] == pytest.approx(12.0 / 30.0)
    n_cmd = math.sqrt(12.0 / k)
    for step in range(1, 301):
        TH.thruster_lag_output(tp, f_cmd, xs, out, True)
        n = n_cmd * (1.0 - math.exp(-step * dt / tau_c))
        assert xs[0] == pytest.approx(n, rel=1e-12)
    TH.thruster_lag_output(tp, f_cmd, xs, out, False)
    assert out[0] == pytest.approx(k * xs[0] * abs(xs[0]), rel=1e-14)
    # saturation uses this thruster's own reverse maximum, and the reverse demand lags the same way
    assert TH.thrusters_apply(tp, np.array([-50.0, 0, 0, 0, 0, 0]), out, u_raw, f_cmd, pwm, xs, ws)
    assert f_cmd[0] == -20.0 and u_raw[0] == pytest.approx(-2.5)


def test_per_thruster_limits_of_the_ideal_model(tmp_path):
    sc = marinesmc.load_scenario("tugal2022-circle.pid", {"timing.duration": 1.0})
    b = marinesmc.build(sc)
    from marinesmc.stages import thrusters as TH

    d = sc.to_dict()
    d["actuators"]["thrusters"]["forward_max"] = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0]
    d["actuators"]["thrusters"]["reverse_max"] = 25.0
    tp = marinesmc.build(marinesmc.load_scenario(d)).thruster_params
    m = int(tp[0])
    np.testing.assert_array_equal(tp[TH.TP_HEAD + 12 * m:TH.TP_HEAD + 13 * m], [10, 20, 30, 40, 50, 60, 70, 80])
    np.testing.assert_array_equal(tp[TH.TP_HEAD + 13 * m:TH.TP_HEAD + 14 * m], 25.0)
    # full PWM forward on each thruster gives its own maximum
    for j in range(m):
        assert TH.thrust_of_pwm(1900.0, TH.MODEL_IDEAL, tp[8], tp[9], tp[TH.TP_HEAD + 12 * m + j], 25.0) == \
            pytest.approx(10.0 * (j + 1))
    assert b.thruster_params[TH.TP_LAG] == 0.0


@pytest.mark.parametrize("edit,msg", [
    ({"model": "quadratic"}, "actuators.thrusters.k_thrust: model = quadratic needs the thrust coefficient"),
    ({"lag": "first_order", "time_constant": 0.1}, "actuators.thrusters.lag: first_order lags the propeller speed"),
    ({"time_constant": 0.1}, "actuators.thrusters.time_constant: only with lag = first_order"),
    ({"forward_max": [10.0, 20.0]}, "actuators.thrusters.forward_max: needs one value per thruster (8), got 2"),
    ({"model": "t200", "forward_max": 30.0}, "actuators.thrusters.forward_max: the t200 model has its own"),
])
def test_thruster_model_options_are_checked(edit, msg):
    d = marinesmc.load_scenario("tugal2022-circle.pid", {"timing.duration": 1.0}).to_dict()
    d["actuators"]["thrusters"].update(edit)
    with pytest.raises(marinesmc.ScenarioError, match=re.escape(msg)):
        marinesmc.build(marinesmc.load_scenario(d))


def test_a_quadratic_lagged_thruster_set_runs_a_circle():
    d = marinesmc.load_scenario("tugal2022-circle.smc-tde", {"timing.duration": 20.0}).to_dict()
    d["actuators"]["thrusters"].update(model="quadratic", k_thrust=0.02, forward_max=50.0, reverse_max=40.0,
                                       lag="first_order", time_constant=0.1)
    r = marinesmc.simulate(marinesmc.load_scenario(d))
    err = np.hypot(r.eta[:, 0] - r.eta_ref[:, 0], r.eta[:, 1] - r.eta_ref[:, 1])
    assert np.all(np.isfinite(r.eta)) and err.max() < 0.3
