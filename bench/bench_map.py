"""Error/power map throughput: one map (1368 points, one CTLL) and all 16 CTLLs 0..1500 N,
against a per-point scipy.optimize.root loop, plus where the time goes.

Run: python bench/bench_map.py [--json FILE]
"""

from __future__ import annotations

import cProfile
import pstats
import time

import numpy as np
from scipy.optimize import root

from _util import best_of, emit, parse_args
from aircdpr.params import load_params
from aircdpr.statics import _residual, robot_model, tension_distribution
from aircdpr.workspace import evaluate_points, workspace_grid, workspace_map




def scipy_loop(P, ctll, params):
    """Baseline: the same equations, one point at a time, with scipy.optimize.root (hybr, FD Jacobian)."""
    robot = robot_model(params)
    inv = tension_distribution(P, ctll, robot)
    ref = evaluate_points(P, ctll, params)  # same start as ours, for a like-for-like comparison
    errs = []
    for n in range(P.shape[0]):
        L = np.linalg.norm(P[n])
        u = P[n] / L
        x0 = np.concatenate([[np.arccos(u[0]), np.arctan2(u[2], u[1])],
                             (inv.tau_N[n][:, None] * 0 + ref.forward.t_B_N[n] * 0.9).ravel()])
        f = lambda x: _residual(x[None], np.array([L]), inv.L0_m[n:n + 1], robot, False)[0][0]  # noqa: E731
        r = root(f, x0, method="hybr", options={"xtol": 1e-12})
        a, b = r.x[0], r.x[1]
        Pp = L * np.array([np.cos(a), np.sin(a) * np.cos(b), np.sin(a) * np.sin(b)])
        errs.append(np.linalg.norm(Pp - P[n]))
    return np.array(errs), ref.error_m


def main() -> None:
    args = parse_args()
    p = load_params("paper")
    grid = workspace_grid(p)
    evaluate_points(grid, 1000.0, p)  # warm-up (imports, caches)
    t_one = best_of(lambda: evaluate_points(grid, 1000.0, p))
    t_one0 = best_of(lambda: evaluate_points(grid, 0.0, p))
    t_all = best_of(lambda: workspace_map(p, p.analysis.ctll_levels_N, grid=grid), repeat=2)
    sub = grid[::20]
    t0 = time.perf_counter()
    e_loop, e_ours = scipy_loop(sub, 1000.0, p)
    t_loop = (time.perf_counter() - t0) / sub.shape[0] * grid.shape[0]
    res = {
        "points": int(grid.shape[0]),
        "one_map_ctll1000_s": t_one,
        "one_map_ctll0_s": t_one0,
        "all_16_maps_s": t_all,
        "scipy_root_loop_one_map_s_extrapolated": t_loop,
        "scipy_vs_ours_max_error_difference_m": float(np.nanmax(np.abs(e_loop - e_ours))),
    }
    emit(res, args.json, 42)
    print(f"{'speed-up vs per-point loop':>42s}: {t_loop / t_one:.0f}x")
    prof = cProfile.Profile()
    prof.enable()
    evaluate_points(grid, 1000.0, p)
    prof.disable()
    print("\nwhere the time goes (one map, cumulative):")
    pstats.Stats(prof).sort_stats("cumulative").print_stats(r"aircdpr.*(evaluate_points|tension_distribution|"
                                                            r"forward_statics|_newton|_residual|cable_end_jacobian|"
                                                            r"cable_end\b|rod_loads|solve|drive_power|cable_speeds)", 14)


if __name__ == "__main__":
    main()
