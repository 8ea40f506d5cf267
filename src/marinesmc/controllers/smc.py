"""Sliding-mode control on the linear surface s = Gamma e + e_dot (e = eta_d - eta), equivalent control
from the nominal model plus a reaching law (Zhou & Mu 2024):

    tau = n(eta, nu) + M J^-1 (Gamma e_dot + eta_dd_d - J_dot nu + rho(s)) - d_hat,  u = B_u^-1 tau,

so that the nominal closed loop is s_dot = -rho(s). Laws: fast (Zhou eq. 29/37, f(s) k sgn(s) +
k tanh(s)), exponential (eps s + k sgn(s)) or constant (k sgn(s)); the fast law uses
max(|s0|, s0_floor) as its scale (s0_floor = 0: the literal law).

Parameters ``[Gamma, k, alpha, beta, mu, eps, phi](n) + [law, use_tanh, s0_floor]``; state
``[s0(n), initialised]``; internals s (n), f(s) (n).
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

import numpy as np
from numba import njit
from pydantic import Field

from marinesmc.blocks import (
    BlockContext,
    ControllerSpec,
    Packed,
    PerDof,
    controlled_units,
    per_dof,
    register_controller,
    unit_times_s,
)
from marinesmc.controllers.common import (
    LAW_CONSTANT,
    LAW_EXPONENTIAL,
    LAW_FAST,
    fast_gain,
    model_force,
    reaching,
    reaching_f,
    tracking,
)
from marinesmc.errors import ScenarioError
from marinesmc.sections import Unit
from marinesmc.vehicles.base import MX_J, VC_N, input_map_inv, jdot_nu

__all__ = ["LAW_CONSTANT", "LAW_EXPONENTIAL", "LAW_FAST", "SMCSpec", "reaching", "step"]


class SMCSpec(ControllerSpec):
    """Sliding-mode control on s = gamma*e + e_dot (e = eta_d - eta) with a reaching law:
    fast (Zhou & Mu 2024 eq. 29/37: f(s) k sgn(s) + k tanh(s)), exponential (eps s + k sgn(s))
    or constant (k sgn(s)). ``boundary_layer`` > 0 replaces sgn by sat(s/phi)."""

    #: the fields ``marinesmc benchmark`` searches (each as a multiplier of its starting value)
    tunable: ClassVar[tuple[str, ...]] = ("gamma", "k")

    kind: Literal["smc"]
    """Selects this controller: ``"smc"``."""
    law: Literal["fast", "exponential", "constant"] = "fast"
    """Reaching law rho(s): ``"fast"`` f(s) k sgn(s) (+ k tanh(s) with ``tanh_term``; Zhou eq. 29/37),
    ``"exponential"`` eps s + k sgn(s), ``"constant"`` k sgn(s)."""
    gamma: Annotated[PerDof, Unit("1/s")]
    """Slope Gamma of the surface s = gamma e + e_dot per DOF (e = eta_d - eta, earth frame, angles wrapped)."""
    k: Annotated[PerDof, Unit("{dof}/s^2")]
    """Switching gain of the reaching law per DOF, an earth-frame acceleration (0: no reaching term)."""
    alpha: Annotated[PerDof, Unit("1")] = {}
    """Fast law's alpha per DOF, f(s) = (mu|s0| + |s|) / ((alpha + beta) mu |s0| + alpha |s|); > 0 where k != 0."""
    beta: Annotated[PerDof, Unit("1")] = {}
    """Fast law's beta per DOF (see ``alpha``); > 0 where k != 0."""
    mu: Annotated[PerDof, Unit("1")] = {}
    """Fast law's mu per DOF, the weight of the scale |s0| in f(s) (see ``alpha``); > 0 where k != 0."""
    eps: Annotated[PerDof, Unit("1/s")] = {}
    """Linear rate of the exponential law eps s + k sgn(s) per DOF (unused by the other laws)."""
    boundary_layer: Annotated[PerDof, Unit("{dof}/s")] = {}
    """Half-width of a boundary layer per DOF, in units of s: sat(s/phi) replaces sgn(s) (0: sgn)."""
    tanh_term: bool = True
    """Whether the fast law adds k tanh(s) to f(s) k sgn(s) (Zhou eq. 37); ignored by the other laws."""
    s0_floor: Annotated[float, Field(ge=0), Unit("{dof}/s")] = 0.0
    """Floor of the fast law's scale max(|s(0)|, s0_floor), in units of s; 0 is the literal law (Zhou spec A-11)."""


_LAWS = {"fast": LAW_FAST, "exponential": LAW_EXPONENTIAL, "constant": LAW_CONSTANT}


def pack(c: SMCSpec, ctx: BlockContext) -> Packed:
    """Turn the validated spec into its Packed arrays: parameters [gamma, k, alpha, beta, mu, eps,
    boundary_layer] per DOF plus [law, use_tanh, s0_floor], a zero state [s0 (n), initialised] and the
    internals ``s.<dof>``, ``f.<dof>``. The fast law needs alpha, beta, mu > 0 where k != 0, and the
    boundary layer must be >= 0 (else a ScenarioError)."""
    names = ctx.dof
    vals = {f: per_dof(getattr(c, f), names, f"controller.{f}")
            for f in ("gamma", "k", "alpha", "beta", "mu", "eps", "boundary_layer")}
    if c.law == "fast":
        active = vals["k"] != 0
        for f in ("alpha", "beta", "mu"):
            if np.any(vals[f][active] <= 0):
                raise ScenarioError(f"controller.{f}", "must be > 0 for every DOF with k != 0 (fast law)")
    if np.any(vals["boundary_layer"] < 0):
        raise ScenarioError("controller.boundary_layer", "must be >= 0")
    cp = np.concatenate([vals[f] for f in ("gamma", "k", "alpha", "beta", "mu", "eps", "boundary_layer")]
                        + [np.array([_LAWS[c.law], 1.0 if c.tanh_term else 0.0, c.s0_floor])])
    units = controlled_units(ctx)
    return Packed(cp, np.zeros(ctx.n + 1), [f"s.{nm}" for nm in names] + [f"f.{nm}" for nm in names],
                  internal_units=[unit_times_s(u, -1) for u in units] + ["1"] * len(names))  # s: m/s; f(s): 1


@njit(cache=True, inline="always", _nrt=False)
def step(cp, cs, t, Tc, ang, eta, nu, r, rd, rdd, dhat, u_lo, u_hi, MX, VC, u, internals, w1, w2, w3, W):
    """Controller step kernel: surface s = gamma e + e_dot (e = eta_d - eta, earth frame, angles wrapped)
    and the reaching law rho(s); writes u = B_u^-1 (n(eta, nu) + M J^-1 (gamma e_dot + eta_dd_d -
    J_dot nu + rho(s)) - d_hat) into ``u`` and s, f(s) into ``internals``. The first call stores the fast
    law's scale s0 = max(|s|, s0_floor) in ``cs``."""
    J = MX[MX_J]
    nn = VC[VC_N]
    n = eta.shape[0]
    law = int(cp[7 * n])
    use_tanh = cp[7 * n + 1] != 0.0
    s0_floor = cp[7 * n + 2]
    jdot_nu(VC, w3)  # w3 = J_dot nu
    first = cs[n] == 0.0
    for i in range(n):
        e, ed = tracking(i, eta, nu, r, rd, ang, J)
        e, ed = -e, -ed  # Zhou's convention: desired minus actual
        gam, k = cp[i], cp[n + i]
        s = gam * e + ed
        if first:
            cs[i] = max(abs(s), s0_floor)
        # (k = 0: no reaching term, and the fast law's alpha, beta, mu may be unset)
        f = fast_gain(s, cs[i], cp[2 * n + i], cp[3 * n + i], cp[4 * n + i]) if law == LAW_FAST and k != 0.0 else 0.0
        rho = reaching_f(law, use_tanh, s, f, k, cp[5 * n + i], cp[6 * n + i])
        w1[i] = gam * ed + rdd[i] - w3[i] + rho
        internals[i] = s
        internals[n + i] = f
    if first:
        cs[n] = 1.0
    model_force(MX, w1, w2, w3)
    for i in range(n):
        w1[i] = nn[i] + w3[i] - dhat[i]
    input_map_inv(MX, w1, u)


register_controller("smc", SMCSpec, pack, step)
