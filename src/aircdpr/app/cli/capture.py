"""`aircdpr capture`: the robot in time on a cable engine (MoorDyn or the quasi-static cables), one scenario
(catch, hold, impulse, move, track)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer

from ...ground.params import MAX_CAPTURE_DURATION_S, MAX_CAPTURE_SEGMENTS, MAX_LOAD_FACTOR, Params, workspace_mask
from .root import UserError, app, progress, short_help
from .options import (DESIGN, ConfigOpt, OutOpt, SetOpt, below_strength, list_files, nonnegative, num, output,
                      parameters, parse_vector, positive, preset_opt, seed_in_range)

_CAPTURE = DESIGN + ("capture",)
# What the capture's pre-run checks blame (the key of dynamics' ValueError): the first of these the user set (an
# option given, a key from their file or --set), else the last one if they set anything at all.
_CAPTURE_BLAME = {
    "point": ("--point", "--ctll", "--load-factor", "carrier.load_factor", "design.reference_center_m",
              "design.reference_ctll_N", "design.reference_center_m"),
    "uav_load": ("--uav-mass", "uav.mass_kg", "uav.drag_area_m2", "uav.lift_fraction", "air.velocity_mps",
                 "air.density_kg_m3", "--load-factor", "carrier.load_factor", "--point", "--ctll",
                 "design.reference_center_m", "design.reference_ctll_N", "uav.mass_kg"),
    "ctll": ("--ctll", "design.reference_ctll_N"),
    "duration": ("--duration", "capture.duration_s", "capture.catch_time_s", "capture.impulse_time_s",
                 "capture.duration_s"),
    "segments": ("--segments", "capture.segments"),
    "engine": ("--engine", "--gust", "--turbulence", "carrier.gust_amplitude_mps", "carrier.turbulence_intensity_mps",
               "capture.engine"),
    "coupling_dt_s": ("capture.coupling_dt_s",),
    "impulse": ("--impulse",), "to": ("--to",), "speed": ("--speed",), "path": ("--seed",),
    "feedback_gain": ("--feedback-gain", "capture.feedback_gain"),
}


def _blame(candidates, given: set[str], sources: dict[str, str]) -> str | None:
    """The first of ``candidates`` the user set: an option in ``given``, or a key their file (named with it)
    or --set gave; else the last candidate if they set anything; else None (the preset's own design)."""
    user = {k: v for k, v in sources.items() if not v.startswith("preset ")}
    for c in candidates:
        if c in given:
            return c
        if c in user:
            return c if user[c].startswith("--") else f"{user[c]}: {c}"
    return candidates[-1] if given or user else None


def _refused(exc: ValueError, given: set[str], sources: dict[str, str]) -> Exception:
    """The user's option or key that a pre-run check (ValueError 'key: message') blames; else ``exc``."""
    key, _, rest = str(exc).partition(":")
    name = key if "." in key or key in Params.model_fields else _blame(_CAPTURE_BLAME[key], given, sources) \
        if key in _CAPTURE_BLAME else None
    return exc if name is None else UserError(f"{name}:{rest}")


def _only_with(scenario: str, options, scenarios: tuple[str, ...], what: str) -> None:
    """Refuse an option given with a scenario that does not use it (``what``: those that do, in words)."""
    for value, name in options:
        if value is not None and scenario not in scenarios:
            raise UserError(f"{name}: only with --scenario {what} (got --scenario {scenario})")


def _checked_options(scenarios, scenario, design_opt, ctll, point, impulse, uav_mass, closing_speed, to, speed,
                     feedback_gain, seed):
    """Every option that needs no parameters, checked: (P, J, T, seed) parsed (None where not given)."""
    if scenario not in scenarios:
        raise UserError(f"--scenario: unknown '{scenario}' ({' | '.join(scenarios)})")
    if design_opt not in ("initial", "optimal"):
        raise UserError(f"--design: expected initial or optimal, got '{design_opt}'")
    if ctll is not None:
        nonnegative(ctll, "--ctll")
    P = None if point is None else parse_vector(point, "--point")
    J = None if impulse is None else parse_vector(impulse, "--impulse")
    if scenario == "impulse" and J is None:
        raise UserError("--impulse: --scenario impulse needs an impulse IX,IY,IZ [N s]")
    _only_with(scenario, ((J, "--impulse"),), ("impulse",), "impulse")
    _only_with(scenario, ((uav_mass, "--uav-mass"), (closing_speed, "--closing-speed")), ("catch",), "catch")
    T = None if to is None else parse_vector(to, "--to")
    _only_with(scenario, ((T, "--to"), (speed, "--speed")), ("move",), "move")
    _only_with(scenario, ((feedback_gain, "--feedback-gain"),), ("move", "track"), "move or track")
    _only_with(scenario, ((seed, "--seed"),), ("track",), "track")
    if scenario == "track":
        seed = seed_in_range(0 if seed is None else seed, hi=2**63 - 1)
    if scenario == "move":
        if T is None or speed is None:
            raise UserError(f"{'--to' if T is None else '--speed'}: --scenario move needs --to X,Y,Z and --speed V")
        positive(speed, "--speed")
    return P, J, T, seed


def _gust(text: str) -> tuple[float, float]:
    """--gust AMPLITUDE,LENGTH: two numbers (their bounds are the keys' rules, carrier.gust_*)."""
    try:
        U, H = (float(x) for x in text.split(","))
    except ValueError:
        raise UserError(f"--gust: expected two numbers AMPLITUDE,LENGTH (m/s, m), got '{text}'") from None
    return U, H


def _design_point(params: Params, design_opt: str, P, ctll):
    """The commanded point and CTLL: the options', else the Table 4 design's (--design)."""
    if P is not None and ctll is not None:
        return P, ctll
    if design_opt == "optimal":
        from ...analyses.optimizers import optimize
        res = optimize(params, "exhaustive").result
        if not res.success:
            print(f"aircdpr: --design optimal: {res.reason}", file=sys.stderr)
            raise typer.Exit(1)
        centre, level = res.best.center_m, res.best.ctll_N
    else:
        centre, level = params.design.reference_center_m, params.design.reference_ctll_N
    return (np.asarray(centre, float) if P is None else P), (float(level) if ctll is None else ctll)


def _mission_path(params: Params, P, ctll, design: str, seed: int, blame: str | None):
    """The commanded path of one recorded mission run at the capture's design (--scenario track); a design
    the mission refuses is the fault of ``blame`` (the option that set it; None: the preset's own design)."""
    from ...analyses import mission as ms
    try:
        flown = ms.recovery_design(params, P, ctll, label=design)
    except ValueError as exc:
        if blame is None:
            raise  # the preset's own design: not the user's option
        raise UserError(f"{blame}: {exc}") from None
    path = ms.commanded_path(flown, ms.scenario_from_params(params), seed)
    if not path.success:
        print(f"aircdpr: capture: the mission's commanded path (--seed {seed}): {path.reason}; "
              "no files written", file=sys.stderr)
        raise typer.Exit(1)
    return path


def _summary(r, path, seed) -> dict:
    """The run's summary; with --scenario track, the mission run the path came from (its seeds) and the
    path's span in mission time."""
    summary = r.summary()
    if path is not None:
        summary.update(mission_seed=seed, mission_run_seed=path.run_seed,
                       mission_outcome=path.outcome, mission_path_duration_s=path.duration_s,
                       mission_path_start_s=path.start_time_s,
                       mission_crossing_time_s=path.crossing_time_s)
    return summary


def _hand_over(r, summary, run, params: Params, stage_out, out: Path, scenario: str, P, ctll, path, seed) -> None:
    """The warnings, the files (output.capture) and the lines a finished capture prints."""
    from ...output.capture import write_capture
    if summary["over_tension_limit"]:
        print(f"aircdpr: capture: {summary['tension_reason']}", file=sys.stderr)
    if r.captured is False:
        print(f"aircdpr: capture: not captured: {r.capture_reason}", file=sys.stderr)
    if r.fidelity is not None and not r.fidelity.ok:
        print(f"aircdpr: warning: capture: outside the quasi-static engine's measured range: {r.fidelity.reason}",
              file=sys.stderr)
    robot = run.start.setup.model.robot  # anchors and |PB| for the 3-D figure, the animation
    with stage_out as stage:
        files = write_capture(r, summary, params.model_dump(mode="json"), stage, robot.anchors_m, robot.pb_m)
    cables = f"{r.segments} segments" if r.engine == "moordyn" else f"{r.engine or 'custom'} engine"
    typer.echo(f"{scenario} at {tuple(np.round(P, 4).tolist())}, CTLL {num(ctll)} N, {cables}: "
               f"final P {tuple(np.round(r.P_m[-1], 5).tolist())} (static {tuple(np.round(r.static_P_m, 5).tolist())}), "
               f"peak tension {summary['peak_tension_N']:.1f} N (cable {summary['peak_tension_cable']}, "
               f"T_max {summary['tension_limit_N']:.0f} N)"
               + ("" if r.captured is None else f", captured {r.captured}, peak rope force "
                  f"{summary['peak_rope_force_N']:.1f} N")
               + ("" if path is None else f", mission --seed {seed} ({path.outcome}, "
                  f"path {path.duration_s:.4g} s)")
               + ("" if r.P_command_m is None else f", tracking error max {summary['tracking_error_max_m']:.4g} m "
                  f"final {summary['tracking_error_final_m']:.4g} m") + "; "
               f"{r.time_s[-1]:g} s simulated in {r.wall_time_s:.1f} s")
    if r.margins is not None:
        typer.echo(f"{'holds' if r.margins.holds else 'does not hold'}: {r.margins.binding_reason}")
    list_files(files, out, 17)


@app.command("capture", short_help=short_help("capture"))
def capture_cmd(
    scenario: Annotated[str, typer.Option("--scenario", help="catch | hold | impulse | move | track.")] = "catch",
    point: Annotated[Optional[str], typer.Option("--point", help="Commanded end-effector point X,Y,Z [m] (default: the design's centre).")] = None,
    ctll: Annotated[Optional[float], typer.Option("--ctll", help="CTLL [N] (default: the design's).")] = None,
    design_opt: Annotated[str, typer.Option("--design", help="initial | optimal: the Table 4 design giving the default point and CTLL.")] = "initial",
    duration: Annotated[Optional[float], typer.Option("--duration", help=f"Simulated time after the release [s], at most {MAX_CAPTURE_DURATION_S:g} (default capture.duration_s).")] = None,
    engine: Annotated[Optional[str], typer.Option("--engine", help="moordyn | quasi-static: the cable engine (default capture.engine, moordyn: the reference; quasi-static: the exact static cables, ~100x faster, the steady airflow only).")] = None,
    segments: Annotated[Optional[int], typer.Option("--segments", help=f"MoorDyn segments per cable, 2 to {MAX_CAPTURE_SEGMENTS} (default capture.segments).")] = None,
    impulse: Annotated[Optional[str], typer.Option("--impulse", help="Impulse at P IX,IY,IZ [N s] at capture.impulse_time_s (--scenario impulse).")] = None,
    compensated: Annotated[bool, typer.Option("--compensated", help="Winch lengths from the load-aware inverse (with M_w + M_mg).")] = False,
    uav_mass: Annotated[Optional[float], typer.Option("--uav-mass", help="Caught UAV's mass [kg] (--scenario catch; default uav.mass_kg).")] = None,
    closing_speed: Annotated[Optional[float], typer.Option("--closing-speed", help="UAV's closing speed [m/s] (--scenario catch; default capture.closing_speed_mps).")] = None,
    to: Annotated[Optional[str], typer.Option("--to", help="Move target X,Y,Z [m]: the end-effector travels the straight line from --point (--scenario move).")] = None,
    speed: Annotated[Optional[float], typer.Option("--speed", help="Move speed along the line [m/s] (--scenario move).")] = None,
    feedback_gain: Annotated[Optional[float], typer.Option("--feedback-gain", help="Feedback gain g: the path corrected to P_cmd + g (e + T_d de/dt), e = P_cmd - P normal to the rod, T_d = capture.feedback_damping_s (--scenario move or track; default capture.feedback_gain, 0 = feed-forward).")] = None,
    seed: Annotated[Optional[int], typer.Option("--seed", help="Mission seed, 0 to 2^63-1: --scenario track flies the commanded path of the run `aircdpr mission --seed S` records, at the capture's design (default 0).")] = None,
    load_factor: Annotated[Optional[float], typer.Option("--load-factor", help=f"The carrier's steady load factor n, above 0 and at most {MAX_LOAD_FACTOR:g}: every mass feels n g (default carrier.load_factor, 1 = level flight).")] = None,
    gust: Annotated[Optional[str], typer.Option("--gust", help="A 1-cos vertical gust AMPLITUDE,LENGTH: U [m/s] (upwards positive), gradient distance H [m], from carrier.gust_start_s (default carrier.gust_amplitude_mps, carrier.gust_length_m: none).")] = None,
    turbulence: Annotated[Optional[float], typer.Option("--turbulence", help="Dryden turbulence intensity sigma [m/s] of u, v and w, scale carrier.turbulence_length_m (default carrier.turbulence_intensity_mps: none).")] = None,
    turbulence_seed: Annotated[Optional[int], typer.Option("--turbulence-seed", help="The turbulence series' seed, 0 to 2^63-1 (default carrier.turbulence_seed).")] = None,
    out: OutOpt = Path("results/capture"),
    preset: preset_opt(_CAPTURE) = None, config: ConfigOpt = None, set_: SetOpt = None,
) -> None:
    """The robot in time on a cable engine (--engine: MoorDyn, or the quasi-static exact cables): winches hold
    the inverse-statics lengths and the rod is
    released at the forward-statics pose of the exact cable model; 'hold' keeps it there; 'impulse'
    strikes P; 'catch' flies the UAV into the blocking rope at P; 'move' drives P from --point to
    --to at --speed (feed-forward of the inverse-statics lengths, winch-limited); 'track' drives P
    along the commanded path of one mission run (--seed) through the same controller."""
    from ...analyses import dynamics as dyn
    P, J, T, seed = _checked_options(dyn.SCENARIOS, scenario, design_opt, ctll, point, impulse, uav_mass,
                                     closing_speed, to, speed, feedback_gain, seed)  # every option before any work
    U, H = (None, None) if gust is None else _gust(gust)
    # the options that set a parameter pass its rules (bounds, the UAV's load, the capture's work)
    options = {key: (name, value) for key, name, value in (
        ("capture.duration_s", "--duration", duration), ("capture.segments", "--segments", segments),
        ("capture.engine", "--engine", engine),
        ("uav.mass_kg", "--uav-mass", uav_mass), ("capture.closing_speed_mps", "--closing-speed", closing_speed),
        ("capture.feedback_gain", "--feedback-gain", feedback_gain), ("carrier.load_factor", "--load-factor", load_factor),
        ("carrier.gust_amplitude_mps", "--gust", U), ("carrier.gust_length_m", "--gust", H),
        ("carrier.turbulence_intensity_mps", "--turbulence", turbulence),
        ("carrier.turbulence_seed", "--turbulence-seed", turbulence_seed)) if value is not None}
    sources: dict[str, str] = {}
    params = parameters(preset, config, set_, _CAPTURE + (("mission",) if scenario == "track" else ()),
                        options=options, sources=sources)
    given = {name for name, value in (("--point", point), ("--ctll", ctll), ("--impulse", impulse), ("--to", to),
                                      ("--speed", speed), ("--seed", seed)) if value is not None}
    given |= {name for name, _ in options.values()}
    if ctll is not None:
        below_strength([ctll], params)
    duration = params.capture.duration_s
    try:
        dyn.check_times(params, scenario, duration)
    except ValueError as exc:
        raise _refused(exc, given, sources) from None
    for V, name, text in ((P, "--point", point), (T, "--to", to)):
        if V is not None and not workspace_mask(V[None], params.robot, params.workspace)[0]:
            raise UserError(f"{name}: {text} is outside the workspace")
    stage_out = output(out)  # created before any work, filled at the end
    blame = None if point is None and ctll is None else "--point" if point is not None else "--ctll"
    P, ctll = _design_point(params, design_opt, P, ctll)
    path = None
    if scenario == "track":  # one recorded mission run at the capture's design: its tracker's command
        path = _mission_path(params, P, ctll, design_opt if point is None else "custom", seed, blame)
        if duration < path.duration_s:
            raise UserError(f"{_blame(_CAPTURE_BLAME['duration'], given, sources) or '--duration'}: {num(duration)} s "
                            f"is shorter than the mission's commanded path ({path.duration_s:.4g} s, --seed {seed})")
    make = {"catch": dyn.Catch, "hold": dyn.Hold, "impulse": lambda: dyn.Impulse(J), "move": lambda: dyn.Move(T, speed),
            "track": lambda: dyn.Track((path.t_s, path.P_m))}  # the UAV, the closing speed, the gain: params' (the options')
    try:  # every check of the run (statics, steps, the impulse, the path) before the progress bar starts
        run = dyn.prepare_capture(params, make[scenario](), point_m=P, ctll_N=ctll, compensated=compensated)
        with progress(run.steps, f"capture ({scenario})") as bar:
            r = run.run(progress=bar)
    except ValueError as exc:
        raise _refused(exc, given, sources) from None
    if not r.success:
        print(f"aircdpr: capture: {r.reason}; no files written", file=sys.stderr)
        raise typer.Exit(1)
    _hand_over(r, _summary(r, path, seed), run, params, stage_out, out, scenario, P, ctll, path, seed)
