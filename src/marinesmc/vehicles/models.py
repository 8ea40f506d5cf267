"""Vehicle models: named parameter sets (SI, SNAME signs) and their packing for the kernels.

Sign convention (Fossen/SNAME): hydrodynamic derivatives keep their physical sign, e.g.
``X_u < 0`` and ``X_udot < 0``; ``M_A = -diag(X_udot, ...)`` and ``D = -diag(X_u + X_uu|u|, ...)``
are then positive. ``X_uu`` stands for X_{u|u|}, ``Y_rv`` for Y_{|r|v}, and so on.
Sources: ``shared/spec/vehicles.md`` (sections a-d).

A :class:`Vehicle` is plain data: the model name, the parameter-set variant, the resolved
parameter dict and options. :meth:`Vehicle.pack` gives the float64 array a kernel reads.
The plant and the controller's nominal model are two Vehicles that may differ (mismatch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ScenarioError
from . import kernels as K

# --------------------------------------------------------------------------- parameter sets
_ZHOU2024 = {
    # Zhou & Mu 2024, Table 1 (vehicles.md a). Origin at CG; CB 5 cm above CG (A-3 assumption).
    "m": 23.5, "Ix": 10.13, "Iy": 16.48, "Iz": 17.52,
    "X_udot": -17.25, "Y_vdot": -20.22, "Z_wdot": -22.73,
    "K_pdot": -2.65, "M_qdot": -1.23, "N_rdot": -6.23,
    "X_u": -36.27, "Y_v": -43.72, "Z_w": -105.29, "K_p": -7.86, "M_q": -8.16, "N_r": -10.21,
    "X_uu": -9.44, "Y_vv": -13.53, "Z_ww": -35.62, "K_pp": -10.65, "M_qq": -9.23, "N_rr": -102.32,
    "g": 9.81, "xG": 0.0, "yG": 0.0, "zG": 0.0, "xB": 0.0, "yB": 0.0, "zB": -0.05,
}

_VONBENZON2022 = {
    # BlueROV2 Heavy, von Benzon et al. 2022 Table A1 (vehicles.md c). K_pdot: 0.189 (not 0.1858).
    "m": 13.5, "volume": 0.0134, "rho": 1000.0, "g": 9.82,
    "Ix": 0.26, "Iy": 0.23, "Iz": 0.37,
    "X_udot": -6.36, "Y_vdot": -7.12, "Z_wdot": -18.68,
    "K_pdot": -0.189, "M_qdot": -0.135, "N_rdot": -0.222,
    "X_u": -13.7, "Y_v": 0.0, "Z_w": -33.0, "K_p": 0.0, "M_q": -0.8, "N_r": 0.0,
    "X_uu": -141.0, "Y_vv": -217.0, "Z_ww": -190.0, "K_pp": -1.19, "M_qq": -0.47, "N_rr": -1.5,
    "xG": 0.0, "yG": 0.0, "zG": 0.0, "xB": 0.0, "yB": 0.0, "zB": -0.01,
}

_WU2018 = {
    # BlueROV2 (Wu 2018 via the OsloMet Heavy Simulink model), vehicles.md c "alternative set".
    "m": 11.5, "W": 112.8, "B": 114.8, "g": 9.81,
    "Ix": 0.16, "Iy": 0.16, "Iz": 0.16,
    "X_udot": -5.5, "Y_vdot": -12.7, "Z_wdot": -14.57,
    "K_pdot": -0.12, "M_qdot": -0.12, "N_rdot": -0.12,
    "X_u": -4.03, "Y_v": -6.22, "Z_w": -5.18, "K_p": -0.07, "M_q": -0.07, "N_r": -0.07,
    "X_uu": -18.18, "Y_vv": -21.66, "Z_ww": -36.99, "K_pp": -1.55, "M_qq": -1.55, "N_rr": -1.55,
    "xG": 0.0, "yG": 0.0, "zG": 0.02, "xB": 0.0, "yB": 0.0, "zB": 0.0,
}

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

_HYDROFOIL_LIU2019 = {
    # Liu et al. 2019 Table 1 (vehicles.md d); a_i = (.)/(Z_wdot - m), b_i = (.)/(M_qdot - I_y).
    "a1": 6.06, "a2": 0.338, "a3": 3.41, "a4": 42.4, "a5": 454.0, "a6": 51.5, "a7": 62.9,
    "b1": 0.016, "b2": 0.0, "b3": 0.069, "b4": 8.45, "b5": 0.654, "b6": -4.58, "b7": 1.88,
    "U_e": 22.9, "m": 2.62e5, "Iy": 3.9e5, "L_s": 17.86,
}


@dataclass(frozen=True)
class ModelInfo:
    """What the rest of the package needs to know about a vehicle model."""

    name: str
    kind: int
    description: str
    variants: dict[str, dict[str, float]]
    default_variant: str
    dof: tuple[str, ...]
    dof_units: tuple[str, ...]
    #: names of the components of nu (body velocities; hydrofoil: earth rates)
    vel: tuple[str, ...]
    vel_units: tuple[str, ...]
    inputs: tuple[str, ...]
    input_units: tuple[str, ...]
    angles: tuple[bool, ...]
    #: parameters that a global mismatch ``scale`` multiplies (model coefficients, not geometry)
    scalable: tuple[str, ...]
    options: dict[str, tuple[str, ...]] = field(default_factory=dict)


_R6_SCALABLE = (
    "m", "Ix", "Iy", "Iz", "X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot",
    "X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r", "X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr",
)
_CS2_SCALABLE = tuple(k for k in _CS2_TAN2025 if k != "xg")
_H2_SCALABLE = tuple(f"a{i}" for i in range(1, 8)) + tuple(f"b{i}" for i in range(1, 8))

MODELS: dict[str, ModelInfo] = {
    "zhou2024_rov": ModelInfo(
        name="zhou2024_rov", kind=K.RIGID6,
        description="6-DOF ROV of Zhou & Mu 2024 (Table 1), diagonal M, W = B",
        variants={"zhou2024": _ZHOU2024}, default_variant="zhou2024",
        dof=("x", "y", "z", "phi", "theta", "psi"), dof_units=("m", "m", "m", "rad", "rad", "rad"),
        vel=("u", "v", "w", "p", "q", "r"), vel_units=("m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"),
        inputs=("X", "Y", "Z", "K", "M", "N"), input_units=("N", "N", "N", "N*m", "N*m", "N*m"),
        angles=(False, False, False, True, True, True), scalable=_R6_SCALABLE,
        # 'printed': rotational block of C uses the rigid-body inertias only (paper eq. 7 as printed)
        options={"coriolis": ("printed", "fossen")},
    ),
    "bluerov2_heavy": ModelInfo(
        name="bluerov2_heavy", kind=K.RIGID6,
        description="BlueROV2 Heavy 6-DOF rigid body (von Benzon et al. 2022; Wu 2018 alternative)",
        variants={"vonbenzon2022": _VONBENZON2022, "wu2018": _WU2018}, default_variant="vonbenzon2022",
        dof=("x", "y", "z", "phi", "theta", "psi"), dof_units=("m", "m", "m", "rad", "rad", "rad"),
        vel=("u", "v", "w", "p", "q", "r"), vel_units=("m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"),
        inputs=("X", "Y", "Z", "K", "M", "N"), input_units=("N", "N", "N", "N*m", "N*m", "N*m"),
        angles=(False, False, False, True, True, True), scalable=_R6_SCALABLE,
        options={"coriolis": ("fossen",)},
    ),
    "cybership2": ModelInfo(
        name="cybership2", kind=K.SURFACE3,
        description="Cybership II 3-DOF surface vessel (Tan 2025 magnitudes, Skjetne 2004 signs)",
        variants={"tan2025": _CS2_TAN2025, "skjetne2004": _CS2_SKJETNE2004}, default_variant="tan2025",
        dof=("x", "y", "psi"), dof_units=("m", "m", "rad"),
        vel=("u", "v", "r"), vel_units=("m/s", "m/s", "rad/s"),
        inputs=("X", "Y", "N"), input_units=("N", "N", "N*m"),
        angles=(False, False, True), scalable=_CS2_SCALABLE,
    ),
    "hydrofoil_liu2019": ModelInfo(
        name="hydrofoil_liu2019", kind=K.HYDROFOIL2,
        description="Fully-submerged hydrofoil craft, heave/pitch state-space model (Liu et al. 2019)",
        variants={"liu2019": _HYDROFOIL_LIU2019}, default_variant="liu2019",
        dof=("z", "theta"), dof_units=("m", "rad"),
        vel=("z_dot", "theta_dot"), vel_units=("m/s", "rad/s"),
        inputs=("delta_e", "delta_f"), input_units=("rad", "rad"),
        angles=(False, True), scalable=_H2_SCALABLE,
    ),
}


def model_info(name: str) -> ModelInfo:
    try:
        return MODELS[name]
    except KeyError:
        raise ScenarioError(
            "vehicle.model", f"unknown vehicle {name!r}; allowed: {', '.join(sorted(MODELS))}"
        ) from None


@dataclass(frozen=True)
class Vehicle:
    """A resolved vehicle: model, variant, every parameter (SI, SNAME signs) and options."""

    model: str
    variant: str
    params: dict[str, float]
    options: dict[str, Any]

    @property
    def info(self) -> ModelInfo:
        return MODELS[self.model]

    @property
    def kind(self) -> int:
        return self.info.kind

    @property
    def n(self) -> int:
        return len(self.info.dof)

    def pack(self) -> np.ndarray:
        """Float64 parameter array in the layout of :mod:`marinesmc.vehicles.kernels`."""
        if self.kind == K.RIGID6:
            return _pack_rigid6(self.params, self.options)
        if self.kind == K.SURFACE3:
            return _pack_surface3(self.params)
        return _pack_hydrofoil(self.params)

    # convenience numpy views for tests and users -----------------------------------------
    def M(self) -> np.ndarray:
        """Mass matrix including added mass."""
        p = self.pack()
        n = self.n
        out = np.zeros((n, n))
        K.mass_matrix(self.kind, p, out)
        return out

    def C(self, nu: np.ndarray) -> np.ndarray:
        """Coriolis-centripetal matrix C(nu)."""
        out = np.zeros((self.n, self.n))
        K.coriolis_matrix(self.kind, self.pack(), np.asarray(nu, float), out)
        return out

    def D(self, nu: np.ndarray) -> np.ndarray:
        """Damping matrix D(nu)."""
        out = np.zeros((self.n, self.n))
        K.damping_matrix(self.kind, self.pack(), np.asarray(nu, float), out)
        return out

    def g(self, eta: np.ndarray) -> np.ndarray:
        """Restoring vector g(eta)."""
        out = np.zeros(self.n)
        K.restoring(self.kind, self.pack(), np.asarray(eta, float), out)
        return out


def build_vehicle(
    model: str,
    variant: str | None = None,
    params: dict[str, float] | None = None,
    options: dict[str, Any] | None = None,
) -> Vehicle:
    """Resolve a vehicle from its model name, variant and parameter overrides."""
    info = model_info(model)
    variant = variant or info.default_variant
    if variant not in info.variants:
        raise ScenarioError(
            "vehicle.variant",
            f"unknown variant {variant!r} for {model}; allowed: {', '.join(info.variants)}",
        )
    p = dict(info.variants[variant])
    for k, v in (params or {}).items():
        if k not in p and not (info.kind == K.RIGID6 and k in ("W", "B")):
            raise ScenarioError(
                f"vehicle.params.{k}", f"unknown parameter for {model}; allowed: {', '.join(sorted(p))}"
            )
        p[k] = float(v)
    opts: dict[str, Any] = {}
    for oname, allowed in info.options.items():
        opts[oname] = allowed[0]
    for k, v in (options or {}).items():
        if k not in info.options:
            raise ScenarioError(
                f"vehicle.options.{k}",
                f"unknown option for {model}; allowed: {', '.join(info.options) or 'none'}",
            )
        if v not in info.options[k]:
            raise ScenarioError(
                f"vehicle.options.{k}", f"{v!r} not allowed; allowed: {', '.join(info.options[k])}"
            )
        opts[k] = v
    for k, v in p.items():
        if not math.isfinite(v):
            raise ScenarioError(f"vehicle.params.{k}", f"must be a finite number, got {v}")
    veh = Vehicle(model=model, variant=variant, params=p, options=opts)
    _check_physical(veh)
    return veh


def perturbed(vehicle: Vehicle, scale: float = 1.0, factors: dict[str, float] | None = None) -> Vehicle:
    """A copy of ``vehicle`` whose model coefficients are multiplied (plant/model mismatch).

    ``scale`` multiplies every coefficient in ``ModelInfo.scalable`` (mass, inertia, added mass,
    damping; a_i, b_i for the hydrofoil); ``factors`` multiplies named parameters on top.
    """
    info = vehicle.info
    p = dict(vehicle.params)
    if scale != 1.0:
        for k in info.scalable:
            p[k] = p[k] * scale
    for k, f in (factors or {}).items():
        if k not in p:
            raise ScenarioError(
                f"vehicle.mismatch.factors.{k}",
                f"unknown parameter for {vehicle.model}; allowed: {', '.join(sorted(p))}",
            )
        p[k] = p[k] * float(f)
    veh = Vehicle(model=vehicle.model, variant=vehicle.variant, params=p, options=dict(vehicle.options))
    _check_physical(veh, field_prefix="vehicle.mismatch")
    return veh


def _check_physical(veh: Vehicle, field_prefix: str = "vehicle.params") -> None:
    M = veh.M()
    try:
        ev = np.linalg.eigvalsh(0.5 * (M + M.T))
    except np.linalg.LinAlgError:  # pragma: no cover - eigvalsh of a finite symmetric matrix
        ev = np.array([-1.0])
    if veh.kind != K.HYDROFOIL2 and not np.all(ev > 0):
        raise ScenarioError(field_prefix, f"mass matrix of {veh.model} is not positive definite")
    if veh.kind == K.HYDROFOIL2:
        B = _hydro_B(veh.params)
        if abs(np.linalg.det(B)) < 1e-9:
            raise ScenarioError(field_prefix, "hydrofoil input matrix B is singular")


# --------------------------------------------------------------------------- packing
def _pack_rigid6(p: dict[str, float], options: dict[str, Any]) -> np.ndarray:
    m = p["m"]
    rg = np.array([p["xG"], p["yG"], p["zG"]])
    rb = np.array([p["xB"], p["yB"], p["zB"]])
    Io = np.diag([p["Ix"], p["Iy"], p["Iz"]])
    S = np.array([[0, -rg[2], rg[1]], [rg[2], 0, -rg[0]], [-rg[1], rg[0], 0]])
    M_RB = np.zeros((6, 6))
    M_RB[:3, :3] = m * np.eye(3)
    M_RB[:3, 3:] = -m * S
    M_RB[3:, :3] = m * S
    # inertia about the origin (parallel-axis theorem), Fossen eq. 3.44
    M_RB[3:, 3:] = Io - m * S @ S
    M_A = -np.diag([p[k] for k in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot")])
    M = M_RB + M_A
    if options.get("coriolis") == "printed":
        # Zhou & Mu 2024 eq. 7 as printed: translational block with added mass, rotational
        # block with rigid-body inertias only.
        MC = np.diag([m - p["X_udot"], m - p["Y_vdot"], m - p["Z_wdot"], p["Ix"], p["Iy"], p["Iz"]])
    else:
        MC = M
    Dl = -np.array([p[k] for k in ("X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r")])
    Dq = -np.array([p[k] for k in ("X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr")])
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
    out = np.zeros(K.R6_LEN)
    out[K.R6_M:K.R6_M + 36] = M.ravel()
    out[K.R6_MINV:K.R6_MINV + 36] = np.linalg.inv(M).ravel()
    out[K.R6_MC:K.R6_MC + 36] = MC.ravel()
    out[K.R6_DL:K.R6_DL + 6] = Dl
    out[K.R6_DQ:K.R6_DQ + 6] = Dq
    out[K.R6_W] = W
    out[K.R6_B] = B
    out[K.R6_RG:K.R6_RG + 3] = rg
    out[K.R6_RB:K.R6_RB + 3] = rb
    diag = not np.any(M - np.diag(np.diag(M))) and not np.any(MC - np.diag(np.diag(MC)))
    out[K.R6_DIAG] = 1.0 if diag else 0.0
    return out


def _pack_surface3(p: dict[str, float]) -> np.ndarray:
    m = p["m"]
    M = np.array(
        [
            [m - p["X_udot"], 0.0, 0.0],
            [0.0, m - p["Y_vdot"], m * p["xg"] - p["Y_rdot"]],
            [0.0, m * p["xg"] - p["N_vdot"], p["Iz"] - p["N_rdot"]],
        ]
    )
    out = np.zeros(K.S3_LEN)
    out[K.S3_M:K.S3_M + 9] = M.ravel()
    out[K.S3_MINV:K.S3_MINV + 9] = np.linalg.inv(M).ravel()
    names = ("X_u", "X_uu", "X_uuu", "Y_v", "Y_vv", "Y_rv", "Y_r", "Y_vr", "Y_rr",
             "N_v", "N_vv", "N_rv", "N_r", "N_vr", "N_rr")
    out[K.S3_D:K.S3_D + 15] = [p[k] for k in names]
    return out


def _hydro_B(p: dict[str, float]) -> np.ndarray:
    a = [None] + [p[f"a{i}"] for i in range(1, 8)]
    b = [None] + [p[f"b{i}"] for i in range(1, 8)]
    den = 1.0 - a[3] * b[1]
    return np.array([[a[3] * b[6] - a[6], a[3] * b[7] - a[7]], [a[6] * b[1] - b[6], a[7] * b[1] - b[7]]]) / den


def _pack_hydrofoil(p: dict[str, float]) -> np.ndarray:
    """Liu et al. 2019 state-space form (spec 2.3, all-plus f1 reading, A-1)."""
    a = [None] + [p[f"a{i}"] for i in range(1, 8)]
    b = [None] + [p[f"b{i}"] for i in range(1, 8)]
    den = 1.0 - a[3] * b[1]
    F1 = np.array(
        [
            [a[3] * b[3] - a[2], a[3] * b[5] - a[5], a[3] * b[2] - a[1], a[3] * b[4] - a[4]],
            [a[2] * b[1] - b[3], a[5] * b[1] - b[5], a[1] * b[1] - b[2], a[4] * b[1] - b[4]],
        ]
    ) / den
    F2 = np.array([a[3] * b[2] - a[1], a[1] * b[1] - b[2]]) / den
    B = _hydro_B(p)
    D = np.array([[-1.0, a[3]], [b[1], -1.0]]) / den
    out = np.zeros(K.H2_LEN)
    out[K.H2_F1:K.H2_F1 + 8] = F1.ravel()
    out[K.H2_F2:K.H2_F2 + 2] = F2
    out[K.H2_UE] = p["U_e"]
    out[K.H2_B:K.H2_B + 4] = B.ravel()
    out[K.H2_BINV:K.H2_BINV + 4] = np.linalg.inv(B).ravel()
    out[K.H2_D:K.H2_D + 4] = D.ravel()
    return out
