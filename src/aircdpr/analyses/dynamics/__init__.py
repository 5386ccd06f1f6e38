"""Capture dynamics in time: the four cables on a cable engine (MoorDyn), the rod about O
integrated here, and what acts at P and on the winches, scenario by scenario.

Where each part lives:

* :mod:`.engine` -- the cable engine interface (:class:`CableEngine`, :class:`EngineFactory`): set
  the unstretched lengths and their rates, move B over a step and advance, the force on B and the
  tensions at both ends, node positions and energy when asked;
* :mod:`.moordyn_engine` -- :class:`MoorDynEngine`, its implementation on MoorDyn, with every MoorDyn
  detail and quirk (input file, frames, the airflow as a current, the buoyancy fix, dtM from the axial
  wave speed, the exact static shapes as its initial state, the reference leaks, silenced output,
  blow-up detection);
* :mod:`.model` -- :class:`CaptureModel` from the parameters, the rod-step limit;
* :mod:`.carrier` -- the carrier's motion in the body frame: the load factor (:func:`apparent_params`),
  the 1-cos gust (:func:`gust_1cos`), Dryden turbulence (:class:`DrydenSeries`), the airflow in time
  (:class:`Airflow`, :meth:`CaptureModel.airflow_at`) and the run's record of them (:class:`CarrierRecord`);
* :mod:`.rod_motion` -- the rod about O: inertia, the Appendix A loads at the pose, the telescopic
  drive, its symplectic Euler step;
* :mod:`.loop` -- :func:`simulate`, the coupling loop (it knows no scenario), and the
  :class:`Actor` interface of what it calls each step;
* :mod:`.actors`, :mod:`.catch` -- the actors: an impulse at P (:class:`ImpulseAt`), the winch
  commands (:class:`WinchSchedule`, :class:`PathControl`), the rod's length command
  (:class:`RodLengthSchedule`), the caught UAV and its rope (:class:`CaughtUav`), the cables' energy
  (:class:`CableEnergy`); each records its own series (a :class:`Record`);
* :mod:`.control` -- the commands themselves: :func:`winch_move`, :func:`straight_path`,
  :func:`sampled_path`, :class:`WinchController`, :func:`move_controller`, :func:`track_controller`;
* :mod:`.setup` -- a run's inputs and release (:class:`CaptureSetup`, :class:`CaptureStart`, :class:`Plan`), the
  statics of many runs at once; :mod:`.engines` -- the engines by name (:data:`ENGINES`, :func:`engine_factory`);
* :mod:`.quasi_static_engine`, :mod:`.quasi_static_kernel` -- :class:`QuasiStaticEngine`, the cables in their exact
  static shapes (compiled); :mod:`.batch`, :mod:`.batch_kernel` -- many catches at once; :mod:`.fidelity` -- the
  quasi-static engine's range of validity;
* :mod:`.scenarios` -- :class:`Hold`, :class:`Impulse`, :class:`Catch`, :class:`Move`,
  :class:`Track` (frozen, each checking its own fields; the table :data:`SCENARIOS`) and the entry
  point :func:`run_capture` (:func:`prepare_capture`: its checks without the run);
* :mod:`.result` -- :class:`CaptureResult`: the common series plus each record, ``success`` /
  ``reason``, :meth:`~CaptureResult.summary` (capture.json's figures),
  :meth:`~CaptureResult.to_xarray` (capture.nc); :func:`ring_down_frequencies`.

The cables are computed by the engine from the anchors A_i to one attachment point B = (|OP| - |PB|) u
on the rod; each coupling step the loop imposes B's motion on the engine and reads the cable forces
at B back. The rod's two rotational degrees of freedom about the spherical joint O are ours.
"""

from .actors import (CableEnergy, EnergyRecord, ImpulseAt, ImpulseRecord, PathControl, PathRecord,
                     RodLengthSchedule, WinchSchedule, check_impulse)
from .carrier import Airflow, Carrier, CarrierRecord, DrydenSeries, apparent_params, carrier_of, gust_1cos
from .catch import ROPE_STEP_FRACTION, CatchModel, CatchRecord, CaughtUav, catch_model
from .control import (WinchController, check_path, move_controller, sampled_path, straight_path, track_controller,
                      winch_move)
from .engine import CableEngine, CableEngineError, EndLoads, EngineFactory
from .loop import (NODE_SNAPSHOTS, Actor, Command, RunStart, RunStopped, capture_steps, node_snapshot_indices,
                   settle_steps, simulate)
from .model import (ROD_STEP_FRACTION, CaptureModel, capture_model, check_number, check_rod_step, settling_steps,
                    with_arguments)
from .moordyn_engine import (DEPTH_M, WATER_DEPTH_M, MoorDynEngine, check_work, from_moordyn, moordyn_dt,
                             moordyn_mass_per_length, moordyn_version, to_moordyn, write_moordyn_input)
from .result import CaptureResult, Record, ring_down_frequencies
from .rod_motion import Rod, RodState
from .scenarios import (SCENARIOS, Catch, Hold, Impulse, Move, PreparedCapture, Scenario, Track, as_scenario,
                        check_times, prepare_capture, prepare_captures, run_capture)
from .engines import ENGINES, engine_factory
from .setup import CaptureSetup, CaptureStart, Plan

__all__ = [
    # the cable engine
    "CableEngine", "EngineFactory", "EndLoads", "CableEngineError", "MoorDynEngine", "DEPTH_M", "WATER_DEPTH_M",
    "to_moordyn", "from_moordyn", "moordyn_version", "moordyn_dt", "moordyn_mass_per_length", "write_moordyn_input",
    "check_work",
    # the model, the rod, the loop
    "CaptureModel", "capture_model", "with_arguments", "check_number", "check_rod_step", "ROD_STEP_FRACTION", "Rod",
    "RodState", "settling_steps",
    # the carrier's motion
    "Carrier", "carrier_of", "apparent_params", "gust_1cos", "DrydenSeries", "Airflow", "CarrierRecord",
    "simulate", "Actor", "Command", "RunStart", "RunStopped", "capture_steps", "settle_steps", "NODE_SNAPSHOTS",
    "node_snapshot_indices",
    # the actors and their records
    "ImpulseAt", "ImpulseRecord", "check_impulse", "WinchSchedule", "RodLengthSchedule", "PathControl", "PathRecord", "CableEnergy",
    "EnergyRecord", "CatchModel", "catch_model", "ROPE_STEP_FRACTION", "CaughtUav", "CatchRecord",
    # the commands
    "winch_move", "straight_path", "sampled_path", "WinchController", "move_controller", "track_controller",
    "check_path",
    # scenarios, the entry point, the result
    "Scenario", "Hold", "Impulse", "Catch", "Move", "Track", "SCENARIOS", "as_scenario", "CaptureSetup",
    "CaptureStart", "Plan", "PreparedCapture", "prepare_capture", "prepare_captures", "run_capture", "check_times",
    "ENGINES", "engine_factory", "CaptureResult",
    "Record",
    "ring_down_frequencies",
]
