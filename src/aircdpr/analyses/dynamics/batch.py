"""Many catches in one call: the coupling loop of :mod:`.loop` with the Catch scenario, batched over runs on the
quasi-static cables.

What is batched: R catches (each a :class:`CatchRun`: its own :class:`~.scenarios.Catch` -- UAV mass, lift
fraction, drag area, closing speed, hook offset -- its point and its CTLL) share one ``params`` (the robot, the
rope, the air, the numerics) and one duration; every state is an array over runs: the rod about O (u, omega
(R, 3); |OP|, I (R,)), the four cables of each run (:class:`~.quasi_static_engine.QuasiStaticCables`: the
expansions (R, 4, ...), one exact-kernel call re-anchoring every cable of every run that needs it in the
step), the point-mass UAV and its blocking rope (c.g., velocity (R, 3), engaged, captured). The step is the
single-run loop's, operation for operation (symplectic Euler for the rod, the leapfrog of
:class:`~.catch.CaughtUav` for the UAV, the same order: sample, observe, the blow-up check, impulse-free
moment, rod, UAV, cables), so each run's :class:`~.result.CaptureResult` is the one
``run_capture(params, scenario, ..., engine=QuasiStaticEngine)`` gives for it alone, to rounding (the
batched reductions and the Newton of the cables' initial shapes solved together: measured in
tests/test_batch.py). Each run is prepared by :func:`~.scenarios.prepare_capture` (every check of the
single run, before any work) and finished by its :meth:`~.scenarios.PreparedCapture.finish` (the static
pose, T_max, the margins); the records are the single run's (the common series, the cables' drawn shapes
at the same snapshots, the :class:`~.catch.CatchRecord` with its energy budget, the carrier's). A run's
``wall_time_s`` and ``engine_time_s`` are its share (1 / R) of its chunk's integration. The settling (B held)
is one step, not ``capture.settle_s`` of them: on the quasi-static cables it is a fixed point (B's velocity and
the winches' rates 0, the expansion at its anchor), which each of the single run's settling steps repeats
exactly.

The preparation is not batched: each run's checks and statics (:func:`~.scenarios.prepare_capture`: the
release pose and the pose holding its UAV, two exact forward statics, ~0.1 s a run on this machine) run one
run at a time before the integration; for thousands of runs they cost more than the integration
(bench/bench_batch.py), and batching them over runs (the statics kernels are batched over points) is the next
step. No ``progress`` callback.

What is not batched (refused with a ValueError naming the option, before any work): ``uav.model = 'rigid'``
(its pitch dynamics and stall stop), the carrier's gust or turbulence
(``carrier``: the quasi-static cables hold the steady airflow), and any scenario other than Catch
(``scenario``); MoorDyn (one process per run) is never batched.

A run that fails is flagged on its own and the others go on: a blow-up (a cable end force beyond the
single loop's limit, a cable gone slack or a non-finite force in the cable step), or a stop (the UAV's
state not finite), ends that run there with success False and the single run's reason ("blew up at t =
...", "stopped at t = ..."), its series ending at the last sample recorded; it leaves the batch's arrays
(the step goes on over the runs still going). Runs are integrated ``chunk_runs`` at a time (the memory of
the series: ~0.3 MB per run and simulated second); :func:`iter_catches` hands each run's result over as
its chunk ends, :func:`run_catches` the list.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ... import __version__
from .batch_kernel import FAIL_FORCE, FAIL_NONE, FAIL_SLACK, FAIL_UAV, UAV_SERIES, steps
from .catch import CatchRecord, CaughtUav
from .fidelity import warn_outside
from .loop import RunSeries, RunStart, node_snapshot_indices, series_result, settle_steps
from .quasi_static_engine import (NON_FINITE_REASON, PROFILE_POINTS, SLACK_REASON, QuasiStaticCables, QuasiStaticEngine,
                                  check_steady)
from .rod_motion import STRIP_W, STRIP_X, Rod
from .scenarios import Catch, prepare_captures
from .uav import POINT, aero_loads, approach_trim, body_axes

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    from collections.abc import Iterator, Sequence

    from ...ground.params import Params
    from .result import CaptureResult
    from ...ground.progress import Progress
    from .scenarios import PreparedCapture

__all__ = ["CatchRun", "iter_catches", "run_catches", "run_prepared", "CHUNK_RUNS", "PROGRESS_STEPS"]

CHUNK_RUNS = 250  # runs integrated together: the series' memory bounded (~0.3 MB per run and simulated second)
PROGRESS_STEPS = 500  # coupling steps between progress reports


@dataclass(frozen=True)
class CatchRun:
    """One catch of a batch: its ``scenario`` (a :class:`~.scenarios.Catch`), ``point_m`` (None: the design's
    reference centre) and ``ctll_N`` (None: ``design.reference_ctll_N``)."""

    scenario: Catch = field(default_factory=Catch)
    point_m: Sequence[float] | None = None
    ctll_N: float | None = None


def _prepare(params: Params, runs: Sequence[CatchRun], duration_s, compensated: bool) -> list[PreparedCapture]:
    """Every run checked and planned (the single run's checks, ValueError naming the option), before any work."""
    if params.uav is not None and params.uav.model != POINT:
        raise ValueError(f"uav.model: '{params.uav.model}' is not batched (only 'point'); run it alone with run_capture")
    runs = list(runs)
    if not runs:
        raise ValueError("runs: no catch to run")
    for i, r in enumerate(runs):
        if not isinstance(r, CatchRun):
            raise TypeError(f"runs[{i}]: expected a CatchRun, got {type(r).__name__}")
        if not isinstance(r.scenario, Catch):
            raise ValueError(f"scenario: runs[{i}] is '{getattr(r.scenario, 'name', r.scenario)}'; only the catch is batched")
    prepared = prepare_captures(params, [(r.scenario, r.point_m, r.ctll_N) for r in runs], duration_s=duration_s,
                                compensated=compensated)
    check_steady(prepared[0].start.setup.model)
    return prepared


def iter_catches(params: Params, runs: Sequence[CatchRun], *, duration_s: float | None = None,
                 compensated: bool = False, chunk_runs: int = CHUNK_RUNS,
                 progress: Progress | None = None) -> Iterator[CaptureResult]:
    """The catches ``runs`` (:class:`CatchRun`) for ``duration_s`` (None: ``capture.duration_s``) on the
    quasi-static cables, integrated ``chunk_runs`` at a time, each run's :class:`~.result.CaptureResult`
    yielded in order (the module docstring); ``progress(n)`` after n more coupling steps (summed over the
    runs: the total is runs x (duration / capture.coupling_dt_s)). Bad input raises ValueError naming the
    option, before any run."""
    if isinstance(chunk_runs, bool) or not isinstance(chunk_runs, int) or chunk_runs < 1:
        raise ValueError(f"chunk_runs: must be an integer >= 1, got {chunk_runs!r}")
    prepared = _prepare(params, runs, duration_s, compensated)
    for j in range(0, len(prepared), chunk_runs):
        yield from run_prepared(prepared[j:j + chunk_runs], progress)


def run_catches(params: Params, runs: Sequence[CatchRun], *, duration_s: float | None = None,
                compensated: bool = False, chunk_runs: int = CHUNK_RUNS,
                progress: Progress | None = None) -> list[CaptureResult]:
    """:func:`iter_catches` as a list."""
    out = list(iter_catches(params, runs, duration_s=duration_s, compensated=compensated, chunk_runs=chunk_runs,
                            progress=progress))
    warn_outside(out)
    return out


class _Uavs:
    """The point-mass UAVs of R runs and their ropes (:class:`~.catch.CaughtUav`'s state, batched; its step is
    :func:`.batch_kernel.steps`'): the constants and the state at the start, the series, the records."""

    def __init__(self, preps: Sequence[PreparedCapture], run_starts: Sequence[RunStart], n: int):
        R = len(preps)
        model = run_starts[0].model
        self.dt, self.rho = model.coupling_dt_s, model.air_density_kg_m3
        self.V = np.asarray(model.airflow_mps, float)
        cs = [p.plan.actors[0].catch for p in preps]
        for p, run in zip(preps, run_starts):
            CaughtUav(p.plan.actors[0].catch).start(run)  # the single run's checks (the rope's step, the catch time)
        self.c = cs
        self.m = np.array([c.mass_kg for c in cs])
        self.k, self.cr, self.slack = (np.array([getattr(c, a) for c in cs]) for a in
                                       ("rope_stiffness_N_per_m", "rope_damping_N_s_per_m", "rope_slack_m"))
        self.window = np.array([c.hook_window_m for c in cs], float).reshape(R, 2)
        self.thrust_cut = np.array([c.thrust_cut_s for c in cs], float)
        self.sliding = np.array([c.hook_contact != POINT for c in cs])
        bodies = [c.body() for c in cs]
        self.cd = np.array([b.cd0 for b in bodies])  # the point body: C_D A on a unit area, no lift or moment
        self.v_approach = np.array([[c.closing_speed_mps, 0.0, 0.0] for c in cs])
        self.v = self.v_approach.copy()
        g, theta, thrust0, x = np.zeros(R), np.zeros(R), np.zeros((R, 3)), np.zeros((R, 3))
        for i, (c, b, run) in enumerate(zip(cs, bodies, run_starts)):  # CaughtUav.start's approach, per run
            v_rel = self.v[i] - self.V
            g[i] = b.weight_fraction * model.gravity_mps2
            alpha_0 = approach_trim(b, v_rel, self.rho, g[i])
            theta[i] = alpha_0 + float(np.arctan2(-v_rel[2], v_rel[0]))
            trim = aero_loads(b, v_rel, theta[i], 0.0, self.rho, alpha_0)
            thrust0[i] = trim.drag_N * v_rel / np.linalg.norm(v_rel)
            hook = run.rod.P_m + np.array([-c.closing_speed_mps * c.catch_time_s, c.hook_offset_m[0], -c.hook_offset_m[1]])
            x[i] = hook - b.hook_arm(theta[i])
        self.g, self.theta, self.thrust0, self.x = g, theta, thrust0, x
        self.x_b, self.z_b = (np.array(a, float).reshape(R, 3) for a in zip(*(body_axes(t) for t in theta)))
        self.weight = self.m[:, None] * np.stack([np.zeros(R), np.zeros(R), g], axis=1)
        self.engaged = np.zeros(R, bool)
        self.captured = np.full(R, -1)  # -1: not crossed yet, 0 missed, 1 captured
        self.t_engage = np.full(R, np.nan)
        self.crossing = np.full((R, 3), np.nan)  # t, lateral and vertical offsets at the rope plane
        self.rope_J, self.load_J, self.works = np.zeros((R, 3)), np.zeros((R, 3)), np.zeros((R, 4))
        self.z_prev, self.elastic_prev = x[:, 2].copy(), np.zeros(R)
        self.series = np.full((R, len(UAV_SERIES), n + 1), np.nan)
        self.rope = np.full((R, n + 1), np.nan)
        self.pos = np.full((R, n + 1, 3), np.nan)

    def kernel_arguments(self) -> tuple:
        """The arguments of :func:`.batch_kernel.steps` that are the UAVs', in its order."""
        return (self.m, self.k, self.cr, self.slack, self.window, self.thrust_cut, self.sliding, self.cd, self.theta,
                self.x_b, self.z_b, self.thrust0, self.weight, self.g, self.rho, self.x, self.v, self.engaged,
                self.captured, self.t_engage, self.works, self.rope_J, self.load_J, self.z_prev, self.elastic_prev,
                self.crossing)

    def why(self, i: int) -> str:
        """CaughtUav._cross's reason of a miss (run i), '' if captured; none if it never crossed."""
        if self.captured[i] == -1:
            return "the hook never reached the rope plane within the run"
        if self.captured[i] == 1:
            return ""
        t_cross, lat, ver = self.crossing[i]
        w = self.window[i]
        side = ("lateral", lat, w[0], "mission.rope_span_m / 2") if abs(lat) > w[0] \
            else ("vertical", ver, w[1], "mission.hook_height_m / 2")
        return (f"missed: the hook crossed the rope plane at t = {t_cross:.4g} s with a {side[0]} offset "
                f"{side[1]:.4g} m from P, outside the hook window +-{side[2]:.4g} m ({side[3]})")

    def record(self, i: int, kept: int) -> CatchRecord:
        c = self.c[i]
        series = {name: self.series[i, j, :kept] for j, name in enumerate(UAV_SERIES)}
        t_engage = None if np.isnan(self.t_engage[i]) else float(self.t_engage[i])
        return CatchRecord(self.rope[i, :kept], self.pos[i, :kept], c.mass_kg, bool(self.captured[i] == 1), self.why(i),
                           t_engage, self.rope_J[i], self.load_J[i], c.mass_kg * (self.v[i] - self.v_approach[i]),
                           **series, uav_model=c.uav_model, hook_contact=c.hook_contact, uav_cg_m=self.pos[i, :kept])


def _rod_constants(rod) -> np.ndarray:
    """The RodModel's constants in :data:`.batch_kernel.ROD_CONSTANTS`' order."""
    return np.array([*rod.mu_coefficients, rod.fx_amp_N_m, rod.fx_rate_per_deg, rod.fx_centre_deg, rod.fx_phase_rad,
                     rod.fx_offset_N_m, rod.fyz_amp_N_m, rod.fyz_rate_per_deg, rod.fyz_phase_rad, rod.fyz_offset_N,
                     rod.mw_amp_N_per_m, rod.mw_rate_per_deg, rod.mw_centre_deg, rod.mw_phase_rad,
                     rod.mw_offset_N_per_m, rod.q_ratio, rod.mw_sign_z, *rod.weight_N], float)


def run_prepared(preps: Sequence[PreparedCapture], progress: Progress | None = None) -> list[CaptureResult]:
    """The runs ``preps`` (catches of a point UAV prepared by :func:`~.scenarios.prepare_captures`: one model, one
    duration; :func:`~.scenarios.batched`) integrated together: :func:`.loop.simulate`'s loop, batched,
    its steps compiled (:func:`.batch_kernel.steps`, the re-anchorings of the cables' expansions in them)."""
    wall0 = time.perf_counter()
    setup = preps[0].start.setup
    model, duration = setup.model, float(setup.duration_s)
    rod = Rod(model)
    dt, n, n_settle = model.coupling_dt_s, int(round(duration / model.coupling_dt_s)), settle_steps(model)
    R = len(preps)
    s0 = [rod.at_rest(p.start.rod_length_m, p.start.pose.P_m[0]) for p in preps]
    run_starts = [RunStart(model, p.start.L0_m, s, n, dt, duration) for p, s in zip(preps, s0)]
    uav = _Uavs(preps, run_starts, n)
    u = np.array([s.u for s in s0])
    omega = np.zeros((R, 3))
    length = np.array([s.length_m for s in s0])
    lever = np.array([s.lever_m for s in s0])
    inertia = np.array([s.inertia_kg_m2 for s in s0])
    t_engine = time.perf_counter()
    cables = QuasiStaticCables(model, np.array([p.start.L0_m for p in preps]), lever[:, None] * u,
                               np.array([p.start.pose.t_B_N[0] for p in preps]))
    # the series (the single run's RunSeries, over runs); the cables' end forces and B at the snapshots
    P_s, rod_s, fB_s = np.full((R, n + 1, 3), np.nan), np.full((R, n + 1), np.nan), np.full((R, n + 1, 3), np.nan)
    tA_s, tB_s, L0_s = (np.full((R, n + 1, 4), np.nan) for _ in range(3))
    snap_at = node_snapshot_indices(n + 1)
    snap_of = np.full(n + 1, -1)
    snap_of[snap_at] = np.arange(snap_at.size)
    tB_snap, B_snap = np.full((R, snap_at.size, 4, 3), np.nan), np.full((R, snap_at.size, 3), np.nan)
    kept, fail_code, fail_k, fail_val = np.zeros(R, int), np.zeros(R, int), np.zeros(R, int), np.full((R, 6), np.nan)
    active = np.ones(R, bool)

    # The cables settle with B held: on the quasi-static cables a fixed point (B's velocity and the winches' rates
    # 0, the expansion at its anchor: the same loads every step), so one step stands for all n_settle of the
    # single run (each of which repeats it exactly)
    settle_fail = {}
    if n_settle:
        settle_fail = cables.advance(cables.B, dt, np.arange(R))
        for i in settle_fail:
            active[i] = False
        if progress is not None:
            progress(R * n_settle)
    breaking = model.robot.breaking_strength_N
    limit = 100.0 * np.maximum(max(breaking if np.isfinite(breaking) else 0.0, 1.0),
                               np.abs(cables.force_B_N).sum(axis=(1, 2)))
    c = cables
    args = (u, omega, length, lever, inertia, _rod_constants(model.robot.rod), model.rod_aerodynamic_damping == "strip",
            np.asarray(model.airflow_mps, float), STRIP_X, STRIP_W, c.A, c.B, c.v, c.L0, c.rate, c.J, c.y_a, c.x_a,
            c.C_drag, c.BA, c.radius, c.force_B_N, c.tension_A_N, c.tension_B_N, c.cab, c.rk_a, c.rk_b, c.n_steps,
            c.anchorings, c.cache, *uav.kernel_arguments(),
            P_s, rod_s, fB_s, tA_s, tB_s, L0_s, uav.series, uav.rope, uav.pos, snap_of, tB_snap, B_snap,
            kept, limit, fail_code, fail_k, fail_val)
    k = 0
    while k <= n and active.any():
        k0, going = k, int(active.sum())
        k = steps(k, k + PROGRESS_STEPS, n, dt, active, *args)
        if progress is not None:
            progress(going * (min(k, n) - k0))
    engine_time = time.perf_counter() - t_engine  # the cables' steps are compiled with the rest: all of it
    wall = (time.perf_counter() - wall0) / R
    nodes = _snapshot_nodes(cables, tB_snap, B_snap, L0_s[:, snap_at])
    out = []
    for i, p in enumerate(preps):
        ok, reason = _outcome(i, settle_fail, fail_code, fail_k, fail_val, dt, n_settle, uav.theta[i])
        rec = RunSeries.of(np.arange(n + 1) * dt, P_s[i], rod_s[i], tA_s[i], tB_s[i], L0_s[i], np.zeros((n + 1, 4)),
                           fB_s[i], nodes[i], int(kept[i]))
        r = series_result(model, rec, s0[i], ok, reason, (uav.record(i, int(kept[i])),),
                          engine_dt_s=dt, version=f"aircdpr {__version__}", description=QuasiStaticEngine.description,
                          wall_s=wall, engine_time_s=engine_time / R, name=QuasiStaticEngine.name)
        out.append(p.finish(r))
    return out


def _snapshot_nodes(cables: QuasiStaticCables, tB_snap, B_snap, L0_snap) -> np.ndarray:
    """The cables' drawn shapes (R, S, 4, PROFILE_POINTS, 3) at the snapshots from their end forces, B and L0 there
    (:meth:`QuasiStaticCables.draw`, all in one call); NaN where a run had ended."""
    R, S = B_snap.shape[:2]
    shapes = np.full((R, S, 4, PROFILE_POINTS, 3), np.nan)
    done = np.isfinite(B_snap).all(axis=-1)
    if done.any():
        shapes[done] = cables.draw(tB_snap[done], L0_snap[done], B_snap[done])
    return shapes


def _outcome(i, settle_fail, fail_code, fail_k, fail_val, dt, n_settle, theta) -> tuple[bool, str]:
    """Run i's success and the single run's reason."""
    if i in settle_fail:
        return False, (f"blew up at t = {dt - n_settle * dt:.6g} s (the cables settling, B held, before the release at "
                       f"t = 0): {settle_fail[i]}")
    code, k = int(fail_code[i]), int(fail_k[i])
    if code == FAIL_NONE:
        return True, ""
    if code == FAIL_UAV:
        x, v = fail_val[i, :3], fail_val[i, 3:]
        return False, (f"stopped at t = {k * dt:.6g} s: the caught UAV's state is not finite (c.g. {x}, velocity {v}, "
                       f"pitch {theta} rad, pitch rate 0.0 rad/s)")
    if code == FAIL_FORCE:
        return False, (f"blew up at t = {k * dt:.6g} s: a cable end force reached {fail_val[i, 0]:.3g} N (limit "
                       f"{fail_val[i, 1]:.3g} N)")
    why = SLACK_REASON if code == FAIL_SLACK else NON_FINITE_REASON
    return False, f"blew up at t = {(k + 1) * dt:.6g} s: {why}"
