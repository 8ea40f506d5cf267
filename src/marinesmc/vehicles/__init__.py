"""Vehicle models (parameter sets) and their compiled kernels."""

from .models import MODELS, ModelInfo, Vehicle, build_vehicle, model_info, perturbed

__all__ = ["MODELS", "ModelInfo", "Vehicle", "build_vehicle", "model_info", "perturbed"]
