"""The cable model against independent truths: the paper's tables, closed-form limits,
high-precision evaluation of the printed Eq. (10), symmetry and finite differences."""

import dataclasses

import mpmath
import numpy as np
import pytest

from aircdpr.cable import (aero_load, cable_end, cable_end_jacobian, cable_profile,
                           solve_cable, straight_elastic_end)
from aircdpr.cable_study import model_comparison, table1, table2

PAPER_TABLE1 = np.array([
    [0, 0, 0, 0, 0, 0],
    [4.6, 4.6, 4.6, 4.6, 4.6, 4.6],
    [102.3, 102.5, 102.6, 102.7, 102.7, 102.7],
    [341.8, 345.8, 348.8, 351.0, 352.2, 352.6],
    [662.8, 691.6, 717.4, 737.9, 750.8, 754.9],
    [801.7, 852.4, 902.5, 946.9, 977.9, 988.4]])
PAPER_TABLE2 = np.array([
    [2.87, 5.41, 7.53, 9.13, 10.12, 10.45],
    [2.32, 4.31, 5.92, 7.11, 7.84, 8.08],
    [1.92, 3.54, 4.83, 5.77, 6.33, 6.52],
    [1.4, 2.56, 3.48, 4.13, 4.53, 4.66],
    [0.89, 1.63, 2.2, 2.61, 2.85, 2.94],
    [0.51, 0.93, 1.26, 1.49, 1.63, 1.67],
    [0.27, 0.5, 0.67, 0.8, 0.87, 0.9],
    [0.14, 0.26, 0.35, 0.41, 0.45, 0.47],
    [0.07, 0.13, 0.18, 0.21, 0.23, 0.24],
    [0.04, 0.07, 0.1, 0.12, 0.13, 0.14]])


def test_table1_reproduced(cable_test):
    df = table1(cable_test)
    assert list(df.columns) == ["configuration", "v_mps", "p1", "p2", "p3", "p4", "p5", "p6"]
    got = df[[f"p{i}" for i in range(1, 7)]].to_numpy()
    tol = np.maximum(0.01 * PAPER_TABLE1, 0.15)
    assert np.all(np.abs(got - PAPER_TABLE1) <= tol), np.abs(got - PAPER_TABLE1) - tol


def test_table2_reproduced(cable_test):
    df = table2(cable_test)
    got = df[[f"p{i}_m" for i in range(1, 7)]].to_numpy()
    assert np.all(np.abs(got - PAPER_TABLE2) <= 0.01 + 1e-9)


def test_exact_model_tables_close_to_closed_form(cable_test):
    closed = table2(cable_test).iloc[:, 2:].to_numpy()
    exact = table2(cable_test, model="exact").iloc[:, 2:].to_numpy()
    # Eq. 7 matters most for the slackest cable (0.5 kN): a few cm over 10 m of deflection
    assert np.all(np.abs(closed - exact) < 0.05) and np.abs(closed - exact).max() > 1e-4


def test_straight_elastic_limit(env):
    """No weight, no airflow: b3 = 0 and Eq. 10 is 0/0; we must return the straight cable."""
    bare = dataclasses.replace(env, weight=np.zeros(3), wind=np.zeros(3))
    tB = np.array([[300.0, -200.0, 900.0], [1e-3, 0, 2e-3], [5e4, 1e4, -3e4]])
    L0 = np.array([4.0, 0.5, 12.0])
    prof = cable_profile(tB, L0, 7, bare)
    want = straight_elastic_end(tB[:, None, :], prof.l_m, bare.EA)
    np.testing.assert_allclose(prof.xyz_m, want, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(prof.t_A_N, tB, rtol=1e-15)


def _printed_eq10_mp(tB, q, L0, l, EA):
    """The paper's Eq. (10) as printed, in 60-digit arithmetic (independent of our rearrangement)."""
    mpmath.mp.dps = 60
    t = [mpmath.mpf(float(x)) for x in tB]
    k = [mpmath.mpf(float(x)) for x in q]
    L0, l, EA = mpmath.mpf(L0), mpmath.mpf(l), mpmath.mpf(EA)
    b1 = sum(x * x for x in t)
    b2 = 2 * sum(a * b for a, b in zip(t, k))
    b3 = sum(x * x for x in k)
    b4 = mpmath.sqrt(b1 + b2 * (L0 - l) + b3 * (L0 - l) ** 2)
    b5 = mpmath.sqrt(b1 + b2 * L0 + b3 * L0 ** 2)
    psi = mpmath.log((b2 / 2 + b3 * L0 + b5 * mpmath.sqrt(b3)) /
                     (b2 / 2 + b3 * (L0 - l) + b4 * mpmath.sqrt(b3))) / mpmath.sqrt(b3)
    return np.array([float(ti * l / EA + ki * (2 * L0 * l - l * l) / (2 * EA) + ki * (b5 - b4) / b3
                           + (ti - b2 * ki / (2 * b3)) * psi) for ti, ki in zip(t, k)])


@pytest.mark.parametrize("w", [9.8 * 0.0785, 1e-4, 1e-8])
def test_no_digit_loss_when_load_is_small(env, w):
    """b3 L0^2 << b1: the printed form cancels catastrophically in doubles; ours must not."""
    tiny = dataclasses.replace(env, weight=np.array([0.0, 0.0, w]), wind=np.zeros(3))
    tB = np.array([400.0, 250.0, 700.0])
    L0, l = 5.0, np.array([0.7, 2.5, 5.0])
    got = cable_profile(tB, L0, l, tiny).xyz_m
    want = np.stack([_printed_eq10_mp(tB, tiny.weight, L0, li, tiny.EA) for li in l])
    np.testing.assert_allclose(got, want, rtol=1e-12)


def test_elastic_catenary_irvine(env):
    """With no airflow Eq. 10 is the elastic catenary (Irvine 1981), written here independently
    in the vertical plane: z up, weight w per unstretched length, H and V the forces at B."""
    w, EA = 7.5, 2.0e5
    H, V, L0 = 350.0, 120.0, 30.0  # V < w L0: the cable sags below A and rises to B
    still = dataclasses.replace(env, weight=np.array([0.0, 0.0, -w]), wind=np.zeros(3), EA=EA)
    l = np.linspace(0, L0, 13)
    prof = cable_profile(np.array([H, 0.0, V]), L0, l, still)
    VA = V - w * L0
    x = H * l / EA + (H / w) * (np.arcsinh((VA + w * l) / H) - np.arcsinh(VA / H))
    z = (VA * l + w * l ** 2 / 2) / EA + (np.sqrt(H ** 2 + (VA + w * l) ** 2) - np.sqrt(H ** 2 + VA ** 2)) / w
    np.testing.assert_allclose(prof.xyz_m[:, 0], x, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(prof.xyz_m[:, 2], z, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(prof.xyz_m[:, 1], 0.0, atol=1e-15)
    np.testing.assert_allclose(prof.tension_magnitude_N, np.sqrt(H ** 2 + (VA + w * l) ** 2), rtol=1e-13)
    # the exact model must agree too: with no airflow Eq. 7 is not an approximation
    ex = cable_profile(np.array([H, 0.0, V]), L0, l, still, model="exact")
    np.testing.assert_allclose(ex.xyz_m, prof.xyz_m, atol=1e-8 * L0)


def test_aero_load_eq4_components(env):
    """Eq. 4 against its pieces: normal drag is normal to the tangent, the friction is along it."""
    t = np.array([[0.3, -0.5, 0.8], [1.0, 0.0, 0.0]])
    k = aero_load(t, env)
    e = t / np.linalg.norm(t, axis=1, keepdims=True)
    V = env.wind
    Vt = (e @ V)[:, None] * e
    Vn = V - Vt
    want = env.kn * np.linalg.norm(Vn, axis=1)[:, None] * Vn + env.kt * np.linalg.norm(Vt, axis=1)[:, None] * Vt
    np.testing.assert_allclose(k, want, rtol=1e-13, atol=1e-13)
    # a cable along the flow feels only friction: 0.5 rho pi D c_t v^2
    assert k[1, 0] == pytest.approx(-env.kt * 80.0 ** 2, rel=1e-12) and abs(k[1, 1]) < 1e-12


def test_mirror_airflow_mirrors_shape(env, rng):
    M = np.diag([1.0, -1.0, 1.0])
    tB = rng.normal(size=(50, 3)) * 300 + [0, 0, 900]
    L0 = rng.uniform(2, 6, 50)
    wind = np.array([-80.0, 15.0, 3.0])
    a = cable_profile(tB, L0, 9, env.with_wind(wind)).xyz_m
    b = cable_profile(tB @ M, L0, 9, env.with_wind(wind @ M)).xyz_m
    np.testing.assert_allclose(b, a @ M, rtol=1e-12, atol=1e-12)


def test_jacobian_matches_finite_differences(env, rng):
    tB = rng.normal(size=(40, 3)) * 300 + [100, 0, 800]
    L0 = rng.uniform(2, 6, 40)
    f, J = cable_end_jacobian(tB, L0, env)
    np.testing.assert_allclose(f, cable_end(tB, L0, env), rtol=1e-14)
    h = 1e-3
    fd = np.stack([(cable_end(tB + h * np.eye(3)[j], L0, env) - cable_end(tB - h * np.eye(3)[j], L0, env))
                   / (2 * h) for j in range(3)], axis=-1)
    np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-12)


def test_profile_solve_round_trip(env, rng):
    n = 2000
    tB = rng.normal(size=(n, 3)) * 300 + [0, 0, 800]
    L0 = rng.uniform(2, 6, n)
    A = rng.uniform(-2, 2, size=(n, 3))
    B = A + cable_end(tB, L0, env)
    sol = solve_cable(A, B, L0, env)
    assert sol.converged.all(), set(sol.reason[~sol.converged])
    assert (sol.reason[sol.converged] == "").all()
    np.testing.assert_allclose(sol.t_B_N, tB, rtol=1e-6, atol=1e-6)
    assert sol.residual_m.max() < 1e-9
    np.testing.assert_allclose(sol.t_A_N, np.linalg.norm(cable_profile(tB, L0, 2, env).t_A_N, axis=-1), rtol=1e-6)


def test_solve_rejects_vanishing_end_tension(env):
    """With t_B = 0 the cable hangs along q (Eq. 7 has no tangent): that root must be refused."""
    still = env.with_wind(np.zeros(3))
    L0 = 3.0
    hang = np.array([0.0, 0.0, L0 * (1 + 0.5 * np.linalg.norm(still.weight) * L0 / still.EA)])
    sol = solve_cable(np.zeros(3), hang, L0, still)
    assert not sol.converged and sol.reason != ""


def test_bad_input_refused(env):
    with pytest.raises(ValueError, match="L0"):
        cable_profile(np.array([1.0, 0, 0]), -1.0, 5, env)
    with pytest.raises(ValueError, match="l: points"):
        cable_profile(np.array([1.0, 0, 0]), 1.0, np.array([0.5, 2.0]), env)
    with pytest.raises(ValueError, match="model"):
        cable_profile(np.array([1.0, 0, 0]), 1.0, 5, env, model="nope")
    with pytest.raises(ValueError, match="L0"):
        solve_cable(np.zeros(3), np.ones(3), 0.0, env)


def test_model_comparison_shows_where_eq7_holds(cable_test):
    df = model_comparison(cable_test, speeds_mps=[0, 40, 80], tensions_N=[200, 2000])
    still = df[df.v_mps == 0]
    assert (still.max_difference_m < 1e-6).all()
    # the approximation degrades with airspeed at fixed tension and improves with tension
    at200 = df[df.tension_N == 200].set_index("v_mps").relative_difference_pct
    assert at200[80] > at200[40] > at200[0]
    at80 = df[df.v_mps == 80].set_index("tension_N").relative_difference_pct
    assert at80[2000] < at80[200]
