"""Error types: bad input (exit code 2) and numerical failure (exit code 1)."""

from __future__ import annotations


class ScenarioError(ValueError):
    """Bad input. ``field`` is the dotted path of the offending field (``timing.plant_rate_hz``)."""

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")

    def __reduce__(self):  # picklable, so that a worker process can report it
        return (type(self), (self.field, self.message))


class NumericalError(RuntimeError):
    """The simulation failed numerically (NaN, divergence, singular attitude).

    ``t`` is the simulated time (s) of the failure and ``state`` the plant state there.
    """

    def __init__(self, reason: str, t: float, state: dict[str, float], scenario: str = ""):
        self.reason = reason
        self.t = t
        self.state = state
        self.scenario = scenario
        st = ", ".join(f"{k}={v:.6g}" for k, v in state.items())
        where = f" in {scenario}" if scenario else ""
        super().__init__(f"numerical failure{where} at t={t:.4f} s: {reason}; state: {st}")

    def __reduce__(self):
        return (type(self), (self.reason, self.t, self.state, self.scenario))


class LinkError(RuntimeError):
    """A vehicle link failed: no answer, a refused command, or a vehicle not set up for the bridge (exit code 1)."""
