"""The Gymnasium environments: API conformance, the offline run reproduced with a zero residual, seeding,
the vector environment against single ones, the reward formula, episode ends and bad input."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import marinesmc
from marinesmc.errors import ScenarioError
from marinesmc.scenario.ids import load_runs

gymnasium = pytest.importorskip("gymnasium")
mg = pytest.importorskip("marinesmc.bridges.gym")

SHORT = {"timing.duration": 2.0}
NOISY = {**SHORT, "sensors.noise.eta": {"x": 0.01}, "sensors.noise.nu": {"u": 0.005},
         "sensors.delay": {"eta": 1, "nu": 1}}  # with a delay the Plant measures as the loop does (Plant.latency)


@pytest.fixture(scope="module")
def rov():
    return marinesmc.load_scenario("bluerov2-pid-circle", SHORT)


@pytest.fixture(scope="module")
def tugal():
    """Thrusters, waves, a 6-sample pose delay, SMC-TDE."""
    return next(s for s in load_runs("tugal2022-circle", SHORT) if s.name.endswith(".smc-tde"))


@pytest.fixture(scope="module")
def noisy():
    return marinesmc.load_scenario("bluerov2-pid-circle", NOISY)


def _wrap(e, ang):
    e = np.array(e, dtype=float)
    e[ang] = np.remainder(e[ang] + math.pi, 2 * math.pi) - math.pi
    return e


def _episode(env, seed=None, actions=None):
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, info)]
    k = 0
    while True:
        a = np.zeros(env.action_space.shape) if actions is None else actions[k]
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, info))
        k += 1
        if term or trunc:
            return out, term, trunc


@pytest.mark.slow
@pytest.mark.parametrize("which", ["rov", "tugal"])
def test_check_env_passes(which, request):
    from gymnasium.utils.env_checker import check_env

    env = mg.TrackingEnv(request.getfixturevalue(which))
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")  # an unbounded observation is meant
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("which", ["rov", "tugal"])
def test_zero_residual_reproduces_the_offline_run(which, request):
    sc = request.getfixturevalue(which)
    res = marinesmc.simulate(sc)
    env = mg.TrackingEnv(sc)
    steps, term, trunc = _episode(env)
    assert trunc and not term and len(steps) == env.plant.n_steps + 1
    eta = np.array([info["eta"] for _, _, info in steps])
    assert eta.shape == res.eta.shape
    np.testing.assert_allclose(eta, res.eta, rtol=0, atol=1e-12)
    # the observation is what the controller had: the measurement the loop logged
    n = len(env.dof)
    ang = np.asarray(res.angles, dtype=bool)
    for k in (0, 1, 17, len(res.t) - 2):
        obs, _, info = steps[k]
        np.testing.assert_allclose(info["eta_meas"], res.eta_meas[k], atol=1e-12)
        np.testing.assert_allclose(obs[n:2 * n], res.nu_meas[k].astype(np.float32), rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(obs[:n], _wrap(res.eta_ref[k] - res.eta_meas[k], ang), rtol=1e-5, atol=1e-6)
        np.testing.assert_array_equal(info["tau_base"], res.tau_cmd[k].clip(env.plant._built.u_lo,
                                                                             env.plant._built.u_hi))


def test_thruster_default_scale_is_the_thrusters_full_wrench(tugal, rov):
    env = mg.TrackingEnv(tugal)
    assert env.residual_scale[0] == pytest.approx(4 * 40 / math.sqrt(2))  # four 45-degree thrusters in surge
    assert env.residual_scale[2] == pytest.approx(160.0)  # four vertical thrusters
    np.testing.assert_array_equal(mg.TrackingEnv(rov).residual_scale, [113, 113, 160, 35, 19, 30])


def test_reset_seed_is_reproducible_and_sets_the_scenario_seed(noisy):
    rng = np.random.default_rng(0)
    acts = rng.uniform(-0.3, 0.3, size=(80, 6))
    a, b = mg.TrackingEnv(noisy), mg.TrackingEnv(noisy)
    ea, _, _ = _episode(a, seed=7, actions=acts)
    eb, _, _ = _episode(b, seed=7, actions=acts)
    for (oa, ra, ia), (ob, rb, ib) in zip(ea, eb, strict=True):
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb
        np.testing.assert_array_equal(ia["eta"], ib["eta"])
    again, _, _ = _episode(a, seed=7, actions=acts)
    np.testing.assert_array_equal(np.array([o for o, _, _ in again]), np.array([o for o, _, _ in ea]))
    # reset(seed=s) is the scenario with seed s: its offline run, with a zero action
    steps, _, _ = _episode(a, seed=3)
    res = marinesmc.simulate(marinesmc.load_scenario(noisy, {"seed": 3}))
    np.testing.assert_allclose(np.array([i["eta"] for _, _, i in steps]), res.eta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array([i["eta_meas"] for _, _, i in steps])[:-1], res.eta_meas[:-1], atol=1e-12)
    assert steps[0][2]["scenario_seed"] == 3
    # reset() after a seeded reset draws the next scenario seed reproducibly
    a.reset(seed=11)
    s1 = a.reset()[1]["scenario_seed"]
    a.reset(seed=11)
    assert a.reset()[1]["scenario_seed"] == s1 != 11


def test_first_unseeded_reset_runs_the_scenarios_own_seed(noisy):
    env = mg.TrackingEnv(marinesmc.load_scenario(noisy, {"seed": 42}))
    assert env.reset()[1]["scenario_seed"] == 42


def test_a_seed_change_changes_a_noisy_scenarios_observations(noisy, rov):
    env = mg.TrackingEnv(noisy)
    o1, _ = env.reset(seed=1)
    o2, _ = env.reset(seed=2)
    assert not np.array_equal(o1, o2)
    assert set(env._plants) >= {1, 2}  # one plant per seed, kept
    n1 = env.step(np.zeros(6))[0]
    o1b, _ = env.reset(seed=1)
    np.testing.assert_array_equal(o1, o1b)
    assert not np.array_equal(n1, env.step(np.zeros(6))[0])
    # without noise the seed does not matter
    quiet = mg.TrackingEnv(rov)
    np.testing.assert_array_equal(quiet.reset(seed=1)[0], quiet.reset(seed=2)[0])


@pytest.mark.slow
def test_observation_layout_and_disturbance_estimate(rov):
    sc = marinesmc.load_scenario(rov, {"observer": {"kind": "ndob", "L": 2.0}})
    env = mg.TrackingEnv(sc, dtype=np.float64)
    n = len(env.dof)
    assert env.observation_space.shape == (3 * n,) and env.observation_space.dtype == np.float64
    assert env.obs_names[:2] == ("e.x", "e.y") and env.obs_names[n] == "nu.u" and env.obs_names[2 * n] == "dhat.u"
    env.reset(seed=0)
    ang = np.asarray(env.plant._built.nominal.info.angles, dtype=bool)
    for _ in range(20):
        obs, _, _, _, info = env.step(np.full(6, 0.2))
    np.testing.assert_array_equal(obs[:n], _wrap(info["eta_ref"] - info["eta_meas"], ang))
    np.testing.assert_array_equal(obs[n:2 * n], info["nu_meas"])
    np.testing.assert_array_equal(obs[2 * n:], env.controller.disturbance_estimate)
    assert np.any(obs[2 * n:] != 0.0)  # the observer sees the residual as a disturbance
    # without an observer, or without a base controller, d_hat is zero
    assert not np.any(mg.TrackingEnv(rov).reset()[0][2 * n:])
    assert not np.any(mg.TrackingEnv(sc, base="none").reset()[0][2 * n:])


def test_reward_is_the_documented_formula(rov):
    w = {"x": 2.0, "y": 1.0, "z": 0.5, "psi": 3.0}
    env = mg.TrackingEnv(rov, weights=w, action_weight=0.05)
    np.testing.assert_array_equal(env.weights, [2.0, 1.0, 0.5, 0.0, 0.0, 3.0])
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.zeros(6))
    a = np.array([0.5, -0.2, 0.1, 0.0, 0.3, 1.7])  # 1.7 is clipped to 1
    _, r, term, trunc, info = env.step(a)
    ang = np.asarray(env.plant._built.nominal.info.angles, dtype=bool)
    e = _wrap(info["eta_ref"] - info["eta"], ang)
    ac = np.clip(a, -1, 1)
    expect = -(2.0 * e[0] ** 2 + 1.0 * e[1] ** 2 + 0.5 * e[2] ** 2 + 3.0 * e[5] ** 2) - 0.05 * float(ac @ ac)
    assert r == pytest.approx(expect, rel=1e-12, abs=1e-15)
    np.testing.assert_array_equal(info["residual"], ac * env.residual_scale)
    # default weights: the scenario's metric channels
    np.testing.assert_array_equal(mg.TrackingEnv(rov).weights, [1, 1, 1, 0, 0, 1])


def test_residual_adds_to_the_base_command_and_without_base_is_the_input(rov):
    env = mg.TrackingEnv(rov, residual_scale={"X": 10.0, "N": 1.0})
    _, info0 = env.reset()
    a = np.array([0.5, 0.5, 0, 0, 0, -1.0])
    _, _, _, _, info = env.step(a)
    scale = np.array([10.0, 113, 160, 35, 19, 1.0])
    np.testing.assert_array_equal(info["tau"], info0["tau_base"] + a * scale)
    bare = mg.TrackingEnv(rov, base="none")
    bare.reset()
    _, _, _, _, info = bare.step(a)
    np.testing.assert_array_equal(info["tau"], a * bare.residual_scale)
    np.testing.assert_array_equal(info["tau_base"], np.zeros(6))
    np.testing.assert_array_equal(bare.plant.result().tau_cmd[0], a * bare.residual_scale)


def test_vector_env_equals_single_envs_with_next_step_autoreset(noisy):
    N = 3
    venv = mg.TrackingVectorEnv(noisy, num_envs=N)
    assert venv.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    assert venv.observation_space.shape == (N, 18) and venv.action_space.shape == (N, 6)
    singles = [mg.TrackingEnv(noisy) for _ in range(N)]
    vo, vinfo = venv.reset(seed=10)
    for i, e in enumerate(singles):
        o, info = e.reset(seed=10 + i)
        np.testing.assert_array_equal(vo[i], o)
        assert vinfo["scenario_seed"][i] == 10 + i
    rng = np.random.default_rng(1)
    ended = [False] * N
    infos: list = [None] * N
    steps = singles[0].max_steps + 5  # past the end: one autoreset each
    for _ in range(steps):
        acts = rng.uniform(-1, 1, size=(N, 6)).astype(np.float32)
        vo, vr, vterm, vtrunc, vinfo = venv.step(acts)
        for i, e in enumerate(singles):
            if ended[i]:
                o, info = e.reset()
                r, term, trunc = 0.0, False, False
            else:
                o, r, term, trunc, info = e.step(acts[i])
            ended[i] = term or trunc
            np.testing.assert_array_equal(vo[i], o)
            assert vr[i] == r and vterm[i] == term and vtrunc[i] == trunc
            infos[i] = info
        # infos batched as Gymnasium's own VectorEnv._add_info does it
        expect: dict = {}
        for i, info in enumerate(infos):
            expect = venv._add_info(expect, info, i)
        assert expect.keys() == vinfo.keys()
        for k, v in expect.items():
            assert v.dtype == vinfo[k].dtype and np.array_equal(v, vinfo[k]), k
    assert vr.dtype == np.float64 and vterm.dtype == np.bool_


def test_vector_env_same_step_autoreset_and_a_list_of_scenarios(rov, tugal):
    venv = mg.TrackingVectorEnv([rov, tugal], autoreset_mode="SameStep", max_episode_steps=3)
    assert venv.num_envs == 2
    venv.reset(seed=0)
    z = np.zeros((2, 6))
    for _ in range(2):
        venv.step(z)
    obs, _, _, trunc, info = venv.step(z)
    assert trunc.all() and info["_final_obs"].all()
    first = mg.TrackingEnv(rov).reset()[0]
    np.testing.assert_array_equal(obs[0], first)  # reset at once: the next episode's first observation
    assert info["final_obs"][0].shape == (18,)
    with pytest.raises(ScenarioError, match="num_envs"):
        mg.TrackingVectorEnv([rov, tugal], num_envs=3)
    with pytest.raises(ScenarioError, match="other spaces"):
        mg.TrackingVectorEnv([rov, marinesmc.load_scenario("cybership2-pid-circle", SHORT)], residual_scale=1.0)


def test_registered_id_and_make_vec(rov):
    env = gymnasium.make(mg.ENV_ID, scenario=rov)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (18,)
    env2 = gymnasium.make("marinesmc.bridges.gym:marinesmc/Tracking-v0", scenario=rov, max_episode_steps=4)
    env2.reset()
    for _ in range(3):
        assert not env2.step(np.zeros(6, dtype=np.float32))[3]
    assert env2.step(np.zeros(6, dtype=np.float32))[3]
    venv = gymnasium.make_vec(mg.ENV_ID, num_envs=2, scenario=rov)
    assert isinstance(venv.unwrapped, mg.TrackingVectorEnv) and venv.reset(seed=0)[0].shape == (2, 18)


def _registered_ids():
    """Every id gymnasium's registry holds in the marinesmc namespace (importing the module registers them)."""
    return sorted(k for k, spec in gymnasium.registry.items() if spec.namespace == "marinesmc")


def test_the_namespace_holds_the_tracking_id():
    assert mg.ENV_ID in _registered_ids()


@pytest.mark.slow
@pytest.mark.parametrize("env_id", _registered_ids())
def test_every_registered_id_builds_without_arguments_and_passes_check_env(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(env_id)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")  # an unbounded observation is meant
        check_env(env.unwrapped, skip_render_check=True)
    if env_id == mg.ENV_ID:
        assert env.unwrapped.scenario.name == mg.DEFAULT_SCENARIO
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs) and info["scenario_seed"] == 0
    env.close()


@pytest.mark.slow
def test_the_default_scenario_has_a_thruster_chain_and_make_vec_builds_without_arguments():
    env = mg.TrackingEnv()
    assert env.scenario.name == "bluerov2-6t-pid-circle" and env.plant.built.thruster_params.shape[0] > 0
    assert env.inputs == ("X", "Y", "Z", "K", "M", "N")
    # the thrusters' wrench at full thrust, and 0 on the passive roll and pitch
    assert env.residual_scale[3] == 0.0 and env.residual_scale[4] == 0.0 and env.residual_scale[0] > 100.0
    venv = gymnasium.make_vec(mg.ENV_ID, num_envs=2)
    assert isinstance(venv.unwrapped, mg.TrackingVectorEnv) and venv.reset(seed=0)[0].shape == (2, 18)
    assert venv.unwrapped.envs[0].scenario.name == mg.DEFAULT_SCENARIO


def test_error_bound_and_numerical_failure_terminate(rov):
    env = mg.TrackingEnv(rov, max_error=0.02, residual_scale={"X": 113.0})
    env.reset()
    for _ in range(100):
        _, r, term, trunc, info = env.step(np.array([1.0, 0, 0, 0, 0, 0]))
        if term or trunc:
            break
    assert term and not trunc
    ang = np.asarray(env.plant._built.nominal.info.angles, dtype=bool)
    e = _wrap(info["eta_ref"] - info["eta"], ang)
    assert np.max(np.abs(e[~ang])) > 0.02
    cost = float(env.weights @ (e * e)) + 0.01
    assert r == pytest.approx(-cost - (env.max_steps - env._k + 1) * env.step_cost_bound)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(6))
    sc = marinesmc.load_scenario(rov, {"timing.max_abs_state": 2.0, "actuators.limit.X": 5000.0})
    bad = mg.TrackingEnv(sc, base="none", max_error=None, failure_penalty=123.0)
    obs0, _ = bad.reset()
    obs, r, term, trunc, info = bad.step(np.array([1.0, 0, 0, 0, 0, 0]))
    assert term and not trunc and r == -123.0 and "numerical failure" in info["failure"]
    np.testing.assert_array_equal(obs, obs0)  # the last good observation
    assert bad.observation_space.contains(obs)
    bad.reset()  # a fresh start after a failure


def test_bad_input_is_refused(rov):
    env = mg.TrackingEnv(rov)
    env.reset()
    with pytest.raises(ValueError, match="6 values"):
        env.step(np.zeros(5))
    with pytest.raises(ValueError, match="6 values"):
        env.step(np.zeros((2, 6)))
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.array([0, 0, np.nan, 0, 0, 0]))
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.array([0, 0, np.inf, 0, 0, 0]))
    venv = mg.TrackingVectorEnv(rov, num_envs=2)
    venv.reset()
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros(6))
    with pytest.raises(ScenarioError, match="scenario"):
        mg.TrackingEnv("no-such-scenario")
    with pytest.raises(ScenarioError, match="residual_scale.*X, Y, N"):
        mg.TrackingEnv(marinesmc.load_scenario("cybership2-pid-circle", SHORT))  # no limits, no thrusters
    with pytest.raises(ScenarioError, match="residual_scale.Q"):
        mg.TrackingEnv(rov, residual_scale={"Q": 1.0})
    with pytest.raises(ScenarioError, match="residual_scale"):
        mg.TrackingEnv(rov, residual_scale=[1.0, -2.0, 1, 1, 1, 1])
    with pytest.raises(ScenarioError, match="residual_scale"):
        mg.TrackingEnv(rov, residual_scale=[1.0, 2.0])
    with pytest.raises(ScenarioError, match="base"):
        mg.TrackingEnv(rov, base="lqr")
    with pytest.raises(ScenarioError, match="weights.q"):
        mg.TrackingEnv(rov, weights={"q": 1.0})
    with pytest.raises(ScenarioError, match="max_error"):
        mg.TrackingEnv(rov, max_error=-1.0)
    with pytest.raises(ScenarioError, match="autoreset_mode"):
        mg.TrackingVectorEnv(rov, autoreset_mode="sometimes")


def _assert_same(a, b, where=""):
    """Equal bit for bit: arrays (dtype included, NaN equal to NaN), dicts key by key, anything else by ==."""
    if isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), where
        for j, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same(x, y, f"{where}[{j}]")
    elif isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), (where, sorted(a), sorted(b))
        for k in a:
            _assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, where
        if a.dtype == object:
            for i, (x, y) in enumerate(zip(a, b, strict=True)):
                _assert_same(x, y, f"{where}[{i}]")
        else:
            assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), where
    else:
        assert a == b, where


def _run_pair(scenario, n, steps, mode, seed, **kw):
    """The same actions through a batched and a sequential vector environment: every output compared."""
    fast = mg.TrackingVectorEnv(scenario, num_envs=n, autoreset_mode=mode, **kw)
    slow = mg.TrackingVectorEnv(scenario, num_envs=n, autoreset_mode=mode, batched=False, **kw)
    assert fast.batched and not slow.batched
    _assert_same(fast.reset(seed=seed), slow.reset(seed=seed), "reset")
    rng = np.random.default_rng(seed)
    ends = 0
    for k in range(steps):
        acts = rng.uniform(-1.5, 1.5, size=(n, len(fast.envs[0].inputs))).astype(np.float32)
        got, want = fast.step(acts), slow.step(acts)
        for j, (x, y) in enumerate(zip(got, want, strict=True)):
            _assert_same(x, y, f"step {k} output {j}")
        ends += int(np.sum(got[2] | got[3]))
    return fast, ends


@pytest.mark.slow
def test_batched_vector_env_equals_the_sequential_one_with_thrusters_terminations_and_same_step_resets():
    # the default scenario (6 thrusters, allocation, PWM); a tight error bound ends episodes early, at different steps
    sc = marinesmc.load_scenario(mg.DEFAULT_SCENARIO, {"timing.duration": 1.0, "sensors.noise.eta": {"x": 0.002}})
    fast, ends = _run_pair(sc, 5, 70, "SameStep", 3, max_error=0.05)
    assert ends >= 5  # terminations and truncations happened, each reset at once
    _, ends = _run_pair(sc, 3, 40, "NextStep", 11, max_error=None, max_episode_steps=12)
    assert ends >= 6


def test_batched_vector_env_reports_numerical_failures_and_unbounded_commands_as_the_single_env_does(rov):
    sc = marinesmc.load_scenario(rov, {"timing.max_abs_state": 2.0, "actuators.limit.X": 5000.0})
    _, ends = _run_pair(sc, 3, 8, "NextStep", 0, base="none", max_error=None, failure_penalty=123.0)
    assert ends >= 3
    # a base controller whose command is not finite: the plant steps, the episode ends with the reason
    huge = marinesmc.load_scenario(rov, {"timing.max_abs_state": 1e308, "actuators.limit.X": 1e308})
    fast = mg.TrackingVectorEnv(huge, num_envs=2, base="none", max_error=None, residual_scale={"X": 1e308})
    fast.reset(seed=0)
    for _ in range(3):
        _, r, term, _, info = fast.step(np.ones((2, 6)))
        if term.any():
            break
    assert term.all() and all("numerical failure" in f or "not finite" in f for f in info["failure"])


def test_batched_is_refused_with_the_reason_where_copies_differ(rov, tugal):
    with pytest.raises(ScenarioError, match="batched.*copy 1"):
        mg.TrackingVectorEnv([rov, tugal], batched=True)
    mixed = mg.TrackingVectorEnv([rov, tugal])
    assert not mixed.batched  # stepped one after the other instead
    with pytest.raises(ScenarioError, match="batched"):
        mg.TrackingVectorEnv(rov, num_envs=2, batched="yes")


def test_the_sb3_adapter_follows_stable_baselines3s_vecenv_api_and_trains_ppo(rov):
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    sb3_check_env(mg.TrackingEnv(rov), warn=False)
    venv = mg.sb3_vec_env(rov, 4, max_episode_steps=5)
    assert venv.venv.batched and venv.num_envs == 4
    venv.seed(7)
    obs = venv.reset()
    assert obs.shape == (4, 18) and [d["scenario_seed"] for d in venv.reset_infos] == [7, 8, 9, 10]
    single = mg.TrackingEnv(rov, max_episode_steps=5)
    o1, _ = single.reset(seed=8)
    np.testing.assert_array_equal(obs[1], o1)
    z = np.zeros((4, 6), dtype=np.float32)
    for _ in range(5):
        obs, rew, done, infos = venv.step(z)
        o1, r1, term1, trunc1, info1 = single.step(z[1])
        assert rew.dtype == np.float32 and rew[1] == np.float32(r1)
    assert done.all() and all(d["TimeLimit.truncated"] for d in infos)
    np.testing.assert_array_equal(infos[1]["terminal_observation"], o1)  # the episode's last observation
    assert infos[1]["t"] == info1["t"] and venv.reset_infos[1]["t"] == 0.0  # reset at once
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=64)
    act, _ = model.predict(obs, deterministic=True)
    assert act.shape == (4, 6)


@pytest.mark.slow
@pytest.mark.parametrize("run", ["tugal2022-circle.smc-tde", "faults-bluerov2.pid-dvl-freeze",
                                 "faults-bluerov2.smc-tde-thruster-loss", "otter-ilos-pid",
                                 "tan2025-memory.window-1s"])
def test_batched_equals_sequential_with_delays_waves_faults_guidance_and_fractional_memory(run):
    """Pose delay and waves (Tugal), a frozen DVL and a lost thruster, path-following guidance, fractional sums."""
    over = {"timing.duration": 1.5}
    if run.startswith("faults-"):  # the faults within the short run
        over["faults.0.start"] = 0.3
    sc = marinesmc.load_scenario(run, over)
    _run_pair(sc, 3, 30, "SameStep", 5, max_error=None, residual_scale=1.0, max_episode_steps=17)
