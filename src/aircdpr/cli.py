"""Command-line interface: a thin layer over the library (``aircdpr --help``).

Every command takes ``--preset NAME`` / ``--config FILE`` / ``--set section.key=value``; bad input
exits with status 2 and one line on stderr, never a traceback.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer

from .params import ParameterError, Params, load_params

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="aircdpr: UAV aerial recovery with a cable-driven parallel robot.")
reproduce_app = typer.Typer(no_args_is_help=True, help="Reproduce the paper's results.")
cable_app = typer.Typer(no_args_is_help=True, help="One cable: profile and inverse problem.")
app.add_typer(reproduce_app, name="reproduce")
app.add_typer(cable_app, name="cable")


class UserError(Exception):
    """Bad input: reported as one line, exit status 2."""


PresetOpt = Annotated[Optional[str], typer.Option("--preset", help="Built-in parameter set (paper, paper-cable-test).")]
ConfigOpt = Annotated[Optional[Path], typer.Option("--config", help="TOML file merged over the preset.")]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", help="Override, e.g. --set robot.pb_m=0.9 (repeatable).")]


def _params(preset: str | None, config: Path | None, overrides: list[str] | None,
            default: str = "paper") -> Params:
    return load_params(preset or (None if config else default) or default, config, overrides or None)


def parse_vector(text: str, name: str) -> np.ndarray:
    """'X,Y,Z' -> array of 3 finite floats, or a UserError naming the option."""
    try:
        vals = [float(x) for x in text.split(",")]
    except ValueError:
        raise UserError(f"{name}: expected three numbers X,Y,Z, got '{text}'") from None
    if len(vals) != 3 or not np.all(np.isfinite(vals)):
        raise UserError(f"{name}: expected three finite numbers X,Y,Z, got '{text}'")
    return np.array(vals)


def _positive(value: float, name: str) -> float:
    if not np.isfinite(value) or value <= 0:
        raise UserError(f"{name}: must be a finite number > 0, got {value}")
    return value


def _nonnegative(value: float, name: str) -> float:
    if not np.isfinite(value) or value < 0:
        raise UserError(f"{name}: must be a finite number >= 0, got {value}")
    return value


def _emit(obj) -> None:
    from .report import _jsonable
    typer.echo(json.dumps(obj, indent=2, default=_jsonable))


@reproduce_app.command("cable")
def reproduce_cable_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder.")] = Path("results/cable"),
    preset: PresetOpt = None, config: ConfigOpt = None, set_: SetOpt = None,
) -> None:
    """Tables 1 and 2 (closed-form and exact models), Figures 10 and 11, and the model comparison."""
    from .report import reproduce_cable, staged_output
    params = _params(preset, config, set_, default="paper-cable-test").require("cable_test")
    with staged_output(out) as stage:
        files = reproduce_cable(params, stage)
    for key, path in files.items():
        typer.echo(f"{key:>24s}: {out / path.name}")


@cable_app.command("profile")
def cable_profile_cmd(
    L0: Annotated[float, typer.Option("--L0", help="Unstretched length L0 [m].")] = 20.0,
    tB: Annotated[str, typer.Option("--tB", help="End force t_B FX,FY,FZ [N].")] = "288.675,288.675,288.675",
    wind: Annotated[Optional[str], typer.Option("--wind", help="Airflow V_w VX,VY,VZ [m/s] (default: the preset's).")] = None,
    points: Annotated[int, typer.Option("--points", help="Number of points along the cable.")] = 11,
    model: Annotated[str, typer.Option("--model", help="closed (Eq. 10) or exact (Eqs. 5-6).")] = "closed",
    preset: PresetOpt = None, config: ConfigOpt = None, set_: SetOpt = None,
) -> None:
    """Print one cable's profile as JSON (positions relative to the anchor A)."""
    from .cable import _SCALE_MAX, EQ7_LIMIT, cable_env, cable_profile, distributed_load, eq7_indicator, max_tension
    params = _params(preset, config, set_)
    _positive(L0, "--L0")
    if L0 > _SCALE_MAX:
        raise UserError(f"--L0: must be <= {_SCALE_MAX:.0e} m, got {L0:g}")
    if points < 2:
        raise UserError(f"--points: need at least 2, got {points}")
    if model not in ("closed", "exact"):
        raise UserError(f"--model: expected closed or exact, got '{model}'")
    t = parse_vector(tB, "--tB")
    if not np.any(t):
        raise UserError("--tB: the end force must not be zero")
    if np.abs(t).max() > _SCALE_MAX:
        raise UserError(f"--tB: components must be <= {_SCALE_MAX:.0e} N, got '{tB}'")
    env = cable_env(params, None if wind is None else parse_vector(wind, "--wind"))
    strength = params.cable.breaking_strength_N
    with np.errstate(all="ignore"):  # the estimate may overflow to inf: then it is refused
        t_max = float(max_tension(t, t + distributed_load(t, env) * L0))

    def too_strong(tension: float) -> UserError:
        return UserError(f"--tB/--L0/--wind: the tension along the cable reaches {tension:.4g} N, above "
                         f"cable.breaking_strength_N = {strength:.4g} N: the cable would break")
    if not t_max <= strength:
        raise too_strong(t_max)
    prof = cable_profile(t, L0, points, env, model=model)
    if prof.over_strength:  # the exact model's tension differs slightly from the estimate
        raise too_strong(float(prof.max_tension_N))
    eta = float(eq7_indicator(t, np.asarray(L0), env))
    warning = None
    if prof.slack or not np.isfinite(eta):
        warning = ("the tension vanishes along the cable (slack): a cable cannot push, so this profile is "
                   "not an equilibrium there, and Eq. 7 has no tangent")
        typer.echo(f"aircdpr: warning: {warning}", err=True)
    elif model == "closed" and eta > EQ7_LIMIT:
        warning = (f"closed form outside the range of Eq. 7 (aerodynamic load taken on the t_B direction): "
                   f"eta = |k_w(t_A) - k_w(t_B)| L0 / |T|min = {eta:.3g} > {EQ7_LIMIT:g}; expect a difference "
                   f"from --model exact of order min(eta/8, 1) L0 = {min(eta / 8, 1.0) * L0:.3g} m")
        typer.echo(f"aircdpr: warning: {warning}", err=True)
    _emit({"model": model, "l_m": prof.l_m, "xyz_m": prof.xyz_m,
           "tension_N": prof.tension_magnitude_N, "t_A_N": float(np.linalg.norm(prof.t_A_N)),
           "max_tension_N": float(prof.max_tension_N), "breaking_strength_N": strength,
           "slack": bool(prof.slack), "eq7_indicator": eta if np.isfinite(eta) else None,
           "eq7_valid": bool(eta <= EQ7_LIMIT), "eq7_warning": warning})


@cable_app.command("solve")
def cable_solve_cmd(
    anchor: Annotated[str, typer.Option("--anchor", help="Anchor A X,Y,Z [m].")] = "0,0,0",
    end: Annotated[str, typer.Option("--end", help="End point B X,Y,Z [m].")] = ...,
    L0: Annotated[float, typer.Option("--L0", help="Unstretched length L0 [m].")] = ...,
    wind: Annotated[Optional[str], typer.Option("--wind", help="Airflow V_w VX,VY,VZ [m/s] (default: the preset's).")] = None,
    model: Annotated[str, typer.Option("--model", help="closed (Eq. 10) or exact (Eqs. 5-6).")] = "closed",
    preset: PresetOpt = None, config: ConfigOpt = None, set_: SetOpt = None,
) -> None:
    """Inverse cable problem: the end force t_B that holds B, printed as JSON."""
    from .cable import cable_env, solve_cable
    if model not in ("closed", "exact"):
        raise UserError(f"--model: expected closed or exact, got '{model}'")
    params = _params(preset, config, set_)
    _positive(L0, "--L0")
    a, b = parse_vector(anchor, "--anchor"), parse_vector(end, "--end")
    if np.allclose(a, b):
        raise UserError("--end: coincides with --anchor")
    env = cable_env(params, None if wind is None else parse_vector(wind, "--wind"))
    if max(np.abs(a).max(), np.abs(b).max(), L0) > 1e100:
        raise UserError("--anchor/--end/--L0: coordinates and lengths must be <= 1e+100 m")
    sol = solve_cable(a, b, L0, env, model=model)
    _emit({"t_B_N": sol.t_B_N, "t_A_N": float(sol.t_A_N), "converged": bool(sol.converged),
           "iterations": int(sol.iterations), "residual_m": float(sol.residual_m), "reason": str(sol.reason)})
    if not sol.converged:
        raise typer.Exit(1)


@app.command("map")
def map_cmd(
    ctll: Annotated[Optional[list[float]], typer.Option("--ctll", help="CTLL level [N] (repeatable; default 0, 500, 1000, 1500).")] = None,
    compensated: Annotated[bool, typer.Option("--compensated", help="Inverse step includes the rod loads M_w + M_mg.")] = False,
    point: Annotated[Optional[str], typer.Option("--point", help="One point X,Y,Z [m]: print its full result as JSON.")] = None,
    out: Annotated[Path, typer.Option("--out", help="Output folder.")] = Path("results/map"),
    preset: PresetOpt = None, config: ConfigOpt = None, set_: SetOpt = None,
) -> None:
    """Error and drive-power maps over the workspace (Figures 12-15), or one point as JSON."""
    from .workspace import evaluate_points, in_workspace, workspace_grid, workspace_map
    params = _params(preset, config, set_).require("robot", "rod_fit", "workspace", "analysis")
    levels = list(ctll) if ctll else [0.0, 500.0, 1000.0, 1500.0]
    for c in levels:
        _nonnegative(c, "--ctll")
    if point is not None:
        P = parse_vector(point, "--point")
        if not in_workspace(P, params):
            raise UserError(f"--point: {point} is outside the workspace (Section 3.3 constraints)")
        rows = []
        for c in levels:
            r = evaluate_points(P[None], c, params, compensated=compensated)
            rows.append({"point_m": P, "ctll_N": c, "compensated": compensated, "converged": bool(r.valid[0]),
                         "reason": str(r.reason[0]), "error_m": float(r.error_m[0]), "power_W": float(r.power_W[0]),
                         "P_true_m": r.forward.P_m[0], "tau_N": r.inverse.tau_N[0], "L0_m": r.inverse.L0_m[0],
                         "t_B_N": r.forward.t_B_N[0], "t_A_N": r.forward.t_A_N[0],
                         "iterations": int(r.forward.iterations[0]), "residual_m": float(r.forward.residual_m[0]),
                         "residual_Nm": float(r.forward.residual_Nm[0]),
                         "power_kinematics": params.analysis.power_kinematics})
        _emit(rows[0] if len(rows) == 1 else rows)
        return
    from .report import staged_output, write_maps
    grid = workspace_grid(params)
    with staged_output(out) as stage:
        with _progress(len(levels), "maps") as bar:
            results = workspace_map(params, levels, compensated=compensated, grid=grid, progress=bar.update)
        files = write_maps(params, results, stage)
    bad = sum(int((~r.valid).sum()) for r in results)
    typer.echo(f"{grid.shape[0]} points x {len(levels)} CTLL levels, {bad} failed points")
    for key, path in files.items():
        typer.echo(f"{key:>10s}: {out / path.name}")


@app.command("optimize")
def optimize_cmd(
    method: Annotated[str, typer.Option("--method", help="exhaustive | ga | nsga2.")] = "exhaustive",
    seed: Annotated[int, typer.Option("--seed", help="Random seed (ga, nsga2).")] = 0,
    ctll_step: Annotated[Optional[float], typer.Option("--ctll-step", help="CTLL level spacing [N] (default: the preset's levels).")] = None,
    generations: Annotated[Optional[int], typer.Option("--generations", help="Generations (ga: 30, nsga2: 100).")] = None,
    sensitivity: Annotated[bool, typer.Option("--sensitivity/--no-sensitivity", help="Optimum under |PB| and weights +-10 %.")] = True,
    cache_dir: Annotated[Optional[Path], typer.Option("--cache-dir", help="Design-database cache (default $AIRCDPR_CACHE_DIR or ~/.cache/aircdpr).")] = None,
    no_cache: Annotated[bool, typer.Option("--no-cache", help="Recompute the design database.")] = False,
    out: Annotated[Path, typer.Option("--out", help="Output folder.")] = Path("results/optimize"),
    preset: PresetOpt = None, config: ConfigOpt = None, set_: SetOpt = None,
) -> None:
    """Design optimisation of Section 5: Table 4, Figure 16, the exact optimum, a Pareto front."""
    from . import design
    from .report import staged_output, write_optimum
    params = _params(preset, config, set_).require("robot", "rod_fit", "workspace", "analysis", "design")
    if method not in ("exhaustive", "ga", "nsga2"):
        raise UserError(f"--method: expected exhaustive, ga or nsga2, got '{method}'")
    levels = ctll_levels_from_step(params, ctll_step)
    if generations is not None and generations < 1:
        raise UserError(f"--generations: must be >= 1, got {generations}")
    kw = {} if generations is None or method == "exhaustive" else {"generations": generations}
    with _progress(len(levels), "design database") as bar:
        db = design.design_database(params, levels, cache_dir=cache_dir, use_cache=not no_cache, progress=bar.update)
    obj = design.objective(params)
    ex = design.exhaustive(db, obj)
    res = ex if method == "exhaustive" else getattr(design, "genetic" if method == "ga" else "nsga2")(db, obj, seed=seed, **kw)
    rows = None
    if sensitivity:
        with _progress(9, "sensitivity") as bar:
            rows = design.sensitivity(params, levels, cache_dir=cache_dir, use_cache=not no_cache, progress=bar.update,
                                      database=db)
    with staged_output(out) as stage:
        files = write_optimum(res, db, obj, stage, rows, ex)
    typer.echo(f"{method}: CTLL {res.ctll_N:g} N, centre {tuple(np.round(res.center_m, 3).tolist())}, OBJ {res.objective:.4f}, "
               f"E {res.E_m:.4f} m, P {res.P_W:.1f} W, S {res.S_m:g} m")
    for key, path in files.items():
        typer.echo(f"{key:>10s}: {out / path.name}")


def ctll_levels_from_step(params: Params, step: float | None) -> list[float]:
    """0, step, 2 step, ... up to the preset's highest level, or the preset's levels."""
    levels = list(params.analysis.ctll_levels_N)
    if step is None:
        return levels
    if not np.isfinite(step) or step <= 0:
        raise UserError(f"--ctll-step: must be a finite number > 0, got {step}")
    top = max(levels)
    new = list(np.round(np.arange(0.0, top + 1e-9, step), 9))
    ref = params.design.reference_ctll_N if params.design else None
    if ref is not None and not np.isclose(new, ref).any():
        new = sorted(new + [ref])  # the reference design must be in the database
    return [float(x) for x in new]


class _LineProgress:
    """Plain progress lines for logs (stderr is not a terminal)."""

    def __init__(self, total: int, desc: str):
        self.total, self.desc, self.n, self.t0, self.last = total, desc, 0, time.perf_counter(), -1.0

    def update(self, n: int = 1) -> None:
        self.n += n
        now = time.perf_counter() - self.t0
        if self.n >= self.total or now - self.last >= 2.0:
            self.last = now
            print(f"[{self.desc}] {self.n}/{self.total} ({now:.1f} s)", file=sys.stderr, flush=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def _progress(total: int, desc: str):
    """A tqdm bar on a terminal, plain lines in a log."""
    if sys.stderr.isatty():
        from tqdm import tqdm
        return tqdm(total=total, desc=desc, file=sys.stderr, mininterval=0.2)
    return _LineProgress(total, desc)


@app.command("report")
def report_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder.")] = Path("results"),
    ctll_step: Annotated[Optional[float], typer.Option("--ctll-step", help="CTLL level spacing [N] (default: the preset's levels).")] = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the GA and NSGA-II.")] = 0,
    sensitivity: Annotated[bool, typer.Option("--sensitivity/--no-sensitivity", help="Optimum under |PB| and weights +-10 %.")] = True,
    cache_dir: Annotated[Optional[Path], typer.Option("--cache-dir", help="Design-database cache.")] = None,
    no_cache: Annotated[bool, typer.Option("--no-cache", help="Recompute the design database.")] = False,
    preset: PresetOpt = None, config: ConfigOpt = None, set_: SetOpt = None,
) -> None:
    """The whole paper into one report: DIR/report.html plus every CSV, PNG and NetCDF file."""
    from .paper_report import ReportSteps, run_report
    from .report import staged_output
    params = _params(preset, config, set_).require("robot", "rod_fit", "workspace", "analysis", "design")
    levels = ctll_levels_from_step(params, ctll_step)
    source = f"config {config}" if config else f"preset '{preset or 'paper'}'"
    if set_:
        source += " with --set " + " ".join(set_)
    steps = ReportSteps(ctll_levels_N=levels, ga_seed=seed, nsga2_seed=seed, sensitivity=sensitivity,
                        cache_dir=cache_dir, use_cache=not no_cache)
    bars: dict = {}

    def progress(name, done, total):
        if name not in bars:
            bars[name] = _progress(total, name)
            bars[name].__enter__()
        bar = bars[name]
        bar.update(done - bar.n)
        if done >= total:
            bar.__exit__(None, None, None)

    with staged_output(out) as stage:
        run_report(params, stage, steps, progress=progress, source=source)
    typer.echo(f"report: {out / 'report.html'} ({steps.timings['total']:.1f} s)")


@app.command("init")
def init_cmd(
    file: Annotated[Path, typer.Argument(help="TOML file to write.")],
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing file.")] = False,
) -> None:
    """Write a commented config holding every parameter, with its unit and the paper's value."""
    from importlib import resources
    if file.exists() and not force:
        raise UserError(f"{file}: exists (use --force to overwrite)")
    text = (resources.files("aircdpr") / "presets" / "paper.toml").read_text()
    header = ("# aircdpr design configuration, written by `aircdpr init`.\n"
              "# Every parameter of the paper's design with its unit (in the key) and the paper's value\n"
              "# (Table 3 and the readings of docs/theory.md). Edit any value, then:\n"
              f"#   aircdpr report --config {file.name} --out results\n"
              "# Unknown keys and invalid values are refused with the key named, before any work.\n\n")
    text = text.replace('name = "paper"', 'name = "my-design"            # a label for reports')
    file.parent.mkdir(parents=True, exist_ok=True)
    file.write_text(header + text)
    typer.echo(f"wrote {file}")


@app.command("mission")
def mission_cmd(
    runs: Annotated[int, typer.Option("--runs", help="Monte Carlo runs.")] = 1000,
    seed: Annotated[int, typer.Option("--seed", help="Master seed (per-run seeds from SeedSequence.spawn).")] = 0,
    design_opt: Annotated[str, typer.Option("--design", help="initial | optimal | X,Y,Z (interception-space centre).")] = "optimal",
    ctll: Annotated[Optional[float], typer.Option("--ctll", help="CTLL [N] (default: the design's).")] = None,
    gust_rms: Annotated[Optional[float], typer.Option("--gust-rms", help="Turbulence RMS on the UAV's relative position [m].")] = None,
    gust_study: Annotated[bool, typer.Option("--gust-study", help="Also run the success-vs-gust study (initial, optimal and the flown design at 6 gust levels; figure_mission_success.png).")] = False,
    sweep_runs: Annotated[int, typer.Option("--sweep-runs", help="Runs per design and gust level of the --gust-study.")] = 300,
    out: Annotated[Path, typer.Option("--out", help="Output folder.")] = Path("results/mission"),
    preset: PresetOpt = None, config: ConfigOpt = None, set_: SetOpt = None,
) -> None:
    """Monte Carlo of the recovery mission: tracking, interception and capture (Section 2)."""
    import pandas as pd
    from . import design as design_mod
    from . import mission as ms
    from .report import (_write_csv, figure_mission_run, figure_mission_success, staged_output,
                         write_json)
    params = _params(preset, config, set_).require("robot", "rod_fit", "workspace", "analysis", "design", "mission")
    if runs < 1:
        raise UserError(f"--runs: need at least 1, got {runs}")
    if sweep_runs < 1:
        raise UserError(f"--sweep-runs: need at least 1, got {sweep_runs}")
    if ctll is not None:
        _nonnegative(ctll, "--ctll")
    if gust_rms is not None:
        _nonnegative(gust_rms, "--gust-rms")
    over = {} if gust_rms is None else {"gust_rms_m": gust_rms}
    scenario = ms.scenario_from_params(params, **over)
    optimum = None

    def get_optimum():
        nonlocal optimum
        if optimum is None:
            res, _, _ = design_mod.optimize(params, "exhaustive")
            optimum = (tuple(res.center_m), res.ctll_N)
        return optimum

    if design_opt in ("initial", "optimal"):
        d = ms.design_from_params(params, design_opt, ctll, optimum=get_optimum() if design_opt == "optimal" else None)
    else:
        c = parse_vector(design_opt, "--design")
        from .workspace import interception_space
        try:
            interception_space(c, params)
        except ValueError:
            raise UserError(f"--design: the interception space at {design_opt} leaves the workspace") from None
        d = ms.design_from_params(params, c, ctll)
    with _progress(runs, "missions") as bar:
        res = ms.monte_carlo(d, scenario, runs, seed, progress=bar.update)
    one = ms.simulate_runs(d, scenario, res.seeds[:1], record=True)
    counts = res.counts()
    k = counts["captured"]
    summary = {"runs": runs, "seed": seed, "success_rate": res.success_rate, "ci95": list(ms.wilson_interval(k, runs)),
               "outcomes": counts,
               "design": {"label": d.label, "center_m": d.center_m.tolist(), "ctll_N": d.ctll_N,
                          "interception_size_m": d.size_m.tolist(), "max_static_error_m": d.max_static_error_m},
               "scenario": scenario.p.model_dump(mode="json"),
               "seeding": "per-run seeds = SeedSequence(seed).spawn(runs)[i].generate_state(1, uint64)[0]; "
                          "each run draws from numpy.random.default_rng(its seed)"}
    if gust_study:
        # the Table 4 designs and the flown one (not built twice), on common random numbers
        designs = {label: d if d.label == label else
                   ms.design_from_params(params, label, ctll, optimum=get_optimum() if label == "optimal" else None)
                   for label in ("initial", "optimal")}
        designs.setdefault(d.label, d)
        gusts = sorted(set(ms.DEFAULT_GUSTS_M) | ({gust_rms} if gust_rms is not None else set()))
        with _progress(len(gusts) * len(designs), "success vs gust") as bar:
            summary["success_vs_gust"] = ms.success_vs_gust(designs, scenario, sweep_runs, seed, gusts,
                                                            progress=bar.update)
    with staged_output(out) as stage:
        write_json(stage / "mission.json", summary)
        _write_csv(pd.DataFrame({"run": np.arange(runs), "seed": res.seeds.astype(np.uint64), "outcome": res.outcome,
                                 "miss_lateral_m": res.miss_lateral_m, "miss_vertical_m": res.miss_vertical_m,
                                 "capture_time_s": res.capture_time_s, "detections": res.detections}),
                   stage / "mission_runs.csv", float_format="%.9g")
        figure_mission_run(one, d, stage / "figure_mission_run.png")
        if gust_study:
            figure_mission_success(summary["success_vs_gust"], stage / "figure_mission_success.png")
    lo, hi = summary["ci95"]
    typer.echo(f"{d.label} design at {tuple(d.center_m.tolist())}, CTLL {d.ctll_N:g} N: success {res.success_rate:.3f} "
               f"(95 % CI {lo:.3f}-{hi:.3f}) over {runs} runs; {counts}")
    for f in ("mission.json", "mission_runs.csv", "figure_mission_run.png") + (
            ("figure_mission_success.png",) if gust_study else ()):
        typer.echo(f"  {out / f}")


@app.command("sweep")
def sweep_cmd(
    file: Annotated[Optional[Path], typer.Argument(help="Sweep file (TOML); see --example.")] = None,
    out: Annotated[Path, typer.Option("--out", help="Output folder (cases/ holds one file per finished case).")] = Path("results/sweep"),
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="tcp://HOST:PORT of a running Dask scheduler (or $DASK_SCHEDULER_ADDRESS).")] = None,
    workers: Annotated[int, typer.Option("--workers", help="Local worker processes when no scheduler is given.")] = 2,
    example: Annotated[bool, typer.Option("--example", help="Print a commented example sweep file and exit.")] = False,
) -> None:
    """Design sweeps on Dask: one case (a full design evaluation) per task, resumable."""
    from . import sweep as sw
    from .report import write_sweep
    if example:
        typer.echo(sw.EXAMPLE, nl=False)
        return
    if file is None:
        raise UserError("FILE: a sweep file is required (aircdpr sweep --example prints one)")
    if workers < 1:
        raise UserError(f"--workers: need at least 1, got {workers}")
    spec = sw.load_sweep(file)
    typer.echo(f"{len(spec.cases)} cases over {', '.join(f'{k} ({len(v)})' for k, v in spec.axes.items())}")
    t0 = time.perf_counter()

    def progress(s):
        eta = s["eta_s"]
        print(f"[sweep] {s['done']}/{s['total']} cases, {s['failed']} failed, "
              f"{time.perf_counter() - t0:.0f} s elapsed, ~{eta:.0f} s left", file=sys.stderr, flush=True)

    stats = sw.run_sweep(spec, out, scheduler=scheduler, workers=workers, progress=progress)
    results, ds = sw.collect(spec, out)
    files = write_sweep(results, ds, spec, out)
    typer.echo(f"computed {stats['computed']}, skipped {stats['skipped']} (already done), failed {stats['failed']} "
               f"in {stats['seconds']:.1f} s")
    for key, path in files.items():
        typer.echo(f"{key:>10s}: {path}")
    if any(r["status"] != "ok" for r in results):
        bad = [r for r in results if r["status"] != "ok"]
        typer.echo(f"{len(bad)} case(s) failed; their errors are in sweep.csv and cases/", err=True)
        raise typer.Exit(1)


def main(argv: list[str] | None = None) -> int:
    """Console entry point: runs the app, turning bad input into one line on stderr."""
    try:
        rv = app(args=argv, standalone_mode=False, prog_name="aircdpr")
    except (UserError, ParameterError, ValueError) as exc:  # SweepError is a ValueError
        print(f"aircdpr: error: {exc}", file=sys.stderr)
        return 2
    except typer.Exit as exc:
        return exc.exit_code
    except typer.Abort:
        print("aircdpr: aborted", file=sys.stderr)
        return 130
    except typer.TyperException as exc:  # usage errors: unknown option, missing value, ...
        fmt = getattr(exc, "format_message", None)
        msg = fmt() if fmt else str(exc)
        if msg:  # no-args help raises with an empty message: the help was the answer
            print(f"aircdpr: error: {msg}", file=sys.stderr)
        return int(getattr(exc, "exit_code", 2))
    return rv if isinstance(rv, int) else 0


def entry() -> None:
    sys.exit(main())
