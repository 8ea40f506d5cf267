"""The vehicle block: what a vehicle structure provides, and the nominal model that controllers read.

Every vehicle is written in the generalised Fossen form

    eta_dot = J(eta) nu
    M nu_dot + n(eta, nu) = B_u u + d,      n = C(nu) nu + D(nu) nu + g(eta)

with ``d`` the disturbance in the frame of ``nu`` (body frame for a 6-DOF or 3-DOF vessel). A
**vehicle structure** (``rigid6.py``, ``surface3.py``, ``hydrofoil2.py`` in this folder) is one file
holding its named models and their parameter sets, its packing (parameters -> one float64 array) and
four compiled kernels with the signatures below. :func:`register_vehicle` registers it by name; a
scenario's ``vehicle.model`` names one of its models. The loop receives the four kernels as function
pointers, so it is compiled once for every vehicle, and a run compiles only the vehicle it uses.

Kernels of a structure (``p``: its packed parameters, ``ep``: the environment, empty in still water;
all arrays float64 and C-contiguous)::

    rk4_step(p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J) -> code
        one RK4 step of x = [eta, nu] from t to t + dt under the input u (held) and the disturbance
        of rows j, j + 1, j + 2 of ``dstage`` (at t, t + dt/2, t + dt; earth frame where ``earth``,
        else the frame of nu). The new state goes to S[S_XT]; code 0 ok, 1 non-finite, 2 above
        max_abs, 3 the attitude reached a singularity (see marinesmc.sim.loop). S, J: scratch.
    model(p, eta, nu, need, MX, VC) -> None
        the nominal model at a measurement: MX[MX_J], MX[MX_JINV], VC[VC_N] = n(eta, nu),
        VC[VC_JDOT_NU]; MX[MX_JDOT] with ``need & NEED_JDOT``, MX[MX_C], MX[MX_D] with NEED_CD,
        VC[VC_G] with NEED_G. The constant rows (M, M^-1, B_u, B_u^-1, info) are filled at build.
    kinematics(eta, MX) -> None
        MX[MX_J] = J(eta) and MX[MX_JINV] = J(eta)^-1 only.
    truth(p, ep, t, x, tau, earth, d, S, J) -> None
        the disturbance the plant feels at state x, in the frame of nu (logged as ground truth):
        ``tau`` (earth frame where ``earth``) plus the wrench of moving water, if any.

Controllers and observers never see a structure: they read the nominal model through ``MX`` (n x n
matrices) and ``VC`` (n-vectors) with the helpers at the end of this file, which is why one
controller runs on every vehicle. B_u is stored n x n: an input beyond the vehicle's inputs is a
zero column.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit, types

from marinesmc.blocks import NEED_CD, NEED_G, NEED_JDOT, NEEDS  # noqa: F401  (the flags structures read)
from marinesmc.errors import ScenarioError

# ---- the nominal model's matrices MX (N_MX x n x n) and vectors VC (N_VC x n) ----------------------
MX_M = 0  # mass matrix M = M_RB + M_A (constant)
MX_MINV = 1  # M^-1 (constant)
MX_B = 2  # input map B_u (constant; n x n, zero columns beyond the inputs)
MX_BINV = 3  # B_u^-1 (constant)
MX_J = 4  # J(eta) at the measurement
MX_JINV = 5  # J(eta)^-1
MX_JDOT = 6  # dJ/dt along the motion (with NEED_JDOT)
MX_C = 7  # C(nu) (with NEED_CD)
MX_D = 8  # D(nu) (with NEED_CD)
MX_INFO = 9  # [0, 0] = INFO_M_DIAG where M and M^-1 are diagonal, + INFO_B_EYE where B_u = I (fast paths)
N_MX = 10
INFO_M_DIAG = 1
INFO_B_EYE = 2
VC_N = 0  # n(eta, nu) = C(nu) nu + D(nu) nu + g(eta)
VC_JDOT_NU = 1  # J_dot(eta, nu) nu
VC_G = 2  # g(eta) (with NEED_G)
N_VC = 3

# ---- rows of the plant's scratch S (N_S x 2n) ------------------------------------------------------
S_K1, S_K2, S_K3, S_K4, S_XT = 0, 1, 2, 3, 4  # RK4 slopes and the new state (2n)
S_D, S_ETA, S_NU, S_W1, S_W2, S_NUR, S_VW, S_AW, S_F, S_X0 = 5, 6, 7, 8, 9, 10, 11, 12, 13, 14
N_S = 15

_f8 = types.float64[::1]
_f8_2 = types.float64[:, ::1]
_f8_3 = types.float64[:, :, ::1]
RK4_SIG = types.int64(_f8, _f8, types.float64, types.float64, _f8, _f8, _f8_2, types.int64, types.boolean,
                      types.float64, _f8_2, _f8_2)
MODEL_SIG = types.void(_f8, _f8, _f8, types.int64, _f8_3, _f8_2)
KIN_SIG = types.void(_f8, _f8_3)
TRUTH_SIG = types.void(_f8, _f8, types.float64, _f8, _f8, types.boolean, _f8, _f8_2, _f8_2)
RK4_TYPE = types.FunctionType(RK4_SIG)
MODEL_TYPE = types.FunctionType(MODEL_SIG)
KIN_TYPE = types.FunctionType(KIN_SIG)
TRUTH_TYPE = types.FunctionType(TRUTH_SIG)


@dataclass(frozen=True)
class ModelInfo:
    """A named vehicle model: its structure, parameter sets and what the rest of the package shows."""

    name: str
    structure: str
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
    #: parameters that may be given although no variant sets them (e.g. W and B of a 6-DOF body)
    extra_params: tuple[str, ...] = ()
    #: parameters given as vectors or matrices (nested lists); every other parameter is one number
    matrix_params: tuple[str, ...] = ()

    def controlled(self, guided: bool = False) -> tuple[str, ...]:
        """The names of the DOFs as a controller sees them: ``dof``, with x and y named by their speeds (u, v)
        under path-following guidance, whose controller tracks the speeds along the path."""
        if not guided:
            return self.dof
        return tuple(self.vel[i] if d in ("x", "y") else d for i, d in enumerate(self.dof))


@dataclass(frozen=True)
class VehicleStructure:
    """A registered vehicle structure: its kernels, packing and models (see the module docstring).

    ``pack(params, options) -> p``; ``constants(p) -> (M, B_u)`` as n x n arrays; ``check(vehicle,
    field_prefix)`` raises a ScenarioError for a non-physical parameter set. ``body_frame``: nu and d
    are body-frame velocities and forces (a body wrench can be allocated to thrusters). ``pitch``: the
    index of theta in eta where the zyx Euler singularity applies (-1: none). ``water``: whether the
    plant takes a water velocity field (it has ``water_kernels``)."""

    name: str
    n: int
    module: str
    models: dict[str, ModelInfo]
    pack: Callable[[dict[str, float], dict[str, Any]], np.ndarray]
    constants: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    check: Callable[[Any, str], None]
    rk4_step: Any
    model: Any
    kinematics: Any
    truth: Any
    body_frame: bool = True
    pitch: int = -1
    #: ``(rk4_step, truth)`` for a run in a water velocity field (``water``): kernels of their own, so a
    #: still-water run compiles none of the moving-water model
    water_kernels: tuple[Any, Any] | None = None
    #: ``environment(spec, p) -> ep``: the packed water field of an ``environment`` section for the packed
    #: plant ``p``; it raises a ScenarioError for a field the structure does not model (with water_kernels)
    environment: Callable[[Any, np.ndarray], np.ndarray] | None = None

    @property
    def water(self) -> bool:
        """Whether the plant takes a water velocity field (it has the kernels for one)."""
        return self.water_kernels is not None

    #: ``prepare(model, params, options, field_prefix) -> params``: checks and normalises a parameter dict
    #: before packing (matrices given as lists, diagonals as vectors); None: every parameter is one number
    prepare: Callable[[str, dict[str, Any], dict[str, Any], str], dict[str, Any]] | None = None


_STRUCTURES: dict[str, VehicleStructure] = {}
_MODELS: dict[str, ModelInfo] = {}


def register_vehicle(structure: VehicleStructure) -> VehicleStructure:
    """Register a vehicle structure and its models by name (a model name may be registered once)."""
    for nm in ("rk4_step", "model", "kinematics", "truth"):
        if not hasattr(getattr(structure, nm), "py_func"):
            raise TypeError(f"vehicle structure {structure.name!r}: {nm} must be a numba @njit function")
    for name, info in structure.models.items():
        old = _MODELS.get(name)
        if old is not None and old.structure != structure.name:
            raise ValueError(f"vehicle model {name!r} is already registered by structure {old.structure}")
        if info.structure != structure.name or len(info.dof) != structure.n:
            raise ValueError(f"vehicle model {name!r}: structure {info.structure!r} with {len(info.dof)} DOFs "
                             f"does not match {structure.name!r} ({structure.n})")
    _STRUCTURES[structure.name] = structure
    _MODELS.update(structure.models)
    return structure


def models() -> dict[str, ModelInfo]:
    """The registered vehicle models by name."""
    return dict(_MODELS)


def model_info(name: str, field_name: str = "vehicle.model") -> ModelInfo:
    """The registered model ``name``; an unknown name is a ScenarioError naming the registered ones."""
    info = _MODELS.get(name) if isinstance(name, str) else None
    if info is None:
        raise ScenarioError(field_name, f"unknown vehicle {name!r}; allowed: {', '.join(sorted(_MODELS))}")
    return info


def kernels(st: VehicleStructure, water: bool) -> tuple[Any, Any, Any, Any]:
    """(rk4_step, model, kinematics, truth) of a structure for a run with or without a water field."""
    if water:
        if st.water_kernels is None:
            raise ValueError(f"vehicle structure {st.name!r} has no water-field kernels")
        return st.water_kernels[0], st.model, st.kinematics, st.water_kernels[1]
    return st.rk4_step, st.model, st.kinematics, st.truth


def structure(name: str) -> VehicleStructure:
    """The registered structure ``name`` (a KeyError names the registered ones)."""
    try:
        return _STRUCTURES[name]
    except KeyError:
        raise KeyError(f"unknown vehicle structure {name!r}; registered: {', '.join(sorted(_STRUCTURES))}") from None


def param_array(p: dict[str, Any], k: str, shape: tuple[int, ...], prefix: str, model: str,
                diag_ok: bool = False) -> np.ndarray:
    """Parameter ``k`` of a generic model as a finite array of ``shape`` (a vector of its first dimension is
    its diagonal where ``diag_ok``); anything else is a one-line ScenarioError naming the entry."""
    v = p.get(k)
    dims = "x".join(map(str, shape))
    if v is None:
        raise ScenarioError(f"{prefix}.{k}", f"required by {model} ({dims} values)")
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ScenarioError(f"{prefix}.{k}", f"needs {dims} numbers") from None
    if diag_ok and a.shape == shape[:1]:
        a = np.diag(a)
    if a.shape != shape:
        raise ScenarioError(f"{prefix}.{k}", f"needs shape {dims}"
                            f"{' (or ' + str(shape[0]) + ' values for a diagonal)' if diag_ok else ''}, "
                            f"got {'x'.join(map(str, a.shape)) or 'a scalar'}")
    if not np.all(np.isfinite(a)):
        raise ScenarioError(f"{prefix}.{k}", "must be finite numbers")
    return a


def is_symmetric(a: np.ndarray) -> bool:
    """a = a^T to rounding."""
    return bool(np.allclose(a, a.T, rtol=1e-9, atol=1e-12 * max(1.0, float(np.max(np.abs(a))))))


def check_mass_matrix(veh: Any, field_prefix: str) -> None:
    """A structure's ``check`` for vehicles whose only physical condition is M = M^T > 0: a mass matrix
    (rigid body plus added mass) that is not positive definite is refused."""
    M, _ = veh.structure.constants(veh.pack())
    if not np.all(np.linalg.eigvalsh(0.5 * (M + M.T)) > 0):
        raise ScenarioError(field_prefix, f"mass matrix of {veh.model} is not positive definite")


def model_view(p: np.ndarray, st: VehicleStructure) -> tuple[np.ndarray, np.ndarray]:
    """(MX, VC) of a packed nominal vehicle with the constant rows filled (see the module docstring)."""
    n = st.n
    M, B = st.constants(p)
    MX = np.zeros((N_MX, n, n))
    VC = np.zeros((N_VC, n))
    MX[MX_M] = M
    MX[MX_MINV] = np.linalg.inv(M)
    MX[MX_B] = B
    MX[MX_BINV] = np.linalg.inv(B)
    diag = not np.any(M - np.diag(np.diag(M))) and not np.any(MX[MX_MINV] - np.diag(np.diag(MX[MX_MINV])))
    MX[MX_INFO, 0, 0] = (INFO_M_DIAG if diag else 0) + (INFO_B_EYE if np.array_equal(B, np.eye(n)) else 0)
    return MX, VC


# ---- small products the structures' kernels share (inlined: n is a constant at each call site) ------
@njit(cache=True, inline="always", _nrt=False)
def matvec(A: np.ndarray, x: np.ndarray, out: np.ndarray, n: int) -> None:
    """out = A x for the leading n x n block (e.g. eta_dot = J nu)."""
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += A[i, j] * x[j]
        out[i] = s


@njit(cache=True, inline="always", _nrt=False)
def matvec_t(A: np.ndarray, x: np.ndarray, out: np.ndarray, n: int) -> None:
    """out = A^T x (e.g. an earth-frame force in the body frame, J^T tau)."""
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += A[j, i] * x[j]
        out[i] = s


@njit(cache=True, inline="always", _nrt=False)
def packed_matvec(p: np.ndarray, off: int, x: np.ndarray, out: np.ndarray, o: int, n: int) -> None:
    """out[o:o + n] = A x with A the row-major n x n matrix at p[off] (e.g. nu_dot = M^-1 (...))."""
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += p[off + i * n + j] * x[j]
        out[o + i] = s


# ---- the generic RK4 step every structure's rk4_step calls with its own kernels --------------------
@njit(cache=True, inline="always", _nrt=False)
def rk4(deriv, to_body, attitude_ok, n, p, ep, t, dt, x, u, dstage, j, earth, max_abs, S, J):
    """One RK4 step with the structure's ``deriv(p, ep, t, x, u, d, dx, J, S)``, ``to_body(x, tau, J, d)``
    (d = J(eta)^T tau) and ``attitude_ok(eta_old, eta_new)``; see ``rk4_step`` in the module docstring."""
    nx = 2 * n
    k1, k2, k3, k4, xt, d = S[S_K1], S[S_K2], S[S_K3], S[S_K4], S[S_XT], S[S_D]
    # the four stages in one loop, so that ``deriv`` has one call site (inlined once)
    xs = x
    ts = t
    for st in range(4):
        if st > 0:  # xt = x + c k_(st-1): c = dt/2, dt/2, dt; the stage times t + dt/2, t + dt/2, t + dt
            kp = S[S_K1 + st - 1]
            c = dt if st == 3 else 0.5 * dt
            for i in range(nx):
                xt[i] = x[i] + c * kp[i]
            xs = xt
            ts = t + dt if st == 3 else t + 0.5 * dt
        row = j + (st + 1) // 2  # the disturbance of stages j, j + 1, j + 1, j + 2
        if earth:
            to_body(xs, dstage[row], J, d)
        elif st != 2:  # a disturbance in the frame of nu is the same at the two middle stages
            for i in range(n):
                d[i] = dstage[row, i]
        deriv(p, ep, ts, xs, u, d, S[S_K1 + st], J, S)
    code = 0
    for i in range(nx):
        xn = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if not math.isfinite(xn):
            code = 1
        elif abs(xn) > max_abs:
            code = 2
        xt[i] = xn
    if code == 0 and not attitude_ok(x, xt):
        code = 3
    return code


# ---- the nominal model, as controllers and observers use it ----------------------------------------
@njit(cache=True, inline="always", _nrt=False)
def mass_mul(MX: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = M x."""
    _mul(MX, MX_M, int(MX[MX_INFO, 0, 0]) & INFO_M_DIAG != 0, x, out)


@njit(cache=True, inline="always", _nrt=False)
def mass_inv_mul(MX: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = M^-1 x."""
    _mul(MX, MX_MINV, int(MX[MX_INFO, 0, 0]) & INFO_M_DIAG != 0, x, out)


@njit(cache=True, inline="always", _nrt=False)
def input_map(MX: np.ndarray, u: np.ndarray, out: np.ndarray) -> None:
    """out = B_u u: the generalised force the plant input produces."""
    if int(MX[MX_INFO, 0, 0]) & INFO_B_EYE != 0:
        for i in range(out.shape[0]):
            out[i] = u[i]
    else:
        _mul(MX, MX_B, False, u, out)


@njit(cache=True, inline="always", _nrt=False)
def input_map_inv(MX: np.ndarray, f: np.ndarray, out: np.ndarray) -> None:
    """out = B_u^-1 f: the plant input that produces the generalised force f."""
    if int(MX[MX_INFO, 0, 0]) & INFO_B_EYE != 0:
        for i in range(out.shape[0]):
            out[i] = f[i]
    else:
        _mul(MX, MX_BINV, False, f, out)


@njit(cache=True, inline="always", _nrt=False)
def jinv_mul(MX: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = J(eta)^-1 x (an earth-frame vector in the frame of nu)."""
    _mul(MX, MX_JINV, False, x, out)


@njit(cache=True, inline="always", _nrt=False)
def jdot_mul(MX: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = J_dot x (needs NEED_JDOT)."""
    _mul(MX, MX_JDOT, False, x, out)


@njit(cache=True, inline="always", _nrt=False)
def cd_mul(MX: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = C(nu) v + D(nu) v at the measured nu (needs NEED_CD)."""
    n = v.shape[0]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += MX[MX_C, i, j] * v[j]
        for j in range(n):
            s += MX[MX_D, i, j] * v[j]
        out[i] = s


@njit(cache=True, inline="always", _nrt=False)
def _mul(MX: np.ndarray, k: int, diag: bool, x: np.ndarray, out: np.ndarray) -> None:
    """out = MX[k] x (only the diagonal where ``diag``)."""
    if diag:
        for i in range(out.shape[0]):
            out[i] = MX[k, i, i] * x[i]
        return
    for i in range(out.shape[0]):
        s = 0.0
        for j in range(x.shape[0]):
            s += MX[k, i, j] * x[j]
        out[i] = s


@njit(cache=True, inline="always", _nrt=False)
def jdot_nu(VC: np.ndarray, out: np.ndarray) -> None:
    """out = J_dot(eta, nu) nu at the measurement."""
    for i in range(out.shape[0]):
        out[i] = VC[VC_JDOT_NU, i]
