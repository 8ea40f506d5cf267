"""marinesmc: robust motion control of marine vehicles.

Sliding-mode controllers, disturbance observers and a compiled (numba) closed-loop simulator
for ROVs, AUVs, surface vessels and hydrofoil craft. SI units, radians, Fossen/SNAME frames.

>>> import marinesmc
>>> res = marinesmc.simulate("rov6-pid-station")            # doctest: +SKIP
>>> marinesmc.compute_metrics(res)                           # doctest: +SKIP
"""

__version__ = "0.1.0"

from ._cache import CACHE_DIR  # noqa: E402,F401  (must run before any kernel is decorated)
from .batch import Batch, run_many  # noqa: E402
from .errors import NumericalError, ScenarioError  # noqa: E402
from .linearize import Linearization, linearize  # noqa: E402
from .metrics import compute_metrics, summarize  # noqa: E402
from .plant import Measurement, Plant  # noqa: E402
from .result import Result, read_result  # noqa: E402
from .runtime import Command, Controller  # noqa: E402
from .scenario import Scenario, load_scenario, load_study  # noqa: E402
from .simulate import build, simulate  # noqa: E402
from .tune import tune  # noqa: E402  (Optuna itself is imported only when tuning)

__all__ = [
    "Batch", "Command", "Controller", "Linearization", "Measurement", "Plant",
    "NumericalError", "Result", "Scenario", "ScenarioError", "__version__", "build", "compute_metrics",
    "linearize", "load_scenario", "load_study", "read_result", "run_many", "simulate", "summarize", "tune",
]
