"""Linearisation of a vehicle about an operating point, for model-based design.

The plant in still water, x = [eta, nu], u the plant input (body wrench, or the vehicle's input channels)::

    x_dot = f(x, u) = [ J(eta) nu ;  M^-1 (B_u u - n(eta, nu)) ]

:func:`linearize` returns A = df/dx (2n x 2n) and B = df/du (2n x n_u) at (x0, u0). f is evaluated with
the vehicle structure's own compiled ``model`` kernel (the terms every controller sees, equal to the plant's
in still water); B = [0; M^-1 B_u] is exact, and A is a fourth-order central difference with a relative step of 1e-6:
about 1e-9 relative accuracy where f is smooth. Quadratic damping |nu| nu has no second derivative at
nu_i = 0; there the derivative's error is 2h/3 times the quadratic coefficient (h = 1e-6 m/s), a few 1e-6
for a BlueROV2. Disturbances, currents and waves are not part of f.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from marinesmc.vehicles import Vehicle, build_vehicle
from marinesmc.vehicles import base as VB

#: relative step of the central difference (times max(1, |x_j|))
STEP = 1e-6


@dataclass(frozen=True)
class Linearization:
    """x_dot ~ A (x - x0) + B (u - u0) + f(x0, u0); states ``eta.<dof>``, ``nu.<vel>``, inputs by name."""

    A: np.ndarray
    B: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    f0: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]

    def statespace(self) -> Any:
        """The python-control ``StateSpace`` (A, B, C = I, D = 0) with named states and inputs (``eta_x``,
        ``nu_u``, ...: python-control allows no dots); needs ``pip install marinesmc[control]``."""
        try:
            import control
        except ImportError:
            raise ImportError("Linearization.statespace() needs python-control: pip install marinesmc[control]") \
                from None
        n = self.A.shape[0]
        names = [s.replace(".", "_") for s in self.states]
        return control.ss(self.A, self.B, np.eye(n), np.zeros((n, self.B.shape[1])),
                          states=names, inputs=list(self.inputs), outputs=names)


def _vehicle(vehicle: Any) -> Vehicle:
    if isinstance(vehicle, Vehicle):
        return vehicle
    if isinstance(vehicle, str):
        from marinesmc.vehicles import MODELS

        if vehicle in MODELS:
            return build_vehicle(vehicle)
    from marinesmc.scenario.ids import load_scenario
    from marinesmc.scenario.schema import Scenario
    from marinesmc.sim.build import build

    sc = vehicle if isinstance(vehicle, Scenario) else load_scenario(vehicle)
    return build(sc).nominal  # the controller's model of the scenario's vehicle


def linearize(vehicle: Any, eta0: Any = None, nu0: Any = None, tau0: Any = None) -> Linearization:
    """A and B of the vehicle's plant about eta0 (earth frame, NED, m and rad), nu0 (body velocity, m/s
    and rad/s) and the input tau0 (N and N m, or the vehicle's input units); zeros where not given.
    ``vehicle``: a :class:`~marinesmc.vehicles.Vehicle`, a registered model name, or a scenario (object,
    id or file: its nominal vehicle)."""
    veh = _vehicle(vehicle)
    st, info, n = veh.structure, veh.info, veh.n
    n_u = len(info.inputs)

    def vec(v: Any, size: int, what: str) -> np.ndarray:
        a = np.zeros(size) if v is None else np.asarray(v, dtype=float).reshape(-1)
        if a.shape != (size,) or not np.all(np.isfinite(a)):
            raise ValueError(f"{what} needs {size} finite values, got {np.asarray(v).shape}")
        return a

    x0 = np.concatenate([vec(eta0, n, "eta0"), vec(nu0, n, "nu0")])
    u0 = vec(tau0, n_u, "tau0")
    p = veh.pack()
    MX, VC = VB.model_view(p, st)
    Minv, Bu = MX[VB.MX_MINV].copy(), MX[VB.MX_B][:, :n_u].copy()

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        eta, nu = np.ascontiguousarray(x[:n]), np.ascontiguousarray(x[n:])
        st.model(p, eta, nu, 0, MX, VC)
        return np.concatenate([MX[VB.MX_J] @ nu, Minv @ (Bu @ u - VC[VB.VC_N])])

    def jac(g: Any, z0: np.ndarray) -> np.ndarray:
        cols = []
        for j in range(z0.shape[0]):
            h = STEP * max(1.0, abs(z0[j]))
            e = np.zeros_like(z0)
            e[j] = h
            cols.append((-g(z0 + 2 * e) + 8 * g(z0 + e) - 8 * g(z0 - e) + g(z0 - 2 * e)) / (12 * h))
        return np.column_stack(cols)

    A = jac(lambda x: f(x, u0), x0)
    B = np.vstack([np.zeros((n, n_u)), Minv @ Bu])  # f is linear in u: exact
    states = tuple(f"eta.{d}" for d in info.dof) + tuple(f"nu.{d}" for d in info.vel)
    return Linearization(A, B, x0, u0, f(x0, u0), states, tuple(info.inputs))
