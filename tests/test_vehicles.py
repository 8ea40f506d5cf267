"""Vehicle models: parameter values from the spec, skew-symmetric C, restoring forces, passivity."""

import numpy as np
import pytest

import marinesmc
from marinesmc.errors import ScenarioError
from marinesmc.vehicles import MODELS, build_vehicle, perturbed
from marinesmc.vehicles import kernels as K

from .conftest import scenario

ALL = [("zhou2024_rov", None, {}), ("zhou2024_rov", None, {"coriolis": "fossen"}),
       ("bluerov2_heavy", "vonbenzon2022", {}), ("bluerov2_heavy", "wu2018", {}),
       ("cybership2", "tan2025", {}), ("cybership2", "skjetne2004", {}), ("hydrofoil_liu2019", None, {})]


def test_zhou_mass_matrix_and_printed_coriolis():
    v = build_vehicle("zhou2024_rov")
    np.testing.assert_allclose(np.diag(v.M()), [40.75, 43.72, 46.23, 12.78, 17.71, 23.75])
    assert np.count_nonzero(v.M() - np.diag(np.diag(v.M()))) == 0
    nu = np.array([0.3, -0.2, 0.1, 0.05, -0.4, 0.25])
    u, vv, w, p, q, r = nu
    au, av, aw = 40.75 * u, 43.72 * vv, 46.23 * w
    Ix, Iy, Iz = 10.13, 16.48, 17.52
    C_spec = np.array([[0, 0, 0, 0, aw, -av], [0, 0, 0, -aw, 0, au], [0, 0, 0, av, -au, 0],
                       [0, aw, -av, 0, Iz * r, -Iy * q], [-aw, 0, au, -Iz * r, 0, Ix * p],
                       [av, -au, 0, Iy * q, -Ix * p, 0]])
    np.testing.assert_allclose(v.C(nu), C_spec, atol=1e-12)
    np.testing.assert_allclose(np.diag(v.D(np.zeros(6))), [36.27, 43.72, 105.29, 7.86, 8.16, 10.21])
    # g(eta) = [0,0,0, BG W c(th) s(phi), BG W s(th), 0] with BG = 0.05 m, W = B = m g
    eta = np.array([0, 0, 0, 0.3, -0.2, 1.0])
    W = 23.5 * 9.81
    np.testing.assert_allclose(v.g(eta), [0, 0, 0, 0.05 * W * np.cos(-0.2) * np.sin(0.3),
                                          0.05 * W * np.sin(-0.2), 0], atol=1e-12)


def test_bluerov2_values():
    v = build_vehicle("bluerov2_heavy")
    np.testing.assert_allclose(np.diag(v.M()), [19.86, 20.62, 32.18, 0.449, 0.365, 0.592], atol=1e-9)
    g = v.g(np.zeros(6))
    assert g[2] == pytest.approx(-(132.57 - 131.588), abs=1e-3)  # net 0.98 N sinking: -(W-B) in z
    assert v.g(np.array([0, 0, 0, 0.2, 0, 0]))[3] > 0  # CB above CG: righting roll moment


def test_cybership2_mass_and_coriolis():
    v = build_vehicle("cybership2")
    M = v.M()
    assert M[0, 0] == pytest.approx(25.8) and M[1, 1] == pytest.approx(33.8)
    assert M[1, 2] == pytest.approx(1.0948) and M[2, 1] == pytest.approx(1.0948) and M[2, 2] == pytest.approx(2.76)
    nu = np.array([0.5, 0.1, -0.2])
    C = v.C(nu)
    assert C[0, 2] == pytest.approx(-33.8 * 0.1 - 1.0948 * -0.2)
    assert C[1, 2] == pytest.approx(25.8 * 0.5)


def test_hydrofoil_matrices_and_open_loop_poles():
    v = build_vehicle("hydrofoil_liu2019")
    p = v.pack()
    B = p[K.H2_B:K.H2_B + 4].reshape(2, 2)
    np.testing.assert_allclose(B, [[-70.99, -59.75], [5.716, -0.924]], atol=6e-3)
    D = p[K.H2_D:K.H2_D + 4].reshape(2, 2)
    np.testing.assert_allclose(D, [[-1.058, 3.607], [0.0169, -1.058]], atol=6e-4)
    # linearise x2_dot = f1 + f2 about 0 numerically: x = [z, th, zd, thd]
    def f(x):
        out = np.zeros(2)
        K.n_terms(K.HYDROFOIL2, p, x[:2].copy(), x[2:].copy(), out)
        return -out
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1
    h = 1e-7
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        A[2:, j] = (f(e) - f(-e)) / (2 * h)
    poles = np.sort(np.linalg.eigvals(A).real)
    np.testing.assert_allclose(poles, [-10.38, -3.74, -1.34, 0.83], atol=0.01)


@pytest.mark.parametrize("model,variant,options", ALL)
def test_coriolis_skew_symmetric(model, variant, options, rng):
    v = build_vehicle(model, variant, options=options)
    for _ in range(20):
        nu = rng.normal(size=v.n)
        C = v.C(nu)
        np.testing.assert_allclose(C, -C.T, atol=1e-12)
        assert abs(nu @ C @ nu) < 1e-10


@pytest.mark.parametrize("model,variant,options", ALL)
def test_n_terms_equal_C_plus_D_plus_g(model, variant, options, rng):
    v = build_vehicle(model, variant, options=options)
    if v.kind == K.HYDROFOIL2:
        pytest.skip("hydrofoil n = -(f1 + f2), checked by the pole test")
    p = v.pack()
    for _ in range(10):
        eta, nu = rng.normal(size=v.n) * 0.5, rng.normal(size=v.n)
        out = np.zeros(v.n)
        K.n_terms(v.kind, p, eta, nu, out)
        np.testing.assert_allclose(out, v.C(nu) @ nu + v.D(nu) @ nu + v.g(eta), atol=1e-10)


def _kinetic_energy_series(model, variant, params, nu0, duration=60.0):
    sc = scenario(model, vehicle={"model": model, "variant": variant, "params": params},
                  initial={"nu": nu0}, timing={"duration": duration, "plant_rate_hz": 200, "control_rate_hz": 20})
    res = marinesmc.simulate(sc)
    v = build_vehicle(model, variant, params)
    M = v.M()
    return np.einsum("ki,ij,kj->k", res.nu, M, res.nu) * 0.5


@pytest.mark.parametrize("model,variant,params,nu0", [
    ("zhou2024_rov", None, {"zB": 0.0}, [0.8, -0.5, 0.4, 0.6, -0.5, 0.7]),
    ("bluerov2_heavy", "vonbenzon2022", {"zB": 0.0, "volume": 0.0135, "rho": 1000.0, "g": 10.0, "m": 13.5},
     [0.8, -0.5, 0.4, 1.0, -0.8, 1.2]),
    ("bluerov2_heavy", "wu2018", {"W": 112.8, "B": 112.8, "zG": 0.0}, [0.8, -0.5, 0.4, 1.0, -0.8, 1.2]),
    ("cybership2", "tan2025", {}, [1.0, 0.4, 0.6]),
])
def test_unforced_kinetic_energy_never_increases(model, variant, params, nu0):
    """Passivity: tau = 0, no disturbance, no restoring force => d/dt (1/2 nu'M nu) = -nu'D nu <= 0."""
    E = _kinetic_energy_series(model, variant, params, nu0)
    assert E[0] > 0
    assert np.all(np.diff(E) <= 1e-12 * E[0])
    assert E[-1] < 0.5 * E[0]


def test_skjetne_damping_is_not_dissipative_at_low_speed():
    """Documented property: Skjetne 2004's Y_r = -7.25 with N_v = +0.031 gives an indefinite
    linear D (sway-yaw coupling), so the unforced vessel can gain kinetic energy briefly."""
    v = build_vehicle("cybership2", "skjetne2004")
    D0 = v.D(np.zeros(3))
    assert np.min(np.linalg.eigvalsh(0.5 * (D0 + D0.T))) < 0
    v2 = build_vehicle("cybership2", "tan2025")
    D2 = v2.D(np.zeros(3))
    assert np.min(np.linalg.eigvalsh(0.5 * (D2 + D2.T))) > 0


def test_mismatch_scales_plant_only():
    v = build_vehicle("zhou2024_rov")
    p = perturbed(v, 1.1)
    np.testing.assert_allclose(p.M(), 1.1 * v.M())
    assert p.params["zB"] == v.params["zB"]
    q = perturbed(v, 1.0, {"X_u": 2.0})
    assert q.params["X_u"] == 2 * v.params["X_u"]
    with pytest.raises(ScenarioError, match="vehicle.mismatch.factors.nope"):
        perturbed(v, 1.0, {"nope": 2.0})
    b = marinesmc.build(marinesmc.load_scenario(scenario(vehicle={"model": "zhou2024_rov",
                                                                  "mismatch": {"scale": 1.2}})))
    np.testing.assert_allclose(b.plant.M(), 1.2 * b.nominal.M())


def test_unknown_vehicle_and_param():
    with pytest.raises(ScenarioError, match="vehicle.model"):
        build_vehicle("submarine")
    with pytest.raises(ScenarioError, match="vehicle.params.X_q"):
        build_vehicle("zhou2024_rov", params={"X_q": 1.0})
    with pytest.raises(ScenarioError, match="vehicle.variant"):
        build_vehicle("cybership2", "tan2026")
    assert set(MODELS) == {"zhou2024_rov", "bluerov2_heavy", "cybership2", "hydrofoil_liu2019"}


@pytest.mark.parametrize("model,variant,options", ALL)
def test_J_derived_shortcuts_equal_direct_forms(model, variant, options, rng):
    """The hot path reads restoring terms, J^-1 and J_dot nu off J itself; they must equal the direct forms."""
    v = build_vehicle(model, variant, options=options)
    p, n = v.pack(), v.n
    for _ in range(20):
        eta = rng.normal(size=n) * 0.6
        nu = rng.normal(size=n)
        J, Jd = np.zeros((n, n)), np.zeros((n, n))
        K.kin_J(v.kind, eta, J)
        K.kin_Jdot(v.kind, eta, nu, Jd)
        a, b = np.zeros(n), np.zeros(n)
        K.n_terms(v.kind, p, eta, nu, a)
        K.n_terms_J(v.kind, p, eta, nu, J, b)
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)
        x = rng.normal(size=n)
        K.kin_Jinv_mul_J(v.kind, J, x, a)
        np.testing.assert_allclose(a, np.linalg.solve(J, x), rtol=1e-10, atol=1e-12)
        K.kin_Jdot_nu_J(v.kind, nu, J, a)
        np.testing.assert_allclose(a, Jd @ nu, rtol=1e-10, atol=1e-12)
    assert (v.pack()[K.R6_DIAG] == 1.0) == (v.model == "zhou2024_rov" or v.variant == "vonbenzon2022") \
        if v.kind == K.RIGID6 else True
