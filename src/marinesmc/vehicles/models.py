"""Vehicles: a named model's resolved parameter set, and the registry of models by name.

A model belongs to a **vehicle structure** (:mod:`marinesmc.vehicles.base`): ``rigid6`` (zhou2024_rov,
bluerov2_heavy), ``surface3`` (cybership2), ``hydrofoil2`` (hydrofoil_liu2019). Each structure's file
holds its models' parameter sets (SI, SNAME signs), their packing and its compiled kernels.

A :class:`Vehicle` is plain data: the model name, the parameter-set variant, the resolved parameter
dict and options. :meth:`Vehicle.pack` gives the float64 array its structure's kernels read. The plant
and the controller's nominal model are two Vehicles that may differ (mismatch).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from marinesmc.errors import ScenarioError
from marinesmc.vehicles import base
from marinesmc.vehicles.base import MX_J, N_MX, ModelInfo, VehicleStructure, model_info

base.models()  # the built-in structures register themselves
#: the registered vehicle models by name, live: a plugin's register_vehicle adds to it (read only)
MODELS: dict[str, ModelInfo] = base._MODELS


@dataclass(frozen=True)
class Vehicle:
    """A resolved vehicle: model, variant, every parameter (SI, SNAME signs) and options."""

    model: str
    variant: str
    params: dict[str, float]
    options: dict[str, Any]

    @property
    def info(self) -> ModelInfo:
        """The registered :class:`ModelInfo` of the vehicle's model (DOF, velocity and input names, units)."""
        return model_info(self.model)

    @property
    def structure(self) -> VehicleStructure:
        """The registered vehicle structure (kernels, packing) the model belongs to."""
        return base.structure(self.info.structure)

    @property
    def n(self) -> int:
        """The number of DOFs: the length of the pose eta and of the velocity nu."""
        return len(self.info.dof)

    def pack(self) -> np.ndarray:
        """Float64 parameter array in the layout of the vehicle's structure."""
        return self.structure.pack(self.params, self.options)

    # convenience numpy views for tests and users -----------------------------------------
    def _view(self, eta: Any, nu: Any) -> tuple[np.ndarray, np.ndarray]:
        st = self.structure
        p = self.pack()
        MX, VC = base.model_view(p, st)
        e = np.zeros(self.n) if eta is None else np.ascontiguousarray(eta, dtype=float)
        v = np.zeros(self.n) if nu is None else np.ascontiguousarray(nu, dtype=float)
        st.model(p, e, v, base.NEED_CD | base.NEED_G | base.NEED_JDOT, MX, VC)
        return MX, VC

    def M(self) -> np.ndarray:
        """Mass matrix including added mass."""
        return self._view(None, None)[0][base.MX_M].copy()

    def C(self, nu: np.ndarray) -> np.ndarray:
        """Coriolis-centripetal matrix C(nu)."""
        return self._view(None, nu)[0][base.MX_C].copy()

    def D(self, nu: np.ndarray) -> np.ndarray:
        """Damping matrix D(nu)."""
        return self._view(None, nu)[0][base.MX_D].copy()

    def g(self, eta: np.ndarray) -> np.ndarray:
        """Restoring vector g(eta)."""
        return self._view(eta, None)[1][base.VC_G].copy()

    def n_terms(self, eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """n(eta, nu) = C(nu) nu + D(nu) nu + g(eta)."""
        return self._view(eta, nu)[1][base.VC_N].copy()


def build_vehicle(
    model: str,
    variant: str | None = None,
    params: dict[str, Any] | None = None,
    options: dict[str, Any] | None = None,
) -> Vehicle:
    """Resolve a vehicle from its model name, variant and parameter overrides (a number each; a generic
    model such as ``fossen6`` takes matrices as nested lists)."""
    info = model_info(model)
    variant = variant or info.default_variant
    if variant not in info.variants:
        raise ScenarioError(
            "vehicle.variant",
            f"unknown variant {variant!r} for {model}; allowed: {', '.join(info.variants)}",
        )
    p = dict(info.variants[variant])
    for k, v in (params or {}).items():
        if k not in p and k not in info.extra_params:
            allowed = ", ".join(sorted(set(p) | set(info.extra_params)))
            raise ScenarioError(f"vehicle.params.{k}", f"unknown parameter for {model}; allowed: {allowed}")
        if k in info.matrix_params:
            try:
                p[k] = np.asarray(v, dtype=float).tolist() if isinstance(v, list | tuple | np.ndarray) else v
            except (TypeError, ValueError):
                raise ScenarioError(f"vehicle.params.{k}", "needs numbers in rows of equal length (a vector or a "
                                    "matrix)") from None
        elif isinstance(v, list | tuple | np.ndarray):
            raise ScenarioError(f"vehicle.params.{k}", f"must be one number for {model}")
        else:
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
        if not np.all(np.isfinite(np.asarray(v, dtype=float))):
            raise ScenarioError(f"vehicle.params.{k}", f"must be finite numbers, got {v}")
    prep = base.structure(info.structure).prepare
    if prep is not None:
        p = {k: (v.tolist() if isinstance(v, np.ndarray) else v)
             for k, v in prep(model, p, opts, "vehicle.params").items()}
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
            p[k] = _times(p[k], scale)
    for k, f in (factors or {}).items():
        if k not in p:
            raise ScenarioError(
                f"vehicle.mismatch.factors.{k}",
                f"unknown parameter for {vehicle.model}; allowed: {', '.join(sorted(p))}",
            )
        p[k] = _times(p[k], float(f))
    veh = Vehicle(model=vehicle.model, variant=vehicle.variant, params=p, options=dict(vehicle.options))
    _check_physical(veh, field_prefix="vehicle.mismatch")
    return veh


def _times(v: Any, f: float) -> Any:
    """A parameter (a number, or a matrix as nested lists) times f."""
    if isinstance(v, list):
        return (np.asarray(v, dtype=float) * f).tolist()
    return v * f


def _check_physical(veh: Vehicle, field_prefix: str = "vehicle.params") -> None:
    veh.structure.check(veh, field_prefix)


def kinematics_matrix(veh: Vehicle, eta: np.ndarray, MX: np.ndarray | None = None) -> np.ndarray:
    """J(eta), which maps body velocity to earth-frame rates, of a vehicle at the pose eta (m, rad), from its
    structure's compiled kinematics: a view into ``MX`` (N_MX x n x n; a new buffer where not given)."""
    if MX is None:
        MX = np.zeros((N_MX, veh.n, veh.n))
    veh.structure.kinematics(np.ascontiguousarray(eta, dtype=np.float64), MX)
    return MX[MX_J]
