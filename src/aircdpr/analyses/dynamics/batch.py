"""Many catches in one call: the coupling loop of :mod:`.loop` with the Catch scenario, batched over runs on the
quasi-static cables (issue 23, item 2).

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
from ...kernels.rod import rod_loads
from .catch import CatchRecord, CaughtUav
from .engine import CableEngineError
from .loop import RunSeries, RunStart, node_snapshot_indices, series_result, settle_steps
from .quasi_static_engine import QuasiStaticCables, QuasiStaticEngine, check_steady
from .rod_motion import Rod, rotate_many, strip_coefficients, strip_moments
from .scenarios import Catch, prepare_capture
from .uav import POINT, aero_loads, approach_trim, body_axes

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    from collections.abc import Iterator, Sequence

    from ...ground.params import Params
    from .result import CaptureResult
    from .scenarios import PreparedCapture

__all__ = ["CatchRun", "iter_catches", "run_catches", "CHUNK_RUNS"]

CHUNK_RUNS = 250  # runs integrated together: the per-step overhead shared (~100 us), the series' memory bounded


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross of (r, 3) arrays, the same products and differences without its axis handling (its overhead
    per call is that of the whole step's arithmetic for a few hundred runs)."""
    a0, a1, a2, b0, b1, b2 = a[:, 0], a[:, 1], a[:, 2], b[:, 0], b[:, 1], b[:, 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=1)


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
    prepared = [prepare_capture(params, r.scenario, point_m=r.point_m, ctll_N=r.ctll_N, duration_s=duration_s,
                                compensated=compensated) for r in runs]
    check_steady(prepared[0].start.setup.model)
    return prepared


def iter_catches(params: Params, runs: Sequence[CatchRun], *, duration_s: float | None = None,
                 compensated: bool = False, chunk_runs: int = CHUNK_RUNS) -> Iterator[CaptureResult]:
    """The catches ``runs`` (:class:`CatchRun`) for ``duration_s`` (None: ``capture.duration_s``) on the
    quasi-static cables, integrated ``chunk_runs`` at a time, each run's :class:`~.result.CaptureResult`
    yielded in order (the module docstring). Bad input raises ValueError naming the option, before any run."""
    if isinstance(chunk_runs, bool) or not isinstance(chunk_runs, int) or chunk_runs < 1:
        raise ValueError(f"chunk_runs: must be an integer >= 1, got {chunk_runs!r}")
    prepared = _prepare(params, runs, duration_s, compensated)
    for j in range(0, len(prepared), chunk_runs):
        yield from _integrate(prepared[j:j + chunk_runs])


def run_catches(params: Params, runs: Sequence[CatchRun], *, duration_s: float | None = None,
                compensated: bool = False, chunk_runs: int = CHUNK_RUNS) -> list[CaptureResult]:
    """:func:`iter_catches` as a list."""
    return list(iter_catches(params, runs, duration_s=duration_s, compensated=compensated, chunk_runs=chunk_runs))


class _Uavs:
    """The point-mass UAVs of R runs and their ropes (:class:`~.catch.CaughtUav`'s state and step, batched)."""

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
        self.window = np.array([c.hook_window_m for c in cs])
        self.thrust_cut = np.array([c.thrust_cut_s for c in cs])
        self.sliding = np.array([c.hook_contact != POINT for c in cs])
        self.catch_time = np.array([c.catch_time_s for c in cs])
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
        self.x_b, self.z_b = (np.array(a) for a in zip(*(body_axes(t) for t in theta)))
        self.weight = self.m[:, None] * np.stack([np.zeros(R), np.zeros(R), g], axis=1)
        self.engaged = np.zeros(R, bool)
        self.captured = np.full(R, -1)  # -1: not crossed yet, 0 missed, 1 captured
        self.why, self.t_engage = [""] * R, np.full(R, np.nan)
        self.rope_J, self.load_J, self.works = np.zeros((R, 3)), np.zeros((R, 3)), np.zeros((R, 4))
        self.z_prev, self.elastic_prev = x[:, 2].copy(), np.zeros(R)
        self.series = {name: np.full((R, n + 1), np.nan) for name in CatchRecord._SERIES}
        self.rope = np.full((R, n + 1), np.nan)
        self.pos = np.full((R, n + 1, 3), np.nan)

    def observe(self, a: np.ndarray, k: int, P: np.ndarray, omega: np.ndarray, u: np.ndarray) -> dict[int, str]:
        """CaughtUav.observe for runs ``a`` at sample k (P, omega, u (r, 3)); why those that stop do
        ({position in a: reason})."""
        t, x, v = k * self.dt, self.x[a], self.v[a]
        self.pos[a, k] = x  # the hook at the c.g. (the point body's arm is 0)
        engaged = self.engaged[a]
        sliding = self.sliding[a]
        along = np.where(sliding, np.clip(x[:, 1] - P[:, 1], -self.window[a, 0], self.window[a, 0]), 0.0)
        point = P + np.stack([np.zeros_like(along), along, np.zeros_like(along)], axis=1)
        pv = _cross(omega, point)
        r_vec = x - point
        d = np.sqrt((r_vec * r_vec).sum(-1))
        e = np.where(d[:, None] > 0, r_vec / np.where(d > 0, d, 1.0)[:, None], 0.0)
        on = engaged & (d > self.slack[a])
        stretch = np.where(on, d - self.slack[a], 0.0)
        rate = np.where(on, (e * (v - pv)).sum(-1), 0.0)
        tension = np.where(on, np.maximum(0.0, self.k[a] * stretch + self.cr[a] * rate), 0.0)
        force = -tension[:, None] * e
        since = np.where(engaged, t - np.where(engaged, self.t_engage[a], 0.0), -1.0)
        v_rel = v - self.V
        speed = np.sqrt((v_rel * v_rel).sum(-1))
        alpha = np.arctan2((v_rel * self.z_b[a]).sum(-1), (v_rel * self.x_b[a]).sum(-1))
        aero = -(0.5 * self.rho * self.cd[a] * speed)[:, None] * v_rel
        drag = 0.5 * self.rho * self.cd[a] * speed ** 2
        cut = self.thrust_cut[a]  # uav.fade(since, cut), over runs
        share = np.where(since < 0, 1.0, np.where(cut == 0, 0.0,
                                                  np.maximum(0.0, 1.0 - since / np.where(cut == 0, 1.0, cut))))
        thrust = self.thrust0[a] * share[:, None]
        self.rope[a, k] = tension
        rec = self.series
        for name, val in (("uav_pitch_deg", np.degrees(self.theta[a])), ("uav_alpha_deg", np.degrees(alpha)),
                          ("uav_lift_N", 0.0), ("uav_drag_N", drag), ("uav_thrust_N", np.sqrt((thrust * thrust).sum(-1))),
                          ("hook_along_rope_m", along), ("rope_angle_deg", np.degrees(np.arctan2(e[:, 2], -e[:, 0])))):
            rec[name][a, k] = val
        elastic = 0.5 * self.k[a] * stretch ** 2
        z_prev, elastic_prev = self.z_prev[a], self.elastic_prev[a]
        self.z_prev[a], self.elastic_prev[a] = x[:, 2], elastic
        if engaged.any():
            ae = a[engaged]
            m = self.m[ae]
            vv = v[engaged]
            rec["uav_energy_J"][ae, k] = (0.5 * m * (vv * vv).sum(-1) - m * self.g[ae] * (x[engaged, 2] + z_prev[engaged]) / 2
                                          + (elastic[engaged] + elastic_prev[engaged]) / 2)
            for j, name in enumerate(("uav_aero_work_J", "uav_thrust_work_J", "rope_damping_work_J", "rope_rod_work_J")):
                rec[name][ae, k] = self.works[ae, j]
        self._rope = (tension, stretch, e, pv, force, aero, thrust, along, point - P, P, u)
        bad = ~np.all(np.isfinite(np.concatenate([x, v, self.theta[a, None]], axis=1)), axis=1)
        return {int(i): f"the caught UAV's state is not finite (c.g. {x[i]}, velocity {v[i]}, pitch "
                        f"{self.theta[a[i]]} rad, pitch rate 0.0 rad/s)" for i in np.flatnonzero(bad)}

    def force_on_rod(self) -> np.ndarray:
        """The rope's force at P (r, 3) whose moment about O normal to the rod is the pull's at its force
        point (the catch's _Rope.on_rod, over runs)."""
        force, along, off, P, u = self._rope[4], *self._rope[7:]
        f = -force
        arm = _cross(off, f)
        arm = arm - (arm * u).sum(-1)[:, None] * u
        return np.where((along == 0.0)[:, None], f, f + _cross(arm, P) / (P * P).sum(-1)[:, None])

    def advance(self, a: np.ndarray, k: int, P: np.ndarray, P_new: np.ndarray) -> None:
        """CaughtUav.advance for runs ``a`` (the rod's P before and after the step)."""
        dt = self.dt
        tension, stretch, e, pv, force, aero, thrust = self._rope[:7]
        engaged = self.engaged[a]
        if engaged.any():
            ae, E = a[engaged], engaged
            F_load = self.weight[ae] + aero[E] + thrust[E]
            v_old = self.v[ae]
            v_new = v_old + dt * (F_load + force[E]) / self.m[ae][:, None]
            self.v[ae] = v_new
            v_mid = (v_old + v_new) / 2
            damper = tension[E] - self.k[ae] * stretch[E]
            rate = (e[E] * (v_mid - pv[E])).sum(-1)
            self.works[ae] += dt * np.stack([(aero[E] * v_mid).sum(-1), (thrust[E] * v_mid).sum(-1), -damper * rate,
                                             ((-tension[E][:, None] * e[E]) * pv[E]).sum(-1)], axis=1)
            self.rope_J[ae] += dt * force[E]
            self.load_J[ae] += dt * F_load
        x = self.x[a]
        x_new = x + dt * self.v[a]
        crossing = (self.captured[a] == -1) & (x[:, 0] - P[:, 0] < 0) & (0 <= x_new[:, 0] - P_new[:, 0])
        for j in np.flatnonzero(crossing):
            self._crossing(a[j], k, P[j], P_new[j], x[j], x_new[j])
        self.x[a] = x_new

    def _crossing(self, i: int, k: int, P, P_new, x, x_new) -> None:
        """CaughtUav._cross for run i."""
        w = self.window[i]
        f = (P[0] - x[0]) / ((x_new[0] - x[0]) - (P_new[0] - P[0]))
        hook, rp = x + f * (x_new - x), P + f * (P_new - P)
        lat, ver = hook[1] - rp[1], rp[2] - hook[2]
        t_cross = (k + f) * self.dt
        if abs(lat) <= w[0] and abs(ver) <= w[1]:
            self.captured[i], self.engaged[i], self.t_engage[i] = 1, True, t_cross
            return
        side = ("lateral", lat, w[0], "mission.rope_span_m / 2") if abs(lat) > w[0] \
            else ("vertical", ver, w[1], "mission.hook_height_m / 2")
        self.captured[i], self.why[i] = 0, (f"missed: the hook crossed the rope plane at t = {t_cross:.4g} s "
                                            f"with a {side[0]} offset {side[1]:.4g} m from P, outside the "
                                            f"hook window +-{side[2]:.4g} m ({side[3]})")

    def record(self, i: int, kept: int) -> CatchRecord:
        captured, why = bool(self.captured[i] == 1), self.why[i]
        if self.captured[i] == -1:
            why = "the hook never reached the rope plane within the run"
        c = self.c[i]
        series = {name: v[i, :kept] for name, v in self.series.items()}
        t_engage = None if np.isnan(self.t_engage[i]) else float(self.t_engage[i])
        return CatchRecord(self.rope[i, :kept], self.pos[i, :kept], c.mass_kg, captured, why, t_engage,
                           self.rope_J[i], self.load_J[i], c.mass_kg * (self.v[i] - self.v_approach[i]), **series,
                           uav_model=c.uav_model, hook_contact=c.hook_contact, uav_cg_m=self.pos[i, :kept])


def _integrate(preps: Sequence[PreparedCapture]) -> list[CaptureResult]:
    """The runs ``preps`` (one model, one duration) integrated together: :func:`.loop.simulate`'s loop, batched."""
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
    # the series (the single run's RunSeries, over runs)
    P_s, rod_s, fB_s = np.full((R, n + 1, 3), np.nan), np.full((R, n + 1), np.nan), np.full((R, n + 1, 3), np.nan)
    tA_s, tB_s, L0_s = (np.full((R, n + 1, 4), np.nan) for _ in range(3))
    snap_at = node_snapshot_indices(n + 1)
    snap_of = {int(k): j for j, k in enumerate(snap_at)}
    nodes = None
    success, reason, kept = np.ones(R, bool), [""] * R, np.zeros(R, int)
    a = np.arange(R)  # the runs still going

    def fail(rows, whys):
        nonlocal a
        for i, w in zip(rows, whys):
            success[i], reason[i] = False, w
        a = a[~np.isin(a, rows)]

    # The cables settle with B held: on the quasi-static cables a fixed point (B's velocity and the winches' rates
    # 0, the expansion at its anchor: the same loads every step), so one step stands for all n_settle of the
    # single run (each of which repeats it exactly)
    for j in range(min(n_settle, 1)):
        whys = cables.advance(cables.B[a], dt, a)
        if whys:
            fail(a[list(whys)], [f"blew up at t = {dt - n_settle * dt:.6g} s (the cables settling, B held, before the "
                                 f"release at t = 0): {w}" for w in whys.values()])
    engine_time = time.perf_counter() - t_engine
    breaking = model.robot.breaking_strength_N
    limit = 100.0 * np.maximum(max(breaking if np.isfinite(breaking) else 0.0, 1.0),
                               np.abs(cables.force_B_N).sum(axis=(1, 2)))
    strip = model.rod_aerodynamic_damping == "strip"
    V = np.asarray(model.airflow_mps, float)
    for k in range(n + 1):
        if not a.size:
            break
        P = length[a, None] * u[a]
        fB = cables.force_B_N[a]
        P_s[a, k], tA_s[a, k], tB_s[a, k], rod_s[a, k] = P, cables.tension_A_N[a], cables.tension_B_N[a], length[a]
        fB_s[a, k], L0_s[a, k] = fB.sum(1), cables.L0[a]
        if k in snap_of:
            dr = cables.nodes(a)
            if nodes is None:
                nodes = np.full((R, snap_at.size) + dr.shape[1:], np.nan)
            nodes[a, snap_of[k]] = dr
        kept[a] = k + 1
        whys = uav.observe(a, k, P, omega[a], u[a])
        big = np.abs(fB).max(axis=(1, 2))
        blown = ~(np.all(np.isfinite(fB), axis=(1, 2)) & (big < limit[a]))
        ends = [(i, f"stopped at t = {k * dt:.6g} s: {w}") for i, w in whys.items()]
        ends += [(int(i), f"blew up at t = {k * dt:.6g} s: a cable end force reached {big[i]:.3g} N (limit "
                          f"{limit[a][i]:.3g} N)") for i in np.flatnonzero(blown) if i not in whys]
        if ends:
            go = np.ones(len(a), bool)
            go[[i for i, _ in ends]] = False
            rows = a[[i for i, _ in ends]]
            fail(rows, [w for _, w in ends])
            uav._rope = tuple(x[go] for x in uav._rope)
            P, fB = P[go], fB[go]
        if k == n or not a.size:
            break
        # the step: the moment of the cables, the rod's loads, the strip theory and the rope at P; the rod; the UAV
        ua, wa, La = u[a], omega[a], length[a]
        loads = rod_loads(P, model.robot.rod)
        M = _cross(lever[a, None] * ua, fB.sum(1)) + loads.moment
        if strip:
            moving = wa.any(axis=1)
            if moving.any():
                kk = strip_coefficients(loads.F_w, ua, La, V)
                M = M + np.where(moving[:, None], strip_moments(kk, ua, wa, La, V), 0.0)
        M = M + _cross(P, uav.force_on_rod())
        Ia = inertia[a]
        Mn = M - (M * ua).sum(-1)[:, None] * ua
        w_new = (Ia[:, None] * wa + dt * Mn) / Ia[:, None]
        u_new = rotate_many(ua, w_new * dt)
        u_new /= np.sqrt((u_new * u_new).sum(-1))[:, None]
        omega[a], u[a] = w_new, u_new
        uav.advance(a, k, P, La[:, None] * u_new)
        t0 = time.perf_counter()
        whys = cables.advance(lever[a, None] * u_new, dt, a)
        engine_time += time.perf_counter() - t0
        if whys:
            fail(a[list(whys)], [f"blew up at t = {(k + 1) * dt:.6g} s: {w}" for w in whys.values()])
    wall = (time.perf_counter() - wall0) / R
    out = []
    for i, p in enumerate(preps):
        rec = RunSeries.of(np.arange(n + 1) * dt, P_s[i], rod_s[i], tA_s[i], tB_s[i], L0_s[i], np.zeros((n + 1, 4)),
                           fB_s[i], None if nodes is None else nodes[i], int(kept[i]))
        r = series_result(model, rec, s0[i], bool(success[i]), reason[i], (uav.record(i, int(kept[i])),),
                          engine_dt_s=dt, version=f"aircdpr {__version__}", description=QuasiStaticEngine.description,
                          wall_s=wall, engine_time_s=engine_time / R)
        out.append(p.finish(r))
    return out
