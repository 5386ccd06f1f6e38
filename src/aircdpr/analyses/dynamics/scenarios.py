"""Scenarios as frozen objects and the one entry point :func:`run_capture`.

A scenario checks its own fields when made, and is planned against one run
(:meth:`Scenario.plan`): its checks against the point, CTLL and duration, the actors it puts into
the coupling loop, and the static pose the run should settle at. Every scenario starts the same way:
the winches hold the inverse-statics L0 (:func:`aircdpr.kernels.statics.tension_distribution`) of the
commanded point, the rod is released at rest at the forward-statics pose on the exact cable model
(:func:`aircdpr.kernels.statics.forward_statics`, ``cable_model="exact"``, started from the commanded
point), the cables in their exact static shapes. Adding a scenario: a new class here (or in its own
module) and its entry in :data:`SCENARIOS`.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ...ground import door
from ...kernels.load import UavModel, uav_load_N, uav_model
from ...ground.params import Params
from ...kernels.statics import forward_statics, tension_distribution
from .actors import ImpulseAt, PathControl, check_impulse
from .catch import CaughtUav, catch_model
from .control import WinchController, check_path, move_controller, track_controller
from .engine import EngineFactory
from .fidelity import fidelity_of, pose_frequency_Hz, warn_outside
from .loop import capture_steps, simulate
from .margins import MarginLimits, capture_margins
from .model import check_number
from .engines import ENGINES, batched, engine_factory
from .quasi_static_engine import QuasiStaticEngine, check_steady
from .result import SLACK_N, CaptureResult
from .setup import CaptureSetup, CaptureStart, Plan, common_inputs, release_many, run_setup
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    from collections.abc import Sequence

    from ...ground.progress import Progress

__all__ = ["Scenario", "Hold", "Impulse", "Catch", "Move", "Track", "SCENARIOS", "as_scenario", "CaptureSetup",
           "CaptureStart", "Plan", "PreparedCapture", "prepare_capture", "prepare_captures", "run_capture", "check_times",
           "ENGINES", "engine_factory", "batched"]


class Scenario:
    """A capture scenario (a frozen dataclass subclass): ``name`` and :meth:`plan`."""

    name: ClassVar[str] = ""

    def plan(self, setup: CaptureSetup) -> Plan:
        """Check the scenario against the run (ValueError naming the option) and plan it."""
        raise NotImplementedError


def _vector(value, n: int, name: str) -> tuple[float, ...]:
    v = np.asarray(value, float)
    if v.size != n or not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: {n} finite components expected, got {value!r}")
    return tuple(float(x) for x in v.reshape(n))


@dataclass(frozen=True)
class Hold(Scenario):
    """The winches hold the lengths; the rod is released and stays (the check of the model)."""

    name: ClassVar[str] = "hold"

    def plan(self, setup: CaptureSetup) -> Plan:
        return Plan()


@dataclass(frozen=True)
class Impulse(Scenario):
    """An impulse ``impulse_Ns`` (3,) [N s] strikes P at ``time_s`` [s] after the release (None:
    ``capture.impulse_time_s``)."""

    name: ClassVar[str] = "impulse"
    impulse_Ns: tuple | None = None
    time_s: float | None = None

    def __post_init__(self):
        if self.impulse_Ns is None:
            raise ValueError("impulse: the impulse scenario needs an impulse IX,IY,IZ [N s]")
        object.__setattr__(self, "impulse_Ns", _vector(self.impulse_Ns, 3, "impulse"))
        if self.time_s is not None:
            check_number("impulse_time_s", self.time_s, strict=False)

    def plan(self, setup: CaptureSetup) -> Plan:
        if self.time_s is None:
            check_times(setup.params, self.name, setup.duration_s)
        elif self.time_s >= setup.duration_s:
            raise ValueError(f"duration: {setup.duration_s:g} s ends before the impulse's time = {self.time_s:g} s")
        t = setup.params.capture.impulse_time_s if self.time_s is None else self.time_s

        def at_release(start: CaptureStart) -> None:  # the bound needs the release pose
            check_impulse(setup.model, start.pose, start.rod_length_m, self.impulse_Ns)

        return Plan((ImpulseAt(self.impulse_Ns, t),), at_release)


@dataclass(frozen=True)
class Catch(Scenario):
    """A UAV flies into the blocking rope at P (:mod:`aircdpr.analyses.dynamics.catch`): ``uav`` its mass, lift
    fraction and drag area (None: ``[uav]``; the air and gravity are the run's), ``closing_speed_mps``
    (None: ``capture.closing_speed_mps``), its hook ``hook_offset_m`` (lateral, vertical) off P. The
    run settles towards the forward statics holding the UAV's load at P
    (:func:`aircdpr.kernels.load.uav_load_N`) if it is captured. The UAV's mass and the closing speed pass the
    rules of ``uav.mass_kg`` and ``capture.closing_speed_mps`` when planned (:func:`catch_model`)."""

    name: ClassVar[str] = "catch"
    uav: UavModel | None = None
    closing_speed_mps: float | None = None
    hook_offset_m: tuple = (0.0, 0.0)

    def __post_init__(self):
        if self.uav is not None:
            if not isinstance(self.uav, UavModel):
                raise TypeError(f"uav: expected a UavModel (aircdpr.kernels.load.uav_model), got {type(self.uav).__name__}")
        object.__setattr__(self, "hook_offset_m", _vector(self.hook_offset_m, 2, "hook_offset_m"))

    def plan(self, setup: CaptureSetup) -> Plan:
        params, model = setup.params, setup.model
        catch = catch_model(params, None if self.uav is None else self.uav.mass_kg, self.closing_speed_mps,
                            self.hook_offset_m)
        if self.uav is not None:
            catch = dataclasses.replace(catch, lift_fraction=self.uav.lift_fraction, drag_area_m2=self.uav.drag_area_m2)
        check_times(params, self.name, setup.duration_s)
        uav = dataclasses.replace(uav_model(params), mass_kg=catch.mass_kg, lift_fraction=catch.lift_fraction,
                                  drag_area_m2=catch.drag_area_m2)

        def check(start: CaptureStart) -> None:  # after the rod's step check (:func:`_release`), the rope's
            L = start.rod_length_m
            catch.check_step(model.coupling_dt_s, model.inertia(L) / L ** 2)

        def failure(reason: str) -> str:
            return (f"uav_load: {setup.point_m.tolist()} at ctll {setup.ctll_N} N cannot hold the UAV's load "
                    f"({catch.mass_kg:g} kg) on the exact cable model: {reason}")

        return Plan((CaughtUav(catch),), check, lambda r: bool(r.catch.captured), uav_load_N(uav), failure)


def _path_plan(setup: CaptureSetup, controller: WinchController, speed_mps: float) -> Plan:
    """The plan of a commanded path: the controller drives the winches and the rod; the run settles
    towards the forward statics (exact cable model) of the final feed-forward commands."""
    to = controller.path_m[-1]

    def held(start: CaptureStart):
        fw = forward_statics(np.array([float(np.linalg.norm(to))]), controller.L0_ff_m[-1][None], setup.model.robot,
                             start_P=to[None], cable_model="exact")
        if not fw.converged[0]:
            raise ValueError(f"to: {to.tolist()} at ctll {setup.ctll_N} N has no static pose on the exact cable model: "
                             f"{fw.reasons[0]}")
        return fw

    return Plan((PathControl(controller, speed_mps),), held)


@dataclass(frozen=True)
class Move(Scenario):
    """P driven from the point along the straight line to ``to_m`` (3,) [m] at ``speed_mps``
    (:func:`~aircdpr.analyses.dynamics.control.straight_path`, every point of it in the workspace) through a
    :class:`~aircdpr.analyses.dynamics.control.WinchController` (the winch limits of ``[capture]``,
    ``feedback_gain``: None ``capture.feedback_gain``), the rod's length following |P_c|."""

    name: ClassVar[str] = "move"
    to_m: tuple | None = None
    speed_mps: float | None = None
    feedback_gain: float | None = None

    def __post_init__(self):
        if self.to_m is None or self.speed_mps is None:
            raise ValueError("to: the move scenario needs a target --to X,Y,Z and a --speed")
        object.__setattr__(self, "to_m", _vector(self.to_m, 3, "to"))
        check_number("speed", self.speed_mps)
        if self.feedback_gain is not None:
            check_number("feedback_gain", self.feedback_gain, strict=False)

    def plan(self, setup: CaptureSetup) -> Plan:
        c = move_controller(setup.params, setup.point_m, self.to_m, self.speed_mps, float(setup.ctll_N),
                            setup.duration_s, self.feedback_gain, setup.compensated, setup.model.coupling_dt_s)
        return _path_plan(setup, c, float(self.speed_mps))


@dataclass(frozen=True, eq=False)
class Track(Scenario):
    """P driven along ``path`` = (t_s (m,), P_m (m, 3)), a time-stamped commanded path from the point
    (e.g. a mission run's tracker command, :func:`aircdpr.analyses.mission.commanded_path`), through the same
    controller (:func:`~aircdpr.analyses.dynamics.control.track_controller`); its record's ``move_to_m`` is
    the path's end and ``move_speed_mps`` its peak speed."""

    name: ClassVar[str] = "track"
    path: tuple | None = None
    feedback_gain: float | None = None

    def __post_init__(self):
        if self.path is None:
            raise ValueError("path: the track scenario needs a commanded path (t_s, P_m)")
        t, p = check_path(*self.path)
        t.setflags(write=False)
        p.setflags(write=False)
        object.__setattr__(self, "path", (t, p))
        if self.feedback_gain is not None:
            check_number("feedback_gain", self.feedback_gain, strict=False)

    def plan(self, setup: CaptureSetup) -> Plan:
        t, p = self.path
        c = track_controller(setup.params, setup.point_m, t, p, float(setup.ctll_N), setup.duration_s,
                             self.feedback_gain, setup.compensated, setup.model.coupling_dt_s)
        speed = 0.0 if t.size < 2 else float((np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(t)).max())
        return _path_plan(setup, c, speed)


SCENARIOS: dict[str, type[Scenario]] = {s.name: s for s in (Catch, Hold, Impulse, Move, Track)}


def as_scenario(scenario: Scenario | str) -> Scenario:
    """A :class:`Scenario`, or a scenario's name: that scenario with its default fields (those that
    need fields say so)."""
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, str):
        if scenario not in SCENARIOS:
            raise ValueError(f"scenario: unknown '{scenario}' ({'|'.join(SCENARIOS)})")
        return SCENARIOS[scenario]()
    raise TypeError(f"scenario: expected a Scenario or one of {'|'.join(SCENARIOS)}, got {type(scenario).__name__}")


@dataclass(frozen=True)
class PreparedCapture:
    """A capture checked and planned, not yet run: :meth:`run` it (as often as wanted); ``held`` the
    static pose the plan settles at (None: the release pose); ``steps`` the coupling steps a run takes
    (settling included: the progress total)."""

    scenario: Scenario
    start: CaptureStart
    plan: Plan
    held: object

    @property
    def steps(self) -> int:
        return capture_steps(self.start.setup.model, self.start.setup.duration_s)

    def run(self, engine: EngineFactory | str | None = None, progress: Progress | None = None) -> CaptureResult:
        """The coupled run on the cable ``engine`` (:func:`run_capture`'s), ``progress(n)`` after n more steps."""
        st, setup = self.start, self.start.setup
        fast = engine is None or isinstance(engine, str)
        name, engine = engine_factory(engine, setup.params)
        if name == QuasiStaticEngine.name:
            check_steady(setup.model)
            if fast and batched(self):
                from .batch import run_prepared  # the compiled steps: imported (numba) only when used
                return run_prepared([self], progress)[0]
        actors = copy.deepcopy(self.plan.actors)  # actors are stateful: a fresh set per run
        pose = st.pose
        r = simulate(setup.model, st.L0_m, st.rod_length_m, pose.P_m[0], setup.duration_s, actors,
                     t_B_N=pose.t_B_N[0], engine=engine, progress=progress)
        return self.finish(r)

    def finish(self, r: CaptureResult) -> CaptureResult:
        """The capture's result from the loop's ``r`` (:func:`simulate`'s, or a batch's run): the scenario, the
        point, the CTLL, the static pose it settles at, T_max and the margins."""
        st, setup = self.start, self.start.setup
        static = st.pose
        if self.held is not None and (self.plan.held_if is None or self.plan.held_if(r)):
            static = self.held
        params = setup.params
        limit = {} if params.analysis is None else {"tension_limit_N": float(params.tension_limit_N)}
        r = dataclasses.replace(r, scenario=self.scenario.name, point_m=setup.point_m, ctll_N=float(setup.ctll_N),
                                static_P_m=static.P_m[0], static_tension_B_N=np.linalg.norm(static.t_B_N[0], axis=1),
                                **limit)
        if not r.time_s.size:
            return r
        cap = params.capture
        limits = MarginLimits(r.tension_limit_N, r.breaking_strength_N, SLACK_N, float(setup.ctll_N),
                              cap.strike_clearance_m, cap.platform_clearance_m)
        fidelity = None
        if r.engine == QuasiStaticEngine.name:  # its range of validity, the rod's frequency at the release pose
            try:
                f_rod = pose_frequency_Hz(setup.model, st.pose, st.L0_m)
            except ValueError:
                f_rod = float("nan")  # no underdamped modes at the pose: out of the measured range
            fidelity = fidelity_of(r, setup.model, rod_frequency=f_rod)
        return dataclasses.replace(r, margins=capture_margins(r, setup.model, limits), fidelity=fidelity)


def check_times(params: Params, scenario: str, duration_s: float) -> None:
    """Refuse (ValueError naming ``duration``) a run of ``duration_s`` that ends before its event: the
    impulse at ``capture.impulse_time_s``, the hook crossing the rope at ``capture.catch_time_s``."""
    cap = params.capture
    for name, event, what in (("impulse", cap.impulse_time_s, "the impulse at capture.impulse_time_s"),
                              ("catch", cap.catch_time_s, "the hook crosses the rope at capture.catch_time_s")):
        if scenario == name and event >= duration_s:
            raise ValueError(f"duration: {duration_s:g} s ends before {what} = {event:g} s")


def _door(params, point_m, ctll_N, duration_s, compensated, name: str) -> None:
    """The argument checks of :func:`run_capture` and :func:`prepare_capture` (their types; the values'
    rules are the parameters', in :func:`_setup`)."""
    door.expect(params, Params, "params", usage=f"{name}(params, scenario, *, point_m=None, ctll_N=None)")
    if point_m is not None:
        door.vector(point_m, "point_m", unit="m")
    if ctll_N is not None:
        door.number(ctll_N, "ctll_N", "N", several="one run each")
    if duration_s is not None:
        door.number(duration_s, "duration_s", "s")
    door.flag(compensated, "compensated")


def prepare_capture(params: Params, scenario: Scenario | str, *, point_m: Sequence[float] | None = None, ctll_N: float | None = None,
                    duration_s: float | None = None, compensated: bool = False) -> PreparedCapture:
    """Every check of :func:`run_capture` and its plan, without running (cheap: the statics of the
    point and the scenario's own). Raises ValueError naming the option on bad input."""
    _door(params, point_m, ctll_N, duration_s, compensated, "prepare_capture")
    return prepare_captures(params, [(scenario, point_m, ctll_N)], duration_s=duration_s, compensated=compensated)[0]


def prepare_captures(params: Params, runs: Sequence[tuple], *, duration_s: float | None = None,
                     compensated: bool = False) -> list[PreparedCapture]:
    """:func:`prepare_capture` of many runs (scenario, point_m, ctll_N) sharing ``params``, ``duration_s`` and
    ``compensated``, their statics solved together (the release poses in one forward statics, the poses held
    under a load in another): the same checks, the same plans. Raises ValueError naming the option (the first
    run that breaks a rule) before any work."""
    base, model = common_inputs(params, duration_s)
    if base.capture.engine == QuasiStaticEngine.name:  # before any work: what the engine cannot run
        check_steady(model)
    setups, scenarios = [], []
    for scenario, point_m, ctll_N in runs:
        if point_m is not None:
            door.vector(point_m, "point_m", unit="m")
        if ctll_N is not None:
            door.number(ctll_N, "ctll_N", "N", several="one run each")
        scenarios.append(as_scenario(scenario))
        setups.append(run_setup(base, model, point_m, ctll_N, compensated))
    plans = [sc.plan(st) for sc, st in zip(scenarios, setups)]
    starts = release_many(setups)
    held = [None if plan.at_release is None else plan.at_release(start) for plan, start in zip(plans, starts)]
    loaded = [j for j, plan in enumerate(plans) if plan.held_load_N is not None]
    if loaded:
        fw = forward_statics(np.array([starts[j].rod_length_m for j in loaded]), np.array([starts[j].L0_m for j in loaded]),
                             model.robot, start_P=np.array([starts[j].pose.P_m[0] for j in loaded]), cable_model="exact",
                             load_N=np.array([plans[j].held_load_N for j in loaded]))
        for k, j in enumerate(loaded):
            if not fw.converged[k]:
                raise ValueError(plans[j].held_failure(fw.reasons[k]))
            held[j] = fw.take(k)
    return [PreparedCapture(sc, start, plan, h) for sc, start, plan, h in zip(scenarios, starts, plans, held)]


def run_capture(params: Params, scenario: Scenario | str, *, point_m: Sequence[float] | None = None,
                ctll_N: float | None = None, duration_s: float | None = None, compensated: bool = False,
                engine: EngineFactory | str | None = None, progress: Progress | None = None,
                check_only: bool = False) -> CaptureResult | None:
    """A scenario (a :class:`Scenario`, or the name of one whose fields all default: "hold",
    "catch") at the commanded point ``point_m`` (default: the design's reference centre) and CTLL
    ``ctll_N`` (default ``design.reference_ctll_N``) for ``duration_s`` (default
    ``capture.duration_s``), the winches holding the inverse-statics L0 (``compensated``: the
    load-aware inverse), on the cable ``engine``: a name in :data:`ENGINES` ('moordyn', 'quasi-static'; None:
    ``capture.engine``) runs that engine's fastest path (the quasi-static engine's catch of a point UAV: its
    compiled batch of one run, :mod:`.batch`, each record the generic loop's to rounding), an
    :class:`EngineFactory` (a class: ``MoorDynEngine``, ``QuasiStaticEngine``) the generic loop
    (:func:`.loop.simulate`) on it; the numerics are ``[capture]``'s
    (``capture.segments``, ``capture.settle_s`` ...: ``params.replace`` to change them). The tension
    limit is T_max (``Params.tension_limit_N``). ``progress(n)`` after n more coupling steps. Bad
    input raises ValueError naming the option, before any run (:func:`prepare_capture`); ``check_only``:
    return None once those checks passed, without running."""
    _door(params, point_m, ctll_N, duration_s, compensated, "run_capture")
    door.flag(check_only, "check_only")
    prepared = prepare_capture(params, scenario, point_m=point_m, ctll_N=ctll_N, duration_s=duration_s,
                               compensated=compensated)
    if check_only:
        return None
    r = prepared.run(engine=engine, progress=progress)
    warn_outside([r])
    return r
