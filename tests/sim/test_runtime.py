"""The runtime Controller: the simulator's logged measurements in, the logged commands out, bit for bit;
bounded memory; clear errors."""

from __future__ import annotations

import numpy as np
import pytest

import marinesmc
from marinesmc.errors import ScenarioError
from marinesmc.scenario.ids import builtin_scenarios, builtin_studies


def _combinations() -> dict[tuple, marinesmc.Scenario]:
    """One shipped scenario per controller x observer (x thrusters or not) combination."""
    out: dict[tuple, marinesmc.Scenario] = {}
    cands = [marinesmc.load_scenario(s) for s in builtin_scenarios()]
    for st in builtin_studies():
        cands.extend(marinesmc.load_study(st))
    for sc in cands:
        if sc.fleet is not None or sc.options.get("expected_failure") or sc.faults:  # replayed for 1 s
            continue
        key = (sc.controller.kind, getattr(sc.controller, "variant", None), sc.observer.kind,
               sc.actuators.thrusters is not None)
        out.setdefault(key, sc)
    return out


COMBOS = _combinations()


def test_the_shipped_scenarios_cover_every_builtin_controller_and_observer():
    ctrls = {k[0] for k in COMBOS}
    obs = {k[2] for k in COMBOS}
    assert {"pid", "smc", "complementary_smc", "smc_tde", "afonftsmc", "ntsmc", "backstepping"} <= ctrls
    assert {"none", "fdo", "ndob"} <= obs


@pytest.mark.slow
@pytest.mark.parametrize("key", sorted(COMBOS, key=str), ids=lambda k: "-".join(str(x) for x in k))
def test_replay_gives_the_loops_commands_bit_for_bit(key):
    base = COMBOS[key]
    dof0 = marinesmc.build(base).nominal.info.dof[0]  # noise on the first DOF: measurement != state
    sc = marinesmc.load_scenario(base, {"timing.duration": 1.0, "timing.log_every": 1,
                                        f"sensors.noise.eta.{dof0}": 0.001})
    res = marinesmc.simulate(sc)
    full = sc.controller.kind == "afonftsmc" and sc.controller.memory is None
    ctrl = marinesmc.Controller.from_scenario(sc, duration=sc.timing.duration if full else None)
    for k in range(len(res.t)):
        cmd = ctrl.step(res.t[k], res.eta_meas[k], res.nu_meas[k])
        assert np.array_equal(cmd.tau, res.tau_cmd[k]), (sc.name, k)
        assert np.array_equal(cmd.tau_deliverable, res.tau_deliverable[k]), (sc.name, k)
        if cmd.u_raw is not None:
            logged = np.array([res.internals[f"thruster.u.{nm}"][k] for nm in ctrl.thrusters])
            assert np.array_equal(cmd.u_raw, logged), (sc.name, k)
            assert np.all(np.abs(cmd.u) <= 1.0) and np.all((cmd.pwm >= 1100.0) & (cmd.pwm <= 1900.0))
        for nm, v in cmd.internals.items():
            assert v == res.internals[nm][k], (nm, k)


def test_windowed_fractional_controller_runs_past_its_buffer_and_keeps_its_window():
    """A 1 s window on a 2 s scenario: 10 s of steps rebase the history several times; the commands stay
    those of a controller whose buffer never filled (a reset, then the same inputs)."""
    sc = marinesmc.load_scenario("tan2025-s2.afonftsmc", {"timing.duration": 2.0, "preset.memory": 1.0})
    ctrl = marinesmc.Controller.from_scenario(sc)
    cap = ctrl._capacity
    long = marinesmc.Controller.from_scenario(sc, {"timing.duration": 12.0})  # a buffer that never fills
    eta = np.array([1.0, -0.5, 0.2])
    nu = np.array([0.1, 0.0, 0.01])
    n = int(10.0 / ctrl.Tc)
    assert n > 3 * cap
    for k in range(n):
        t = k * ctrl.Tc
        a = ctrl.step(t, eta + 0.01 * np.sin(t), nu)
        b = long.step(t, eta + 0.01 * np.sin(t), nu)
        np.testing.assert_allclose(a.tau, b.tau, rtol=1e-9, atol=1e-9)
    assert ctrl._cs.shape == marinesmc.build(sc).ctrl_state.shape  # memory bounded


def test_full_fractional_memory_is_refused_without_a_duration_and_stops_at_it():
    sc = marinesmc.load_scenario("tan2025-s2.afonftsmc", {"timing.duration": 1.0, "preset.memory": None})
    with pytest.raises(ScenarioError, match="controller.memory"):
        marinesmc.Controller.from_scenario(sc)
    ctrl = marinesmc.Controller.from_scenario(sc, duration=0.5)
    with pytest.raises(RuntimeError, match="sized for"):
        for k in range(10_000):
            ctrl.step(k * ctrl.Tc, np.zeros(3), np.zeros(3))


def test_reset_restarts_and_ref_can_be_given():
    ctrl = marinesmc.Controller.from_scenario("rov6-pid-station")
    eta, nu = np.full(6, 0.1), np.zeros(6)
    a = [ctrl.step(k * ctrl.Tc, eta, nu).tau for k in range(5)]
    ctrl.reset()
    b = [ctrl.step(k * ctrl.Tc, eta, nu).tau for k in range(5)]
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    ctrl.reset()
    at_ref = ctrl.step(0.0, eta, nu, ref=eta)  # on the reference, at rest, no integral yet: only restoring
    assert np.all(np.abs(at_ref.tau) < 1e-12)
    with pytest.raises(ValueError, match="6 values"):
        ctrl.step(0.0, np.zeros(3), np.zeros(6))


def test_reset_t0_is_the_callers_clock_at_scenario_start():
    """reset(t0): step(t) evaluates the scenario at t - t0, so a loop can pass its own clock; a time
    that goes backwards or is not finite is refused."""
    a = marinesmc.Controller.from_scenario("bluerov2-pid-circle")
    b = marinesmc.Controller.from_scenario("bluerov2-pid-circle")
    rng = np.random.default_rng(3)
    a.reset()
    b.reset(t0=1000.25)
    for k in range(50):
        eta, nu = rng.normal(size=6) * 0.1, rng.normal(size=6) * 0.1
        t = 1000.25 + k * b.Tc
        ca = a.step(t - 1000.25, eta, nu)  # the same scenario time, to the bit
        cb = b.step(t, eta, nu)
        np.testing.assert_array_equal(ca.tau, cb.tau)
        np.testing.assert_array_equal(ca.pwm, cb.pwm)
    np.testing.assert_array_equal(a.reference(3.0)[0], b.reference(1003.25)[0])
    for bad in (float("nan"), float("inf")):  # a non-finite time is refused, not looked up in the table
        with pytest.raises(ValueError, match="reference time .* must be finite"):
            a.reference(bad)
    with pytest.raises(ValueError, match="not before the last step"):
        b.step(1000.0, np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="must be finite"):
        b.step(float("nan"), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="t0 must be a finite"):
        b.reset(t0=float("inf"))
