"""Zhou & Mu 2024: reaching laws, fixed-time observer, the three cases and their claims.

Defaults are the spec's recommended readings except two documented deviations
(src/marinesmc/studies/papers/zhou2024.py): A-5 CSMC switching gain 0.25 k and A-11 s0 floor 0.01.
"""

import math

import numpy as np
import pytest

import marinesmc
from marinesmc.analysis.metrics import compute_metrics
from marinesmc.controllers.smc import LAW_EXPONENTIAL, LAW_FAST, reaching
from tests.helpers import scenario


def _band(law, k, alpha, beta, mu, eps, T, s0=1.0, starts=400, seed=0):
    """Width of the band the discrete law s+ = s - T rho(s) (sign part only) enters on reaching s = 0.

    From many approach points the state is iterated until it first changes sign; the extremes of
    the 20 values that follow, over all starts, span the quasi-sliding band [-Delta/2, Delta/2].
    """
    f0 = 1.0 / (alpha + beta) if law == LAW_FAST else 1.0
    step = k * T * f0
    rng = np.random.default_rng(seed)
    lo, hi = np.inf, -np.inf
    for s in rng.uniform(2 * step, 200 * step, starts):
        prev = s
        while s * prev > 0:
            prev, s = s, s - T * reaching(law, False, s, s0, k, alpha, beta, mu, eps, 0.0)
        for _ in range(20):
            lo, hi = min(lo, s), max(hi, s)
            s = s - T * reaching(law, False, s, s0, k, alpha, beta, mu, eps, 0.0)
    return hi - lo


@pytest.mark.parametrize("k,alpha,beta,mu", [(1.0, 0.5, 1.5, 1.0), (2.0, 0.04, 4e5, 1e-3), (4.0, 0.01, 4e5, 1e-3)])
def test_fast_law_chatter_amplitude_eq36(k, alpha, beta, mu):
    T = 1e-3
    width = _band(LAW_FAST, k, alpha, beta, mu, 0.0, T)
    assert width == pytest.approx(2 * k * T / (alpha + beta), rel=0.05)


@pytest.mark.parametrize("k,eps", [(2.0, 1.0), (1.0, 5.0)])
def test_exponential_law_chatter_amplitude_eq28(k, eps):
    T = 1e-3
    assert _band(LAW_EXPONENTIAL, k, 0, 0, 0, eps, T) == pytest.approx(2 * k * T, rel=0.05)


@pytest.mark.parametrize("s0,k,alpha,beta,mu", [(1.0, 1.0, 0.5, 2.0, 0.5), (-0.3, 2.0, 0.04, 4.0, 0.1)])
def test_sign_term_reaching_time_closed_form(s0, k, alpha, beta, mu):
    """t_c = |s0| [alpha + beta mu ln(1 + 1/mu)] / k (spec 3.1 ii)."""
    T = 1e-5
    s, t = s0, 0.0
    while s * s0 > 0:
        s -= T * reaching(LAW_FAST, False, s, s0, k, alpha, beta, mu, 0.0, 0.0)
        t += T
    tc = abs(s0) * (alpha + beta * mu * math.log(1 + 1 / mu)) / k
    assert t == pytest.approx(tc, rel=2e-3)


def _metrics(res):
    return {(r["metric"], r["channel"]): r for r in compute_metrics(res)}


@pytest.fixture(scope="module")
def cases():
    out = {}
    for c in (1, 2, 3):
        for sc in marinesmc.load_study(f"zhou2024-case{c}"):
            out[(c, sc.variant)] = marinesmc.simulate(sc)
    return out


@pytest.mark.slow
def test_case1_nominal_loop_cannot_overshoot(cases):
    """A-1: with plant = model both controllers step without overshoot (Table 2 is not reproducible)."""
    for v in ("fsmc-fdo", "csmc"):
        m = _metrics(cases[(1, v)])
        for d in ("x", "y", "z", "phi", "theta", "psi"):
            assert m[("overshoot", d)]["value"] < 0.05
            assert m[("overshoot", d)]["paper_value"] > 2.0  # the published Table 2 figure is carried


def test_case2_fsmc_fdo_beats_csmc_during_disturbance(cases):
    f, c = cases[(2, "fsmc-fdo")], cases[(2, "csmc")]
    w = (f.t >= 30) & (f.t <= 70)
    rf = np.sqrt(np.mean(f.error()[w] ** 2, axis=0))
    rc = np.sqrt(np.mean(c.error()[w] ** 2, axis=0))
    assert np.all(rf < rc), (rf, rc)


@pytest.mark.parametrize("case", [1, 2, 3])
def test_fsmc_fdo_chatters_less_than_csmc(cases, case):
    f, c = _metrics(cases[(case, "fsmc-fdo")]), _metrics(cases[(case, "csmc")])
    chans = ("X", "Y", "Z", "K", "M", "N")
    assert sum(f[("chattering", ch)]["value"] for ch in chans) < sum(c[("chattering", ch)]["value"] for ch in chans)


def test_case3_xy_rmse_and_paper_values(cases):
    f, c = _metrics(cases[(3, "fsmc-fdo")]), _metrics(cases[(3, "csmc")])
    for d in ("x", "y"):
        assert f[("rmse", d)]["value"] < c[("rmse", d)]["value"]
    # our FSMC-FDO column is within a factor 2.5 of Table 3 (x 0.0022, y 0.0040 m)
    assert f[("rmse", "x")]["paper_value"] == 0.0022
    assert 0.4 < f[("rmse", "x")]["value"] / 0.0022 < 2.5
    assert 0.4 < f[("rmse", "y")]["value"] / 0.0040 < 2.5
    # the y-MAE cells are swapped by default (spec section 5)
    assert f[("mae", "y")]["paper_value"] == 0.0032 and c[("mae", "y")]["paper_value"] == 0.0094


def _lag(t, a, b, max_lag=0.5):
    a, b = a - a.mean(), b - b.mean()
    L = int(round(max_lag / (t[1] - t[0])))
    corr = [np.dot(a[L:-L], b[L + k:len(b) - L + k]) for k in range(-L, L + 1)]
    return (int(np.argmax(corr)) - L) * (t[1] - t[0])


def test_case3_fdo_lags_less_than_100ms(cases):
    r = cases[(3, "fsmc-fdo")]
    for i in range(3):
        lag = _lag(r.t, r.disturbance[:, i], r.disturbance_estimate[:, i])
        assert 0.0 <= lag < 0.1, (i, lag)


def test_fdo_discrete_limit_cycle_matches_analysis(cases):
    """With w = 0 (case 3 rotation) explicit Euler at T = 1 ms gives a 2-cycle |E| = (T Z3/2)^(1/(1-delta)),
    so |w_hat| = Z1|E| + Z2 + Z3|E|^delta + Z4|E|^zeta (about 5.66 N*m)."""
    r = cases[(3, "fsmc-fdo")]
    E = (1e-3 * 10 / 2) ** (1 / 0.9)
    for i, (z1, z4) in zip((3, 4, 5), ((4, 2), (3, 1), (5, 2)), strict=True):
        pred = z1 * E + 0.1 + 10 * E ** 0.1 + z4 * E ** 2
        amp = np.abs(r.disturbance_estimate[2000:, i])
        assert amp.max() == pytest.approx(pred, rel=0.01) and amp.min() == pytest.approx(pred, rel=0.01)


def test_fdo_tracks_a_known_slow_disturbance():
    sc = marinesmc.load_study("zhou2024-case1", {
        "reference.value": {}, "disturbance.channels.x.offset": 10.0, "disturbance.channels.x.amplitude": 20.0,
        "disturbance.channels.x.frequency": 0.5, "timing.duration": 20.0})[0]
    r = marinesmc.simulate(sc)
    err = r.disturbance_estimate[:, 0] - r.disturbance[:, 0]
    avg = np.convolve(err, np.ones(100) / 100, mode="valid")  # 0.1 s moving average removes the limit cycle
    after = r.t[99:] >= 0.5
    assert np.max(np.abs(avg[after])) < 1.5  # N, against a 10-30 N disturbance
    assert np.max(np.abs(err[r.t >= 0.5])) < 9.0  # limit cycle (5.7 N) + lag
    assert np.max(np.abs(r.error()[r.t >= 5, 0])) < 1e-3


def test_fdo_without_g_converges_to_w_minus_g():
    """A-6: the literal printed observer (no G) estimates w - G: at a pitch offset, w_hat_theta -> -G_theta."""
    sc = marinesmc.load_study("zhou2024-case1", {"preset.fdo_include_g": False})[0]
    r = marinesmc.simulate(sc)
    th = r.eta[-1, 4]
    G_th = 0.05 * 23.5 * 9.81 * math.sin(th)
    assert r.disturbance_estimate[-2000:, 4].mean() == pytest.approx(-G_th, rel=0.02)


def test_options_change_the_run_and_are_recorded():
    deg = marinesmc.load_study("zhou2024-case2")[0]
    rad = marinesmc.load_study("zhou2024-case2", {"preset.phase_units": "rad"})[0]
    assert deg.disturbance.channels["x"].phase == pytest.approx(-2 * math.pi / 3)
    assert rad.disturbance.channels["x"].phase == -120.0
    common = marinesmc.load_study("zhou2024-case2", {"preset.amplitude_reading": "common"})[0]
    assert common.disturbance.channels["x"].terms[0].amplitude == 60.0
    assert deg.options["ambiguities"]["A-9"] == {"phase_units": "deg", "amplitude_reading": "sum"}
    r = marinesmc.simulate(deg, {"timing.duration": 1.0})
    assert r.provenance["options"]["ambiguities"]["A-3"] == {"bg_m": 0.05}
    z = marinesmc.load_study("zhou2024-case3", {"preset.case3_z_offset": 10.0})[0]
    assert z.reference.channels["z"].offset == 10.0


def test_literal_pitch_stops_at_the_singularity():
    sc = marinesmc.load_study("zhou2024-case2", {"preset.literal_pitch": True, "preset.controller": "fsmc-fdo"})[0]
    with pytest.raises(marinesmc.NumericalError, match="singularity") as ei:
        marinesmc.simulate(sc)
    assert 8.0 < ei.value.t < 9.2  # theta_d = 2 sin(0.1 t) passes pi/2 at t = 9.03 s


def test_bad_preset_option():
    with pytest.raises(marinesmc.ScenarioError, match="preset.phase_units"):
        marinesmc.load_study("zhou2024-case2", {"preset.phase_units": "grad"})
    with pytest.raises(marinesmc.ScenarioError, match="preset.bogus"):
        marinesmc.load_study("zhou2024-case2", {"preset.bogus": 1})


def test_fsmc_fdo_runs_on_bluerov2():
    """The controller and observer are general: FSMC-FDO on the BlueROV2 rigid body under a surge disturbance."""
    sc = scenario("bluerov2_heavy", timing={"duration": 40.0, "plant_rate_hz": 1000, "control_rate_hz": 1000},
                  reference={"kind": "circle", "radius": 1.0, "omega": 0.2, "depth": 1.0},
                  initial={"from_reference": True},
                  disturbance={"channels": {"x": {"offset": 3.0, "amplitude": 5.0, "frequency": 1.0}}},
                  controller={"kind": "smc", "law": "fast", "gamma": [5] * 6, "k": [2] * 6, "alpha": [0.04] * 6,
                              "beta": [4e5] * 6, "mu": [1e-3] * 6, "s0_floor": 0.01},
                  observer={"kind": "fdo", "z1": [4] * 6, "z2": [0.1] * 6, "z3": [10] * 6, "z4": [2] * 6})
    r = marinesmc.simulate(sc)
    late = r.t >= 10
    assert np.max(np.abs(r.error()[late, :3])) < 0.01
    err = r.disturbance_estimate[late, 0] - r.disturbance[late, 0]
    assert abs(err.mean()) < 0.2 and np.sqrt(np.mean(err ** 2)) < 6.0


def test_overshoot_study_no_candidate_reproduces_table2():
    """Table 2 (2.4-40 % overshoot, FSMC-FDO below CSMC) is not reproduced by plant mismatch of
    +-10-30 %, a 10-50 ms sample period or a 20-100 ms actuator lag: every overshoot stays below 2 %."""
    worst = {"FSMC-FDO": 0.0, "CSMC": 0.0}
    for sc in marinesmc.load_study("zhou2024-overshoot"):
        m = _metrics(marinesmc.simulate(sc))
        label = sc.options["controller_label"]
        worst[label] = max(worst[label], max(m[("overshoot", d)]["value"] for d in
                                             ("x", "y", "z", "phi", "theta", "psi")))
    assert worst["FSMC-FDO"] < 2.0 and worst["CSMC"] < 2.0, worst


def test_spec_literal_csmc_gain_is_more_accurate_but_chatters_more():
    """A-5 as the spec reads it (k_c = k): the CSMC switching force exceeds the disturbance, so the
    CSMC tracks better than FSMC-FDO (the paper's claim fails) while chattering several times more."""
    f = _metrics(marinesmc.simulate(marinesmc.load_study("zhou2024-case3")[0]))
    c = _metrics(marinesmc.simulate(marinesmc.load_study("zhou2024-case3", {"preset.csmc_k_scale": 1.0})[1]))
    for d in ("x", "y"):
        assert c[("rmse", d)]["value"] < 0.1 * f[("rmse", d)]["value"]
    chans = ("X", "Y", "Z", "K", "M", "N")
    assert sum(c[("chattering", ch)]["value"] for ch in chans) > 5 * sum(f[("chattering", ch)]["value"]
                                                                         for ch in chans)
