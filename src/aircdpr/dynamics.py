"""Capture dynamics in time: the four cables on MoorDyn, the rod integrated here.

The cable engine is MoorDyn (NREL's lumped-mass mooring dynamics, ``pip install moordyn``): four
lines from the fixed anchors A_i to one *coupled* point at B. The rod's two rotational degrees of
freedom about the spherical joint O are ours; each coupling step we impose B's motion on MoorDyn
and read the cable forces at B back.

Air instead of water (measured on MoorDyn 2.7.2, see docs/theory.md):

* the fluid density is the air density; the airflow is a uniform steady current (``Currents 1``
  with a ``current_profile.txt`` beside the input file);
* MoorDyn's normal drag 0.5 rho d Cd |v_n| v_n and axial drag 0.5 rho d pi CdAx |v_t| v_t are the
  paper's Eq. (4): Cd = c_n, CdAx = c_t; both act per unstretched length, like Eq. (8);
* MoorDyn subtracts the buoyancy rho (pi/4) d^2 g per length: the line's mass per length is raised
  by rho_air (pi/4) d^2 so that its net weight is rho_c A g (its inertia grows by 0.1 %);
* MoorDyn's z points up with the water surface at z = 0: the body frame (x forward, z down) maps
  to (x, -y, -z) with O placed :data:`DEPTH_M` below the surface, in water :data:`WATER_DEPTH_M` deep.

Quirks of 2.7.2 designed around: the ``dtM`` option of the input file is not applied (``GetDt``
of the C library reads 0 after ``Create``; the wrapper's ``GetDt`` returns None) so we call
``SetDt``; the default CFL step (0.5 of a segment's natural period) is beyond RK4's stability limit
for the axial modes, so dtM = ``axial_cfl`` x segment length / sqrt(EA / m); the default RK2 scheme
slowly blows up on barely damped transverse modes, so ``tScheme RK4``; the initial-condition
solver ignores currents and took seconds per line, so we skip it (``Init_NoIC``), load the exact
static cable shapes in the airflow as MoorDyn's state (:func:`_load_cable_shapes`) and let the
lumped model settle by time-stepping with B held (``capture.settle_s``); ``GetPointForce`` stays
zero for fixed points, so every end force is read from the line's end node (``GetLineNodeForce``).

The rod (slender, axisymmetric, no spin about its axis): angular momentum about O is I omega with
omega normal to u, so I d(omega)/dt = M - (M . u) u (the joint reacts the axial moment, Eq. 11)
and du/dt = omega x u. M = B x F_cables + M_w + M_mg: the Appendix A fits quasi-steady at the
instantaneous pose (:func:`aircdpr.rod.rod_loads`); I = I_O + m_ee |OP|^2, the rod's inertia about O
(:func:`aircdpr.rod.rod_inertia_kg_m2`) and the end-effector's mass ``robot.end_effector_mass_kg`` at
P, as in :func:`aircdpr.rod.natural_frequencies`. The end-effector's weight is not added: the statics
(:func:`aircdpr.rod.rod_loads`, the paper's M_mg fit) do not include it, and the dynamics keep to them
(an assumption: the paper's rod fit is taken as the weight moment of the whole moving assembly), so
a held rod rests at the forward-statics pose. No aerodynamic damping of the rod's own motion
(the fits know no rod speed: the damping comes from the cables' drag, which MoorDyn computes from
the relative velocity). Coupling: symplectic Euler -- omega from the force at the start of the
step, then u, then MoorDyn is stepped with B moving at the constant velocity that lands it on the
new B, which returns the force at the end of the step.

The catch (:class:`CatchModel`): the UAV a point mass at its hook, in equilibrium
at the closing speed until the hook crosses the rope plane at P within the ``[mission]`` hook
window; then drag and weight x (1 - lift_fraction) and the blocking rope (spring-damper with slack,
tension only, between P and the hook) act on it, the rope's force reversed at P on the rod (its
moment about O; the axial part goes into the rod and the joint). Same scheme and step as the rod
(a leapfrog: its energy error on the stiff rope is ~(omega dt)^2 / 8, its impulse exactly the
momentum change); a step longer than :data:`ROPE_STEP_FRACTION` sqrt(m / k) is refused. MoorDyn
has no energy output: the cables' energy is summed from its node states on request
(``record_cable_energy``), for the energy check.

The telescopic rod and the control: the rod's length |OP|
follows a command at most at ``capture.rod_speed_max_mps``, kinematically (the drive's radial force
goes into the joint), so B = (|OP| - |PB|) u moves radially and MoorDyn's coupled point with it; the
angular momentum I(|OP|) omega is carried across the change of inertia. A :class:`WinchController`
feeds forward the inverse-statics lengths along a commanded path (:func:`straight_path`), within
the winch speed and acceleration limits, with an optional PD correction of the path normal to the
rod (``capture.feedback_gain``, ``feedback_damping_s``).
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import importlib.metadata
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .load import uav_load_N, uav_model
from .params import (CAPTURE_NODE_SNAPSHOTS, Params, capture_work, capture_work_problem, check_ctll,
                     moordyn_line_mass_kg_m, moordyn_step_s, override, workspace_mask)
from .rod import mu_factor, natural_frequencies, rod_inertia_kg_m2, rod_loads
from .statics import RobotModel, forward_statics, robot_model, tension_distribution

__all__ = ["NODE_SNAPSHOTS", "node_snapshot_indices", "DEPTH_M", "WATER_DEPTH_M", "CaptureModel", "capture_model", "write_moordyn_input", "CaptureResult",
           "simulate", "ring_down_frequencies", "run_capture", "moordyn_version", "to_moordyn", "from_moordyn",
           "winch_move", "capture_steps", "CatchModel", "catch_model", "ROPE_STEP_FRACTION", "WinchController", "check_rod_step", "ROD_STEP_FRACTION",
           "check_impulse", "check_times", "with_arguments",
           "straight_path", "SCENARIOS", "sampled_path", "track_controller"]

DEPTH_M = 500.0  # O this far below MoorDyn's water surface: the whole robot stays far under it
WATER_DEPTH_M = 1000.0  # and far above its seabed (no contact forces)
_FLIP = np.array([1.0, -1.0, -1.0])  # body (x fwd, z down) <-> MoorDyn (z up), a proper rotation
SCENARIOS = ("catch", "hold", "impulse", "move", "track")
ROPE_STEP_FRACTION = 0.2  # the coupling step may be at most this fraction of sqrt(m / k) of the rope


def moordyn_version() -> str:
    return importlib.metadata.version("moordyn")


def to_moordyn(p: np.ndarray) -> np.ndarray:
    """Body-frame points (..., 3) [m] to MoorDyn's frame."""
    return np.asarray(p, float) * _FLIP + np.array([0.0, 0.0, -DEPTH_M])


def from_moordyn(p: np.ndarray) -> np.ndarray:
    """MoorDyn points (..., 3) [m] to the body frame (vectors: multiply by (1, -1, -1) only)."""
    return (np.asarray(p, float) - np.array([0.0, 0.0, -DEPTH_M])) * _FLIP


@dataclass(frozen=True)
class CaptureModel:
    """What the coupled simulation needs, built once from :class:`Params` by :func:`capture_model`.

    ``robot`` the statics model (anchors, |PB|, cable environment, rod fits); cable ``diameter_m``,
    ``mass_per_length_kg_m`` (rho_c A, the cable's own), ``EA_N``; air ``air_density_kg_m3``,
    ``airflow_mps`` (3,) body frame, ``drag_normal`` c_n, ``drag_axial`` c_t; ``gravity_mps2`` |g|
    (along body +z); ``rod_inertia_kg_m2`` the rod's I_O about O normal to it (None: from the
    ``[robot]`` parameters, see :meth:`inertia`); the ``[capture]`` numerics; ``rod_speed_max_mps``
    the telescopic rod's rate limit (``capture.rod_speed_max_mps``).
    """

    robot: RobotModel
    diameter_m: float
    mass_per_length_kg_m: float
    EA_N: float
    air_density_kg_m3: float
    airflow_mps: np.ndarray
    drag_normal: float
    drag_axial: float
    gravity_mps2: float
    rod_inertia_kg_m2: float | None
    segments: int
    coupling_dt_s: float
    axial_cfl: float
    settle_s: float
    cable_damping_ratio: float
    rod_speed_max_mps: float = np.inf

    @property
    def moordyn_mass_per_length_kg_m(self) -> float:
        """rho_c A + rho_air (pi/4) d^2: MoorDyn's buoyancy then leaves the net weight rho_c A g."""
        return moordyn_line_mass_kg_m(self.mass_per_length_kg_m, self.air_density_kg_m3, self.diameter_m)

    @property
    def axial_wave_speed_mps(self) -> float:
        return float(np.sqrt(self.EA_N / self.moordyn_mass_per_length_kg_m))

    def inertia(self, rod_length: float) -> float:
        """Moment of inertia about O normal to the rod of the rod and the end-effector [kg m^2]:
        I_O + m_ee |OP|^2, I_O given explicitly or :func:`aircdpr.rod.rod_inertia_kg_m2` (the
        ``[robot]`` mass, its spread and the (A1) centre of gravity), m_ee the end-effector's mass
        at P (``robot.end_effector_mass_kg``; its weight is not modelled, see the module's notes)."""
        rod = self.robot.rod
        I_O = (float(rod_inertia_kg_m2(np.asarray(rod_length, float), rod)) if self.rod_inertia_kg_m2 is None
               else float(self.rod_inertia_kg_m2))
        return I_O + rod.end_effector_mass_kg * rod_length ** 2

    def moordyn_dt(self, L0: np.ndarray) -> float:
        """MoorDyn's internal step dtM [s]: ``axial_cfl`` x the shortest segment / axial wave speed."""
        return moordyn_step_s(self.axial_cfl, float(np.min(L0)), self.segments, self.EA_N,
                              self.moordyn_mass_per_length_kg_m)


def capture_model(params: Params, segments: int | None = None, rod_inertia_kg_m2: float | None = None,
                  coupling_dt_s: float | None = None, settle_s: float | None = None) -> CaptureModel:
    """Build the :class:`CaptureModel` of ``params`` (sections robot, rod_fit, capture); the
    keyword arguments override ``[capture]``, by its rules (:func:`with_arguments`). Raises ValueError
    naming the option on bad input."""
    params.require("robot", "rod_fit", "capture")
    params = with_arguments(params, segments=segments, coupling_dt_s=coupling_dt_s, settle_s=settle_s)
    cap = params.capture
    g = np.asarray(params.gravity_mps2, float)
    if g[0] != 0 or g[1] != 0 or g[2] <= 0:
        raise ValueError(f"gravity_mps2: the capture model needs gravity along +z (z down), got {list(g)}")
    if rod_inertia_kg_m2 is not None:
        _check_number("rod_inertia_kg_m2", rod_inertia_kg_m2)
    c, a = params.cable, params.air
    flow = np.asarray(a.velocity_mps, float)
    flow.setflags(write=False)
    return CaptureModel(robot_model(params), c.diameter_m, c.mass_per_length_kg_m, c.EA, a.density_kg_m3, flow,
                        a.drag_coefficient, a.friction_coefficient, float(g[2]),
                        None if rod_inertia_kg_m2 is None else float(rod_inertia_kg_m2), cap.segments,
                        cap.coupling_dt_s, cap.axial_cfl, cap.settle_s, cap.cable_damping_ratio, cap.rod_speed_max_mps)


# the arguments of the capture functions that set a parameter key (the run's own value, by the key's rules)
_ARGUMENT_KEYS = {"duration": "capture.duration_s", "segments": "capture.segments",
                  "coupling_dt_s": "capture.coupling_dt_s", "settle_s": "capture.settle_s", "uav_mass": "uav.mass_kg",
                  "closing_speed": "capture.closing_speed_mps", "feedback_gain": "capture.feedback_gain"}


def with_arguments(params: Params, **values) -> Params:
    """``params`` with the values of the capture functions' arguments (``duration``, ``segments``,
    ``coupling_dt_s``, ``settle_s``, ``uav_mass``, ``closing_speed``, ``feedback_gain``; None: kept) in their
    parameter keys, validated by the rules of those keys (the bounds, the UAV's load, the capture's work): a
    ParameterError (a ValueError) names the argument and the key, e.g. ``segments: capture.segments: must be
    <= 200, got 300``."""
    given = {_ARGUMENT_KEYS[name]: v for name, v in values.items() if v is not None}
    if not given:
        return params
    return override(params, given, {key: name for name, key in _ARGUMENT_KEYS.items()})


def _check_number(name: str, v, strict: bool = True) -> None:
    """Refuse (ValueError naming ``name``) anything but a finite number > 0 (``strict``) or >= 0;
    a bool is not a number."""
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not np.isfinite(v) \
            or v < 0 or (strict and v == 0):
        raise ValueError(f"{name}: must be a finite number {'>' if strict else '>='} 0, got {v!r}")


@dataclass(frozen=True)
class CatchModel:
    """The catch: a UAV, a point mass at its hook, approaches P from behind at
    ``closing_speed_mps`` (body +x) in equilibrium in the flow (thrust balances drag, its wing its
    weight) with its hook ``hook_offset_m`` (lateral y, vertical: P_z - hook_z) off P; it crosses
    the rope plane x = P_x at ``catch_time_s``. The hook engages only if both offsets at the crossing
    lie within ``hook_window_m`` (half the rope span, half the hook height: ``[mission]``, as
    :mod:`aircdpr.mission` decides a capture). Then the thrust is cut and drag
    -0.5 rho C_D A |v_rel| v_rel (v_rel the velocity relative to the air) and weight
    m g (1 - lift_fraction) act on it, and the rope: a spring-damper with slack between P and the
    hook, F = k (d - slack) + c dd/dt along their separation d, only in tension."""

    mass_kg: float
    lift_fraction: float
    drag_area_m2: float
    closing_speed_mps: float
    rope_stiffness_N_per_m: float
    rope_damping_N_s_per_m: float
    rope_slack_m: float
    hook_window_m: tuple[float, float]
    hook_offset_m: tuple[float, float]
    catch_time_s: float

    def check_step(self, dt: float, mass_at_P_kg: float) -> None:
        """Refuse (ValueError naming ``coupling_dt_s``) a coupling step longer than
        :data:`ROPE_STEP_FRACTION` sqrt(m / k) of the rope, m the reduced mass of the UAV and the
        rod's mass at P: the leapfrog is stable up to 2 sqrt(m / k) and its energy error is
        ~(omega dt)^2 / 8, 0.5 % at this limit."""
        m = self.mass_kg * mass_at_P_kg / (self.mass_kg + mass_at_P_kg)
        t = float(np.sqrt(m / self.rope_stiffness_N_per_m))
        if dt > ROPE_STEP_FRACTION * t:
            raise ValueError(f"coupling_dt_s: {dt:g} s is longer than {ROPE_STEP_FRACTION:g} sqrt(m / k) = "
                             f"{ROPE_STEP_FRACTION * t:.3g} s of the blocking rope (UAV mass {self.mass_kg:g} kg, "
                             f"rope stiffness {self.rope_stiffness_N_per_m:g} N/m, reduced mass {m:.3g} kg): "
                             "shorten capture.coupling_dt_s, raise the UAV mass or soften the rope")


ROD_STEP_FRACTION = 0.02  # coupling steps per period of the rod's fastest mode: at least 1 / 0.02 = 50


def check_rod_step(model: "CaptureModel", pose, rod_length: float) -> None:
    """Refuse (ValueError naming ``coupling_dt_s``) a coupling step longer than
    :data:`ROD_STEP_FRACTION` of the period of the rod's faster natural mode at the static ``pose`` (a
    ForwardResult of one point, with its compliance; :func:`aircdpr.rod.natural_frequencies`): the
    symplectic Euler coupling is stable up to omega dt = 2 and its phase error is ~(omega dt)^2 / 24."""
    c = pose.compliance
    if c is None or not c.success[0]:
        return  # no stiffness at the pose: nothing to check against (the run itself says if it blows up)
    L = np.array([rod_length])
    modes = natural_frequencies(c.stiffness_N_per_m[:1], model.inertia(rod_length), 0.0, L)  # the simulated inertia
    f = modes.frequencies_Hz[0]
    if modes.success[0] and model.coupling_dt_s > ROD_STEP_FRACTION / f.max():
        raise ValueError(f"coupling_dt_s: {model.coupling_dt_s:g} s is longer than {ROD_STEP_FRACTION:g} of the period "
                         f"of the rod's faster mode ({f.max():.3g} Hz at this pose): at most "
                         f"{ROD_STEP_FRACTION / f.max():.3g} s; shorten capture.coupling_dt_s")


def check_impulse(model: "CaptureModel", pose, rod_length: float, impulse_Ns) -> None:
    """Refuse (ValueError naming ``impulse``) an impulse at P that could drive the rod through the platform
    plane z = 0. Right after it the rod's kinetic energy is |J_n|^2 / (2 m_eff) (J_n the impulse's part normal
    to the rod, m_eff = I / |OP|^2 with the simulated inertia I). The cables pull B towards the anchors on that
    plane, so a rising rod unloads them: once they are slack only the rod's weight holds it down, and the rod,
    pivoting at O on the plane, lies in it when its tip reaches it, its centre of gravity (mu |OP| along OP,
    (A1)) lifted by mu P_z. Refused when the kinetic energy reaches that lift, m g mu P_z at the static
    ``pose`` (the wind's moment and the cables' sideways pull hold it further; tests/test_params.py runs both
    sides of the bound)."""
    P = np.asarray(pose.P_m[0], float)
    u = P / np.linalg.norm(P)
    J = np.asarray(impulse_Ns, float).reshape(3)
    m_eff = model.inertia(rod_length) / rod_length ** 2
    with np.errstate(over="ignore", invalid="ignore"):
        normal = J - (J @ u) * u
    jn = math.hypot(*normal) if np.all(np.isfinite(normal)) else math.inf  # hypot: no overflow of the squares
    rod = model.robot.rod
    lift = float(rod.weight_N @ (float(mu_factor(np.asarray(rod_length), rod)) * P))
    if jn * jn / (2 * m_eff) >= lift:
        raise ValueError(f"impulse: {_show_vector(J)} N s gives the rod {jn * jn / (2 * m_eff):.4g} J (|J_n|^2 / "
                         f"(2 m_eff), m_eff = {m_eff:.4g} kg), at least the {lift:.4g} J that lifting its centre of "
                         f"gravity to the platform plane takes (m g mu P_z): with the cables slack its tip could swing "
                         f"through the plane; at most {math.sqrt(2 * m_eff * lift):.4g} N s normal to the rod")


def _show_vector(v) -> str:
    return "[" + ", ".join(f"{float(x):g}" for x in v) + "]"


def catch_model(params: Params, uav_mass_kg: float | None = None, closing_speed_mps: float | None = None,
                hook_offset_m=(0.0, 0.0)) -> CatchModel:
    """The :class:`CatchModel` of ``params`` (sections uav, mission, capture); ``uav_mass_kg`` and
    ``closing_speed_mps`` override ``uav.mass_kg`` and ``capture.closing_speed_mps``. Raises
    ValueError naming the option on bad input."""
    params.require("uav", "mission", "capture")
    params = with_arguments(params, uav_mass=uav_mass_kg, closing_speed=closing_speed_mps)
    u, m, cap = params.uav, params.mission, params.capture
    off = np.asarray(hook_offset_m, float).reshape(2)
    if not np.all(np.isfinite(off)):
        raise ValueError(f"hook_offset_m: must be finite, got {list(off)}")
    return CatchModel(u.mass_kg, u.lift_fraction, u.drag_area_m2, cap.closing_speed_mps, cap.rope_stiffness_N_per_m, cap.rope_damping_N_s_per_m, cap.rope_slack_m,
                      (m.rope_span_m / 2, m.hook_height_m / 2), (float(off[0]), float(off[1])), cap.catch_time_s)


def _f(x: float) -> str:
    return repr(float(x))


def write_moordyn_input(model: CaptureModel, L0: np.ndarray, B_m: np.ndarray, directory: str | Path) -> Path:
    """Write MoorDyn's input file (and ``current_profile.txt`` beside it) into ``directory`` for
    cables of unstretched lengths ``L0`` (4,) [m] from the anchors to a coupled point at ``B_m``
    (3,) [m, body frame]. Returns the input file's path."""
    directory = Path(directory)
    anchors = to_moordyn(model.robot.anchors_m)
    B = to_moordyn(B_m)
    zeta = model.cable_damping_ratio
    lines = [
        "--------------------- MoorDyn Input File ------------------------------------",
        "aircdpr capture: four cables A_i -> coupled point B, in air (see aircdpr.dynamics)",
        "---------------------- LINE TYPES ----------------------------------------------------------",
        "TypeName Diam Mass/m EA BA/-zeta EI Cd Ca CdAx CaAx",
        "(name) (m) (kg/m) (N) (N-s/-) (N-m^2) (-) (-) (-) (-)",
        f"cable {_f(model.diameter_m)} {_f(model.moordyn_mass_per_length_kg_m)} {_f(model.EA_N)} {_f(-zeta)} 0 "
        f"{_f(model.drag_normal)} 0 {_f(model.drag_axial)} 0",
        "---------------------- POINTS --------------------------------------------------------------",
        "ID Attachment X Y Z Mass Volume CdA Ca",
        "(#) (word/ID) (m) (m) (m) (kg) (m^3) (m^2) (-)",
    ]
    lines += [f"{i + 1} Fixed {_f(p[0])} {_f(p[1])} {_f(p[2])} 0 0 0 0" for i, p in enumerate(anchors)]
    lines += [f"5 Coupled {_f(B[0])} {_f(B[1])} {_f(B[2])} 0 0 0 0",
              "---------------------- LINES ---------------------------------------------------------------",
              "ID LineType AttachA AttachB UnstrLen NumSegs LineOutputs",
              "(#) (name) (ID) (ID) (m) (-) (-)"]
    lines += [f"{i + 1} cable {i + 1} 5 {_f(L)} {model.segments} -" for i, L in enumerate(np.asarray(L0, float))]
    lines += ["---------------------- OPTIONS -------------------------------------------------------------",
              f"{_f(model.moordyn_dt(L0))} dtM  (not applied by 2.7.2: set again with SetDt)",
              "RK4 tScheme",
              f"{_f(model.air_density_kg_m3)} rho",
              f"{_f(model.gravity_mps2)} g",
              f"{_f(WATER_DEPTH_M)} WtrDpth",
              "1 Currents",
              "0 writeLog",
              "1 disableOutput",
              "1 disableOutTime",
              "------------------------- END -------------------------------------------------------------", ""]
    path = directory / "capture.dat"
    path.write_text("\n".join(lines))
    v = model.airflow_mps * _FLIP  # uniform: the same velocity above and below the whole system
    rows = [f"{_f(z)} {_f(v[0])} {_f(v[1])} {_f(v[2])}" for z in (-WATER_DEPTH_M, -DEPTH_M, 0.0)]
    (directory / "current_profile.txt").write_text(
        "--- MoorDyn steady currents: the airflow, uniform ---\nz (m), ux (m/s), uy (m/s), uz (m/s)\n---\n"
        + "\n".join(rows) + "\n")
    return path


def _md_call(fn, *args) -> None:
    """Call a MoorDyn setter that returns None, and give back the reference it takes.

    2.7.2's ``cmoordyn`` returns ``Py_None`` without a new reference from ``SetDt``,
    ``SetLineUnstretchedLength(Vel)``, ``SaveState`` and ``LoadState`` (measured: None's reference
    count falls by one per call); below Python 3.12 None is not immortal and the interpreter aborts
    ("none_dealloc") once a few thousand winch steps have taken them all. A fixed wrapper loses
    nothing and gets nothing back."""
    before = sys.getrefcount(None)
    fn(*args)  # the result is dropped here, so a stolen reference shows in the count
    for _ in range(before - sys.getrefcount(None)):
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(None))


@contextlib.contextmanager
def _quiet_stdout():
    """Silence MoorDyn's banner and log, which the C++ library prints on file descriptor 1."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def _load_cable_shapes(system, model: CaptureModel, L0: np.ndarray, t_B: np.ndarray, directory: str) -> None:
    """Put the exact static profiles of cables with end forces ``t_B`` (4, 3) [N] into MoorDyn's
    state as its initial shape, at rest (MoorDyn's own initial-condition solver ignores the airflow).

    The Python wrapper cannot set node positions, so this goes through ``SaveState`` /
    ``LoadState``: a file ``MoorDyn`` + 2 version bytes, then uint64 (size, count) and per object
    uint64 (rows, columns) and float64 rows; 2.7.2 writes the 5 points (1 x 6 each) and then each
    line's N - 1 interior nodes (position, velocity). Anything else is refused, not guessed."""
    import moordyn

    from .cable import cable_profile

    n = model.segments
    prof = cable_profile(np.asarray(t_B, float), L0, n + 1, model.robot.cable, model="exact")
    nodes = to_moordyn(model.robot.anchors_m[:, None, :] + prof.xyz_m)  # (4, n + 1, 3)
    path = os.path.join(directory, "state.bin")
    _md_call(moordyn.SaveState, system, path)
    raw = bytearray(Path(path).read_bytes())
    if raw[:7] != b"MoorDyn":
        raise RuntimeError(f"MoorDyn {moordyn_version()}: unexpected state file header {bytes(raw[:9])!r}")
    _, count = np.frombuffer(raw, "<u8", 2, 9)
    off, blocks = 25, []
    for _ in range(int(count)):
        r, c = (int(v) for v in np.frombuffer(raw, "<u8", 2, off))
        blocks.append((off + 16, r, c))
        off += 16 + 8 * r * c
    shapes = [(r, c) for _, r, c in blocks]
    if off != len(raw) or shapes[-4:] != [(n - 1, 6)] * 4:
        raise RuntimeError(f"MoorDyn {moordyn_version()}: state layout {shapes} is not the expected points and "
                           f"4 lines of {n - 1} interior nodes")
    for (start, r, c), xyz in zip(blocks[-4:], nodes):
        state = np.zeros((r, c))
        state[:, :3] = xyz[1:-1]
        raw[start:start + 8 * r * c] = state.astype("<f8").tobytes()
    Path(path).write_bytes(bytes(raw))
    _md_call(moordyn.LoadState, system, path)


@dataclass(frozen=True)
class CaptureResult:
    """One coupled simulation; time 0 is the release of the rod (after ``settle_s`` with B held).

    time_s (n,); P_m (n, 3) end-effector, body frame; tension_A_N, tension_B_N (n, 4) drive-end and
    rod-end tensions (MoorDyn's end-node forces); L0_m (n, 4) unstretched lengths as MoorDyn has
    them; reel_speed_mps (n, 4) commanded reel speed from each sample to the next (reeling in > 0);
    winch_power_W (n, 4) drive power tension_A x reel speed (Eq. 12); static_P_m (3,) the
    forward-statics pose on the exact cable model for the same commands (None if not computed; for a
    catch, the pose holding the UAV's load if it was captured; for a move, that of the final
    feed-forward commands); success, reason ('' if the run
    ended); numerics and provenance; ``tension_limit_N`` T_max, ``breaking_strength_N``;
    cable_force_B_N (n, 3) the four cables' force on B. The catch (None otherwise): rope_force_N (n,)
    the rope's tension, uav_position_m (n, 3) its hook, ``captured`` and ``capture_reason``
    (why not), ``engage_time_s``; over the run, on the UAV: ``rope_impulse_Ns`` (3,) the rope's
    impulse, ``uav_load_impulse_Ns`` (3,) that of its drag and weight after the engagement, and
    ``uav_momentum_change_Ns`` (3,) m (v_end - v_approach), their sum. cable_energy_J (n,) the four
    cables' energy (``simulate(..., record_cable_energy=True)`` only). rod_length_series_m (n,) the
    telescopic rod's length |OP|. The move (None otherwise): P_command_m (n, 3) the commanded path,
    ``move_to_m`` its end, ``move_speed_mps``, ``feedback_gain``, ``compensated`` (the inverse used).
    cable_nodes_m (m, 4, segments + 1, 3) MoorDyn's node positions of the four cables (body frame,
    from A to B) at the samples ``node_sample_index`` (m,): :data:`NODE_SNAPSHOTS` evenly spread over
    the run (the frames of the animation), for drawing the cables' real shape.
    """

    scenario: str
    time_s: np.ndarray
    P_m: np.ndarray
    tension_A_N: np.ndarray
    tension_B_N: np.ndarray
    L0_m: np.ndarray
    reel_speed_mps: np.ndarray
    winch_power_W: np.ndarray
    success: bool
    reason: str
    rod_length_m: float
    inertia_kg_m2: float
    segments: int
    coupling_dt_s: float
    moordyn_dt_s: float
    settle_s: float
    impulse_Ns: np.ndarray | None
    impulse_time_s: float | None
    static_P_m: np.ndarray | None
    static_tension_B_N: np.ndarray | None
    moordyn_version: str
    wall_time_s: float
    moordyn_time_s: float
    tension_limit_N: float = np.inf
    point_m: np.ndarray | None = None
    ctll_N: float | None = None
    breaking_strength_N: float = np.inf
    cable_force_B_N: np.ndarray | None = None
    cable_energy_J: np.ndarray | None = None
    rope_force_N: np.ndarray | None = None
    uav_position_m: np.ndarray | None = None
    uav_mass_kg: float | None = None
    captured: bool | None = None
    capture_reason: str = ""
    engage_time_s: float | None = None
    rope_impulse_Ns: np.ndarray | None = None
    uav_load_impulse_Ns: np.ndarray | None = None
    uav_momentum_change_Ns: np.ndarray | None = None
    rod_length_series_m: np.ndarray | None = None
    P_command_m: np.ndarray | None = None
    move_to_m: np.ndarray | None = None
    move_speed_mps: float | None = None
    feedback_gain: float | None = None
    compensated: bool | None = None
    node_sample_index: np.ndarray | None = None
    cable_nodes_m: np.ndarray | None = None

    def nodes_at(self, k: int) -> np.ndarray | None:
        """(4, segments + 1, 3) the cables' node positions [m, body frame] at the snapshot nearest to
        sample ``k`` (None when none were kept), from the drive end A (node 0) to B."""
        if self.cable_nodes_m is None or len(self.node_sample_index) == 0:
            return None
        return self.cable_nodes_m[int(np.argmin(np.abs(self.node_sample_index - k)))]

    def tension_check(self) -> tuple[bool, str]:
        """(over, reason): whether the peak end tension exceeds T_max (``tension_limit_N``), and
        where and when ('' if not)."""
        ends = np.maximum(self.tension_A_N, self.tension_B_N)
        k, c = np.unravel_index(np.argmax(ends), ends.shape)
        peak = float(ends[k, c])
        if not peak > self.tension_limit_N:
            return False, ""
        why = "breaking strength" if peak > self.breaking_strength_N else "T_max"
        return True, (f"peak tension {peak:.1f} N on cable {c + 1} at t = {self.time_s[k]:.4g} s exceeds "
                      f"T_max = {self.tension_limit_N:.1f} N" + (f" and the {why} {self.breaking_strength_N:.1f} N"
                                                                  if why == "breaking strength" else ""))

    def summary(self, settle_band_m: float = 0.01, slack_N: float = 1.0) -> dict:
        """The run's figures (the keys of capture.json): peak and least end tension (and which
        cable), when a cable first went slack (an end tension below ``slack_N``), the largest
        excursion of P from the held static pose, the closest approach of P to the platform plane
        z = 0, the settle time (after which P stays within ``settle_band_m`` of the static pose),
        the peak total winch power. Units in the names; None where a figure does not exist."""
        if not self.time_s.size:
            raise ValueError(f"summary: the run recorded nothing ({self.reason})")
        ends = np.maximum(self.tension_A_N, self.tension_B_N)
        k, c = np.unravel_index(np.argmax(ends), ends.shape)
        low = np.minimum(self.tension_A_N, self.tension_B_N)
        slack = np.nonzero((low < slack_N).any(1))[0]
        out = {"scenario": self.scenario, "success": self.success, "reason": self.reason,
               "point_m": None if self.point_m is None else list(map(float, self.point_m)), "ctll_N": self.ctll_N,
               "duration_s": float(self.time_s[-1]), "segments": self.segments, "dt_s": self.coupling_dt_s,
               "moordyn_dt_s": self.moordyn_dt_s, "settle_s": self.settle_s, "rod_length_m": self.rod_length_m,
               "inertia_kg_m2": self.inertia_kg_m2,
               "impulse_Ns": None if self.impulse_Ns is None else list(map(float, self.impulse_Ns)),
               "impulse_time_s": self.impulse_time_s,
               "static_P_m": None if self.static_P_m is None else list(map(float, self.static_P_m)),
               "final_P_m": list(map(float, self.P_m[-1])),
               "peak_tension_N": float(ends[k, c]), "peak_tension_cable": int(c) + 1,
               "peak_tension_time_s": float(self.time_s[k]),
               "tension_limit_N": float(self.tension_limit_N), "over_tension_limit": self.tension_check()[0],
               "tension_reason": self.tension_check()[1], "breaking_strength_N": float(self.breaking_strength_N),
               "broken": bool(ends[k, c] > self.breaking_strength_N),
               "min_tension_N": float(low.min()), "slack_N": float(slack_N), "settle_band_m": float(settle_band_m),
               "slack_time_s": float(self.time_s[slack[0]]) if slack.size else None,
               "min_clearance_m": float(self.P_m[:, 2].min()),
               "peak_winch_power_W": float(self.winch_power_W.sum(1).max()),
               "moordyn_version": self.moordyn_version, "wall_time_s": self.wall_time_s,
               "moordyn_time_s": self.moordyn_time_s,
               "max_excursion_m": float(np.linalg.norm(self.P_m - self.P_m[0], axis=1).max()),
               "captured": self.captured, "capture_reason": self.capture_reason if self.captured is not None else None,
               "engage_time_s": self.engage_time_s, "uav_mass_kg": self.uav_mass_kg,
               "peak_rope_force_N": None if self.rope_force_N is None else float(self.rope_force_N.max()),
               "peak_rope_force_time_s": None if self.rope_force_N is None
               else float(self.time_s[np.argmax(self.rope_force_N)])}
        for key in ("rope_impulse_Ns", "uav_load_impulse_Ns", "uav_momentum_change_Ns"):
            v = getattr(self, key)
            out[key] = None if v is None else list(map(float, v))
        if self.static_P_m is not None:
            out["settle_time_s"] = self._stays_within(self.static_P_m, settle_band_m)
        if self.P_command_m is not None:
            err = np.linalg.norm(self.P_m - self.P_command_m, axis=1)
            out.update(move_to_m=list(map(float, self.move_to_m)), move_speed_mps=self.move_speed_mps,
                       feedback_gain=self.feedback_gain, compensated=self.compensated,
                       tracking_error_max_m=float(err.max()), tracking_error_final_m=float(err[-1]),
                       reach_time_s=self._stays_within(self.move_to_m, settle_band_m),
                       peak_reel_speed_mps=float(np.abs(self.reel_speed_mps).max()))
        if self.rod_length_series_m is not None:
            out["final_rod_length_m"] = float(self.rod_length_series_m[-1])
        return out

    def _stays_within(self, target: np.ndarray, band_m: float) -> float | None:
        """The time after which P stays within ``band_m`` of ``target`` (None: it does not by the end)."""
        outside = np.nonzero(np.linalg.norm(self.P_m - target, axis=1) > band_m)[0]
        return 0.0 if not outside.size else None if outside[-1] == len(self.P_m) - 1 \
            else float(self.time_s[outside[-1] + 1])

    def to_xarray(self):
        """The run as an :class:`xarray.Dataset` (units and provenance in the attributes)."""
        import xarray as xr

        cable = np.arange(1, 5)
        ds = xr.Dataset(
            {"P_m": (("time_s", "axis"), self.P_m, {"units": "m", "long_name": "end-effector P, body frame"}),
             "tension_A_N": (("time_s", "cable"), self.tension_A_N, {"units": "N", "long_name": "drive-end tension"}),
             "tension_B_N": (("time_s", "cable"), self.tension_B_N, {"units": "N", "long_name": "rod-end tension"}),
             "L0_m": (("time_s", "cable"), self.L0_m, {"units": "m", "long_name": "unstretched cable length"}),
             "reel_speed_mps": (("time_s", "cable"), self.reel_speed_mps,
                                {"units": "m/s", "long_name": "reel speed, reeling in positive"}),
             "winch_power_W": (("time_s", "cable"), self.winch_power_W,
                               {"units": "W", "long_name": "drive power, drive-end tension x reel speed"})},
            coords={"time_s": ("time_s", self.time_s, {"units": "s", "long_name": "time after the release"}),
                    "axis": ["x", "y", "z"], "cable": cable})
        ds.attrs.update({
            "scenario": self.scenario, "success": int(self.success), "reason": self.reason,
            "rod_length_m": self.rod_length_m, "inertia_kg_m2": self.inertia_kg_m2, "segments": self.segments,
            "coupling_dt_s": self.coupling_dt_s, "moordyn_dt_s": self.moordyn_dt_s, "settle_s": self.settle_s,
            "moordyn_version": self.moordyn_version, "wall_time_s": self.wall_time_s,
            "moordyn_time_s": self.moordyn_time_s, "tension_limit_N": float(self.tension_limit_N),
            "cable_engine": "MoorDyn (lumped mass, RK4), air as the fluid; rod: symplectic Euler about O",
            "breaking_strength_N": float(self.breaking_strength_N)})
        if self.cable_force_B_N is not None:
            ds["cable_force_B_N"] = (("time_s", "axis"), self.cable_force_B_N,
                                     {"units": "N", "long_name": "the four cables' force on B, body frame"})
        if self.rod_length_series_m is not None:
            ds["rod_length_series_m"] = ("time_s", self.rod_length_series_m,
                                         {"units": "m", "long_name": "telescopic rod length |OP|"})
        if self.cable_nodes_m is not None:
            ds = ds.assign_coords(snapshot_time_s=("snapshot", self.time_s[self.node_sample_index],
                                                   {"units": "s", "long_name": "time of a cable-shape snapshot"}))
            ds["cable_nodes_m"] = (("snapshot", "cable", "node", "axis"), self.cable_nodes_m,
                                   {"units": "m", "long_name": "MoorDyn's cable node positions, body frame, "
                                                               "node 0 at the drive end A"})
        if self.P_command_m is not None:
            ds["P_command_m"] = (("time_s", "axis"), self.P_command_m,
                                 {"units": "m", "long_name": "commanded end-effector path, body frame"})
            ds.attrs.update({"move_to_m": list(map(float, self.move_to_m)), "move_speed_mps": self.move_speed_mps,
                             "feedback_gain": self.feedback_gain, "compensated": int(self.compensated),
                             "controller": "feed-forward of the inverse-statics L0 along the path, winch speed and "
                                           "acceleration limits; proportional path correction"})
        if self.rope_force_N is not None:
            ds["rope_force_N"] = ("time_s", self.rope_force_N,
                                  {"units": "N", "long_name": "blocking rope tension between P and the UAV's hook"})
            ds["uav_position_m"] = (("time_s", "axis"), self.uav_position_m,
                                    {"units": "m", "long_name": "the UAV's hook (its point mass), body frame"})
            ds.attrs.update({"captured": int(bool(self.captured)), "capture_reason": self.capture_reason,
                             "uav_mass_kg": float(self.uav_mass_kg),
                             "uav_integrator": "leapfrog (symplectic Euler, velocity first) at the coupling step"})
            if self.engage_time_s is not None:
                ds.attrs["engage_time_s"] = float(self.engage_time_s)
        if self.point_m is not None:
            ds.attrs.update({"point_m": list(map(float, self.point_m)), "ctll_N": float(self.ctll_N)})
        if self.impulse_Ns is not None:
            ds.attrs.update({"impulse_Ns": list(map(float, self.impulse_Ns)), "impulse_time_s": self.impulse_time_s})
        if self.static_P_m is not None:
            ds.attrs["static_P_m"] = list(map(float, self.static_P_m))  # the held static pose
            ds.attrs["static_tension_B_N"] = list(map(float, self.static_tension_B_N))
        return ds


def winch_move(L0_from: np.ndarray, L0_to: np.ndarray, t_start_s: float, speed_max_mps: float,
               accel_max_mps2: float):
    """Winch commands from ``L0_from`` to ``L0_to`` (4,) [m] starting at ``t_start_s``: one
    trapezoidal speed profile (triangular if short) sized for the cable that moves most at
    ``speed_max_mps`` and ``accel_max_mps2``, shared by all four (they start and stop together,
    each at or below the limits). Returns ``L0(t)`` for times t [s] (scalar -> (4,), (n,) -> (n, 4))."""
    a, b = np.asarray(L0_from, float).reshape(4), np.asarray(L0_to, float).reshape(4)
    _check_number("winch_speed_max_mps", speed_max_mps)
    _check_number("winch_accel_max_mps2", accel_max_mps2)
    d = float(np.abs(b - a).max())
    if d == 0:
        return lambda t: np.broadcast_to(a, np.shape(t) + (4,)).copy()
    v, acc = float(speed_max_mps), float(accel_max_mps2)
    ta = v / acc if d >= v * v / acc else np.sqrt(d / acc)  # acceleration phase
    vp = acc * ta  # peak speed
    T = d / vp + ta  # total duration

    def dist(tt):  # distance covered by the most-moving cable after tt of motion
        tt = np.clip(tt, 0.0, T)
        up = 0.5 * acc * np.minimum(tt, ta) ** 2
        cruise = vp * np.clip(tt - ta, 0.0, T - 2 * ta)
        down_t = np.clip(tt - (T - ta), 0.0, ta)
        return up + cruise + vp * down_t - 0.5 * acc * down_t ** 2

    def L0(t):
        s = dist(np.asarray(t, float) - t_start_s) / d
        return a + (b - a) * np.asarray(s)[..., None]

    return L0


def straight_path(start_m, end_m, speed_mps: float, dt_s: float, n: int, ramp_s: float = 0.0):
    """The commanded path (n + 1, 3) [m] at the times k dt_s and its travel time [s]: from
    ``start_m`` along the straight line to ``end_m`` at ``speed_mps``, then held there. The speed
    rises from 0 and falls back to 0 along a raised cosine over ``ramp_s`` each (0: a step); a move
    shorter than speed x ramp has no cruise and a lower peak speed, D / ramp. A smooth start and
    stop hardly excite the rod's modes (a speed step V leaves a ring-down of ~V / omega)."""
    a, b = np.asarray(start_m, float).reshape(3), np.asarray(end_m, float).reshape(3)
    _check_number("speed", speed_mps)
    _check_number("move_ramp_s", ramp_s, strict=False)
    D = float(np.linalg.norm(b - a))
    t = dt_s * np.arange(n + 1)
    if D == 0:
        return np.broadcast_to(a, (n + 1, 3)).copy(), 0.0
    Tr = float(ramp_s)
    V = float(speed_mps) if D >= speed_mps * Tr else D / Tr
    T = D / V + Tr

    def ramp(x):  # distance after x of a raised-cosine ramp from 0 to V, x in [0, Tr]
        return 0.5 * V * (x - Tr / np.pi * np.sin(np.pi * x / Tr)) if Tr > 0 else 0.0 * x

    tc = np.clip(t, 0.0, T)
    dist = (ramp(np.minimum(tc, Tr)) + V * np.clip(tc - Tr, 0.0, T - 2 * Tr)
            + np.where(tc > T - Tr, 0.5 * V * Tr - ramp(np.clip(T - tc, 0.0, Tr)), 0.0))
    return a + np.minimum(dist / D, 1.0)[:, None] * (b - a), T


class WinchController:
    """Feed-forward of the commanded unstretched lengths along a commanded path, with optional
    proportional feedback, within the winch limits.

    ``path_m`` (n + 1, 3) the commanded end-effector path P_c at the coupling steps k dt_s; the
    feed-forward L0_ff(t_k) is the inverse statics at P_c (:func:`aircdpr.statics.tension_distribution`
    at ``ctll_N``, the same inverse as the maps; ``compensated`` for the load-aware one), the rod's
    commanded length |P_c|. Feedback (``gain`` g >= 0, dimensionless; 0 = pure feed-forward) is a
    correction of the commanded path: the winches are commanded to P_c + g (e + T_d de/dt)_n, e = P_c - P
    with P measured at the start of the step (de/dt by a backward difference), T_d = ``damping_s`` and
    n the part normal to the rod, i.e. lengths L0_ff + (dL0/dP) g (e + T_d de/dt)_n (the inverse's
    Jacobian, by central differences along the path). The derivative term is needed: the rod's 2 Hz mode
    is barely damped (a step of the lengths rings on at 0.9 of its amplitude after 8 s, measured), so a
    proportional term alone only shifts its frequency and the loop's lag makes it grow; measured at
    the initial design, T_d = 0.1 s: g = 1 halves the static error and settles in ~0.7 s, g = 3 is
    unstable (the cables' own modes). The rod's length stays |P_c|
    (kept within ``rod_length_limits_m``): it is commanded kinematically, so its radial error is only
    its rate limit's lag, and feeding that back would make a discrete loop of eigenvalue -g. Each cable's length then passes the winch limits: its reel speed is the
    feed-forward rate plus a catch-up min(|e| / dt, sqrt(2 a |e|)) towards the command (e the
    remaining error; the square root is the speed that brakes to a stop on it at ``accel_max_mps2``),
    its change per step clipped to ``accel_max_mps2`` dt and the speed to ``speed_max_mps`` (a
    cable that lagged behind a reference still decelerating may overshoot slightly: measured 2.6e-5 m
    after a 0.2 m lag at 0.05 m/s, tests/test_dynamics.py). Stateful:
    one controller per run; :meth:`step` advances it. Raises ValueError naming ``path`` where the
    inverse has no solution."""

    def __init__(self, robot: RobotModel, path_m: np.ndarray, ctll_N: float, dt_s: float, speed_max_mps: float,
                 accel_max_mps2: float, gain: float = 0.0, compensated: bool = False,
                 rod_length_limits_m: tuple[float, float] = (0.0, np.inf), damping_s: float = 0.0):
        _check_number("winch_speed_max_mps", speed_max_mps)
        _check_number("winch_accel_max_mps2", accel_max_mps2)
        _check_number("feedback_gain", gain, strict=False)
        _check_number("feedback_damping_s", damping_s, strict=False)
        self.damping_s, self._P_prev = float(damping_s), None
        self.path_m = np.asarray(path_m, float)
        td = tension_distribution(self.path_m, float(ctll_N), robot, compensated=compensated)
        if not td.success.all():
            k = int(np.argmin(td.success))
            raise ValueError(f"path: the inverse statics fails at {list(np.round(self.path_m[k], 6))} "
                             f"(t = {k * dt_s:g} s): {td.reason[k]}")
        self.L0_ff_m = td.L0_m
        self.jacobian = None
        if gain > 0:  # dL0/dP (n + 1, 4, 3), central differences of the same inverse
            h = 1e-5
            cols = []
            for e in np.eye(3):
                hi = tension_distribution(self.path_m + h * e, float(ctll_N), robot, compensated=compensated)
                lo = tension_distribution(self.path_m - h * e, float(ctll_N), robot, compensated=compensated)
                if not (hi.success.all() and lo.success.all()):
                    raise ValueError("path: the inverse statics fails within 1e-5 m of the path (feedback's Jacobian)")
                cols.append((hi.L0_m - lo.L0_m) / (2 * h))
            self.jacobian = np.stack(cols, axis=-1)
        self.dt_s, self.speed_max_mps, self.accel_max_mps2 = float(dt_s), float(speed_max_mps), float(accel_max_mps2)
        self.gain, self.rod_length_limits_m = float(gain), rod_length_limits_m
        self.L0_m = self.L0_ff_m[0].copy()  # the winches' lengths now
        self.reel_mps = np.zeros(4)  # their rates (paying out > 0)
        self.L0_min_m = self.L0_ff_m.min(0) - (0.0 if gain == 0 else 0.01)

    def step(self, k: int, P_m: np.ndarray) -> tuple[np.ndarray, float]:
        """The lengths (4,) and the rod's commanded length at t_(k+1), P_m (3,) measured at t_k."""
        dt, a = self.dt_s, self.accel_max_mps2
        ff = self.L0_ff_m[k + 1]
        target, aim = ff, self.path_m[k + 1]
        if self.gain > 0:  # normal to the rod only: its length is commanded exactly (kinematic)
            P_m = np.asarray(P_m, float)
            err = self.path_m[k] - P_m
            if self.damping_s > 0 and self._P_prev is not None and k > 0:  # + T_d d(err)/dt, backward difference
                err = err + self.damping_s * ((self.path_m[k] - self.path_m[k - 1]) - (P_m - self._P_prev)) / dt
            self._P_prev = P_m
            corr = self.gain * err
            u = aim / np.linalg.norm(aim)
            corr = corr - (corr @ u) * u
            target = ff + self.jacobian[k + 1] @ corr
        v_ff = (ff - self.L0_ff_m[k]) / dt
        e = target - (self.L0_m + v_ff * dt)
        v = v_ff + np.sign(e) * np.minimum(np.abs(e) / dt, np.sqrt(2 * a * np.abs(e)))
        v = np.clip(v, self.reel_mps - a * dt, self.reel_mps + a * dt)
        v = np.clip(v, -self.speed_max_mps, self.speed_max_mps)
        self.reel_mps = v
        self.L0_m = self.L0_m + v * dt
        lo, hi = self.rod_length_limits_m
        return self.L0_m.copy(), float(np.clip(np.linalg.norm(aim), lo, hi))


def move_controller(params: Params, point_m, to_m, speed_mps, ctll_N: float, duration_s: float,
                    feedback_gain: float | None = None, compensated: bool = False,
                    coupling_dt_s: float | None = None) -> WinchController:
    """The :class:`WinchController` of a move from ``point_m`` to ``to_m`` at ``speed_mps`` over
    ``duration_s`` (the ``[capture]`` winch limits and ``feedback_gain`` unless given). Cheap (no
    simulation): the whole check of a move's input. Raises ValueError naming ``to``, ``speed``,
    ``duration`` or ``feedback_gain``: no target, a speed <= 0, a run that ends before the arrival,
    a path leaving the workspace or where the inverse statics has no solution."""
    params = with_arguments(params, feedback_gain=feedback_gain)
    cap = params.capture
    if to_m is None or speed_mps is None:
        raise ValueError("to: the move scenario needs a target --to X,Y,Z and a --speed")
    _check_number("speed", speed_mps)
    gain = cap.feedback_gain
    dt = cap.coupling_dt_s if coupling_dt_s is None else coupling_dt_s
    P, to = np.asarray(point_m, float).reshape(3), np.asarray(to_m, float).reshape(3)
    path, travel_s = straight_path(P, to, float(speed_mps), dt, int(round(duration_s / dt)), cap.move_ramp_s)
    if travel_s >= duration_s:
        raise ValueError(f"duration: {duration_s:g} s ends before the move arrives ({travel_s:.4g} s at "
                         f"{speed_mps} m/s with capture.move_ramp_s = {cap.move_ramp_s} s ramps)")
    if params.workspace is not None:
        out = ~workspace_mask(path, params.robot, params.workspace)
        if out.any():
            raise ValueError(f"to: the straight path from {list(P)} to {list(to)} leaves the workspace at "
                             f"{list(np.round(path[np.argmax(out)], 4))}")
    try:
        return WinchController(robot_model(params), path, float(ctll_N), dt, cap.winch_speed_max_mps,
                               cap.winch_accel_max_mps2, gain, compensated,
                               (params.robot.rod_length_min_m, params.robot.rod_length_max_m), cap.feedback_damping_s)
    except ValueError as exc:
        if not str(exc).startswith("path:"):
            raise
        raise ValueError(f"to: {str(exc).partition(':')[2].strip()}") from None


_PROGRESS_EVERY = 100  # coupling steps between progress calls


class _Blowup(Exception):
    """MoorDyn failed before the rod was released."""


NODE_SNAPSHOTS = CAPTURE_NODE_SNAPSHOTS  # cable shapes kept per run (the animation's frames: output.capture.ANIMATION_FRAMES)


def node_snapshot_indices(n: int, snapshots: int = NODE_SNAPSHOTS) -> np.ndarray:
    """The samples of an n-sample run at which the cables' node positions are kept: ``snapshots``
    evenly spread, the first and last included."""
    return np.unique(np.linspace(0, n - 1, min(snapshots, n)).round().astype(int))


def _settle_steps(model: CaptureModel) -> int:
    """Coupling steps the cables settle with B held before the release: ``settle_s`` / dt, and at
    least one, since MoorDyn computes the end forces (which the rod feels in its first step) only in
    a step: before it they read zero."""
    return max(1, int(round(model.settle_s / model.coupling_dt_s)))


def capture_steps(model: CaptureModel, duration_s: float) -> int:
    """Coupling steps of a run (settling included): the ``progress`` total of :func:`simulate`."""
    return _settle_steps(model) + int(round(duration_s / model.coupling_dt_s))


def _line_energy(moordyn, line, nseg: int, EA: float) -> float:
    """One MoorDyn line's energy [J]: nodes' kinetic 0.5 v.M v (MoorDyn's node mass matrices), the
    segments' elastic EA (l - l0)^2 / (2 l0) when stretched (MoorDyn's lines carry no compression)
    and the nodes' gravity net of buoyancy, -W.r (MoorDyn's node weights; any frame, up to a constant)."""
    r = np.array([moordyn.GetLineNodePos(line, i) for i in range(nseg + 1)])
    v = np.array([moordyn.GetLineNodeVel(line, i) for i in range(nseg + 1)])
    M = np.array([moordyn.GetLineNodeM(line, i) for i in range(nseg + 1)]).reshape(nseg + 1, 3, 3)
    W = np.array([moordyn.GetLineNodeWeight(line, i) for i in range(nseg + 1)])
    l0 = moordyn.GetLineUnstretchedLength(line) / nseg
    stretch = np.maximum(np.linalg.norm(np.diff(r, axis=0), axis=1) - l0, 0.0)
    return float(0.5 * np.einsum("ni,nij,nj->", v, M, v) + EA / (2 * l0) * (stretch ** 2).sum() - (W * r).sum())


def _rotate(v: np.ndarray, axis_angle: np.ndarray) -> np.ndarray:
    """Rodrigues: v (3,) rotated by the rotation vector ``axis_angle`` (3,) [rad]."""
    th = float(np.linalg.norm(axis_angle))
    if th == 0.0:
        return v.copy()
    k = axis_angle / th
    return v * np.cos(th) + np.cross(k, v) * np.sin(th) + k * (k @ v) * (1.0 - np.cos(th))


def _normal(M: np.ndarray, u: np.ndarray) -> np.ndarray:
    return M - (M @ u) * u


def simulate(model: CaptureModel, L0: np.ndarray, rod_length: float, u0: np.ndarray, duration_s: float,
             impulse_Ns: np.ndarray | None = None, impulse_time_s: float | None = None, scenario: str = "hold",
             static_P_m: np.ndarray | None = None, static_tension_B_N: np.ndarray | None = None,
             t_B_N: np.ndarray | None = None, winch=None, progress=None,
             catch: CatchModel | None = None, record_cable_energy: bool = False, rod_length_command=None,
             controller: "WinchController | None" = None) -> CaptureResult:
    """Coupled simulation: cables of unstretched lengths ``L0`` (4,) [m] held by the winches, a rod
    of length ``rod_length`` [m] released at rest along ``u0`` (3,) after the cables have settled
    for ``model.settle_s`` with B held, for ``duration_s`` [s]; optionally an impulse ``impulse_Ns``
    (3,) [N s] at P at ``impulse_time_s`` [s]. ``t_B_N`` (4, 3) [N]: start the cables from their
    exact static profiles under these end forces (None: from MoorDyn's windless initial shape).
    ``winch``: commanded unstretched lengths ``L0(t)`` (4,) [m] after the release (e.g.
    :func:`winch_move`; None: held at ``L0``); each coupling step sets MoorDyn's length and its rate
    (``SetLineUnstretchedLength``/``Vel``), so the length ramps linearly over the step.
    ``progress(n)`` is called after n more coupling steps (settling included: ``capture_steps``).
    ``catch``: a UAV caught by the blocking rope at P (:class:`CatchModel`); it is integrated with
    the rod at the coupling step by the same symplectic (leapfrog) scheme -- velocity from the
    forces at the start of the step, then position -- which keeps the energy of the stiff rope
    within ~(omega dt)^2 / 8 and its impulse exactly the UAV's momentum change; the rope's force
    (reversed) acts at P, its moment about O joins the rod's (the axial part goes into the rod and
    the joint). A step too long for the rope is refused (:meth:`CatchModel.check_step`).
    ``record_cable_energy``: record the cables' energy each step (``cable_energy_J``: kinetic,
    elastic and gravity net of buoyancy, from MoorDyn's node states; for checks, it costs ~250 calls
    a step). ``rod_length_command``: the commanded rod length |OP|(t) [m] after the release, called once
    with the array of the steps' end times (None: held at ``rod_length``); the telescopic drive follows it kinematically, its rate clipped to
    ``model.rod_speed_max_mps``, so B = (|OP| - |PB|) u and MoorDyn's coupled point move radially
    too; the rod's angular momentum I omega is carried across the change of I(|OP|) (the drive's
    radial force goes into the joint). ``controller``: a :class:`WinchController` giving each
    step's winch lengths and rod length from the measured P (instead of ``winch`` and
    ``rod_length_command``); its commanded path is recorded (``P_command_m``). A run that blows up
    stops there with success False and the reason."""
    import moordyn

    L0 = np.asarray(L0, float).reshape(4)
    if not np.all(np.isfinite(L0)) or np.any(L0 <= 0):
        raise ValueError(f"L0: unstretched lengths must be finite and > 0, got {L0}")
    if not (np.isfinite(rod_length) and rod_length > model.robot.pb_m):
        raise ValueError(f"rod_length: must be finite and longer than |PB| = {model.robot.pb_m} m, got {rod_length}")
    _check_number("duration_s", duration_s)
    if impulse_Ns is not None:
        impulse_Ns = np.asarray(impulse_Ns, float).reshape(3)
        if not np.all(np.isfinite(impulse_Ns)):
            raise ValueError(f"impulse: must be finite, got {impulse_Ns}")
        if impulse_time_s is None or not (0 <= impulse_time_s < duration_s):
            raise ValueError(f"impulse_time_s: must lie in [0, duration_s = {duration_s}) s, got {impulse_time_s}")
    if winch is not None and np.abs(np.asarray(winch(0.0), float) - L0).max() > 1e-9 * L0.max():
        raise ValueError(f"winch: its lengths at t = 0, {np.asarray(winch(0.0))}, are not L0 = {L0}")
    if controller is not None and (winch is not None or rod_length_command is not None):
        raise ValueError("controller: gives the winch and rod lengths itself (no winch or rod_length_command)")
    if controller is not None and np.abs(controller.L0_m - L0).max() > 1e-9 * L0.max():
        raise ValueError(f"controller: its lengths at t = 0, {controller.L0_m}, are not L0 = {L0}")
    u = np.asarray(u0, float) / np.linalg.norm(u0)
    dt = model.coupling_dt_s
    # the shortest segment over the run sets MoorDyn's step (winches reel cables in)
    dtm = model.moordyn_dt(L0 if controller is None else np.minimum(L0, controller.L0_min_m))
    if dtm > dt:
        dtm = dt  # MoorDyn never steps past a coupling step anyway
    problem = capture_work_problem(capture_work(model.segments, dt, duration_s, model.settle_s, dtm),
                                   float(np.min(L0)) / model.segments)
    if problem is not None:  # the bounds of the parameters, on this run's own cables
        raise ValueError(f"{problem[0]}: {problem[1]}")
    n_settle = _settle_steps(model)
    n = int(round(duration_s / dt))
    rod_length = float(rod_length)
    lever = rod_length - model.robot.pb_m
    inertia = inertia0 = model.inertia(rod_length)
    rod_limit = model.rod_speed_max_mps * dt  # the telescopic drive's largest change per step
    rod_rec = np.full(n + 1, np.nan)
    rod_cmds = None
    if rod_length_command is not None:  # the commands at the ends of the steps, checked before the run
        rod_cmds = np.broadcast_to(np.asarray(rod_length_command(np.arange(1, n + 1) * dt), float), (n,))
        bad = ~(np.isfinite(rod_cmds) & (rod_cmds > model.robot.pb_m))
        if bad.any():
            raise ValueError(f"rod_length_command: {rod_cmds[bad][0]!r} m at t = {(np.argmax(bad) + 1) * dt:g} s "
                             f"is not a finite length longer than |PB| = {model.robot.pb_m} m")
    P_cmd = None if controller is None else np.full((n + 1, 3), np.nan)
    rod = model.robot.rod
    if catch is not None:
        catch.check_step(dt, inertia / rod_length ** 2)
        _check_number("catch_time_s", catch.catch_time_s, strict=False)
        if catch.catch_time_s >= duration_s:
            raise ValueError(f"duration: {duration_s} s ends before the hook crosses the rope at "
                             f"capture.catch_time_s = {catch.catch_time_s} s")
        P0 = rod_length * u
        x_uav = P0 + np.array([-catch.closing_speed_mps * catch.catch_time_s, catch.hook_offset_m[0],
                               -catch.hook_offset_m[1]])
        v_approach = np.array([catch.closing_speed_mps, 0.0, 0.0])
        v_uav = v_approach.copy()  # v at the half step after the last recorded position (leapfrog)
        weight = catch.mass_kg * (1.0 - catch.lift_fraction) * np.array([0.0, 0.0, model.gravity_mps2])
        half_rho_cda = 0.5 * model.air_density_kg_m3 * catch.drag_area_m2
        engaged, captured, why, t_engage = False, None, "", None
        rope_J, load_J = np.zeros(3), np.zeros(3)
        rope_rec = np.full(n + 1, np.nan)
        uav_rec = np.full((n + 1, 3), np.nan)
    flip = _FLIP
    time_s = np.full(n + 1, np.nan)
    P = np.full((n + 1, 3), np.nan)
    tA = np.full((n + 1, 4), np.nan)
    tB = np.full((n + 1, 4), np.nan)
    L0_rec = np.full((n + 1, 4), np.nan)
    reel = np.zeros((n + 1, 4))
    fB_rec = np.full((n + 1, 3), np.nan)
    snap_at = node_snapshot_indices(n + 1)
    nodes_rec = np.full((snap_at.size, 4, model.segments + 1, 3), np.nan)
    snap_of = {int(k): j for j, k in enumerate(snap_at)}
    E_cab = np.full(n + 1, np.nan) if record_cable_energy else None
    wall0 = time.perf_counter()
    md_time = 0.0
    success, reason = True, ""
    k_done = -1
    with tempfile.TemporaryDirectory(prefix="aircdpr-moordyn-") as tmp:
        path = write_moordyn_input(model, L0, lever * u, tmp)
        with _quiet_stdout():
            system = moordyn.Create(str(path))
            if system is None:
                raise RuntimeError(f"MoorDyn could not read its input file {path}")
            _md_call(moordyn.SetDt, system, dtm)
            moordyn.SetVerbosity(system, moordyn.LEVEL_NONE)  # its NaN report is ours to give, in one line
            B_md = to_moordyn(lever * u)
            moordyn.Init_NoIC(system, list(B_md), [0.0, 0.0, 0.0])
            if t_B_N is not None:
                _load_cable_shapes(system, model, L0, t_B_N, tmp)
        try:
            lines = [moordyn.GetLine(system, i + 1) for i in range(4)]
            nseg = model.segments
            t_md = 0.0

            def ends():
                fB = np.array([moordyn.GetLineNodeForce(ln, nseg) for ln in lines]) * flip  # on B, body frame
                fA = np.array([moordyn.GetLineNodeForce(ln, 0) for ln in lines])
                return fB, np.linalg.norm(fA, axis=1)

            for j in range(n_settle):  # the cables find their windy shape, B held
                t0 = time.perf_counter()
                try:
                    moordyn.Step(system, list(B_md), [0.0, 0.0, 0.0], t_md, dt)
                except RuntimeError as err:  # MoorDyn raises on NaN states
                    raise _Blowup(f"blew up at t = {t_md + dt - n_settle * dt:.6g} s (the cables settling, B held, "
                                  f"before the release at t = 0): MoorDyn: {err}") from None
                md_time += time.perf_counter() - t0
                t_md += dt
                if progress is not None and (j + 1) % _PROGRESS_EVERY == 0:
                    progress(_PROGRESS_EVERY)
            if progress is not None and n_settle % _PROGRESS_EVERY:
                progress(n_settle % _PROGRESS_EVERY)
            fB, ta = ends()
            omega = np.zeros(3)
            kick_at = None if impulse_Ns is None else int(round(impulse_time_s / dt))
            limit = 100.0 * max(model.robot.breaking_strength_N if np.isfinite(model.robot.breaking_strength_N)
                                else 0.0, float(np.abs(fB).sum()), 1.0)
            for k in range(n + 1):
                Pk = rod_length * u
                time_s[k], P[k], tA[k], tB[k] = k * dt, Pk, ta, np.linalg.norm(fB, axis=1)
                rod_rec[k] = rod_length
                if controller is not None:
                    P_cmd[k] = controller.path_m[k]
                fB_rec[k] = fB.sum(0)
                if k in snap_of:  # the cables' shape, for the figures and the animation
                    nodes_rec[snap_of[k]] = [[from_moordyn(moordyn.GetLineNodePos(ln, i)) for i in range(nseg + 1)]
                                             for ln in lines]
                if E_cab is not None:
                    E_cab[k] = sum(_line_energy(moordyn, ln, nseg, model.EA_N) for ln in lines)
                F_rope = np.zeros(3)  # the rope's force on the UAV
                if catch is not None:
                    uav_rec[k] = x_uav
                    if engaged:
                        r_vec = x_uav - Pk
                        d = float(np.linalg.norm(r_vec))
                        tension = 0.0
                        if d > catch.rope_slack_m:
                            e = r_vec / d
                            d_rate = e @ (v_uav - np.cross(omega, Pk))  # separation rate, half-step velocities
                            tension = max(0.0, catch.rope_stiffness_N_per_m * (d - catch.rope_slack_m)
                                          + catch.rope_damping_N_s_per_m * d_rate)
                            F_rope = -tension * e
                        rope_rec[k] = tension
                    else:
                        rope_rec[k] = 0.0
                L0_rec[k] = [moordyn.GetLineUnstretchedLength(ln) for ln in lines]
                k_done = k
                if not (np.all(np.isfinite(fB)) and np.abs(fB).max() < limit):
                    success, reason = False, (f"blew up at t = {k * dt:.6g} s: a cable end force reached "
                                              f"{np.abs(fB).max():.3g} N (limit {limit:.3g} N)")
                    break
                if k == n:
                    break
                if kick_at is not None and k == kick_at:
                    omega = omega + _normal(np.cross(Pk, impulse_Ns), u) / inertia
                M = np.cross(lever * u, fB.sum(0)) + rod_loads(Pk, rod).moment - np.cross(Pk, F_rope)
                rod_new = rod_length
                if controller is not None:
                    La = controller.L0_m.copy()
                    Lb, rod_cmd = controller.step(k, Pk)
                else:
                    rod_cmd = None if rod_cmds is None else rod_cmds[k]
                    if winch is not None:
                        La, Lb = np.asarray(winch(k * dt), float), np.asarray(winch((k + 1) * dt), float)
                if rod_cmd is not None:  # the telescopic drive, rate-limited
                    rod_new = rod_length + float(np.clip(rod_cmd - rod_length, -rod_limit, rod_limit))
                inertia_new = inertia if rod_new == rod_length else model.inertia(rod_new)
                omega = (inertia * omega + dt * _normal(M, u)) / inertia_new  # angular momentum about O
                u_new = _rotate(u, omega * dt)
                u_new /= np.linalg.norm(u_new)
                if catch is not None:
                    if engaged:  # thrust cut: drag against the air-relative velocity, weight, the rope
                        v_rel = v_uav - model.airflow_mps
                        F_load = weight - half_rho_cda * np.linalg.norm(v_rel) * v_rel
                        v_uav = v_uav + dt * (F_load + F_rope) / catch.mass_kg
                        rope_J += dt * F_rope
                        load_J += dt * F_load
                    x_new = x_uav + dt * v_uav  # before the engagement: in equilibrium, at the closing speed
                    P_new = rod_new * u_new
                    if captured is None and x_uav[0] - Pk[0] < 0 <= x_new[0] - P_new[0]:  # crossing the rope plane
                        a = (Pk[0] - x_uav[0]) / ((x_new[0] - x_uav[0]) - (P_new[0] - Pk[0]))
                        hook = x_uav + a * (x_new - x_uav)
                        rp = Pk + a * (P_new - Pk)
                        lat, ver = hook[1] - rp[1], rp[2] - hook[2]
                        t_cross = (k + a) * dt
                        if abs(lat) <= catch.hook_window_m[0] and abs(ver) <= catch.hook_window_m[1]:
                            captured, engaged, t_engage = True, True, t_cross
                        else:
                            side = ("lateral", lat, catch.hook_window_m[0], "mission.rope_span_m / 2") \
                                if abs(lat) > catch.hook_window_m[0] else \
                                ("vertical", ver, catch.hook_window_m[1], "mission.hook_height_m / 2")
                            captured, why = False, (f"missed: the hook crossed the rope plane at t = {t_cross:.4g} s "
                                                    f"with a {side[0]} offset {side[1]:.4g} m from P, outside the "
                                                    f"hook window +-{side[2]:.4g} m ({side[3]})")
                    x_uav = x_new
                lever_new = rod_new - model.robot.pb_m
                B_new = to_moordyn(lever_new * u_new)
                v = (B_new - B_md) / dt
                if winch is not None or controller is not None:
                    reel[k] = -(Lb - La) / dt  # reeling in (cable shortening) is positive
                    for ln, L, rate in zip(lines, La, (Lb - La) / dt):
                        _md_call(moordyn.SetLineUnstretchedLength, ln, float(L))
                        _md_call(moordyn.SetLineUnstretchedLengthVel, ln, float(rate))
                t0 = time.perf_counter()
                try:
                    moordyn.Step(system, list(B_md), list(v), t_md, dt)
                except RuntimeError as err:  # MoorDyn raises on NaN states
                    md_time += time.perf_counter() - t0
                    success, reason = False, f"blew up at t = {(k + 1) * dt:.6g} s: MoorDyn: {err}"
                    break
                md_time += time.perf_counter() - t0
                t_md += dt
                u, B_md = u_new, B_new
                rod_length, lever, inertia = rod_new, lever_new, inertia_new
                fB, ta = ends()
                if progress is not None and (k + 1) % _PROGRESS_EVERY == 0:
                    progress(_PROGRESS_EVERY)
        except _Blowup as why:
            success, reason = False, str(why)
        finally:
            moordyn.Close(system)
    if progress is not None and n % _PROGRESS_EVERY:
        progress(n % _PROGRESS_EVERY)
    keep = slice(0, k_done + 1)
    extra = {"breaking_strength_N": model.robot.breaking_strength_N, "cable_force_B_N": fB_rec[keep],
             "cable_energy_J": None if E_cab is None else E_cab[keep], "rod_length_series_m": rod_rec[keep],
             "P_command_m": None if P_cmd is None else P_cmd[keep],
             "node_sample_index": snap_at[snap_at <= k_done], "cable_nodes_m": nodes_rec[snap_at <= k_done]}
    if catch is not None:
        if captured is None:
            captured, why = False, "the hook never reached the rope plane within the run"
        extra.update(rope_force_N=rope_rec[keep], uav_position_m=uav_rec[keep], uav_mass_kg=catch.mass_kg,
                     captured=captured, capture_reason=why, engage_time_s=t_engage, rope_impulse_Ns=rope_J,
                     uav_load_impulse_Ns=load_J,
                     uav_momentum_change_Ns=catch.mass_kg * (v_uav - v_approach))
    return CaptureResult(scenario, time_s[keep], P[keep], tA[keep], tB[keep], L0_rec[keep], reel[keep],
                         tA[keep] * reel[keep], success, reason,
                         float(rod_rec[0]), float(inertia0), model.segments, dt, dtm, n_settle * dt, impulse_Ns,
                         None if impulse_Ns is None else float(impulse_time_s), static_P_m, static_tension_B_N,
                         moordyn_version(), time.perf_counter() - wall0, md_time, model.robot.breaking_strength_N,
                         **extra)


# ------------------------------------------------------------------ the ring-down

def ring_down_frequencies(result: CaptureResult, E: np.ndarray, after_s: float | None = None) -> np.ndarray:
    """Dominant frequency [Hz] of P's motion along each row of E (k, 3) after the impulse (or after
    ``after_s``): the FFT peak (Hann window, zero-padded x16, parabolic interpolation), refined by a
    least-squares fit of one damped sinusoid."""
    from scipy.optimize import curve_fit

    t0 = result.impulse_time_s if after_s is None else after_s
    sel = result.time_s > t0 + 0.5 * result.coupling_dt_s
    t = result.time_s[sel] - result.time_s[sel][0]
    out = []
    for e in np.atleast_2d(E):
        x = result.P_m[sel] @ e
        x = x - x[len(x) // 2:].mean()
        n = len(x)
        nfft = 16 * int(2 ** np.ceil(np.log2(n)))
        spec = np.abs(np.fft.rfft(x * np.hanning(n), nfft))
        spec[0] = 0.0
        i = int(np.argmax(spec))
        if 0 < i < len(spec) - 1:
            a, b, c = np.log(spec[i - 1:i + 2] + 1e-300)
            i = i + 0.5 * (a - c) / (a - 2 * b + c)
        f0 = i / (nfft * result.coupling_dt_s)

        def ring(tt, A, zeta_w, f, ph, c0):
            return A * np.exp(-zeta_w * tt) * np.cos(2 * np.pi * f * tt + ph) + c0

        A0 = np.abs(x).max()
        try:
            p, _ = curve_fit(ring, t, x, p0=[A0, 1.0, f0, 0.0, 0.0], maxfev=20000)
            f = abs(p[2]) if abs(abs(p[2]) - f0) < 0.2 * f0 else f0  # keep the FFT peak if the fit wandered
        except RuntimeError:
            f = f0
        out.append(f)
    return np.array(out)


# ------------------------------------------------------------------ scenarios

def run_capture(params: Params, scenario: str = "catch", point_m=None, ctll_N: float | None = None,
                duration_s: float | None = None, segments: int | None = None, impulse_Ns=None,
                rod_inertia_kg_m2: float | None = None, compensated: bool = False,
                settle_s: float | None = None, progress=None, uav_mass_kg: float | None = None,
                closing_speed_mps: float | None = None, hook_offset_m=(0.0, 0.0), to_m=None,
                speed_mps: float | None = None, feedback_gain: float | None = None, path=None,
                check_only: bool = False) -> CaptureResult | None:
    """A scenario at the commanded point ``point_m`` (default: the design's reference centre) and
    CTLL (default ``design.reference_ctll_N``): the winches hold the inverse-statics L0
    (:func:`aircdpr.statics.tension_distribution`), the rod starts at rest at the forward-statics
    pose on the exact cable model (:func:`aircdpr.statics.forward_statics` with ``cable_model="exact"``,
    started from the commanded point), the cables in their exact static shapes; ``impulse``
    strikes P with ``impulse_Ns`` at ``capture.impulse_time_s``; ``catch`` flies a UAV
    (:func:`catch_model`: ``uav_mass_kg``, ``closing_speed_mps``, ``hook_offset_m`` lateral and
    vertical off P) into the rope at P, and its held static pose (the settle target, ``static_P_m``)
    is the forward statics with the UAV's load at P (:func:`aircdpr.load.uav_load_N`). The tension
    limit is T_max (``Params.tension_limit_N``). ``move`` commands the straight path from the point
    to ``to_m`` at ``speed_mps`` (:func:`straight_path`; every point of it in the workspace) through
    a :class:`WinchController` (the winch limits of ``[capture]``, ``feedback_gain`` default
    ``capture.feedback_gain``, ``compensated``), the rod's length following |P_c| at
    ``capture.rod_speed_max_mps``; its ``static_P_m`` is the forward statics (exact cable model) of
    the final feed-forward commands, L0_ff(to) and |to|. ``track`` flies ``path`` = (t_s (m,), P_m
    (m, 3)), a time-stamped commanded path from the point (e.g. a mission run's tracker command,
    :func:`aircdpr.mission.commanded_path`), through the same controller (:func:`track_controller`);
    ``move_to_m`` is then the path's end and ``move_speed_mps`` its peak speed. Bad input raises
    ValueError naming the option, before any run: ``duration_s``, ``segments``, ``settle_s``, ``uav_mass_kg``,
    ``closing_speed_mps`` and ``feedback_gain`` by the rules of their parameter keys (:func:`with_arguments`);
    the CTLL below the breaking strength; the point's statics (key ``point``; ``uav_load`` when it cannot
    hold the caught UAV); the steps (:func:`check_rod_step`, :meth:`CatchModel.check_step`) and the impulse
    (:func:`check_impulse`). ``check_only``: return None once all of that passed, without running."""
    if scenario not in SCENARIOS:
        raise ValueError(f"scenario: unknown '{scenario}' ({'|'.join(SCENARIOS)})")
    params = with_arguments(params, duration=duration_s, segments=segments, settle_s=settle_s, uav_mass=uav_mass_kg,
                            closing_speed=closing_speed_mps, feedback_gain=feedback_gain)
    model = capture_model(params, rod_inertia_kg_m2=rod_inertia_kg_m2)
    cap = params.capture
    if point_m is None:
        params.require("design")
        point_m = params.design.reference_center_m
    P = np.asarray(point_m, float).reshape(3)
    if params.workspace is not None and not workspace_mask(P[None], params.robot, params.workspace)[0]:
        raise ValueError(f"point: {P.tolist()} is outside the workspace")
    if ctll_N is None:
        params.require("design")
        ctll_N = params.design.reference_ctll_N
    _check_number("ctll", ctll_N, strict=False)
    check_ctll(params, [ctll_N], "ctll")
    duration_s = cap.duration_s
    kick_t = None
    check_times(params, scenario, duration_s)
    if scenario == "impulse":
        if impulse_Ns is None:
            raise ValueError("impulse: the impulse scenario needs an impulse IX,IY,IZ [N s]")
        kick_t = cap.impulse_time_s
    else:
        impulse_Ns = None
    controller = None
    if scenario == "move":
        controller = move_controller(params, P, to_m, speed_mps, float(ctll_N), duration_s, None,
                                     compensated, model.coupling_dt_s)
        to, gain = controller.path_m[-1], controller.gain
    elif to_m is not None or speed_mps is not None:
        raise ValueError(f"to: --to and --speed only with the move scenario (got {scenario})")
    if scenario == "track":
        if path is None:
            raise ValueError("path: the track scenario needs a commanded path (t_s, P_m)")
        controller = track_controller(params, P, path[0], path[1], float(ctll_N), duration_s, None,
                                      compensated, model.coupling_dt_s)
        to, gain = controller.path_m[-1], controller.gain
        t_path, P_path = np.asarray(path[0], float), np.asarray(path[1], float)
        speed_mps = 0.0 if t_path.size < 2 else float(
            (np.linalg.norm(np.diff(P_path, axis=0), axis=1) / np.diff(t_path)).max())
    elif path is not None:
        raise ValueError(f"path: a commanded path only with the track scenario (got {scenario})")
    catch = None
    if scenario == "catch":
        catch = catch_model(params, hook_offset_m=hook_offset_m)
    td = tension_distribution(P[None], float(ctll_N), model.robot, compensated=compensated)
    if not td.success[0]:
        raise ValueError(f"point: {P.tolist()} at ctll {ctll_N} N: {td.reason[0]}")
    L0 = td.L0_m[0]
    rod_length = float(np.linalg.norm(P))
    pose = forward_statics(np.array([rod_length]), L0[None], model.robot, start_P=P[None], cable_model="exact")
    if not pose.success[0]:
        raise ValueError(f"point: {P.tolist()} at ctll {ctll_N} N has no static pose on the exact cable model: "
                         f"{pose.reason[0]}")
    P0, tB0 = pose.P_m[0], pose.t_B_N[0]
    check_rod_step(model, pose, rod_length)
    if impulse_Ns is not None:
        check_impulse(model, pose, rod_length, impulse_Ns)
    held = None
    if catch is not None:
        catch.check_step(model.coupling_dt_s, model.inertia(rod_length) / rod_length ** 2)
        uav = dataclasses.replace(uav_model(params), mass_kg=catch.mass_kg)
        held = forward_statics(np.array([rod_length]), L0[None], model.robot, start_P=P0[None], cable_model="exact",
                               load_N=uav_load_N(uav))
        if not held.success[0]:
            raise ValueError(f"uav_load: {P.tolist()} at ctll {ctll_N} N cannot hold the UAV's load ({catch.mass_kg:g} kg) "
                             f"on the exact cable model: {held.reason[0]}")
    if controller is not None:
        to_L0 = controller.L0_ff_m[-1]
        held = forward_statics(np.array([float(np.linalg.norm(to))]), to_L0[None], model.robot, start_P=to[None],
                               cable_model="exact")
        if not held.success[0]:
            raise ValueError(f"to: {to.tolist()} at ctll {ctll_N} N has no static pose on the exact cable model: "
                             f"{held.reason[0]}")
    if check_only:
        return None
    r = simulate(model, L0, rod_length, P0, duration_s, impulse_Ns, kick_t, scenario, P0,
                 np.linalg.norm(tB0, axis=1), tB0, progress=progress, catch=catch, controller=controller)
    extra = {}
    if controller is not None:
        extra.update(static_P_m=held.P_m[0], static_tension_B_N=np.linalg.norm(held.t_B_N[0], axis=1), move_to_m=to,
                     move_speed_mps=float(speed_mps), feedback_gain=float(gain), compensated=bool(compensated))
    if params.analysis is not None:
        extra["tension_limit_N"] = float(params.tension_limit_N)
    if held is not None and r.captured:
        extra.update(static_P_m=held.P_m[0], static_tension_B_N=np.linalg.norm(held.t_B_N[0], axis=1))
    return dataclasses.replace(r, point_m=P, ctll_N=float(ctll_N), **extra)


def check_times(params: Params, scenario: str, duration_s: float) -> None:
    """Refuse (ValueError naming ``duration``) a run of ``duration_s`` that ends before its event: the
    impulse at ``capture.impulse_time_s``, the hook crossing the rope at ``capture.catch_time_s``."""
    cap = params.capture
    for name, event, what in (("impulse", cap.impulse_time_s, "the impulse at capture.impulse_time_s"),
                              ("catch", cap.catch_time_s, "the hook crosses the rope at capture.catch_time_s")):
        if scenario == name and event >= duration_s:
            raise ValueError(f"duration: {duration_s:g} s ends before {what} = {event:g} s")


def sampled_path(t_s, path_m, dt_s: float, n: int) -> np.ndarray:
    """A time-stamped path ``path_m`` (m, 3) [m] at times ``t_s`` (m,) [s] (from 0, increasing)
    sampled at the coupling steps k dt_s, k = 0..n: linear in time between the stamps (the mission's
    command moves at constant speed between its frames), held at its last point after the end."""
    t, p = np.asarray(t_s, float), np.asarray(path_m, float)
    tk = dt_s * np.arange(n + 1)
    return np.stack([np.interp(tk, t, p[:, i]) for i in range(3)], axis=-1)


def track_controller(params: Params, point_m, path_t_s, path_m, ctll_N: float, duration_s: float,
                     feedback_gain: float | None = None, compensated: bool = False,
                     coupling_dt_s: float | None = None) -> WinchController:
    """The :class:`WinchController` of the ``track`` scenario: the commanded path ``path_m`` (m, 3)
    [m] at times ``path_t_s`` (m,) [s] after the release (e.g. a mission's tracker command,
    :func:`aircdpr.mission.commanded_path`), sampled by :func:`sampled_path` (the ``[capture]``
    winch limits and ``feedback_gain`` unless given). Cheap (no simulation): the whole check of a
    track's input. Raises ValueError naming ``path`` (not finite, times not increasing from 0, not
    starting at ``point_m``, leaving the workspace, no inverse statics) or ``duration`` (shorter
    than the path)."""
    t, p = np.asarray(path_t_s, float), np.asarray(path_m, float)
    if t.ndim != 1 or not t.size or p.shape != (t.size, 3):
        raise ValueError(f"path: times (m,) and points (m, 3) expected, got {t.shape} and {p.shape}")
    if not (np.isfinite(t).all() and np.isfinite(p).all()):
        raise ValueError("path: the commanded path has non-finite times or points")
    if t[0] != 0 or np.any(np.diff(t) <= 0):
        raise ValueError("path: its times must start at 0 s and increase")
    P = np.asarray(point_m, float).reshape(3)
    if np.abs(p[0] - P).max() > 1e-9:
        raise ValueError(f"path: it starts at {list(p[0])}, not at the point {list(P)}")
    if t[-1] > duration_s:
        raise ValueError(f"duration: {duration_s:g} s is shorter than the commanded path ({t[-1]:.4g} s)")
    params = with_arguments(params, feedback_gain=feedback_gain)
    cap = params.capture
    gain = cap.feedback_gain
    dt = cap.coupling_dt_s if coupling_dt_s is None else coupling_dt_s
    path = sampled_path(t, p, dt, int(round(duration_s / dt)))
    if params.workspace is not None:
        out = ~workspace_mask(path, params.robot, params.workspace)
        if out.any():
            raise ValueError(f"path: the commanded path leaves the workspace at {list(np.round(path[np.argmax(out)], 6))} "
                             f"(t = {np.argmax(out) * dt:.4g} s)")
    return WinchController(robot_model(params), path, float(ctll_N), dt, cap.winch_speed_max_mps,
                           cap.winch_accel_max_mps2, gain, compensated,
                           (params.robot.rod_length_min_m, params.robot.rod_length_max_m), cap.feedback_damping_s)

