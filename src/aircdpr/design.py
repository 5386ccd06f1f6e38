"""Design optimisation (Section 5): where the robot waits for the UAV and how taut its cables are.

Design variables: the CTLL level and the interception-space centre C, constrained so that all 24
points of the interception space lie in the workspace. Objective (Eqs. 14-15):

    OBJ = l1 E/E* + l2 P/P* + l3 S*/S,   S = c_z

E, P: mean error and power over the interception space; E*, P*, S* those of the reference design
(centre (4.6, 0, 3.1), CTLL 1000 N). The paper prints l3 S/S*, but its own final fitness 0.432 is
what S*/S gives with its numbers (0.4 (0.021/0.124) + 0.2 (146.5/389) + 0.4 (3.1/4.3) = 0.432), and
a larger safety distance must lower the objective: we use S*/S.

Methods: ``exhaustive`` (every centre x every CTLL: the exact optimum of the discrete problem),
``ga`` (the paper's genetic algorithm, with pymoo) and ``nsga2`` (pymoo: the Pareto front of
(E, P, -S), then a TOPSIS choice with the same weights).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import __version__
from .params import Params
from .statics import robot_model
from .workspace import (evaluate_points, interception_centers, interception_metrics, interception_space,
                        workspace_grid)

__all__ = ["DesignDatabase", "design_database", "database_key", "Objective", "objective",
           "DesignResult", "optimize", "exhaustive", "genetic", "nsga2", "topsis", "pareto_mask",
           "sensitivity", "default_cache_dir", "CacheWarning", "atomic_write"]

MODEL_VERSION = "1"  # bump when the physics changes: invalidates every cached database


def default_cache_dir() -> Path:
    """``$AIRCDPR_CACHE_DIR``, else ``~/.cache/aircdpr``."""
    env = os.environ.get("AIRCDPR_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "aircdpr"


def database_key(params: Params, ctll_levels) -> str:
    """Hash of everything that changes E and P: cable, air, gravity, robot, rod fit, workspace,
    the power definition, the CTLL levels and the model version."""
    p = params.model_dump(mode="json")
    relevant = {k: p[k] for k in ("cable", "air", "gravity_mps2", "robot", "rod_fit", "workspace")}
    relevant["analysis"] = {k: p["analysis"][k] for k in ("tuning_speed_mps", "power_kinematics")}
    relevant["ctll_levels_N"] = [float(c) for c in ctll_levels]
    relevant["version"] = [__version__, MODEL_VERSION]
    return hashlib.sha256(json.dumps(relevant, sort_keys=True).encode()).hexdigest()[:20]


@dataclass(frozen=True)
class DesignDatabase:
    """E [m], P [W] and validity of every interception-space centre (M) at every CTLL level (K)."""

    centers_m: np.ndarray  # (M, 3)
    ctll_N: np.ndarray  # (K,)
    E_m: np.ndarray  # (K, M)
    P_W: np.ndarray  # (K, M)
    valid: np.ndarray  # (K, M)
    key: str
    from_cache: bool = False
    failed_points: int = 0

    def index_of(self, center, ctll) -> tuple[int, int]:
        """(ctll index, centre index) of a design in the database, or ValueError."""
        hit = np.nonzero(np.all(np.isclose(self.centers_m, np.asarray(center, float), atol=1e-9), 1))[0]
        k = np.nonzero(np.isclose(self.ctll_N, float(ctll)))[0]
        if hit.size == 0:
            raise ValueError(f"center: {tuple(center)} is not an interception-space centre of the database")
        if k.size == 0:
            raise ValueError(f"ctll: {ctll} N is not a level of the database ({self.ctll_N.tolist()})")
        return int(k[0]), int(hit[0])


class CacheWarning(UserWarning):
    """A cache file (design database, sweep case) was unreadable or failed verification and is
    recomputed; or the result could not be cached."""


def atomic_write(path: Path, write) -> None:
    """Write a file atomically: ``write(f)`` into a temporary file beside ``path``, fsync, rename.

    The temporary name is unique per process and call, so concurrent writers of the same path do
    not collide (the last rename wins, with a complete file either way). The file is created with
    the umask's permissions, like any other file (mkstemp's 0600 would hide a shared cache from the
    other users of its group)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{os.urandom(4).hex()}.tmp")
    try:
        with open(tmp, "xb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    with contextlib.suppress(OSError):  # the rename itself survives a crash once the folder is synced
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


_DB_FIELDS = ("centers", "ctll", "E", "P", "valid", "failed_points")


def _arrays_checksum(key: str, arrays: dict) -> str:
    """SHA-256 of the key and every array's dtype, shape and bytes, in a fixed order."""
    h = hashlib.sha256(key.encode())
    for name in _DB_FIELDS:
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _load_database(path: Path, key: str, levels: np.ndarray) -> DesignDatabase | None:
    """The cached database at ``path``, or None (with a CacheWarning) when it is unreadable, of
    another key, of the wrong shapes or fails its checksum; a bad file is removed."""
    if not os.path.lexists(path):
        return None
    try:
        if not path.is_file():
            raise ValueError("not a regular file")
        with np.load(path, allow_pickle=False) as z:
            missing = [n for n in (*_DB_FIELDS, "key", "checksum") if n not in z.files]
            if missing:
                raise ValueError(f"missing field(s) {', '.join(missing)}")
            arrays = {n: z[n] for n in _DB_FIELDS}
            stored_key, checksum = str(z["key"]), str(z["checksum"])
        if stored_key != key:
            raise ValueError("the key inside does not match its name")
        c, lv = arrays["centers"], arrays["ctll"]
        K = levels.size
        M = c.shape[0] if c.ndim == 2 else -1
        if (c.shape != (M, 3) or lv.shape != (K,) or arrays["E"].shape != (K, M) or arrays["P"].shape != (K, M)
                or arrays["valid"].shape != (K, M) or arrays["valid"].dtype != bool or arrays["failed_points"].shape != ()):
            raise ValueError("arrays of the wrong shapes")
        if not np.array_equal(lv, levels):
            raise ValueError("CTLL levels differ from the key's")
        if _arrays_checksum(key, arrays) != checksum:
            raise ValueError("checksum mismatch (the file was altered)")
    except Exception as exc:  # noqa: BLE001 - any unreadable cache file is recomputed, never trusted
        warnings.warn(f"design database cache {path}: discarded ({type(exc).__name__}: {exc}); recomputing",
                      CacheWarning, stacklevel=3)
        with contextlib.suppress(OSError):
            if path.is_dir() and not path.is_symlink():
                path.rmdir()  # only an empty folder; anything else is the user's to remove
            else:
                path.unlink()
        return None
    return DesignDatabase(arrays["centers"], arrays["ctll"], arrays["E"], arrays["P"], arrays["valid"], key, True,
                          int(arrays["failed_points"]))


def design_database(params: Params, ctll_levels=None, cache_dir: Path | str | None = None,
                    use_cache: bool = True, progress=None, maps=None) -> DesignDatabase:
    """Build (or load from the cache) the design database from the workspace maps.

    One map per CTLL level (all 1368 grid points at once); E and P of a centre are the means over
    its 24 points. Cached as ``<cache_dir>/designdb-<key>.npz`` with a checksum of its arrays,
    written atomically; a cache file that cannot be read or verified is discarded (CacheWarning)
    and recomputed.
    """
    params.require("robot", "rod_fit", "workspace", "analysis")
    levels = np.asarray(params.analysis.ctll_levels_N if ctll_levels is None else ctll_levels, float)
    if levels.size == 0 or np.any(~np.isfinite(levels)) or np.any(levels < 0):
        raise ValueError("ctll_levels: need finite levels >= 0")
    levels = np.unique(levels)
    key = database_key(params, levels)
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    path = cache / f"designdb-{key}.npz"
    if use_cache:
        db = _load_database(path, key, levels)
        if db is not None:
            if progress is not None:
                progress(levels.size)
            return db
    grid = workspace_grid(params)
    centers = interception_centers(params, grid)
    E = np.empty((levels.size, centers.shape[0]))
    P = np.empty_like(E)
    V = np.empty(E.shape, bool)
    failed = 0
    by_level = {} if maps is None else {float(r.ctll_N): r for r in maps}
    robot = robot_model(params)
    for k, c in enumerate(levels):
        res = by_level.get(float(c))
        if res is None or res.P_m.shape != grid.shape or not np.allclose(res.P_m, grid):
            res = evaluate_points(grid, float(c), params, robot=robot)
        failed += int((~res.valid).sum())
        E[k], P[k], V[k] = interception_metrics(res, centers, params)
        if progress is not None:
            progress(1)
    db = DesignDatabase(centers, levels, E, P, V, key, False, failed)
    if use_cache:
        arrays = {"centers": centers, "ctll": levels, "E": E, "P": P, "valid": V,
                  "failed_points": np.asarray(failed, np.int64)}
        try:
            cache.mkdir(parents=True, exist_ok=True)
            atomic_write(path, lambda f: np.savez(f, key=key, checksum=_arrays_checksum(key, arrays), **arrays))
        except OSError as exc:  # an unwritable cache costs time, never the result
            warnings.warn(f"design database not cached in {cache}: {exc}", CacheWarning, stacklevel=2)
    return db


@dataclass(frozen=True)
class Objective:
    """OBJ = l1 E/E* + l2 P/P* + l3 S*/S (Eqs. 14-15, safety term S*/S: see module docstring)."""

    weights: tuple[float, float, float]
    E_ref: float
    P_ref: float
    S_ref: float
    reference_center: tuple[float, float, float]
    reference_ctll: float

    def __call__(self, E, P, S):
        l1, l2, l3 = self.weights
        return l1 * np.asarray(E) / self.E_ref + l2 * np.asarray(P) / self.P_ref + l3 * self.S_ref / np.asarray(S)


def check_weights(weights) -> tuple[float, float, float]:
    """The objective's weights as floats, or ValueError: three weights >= 0 with a positive sum."""
    w = tuple(float(x) for x in weights)
    if len(w) != 3 or min(w) < 0 or sum(w) <= 0:
        raise ValueError(f"design.weights: need three weights >= 0 with a positive sum, got {list(w)}")
    return w  # type: ignore[return-value]


def objective(params: Params, weights=None, reference_center=None, reference_ctll=None) -> Objective:
    """The objective with E*, P* computed at the reference design with the same model."""
    params.require("design")
    d = params.design
    w = check_weights(d.weights if weights is None else weights)
    c = tuple(float(x) for x in (d.reference_center_m if reference_center is None else reference_center))
    ctll = float(d.reference_ctll_N if reference_ctll is None else reference_ctll)
    r = evaluate_points(interception_space(c, params), ctll, params)
    if not r.valid.all():
        raise ValueError(f"design.reference_center_m: the reference design fails: {set(r.reason[~r.valid])}")
    return Objective(w, float(r.error_m.mean()), float(r.power_W.mean()), c[2], c, ctll)


@dataclass
class DesignResult:
    """An optimisation result: the chosen design and what led to it."""

    method: str
    seed: int | None
    ctll_N: float
    center_m: np.ndarray
    objective: float
    E_m: float
    P_W: float
    S_m: float
    history: list[dict] = field(default_factory=list)
    ranking: list[dict] = field(default_factory=list)
    pareto: list[dict] = field(default_factory=list)
    info: dict = field(default_factory=dict)


def _table(db: DesignDatabase, obj: Objective) -> np.ndarray:
    """OBJ (K, M) with +inf for designs whose interception space has a failed point."""
    S = db.centers_m[None, :, 2]
    with np.errstate(invalid="ignore"):
        out = obj(db.E_m, db.P_W, S)
    return np.where(db.valid, out, np.inf)


def _result(method, seed, db, obj, k, m, table, **extra) -> DesignResult:
    return DesignResult(method, seed, float(db.ctll_N[k]), db.centers_m[m].copy(), float(table[k, m]),
                        float(db.E_m[k, m]), float(db.P_W[k, m]), float(db.centers_m[m, 2]), **extra)


def exhaustive(db: DesignDatabase, obj: Objective, top_k: int = 20) -> DesignResult:
    """Every centre x every CTLL level: the exact optimum and the top-k ranking."""
    table = _table(db, obj)
    order = np.argsort(table, axis=None, kind="stable")[:top_k]
    ranking = []
    for rank, flat in enumerate(order, 1):
        k, m = np.unravel_index(flat, table.shape)
        if not np.isfinite(table[k, m]):
            break
        c = db.centers_m[m]
        ranking.append({"rank": rank, "ctll_N": float(db.ctll_N[k]), "cx_m": c[0], "cy_m": c[1], "cz_m": c[2],
                        "objective": float(table[k, m]), "E_m": float(db.E_m[k, m]), "P_W": float(db.P_W[k, m]),
                        "S_m": float(c[2])})
    k, m = np.unravel_index(order[0], table.shape)
    top = np.array([r["objective"] for r in ranking[:10]])
    info = {"evaluated": int(np.isfinite(table).sum()), "top10_spread": float(top.max() - top.min()),
            "top10_spread_pct": float(100 * (top.max() - top.min()) / top.min())}
    return _result("exhaustive", None, db, obj, k, m, table, ranking=ranking, info=info)


class _Lattice:
    """The discrete design space as integer coordinates (ix, iy, iz, ictll), for the evolutionary
    methods: neighbouring integers are neighbouring designs, so crossover and mutation mean
    something (an index into the list of centres would not)."""

    def __init__(self, db: DesignDatabase, step: float):
        c = db.centers_m
        self.origin = c.min(0)
        self.step = step
        idx = np.round((c - self.origin) / step).astype(int)
        self.shape = tuple(idx.max(0) + 1) + (db.ctll_N.size,)
        self.lookup = np.full(self.shape[:3], -1)
        self.lookup[idx[:, 0], idx[:, 1], idx[:, 2]] = np.arange(c.shape[0])

    def decode(self, X: np.ndarray):
        X = np.clip(np.round(X).astype(int), 0, np.array(self.shape) - 1)
        m = self.lookup[X[:, 0], X[:, 1], X[:, 2]]
        return X[:, 3], m


def _pymoo_problem(lat: _Lattice, evaluate, n_obj: int):
    from pymoo.core.problem import Problem

    class DesignProblem(Problem):
        def __init__(self):
            super().__init__(n_var=4, n_obj=n_obj, n_ieq_constr=1, xl=np.zeros(4),
                             xu=np.array(lat.shape, float) - 1, vtype=int)

        def _evaluate(self, X, out, *args, **kwargs):
            k, m = lat.decode(X)
            ok = m >= 0
            F = np.full((X.shape[0], n_obj), 1e9)
            F[ok] = evaluate(k[ok], m[ok])
            bad = ~np.isfinite(F).all(1)
            F[bad] = 1e9
            out["F"] = F
            out["G"] = np.where(ok & ~bad, -1.0, 1.0)[:, None]  # infeasible: no valid interception space

    return DesignProblem()


def _elite_survival(n_elites: int):
    """Next generation = the n_elites best parents + the offspring (MATLAB's EliteCount), instead of
    pymoo's default best-of-parents-and-offspring, which is a far stronger elitism."""
    from pymoo.core.survival import Survival

    class EliteSurvival(Survival):
        def __init__(self):
            super().__init__(filter_infeasible=False)

        def _do(self, problem, pop, n_survive=None, algorithm=None, **kwargs):
            F, cv = pop.get("F", "cv")
            order = np.lexsort([F[:, 0], np.ravel(cv)])
            parents = None if algorithm is None else algorithm.pop
            if parents is None or len(pop) <= len(parents):
                return pop[order[:n_survive]]
            n_par = len(parents)
            par_order = [i for i in order if i < n_par]
            off_order = [i for i in order if i >= n_par]
            keep = par_order[:n_elites] + off_order[: n_survive - n_elites]
            keep += [i for i in par_order[n_elites:]][: n_survive - len(keep)]  # too few unique offspring
            return pop[np.array(keep)]

    return EliteSurvival()


def genetic(db: DesignDatabase, obj: Objective, seed: int = 0, pop_size: int = 50, elites: int = 5,
            crossover_fraction: float = 0.8, generations: int = 30, step: float | None = None) -> DesignResult:
    """The paper's genetic algorithm on the discrete design space (pymoo GA).

    Settings as the paper: population 50, random initial population, 5 elites, crossover
    fraction 0.8. Where pymoo differs from MATLAB's ``ga``: the 45 children of a generation are
    all made by crossover with probability 0.8 (else copies of the parents) and then mutated
    (polynomial mutation, rounded to integers), rather than 36 crossover-only plus 9 mutation-only
    children; tournament selection of size 2 instead of stochastic uniform; duplicates eliminated.
    """
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.operators.repair.rounding import RoundingRepair
    from pymoo.operators.sampling.rnd import IntegerRandomSampling
    from pymoo.optimize import minimize

    table = _table(db, obj)
    lat = _Lattice(db, step or _step(db))
    problem = _pymoo_problem(lat, lambda k, m: table[k, m][:, None], 1)
    algo = GA(pop_size=pop_size, n_offsprings=pop_size - elites, sampling=IntegerRandomSampling(),
              crossover=SBX(prob=crossover_fraction, eta=3.0, vtype=float, repair=RoundingRepair()),
              mutation=PM(eta=3.0, vtype=float, repair=RoundingRepair()),
              survival=_elite_survival(elites), eliminate_duplicates=True)
    history: list[dict] = []

    def record(algorithm):
        F, cv = algorithm.pop.get("F", "cv")
        best = np.lexsort([F[:, 0], np.ravel(cv)])[0]
        k, m = lat.decode(algorithm.pop.get("X")[best:best + 1])
        c = db.centers_m[m[0]] if m[0] >= 0 else np.full(3, np.nan)
        feas = np.ravel(cv) <= 0
        history.append({"generation": int(algorithm.n_gen), "best_objective": float(F[best, 0]),
                        "mean_objective": float(F[feas, 0].mean()) if feas.any() else float("nan"),
                        "ctll_N": float(db.ctll_N[k[0]]), "cx_m": float(c[0]), "cy_m": float(c[1]),
                        "cz_m": float(c[2]), "evaluations": int(algorithm.evaluator.n_eval)})

    res = minimize(problem, algo, ("n_gen", generations), seed=int(seed), callback=record, verbose=False)
    k, m = lat.decode(np.atleast_2d(res.X))
    best = _result("ga", int(seed), db, obj, int(k[0]), int(m[0]), table, history=history)
    opt = np.unravel_index(np.argmin(table), table.shape)
    hit = [h["generation"] for h in history if np.isclose(h["best_objective"], table[opt])]
    best.info = {"settings": {"pop_size": pop_size, "elites": elites, "crossover_fraction": crossover_fraction,
                              "generations": generations},
                 "evaluations": int(res.algorithm.evaluator.n_eval),
                 "reached_exhaustive_optimum_at_generation": hit[0] if hit else None}
    return best


def _step(db: DesignDatabase) -> float:
    d = np.diff(np.unique(np.round(db.centers_m[:, 0], 9)))
    return float(d.min())


def pareto_mask(F: np.ndarray) -> np.ndarray:
    """True for rows of F (n, k) (all minimised) that no other row dominates."""
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
    front = NonDominatedSorting().do(F, only_non_dominated_front=True)
    mask = np.zeros(F.shape[0], bool)
    mask[front] = True
    return mask


def topsis(F: np.ndarray, weights, benefit) -> tuple[int, np.ndarray]:
    """TOPSIS (Hwang and Yoon): index of the alternative closest to the ideal, and all closeness
    coefficients. F (n, k) criteria values, weights (k,), benefit (k,) True where larger is better.

    Vector normalisation r_ij = f_ij / ||f_j||, weighted v = w r; ideal = best per criterion,
    anti-ideal = worst; closeness = d- / (d+ + d-). Ours because pymoo has no TOPSIS.
    """
    F = np.asarray(F, float)
    w = np.asarray(weights, float)
    benefit = np.asarray(benefit, bool)
    if F.ndim != 2 or F.shape[1] != w.size or benefit.size != w.size:
        raise ValueError("topsis: F must be (n, k) with k weights and k benefit flags")
    norm = np.linalg.norm(F, axis=0)
    V = w * F / np.where(norm > 0, norm, 1.0)
    ideal = np.where(benefit, V.max(0), V.min(0))
    anti = np.where(benefit, V.min(0), V.max(0))
    d_plus = np.linalg.norm(V - ideal, axis=1)
    d_minus = np.linalg.norm(V - anti, axis=1)
    closeness = d_minus / np.where(d_plus + d_minus > 0, d_plus + d_minus, 1.0)
    return int(np.argmax(closeness)), closeness


def nsga2(db: DesignDatabase, obj: Objective, seed: int = 0, pop_size: int = 250,
          generations: int = 100) -> DesignResult:
    """Pareto front of (E, P, -S) by NSGA-II (pymoo), and the TOPSIS choice on it with the
    objective's weights. The exact front of the whole discrete space is in ``info``."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.operators.repair.rounding import RoundingRepair
    from pymoo.operators.sampling.rnd import IntegerRandomSampling
    from pymoo.optimize import minimize

    table = _table(db, obj)
    lat = _Lattice(db, _step(db))
    S = db.centers_m[:, 2]

    def evaluate(k, m):
        return np.stack([db.E_m[k, m], db.P_W[k, m], -S[m]], -1)

    problem = _pymoo_problem(lat, evaluate, 3)
    algo = NSGA2(pop_size=pop_size, sampling=IntegerRandomSampling(),
                 crossover=SBX(prob=0.9, eta=3.0, vtype=float, repair=RoundingRepair()),
                 mutation=PM(eta=3.0, vtype=float, repair=RoundingRepair()), eliminate_duplicates=True)
    res = minimize(problem, algo, ("n_gen", generations), seed=int(seed), verbose=False)
    X = np.atleast_2d(res.X)
    k, m = lat.decode(X)
    keep = (m >= 0)
    k, m = k[keep], m[keep]
    uniq = np.unique(np.stack([k, m], 1), axis=0)
    k, m = uniq[:, 0], uniq[:, 1]
    F = evaluate(k, m)
    crit = np.stack([F[:, 0], F[:, 1], -F[:, 2]], 1)
    choice, closeness = topsis(crit, obj.weights, [False, False, True])
    pareto = [{"ctll_N": float(db.ctll_N[a]), "cx_m": db.centers_m[b, 0], "cy_m": db.centers_m[b, 1],
               "cz_m": db.centers_m[b, 2], "E_m": float(db.E_m[a, b]), "P_W": float(db.P_W[a, b]),
               "S_m": float(S[b]), "objective": float(table[a, b]), "topsis_closeness": float(cl)}
              for a, b, cl in zip(k, m, closeness)]
    # the exact front over every valid design, for comparison
    valid = np.nonzero(db.valid)
    allF = np.stack([db.E_m[valid], db.P_W[valid], -S[valid[1]]], 1)
    exact_front = pareto_mask(allF)
    out = _result("nsga2", int(seed), db, obj, int(k[choice]), int(m[choice]), table, pareto=pareto)
    out.info = {"front_size": len(pareto), "exact_front_size": int(exact_front.sum()),
                "evaluations": int(res.algorithm.evaluator.n_eval), "generations": generations,
                "pop_size": pop_size, "topsis_weights": list(obj.weights)}
    return out


def optimize(params: Params, method: str = "exhaustive", seed: int = 0, ctll_levels=None,
             cache_dir=None, use_cache: bool = True, progress=None, **kwargs):
    """One entry point: build or load the database, the objective, then run ``method``.

    Returns (DesignResult, DesignDatabase, Objective).
    """
    methods = {"exhaustive": exhaustive, "ga": genetic, "nsga2": nsga2}
    if method not in methods:
        raise ValueError(f"method: unknown '{method}' (exhaustive|ga|nsga2)")
    db = design_database(params, ctll_levels, cache_dir=cache_dir, use_cache=use_cache, progress=progress)
    obj = objective(params)
    fn = methods[method]
    res = fn(db, obj, **kwargs) if method == "exhaustive" else fn(db, obj, seed=seed, **kwargs)
    return res, db, obj


def sensitivity(params: Params, ctll_levels=None, cache_dir=None, use_cache: bool = True,
                rel: float = 0.10, progress=None, database: DesignDatabase | None = None) -> list[dict]:
    """How the exhaustive optimum moves when |PB| or each weight changes by +-rel.

    The baseline and the six weight cases share one design database (the weights do not change
    E or P) and one reference design E*, P*; only the two |PB| cases need databases of their own.
    ``database``: the base database if the caller has it already (it must be for ``params`` and
    ``ctll_levels``). ``progress(1)`` after each of the 9 cases.
    """
    import dataclasses
    levels = np.unique(np.asarray(params.analysis.ctll_levels_N if ctll_levels is None else ctll_levels, float))
    if database is not None and (database.key != database_key(params, levels)):
        raise ValueError("database: not the design database of these parameters and CTLL levels")
    base_db = database if database is not None else \
        design_database(params, levels, cache_dir=cache_dir, use_cache=use_cache)
    base_obj = objective(params)
    base_w = np.asarray(base_obj.weights, float)
    rows = []

    def row(label, p, db, obj):
        r = exhaustive(db, obj, top_k=10)
        rows.append({"case": label, "pb_m": p.robot.pb_m, "weights": list(obj.weights),
                     "ctll_N": r.ctll_N, "center_m": r.center_m.tolist(), "objective": r.objective,
                     "E_m": r.E_m, "P_W": r.P_W, "top10_spread_pct": r.info["top10_spread_pct"]})
        if progress is not None:
            progress(1)

    row("baseline", params, base_db, base_obj)
    for sgn in (-1, 1):
        p = params.replace(**{"robot.pb_m": params.robot.pb_m * (1 + sgn * rel)})
        row(f"pb_m {'+' if sgn > 0 else '-'}{rel:.0%}", p,
            design_database(p, levels, cache_dir=cache_dir, use_cache=use_cache), objective(p))
    for i, name in enumerate(("lambda1", "lambda2", "lambda3")):
        for sgn in (-1, 1):
            w = base_w.copy()
            w[i] *= 1 + sgn * rel
            row(f"{name} {'+' if sgn > 0 else '-'}{rel:.0%}", params, base_db,
                dataclasses.replace(base_obj, weights=tuple(float(x) for x in w)))
    return rows
