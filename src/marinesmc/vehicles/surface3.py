"""3-DOF surface vessel in the horizontal plane: the vehicle structure ``surface3`` (Cybership II).

eta = [x, y, psi] (NED; m, rad), nu = [u, v, r] (body; m/s, rad/s), u = tau = [X, Y, N] (N, N*m), so
B_u = I. M is the 3x3 rigid-body plus added mass with the x_g coupling, C(nu) Fossen's 3-DOF form from
M, and D(nu) the nonlinear damping of Skjetne, Smogeli & Fossen 2004 (linear, |.|-quadratic and cubic
surge terms, Fossen 2021 eq. 6.110). No restoring forces: the vessel floats in the plane.

Sign convention (SNAME): X_u < 0, X_udot < 0, ...; X_uu is X_{|u|u}, Y_rv is Y_{|r|v}.
Sources: ``shared/spec/vehicles.md`` (section b).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from ..kinematics import R3_into, R3dot_into
from .base import (
    MX_C,
    MX_D,
    MX_J,
    MX_JDOT,
    MX_JINV,
    NEED_CD,
    NEED_G,
    NEED_JDOT,
    S_ETA,
    S_NU,
    S_W1,
    S_W2,
    VC_G,
    VC_JDOT_NU,
    VC_N,
    ModelInfo,
    VehicleStructure,
    check_mass_matrix,
    register_vehicle,
    rk4,
)

N = 3

# ---- packed parameters -----------------------------------------------------------------------------
S3_M = 0  # 3x3 M
S3_MINV = 9
S3_D = 18  # X_u, X_uu, X_uuu, Y_v, Y_vv, Y_rv, Y_r, Y_vr, Y_rr, N_v, N_vv, N_rv, N_r, N_vr, N_rr
S3_LEN = 33

# ---- parameter sets --------------------------------------------------------------------------------
_CS2_TAN2025 = {
    # Tan et al. 2025 Table 2 magnitudes with Skjetne 2004 signs; missing yaw terms from Skjetne.
    "m": 23.8, "Iz": 1.76, "xg": 0.046,
    "X_udot": -2.0, "Y_vdot": -10.0, "Y_rdot": 0.0, "N_vdot": 0.0, "N_rdot": -1.0,
    "X_u": -0.7225, "X_uu": -1.3274, "X_uuu": -5.8664,
    "Y_v": -0.8612, "Y_vv": -36.2823, "Y_rv": -0.805, "Y_r": -0.1079, "Y_vr": -0.845, "Y_rr": -3.450,
    "N_v": 0.1052, "N_vv": 5.0437, "N_rv": 0.130, "N_r": -1.900, "N_vr": 0.080, "N_rr": -0.750,
}

_CS2_SKJETNE2004 = {
    # Skjetne, Smogeli & Fossen 2004 (MIC 25(1)), via two public implementations (vehicles.md b).
    "m": 23.8, "Iz": 1.760, "xg": 0.046,
    "X_udot": -2.0, "Y_vdot": -10.0, "Y_rdot": 0.0, "N_vdot": 0.0, "N_rdot": -1.0,
    "X_u": -0.72253, "X_uu": -1.32742, "X_uuu": -5.86643,
    "Y_v": -0.88965, "Y_vv": -36.47287, "Y_rv": -0.805, "Y_r": -7.250, "Y_vr": -0.845, "Y_rr": -3.450,
    "N_v": 0.03130, "N_vv": 3.95645, "N_rv": 0.130, "N_r": -1.900, "N_vr": 0.080, "N_rr": -0.750,
}

_CS2_SCALABLE = tuple(k for k in _CS2_TAN2025 if k != "xg")

MODELS = {
    "cybership2": ModelInfo(
        name="cybership2", structure="surface3",
        description="Cybership II 3-DOF surface vessel (Tan 2025 magnitudes, Skjetne 2004 signs)",
        variants={"tan2025": _CS2_TAN2025, "skjetne2004": _CS2_SKJETNE2004}, default_variant="tan2025",
        dof=("x", "y", "psi"), dof_units=("m", "m", "rad"),
        vel=("u", "v", "r"), vel_units=("m/s", "m/s", "rad/s"),
        inputs=("X", "Y", "N"), input_units=("N", "N", "N*m"),
        angles=(False, False, True), scalable=_CS2_SCALABLE,
    ),
}

_D_NAMES = ("X_u", "X_uu", "X_uuu", "Y_v", "Y_vv", "Y_rv", "Y_r", "Y_vr", "Y_rr",
            "N_v", "N_vv", "N_rv", "N_r", "N_vr", "N_rr")


def pack(p: dict[str, float], options: dict[str, Any]) -> np.ndarray:
    """Float64 parameter array (layout S3_* above) of a parameter dict."""
    m = p["m"]
    M = np.array(
        [
            [m - p["X_udot"], 0.0, 0.0],
            [0.0, m - p["Y_vdot"], m * p["xg"] - p["Y_rdot"]],
            [0.0, m * p["xg"] - p["N_vdot"], p["Iz"] - p["N_rdot"]],
        ]
    )
    out = np.zeros(S3_LEN)
    out[S3_M:S3_M + 9] = M.ravel()
    out[S3_MINV:S3_MINV + 9] = np.linalg.inv(M).ravel()
    out[S3_D:S3_D + 15] = [p[k] for k in _D_NAMES]
    return out


def constants(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M, B_u) of a packed vehicle."""
    return p[S3_M:S3_M + 9].reshape(3, 3).copy(), np.eye(3)


# ---- model terms -----------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _cd_mul(p: np.ndarray, nu: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = (C(nu) + D(nu)) v."""
    u, vv, r = nu[0], nu[1], nu[2]
    c13 = -p[S3_M + 4] * vv - p[S3_M + 5] * r
    c23 = p[S3_M + 0] * u
    c = p[S3_D:S3_D + 15]
    d11 = -c[0] - c[1] * abs(u) - c[2] * u * u
    d22 = -c[3] - c[4] * abs(vv) - c[5] * abs(r)
    d23 = -c[6] - c[7] * abs(vv) - c[8] * abs(r)
    d32 = -c[9] - c[10] * abs(vv) - c[11] * abs(r)
    d33 = -c[12] - c[13] * abs(vv) - c[14] * abs(r)
    out[0] = c13 * v[2] + d11 * v[0]
    out[1] = c23 * v[2] + d22 * v[1] + d23 * v[2]
    out[2] = -c13 * v[0] - c23 * v[1] + d32 * v[1] + d33 * v[2]


@njit(cache=True)
def _coriolis_damping(p: np.ndarray, nu: np.ndarray, C: np.ndarray, D: np.ndarray) -> None:
    """C(nu) (skew-symmetric) and D(nu) as matrices (the same terms as _cd_mul)."""
    m11 = p[S3_M + 0]
    m22 = p[S3_M + 4]
    m23 = p[S3_M + 5]
    c13 = -m22 * nu[1] - m23 * nu[2]
    c23 = m11 * nu[0]
    for i in range(3):
        for j in range(3):
            C[i, j] = 0.0
            D[i, j] = 0.0
    C[0, 2] = c13
    C[1, 2] = c23
    C[2, 0] = -c13
    C[2, 1] = -c23
    c = p[S3_D:S3_D + 15]
    u, v, r = nu[0], nu[1], nu[2]
    D[0, 0] = -c[0] - c[1] * abs(u) - c[2] * u * u
    D[1, 1] = -c[3] - c[4] * abs(v) - c[5] * abs(r)
    D[1, 2] = -c[6] - c[7] * abs(v) - c[8] * abs(r)
    D[2, 1] = -c[9] - c[10] * abs(v) - c[11] * abs(r)
    D[2, 2] = -c[12] - c[13] * abs(v) - c[14] * abs(r)


# ---- the structure's kernels (see marinesmc.vehicles.base) -----------------------------------------
@njit(cache=True)
def deriv(p, ep, t, x, u, d, dx, J, S):
    """dx = d/dt [eta, nu] at time t under input u and disturbance d (body frame); J, S: scratch."""
    eta, nu, w1, w2 = S[S_ETA], S[S_NU], S[S_W1], S[S_W2]
    for i in range(N):
        eta[i] = x[i]
        nu[i] = x[N + i]
    R3_into(eta[2], J)
    for i in range(N):
        s = 0.0
        for j in range(N):
            s += J[i, j] * nu[j]
        dx[i] = s
    _cd_mul(p, nu, nu, w1)
    for i in range(N):
        w2[i] = u[i] + d[i] - w1[i]
    for i in range(N):
        s = 0.0
        for j in range(N):
            s += p[S3_MINV + i * N + j] * w2[j]
        dx[N + i] = s


@njit(cache=True, inline="always")
def to_body(x, tau, J, d):
    """d = R(psi)^T tau: an earth-frame force in the body frame (J: scratch)."""
    R3_into(x[2], J)
    for i in range(N):
        s = 0.0
        for l in range(N):
            s += J[l, i] * tau[l]
        d[i] = s


@njit(cache=True, inline="always")
def attitude_ok(x_old, x_new):
    """A yaw angle has no singularity."""
    return True


@njit(cache=True)
def rk4_step(p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J):
    return rk4(deriv, to_body, attitude_ok, N, p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J)


@njit(cache=True, inline="always")
def _kin(psi, J, Ji):
    R3_into(psi, J)
    for i in range(3):
        for j in range(3):
            Ji[i, j] = J[j, i]


@njit(cache=True)
def model(p, eta, nu, need, MX, VC):
    J = MX[MX_J]
    _kin(eta[2], J, MX[MX_JINV])
    _cd_mul(p, nu, nu, VC[VC_N])
    u, v, r = nu[0], nu[1], nu[2]
    c, s = J[0, 0], J[1, 0]
    jd = VC[VC_JDOT_NU]
    jd[0] = r * (-s * u - c * v)
    jd[1] = r * (c * u - s * v)
    jd[2] = 0.0
    if need & NEED_JDOT:
        R3dot_into(eta[2], nu[2], MX[MX_JDOT])
    if need & NEED_CD:
        _coriolis_damping(p, nu, MX[MX_C], MX[MX_D])
    if need & NEED_G:
        for i in range(N):
            VC[VC_G, i] = 0.0


@njit(cache=True)
def kinematics(eta, MX):
    _kin(eta[2], MX[MX_J], MX[MX_JINV])


@njit(cache=True)
def truth(p, ep, t, x, tau, earth, d, S, J):
    """The disturbance at x in the body frame (tau, earth frame where ``earth``); no water field."""
    if earth:
        to_body(x, tau, J, d)
    else:
        for i in range(N):
            d[i] = tau[i]


STRUCTURE = register_vehicle(VehicleStructure(
    name="surface3", n=N, module=__name__, models=MODELS, pack=pack, constants=constants, check=check_mass_matrix,
    rk4_step=rk4_step, model=model, kinematics=kinematics, truth=truth, body_frame=True, water=False, pitch=-1,
))
