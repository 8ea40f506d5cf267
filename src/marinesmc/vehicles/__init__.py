"""Vehicles: one file per structure (``rigid6``, ``surface3``, ``hydrofoil2``), registered by name.

See :mod:`marinesmc.vehicles.base` for what a structure provides and for the nominal-model helpers
that controllers and observers use.
"""

from marinesmc.vehicles import hydrofoil2, rigid6, surface3  # noqa: E402,F401,I001  (importing registers them)
from marinesmc.vehicles.base import ModelInfo, VehicleStructure, model_info, register_vehicle
from marinesmc.vehicles.models import MODELS, Vehicle, build_vehicle, perturbed

__all__ = ["MODELS", "ModelInfo", "Vehicle", "VehicleStructure", "build_vehicle", "model_info", "perturbed",
           "register_vehicle"]
