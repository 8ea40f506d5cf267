"""Actuator and sensor faults (marinesmc.stages.faults): each kind checked against the logged series,
seeded randomness, the schedule in the logs and provenance, bad input."""

import json
import textwrap

import numpy as np
import pytest

import marinesmc
from marinesmc.cli import main
from tests.helpers import GOOD, scenario

PID6 = {"kind": "pid", "kp": {"x": 40, "y": 40, "z": 40, "psi": 10}, "kd": {"x": 20, "y": 20, "z": 20, "psi": 5},
        "ki": {"x": 2.0}}
REF6 = {"kind": "sinusoids", "channels": {"x": {"offset": 0.5, "terms": [{"amplitude": 0.3, "frequency": 3.0}]},
                                          "y": {"terms": [{"amplitude": 0.2, "frequency": 2.0}]},
                                          "z": {"offset": 0.2}}}
TIMING = {"duration": 1.0, "plant_rate_hz": 1000, "control_rate_hz": 100}
K_ON, K_OFF = 30, 60  # control steps of the window [0.3, 0.6) s


def _rov(faults=None, **kw):
    """Zhou's 6-DOF ROV (no thruster chain: channel faults), PID on a moving reference."""
    d = scenario("zhou2024_rov", timing=TIMING, reference=REF6, controller=PID6, **kw)
    if faults is not None:
        d["faults"] = faults
    return d


def _blue(faults=None, **kw):
    """BlueROV2 Heavy with its 8-thruster chain."""
    d = scenario("bluerov2_heavy", timing=TIMING, reference=REF6, controller=PID6,
                 actuators={"thrusters": {"f_max": 40.0}}, **kw)
    if faults is not None:
        d["faults"] = faults
    return d


def _thrust(r, which="thrust"):
    return np.column_stack([r.internals[f"thruster.{which}.T{i}"] for i in range(1, 9)])


W = {"start": 0.3, "end": 0.6}


@pytest.fixture(scope="module")
def blue0():
    return marinesmc.simulate(_blue())


@pytest.fixture(scope="module")
def rov0():
    return marinesmc.simulate(_rov())


def _same_before(r, r0, k=K_ON, sensor=False):
    """Up to the fault's start the run is the no-fault run, bit for bit (the command at the start too,
    unless the fault is in a sensor the controller reads there)."""
    np.testing.assert_array_equal(r.eta[:k + 1], r0.eta[:k + 1])
    np.testing.assert_array_equal(r.tau_applied[:k], r0.tau_applied[:k])
    kc = k if sensor else k + 1
    np.testing.assert_array_equal(r.tau_cmd[:kc], r0.tau_cmd[:kc])


def test_thruster_loss_delivers_zero_inside_the_window(blue0):
    r = marinesmc.simulate(_blue([{"kind": "thruster_loss", "thruster": "T3", **W}]))
    f, fc = _thrust(r), _thrust(r, "thrust_cmd")
    flag = r.faults["0-thruster_loss"]
    assert flag.dtype == np.uint8 and np.array_equal(np.nonzero(flag)[0], np.arange(K_ON, K_OFF))
    assert np.all(f[K_ON:K_OFF, 2] == 0.0) and np.any(fc[K_ON:K_OFF, 2] != 0.0)
    np.testing.assert_array_equal(np.delete(f, 2, axis=1), np.delete(fc, 2, axis=1))
    np.testing.assert_array_equal(f[:K_ON], fc[:K_ON])
    np.testing.assert_array_equal(f[K_OFF:], fc[K_OFF:])
    _same_before(r, blue0)
    # the delivered wrench is T times the delivered thrusts; the command is what the controller asked
    from marinesmc.stages import thrusters as TH

    T = TH.allocation_matrix(TH.BLUEROV2_HEAVY_POSITIONS, TH.BLUEROV2_HEAVY_DIRECTIONS)
    np.testing.assert_allclose(r.tau_applied, f @ T.T, atol=1e-12)
    assert not np.array_equal(r.tau_applied[K_ON:K_OFF], r.tau_cmd[K_ON:K_OFF])


def test_thruster_efficiency_is_factor_times_the_command_by_index_and_name(blue0):
    r = marinesmc.simulate(_blue([{"kind": "thruster_efficiency", "thruster": [0, "T6"], "factor": 0.5, **W}]))
    f, fc = _thrust(r), _thrust(r, "thrust_cmd")
    for j in range(8):
        if j in (0, 5):
            np.testing.assert_array_equal(f[K_ON:K_OFF, j], 0.5 * fc[K_ON:K_OFF, j])
        else:
            np.testing.assert_array_equal(f[K_ON:K_OFF, j], fc[K_ON:K_OFF, j])
    np.testing.assert_array_equal(f[:K_ON], fc[:K_ON])
    np.testing.assert_array_equal(f[K_OFF:], fc[K_OFF:])
    _same_before(r, blue0)
    assert r.provenance["faults"][0]["targets"] == ["T1", "T6"]


def test_thruster_stuck_holds_its_last_value_or_a_given_one(blue0):
    r = marinesmc.simulate(_blue([{"kind": "thruster_stuck", "thruster": 1, **W},
                                  {"kind": "thruster_stuck", "thruster": "T5", "value": 5.0, **W}]))
    f, fc = _thrust(r), _thrust(r, "thrust_cmd")
    assert fc[K_ON - 1, 1] != 0.0
    assert np.all(f[K_ON:K_OFF, 1] == fc[K_ON - 1, 1])
    assert np.all(f[K_ON:K_OFF, 4] == 5.0)
    np.testing.assert_array_equal(f[K_OFF:], fc[K_OFF:])
    _same_before(r, blue0)


def test_thruster_reversed_delivers_minus_the_command():
    r = marinesmc.simulate(_blue([{"kind": "thruster_reversed", "thruster": "T2", **W}]))
    f, fc = _thrust(r), _thrust(r, "thrust_cmd")
    np.testing.assert_array_equal(f[K_ON:K_OFF, 1], -fc[K_ON:K_OFF, 1])
    np.testing.assert_array_equal(f[K_OFF:], fc[K_OFF:])


def test_channel_faults_without_a_thruster_chain(rov0):
    r = marinesmc.simulate(_rov([{"kind": "thruster_loss", "channel": "X", **W},
                                 {"kind": "thruster_efficiency", "channel": ["Y"], "factor": 0.25, **W},
                                 {"kind": "thruster_stuck", "channel": "Z", **W},
                                 {"kind": "thruster_reversed", "channel": "psi", **W}]))
    a, c = r.tau_applied, r.tau_cmd  # no limits, no delay: applied = commanded outside the faults
    w = slice(K_ON, K_OFF)
    assert np.all(a[w, 0] == 0.0) and np.any(c[w, 0] != 0.0)
    np.testing.assert_array_equal(a[w, 1], 0.25 * c[w, 1])
    assert np.all(a[w, 2] == c[K_ON - 1, 2])
    np.testing.assert_array_equal(a[w, 5], -c[w, 5])
    np.testing.assert_array_equal(a[w, 3:5], c[w, 3:5])
    np.testing.assert_array_equal(a[:K_ON], c[:K_ON])
    np.testing.assert_array_equal(a[K_OFF:], c[K_OFF:])
    _same_before(r, rov0)
    assert set(r.faults) == {"0-thruster_loss", "1-thruster_efficiency", "2-thruster_stuck", "3-thruster_reversed"}


def test_sensor_bias_drift_and_freeze(rov0):
    r = marinesmc.simulate(_rov([
        {"kind": "sensor_bias", "channels": ["eta.x", "nu.v"], "bias": [0.1, -0.05], **W},
        {"kind": "sensor_drift", "channels": "eta.psi", "rate": 0.2, "start": 0.3, "name": "compass-drift"},
        {"kind": "sensor_freeze", "channels": ["nu.u", "nu.w"], **W},
    ]))
    t = r.t
    w = slice(K_ON, K_OFF)
    de, dn = r.eta_meas - r.eta, r.nu_meas - r.nu
    np.testing.assert_allclose(de[w, 0], 0.1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dn[w, 1], -0.05, rtol=0, atol=1e-12)
    assert np.all(de[:K_ON, 0] == 0.0) and np.all(de[K_OFF:, 0] == 0.0)
    # drift: linear in time from its start, to the end of the run
    np.testing.assert_allclose(de[K_ON:, 5], 0.2 * (t[K_ON:] - 0.3), rtol=0, atol=1e-12)
    assert np.all(de[:K_ON, 5] == 0.0) and np.all(r.faults["compass-drift"][K_ON:] == 1)
    # freeze: constant inside the window, at the last healthy measurement
    for j in (0, 2):
        assert np.all(r.nu_meas[w, j] == r.nu[K_ON - 1, j])
        assert np.all(r.nu_meas[K_OFF:, j] == r.nu[K_OFF:, j])
    assert np.any(r.nu[w, 0] != r.nu[K_ON - 1, 0])
    _same_before(r, rov0, sensor=True)
    # the controller sees the faulty measurement; its command is logged as asked
    assert not np.array_equal(r.tau_cmd[K_ON + 1:K_OFF], rov0.tau_cmd[K_ON + 1:K_OFF])


def test_sensor_outliers_are_seeded_spikes():
    ev = {"kind": "sensor_outliers", "channels": ["eta.x", "eta.y"], "probability": 0.3, "magnitude": [0.5, 1.0],
          **W}
    r1 = marinesmc.simulate(_rov([ev]))
    r2 = marinesmc.simulate(_rov([ev]))
    r3 = marinesmc.simulate(_rov([ev], seed=7))
    np.testing.assert_array_equal(r1.eta_meas, r2.eta_meas)
    np.testing.assert_array_equal(r1.eta, r2.eta)
    d = r1.eta_meas - r1.eta
    for j, mag in ((0, 0.5), (1, 1.0)):
        spikes = d[K_ON:K_OFF, j]
        hit = np.abs(spikes) > 1e-9
        assert 0 < hit.sum() < K_OFF - K_ON
        np.testing.assert_allclose(np.abs(spikes[hit]), mag, rtol=1e-9)
        assert np.all(np.abs(spikes[~hit]) < 1e-12)
        assert np.all(d[:K_ON, j] == 0) and np.all(d[K_OFF:, j] == 0)
    assert not np.array_equal(r1.eta_meas, r3.eta_meas)
    r4 = marinesmc.simulate(_rov([{**ev, "seed": 7}]))  # the event's own seed
    assert not np.array_equal(r1.eta_meas, r4.eta_meas)


def test_delay_jitter_reads_the_delay_line_at_a_random_extra_delay():
    ev = {"kind": "delay_jitter", "max_delay": 0.05, "min_delay": -0.02, "signals": ["eta"], **W}
    sens = {"delay": {"eta": 2}}
    r1 = marinesmc.simulate(_rov([ev], sensors=sens))
    r2 = marinesmc.simulate(_rov([ev], sensors=sens))
    r3 = marinesmc.simulate(_rov([ev], sensors=sens, seed=3))
    np.testing.assert_array_equal(r1.eta_meas, r2.eta_meas)
    assert not np.array_equal(r1.eta_meas, r3.eta_meas)
    eta, em = r1.eta, r1.eta_meas
    for k in range(len(r1.t)):
        if K_ON <= k < K_OFF:
            lags = [d for d in range(0, 8) if k - d >= 0 and np.array_equal(em[k], eta[k - d])]
            assert lags and 0 <= lags[0] <= 7, k
        else:
            np.testing.assert_array_equal(em[k], eta[max(k - 2, 0)])
    used = {next(d for d in range(8) if np.array_equal(em[k], eta[k - d])) for k in range(K_ON, K_OFF)}
    assert len(used) > 3 and max(used) <= 7 and min(used) >= 0
    np.testing.assert_array_equal(r1.nu_meas, r1.nu)  # nu is not jittered
    assert r1.provenance["faults"][0]["min_samples"] == -2 and r1.provenance["faults"][0]["max_samples"] == 5


def test_command_loss_holds_the_last_command_then_fails_safe(rov0):
    r = marinesmc.simulate(_rov([{"kind": "command_loss", **W}]))
    a, c = r.tau_applied, r.tau_cmd
    assert np.all(a[K_ON:K_OFF] == c[K_ON - 1])
    np.testing.assert_array_equal(a[K_OFF:], c[K_OFF:])
    _same_before(r, rov0)
    r = marinesmc.simulate(_rov([{"kind": "command_loss", "fail_safe_after": 0.1, **W}]))
    a, c = r.tau_applied, r.tau_cmd
    assert np.all(a[K_ON:K_ON + 10] == c[K_ON - 1]) and np.all(a[K_ON + 10:K_OFF] == 0.0)
    np.testing.assert_array_equal(a[K_OFF:], c[K_OFF:])
    assert r.provenance["faults"][0]["k_fail_safe"] == K_ON + 10


def test_no_faults_and_an_empty_list_are_identical(rov0):
    r = marinesmc.simulate(_rov([]))
    for k, v in rov0.arrays().items():
        if v is not None:
            np.testing.assert_array_equal(getattr(r, k), v)
    assert r.faults == {} and r.provenance["faults"] == []


def test_faults_are_in_the_parquet_file_and_the_provenance(tmp_path):
    r = marinesmc.simulate(_blue([{"kind": "thruster_loss", "thruster": "T3", "name": "lost-T3", **W}]))
    back = marinesmc.read_result(r.to_parquet(tmp_path / "r.parquet"))
    np.testing.assert_array_equal(back.faults["lost-T3"], r.faults["lost-T3"])
    np.testing.assert_array_equal(back.internals["thruster.thrust.T3"], r.internals["thruster.thrust.T3"])
    sched = back.provenance["faults"][0]
    assert sched["kind"] == "thruster_loss" and sched["k_on"] == K_ON and sched["k_off"] == K_OFF
    assert back.provenance["scenario"]["faults"][0]["thruster"] == "T3"
    d = r.decimated(10)
    np.testing.assert_array_equal(d.faults["lost-T3"], r.faults["lost-T3"][::10])


def test_fault_in_a_study_file_runs_from_toml(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(GOOD.replace('name = "cli-test"', 'name = "fault-toml"') + textwrap.dedent("""
        [[faults]]
        kind = "thruster_efficiency"
        channel = "X"
        factor = 0.5
        start = 0.2
        [[faults]]
        kind = "sensor_bias"
        channels = "eta.x"
        bias = 0.1
        start = 0.5
        end = 0.7
    """))
    assert main(["run", str(f), "--out", str(tmp_path / "o")]) == 0
    capsys.readouterr()
    res = marinesmc.read_result(tmp_path / "o" / "fault-toml.parquet")
    assert set(res.faults) == {"0-thruster_efficiency", "1-sensor_bias"}
    np.testing.assert_array_equal(res.tau_applied[20:, 0], 0.5 * res.tau_cmd[20:, 0])
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["records"]


BAD = [
    ({"kind": "thruster_loss", "thruster": "T9", "start": 1.0}, "faults.0.thruster", "T1"),
    ({"kind": "thruster_loss", "thruster": 8, "start": 1.0}, "faults.0.thruster", "0..7"),
    ({"kind": "thruster_loss", "channel": "X", "start": 1.0}, "faults.0.channel", "T1"),
    ({"kind": "sensor_bias", "channels": "eta.q", "bias": 1.0, "start": 1.0}, "faults.0.channels", "eta.x"),
    ({"kind": "sensor_bias", "channels": "eta.x", "bias": 1.0, "start": 1.0, "end": 0.5}, "faults.0.end", "start"),
    ({"kind": "thruster_efficiency", "thruster": 0, "factor": 1.5, "start": 0.0}, "faults.0.factor", "[0, 1]"),
    ({"kind": "thruster_efficiency", "thruster": 0, "factor": -0.1, "start": 0.0}, "faults.0.factor", "[0, 1]"),
    ({"kind": "sensor_drop", "start": 0.0}, "faults.0.kind", "sensor_freeze"),
    ({"start": 0.0}, "faults.0.kind", "thruster_loss"),
    ({"kind": "sensor_freeze", "channels": "eta.x", "start": 0.0, "stop": 1.0}, "faults.0.stop", "end"),
    ({"kind": "sensor_freeze", "channels": "eta.x", "start": -1.0}, "faults.0.start", "0"),
    ({"kind": "sensor_freeze", "channels": "eta.x", "start": 50.0}, "faults.0.start", "end of the run"),
    ({"kind": "sensor_outliers", "channels": "eta.x", "probability": 2.0, "magnitude": 1.0, "start": 0.0},
     "faults.0.probability", "1"),
    ({"kind": "sensor_bias", "channels": ["eta.x", "eta.y"], "bias": [1.0, 2.0, 3.0], "start": 0.0},
     "faults.0.bias", "per channel"),
    ({"kind": "delay_jitter", "max_delay": 0.01, "min_delay": 0.05, "start": 0.0}, "faults.0", "min_delay"),
    ({"kind": "command_loss", "fail_safe_after": -1.0, "start": 0.0}, "faults.0.fail_safe_after", "0"),
    ({"kind": "command_loss", "start": "1.0"}, "faults.0.start", "number"),
    ({"kind": "thruster_efficiency", "thruster": 0, "factor": True, "start": 0.0}, "faults.0.factor", "number"),
]


@pytest.mark.parametrize("ev, field, allowed", BAD)
def test_bad_faults_exit_2_with_one_line(ev, field, allowed, tmp_path, capsys):
    d = _blue([ev])
    d["timing"] = {"duration": 2.0, "plant_rate_hz": 100, "control_rate_hz": 100}
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(d))
    rc = main(["run", str(f), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and allowed in lines[0], lines
    assert not (tmp_path / "o" / "metrics.json").exists()


def test_channel_names_without_thrusters_are_checked():
    with pytest.raises(marinesmc.ScenarioError, match=r"faults.0.channel.*allowed: X, Y, Z, K, M, N \(or x, y"):
        marinesmc.simulate(_rov([{"kind": "thruster_loss", "channel": "q", "start": 0.0}]))
    with pytest.raises(marinesmc.ScenarioError, match=r"faults.0.thruster.*no thruster chain"):
        marinesmc.simulate(_rov([{"kind": "thruster_loss", "thruster": 0, "start": 0.0}]))
    with pytest.raises(marinesmc.ScenarioError, match=r"faults.1.name.*duplicate"):
        marinesmc.load_scenario(_rov([{"kind": "command_loss", "start": 0.0, "name": "a"},
                                      {"kind": "command_loss", "start": 0.5, "name": "a"}]))


def test_fault_studies_build_and_record_their_schedule():
    from marinesmc.sim.build import build

    for st, n in (("faults-bluerov2", 10), ("faults-zhou2024-case2", 8)):
        scs = marinesmc.load_study(st)
        assert len(scs) == n and all(s.paper_values == {} for s in scs)
        for s in scs:
            b = build(s)
            assert len(b.faults.windows) == len(s.faults) == (0 if s.name.endswith("-nominal") else 1)
    b = build(marinesmc.load_study("faults-bluerov2", variant="pid-delay-jitter")[0])
    assert b.faults.extra_eta == 3 and b.faults.extra_nu == 0  # 100 ms at 30 Hz, pose only


def _rec(sc, ctrl, metric, channel, value):
    return {"scenario": sc, "controller": ctrl, "metric": metric, "channel": channel, "value": value, "unit": "",
            "paper_value": None}


def test_report_faults_section_from_records():
    from marinesmc.studies.report import _faults_section

    recs = []
    for ctrl, lab, base in (("pid", "PID", 2.0), ("smc-tde", "SMC-TDE", 1.0)):
        for case, f in (("nominal", 1.0), ("thruster-loss", 3.0), ("dvl-freeze", 2.0)):
            sc = f"faults-bluerov2.{ctrl}-{case}"
            if (ctrl, case) == ("smc-tde", "dvl-freeze"):
                recs.append(_rec(sc, lab, "failed_at", "t", 31.5))
                continue
            recs += [_rec(sc, lab, "error_norm", "all", base * f), _rec(sc, lab, "ss_position_rmse", "xy", 0.1 * f),
                     _rec(sc, lab, "control_effort", "all", 10.0 * f), _rec(sc, lab, "max_abs_error", "x", f)]
    html = "".join(_faults_section(recs))
    assert '<h2 id="faults">' in html and 'id="faults-faults-bluerov2"' in html
    assert "faults-zhou2024-case2" not in html  # not run: no table
    assert "<td>thruster-loss</td><td class=num>6</td><td class=num><b>3</b></td>" in html  # error norm, ratio
    assert "<td class=num><b>3</b></td><td class=num><b>3</b></td>" in html  # both 3 x their nominal (a tie)
    assert "failed at 31.5 s" in html
    assert "PID in 0 of 1 cases, SMC-TDE in 1 of 1 cases" in html
    assert _faults_section([]) == []


def test_stuck_from_the_start_holds_zero_and_a_delayed_sensor_delays_the_fault():
    r = marinesmc.simulate(_rov([{"kind": "thruster_stuck", "channel": "x", "start": 0.0, "end": 0.3}]))
    assert np.all(r.tau_applied[:K_ON, 0] == 0.0) and np.any(r.tau_cmd[:K_ON, 0] != 0.0)
    np.testing.assert_array_equal(r.tau_applied[K_ON:, 0], r.tau_cmd[K_ON:, 0])
    # the fault is in the sensor: a 3-sample measurement delay delays what the controller sees of it
    r = marinesmc.simulate(_rov([{"kind": "sensor_bias", "channels": "eta.z", "bias": 0.5, **W}],
                                sensors={"delay": {"eta": 3}}))
    d = r.eta_meas[3:, 2] - r.eta[:-3, 2]
    np.testing.assert_allclose(d[K_ON:K_OFF], 0.5, atol=1e-12)
    assert np.all(d[:K_ON] == 0.0) and np.all(d[K_OFF:] == 0.0)
