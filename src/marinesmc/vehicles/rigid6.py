"""6-DOF rigid body (ROV, AUV) in Fossen's form: the vehicle structure ``rigid6``.

eta = [x, y, z, phi, theta, psi] (NED, zyx Euler angles; m, rad), nu = [u, v, w, p, q, r] (body; m/s,
rad/s), u = tau, the body wrench (N, N*m), so B_u = I. M = M_RB + M_A (inertia about the origin by the
parallel-axis theorem, Fossen 2021 eq. 3.44), C(nu) from M (Fossen Thm 3.2), D(nu) = diag(D_l + D_q |nu|)
evaluated at the velocity relative to the water, g(eta) Fossen eq. 4.6. In a water velocity field
(``environment``) the plant also feels the Froude-Krylov and added-mass force of the accelerating water.

Sign convention (SNAME): hydrodynamic derivatives keep their physical sign (X_u < 0, X_udot < 0), so
M_A = -diag(X_udot, ...) and D = -diag(X_u + X_uu |u|, ...) are positive; X_uu stands for X_{u|u|}.
Sources: ``docs/reproductions/vehicles.md`` (sections a and c).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from marinesmc.errors import ScenarioError
from marinesmc.kinematics import J6_into, J6_trig_into, J6dot_into
from marinesmc.vehicles.base import (
    MX_C,
    MX_D,
    MX_J,
    MX_JDOT,
    MX_JINV,
    NEED_CD,
    NEED_G,
    NEED_JDOT,
    S_AW,
    S_ETA,
    S_F,
    S_NU,
    S_NUR,
    S_VW,
    S_W1,
    S_W2,
    S_X0,
    VC_G,
    VC_JDOT_NU,
    VC_N,
    ModelInfo,
    VehicleStructure,
    check_mass_matrix,
    is_symmetric,
    matvec,
    matvec_t,
    packed_matvec,
    param_array,
    register_vehicle,
    rk4,
)

N = 6

# ---- packed parameters -----------------------------------------------------------------------------
R6_M = 0  # 6x6 mass matrix M = M_RB + M_A (row-major)
R6_MINV = 36  # its inverse
R6_MC = 72  # 6x6 matrix whose Fossen Coriolis form gives C(nu) (normally = M)
R6_DL = 108  # 6 linear damping coefficients (positive, = -X_u, ...)
R6_DQ = 114  # 6 quadratic damping coefficients (positive, = -X_u|u|, ...)
R6_W = 120  # weight (N)
R6_B = 121  # buoyancy (N)
R6_RG = 122  # centre of gravity (3, body, m)
R6_RB = 125  # centre of buoyancy (3, body, m)
R6_DIAG = 128  # 1.0 if M and MC are both diagonal (then only their diagonals are used)
R6_DLM = 129  # 6x6 linear damping matrix D_l (positive definite part; row-major)
R6_DQM = 165  # 6x6 quadratic damping matrix D_q, acting on |nu| * nu elementwise
R6_DDIAG = 201  # 1.0 if D_l and D_q are diagonal (then R6_DL, R6_DQ are used)
R6_G = 202  # gravity (m/s^2)
R6_MCRB = 203  # 6x6: the part of R6_MC from the rigid body (C_RB from it, at nu)
R6_MCA = 239  # 6x6: the part from the added mass (C_A from it, at the relative velocity nu_r)
R6_MAM = 275  # 6x6 added mass M_A (its force on the water's acceleration)
R6_LEN = 311

# ---- parameter sets --------------------------------------------------------------------------------
_ZHOU2024 = {
    # Zhou & Mu 2024, Table 1 (docs/reproductions/vehicles.md, section a). Origin at CG; CB 5 cm above CG
    # (A-3 assumption).
    "m": 23.5, "Ix": 10.13, "Iy": 16.48, "Iz": 17.52,
    "X_udot": -17.25, "Y_vdot": -20.22, "Z_wdot": -22.73,
    "K_pdot": -2.65, "M_qdot": -1.23, "N_rdot": -6.23,
    "X_u": -36.27, "Y_v": -43.72, "Z_w": -105.29, "K_p": -7.86, "M_q": -8.16, "N_r": -10.21,
    "X_uu": -9.44, "Y_vv": -13.53, "Z_ww": -35.62, "K_pp": -10.65, "M_qq": -9.23, "N_rr": -102.32,
    "g": 9.81, "xG": 0.0, "yG": 0.0, "zG": 0.0, "xB": 0.0, "yB": 0.0, "zB": -0.05,
}

_VONBENZON2022 = {
    # BlueROV2 Heavy, von Benzon et al. 2022 Table A1 (docs/reproductions/vehicles.md, section c).
    # K_pdot: 0.189 (not 0.1858).
    "m": 13.5, "volume": 0.0134, "rho": 1000.0, "g": 9.82,
    "Ix": 0.26, "Iy": 0.23, "Iz": 0.37,
    "X_udot": -6.36, "Y_vdot": -7.12, "Z_wdot": -18.68,
    "K_pdot": -0.189, "M_qdot": -0.135, "N_rdot": -0.222,
    "X_u": -13.7, "Y_v": 0.0, "Z_w": -33.0, "K_p": 0.0, "M_q": -0.8, "N_r": 0.0,
    "X_uu": -141.0, "Y_vv": -217.0, "Z_ww": -190.0, "K_pp": -1.19, "M_qq": -0.47, "N_rr": -1.5,
    "xG": 0.0, "yG": 0.0, "zG": 0.0, "xB": 0.0, "yB": 0.0, "zB": -0.01,
}

_WU2018 = {
    # BlueROV2 (Wu 2018 via the OsloMet Heavy Simulink model): docs/reproductions/vehicles.md, section c,
    # "alternative set".
    "m": 11.5, "W": 112.8, "B": 114.8, "g": 9.81,
    "Ix": 0.16, "Iy": 0.16, "Iz": 0.16,
    "X_udot": -5.5, "Y_vdot": -12.7, "Z_wdot": -14.57,
    "K_pdot": -0.12, "M_qdot": -0.12, "N_rdot": -0.12,
    "X_u": -4.03, "Y_v": -6.22, "Z_w": -5.18, "K_p": -0.07, "M_q": -0.07, "N_r": -0.07,
    "X_uu": -18.18, "Y_vv": -21.66, "Z_ww": -36.99, "K_pp": -1.55, "M_qq": -1.55, "N_rr": -1.55,
    "xG": 0.0, "yG": 0.0, "zG": 0.02, "xB": 0.0, "yB": 0.0, "zB": 0.0,
}

_R6_SCALABLE = (
    "m", "Ix", "Iy", "Iz", "X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot",
    "X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r", "X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr",
)
_DOF = dict(
    dof=("x", "y", "z", "phi", "theta", "psi"), dof_units=("m", "m", "m", "rad", "rad", "rad"),
    vel=("u", "v", "w", "p", "q", "r"), vel_units=("m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"),
    inputs=("X", "Y", "Z", "K", "M", "N"), input_units=("N", "N", "N", "N*m", "N*m", "N*m"),
    angles=(False, False, False, True, True, True), scalable=_R6_SCALABLE, extra_params=("W", "B"),
)
MODELS = {
    "zhou2024_rov": ModelInfo(
        name="zhou2024_rov", structure="rigid6",
        description="6-DOF ROV of Zhou & Mu 2024 (Table 1), diagonal M, W = B",
        variants={"zhou2024": _ZHOU2024}, default_variant="zhou2024",
        # 'printed': rotational block of C uses the rigid-body inertias only (paper eq. 7 as printed)
        options={"coriolis": ("printed", "fossen")}, **_DOF,
    ),
    "bluerov2_heavy": ModelInfo(
        name="bluerov2_heavy", structure="rigid6",
        description="BlueROV2 Heavy 6-DOF rigid body (von Benzon et al. 2022; Wu 2018 alternative)",
        variants={"vonbenzon2022": _VONBENZON2022, "wu2018": _WU2018}, default_variant="vonbenzon2022",
        options={"coriolis": ("fossen",)}, **_DOF,
    ),
}


#: the parameters of the generic model ``fossen6`` (a vehicle described entirely by data)
FOSSEN6_PARAMS = ("m", "I_g", "r_g", "r_b", "M_A", "D_l", "D_q", "W", "B", "volume", "rho", "g")
MODELS["fossen6"] = ModelInfo(
    name="fossen6", structure="rigid6",
    description="any 6-DOF rigid body from data: m, I_g (3x3, about CG), r_g, r_b, W and B (or volume and rho), "
                "M_A, D_l, D_q (6x6, or 6 for a diagonal); from a vehicle file or vehicle.params",
    variants={"data": {}}, default_variant="data",
    options={"coriolis": ("fossen", "printed"), "buoyancy": ("given", "neutral")},
    **{**_DOF, "scalable": ("m", "I_g", "M_A", "D_l", "D_q"), "extra_params": FOSSEN6_PARAMS,
       "matrix_params": ("I_g", "r_g", "r_b", "M_A", "D_l", "D_q")},
)


def prepare(model: str, p: dict[str, Any], options: dict[str, Any], prefix: str) -> dict[str, Any]:
    """The parameters of a model checked and normalised: for ``fossen6`` every matrix present with its
    shape (a 6-vector is a diagonal), I_g and M symmetric positive definite, D_l and D_q dissipative
    (symmetric parts positive semidefinite), and B or volume and rho given, or ``options.buoyancy =
    "neutral"`` (B = W, also when a mismatch scales the mass). Named models pass."""
    if model != "fossen6":
        return p
    out: dict[str, Any] = {}
    m = p.get("m")
    if not isinstance(m, int | float) or not m > 0:
        raise ScenarioError(f"{prefix}.m", "required by fossen6: the mass (kg), > 0")
    out["m"] = float(m)
    out["I_g"] = param_array(p, "I_g", (3, 3), prefix, "fossen6", diag_ok=True)
    out["r_g"] = param_array(p, "r_g", (3,), prefix, "fossen6")
    out["r_b"] = param_array(p, "r_b", (3,), prefix, "fossen6")
    for k in ("M_A", "D_l", "D_q"):
        out[k] = param_array(p, k, (6, 6), prefix, "fossen6", diag_ok=True)
    for k in ("W", "B", "volume", "rho", "g"):
        if k in p:
            v = p[k]
            if not isinstance(v, int | float) or not v > 0:
                raise ScenarioError(f"{prefix}.{k}", "must be a number > 0")
            out[k] = float(v)
    out.setdefault("g", 9.81)
    if "W" in out and abs(out["W"] - out["m"] * out["g"]) > 1e-3 * out["W"]:  # published sets round W
        raise ScenarioError(f"{prefix}.W", f"W = {out['W']:g} N is not m g = {out['m'] * out['g']:g} N")
    if options.get("buoyancy") == "neutral":
        for k in ("B", "volume", "rho"):
            if k in out:
                raise ScenarioError(f"{prefix}.{k}", "not with options.buoyancy = \"neutral\" (B = W)")
    elif "B" not in out:
        if "volume" not in out or "rho" not in out:
            raise ScenarioError(f"{prefix}.B", "fossen6 needs the buoyancy B (N), or volume (m^3) and rho "
                                "(kg/m^3), or options.buoyancy = \"neutral\"")
        out["B"] = out["rho"] * out["g"] * out["volume"]
    if not is_symmetric(out["I_g"]) or not np.all(np.linalg.eigvalsh(out["I_g"]) > 0):
        raise ScenarioError(f"{prefix}.I_g", "the inertia tensor must be symmetric positive definite")
    if not is_symmetric(out["M_A"]):
        raise ScenarioError(f"{prefix}.M_A", "the added-mass matrix must be symmetric (M = M_RB + M_A is)")
    for k in ("D_l", "D_q"):
        d = out[k]
        if np.any(np.diag(d) < 0) or np.min(np.linalg.eigvalsh(0.5 * (d + d.T))) < -1e-12 * max(1.0, np.abs(d).max()):
            raise ScenarioError(f"{prefix}.{k}", "negative damping: the symmetric part must be positive "
                                "semidefinite (positive signs, D = -[X_u, ...])")
    return out


def _fossen6_matrices(p: dict[str, Any]) -> tuple:
    """(m, r_g, r_b, I_g, M_A, D_l, D_q) of a parameter dict, named SNAME coefficients or fossen6 data."""
    if "I_g" in p:
        return (p["m"], np.asarray(p["r_g"], float), np.asarray(p["r_b"], float), np.asarray(p["I_g"], float),
                np.asarray(p["M_A"], float), np.asarray(p["D_l"], float), np.asarray(p["D_q"], float))
    rg = np.array([p["xG"], p["yG"], p["zG"]])
    rb = np.array([p["xB"], p["yB"], p["zB"]])
    Io = np.diag([p["Ix"], p["Iy"], p["Iz"]])
    M_A = -np.diag([p[k] for k in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot")])
    Dl = -np.diag([p[k] for k in ("X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r")])
    Dq = -np.diag([p[k] for k in ("X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr")])
    return p["m"], rg, rb, Io, M_A, Dl, Dq


def pack(p: dict[str, Any], options: dict[str, Any]) -> np.ndarray:
    """Float64 parameter array (layout R6_* above) of a parameter dict and the options."""
    m, rg, rb, Io, M_A, DlM, DqM = _fossen6_matrices(p)
    M = _m_rb(m, rg, Io) + M_A  # (the same sum as M_RB + M_A below, to the bit)
    M_RB = _m_rb(m, rg, Io)
    if options.get("coriolis") == "printed":
        # Zhou & Mu 2024 eq. 7 as printed: translational block with added mass, rotational
        # block with rigid-body inertias only (diagonals).
        MC = np.diag([m + M_A[0, 0], m + M_A[1, 1], m + M_A[2, 2], Io[0, 0], Io[1, 1], Io[2, 2]])
        MC_RB = np.diag([m, m, m, Io[0, 0], Io[1, 1], Io[2, 2]])
        MC_A = np.diag([M_A[0, 0], M_A[1, 1], M_A[2, 2], 0.0, 0.0, 0.0])
    else:
        MC, MC_RB, MC_A = M, M_RB, M_A
    Dl = np.diag(DlM).copy()
    Dq = np.diag(DqM).copy()
    if "W" in p:
        W = p["W"]
    else:
        W = m * p["g"]
    if "B" in p:
        B = p["B"]
    elif "volume" in p:
        B = p["rho"] * p["g"] * p["volume"]
    else:
        B = W
    out = np.zeros(R6_LEN)
    out[R6_M:R6_M + 36] = M.ravel()
    out[R6_MINV:R6_MINV + 36] = np.linalg.inv(M).ravel()
    out[R6_MC:R6_MC + 36] = MC.ravel()
    out[R6_DL:R6_DL + 6] = Dl
    out[R6_DQ:R6_DQ + 6] = Dq
    out[R6_W] = W
    out[R6_B] = B
    out[R6_RG:R6_RG + 3] = rg
    out[R6_RB:R6_RB + 3] = rb
    diag = not np.any(M - np.diag(np.diag(M))) and not np.any(MC - np.diag(np.diag(MC)))
    out[R6_DIAG] = 1.0 if diag else 0.0
    out[R6_DLM:R6_DLM + 36] = DlM.ravel()
    out[R6_DQM:R6_DQM + 36] = DqM.ravel()
    ddiag = not np.any(DlM - np.diag(Dl)) and not np.any(DqM - np.diag(Dq))
    out[R6_DDIAG] = 1.0 if ddiag else 0.0
    out[R6_G] = p["g"] if "g" in p else 9.81
    out[R6_MCRB:R6_MCRB + 36] = MC_RB.ravel()
    out[R6_MCA:R6_MCA + 36] = MC_A.ravel()
    out[R6_MAM:R6_MAM + 36] = M_A.ravel()
    return out


def _m_rb(m: float, rg: np.ndarray, Io: np.ndarray) -> np.ndarray:
    """M_RB about the body origin from the mass, the CG and the inertia about the CG (parallel-axis
    theorem, Fossen eq. 3.44)."""
    S = np.array([[0, -rg[2], rg[1]], [rg[2], 0, -rg[0]], [-rg[1], rg[0], 0]])
    out = np.zeros((6, 6))
    out[:3, :3] = m * np.eye(3)
    out[:3, 3:] = -m * S
    out[3:, :3] = m * S
    out[3:, 3:] = Io - m * S @ S
    return out


def constants(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M, B_u) of a packed vehicle."""
    return p[R6_M:R6_M + 36].reshape(6, 6).copy(), np.eye(6)


# ---- model terms -----------------------------------------------------------------------------------
@njit(cache=True, _nrt=False)
def _dot6(p: np.ndarray, off: int, x: np.ndarray) -> float:
    return (p[off] * x[0] + p[off + 1] * x[1] + p[off + 2] * x[2] + p[off + 3] * x[3] + p[off + 4] * x[4]
            + p[off + 5] * x[5])


@njit(cache=True, _nrt=False)
def _mc_nu(p: np.ndarray, nu: np.ndarray) -> tuple:
    """a = M_C nu (the momentum whose cross products give C(nu) nu)."""
    if p[R6_DIAG] != 0.0:
        return (p[R6_MC] * nu[0], p[R6_MC + 7] * nu[1], p[R6_MC + 14] * nu[2], p[R6_MC + 21] * nu[3],
                p[R6_MC + 28] * nu[4], p[R6_MC + 35] * nu[5])
    return (_dot6(p, R6_MC, nu), _dot6(p, R6_MC + 6, nu), _dot6(p, R6_MC + 12, nu), _dot6(p, R6_MC + 18, nu),
            _dot6(p, R6_MC + 24, nu), _dot6(p, R6_MC + 30, nu))


@njit(cache=True, _nrt=False)
def _c_mul(p: np.ndarray, nu: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = C(nu) v (Fossen 2011, Thm 3.2): with a = M_C nu split as (a1, a2) and v = (v1, v2),
    C(nu) v = [v2 x a1 ; v1 x a1 + v2 x a2]."""
    a0, a1, a2, a3, a4, a5 = _mc_nu(p, nu)
    _c_from_a(a0, a1, a2, a3, a4, a5, v, out)


@njit(cache=True, _nrt=False)
def _c_from_a(a0, a1, a2, a3, a4, a5, v, out):
    """out = C v of Fossen's Thm 3.2 with a = M_C nu: [w x a1 ; v1 x a1 + w x a2] for v = (v1, w)."""
    v0, v1, v2, w0, w1, w2 = v[0], v[1], v[2], v[3], v[4], v[5]
    out[0] = w1 * a2 - w2 * a1
    out[1] = w2 * a0 - w0 * a2
    out[2] = w0 * a1 - w1 * a0
    out[3] = v1 * a2 - v2 * a1 + w1 * a5 - w2 * a4
    out[4] = v2 * a0 - v0 * a2 + w2 * a3 - w0 * a5
    out[5] = v0 * a1 - v1 * a0 + w0 * a4 - w1 * a3


@njit(cache=True, _nrt=False)
def _damping_row(p: np.ndarray, i: int, v: np.ndarray) -> float:
    """Row i of D(v) v = D_l v + D_q (|v| v) with full matrices."""
    s = 0.0
    for j in range(6):
        s += p[R6_DLM + 6 * i + j] * v[j] + p[R6_DQM + 6 * i + j] * abs(v[j]) * v[j]
    return s


@njit(cache=True, _nrt=False)
def _damping_add(p: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out += D_l v + D_q (|v| v) with full matrices (out of line: the diagonal case is the hot one)."""
    for i in range(6):
        out[i] += _damping_row(p, i, v)


@njit(cache=True, inline="always", _nrt=False)
def _n(p: np.ndarray, nu: np.ndarray, sth: float, cs: float, cc: float, out: np.ndarray, nur: np.ndarray) -> None:
    """C(nu) nu + D(nu_r) nu_r + g(eta), g from s(theta), c(theta)s(phi), c(theta)c(phi); nu_r is the
    velocity relative to the water (= nu without current)."""
    _c_mul(p, nu, nu, out)
    if p[R6_DDIAG] != 0.0:
        for i in range(6):
            out[i] += (p[R6_DL + i] + p[R6_DQ + i] * abs(nur[i])) * nur[i]
    else:
        _damping_add(p, nur, out)
    _g_add(p, sth, cs, cc, out)


@njit(cache=True, _nrt=False)
def _g_add(p: np.ndarray, sth: float, cs: float, cc: float, out: np.ndarray) -> None:
    """out += g(eta) from s(theta), c(theta)s(phi), c(theta)c(phi) (Fossen 2011 eq. 4.6)."""
    W, B = p[R6_W], p[R6_B]
    xg, yg, zg = p[R6_RG], p[R6_RG + 1], p[R6_RG + 2]
    xb, yb, zb = p[R6_RB], p[R6_RB + 1], p[R6_RB + 2]
    out[0] += (W - B) * sth
    out[1] += -(W - B) * cs
    out[2] += -(W - B) * cc
    out[3] += -(yg * W - yb * B) * cc + (zg * W - zb * B) * cs
    out[4] += (zg * W - zb * B) * sth + (xg * W - xb * B) * cc
    out[5] += -(xg * W - xb * B) * cs - (yg * W - yb * B) * sth


@njit(cache=True, _nrt=False)
def restoring(p: np.ndarray, eta: np.ndarray, g: np.ndarray) -> None:
    """g(eta) (Fossen 2011 eq. 4.6) at the earth-frame (NED) pose eta [m, rad]: N, N m (body)."""
    _restoring_trig(p, math.cos(eta[3]), math.sin(eta[3]), math.cos(eta[4]), math.sin(eta[4]), g)


@njit(cache=True, inline="always", _nrt=False)
def _restoring_trig(p: np.ndarray, cphi: float, sphi: float, cth: float, sth: float, g: np.ndarray) -> None:
    """g(eta) (Fossen 2011 eq. 4.6) from the cosines and sines of roll and pitch."""
    W, B = p[R6_W], p[R6_B]
    xg, yg, zg = p[R6_RG], p[R6_RG + 1], p[R6_RG + 2]
    xb, yb, zb = p[R6_RB], p[R6_RB + 1], p[R6_RB + 2]
    g[0] = (W - B) * sth
    g[1] = -(W - B) * cth * sphi
    g[2] = -(W - B) * cth * cphi
    g[3] = -(yg * W - yb * B) * cth * cphi + (zg * W - zb * B) * cth * sphi
    g[4] = (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cphi
    g[5] = -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth


@njit(cache=True, _nrt=False)
def _coriolis_damping(p: np.ndarray, nu: np.ndarray, C: np.ndarray, D: np.ndarray) -> None:
    """C(nu) (skew-symmetric) and D(nu) as matrices."""
    a = _mc_nu(p, nu)
    for i in range(6):
        for j in range(6):
            C[i, j] = 0.0
            D[i, j] = p[R6_DLM + 6 * i + j] + p[R6_DQM + 6 * i + j] * abs(nu[j])
        if p[R6_DDIAG] != 0.0:
            D[i, i] = p[R6_DL + i] + p[R6_DQ + i] * abs(nu[i])
    # -S(a1) in blocks (0,1) and (1,0); -S(a2) in block (1,1)
    for blk in range(3):
        if blk == 0:
            r0, c0, a0 = 0, 3, 0
        elif blk == 1:
            r0, c0, a0 = 3, 0, 0
        else:
            r0, c0, a0 = 3, 3, 3
        x, y, z = a[a0], a[a0 + 1], a[a0 + 2]
        C[r0 + 0, c0 + 1] = z
        C[r0 + 0, c0 + 2] = -y
        C[r0 + 1, c0 + 0] = -z
        C[r0 + 1, c0 + 2] = x
        C[r0 + 2, c0 + 0] = y
        C[r0 + 2, c0 + 1] = -x


@njit(cache=True, _nrt=False)
def _jinv(J: np.ndarray, Ji: np.ndarray) -> None:
    """J^-1 = blkdiag(R^T, T^-1) from J, T^-1 = [[1, 0, J20], [0, J44, J21], [0, J45, J22]]."""
    for i in range(6):
        for j in range(6):
            Ji[i, j] = 0.0
    for i in range(3):
        for j in range(3):
            Ji[i, j] = J[j, i]
    Ji[3, 3] = 1.0
    Ji[3, 5] = J[2, 0]
    Ji[4, 4] = J[4, 4]
    Ji[4, 5] = J[2, 1]
    Ji[5, 4] = J[4, 5]
    Ji[5, 5] = J[2, 2]


@njit(cache=True, _nrt=False)
def _jdot_nu(nu: np.ndarray, J: np.ndarray, out: np.ndarray) -> None:
    """out = J_dot(eta, nu) nu given J (no trig): translational R (w x v); rotational d/dt(T) w with
    c(phi) = J44, s(phi) = -J45, tan(theta), sec(theta) from rows 3 and 5."""
    v0, v1, v2, p, q, r = nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]
    c0 = q * v2 - r * v1
    c1 = r * v0 - p * v2
    c2 = p * v1 - q * v0
    for i in range(3):
        out[i] = J[i, 0] * c0 + J[i, 1] * c1 + J[i, 2] * c2
    cf = J[4, 4]
    sf = -J[4, 5]
    if abs(cf) >= abs(sf):
        tt = J[3, 5] / cf
        sec = J[5, 5] / cf
    else:
        tt = J[3, 4] / sf
        sec = J[5, 4] / sf
    sec2 = sec * sec
    sth = tt / sec
    fd = p + sf * tt * q + cf * tt * r
    td = cf * q - sf * r
    out[3] = (cf * tt * fd + sf * sec2 * td) * q + (-sf * tt * fd + cf * sec2 * td) * r
    out[4] = -sf * fd * q - cf * fd * r
    out[5] = (cf * sec * fd + sf * sth * sec2 * td) * q + (-sf * sec * fd + cf * sth * sec2 * td) * r


# ---- moving water ----------------------------------------------------------------------------------
ENV_NONE = 0
ENV_CURRENT = 1  # uniform current only
ENV_AIRY_PROGRESSIVE = 2  # deep-water Airy wave travelling along +x (earth), plus the current
ENV_AIRY_STANDING = 3  # standing wave with an antinode at x = x_a, amplitude ramped over `ramp` s
# layout: [kind, a (m), omega (rad/s), k (rad/m), ramp (s), vc_x, vc_y, vc_z (m/s, earth),
#          m_fk_x, m_fk_y, m_fk_z (kg: the Froude-Krylov mass rho*volume, per translational axis), x_a (m)]
ENV_LEN = 12


@njit(cache=True, inline="always", _nrt=False)
def water_velocity(ep: np.ndarray, t: float, x: float, z: float, vw: np.ndarray, aw: np.ndarray) -> None:
    """Water velocity vw and its local time derivative aw (earth frame, NED) at (x, z), time t.

    Progressive: u = a(t) w e^(-k z) cos(k x - w t), w_z = -a(t) w e^(-k z) sin(k x - w t).
    Standing (two opposite progressive waves of amplitude a/2, elevation a cos(k(x - x_a)) cos(w t)):
    u = a(t) w e^(-k z) sin(k (x - x_a)) sin(w t), w_z = a(t) w e^(-k z) cos(k (x - x_a)) sin(w t);
    at the antinode x = x_a the water moves vertically only, at a node (k (x - x_a) = pi/2)
    horizontally only. a(t) = a min(t / ramp, 1) (ramp = 0: a). z is the depth (positive down);
    a uniform current is added to both."""
    kind = int(ep[0])
    a, w, k, ramp = ep[1], ep[2], ep[3], ep[4]
    for i in range(3):
        vw[i] = ep[5 + i]
        aw[i] = 0.0
    if ramp > 0.0 and t < ramp:  # amplitude grows linearly to a over `ramp` s
        at, dat = a * max(t, 0.0) / ramp, a / ramp
    else:
        at, dat = a, 0.0
    if kind == ENV_AIRY_PROGRESSIVE:
        dec = w * math.exp(-k * z)
        ph = k * x - w * t
        c, s = math.cos(ph), math.sin(ph)
        vw[0] += at * dec * c
        vw[2] += -at * dec * s
        aw[0] += at * dec * w * s + dat * dec * c
        aw[2] += at * dec * w * c - dat * dec * s
    elif kind == ENV_AIRY_STANDING:
        dec = w * math.exp(-k * z)
        s, c = math.sin(w * t), math.cos(w * t)
        ph = k * (x - ep[11])
        sx, cx = math.sin(ph), math.cos(ph)
        vw[0] += at * dec * sx * s
        aw[0] += (at * w * c + dat * s) * dec * sx
        vw[2] += at * dec * cx * s
        aw[2] += (at * w * c + dat * s) * dec * cx


@njit(cache=True, inline="always", _nrt=False)
def _n_in_water(p, ep, t, eta, nu, J, nur, vw, aw, out, f):
    """n(eta, nu) in moving water, minus the water's inertial force, with J = J(eta) filled (R = J[:3, :3]):
    Fossen's relative-velocity model (2021, sections 6.5 and 10.3)

        M_RB nu_dot + M_A nu_r_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau + tau_FK

    with nu_r = nu - nu_c, nu_c = [R^T v_w; 0], nu_c_dot = [R^T a_w - w x R^T v_w; 0] (v_w, a_w the water's
    velocity and local acceleration at the body, earth frame) and the Froude-Krylov force tau_FK = [rho V
    R^T a_w; 0]. So out = C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g - M_A nu_c_dot - tau_FK: a body at
    rest in the water feels no hydrodynamic force. Inlined into the water kernels only (:func:`deriv_water`,
    :func:`truth_water`): still water, the common case, compiles none of it."""
    water_velocity(ep, t, eta[0], eta[2], vw, aw)
    vb0 = J[0, 0] * vw[0] + J[1, 0] * vw[1] + J[2, 0] * vw[2]
    vb1 = J[0, 1] * vw[0] + J[1, 1] * vw[1] + J[2, 1] * vw[2]
    vb2 = J[0, 2] * vw[0] + J[1, 2] * vw[1] + J[2, 2] * vw[2]
    ab0 = J[0, 0] * aw[0] + J[1, 0] * aw[1] + J[2, 0] * aw[2]
    ab1 = J[0, 1] * aw[0] + J[1, 1] * aw[1] + J[2, 1] * aw[2]
    ab2 = J[0, 2] * aw[0] + J[1, 2] * aw[1] + J[2, 2] * aw[2]
    nur[0] = nu[0] - vb0
    nur[1] = nu[1] - vb1
    nur[2] = nu[2] - vb2
    for i in range(3, 6):
        nur[i] = nu[i]
    wp, wq, wr = nu[3], nu[4], nu[5]
    c0 = ab0 - (wq * vb2 - wr * vb1)  # nu_c_dot: the body-frame components of the water velocity change
    c1 = ab1 - (wr * vb0 - wp * vb2)
    c2 = ab2 - (wp * vb1 - wq * vb0)
    _c_mul_at(p, R6_MCRB, nu, nu, out)
    _c_mul_at(p, R6_MCA, nur, nur, f)
    for i in range(6):
        out[i] += f[i]
    if p[R6_DDIAG] != 0.0:
        for i in range(6):
            out[i] += (p[R6_DL + i] + p[R6_DQ + i] * abs(nur[i])) * nur[i]
    else:
        _damping_add(p, nur, out)
    _g_add(p, -J[2, 0], J[2, 1], J[2, 2], out)
    for i in range(6):
        fi = p[R6_MAM + 6 * i] * c0 + p[R6_MAM + 6 * i + 1] * c1 + p[R6_MAM + 6 * i + 2] * c2
        if i == 0:
            fi += ep[8] * ab0
        elif i == 1:
            fi += ep[9] * ab1
        elif i == 2:
            fi += ep[10] * ab2
        out[i] -= fi  # the water's inertial force enters with a minus inside n


@njit(cache=True, _nrt=False)
def _c_mul_at(p: np.ndarray, off: int, nu: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = C(nu) v with C from the 6x6 matrix at p[off] (Thm 3.2)."""
    _c_from_a(_dot6(p, off, nu), _dot6(p, off + 6, nu), _dot6(p, off + 12, nu), _dot6(p, off + 18, nu),
              _dot6(p, off + 24, nu), _dot6(p, off + 30, nu), v, out)


# ---- the structure's kernels (see marinesmc.vehicles.base) -----------------------------------------
@njit(cache=True, inline="always", _nrt=False)
def _deriv_head(x, dx, J, S):
    """The derivative's start: eta, nu out of x into S; J = J(eta); eta_dot = J nu into dx[:6]."""
    eta, nu = S[S_ETA], S[S_NU]
    for i in range(N):
        eta[i] = x[i]
        nu[i] = x[N + i]
    J6_into(eta, J)
    matvec(J, nu, dx, N)


@njit(cache=True, inline="always", _nrt=False)
def _deriv_tail(p, u, d, dx, S):
    """The derivative's end, with n(eta, nu) in S[S_W1]: nu_dot = M^-1 (u + d - n) into dx[6:]."""
    w1, w2 = S[S_W1], S[S_W2]
    for i in range(N):
        w2[i] = u[i] + d[i] - w1[i]
    if p[R6_DIAG] != 0.0:
        for i in range(N):
            dx[N + i] = p[R6_MINV + 7 * i] * w2[i]
    else:
        packed_matvec(p, R6_MINV, w2, dx, N, N)


@njit(cache=True, inline="always", _nrt=False)
def deriv(p, ep, t, x, u, d, dx, J, S):
    """dx = d/dt [eta, nu] at time t under input u and disturbance d (body frame) in still water; J, S: scratch.
    The moving-water model is a kernel of its own (:func:`deriv_water`), so that a still-water run compiles and
    runs none of it."""
    _deriv_head(x, dx, J, S)
    nu = S[S_NU]
    _n(p, nu, -J[2, 0], J[2, 1], J[2, 2], S[S_W1], nu)
    _deriv_tail(p, u, d, dx, S)


@njit(cache=True, inline="always", _nrt=False)
def deriv_water(p, ep, t, x, u, d, dx, J, S):
    """dx = d/dt [eta, nu] in the water field ep (see :func:`deriv` and :func:`_n_in_water`)."""
    _deriv_head(x, dx, J, S)
    _n_in_water(p, ep, t, S[S_ETA], S[S_NU], J, S[S_NUR], S[S_VW], S[S_AW], S[S_W1], S[S_W2])
    _deriv_tail(p, u, d, dx, S)


@njit(cache=True, _nrt=False)
def to_body(x, tau, J, d):
    """d = J(eta)^T tau: an earth-frame force in the body frame (J: scratch)."""
    J6_into(x, J)
    matvec_t(J, tau, d, N)


@njit(cache=True, inline="always", _nrt=False)
def attitude_ok(x_old, x_new):
    """False where a step reached or crossed theta = +-pi/2 (a sign change of cos(theta), or
    |cos(theta)| < 1e-6). Pitch angles both within +-1.5 rad (cos > 0.07) pass without a cosine."""
    th0, th1 = x_old[4], x_new[4]
    if -1.5 < th0 < 1.5 and -1.5 < th1 < 1.5:
        return True
    c0, c1 = math.cos(th0), math.cos(th1)
    return abs(c1) > 1e-6 and c0 * c1 > 0.0


@njit(cache=True, _nrt=False)
def rk4_step(p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J):
    """Structure kernel, still water: one RK4 step of x = [eta, nu] (NED pose m, rad; body velocity m/s,
    rad/s) from t to t + dt under the body wrench u (N, N m, held) and the disturbance rows j..j + 2 of
    ``dstage`` (contract in :mod:`marinesmc.vehicles.base`); the new state goes to S[S_XT], the return
    value is the status code."""
    return rk4(deriv, to_body, attitude_ok, N, p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J)


@njit(cache=True, _nrt=False)
def rk4_step_water(p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J):
    """Structure kernel: :func:`rk4_step` in the water velocity field ``ep`` (current, Airy waves), with
    the relative-velocity model and the water's inertial force (see _n_in_water)."""
    return rk4(deriv_water, to_body, attitude_ok, N, p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J)


@njit(cache=True, _nrt=False)
def model(p, eta, nu, need, MX, VC):
    """Structure kernel: the nominal still-water model at the measured earth-frame (NED) pose eta [m, rad]
    and body velocity nu [m/s, rad/s]: J(eta), J^-1, n = C(nu) nu + D(nu) nu + g(eta) [N, N m] and
    J_dot nu, plus J_dot, C(nu), D(nu) and g(eta) where ``need`` asks."""
    J = MX[MX_J]
    cphi, sphi = math.cos(eta[3]), math.sin(eta[3])  # once: for J and for g(eta)
    cth, sth = math.cos(eta[4]), math.sin(eta[4])
    J6_trig_into(cphi, sphi, cth, sth, math.cos(eta[5]), math.sin(eta[5]), J)
    _n(p, nu, -J[2, 0], J[2, 1], J[2, 2], VC[VC_N], nu)
    _jinv(J, MX[MX_JINV])
    _jdot_nu(nu, J, VC[VC_JDOT_NU])
    if need & NEED_JDOT:
        J6dot_into(eta, nu, MX[MX_JDOT])
    if need & NEED_CD:
        _coriolis_damping(p, nu, MX[MX_C], MX[MX_D])
    if need & NEED_G:
        _restoring_trig(p, cphi, sphi, cth, sth, VC[VC_G])


@njit(cache=True, _nrt=False)
def kinematics(eta, MX):
    """Structure kernel: MX[MX_J] = J(eta) = blkdiag(Rzyx, Tzyx) and MX[MX_JINV] = J(eta)^-1 at the
    earth-frame (NED) pose eta [m, rad]."""
    J6_into(eta, MX[MX_J])
    _jinv(MX[MX_J], MX[MX_JINV])


@njit(cache=True, _nrt=False)
def truth(p, ep, t, x, tau, earth, d, S, J):
    """The disturbance at x in the body frame: tau (earth frame where ``earth``)."""
    if earth:
        to_body(x, tau, J, d)
    else:
        for i in range(N):
            d[i] = tau[i]


@njit(cache=True, _nrt=False)
def truth_water(p, ep, t, x, tau, earth, d, S, J):
    """The disturbance at x in the body frame: tau (earth frame where ``earth``) plus the effective wrench
    of moving water, n_still(eta, nu) - n_water(eta, nu) (see _n_in_water): what a still-water model of
    the same vehicle is missing."""
    truth(p, ep, t, x, tau, earth, d, S, J)
    eta, nu, ns, nw = S[S_ETA], S[S_NU], S[S_F], S[S_X0]
    for i in range(N):
        eta[i] = x[i]
        nu[i] = x[N + i]
    J6_into(eta, J)
    _n(p, nu, -J[2, 0], J[2, 1], J[2, 2], ns, nu)  # what a still-water model expects at this state
    _n_in_water(p, ep, t, eta, nu, J, S[S_NUR], S[S_VW], S[S_AW], nw, S[S_W1])
    for i in range(N):
        d[i] += ns[i] - nw[i]


def environment(spec: Any, p: np.ndarray) -> np.ndarray:
    """The packed water field (layout ENV_* above) of an ``environment`` section for the packed plant p."""
    kind = {"current": ENV_CURRENT, "airy_progressive": ENV_AIRY_PROGRESSIVE,
            "airy_standing": ENV_AIRY_STANDING}[spec.kind]
    w = 2 * math.pi / spec.period
    rho_vol = p[R6_B] / p[R6_G]  # displaced mass rho * volume (kg): the Froude-Krylov mass
    ep = np.zeros(ENV_LEN)
    ep[:5] = [kind, spec.height / 2, w, w * w / spec.g, spec.ramp]
    ep[5:8] = spec.current
    ep[8:11] = rho_vol
    ep[11] = spec.antinode_x
    return ep


STRUCTURE = register_vehicle(VehicleStructure(
    name="rigid6", n=N, module=__name__, models=MODELS, pack=pack, constants=constants, check=check_mass_matrix,
    prepare=prepare, water_kernels=(rk4_step_water, truth_water), environment=environment,
    rk4_step=rk4_step, model=model, kinematics=kinematics, truth=truth, body_frame=True, pitch=4,
))
