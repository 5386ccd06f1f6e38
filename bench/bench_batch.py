"""Catches batched over runs on the quasi-static cables (issue 23, item 2): the wall time of N catches of D s
in one call (:func:`aircdpr.analyses.dynamics.batch.iter_catches`), split into the preparation (each run's
checks and statics, :func:`prepare_capture`, one run at a time) and the batched integration, against one
catch of the same duration alone on the QuasiStaticEngine. The catches spread over the design's points
(the reference centre and tests/test_dynamics.py's C1), CTLL 600-1200 N, UAV mass 5-100 kg, closing speed
0.2-5 m/s and hook offsets within the window (seeded). Issue 23's targets: a 10 s catch in <= 0.5 s,
1000 catches of 10 s in <= 60 s.

Run: python bench/bench_batch.py [--runs 100] [--duration 3] [--chunk 250] [--json FILE]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from _util import emit
from aircdpr.analyses import dynamics as dyn
from aircdpr.analyses.dynamics.batch import CHUNK_RUNS, CatchRun, iter_catches
from aircdpr.analyses.dynamics.quasi_static_engine import QuasiStaticEngine
from aircdpr.ground.params import load_params
from aircdpr.kernels.load import uav_model

POINTS = ([4.6, 0.0, 3.1], [4.8, 0.0, 2.5])


def catches(params, n: int, seed: int = 23) -> list[CatchRun]:
    rng = np.random.default_rng(seed)
    base = uav_model(params)
    return [CatchRun(dyn.Catch(uav=dataclasses.replace(base, mass_kg=float(rng.uniform(5.0, 100.0))),
                               closing_speed_mps=float(rng.uniform(0.2, 5.0)),
                               hook_offset_m=(float(rng.uniform(-0.25, 0.25)), float(rng.uniform(-0.1, 0.1)))),
                     POINTS[i % len(POINTS)], float(rng.uniform(600.0, 1200.0))) for i in range(n)]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--chunk", type=int, default=CHUNK_RUNS)
    ap.add_argument("--json")
    args = ap.parse_args()
    params = load_params("paper")
    runs = catches(params, args.runs)
    t0 = time.perf_counter()
    one = dyn.run_capture(params, runs[0].scenario, point_m=runs[0].point_m, ctll_N=runs[0].ctll_N,
                          duration_s=args.duration, engine=QuasiStaticEngine)
    single = time.perf_counter() - t0
    t0 = time.perf_counter()
    done, ok, captured, peaks, integrate = 0, 0, 0, [], 0.0
    for r in iter_catches(params, runs, duration_s=args.duration, chunk_runs=args.chunk):
        done, ok, captured = done + 1, ok + r.success, captured + bool(r.catch.captured)
        peaks.append(float(np.nanmax(r.tension_B_N)) if r.time_s.size else np.nan)
        integrate += r.wall_time_s  # each run's share of its chunk's integration
    total = time.perf_counter() - t0
    steps = args.duration / params.capture.coupling_dt_s
    res = {
        "catches": done, "duration of each [s]": args.duration, "runs per chunk": args.chunk,
        "succeeded": ok, "captured": captured,
        "peak tension, max over runs [N]": float(np.nanmax(peaks)),
        "wall, one catch alone (QuasiStaticEngine) [s]": single,
        "wall, the batched call [s]": total,
        "  of which the batched integration [s]": integrate,
        "  of which the preparation (statics, per run) [s]": total - integrate,
        "wall per catch in the batch [s]": total / done,
        "integration per catch and step [us]": 1e6 * integrate / done / steps,
        "speed-up per catch vs alone": single / (total / done),
    }
    emit(res, args.json, width=50)


if __name__ == "__main__":
    main()
