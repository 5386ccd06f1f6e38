"""Typed, validated parameters and TOML presets.

Every physical constant the package uses lives here, with its unit in the field name, and is
loaded from a TOML preset shipped in ``aircdpr/presets`` (``paper`` is the paper's Table 3).
A user's TOML file or ``--set section.key=value`` overrides are merged over a preset, then the
whole tree is validated: an unknown key, a non-positive length or a non-finite number is refused
with a :class:`ParameterError` naming the key and the file, before anything is computed.
"""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

__all__ = [
    "ParameterError",
    "CableParams",
    "AirParams",
    "RobotParams",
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
]


class ParameterError(ValueError):
    """A parameter file or override is malformed; the message names the key and the source."""


PositiveFloat = float  # annotated through Field(gt=0) below


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _vec3(v: Any) -> tuple[float, float, float]:
    arr = tuple(float(x) for x in v)
    if len(arr) != 3:
        raise ValueError("must be a list of 3 numbers")
    return arr  # type: ignore[return-value]


class CableParams(_Model):
    """Cable properties (Table 3; Section 4.1.1 for the cable test)."""

    diameter_m: float = Field(gt=0, description="D, cable diameter [m]")
    area_m2: float = Field(gt=0, description="A, cross-sectional area [m^2]")
    youngs_modulus_Pa: float = Field(gt=0, description="E, Young's modulus [Pa]")
    density_kg_m3: float = Field(ge=0, description="rho_c, cable density [kg/m^3] (0: massless)")
    breaking_strength_N: float = Field(gt=0, description="minimum breaking load [N]: a solution with a "
                                       "larger tension is a failure (not printed in the paper; see the presets)")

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

    density_kg_m3: float = Field(ge=0, description="rho_a, air density [kg/m^3]")
    velocity_mps: tuple[float, float, float] = Field(description="V_w, airflow velocity [m/s]")
    friction_coefficient: float = Field(ge=0, description="c_t, skin-friction coefficient [-]")
    drag_coefficient: float = Field(ge=0, description="c_n, pressure-drag coefficient [-]")

    _v = field_validator("velocity_mps", mode="before")(classmethod(lambda cls, v: _vec3(v)))


class RobotParams(_Model):
    """CDPR geometry and rod (Section 3.2, Table 3). z points down, x forward."""

    span_x_m: float = Field(gt=0, description="d1, anchor span along x [m]")
    span_y_m: float = Field(gt=0, description="d2, anchor span along y [m]")
    rod_mass_kg: float = Field(ge=0, description="m, telescopic rod mass [kg]")
    rod_length_min_m: float = Field(gt=0, description="|OP|min [m]")
    rod_length_max_m: float = Field(gt=0, description="|OP|max [m]")
    pb_m: float = Field(ge=0, description="|PB|, distance from P to the cable attachment B [m] "
                        "(not printed in the paper; 0.8 m is fitted to E of Table 4)")
    ctll_upper_N: float | None = Field(default=None, gt=0,
                                       description="optional cable tension upper limit [N]")

    @model_validator(mode="after")
    def _lengths(self) -> "RobotParams":
        if self.rod_length_max_m <= self.rod_length_min_m:
            raise ValueError("rod_length_max_m must exceed rod_length_min_m")
        if self.pb_m >= self.rod_length_min_m:
            raise ValueError("pb_m must be shorter than rod_length_min_m")
        return self

    def anchors(self) -> np.ndarray:
        """A_i on the platform plane z = 0 [m], shape (4, 3).

        Order: 1 front-left (+x, +y), 2 front-right (+x, -y), 3 rear-right, 4 rear-left, so that
        t1/t4 are the front/rear cables the paper plots in Figure 13 and t2, t3 their y-mirrors.
        """
        a, b = self.span_x_m / 2, self.span_y_m / 2
        return np.array([[a, b, 0.0], [a, -b, 0.0], [-a, -b, 0.0], [-a, b, 0.0]])


class RodFitParams(_Model):
    """Coefficients of the Appendix A fits, with the flow they were fitted at.

    mu = c0 |OP|^2 + c1 |OP| + c2                                        (A1)
    F_w,x = (fx_amp cos(fx_rate |alpha - fx_centre_deg| + fx_phase) + fx_offset) |OP|   (A4)
    F_w,yz = (fyz_amp sin(fyz_rate alpha + fyz_phase) |OP| + fyz_offset) (cos b, sin b)
    M_w = (mw_amp cos(mw_rate |alpha - mw_centre_deg| + mw_phase) + mw_offset) |OP|^2 n (A5)
    """

    mu_coefficients: tuple[float, float, float]
    fx_amp_N_m: float
    fx_rate_per_deg: float
    fx_centre_deg: float
    fx_phase_rad: float
    fx_offset_N_m: float
    fyz_amp_N_m: float
    fyz_rate_per_deg: float
    fyz_phase_rad: float
    fyz_offset_N: float
    mw_amp_N_per_m: float
    mw_rate_per_deg: float
    mw_centre_deg: float
    mw_phase_rad: float
    mw_offset_N_per_m: float
    reference_speed_mps: float = Field(gt=0)
    reference_air_density_kg_m3: float = Field(gt=0)
    mw_direction: Literal["physical", "printed"] = Field(
        description="'physical': (0, sin b, -cos b), normal to the plane of x and the rod; "
        "'printed': (0, sin b, +cos b) as printed in (A5)")

    _mu = field_validator("mu_coefficients", mode="before")(classmethod(lambda cls, v: _vec3(v)))


class WorkspaceParams(_Model):
    """Workspace grid and geometric constraints (Section 3.3)."""

    grid_step_m: float = Field(gt=0)
    z_min_m: float = Field(gt=0, description="S_l, minimum P_z [m] (constraint 2)")
    rope_angle_max_deg: float = Field(gt=0, lt=90, description="|atan(P_y/P_z)| limit (constraint 3)")
    interception_size_m: tuple[float, float, float] = Field(description="l_x, l_y, l_z [m]")
    reference_points_m: dict[str, tuple[float, float, float]] = Field(
        description="named points whose error and tensions are swept over the CTLL (Figure 13) [m]")

    _s = field_validator("interception_size_m", mode="before")(classmethod(lambda cls, v: _vec3(v)))

    @field_validator("reference_points_m", mode="before")
    @classmethod
    def _refs(cls, v):
        if not isinstance(v, dict) or not v:
            raise ValueError("needs at least one named point, e.g. {C1 = [4.8, 0.0, 2.5]}")
        return {str(k): _vec3(x) for k, x in v.items()}

    @field_validator("interception_size_m")
    @classmethod
    def _positive(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if min(v) <= 0:
            raise ValueError("all sizes must be > 0")
        return v


class AnalysisParams(_Model):
    """Error and power analysis settings (Section 4.2)."""

    ctll_levels_N: tuple[float, ...] = Field(description="CTLL levels of the design database [N]")
    tuning_speed_mps: float = Field(gt=0, description="v_P, end-effector tuning speed [m/s] (Eq. 13)")
    power_kinematics: Literal["exact", "b_with_p"] = Field(
        description="'exact': cable speeds from the true motion of B; 'b_with_p': v_i = e_i . v_P "
        "(what reproduces the paper's 389 W and 146.5 W)")

    @field_validator("ctll_levels_N")
    @classmethod
    def _levels(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if len(v) == 0 or min(v) < 0:
            raise ValueError("needs at least one level, all >= 0")
        return tuple(sorted(set(float(x) for x in v)))


class CableTestParams(_Model):
    """The single-cable study of Section 4.1 (Tables 1 and 2)."""

    length_m: float = Field(gt=0, description="L0 [m]")
    end_force_N: float = Field(gt=0, description="|t_B| [N]")
    end_force_direction: tuple[float, float, float]
    table1_speeds_mps: tuple[float, ...]
    table2_tensions_kN: tuple[float, ...]
    table2_speed_mps: float = Field(ge=0)

    _d = field_validator("end_force_direction", mode="before")(classmethod(lambda cls, v: _vec3(v)))


class DesignParams(_Model):
    """Objective of Eqs. (14)-(15) and its reference design."""

    weights: tuple[float, float, float] = Field(description="lambda_1..3 for E, P, S")
    reference_center_m: tuple[float, float, float]
    reference_ctll_N: float = Field(ge=0)

    _w = field_validator("weights", "reference_center_m", mode="before")(
        classmethod(lambda cls, v: _vec3(v)))


class MissionParams(_Model):
    """Recovery mission scenario (Section 2); all defaults documented in the preset."""

    closing_speed_mps: float = Field(gt=0)
    start_distance_m: float = Field(gt=0)
    initial_offset_rms_m: tuple[float, float] = Field(description="lateral y, vertical z [m]")
    gust_rms_m: float = Field(ge=0)
    gust_time_constant_s: float = Field(gt=0)
    camera_fov_deg: float = Field(gt=0, lt=180)
    camera_resolution_px: int = Field(gt=0)
    camera_rate_hz: float = Field(gt=0)
    pixel_noise_px: float = Field(ge=0)
    camera_max_range_m: float = Field(gt=0)
    uav_size_m: float = Field(gt=0)
    hook_height_m: float = Field(gt=0)
    rope_span_m: float = Field(gt=0)
    robot_max_speed_mps: float = Field(gt=0)
    process_noise_mps2: float = Field(gt=0, description="q: white-acceleration intensity [m/s^2/sqrt(Hz)]")
    velocity_prior_sd_mps: float = Field(gt=0, description="1-sigma of the tracker's initial velocity")
    min_detections: int = Field(ge=1, description="frames needed before the tracker is trusted")
    horizon_margin_s: float = Field(gt=0, description="simulated time beyond the nominal crossing")


class Params(_Model):
    """The whole parameter tree of one design."""

    name: str
    cable: CableParams
    air: AirParams
    gravity_mps2: tuple[float, float, float] = Field(description="g vector [m/s^2]")
    robot: RobotParams | None = None
    rod_fit: RodFitParams | None = None
    workspace: WorkspaceParams | None = None
    analysis: AnalysisParams | None = None
    cable_test: CableTestParams | None = None
    design: DesignParams | None = None
    mission: MissionParams | None = None

    _g = field_validator("gravity_mps2", mode="before")(classmethod(lambda cls, v: _vec3(v)))

    def require(self, *sections: str) -> "Params":
        """Raise ParameterError unless the named sections are present."""
        missing = [s for s in sections if getattr(self, s) is None]
        if missing:
            raise ParameterError(f"parameter set '{self.name}' lacks section(s): {', '.join(missing)}")
        return self

    def replace(self, **updates: Any) -> "Params":
        """A copy with dotted-key updates, e.g. ``replace(**{"robot.pb_m": 0.9})``, revalidated."""
        tree = self.model_dump()
        for key, value in updates.items():
            _set_dotted(tree, key, value, source="replace()")
        return _validate(tree, source="replace()")


def available_presets() -> list[str]:
    """Names of the presets shipped with the package."""
    root = resources.files("aircdpr") / "presets"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def _read_preset(name: str) -> dict[str, Any]:
    if name not in available_presets():
        raise ParameterError(f"unknown preset '{name}' (available: {', '.join(available_presets())})")
    text = (resources.files("aircdpr") / "presets" / f"{name}.toml").read_text()
    return tomllib.loads(text)


def _deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _set_dotted(tree: dict[str, Any], key: str, value: Any, source: str) -> None:
    parts = key.split(".")
    node = tree
    for p in parts[:-1]:
        if not isinstance(node.get(p), dict):
            raise ParameterError(f"{source}: unknown key '{key}'")
        node = node[p]
    node[parts[-1]] = value


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``section.key=value`` (value in TOML syntax, e.g. ``0.9`` or ``[1, 0, 0]``)."""
    if "=" not in text:
        raise ParameterError(f"override '{text}': expected section.key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()  # a bare word, e.g. an enum value
    return key, value


def _check_finite(tree: Any, path: str, source: str) -> None:
    if isinstance(tree, dict):
        for k, v in tree.items():
            _check_finite(v, f"{path}.{k}" if path else k, source)
    elif isinstance(tree, (list, tuple)):
        for v in tree:
            _check_finite(v, path, source)
    elif isinstance(tree, float) and not math.isfinite(tree):
        raise ParameterError(f"{source}: {path}: must be a finite number, got {tree}")


def _validate(tree: dict[str, Any], source: str) -> Params:
    _check_finite(tree, "", source)
    try:
        return Params.model_validate(tree)
    except ValidationError as exc:
        msgs = []
        for err in exc.errors():
            loc = ".".join(str(p) for p in err["loc"] if not isinstance(p, int)) or "(root)"
            msg = "unknown key" if err["type"] == "extra_forbidden" else err["msg"]
            msgs.append(f"{loc}: {msg}")
        raise ParameterError(f"{source}: " + "; ".join(msgs)) from None


def read_toml(path: str | Path, error: type[ValueError] = ParameterError) -> dict[str, Any]:
    """Parse a TOML file, or raise ``error`` naming the file (missing or malformed)."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise error(f"{path}: file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: malformed TOML: {exc}") from None


def load_params(preset: str | None = "paper", config: str | Path | None = None,
                overrides: list[str] | dict[str, Any] | None = None) -> Params:
    """Load a parameter set.

    Parameters
    ----------
    preset : name of a shipped preset (``paper``, ``paper-cable-test``); a config file may name
        its own base with a top-level ``preset = "..."`` key, which wins over this argument.
    config : path of a user TOML file merged over the preset.
    overrides : ``["section.key=value", ...]`` or ``{"section.key": value}``, applied last.
    """
    tree: dict[str, Any] = {}
    source = f"preset '{preset}'"
    user: dict[str, Any] = {}
    if config is not None:
        path = Path(config)
        source = str(path)
        user = read_toml(path)
        base = user.pop("preset", preset)
        if not isinstance(base, str):
            raise ParameterError(f"{path}: preset: must be a preset name")
        preset = base
    if preset is not None:
        tree = _read_preset(preset)
    tree = _deep_merge(tree, user)
    if overrides:
        items = overrides.items() if isinstance(overrides, dict) else map(parse_override, overrides)
        for key, value in items:
            _set_dotted(tree, key, value, source="--set")
        source += " with overrides"
    return _validate(tree, source)
