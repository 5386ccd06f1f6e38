import json

import numpy as np
import pandas as pd
import pytest
from scipy.stats import chi2

from aircdpr.cli import main
from aircdpr.mission import (OUTCOMES, KalmanTracker, camera_model, monte_carlo, recovery_design, run_seeds,
                             scenario_from_params, simulate_runs, wilson_interval)


@pytest.fixture(scope="module")
def initial(paper):
    return recovery_design(paper, (4.6, 0.0, 3.1), 1000.0, "initial")


@pytest.fixture(scope="module")
def scenario(paper):
    return scenario_from_params(paper)


def test_same_seed_same_output_and_batching_does_not_matter(initial, scenario):
    a = monte_carlo(initial, scenario, 60, seed=11)
    b = monte_carlo(initial, scenario, 60, seed=11)
    c = monte_carlo(initial, scenario, 60, seed=11, batch_size=7)
    for f in ("seeds", "outcome", "miss_lateral_m", "miss_vertical_m", "capture_time_s"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))  # same call: bit-identical
    # another batching: the same random streams; floats agree to round-off (BLAS kernels may differ
    # with the batch size), outcomes exactly
    np.testing.assert_array_equal(a.seeds, c.seeds)
    np.testing.assert_array_equal(a.outcome, c.outcome)
    for f in ("miss_lateral_m", "miss_vertical_m", "capture_time_s"):
        np.testing.assert_allclose(getattr(a, f), getattr(c, f), rtol=1e-11, atol=1e-12)
    # a run replayed alone from its recorded seed gives the same result
    one = simulate_runs(initial, scenario, a.seeds[17:18])
    assert one.outcome[0] == a.outcome[17]
    assert one.miss_lateral_m[0] == pytest.approx(a.miss_lateral_m[17], rel=1e-11, abs=1e-12)
    assert not np.array_equal(monte_carlo(initial, scenario, 60, seed=12).miss_lateral_m, a.miss_lateral_m)


def test_noise_free_runs_are_all_captured(initial, scenario):
    clean = scenario.with_(gust_rms_m=0.0, pixel_noise_px=0.0, initial_offset_rms_m=(0.1, 0.15))
    r = monte_carlo(initial, clean, 100, seed=3)
    assert r.counts()["captured"] == 100
    assert np.abs(r.miss_lateral_m).max() < 0.01 and np.abs(r.miss_vertical_m).max() < 0.01


def test_outcomes_sum_to_runs(initial, scenario):
    for g in (0.0, 0.1, 0.4):
        r = monte_carlo(initial, scenario.with_(gust_rms_m=g), 80, seed=5)
        assert sum(r.counts().values()) == 80 and set(r.outcome) <= set(OUTCOMES)


def test_small_hook_window_lowers_success(initial, scenario):
    assert initial.max_static_error_m > 0.1
    small = initial.max_static_error_m / 3
    wide = monte_carlo(initial, scenario, 300, seed=8)
    narrow = monte_carlo(initial, scenario.with_(hook_height_m=small, rope_span_m=small), 300, seed=8)
    assert narrow.success_rate < wide.success_rate - 0.2


def test_far_start_beyond_camera_range_is_not_acquired_until_close(paper, initial, scenario):
    blind = scenario.with_(camera_max_range_m=0.5)  # never detects: closer than the frame-fit limit
    r = monte_carlo(initial, blind, 20, seed=1)
    assert r.counts()["not_acquired"] == 20


def test_impossible_scenarios_refused(scenario, capsys):
    with pytest.raises(ValueError, match="closing_speed_mps"):
        scenario.with_(closing_speed_mps=0.0)
    with pytest.raises(ValueError, match="hook_height_m"):
        scenario.with_(hook_height_m=-0.1)
    with pytest.raises(ValueError, match="rope_span_m"):
        scenario.with_(rope_span_m=0.0)
    assert main(["mission", "--runs", "5", "--set", "mission.closing_speed_mps=-1"]) == 2
    assert "mission.closing_speed_mps" in capsys.readouterr().err
    assert main(["mission", "--runs", "0"]) == 2
    assert main(["mission", "--runs", "5", "--gust-rms", "-1"]) == 2


def test_kalman_filter_gives_filterpys_numbers(paper):
    from filterpy.kalman import KalmanFilter
    rng = np.random.default_rng(4)
    n, steps, dt, q = 3, 60, 1 / 30, 0.05
    trk = KalmanTracker(n, q)
    z0 = rng.normal(size=(n, 3))
    R0 = np.tile(np.diag([0.04, 0.01, 0.01]), (n, 1, 1))
    trk.start(np.ones(n, bool), z0, R0, np.array([1.0, 0, 0]), 0.5)
    kf = KalmanFilter(dim_x=6, dim_z=3)
    F, Q = KalmanTracker.matrices(dt, q)
    kf.F, kf.Q, kf.H = F, Q, np.hstack([np.eye(3), np.zeros((3, 3))])
    kf.x = np.r_[z0[1], 1.0, 0, 0]
    kf.P = np.diag([0.04, 0.01, 0.01, 0.25, 0.25, 0.25])
    for k in range(steps):
        z = rng.normal(size=(n, 3)) + [k * dt, 0, 0]
        A = rng.normal(size=(n, 3, 3)) * 0.1
        R = A @ np.swapaxes(A, 1, 2) + 0.01 * np.eye(3)
        trk.predict(dt)
        trk.update(np.ones(n, bool), z, R)
        kf.predict()
        kf.update(z[1], R=R[1])
        np.testing.assert_allclose(trk.x[1], kf.x.ravel(), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(trk.P[1], kf.P, rtol=1e-10, atol=1e-14)


def test_nees_within_chi_square_bounds_over_a_long_run():
    """With a truth that follows the filter's own model (constant velocity driven by white
    acceleration, Gaussian position fixes), the time-averaged NEES must be chi-square consistent."""
    rng = np.random.default_rng(2026)
    dt, q, K = 1 / 30, 0.3, 3000
    F, Q = KalmanTracker.matrices(dt, q)
    Lq = np.linalg.cholesky(Q)
    R = np.diag([0.05, 0.02, 0.03]) ** 2
    Lr = np.linalg.cholesky(R)
    x = np.r_[0.0, 0, 0, 1.0, 0, 0]
    trk = KalmanTracker(1, q)
    trk.start(np.ones(1, bool), (x[:3] + Lr @ rng.normal(size=3))[None], R[None], x[3:] + 0.5 * rng.normal(size=3), 0.5)
    # the velocity prior above is itself drawn from the prior, so the filter is consistent from k = 0
    nees = []
    for _ in range(K):
        x = F @ x + Lq @ rng.normal(size=6)
        z = x[:3] + Lr @ rng.normal(size=3)
        trk.predict(dt)
        trk.update(np.ones(1, bool), z[None], R[None])
        e = x - trk.x[0]
        nees.append(e @ np.linalg.solve(trk.P[0], e))
    mean = np.mean(nees)
    lo, hi = chi2.ppf([0.0005, 0.9995], 6 * K) / K
    assert lo < mean < hi, (lo, mean, hi)


def test_camera_range_noise_grows_with_range(paper):
    m = paper.mission
    rel = np.array([[-5.0, 0.1, 0.1], [-20.0, 0.1, 0.1], [-60.0, 0, 0]])
    seen, meas, R = camera_model(rel, np.zeros((3, 3)), m)
    assert seen.tolist() == [True, True, False]  # the third is beyond the 40 m range
    np.testing.assert_allclose(meas[:2], rel[:2], rtol=1e-12)  # no noise: exact
    assert R[1, 0, 0] / R[0, 0, 0] == pytest.approx(4.0 ** 4, rel=1e-6)  # depth sd ~ d^2


def test_wilson_interval_and_seeds():
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-4) and hi == pytest.approx(0.5962, abs=1e-4)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == pytest.approx(1.0)
    s = run_seeds(7, 5)
    assert len(set(s.tolist())) == 5 and np.array_equal(s, run_seeds(7, 5)) and np.array_equal(s[:3], run_seeds(7, 3))


def test_mission_cli_outputs(tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["mission", "--runs", "40", "--seed", "9", "--design", "initial", "--sweep-runs", "20",
                 "--out", str(out)]) == 0
    d = json.loads((out / "mission.json").read_text())
    for key in ("runs", "seed", "success_rate", "ci95", "outcomes", "design", "scenario"):
        assert key in d
    assert d["runs"] == 40 and d["seed"] == 9 and sum(d["outcomes"].values()) == 40
    assert d["ci95"][0] <= d["success_rate"] <= d["ci95"][1]
    df = pd.read_csv(out / "mission_runs.csv")
    assert list(df.columns[:6]) == ["run", "seed", "outcome", "miss_lateral_m", "miss_vertical_m", "capture_time_s"]
    assert len(df) == 40 and (df.outcome == "captured").mean() == pytest.approx(d["success_rate"])
    for f in ("figure_mission_run.png", "figure_mission_success.png"):
        assert (out / f).stat().st_size > 10_000
    assert main(["mission", "--runs", "5", "--design", "9,9,9"]) == 2
    assert "--design" in capsys.readouterr().err
