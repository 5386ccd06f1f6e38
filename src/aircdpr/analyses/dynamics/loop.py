"""The coupling loop: the rod about O (:mod:`.rod_motion`) and the cables of a cable engine
(:mod:`.engine`) advanced together, with the actors that act at P and on the winches.

Each coupling step dt: every actor observes the sample (and records its own series); impulses at P
change the rod's angular momentum; the moment of the cables' force at B, of the rod's loads and of
the actors' forces at P gives omega, then u (symplectic Euler); the actors advance their own states
with the rod's new pose; the winches' lengths and rates are set and the engine is stepped with B
moving at the constant velocity that lands it on the new B, which returns the end loads at the end
of the step. Before the release the cables settle for ``capture.settle_s`` with B held. The loop
knows no scenario: a scenario is the set of actors it is given (:mod:`.scenarios`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .carrier import CarrierRecord
from .engine import CableEngine, CableEngineError, EndLoads, EngineFactory
from .model import CaptureModel, check_number, settling_steps
from .moordyn_engine import MoorDynEngine
from .result import CaptureResult, Record
from .rod_motion import Rod, RodState
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    from collections.abc import Sequence

    from ...ground.progress import Progress

__all__ = ["simulate", "Actor", "Command", "RunStart", "RunStopped", "capture_steps", "settle_steps", "NODE_SNAPSHOTS",
           "node_snapshot_indices", "RunSeries", "series_result"]

_PROGRESS_EVERY = 100  # coupling steps between progress calls
NODE_SNAPSHOTS = 300  # cable shapes kept per run (the animation's frames: output.capture.ANIMATION_FRAMES)


def node_snapshot_indices(n: int, snapshots: int = NODE_SNAPSHOTS) -> np.ndarray:
    """The samples of an n-sample run at which the cables' node positions are kept: ``snapshots``
    evenly spread, the first and last included."""
    return np.unique(np.linspace(0, n - 1, min(snapshots, n)).round().astype(int))


def settle_steps(model: CaptureModel) -> int:
    """Coupling steps the cables settle with B held before the release (:func:`.model.settling_steps`)."""
    return settling_steps(model.settle_s, model.coupling_dt_s)


def capture_steps(model: CaptureModel, duration_s: float) -> int:
    """Coupling steps of a run (settling included): the ``progress`` total of :func:`simulate`."""
    return settle_steps(model) + int(round(duration_s / model.coupling_dt_s))


class Command(NamedTuple):
    """What an actor commands over one step: the winches' unstretched lengths (4,) [m] at its start
    and end (the engine ramps them linearly), the rod's length |OP| [m] at its end; None: not this."""

    L0_from_m: np.ndarray | None = None
    L0_to_m: np.ndarray | None = None
    rod_length_m: float | None = None


# a NamedTuple's constructor is made in no module: this one's, so its annotations (strings here)
# resolve to this module's names (for pdoc and inspect.getmodule; docs/build_api.py)
Command.__new__.__module__ = __name__


@dataclass(frozen=True)
class RunStart:
    """What an actor may check and size its series on: the ``model``, the held lengths ``L0_m`` (4,),
    the rod at the release ``rod`` (at rest), ``steps`` n (samples 0..n), ``dt_s``, ``duration_s``."""

    model: CaptureModel
    L0_m: np.ndarray
    rod: RodState
    steps: int
    dt_s: float
    duration_s: float


class Actor:
    """Something the loop calls each step: acting at P, on the winches or on the rod's length, or
    only watching; it records its own series and hands them over as a :class:`Record`.

    ``commands``: what it commands ("winches", "rod"): one actor each at most. The loop calls
    :meth:`start` once before the run (check the run, raise ValueError naming the option; size the
    series), then per sample k :meth:`observe`, and per step from k :meth:`impulse`, :meth:`force`,
    :meth:`command` (at the state ``s`` of sample k) and :meth:`advance` (with the rod's new state);
    :meth:`record` at the end with the number of samples kept. Every hook does nothing by default."""

    commands: frozenset = frozenset()

    def start(self, run: RunStart) -> None:
        pass

    def shortest_lengths(self, L0_m: np.ndarray) -> np.ndarray:
        """The shortest unstretched lengths (4,) of the run given ``L0_m`` (an engine may size its step on them)."""
        return L0_m

    def observe(self, k: int, s: RodState, cables: CableEngine) -> None:
        pass

    def impulse(self, k: int, s: RodState) -> np.ndarray | None:
        """An impulse (3,) [N s] at P at the start of the step (None: none)."""
        return None

    def force(self, k: int, s: RodState) -> np.ndarray | None:
        """The force (3,) [N] on P over the step, from the sample's state (None: none)."""
        return None

    def command(self, k: int, s: RodState) -> Command | None:
        return None

    def advance(self, k: int, s: RodState, s_new: RodState) -> None:
        pass

    def record(self, kept: int) -> Record | None:
        return None


class RunStopped(Exception):
    """Raised by an actor (in :meth:`Actor.observe` or :meth:`Actor.advance`) whose state has left what
    its model represents (e.g. a caught UAV beyond its linear aerodynamics): the run stops there with
    success False and the reason "stopped at t = ...: <the message>", its series ending at that sample."""


class _Blowup(Exception):
    """The cable engine failed before the rod was released."""


class RunSeries:
    """The common series of a run of ``n`` steps (n + 1 samples), recorded per sample (:meth:`sample`)
    and made a :class:`CaptureResult` by :func:`series_result`."""

    def __init__(self, n: int):
        self.time_s, self.P, self.rod = np.full(n + 1, np.nan), np.full((n + 1, 3), np.nan), np.full(n + 1, np.nan)
        self.tA, self.tB, self.L0 = (np.full((n + 1, 4), np.nan) for _ in range(3))
        self.reel, self.fB = np.zeros((n + 1, 4)), np.full((n + 1, 3), np.nan)
        self.snap_at = node_snapshot_indices(n + 1)
        self.snap_of = {int(k): j for j, k in enumerate(self.snap_at)}
        self.nodes = None
        self.kept = 0

    @classmethod
    def of(cls, time_s: np.ndarray, P: np.ndarray, rod: np.ndarray, tA: np.ndarray, tB: np.ndarray, L0: np.ndarray,
           reel: np.ndarray, fB: np.ndarray, nodes: np.ndarray | None, kept: int) -> "RunSeries":
        """The series of a run recorded elsewhere (a batch's run): the arrays (n + 1, ...), the nodes at
        :func:`node_snapshot_indices` (None: none), the samples kept."""
        rec = cls.__new__(cls)
        rec.time_s, rec.P, rec.rod, rec.tA, rec.tB, rec.L0, rec.reel, rec.fB = time_s, P, rod, tA, tB, L0, reel, fB
        rec.snap_at = node_snapshot_indices(time_s.size)
        rec.snap_of = {int(k): j for j, k in enumerate(rec.snap_at)}
        rec.nodes, rec.kept = nodes, kept
        return rec

    def sample(self, k: int, dt: float, s: RodState, loads: EndLoads, cables: CableEngine) -> None:
        self.time_s[k], self.P[k], self.tA[k], self.tB[k] = k * dt, s.P_m, loads.tension_A_N, loads.tension_B_N
        self.rod[k] = s.length_m
        self.fB[k] = loads.force_B_N.sum(0)
        if k in self.snap_of:  # the cables' shape, for the figures and the animation
            nodes = cables.nodes()
            if self.nodes is None:
                self.nodes = np.full((self.snap_at.size,) + nodes.shape, np.nan)
            self.nodes[self.snap_of[k]] = nodes
        self.L0[k] = cables.lengths()
        self.kept = k + 1


def _check(model: CaptureModel, L0, rod_length: float, duration_s: float, actors) -> np.ndarray:
    """The run's own inputs (ValueError naming them), and one actor at most commanding each thing."""
    L0 = np.asarray(L0, float).reshape(4)
    if not np.all(np.isfinite(L0)) or np.any(L0 <= 0):
        raise ValueError(f"L0: unstretched lengths must be finite and > 0, got {L0}")
    if not (np.isfinite(rod_length) and rod_length > model.robot.pb_m):
        raise ValueError(f"rod_length: must be finite and longer than |PB| = {model.robot.pb_m} m, got {rod_length}")
    check_number("duration_s", duration_s)
    for what in ("winches", "rod"):
        if sum(what in a.commands for a in actors) > 1:
            raise ValueError(f"actors: more than one commands the {what}")
    return L0


def _settle(cables: CableEngine, s: RodState, n_settle: int, dt: float, progress) -> None:
    """The cables find their windy shape, B held at the release pose."""
    t = 0.0
    for j in range(n_settle):
        try:
            cables.advance(s.B_m, dt)
        except CableEngineError as err:
            raise _Blowup(f"blew up at t = {t + dt - n_settle * dt:.6g} s (the cables settling, B held, "
                          f"before the release at t = 0): {err}") from None
        t += dt
        if progress is not None and (j + 1) % _PROGRESS_EVERY == 0:
            progress(_PROGRESS_EVERY)
    if progress is not None and n_settle % _PROGRESS_EVERY:
        progress(n_settle % _PROGRESS_EVERY)


def _step(k: int, s: RodState, loads, rod: Rod, actors, cables: CableEngine, reel: np.ndarray, dt: float) -> RodState:
    """One coupling step from sample k: impulses, the moment, the commands, the rod, the actors, the cables."""
    for a in actors:
        J = a.impulse(k, s)
        if J is not None:
            s = rod.kick(s, J)
    F_P = None
    for a in actors:
        f = a.force(k, s)
        if f is not None:
            F_P = f if F_P is None else F_P + f
    M = rod.moment(s, loads.force_B_N.sum(0), F_P, airflow_mps=rod.model.airflow_at(k * dt))
    La = Lb = length_cmd = None
    for a in actors:
        c = a.command(k, s)
        if c is not None and c.L0_from_m is not None:
            La, Lb = c.L0_from_m, c.L0_to_m
        if c is not None and c.rod_length_m is not None:
            length_cmd = c.rod_length_m
    s_new = rod.step(s, M, length_cmd, dt)
    for a in actors:
        a.advance(k, s, s_new)
    if La is not None:
        rate = (Lb - La) / dt
        reel[k] = -rate  # reeling in (cable shortening) is positive
        cables.set_lengths(La, rate)
    cables.advance(s_new.B_m, dt)
    return s_new


def _run(cables: CableEngine, rod: Rod, s: RodState, actors, rec: RunSeries, n: int, dt: float,
         progress) -> tuple[bool, str]:
    """The run after the release: (success, reason); the series recorded up to where it stopped."""
    loads = cables.end_loads()
    breaking = rod.model.robot.breaking_strength_N
    limit = 100.0 * max(breaking if np.isfinite(breaking) else 0.0, float(np.abs(loads.force_B_N).sum()), 1.0)
    for k in range(n + 1):
        rec.sample(k, dt, s, loads, cables)
        try:
            for a in actors:
                a.observe(k, s, cables)
        except RunStopped as why:
            return False, f"stopped at t = {k * dt:.6g} s: {why}"
        fB = loads.force_B_N
        if not (np.all(np.isfinite(fB)) and np.abs(fB).max() < limit):
            return False, (f"blew up at t = {k * dt:.6g} s: a cable end force reached {np.abs(fB).max():.3g} N "
                           f"(limit {limit:.3g} N)")
        if k == n:
            break
        try:
            s = _step(k, s, loads, rod, actors, cables, rec.reel, dt)
        except CableEngineError as err:
            return False, f"blew up at t = {(k + 1) * dt:.6g} s: {err}"
        except RunStopped as why:
            return False, f"stopped at t = {k * dt:.6g} s (in the step to {(k + 1) * dt:.6g} s): {why}"
        loads = cables.end_loads()
        if progress is not None and (k + 1) % _PROGRESS_EVERY == 0:
            progress(_PROGRESS_EVERY)
    return True, ""


def simulate(model: CaptureModel, L0: np.ndarray, rod_length: float, u0: np.ndarray, duration_s: float,
             actors: Sequence[Actor] = (), *, t_B_N: np.ndarray | None = None,
             engine: EngineFactory = MoorDynEngine, progress: Progress | None = None) -> CaptureResult:
    """Coupled simulation: cables of unstretched lengths ``L0`` (4,) [m] held by the winches, a rod
    of length ``rod_length`` [m] released at rest along ``u0`` (3,) after the cables have settled
    for ``model.settle_s`` with B held, for ``duration_s`` [s], with the ``actors`` (:class:`Actor`:
    an impulse, a caught UAV, a winch or rod-length command, an energy record...). ``t_B_N`` (4, 3)
    [N]: start the cables from their exact static profiles under these end forces (None: from the
    engine's own initial shape). ``engine``: the cable engine's factory
    (:class:`~aircdpr.analyses.dynamics.engine.EngineFactory`; a class implementing the interface is one).
    ``progress(n)`` is called after n more
    coupling steps (settling included: :func:`capture_steps`). A run that blows up, or whose actor
    raises :class:`RunStopped`, stops there with success False and the reason; its series end at the last sample recorded. The result's
    ``scenario`` is '' (:func:`aircdpr.analyses.dynamics.run_capture` names it)."""
    L0 = _check(model, L0, rod_length, duration_s, actors)
    rod = Rod(model)
    s0 = rod.at_rest(rod_length, u0)
    dt, n, n_settle = model.coupling_dt_s, int(round(duration_s / model.coupling_dt_s)), settle_steps(model)
    run = RunStart(model, L0, s0, n, dt, float(duration_s))
    L0_min = L0
    for a in actors:
        a.start(run)
        L0_min = a.shortest_lengths(L0_min)
    rec = RunSeries(n)
    wall0 = time.perf_counter()
    with engine(model, L0, s0.B_m, t_B_N, L0_min, duration_s=float(duration_s)) as cables:
        try:
            _settle(cables, s0, n_settle, dt, progress)
            success, reason = _run(cables, rod, s0, actors, rec, n, dt, progress)
        except _Blowup as why:
            success, reason = False, str(why)
        engine_dt, version, what, engine_time = cables.dt_s, cables.version, cables.description, cables.compute_time_s
        name = getattr(cables, "name", "")
    if progress is not None and n % _PROGRESS_EVERY:
        progress(n % _PROGRESS_EVERY)
    records = tuple(r for a in actors if (r := a.record(rec.kept)) is not None)
    return series_result(model, rec, s0, success, reason, records, engine_dt_s=engine_dt, version=version,
                         description=what, wall_s=time.perf_counter() - wall0, engine_time_s=engine_time, name=name)


def series_result(model: CaptureModel, rec: RunSeries, s0: RodState, success: bool, reason: str,
                  records: tuple[Record, ...], *, engine_dt_s: float, version: str, description: str, wall_s: float,
                  engine_time_s: float, name: str = "") -> CaptureResult:
    """The :class:`CaptureResult` of a run's series ``rec`` (up to the samples kept), released at ``s0``, with the
    actors' ``records`` (the carrier's added) and the engine's step, version and description, the run's wall
    time and the engine's share of it (scenario '': :func:`aircdpr.analyses.dynamics.run_capture` names it)."""
    dt, n_settle = model.coupling_dt_s, settle_steps(model)
    keep = slice(0, rec.kept)
    kept_snaps = rec.snap_at < rec.kept
    nodes = rec.nodes[kept_snaps] if rec.nodes is not None else np.full((0, 4, 0, 3), np.nan)
    records = tuple(records) + (CarrierRecord(model.carrier),)
    return CaptureResult("", rec.time_s[keep], rec.P[keep], rec.tA[keep], rec.tB[keep], rec.L0[keep], rec.reel[keep],
                         rec.tA[keep] * rec.reel[keep], success, reason, s0.length_m, s0.inertia_kg_m2,
                         model.segments, dt, engine_dt_s, n_settle * dt, version, wall_s,
                         engine_time_s, description, records, breaking_strength_N=model.robot.breaking_strength_N,
                         cable_force_B_N=rec.fB[keep], rod_length_series_m=rec.rod[keep],
                         node_sample_index=rec.snap_at[kept_snaps], cable_nodes_m=nodes, engine=name)
