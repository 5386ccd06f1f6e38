"""Figures and files for people: paper-style plots (PNG) and the steps that write them.

This is the top layer: it calls the analysis modules and owns all plotting and file output.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import cable_study  # noqa: E402
from .cable import cable_profile  # noqa: E402
from .design import atomic_write  # noqa: E402
from .params import Params  # noqa: E402

__all__ = ["reproduce_cable", "figure_cable_configurations", "figure_model_comparison", "write_json",
           "staged_output", "clean_staging"]

plt.rcParams.update({"font.family": "serif", "font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
                     "savefig.dpi": 150, "figure.dpi": 100})


_STAGE = ".staging-"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def _finish_swap(out: Path, stage: Path) -> None:
    """Move every entry named in ``stage``'s manifest into ``out``, the old entry of that name first
    into a backup folder; on a failure put everything back as it was. Idempotent, so a swap cut
    short by a crash is completed by the next run (its staged set was complete: the manifest is
    written only after the step succeeded)."""
    names = json.loads((stage / ".manifest").read_text())
    backup = stage / ".replaced"
    backup.mkdir(exist_ok=True)
    moved: list[str] = []
    try:
        for name in names:
            new, target = stage / name, out / name
            if not os.path.lexists(new):
                continue  # moved in before a crash
            if os.path.lexists(target):
                os.replace(target, backup / name)
            os.replace(new, target)
            moved.append(name)
    except OSError:
        for name in names:  # all or nothing: the old set comes back
            with contextlib.suppress(OSError):
                if name in moved:
                    os.replace(out / name, stage / name)
                if os.path.lexists(backup / name) and not os.path.lexists(out / name):
                    os.replace(backup / name, out / name)
        raise
    shutil.rmtree(stage, ignore_errors=True)


def _host_tag() -> str:
    return hashlib.sha256(os.uname().nodename.encode()).hexdigest()[:8]


def clean_staging(out: Path) -> None:
    """Remove staging folders under ``out`` left by processes that died (host and pid are in the
    folder's name: ``.staging-<host hash>-<pid>-<random>``); complete a swap a crash cut short."""
    for stage in Path(out).glob(f"{_STAGE}*"):
        m = re.fullmatch(rf"{re.escape(_STAGE)}([0-9a-f]{{8}})-(\d+)-.+", stage.name)
        if not m or m.group(1) != _host_tag() or _pid_alive(int(m.group(2))):
            continue  # another machine's, or a live run's: not ours to judge
        if (stage / ".manifest").exists():
            with contextlib.suppress(OSError, ValueError):
                _finish_swap(Path(out), stage)
        shutil.rmtree(stage, ignore_errors=True)


@contextlib.contextmanager
def staged_output(out: Path):
    """Write a step's files into a hidden staging folder under ``out``; only when the whole step
    succeeded, replace the entries of those names in ``out`` together (rename each old one aside,
    then the new one in; on a failed rename the old set is put back). A failure never leaves a
    partial or mixed set, nor an ``out`` folder it created; stale staging folders of dead
    processes are cleaned first."""
    out = Path(out)
    created = []
    for d in [out, *out.parents]:
        if d.exists():
            break
        created.append(d)
    out.mkdir(parents=True, exist_ok=True)
    clean_staging(out)
    stage = Path(tempfile.mkdtemp(prefix=f"{_STAGE}{_host_tag()}-{os.getpid()}-", dir=out))
    try:
        yield stage
        names = sorted(f.name for f in stage.iterdir() if f.name not in (".manifest", ".replaced"))
        write_json(stage / ".manifest", names)
        _finish_swap(out, stage)
    except BaseException:
        if not any((stage / ".replaced").glob("*")):  # else old files are in it: the next run restores them
            shutil.rmtree(stage, ignore_errors=True)
        for d in created:  # folders this step made and left empty
            with contextlib.suppress(OSError):
                d.rmdir()
        raise


def write_json(path: Path, obj) -> None:
    """Write JSON atomically (a temporary file, fsynced, renamed into place)."""
    text = json.dumps(obj, indent=2, default=_jsonable).encode()
    atomic_write(Path(path), lambda f: f.write(text))


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x)}")


def _write_csv(df, path: Path, float_format: str = "%.6g") -> None:
    tmp = Path(str(path) + ".tmp")
    df.to_csv(tmp, index=False, float_format=float_format)
    tmp.replace(path)


def _curves(study, rows, model="closed", n=101):
    """Full profiles (K, n, 3) for rows of (label, tension N, speed m/s)."""
    out = []
    for label, tension, speed in rows:
        if speed is None:  # the straight elastic cable C0: no weight, no airflow
            env = study.straight_env
        else:
            env = study.env.with_wind(speed * study.wind_direction)
        out.append((label, cable_profile(tension * study.direction, study.L0, n, env, model=model).xyz_m))
    return out


def figure_cable_configurations(study, rows, path: Path, title: str) -> None:
    """3-D cable configurations, as the paper's Figures 10 and 11, with the observation points."""
    fig = plt.figure(figsize=(6.4, 5.2))
    ax = fig.add_subplot(projection="3d")
    colors = plt.cm.viridis(np.linspace(0, 0.95, len(rows)))
    for (label, xyz), c in zip(_curves(study, rows), colors):
        ax.plot(xyz[:, 0], xyz[:, 1], xyz[:, 2], color=c, lw=1.4, label=label)
        obs = xyz[np.linspace(0, xyz.shape[0] - 1, 7).astype(int)[1:]]
        ax.scatter(obs[:, 0], obs[:, 1], obs[:, 2], color=c, s=8)
    ax.scatter([0], [0], [0], color="k", s=20, marker="s")
    ax.text(0, 0, 0, "  A", fontsize=8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def figure_model_comparison(df, path: Path) -> None:
    """Heat map of the closed-form vs exact difference over airspeed and end tension."""
    t = np.unique(df["tension_N"])
    v = np.unique(df["v_mps"])
    rel = df.pivot(index="tension_N", columns="v_mps", values="relative_difference_pct").to_numpy()
    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    im = ax.pcolormesh(np.arange(v.size + 1), np.arange(t.size + 1), np.maximum(rel, 1e-4),
                       norm=matplotlib.colors.LogNorm(vmin=1e-3, vmax=max(10.0, np.nanmax(rel))),
                       cmap="magma_r")
    for i in range(t.size):
        for j in range(v.size):
            ax.text(j + 0.5, i + 0.5, f"{rel[i, j]:.2g}", ha="center", va="center", fontsize=6,
                    color="w" if rel[i, j] > 1 else "k")
    ax.set_xticks(np.arange(v.size) + 0.5, [f"{x:g}" for x in v])
    ax.set_yticks(np.arange(t.size) + 0.5, [f"{x:g}" for x in t])
    ax.set_xlabel("airspeed v (m/s)")
    ax.set_ylabel("end tension |t_B| (N)")
    ax.set_title("Eq. (7) small-bending error: max |closed - exact| / max deflection (%)")
    ax.grid(False)
    fig.colorbar(im, ax=ax, label="%")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def reproduce_cable(params: Params, out: Path) -> dict[str, Path]:
    """Tables 1 and 2 from both cable models, Figures 10 and 11, and the model comparison."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    for name, fn in (("table1", cable_study.table1), ("table2", cable_study.table2)):
        for model, suffix in (("closed", ""), ("exact", "_exact")):
            path = out / f"{name}{suffix}.csv"
            _write_csv(fn(params, model=model), path)
            files[f"{name}{suffix}"] = path
    cmp = cable_study.model_comparison(params)
    _write_csv(cmp, out / "model_comparison.csv")
    files["model_comparison"] = out / "model_comparison.csv"
    study = cable_study.cable_study(params)
    ct = params.cable_test
    rows10 = [("C0", study.end_force_N, None)] + [
        (f"C{j + 1} (v={v:g} m/s)", study.end_force_N, v) for j, v in enumerate(ct.table1_speeds_mps)]
    figure_cable_configurations(study, rows10, out / "figure10.png",
                                "Figure 10: cable configurations for airflow velocities v")
    rows11 = [("C0", study.end_force_N, None)] + [
        (f"C5{k} ({t:g} kN)", t * 1000.0, ct.table2_speed_mps) for k, t in enumerate(ct.table2_tensions_kN)]
    figure_cable_configurations(study, rows11, out / "figure11.png",
                                f"Figure 11: configurations under tension, v={ct.table2_speed_mps:g} m/s")
    figure_model_comparison(cmp, out / "figure_model_comparison.png")
    files.update(figure10=out / "figure10.png", figure11=out / "figure11.png",
                 figure_model_comparison=out / "figure_model_comparison.png")
    return files


# ---------------------------------------------------------------- maps (Section 4.2)

def map_frame(results, params: Params):
    """One row per grid point and CTLL: the columns of ``map.csv``."""
    import pandas as pd
    rows = []
    for r in results:
        d = {"x_m": r.P_m[:, 0], "y_m": r.P_m[:, 1], "z_m": r.P_m[:, 2],
             "ctll_N": np.full(r.P_m.shape[0], r.ctll_N), "error_m": r.error_m, "power_W": r.power_W}
        for i in range(4):
            d[f"tA{i + 1}_N"] = np.where(r.valid, r.forward.t_A_N[:, i], np.nan)
        d["converged"] = r.valid
        d["reason"] = r.reason
        rows.append(pd.DataFrame(d))
    return pd.concat(rows, ignore_index=True)


def map_dataset(results, params: Params):
    """The maps as an xarray Dataset (dims ctll, point), units in the attributes."""
    import xarray as xr
    P = results[0].P_m
    ds = xr.Dataset(
        {
            "error": (("ctll", "point"), np.stack([r.error_m for r in results]), {"units": "m", "long_name": "end-effector position error |P' - P|"}),
            "power": (("ctll", "point"), np.stack([r.power_W for r in results]), {"units": "W", "long_name": "cable-drive power, Eq. (13)"}),
            "t_A": (("ctll", "point", "cable"), np.stack([np.where(r.valid[:, None], r.forward.t_A_N, np.nan) for r in results]), {"units": "N", "long_name": "drive-end cable tension"}),
            "tau": (("ctll", "point", "cable"), np.stack([r.inverse.tau_N for r in results]), {"units": "N", "long_name": "inverse-step (straight-cable) tension"}),
            "converged": (("ctll", "point"), np.stack([r.valid for r in results]).astype(np.int8), {"long_name": "1 if inverse feasible and forward converged"}),
            "iterations": (("ctll", "point"), np.stack([r.forward.iterations for r in results]), {"long_name": "forward Newton iterations"}),
            "reason": (("ctll", "point"), np.stack([r.reason.astype(str) for r in results]), {"long_name": "why a point failed ('' if it did not)"}),
        },
        coords={"ctll": ("ctll", [r.ctll_N for r in results], {"units": "N", "long_name": "cable tension lower limit"}),
                "x": ("point", P[:, 0], {"units": "m"}), "y": ("point", P[:, 1], {"units": "m"}),
                "z": ("point", P[:, 2], {"units": "m"}), "cable": ("cable", [1, 2, 3, 4])},
        attrs={"title": "aircdpr error and power maps", "preset": params.name,
               "frame": "aircraft body axes, x forward, z down", "power_kinematics": params.analysis.power_kinematics,
               "pb_m": params.robot.pb_m},
    )
    return ds


def _save_netcdf(ds, path: Path) -> None:
    tmp = Path(str(path) + ".tmp")
    ds.to_netcdf(tmp, engine="h5netcdf")
    tmp.replace(path)


def _pick_levels(results, wanted=(0.0, 500.0, 1000.0, 1500.0)):
    by = {r.ctll_N: r for r in results}
    chosen = [by[c] for c in wanted if c in by]
    if len(chosen) < min(4, len(results)):
        chosen = results[:4]
    return chosen


def figure_map(results, field: str, path: Path, label: str, title: str, n_sections: int = 4) -> None:
    """Figures 12 / 15: a field on uniformly spaced z-sections, one 3-D panel per CTLL."""
    chosen = _pick_levels(results)
    P = chosen[0].P_m
    zs = np.unique(P[:, 2])
    sections = zs[np.linspace(0, zs.size - 1, min(n_sections, zs.size)).round().astype(int)]
    on = np.isin(P[:, 2], sections)
    vals = np.stack([getattr(r, field) for r in chosen])[:, on]
    vmin, vmax = np.nanmin(vals), np.nanmax(vals)
    ncol = 2 if len(chosen) > 1 else 1
    nrow = int(np.ceil(len(chosen) / ncol))
    fig = plt.figure(figsize=(4.2 * ncol, 3.6 * nrow))
    for k, r in enumerate(chosen):
        ax = fig.add_subplot(nrow, ncol, k + 1, projection="3d")
        sc = ax.scatter(P[on, 0], P[on, 1], P[on, 2], c=getattr(r, field)[on], cmap="jet", vmin=vmin,
                        vmax=vmax, s=6, depthshade=False)
        ax.invert_zaxis()
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.set_title(f"({'abcdefgh'[k]}) CTLL = {r.ctll_N:g} N")
    fig.subplots_adjust(right=0.86, wspace=0.05, hspace=0.15)
    cax = fig.add_axes([0.9, 0.15, 0.02, 0.7])
    fig.colorbar(sc, cax=cax, label=label)
    fig.suptitle(title)
    fig.savefig(path)
    plt.close(fig)


def reference_sweep(params: Params, levels=None):
    """Error and cable tensions vs CTLL at the reference points C1, C2, C3 (Figure 13)."""
    from .workspace import evaluate_points, reference_points
    levels = np.asarray(params.analysis.ctll_levels_N if levels is None else levels, float)
    refs = reference_points(params)
    P = np.stack(list(refs.values()))
    out = {}
    res = [evaluate_points(P, c, params) for c in levels]
    for j, name in enumerate(refs):
        out[name] = {
            "point_m": P[j], "ctll_N": levels,
            "error_m": np.array([r.error_m[j] for r in res]),
            "t_A_N": np.array([r.forward.t_A_N[j] for r in res]),
            "converged": np.array([r.valid[j] for r in res]),
        }
        e = out[name]["error_m"]
        drop = e[0] - e[-1]
        out[name]["plateau_ctll_N"] = float(levels[np.argmax(e - e[-1] <= 0.05 * drop)]) if drop > 0 else float(levels[0])
    return out


def figure13(sweep: dict, path: Path) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    for ax, (name, d) in zip(axes, sweep.items()):
        ax.plot(d["ctll_N"], d["error_m"], "k-o", ms=3, label="error")
        ax.axvline(d["plateau_ctll_N"], color="0.6", ls=":", lw=1)
        ax.set_xlabel("CTLL (N)")
        ax.set_ylabel("error (m)")
        ax2 = ax.twinx()
        ax2.plot(d["ctll_N"], d["t_A_N"][:, 0], "b--s", ms=3, label="t1")
        ax2.plot(d["ctll_N"], d["t_A_N"][:, 3], "r--^", ms=3, label="t4")
        ax2.set_ylabel("cable tension (N)")
        ax2.grid(False)
        x, y, z = d["point_m"]
        ax.set_title(f"{name}({x:g}, {y:g}, {z:g}); plateau {d['plateau_ctll_N']:g} N")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="center right")
    fig.suptitle("Figure 13: errors and cable tensions vs CTLL at the reference points")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def figure14(params: Params, path: Path, lengths=(3.5, 4.5, 5.5, 6.2)) -> None:
    """M_w, M_mg and their sum (y components) vs the rod angle alpha in the xoz plane."""
    from .rod import rod_loads
    alpha = np.linspace(1, 179, 357)
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(lengths)))
    for L, c in zip(lengths, colors):
        a = np.radians(alpha)
        P = L * np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], -1)
        loads = rod_loads(P, params)
        ax.plot(alpha, loads.M_w[:, 1], color=c, ls="--", lw=1)
        ax.plot(alpha, loads.M_mg[:, 1], color=c, ls=":", lw=1)
        ax.plot(alpha, loads.moment[:, 1], color=c, lw=1.6, label=f"|OP| = {L:g} m")
    ax.axhline(0, color="k", lw=0.6)
    ax.axvspan(110, 125, color="0.85", zorder=0)
    ax.set_xlabel("alpha (deg)")
    ax.set_ylabel("moment y-component (N m)")
    ax.set_title("Figure 14: M_w (dashed), M_mg (dotted) and their sum (solid)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_maps(params: Params, results, out: Path, sweep: dict | None = None) -> dict[str, Path]:
    """map.csv, map.nc and Figures 12-15 for computed maps."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _write_csv(map_frame(results, params), out / "map.csv", float_format="%.9g")
    _save_netcdf(map_dataset(results, params), out / "map.nc")
    figure_map(results, "error_m", out / "figure12.png", "error (m)",
               "Figure 12: position error distribution under different CTLL")
    figure_map(results, "power_W", out / "figure15.png", "power (W)",
               "Figure 15: power consumption distribution under different CTLL")
    sweep = reference_sweep(params) if sweep is None else sweep
    figure13(sweep, out / "figure13.png")
    figure14(params, out / "figure14.png")
    return {k: out / f for k, f in [("map_csv", "map.csv"), ("map_nc", "map.nc"), ("figure12", "figure12.png"),
                                     ("figure13", "figure13.png"), ("figure14", "figure14.png"),
                                     ("figure15", "figure15.png")]}


# ---------------------------------------------------------------- optimisation (Section 5)

def design_summary(res, obj, db) -> dict:
    """The keys of optimum.json for a result."""
    from .design import _table
    table = _table(db, obj)
    k, m = db.index_of(obj.reference_center, obj.reference_ctll) if np.isclose(db.ctll_N, obj.reference_ctll).any() \
        else (None, None)
    initial = {"ctll_N": obj.reference_ctll, "center_m": list(obj.reference_center), "objective": 1.0 if k is None
               else float(table[k, m]), "E_m": obj.E_ref, "P_W": obj.P_ref, "S_m": obj.S_ref}
    return {
        "method": res.method, "seed": res.seed, "ctll_N": res.ctll_N, "center_m": res.center_m.tolist(),
        "objective": res.objective, "E_m": res.E_m, "P_W": res.P_W, "S_m": res.S_m, "initial": initial,
        "improvement_pct": {"E": 100 * (1 - res.E_m / obj.E_ref), "P": 100 * (1 - res.P_W / obj.P_ref)},
        "safety_gain_m": res.S_m - obj.S_ref, "weights": list(obj.weights),
        "ctll_levels_N": db.ctll_N.tolist(), "database_key": db.key, "database_from_cache": db.from_cache,
        "info": res.info,
    }


def table4_frame(summary: dict):
    import pandas as pd
    from .paper_values import TABLE4
    rows = []
    for name, ours in (("initial", summary["initial"]), ("optimal", summary)):
        pv = TABLE4[name]
        rows.append({"design": name, "ctll_N": ours["ctll_N"], "cx_m": ours["center_m"][0], "cy_m": ours["center_m"][1],
                     "cz_m": ours["center_m"][2], "E_m": ours["E_m"], "P_W": ours["P_W"], "S_m": ours["S_m"],
                     "objective": ours["objective"], "paper_ctll_N": pv["ctll_N"], "paper_cx_m": pv["center_m"][0],
                     "paper_cy_m": pv["center_m"][1], "paper_cz_m": pv["center_m"][2], "paper_E_m": pv["E_m"],
                     "paper_P_W": pv["P_W"], "paper_S_m": pv["S_m"], "paper_objective": pv["objective"]})
    return pd.DataFrame(rows)


def figure16(history: list[dict], path: Path, optimum: float | None = None) -> None:
    """GA convergence: (a) fitness per generation, (b) design variables per generation."""
    g = np.array([h["generation"] for h in history])
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
    a.plot(g, [h["best_objective"] for h in history], "k-o", ms=3, label="best")
    a.plot(g, [h["mean_objective"] for h in history], "b--", lw=1, label="mean (feasible)")
    if optimum is not None:
        a.axhline(optimum, color="r", ls=":", lw=1, label=f"exhaustive optimum {optimum:.4f}")
    a.set_xlabel("generation")
    a.set_ylabel("fitness OBJ")
    a.set_title("(a) fitness function")
    a.legend(fontsize=7)
    b.plot(g, [h["cx_m"] for h in history], "-o", ms=3, label="c_x (m)")
    b.plot(g, [h["cy_m"] for h in history], "-s", ms=3, label="c_y (m)")
    b.plot(g, [h["cz_m"] for h in history], "-^", ms=3, label="c_z (m)")
    b.set_xlabel("generation")
    b.set_ylabel("centre (m)")
    b2 = b.twinx()
    b2.plot(g, [h["ctll_N"] for h in history], "k--", lw=1.2, label="CTLL (N)")
    b2.set_ylabel("CTLL (N)")
    b2.grid(False)
    h1, l1 = b.get_legend_handles_labels()
    h2, l2 = b2.get_legend_handles_labels()
    b.legend(h1 + h2, l1 + l2, fontsize=7, loc="center right")
    b.set_title("(b) design variables")
    fig.suptitle("Figure 16: convergence of the genetic algorithm")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def figure_pareto(pareto: list[dict], chosen: dict, path: Path, exhaustive_opt: dict | None = None) -> None:
    E = np.array([p["E_m"] for p in pareto])
    P = np.array([p["P_W"] for p in pareto])
    S = np.array([p["S_m"] for p in pareto])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for ax, (x, y, xl, yl) in zip(axes, ((E, P, "E (m)", "P (W)"), (E, S, "E (m)", "S (m)"))):
        sc = ax.scatter(x, y, c=S if yl != "S (m)" else P, cmap="viridis", s=14)
        cx = chosen["E_m"]
        cy = chosen["P_W"] if yl == "P (W)" else chosen["S_m"]
        ax.scatter([cx], [cy], marker="*", s=180, c="r", label="TOPSIS choice", zorder=3)
        if exhaustive_opt is not None:
            ox = exhaustive_opt["E_m"]
            oy = exhaustive_opt["P_W"] if yl == "P (W)" else exhaustive_opt["S_m"]
            ax.scatter([ox], [oy], marker="x", s=80, c="k", label="weighted-sum optimum", zorder=3)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        fig.colorbar(sc, ax=ax, label="S (m)" if yl != "S (m)" else "P (W)")
        ax.legend(fontsize=7)
    fig.suptitle(f"Pareto front of (E, P, -S) by NSGA-II: {len(pareto)} designs")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_optimum(res, db, obj, out: Path, sensitivity_rows=None, exhaustive_res=None) -> dict[str, Path]:
    """optimum.json, table4.csv and the method's own files."""
    import pandas as pd
    out = Path(out)
    summary = design_summary(res, obj, db)
    if sensitivity_rows is not None:
        summary["sensitivity"] = sensitivity_rows
    files = {}
    if res.method == "ga":
        summary["history"] = res.history
        opt = exhaustive_res.objective if exhaustive_res is not None else None
        figure16(res.history, out / "figure16.png", opt)
        _write_csv(pd.DataFrame(res.history), out / "ga_history.csv")
        files.update(figure16=out / "figure16.png", ga_history=out / "ga_history.csv")
    if res.method == "nsga2":
        _write_csv(pd.DataFrame(res.pareto), out / "pareto.csv")
        ex = None if exhaustive_res is None else {"E_m": exhaustive_res.E_m, "P_W": exhaustive_res.P_W,
                                                  "S_m": exhaustive_res.S_m}
        figure_pareto(res.pareto, {"E_m": res.E_m, "P_W": res.P_W, "S_m": res.S_m}, out / "pareto.png", ex)
        files.update(pareto=out / "pareto.csv", pareto_png=out / "pareto.png")
    if res.method == "exhaustive":
        _write_csv(pd.DataFrame(res.ranking), out / "ranking.csv")
        files["ranking"] = out / "ranking.csv"
    _write_csv(table4_frame(summary), out / "table4.csv")
    write_json(out / "optimum.json", summary)
    files.update(optimum=out / "optimum.json", table4=out / "table4.csv")
    return files


# ---------------------------------------------------------------- mission (Section 2)

def figure_mission_run(result, design, path: Path, run: int = 0) -> None:
    """One run: the UAV's true path, the camera's fixes and estimates, the predicted crossing and the
    end-effector's path, in 3-D and from above."""
    tr = result.trace
    uav, meas, est, pred = tr["uav"][:, run], tr["meas"][:, run], tr["est"][:, run], tr["pred"][:, run]
    cmd, rope = tr["cmd"][:, run], tr["rope"][:, run]
    fig = plt.figure(figsize=(11, 4.4))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(uav[:, 0], uav[:, 1], uav[:, 2], "k-", lw=1, label="UAV (true)")
    ax.plot(meas[::10, 0], meas[::10, 1], meas[::10, 2], ".", color="tab:orange", ms=2, label="camera fixes")
    ax.plot(est[:, 0], est[:, 1], est[:, 2], "b-", lw=0.8, label="Kalman estimate")
    ax.plot(rope[:, 0], rope[:, 1], rope[:, 2], "r-", lw=2, label="end-effector (true)")
    ax.invert_zaxis()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize=7)
    ax.set_title(f"run {run}: {result.outcome[run]} at t = {result.capture_time_s[run]:.1f} s")
    t = tr["t"]
    C, h = design.center_m, design.size_m / 2
    hook_z = uav[:, 2] - tr["hook_half_m"]
    for row, (j, truth, name) in enumerate(((1, uav[:, 1], "y"), (2, hook_z, "z"))):
        b = fig.add_subplot(2, 2, 2 + 2 * row)
        b.plot(t, truth, "k-", lw=1, label=f"UAV hook {name} (true)")
        b.plot(t, pred[:, j], "g--", lw=0.8, label=f"predicted crossing {name}")
        b.plot(t, cmd[:, j], "m-", lw=1, label=f"commanded {name}")
        b.plot(t, rope[:, j], "r-", lw=1.6, label=f"end-effector {name} (true)")
        b.axhspan(C[j] - h[j], C[j] + h[j], color="0.9", zorder=0, label="interception space")
        b.set_ylim(C[j] - h[j] - 0.4, C[j] + h[j] + 0.4)
        b.set_ylabel(f"{name} (m)")
        b.legend(fontsize=6, ncol=3, loc="upper right")
        if row == 1:
            b.set_xlabel("time (s)")
        else:
            b.set_title("lateral and vertical tracking (predictions clipped to the view)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def figure_mission_success(rows: list[dict], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6.2, 3.8))
    for label, marker in (("initial", "o"), ("optimal", "s")):
        r = [x for x in rows if x["design"] == label]
        g = np.array([x["gust_rms_m"] for x in r])
        s = np.array([x["success_rate"] for x in r])
        lo = np.array([x["ci95"][0] for x in r])
        hi = np.array([x["ci95"][1] for x in r])
        ax.errorbar(g, s, yerr=[s - lo, hi - s], marker=marker, capsize=3, label=f"{label} design")
    ax.set_xlabel("gust RMS (m)")
    ax.set_ylabel("capture success rate")
    ax.set_ylim(0, 1.02)
    ax.set_title("Success rate vs turbulence (95 % Wilson intervals)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


# ---------------------------------------------------------------- sweeps

def sweep_frame(results: list[dict], spec):
    """One row per case: its swept values, status, the optimum's fields and the error (empty when ok)."""
    import pandas as pd
    fields = ["ctll_N", "cx_m", "cy_m", "cz_m", "objective", "E_m", "P_W", "S_m"]
    if spec.compute["mission"]:
        fields.append("mission_success_rate")
    rows = []
    for r in results:
        row = {k.replace(".", "_"): (json.dumps(v) if isinstance(v, (list, dict)) else v) for k, v in r["case"].items()}
        row["status"] = r["status"]
        res = r.get("result") or {}
        row.update({k: res.get(k, np.nan) for k in fields})
        row["error"] = r.get("error") or ""
        rows.append(row)
    return pd.DataFrame(rows)


def figure_sweep(ds, path: Path) -> None:
    """The optimum against the swept parameters: lines for one axis, heat maps for two (further
    axes fixed at their first value)."""
    dims = list(ds["objective"].dims)
    sel = {d: ds[d].values[0] for d in dims[2:]}

    def lab(a):
        return f"{a:g}" if isinstance(a, (int, float, np.integer, np.floating)) else str(a)
    sub = ds.sel(sel) if sel else ds
    fields = [("objective", "OBJ"), ("ctll_N", "optimal CTLL (N)"), ("cx_m", "optimal c_x (m)"),
              ("cz_m", "optimal c_z (m)"), ("E_m", "E (m)"), ("P_W", "P (W)")]
    fig, axes = plt.subplots(2, 3, figsize=(11, 6.2))
    for ax, (f, label) in zip(axes.ravel(), fields):
        v = sub[f].values
        if len(dims) == 1:
            ax.plot(range(v.size), v, "k-o", ms=4)
            ax.set_xticks(range(v.size), [lab(a) for a in sub[dims[0]].values])
            ax.set_xlabel(dims[0])
            ax.set_ylabel(label)
        else:
            x, y = sub[dims[1]].values, sub[dims[0]].values
            im = ax.imshow(v, origin="lower", aspect="auto", cmap="viridis")
            ax.set_xticks(range(len(x)), [lab(a) for a in x])
            ax.set_yticks(range(len(y)), [lab(a) for a in y])
            ax.set_xlabel(dims[1])
            ax.set_ylabel(dims[0])
            for i in range(v.shape[0]):
                for j in range(v.shape[1]):
                    ax.text(j, i, f"{v[i, j]:.3g}", ha="center", va="center", fontsize=7, color="w")
            fig.colorbar(im, ax=ax)
            ax.grid(False)
        ax.set_title(label)
    title = "Optimum across the sweep" + (f" ({', '.join(f'{k}={lab(v)}' for k, v in sel.items())})" if sel else "")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_sweep(results, ds, spec, out: Path) -> dict[str, Path]:
    out = Path(out)
    _save_netcdf(ds, out / "sweep.nc")
    _write_csv(sweep_frame(results, spec), out / "sweep.csv", float_format="%.9g")
    figure_sweep(ds, out / "figure_sweep.png")
    return {"sweep_nc": out / "sweep.nc", "sweep_csv": out / "sweep.csv", "figure": out / "figure_sweep.png"}
