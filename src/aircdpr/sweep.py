"""Design sweeps on Dask: one case (one full design evaluation) is one task.

A sweep file (TOML) names a base (``preset`` or ``config``), the parameters to ``vary`` (lists or
ranges), ``fixed`` overrides for every case, and what to ``compute`` per case: the design database
and its exhaustive optimum (always), optionally the mission success rate at that optimum.
``aircdpr sweep --example`` prints a commented example.

Special swept keys, besides any dotted parameter key (``robot.pb_m``, ``robot.span_x_m``, ...):

* ``air.speed_mps``: the carrier's airspeed v, sets ``air.velocity_mps = [-v, 0, 0]``;
* ``altitude_m`` (geopotential): sets ``air.density_kg_m3`` from the International Standard Atmosphere
  (troposphere to 11 km: T = 288.15 - 0.0065 h K, p = 101325 (T/288.15)^5.25588 Pa; isothermal
  216.65 K above, to 20 km; rho = p/(287.05 T)). 3000 m gives 0.9093 kg/m^3 (Table 3: 0.9096);
* ``cable.diameter_m``: also sets ``cable.area_m2 = pi D^2/4`` unless the area is set too.

Nothing is lost: every finished case is written to ``DIR/cases/<id>.json`` atomically as it
completes; a rerun computes only the missing cases; a case that raises is recorded with its error
and the sweep goes on; a worker that dies has its tasks retried by Dask.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .params import ParameterError, Params, load_params, read_toml

__all__ = ["SweepSpec", "load_sweep", "isa_density", "case_params", "evaluate_case", "run_sweep",
           "run_serial", "collect", "EXAMPLE", "SweepError"]


class SweepError(ValueError):
    """A malformed sweep file; the message names the key."""


EXAMPLE = '''# aircdpr sweep file: `aircdpr sweep THIS.toml --out sweep-results`
# Each combination of the [vary] values is one case, evaluated as one Dask task.

preset = "paper"            # base parameters; or: config = "my-design.toml"

[vary]                      # lists, or ranges {start, stop, num} (stop included)
"air.speed_mps" = [60.0, 100.0]                    # carrier airspeed v [m/s] -> V_w = (-v, 0, 0)
"robot.pb_m" = {start = 0.7, stop = 0.9, num = 2}  # |PB| [m]
# "altitude_m" = [0.0, 3000.0, 6000.0]             # -> air density from the ISA model
# "cable.diameter_m" = [0.008, 0.012]              # also sets the area pi D^2 / 4
# "robot.span_x_m" = [3.5, 4.5]                    # d1 [m]

[fixed]                     # overrides applied to every case
"analysis.power_kinematics" = "b_with_p"

[compute]
ctll_step_N = 500.0         # CTLL levels 0, 500, ... of the design database (reduced: fast)
mission = false             # also the mission success rate at each case's optimum
mission_runs = 200
mission_seed = 0
'''

_TOP_KEYS = {"preset", "config", "vary", "fixed", "compute"}
_COMPUTE_DEFAULTS = {"ctll_step_N": None, "mission": False, "mission_runs": 200, "mission_seed": 0}
SPECIAL = {"air.speed_mps", "altitude_m"}


def isa_density(altitude_m: float) -> float:
    """Air density [kg/m^3] of the International Standard Atmosphere, 0-20 km."""
    h = float(altitude_m)
    if not math.isfinite(h) or h < 0 or h > 20000:
        raise ValueError(f"altitude_m: the ISA model here covers 0-20000 m, got {altitude_m}")
    R, g0 = 287.05, 9.80665
    if h <= 11000:
        T = 288.15 - 0.0065 * h
        p = 101325.0 * (T / 288.15) ** 5.25588
    else:
        T = 216.65
        p = 22632.06 * math.exp(-g0 * (h - 11000) / (R * T))
    return p / (R * T)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: base, swept axes (ordered), fixed overrides, compute settings."""

    source: str
    preset: str | None
    config: str | None
    axes: dict[str, list]
    fixed: dict[str, Any]
    compute: dict[str, Any]
    cases: list[dict] = field(default_factory=list)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.axes.values())


def _values(key: str, spec) -> list:
    if isinstance(spec, list):
        if not spec:
            raise SweepError(f"vary.{key}: empty list")
        return list(spec)
    if isinstance(spec, dict):
        extra = set(spec) - {"start", "stop", "num", "step"}
        if extra or "start" not in spec or "stop" not in spec or ("num" in spec) == ("step" in spec):
            raise SweepError(f"vary.{key}: a range is {{start, stop, num}} or {{start, stop, step}}")
        a, b = float(spec["start"]), float(spec["stop"])
        if "num" in spec:
            n = spec["num"]
            if not isinstance(n, int) or n < 1:
                raise SweepError(f"vary.{key}.num: must be a whole number >= 1")
            return [float(x) for x in np.linspace(a, b, n)]
        step = float(spec["step"])
        if step <= 0:
            raise SweepError(f"vary.{key}.step: must be > 0")
        return [float(x) for x in np.arange(a, b + step * 1e-9, step)]
    raise SweepError(f"vary.{key}: expected a list or a range table, got {type(spec).__name__}")


def case_overrides(case: dict[str, Any], fixed: dict[str, Any]) -> dict[str, Any]:
    """Dotted parameter overrides of one case (special keys translated)."""
    out = dict(fixed)
    for key, value in case.items():
        if key == "air.speed_mps":
            v = float(value)
            if not math.isfinite(v) or v < 0:
                raise ValueError(f"air.speed_mps: must be >= 0, got {value}")
            out["air.velocity_mps"] = [-v, 0.0, 0.0]
        elif key == "altitude_m":
            out["air.density_kg_m3"] = isa_density(value)
        elif key == "cable.diameter_m":
            out[key] = value
            if "cable.area_m2" not in case and "cable.area_m2" not in fixed:
                out["cable.area_m2"] = math.pi * float(value) ** 2 / 4
        else:
            out[key] = value
    return out


def case_params(spec: SweepSpec, case: dict[str, Any]) -> Params:
    """The full, validated parameter set of one case."""
    return load_params(spec.preset or "paper", spec.config, case_overrides(case, spec.fixed))


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file: every case's parameters are built and validated here, so a
    malformed file is refused before any work starts."""
    path = Path(path)
    tree = read_toml(path, SweepError)
    unknown = set(tree) - _TOP_KEYS
    if unknown:
        raise SweepError(f"{path}: unknown key(s) {', '.join(sorted(unknown))} (allowed: {', '.join(sorted(_TOP_KEYS))})")
    vary = tree.get("vary", {})
    if not isinstance(vary, dict) or not vary:
        raise SweepError(f"{path}: [vary] must name at least one parameter")
    compute = dict(_COMPUTE_DEFAULTS)
    bad = set(tree.get("compute", {})) - set(_COMPUTE_DEFAULTS)
    if bad:
        raise SweepError(f"{path}: compute.{sorted(bad)[0]}: unknown key (allowed: {', '.join(_COMPUTE_DEFAULTS)})")
    compute.update(tree.get("compute", {}))
    if compute["ctll_step_N"] is not None and not (isinstance(compute["ctll_step_N"], (int, float)) and compute["ctll_step_N"] > 0):
        raise SweepError(f"{path}: compute.ctll_step_N: must be a number > 0")
    if not isinstance(compute["mission_runs"], int) or compute["mission_runs"] < 1:
        raise SweepError(f"{path}: compute.mission_runs: must be a whole number >= 1")
    fixed = tree.get("fixed", {})
    if not isinstance(fixed, dict):
        raise SweepError(f"{path}: [fixed] must be a table of dotted keys")
    config = tree.get("config")
    if config is not None:
        config = str((path.parent / config).resolve()) if not Path(config).is_absolute() else config
    axes = {k: _values(k, v) for k, v in vary.items()}
    spec = SweepSpec(str(path), tree.get("preset"), config, axes, fixed, compute)
    cases = [dict(zip(axes, combo)) for combo in itertools.product(*axes.values())]
    for case in cases:
        try:
            case_params(spec, case).require("robot", "rod_fit", "workspace", "analysis", "design")
        except (ParameterError, ValueError) as exc:
            raise SweepError(f"{path}: case {case}: {exc}") from None
    return SweepSpec(spec.source, spec.preset, spec.config, axes, fixed, compute, cases)


def case_id(spec: SweepSpec, case: dict[str, Any]) -> str:
    """Stable id of a case: its values, the fixed overrides, the base and the compute settings."""
    blob = json.dumps({"case": case, "fixed": spec.fixed, "preset": spec.preset, "config": spec.config,
                       "compute": spec.compute}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def evaluate_case(spec: SweepSpec, case: dict[str, Any]) -> dict:
    """One full design evaluation: design database, exhaustive optimum, optional mission success.

    Pure: same input, same output, wherever it runs (no cache, seeded mission)."""
    from . import design, workspace
    t0 = time.perf_counter()
    p = case_params(spec, case)
    step = spec.compute["ctll_step_N"]
    levels = workspace.ctll_levels_from_step(p, step, "compute.ctll_step_N")
    db = design.design_database(p, levels, use_cache=False)
    obj = design.objective(p)
    res = design.exhaustive(db, obj, top_k=10)
    out = {"status": "ok", "case": case, "ctll_N": res.ctll_N, "cx_m": float(res.center_m[0]),
           "cy_m": float(res.center_m[1]), "cz_m": float(res.center_m[2]), "objective": res.objective,
           "E_m": res.E_m, "P_W": res.P_W, "S_m": res.S_m, "E_ref_m": obj.E_ref, "P_ref_W": obj.P_ref,
           "failed_points": db.failed_points, "top10_spread_pct": res.info["top10_spread_pct"]}
    if spec.compute["mission"]:
        from . import mission
        d = mission.recovery_design(p, res.center_m, res.ctll_N, "optimal")
        mc = mission.monte_carlo(d, mission.scenario_from_params(p), int(spec.compute["mission_runs"]),
                                 int(spec.compute["mission_seed"]))
        out["mission_success_rate"] = mc.success_rate
    out["seconds"] = time.perf_counter() - t0
    return out


def _safe_case(spec: SweepSpec, case: dict[str, Any]) -> dict:
    """evaluate_case that records an error instead of raising (a failed case must not stop a sweep)."""
    try:
        return evaluate_case(spec, case)
    except Exception as exc:  # noqa: BLE001 - any failure of one case is data for the sweep
        return {"status": "error", "case": case, "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(limit=5)}


def _write_atomic(path: Path, obj: dict) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(obj, indent=1, default=float))
    os.replace(tmp, path)


def _case_path(out: Path, spec: SweepSpec, i: int, case: dict) -> Path:
    return out / "cases" / f"case-{i:05d}-{case_id(spec, case)}.json"


def _done(path: Path) -> bool:
    try:
        json.loads(path.read_text())
        return True
    except (FileNotFoundError, json.JSONDecodeError):
        return False


def run_serial(spec: SweepSpec) -> list[dict]:
    """Every case in this process, in order (reference for tests; no files)."""
    return [_safe_case(spec, c) for c in spec.cases]


def run_sweep(spec: SweepSpec, out: Path, client=None, scheduler: str | None = None, workers: int = 2,
              progress: Callable[[dict], None] | None = None, on_result: Callable[[int, dict], None] | None = None,
              retries: int = 3) -> dict:
    """Run the missing cases of ``spec`` on Dask, writing each result as it completes.

    ``client``: an existing ``distributed.Client``; else ``scheduler`` (or $DASK_SCHEDULER_ADDRESS)
    names a running scheduler; else a ``LocalCluster`` of ``workers`` single-threaded processes.
    Returns counts {total, skipped, computed, failed, seconds}.
    """
    from distributed import Client, LocalCluster, as_completed
    out = Path(out)
    (out / "cases").mkdir(parents=True, exist_ok=True)
    todo = [(i, c) for i, c in enumerate(spec.cases) if not _done(_case_path(out, spec, i, c))]
    stats = {"total": len(spec.cases), "skipped": len(spec.cases) - len(todo), "computed": 0, "failed": 0}
    t0 = time.perf_counter()
    if not todo:
        stats["seconds"] = 0.0
        return stats
    own_cluster = None
    own_client = client is None  # a client we open we also close (a leaked default client would
    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")  # capture later xarray writes)
    if client is None:
        if address:
            client = Client(address, set_as_default=False)
        else:
            own_cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=":0")
            client = Client(own_cluster, set_as_default=False)
    try:
        futures = {client.submit(_safe_case, spec, c, key=f"case-{i}-{case_id(spec, c)}", retries=retries,
                                 pure=False): (i, c) for i, c in todo}
        done_times = []
        for fut in as_completed(futures, loop=client.loop):
            i, c = futures[fut]
            try:
                res = fut.result()
            except Exception as exc:  # noqa: BLE001 - e.g. retries exhausted after worker deaths
                res = {"status": "error", "case": c, "error": f"{type(exc).__name__}: {exc}"}
            _write_atomic(_case_path(out, spec, i, c), res)
            stats["computed"] += 1
            stats["failed"] += res["status"] != "ok"
            done_times.append(time.perf_counter() - t0)
            if on_result is not None:
                on_result(i, res)
            if progress is not None:
                n = stats["computed"]
                rate = n / done_times[-1] if done_times[-1] > 0 else float("nan")
                progress({"done": n + stats["skipped"], "total": stats["total"], "failed": stats["failed"],
                          "eta_s": (len(todo) - n) / rate if rate > 0 else float("nan")})
    finally:
        if own_client:
            client.close()
        if own_cluster is not None:
            own_cluster.close()
    stats["seconds"] = time.perf_counter() - t0
    return stats


def collect(spec: SweepSpec, out: Path):
    """All case results of ``out`` as (list of dicts in case order, xarray Dataset over the axes)."""
    import xarray as xr
    out = Path(out)
    results = []
    for i, c in enumerate(spec.cases):
        p = _case_path(out, spec, i, c)
        results.append(json.loads(p.read_text()) if p.exists() else {"status": "missing", "case": c})
    shape = spec.shape
    names = ["ctll_N", "cx_m", "cy_m", "cz_m", "objective", "E_m", "P_W", "S_m"]
    if spec.compute["mission"]:
        names.append("mission_success_rate")
    units = {"ctll_N": "N", "cx_m": "m", "cy_m": "m", "cz_m": "m", "objective": "1", "E_m": "m", "P_W": "W",
             "S_m": "m", "mission_success_rate": "1"}
    dims = [k.replace(".", "_") for k in spec.axes]
    data = {}
    for n in names:
        arr = np.array([r.get(n, np.nan) if r["status"] == "ok" else np.nan for r in results], float)
        data[n] = (dims, arr.reshape(shape), {"units": units[n]})
    status = np.array([r["status"] for r in results]).reshape(shape)
    data["status"] = (dims, status.astype(str), {"long_name": "ok | error | missing"})
    errors = np.array([r.get("error", "") for r in results]).reshape(shape)
    data["error"] = (dims, errors.astype(str))
    coords = {d: (d, [json.dumps(x) if isinstance(x, (list, dict)) else x for x in v])  # vectors as labels
              for d, v in zip(dims, spec.axes.values())}
    ds = xr.Dataset(data, coords=coords, attrs={"sweep_file": spec.source, "fixed": json.dumps(spec.fixed),
                                               "compute": json.dumps(spec.compute, default=str)})
    return results, ds
