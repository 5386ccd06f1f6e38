"""The quasi-static exact-cable engine (issue 23, item 1): a hold is the exact forward statics, an impulse
rings at the stiffness analysis's natural frequencies, and a default catch follows MoorDyn's.

Truths: the exact-model forward statics (kernels/statics, an independent Newton on the whole pose), the
exact cable solved afresh at the engine's chord (solve_cable, the inverse problem, against the engine's
expansion), the stiffness analysis's natural frequencies (implicit differentiation of the statics) and
MoorDyn (lumped mass, 20 segments)."""

import numpy as np
import pytest

from aircdpr.analyses import dynamics as dyn
from aircdpr.analyses.dynamics.quasi_static_engine import FORCE_TOLERANCE_N, QuasiStaticEngine
from aircdpr.kernels.cable import solve_cable
from aircdpr.kernels.rod import natural_frequencies, rod_inertia_kg_m2
from aircdpr.kernels.statics import forward_statics, tension_distribution

P_DESIGN = np.array([4.6, 0.0, 3.1])  # Table 4's initial design
C1 = np.array([4.8, 0.0, 2.5])  # tests/test_dynamics.py's hold point
FORMER = {"capture.cable_damping": "per_segment", "capture.rod_aerodynamic_damping": "none",
          "robot.end_effector_mass_counting": "added"}  # tests/test_dynamics.py's impulse test: its numbers


def test_a_hold_is_the_exact_forward_statics(paper):
    """No discretisation: the engine's force at the static B is the exact kernel's at the forward statics'
    end forces, so P stays at the exact pose. What is left: the statics' own tolerance on the moment
    residual (1e-9 relative: ~1e-10 m at P), the expansion's error between re-anchorings (none here: B
    does not move) and round-off; measured 1.6e-14 m."""
    r = dyn.run_capture(paper.replace(**{"capture.settle_s": 0.05}), dyn.Hold(), point_m=C1, ctll_N=100.0,
                        duration_s=0.3, engine=QuasiStaticEngine)
    assert r.success and r.cable_engine == QuasiStaticEngine.description
    model = dyn.capture_model(paper)
    L0 = tension_distribution(C1[None], 100.0, model.robot).L0_m[0]
    fw = forward_statics(np.array([np.linalg.norm(C1)]), L0[None], model.robot, cable_model="exact")
    assert fw.converged[0]
    assert np.abs(r.P_m - fw.P_m[0]).max() < 1e-6  # issue 23: 1e-6 m
    np.testing.assert_allclose(r.tension_B_N, np.broadcast_to(np.linalg.norm(fw.t_B_N[0], axis=1), r.tension_B_N.shape),
                               rtol=1e-8)  # the statics' t_B to its Newton tolerance; measured 3e-13
    np.testing.assert_allclose(r.tension_A_N, np.broadcast_to(fw.t_A_N[0], r.tension_A_N.shape), rtol=1e-8)


def test_the_expansion_between_anchors_is_the_exact_cable_to_its_tolerance(paper):
    """The engine's force at a B moved off its anchor (within the trust radius) against the exact inverse
    cable problem solved afresh there (solve_cable, tol 1e-13 of the chord: ~1e-8 N): within the
    expansion's tolerance, and the engine re-anchors when B moves beyond its radius."""
    model = dyn.capture_model(paper)
    L0 = tension_distribution(P_DESIGN[None], 1000.0, model.robot).L0_m[0]
    L = float(np.linalg.norm(P_DESIGN))
    fw = forward_statics(np.array([L]), L0[None], model.robot, cable_model="exact")
    B0 = (L - model.robot.pb_m) * fw.P_m[0] / L
    rng = np.random.default_rng(3)
    with QuasiStaticEngine(model, L0, B0, fw.t_B_N[0]) as e:
        for _ in range(40):  # a random walk of B, 2 mm steps, with the winches moving too
            B = e._B + rng.normal(size=3) * 2e-3
            e.set_lengths(e.lengths(), rng.normal(size=4) * 0.5)
            e.advance(B, 1e-3)
            e._v[:] = 0.0  # the static part alone (no damping) for the comparison
            e.set_lengths(e.lengths(), np.zeros(4))
            e._loads()
            exact = solve_cable(model.robot.anchors_m, B, e.lengths(), model.robot.cable, model="exact", tol=1e-13)
            assert exact.success
            err = np.linalg.norm(e.end_loads().force_B_N + exact.t_B_N, axis=1)
            # the radius is set so that the second-order error is FORCE_TOLERANCE_N (from one curvature
            # sample): allow twice that; measured at most 0.55 N
            assert err.max() < 2 * FORCE_TOLERANCE_N
        assert e.anchorings > 1
        nodes = e.nodes()
        np.testing.assert_allclose(nodes[:, 0], model.robot.anchors_m, atol=1e-12)
        np.testing.assert_allclose(nodes[:, -1], np.broadcast_to(B, (4, 3)), atol=1e-12)
        with pytest.raises(NotImplementedError, match="no energy output"):
            e.energy()


def test_impulse_ring_down_matches_the_natural_frequencies_of_the_stiffness_analysis(paper):
    """As tests/test_dynamics.py's MoorDyn test (its FORMER damping: per-segment, no strip theory, the
    end-effector added; the damping changes the frequency by ~zeta^2 / 2 < 1e-4 either way): the cables
    here are massless like the analysis's, so what is left is the coupling step (symplectic Euler,
    (omega dt)^2 / 24 = 7e-6 at 2.6 Hz and dt = 1 ms), the fit and the amplitude's nonlinearity;
    issue 23 asks 1 %."""
    p = paper.replace(**{"capture.impulse_time_s": 0.2, "capture.settle_s": 0.05} | FORMER)
    model = dyn.capture_model(p)
    L0 = tension_distribution(P_DESIGN[None], 1000.0, model.robot).L0_m[0]
    L = float(np.linalg.norm(P_DESIGN))
    pose = forward_statics(np.array([L]), L0[None], model.robot, cable_model="exact")
    rod = model.robot.rod
    modes = natural_frequencies(pose.compliance.stiffness_N_per_m, rod_inertia_kg_m2(L, rod), rod.end_effector_mass_kg, L)
    assert modes.point_success[0]
    r = dyn.run_capture(p, dyn.Impulse([5.0, 10.0, -5.0]), point_m=P_DESIGN, ctll_N=1000.0, duration_s=2.2,
                        engine=QuasiStaticEngine)
    assert r.success
    moves = modes.directions[0] @ pose.compliance.frame[0]
    f_sim = dyn.ring_down_frequencies(r, moves)
    np.testing.assert_allclose(f_sim, modes.frequencies_Hz[0], rtol=0.01)
    # measured +4.0e-5 and -9.0e-5 (1.99583 and 2.58465 Hz against 1.99575 and 2.58488 Hz): against
    # MoorDyn's -0.48 % (its cables' mass), the massless cables of the analysis
    np.testing.assert_allclose(f_sim, modes.frequencies_Hz[0], rtol=5e-4)


def test_a_default_catch_follows_moordyn(paper):
    """The default catch at the initial design (CTLL 1000 N, 3 s): issue 23 asks the peak tension within 3 % of
    MoorDyn's. MoorDyn's peak is the README's 3127.8 N, recomputed in every CI run by tests/test_catch_limits.py
    (its DEFAULTS); measured here +0.05 % (3129.3 N), the bound MoorDyn's own error at 20 segments with room. The
    other figures against MoorDyn: tests/test_cable_engine_agreement.py (its case 0 is this catch)."""
    from test_catch_limits import DEFAULTS
    r = dyn.run_capture(paper, dyn.Catch(), point_m=P_DESIGN, ctll_N=1000.0, duration_s=3.0, engine="quasi-static")
    assert r.success and r.engine == "quasi-static"
    q = r.summary()
    assert q["peak_tension_N"] == pytest.approx(DEFAULTS["initial"][0], rel=5e-3)
    assert round(q["peak_tension_N"], 1) == 3129.3  # the README's figure
