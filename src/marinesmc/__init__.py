"""marinesmc: robust motion control of marine vehicles.

Sliding-mode controllers, disturbance observers and a compiled (numba) closed-loop simulator
for ROVs, AUVs, surface vessels and hydrofoil craft. SI units, radians, Fossen/SNAME frames.

>>> import marinesmc
>>> res = marinesmc.simulate("rov6-pid-station")            # doctest: +SKIP
>>> marinesmc.compute_metrics(res)                           # doctest: +SKIP
"""

from marinesmc._cache import CACHE_DIR  # noqa: F401  (must run before any kernel is decorated)
from marinesmc._version import __version__
from marinesmc.analysis.linearize import Linearization, linearize
from marinesmc.analysis.metrics import compute_metrics, summarize
from marinesmc.errors import NumericalError, ScenarioError
from marinesmc.scenario.load import Scenario, load_scenario, load_study
from marinesmc.sim.build import build, simulate
from marinesmc.sim.plant import Measurement, Plant
from marinesmc.sim.result import Result, read_result
from marinesmc.sim.runtime import Command, Controller
from marinesmc.studies.engine import Batch, run_many
from marinesmc.studies.tune import tune  # Optuna itself is imported only when tuning

__all__ = [
    "Batch", "Command", "Controller", "Linearization", "Measurement", "Plant",
    "NumericalError", "Result", "Scenario", "ScenarioError", "__version__", "build", "compute_metrics",
    "linearize", "load_scenario", "load_study", "read_result", "run_many", "simulate", "summarize", "tune",
]
