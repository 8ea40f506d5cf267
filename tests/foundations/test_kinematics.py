"""Kinematics: J and Jdot against finite differences, rotation properties, S(a), wrapping."""

import math

import numpy as np
import pytest

from marinesmc.kinematics import J6, J6dot, R3_into, R3dot_into, Rzyx, Smtrx, Tzyx, wrap_pi


def test_smtrx_is_cross_product(rng):
    for _ in range(20):
        a, b = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(Smtrx(a) @ b, np.cross(a, b), atol=1e-14)
        np.testing.assert_allclose(Smtrx(a), -Smtrx(a).T)


def test_rzyx_orthonormal_and_blocks(rng):
    for _ in range(20):
        eta = np.r_[rng.normal(size=3), rng.uniform(-1.4, 1.4, 3)]
        R = Rzyx(*eta[3:])
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-13)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-13)
        J = J6(eta)
        np.testing.assert_allclose(J[:3, :3], R)
        np.testing.assert_allclose(J[3:, 3:], Tzyx(eta[3], eta[4]))
        assert np.all(J[:3, 3:] == 0) and np.all(J[3:, :3] == 0)


def test_rzyx_elementary_rotations():
    # yaw of +90 deg: body x (forward) points east (NED y)
    np.testing.assert_allclose(Rzyx(0, 0, math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    # pitch of +90 deg nose up: body x points up, i.e. -z in NED
    np.testing.assert_allclose(Rzyx(0, math.pi / 2, 0) @ [1, 0, 0], [0, 0, -1], atol=1e-15)


def test_tzyx_gives_euler_rates():
    # Tzyx is the inverse of the map from Euler rates to body rates (Fossen eq. 2.38)
    phi, th = 0.3, -0.5
    Tinv = np.array([[1, 0, -math.sin(th)], [0, math.cos(phi), math.cos(th) * math.sin(phi)],
                     [0, -math.sin(phi), math.cos(th) * math.cos(phi)]])
    np.testing.assert_allclose(Tzyx(phi, th) @ Tinv, np.eye(3), atol=1e-14)


@pytest.mark.parametrize("seed", range(5))
def test_jdot_matches_finite_difference(seed):
    rng = np.random.default_rng(seed)
    eta = np.r_[rng.normal(size=3), rng.uniform(-1.2, 1.2, 3)]
    nu = rng.normal(size=6)
    etadot = J6(eta) @ nu
    h = 1e-6
    fd = (J6(eta + h * etadot) - J6(eta - h * etadot)) / (2 * h)
    np.testing.assert_allclose(J6dot(eta, nu), fd, atol=1e-7, rtol=1e-6)


def test_r3dot_matches_finite_difference():
    psi, r = 0.7, -0.4
    R0, R1, Rm, Rd = (np.zeros((3, 3)) for _ in range(4))
    h = 1e-6
    R3_into(psi + h * r, R1)
    R3_into(psi - h * r, Rm)
    R3dot_into(psi, r, Rd)
    np.testing.assert_allclose(Rd, (R1 - Rm) / (2 * h), atol=1e-9)


@pytest.mark.parametrize("a,expected", [(0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi),
                                        (3 * math.pi, math.pi), (2 * math.pi + 0.1, 0.1), (-0.1, -0.1),
                                        (-2 * math.pi - 0.1, -0.1)])
def test_wrap_pi(a, expected):
    assert wrap_pi(a) == pytest.approx(expected, abs=1e-12)
