"""Compiled vehicle kernels, dispatched on an integer model kind.

Every vehicle is written in the generalised Fossen form

    eta_dot = J(eta) nu
    M nu_dot + n(eta, nu) = B_u u + d,      n = C(nu) nu + D(nu) nu + g(eta)

where ``d`` is the disturbance in the frame of ``nu`` (body frame for the 6-DOF and 3-DOF
vessels). The parameters of a vehicle are packed by :mod:`marinesmc.vehicles.models` into one
float64 array whose layout is given by the offsets below; the kernels only read it.

Kinds
-----
``RIGID6``    6-DOF rigid body (ROV, AUV): eta = [x, y, z, phi, theta, psi] (NED, zyx Euler),
              nu = [u, v, w, p, q, r] (body), u = tau (N, N*m), B_u = I.
``SURFACE3``  3-DOF surface vessel (Cybership II): eta = [x, y, psi], nu = [u, v, r], B_u = I.
``HYDROFOIL2`` heave/pitch of a fully-submerged hydrofoil craft in the state-space form of
              Liu et al. 2019: eta = [z, theta] (m, rad), nu = [z_dot, theta_dot] (earth rates,
              so J = I), M = I, n = -(f1 + f2), u = [delta_e, delta_f] (rad) with B_u = B,
              d the generalised disturbance in m/s^2 and rad/s^2.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..kinematics import J6_into, J6dot_into, R3_into, R3dot_into

RIGID6 = 0
SURFACE3 = 1
HYDROFOIL2 = 2

# ---- RIGID6 layout -------------------------------------------------------------------------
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
R6_LEN = 129

# ---- SURFACE3 layout -----------------------------------------------------------------------
S3_M = 0  # 3x3 M
S3_MINV = 9
S3_D = 18  # X_u, X_uu, X_uuu, Y_v, Y_vv, Y_rv, Y_r, Y_vr, Y_rr, N_v, N_vv, N_rv, N_r, N_vr, N_rr
S3_LEN = 33

# ---- HYDROFOIL2 layout ---------------------------------------------------------------------
H2_F1 = 0  # 2x4 coefficients of f1 on [z, theta, z_dot/cos(theta), theta_dot]
H2_F2 = 8  # 2 coefficients of f2 on U_e*tan(theta)
H2_UE = 10  # forward speed U_e (m/s)
H2_B = 11  # 2x2 input matrix B (per rad)
H2_BINV = 15  # its inverse
H2_D = 19  # 2x2 wave map D (W = [Z'_S, M'_S] -> generalised disturbance)
H2_LEN = 23


@njit(cache=True, inline="always")
def n_dof(kind: int) -> int:
    if kind == RIGID6:
        return 6
    if kind == SURFACE3:
        return 3
    return 2


# ------------------------------------------------------------------ kinematics -------------
@njit(cache=True, inline="always")
def kin_J(kind: int, eta: np.ndarray, J: np.ndarray) -> None:
    """Fill J(eta) with eta_dot = J nu."""
    if kind == RIGID6:
        J6_into(eta, J)
    elif kind == SURFACE3:
        R3_into(eta[2], J)
    else:
        J[0, 0] = 1.0
        J[0, 1] = 0.0
        J[1, 0] = 0.0
        J[1, 1] = 1.0


@njit(cache=True)
def kin_Jdot(kind: int, eta: np.ndarray, nu: np.ndarray, Jd: np.ndarray) -> None:
    """Fill dJ/dt along the motion."""
    if kind == RIGID6:
        J6dot_into(eta, nu, Jd)
    elif kind == SURFACE3:
        R3dot_into(eta[2], nu[2], Jd)
    else:
        for i in range(2):
            for j in range(2):
                Jd[i, j] = 0.0


@njit(cache=True)
def attitude_ok(kind: int, eta_old: np.ndarray, eta_new: np.ndarray) -> bool:
    """False where a step reached or crossed the zyx Euler singularity theta = +-pi/2.

    A crossing shows as a sign change of cos(theta) between two plant steps; landing within
    |cos(theta)| < 1e-6 also counts.
    """
    if kind == RIGID6:
        c0, c1 = math.cos(eta_old[4]), math.cos(eta_new[4])
        return abs(c1) > 1e-6 and c0 * c1 > 0.0
    if kind == HYDROFOIL2:
        c0, c1 = math.cos(eta_old[1]), math.cos(eta_new[1])
        return abs(c1) > 1e-6 and c0 * c1 > 0.0
    return True


# ------------------------------------------------------------------ model terms ------------
@njit(cache=True)
def mass_matrix(kind: int, p: np.ndarray, M: np.ndarray) -> None:
    n = n_dof(kind)
    if kind == RIGID6:
        o = R6_M
    elif kind == SURFACE3:
        o = S3_M
    else:
        for i in range(2):
            for j in range(2):
                M[i, j] = 1.0 if i == j else 0.0
        return
    for i in range(n):
        for j in range(n):
            M[i, j] = p[o + i * n + j]


@njit(cache=True, inline="always")
def mass_inv_mul(kind: int, p: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = M^-1 x."""
    n = n_dof(kind)
    if kind == HYDROFOIL2:
        out[0] = x[0]
        out[1] = x[1]
        return
    o = R6_MINV if kind == RIGID6 else S3_MINV
    if kind == RIGID6 and p[R6_DIAG] != 0.0:
        for i in range(6):
            out[i] = p[o + 7 * i] * x[i]
        return
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += p[o + i * n + j] * x[j]
        out[i] = s


@njit(cache=True)
def mass_mul(kind: int, p: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = M x."""
    n = n_dof(kind)
    if kind == HYDROFOIL2:
        out[0] = x[0]
        out[1] = x[1]
        return
    o = R6_M if kind == RIGID6 else S3_M
    if kind == RIGID6 and p[R6_DIAG] != 0.0:
        for i in range(6):
            out[i] = p[o + 7 * i] * x[i]
        return
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += p[o + i * n + j] * x[j]
        out[i] = s


@njit(cache=True)
def coriolis_matrix(kind: int, p: np.ndarray, nu: np.ndarray, C: np.ndarray) -> None:
    """Fill C(nu), computed from the mass matrix (Fossen 2011, Thm 3.2); skew-symmetric."""
    if kind == RIGID6:
        a = np.zeros(6)
        for i in range(6):
            s = 0.0
            for j in range(6):
                s += p[R6_MC + i * 6 + j] * nu[j]
            a[i] = s
        for i in range(6):
            for j in range(6):
                C[i, j] = 0.0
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
    elif kind == SURFACE3:
        m11 = p[S3_M + 0]
        m22 = p[S3_M + 4]
        m23 = p[S3_M + 5]
        c13 = -m22 * nu[1] - m23 * nu[2]
        c23 = m11 * nu[0]
        for i in range(3):
            for j in range(3):
                C[i, j] = 0.0
        C[0, 2] = c13
        C[1, 2] = c23
        C[2, 0] = -c13
        C[2, 1] = -c23
    else:
        for i in range(2):
            for j in range(2):
                C[i, j] = 0.0


@njit(cache=True)
def damping_matrix(kind: int, p: np.ndarray, nu: np.ndarray, D: np.ndarray) -> None:
    """Fill D(nu) (linear + quadratic damping). Hydrofoil: zero (its damping is inside f1)."""
    n = n_dof(kind)
    for i in range(n):
        for j in range(n):
            D[i, j] = 0.0
    if kind == RIGID6:
        for i in range(6):
            D[i, i] = p[R6_DL + i] + p[R6_DQ + i] * abs(nu[i])
    elif kind == SURFACE3:
        c = p[S3_D:S3_D + 15]
        u, v, r = nu[0], nu[1], nu[2]
        D[0, 0] = -c[0] - c[1] * abs(u) - c[2] * u * u
        D[1, 1] = -c[3] - c[4] * abs(v) - c[5] * abs(r)
        D[1, 2] = -c[6] - c[7] * abs(v) - c[8] * abs(r)
        D[2, 1] = -c[9] - c[10] * abs(v) - c[11] * abs(r)
        D[2, 2] = -c[12] - c[13] * abs(v) - c[14] * abs(r)


@njit(cache=True, inline="always")
def _surface3_cd_mul(p: np.ndarray, nu: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = (C(nu) + D(nu)) v of the 3-DOF vessel (the matrices of :func:`coriolis_matrix` and
    :func:`damping_matrix`)."""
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
def cd_mul(kind: int, p: np.ndarray, nu: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = (C(nu) + D(nu)) v without forming the matrices or allocating (the same C and D as
    :func:`coriolis_matrix` and :func:`damping_matrix`)."""
    if kind == RIGID6:
        _rigid6_c_mul(p, nu, v, out)
        for i in range(6):
            out[i] += (p[R6_DL + i] + p[R6_DQ + i] * abs(nu[i])) * v[i]
    elif kind == SURFACE3:
        _surface3_cd_mul(p, nu, v, out)
    else:
        for i in range(v.shape[0]):
            out[i] = 0.0


@njit(cache=True, inline="always")
def restoring(kind: int, p: np.ndarray, eta: np.ndarray, g: np.ndarray) -> None:
    """Fill the restoring vector g(eta) (Fossen 2011 eq. 4.6); zero for surface and hydrofoil."""
    if kind == RIGID6:
        W, B = p[R6_W], p[R6_B]
        xg, yg, zg = p[R6_RG], p[R6_RG + 1], p[R6_RG + 2]
        xb, yb, zb = p[R6_RB], p[R6_RB + 1], p[R6_RB + 2]
        cphi, sphi = math.cos(eta[3]), math.sin(eta[3])
        cth, sth = math.cos(eta[4]), math.sin(eta[4])
        g[0] = (W - B) * sth
        g[1] = -(W - B) * cth * sphi
        g[2] = -(W - B) * cth * cphi
        g[3] = -(yg * W - yb * B) * cth * cphi + (zg * W - zb * B) * cth * sphi
        g[4] = (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cphi
        g[5] = -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth
    else:
        for i in range(n_dof(kind)):
            g[i] = 0.0


@njit(cache=True, inline="always")
def _dot6(p: np.ndarray, off: int, x: np.ndarray) -> float:
    return (p[off] * x[0] + p[off + 1] * x[1] + p[off + 2] * x[2] + p[off + 3] * x[3] + p[off + 4] * x[4]
            + p[off + 5] * x[5])


@njit(cache=True, inline="always")
def _rigid6_c_mul(p: np.ndarray, nu: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = C(nu) v of a RIGID6 vehicle (Fossen 2011, Thm 3.2): with a = M_C nu split as (a1, a2)
    and v = (v1, v2), C(nu) v = [v2 x a1 ; v1 x a1 + v2 x a2]."""
    if p[R6_DIAG] != 0.0:
        a0 = p[R6_MC] * nu[0]
        a1 = p[R6_MC + 7] * nu[1]
        a2 = p[R6_MC + 14] * nu[2]
        a3 = p[R6_MC + 21] * nu[3]
        a4 = p[R6_MC + 28] * nu[4]
        a5 = p[R6_MC + 35] * nu[5]
    else:
        a0 = _dot6(p, R6_MC, nu)
        a1 = _dot6(p, R6_MC + 6, nu)
        a2 = _dot6(p, R6_MC + 12, nu)
        a3 = _dot6(p, R6_MC + 18, nu)
        a4 = _dot6(p, R6_MC + 24, nu)
        a5 = _dot6(p, R6_MC + 30, nu)
    v0, v1, v2, w0, w1, w2 = v[0], v[1], v[2], v[3], v[4], v[5]
    out[0] = w1 * a2 - w2 * a1
    out[1] = w2 * a0 - w0 * a2
    out[2] = w0 * a1 - w1 * a0
    out[3] = v1 * a2 - v2 * a1 + w1 * a5 - w2 * a4
    out[4] = v2 * a0 - v0 * a2 + w2 * a3 - w0 * a5
    out[5] = v0 * a1 - v1 * a0 + w0 * a4 - w1 * a3


@njit(cache=True, inline="always")
def _rigid6_n(p: np.ndarray, nu: np.ndarray, sth: float, cs: float, cc: float, out: np.ndarray,
              nur: np.ndarray) -> None:
    """C(nu) nu + D(nu_r) nu_r + g(eta) of a RIGID6 vehicle, g from s(theta), c(theta)s(phi),
    c(theta)c(phi); nu_r is the velocity relative to the water (= nu without current)."""
    _rigid6_c_mul(p, nu, nu, out)
    for i in range(6):
        out[i] += (p[R6_DL + i] + p[R6_DQ + i] * abs(nur[i])) * nur[i]
    W, B = p[R6_W], p[R6_B]
    xg, yg, zg = p[R6_RG], p[R6_RG + 1], p[R6_RG + 2]
    xb, yb, zb = p[R6_RB], p[R6_RB + 1], p[R6_RB + 2]
    out[0] += (W - B) * sth
    out[1] += -(W - B) * cs
    out[2] += -(W - B) * cc
    out[3] += -(yg * W - yb * B) * cc + (zg * W - zb * B) * cs
    out[4] += (zg * W - zb * B) * sth + (xg * W - xb * B) * cc
    out[5] += -(xg * W - xb * B) * cs - (yg * W - yb * B) * sth


@njit(cache=True, inline="always")
def n_terms(kind: int, p: np.ndarray, eta: np.ndarray, nu: np.ndarray, out: np.ndarray) -> None:
    """out = n(eta, nu) = C(nu) nu + D(nu) nu + g(eta) (hydrofoil: -(f1 + f2))."""
    if kind == RIGID6:
        cphi, sphi = math.cos(eta[3]), math.sin(eta[3])
        cth, sth = math.cos(eta[4]), math.sin(eta[4])
        _rigid6_n(p, nu, sth, cth * sphi, cth * cphi, out, nu)
    elif kind == SURFACE3:
        _surface3_cd_mul(p, nu, nu, out)
    else:
        z, th, zd, thd = eta[0], eta[1], nu[0], nu[1]
        ct = math.cos(th)
        tt = math.sin(th) / ct
        ue = p[H2_UE]
        for i in range(2):
            f = (
                p[H2_F1 + 4 * i] * z
                + p[H2_F1 + 4 * i + 1] * th
                + p[H2_F1 + 4 * i + 2] * zd / ct
                + p[H2_F1 + 4 * i + 3] * thd
                + p[H2_F2 + i] * ue * tt
            )
            out[i] = -f


@njit(cache=True, inline="always")
def n_terms_J(kind: int, p: np.ndarray, eta: np.ndarray, nu: np.ndarray, J: np.ndarray, out: np.ndarray) -> None:
    """n(eta, nu) like :func:`n_terms`, given J(eta) already filled: for RIGID6 the restoring terms
    need only s(theta) = -J[2,0], c(theta)s(phi) = J[2,1], c(theta)c(phi) = J[2,2], so no trig."""
    if kind != RIGID6:
        n_terms(kind, p, eta, nu, out)
        return
    _rigid6_n(p, nu, -J[2, 0], J[2, 1], J[2, 2], out, nu)


@njit(cache=True)
def kin_Jinv_mul_J(kind: int, J: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = J^-1 x given J filled: blkdiag(R^T, T^-1), T^-1 = [[1, 0, J20], [0, J44, J21], [0, J45, J22]]."""
    if kind == RIGID6:
        x0, x1, x2 = x[0], x[1], x[2]
        for i in range(3):
            out[i] = J[0, i] * x0 + J[1, i] * x1 + J[2, i] * x2
        x3, x4, x5 = x[3], x[4], x[5]
        out[3] = x3 + J[2, 0] * x5
        out[4] = J[4, 4] * x4 + J[2, 1] * x5
        out[5] = J[4, 5] * x4 + J[2, 2] * x5
    elif kind == SURFACE3:
        x0, x1 = x[0], x[1]
        out[0] = J[0, 0] * x0 + J[1, 0] * x1
        out[1] = J[0, 1] * x0 + J[1, 1] * x1
        out[2] = x[2]
    else:
        out[0] = x[0]
        out[1] = x[1]


@njit(cache=True)
def kin_Jdot_nu_J(kind: int, nu: np.ndarray, J: np.ndarray, out: np.ndarray) -> None:
    """out = J_dot(eta, nu) nu given J filled (no trig): translational R (w x v); rotational
    d/dt(T) w with c(phi) = J44, s(phi) = -J45, tan(theta), sec(theta) from rows 3 and 5."""
    if kind == RIGID6:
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
    elif kind == SURFACE3:
        u, v, r = nu[0], nu[1], nu[2]
        c, s = J[0, 0], J[1, 0]
        out[0] = r * (-s * u - c * v)
        out[1] = r * (c * u - s * v)
        out[2] = 0.0
    else:
        out[0] = 0.0
        out[1] = 0.0


@njit(cache=True, inline="always")
def input_map(kind: int, p: np.ndarray, u: np.ndarray, out: np.ndarray) -> None:
    """out = B_u u: generalised force produced by the plant input (identity except hydrofoil)."""
    if kind == HYDROFOIL2:
        out[0] = p[H2_B] * u[0] + p[H2_B + 1] * u[1]
        out[1] = p[H2_B + 2] * u[0] + p[H2_B + 3] * u[1]
    else:
        for i in range(u.shape[0]):
            out[i] = u[i]


@njit(cache=True)
def input_map_inv(kind: int, p: np.ndarray, f: np.ndarray, out: np.ndarray) -> None:
    """out = B_u^-1 f: plant input that produces the generalised force f."""
    if kind == HYDROFOIL2:
        out[0] = p[H2_BINV] * f[0] + p[H2_BINV + 1] * f[1]
        out[1] = p[H2_BINV + 2] * f[0] + p[H2_BINV + 3] * f[1]
    else:
        for i in range(f.shape[0]):
            out[i] = f[i]


# ---- environment (water velocity field, RIGID6 only) --------------------------------------
ENV_NONE = 0
ENV_CURRENT = 1  # uniform current only
ENV_AIRY_PROGRESSIVE = 2  # deep-water Airy wave travelling along +x (earth), plus the current
ENV_AIRY_STANDING = 3  # standing wave with an antinode at x = x_a, amplitude ramped over `ramp` s
# layout: [kind, a (m), omega (rad/s), k (rad/m), ramp (s), vc_x, vc_y, vc_z (m/s, earth),
#          m_fk_x, m_fk_y, m_fk_z (kg: rho*volume + added mass, per translational axis), x_a (m)]
ENV_LEN = 12


@njit(cache=True)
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


@njit(cache=True)
def env_forces(p: np.ndarray, ep: np.ndarray, t: float, eta: np.ndarray, nu: np.ndarray, J: np.ndarray,
               nur: np.ndarray, f: np.ndarray, vw: np.ndarray, aw: np.ndarray) -> None:
    """Relative velocity nu_r = nu - [R^T v_w; 0] and the inertial (Froude-Krylov + added-mass)
    force f = [M_fk R^T a_w; 0] for a RIGID6 vehicle, with J = J(eta) filled (R = J[:3, :3])."""
    water_velocity(ep, t, eta[0], eta[2], vw, aw)
    for i in range(3):
        vb = J[0, i] * vw[0] + J[1, i] * vw[1] + J[2, i] * vw[2]
        ab = J[0, i] * aw[0] + J[1, i] * aw[1] + J[2, i] * aw[2]
        nur[i] = nu[i] - vb
        f[i] = ep[8 + i] * ab
    for i in range(3, 6):
        nur[i] = nu[i]
        f[i] = 0.0


@njit(cache=True)
def env_wrench(p: np.ndarray, ep: np.ndarray, t: float, x: np.ndarray, out: np.ndarray, J: np.ndarray,
               nur: np.ndarray, f: np.ndarray, vw: np.ndarray, aw: np.ndarray) -> None:
    """The environment's effective wrench on a RIGID6 vehicle (logged as ground truth):
    D(nu) nu - D(nu_r) nu_r + inertial force. J (6x6), nur, f (6) and vw, aw (3) are scratch
    (nothing is allocated: the loop calls this at every logged step)."""
    eta = x[:6]
    nu = x[6:]
    kin_J(RIGID6, eta, J)
    env_forces(p, ep, t, eta, nu, J, nur, f, vw, aw)
    for i in range(6):
        dn = (p[R6_DL + i] + p[R6_DQ + i] * abs(nu[i])) * nu[i]
        dr = (p[R6_DL + i] + p[R6_DQ + i] * abs(nur[i])) * nur[i]
        out[i] = dn - dr + f[i]


@njit(cache=True)
def _n_in_water(p, ep, t, eta, nu, J, nur, vw, aw, out, f):
    """n(eta, nu) in moving water, minus the inertial force (kept out of line: still water is the
    common case and the hot path stays small)."""
    env_forces(p, ep, t, eta, nu, J, nur, f, vw, aw)
    _rigid6_n(p, nu, -J[2, 0], J[2, 1], J[2, 2], out, nur)
    for i in range(6):
        out[i] -= f[i]  # the force enters with a minus inside n


@njit(cache=True)
def plant_deriv(
    kind: int, p: np.ndarray, x: np.ndarray, u: np.ndarray, d: np.ndarray, dx: np.ndarray,
    J: np.ndarray, w1: np.ndarray, w2: np.ndarray, eta: np.ndarray, nu: np.ndarray,
    t: float, ep: np.ndarray, nur: np.ndarray, vw: np.ndarray, aw: np.ndarray,
) -> None:
    """State derivative of x = [eta, nu] at time t under input u and disturbance d (frame of nu).

    ``ep`` is the environment (empty or kind ENV_NONE: still water). ``J``, ``w1``, ``w2``,
    ``eta``, ``nu``, ``nur`` (n) and ``vw``, ``aw`` (3) are scratch arrays, so nothing is
    allocated or sliced per call.
    """
    n = n_dof(kind)
    for i in range(n):
        eta[i] = x[i]
        nu[i] = x[n + i]
    kin_J(kind, eta, J)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += J[i, j] * nu[j]
        dx[i] = s
    if kind == RIGID6 and ep.shape[0] > 0 and ep[0] != ENV_NONE:
        _n_in_water(p, ep, t, eta, nu, J, nur, vw, aw, w1, w2)
    else:
        n_terms_J(kind, p, eta, nu, J, w1)
    input_map(kind, p, u, w2)
    for i in range(n):
        w2[i] = w2[i] + d[i] - w1[i]
    mass_inv_mul(kind, p, w2, w1)
    for i in range(n):
        dx[n + i] = w1[i]


@njit(cache=True)
def model_terms(kind: int, p: np.ndarray, eta: np.ndarray, nu: np.ndarray, J: np.ndarray, nn: np.ndarray) -> None:
    """J = J(eta) and nn = n(eta, nu) of a vehicle at one state (what every controller and observer is
    handed at a control instant; compiled once, outside the per-block control updates)."""
    kin_J(kind, eta, J)
    n_terms_J(kind, p, eta, nu, J, nn)
