"""Catches on the quasi-static cables (issue 23): one catch of D s alone (``run_capture(engine="quasi-static")``:
the compiled batch of one run), the same catch on MoorDyn (the ratio), and N catches of D s in one batched call
(:func:`aircdpr.analyses.dynamics.batch.iter_catches`), split into the preparation and the finish (the runs'
checks and statics, :func:`prepare_captures`, all runs together; each result's margins) and the integration. The
catches spread over the design's points (the reference centre and tests/test_dynamics.py's C1), CTLL 600-1200 N,
UAV mass 5-100 kg, closing speed 0.2-5 m/s and hook offsets within the window (seeded). A warm-up catch first
(numba loads its compiled code from the cache on disk, or compiles it: ~70 s the first time). Issue 23's targets:
a 10 s catch in <= 0.5 s, 1000 catches of 10 s in <= 60 s.

Run: python bench/bench_batch.py [--runs 1000] [--duration 10] [--chunk 250] [--no-moordyn] [--json FILE]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
import warnings

import numpy as np

from _util import emit
from aircdpr.analyses import dynamics as dyn
from aircdpr.analyses.dynamics.fidelity import FidelityWarning
from aircdpr.analyses.dynamics.batch import CHUNK_RUNS, CatchRun, iter_catches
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
    warnings.simplefilter("ignore", FidelityWarning)  # a timing: whether the runs are in range is not its question
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--no-moordyn", action="store_true", help="skip the MoorDyn catch (20-35 s)")
    ap.add_argument("--chunk", type=int, default=CHUNK_RUNS)
    ap.add_argument("--json")
    args = ap.parse_args()
    params = load_params("paper")
    runs = catches(params, args.runs)
    first = runs[0]
    t0 = time.perf_counter()
    dyn.run_capture(params, first.scenario, point_m=first.point_m, ctll_N=first.ctll_N, duration_s=1.0,
                    engine="quasi-static")
    warm = time.perf_counter() - t0

    def alone(engine):
        t0 = time.perf_counter()
        r = dyn.run_capture(params, first.scenario, point_m=first.point_m, ctll_N=first.ctll_N,
                            duration_s=args.duration, engine=engine)
        return time.perf_counter() - t0, r

    single, one = alone("quasi-static")
    moordyn, md = (np.nan, None) if args.no_moordyn else alone("moordyn")
    t0 = time.perf_counter()
    done, ok, captured, peaks, integrate = 0, 0, 0, [], 0.0
    for r in iter_catches(params, runs, duration_s=args.duration, chunk_runs=args.chunk):
        done, ok, captured = done + 1, ok + r.success, captured + bool(r.catch.captured)
        peaks.append(float(np.nanmax(r.tension_B_N)) if r.time_s.size else np.nan)
        integrate += r.wall_time_s  # each run's share of its chunk's integration
    total = time.perf_counter() - t0
    steps = args.duration / params.capture.coupling_dt_s
    res = {
        "warm-up (numba's code loaded or compiled) [s]": warm,
        "one catch alone, quasi-static [s]": single,
        "  its peak tension, quasi-static [N]": float(np.nanmax(one.tension_B_N)),
        "the same catch on MoorDyn [s]": moordyn,
        "  its peak tension, MoorDyn [N]": float(np.nanmax(md.tension_B_N)) if md is not None else np.nan,
        "MoorDyn / quasi-static, one catch": moordyn / single,
        "catches in the batch": done, "duration of each [s]": args.duration, "runs per chunk": args.chunk,
        "succeeded": ok, "captured": captured,
        "peak tension, max over runs [N]": float(np.nanmax(peaks)),
        "wall, the batched call [s]": total,
        "  of which the integration [s]": integrate,
        "  of which the preparation and the finish [s]": total - integrate,
        "wall per catch in the batch [s]": total / done,
        "integration per catch and step [us]": 1e6 * integrate / done / steps,
        "MoorDyn / quasi-static, per catch in the batch": moordyn / (total / done),
    }
    emit(res, args.json, width=50)


if __name__ == "__main__":
    main()
