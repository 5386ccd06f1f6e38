"""What the stiffness, frequency and capacity columns cost (issue 14: at most 30 % of a whole-workspace
map): one map of 1368 points at CTLL 500 N (all columns), and the three added steps alone on the same
equilibria (compliance by implicit differentiation, natural frequencies, capacity margin), on both
cable models, without and with the default UAV held.

Run: python bench/bench_stiffness.py [--json FILE]
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from _util import best_of, emit, parse_args
from aircdpr.capacity import capacity_margin
from aircdpr.load import uav_load_N, uav_model
from aircdpr.params import load_params
from aircdpr.rod import natural_frequencies, rod_inertia_kg_m2
from aircdpr.statics import compliance, required_moment, robot_model
from aircdpr.workspace import evaluate_points, workspace_grid


def added_steps(r, robot, load):
    """The three steps evaluate_points adds to the inverse + forward + power of a map."""
    L = np.linalg.norm(r.P_m, axis=-1)
    c = compliance(r.forward, L, r.inverse.L0_m, robot, load_N=load)
    natural_frequencies(np.where(c.success[:, None, None], c.stiffness_N_per_m, np.eye(2)),
                        rod_inertia_kg_m2(L, robot.rod), robot.rod.end_effector_mass_kg, L)
    W, b = required_moment(r.P_m, robot, load)
    capacity_margin(W, b, r.ctll_N, robot.tension_limit_N, L)


def main() -> None:
    args = parse_args()
    params = load_params("paper")
    grid = workspace_grid(params)
    F = uav_load_N(uav_model(params))
    res = {}
    for model in ("closed", "exact"):
        robot = replace(robot_model(params), cable_model=model)
        for tag, load in (("", None), ("_uav", F)):
            t_map = best_of(lambda: evaluate_points(grid, 500.0, params, robot=robot, load_N=load), repeat=3)
            r = evaluate_points(grid, 500.0, params, robot=robot, load_N=load)
            t_add = best_of(lambda: added_steps(r, robot, load), repeat=3)
            res[f"{model}{tag}_map_s"] = t_map
            res[f"{model}{tag}_stiffness_frequency_capacity_s"] = t_add
            res[f"{model}{tag}_added_share_of_map_without_pct"] = 100 * t_add / (t_map - t_add)
    emit(res, args.json, 46, extra={"points": int(grid.shape[0]), "ctll_N": 500.0, "preset": "paper",
                                    "uav_load_N": F.tolist()})


if __name__ == "__main__":
    main()
