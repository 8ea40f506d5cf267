"""Vehicle models: parameter values from the spec, skew-symmetric C, restoring forces, passivity."""

import dataclasses

import numpy as np
import pytest

import marinesmc
from marinesmc.errors import ScenarioError
from marinesmc.vehicles import MODELS, build_vehicle, hydrofoil2, perturbed, rigid6
from marinesmc.vehicles import base as VB
from tests.helpers import scenario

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
    B = p[hydrofoil2.H2_B:hydrofoil2.H2_B + 4].reshape(2, 2)
    np.testing.assert_allclose(B, [[-70.99, -59.75], [5.716, -0.924]], atol=6e-3)
    D = p[hydrofoil2.H2_D:hydrofoil2.H2_D + 4].reshape(2, 2)
    np.testing.assert_allclose(D, [[-1.058, 3.607], [0.0169, -1.058]], atol=6e-4)
    # linearise x2_dot = f1 + f2 about 0 numerically: x = [z, th, zd, thd]
    def f(x):
        return -v.n_terms(x[:2], x[2:])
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
    if not v.structure.body_frame:
        pytest.skip("hydrofoil n = -(f1 + f2), checked by the pole test")
    for _ in range(10):
        eta, nu = rng.normal(size=v.n) * 0.5, rng.normal(size=v.n)
        np.testing.assert_allclose(v.n_terms(eta, nu), v.C(nu) @ nu + v.D(nu) @ nu + v.g(eta), atol=1e-10)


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
    assert set(MODELS) >= {"zhou2024_rov", "bluerov2_heavy", "fossen6", "cybership2", "hydrofoil_liu2019"}


@pytest.mark.slow
@pytest.mark.parametrize("model,variant,options", ALL)
def test_nominal_model_view_equals_direct_forms(model, variant, options, rng):
    """The structure's model kernel fills J^-1 and J_dot nu off J itself, and the controllers' helpers use
    the constant rows: each must equal the direct form."""
    v = build_vehicle(model, variant, options=options)
    st, p, n = v.structure, v.pack(), v.n
    MX, VC = VB.model_view(p, st)
    M = MX[VB.MX_M].copy()
    out = np.zeros(n)
    for _ in range(20):
        eta = rng.normal(size=n) * 0.6
        nu = rng.normal(size=n)
        st.model(p, eta, nu, VB.NEED_JDOT | VB.NEED_CD | VB.NEED_G, MX, VC)
        J, Jd = MX[VB.MX_J], MX[VB.MX_JDOT]
        np.testing.assert_allclose(MX[VB.MX_JINV], np.linalg.inv(J), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(VC[VB.VC_JDOT_NU], Jd @ nu, rtol=1e-10, atol=1e-12)
        if st.body_frame:
            np.testing.assert_allclose(VC[VB.VC_N], MX[VB.MX_C] @ nu + MX[VB.MX_D] @ nu + VC[VB.VC_G],
                                       rtol=1e-12, atol=1e-10)
        # J_dot by central differences of J along the motion eta_dot = J nu
        h = 1e-6
        MXa, _ = VB.model_view(p, st)
        st.kinematics(eta + h * (J @ nu), MXa)
        Jp = MXa[VB.MX_J].copy()
        st.kinematics(eta - h * (J @ nu), MXa)
        np.testing.assert_allclose((Jp - MXa[VB.MX_J]) / (2 * h), Jd, rtol=1e-5, atol=1e-6)
        x = rng.normal(size=n)
        VB.mass_mul(MX, x, out)
        np.testing.assert_allclose(out, M @ x, rtol=1e-13, atol=1e-13)
        VB.mass_inv_mul(MX, x, out)
        np.testing.assert_allclose(out, np.linalg.solve(M, x), rtol=1e-10, atol=1e-12)
        VB.input_map_inv(MX, x, out)
        np.testing.assert_allclose(MX[VB.MX_B] @ out, x, rtol=1e-10, atol=1e-12)
        VB.jinv_mul(MX, x, out)
        np.testing.assert_allclose(J @ out, x, rtol=1e-10, atol=1e-12)
    if st.name == "rigid6":
        assert (p[rigid6.R6_DIAG] == 1.0) == (v.model == "zhou2024_rov" or v.variant == "vonbenzon2022")
        assert MX[VB.MX_INFO, 0, 0] == VB.INFO_B_EYE + (VB.INFO_M_DIAG if p[rigid6.R6_DIAG] else 0)


def test_vehicle_registry_names_structures_and_refuses_unknown():
    builtin = {m: i.structure for m, i in VB.models().items() if VB.structure(i.structure).module.startswith(
        "marinesmc.vehicles.")}  # plugins loaded by other tests register more
    assert builtin == {"zhou2024_rov": "rigid6", "bluerov2_heavy": "rigid6", "fossen6": "rigid6", "fossen3": "surface3",
                       "cybership2": "surface3", "hydrofoil_liu2019": "hydrofoil2"}
    with pytest.raises(ScenarioError, match="unknown vehicle 'otter'; allowed: bluerov2_heavy"):
        VB.model_info("otter")
    with pytest.raises(KeyError, match="unknown vehicle structure 'rigid7'"):
        VB.structure("rigid7")
    # a model whose DOF count differs from its structure's is refused at registration
    st = VB.structure("surface3")
    bad = dataclasses.replace(st.models["cybership2"], name="cs2_6dof", dof=("x",) * 6)
    with pytest.raises(ValueError, match="does not match 'surface3'"):
        VB.register_vehicle(dataclasses.replace(st, models={"cs2_6dof": bad}))
    assert "cs2_6dof" not in VB.models()
