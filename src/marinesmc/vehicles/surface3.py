"""3-DOF surface vessel in the horizontal plane: the vehicle structure ``surface3`` (Cybership II).

eta = [x, y, psi] (NED; m, rad), nu = [u, v, r] (body; m/s, rad/s), u = tau = [X, Y, N] (N, N*m), so
B_u = I. M is the 3x3 rigid-body plus added mass with the x_g coupling, C(nu) Fossen's 3-DOF form from
M, and D(nu) the nonlinear damping of Skjetne, Smogeli & Fossen 2004 (linear, |.|-quadratic and cubic
surge terms, Fossen 2021 eq. 6.110), plus (``fossen3``, optional) the cross-flow drag of strip theory
(Fossen 2021 section 6.7): Y = -1/2 rho T C_d int |v + x r| (v + x r) dx over the hull length L,
N = -1/2 rho T C_d int x |v + x r| (v + x r) dx, by the midpoint rule on ``cf_strips`` strips. No
restoring forces: the vessel floats in the plane.

In a uniform current V_c (``environment.kind = "current"``, NED) the plant is Fossen's relative-velocity
model (2021, section 10.3): M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r = tau with nu_r = nu - R(psi)^T V_c,
so nu_dot = nu_c_dot + M^-1 (tau - (C + D)(nu_r) nu_r), nu_c_dot = [r v_c, -r u_c, 0]. This is exact for the
3-DOF rigid body (its Coriolis terms in relative velocities are the absolute ones), and a body at rest in
the water drifts with it.

Sign convention (SNAME): X_u < 0, X_udot < 0, ...; X_uu is X_{|u|u}, Y_rv is Y_{|r|v}.
Sources: ``docs/reproductions/vehicles.md`` (section b).
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from numba import njit

from marinesmc.errors import ScenarioError
from marinesmc.kinematics import R3_into, R3dot_into
from marinesmc.vehicles.base import (
    MX_C,
    MX_D,
    MX_J,
    MX_JDOT,
    MX_JINV,
    NEED_CD,
    NEED_G,
    NEED_JDOT,
    S_ETA,
    S_F,
    S_NU,
    S_NUR,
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

N = 3

# ---- packed parameters -----------------------------------------------------------------------------
S3_M = 0  # 3x3 M
S3_MINV = 9
S3_DL = 18  # 3x3 linear damping D_l (positive: -[X_u, ...])
S3_DT = 27  # six 3x3 matrices multiplying |u|, |v|, |r|, u^2, v^2, r^2 in D(nu) (positive)
S3_DON = 81  # 7 flags: D_l and each term matrix nonzero (a zero term is skipped)
S3_FAST = 88  # 1.0 where M and D(nu) have Cybership II's pattern: then the 15 coefficients below are used
S3_C = 89  # X_u, X_uu, X_uuu, Y_v, Y_vv, Y_rv, Y_r, Y_vr, Y_rr, N_v, N_vv, N_rv, N_r, N_vr, N_rr (SNAME signs)
S3_CF = 104  # cross-flow drag: [on, 1/2 rho T C_d dx (kg/m^2 * m), strips, L (m)]
S3_LEN = 108
#: the terms of the nonlinear damping D(nu) = D_l + sum_k D_k phi_k(nu), in the order of S3_DT
DAMPING_TERMS = ("D_abs_u", "D_abs_v", "D_abs_r", "D_sq_u", "D_sq_v", "D_sq_r")
#: fossen3's damping must be dissipative for speeds up to this (m/s, rad/s)
DISSIPATIVE_UP_TO = 1.0
#: fossen3's cross-flow drag: hull length L (m), draft T (m), 2-D drag coefficient C_d, all or none
CROSS_FLOW = ("L_cf", "T_cf", "Cd_cf")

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
    # Skjetne, Smogeli & Fossen 2004 (MIC 25(1)), via two public implementations
    # (docs/reproductions/vehicles.md, section b).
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

#: the parameters of the generic model ``fossen3`` (a surface vessel described entirely by data)
FOSSEN3_MATRICES = ("M_A", "D_l") + DAMPING_TERMS
MODELS["fossen3"] = ModelInfo(
    name="fossen3", structure="surface3",
    description="any 3-DOF surface vessel from data: m, I_z (about the body origin), x_g, M_A and D_l (3x3, or 3 "
                "for a diagonal), nonlinear damping D_abs_u/v/r (times |u|, |v|, |r|), D_sq_u/v/r (times u^2, ...), "
                "optional cross-flow drag L_cf, T_cf, Cd_cf (rho, cf_strips)",
    variants={"data": {}}, default_variant="data",
    dof=("x", "y", "psi"), dof_units=("m", "m", "rad"), vel=("u", "v", "r"), vel_units=("m/s", "m/s", "rad/s"),
    inputs=("X", "Y", "N"), input_units=("N", "N", "N*m"), angles=(False, False, True),
    scalable=("m", "I_z", "M_A", "D_l") + DAMPING_TERMS + ("Cd_cf",),
    extra_params=("m", "I_z", "x_g") + FOSSEN3_MATRICES + CROSS_FLOW + ("rho", "cf_strips"),
    matrix_params=FOSSEN3_MATRICES,
)


def prepare(model: str, p: dict[str, Any], options: dict[str, Any], prefix: str) -> dict[str, Any]:
    """For ``fossen3``: m > 0, I_z > 0 and x_g given, M_A and D_l 3x3 (or a diagonal), M_A symmetric, the
    damping matrices 3x3 (absent terms are zero) with positive semidefinite symmetric parts; the cross-flow
    drag's L_cf, T_cf > 0 and Cd_cf >= 0 all or none (rho > 0, default 1025 kg/m^3; cf_strips an integer
    >= 2, default 20). Named models pass."""
    if model != "fossen3":
        return p
    out: dict[str, Any] = {}
    for k, cond in (("m", "> 0"), ("I_z", "> 0"), ("x_g", "")):
        v = p.get(k)
        if not isinstance(v, int | float) or (cond and not v > 0):
            raise ScenarioError(f"{prefix}.{k}", f"required by fossen3: a number{' ' + cond if cond else ''}")
        out[k] = float(v)
    out["M_A"] = param_array(p, "M_A", (3, 3), prefix, "fossen3", diag_ok=True)
    out["D_l"] = param_array(p, "D_l", (3, 3), prefix, "fossen3", diag_ok=True)
    for k in DAMPING_TERMS:
        out[k] = param_array(p, k, (3, 3), prefix, "fossen3", diag_ok=True) if k in p else np.zeros((3, 3))
    given = [k for k in CROSS_FLOW if k in p]
    if given and len(given) != len(CROSS_FLOW):
        missing = next(k for k in CROSS_FLOW if k not in p)
        raise ScenarioError(f"{prefix}.{missing}", f"the cross-flow drag needs all of {', '.join(CROSS_FLOW)}")
    extra = [k for k in ("rho", "cf_strips") if k in p]
    if extra and not given:
        raise ScenarioError(f"{prefix}.{extra[0]}", f"only with the cross-flow drag ({', '.join(CROSS_FLOW)})")
    if given:
        for k, lo in (("L_cf", 0.0), ("T_cf", 0.0), ("Cd_cf", None), ("rho", 0.0)):
            v = p.get(k, 1025.0)
            if not isinstance(v, int | float) or not (v > lo if lo is not None else v >= 0):
                raise ScenarioError(f"{prefix}.{k}", f"a number {'> 0' if lo is not None else '>= 0'}")
            out[k] = float(v)
        ns = p.get("cf_strips", 20)
        if isinstance(ns, float) and ns.is_integer():
            ns = int(ns)
        if isinstance(ns, bool) or not isinstance(ns, int) or not 2 <= ns <= 1000:
            raise ScenarioError(f"{prefix}.cf_strips", "an integer from 2 to 1000 (strips along the hull)")
        out["cf_strips"] = float(ns)
    if not is_symmetric(out["M_A"]):
        raise ScenarioError(f"{prefix}.M_A", "the added-mass matrix must be symmetric (M = M_RB + M_A is)")
    # dissipative: D(nu) + D(nu)^T positive semidefinite at rest and over |u|, |v|, |r| up to DISSIPATIVE_UP_TO
    # (a single term may be negative, as Cybership II's N_vr is, where the sum stays dissipative)
    for speeds in itertools.product((0.0, 0.5 * DISSIPATIVE_UP_TO, DISSIPATIVE_UP_TO), repeat=3):
        au, av, ar = speeds
        d = out["D_l"] + au * out["D_abs_u"] + av * out["D_abs_v"] + ar * out["D_abs_r"] + au * au * out["D_sq_u"] \
            + av * av * out["D_sq_v"] + ar * ar * out["D_sq_r"]
        if np.min(np.linalg.eigvalsh(0.5 * (d + d.T))) < -1e-12 * max(1.0, np.abs(d).max()):
            where = "D_l" if not any(speeds) else "D_abs_" + "uvr"[next(i for i, x in enumerate(speeds) if x)]
            raise ScenarioError(f"{prefix}.{where}", f"negative damping: D(nu) is not dissipative at |u|, |v|, "
                                f"|r| = {au:g}, {av:g}, {ar:g} (positive signs: D = -[X_u, ...])")
    return out


def _matrices(p: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """(M, D_l, [D_abs_u, D_abs_v, D_abs_r, D_sq_u, D_sq_v, D_sq_r]) of named SNAME coefficients or fossen3 data."""
    if "I_z" in p:
        m, xg = p["m"], p["x_g"]
        M = np.array([[m, 0.0, 0.0], [0.0, m, m * xg], [0.0, m * xg, p["I_z"]]]) + np.asarray(p["M_A"], float)
        return M, np.asarray(p["D_l"], float), [np.asarray(p[k], float) for k in DAMPING_TERMS]
    m = p["m"]
    M = np.array(
        [
            [m - p["X_udot"], 0.0, 0.0],
            [0.0, m - p["Y_vdot"], m * p["xg"] - p["Y_rdot"]],
            [0.0, m * p["xg"] - p["N_vdot"], p["Iz"] - p["N_rdot"]],
        ]
    )

    def neg(rows: list[list[str | None]]) -> np.ndarray:
        return -np.array([[p[k] if k else 0.0 for k in row] for row in rows])

    Dl = neg([["X_u", None, None], [None, "Y_v", "Y_r"], [None, "N_v", "N_r"]])
    terms = [
        neg([["X_uu", None, None], [None, None, None], [None, None, None]]),  # |u|
        neg([[None, None, None], [None, "Y_vv", "Y_vr"], [None, "N_vv", "N_vr"]]),  # |v|
        neg([[None, None, None], [None, "Y_rv", "Y_rr"], [None, "N_rv", "N_rr"]]),  # |r|
        neg([["X_uuu", None, None], [None, None, None], [None, None, None]]),  # u^2
        np.zeros((3, 3)), np.zeros((3, 3)),  # v^2, r^2
    ]
    return M, Dl, terms


def pack(p: dict[str, Any], options: dict[str, Any]) -> np.ndarray:
    """Float64 parameter array (layout S3_* above) of a parameter dict."""
    M, Dl, terms = _matrices(p)
    out = np.zeros(S3_LEN)
    out[S3_M:S3_M + 9] = M.ravel()
    out[S3_MINV:S3_MINV + 9] = np.linalg.inv(M).ravel()
    out[S3_DL:S3_DL + 9] = Dl.ravel()
    for k, T in enumerate(terms):
        out[S3_DT + 9 * k:S3_DT + 9 * (k + 1)] = T.ravel()
    out[S3_DON] = 1.0 if np.any(Dl) else 0.0
    for k, T in enumerate(terms):
        out[S3_DON + 1 + k] = 1.0 if np.any(T) else 0.0
    # Cybership II's pattern (Skjetne 2004): surge decoupled in M and D, D = D_l + D_|u| |u| + D_uu u^2 in
    # surge and D_l + D_|v| |v| + D_|r| |r| in sway-yaw: the closed form of _cd_mul_cs2 then applies
    au, av, ar, su, sv, sr = terms
    sway_yaw = np.zeros((3, 3), dtype=bool)
    sway_yaw[1:, 1:] = True
    surge = np.zeros((3, 3), dtype=bool)
    surge[0, 0] = True
    fast = (not np.any(M[0, 1:]) and not np.any(M[1:, 0]) and not np.any(Dl[~(surge | sway_yaw)])
            and not np.any(au[~surge]) and not np.any(su[~surge]) and not np.any(av[~sway_yaw])
            and not np.any(ar[~sway_yaw]) and not np.any(sv) and not np.any(sr))
    out[S3_FAST] = 1.0 if fast else 0.0
    out[S3_C:S3_C + 15] = [-Dl[0, 0], -au[0, 0], -su[0, 0], -Dl[1, 1], -av[1, 1], -ar[1, 1], -Dl[1, 2], -av[1, 2],
                           -ar[1, 2], -Dl[2, 1], -av[2, 1], -ar[2, 1], -Dl[2, 2], -av[2, 2], -ar[2, 2]]
    if "L_cf" in p and p["Cd_cf"] > 0.0:
        n_s, L = int(p["cf_strips"]), p["L_cf"]
        out[S3_CF:S3_CF + 4] = [1.0, 0.5 * p["rho"] * p["T_cf"] * p["Cd_cf"] * L / n_s, n_s, L]
        out[S3_FAST] = 0.0  # the closed form has no cross-flow term
    return out


def constants(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M, B_u) of a packed vehicle."""
    return p[S3_M:S3_M + 9].reshape(3, 3).copy(), np.eye(3)


# ---- model terms -----------------------------------------------------------------------------------
@njit(cache=True, _nrt=False)
def _d_entry(p: np.ndarray, k: int, u: float, v: float, r: float) -> float:
    """Entry k (row-major) of D(nu) = D_l + D_abs_u |u| + ... + D_sq_u u u + ...; zero term matrices are
    skipped (in this order, so a named model's D equals its SNAME expression to the bit)."""
    d = p[S3_DL + k] if p[S3_DON] != 0.0 else 0.0
    if p[S3_DON + 1] != 0.0:
        d += p[S3_DT + k] * abs(u)
    if p[S3_DON + 2] != 0.0:
        d += p[S3_DT + 9 + k] * abs(v)
    if p[S3_DON + 3] != 0.0:
        d += p[S3_DT + 18 + k] * abs(r)
    if p[S3_DON + 4] != 0.0:
        d += p[S3_DT + 27 + k] * u * u
    if p[S3_DON + 5] != 0.0:
        d += p[S3_DT + 36 + k] * v * v
    if p[S3_DON + 6] != 0.0:
        d += p[S3_DT + 45 + k] * r * r
    return d


@njit(cache=True, _nrt=False)
def _cross_flow(p: np.ndarray, v: float, r: float) -> tuple:
    """(a, b, c) = 1/2 rho T C_d dx sum_i |v + x_i r| (1, x_i, x_i^2) over the strips' midpoints x_i: the
    cross-flow drag is D_cf(nu) nu with D_cf = [[0, 0, 0], [0, a, b], [0, b, c]] (so Y = -(a v + b r),
    N = -(b v + c r))."""
    kdx, n_s, L = p[S3_CF + 1], int(p[S3_CF + 2]), p[S3_CF + 3]
    dx = L / n_s
    a = 0.0
    b = 0.0
    c = 0.0
    for i in range(n_s):
        x = (i + 0.5) * dx - 0.5 * L
        w = abs(v + x * r)
        a += w
        b += w * x
        c += w * x * x
    return kdx * a, kdx * b, kdx * c


@njit(cache=True, _nrt=False)
def _m_nu(p: np.ndarray, u: float, v: float, r: float) -> tuple:
    """(a1, a2): the first two rows of M nu, from which C(nu) is formed."""
    return (p[S3_M + 0] * u + p[S3_M + 1] * v + p[S3_M + 2] * r,
            p[S3_M + 3] * u + p[S3_M + 4] * v + p[S3_M + 5] * r)


@njit(cache=True, _nrt=False)
def _coriolis_damping(p: np.ndarray, nu: np.ndarray, C: np.ndarray, D: np.ndarray) -> None:
    """C(nu) = [[0, 0, -a2], [0, 0, a1], [a2, -a1, 0]] with (a1, a2) the first two rows of M nu (Fossen's
    3-DOF form, skew-symmetric), and D(nu)."""
    u, v, r = nu[0], nu[1], nu[2]
    a1, a2 = _m_nu(p, u, v, r)
    for i in range(3):
        for j in range(3):
            C[i, j] = 0.0
    C[0, 2] = -a2
    C[1, 2] = a1
    C[2, 0] = a2
    C[2, 1] = -a1
    for k in range(9):
        D[k // 3, k % 3] = _d_entry(p, k, u, v, r)
    if p[S3_CF] != 0.0:
        a, b, c = _cross_flow(p, v, r)
        D[1, 1] += a
        D[1, 2] += b
        D[2, 1] += b
        D[2, 2] += c


@njit(cache=True, inline="always", _nrt=False)
def _cd_mul_cs2(p: np.ndarray, nu: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = (C(nu) + D(nu)) v in the closed form of Cybership II's pattern (S3_FAST)."""
    u, vv, r = nu[0], nu[1], nu[2]
    c13 = -p[S3_M + 4] * vv - p[S3_M + 5] * r
    c23 = p[S3_M + 0] * u
    c = p[S3_C:S3_C + 15]
    d11 = -c[0] - c[1] * abs(u) - c[2] * u * u
    d22 = -c[3] - c[4] * abs(vv) - c[5] * abs(r)
    d23 = -c[6] - c[7] * abs(vv) - c[8] * abs(r)
    d32 = -c[9] - c[10] * abs(vv) - c[11] * abs(r)
    d33 = -c[12] - c[13] * abs(vv) - c[14] * abs(r)
    out[0] = c13 * v[2] + d11 * v[0]
    out[1] = c23 * v[2] + d22 * v[1] + d23 * v[2]
    out[2] = -c13 * v[0] - c23 * v[1] + d32 * v[1] + d33 * v[2]


@njit(cache=True, _nrt=False)
def _cd_mul(p: np.ndarray, nu: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = C(nu) v + D(nu) v."""
    if p[S3_FAST] != 0.0:
        _cd_mul_cs2(p, nu, v, out)
    else:
        _cd_mul_general(p, nu, v, out)


@njit(cache=True, inline="always", _nrt=False)
def _cd_mul_general(p: np.ndarray, nu: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = C(nu) v + D(nu) v, row by row (the matrices of _coriolis_damping, not stored)."""
    u, vv, r = nu[0], nu[1], nu[2]
    a1, a2 = _m_nu(p, u, vv, r)
    for i in range(3):
        if i == 0:
            s = -a2 * v[2]
        elif i == 1:
            s = a1 * v[2]
        else:
            s = a2 * v[0] - a1 * v[1]
        for j in range(3):
            s += _d_entry(p, 3 * i + j, u, vv, r) * v[j]
        out[i] = s
    if p[S3_CF] != 0.0:
        a, b, c = _cross_flow(p, vv, r)
        out[1] += a * v[1] + b * v[2]
        out[2] += b * v[1] + c * v[2]


@njit(cache=True, inline="always", _nrt=False)
def _relative(J, ep, nu, nur):
    """nur = nu - R^T V_c, the velocity relative to the uniform current ep[5:7] (north, east; m/s) with J =
    R(psi) filled; returns the current's body-frame components (u_c, v_c)."""
    uc = J[0, 0] * ep[5] + J[1, 0] * ep[6]
    vc = J[0, 1] * ep[5] + J[1, 1] * ep[6]
    nur[0] = nu[0] - uc
    nur[1] = nu[1] - vc
    nur[2] = nu[2]
    return uc, vc


# ---- the structure's kernels (see marinesmc.vehicles.base) -----------------------------------------
@njit(cache=True, inline="always", _nrt=False)
def _deriv(p, ep, x, u, d, dx, J, S, general, water):
    """dx = d/dt [eta, nu] under input u and disturbance d (body frame); J, S: scratch. ``general``: D(nu)
    from its matrices, else Cybership II's closed form (two kernels, so the common case stays small).
    ``water``: in the uniform current ep[5:7] (north, east; m/s), the relative-velocity model of the module
    docstring (kernels of their own: a run without a current compiles none of it)."""
    eta, nu, w1, w2 = S[S_ETA], S[S_NU], S[S_W1], S[S_W2]
    for i in range(N):
        eta[i] = x[i]
        nu[i] = x[N + i]
    R3_into(eta[2], J)
    matvec(J, nu, dx, N)
    nur = nu  # still water: the velocity relative to the water is nu itself
    uc = 0.0
    vc = 0.0
    if water:
        nur = S[S_NUR]
        uc, vc = _relative(J, ep, nu, nur)
    if general:
        _cd_mul_general(p, nur, nur, w1)
    else:
        _cd_mul_cs2(p, nur, nur, w1)
    for i in range(N):
        w2[i] = u[i] + d[i] - w1[i]
    packed_matvec(p, S3_MINV, w2, dx, N, N)
    if water:  # nu_c_dot = [r v_c, -r u_c, 0]: the rotating body sees the current turn
        dx[N] += nu[2] * vc
        dx[N + 1] -= nu[2] * uc


@njit(cache=True, inline="always", _nrt=False)
def deriv(p, ep, t, x, u, d, dx, J, S):
    """dx = d/dt [eta, nu] at time t (Cybership II's closed form of D; see _deriv)."""
    _deriv(p, ep, x, u, d, dx, J, S, False, False)


@njit(cache=True, inline="always", _nrt=False)
def deriv_general(p, ep, t, x, u, d, dx, J, S):
    """dx = d/dt [eta, nu] at time t with D(nu) from its matrices (see _deriv)."""
    _deriv(p, ep, x, u, d, dx, J, S, True, False)


@njit(cache=True, inline="always", _nrt=False)
def deriv_water(p, ep, t, x, u, d, dx, J, S):
    """dx = d/dt [eta, nu] in the current ep (closed form of D; see _deriv)."""
    _deriv(p, ep, x, u, d, dx, J, S, False, True)


@njit(cache=True, inline="always", _nrt=False)
def deriv_water_general(p, ep, t, x, u, d, dx, J, S):
    """dx = d/dt [eta, nu] in the current ep with D(nu) from its matrices (see _deriv)."""
    _deriv(p, ep, x, u, d, dx, J, S, True, True)


@njit(cache=True, _nrt=False)
def to_body(x, tau, J, d):
    """d = R(psi)^T tau: an earth-frame force in the body frame (J: scratch)."""
    R3_into(x[2], J)
    matvec_t(J, tau, d, N)


@njit(cache=True, _nrt=False)
def attitude_ok(x_old, x_new):
    """A yaw angle has no singularity."""
    return True


@njit(cache=True, _nrt=False)
def rk4_step(p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J):
    """Structure kernel, still water: one RK4 step of x = [eta, nu] (NED pose m, rad; body velocity m/s,
    rad/s) from t to t + dt under the body force tau = u (N, N m, held) and the disturbance rows j..j + 2
    of ``dstage`` (contract in :mod:`marinesmc.vehicles.base`), with Cybership II's closed form of D where
    it applies (S3_FAST); the new state goes to S[S_XT], the return value is the status code."""
    if p[S3_FAST] != 0.0:
        return rk4(deriv, to_body, attitude_ok, N, p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J)
    return rk4(deriv_general, to_body, attitude_ok, N, p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J)


@njit(cache=True, _nrt=False)
def rk4_step_water(p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J):
    """Structure kernel: :func:`rk4_step` in the uniform current ep[5:7] (north, east; m/s), with the
    relative-velocity model of the module docstring."""
    if p[S3_FAST] != 0.0:
        return rk4(deriv_water, to_body, attitude_ok, N, p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J)
    return rk4(deriv_water_general, to_body, attitude_ok, N, p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J)


@njit(cache=True, _nrt=False)
def _kin(psi, J, Ji):
    R3_into(psi, J)
    for i in range(3):
        for j in range(3):
            Ji[i, j] = J[j, i]


@njit(cache=True, _nrt=False)
def model(p, eta, nu, need, MX, VC):
    """Structure kernel: the nominal still-water model at the measured earth-frame (NED) pose eta [m, rad]
    and body velocity nu [m/s, rad/s]: J = R(psi), J^-1 = R(psi)^T, n = C(nu) nu + D(nu) nu [N, N m] (no
    restoring term) and J_dot nu, plus J_dot, C(nu), D(nu) and g = 0 where ``need`` asks."""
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


@njit(cache=True, _nrt=False)
def kinematics(eta, MX):
    """Structure kernel: MX[MX_J] = R(psi) and MX[MX_JINV] = R(psi)^T at the earth-frame (NED) pose eta
    [m, rad]."""
    _kin(eta[2], MX[MX_J], MX[MX_JINV])


@njit(cache=True, _nrt=False)
def truth(p, ep, t, x, tau, earth, d, S, J):
    """The disturbance at x in the body frame (tau, earth frame where ``earth``); no water field."""
    if earth:
        to_body(x, tau, J, d)
    else:
        for i in range(N):
            d[i] = tau[i]


@njit(cache=True, _nrt=False)
def truth_water(p, ep, t, x, tau, earth, d, S, J):
    """The disturbance at x in the body frame plus the effective wrench of the current, n(nu) - n(nu_r) +
    M nu_c_dot with n = (C + D)(.) (.): what a still-water model of the same vessel is missing."""
    truth(p, ep, t, x, tau, earth, d, S, J)
    nu, nur, ns, nw = S[S_NU], S[S_NUR], S[S_F], S[S_X0]
    for i in range(N):
        nu[i] = x[N + i]
    R3_into(x[2], J)
    uc, vc = _relative(J, ep, nu, nur)
    _cd_mul(p, nu, nu, ns)
    _cd_mul(p, nur, nur, nw)
    c0, c1 = nu[2] * vc, -nu[2] * uc
    for i in range(N):
        d[i] += ns[i] - nw[i] + p[S3_M + 3 * i] * c0 + p[S3_M + 3 * i + 1] * c1


ENV_CURRENT = 1
ENV_LEN = 12  # the layout of rigid6's water field; a surface vessel reads the current at ep[5:7]


def environment(spec: Any, p: np.ndarray) -> np.ndarray:
    """The packed current of an ``environment`` section: kind current only, horizontal (north, east)."""
    if spec.kind != "current":
        raise ScenarioError("environment.kind", f"a 3-DOF surface vessel takes a uniform current; allowed: none, "
                            f"current (not {spec.kind})")
    if spec.current[2] != 0.0:
        raise ScenarioError("environment.current", "a surface vessel's current is horizontal: the down component "
                            "must be 0")
    ep = np.zeros(ENV_LEN)
    ep[0] = ENV_CURRENT
    ep[5:7] = spec.current[:2]
    return ep


STRUCTURE = register_vehicle(VehicleStructure(
    name="surface3", n=N, module=__name__, models=MODELS, pack=pack, constants=constants, check=check_mass_matrix,
    prepare=prepare, water_kernels=(rk4_step_water, truth_water), environment=environment,
    rk4_step=rk4_step, model=model, kinematics=kinematics, truth=truth, body_frame=True, pitch=-1,
))
