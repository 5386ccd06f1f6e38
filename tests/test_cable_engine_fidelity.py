"""The quasi-static engine's validity range (issue 23, item 3: aircdpr.analyses.dynamics.fidelity).

Truths: the taut string's frequency against a beaded string's lowest mode (an eigenproblem, converging to
the continuous string as the beads multiply) and a hand-computed case; runs made up so that every figure
is known by hand (chords 3-4-5 triangles, a ramp of known slope); the rod's frequency against the stiffness
analysis's closed-form 2 x 2 (kernels.rod.natural_frequencies) at the same pose."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from aircdpr.analyses import dynamics as dyn
from aircdpr.analyses.dynamics.fidelity import (FREQUENCY_RATIO_MIN, LENGTH_RATE_MAX_MPS, cable_frequencies_Hz,
                                                fidelity_of, rod_frequency_Hz)
from aircdpr.analyses.dynamics.quasi_static_engine import QuasiStaticEngine
from aircdpr.kernels.rod import natural_frequencies
from aircdpr.kernels.statics import forward_statics, tension_distribution

P_DESIGN = np.array([4.6, 0.0, 3.1])  # Table 4's initial design


def test_the_string_frequency_is_the_beaded_strings_lowest_mode_and_the_issues_8_hz():
    """A 5 m cable at 500 N (the issue's example, ~8 Hz) with the preset's mu = rho A = 999.5 x 7.854e-5 kg/m:
    sqrt(500 / 0.07850) / 10 = 7.981 Hz by hand; and n beads of mass mu l / n on a string of tension T, whose
    lowest mode is (n / (pi l)) sqrt(T / mu) sin(pi / (2 (n + 1))) (n + 1 segments): at n = 400 that is within
    (pi / (2 (n + 1)))^2 / 6 = 2.6e-6 of the continuous string (the sine's series), here by an eigensolve."""
    mu = 999.5 * 7.854e-5
    assert cable_frequencies_Hz(500.0, mu, 5.0) == pytest.approx(7.981, abs=5e-4)  # hand: 7.9809
    T, l, n = 500.0, 5.0, 400
    h = l / (n + 1)
    K = (T / h) * (2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1))
    w2 = np.linalg.eigvalsh(K / (mu * h))[0]
    assert cable_frequencies_Hz(T, mu, l) == pytest.approx(np.sqrt(w2) / (2 * np.pi), rel=1e-5)  # measured 2.6e-6
    assert cable_frequencies_Hz(-3.0, mu, l) == 0.0  # a slack end has no string frequency


def _made_up_run(model, tension_N, L0_m, dt=1e-3):
    """A run whose B is at the origin's side so that every chord is hand-known: anchors moved to 3-4-5
    triangles about B (chords 5, 10, 13, 25 m), the tensions and L0 as given (n, 4)."""
    n = len(tension_N)
    P = np.tile([0.0, 0.0, 4.0], (n, 1))
    B = P[0] * (1 - model.robot.pb_m / 4.0)
    anchors = B + np.array([[3.0, 4.0, 0.0], [-6.0, 8.0, 0.0], [5.0, 0.0, 12.0], [0.0, -7.0, -24.0]])
    m = dataclasses.replace(model, robot=dataclasses.replace(model.robot, anchors_m=anchors))
    T = np.asarray(tension_N, float)
    run = SimpleNamespace(time_s=dt * np.arange(n), P_m=P, tension_A_N=T + 2.0, tension_B_N=T,
                          L0_m=np.asarray(L0_m, float))
    return m, run


def test_fidelity_of_a_made_up_run_gives_the_hand_computed_ratio_and_rate(paper):
    """Tensions 400 N (the lower end's, B here) on chords 5, 10, 13, 25 m: the lowest string frequency is the
    25 m cable's sqrt(400 / mu) / 50; L0 of cable 2 reeled in at 0.3 m/s: the rate is 0.3 m/s (a ramp, so
    the differences are exact to rounding)."""
    model = dyn.capture_model(paper)
    mu = model.mass_per_length_kg_m
    n = 50
    L0 = np.tile([5.0, 10.0, 13.0, 25.0], (n, 1))
    L0[:, 1] -= 0.3 * 1e-3 * np.arange(n)
    m, run = _made_up_run(model, np.full((n, 4), 400.0), L0)
    f_rod = 2.0
    fid = fidelity_of(run, m, rod_frequency=f_rod, frequency_ratio_min=0.0, length_rate_max_mps=1.0)
    assert fid.frequency_ratio == pytest.approx(np.sqrt(400.0 / mu) / 50.0 / f_rod, rel=1e-12)
    assert fid.length_rate_mps == pytest.approx(0.3, rel=1e-9)
    assert fid.ok and fid.reason == "" and fid.rod_frequency_Hz == f_rod
    assert (fid.frequency_ratio_min, fid.length_rate_max_mps) == (0.0, 1.0)
    # the same run judged against thresholds it does not meet: flagged, each reason named
    slow = fidelity_of(run, m, rod_frequency=f_rod, frequency_ratio_min=fid.frequency_ratio * 1.01,
                       length_rate_max_mps=0.29)
    assert not slow.ok and "transverse frequency" in slow.reason and "reeled at 0.3 m/s" in slow.reason


def test_a_run_whose_cable_goes_slack_is_flagged_at_the_default_thresholds(paper):
    """One sample with cable 3's tension at 0: its string frequency is 0, below any threshold > 0."""
    model = dyn.capture_model(paper)
    n = 20
    T = np.full((n, 4), 800.0)
    T[7, 2] = 0.0
    m, run = _made_up_run(model, T, np.tile([5.0, 10.0, 13.0, 25.0], (n, 1)))
    fid = fidelity_of(run, m, rod_frequency=2.0)
    assert FREQUENCY_RATIO_MIN > 0 and fid.frequency_ratio == 0.0 and not fid.ok
    assert fid.length_rate_mps == 0.0 <= LENGTH_RATE_MAX_MPS and "reeled" not in fid.reason
    empty = SimpleNamespace(time_s=np.zeros(0), P_m=np.zeros((0, 3)), tension_A_N=np.zeros((0, 4)),
                            tension_B_N=np.zeros((0, 4)), L0_m=np.zeros((0, 4)))
    assert not fidelity_of(empty, m, rod_frequency=2.0).ok


def test_the_rod_frequency_is_the_stiffness_analysis_at_the_release_pose(paper):
    """linear_modes' undamped frequencies (a generalised eigenproblem of K_theta and I) against
    kernels.rod.natural_frequencies' closed-form 2 x 2 of the same compliance, I_O the rod's (the inertia
    less the end-effector, which the analysis adds as m_P at P). Both exact to rounding: measured 1e-13 relative."""
    model = dyn.capture_model(paper)
    L0 = tension_distribution(P_DESIGN[None], 1000.0, model.robot).L0_m[0]
    L = float(np.linalg.norm(P_DESIGN))
    fw = forward_statics(np.array([L]), L0[None], model.robot, start_P=P_DESIGN[None], cable_model="exact")
    m_P = model.robot.rod.end_effector_mass_kg  # at P in CaptureModel.inertia, whatever its counting
    I_rod = model.inertia(L) - m_P * L * L
    ref = natural_frequencies(fw.compliance.stiffness_N_per_m, I_rod, m_P, L)
    assert rod_frequency_Hz(model, fw.P_m[0], L0) == pytest.approx(float(np.max(ref.frequencies_Hz)), rel=1e-11)


def test_a_quasi_static_hold_where_moordyn_rings_differently_is_flagged(paper):
    """At the initial design at CTLL 0 an impulse's ring-down on the quasi-static engine was measured 1.4 % off
    MoorDyn's (bench/compare_engines.py --probes: the issue allows 1 %); a hold there (its static pose: the
    cables' lowest string frequency 1.16 x the rod's highest) is outside the range, at CTLL 1000 N (3.8 x) it
    is inside; neither reels."""
    p = paper.replace(**{"capture.settle_s": 0.05})
    model = dyn.capture_model(p)
    for ctll, ok in ((0.0, False), (1000.0, True)):
        r = dyn.run_capture(p, dyn.Hold(), point_m=P_DESIGN, ctll_N=ctll, duration_s=0.2, engine=QuasiStaticEngine)
        fid = fidelity_of(r, model)
        assert r.success and fid.ok is ok and fid.length_rate_mps == 0.0, fid
        assert ("transverse frequency" in fid.reason) is not ok
