"""Typed, validated parameters and TOML presets.

Every physical constant the package uses lives here, with its unit in the field name, and is
loaded from a TOML preset shipped in ``aircdpr/presets`` (``paper`` is the paper's Table 3).

How a parameter set is built (one rule for ``--config`` and ``--set``):

* Layers, applied in order: the preset, the user's TOML file (``--config``; it may name its base with a
  top-level ``preset = "..."``), then the ``--set section.key=value`` overrides (values in TOML syntax).
* A table that is a *section* (``[robot]`` in a file, ``--set 'robot={pb_m = 0.9}'``) is merged key by key
  over the layers below; any other value, including a table-valued parameter such as
  ``workspace.reference_points_m``, replaces the value below whole. An empty section table is refused
  (it would be a silent no-op); an unknown table, empty or not, is an unknown key.
* ``cable.area_m2`` follows ``cable.diameter_m``: a layer (the file, or the ``--set`` list) that sets the
  diameter without the area also sets ``area_m2 = pi D^2 / 4``; give both to keep a different area
  (e.g. a stranded rope's metallic area); an area above pi D^2 / 4 is refused.
* Strict types: a number is a TOML integer or float (``4`` is fine for a float; ``true`` and ``"4"`` are not
  numbers); a whole number (``min_detections``) must be an integer; a list must be a list (``-80.0`` is not a
  velocity vector). :data:`StrictFloat`, :data:`StrictInt`, :data:`StrictBool` are exported for other files'
  validators.

Then the whole tree is validated before anything is computed; the first problem is refused with a
:class:`ParameterError` naming the source (the preset, the file, or ``--set``) and the key. Besides each
value's own range, a set must be consistent: ``robot.ctll_upper_N`` at or above every CTLL level and the
reference CTLL; ``cable.breaking_strength_N`` above the largest of them (a tension limit
``Params.tension_limit_N`` below a CTLL is allowed: no point can then hold a load, which the capacity margin says); an airflow along -x when ``rod_fit`` is present (the Appendix A fits' domain); each
``workspace.interception_size_m`` a whole number of grid steps; ``design.reference_center_m`` an
interception-space centre on the lattice whose whole interception space lies in the workspace;
``workspace.reference_points_m`` in the workspace; a non-zero ``cable_test.end_force_direction`` that is not
vertical. ``design.reference_ctll_N`` need not be one of ``analysis.ctll_levels_N``: the reference design is
evaluated on its own (and ``--ctll-step`` adds it to the levels). What a set implies is estimated from its
fields (:func:`workload`) and refused beyond stated bounds: any array of the workspace grid or of the
interception-centre search above :data:`MAX_ARRAY_BYTES`, a design database of more than
:data:`MAX_POINT_EVALUATIONS` point solutions (grid points x CTLL levels, about 0.1 ms each), a mission of
more than :data:`MAX_MISSION_STEPS` time steps, a capture (:func:`capture_work`) recording more than
:data:`MAX_CAPTURE_BYTES` or of more than :data:`MAX_CAPTURE_NODE_STEPS` MoorDyn node steps. Loads are bounded
by :data:`MAX_BREAKING_LOADS` breaking strengths: the ``[uav]`` UAV's weight and drag, the blocking rope's
largest force on the UAV arriving at ``capture.closing_speed_mps``, the airflow's drag on the robot's longest
cable and on the cable test's (:func:`check_load`, :func:`check_airflow` give the same rules to options). A
command's option that sets a key (``capture --segments``) passes that key's rules (``load_params(options=...)``,
:func:`override`), so every limit is stated once, here.
"""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources
from pathlib import Path
from collections.abc import Mapping
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (BaseModel, BeforeValidator, ConfigDict, Field, TypeAdapter, ValidationError,
                      field_validator, model_validator, PrivateAttr)
from pydantic_core import PydanticCustomError
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    from collections.abc import Iterable

    from numpy.typing import ArrayLike

__all__ = [
    "ParameterError",
    "StrictFloat",
    "StrictInt",
    "StrictBool",
    "Vector3",
    "validate_value",
    "CableParams",
    "AirParams",
    "RobotParams",
    "UavParams",
    "RodFitParams",
    "WorkspaceParams",
    "AnalysisParams",
    "CableTestParams",
    "DesignParams",
    "MissionParams",
    "Params",
    "available_presets",
    "load_params",
    "parse_override",
    "read_toml",
    "workspace_mask",
    "outside_reason",
    "interception_offsets_m",
    "workload",
    "check_workload",
    "MAX_ARRAY_BYTES",
    "MAX_POINT_EVALUATIONS",
    "MAX_MISSION_STEPS",
    "MAX_BREAKING_LOADS",
    "MAX_SPEED_MPS",
    "MAX_ACCEL_MPS2",
    "MAX_FEEDBACK_GAIN",
    "MAX_CAPTURE_SEGMENTS",
    "MAX_CAPTURE_DURATION_S",
    "MAX_CAPTURE_NODE_STEPS",
    "MAX_CAPTURE_BYTES",
    "CAPTURE_FLOATS_PER_SAMPLE",
    "CAPTURE_NODE_SNAPSHOTS",
    "CaptureParams",
    "CarrierParams",
    "MAX_LOAD_FACTOR",
    "MAX_GUST_MPS",
    "MAX_TURBULENCE_MPS",
    "GUST_LENGTH_MIN_M",
    "GUST_LENGTH_MAX_M",
    "DRYDEN_SCALE_M",
    "override",
    "check_load",
    "check_ctll",
    "check_airflow",
    "moordyn_line_mass_kg_m",
    "moordyn_step_s",
    "capture_work",
    "cable_internal_damping_N_s",
    "DAMPING_STEP_LIMIT",
    "shortest_cable_m",
    "capture_work_problem",
]

MAX_ARRAY_BYTES = 2 * 2**30  # 2 GiB: one float64 array of the grid or of the centre search
MAX_POINT_EVALUATIONS = 20_000_000  # grid points x CTLL levels: ~0.1 ms each, i.e. under an hour
MAX_MISSION_STEPS = 1_000_000  # (start_distance / closing_speed + horizon_margin) x camera rate
# A load at P (the held UAV's, --load, the rope's peak in a catch) or the weight and drag along one cable beyond
# this many breaking strengths is a typo, not a load: four cables at their breaking strength hold at most 4 S.
MAX_BREAKING_LOADS = 4.0
# The speed of sound at sea level (ISA, 15 degC): no drive of the robot moves faster and no UAV closes faster;
# the quasi-steady drag of the caught UAV (0.5 rho C_D A |v| v) is a subsonic model.
MAX_SPEED_MPS = 340.0
MAX_ACCEL_MPS2 = 1000.0  # about 100 g: a winch drum accelerating its cable faster is a typo, not a drive
MAX_FEEDBACK_GAIN = 10.0  # the move's path correction g: g = 3 is already unstable at the initial design (measured)
MAX_CABLE_INTERNAL_DAMPING_N_S = 1e5  # capture.cable_internal_damping_N_s: with the paper's EA = 1.26e5 N a
# relaxation time BA / EA of 0.8 s, a loss factor 2 pi f BA / EA of 10 at the rod's 2 Hz: far beyond any rope
MAX_CAPTURE_SEGMENTS = 200  # MoorDyn's cost grows as N^2 (dtM ~ 1/N): 200 segments ~ 100x the default's
MAX_CAPTURE_DURATION_S = 600.0  # the longest capture run (and any time of the [capture] section) [s]
# MoorDyn's work of one capture: coupling steps x its internal steps per coupling step x cable nodes; measured
# 3.3 us per node step with 20 segments on a 2-core machine at load average 5.6 (about 2 h for 2e9; the issue's
# 113 s for 0.1 s at 300 segments, 1.5e8 node steps, is 0.74 us each)
MAX_CAPTURE_NODE_STEPS = 2e9
MAX_CAPTURE_BYTES = 256 * 2**20  # the series a capture records, in memory (its files and figures copy them)
# float64 numbers a capture records per coupling step: time 1, P 3, tensions at A and B 4 + 4, lengths 4, reel
# speeds 4, winch power 4, the cables' force on B 3, the rod's length 1, the commanded path 3, the cables'
# energy 1, the rope's force 1 and the UAV's position 3 (tests/test_params.py sums a run's arrays)
CAPTURE_FLOATS_PER_SAMPLE = 36
CAPTURE_NODE_SNAPSHOTS = 300  # cable shapes (4 x (segments + 1) nodes) a capture keeps: the animation's frames


class ParameterError(ValueError):
    """A parameter file or override is malformed; the message names the key and the source."""


# ------------------------------------------------------------------ strict value types

def _show(v: Any) -> str:
    """A value as the user wrote it (TOML spelling), without numpy reprs."""
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (np.integer, np.floating)):
        v = v.item()
    if isinstance(v, float):
        text = f"{v:.10g}"
        return text if any(c in text for c in ".ein") else text + ".0"  # 5.0 is not the integer 5
    if isinstance(v, int):
        return str(v) if abs(v) < 10**15 else f"an integer of {len(str(abs(v)))} digits"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_show(x) for x in v) + "]"
    if isinstance(v, dict):
        return "a table"
    return type(v).__name__


def _num(v: float) -> str:
    """A number in prose (followed by its unit)."""
    return f"{float(v):.10g}"


def _bad(msg: str, v: Any) -> PydanticCustomError:
    return PydanticCustomError("aircdpr_value", msg + ", got {got}", {"got": _show(v)})


def _number(v: Any) -> float:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise _bad("must be a number", v)
    try:
        f = float(v)
    except OverflowError:
        raise _bad("must be a finite number", v) from None
    if not math.isfinite(f):
        raise _bad("must be a finite number", v)
    return f


def _integer(v: Any) -> int:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
        raise _bad("must be a whole number", v)
    return int(v)


def _boolean(v: Any) -> bool:
    if not isinstance(v, (bool, np.bool_)):
        raise _bad("must be true or false", v)
    return bool(v)


def _sequence(n: int | None, what: str):
    def check(v: Any) -> list:
        if not isinstance(v, (list, tuple, np.ndarray)):
            raise _bad(f"must be a list of {what}", v)
        if (n is not None and len(v) != n) or (n is None and len(v) == 0):
            raise _bad(f"must be a list of {what}", v)
        return list(v)
    return check


#: A finite number: a TOML float or integer (converted to float); not a boolean or a string.
StrictFloat = Annotated[float, BeforeValidator(_number)]
#: A whole number: a TOML integer; not a float, a boolean or a string.
StrictInt = Annotated[int, BeforeValidator(_integer)]
#: ``true`` or ``false`` only.
StrictBool = Annotated[bool, BeforeValidator(_boolean)]
_NonNeg = Annotated[StrictFloat, Field(ge=0)]
_Pos = Annotated[StrictFloat, Field(gt=0)]
#: A list of exactly 3 numbers [x, y, z].
Vector3 = Annotated[tuple[StrictFloat, StrictFloat, StrictFloat], BeforeValidator(_sequence(3, "3 numbers [x, y, z]"))]
_NonNeg3 = Annotated[tuple[_NonNeg, _NonNeg, _NonNeg], BeforeValidator(_sequence(3, "3 numbers >= 0"))]
_Pos3 = Annotated[tuple[_Pos, _Pos, _Pos], BeforeValidator(_sequence(3, "3 numbers > 0"))]
_NonNeg2 = Annotated[tuple[_NonNeg, _NonNeg], BeforeValidator(_sequence(2, "2 numbers >= 0"))]
_NonNegList = Annotated[tuple[_NonNeg, ...], BeforeValidator(_sequence(None, "one or more numbers >= 0"))]
_PosList = Annotated[tuple[_Pos, ...], BeforeValidator(_sequence(None, "one or more numbers > 0"))]


def _cross(key: str, msg: str, *related: str) -> PydanticCustomError:
    """A rule between values: reported under ``key``; ``related`` keys name where the cause may be."""
    return PydanticCustomError("aircdpr_rule", "{text}", {"key": key, "related": (key, *related), "text": msg})


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


# ------------------------------------------------------------------ sections

class CableParams(_Model):
    """Cable properties (Table 3; Section 4.1.1 for the cable test)."""

    diameter_m: StrictFloat = Field(gt=0, description="D, cable diameter [m]")
    area_m2: StrictFloat = Field(gt=0, description="A, cross-sectional area [m^2] (pi D^2/4 when a layer "
                                 "sets only the diameter)")
    youngs_modulus_Pa: StrictFloat = Field(gt=0, description="E, Young's modulus [Pa]")
    density_kg_m3: StrictFloat = Field(ge=0, description="rho_c, cable density [kg/m^3] (0: massless)")
    breaking_strength_N: StrictFloat = Field(gt=0, description="minimum breaking load [N]: a solution with a "
                                             "larger tension is a failure (not printed in the paper; see the presets)")

    @model_validator(mode="after")
    def _area_fits(self) -> "CableParams":
        circle = math.pi * self.diameter_m * self.diameter_m / 4  # ** would raise OverflowError at 1e200
        if self.area_m2 > circle * (1 + 1e-3):  # the paper's 7.854e-5 rounds pi D^2/4 up by 2e-6
            raise _cross("cable.area_m2", f"{_num(self.area_m2)} m^2 exceeds the full section pi D^2/4 = "
                         f"{circle:.4g} m^2 of cable.diameter_m = {_num(self.diameter_m)} m (set only the diameter "
                         "to derive the area)", "cable.diameter_m")
        return self

    @property
    def EA(self) -> float:
        """Axial stiffness E*A [N]."""
        return self.youngs_modulus_Pa * self.area_m2

    @property
    def mass_per_length_kg_m(self) -> float:
        """rho_c * A [kg/m], per unit unstretched length."""
        return self.density_kg_m3 * self.area_m2


class AirParams(_Model):
    """Airflow seen by the cables and the rod (Eq. 4, Table 3)."""

    density_kg_m3: StrictFloat = Field(ge=0, description="rho_a, air density [kg/m^3]")
    velocity_mps: Vector3 = Field(description="V_w, airflow velocity [m/s]")
    friction_coefficient: StrictFloat = Field(ge=0, description="c_t, skin-friction coefficient [-]")
    drag_coefficient: StrictFloat = Field(ge=0, description="c_n, pressure-drag coefficient [-]")


class RobotParams(_Model):
    """CDPR geometry and rod (Section 3.2, Table 3). z points down, x forward."""

    span_x_m: StrictFloat = Field(gt=0, description="d1, anchor span along x [m]")
    span_y_m: StrictFloat = Field(gt=0, description="d2, anchor span along y [m]")
    rod_mass_kg: StrictFloat = Field(ge=0, description="m, telescopic rod mass [kg]")
    rod_length_min_m: StrictFloat = Field(gt=0, description="|OP|min [m]")
    rod_length_max_m: StrictFloat = Field(gt=0, description="|OP|max [m]")
    pb_m: StrictFloat = Field(ge=0, description="|PB|, distance from P to the cable attachment B [m] "
                              "(not printed in the paper; 0.8 m is fitted to E of Table 4)")
    ctll_upper_N: StrictFloat | None = Field(default=None, gt=0,
                                             description="optional cable tension upper limit [N]")
    rod_mass_spread: StrictFloat = Field(
        ge=0, le=1, description="s, spread of the rod's mass along |OP| (not in the paper; assumption): "
        "I_O = m |OP|^2 (mu^2 + s mu (1 - mu)) about O, mu from (A1); 0 = all mass at the centre of gravity, "
        "1 = the widest spread a mass on OP with that centre allows (at O and P), 1/3 = a uniform rod")
    end_effector_mass_kg: StrictFloat = Field(
        ge=0, description="mass at P of the camera, blocking rope and their frame [kg] (not in the paper; "
        "assumption); its inertia enters the natural frequencies and the capture dynamics, its weight is taken "
        "as part of the paper's M_mg fit (not added in the statics)")
    end_effector_mass_counting: Literal["in_rod_fit", "added"] = Field(
        "in_rod_fit", description="how the end-effector's mass counts, once: 'in_rod_fit' (default) it is part "
        "of the paper's rod mass m at P, the weight in the M_mg fit (A3) and the inertia I_O of the rest, "
        "m - m_ee, about O with the centre of gravity of (A1) kept; 'added' (the former model) its mass at P "
        "adds to the inertia of all of m, its weight not modelled")

    @model_validator(mode="after")
    def _lengths(self) -> "RobotParams":
        if self.rod_length_max_m <= self.rod_length_min_m:
            raise _cross("robot.rod_length_max_m", f"must exceed robot.rod_length_min_m = "
                         f"{_num(self.rod_length_min_m)} m, got {_num(self.rod_length_max_m)}", "robot.rod_length_min_m")
        if self.end_effector_mass_counting == "in_rod_fit" and self.end_effector_mass_kg > self.rod_mass_kg:
            raise _cross("robot.end_effector_mass_kg", f"{_num(self.end_effector_mass_kg)} kg is more than the rod's "
                         f"robot.rod_mass_kg = {_num(self.rod_mass_kg)} kg it is part of "
                         "(robot.end_effector_mass_counting = 'in_rod_fit')", "robot.rod_mass_kg",
                         "robot.end_effector_mass_counting")
        if self.pb_m >= self.rod_length_min_m:
            raise _cross("robot.pb_m", f"must be shorter than robot.rod_length_min_m = "
                         f"{_num(self.rod_length_min_m)} m, got {_num(self.pb_m)}", "robot.rod_length_min_m")
        return self

    def anchors(self) -> np.ndarray:
        """A_i on the platform plane z = 0 [m], shape (4, 3).

        Order: 1 front-left (+x, +y), 2 front-right (+x, -y), 3 rear-right, 4 rear-left, so that
        t1/t4 are the front/rear cables the paper plots in Figure 13 and t2, t3 their y-mirrors.
        """
        a, b = self.span_x_m / 2, self.span_y_m / 2
        return np.array([[a, b, 0.0], [a, -b, 0.0], [-a, -b, 0.0], [-a, b, 0.0]])


class UavParams(_Model):
    """The caught UAV at P (not in the paper: our defaults, see the preset)."""

    mass_kg: StrictFloat = Field(gt=0, description="UAV mass [kg]")
    drag_area_m2: StrictFloat = Field(ge=0, description="C_D A of the caught UAV at the flow of [air] [m^2]: "
                                      "drag 0.5 rho_a C_D A |V_w| V_w")
    lift_fraction: StrictFloat = Field(ge=0, le=1, description="share of its weight the UAV's wing still "
                                       "carries once caught [-] (0: wings retracted, Section 2)")
    model: Literal["point", "rigid"] = Field(
        description="the caught UAV in the catch: 'point', a point mass at its hook (drag_area_m2, lift_fraction); "
        "'rigid', a rigid body in the vertical plane (x, z, pitch; lateral y a translation) with lift, drag and "
        "pitching moment linear in its angle of attack about the approach's trim, and its hook off its c.g.")
    hook_contact: Literal["point", "sliding"] = Field(
        description="the hook on the blocking rope: 'point', the rope pulls towards P; 'sliding', the hook slides "
        "freely along the rope, which spans mission.rope_span_m laterally at P (pulled back at its ends)")
    thrust_cut_s: StrictFloat = Field(ge=0, le=MAX_CAPTURE_DURATION_S, description="the thrust, which balances "
                                      "the drag on the approach, falls linearly to 0 over this time after the "
                                      "hook-up [s] (0: cut at once)")
    wings: Literal["out", "retracted"] = Field(
        description="rigid: the wings after the hook-up: 'out', they keep flying (lift and pitching moment at the "
        "angle of attack: the towed UAV finds its trim); 'retracted', lift and pitching moment fade linearly to 0 "
        "over wing_retract_s and the drag to the point model's drag_area_m2 (Section 2, step (3))")
    wing_retract_s: StrictFloat = Field(ge=0, le=MAX_CAPTURE_DURATION_S, description="rigid, wings = "
                                        "'retracted': the time over which the wings retract after the hook-up [s] "
                                        "(0: at once)")
    # the rigid model's airframe (uav.model = 'rigid'); the bounds only refuse what no airframe has
    wing_area_m2: StrictFloat = Field(gt=0, le=100, description="rigid: wing area S [m^2]")
    chord_m: StrictFloat = Field(gt=0, le=10, description="rigid: mean aerodynamic chord c [m]")
    pitch_inertia_kg_m2: StrictFloat = Field(gt=0, le=1e4, description="rigid: pitch inertia I_yy about the c.g. "
                                             "[kg m^2]")
    lift_coefficient_0: StrictFloat = Field(gt=-2, lt=2, description="rigid: C_L0, the lift coefficient at zero "
                                            "angle of attack [-] (|C_L| < 2: no wing lifts more before it stalls)")
    lift_slope_per_rad: StrictFloat = Field(ge=0, le=2 * math.pi, description="rigid: C_L_alpha [1/rad], at most "
                                            "2 pi (thin-aerofoil theory; a finite wing's is less)")
    drag_coefficient_0: StrictFloat = Field(ge=0, le=2, description="rigid: C_D0, the zero-lift drag coefficient on "
                                            "wing_area_m2 [-]")
    induced_drag_factor: StrictFloat = Field(ge=0, le=1, description="rigid: k of the polar C_D = C_D0 + k C_L^2, "
                                             "1 / (pi e AR) [-]")
    moment_slope_per_rad: StrictFloat = Field(gt=-20, le=0, description="rigid: C_m_alpha [1/rad], <= 0: a "
                                              "statically stable airframe (an unstable one needs its autopilot, "
                                              "not modelled); the elevator holds the approach's trim")
    pitch_damping: StrictFloat = Field(gt=-200, le=0, description="rigid: C_m_q, the pitching moment per "
                                       "q c / (2 V) [-], <= 0")
    tow_point_x_m: StrictFloat = Field(gt=-5, lt=5, description="rigid: the hook from the c.g. along the UAV's "
                                       "body x (forward) [m]")
    tow_point_z_m: StrictFloat = Field(gt=-5, lt=5, description="rigid: the hook from the c.g. along the UAV's "
                                       "body z (down; < 0 on its back) [m]")


class RodFitParams(_Model):
    """Coefficients of the Appendix A fits, with the flow they were fitted at.

    mu = c0 |OP|^2 + c1 |OP| + c2                                        (A1)
    F_w,x = (fx_amp cos(fx_rate |alpha - fx_centre_deg| + fx_phase) + fx_offset) |OP|   (A4)
    F_w,yz = (fyz_amp sin(fyz_rate alpha + fyz_phase) |OP| + fyz_offset) (cos b, sin b)
    M_w = (mw_amp cos(mw_rate |alpha - mw_centre_deg| + mw_phase) + mw_offset) |OP|^2 n (A5)

    The fits hold for an airflow along -x (Appendix A); other speeds and densities scale by the
    dynamic pressure, so with this section present ``air.velocity_mps`` must be (-v, 0, 0), v >= 0.
    """

    mu_coefficients: Vector3
    fx_amp_N_m: StrictFloat
    fx_rate_per_deg: StrictFloat
    fx_centre_deg: StrictFloat
    fx_phase_rad: StrictFloat
    fx_offset_N_m: StrictFloat
    fyz_amp_N_m: StrictFloat
    fyz_rate_per_deg: StrictFloat
    fyz_phase_rad: StrictFloat
    fyz_offset_N: StrictFloat
    mw_amp_N_per_m: StrictFloat
    mw_rate_per_deg: StrictFloat
    mw_centre_deg: StrictFloat
    mw_phase_rad: StrictFloat
    mw_offset_N_per_m: StrictFloat
    reference_speed_mps: StrictFloat = Field(gt=0)
    reference_air_density_kg_m3: StrictFloat = Field(gt=0)
    mw_direction: Literal["physical", "printed"] = Field(
        description="'physical': (0, sin b, -cos b), normal to the plane of x and the rod; "
        "'printed': (0, sin b, +cos b) as printed in (A5)")


class WorkspaceParams(_Model):
    """Workspace grid and geometric constraints (Section 3.3)."""

    grid_step_m: StrictFloat = Field(gt=0)
    z_min_m: StrictFloat = Field(gt=0, description="S_l, minimum P_z [m] (constraint 2)")
    rope_angle_max_deg: StrictFloat = Field(gt=0, lt=90, description="|atan(P_y/P_z)| limit (constraint 3)")
    interception_size_m: _Pos3 = Field(description="l_x, l_y, l_z [m], each a whole number of grid steps")
    reference_points_m: dict[str, Vector3] = Field(
        description="named points in the workspace whose error and tensions are swept over the CTLL (Figure 13) [m]")

    @field_validator("reference_points_m", mode="before")
    @classmethod
    def _refs(cls, v):
        if not isinstance(v, dict) or not v:
            raise _bad("needs at least one named point, e.g. {C1 = [4.8, 0.0, 2.5]}", v)
        return v

    @model_validator(mode="after")
    def _whole_steps(self) -> "WorkspaceParams":
        s = self.grid_step_m
        for axis, size in zip("xyz", self.interception_size_m):
            m = size / s
            if round(m) < 1 or abs(m - round(m)) > 1e-6 * max(1.0, m):
                raise _cross("workspace.interception_size_m", f"l_{axis} = {_num(size)} m of workspace.interception_size_m "
                             f"is not a whole number of grid steps (workspace.grid_step_m = {_num(s)} m)",
                             "workspace.grid_step_m")
        return self


class AnalysisParams(_Model):
    """Error and power analysis settings (Section 4.2)."""

    ctll_levels_N: _NonNegList = Field(description="CTLL levels of the design database [N]")
    tuning_speed_mps: StrictFloat = Field(gt=0, description="v_P, end-effector tuning speed [m/s] (Eq. 13)")
    power_kinematics: Literal["exact", "b_with_p"] = Field(
        description="'exact': cable speeds from the true motion of B; 'b_with_p': v_i = e_i . v_P "
        "(what reproduces the paper's 389 W and 146.5 W)")
    cable_model: Literal["closed", "exact"] = Field(
        default="closed", description="cable model of the forward step: 'closed' (the paper's Eq. 10 with the "
        "small-bending approximation Eq. 7) or 'exact' (the aerodynamic load on the local tangent)")
    safety_factor: StrictFloat = Field(gt=1, description="tension limit T_max = cable.breaking_strength_N / "
                                       "safety_factor [-] (not in the paper; assumption)")

    @field_validator("ctll_levels_N")
    @classmethod
    def _levels(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        return tuple(sorted(set(v)))


class CableTestParams(_Model):
    """The single-cable study of Section 4.1 (Tables 1 and 2)."""

    length_m: StrictFloat = Field(gt=0, description="L0 [m]")
    end_force_N: StrictFloat = Field(gt=0, description="|t_B| [N]")
    end_force_direction: Vector3 = Field(description="direction of t_B: non-zero, not vertical")
    table1_speeds_mps: _NonNegList
    table2_tensions_kN: _PosList
    table2_speed_mps: StrictFloat = Field(ge=0)

    @field_validator("end_force_direction")
    @classmethod
    def _nonzero(cls, v):
        if not any(v):
            raise _bad("must be a non-zero direction", v)
        return v


class DesignParams(_Model):
    """Objective of Eqs. (14)-(15) and its reference design."""

    weights: _NonNeg3 = Field(description="lambda_1..3 for E, P, S: >= 0, not all zero")
    reference_center_m: Vector3 = Field(description="an interception-space centre on the lattice [m]")
    reference_ctll_N: StrictFloat = Field(ge=0, description="evaluated on its own: need not be a CTLL level")

    @field_validator("weights")
    @classmethod
    def _some_weight(cls, v):
        if sum(v) <= 0:
            raise _bad("need a positive weight (all three are zero)", v)
        return v


class MissionParams(_Model):
    """Recovery mission scenario (Section 2); all defaults documented in the preset."""

    closing_speed_mps: StrictFloat = Field(gt=0, description="the UAV's approach speed relative to the carrier over the "
                                           "tracked approach, from start_distance_m to the rope (the camera, "
                                           "filter and interception timing) [m/s]; the hook-up's speed into "
                                           "the rope is capture.closing_speed_mps")
    start_distance_m: StrictFloat = Field(gt=0)
    initial_offset_rms_m: _NonNeg2 = Field(description="lateral y, vertical z [m]")
    gust_rms_m: StrictFloat = Field(ge=0)
    gust_time_constant_s: StrictFloat = Field(gt=0)
    camera_fov_deg: StrictFloat = Field(gt=0, lt=180)
    camera_resolution_px: StrictInt = Field(gt=0)
    camera_rate_hz: StrictFloat = Field(gt=0)
    pixel_noise_px: StrictFloat = Field(ge=0)
    camera_max_range_m: StrictFloat = Field(gt=0)
    uav_size_m: StrictFloat = Field(gt=0)
    hook_height_m: StrictFloat = Field(gt=0)
    rope_span_m: StrictFloat = Field(gt=0)
    robot_max_speed_mps: StrictFloat = Field(gt=0)
    process_noise_mps2: StrictFloat = Field(gt=0, description="q: white-acceleration intensity [m/s^2/sqrt(Hz)]")
    velocity_prior_sd_mps: StrictFloat = Field(gt=0, description="1-sigma of the tracker's initial velocity")
    min_detections: StrictInt = Field(ge=1, description="frames needed before the tracker is trusted")
    horizon_margin_s: StrictFloat = Field(gt=0, description="simulated time beyond the nominal crossing")

    @model_validator(mode="after")
    def _steps(self) -> "MissionParams":
        steps = (self.start_distance_m / self.closing_speed_mps + self.horizon_margin_s) * self.camera_rate_hz
        if steps > MAX_MISSION_STEPS:
            raise _cross("mission.closing_speed_mps", f"one run would take {steps:.3g} time steps "
                         f"((start_distance_m / closing_speed_mps + horizon_margin_s) x camera_rate_hz; "
                         f"limit {MAX_MISSION_STEPS:.0e})", "mission.start_distance_m", "mission.horizon_margin_s",
                         "mission.camera_rate_hz")
        return self


_Time = Annotated[StrictFloat, Field(ge=0, le=MAX_CAPTURE_DURATION_S)]  # a time of the capture: within the longest run
_Speed = Annotated[StrictFloat, Field(gt=0, le=MAX_SPEED_MPS)]


class CaptureParams(_Model):
    """Capture dynamics (on MoorDyn, or the quasi-static cables); all defaults are ours, documented in the preset.

    Bounds: every time within :data:`MAX_CAPTURE_DURATION_S`, every speed below :data:`MAX_SPEED_MPS`;
    the work a run implies (:func:`capture_work`) is bounded with the robot (``Params``)."""

    engine: Literal["moordyn", "quasi-static"] = Field(
        "moordyn", description="the cable engine: 'moordyn' (default) the cables' own dynamics, lumped mass on "
        "MoorDyn, the reference (the cables' transverse modes and inertia, an energy budget, gusts and turbulence); "
        "'quasi-static' each cable in its exact static shape at every step with its drag and internal damping "
        "linearised, ~100x faster, within 3 % of MoorDyn's peaks inside its validity range (a run "
        "outside it is flagged), the steady airflow only")
    segments: StrictInt = Field(ge=2, le=MAX_CAPTURE_SEGMENTS, description="MoorDyn segments per cable")
    coupling_dt_s: StrictFloat = Field(gt=0, description="coupling step between the rod and MoorDyn [s], at most "
                                       "duration_s (a run of at least one step)")
    axial_cfl: StrictFloat = Field(gt=0, le=1, description="MoorDyn's internal step dtM = axial_cfl x segment "
                                   "length / axial wave speed sqrt(EA / mass per length) (RK4 holds up to ~1.4)")
    duration_s: StrictFloat = Field(gt=0, le=MAX_CAPTURE_DURATION_S,
                                    description="simulated time after the release of the rod [s]")
    settle_s: _Time = Field(description="time the cables settle in the airflow with B held, before "
                            "the rod is released [s] (MoorDyn's initial-condition solver ignores currents)")
    cable_damping_ratio: StrictFloat = Field(ge=0, le=1, description="cable internal (axial) damping, fraction of "
                                             "critical of a segment (MoorDyn's -zeta), at most critical "
                                             "(capture.cable_damping = 'per_segment')")
    cable_damping: Literal["material", "per_segment"] = Field(
        "material", description="the cables' internal damping: 'material' (default) the rope's own, "
        "capture.cable_internal_damping_N_s, the same at every segment count; 'per_segment' (the former model) "
        "capture.cable_damping_ratio of each segment's critical damping, which changes with capture.segments")
    cable_internal_damping_N_s: StrictFloat = Field(
        12.4, ge=0, le=MAX_CABLE_INTERNAL_DAMPING_N_S, description="the rope's internal damping BA [N s] (MoorDyn's positive BA): the axial "
        "force BA x strain rate, a dashpot BA / L on a cable of unstretched length L (capture.cable_damping = "
        "'material')")
    rod_aerodynamic_damping: Literal["strip", "none"] = Field(
        "strip", description="the rod's own motion in the airflow: 'strip' (default) strip theory, the Appendix A "
        "loads plus the change of a normal drag k |w_n| w_n along the rod at the air velocity relative to each "
        "part, k from |F_w| at the pose; 'none' (the former model) the fits at the pose only")
    impulse_time_s: _Time = Field(description="when the impulse scenario strikes P [s]")
    winch_speed_max_mps: _Speed = Field(description="reel speed limit [m/s]")
    winch_accel_max_mps2: StrictFloat = Field(gt=0, le=MAX_ACCEL_MPS2, description="reel acceleration limit [m/s^2]")
    rope_stiffness_N_per_m: StrictFloat = Field(gt=0, description="blocking rope stiffness [N/m]")
    rope_damping_N_s_per_m: StrictFloat = Field(ge=0, description="blocking rope damping [N s/m]")
    rope_slack_m: StrictFloat = Field(ge=0, description="blocking rope slack: hook-to-P distance below which "
                                      "the rope carries nothing [m], at most mission.rope_span_m")
    closing_speed_mps: _Speed = Field(description="catch: the UAV's speed relative to the carrier, from behind (+x), "
                                      "as its hook meets the blocking rope [m/s]; the approach before it is "
                                      "mission.closing_speed_mps (equal in the paper preset: a UAV that does "
                                      "not slow for the hook-up)")
    catch_time_s: _Time = Field(description="catch: when the UAV's hook crosses the rope plane [s after the release]")
    rod_speed_max_mps: _Speed = Field(0.5, description="telescopic rod: the rate limit of its length |OP| "
                                      "following the command [m/s]")
    move_ramp_s: _Time = Field(1.0, description="move: the path's speed rises from 0 to the move's "
                               "speed (and falls back) along a raised cosine over this time [s]")
    feedback_gain: StrictFloat = Field(0.0, ge=0, le=MAX_FEEDBACK_GAIN, description="move: proportional feedback "
                                       "on the end-effector error, a correction of the commanded path (0: pure "
                                       "feed-forward)")
    feedback_damping_s: _Time = Field(0.1, description="move: the feedback's derivative time T_d: "
                                      "g (e + T_d de/dt) (the rod's 2 Hz mode is barely damped) [s]")
    strike_clearance_m: StrictFloat = Field(0.3, gt=0, le=10.0, description="margins: the least distance the "
                                            "caught UAV's c.g. must keep from every cable and from the rod O-B [m]")
    platform_clearance_m: StrictFloat = Field(1.0, gt=0, le=10.0, description="margins: the least distance P must "
                                              "keep below the platform plane z = 0 [m]")

    @model_validator(mode="after")
    def _one_step(self) -> "CaptureParams":
        if self.coupling_dt_s > self.duration_s:
            raise _cross("capture.coupling_dt_s", f"{_num(self.coupling_dt_s)} s is longer than capture.duration_s = "
                         f"{_num(self.duration_s)} s: the run would have no coupling step", "capture.duration_s")
        return self


# CS 25.337(b): a transport's positive limit manoeuvring load factor, 2.1 + 24000 / (W + 10000) (W in lb),
# need not exceed 3.8; no transport is designed to a higher steady n (0 < n: gravity stays along +z)
MAX_LOAD_FACTOR = 3.8
# CS 25.341(a)(2): the 1-cos gust's gradient distance H runs from 30 ft to 350 ft
GUST_LENGTH_MIN_M, GUST_LENGTH_MAX_M = 9.144, 106.68
# CS 25.341(a)(5): the reference gust velocity is 17.07 m/s EAS at sea level, 19.8 m/s true at the paper's air
# density (0.9096 kg/m^3); 30 m/s is past any design gust (and still small against the 80 m/s airflow)
MAX_GUST_MPS = 30.0
# a Dryden intensity beyond a quarter of the paper's 80 m/s airflow breaks the model's own premise (small
# perturbations convected at the airspeed: Taylor's frozen turbulence) and the fits' flow direction (-x)
MAX_TURBULENCE_MPS = 20.0
DRYDEN_SCALE_M = 533.4  # MIL-F-8785C above 2000 ft: L_u = L_v = L_w = 1750 ft


class CarrierParams(_Model):
    """The carrier's motion as the capture feels it in the body frame (our defaults: level flight in still
    air). Every field's default switches its effect off."""

    load_factor: StrictFloat = Field(1.0, gt=0, le=MAX_LOAD_FACTOR, description="steady load factor n: every "
                                     "mass feels gravity n g along body +z (1: level flight) [-]")
    gust_amplitude_mps: StrictFloat = Field(0.0, ge=-MAX_GUST_MPS, le=MAX_GUST_MPS, description="1-cos vertical "
                                            "gust U, upwards positive (0: none) [m/s]")
    gust_length_m: StrictFloat = Field(30.0, ge=GUST_LENGTH_MIN_M, le=GUST_LENGTH_MAX_M, description="the gust's "
                                       "gradient distance H: w = (U / 2)(1 - cos(pi V t / H)) over 0 <= V t <= 2 H [m]")
    gust_start_s: _Time = Field(0.0, description="when the gust starts [s after the release]")
    turbulence_intensity_mps: StrictFloat = Field(0.0, ge=0, le=MAX_TURBULENCE_MPS, description="Dryden "
                                                  "turbulence sigma of u, v and w (0: none) [m/s]")
    turbulence_length_m: StrictFloat = Field(DRYDEN_SCALE_M, gt=0, description="Dryden scale length L of u, v "
                                             "and w [m] (MIL-F-8785C above 2000 ft: 533.4)")
    turbulence_seed: StrictInt = Field(0, ge=0, le=2**63 - 1, description="the turbulence series' seed")


# ------------------------------------------------------------------ workspace geometry from the fields
# Pure functions of the parameter values, used by the validation below and by aircdpr.analyses.workspace.

def workspace_mask(P: np.ndarray, robot: RobotParams, ws: WorkspaceParams, tol: float = 1e-9) -> np.ndarray:
    """Constraints 1-3 of Section 3.3 for points P (..., 3) [m]."""
    P = np.asarray(P, float)
    L = np.linalg.norm(P, axis=-1)
    ang = np.degrees(np.arctan2(np.abs(P[..., 1]), P[..., 2]))
    return ((L >= robot.rod_length_min_m - tol) & (L <= robot.rod_length_max_m + tol)
            & (P[..., 2] >= ws.z_min_m - tol) & (ang <= ws.rope_angle_max_deg + tol) & (P[..., 2] > 0))


def outside_reason(P: np.ndarray, robot: RobotParams, ws: WorkspaceParams, tol: float = 1e-9) -> str:
    """Which constraint of Section 3.3 the point P (3,) breaks ('' if none)."""
    L = float(np.linalg.norm(P))
    if L < robot.rod_length_min_m - tol:
        return f"|P| = {L:.4g} m < robot.rod_length_min_m = {_num(robot.rod_length_min_m)} m"
    if L > robot.rod_length_max_m + tol:
        return f"|P| = {L:.4g} m > robot.rod_length_max_m = {_num(robot.rod_length_max_m)} m"
    if P[2] < ws.z_min_m - tol or P[2] <= 0:
        return f"P_z = {_num(P[2])} m < workspace.z_min_m = {_num(ws.z_min_m)} m"
    ang = math.degrees(math.atan2(abs(P[1]), P[2]))
    if ang > ws.rope_angle_max_deg + tol:
        return f"|atan(P_y/P_z)| = {ang:.4g} deg > workspace.rope_angle_max_deg = {_num(ws.rope_angle_max_deg)}"
    return ""


def _steps(ws: WorkspaceParams) -> list[int]:
    return [int(round(size / ws.grid_step_m)) for size in ws.interception_size_m]


def interception_offsets_m(ws: WorkspaceParams) -> np.ndarray:
    """Offsets (n, 3) of the grid points of an interception space from its centre [m]: m steps span
    m + 1 points along each axis (0.4 x 0.8 x 1.2 m at 0.4 m: 2 x 3 x 4 = 24 points)."""
    axes = [ws.grid_step_m * (np.arange(m + 1) - m / 2) for m in _steps(ws)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    return np.stack([X.ravel(), Y.ravel(), Z.ravel()], -1)


def _lattice_extent(robot: RobotParams, ws: WorkspaceParams) -> tuple[int, int]:
    """(n, kmax) of the bounding lattice of aircdpr.analyses.workspace.workspace_grid: i, j in [-n, n], k in [0, kmax]."""
    s = ws.grid_step_m
    return math.ceil(robot.rod_length_max_m / s) + 1, math.ceil((robot.rod_length_max_m - ws.z_min_m) / s)


def _count_grid(robot: RobotParams, ws: WorkspaceParams, s: float, tol: float = 1e-9) -> int:
    """Exact number of workspace grid points at step s, row by row in closed form (no grid is built)."""
    n = math.ceil(robot.rod_length_max_m / s) + 1
    kmax = math.ceil((robot.rod_length_max_m - ws.z_min_m) / s)
    if kmax < 0:
        return 0
    Y, Z = np.meshgrid(np.round(s * np.arange(-n, n + 1), 10), np.round(ws.z_min_m + s * np.arange(kmax + 1), 10),
                       indexing="ij")
    ok = (Z > 0) & (Z >= ws.z_min_m - tol) & (np.degrees(np.arctan2(np.abs(Y), Z)) <= ws.rope_angle_max_deg + tol)
    q = Y * Y + Z * Z
    outer_r2 = (robot.rod_length_max_m + tol) ** 2 - q  # |x| <= sqrt(outer_r2)
    inner_r2 = (robot.rod_length_min_m - tol) ** 2 - q  # |x| <  sqrt(inner_r2) is excluded
    hi = np.where(outer_r2 >= 0, np.minimum(np.floor(np.sqrt(np.maximum(outer_r2, 0)) / s), n), -1)
    lo = np.where(inner_r2 > 0, np.ceil(np.sqrt(np.maximum(inner_r2, 0)) / s) - 1, -1)
    count = np.maximum((2 * hi + 1) - np.where(lo >= 0, 2 * np.minimum(lo, hi) + 1, 0), 0)
    return int(count[ok].sum())


_EXACT_ROWS = 250_000  # beyond this many (y, z) rows the grid size is scaled from a coarser step


def workload(params: "Params", n_levels: int | None = None) -> dict[str, Any]:
    """What the workspace grid and the design database of ``params`` imply, from the fields alone.

    Keys: ``lattice_nodes`` (bounding lattice of the grid), ``grid_points`` (exact, or scaled from a
    coarser step when ``grid_points_exact`` is False), ``interception_points``, ``lattice_bytes`` and
    ``centre_search_bytes`` (largest float64 arrays), ``ctll_levels`` and ``point_evaluations``
    (grid points x CTLL levels: one database).
    """
    r, w = params.robot, params.workspace
    if r is None or w is None:
        raise ParameterError(f"parameter set '{params.name}' lacks section(s): robot, workspace")
    s = w.grid_step_m
    n, kmax = _lattice_extent(r, w)
    side = float(2 * n + 1)
    nodes = side * side * max(kmax + 1, 0)  # float products: inf, not OverflowError, at absurd steps
    rows = side * max(kmax + 1, 0)
    if not math.isfinite(nodes):
        points, exact = math.inf, False
    elif rows <= _EXACT_ROWS:
        points, exact = float(_count_grid(r, w, s)), True
    else:  # points scale as the workspace volume over s^3
        coarse = s * math.sqrt(rows / _EXACT_ROWS)
        points, exact = _count_grid(r, w, coarse) * (coarse / s) ** 3, False
    ipts = math.prod(float(m + 1) for m in _steps(w))  # float: an absurd step gives inf, not OverflowError
    if n_levels is None:
        n_levels = len(params.analysis.ctll_levels_N) if params.analysis is not None else 0
    return {"grid_step_m": s, "lattice_nodes": nodes, "lattice_bytes": 24.0 * nodes, "grid_points": points,
            "grid_points_exact": exact, "interception_points": ipts, "centre_search_bytes": 24.0 * points * ipts,
            "ctll_levels": int(n_levels), "point_evaluations": points * n_levels}


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


def _workload_problem(params: "Params", n_levels: int | None = None) -> tuple[str, str, tuple[str, ...]] | None:
    """(key, message, related keys) of the first bound a set breaks, else None."""
    w = workload(params, n_levels)
    step = (f"the workspace grid (workspace.grid_step_m = {_num(w['grid_step_m'])} m, robot.rod_length_max_m = "
            f"{_num(params.robot.rod_length_max_m)} m)")
    size = ("robot.rod_length_max_m", "workspace.z_min_m")
    pts = f"{'' if w['grid_points_exact'] else 'about '}{w['grid_points']:.4g} grid points"
    if w["lattice_bytes"] > MAX_ARRAY_BYTES:
        return ("workspace.grid_step_m", f"{step} needs a lattice of {w['lattice_nodes']:.3g} nodes ({pts}): {_gib(w['lattice_bytes'])} per array, "
                f"limit {_gib(MAX_ARRAY_BYTES)}", size)
    if w["grid_points"] == 0:
        return ("workspace.z_min_m", "the workspace has no grid point (robot.rod_length_min_m/_max_m, workspace.z_min_m, "
                "workspace.rope_angle_max_deg)", ("robot.rod_length_max_m", "robot.rod_length_min_m",
                                                   "workspace.rope_angle_max_deg", "workspace.grid_step_m"))
    if w["centre_search_bytes"] > MAX_ARRAY_BYTES:
        return ("workspace.grid_step_m", f"{step} gives {pts} x {w['interception_points']:g} interception-space points: "
                f"the interception-centre search needs {_gib(w['centre_search_bytes'])} per array, limit "
                f"{_gib(MAX_ARRAY_BYTES)}", (*size, "workspace.interception_size_m"))
    if w["point_evaluations"] > MAX_POINT_EVALUATIONS:
        return ("workspace.grid_step_m", f"{step} gives {pts} x {w['ctll_levels']} CTLL levels = "
                f"{w['point_evaluations']:.3g} point solutions per design database (about "
                f"{w['point_evaluations'] * 1e-4 / 3600:.2g} h at 0.1 ms each), limit {MAX_POINT_EVALUATIONS:.3g}",
                (*size, "analysis.ctll_levels_N"))
    return None


def check_workload(params: "Params", n_levels: int, option: str = "--ctll-step") -> None:
    """Refuse, naming ``option``, a database of ``n_levels`` CTLL levels beyond the stated bounds."""
    problem = _workload_problem(params, n_levels)
    if problem is not None:
        raise ParameterError(f"{option}: {problem[1]}")


# ------------------------------------------------------------------ loads, airflow and the capture's work

def _load_problem(F, strength: float, what: str) -> str | None:
    """Why a load F (3,) [N] is beyond :data:`MAX_BREAKING_LOADS` breaking strengths ('' if it is not)."""
    with np.errstate(over="ignore", invalid="ignore"):
        size = float(np.linalg.norm(np.asarray(F, float)))
    size = size if math.isfinite(size) else math.inf  # inf x 0 in a component: overflowed, not undefined
    limit = MAX_BREAKING_LOADS * strength
    if size <= limit:
        return None
    return (f"{what} |F| = {size:.4g} N is more than four cables at their breaking strength could hold "
            f"({limit:.4g} N, {MAX_BREAKING_LOADS:g} x cable.breaking_strength_N)")


def check_load(F: ArrayLike, params: "Params", name: str) -> np.ndarray:
    """A load F (3,) [N] at P given by option ``name`` (e.g. ``--load``), or a ParameterError naming it:
    beyond :data:`MAX_BREAKING_LOADS` x ``cable.breaking_strength_N`` it is a typo, not a load."""
    why = _load_problem(F, params.cable.breaking_strength_N, "")
    if why is not None:
        raise ParameterError(f"{name}: {why.strip()}")
    return np.asarray(F, float)


def _drag_per_m(params: "Params", airflow) -> float:
    """The largest drag of Eq. (4) per unit length of a cable over its orientation at the airflow (3,) [N/m]:
    0.5 rho_a D max(c_n, pi c_t) |V|^2 (the normal and the axial drag, |(c_n s^2, pi c_t c^2)| <= their max)."""
    c, a = params.cable, params.air
    v = math.hypot(*(float(x) for x in airflow))
    return 0.5 * a.density_kg_m3 * c.diameter_m * max(a.drag_coefficient, math.pi * a.friction_coefficient) * v * v


def _airflow_problem(params: "Params", airflow, length_m: float, where: str) -> str | None:
    """Why the airflow's drag on a cable of ``length_m`` exceeds :data:`MAX_BREAKING_LOADS` breaking
    strengths (None if it does not)."""
    drag = _drag_per_m(params, airflow)
    load, limit = drag * length_m, MAX_BREAKING_LOADS * params.cable.breaking_strength_N
    if load <= limit:
        return None
    return (f"the drag of an airflow of {math.hypot(*airflow):.4g} m/s on a cable {length_m:.4g} m long ({where}) is up "
            f"to {drag:.4g} N/m x {length_m:.4g} m = {load:.4g} N (Eq. 4), more than {MAX_BREAKING_LOADS:g} x "
            f"cable.breaking_strength_N = {limit:.4g} N")


def check_airflow(params: "Params", airflow: ArrayLike, length_m: float, option: str, length_option: str) -> None:
    """Refuse (ParameterError naming the option) an airflow (3,) [m/s] given by ``option`` whose drag on one
    cable of ``length_m`` (given by ``length_option``) exceeds :data:`MAX_BREAKING_LOADS` breaking strengths;
    ``length_option`` is named when the parameters' own airflow would fail as well."""
    problem = _airflow_problem(params, airflow, length_m, length_option)
    if problem is not None:
        own = _airflow_problem(params, params.air.velocity_mps, length_m, length_option)
        raise ParameterError(f"{length_option if own else option}: {problem}")


def moordyn_line_mass_kg_m(mass_per_length_kg_m: float, air_density_kg_m3: float, diameter_m: float) -> float:
    """The line mass MoorDyn is given [kg/m]: rho_c A + rho_air (pi/4) D^2, so that its buoyancy leaves the
    cable's own weight rho_c A g."""
    try:
        square = diameter_m ** 2  # as the run has always computed it (x ** 2 and x * x differ in the last bit)
    except OverflowError:
        square = math.inf
    return mass_per_length_kg_m + air_density_kg_m3 * math.pi / 4 * square


# RK4's stability on the negative real axis is |lambda dt| <= 2.785; the fastest damped motion of a lumped line
# (neighbouring nodes in opposition) decays at lambda = 4 c / m_node, c = BA / l the segment's dashpot,
# m_node = line mass x l: half the limit leaves room for its coupling with the axial oscillation
DAMPING_STEP_LIMIT = 1.4


def moordyn_step_s(axial_cfl: float, length_m: float, segments: int, EA_N: float, line_mass_kg_m: float,
                   internal_damping_N_s: float = 0.0) -> float:
    """MoorDyn's internal step dtM [s] on a cable of ``length_m`` in ``segments``: ``axial_cfl`` x the segment
    length / the axial wave speed sqrt(EA / line mass) (0 for a massless line: no step), and at most
    :data:`DAMPING_STEP_LIMIT` / (4 BA / (line mass x segment^2)) with an internal damping BA [N s] (MoorDyn's:
    a segment's dashpot BA / segment; the callers pass the rope's material BA only, the per-segment damping
    keeps the former step)."""
    if not line_mass_kg_m > 0:
        return 0.0
    segment = length_m / segments
    dt = axial_cfl * segment / math.sqrt(EA_N / line_mass_kg_m)
    if internal_damping_N_s > 0:
        dt = min(dt, DAMPING_STEP_LIMIT * line_mass_kg_m * segment * segment / (4.0 * internal_damping_N_s))
    return dt


def cable_internal_damping_N_s(mode: str, material_N_s: float, ratio: float, segments: int, length_m: ArrayLike,
                               EA_N: float, line_mass_kg_m: float) -> np.ndarray:
    """The cables' internal damping BA [N s] of cables of unstretched lengths ``length_m`` (...): the rope's
    ``material_N_s`` (``capture.cable_damping = 'material'``), or MoorDyn's from the per-segment ratio
    ``ratio`` ('per_segment', MoorDyn's Line.cpp: BA = ratio x length / segments x sqrt(EA x line mass))."""
    L = np.asarray(length_m, float)
    if mode == "material":
        return np.full(L.shape, float(material_N_s))
    return ratio * L / segments * math.sqrt(EA_N * line_mass_kg_m)


def capture_work(segments: int, coupling_dt_s: float, duration_s: float, settle_s: float,
                 moordyn_dt_s: float) -> dict[str, float]:
    """What one capture implies: ``coupling_steps`` (settling and run), ``samples`` recorded (the run),
    ``substeps`` of MoorDyn per coupling step (dt / dtM, at least 1), ``nodes`` (4 cables of segments + 1),
    ``node_steps`` (coupling steps x substeps x nodes: MoorDyn's work) and ``recorded_bytes`` (the series,
    :data:`CAPTURE_FLOATS_PER_SAMPLE` float64 per sample, and :data:`CAPTURE_NODE_SNAPSHOTS` cable shapes)."""
    samples = duration_s / coupling_dt_s + 1
    steps = (settle_s + duration_s) / coupling_dt_s
    substeps = max(1.0, math.ceil(coupling_dt_s / moordyn_dt_s)) if moordyn_dt_s > 0 else math.inf
    nodes = 4 * (segments + 1)
    shapes = min(samples, CAPTURE_NODE_SNAPSHOTS) * nodes * 3
    return {"coupling_steps": steps, "samples": samples, "substeps": substeps, "nodes": nodes,
            "node_steps": steps * substeps * nodes, "recorded_bytes": 8.0 * (CAPTURE_FLOATS_PER_SAMPLE * samples + shapes)}


def _mib(b: float) -> str:
    return f"{b / 2**20:.4g} MiB"


_WORK_KEYS = ("capture.duration_s", "capture.settle_s", "capture.coupling_dt_s", "capture.axial_cfl", "capture.segments",
              "cable.youngs_modulus_Pa", "cable.area_m2", "cable.diameter_m", "cable.density_kg_m3",
              "air.density_kg_m3", "workspace.z_min_m", "robot.pb_m", "robot.rod_length_min_m",
              "cable.breaking_strength_N")


def capture_work_problem(work: dict[str, float], segment_m: float | None = None) -> tuple[str, str, tuple[str, ...]] | None:
    """(key, message, related keys) when a capture's :func:`capture_work` exceeds :data:`MAX_CAPTURE_BYTES` or
    :data:`MAX_CAPTURE_NODE_STEPS`, else None; ``segment_m`` the shortest segment the estimate assumed."""
    if work["recorded_bytes"] > MAX_CAPTURE_BYTES:
        return ("capture.duration_s", f"a capture of {work['samples']:.4g} samples (capture.duration_s / "
                f"capture.coupling_dt_s) records {_mib(work['recorded_bytes'])} ({CAPTURE_FLOATS_PER_SAMPLE} numbers "
                f"per sample), limit {_mib(MAX_CAPTURE_BYTES)}: shorten capture.duration_s or lengthen "
                "capture.coupling_dt_s", ("capture.coupling_dt_s",))
    if work["node_steps"] > MAX_CAPTURE_NODE_STEPS:
        seg = "" if segment_m is None else f", segments of at least {segment_m:.4g} m"
        return ("capture.duration_s", f"a capture of {work['coupling_steps']:.4g} coupling steps ((capture.settle_s + "
                f"capture.duration_s) / capture.coupling_dt_s) x {work['substeps']:.4g} MoorDyn steps each "
                f"(capture.coupling_dt_s / dtM, dtM from capture.axial_cfl{seg} and, with capture.cable_damping = "
                f"'material', capture.cable_internal_damping_N_s) x {work['nodes']:g} cable nodes "
                f"(4 x (capture.segments + 1)) is {work['node_steps']:.4g} node steps, limit "
                f"{MAX_CAPTURE_NODE_STEPS:.3g}", _WORK_KEYS[1:])
    return None


def shortest_cable_m(params: "Params") -> float | None:
    """A lower bound on any cable's unstretched length over the workspace [m]: B = (|OP| - |PB|) u lies at least
    z_min (1 - |PB| / |OP|min) below the anchors' plane, and a cable below its breaking strength is stretched by
    less than S / EA (None without the robot or the workspace)."""
    r, w = params.robot, params.workspace
    if r is None or w is None:
        return None
    chord = w.z_min_m * (1.0 - r.pb_m / r.rod_length_min_m)
    return chord / (1.0 + params.cable.breaking_strength_N / params.cable.EA)


def _capture_problem(params: "Params") -> tuple[str, str, tuple[str, ...]] | None:
    """The first bound on the UAV, the catch and the capture's work that ``params`` break (key, message, related)."""
    u, cap, strength = params.uav, params.capture, params.cable.breaking_strength_N
    uav_keys = ("uav.mass_kg", "uav.drag_area_m2", "uav.lift_fraction", "air.velocity_mps", "air.density_kg_m3",
                "gravity_mps2", "cable.breaking_strength_N")
    if u is not None:
        g, v = np.asarray(params.gravity_mps2, float), np.asarray(params.air.velocity_mps, float)
        speed = float(np.linalg.norm(v))
        weight = u.mass_kg * (1.0 - u.lift_fraction)  # x g
        drag = 0.5 * params.air.density_kg_m3 * u.drag_area_m2 * speed  # x V_w
        with np.errstate(over="ignore", invalid="ignore"):
            why = _load_problem(weight * g + drag * v, strength, "the UAV's load at P (its weight x "
                                "(1 - uav.lift_fraction) and drag 0.5 rho_a C_D A |V_w| V_w),")
        if why is not None:
            key = "uav.mass_kg" if weight * float(np.linalg.norm(g)) >= drag * speed else "uav.drag_area_m2"
            return key, why, tuple(k for k in uav_keys if k != key)
    if cap is None:
        return None
    if u is not None:
        k, c, v = cap.rope_stiffness_N_per_m, cap.rope_damping_N_s_per_m, cap.closing_speed_mps
        peak = v * (math.sqrt(k * u.mass_kg) + c)
        if not peak <= MAX_BREAKING_LOADS * strength:
            return ("capture.closing_speed_mps", f"the blocking rope would stop the UAV with up to {peak:.4g} N "
                    "(capture.closing_speed_mps x (sqrt(capture.rope_stiffness_N_per_m x uav.mass_kg) + "
                    "capture.rope_damping_N_s_per_m): a spring-damper's largest force on a mass arriving at that "
                    f"speed), more than {MAX_BREAKING_LOADS:g} x "
                    f"cable.breaking_strength_N = {MAX_BREAKING_LOADS * strength:.4g} N",
                    ("capture.rope_stiffness_N_per_m", "capture.rope_damping_N_s_per_m", "uav.mass_kg",
                     "cable.breaking_strength_N"))
    if params.mission is not None and cap.rope_slack_m > params.mission.rope_span_m:
        return ("capture.rope_slack_m", f"{_num(cap.rope_slack_m)} m is longer than the rope's span "
                f"mission.rope_span_m = {_num(params.mission.rope_span_m)} m: the hook's free travel before the rope "
                "pulls is at most the span of the rope it runs along", ("mission.rope_span_m",))
    shortest = shortest_cable_m(params)
    c = params.cable
    line_mass = moordyn_line_mass_kg_m(c.mass_per_length_kg_m, params.air.density_kg_m3, c.diameter_m)
    dtm = cap.coupling_dt_s if shortest is None else moordyn_step_s(
        cap.axial_cfl, shortest, cap.segments, c.EA, line_mass,
        cap.cable_internal_damping_N_s if cap.cable_damping == "material" else 0.0)  # the former step kept
    work = capture_work(cap.segments, cap.coupling_dt_s, cap.duration_s, cap.settle_s, dtm)
    return capture_work_problem(work, None if shortest is None else shortest / cap.segments)


def _airflow_rule(params: "Params") -> tuple[str, str, tuple[str, ...]] | None:
    """The airflow's drag on the longest cable (the robot's, |A_i| + |OP|max - |PB|; the cable test's L0 at
    each of its speeds) within :data:`MAX_BREAKING_LOADS` breaking strengths."""
    cases = []
    if params.robot is not None:
        r = params.robot
        length = float(np.linalg.norm(r.anchors(), axis=1).max()) + r.rod_length_max_m - r.pb_m
        cases.append(("air.velocity_mps", params.air.velocity_mps, length, "the robot's longest, |A_i| + "
                      "robot.rod_length_max_m - robot.pb_m",
                      ("robot.span_x_m", "robot.span_y_m", "robot.rod_length_max_m", "robot.pb_m")))
    t = params.cable_test
    if t is not None:
        for key, speeds in (("cable_test.table1_speeds_mps", t.table1_speeds_mps),
                            ("cable_test.table2_speed_mps", (t.table2_speed_mps,)), ("air.velocity_mps", None)):
            for speed in speeds or (None,):
                flow = params.air.velocity_mps if speed is None else (speed, 0.0, 0.0)
                cases.append((key, flow, t.length_m, "cable_test.length_m", ("cable_test.length_m",)))
    for key, flow, length, where, geometry in cases:
        problem = _airflow_problem(params, flow, length, where)
        if problem is not None:
            return key, problem, ("air.density_kg_m3", "air.drag_coefficient", "air.friction_coefficient",
                                  "cable.diameter_m", *geometry, "cable.breaking_strength_N")
    return None


def check_ctll(params: "Params", levels: Iterable[float], name: str) -> None:
    """Refuse (ParameterError naming ``name``) a CTLL [N] at or above ``cable.breaking_strength_N``: no
    cable can carry it (no design, refused before any work)."""
    strength = params.cable.breaking_strength_N
    for c in levels:
        if c >= strength:
            raise ParameterError(f"{name}: {float(c):g} N is at or above cable.breaking_strength_N ({strength:g} N): "
                                 "no cable can carry it")


def _on_lattice(c, ws: WorkspaceParams) -> tuple[bool, tuple[float, float, float]]:
    """Whether c is an interception-space centre position of the lattice, and the nearest one."""
    s, origin = ws.grid_step_m, (0.0, 0.0, ws.z_min_m)
    half = [m / 2 for m in _steps(ws)]
    u = [(c[a] - origin[a]) / s - half[a] for a in range(3)]
    near = tuple(round(origin[a] + s * (round(u[a]) + half[a]), 9) + 0.0 for a in range(3))
    return all(abs(x - round(x)) < 1e-6 for x in u), near  # type: ignore[return-value]


# ------------------------------------------------------------------ the whole tree

_SECTIONS = ("cable", "air", "robot", "uav", "rod_fit", "workspace", "analysis", "cable_test", "design", "mission",
             "capture", "carrier")


class Params(_Model):
    """The whole parameter tree of one design."""

    name: str
    cable: CableParams
    air: AirParams
    gravity_mps2: Vector3 = Field(description="g vector [m/s^2]")
    robot: RobotParams | None = None
    uav: UavParams | None = None
    rod_fit: RodFitParams | None = None
    workspace: WorkspaceParams | None = None
    analysis: AnalysisParams | None = None
    cable_test: CableTestParams | None = None
    design: DesignParams | None = None
    mission: MissionParams | None = None
    capture: CaptureParams | None = None
    carrier: CarrierParams | None = None
    # {dotted key: its source} of every key changed from the preset (a file, --set, an option, replace()):
    # provenance, not a parameter (not in model_dump, so not in a design's identity)
    _changes: dict[str, str] = PrivateAttr(default_factory=dict)

    def __eq__(self, other: object) -> bool:  # the same values are the same set, whatever their provenance
        return isinstance(other, Params) and self.__dict__ == other.__dict__

    __hash__ = _Model.__hash__

    @property
    def changes(self) -> dict[str, str]:
        """{dotted key: source} of every key this set changes from its preset (a copy); empty for a preset."""
        return dict(self._changes)

    @model_validator(mode="after")
    def _consistent(self) -> "Params":
        r, w, a, d = self.robot, self.workspace, self.analysis, self.design
        v = self.air.velocity_mps
        if self.rod_fit is not None and (v[1] != 0 or v[2] != 0 or v[0] > 0):
            raise _cross("air.velocity_mps", f"the Appendix A rod fits (rod_fit) hold for an airflow along -x only, "
                         f"(-v, 0, 0) with v >= 0, got {_show(v)}")
        if r is not None and r.ctll_upper_N is not None:
            for key, level in (("analysis.ctll_levels_N", max(a.ctll_levels_N) if a else None),
                               ("design.reference_ctll_N", d.reference_ctll_N if d else None)):
                if level is not None and r.ctll_upper_N < level:
                    raise _cross("robot.ctll_upper_N", f"{_num(r.ctll_upper_N)} N is below the CTLL "
                                 f"{_num(level)} N of {key}", key)
        levels = [(k, v) for k, v in (("analysis.ctll_levels_N", max(a.ctll_levels_N) if a else None),
                                      ("design.reference_ctll_N", d.reference_ctll_N if d else None)) if v is not None]
        if levels:
            key, top = max(levels, key=lambda kv: kv[1])
            strength = self.cable.breaking_strength_N
            if strength <= top:
                raise _cross("cable.breaking_strength_N", f"{_num(strength)} N is not above the CTLL {_num(top)} N "
                             f"of {key}: every cable would break", key)
        if self.cable_test is not None:
            g, e = np.asarray(self.gravity_mps2), np.asarray(self.cable_test.end_force_direction)
            if not g.any():
                raise _cross("gravity_mps2", "must not be zero for the cable test (its airflow is horizontal, "
                             "normal to C0)", "cable_test.end_force_direction")
            if np.linalg.norm(np.cross(e / np.linalg.norm(e), g / np.linalg.norm(g))) < 1e-9:
                raise _cross("cable_test.end_force_direction", f"must not be vertical (along gravity_mps2): the "
                             f"airflow of Table 1 is horizontal and normal to C0, got {_show(e)}", "gravity_mps2")
        for rule in (_airflow_rule, _capture_problem):
            problem = rule(self)
            if problem is not None:
                raise _cross(problem[0], problem[1], *problem[2])
        if r is None or w is None:
            return self
        problem = _workload_problem(self)
        if problem is not None:
            raise _cross(problem[0], problem[1], *problem[2])
        geometry = ("robot.rod_length_min_m", "robot.rod_length_max_m", "workspace.z_min_m",
                    "workspace.rope_angle_max_deg")
        for name, P in w.reference_points_m.items():
            why = outside_reason(np.asarray(P), r, w)
            if why:
                raise _cross(f"workspace.reference_points_m.{name}", f"{_show(P)} is outside the workspace: {why}",
                             *geometry)
        if d is not None:
            c = d.reference_center_m
            ok, near = _on_lattice(c, w)
            if not ok:
                raise _cross("design.reference_center_m", f"{_show(c)} is not an interception-space centre of the "
                             f"lattice of workspace.grid_step_m = {_num(w.grid_step_m)} m (x = s i, y = s j, "
                             f"z = workspace.z_min_m + s k, shifted by half a step along an axis whose "
                             f"interception size is an odd number of steps); nearest: {_show(near)}",
                             "workspace.grid_step_m", "workspace.z_min_m", "workspace.interception_size_m")
            pts = np.asarray(c) + interception_offsets_m(w)
            out = ~workspace_mask(pts, r, w)
            if out.any():
                first = pts[np.argmax(out)]
                raise _cross("design.reference_center_m", f"the interception space around {_show(c)} leaves the "
                             f"workspace at {int(out.sum())} of {len(pts)} points (e.g. {_show(np.round(first, 9))}: "
                             f"{outside_reason(first, r, w)})", *geometry, "workspace.interception_size_m")
        return self

    @property
    def tension_limit_N(self) -> float:
        """T_max = cable.breaking_strength_N / analysis.safety_factor [N] (needs the ``analysis`` section)."""
        self.require("analysis")
        return self.cable.breaking_strength_N / self.analysis.safety_factor

    def require(self, *sections: str) -> "Params":
        """Raise ParameterError unless the named sections are present."""
        missing = [s for s in sections if getattr(self, s) is None]
        if missing:
            raise ParameterError(f"parameter set '{self.name}' lacks section(s): {', '.join(missing)}")
        return self

    def replace(self, updates: Mapping[str, Any] | None = None, /, **sections: Any) -> "Params":
        """A copy with updates, revalidated by the rules of ``--set``, in the keys of ``--set``, config
        files and sweep files: a mapping of dotted keys (``replace({"robot.pb_m": 0.9, "air.speed_mps":
        60.0})``), a nested mapping (``replace({"robot": {"pb_m": 0.9}})``), or sections and top-level
        keys as keywords (``replace(robot={"pb_m": 0.9})``). The copy's ``name`` says it was modified
        (``"paper (modified)"``) unless the updates name it, and :attr:`changes` lists what."""
        if updates is not None and not isinstance(updates, Mapping):
            raise TypeError(f"replace: expected a mapping of keys to values, e.g. {{'robot.pb_m': 0.9}}, "
                            f"got {type(updates).__name__}")
        merged = {**(updates or {}), **sections}
        for key in merged:
            if not isinstance(key, str):
                raise TypeError(f"replace: keys are strings such as 'robot.pb_m', got {key!r}")
        return override(self, merged, "replace()", rename=True)


def modified_name(name: str) -> str:
    """The name of a set changed from the one called ``name``."""
    return name if name.endswith(MODIFIED) else name + MODIFIED


MODIFIED = " (modified)"


def override(params: Params, values: dict[str, Any], source: str | dict[str, str], *, rename: bool = False) -> Params:
    """``params`` with dotted keys set to ``values``, validated by every rule of ``--set``: a ParameterError
    names the source of the key at fault (``source``, or ``source[key]`` per key: e.g. the option or the
    argument that gave it) and the key, e.g. ``--segments: capture.segments: must be <= 200, got 300``.
    The result's :attr:`Params.changes` adds these keys; ``rename``: its name says it was modified
    (the user's own changes; an analysis's variations of a set, e.g. the sensitivity's, keep the name)."""
    tree = params.model_dump()
    prov: dict[str, str] = {}
    layers: dict[str, list] = {}  # one layer per source: its keys pass the layer's rules together
    for key, value in values.items():
        layers.setdefault(source if isinstance(source, str) else source[key], []).append((key, value))
    for src, items in layers.items():
        _apply_overrides(tree, items, src, prov)
    if rename and "name" not in values:
        tree["name"] = modified_name(params.name)
    out = _validate(tree, prov, source if isinstance(source, str) else "replace()")
    out._changes.update(params.changes)
    out._changes.update(_changed_keys(prov, lambda src: True))
    return out


def _changed_keys(prov: dict[str, str], counts) -> dict[str, str]:
    """{dotted key: source} of the leaf keys in ``prov`` whose source ``counts`` (sections and the name are not keys)."""
    return {k: src for k, src in prov.items() if k not in _SECTIONS and k != "name" and counts(src)}


_PARAM_FIELDS = tuple(Params.model_fields)


def _section_fields(section: str) -> tuple[str, ...]:
    ann = Params.model_fields[section].annotation
    model = next(t for t in getattr(ann, "__args__", (ann,)) if isinstance(t, type) and issubclass(t, BaseModel))
    return tuple(model.model_fields)


def available_presets() -> list[str]:
    """Names of the presets shipped with the package."""
    root = resources.files("aircdpr") / "presets"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def _read_preset(name: str) -> dict[str, Any]:
    if name not in available_presets():
        raise ParameterError(f"unknown preset '{name}' (available: {', '.join(available_presets())})")
    text = (resources.files("aircdpr") / "presets" / f"{name}.toml").read_text()
    return tomllib.loads(text)


def _derive_area(tree: dict[str, Any], touched: set[str], source: str, prov: dict[str, str]) -> None:
    """cable.area_m2 = pi D^2 / 4 when a layer set the diameter but not the area."""
    if "cable.diameter_m" in touched and "cable.area_m2" not in touched:
        D = tree["cable"]["diameter_m"]
        if isinstance(D, (int, float)) and not isinstance(D, bool) and math.isfinite(D):
            tree["cable"]["area_m2"] = math.pi * float(D) * float(D) / 4  # inf, not OverflowError, for a huge D
            prov["cable.area_m2"] = source


# Keys that set another key, the same in every layer (a config file's table, --set, Params.replace, a sweep
# file: one vocabulary): the carrier's airspeed v sets V_w = (-v, 0, 0) (Table 3's airflow along -x), a
# geopotential altitude sets the ISA air density (ground.atmosphere).
DERIVED_KEYS = {"air.speed_mps": "air.velocity_mps", "air.altitude_m": "air.density_kg_m3"}


def _derived_value(key: str, value: Any, source: str) -> Any:
    """The value ``key`` of :data:`DERIVED_KEYS` sets its target to, or a ParameterError naming both."""
    from .atmosphere import isa_density
    if key == "air.speed_mps":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise ParameterError(f"{source}: air.speed_mps: must be a finite number >= 0 (the carrier's airspeed v, "
                                 f"sets air.velocity_mps = [-v, 0, 0]), got {_show(value)}")
        return [-float(value), 0.0, 0.0]
    try:
        return isa_density(value)
    except ValueError as exc:
        raise ParameterError(f"{source}: air.altitude_m: {exc} (sets air.density_kg_m3 from the ISA)") from None


def _set_derived(tree: dict[str, Any], key: str, value: Any, source: str, prov: dict[str, str],
                 touched: set[str]) -> None:
    target = DERIVED_KEYS[key]
    section, field = target.split(".")
    node = tree.get(section)
    if not isinstance(node, dict):
        node = tree[section] = {}
    node[field] = _derived_value(key, value, source)
    prov.setdefault(section, source)
    prov[key] = prov[target] = source
    touched.add(key)


def _one_of_derived(touched: set[str], source: str) -> None:
    """A layer gives a derived key or its target, not both (which would win is not the user's to guess)."""
    for key, target in DERIVED_KEYS.items():
        if key in touched and target in touched:
            raise ParameterError(f"{source}: {key}: sets {target}, which is given too; give one of them")


def _merge_section(tree: dict[str, Any], name: str, table: dict[str, Any], source: str,
                   prov: dict[str, str], touched: set[str]) -> None:
    if not table:
        raise ParameterError(f"{source}: {name}: empty section table (give its keys, or leave it out)")
    node = tree.get(name)
    if not isinstance(node, dict):
        node = tree[name] = {}
    prov.setdefault(name, source)
    for k, v in table.items():
        if f"{name}.{k}" in DERIVED_KEYS:
            _set_derived(tree, f"{name}.{k}", v, source, prov, touched)
            continue
        node[k] = copy.deepcopy(v)
        prov[f"{name}.{k}"] = source
        touched.add(f"{name}.{k}")


def _merge_layer(tree: dict[str, Any], layer: dict[str, Any], source: str, prov: dict[str, str]) -> None:
    """Merge one layer (a preset or a config file) over ``tree``: sections key by key, other values whole."""
    touched: set[str] = set()
    for k, v in layer.items():
        if k in _SECTIONS and isinstance(v, dict):
            _merge_section(tree, k, v, source, prov, touched)
        else:
            tree[k] = copy.deepcopy(v)
            prov[k] = source
            touched.add(k)
    _one_of_derived(touched, source)
    _derive_area(tree, touched, source, prov)


def _apply_overrides(tree: dict[str, Any], items, source: str, prov: dict[str, str]) -> None:
    """Apply dotted-key overrides (one layer), with the same merge rule as a file."""
    touched: set[str] = set()
    for key, value in items:
        parts = key.split(".")
        if not key or any(not p for p in parts):
            raise ParameterError(f"{source}: '{key}': malformed key (expected section.key)")
        head = parts[0]
        if key in DERIVED_KEYS:
            _set_derived(tree, key, value, source, prov, touched)
            continue
        if head not in _PARAM_FIELDS:
            raise ParameterError(f"{source}: {key}: unknown key (sections: {', '.join(_SECTIONS)})")
        if len(parts) == 1:
            if head in _SECTIONS:
                if not isinstance(value, dict):
                    raise ParameterError(f"{source}: {key}: a section: set {key}.KEY=VALUE or {key}={{KEY = VALUE}}, "
                                         f"got {_show(value)}")
                _merge_section(tree, head, value, source, prov, touched)
            else:
                tree[head] = copy.deepcopy(value)
                prov[head] = source
            continue
        if head not in _SECTIONS:
            raise ParameterError(f"{source}: {key}: unknown key ({head} is not a section)")
        if parts[1] not in _section_fields(head):
            derived = [k.split(".")[1] for k in DERIVED_KEYS if k.startswith(head + ".")]
            raise ParameterError(f"{source}: {key}: unknown key (keys of [{head}]: "
                                 f"{', '.join(_section_fields(head) + tuple(derived))})")
        node = tree.get(head)
        if not isinstance(node, dict):
            node = tree[head] = {}
        prov.setdefault(head, source)
        for p in parts[1:-1]:
            if not isinstance(node.get(p), dict):
                raise ParameterError(f"{source}: {key}: unknown key ({'.'.join(parts[:parts.index(p) + 1])} is not a table)")
            node = node[p]
        node[parts[-1]] = copy.deepcopy(value)
        prov[".".join(parts[:2])] = source
        prov[key] = source
        touched.add(".".join(parts[:2]))
    _one_of_derived(touched, source)
    _derive_area(tree, touched, source, prov)


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``section.key=value`` (value in TOML syntax, e.g. ``0.9`` or ``[1, 0, 0]``)."""
    if "=" not in text:
        raise ParameterError(f"--set '{text}': expected section.key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ParameterError(f"--set '{text}': no key before '=' (expected section.key=value)")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()  # a bare word, e.g. an enum value
    return key, value


def _loc(parts) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _lookup(key: str, prov: dict[str, str]) -> str | None:
    while key:
        if key in prov:
            return prov[key]
        key = key.rsplit("[", 1)[0] if key.endswith("]") else (key.rsplit(".", 1)[0] if "." in key else "")
    return None


_RANGE = {"greater_than": ("gt", ">"), "greater_than_equal": ("ge", ">="), "less_than": ("lt", "<"),
          "less_than_equal": ("le", "<=")}


def _describe(err: dict, prov: dict[str, str], default: str, user: set[str]) -> tuple[str, str]:
    """(source, 'key: message') of one pydantic error."""
    t, ctx, inp = err["type"], err.get("ctx") or {}, err.get("input")
    if t == "aircdpr_rule":
        # name the key the user set, if one of the related keys came from their file or --set
        key = next((k for k in ctx["related"] if _lookup(k, prov) in user), ctx["key"])
        msg = ctx["text"] if key == ctx["key"] or ctx["key"] in ctx["text"] else f"{ctx['key']}: {ctx['text']}"
    else:
        key = _loc(err["loc"]) or "(root)"
        if t == "extra_forbidden":
            msg = "unknown key"
        elif t == "missing":
            msg = "missing (a required key)"
        elif t in _RANGE:
            bound, op = _RANGE[t]
            msg = f"must be {op} {_num(ctx[bound])}, got {_show(inp)}"
        elif t in ("model_type", "model_attributes_type", "dict_type"):
            msg = f"must be a table, got {_show(inp)}"
        elif t == "literal_error":
            msg = f"must be one of {ctx.get('expected')}, got {_show(inp)}"
        elif t == "string_type":
            msg = f"must be a string, got {_show(inp)}"
        else:
            msg = err["msg"].removeprefix("Value error, ")
    return _lookup(key, prov) or default, f"{key}: {msg}"


def _validate(tree: dict[str, Any], prov: dict[str, str], default: str, user: set[str] | None = None) -> Params:
    try:
        return Params.model_validate(tree)
    except ValidationError as exc:
        user = {s for s in prov.values() if not s.startswith("preset ")} if user is None else user
        parts = [_describe(e, prov, default, user) for e in exc.errors()]
        sources = {s for s, _ in parts}
        if len(sources) == 1:
            raise ParameterError(f"{parts[0][0]}: " + "; ".join(m for _, m in parts)) from None
        raise ParameterError("; ".join(f"{s}: {m}" for s, m in parts)) from None


def validate_value(annotation: Any, value: Any, key: str, source: str) -> Any:
    """Validate one value against a type (e.g. ``StrictFloat``, ``Annotated[StrictInt, Field(ge=1)]``)
    with the parameter rules; a ParameterError names ``source`` and ``key``."""
    try:
        return TypeAdapter(annotation).validate_python(value)
    except ValidationError as exc:
        err = exc.errors()[0]
        _, msg = _describe({**err, "loc": (key, *err["loc"])}, {}, source, set())
        raise ParameterError(f"{source}: {msg}") from None


def read_toml(path: str | Path, error: type[ValueError] = ParameterError) -> dict[str, Any]:
    """Parse a TOML file, or raise ``error`` naming the file (missing, unreadable, not UTF-8, malformed)."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise error(f"{path}: file not found") from None
    except IsADirectoryError:
        raise error(f"{path}: is a directory, not a TOML file") from None
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: malformed TOML: {exc}") from None


def load_params(preset: str | None = "paper", config: str | Path | None = None,
                overrides: list[str] | dict[str, Any] | None = None, *, overrides_source: str = "--set",
                options: dict[str, tuple[str, Any]] | None = None, sources: dict[str, str] | None = None) -> Params:
    """Load a parameter set (the layering and merge rules are in the module docstring).

    Parameters
    ----------
    preset : name of a shipped preset (``paper``, ``paper-cable-test``); a config file may name
        its own base with a top-level ``preset = "..."`` key, which wins over this argument.
    config : path of a user TOML file merged over the preset.
    overrides : ``["section.key=value", ...]`` or ``{"section.key": value}``, applied after the file.
    overrides_source : what an error in an override names as its source (``--set``; a sweep file
        names itself and the case).
    options : ``{"section.key": (option, value)}``: keys a command's options set (e.g. ``--segments``), applied
        last, each named as its own source, so an option passes the rules of its key.
    sources : a dict filled with the source of every key set (the preset, the file, ``--set``, an option).
    """
    if preset is not None and not isinstance(preset, str):
        raise TypeError(f"preset: expected a preset name ({', '.join(available_presets())}) or None, got "
                        f"{type(preset).__name__}")
    if config is not None and not isinstance(config, (str, Path)):
        raise TypeError(f"config: expected the path of a TOML file (a str or Path) or None, got {type(config).__name__}")
    if overrides is not None and (isinstance(overrides, (str, bytes)) or not isinstance(overrides, (list, tuple, dict))):
        raise TypeError(f"overrides: expected ['section.key=value', ...] or {{'section.key': value}}, got "
                        f"{type(overrides).__name__}")
    tree: dict[str, Any] = {}
    prov: dict[str, str] = {}
    user: dict[str, Any] = {}
    user_keys: set[str] = set()
    path = None
    if config is not None:
        path = Path(config)
        user = read_toml(path)
        user_keys = set(user)
        base = user.pop("preset", preset)
        if not isinstance(base, str):
            raise ParameterError(f"{path}: preset: must be a preset name, got {_show(base)}")
        preset = base
    if preset is not None:
        try:
            base_tree = _read_preset(preset)
        except ParameterError as exc:
            raise ParameterError(f"{path}: preset: {exc}" if "preset" in user_keys else str(exc)) from None
        _merge_layer(tree, base_tree, f"preset '{preset}'", prov)
    if path is not None:
        _merge_layer(tree, user, str(path), prov)
    if overrides:
        items = overrides.items() if isinstance(overrides, dict) else [parse_override(o) for o in overrides]
        _apply_overrides(tree, items, overrides_source, prov)
    for key, (option, value) in (options or {}).items():
        _apply_overrides(tree, [(key, value)], option, prov)
    if sources is not None:
        sources.update(prov)
    # the name says the set is modified when a layer after the one that named it changed a key (the
    # file, --set; a command's own options, e.g. capture --segments, are run settings and only recorded)
    rank = {str(path): 1, overrides_source: 2}
    named = rank.get(prov.get("name", ""), 0)
    if any(rank.get(src, 0) > named for src in _changed_keys(prov, lambda src: True).values()):
        tree["name"] = modified_name(tree.get("name", preset or ""))
    out = _validate(tree, prov, str(path) if path is not None else f"preset '{preset}'")
    out._changes.update(_changed_keys(prov, lambda src: not src.startswith("preset ")))
    return out
