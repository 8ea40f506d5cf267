"""References and disturbances: analytic values, consistent derivatives, windows and frames."""

import math

import numpy as np
import pytest

import marinesmc
from marinesmc.errors import ScenarioError
from marinesmc.sim.build import build
from tests.helpers import scenario


def _ref(model, ref, t):
    b = build(marinesmc.load_scenario(scenario(model, reference=ref)))
    return b.reference.evaluate(t)


def _fd_check(R, Rd, Rdd, t, tol=1e-6, knots=None):
    h = t[1] - t[0]
    keep = np.ones(len(t) - 2, bool)
    if knots is not None:  # the spline's jerk jumps at knots, so Rdd of a tangent heading does too
        keep = np.min(np.abs(t[1:-1, None] - np.asarray(knots)[None, :]), axis=1) > 1.5 * h
    np.testing.assert_allclose(((R[2:] - R[:-2]) / (2 * h))[keep], Rd[1:-1][keep], atol=tol)
    np.testing.assert_allclose(((Rd[2:] - Rd[:-2]) / (2 * h))[keep], Rdd[1:-1][keep], atol=tol)


def test_circle_helix_values_and_derivatives():
    t = np.linspace(0, 30, 30001)
    R, Rd, Rdd = _ref("zhou2024_rov", {"kind": "helix", "center": [1, 2], "radius": 3.0, "omega": 0.2,
                                       "z0": 1.0, "climb_rate": 0.1}, t)
    np.testing.assert_allclose(R[:, 0], 1 + 3 * np.cos(0.2 * t), atol=1e-12)
    np.testing.assert_allclose(R[:, 1], 2 + 3 * np.sin(0.2 * t), atol=1e-12)
    np.testing.assert_allclose(R[:, 2], 1 + 0.1 * t, atol=1e-12)
    # heading tangent to the path, unwrapped ramp
    np.testing.assert_allclose(np.angle(np.exp(1j * (R[:, 5] - np.arctan2(Rd[:, 1], Rd[:, 0])))), 0, atol=1e-12)
    _fd_check(R, Rd, Rdd, t)


def test_clockwise_circle_heading():
    t = np.linspace(0, 10, 1001)
    R, Rd, _ = _ref("cybership2", {"kind": "circle", "radius": 2.0, "omega": -0.3}, t)
    np.testing.assert_allclose(np.angle(np.exp(1j * (R[:, 2] - np.arctan2(Rd[:, 1], Rd[:, 0])))), 0, atol=1e-12)


def test_sinusoids_with_ramp_and_tangent_heading():
    t = np.linspace(0, 50, 50001)
    ref = {"kind": "sinusoids", "heading": "tangent", "channels": {
        "x": {"rate": 0.5}, "y": {"offset": 2.0, "terms": [{"amplitude": 5.0, "frequency": 0.05}]}}}
    R, Rd, Rdd = _ref("cybership2", ref, t)
    np.testing.assert_allclose(R[:, 0], 0.5 * t)
    np.testing.assert_allclose(R[:, 1], 2 + 5 * np.sin(0.05 * t))
    np.testing.assert_allclose(R[:, 2], np.arctan2(0.25 * np.cos(0.05 * t), 0.5))
    _fd_check(R, Rd, Rdd, t)


def test_step_reference():
    t = np.array([0.0, 0.99, 1.0, 5.0])
    R, Rd, Rdd = _ref("hydrofoil_liu2019", {"kind": "step", "value": {"z": 0.3}, "initial": {"z": 0.1}, "time": 1.0}, t)
    np.testing.assert_allclose(R[:, 0], [0.1, 0.1, 0.3, 0.3])
    assert np.all(Rd == 0) and np.all(Rdd == 0)


def test_table_reference_spline_interpolates_and_is_consistent(tmp_path):
    tk = np.linspace(0, 10, 21)
    xk = np.sin(tk)
    csv = tmp_path / "ref.csv"
    csv.write_text("t,x,y\n" + "\n".join(f"{a},{b},{2 * a}" for a, b in zip(tk, xk, strict=True)))
    sc = scenario("cybership2", reference={"kind": "table", "file": str(csv), "heading": "tangent"})
    b = build(marinesmc.load_scenario(sc))
    R, _, _ = b.reference.evaluate(tk)
    np.testing.assert_allclose(R[:, 0], xk, atol=1e-12)
    np.testing.assert_allclose(R[:, 1], 2 * tk, atol=1e-12)
    t = np.linspace(0.5, 9.5, 9001)
    R, Rd, Rdd = b.reference.evaluate(t)
    _fd_check(R, Rd, Rdd, t, tol=1e-5, knots=tk)
    assert np.max(np.abs(R[:, 0] - np.sin(t))) < 5e-3  # a smooth signal is reproduced
    # holds the end value after the table
    Rend, Rdend, _ = b.reference.evaluate(np.array([20.0]))
    assert Rend[0, 0] == pytest.approx(xk[-1]) and Rdend[0, 0] == 0
    # resolved scenario is self-contained: the CSV is inlined
    d = marinesmc.load_scenario(sc).to_dict()
    assert d["reference"]["file"] is None and len(d["reference"]["t"]) == 21


def test_table_reference_non_monotonic_time_rejected():
    with pytest.raises(ScenarioError, match=r"reference\.t"):
        marinesmc.load_scenario(scenario(reference={"kind": "table", "t": [0, 2, 1], "values": {"x": [0, 1, 2]}}))


def test_disturbance_terms_windows_and_functions():
    sc = scenario("zhou2024_rov", disturbance={"channels": {
        "x": {"amplitude": 60, "frequency": 5, "phase": -2 * math.pi / 3, "t_on": 0.2, "t_off": 0.6,
              "terms": [{"amplitude": 1, "frequency": 2, "phase": math.pi / 2}]},
        "y": {"offset": 3.0, "amplitude": 2.0, "frequency": 3.0, "function": "sin"}}})
    b = build(marinesmc.load_scenario(sc))
    t = np.linspace(0, 1, 101)
    d = b.disturbance.evaluate(t)
    on = (t >= 0.2) & (t < 0.6)
    expect_x = np.where(on, 60 * np.cos(5 * t - 2 * math.pi / 3) + np.cos(2 * t + math.pi / 2), 0)
    np.testing.assert_allclose(d[:, 0], expect_x, atol=1e-12)
    np.testing.assert_allclose(d[:, 1], 3 + 2 * np.sin(3 * t), atol=1e-12)


@pytest.mark.slow
def test_earth_frame_disturbance_is_mapped_by_J_transpose():
    sc = scenario("cybership2", initial={"eta": [0, 0, math.pi / 2]},
                  disturbance={"frame": "earth", "channels": {"x": {"offset": 2.0}}})
    r = marinesmc.simulate(sc)
    # heading east: a northward earth force is a port (negative y) body force
    np.testing.assert_allclose(r.disturbance[0], [0.0, -2.0, 0.0], atol=1e-12)


def test_tabulated_disturbance_linear_and_zero_outside():
    sc = scenario("cybership2", disturbance={"table": {"t": [0.2, 0.4], "values": {"psi": [1.0, 3.0]}}},
                  timing={"duration": 0.6, "plant_rate_hz": 100, "control_rate_hz": 100})
    r = marinesmc.simulate(sc)
    np.testing.assert_allclose(r.disturbance[[10, 20, 30, 40, 50], 2], [0, 1.0, 2.0, 3.0, 0], atol=1e-12)
