"""Tugal et al. 2022: what the reproduction shows with the spec's defaults and under the stronger
wave readings of the extreme-wave studies."""

import numpy as np
import pytest

import marinesmc
from marinesmc.analysis.metrics import compute_metrics


def _m(sc):
    return {(r["metric"], r["channel"]): r for r in compute_metrics(marinesmc.simulate(sc))}


@pytest.fixture(scope="module")
def circle():
    return {sc.variant: _m(sc) for sc in marinesmc.load_study("tugal2022-circle")}


def test_circle_smc_tde_beats_pid(circle):
    """Exp. 1: the error norm of SMC-TDE is below PID's (spec's own check: 3.11 vs 3.63)."""
    p, s = circle["pid"][("error_norm", "all")], circle["smc-tde"][("error_norm", "all")]
    assert s["value"] < 0.95 * p["value"]
    assert 2.0 < s["value"] < 5.0 and 2.5 < p["value"] < 6.0
    assert p["paper_value"] == 6.8349 and s["paper_value"] == 3.9051
    assert circle["pid"][("saturation_fraction", "all")]["value"] < 0.05


def test_vertical_standing_wave_does_not_separate_the_controllers():
    """Exp. 2 with the spec's standing-wave model (and with a growing progressive wave): PID and
    SMC-TDE within 10 % of each other, so the paper's situation (PID error surging after 20 s) does
    not appear; the control effort of SMC-TDE is not above PID's (that claim holds)."""
    res = {sc.variant: _m(sc) for sc in marinesmc.load_study("tugal2022-vertical")}
    for a, b in (("pid", "smc-tde"), ("pid-progressive", "smc-tde-progressive")):
        pa, sb = res[a][("error_norm", "all")]["value"], res[b][("error_norm", "all")]["value"]
        assert abs(sb - pa) / pa < 0.10
    assert res["smc-tde"][("control_effort", "all")]["value"] <= res["pid"][("control_effort", "all")]["value"]


def test_extreme_waves_separate_the_controllers_only_once_thrusters_saturate():
    """tugal2022-extreme: below thruster saturation PID stays slightly ahead, also with the
    vehicle at a node of the standing wave (horizontal water motion); in a standing wave at its
    limiting steepness (H/lambda = 0.218) at a node, the T200 thrusters saturate, PID (stiffer, no
    anti-windup) saturates them more often and the unscaled clipping turns its surge demand into
    yaw: SMC-TDE then tracks better with less effort, with and without the T200 lag."""
    res, lost = {}, {}
    for sc in marinesmc.load_study("tugal2022-extreme"):
        try:
            res[sc.variant] = _m(sc)
        except marinesmc.NumericalError as exc:
            lost[sc.variant] = exc

    def v(name, metric):
        return res[name][(metric, "all")]["value"]
    for w in ("standing-H0.9", "node-H0.9"):
        assert v(f"pid-{w}", "error_norm") < v(f"smc-tde-{w}", "error_norm")
        assert v(f"pid-{w}", "saturation_fraction") == 0.0
    # the margins with the T200 lag depend on the CPU in this saturated, nearly chaotic case (error norm
    # 5.6 % and yaw RMSE over 3x on one Intel machine; 2.8 % and 1.9x on an AMD EPYC without AVX-512); the
    # orderings hold on both. On an AMD EPYC with AVX-512 PID with the lag loses the vehicle instead: its
    # pitch reaches the Euler singularity at t = 24.5 s, while SMC-TDE keeps it. Only PID with the lag may
    # fail, and only by losing attitude or diverging.
    assert set(lost) <= {"pid-node-limit-t200-lag"}
    for exc in lost.values():
        assert "singularity" in exc.reason or "diverged" in exc.reason
    assert v("smc-tde-node-limit-t200", "error_norm") < 0.97 * v("pid-node-limit-t200", "error_norm")
    assert res["pid-node-limit-t200"][("rmse", "psi")]["value"] > 3 * res["smc-tde-node-limit-t200"][
        ("rmse", "psi")]["value"]
    for w in ("node-limit-t200", "node-limit-t200-lag"):
        if f"pid-{w}" in lost:
            assert v(f"smc-tde-{w}", "saturation_fraction") > 0.0
            continue
        assert v(f"smc-tde-{w}", "error_norm") < v(f"pid-{w}", "error_norm")
        assert v(f"smc-tde-{w}", "control_effort") < v(f"pid-{w}", "control_effort")
        assert v(f"pid-{w}", "saturation_fraction") > v(f"smc-tde-{w}", "saturation_fraction") > 0.0
        assert res[f"pid-{w}"][("rmse", "psi")]["value"] > 1.5 * res[f"smc-tde-{w}"][("rmse", "psi")]["value"]


@pytest.mark.parametrize("controller", ["pid", "smc-tde"])
def test_full_state_delay_is_a_saturated_limit_cycle(controller):
    """A-10: delaying pose and velocity by 200 ms drives both controllers into a saturated limit
    cycle (reported as what it is); delaying the pose only keeps them tracking."""
    full = _m(marinesmc.load_scenario(f"tugal2022-delay.{controller}-full_state"))
    pose = _m(marinesmc.load_scenario(f"tugal2022-delay.{controller}-position_only"))
    assert full[("saturation_fraction", "all")]["value"] > 0.8 and full[("error_norm", "all")]["value"] > 20
    assert pose[("saturation_fraction", "all")]["value"] < 0.05 and pose[("error_norm", "all")]["value"] < 6


def test_tugal_options_are_recorded():
    sc = marinesmc.load_scenario("tugal2022-delay.smc-tde-split_sense_act")
    assert (sc.sensors.delay.eta, sc.sensors.delay.nu, sc.actuators.delay) == (3, 3, 3)
    assert sc.options["ambiguities"]["A-10"]["delay_mode"] == "split_sense_act"
    assert sc.timing.control_rate_hz == 30.0 and sc.actuators.thrusters.f_max == 40.0
    assert np.isclose(sc.timing.duration, 2 * np.pi / 0.1)


def test_noise_option_and_acceleration_filter():
    """Spec 4 / A-8: the noise option sets sigma_pos = 1 cm and sigma_psi = 0.5 deg, SMC-TDE's eta_dd
    filter defaults to 5 Hz with noise and to off without; all recorded. Under noise SMC-TDE still
    beats PID on the circle and its commands are smoother (PID's Kd amplifies the velocity noise)."""
    sc = marinesmc.load_scenario("tugal2022-noise.circle-smc-tde")
    assert sc.sensors.noise.eta == {"x": 0.01, "y": 0.01, "z": 0.01, "psi": pytest.approx(np.radians(0.5))}
    assert sc.sensors.noise.nu == {"u": 0.01, "v": 0.01, "w": 0.01}
    assert sc.controller.accel_filter_hz == 5.0
    assert sc.options["ambiguities"]["A-8"]["accel_filter_hz"] == 5.0
    assert marinesmc.load_scenario("tugal2022-noise.circle-smc-tde-unfiltered").controller.accel_filter_hz == 0.0
    assert marinesmc.load_scenario("tugal2022-circle.smc-tde").controller.accel_filter_hz == 0.0
    res = {v: _m(marinesmc.load_scenario(f"tugal2022-noise.circle-{v}")) for v in ("pid", "smc-tde")}
    assert res["smc-tde"][("error_norm", "all")]["value"] < res["pid"][("error_norm", "all")]["value"]
    for ch in ("X", "Z"):
        assert res["smc-tde"][("chattering", ch)]["value"] < res["pid"][("chattering", ch)]["value"]
    with pytest.raises(marinesmc.ScenarioError, match="accel_filter_hz"):
        marinesmc.load_scenario("tugal2022-circle.smc-tde", {"preset.accel_filter_hz": -1.0})
