"""Kinematics in Fossen's notation (compiled with numba).

Frames (Fossen/SNAME): earth frame NED (x north, y east, z down); body frame x forward,
y starboard, z down. Euler angles zyx (roll phi, pitch theta, yaw psi) in radians.

``eta = [x, y, z, phi, theta, psi]`` (m, rad), earth-fixed pose;
``nu = [u, v, w, p, q, r]`` (m/s, rad/s), body-fixed velocity;
``eta_dot = J(eta) nu`` with ``J = blkdiag(Rzyx, Tzyx)``.

Every function here is a small pure function on floats and arrays so that the closed loop
can call it per step. Functions ending in ``_into`` write into a preallocated output.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: smallest |cos(theta)| accepted before the zyx Euler representation is declared singular
EULER_SINGULAR_COS = 1e-6


@njit(cache=True)
def Smtrx(a: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix S(a) with S(a) b = a x b (cross product)."""
    S = np.zeros((3, 3))
    S[0, 1] = -a[2]
    S[0, 2] = a[1]
    S[1, 0] = a[2]
    S[1, 2] = -a[0]
    S[2, 0] = -a[1]
    S[2, 1] = a[0]
    return S


@njit(cache=True)
def Rzyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """Rotation matrix body -> NED for zyx Euler angles (rad)."""
    R = np.zeros((3, 3))
    rzyx_into(phi, theta, psi, R)
    return R


@njit(cache=True, inline="always", _nrt=False)
def rzyx_into(phi: float, theta: float, psi: float, R: np.ndarray) -> None:
    """Fill the 3x3 R with the zyx Euler rotation body -> NED for roll phi, pitch theta, yaw psi (rad)."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    R[0, 0] = cpsi * cth
    R[0, 1] = -spsi * cphi + cpsi * sth * sphi
    R[0, 2] = spsi * sphi + cpsi * cphi * sth
    R[1, 0] = spsi * cth
    R[1, 1] = cpsi * cphi + sphi * sth * spsi
    R[1, 2] = -cpsi * sphi + sth * spsi * cphi
    R[2, 0] = -sth
    R[2, 1] = cth * sphi
    R[2, 2] = cth * cphi


@njit(cache=True)
def Tzyx(phi: float, theta: float) -> np.ndarray:
    """Euler-angle rate transform: [phi_dot, theta_dot, psi_dot] = Tzyx [p, q, r].

    Singular at theta = +-pi/2 (cos(theta) = 0).
    """
    T = np.zeros((3, 3))
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    T[0, 0] = 1.0
    T[0, 1] = sphi * sth / cth
    T[0, 2] = cphi * sth / cth
    T[1, 1] = cphi
    T[1, 2] = -sphi
    T[2, 1] = sphi / cth
    T[2, 2] = cphi / cth
    return T


@njit(cache=True, inline="always", _nrt=False)
def J6_into(eta: np.ndarray, J: np.ndarray) -> None:
    """Fill the 6x6 J(eta) = blkdiag(Rzyx, Tzyx) (eta_dot = J nu)."""
    phi, theta, psi = eta[3], eta[4], eta[5]
    J6_trig_into(math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi), J)


@njit(cache=True, inline="always", _nrt=False)
def J6_trig_into(cphi: float, sphi: float, cth: float, sth: float, cpsi: float, spsi: float, J: np.ndarray) -> None:
    """Fill the 6x6 J(eta) = blkdiag(Rzyx, Tzyx) from the cosines and sines of roll phi, pitch theta and yaw
    psi (dimensionless), for a caller that needs them itself (e.g. the restoring forces at the same pose)."""
    for i in range(6):
        for j in range(6):
            J[i, j] = 0.0
    J[0, 0] = cpsi * cth
    J[0, 1] = -spsi * cphi + cpsi * sth * sphi
    J[0, 2] = spsi * sphi + cpsi * cphi * sth
    J[1, 0] = spsi * cth
    J[1, 1] = cpsi * cphi + sphi * sth * spsi
    J[1, 2] = -cpsi * sphi + sth * spsi * cphi
    J[2, 0] = -sth
    J[2, 1] = cth * sphi
    J[2, 2] = cth * cphi
    J[3, 3] = 1.0
    J[3, 4] = sphi * sth / cth
    J[3, 5] = cphi * sth / cth
    J[4, 4] = cphi
    J[4, 5] = -sphi
    J[5, 4] = sphi / cth
    J[5, 5] = cphi / cth


@njit(cache=True)
def J6(eta: np.ndarray) -> np.ndarray:
    """6x6 kinematic transform J(eta) (eta_dot = J nu)."""
    J = np.zeros((6, 6))
    J6_into(eta, J)
    return J


@njit(cache=True, _nrt=False)
def J6dot_into(eta: np.ndarray, nu: np.ndarray, Jd: np.ndarray) -> None:
    """Fill dJ/dt for the 6-DOF J(eta), analytic.

    Translational block: d/dt Rzyx = Rzyx S(omega), omega = [p, q, r].
    Rotational block: d/dt Tzyx = dT/dphi * phi_dot + dT/dtheta * theta_dot with
    (phi_dot, theta_dot) the first two rows of Tzyx omega.
    """
    phi, theta, psi = eta[3], eta[4], eta[5]
    p, q, r = nu[3], nu[4], nu[5]
    for i in range(6):
        for j in range(6):
            Jd[i, j] = 0.0
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    R00 = cpsi * cth
    R01 = -spsi * cphi + cpsi * sth * sphi
    R02 = spsi * sphi + cpsi * cphi * sth
    R10 = spsi * cth
    R11 = cpsi * cphi + sphi * sth * spsi
    R12 = -cpsi * sphi + sth * spsi * cphi
    R20 = -sth
    R21 = cth * sphi
    R22 = cth * cphi
    # R S(w), S(w) = [[0,-r,q],[r,0,-p],[-q,p,0]]
    Jd[0, 0] = R01 * r - R02 * q
    Jd[0, 1] = -R00 * r + R02 * p
    Jd[0, 2] = R00 * q - R01 * p
    Jd[1, 0] = R11 * r - R12 * q
    Jd[1, 1] = -R10 * r + R12 * p
    Jd[1, 2] = R10 * q - R11 * p
    Jd[2, 0] = R21 * r - R22 * q
    Jd[2, 1] = -R20 * r + R22 * p
    Jd[2, 2] = R20 * q - R21 * p
    tth = sth / cth
    sec2 = 1.0 / (cth * cth)
    phid = p + sphi * tth * q + cphi * tth * r
    thd = cphi * q - sphi * r
    Jd[3, 4] = cphi * tth * phid + sphi * sec2 * thd
    Jd[3, 5] = -sphi * tth * phid + cphi * sec2 * thd
    Jd[4, 4] = -sphi * phid
    Jd[4, 5] = -cphi * phid
    Jd[5, 4] = cphi / cth * phid + sphi * sth * sec2 * thd
    Jd[5, 5] = -sphi / cth * phid + cphi * sth * sec2 * thd


@njit(cache=True)
def J6dot(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """6x6 time derivative of J(eta) along the motion nu."""
    Jd = np.zeros((6, 6))
    J6dot_into(eta, nu, Jd)
    return Jd


@njit(cache=True, inline="always", _nrt=False)
def R3_into(psi: float, R: np.ndarray) -> None:
    """Fill the 3-DOF (horizontal-plane) rotation R(psi), [x_dot, y_dot, psi_dot] = R nu."""
    c, s = math.cos(psi), math.sin(psi)
    R[0, 0] = c
    R[0, 1] = -s
    R[0, 2] = 0.0
    R[1, 0] = s
    R[1, 1] = c
    R[1, 2] = 0.0
    R[2, 0] = 0.0
    R[2, 1] = 0.0
    R[2, 2] = 1.0


@njit(cache=True, _nrt=False)
def R3dot_into(psi: float, r: float, Rd: np.ndarray) -> None:
    """Fill dR(psi)/dt = R(psi) S(r) for the 3-DOF rotation, r the yaw rate (rad/s)."""
    c, s = math.cos(psi), math.sin(psi)
    Rd[0, 0] = -s * r
    Rd[0, 1] = -c * r
    Rd[0, 2] = 0.0
    Rd[1, 0] = c * r
    Rd[1, 1] = -s * r
    Rd[1, 2] = 0.0
    Rd[2, 0] = 0.0
    Rd[2, 1] = 0.0
    Rd[2, 2] = 0.0


@njit(cache=True, inline="always", _nrt=False)
def wrap_pi(a: float) -> float:
    """Wrap an angle (rad) to (-pi, pi]."""
    two_pi = 2.0 * math.pi
    w = a + math.pi
    w = w - two_pi * math.floor(w / two_pi)
    if w <= 0.0:
        w += two_pi
    return w - math.pi


def quaternion_zyx(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions (x, y, z, w) of Rz(yaw) Ry(pitch) Rx(roll), angles in rad (arrays or
    numbers; plain numpy, for I/O: MAVLink's ODOMETRY, ROS messages)."""
    roll, pitch, yaw = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (roll, pitch, yaw))
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.column_stack([
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ])


def euler_zyx(q: np.ndarray) -> np.ndarray:
    """(n, 3) roll, pitch, yaw (rad) of (n, 4) quaternions (x, y, z, w), normalised first: the inverse of
    :func:`quaternion_zyx`."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.column_stack([roll, pitch, yaw])
