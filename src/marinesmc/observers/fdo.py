"""Fixed-time disturbance observer (Zhou & Mu 2024 eq. 41-44, spec 3.3):

    E = M nu - Upsilon,  w_hat = Z1 E + Z2 sgn(E) + Z3 sig^delta(E) + Z4 sig^zeta(E),
    Upsilon_dot = B_u u - n(eta, nu) + w_hat  (explicit Euler at the control period),

with n = C nu + D nu + g; ``include_g = false`` drops g (the literal printed form, spec A-6).
Parameters ``[Z1, Z2, Z3, Z4](n) + [delta, zeta, include_g]``; state ``[Upsilon(n), init]``.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from numba import njit
from pydantic import Field

from marinesmc.blocks import BlockContext, ObserverSpec, Packed, PerDof, per_dof, register_observer
from marinesmc.controllers.common import sgn, sig
from marinesmc.sections import Unit
from marinesmc.vehicles.base import VC_G, VC_N, input_map, mass_mul


class FDOSpec(ObserverSpec):
    """Fixed-time disturbance observer (Zhou & Mu 2024 eq. 41-44): w_hat = z1 E + z2 sgn(E) +
    z3 sig^delta(E) + z4 sig^zeta(E), E = M nu - Upsilon. ``include_g = false`` is the literal
    printed form without the restoring term (spec A-6)."""

    kind: Literal["fdo"]
    """Selects this observer: ``"fdo"``."""
    z1: Annotated[PerDof, Unit("1/s")]
    """Linear gain Z1 per DOF on the body-frame momentum error E = M nu - Upsilon."""
    z2: Annotated[PerDof, Unit("{force}")] = {}
    """Gain Z2 per DOF of the term Z2 sgn(E); missing DOFs get 0."""
    z3: Annotated[PerDof, Unit("{force}")] = {}
    """Gain Z3 per DOF of the term Z3 sig^delta(E); missing DOFs get 0. The unit is the limit delta -> 0 (in general
    {force}^(1-delta)/s^delta)."""
    z4: Annotated[PerDof, Unit("1/({force}*s^2)")] = {}
    """Gain Z4 per DOF of the term Z4 sig^zeta(E); missing DOFs get 0. The unit is exact for the default zeta = 2
    (in general {force}^(1-zeta)/s^zeta)."""
    delta: Annotated[float, Field(gt=0, lt=1), Unit("1")] = 0.1
    """Exponent of sig^delta(E), 0 < delta < 1 (every DOF)."""
    zeta: Annotated[float, Field(gt=1), Unit("1")] = 2.0
    """Exponent of sig^zeta(E), zeta > 1 (every DOF)."""
    include_g: bool = True
    """Whether the model n = C nu + D nu + g in Upsilon' keeps the restoring term g (false: the printed form)."""


def pack(o: FDOSpec, ctx: BlockContext) -> Packed:
    """Turn the validated spec into its Packed arrays: parameters [z1, z2, z3, z4] per DOF plus [delta,
    zeta, include_g], and a zero state [Upsilon (n), init] (set on the first output call)."""
    zs = [per_dof(getattr(o, f), ctx.dof, f"observer.{f}") for f in ("z1", "z2", "z3", "z4")]
    return Packed(np.concatenate(zs + [np.array([o.delta, o.zeta, 1.0 if o.include_g else 0.0])]),
                  np.zeros(ctx.n + 1))


@njit(cache=True, inline="always", _nrt=False)
def output(op, os, MX, VC, eta, nu, dhat, w1):
    """Observer output kernel: writes w_hat = z1 E + z2 sgn(E) + z3 sig^delta(E) + z4 sig^zeta(E), with
    E = M nu - Upsilon, into ``dhat`` (frame of nu; body frame: N, N m); the first call sets Upsilon =
    M nu so that the estimate starts at zero."""
    n = nu.shape[0]
    Mnu = w1
    if os[n] == 0.0:  # first call: Upsilon(0) = M nu(0), so E(0) = 0 and w_hat(0) = 0
        mass_mul(MX, nu, os[:n])
        os[n] = 1.0
    delta, zeta = op[4 * n], op[4 * n + 1]
    mass_mul(MX, nu, Mnu)
    for i in range(n):
        E = Mnu[i] - os[i]
        dhat[i] = op[i] * E + op[n + i] * sgn(E) + op[2 * n + i] * sig(E, delta) + op[3 * n + i] * sig(E, zeta)


@njit(cache=True, inline="always", _nrt=False)
def update(op, os, MX, VC, Tc, eta, nu, u, dhat, w1, w2):
    """Observer update kernel: advances Upsilon in ``os`` by one explicit Euler step of Tc,
    Upsilon_dot = B_u u - n(eta, nu) + d_hat with the deliverable input u (see marinesmc.blocks), g left out of n where
    include_g is false."""
    n = nu.shape[0]
    nn = VC[VC_N]
    tau, g = w1, w2
    input_map(MX, u, tau)
    if op[4 * n + 2] == 0.0:
        for i in range(n):
            g[i] = VC[VC_G, i]
    else:
        for i in range(n):
            g[i] = 0.0
    for i in range(n):
        os[i] += Tc * (tau[i] - (nn[i] - g[i]) + dhat[i])


register_observer("fdo", FDOSpec, pack, output, update, needs=("g",))
