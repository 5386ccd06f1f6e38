"""The quasi-static cable engine against MoorDyn (issue 23, acceptance item 1, and the validity range of item 3).

Catches: a seeded list (``SEED``) of catches over both Table 4 designs (the CLI's ``--design initial``, the
preset's reference centre and CTLL, and ``--design optimal``, the exhaustive optimiser's), 16 each: the
interception space's centre, its 8 corners and 7 more of its 24 grid points (``interception_offsets_m``
about the design's centre), CTLL 0-1500 N, UAV mass 5-100 kg, closing speed 0.2-5 m/s and hook offsets
across the rope (within 90 % of the hook window, lateral +-rope_span/2, vertical +-hook_height/2), each
spread evenly over its range and shuffled by the seed (every range's two ends are in the list). A case the
statics refuse (no release pose, the UAV's load not held) is redrawn from the same generator. Each case runs
on MoorDyn (``capture.segments`` = 20) and on the quasi-static engine with the same parameters, through
``run_capture(engine=...)``; per case the figures and the quasi-static engine's error against MoorDyn:

* peak tension: the largest of tension_A_N and tension_B_N over the cables and the run (relative error);
* peak rope force: the largest of the caught UAV's rope tension (relative);
* excursion: the largest |P - P(0)| from the release pose (relative);
* settled pose: the offset of a damped sine fitted to P's motion along its principal direction after the
  catch (from the engagement + ``FIT_DELAY_S`` to the end), with the window's mean across that direction
  (absolute, mm): the pose the ring-down tends to, not the last sample (the rod is still ringing after
  10 s: its damping ratio is a few per cent);
* ring-down frequency and damping ratio: that fit's (relative).

The issue's tolerances (``TOLERANCES``): 3 %, 3 %, 5 %, 2 mm, 1 %, 25 %. Per case also the wall times and the
quasi-static run's :class:`~aircdpr.analyses.dynamics.fidelity.Fidelity` (frequency ratio, length rate, ok).

Probes (``--probes``): where the agreement breaks, for the thresholds of fidelity.py: moves of the rod at
increasing speed (the winch and rod rate limits raised so the length rate can grow) and impulses at CTLL 0
(slack-ish cables: low tension, low cable frequency), then the fastest moves and the largest impulse at a
high CTLL (the length rate without the low frequency), with the same figures (no rope; the ring-down after
the move's arrival or the impulse).

Run: python bench/compare_engines.py [--only K ...] [--duration S] [--probes] [--json FILE]
     python bench/compare_engines.py --merge A.json B.json ...   (the table of runs made in parts)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
import warnings

import numpy as np
from scipy.optimize import curve_fit

from _util import emit
from aircdpr.analyses import dynamics as dyn
from aircdpr.analyses.dynamics.fidelity import FREQUENCY_RATIO_MIN, LENGTH_RATE_MAX_MPS, FidelityWarning, fidelity_of

warnings.simplefilter("ignore", FidelityWarning)  # the table has each run's fidelity
from aircdpr.ground.params import interception_offsets_m, load_params
from aircdpr.kernels.load import uav_model

SEED = 23
PER_DESIGN = 16
CTLL_N = (0.0, 1500.0)
MASS_KG = (5.0, 100.0)
SPEED_MPS = (0.2, 5.0)
WINDOW_FRACTION = 0.9  # hook offsets within 90 % of the hook window (its edge is a miss)
FIT_DELAY_S = 1.0  # the ring-down fit starts this long after the engagement (the impact's peaks are over)
PROBE_MOVES = ((0.5, 500.0), (1.0, 500.0), (2.0, 500.0), (4.0, 500.0), (8.0, 500.0))  # path speed [m/s], CTLL [N]
PROBE_IMPULSES = ((30.0, 0.0), (100.0, 0.0), (200.0, 0.0))  # along body x at P [N s], CTLL [N]
# the same moves and impulse with taut cables: the length rate without the low cable frequency; then two
# more moves to find where the rate alone breaks the agreement
PROBE_TAUT = {"moves": ((4.0, 1500.0), (8.0, 1500.0)), "impulses": ((200.0, 1000.0),), "more": ((6.0, 1500.0), (8.0, 2500.0))}
TOLERANCES = {"peak_tension": 0.03, "rope_force": 0.03, "excursion": 0.05, "settled_mm": 2.0,
              "frequency": 0.01, "damping": 0.25}  # issue 23's acceptance
METRICS = ("peak_tension", "rope_force", "excursion", "settled_mm", "frequency", "damping")


def designs(params) -> dict:
    """The two Table 4 designs as the CLI selects them (app/cli/capture.py, --design): centre and CTLL."""
    from aircdpr.analyses.optimizers import optimize

    best = optimize(params, "exhaustive").result
    if not best.success:
        raise SystemExit(f"compare_engines: the optimal design: {best.reason}")
    return {"initial": (np.asarray(params.design.reference_center_m, float), float(params.design.reference_ctll_N)),
            "optimal": (np.asarray(best.best.center_m, float), float(best.best.ctll_N))}


def _spread(rng, lo: float, hi: float, n: int) -> np.ndarray:
    return lo + (hi - lo) * rng.permutation(np.linspace(0.0, 1.0, n))


def cases(params) -> list[dict]:
    """The seeded list of catches (see the module's docstring)."""
    rng = np.random.default_rng(SEED)
    offsets = interception_offsets_m(params.workspace)
    corner = np.all(np.isclose(np.abs(offsets), np.abs(offsets).max(axis=0)), axis=1)
    half = np.array([params.mission.rope_span_m / 2, params.mission.hook_height_m / 2]) * WINDOW_FRACTION
    out = []
    for design, (centre, ctll) in designs(params).items():
        n = PER_DESIGN
        others = rng.permutation(np.flatnonzero(~corner))[:n - 1 - corner.sum()]
        points = [centre] + [centre + offsets[i] for i in np.flatnonzero(corner)] + [centre + offsets[i] for i in others]
        columns = [_spread(rng, *CTLL_N, n - 1), _spread(rng, *MASS_KG, n - 1), _spread(rng, *SPEED_MPS, n - 1),
                   _spread(rng, -half[0], half[0], n - 1), _spread(rng, -half[1], half[1], n - 1)]
        for k, point in enumerate(points):
            if k == 0:  # the design itself: its CTLL and the preset's catch
                drawn = (ctll, params.uav.mass_kg, params.capture.closing_speed_mps, 0.0, 0.0)
            else:
                drawn = tuple(float(c[k - 1]) for c in columns)
            case = {"design": design, "point_m": [round(float(x), 6) for x in point], "ctll_N": float(drawn[0]),
                    "mass_kg": float(drawn[1]), "speed_mps": float(drawn[2]), "offset_m": (drawn[3], drawn[4]),
                    "redrawn": 0}
            while (why := _refused(params, case)) is not None:
                case |= {"ctll_N": float(rng.uniform(*CTLL_N)), "mass_kg": float(rng.uniform(*MASS_KG)),
                         "redrawn": case["redrawn"] + 1, "refused": why}
            out.append(case)
    return out


def _scenario(params, case) -> dyn.Catch:
    return dyn.Catch(uav=dataclasses.replace(uav_model(params), mass_kg=case["mass_kg"]),
                     closing_speed_mps=case["speed_mps"], hook_offset_m=case["offset_m"])


def _refused(params, case) -> str | None:
    try:
        dyn.prepare_capture(params, _scenario(params, case), point_m=case["point_m"], ctll_N=case["ctll_N"])
    except ValueError as exc:
        return str(exc)
    return None


def _damped(t, A, sigma, f, phase, c0):
    return A * np.exp(-sigma * t) * np.cos(2 * np.pi * f * t + phase) + c0


def ring_down(r, after_s: float) -> dict:
    """The damped sine of P's motion along its principal direction after ``after_s``: frequency [Hz] (damped),
    damping ratio, and the settled pose (3,) [m] (the fit's offset along the direction, the mean across)."""
    sel = r.time_s >= after_s
    t, P = r.time_s[sel] - after_s, r.P_m[sel]
    mean = P.mean(axis=0)
    e = np.linalg.svd(P - mean, full_matrices=False)[2][0]
    x = (P - mean) @ e
    dt = float(np.median(np.diff(t)))
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size), 8 * x.size))
    f0 = np.argmax(spec[1:]) / (8 * x.size * dt) + 1 / (8 * x.size * dt)
    try:
        p, _ = curve_fit(_damped, t, x, p0=[np.abs(x).max(), 0.5, f0, 0.0, 0.0], maxfev=20000)
    except RuntimeError as exc:
        return {"frequency_Hz": float("nan"), "damping": float("nan"), "settled_m": mean, "fit": str(exc)}
    A, sigma, f, _, c0 = p
    w = 2 * np.pi * abs(f)
    return {"frequency_Hz": float(abs(f)), "damping": float(sigma / np.hypot(sigma, w)), "settled_m": mean + c0 * e,
            "fit": "", "residual_m": float(np.std(x - _damped(t, *p))), "amplitude_m": float(abs(A))}


def figures(r, after_s: float) -> dict:
    """One run's figures (the module's docstring)."""
    ring = ring_down(r, after_s)
    rope = r.catch.rope_force_N.max() if r.catch is not None else float("nan")
    return {"peak_tension_N": float(max(r.tension_A_N.max(), r.tension_B_N.max())), "rope_force_N": float(rope),
            "excursion_m": float(np.linalg.norm(r.P_m - r.P_m[0], axis=1).max()), **ring}


def errors(md: dict, qs: dict) -> dict:
    rel = lambda k: float((qs[k] - md[k]) / md[k])  # noqa: E731
    return {"peak_tension": rel("peak_tension_N"), "rope_force": rel("rope_force_N"), "excursion": rel("excursion_m"),
            "settled_mm": float(1e3 * np.linalg.norm(qs["settled_m"] - md["settled_m"])),
            "frequency": rel("frequency_Hz"), "damping": rel("damping")}


def _passes(err: dict) -> dict:
    return {k: bool(abs(err[k]) <= TOLERANCES[k]) if np.isfinite(err[k]) else None for k in METRICS}


def compare(params, scenario, point, ctll, duration_s: float, after_s) -> dict:
    """Both engines on one run: figures, errors, passes, wall times and the quasi-static run's fidelity."""
    runs, walls = {}, {}
    # by name: the engine's fastest path (a point-UAV catch on the quasi-static engine: its compiled batch of one,
    # the generic loop's run to rounding, tests/test_batch.py); the probes' moves and impulses: the generic loop
    for name, engine in (("moordyn", "moordyn"), ("qs", "quasi-static")):
        t0 = time.perf_counter()
        runs[name] = dyn.run_capture(params, scenario, point_m=point, ctll_N=ctll, duration_s=duration_s, engine=engine)
        walls[name] = time.perf_counter() - t0
    bad = [f"{k}: {r.reason}" for k, r in runs.items() if not r.success]
    if bad:
        return {"success": False, "reason": "; ".join(bad), "wall_s": walls}
    start = after_s(runs["moordyn"]) if callable(after_s) else after_s
    fig = {k: figures(r, start) for k, r in runs.items()}
    err = errors(fig["moordyn"], fig["qs"])
    ok = _passes(err)
    fid = fidelity_of(runs["qs"], dyn.capture_model(params))
    deviation = float(np.linalg.norm(runs["qs"].P_m - runs["moordyn"].P_m, axis=1).max())
    plain = lambda d: {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}  # noqa: E731
    return {"success": True, "figures": {k: plain(v) for k, v in fig.items()}, "errors": err, "passes": ok,
            "pass": all(v is not False for v in ok.values()), "wall_s": walls, "max_P_deviation_m": deviation,
            "fidelity": {"ok": fid.ok, "reason": fid.reason, "frequency_ratio": fid.frequency_ratio,
                         "length_rate_mps": fid.length_rate_mps, "rod_frequency_Hz": fid.rod_frequency_Hz}}


def run_case(params, case: dict, duration_s: float) -> dict:
    def after(r):
        t = r.catch.engage_time_s
        return (params.capture.catch_time_s if t is None else t) + FIT_DELAY_S
    return case | compare(params, _scenario(params, case), case["point_m"], case["ctll_N"], duration_s, after)


def probes(params) -> list[tuple[str, object, dict]]:
    """(label, params, the run's arguments) of the probe runs: moves across the interception space's diagonal
    at rising speed (the winch and rod rate limits raised, ramps of 0.2 s), 3 s of ring-down after the
    arrival; impulses at CTLL 0, 3.8 s after them; then the fast moves and the largest impulse with taut cables."""
    fast = params.replace(**{"capture.winch_speed_max_mps": 20.0, "capture.winch_accel_max_mps2": 50.0,
                             "capture.rod_speed_max_mps": 20.0, "capture.move_ramp_s": 0.2})
    centre = np.asarray(params.design.reference_center_m, float)
    frm, to = centre + [0.0, -0.4, -0.4], centre + [0.0, 0.4, 0.4]
    out = []
    for moves, impulses in ((PROBE_MOVES, PROBE_IMPULSES), (PROBE_TAUT["moves"], PROBE_TAUT["impulses"]),
                            (PROBE_TAUT["more"], ())):
        for speed, ctll in moves:
            arrival = float(np.linalg.norm(to - frm)) / speed + 0.2
            out.append((f"move {speed:g} m/s", fast, {"scenario": dyn.Move(to_m=tuple(to), speed_mps=speed),
                                                      "point": frm, "ctll": ctll, "after_s": arrival + 0.5,
                                                      "duration": arrival + 3.5}))
        for J, ctll in impulses:
            out.append((f"impulse {J:g} N s", params, {"scenario": dyn.Impulse(impulse_Ns=(J, 0.0, 0.0), time_s=0.2),
                                                        "point": centre, "ctll": ctll, "after_s": 0.7, "duration": 4.5}))
    return out


def run_probes(params, only) -> list[dict]:
    rows = []
    for k, (label, p, a) in enumerate(probes(params)):
        if only and k not in only:
            continue
        row = {"number": k, "probe": label, "point_m": a["point"].tolist(), "ctll_N": a["ctll"]}
        try:
            row |= compare(p, a["scenario"], a["point"], a["ctll"], a["duration"], a["after_s"])
        except ValueError as exc:
            row |= {"success": False, "reason": f"refused: {exc}"}
        rows.append(row)
        print(json.dumps(_brief(row)), flush=True)
    return rows


def _brief(row: dict) -> dict:
    keep = ("design", "probe", "ctll_N", "success", "reason", "errors", "pass", "fidelity", "wall_s")
    return {k: row[k] for k in keep if k in row}


def _inside(f: dict) -> bool:
    """The fidelity's verdict at the thresholds of fidelity.py as they are now (a stored run re-judged)."""
    return f["frequency_ratio"] >= FREQUENCY_RATIO_MIN and f["length_rate_mps"] <= LENGTH_RATE_MAX_MPS


def _pct(v) -> str:
    return "   -  " if v is None or not np.isfinite(v) else f"{100 * v:+6.2f}"


def table(rows: list[dict], key: str) -> str:
    head = (f"{'#':>2} {'design/probe':<24} {'point':<17} {'CTLL':>5} {'kg':>5} {'m/s':>4} {'offset':<12} "
            f"{'Tpk%':>6} {'rope%':>6} {'exc%':>6} {'set mm':>6} {'f%':>6} {'zeta%':>6} {'ok':<4} "
            f"{'ratio':>5} {'rate':>5} {'fid':<3} {'MD s':>5} {'QS s':>5} {'dP mm':>6}")
    lines = [head]
    for k, r in enumerate(rows):
        i, label = r.get("number", k), r.get(key, "")
        pt = ",".join(f"{x:.1f}" for x in r["point_m"])
        mass = f"{r['mass_kg']:5.1f}" if "mass_kg" in r else "    -"
        speed = f"{r['speed_mps']:4.2f}" if "speed_mps" in r else "   -"
        off = f"{r['offset_m'][0]:+.2f},{r['offset_m'][1]:+.2f}" if "offset_m" in r else "-"
        if not r.get("success"):
            lines.append(f"{i:>2} {label:<24} {pt:<17} {r['ctll_N']:5.0f} {mass} {speed} {off:<12} {r.get('reason', '')}")
            continue
        e, f = r["errors"], r["fidelity"]
        inside = _inside(f)
        flags = "".join("." if r["passes"][m] else ("x" if r["passes"][m] is False else "?") for m in METRICS)
        lines.append(f"{i:>2} {label:<24} {pt:<17} {r['ctll_N']:5.0f} {mass} {speed} {off:<12} "
                     f"{_pct(e['peak_tension'])} {_pct(e['rope_force'])} {_pct(e['excursion'])} {e['settled_mm']:6.2f} "
                     f"{_pct(e['frequency'])} {_pct(e['damping'])} {'pass' if r['pass'] else 'FAIL':<4} "
                     f"{f['frequency_ratio']:5.2f} {f['length_rate_mps']:5.2f} {'ok' if inside else 'no':<3} "
                     f"{r['wall_s']['moordyn']:5.1f} {r['wall_s']['qs']:5.1f} {1e3 * r['max_P_deviation_m']:6.2f}  {flags}")
    return "\n".join(lines)


def totals(rows: list[dict]) -> dict:
    done = [r for r in rows if r.get("success")]
    res = {"cases": len(rows), "ran on both engines": len(done), "passed all six": sum(r["pass"] for r in done)}
    for m in METRICS:
        vals = [abs(r["errors"][m]) for r in done if np.isfinite(r["errors"][m])]
        res[f"{m}: passed"] = sum(bool(r["passes"][m]) for r in done)
        res[f"{m}: largest |error|"] = max(vals) if vals else float("nan")
    failing, passing = [r for r in done if not r["pass"]], [r for r in done if r["pass"]]
    # the thresholds' measure (fidelity.py): every run above the failing runs' largest ratio agreed; the
    # fastest reeling that agreed
    res["failing runs: largest frequency ratio"] = max((r["fidelity"]["frequency_ratio"] for r in failing), default=None)
    res["agreeing runs: largest length rate [m/s]"] = max((r["fidelity"]["length_rate_mps"] for r in passing),
                                                          default=None)
    flagged = [r for r in done if not _inside(r["fidelity"])]
    res["flagged by fidelity (of failing)"] = sum(not r["pass"] for r in flagged)
    res["flagged by fidelity (of passing)"] = sum(r["pass"] for r in flagged)
    for k in ("moordyn", "qs"):
        res[f"{k} wall per run (mean) [s]"] = float(np.mean([r["wall_s"][k] for r in rows])) if rows else float("nan")
    return res


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", nargs="*", type=int, help="only these case numbers (0 ...); with --probes, probe numbers")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per catch (the probes: their own)")
    ap.add_argument("--probes", action="store_true", help="run the probes (moves, impulses at CTLL 0) instead")
    ap.add_argument("--list", action="store_true", help="print the cases and stop")
    ap.add_argument("--merge", nargs="*", help="print the table of these JSON files (runs made in parts)")
    ap.add_argument("--json", help="also write the rows to this JSON file")
    args = ap.parse_args()
    if args.merge:
        parts = [json.load(open(f)) for f in args.merge]
        rows = sorted((r for p in parts for r in p["rows"]), key=lambda r: r.get("number", 0))
        key = "probe" if rows and "probe" in rows[0] else "design"
        print(table(rows, key))
        emit(totals(rows), args.json, extra={"seed": SEED, "tolerances": TOLERANCES, "rows": rows})
        return
    params = load_params("paper")
    if args.probes:
        rows = run_probes(params, set(args.only or ()))
        print(table(rows, "probe"))
        emit(totals(rows), args.json, extra={"tolerances": TOLERANCES, "rows": rows})
        return
    every = cases(params)
    if args.list:
        for i, c in enumerate(every):
            print(i, json.dumps(c))
        return
    rows = []
    for i, case in enumerate(every):
        if args.only and i not in args.only:
            continue
        row = {"number": i} | run_case(params, case, args.duration)
        rows.append(row)
        print(json.dumps(_brief(row)), flush=True)
        if args.json:  # the rows so far (a long run read while it goes)
            with open(args.json + ".part", "w") as f:
                json.dump({"rows": rows}, f, default=float)
    print(table(rows, "design"))
    emit(totals(rows), args.json, extra={"seed": SEED, "tolerances": TOLERANCES, "duration_s": args.duration,
                                         "rows": rows})


if __name__ == "__main__":
    main()
