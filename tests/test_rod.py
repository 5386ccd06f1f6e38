import numpy as np
import pytest

from aircdpr.rod import dynamic_pressure_ratio, mu_factor, rod_frame, rod_loads


def _xoz(alpha_deg, L):
    a = np.radians(alpha_deg)
    return L * np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], -1)


def test_fit_values_in_the_symmetry_plane(paper):
    loads = rod_loads(_xoz(np.array([90.0, 84.99]), 1.0), paper)
    assert loads.F_w[0, 0] == pytest.approx(-500 * np.cos(0.0063 * 0 + 2.356) - 512.7, rel=1e-12)
    assert loads.F_w[0, 0] == pytest.approx(-159.1, abs=0.2)  # drag per metre of rod, docs/theory.md
    assert loads.M_w[1, 1] == pytest.approx(-50 * np.cos(0.5256) - 38.13, rel=1e-12)  # about -81 N m
    # in y = 0 the moments have only a y component (Figure 14)
    assert np.allclose(loads.M_w[:, [0, 2]], 0) and np.allclose(loads.M_mg[:, [0, 2]], 0)


def test_gravity_moment_is_mu_op_cross_mg(paper):
    P = np.array([[1.0, -2.0, 4.0]])
    L = np.linalg.norm(P)
    m = rod_loads(P, paper).M_mg[0]
    c0, c1, c2 = paper.rod_fit.mu_coefficients
    want = (c0 * L ** 2 + c1 * L + c2) * np.cross(P[0], [0, 0, 122 * 9.8])
    np.testing.assert_allclose(m, want, rtol=1e-13)
    assert mu_factor(np.array(5.0), paper) == pytest.approx(0.003751 * 25 - 0.04504 * 5 + 0.5711)


@pytest.mark.parametrize("L", [3.5, 4.5, 5.5, 6.2])
def test_moment_sum_vanishes_for_a_trailing_rod(paper, L):
    """Figure 14: M_w + M_mg crosses zero between 110 and 125 deg (rod trailing backwards)."""
    alpha = np.linspace(60, 170, 1101)
    total = rod_loads(_xoz(alpha, L), paper).moment[:, 1]
    zero = alpha[np.nonzero(np.diff(np.sign(total)))[0]]
    assert zero.size == 1 and 108 <= zero[0] <= 125


def test_physical_mw_direction_is_normal_to_the_plane_of_x_and_rod(paper, rng):
    P = rng.normal(size=(50, 3)) + [0, 0, 5]
    Mw = rod_loads(P, paper).M_w
    u = P / np.linalg.norm(P, axis=1, keepdims=True)
    assert np.abs((Mw * u).sum(1)).max() < 1e-9 * np.abs(Mw).max()
    assert np.abs(Mw[:, 0]).max() == 0
    printed = rod_loads(P, paper.replace(**{"rod_fit.mw_direction": "printed"})).M_w
    np.testing.assert_allclose(printed[:, 1], Mw[:, 1])
    np.testing.assert_allclose(printed[:, 2], -Mw[:, 2])  # they agree on y = 0 only


def test_dynamic_pressure_scaling(paper):
    P = _xoz(np.array([70.0, 100.0]), 5.0)
    base = rod_loads(P, paper)
    fast = rod_loads(P, paper.replace(**{"air.velocity_mps": [-100.0, 0, 0], "air.density_kg_m3": 0.9096 * 2}))
    ratio = 2 * (100 / 80) ** 2
    np.testing.assert_allclose(fast.F_w, ratio * base.F_w, rtol=1e-12)
    np.testing.assert_allclose(fast.M_w, ratio * base.M_w, rtol=1e-12)
    np.testing.assert_allclose(fast.M_mg, base.M_mg, rtol=1e-12)
    with pytest.raises(ValueError, match="air.velocity_mps"):
        dynamic_pressure_ratio(paper.replace(**{"air.velocity_mps": [-80.0, 5.0, 0]}))


def test_rod_loads_complex_step_matches_finite_differences(paper, rng):
    P = rng.normal(size=(20, 3)) * 0.8 + [0.5, 0, 4.5]
    d = rng.normal(size=3)
    h = 1e-30
    cs = rod_loads(P + 1j * h * d, paper).moment.imag / h
    eps = 1e-6
    fd = (rod_loads(P + eps * d, paper).moment - rod_loads(P - eps * d, paper).moment) / (2 * eps)
    np.testing.assert_allclose(cs, fd, rtol=1e-5, atol=1e-5)


def test_rod_frame_is_orthonormal(rng):
    u = rng.normal(size=(30, 3)) + [0, 0, 3]
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    alpha, cb, sb, ea, eb = rod_frame(u)
    for a, b in [(ea, u), (eb, u), (ea, eb)]:
        assert np.abs((a * b).sum(1)).max() < 1e-14
    np.testing.assert_allclose(np.linalg.norm(ea, axis=1), 1)
    np.testing.assert_allclose(np.cos(np.radians(alpha)), u[:, 0])
