"""The closed loop: RK4 order, zero-order hold, delay lines, saturation, noise, numerical failure."""

import math

import numpy as np
import pytest

import marinesmc
from marinesmc.errors import NumericalError
from tests.helpers import scenario


def _final_state(plant_rate: float) -> np.ndarray:
    sc = scenario("zhou2024_rov", initial={"nu": [0.8, -0.5, 0.4, 0.6, -0.5, 0.7], "eta": [0, 0, 0, 0.2, 0.1, 0]},
                  timing={"duration": 2.0, "plant_rate_hz": plant_rate, "control_rate_hz": 10})
    r = marinesmc.simulate(sc)
    return np.r_[r.eta[-1], r.nu[-1]]


def test_rk4_converges_at_fourth_order():
    """Smooth nonlinear unforced 6-DOF motion: halving dt divides the error by ~16."""
    ref = _final_state(5120)
    errs = [np.max(np.abs(_final_state(f) - ref)) for f in (20, 40, 80)]
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert all(3.6 < o < 4.4 for o in orders), (errs, orders)


def test_zero_order_hold_exact_first_order_response():
    """Surge with linear damping only under a held staircase input matches the exact discrete
    solution u_{k+1} = a u_k + (1 - a) tau_k / d, a = exp(-d T / m), to RK4 accuracy."""
    params = {"X_uu": 0.0, "volume": 0.0135}  # neutrally buoyant: no heave, no Munk moment
    sc = scenario("bluerov2_heavy", vehicle={"model": "bluerov2_heavy", "params": params},
                  timing={"duration": 3.0, "plant_rate_hz": 2000, "control_rate_hz": 10},
                  controller={"kind": "open_loop", "channels": {"X": {"amplitude": 20.0, "frequency": 2.0}}})
    r = marinesmc.simulate(sc)
    m, d, T = 13.5 + 6.36, 13.7, 0.1
    a = math.exp(-d * T / m)
    u = [0.0]
    for k in range(len(r.t) - 1):
        tau_k = 20.0 * math.cos(2.0 * r.t[k])
        assert r.tau_applied[k, 0] == pytest.approx(tau_k, abs=1e-12)
        u.append(a * u[-1] + (1 - a) * tau_k / d)
    np.testing.assert_allclose(r.nu[:, 0], u, atol=1e-9)
    # a continuously applied input would differ by far more than that tolerance
    assert np.max(np.abs(np.diff(r.tau_applied[:, 0]))) > 0.5


@pytest.mark.parametrize("k", [0, 1, 6, 13])
def test_actuation_delay_shifts_a_step_by_k_samples(k):
    sc = scenario("bluerov2_heavy", timing={"duration": 2.0, "plant_rate_hz": 1000, "control_rate_hz": 50},
                  controller={"kind": "open_loop", "channels": {"Z": {"offset": 5.0, "t_on": 0.5}}},
                  actuators={"delay": k})
    r = marinesmc.simulate(sc)
    cmd, app = r.tau_cmd[:, 2], r.tau_applied[:, 2]
    step = int(np.argmax(cmd > 0))
    assert step == 25
    assert int(np.argmax(app > 0)) == step + k
    np.testing.assert_array_equal(app[k:], cmd[: len(cmd) - k])
    assert np.all(app[:k] == 0)


@pytest.mark.parametrize("k_eta,k_nu", [(0, 0), (3, 0), (0, 4), (6, 2)])
def test_measurement_delay_lines(k_eta, k_nu):
    sc = scenario("bluerov2_heavy", timing={"duration": 2.0, "plant_rate_hz": 1000, "control_rate_hz": 50},
                  controller={"kind": "open_loop", "channels": {"X": {"offset": 20.0, "t_on": 0.3}}},
                  sensors={"delay": {"eta": k_eta, "nu": k_nu}})
    r = marinesmc.simulate(sc)
    n = len(r.t)
    np.testing.assert_array_equal(r.eta_meas[k_eta:], r.eta[: n - k_eta])
    np.testing.assert_array_equal(r.nu_meas[k_nu:], r.nu[: n - k_nu])
    assert np.all(r.eta_meas[:k_eta] == r.eta[0])


def test_saturation_per_channel_and_logged_both_ways():
    sc = scenario("zhou2024_rov", reference={"kind": "constant", "value": {"x": 5.0, "psi": 1.0}},
                  controller={"kind": "pid", "kp": {"x": 400, "psi": 200}, "kd": {"x": 100, "psi": 50}},
                  actuators={"limit": {"X": 50.0, "N": 10.0}})
    r = marinesmc.simulate(sc)
    assert np.max(np.abs(r.tau_cmd[:, 0])) > 50
    assert np.max(np.abs(r.tau_applied[:, 0])) == pytest.approx(50.0)
    assert np.max(np.abs(r.tau_applied[:, 5])) <= 10.0 + 1e-12
    sat = np.clip(r.tau_cmd, [-50, -np.inf, -np.inf, -np.inf, -np.inf, -10], [50, np.inf, np.inf, np.inf, np.inf, 10])
    np.testing.assert_array_equal(r.tau_applied, sat)


def test_noise_is_seeded_and_has_the_stated_std():
    base = scenario("cybership2", timing={"duration": 50.0, "plant_rate_hz": 100, "control_rate_hz": 100},
                    sensors={"noise": {"eta": {"x": 0.01, "psi": 0.002}}})
    r1 = marinesmc.simulate(base)
    r2 = marinesmc.simulate(base)
    r3 = marinesmc.simulate(dict(base, seed=1))
    np.testing.assert_array_equal(r1.eta_meas, r2.eta_meas)
    assert not np.array_equal(r1.eta_meas, r3.eta_meas)
    noise = r1.eta_meas - r1.eta
    assert np.std(noise[:, 0]) == pytest.approx(0.01, rel=0.05)
    assert np.std(noise[:, 2]) == pytest.approx(0.002, rel=0.05)
    assert np.all(noise[:, 1] == 0)


def test_log_decimation_keeps_every_kth_sample():
    sc = scenario("cybership2", controller={"kind": "open_loop", "channels": {"X": {"amplitude": 3, "frequency": 1}}},
                  timing={"duration": 2.0, "plant_rate_hz": 100, "control_rate_hz": 100})
    full = marinesmc.simulate(sc)
    sc["timing"]["log_every"] = 7
    dec = marinesmc.simulate(sc)
    np.testing.assert_array_equal(dec.t, full.t[::7])
    np.testing.assert_array_equal(dec.eta, full.eta[::7])


def test_cost_is_linear_in_steps():
    """Logged arrays are preallocated: the row count is exactly steps/log_every + 1."""
    for d in (1.0, 4.0):
        r = marinesmc.simulate(scenario(timing={"duration": d, "plant_rate_hz": 1000, "control_rate_hz": 100}))
        assert len(r.t) == int(d * 100) + 1
        assert r.t[-1] == pytest.approx(d)


def test_unstable_gain_stops_with_time_and_state():
    sc = scenario("zhou2024_rov", reference={"kind": "constant", "value": {"x": 1.0}},
                  controller={"kind": "pid", "kp": {"x": -5000.0}},
                  timing={"duration": 60.0, "plant_rate_hz": 1000, "control_rate_hz": 100})
    with pytest.raises(NumericalError) as ei:
        marinesmc.simulate(sc)
    e = ei.value
    assert 0 < e.t < 60
    assert "diverged" in e.reason or "non-finite" in e.reason
    assert all(math.isfinite(v) for v in e.state.values())
    assert "t=" in str(e) and "eta.x=" in str(e)


def test_singular_attitude_stops_the_run():
    sc = scenario("zhou2024_rov", initial={"nu": [0, 0, 0, 0, 1.0, 0]}, vehicle={"model": "zhou2024_rov",
                  "params": {"zB": 0.0, "M_q": 0.0, "M_qq": 0.0}}, timing={"duration": 5.0})
    with pytest.raises(NumericalError, match="singularity"):
        marinesmc.simulate(sc)


def test_the_attitude_check_is_the_sign_test_of_cos_theta_for_every_pitch():
    """rigid6's attitude check passes pitch angles within +-1.5 rad without a cosine: it gives what the sign test
    of cos(theta) gives, near +-pi/2, across the +-1.5 rad edges and for wrapped angles alike."""
    from marinesmc.vehicles.rigid6 import attitude_ok

    rng = np.random.default_rng(5)
    edges = np.array([1.5, -1.5, np.nextafter(1.5, 0), np.nextafter(-1.5, 0), np.pi / 2, -np.pi / 2,
                      np.nextafter(np.pi / 2, 0), 3 * np.pi / 2, 0.0, 7.0, -7.0])
    th = np.concatenate([edges, rng.uniform(-8.0, 8.0, 4000), np.pi / 2 + rng.normal(0.0, 1e-5, 500)])
    pairs = np.stack([rng.permutation(th), th], axis=1)
    for a, b in np.concatenate([pairs, pairs[:, ::-1], np.stack([th, th], axis=1)]):
        x0, x1 = np.zeros(12), np.zeros(12)
        x0[4], x1[4] = a, b
        c0, c1 = math.cos(a), math.cos(b)
        assert attitude_ok(x0, x1) == (abs(c1) > 1e-6 and c0 * c1 > 0.0), (a, b)


def test_rate_limit_is_exact_and_per_channel():
    sc = scenario("bluerov2_heavy", timing={"duration": 1.0, "plant_rate_hz": 1000, "control_rate_hz": 50},
                  controller={"kind": "open_loop", "channels": {"X": {"offset": 10.0, "t_on": 0.2},
                                                                "Z": {"offset": -4.0, "t_on": 0.2}}},
                  actuators={"rate_limit": {"X": 20.0}})
    r = marinesmc.simulate(sc)
    # X ramps at exactly 20 N/s from t = 0.2 s (logged at the control instants, 1 ms plant steps)
    t = r.t
    expect = np.clip(20.0 * (t - 0.2), 0.0, 10.0)
    np.testing.assert_allclose(r.tau_applied[:, 0], expect, atol=1e-9)
    # an unlimited channel steps at once
    assert r.tau_applied[np.argmax(t >= 0.2), 2] == -4.0
    assert np.max(np.abs(np.diff(r.tau_applied[:, 0]))) <= 20.0 * 0.02 + 1e-9


def test_differenced_velocity_is_j_inverse_times_the_pose_difference():
    """sensors.velocity = differenced: nu_meas = J(eta_m)^-1 (eta_m,k - eta_m,k-1) / Tc from the
    delayed pose (angles wrapped), the first step takes the measured nu; bad combinations rejected."""
    from marinesmc.kinematics import J6

    base = {"sensors": {"velocity": "differenced", "delay": {"eta": 3}}, "timing.duration": 5.0, "output.every": 1}
    r = marinesmc.simulate("bluerov2-pid-circle", base)
    rate = r.provenance["scenario"]["timing"]["control_rate_hz"]
    assert len(r.t) == int(round(5.0 * rate)) + 1
    em, nm = r.eta_meas, r.nu_meas
    np.testing.assert_allclose(em[3:], r.eta[:-3], atol=1e-12)  # the pose is delayed by 3 samples
    for k in (5, 40, 120):
        de = em[k] - em[k - 1]
        de[3:] = (de[3:] + np.pi) % (2 * np.pi) - np.pi
        np.testing.assert_allclose(nm[k], np.linalg.solve(J6(em[k]), de * rate), rtol=1e-9, atol=1e-12)
    # it tracks the true (delayed) velocity to the order of one control step
    err = np.abs(nm[10:-1] - r.nu[6:-5])
    assert err[:, :3].max() < 0.02
    with pytest.raises(marinesmc.ScenarioError, match="sensors.velocity"):
        marinesmc.simulate("bluerov2-pid-circle", {**base, "sensors.noise.nu": {"u": 0.01}})
    with pytest.raises(marinesmc.ScenarioError, match="sensors.velocity"):
        marinesmc.load_scenario("bluerov2-pid-circle", {"sensors.velocity": "estimated"})


def test_sensor_dropout_holds_the_previous_sample():
    """sensors.dropout: a lost sample repeats the previous measurement (then goes through the delay
    line); the loss rate is the probability, seeded; probability 0 is the same run bit for bit."""
    base = {"timing.duration": 30.0, "output.every": 1, "sensors.delay.eta": 2,
            "sensors.noise.eta": {"x": 0.01, "y": 0.01}}
    plain = marinesmc.simulate("bluerov2-pid-circle", base)
    zero = marinesmc.simulate("bluerov2-pid-circle", {**base, "sensors.dropout": {"eta": 0.0, "nu": 0.0}})
    np.testing.assert_array_equal(plain.eta, zero.eta)
    r = marinesmc.simulate("bluerov2-pid-circle", {**base, "sensors.dropout": {"eta": 0.3}})
    em = r.eta_meas[:-1]
    held = np.all(em[1:] == em[:-1], axis=1)  # noisy samples repeat only when a sample was lost
    assert held.mean() == pytest.approx(0.3, abs=0.04)
    assert not np.any(np.all(r.nu_meas[1:-1] == r.nu_meas[:-2], axis=1))  # nu keeps arriving
    again = marinesmc.simulate("bluerov2-pid-circle", {**base, "sensors.dropout": {"eta": 0.3}})
    np.testing.assert_array_equal(r.eta, again.eta)  # seeded
    assert np.all(np.isfinite(r.eta)) and np.max(np.abs(r.error()[r.t > 10, :2])) < 0.2
    with pytest.raises(marinesmc.ScenarioError, match="sensors.dropout.eta"):
        marinesmc.load_scenario("bluerov2-pid-circle", {"sensors.dropout.eta": 1.0})


def test_runner_refuses_steps_outside_its_log():
    from marinesmc.sim.build import build
    from marinesmc.sim.runner import Runner

    b = build(marinesmc.load_scenario("cybership2-pid-station", {"timing.duration": 0.5}))
    r = Runner(b)
    with pytest.raises(ValueError, match="outside 0 .. 51"):
        r.step(5, 105)  # the compiled loop would write past its log's n_steps + 1 rows
    r.step(0, b.n_steps + 1)
    assert int(r.status[0]) == 0


def test_layout_key_never_merges_what_numba_types_separate():
    """loop_entry reuses a compiled entry by a cheap layout key: two arguments share a key only where numba
    gives them the same type (else a run could get an entry compiled for other types). Here the key is
    exactly as fine as numba's types; it may be finer (shapes do not enter either), which costs only a
    numba.typeof."""
    import numba

    from marinesmc.sim.loop import Timing
    from marinesmc.sim.runner import _layout_key

    ro = np.zeros(3)
    ro.flags.writeable = False
    c2 = np.zeros((3, 2))
    vals = [np.zeros(3), ro, np.zeros((3, 2), order="F"), c2, np.zeros(3, dtype=np.int64), c2[:, 0],
            np.zeros(3, dtype=np.float32), 1, 1.0, True, Timing(1, 0.1, 2, 1, 1e6), Timing(1, 0.1, 2, 1, 10**6)]
    for x in vals:
        for y in vals:
            assert (_layout_key(x) == _layout_key(y)) == (numba.typeof(x) == numba.typeof(y)), (x, y)
    assert _layout_key(np.float64(1.0)) is None  # not a plain float: numba decides
    assert _layout_key(2 ** 63) is None
    assert _layout_key(np.zeros((2, 3))) == _layout_key(np.zeros((4, 3)))  # the shape is not part of a type


def test_table_segment_is_searchsorted_right_minus_one():
    """The tables' segment lookup (reference and disturbance tables) equals numpy's searchsorted, ties,
    ends and points outside the table included."""
    from marinesmc.stages.reference import table_segment

    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 8, 33):
        tab = np.sort(np.round(rng.uniform(0.0, 5.0, n), 1))  # rounded: repeated times too
        for t in np.concatenate([tab, tab + 1e-12, tab - 1e-12, [-1.0, 0.0, 2.5, 5.0, 9.0]]):
            assert table_segment(tab, float(t)) == np.searchsorted(tab, t, side="right") - 1


_OBSTACLE = {"obstacles": [{"position": [5.0, 5.0], "radius": 0.5}]}
_STAGE_CASES = [  # scenario, overrides, faults, the stages the loop calls (indices into loop.STAGE_SIGS)
    ("rov6-pid-station", {}, None, set()),
    ("tugal2022-circle.smc-tde", {}, None, {3}),  # thruster chain, no lag
    ("tugal2022-circle.smc-tde", {"actuators.thrusters.lag": "t200"}, None, {3, 4}),
    ("rov6-pid-station", {"avoidance": _OBSTACLE}, None, {5}),
    ("tugal2022-circle.smc-tde", {}, [{"kind": "sensor_bias", "channels": "eta.x", "bias": 0.1, "start": 0.0}],
     {0, 3}),
    ("tugal2022-circle.smc-tde", {}, [{"kind": "command_loss", "start": 0.1}], {1, 3}),
    ("tugal2022-circle.smc-tde", {}, [{"kind": "delay_jitter", "signals": ["eta"], "max_delay": 0.1,
                                       "start": 0.0}], {3}),  # jitter is read in the loop itself
    ("tugal2022-circle.smc-tde", {}, [{"kind": "thruster_loss", "thruster": "T1", "start": 0.0}], {2, 3}),
    ("rov6-pid-station", {}, [{"kind": "thruster_loss", "channel": "X", "start": 0.0}], {2}),  # on a channel
]


@pytest.mark.parametrize("sid, over, faults, expect", _STAGE_CASES)
def test_stages_are_the_kernels_the_loop_calls(sid, over, faults, expect):
    """loop.stages gives a stage's kernel exactly where the loop calls that stage (its own checks of the
    fault rows, the thruster parameters and the potential field), and a no-op elsewhere; the warm-up's
    reading of the scenario's sections (warm.stages_of) names every stage kernel the run takes."""
    from marinesmc.sim import loop as L
    from marinesmc.sim import warm as _warm
    from marinesmc.sim.build import build
    from marinesmc.stages.thrusters import TP_LAG

    spec = marinesmc.load_scenario(sid, dict(over, **{"timing.duration": 1.0})).to_dict()
    if faults is not None:
        spec["faults"] = faults
    sc = marinesmc.load_scenario(spec)
    b = build(sc)
    got = L.stages(b.faults.fp, b.thruster_params, b.apf_params)
    f_sens, _, f_cmd, f_act = L.fault_flags(b.faults.fp)
    tp = b.thruster_params
    n_thr = int(tp[0]) if tp.shape[0] > 0 else 0
    calls = (f_sens, f_cmd, f_act, n_thr > 0, n_thr > 0 and tp[TP_LAG] != 0.0, b.apf_params.shape[0] > 0)
    assert {i for i, c in enumerate(calls) if c} == expect
    for i, ((kernel, noop), fn) in enumerate(zip(L.ALL_STAGES, got, strict=True)):
        assert fn is (kernel if i in expect else noop), i
    assert expect <= set(_warm.stages_of([sc]))


def test_stages_of_names_every_stage_of_the_built_in_runs():
    """Every stage kernel a built-in run takes is one the warm-up compiles (read off the sections)."""
    from marinesmc.scenario.ids import builtin_scenarios, builtin_studies, load_runs
    from marinesmc.scenario.load import fleet_scenarios
    from marinesmc.sim import loop as L
    from marinesmc.sim import warm as _warm
    from marinesmc.sim.build import build

    scs = [r for sid in builtin_studies(default_only=True) + builtin_scenarios() for r in load_runs(sid)]
    needed = set(_warm.stages_of(scs))
    used = set()
    for sc in scs:
        for vs in fleet_scenarios(sc):
            b = build(vs)
            for i, ((kernel, _), fn) in enumerate(zip(L.ALL_STAGES, L.stages(b.faults.fp, b.thruster_params,
                                                                            b.apf_params), strict=True)):
                if fn is kernel:
                    used.add(i)
    assert used <= needed
    assert {0, 2, 3, 4, 5} <= used  # not vacuous: every stage but command loss (tested above) is taken


def test_forked_compile_helper_succeeds(monkeypatch):
    """The helper a cold first run forks beside the loop's compile (vehicle kernels, control update, stages)
    exits 0: it turns any error into exit 1, which would only make cold runs slower, unseen."""
    import multiprocessing

    from marinesmc.sim import loop as L
    from marinesmc.sim import precompile
    from marinesmc.sim.build import build

    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork on this platform")
    monkeypatch.setattr(precompile, "_cached", lambda dispatcher: False)  # as with an empty cache
    b = build(marinesmc.load_scenario("tugal2022-circle.smc-tde", {"timing.duration": 1.0}))
    proc = precompile.start_beside_loop(b, L.stages(b.faults.fp, b.thruster_params, b.apf_params))
    assert proc is not None
    proc.join(300)
    assert proc.exitcode == 0


def test_a_run_in_chunks_equals_one_run_with_sinusoidal_disturbance():
    """The cosine terms' phases persist between loop calls: 1, 7 or 600 chunks (not multiples of the 256-step
    exact re-evaluation) give the same arrays bit for bit."""
    from marinesmc.sim.build import build
    from marinesmc.sim.runner import run_built

    sc = marinesmc.load_scenario("bluerov2-pid-circle", {"timing.duration": 6.0, "disturbance": {
        "channels": {"x": {"amplitude": 5.0, "frequency": 1.3}, "z": {"amplitude": 2.0, "frequency": 0.7}}}})
    one = run_built(build(sc), chunks=1)
    for chunks in (7, 600):
        other = run_built(build(sc), chunks=chunks)
        for name in ("eta", "nu", "tau_applied", "disturbance"):
            np.testing.assert_array_equal(getattr(other, name), getattr(one, name), err_msg=f"{name}, {chunks} chunks")
