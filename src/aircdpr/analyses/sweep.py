"""Design sweeps on Dask: one case (one full design evaluation) is one task.

A sweep file (TOML) names a base (``preset`` or ``config``), the parameters to ``vary`` (lists or
ranges), ``fixed`` overrides for every case, and what to ``compute`` per case: the design database
and its exhaustive optimum (always), optionally the mission success rate at that optimum and, with a
``[capture]`` table, a catch on MoorDyn (:func:`aircdpr.analyses.dynamics.run_capture`) per case.
``aircdpr sweep --example`` prints a commented example.

Swept keys are the parameter keys of ``--set`` and config files (``robot.pb_m``, ``robot.span_x_m``, ...),
with the parameter model's derived keys (:data:`aircdpr.ground.params.DERIVED_KEYS`):

* ``air.speed_mps``: the carrier's airspeed v, sets ``air.velocity_mps = [-v, 0, 0]``;
* ``air.altitude_m`` (geopotential): sets ``air.density_kg_m3`` from the International Standard Atmosphere
  (:func:`aircdpr.ground.atmosphere.isa_density`; 3000 m gives 0.9093 kg/m^3, Table 3: 0.9096);
* ``cable.diameter_m``: also sets ``cable.area_m2 = pi D^2/4`` unless the area is set too.

Nothing is lost and nothing stale is reused:

* every case's parameters are built and validated when the file is read, before any work;
* a case's identity is the hash of its fully resolved parameters, what is computed and the model
  version; its file ``DIR/cases/case-<label>.json`` (the label hashes only the swept values, so
  adding a value to a vary list renames nothing) records the identity and a checksum, and is reused
  only when both match; an unreadable or altered file is discarded with a warning;
* a case whose evaluation raises (bad physics, an infeasible reference design) is recorded with
  its error (``--retry-failed`` recomputes those); an infrastructure failure (a lost worker or
  scheduler, a cancelled task) is not a result: nothing is written and the next run retries it;
* each task carries only its own case, and at most ``window`` tasks are in flight, so the main
  process stays flat however many cases there are.
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import itertools
import json
import logging
import math
import os
import re
import time
import tomllib
import traceback
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, StrictBool, StrictFloat, StrictInt, ValidationError

from .. import __version__
from .design import MODEL_VERSION, CacheWarning, Design, check_weights
from ..ground import door
from ..ground.files import atomic_write, json_text, plain_numbers
from ..ground.params import ParameterError, Params, load_params, override, read_toml
from ..ground.names import annotate
from ..ground.progress import Progress
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    import xarray as xr
    from distributed import Client

__all__ = ["SweepSpec", "load_sweep", "case_params", "case_identity", "evaluate_case",
           "run_sweep", "run_serial", "collect", "EXAMPLE", "SweepError", "SchedulerError", "MAX_CASES",
           "CAPTURE_METRICS", "CaptureTable", "CAPTURE_KEYS", "CAPTURE_AT", "capture_params"]

CASE_FORMAT = "aircdpr-sweep-case/2"
MAX_CASES = 1_000_000  # a sweep file asking for more is a typo, not a plan


class SweepError(ValueError):
    """A malformed sweep file or option; the message names the key (exit status 2)."""


class SchedulerError(RuntimeError):
    """The Dask scheduler cannot be reached or was lost mid-run (exit status 1: not the input's fault)."""


EXAMPLE = '''# aircdpr sweep file: `aircdpr sweep THIS.toml --out sweep-results`
# Each combination of the [vary] values is one case, evaluated as one Dask task.

preset = "paper"            # base parameters; or: config = "my-design.toml"

[vary]                      # lists, or ranges {start, stop, num} / {start, stop, step} (stop included)
"air.speed_mps" = [60.0, 100.0]                    # carrier airspeed v [m/s] -> V_w = (-v, 0, 0)
"robot.pb_m" = {start = 0.7, stop = 0.9, num = 2}  # |PB| [m]
# "air.altitude_m" = [0.0, 3000.0, 6000.0]         # -> air density from the ISA model
# "cable.diameter_m" = [0.008, 0.012]              # also sets the area pi D^2 / 4
# "robot.span_x_m" = [3.5, 4.5]                    # d1 [m]

[fixed]                     # overrides applied to every case
"analysis.power_kinematics" = "b_with_p"

[compute]
ctll_step_N = 500.0         # CTLL levels 0, 500, ... of the design database (reduced: fast)
mission = false             # also the mission success rate at each case's optimum
mission_runs = 200
mission_seed = 0

# [capture]                 # also a catch on MoorDyn per case (vary e.g. "uav.mass_kg",
# duration_s = 0.5          # "capture.closing_speed_mps", "design.reference_ctll_N"): sweep.nc gains
# segments = 20             # captured, peak_rope_force_N, peak_tension_N, settle_time_s, ...
# at = "reference"          # the design's reference centre and CTLL, or "optimum": the case's optimum
'''

_TOP_KEYS = {"preset", "config", "vary", "fixed", "compute", "capture"}
# the catch's figures a case records with a [capture] table (capture.json's names) and their units
CAPTURE_METRICS = {"captured": "1", "peak_rope_force_N": "N", "peak_tension_N": "N", "over_tension_limit": "1",
                   "settle_time_s": "s", "slack_time_s": "s", "max_excursion_m": "m", "min_clearance_m": "m",
                   "peak_winch_power_W": "W"}
RENAMED = {"altitude_m": "air.altitude_m"}  # a key of earlier sweep files


def _finite(v: float) -> float:
    if not math.isfinite(v):
        raise ValueError("must be a finite number")
    return v


class _Compute(BaseModel):
    """[compute] with strict types: ``true`` is not a number, ``"no"`` is not a boolean."""

    model_config = ConfigDict(extra="forbid", strict=True)
    ctll_step_N: Optional[Union[StrictInt, StrictFloat]] = None
    mission: StrictBool = False
    mission_runs: StrictInt = 200
    mission_seed: StrictInt = 0


class CaptureTable(BaseModel):
    """[capture]: a catch per case (its UAV, rope and numerics from the case's parameters, so
    ``uav.mass_kg``, ``capture.closing_speed_mps``, ``design.reference_ctll_N`` ... can be swept).
    ``at``: ``reference`` (the case's ``design.reference_center_m`` and ``reference_ctll_N``) or
    ``optimum`` (its exhaustive optimum's centre and CTLL). ``duration_s``, ``segments``, ``settle_s`` and
    ``engine`` are the case's ``capture.duration_s``, ``capture.segments``, ``capture.settle_s`` and
    ``capture.engine`` (moordyn | quasi-static) and pass their rules (:data:`CAPTURE_KEYS`), with every
    case's parameters, when the file is read."""

    model_config = ConfigDict(extra="forbid")
    duration_s: Any = 0.5
    segments: Any = None
    settle_s: Any = None
    engine: Any = None
    at: Any = "reference"


CAPTURE_AT = ("reference", "optimum")
CAPTURE_KEYS = {"duration_s": "capture.duration_s", "segments": "capture.segments", "settle_s": "capture.settle_s",
                "engine": "capture.engine"}


class _Range(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    start: Union[StrictInt, StrictFloat]
    stop: Union[StrictInt, StrictFloat]
    num: Optional[StrictInt] = None
    step: Optional[Union[StrictInt, StrictFloat]] = None


def _strict(model, data: dict, where: str):
    """Validate ``data`` with ``model``, or SweepError naming the first bad key and its value."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        key = next((str(p) for p in err["loc"] if isinstance(p, str)), "")
        if err["type"] == "extra_forbidden":
            allowed = ", ".join(model.model_fields)
            raise SweepError(f"{where}.{key}: unknown key (allowed: {allowed})") from None
        if err["type"] == "missing":
            raise SweepError(f"{where}.{key}: missing") from None
        kind = {"bool_type": "true or false", "int_type": "a whole number"}.get(err["type"], "a number")
        raise SweepError(f"{where}.{key}: must be {kind}, got {json.dumps(err.get('input'), default=str)}") from None


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: base, swept axes (ordered), fixed overrides, compute settings, and per
    case its swept values and identity (the hash of what it computes)."""

    source: str
    preset: str | None
    config: str | None
    axes: dict[str, list]
    fixed: dict[str, Any]
    compute: dict[str, Any]
    cases: list[dict] = field(default_factory=list)
    identities: list[str] = field(default_factory=list)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.axes.values())


def _values(key: str, spec, where: str) -> list:
    """The values of one swept axis: a list, or a range table (stop included)."""
    if isinstance(spec, list):
        if not spec:
            raise SweepError(f"{where}: empty list")
        return list(spec)
    if not isinstance(spec, dict):
        raise SweepError(f"{where}: expected a list or a range table, got {json.dumps(spec, default=str)}")
    r = _strict(_Range, spec, where)
    if (r.num is None) == (r.step is None):
        raise SweepError(f"{where}: a range is {{start, stop, num}} or {{start, stop, step}}")
    for name in ("start", "stop", "step"):
        v = getattr(r, name)
        if v is not None and not math.isfinite(v):
            raise SweepError(f"{where}.{name}: must be a finite number, got {v}")
    a, b = float(r.start), float(r.stop)
    if r.num is not None:
        if not 1 <= r.num <= MAX_CASES:
            raise SweepError(f"{where}.num: must be a whole number in 1..{MAX_CASES}, got {r.num}")
        return [float(x) for x in np.linspace(a, b, r.num)]
    step = float(r.step)
    if step <= 0:
        raise SweepError(f"{where}.step: must be > 0, got {r.step}")
    count = math.floor((b - a) / step * (1 + 1e-12) + 1e-9) + 1
    if count < 1:
        raise SweepError(f"{where}: the range from {r.start} to {r.stop} in steps of {r.step} has no values")
    if count > MAX_CASES:
        raise SweepError(f"{where}: the range has {count} values (at most {MAX_CASES})")
    # 12 significant digits: 0.7 + 0.1 is 0.8 (not 0.7999999999999999) in labels, files and tables
    return [float(f"{a + k * step:.12g}") for k in range(count)]


def case_overrides(case: dict[str, Any], fixed: dict[str, Any]) -> dict[str, Any]:
    """Dotted parameter overrides of one case: the fixed ones and its swept values, in the keys of
    ``--set`` (``air.speed_mps``, ``air.altitude_m`` and ``cable.diameter_m``'s area are the parameter
    model's rules, :data:`aircdpr.ground.params.DERIVED_KEYS`)."""
    for key in case:
        if key in RENAMED:
            raise ValueError(f"{key}: renamed {RENAMED[key]} (the key of --set and config files too)")
    return {**fixed, **case}


def case_params(spec: SweepSpec, case: dict[str, Any]) -> Params:
    """The full, validated parameter set of one case (an error names the sweep file, the case and the key)."""
    return load_params(spec.preset or "paper", spec.config, case_overrides(case, spec.fixed),
                       overrides_source=_case_where(spec.source, case))


def _case_where(source: str, case: dict[str, Any]) -> str:
    """How a message names one case of a sweep file: ``FILE: case {"robot.pb_m": 0.8}``."""
    return f"{source}: case {json.dumps(case)}"


def ctll_levels(params: Params, compute: dict[str, Any]) -> list[float]:
    """The CTLL levels of a case's design database: the preset's, or 0, step, ... up to its
    highest level (the reference CTLL always included): the CLI's rule, workspace.ctll_levels_from_step."""
    from .workspace import ctll_levels_from_step
    return ctll_levels_from_step(params, compute["ctll_step_N"], "compute.ctll_step_N")


def _resolved_compute(params: Params, compute: dict[str, Any]) -> dict[str, Any]:
    """What a case computes, resolved: the levels themselves; mission settings only if it runs."""
    out = {"ctll_levels_N": ctll_levels(params, compute), "mission": bool(compute["mission"])}
    if compute.get("capture") is not None:
        out["capture"] = compute["capture"]
    if compute["mission"]:
        out.update(mission_runs=int(compute["mission_runs"]), mission_seed=int(compute["mission_seed"]))
    return out


def case_identity(params: Params, compute: dict[str, Any]) -> str:
    """Identity of a case: SHA-256 of its fully resolved parameters, what it computes and the
    package and model versions. Equal identity, equal result."""
    blob = json.dumps({"params": params.model_dump(mode="json"), "compute": _resolved_compute(params, compute),
                       "version": [__version__, MODEL_VERSION]}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def case_label(case: dict[str, Any]) -> str:
    """File label of a case: a hash of its swept values only (stable when an axis gains values)."""
    return hashlib.sha256(json.dumps(case, sort_keys=True).encode()).hexdigest()[:16]


SWEEP_TEXT, SWEEP_MAPPING = Path("<sweep text>"), Path("<sweep mapping>")  # how messages name a sweep not from a file


def _sweep_tree(source) -> tuple[Path, dict[str, Any]]:
    """(the name messages use, the parsed tree) of a sweep given as a path, TOML text or a mapping."""
    if isinstance(source, Mapping):
        return SWEEP_MAPPING, copy.deepcopy(dict(source))
    if isinstance(source, str) and ("\n" in source or "=" in source):
        try:
            return SWEEP_TEXT, tomllib.loads(source)
        except tomllib.TOMLDecodeError as exc:
            raise SweepError(f"{SWEEP_TEXT}: malformed TOML: {exc}") from None
    if isinstance(source, (str, Path)):
        return Path(source), read_toml(Path(source), SweepError)
    raise TypeError(f"source: expected a sweep file's path, its TOML text or a mapping of its tables "
                    f"(load_sweep(source)), got {type(source).__name__}")


def load_sweep(source: str | Path | Mapping[str, Any]) -> SweepSpec:
    """Read and validate a sweep: a file's path, its TOML text (e.g. :data:`EXAMPLE`) or a mapping of its
    tables (``{"preset": "paper", "vary": {"robot.pb_m": [0.7, 0.9]}}``). Every case's parameters are built
    and validated here, so a malformed sweep is refused (SweepError naming the key) before any work starts.
    A relative ``config`` is relative to the file's folder (to the working folder for text and mappings)."""
    path, tree = _sweep_tree(source)
    unknown = set(tree) - _TOP_KEYS
    if unknown:
        raise SweepError(f"{path}: unknown key(s) {', '.join(sorted(unknown))} (allowed: {', '.join(sorted(_TOP_KEYS))})")
    for key in ("preset", "config"):
        if key in tree and not isinstance(tree[key], str):
            raise SweepError(f"{path}: {key}: must be a string, got {json.dumps(tree[key], default=str)}")
    vary = tree.get("vary", {})
    if not isinstance(vary, dict) or not vary:
        raise SweepError(f"{path}: [vary] must name at least one parameter")
    compute_tree = tree.get("compute", {})
    if not isinstance(compute_tree, dict):
        raise SweepError(f"{path}: [compute] must be a table")
    c = _strict(_Compute, compute_tree, f"{path}: compute")
    if c.ctll_step_N is not None and (not math.isfinite(c.ctll_step_N) or c.ctll_step_N <= 0):
        raise SweepError(f"{path}: compute.ctll_step_N: must be a finite number > 0, got {c.ctll_step_N}")
    if not 1 <= c.mission_runs <= 10**7:
        raise SweepError(f"{path}: compute.mission_runs: must be a whole number in 1..10000000, got {c.mission_runs}")
    if c.mission_seed < 0:
        raise SweepError(f"{path}: compute.mission_seed: must be a whole number >= 0, got {c.mission_seed}")
    compute = c.model_dump()
    capture = None
    if "capture" in tree:
        if not isinstance(tree["capture"], dict):
            raise SweepError(f"{path}: [capture] must be a table")
        capture = _strict(CaptureTable, tree["capture"], f"{path}: capture").model_dump()
        if not isinstance(capture["at"], str) or capture["at"] not in CAPTURE_AT:
            raise SweepError(f'{path}: capture.at: must be "reference" or "optimum", got '
                             f'{json.dumps(capture["at"], default=str)}')
    compute["capture"] = capture
    fixed = tree.get("fixed", {})
    if not isinstance(fixed, dict):
        raise SweepError(f"{path}: [fixed] must be a table of dotted keys")
    both = sorted(set(fixed) & set(vary))
    if both:
        raise SweepError(f"{path}: vary.{both[0]}: also in [fixed]; give it in one place")
    config = tree.get("config")
    if config is not None:
        base = Path.cwd() if path in (SWEEP_TEXT, SWEEP_MAPPING) else path.parent
        config = str((base / config).resolve()) if not Path(config).is_absolute() else config
    axes = {k: _values(k, v, f"{path}: vary.{k}") for k, v in vary.items()}
    for k, values in axes.items():
        seen = set()
        for v in values:
            text = json.dumps(v, sort_keys=True, default=str)
            if text in seen:  # two cases of one identity would share one file and one task
                raise SweepError(f"{path}: vary.{k}: the value {text} appears twice")
            seen.add(text)
    n = math.prod(len(v) for v in axes.values())
    if n > MAX_CASES:
        raise SweepError(f"{path}: [vary] gives {n} cases (at most {MAX_CASES})")
    spec = SweepSpec(str(path), tree.get("preset"), config, axes, fixed, compute)
    cases, identities = [], []
    for combo in itertools.product(*axes.values()):
        case = dict(zip(axes, combo))
        try:
            p = case_params(spec, case).require("robot", "rod_fit", "workspace", "analysis", "design")
            if compute["mission"]:
                p.require("mission")
            check_weights(p.design.weights)
            if capture is not None:
                _check_capture(p, capture, path)
        except ParameterError as exc:  # names its source: the file and case, or the base config
            raise SweepError(plain_numbers(exc)) from None
        except ValueError as exc:
            text = plain_numbers(exc)
            if text.startswith(f"{path}: "):  # the [capture] table's own key: named with the file
                raise SweepError(f"{text} (case {json.dumps(case)})") from None
            raise SweepError(f"{_case_where(str(path), case)}: {text}") from None
        cases.append(case)
        identities.append(case_identity(p, compute))
    return SweepSpec(spec.source, spec.preset, spec.config, axes, fixed, compute, cases, identities)


def capture_params(params: Params, capture: dict[str, Any], source: str = "[capture]") -> Params:
    """A case's parameters with the [capture] table's ``duration_s``, ``segments`` and ``settle_s`` in
    ``capture.duration_s``, ``capture.segments`` and ``capture.settle_s``, by the rules of those keys
    (:func:`aircdpr.ground.params.override`: a ParameterError names ``source`` and the key)."""
    return override(params, {key: capture[name] for name, key in CAPTURE_KEYS.items() if capture[name] is not None},
                    source)


def _check_capture(params: Params, capture: dict[str, Any], path: Path | str = "[capture]") -> None:
    """Refuse (ValueError naming the key) a case whose catch cannot run, before any work: the
    table's values by the rules of their keys (the bounds, the capture's work), the sections, the
    duration against ``capture.catch_time_s``, the rope's step at the reference point."""
    from . import dynamics as dyn
    params = capture_params(params.require("uav", "mission", "capture"), capture, str(path))
    catch = dyn.catch_model(params)
    try:
        dyn.check_times(params, "catch", params.capture.duration_s)
    except ValueError as exc:
        raise ValueError(f"{path}: capture.duration_s:{str(exc).partition(':')[2]}") from None
    model = dyn.capture_model(params)
    if capture["at"] == "reference":
        L = float(np.linalg.norm(params.design.reference_center_m))
        catch.check_step(model.coupling_dt_s, model.inertia(L) / L ** 2)


def _catch(params: Params, capture: dict[str, Any], point_m, ctll_N: float) -> dict:
    """The catch's figures (:data:`CAPTURE_METRICS`) at ``point_m`` and ``ctll_N``; a run that
    blows up is the case's error."""
    from . import dynamics as dyn
    numerics = {f"capture.{k}": kind(capture[k]) for k, kind in (("segments", int), ("settle_s", float),
                                                                  ("engine", str)) if capture.get(k) is not None}
    r = dyn.run_capture(params.replace(**numerics) if numerics else params, dyn.Catch(), point_m=point_m,
                        ctll_N=float(ctll_N), duration_s=float(capture["duration_s"]))
    if not r.success:
        raise ValueError(f"capture: {r.reason}")
    s = r.summary()
    out = {k: (np.nan if s[k] is None else float(s[k])) for k in CAPTURE_METRICS}
    out.update(capture_reason=s["capture_reason"] or "", capture_tension_reason=s["tension_reason"],
               capture_point_m=[float(x) for x in np.asarray(point_m, float)], capture_ctll_N=float(ctll_N),
               capture_engine=s["engine"], moordyn_version=s["moordyn_version"])
    return out


def evaluate_case(params: Params, compute: dict[str, Any]) -> dict:
    """One full design evaluation: design database, exhaustive optimum, optional mission success.

    Pure: same input, same output, wherever it runs (no cache, seeded mission)."""
    from .optimizers import optimize
    run = optimize(params, "exhaustive", ctll_levels_N=ctll_levels(params, compute), use_cache=False, top_k=10)
    res, obj = run.result, run.objective
    if not res.success:
        raise ValueError(res.reason)  # the case's error
    out = {**res.best.to_dict(), "E_ref_m": obj.E_ref, "P_ref_W": obj.P_ref, "failed_points": run.database.failed_points,
           "top10_spread_pct": res.info["top10_spread_pct"]}
    if compute["mission"]:
        from . import mission
        d = mission.recovery_design(params, res.center_m, res.ctll_N, label="optimal")
        mc = mission.monte_carlo(d, mission.scenario_from_params(params), int(compute["mission_runs"]),
                                 int(compute["mission_seed"]))
        out["mission_success_rate"] = mc.success_rate
    capture = compute.get("capture")
    if capture is not None:
        if capture["at"] == "optimum":
            point, ctll = res.center_m, res.ctll_N
        else:
            point, ctll = params.design.reference_center_m, params.design.reference_ctll_N
        out.update(_catch(params, capture, point, ctll))
    return out


def _evaluator_name(evaluate: Callable) -> str:
    return f"{evaluate.__module__}.{evaluate.__qualname__}"


def _run_case(evaluate: Callable, params: Params, compute: dict, case: dict, identity: str) -> dict:
    """A case's record (runs on a worker). A failure of the case itself is recorded; a
    MemoryError or OSError is the machine's, not the case's: it propagates and is retried."""
    t0 = time.perf_counter()
    try:
        res, status, error = evaluate(params, compute), "ok", None
        tb = None
    except (MemoryError, OSError):
        raise
    except Exception as exc:  # noqa: BLE001 - any failure of one case is data for the sweep
        res, status, tb = None, "error", traceback.format_exc(limit=5)
        error = f"{type(exc).__name__}: {plain_numbers(exc)}"
    rec = {"format": CASE_FORMAT, "identity": identity, "evaluator": _evaluator_name(evaluate), "case": case,
           "status": status, "result": res, "error": error, "traceback": tb,
           "seconds": time.perf_counter() - t0}
    # a strict-JSON round trip here (NaN and inf as null, files.json_text), so the record the main
    # process writes is the one it later reads
    return json.loads(json_text(rec, indent=None))


def _checksum(rec: dict) -> str:
    body = {k: v for k, v in rec.items() if k != "checksum"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def _write_case(path: Path, rec: dict) -> None:
    rec = {**rec, "checksum": _checksum(rec)}
    text = json_text(rec, indent=1).encode()
    atomic_write(path, lambda f: f.write(text))


def _read_case(path: Path, identity: str, evaluator: str, case: dict) -> dict | None:
    """The record at ``path`` if it is intact and of this case's identity, else None. A file that
    is unreadable or fails its checksum is removed with a CacheWarning; a file of another
    identity (a changed base, another package version) is stale: kept until overwritten."""
    if not os.path.lexists(path):
        return None
    try:
        if not path.is_file():
            raise ValueError("not a regular file")
        rec = json.loads(path.read_text())
        if not isinstance(rec, dict):
            raise ValueError(f"a JSON {type(rec).__name__}, not a case record")
        if rec.get("format") != CASE_FORMAT:
            raise ValueError(f"format {rec.get('format')!r}, expected {CASE_FORMAT!r}")
        if rec.get("checksum") != _checksum(rec):
            raise ValueError("checksum mismatch (the file was altered or is incomplete)")
        if rec.get("status") not in ("ok", "error") or (rec["status"] == "ok") != isinstance(rec.get("result"), dict):
            raise ValueError("no status and result")
    except Exception as exc:  # noqa: BLE001 - a bad file is recomputed, never trusted
        warnings.warn(f"sweep case file {path}: discarded ({type(exc).__name__}: {exc}); recomputing",
                      CacheWarning, stacklevel=3)
        with contextlib.suppress(OSError):
            if path.is_dir() and not path.is_symlink():
                path.rmdir()
            else:
                path.unlink()
        return None
    if rec["identity"] != identity or rec.get("evaluator") != evaluator or rec.get("case") != case:
        return None
    return rec


def _case_path(out: Path, case: dict) -> Path:
    return out / "cases" / f"case-{case_label(case)}.json"


def run_serial(spec: SweepSpec, evaluate: Callable = evaluate_case) -> list[dict]:
    """Every case's record, in this process, in order (reference for tests; no files)."""
    return [_run_case(evaluate, case_params(spec, c), spec.compute, c, ident)
            for c, ident in zip(spec.cases, spec.identities)]


_ADDRESS = re.compile(r"^(?:(tcp|tls|ws|wss|ucx)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.\-]+):(\d{1,5})/?$")


def check_address(address: str, where: str = "--scheduler") -> str:
    """``[tcp|tls|ws|wss|ucx://]HOST:PORT`` or SweepError naming the option."""
    m = _ADDRESS.match(address.strip())
    if not m or not 1 <= int(m.group(3)) <= 65535:
        raise SweepError(f"{where}: expected tcp://HOST:PORT (port 1-65535), got '{address}'")
    return address.strip() if m.group(1) else f"tcp://{address.strip()}"


def _silence_dask_logs() -> dict[str, int]:
    """Silence the loggers of distributed (and of asyncio and tornado under it) in this process;
    returns their previous levels."""
    names = ["asyncio", "tornado", "distributed"] + [n for n in logging.root.manager.loggerDict
                                                     if n.startswith("distributed.")]
    saved = {n: logging.getLogger(n).level for n in names}
    for n in names:
        logging.getLogger(n).setLevel(logging.CRITICAL + 1)
    return saved


@contextlib.contextmanager
def _quiet_dask():
    """Distributed logs a connection loss as tracebacks from its reconnect loop; the sweep reports
    it itself in one line, so these loggers are silenced for the run."""
    saved = _silence_dask_logs()
    try:
        yield
    finally:
        for n, lvl in saved.items():
            logging.getLogger(n).setLevel(lvl)


def _quiet_workers():
    """A worker plugin for the sweep's own local cluster: each worker (a restarted one too) silences
    distributed's loggers as this process does. Its workers share our stderr, and at Ctrl-C or a
    lost worker they log each cancelled task ('ended with CancelledError'); the sweep says what was
    kept in one line itself. (Workers of a scheduler the user runs log to their own terminals.)"""
    from distributed.diagnostics.plugin import WorkerPlugin

    class QuietWorker(WorkerPlugin):
        name = "aircdpr-quiet-logs"

        def setup(self, worker) -> None:
            _silence_dask_logs()
    return QuietWorker()


def _connect(address: str | None, workers: int, connect_timeout_s: float):
    """(client, own cluster or None). A local cluster listens on 127.0.0.1 only, without the dashboard
    (the scheduler's bare HTTP routes take a free loopback port)."""
    from distributed import Client, LocalCluster
    if address:
        m = _ADDRESS.match(address)
        if m.group(1) == "tcp":  # a refused connection is known at once; Client would retry until its timeout
            import socket
            host = m.group(2).strip("[]")
            try:
                socket.create_connection((host, int(m.group(3))), timeout=connect_timeout_s).close()
            except OSError as exc:
                raise SchedulerError(f"--scheduler {address}: no Dask scheduler reachable ({exc.strerror or exc})") from None
        try:
            return Client(address, set_as_default=False, timeout=connect_timeout_s), None
        except (OSError, TimeoutError) as exc:
            raise SchedulerError(f"--scheduler {address}: no Dask scheduler reachable within {connect_timeout_s:g} s "
                                 f"({type(exc).__name__})") from None
    import signal
    import threading
    # Ctrl-C reaches the whole process group: the workers ignore it (an ignored signal stays ignored
    # in a child) and the main process closes them, instead of each printing a traceback
    main = threading.current_thread() is threading.main_thread()
    saved = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0", scheduler_kwargs={"dashboard": False})
    finally:
        if main:
            signal.signal(signal.SIGINT, saved)
    client = Client(cluster, set_as_default=False)
    try:
        client.register_plugin(_quiet_workers())
    except BaseException:
        with contextlib.suppress(Exception):
            client.close()
            cluster.close()
        raise
    return client, cluster


def run_sweep(spec: SweepSpec, out: Path, client: Client | None = None, scheduler: str | None = None, workers: int = 2,
              progress: Progress | None = None, on_result: Callable[[int, dict], None] | None = None,
              retries: int = 3, retry_failed: bool = False, window: int | None = None,
              evaluate: Callable = evaluate_case, connect_timeout_s: float = 10.0, stats: dict | None = None) -> dict:
    """Run the cases of ``spec`` not yet done on Dask, writing each record as it completes.

    ``client``: an existing ``distributed.Client``; else ``scheduler`` (or $DASK_SCHEDULER_ADDRESS)
    names a running scheduler; else a ``LocalCluster`` of ``workers`` single-threaded processes on
    127.0.0.1. ``retry_failed`` also recomputes recorded case failures. ``window``: most tasks in
    flight (default 4 per worker thread, at least 8). ``evaluate(params, compute) -> dict`` is the
    case function (a test hook; its name is part of every record, so records never mix).

    ``progress(n)``: n more cases done (the skipped ones at once, first, then one per computed case).
    Returns counts {total, skipped, computed, failed, unfinished, seconds}, kept up to date as cases
    finish in ``stats`` if given (a progress display reads them); ``unfinished`` cases
    met an infrastructure failure and are retried by the next run. Raises SchedulerError when the
    scheduler cannot be reached, or is lost mid-run (``stats`` on the exception: what was kept).
    """
    door.expect(spec, SweepSpec, "spec", usage="run_sweep(spec, out)")
    if not isinstance(out, (str, Path)):
        raise TypeError(f"out: expected the results folder (a str or Path), got {type(out).__name__}")
    door.integer(workers, "workers", minimum=1)
    from distributed import as_completed
    out = Path(out)
    address = None
    if client is None:
        address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
        if address:
            address = check_address(address, "--scheduler" if scheduler else "$DASK_SCHEDULER_ADDRESS")
    name = _evaluator_name(evaluate)
    todo = []
    for i, (c, ident) in enumerate(zip(spec.cases, spec.identities)):
        rec = _read_case(_case_path(out, c), ident, name, c)
        if rec is None or (retry_failed and rec["status"] != "ok"):
            todo.append(i)
    stats = {} if stats is None else stats
    stats.update(total=len(spec.cases), skipped=len(spec.cases) - len(todo), computed=0, failed=0, unfinished=0)
    t0 = time.perf_counter()
    if not todo:
        stats["seconds"] = 0.0
        return stats
    own_client = client is None  # a client we open we also close (a leaked default client would
    own_cluster = None           # capture later xarray writes)
    lost = None
    with _quiet_dask():
        if own_client:
            client, own_cluster = _connect(address, workers, connect_timeout_s)
        try:
            (out / "cases").mkdir(parents=True, exist_ok=True)  # only once there is a scheduler
            if progress is not None and stats["skipped"]:
                progress(stats["skipped"])
            threads = sum(client.nthreads().values()) or workers
            width = window or max(8, 4 * threads)
            pending = iter(todo)
            in_flight: dict[str, int] = {}
            ac = as_completed(loop=client.loop)

            def submit_next() -> None:
                i = next(pending, None)
                if i is None:
                    return
                c = spec.cases[i]
                fut = client.submit(_run_case, evaluate, case_params(spec, c), spec.compute, c, spec.identities[i],
                                    key=f"case-{case_label(c)}-{spec.identities[i][:12]}", retries=retries, pure=False)
                in_flight[fut.key] = i
                ac.add(fut)

            for _ in range(width):
                submit_next()
            for fut in ac:
                i = in_flight.pop(fut.key)
                try:
                    rec = fut.result()
                except Exception as exc:  # noqa: BLE001 - infrastructure: not a result, retried next run
                    rec = None
                    if client.status != "running" or "scheduler-connection-lost" in str(exc):
                        lost = type(exc).__name__
                        break
                finally:
                    fut.release()
                if rec is not None:
                    _write_case(_case_path(out, spec.cases[i]), rec)
                    stats["computed"] += 1
                    stats["failed"] += rec["status"] != "ok"
                    if on_result is not None:
                        on_result(i, rec)
                    if progress is not None:
                        progress(1)
                else:
                    stats["unfinished"] += 1
                submit_next()
        finally:
            with contextlib.suppress(Exception):
                client.close(timeout=5) if own_client else None
            if own_cluster is not None:
                with contextlib.suppress(Exception):
                    own_cluster.close(timeout=10)
    stats["unfinished"] = len(todo) - stats["computed"]
    stats["seconds"] = time.perf_counter() - t0
    if lost is not None:
        err = SchedulerError(f"lost the Dask scheduler mid-run ({lost}): {stats['computed']} case(s) finished "
                             f"and kept in {out / 'cases'}, {stats['unfinished']} not; rerun the same command "
                             "to compute only those")
        err.stats = stats  # type: ignore[attr-defined]
        raise err
    return stats


def collect(spec: SweepSpec, out: Path, evaluate: Callable = evaluate_case) -> tuple[list[dict], xr.Dataset]:
    """All case results of ``out`` as (records in case order, xarray Dataset over the axes).

    A case without an intact record of its identity is ``missing``."""
    import xarray as xr
    out = Path(out)
    name = _evaluator_name(evaluate)
    results = []
    for c, ident in zip(spec.cases, spec.identities):
        rec = _read_case(_case_path(out, c), ident, name, c)
        results.append(rec if rec is not None else {"status": "missing", "case": c, "result": None, "error": None})
    shape = spec.shape
    names = list(Design.COLUMNS)  # the optimum's record, as evaluate_case stores it
    if spec.compute["mission"]:
        names.append("mission_success_rate")
    if spec.compute.get("capture") is not None:
        names += list(CAPTURE_METRICS)
    dims = [k.replace(".", "_") for k in spec.axes]
    data = {}
    for n in names:
        arr = np.array([r["result"].get(n, np.nan) if r["status"] == "ok" else np.nan for r in results], float)
        data[n] = (dims, arr.reshape(shape))
    status = np.array([r["status"] for r in results]).reshape(shape)
    data["status"] = (dims, status.astype(str))
    errors = np.array([r.get("error") or "" for r in results]).reshape(shape)
    data["error"] = (dims, errors.astype(str))
    data["case_identity"] = (dims, np.array(spec.identities).reshape(shape).astype(str))
    coords = {d: (d, [json.dumps(x) if isinstance(x, (list, dict)) else x for x in v])  # vectors as labels
              for d, v in zip(dims, spec.axes.values())}
    ds = xr.Dataset(data, coords=coords, attrs={"sweep_file": spec.source, "fixed": json_text(spec.fixed, indent=None),
                                               "compute": json_text(spec.compute, indent=None),
                                               "aircdpr_version": __version__, "model_version": MODEL_VERSION})
    return results, annotate(ds)  # names, units and long names: the table of aircdpr.ground.names
