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

FIGURE_DPI = 150  # every PNG; the report shows them at 100 px per inch (9 pt text at 12.5 px)
plt.rcParams.update({"font.family": "serif", "font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
                     "savefig.dpi": FIGURE_DPI, "figure.dpi": 100})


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


def _finish(fig, path):
    """Save and close a figure; with ``path=None`` return it open instead (tests measure its layout)."""
    if path is None:
        return fig
    fig.savefig(path)
    plt.close(fig)
    return None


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


_LINESTYLES = ("-", "--", "-.", ":")
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">", "h")


def figure_cable_configurations(study, rows, path: Path | None, title: str):
    """3-D cable configurations, as the paper's Figures 10 and 11, with the observation points.
    Qualitative colours, and line style and marker cycling, so that nearly coincident curves (C1, C2
    of Figure 10) stay distinguishable."""
    fig = plt.figure(figsize=(6.4, 5.4))
    ax = fig.add_subplot(projection="3d")
    colors = plt.cm.tab10(np.arange(len(rows)) % 10)
    for k, ((label, xyz), c) in enumerate(zip(_curves(study, rows), colors)):
        straight = rows[k][2] is None
        ax.plot(xyz[:, 0], xyz[:, 1], xyz[:, 2], color="k" if straight else c,
                ls="--" if straight else _LINESTYLES[k % len(_LINESTYLES)], lw=1.5, label=label)
        obs = xyz[np.linspace(0, xyz.shape[0] - 1, 7).astype(int)[1:]]
        ax.scatter(obs[:, 0], obs[:, 1], obs[:, 2], color="k" if straight else c, s=14,
                   marker=_MARKERS[k % len(_MARKERS)], depthshade=False)
    ax.scatter([0], [0], [0], color="k", s=24, marker="s", depthshade=False)
    ax.text(0, 0, 0, "A    ", fontsize=9, ha="right", va="top")  # beside its marker, not on it
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=7, ncol=2)
    fig.tight_layout()
    return _finish(fig, path)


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


CABLE_MODEL = "closed form, Eq. (10): elastic cable with mass and airflow (forward step)"


def params_sha256(params: Params) -> str:
    """SHA-256 of the whole parameter tree (JSON, sorted keys): which parameters a file came from."""
    text = json.dumps(params.model_dump(mode="json"), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def map_provenance(results, params: Params) -> dict:
    """How a set of maps was computed: inverse mode, power kinematics, cable model, levels and
    the parameters' hash (``map.json``, the attributes of ``map.nc``, the figures' subtitles)."""
    from . import __version__
    modes = {bool(r.inverse.compensated) for r in results}
    kins = {r.kinematics for r in results}
    if len(modes) != 1 or len(kins) != 1:
        raise ValueError("results: maps of one file must share the inverse mode and the power kinematics")
    compensated, kin = modes.pop(), kins.pop()
    return {
        "inverse_mode": "compensated" if compensated else "uncompensated",
        "inverse_step": ("straight cables, minimum 2-norm tensions >= CTLL balancing the rod loads M_w + M_mg "
                         "(a load-aware controller)") if compensated else
                        ("straight cables, minimum 2-norm tensions >= CTLL, rod loads M_w, M_mg left out "
                         "(the paper's procedure)"),
        "compensated": compensated,
        "power_kinematics": kin,
        "cable_model": CABLE_MODEL,
        "ctll_levels_N": [float(r.ctll_N) for r in results],
        "points": int(results[0].P_m.shape[0]),
        "failed_points": int(sum(int((~r.valid).sum()) for r in results)),
        "preset": params.name,
        "params_sha256": params_sha256(params),
        "aircdpr_version": __version__,
        "frame": "aircraft body axes, x forward, z down",
    }


def _mode_line(prov: dict) -> str:
    return (f"inverse step {prov['inverse_mode']}, power kinematics {prov['power_kinematics']}, "
            f"params {prov['params_sha256'][:12]}")


def map_dataset(results, params: Params):
    """The maps as an xarray Dataset (dims ctll, point), units and provenance in the attributes."""
    import xarray as xr
    P = results[0].P_m
    prov = map_provenance(results, params)
    attrs = {"title": "aircdpr error and power maps", "pb_m": params.robot.pb_m,
             **{k: (int(v) if isinstance(v, bool) else v) for k, v in prov.items()}}  # NetCDF has no bool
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
        attrs=attrs,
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


def figure_map(results, field: str, path: Path | None, label: str, title: str, n_sections: int = 4):
    """Figures 12 / 15: a field on uniformly spaced z-sections, one 3-D panel per CTLL."""
    from matplotlib.ticker import MaxNLocator
    chosen = _pick_levels(results)
    P = chosen[0].P_m
    zs = np.unique(P[:, 2])
    sections = zs[np.linspace(0, zs.size - 1, min(n_sections, zs.size)).round().astype(int)]
    on = np.isin(P[:, 2], sections)
    vals = np.stack([getattr(r, field) for r in chosen])[:, on]
    vmin, vmax = np.nanmin(vals), np.nanmax(vals)
    ncol = 2 if len(chosen) > 1 else 1
    nrow = int(np.ceil(len(chosen) / ncol))
    fig = plt.figure(figsize=(4.6 * ncol + 1.0, 4.0 * nrow + 0.5))
    # panels on a grid with a column of its own for the colour bar: nothing overlaps the z labels
    gs = fig.add_gridspec(nrow, ncol + 1, width_ratios=[1] * ncol + [0.06], left=0.02, right=0.92,
                          bottom=0.04, top=1 - 0.55 / fig.get_figheight(), wspace=0.12, hspace=0.12)
    for k, r in enumerate(chosen):
        ax = fig.add_subplot(gs[k // ncol, k % ncol], projection="3d")
        sc = ax.scatter(P[on, 0], P[on, 1], P[on, 2], c=getattr(r, field)[on], cmap="jet", vmin=vmin,
                        vmax=vmax, s=6, depthshade=False)
        ax.invert_zaxis()
        ax.set_box_aspect(None, zoom=0.82)  # leave room inside the panel for the axis labels
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.yaxis.set_major_locator(MaxNLocator(3))
        ax.zaxis.set_major_locator(MaxNLocator(4))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.set_title(f"({'abcdefgh'[k]}) CTLL = {r.ctll_N:g} N", pad=0)
    cax = fig.add_subplot(gs[:, ncol])
    fig.colorbar(sc, cax=cax, label=label)
    fig.suptitle(title)
    return _finish(fig, path)


PLATEAU_FRACTION = 0.05  # the plateau rule's band (reference_points.csv: plateau_ctll_N)
PLATEAU_FRACTIONS = (0.03, 0.05, 0.07)  # the rule at other bands, to show how the result moves
PLATEAU_RULE = ("plateau CTLL = the lowest CTLL level from which the error stays within {pct:g} % of its total "
                "drop (error at the lowest level - error at the highest) above the error at the highest level")


def plateau_ctll(levels, error, fraction: float = PLATEAU_FRACTION) -> float:
    """The CTLL [N] where an error curve levels off, by the rule of :data:`PLATEAU_RULE`.

    The lowest level from which e - e[-1] <= fraction (e[0] - e[-1]) holds at every higher level.
    NaN with fewer than 3 levels or a failed point; the lowest level if the error does not fall.
    The result depends on the band, the level spacing and the highest level (it is measured from
    the error there): :func:`levelling` says whether the curve has levelled off within the range.
    """
    c, e = np.asarray(levels, float), np.asarray(error, float)
    if c.size < 3 or not np.isfinite(e).all():
        return float("nan")
    drop = e[0] - e[-1]
    if drop <= 0:
        return float(c[0])
    inside = e - e[-1] <= fraction * drop
    # the first index of the final run of True (the last level is always inside)
    outside = np.nonzero(~inside)[0]
    return float(c[0 if outside.size == 0 else outside[-1] + 1])


def levelling(levels, error, fraction: float = PLATEAU_FRACTION) -> tuple[bool, str]:
    """(levelled_off, note): has the error curve levelled off within the CTLL range?

    Not levelled off when there are fewer than 3 levels, a point failed, the error does not fall,
    or the curve is still falling at the top: continued at its last step's slope over another range
    of the same width, the error would fall by more than the plateau band (fraction x total drop),
    so a wider range would move the plateau. A minimum followed by a rise larger than the band is
    noted (the curve has levelled off, the plateau is measured from a higher top value).
    """
    c, e = np.asarray(levels, float), np.asarray(error, float)
    if c.size < 3:
        return False, f"only {c.size} CTLL level(s): no plateau (needs at least 3)"
    if not np.isfinite(e).all():
        return False, f"the solution failed at {int((~np.isfinite(e)).sum())} of {c.size} levels: no plateau"
    drop = e[0] - e[-1]
    if drop <= 0:
        return False, f"the error does not fall from {c[0]:g} to {c[-1]:g} N: no plateau"
    last = e[-2] - e[-1]
    projected = last / (c[-1] - c[-2]) * (c[-1] - c[0])
    if projected > fraction * drop:
        return False, (f"still falling at the top level: the last step ({c[-2]:g} to {c[-1]:g} N) lowers the error "
                       f"by {100 * last / drop:.2g} % of the total drop; at that slope it would fall "
                       f"{100 * projected / drop:.2g} % more over another {c[-1] - c[0]:g} N "
                       f"(band {100 * fraction:g} %)")
    j = int(np.argmin(e))
    rise = e[-1] - e[j]
    if j < c.size - 1 and rise > fraction * drop:
        return True, (f"minimum at {c[j]:g} N, then rises by {100 * rise / drop:.2g} % of the total drop "
                      f"to {c[-1]:g} N")
    return True, ""


def reference_sweep(params: Params, levels=None, compensated: bool = False, kinematics: str | None = None,
                    maps=None):
    """Error and cable tensions vs CTLL at the reference points C1, C2, C3 (Figure 13).

    With ``maps`` (results of :func:`aircdpr.workspace.workspace_map`), the values are read from
    them at the reference points (the very numbers of map.csv), with their levels, inverse mode and
    power kinematics; a reference point off their grid is evaluated alone in the same mode. Else
    only the three points are evaluated at ``levels`` (default the preset's). Each point also
    gets its plateau CTLL (:func:`plateau_ctll`) at 3, 5, 7 % and :func:`levelling`'s verdict.
    """
    from .statics import robot_model
    from .workspace import evaluate_points, reference_points
    refs = reference_points(params)
    robot = robot_model(params)
    P = np.stack(list(refs.values()))
    if maps is not None:
        levels = np.array([r.ctll_N for r in maps], float)
        compensated = bool(maps[0].inverse.compensated)
        kinematics = maps[0].kinematics
        res = []
        for r in maps:
            hit = np.all(np.isclose(r.P_m[None, :, :], P[:, None, :], atol=1e-9), -1)
            if hit.any(1).all():
                idx = hit.argmax(1)
                res.append((r, idx))
            else:
                res.append((evaluate_points(P, r.ctll_N, params, compensated, kinematics, robot), np.arange(len(P))))
    else:
        levels = np.asarray(params.analysis.ctll_levels_N if levels is None else levels, float)
        res = [(evaluate_points(P, c, params, compensated, kinematics, robot), np.arange(len(P))) for c in levels]
    kin = res[0][0].kinematics
    out = {}
    for j, name in enumerate(refs):
        d = {
            "point_m": P[j], "ctll_N": levels, "compensated": compensated, "kinematics": kin,
            "error_m": np.array([r.error_m[i[j]] for r, i in res]),
            "t_A_N": np.array([np.where(r.valid[i[j]], r.forward.t_A_N[i[j]], np.nan) for r, i in res]),
            "tau_N": np.array([r.inverse.tau_N[i[j]] for r, i in res]),
            "converged": np.array([bool(r.valid[i[j]]) for r, i in res]),
            "reason": np.array([str(r.reason[i[j]]) for r, i in res], dtype=object),
        }
        d["plateau_ctll_N"] = plateau_ctll(levels, d["error_m"])
        d["plateau_by_fraction"] = {f: plateau_ctll(levels, d["error_m"], f) for f in PLATEAU_FRACTIONS}
        d["levelled_off"], d["plateau_note"] = levelling(levels, d["error_m"])
        out[name] = d
    return out


def reference_frame(sweep: dict):
    """The rows of ``reference_points.csv``: one per reference point and CTLL level, with the plateau
    CTLL at each band of :data:`PLATEAU_FRACTIONS`, whether the curve levelled off and why not."""
    import pandas as pd
    rows = []
    for name, d in sweep.items():
        for j, c in enumerate(d["ctll_N"]):
            row = {"point": name, "ctll_N": c, "error_m": d["error_m"][j],
                   **{f"tA{i + 1}_N": d["t_A_N"][j, i] for i in range(4)},
                   "converged": bool(d["converged"][j]), "plateau_ctll_N": d["plateau_ctll_N"]}
            row.update({f"plateau_{100 * f:g}pct_ctll_N": v for f, v in d["plateau_by_fraction"].items()})
            row.update({f"tau{i + 1}_N": d["tau_N"][j, i] for i in range(4)})
            row.update({"reason": d["reason"][j], "levelled_off": bool(d["levelled_off"]),
                        "plateau_note": d["plateau_note"],
                        "plateau_rule": PLATEAU_RULE.format(pct=100 * PLATEAU_FRACTION),
                        "inverse_mode": "compensated" if d["compensated"] else "uncompensated",
                        "power_kinematics": d["kinematics"]})
            rows.append(row)
    return pd.DataFrame(rows)


def figure13(sweep: dict, path: Path, anchors=None, subtitle: str = "") -> None:
    """Figure 13: error (left axis) and the realised drive-end tensions t1, t4 (right axis) vs CTLL.

    t1, t4 are |t_A| of the forward solution, the tensions the cables really carry; the CTLL bounds
    the inverse step's straight-cable tensions, so a realised tension may lie below it (t4 at C3).
    """
    names = list(sweep)
    fig, axes = plt.subplots(1, len(names), figsize=(4.4 * len(names), 5.2), squeeze=False)
    for k, (ax, name) in enumerate(zip(axes[0], names)):
        d = sweep[name]
        c = d["ctll_N"]
        ax.plot(c, d["error_m"], "k-o", ms=3.5, label="error |P' - P|")
        ax.set_xlabel("CTLL (N)", fontsize=10)
        ax.set_ylabel("error (m)", fontsize=10)
        ax2 = ax.twinx()
        ax2.plot(c, d["t_A_N"][:, 0], "b--s", ms=3.5, label="t1 (cable 1)")
        ax2.plot(c, d["t_A_N"][:, 3], "r--^", ms=3.5, label="t4 (cable 4)")
        ax2.plot(c, c, color="0.5", lw=1, ls="-.", label="tension = CTLL")
        ax2.set_ylabel("drive-end tension |t_A| (N)", fontsize=10)
        ax2.grid(False)
        x, y, z = d["point_m"]
        pl = d["plateau_ctll_N"]
        if np.isfinite(pl):
            ax.axvline(pl, color="0.4", ls=":", lw=1.2)
            others = ", ".join(f"{100 * f:g} %: {v:g} N" for f, v in d["plateau_by_fraction"].items()
                               if f != PLATEAU_FRACTION)
            note = f"plateau {pl:g} N ({others})"
        else:
            note = "no plateau"
        if not d["levelled_off"]:
            note += "\nNOT levelled off: " + d["plateau_note"].split(":")[0]
        elif d["plateau_note"]:
            note += "\n" + d["plateau_note"].replace(" of the total drop", "")
        ax.set_title(f"({'abcdefgh'[k]}) {name} ({x:g}, {y:g}, {z:g}) m\n{note}", fontsize=9)
        ax.tick_params(labelsize=9)
        ax2.tick_params(labelsize=9)
        if k == 0:
            h1, l1 = ax.get_legend_handles_labels()
            h2, l2 = ax2.get_legend_handles_labels()
    which = ""
    if anchors is not None:
        a = np.asarray(anchors)
        which = (f"cable 1 from A1 ({a[0, 0]:g}, {a[0, 1]:g}, 0) m (front, +y), cable 4 from A4 "
                 f"({a[3, 0]:g}, {a[3, 1]:g}, 0) m (rear, +y); t2, t3 are their -y mirrors. ")
    fig.suptitle("Figure 13: error and realised drive-end tensions t1, t4 (forward solution) vs CTLL", fontsize=11)
    foot = (which + "The CTLL bounds the inverse step's straight-cable tensions; the realised tensions may be lower."
            f"\n{PLATEAU_RULE.format(pct=100 * PLATEAU_FRACTION)} (dotted line)."
            + (f"\n{subtitle}" if subtitle else ""))
    nlines = foot.count("\n") + 1
    fig.legend(h1 + h2, l1 + l2, fontsize=9, loc="lower center", ncol=4, bbox_to_anchor=(0.5, 0.025 * nlines + 0.02),
               frameon=False)
    fig.text(0.5, 0.01, foot, ha="center", va="bottom", fontsize=8)
    fig.tight_layout(rect=(0, 0.035 * nlines + 0.08, 1, 0.96))
    fig.savefig(path, metadata={"Description": foot})
    plt.close(fig)


def workspace_alpha_range_deg(params: Params) -> tuple[float, float]:
    """The range of the rod angle alpha (between OP and +x) over the workspace grid [deg]."""
    from .workspace import workspace_grid
    P = workspace_grid(params)
    a = np.degrees(np.arccos(np.clip(P[:, 0] / np.linalg.norm(P, axis=-1), -1, 1)))
    return float(a.min()), float(a.max())


def figure14(params: Params, path: Path | None, lengths=(3.5, 4.5, 5.5, 6.2)):
    """M_w, M_mg and their sum (y components) vs the rod angle alpha in the xoz plane, drawn over
    1-179 deg with the angles the workspace never reaches greyed out: the fits of Appendix A are not
    physical there."""
    from .rod import rod_loads, rod_model
    rod = rod_model(params)
    alpha = np.linspace(1, 179, 357)
    lo, hi = workspace_alpha_range_deg(params)
    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(lengths)))
    for L, c in zip(lengths, colors):
        a = np.radians(alpha)
        P = L * np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], -1)
        loads = rod_loads(P, rod)
        ax.plot(alpha, loads.M_w[:, 1], color=c, ls="--", lw=1)
        ax.plot(alpha, loads.M_mg[:, 1], color=c, ls=":", lw=1)
        ax.plot(alpha, loads.moment[:, 1], color=c, lw=1.6, label=f"|OP| = {L:g} m")
    ax.axhline(0, color="k", lw=0.6)
    for a0, a1 in ((alpha[0], lo), (hi, alpha[-1])):
        ax.axvspan(a0, a1, color="0.75", alpha=0.5, zorder=3, lw=0)
    ax.text(0.5 * (alpha[0] + lo), 0.02, "outside the\nworkspace", transform=ax.get_xaxis_transform(),
            ha="center", va="bottom", fontsize=7, zorder=4)
    ax.text(0.5 * (hi + alpha[-1]), 0.02, "outside the\nworkspace", transform=ax.get_xaxis_transform(),
            ha="center", va="bottom", fontsize=7, zorder=4)
    ax.set_xlabel(f"alpha (deg); the workspace grid spans {lo:.0f}-{hi:.0f} deg")
    ax.set_ylabel("moment y-component (N m)")
    ax.set_title("Figure 14: M_w (dashed), M_mg (dotted) and their sum (solid)")
    ax.legend(fontsize=7, loc="upper left")
    return _finish(fig, path)


def write_maps(params: Params, results, out: Path, sweep: dict | None = None) -> dict[str, Path]:
    """map.csv, map.json, map.nc, reference_points.csv and Figures 12-15 for computed maps.

    Figure 13 and reference_points.csv are read from the same maps at the reference points
    (:func:`reference_sweep` with ``maps``): the same levels, inverse mode and power kinematics
    as map.csv. A ``sweep`` handed in must match the maps in all three. map.json records how
    every file was computed (:func:`map_provenance`) and the whole parameter tree.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    prov = map_provenance(results, params)
    if sweep is None:
        sweep = reference_sweep(params, maps=results)
    else:
        d = next(iter(sweep.values()))
        if (not np.array_equal(np.asarray(d["ctll_N"], float), np.array(prov["ctll_levels_N"]))
                or bool(d["compensated"]) != prov["compensated"] or d["kinematics"] != prov["power_kinematics"]):
            raise ValueError("sweep: the reference-point sweep was computed for other CTLL levels, inverse "
                             "mode or power kinematics than the maps")
    names = {"map_csv": "map.csv", "map_json": "map.json", "map_nc": "map.nc",
             "reference_points": "reference_points.csv", "figure12": "figure12.png",
             "figure13": "figure13.png", "figure14": "figure14.png", "figure15": "figure15.png"}
    _write_csv(map_frame(results, params), out / "map.csv", float_format="%.9g")
    _save_netcdf(map_dataset(results, params), out / "map.nc")
    _write_csv(reference_frame(sweep), out / "reference_points.csv", float_format="%.9g")
    mode = _mode_line(prov)
    figure_map(results, "error_m", out / "figure12.png", "error (m)",
               f"Figure 12: position error distribution under different CTLL\n({mode})")
    figure_map(results, "power_W", out / "figure15.png", "power (W)",
               f"Figure 15: power consumption distribution under different CTLL\n({mode})")
    figure13(sweep, out / "figure13.png", params.robot.anchors(), subtitle=mode)
    figure14(params, out / "figure14.png")
    columns = {"x_m": "m", "y_m": "m", "z_m": "m", "ctll_N": "N", "error_m": "m", "power_W": "W",
               **{f"tA{i}_N": "N" for i in range(1, 5)}, "converged": "bool", "reason": "text"}
    write_json(out / "map.json", {
        **prov,
        "files": {v: ("figure 14 depends on the rod fit only" if v == "figure14.png" else "computed as above")
                  for v in names.values() if v != "map.json"},
        "map_csv_columns": columns,
        "plateau_rule": PLATEAU_RULE.format(pct=100 * PLATEAU_FRACTION),
        "plateau_fractions": list(PLATEAU_FRACTIONS),
        "parameters": params.model_dump(mode="json"),
    })
    return {k: out / f for k, f in names.items()}


# ---------------------------------------------------------------- optimisation (Section 5)

def design_summary(res, obj, db) -> dict:
    """The keys of optimum.json for a result (a successful DesignResult)."""
    from .design import Design, objective_table
    k, m = db.index_of(obj.reference_center, obj.reference_ctll) if np.isclose(db.ctll_N, obj.reference_ctll).any() \
        else (None, None)
    initial = Design(obj.reference_ctll, obj.reference_center,
                     1.0 if k is None else float(objective_table(db, obj)[k, m]), obj.E_ref, obj.P_ref, obj.S_ref)
    return {
        "method": res.method, "seed": res.seed, **res.best.to_dict(split_center=False),
        "initial": initial.to_dict(split_center=False),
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


def figure16(history: list[dict], path: Path | None, optimum: float | None = None):
    """GA convergence: (a) fitness per generation, (b) design variables per generation."""
    g = np.array([h["generation"] for h in history])
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.0), layout="constrained")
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
    # above the panel, outside the data: the lines fill the whole axes
    b.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=4, frameon=False)
    b.set_title("(b) design variables", pad=18)
    fig.suptitle("Figure 16: convergence of the genetic algorithm")
    return _finish(fig, path)


def figure_pareto(pareto, chosen, path: Path, exhaustive_opt=None) -> None:
    """The front (``Design`` records), the chosen design and the weighted-sum optimum (``Design``s)."""
    E = np.array([p.E_m for p in pareto])
    P = np.array([p.P_W for p in pareto])
    S = np.array([p.S_m for p in pareto])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for ax, (x, y, xl, yl) in zip(axes, ((E, P, "E (m)", "P (W)"), (E, S, "E (m)", "S (m)"))):
        sc = ax.scatter(x, y, c=S if yl != "S (m)" else P, cmap="viridis", s=14)
        cx = chosen.E_m
        cy = chosen.P_W if yl == "P (W)" else chosen.S_m
        ax.scatter([cx], [cy], marker="*", s=180, c="r", label="TOPSIS choice", zorder=3)
        if exhaustive_opt is not None:
            ox = exhaustive_opt.E_m
            oy = exhaustive_opt.P_W if yl == "P (W)" else exhaustive_opt.S_m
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
    """optimum.json, table4.csv and the method's own files (its table: ``res.to_frame()``)."""
    out = Path(out)
    summary = design_summary(res, obj, db)
    if sensitivity_rows is not None:
        summary["sensitivity"] = sensitivity_rows
    files = {}
    if res.method == "ga":
        summary["history"] = list(res.history)
        opt = exhaustive_res.objective if exhaustive_res is not None else None
        figure16(res.history, out / "figure16.png", opt)
        _write_csv(res.to_frame("history"), out / "ga_history.csv")
        files.update(figure16=out / "figure16.png", ga_history=out / "ga_history.csv")
    if res.method == "nsga2":
        _write_csv(res.to_frame("pareto"), out / "pareto.csv")
        figure_pareto(res.pareto, res.best, out / "pareto.png", None if exhaustive_res is None else exhaustive_res.best)
        files.update(pareto=out / "pareto.csv", pareto_png=out / "pareto.png")
    if res.method == "exhaustive":
        _write_csv(res.to_frame("ranking"), out / "ranking.csv")
        files["ranking"] = out / "ranking.csv"
    _write_csv(table4_frame(summary), out / "table4.csv")
    write_json(out / "optimum.json", summary)
    files.update(optimum=out / "optimum.json", table4=out / "table4.csv")
    return files


# ---------------------------------------------------------------- mission (Section 2)

def figure_mission_run(result, design, path: Path | None, run: int = 0):
    """One run: the UAV's true path, the camera's fixes and estimates, the predicted crossing and the
    end-effector's path, from above (x-y) and from the side (x-z), and y, z against time. The paths
    are 30 m long and a few decimetres wide: the projections are not to scale."""
    tr = result.trace
    uav, meas, est, pred = tr["uav"][:, run], tr["meas"][:, run], tr["est"][:, run], tr["pred"][:, run]
    cmd, rope = tr["cmd"][:, run], tr["rope"][:, run]
    C, h = design.center_m, design.size_m / 2
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.2), layout="constrained")
    for ax, j, name in ((axes[0, 0], 1, "y"), (axes[1, 0], 2, "z")):
        ax.plot(uav[:, 0], uav[:, j], "k-", lw=1, label="UAV (true)")
        ax.plot(meas[::10, 0], meas[::10, j], ".", color="tab:orange", ms=3, label="camera fixes")
        ax.plot(est[:, 0], est[:, j], "b-", lw=0.8, label="Kalman estimate")
        ax.plot(rope[:, 0], rope[:, j], "r-", lw=2, label="end-effector (true)")
        ax.axhspan(C[j] - h[j], C[j] + h[j], color="0.9", zorder=0, label="interception space")
        ax.set_ylabel(f"{name} (m)")
        ax.set_ylim(C[j] - h[j] - 0.4, C[j] + h[j] + 0.4)
        ax.set_title(("from above (x-y)" if j == 1 else "from the side (x-z, z down)") + ", not to scale")
    axes[1, 0].invert_yaxis()
    axes[1, 0].set_xlabel("x (m), body frame")
    t = tr["t"]
    hook_z = uav[:, 2] - tr["hook_half_m"]
    for ax, j, truth, name in ((axes[0, 1], 1, uav[:, 1], "y"), (axes[1, 1], 2, hook_z, "z")):
        ax.plot(t, truth, "k-", lw=1, label="UAV hook (true, right panels)")
        ax.plot(t, pred[:, j], "g--", lw=0.8, label="predicted crossing")
        ax.plot(t, cmd[:, j], "m-", lw=1, label="commanded")
        ax.plot(t, rope[:, j], "r-", lw=1.6, label="end-effector (true)")
        ax.axhspan(C[j] - h[j], C[j] + h[j], color="0.9", zorder=0)
        ax.set_ylim(C[j] - h[j] - 0.4, C[j] + h[j] + 0.4)
        ax.set_ylabel(f"{name} (m)")
        ax.set_title(f"{name} against time (predictions clipped to the view)")
    axes[1, 1].invert_yaxis()
    axes[1, 1].set_xlabel("time (s)")
    # one legend below the panels, outside the data
    hs, ls = axes[0, 0].get_legend_handles_labels()
    h2, l2 = axes[0, 1].get_legend_handles_labels()
    keep = [(h, lab) for h, lab in zip(h2, l2) if lab not in ls]
    fig.legend(hs + [h for h, _ in keep], ls + [lab for _, lab in keep], loc="outside lower center", ncol=4,
               fontsize=8, frameon=False)
    fig.suptitle(f"run {run}: {result.outcome[run]} at t = {result.capture_time_s[run]:.1f} s")
    return _finish(fig, path)


def figure_mission_success(rows: list[dict], path: Path) -> None:
    """Success rate vs gust RMS, one curve per design of the rows (Wilson 95 % error bars)."""
    fig, ax = plt.subplots(figsize=(6.2, 3.8))
    labels = list(dict.fromkeys(x["design"] for x in rows))
    for label, marker in zip(labels, "os^Dv<>p"):
        r = [x for x in rows if x["design"] == label]
        g = np.array([x["gust_rms_m"] for x in r])
        s = np.array([x["success_rate"] for x in r])
        lo = np.array([x["ci95"][0] for x in r])
        hi = np.array([x["ci95"][1] for x in r])
        where = "" if "center_m" not in r[0] else \
            f" ({', '.join(f'{c:g}' for c in r[0]['center_m'])}; {r[0]['ctll_N']:g} N)"
        ax.errorbar(g, s, yerr=[s - lo, hi - s], marker=marker, capsize=3, label=f"{label}{where}")
    ax.set_xlabel("gust RMS (m)")
    ax.set_ylabel("capture success rate")
    ax.set_ylim(0, 1.02)
    n = sorted({x["runs"] for x in rows})
    seeds = sorted({x["seed"] for x in rows if "seed" in x})
    ax.set_title(f"Success rate vs turbulence ({'/'.join(map(str, n))} runs per point"
                 + (f", seed {'/'.join(map(str, seeds))}" if seeds else "") + ", 95 % Wilson intervals)", fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


# ---------------------------------------------------------------- sweeps

def sweep_frame(results: list[dict], spec):
    """One row per case: its swept values, status, the optimum's fields and the error (empty when ok)."""
    import pandas as pd
    from .design import Design
    fields = list(Design.COLUMNS)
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


_SWEEP_NAMES = {"robot_pb_m": "|PB|", "air_speed_mps": "airspeed v", "altitude_m": "altitude",
                "cable_diameter_m": "cable diameter D", "robot_span_x_m": "d1", "robot_span_y_m": "d2"}
_UNITS = (("_N_per_m", "N/m"), ("_kg_m3", "kg/m^3"), ("_mps2", "m/s^2"), ("_mps", "m/s"), ("_Pa", "Pa"),
          ("_deg", "deg"), ("_Hz", "Hz"), ("_m2", "m^2"), ("_kN", "kN"), ("_N", "N"), ("_W", "W"), ("_s", "s"),
          ("_m", "m"))


def sweep_axis_label(dim: str) -> str:
    """A readable label with its unit for a swept key as the sweep dataset spells it
    ('robot_pb_m' -> '|PB| (m)', 'air_density_kg_m3' -> 'air density (kg/m^3)')."""
    unit = next((u for suf, u in _UNITS if dim.endswith(suf)), None)
    stem = dim[: -len(next(suf for suf, u in _UNITS if u == unit))] if unit else dim
    name = _SWEEP_NAMES.get(dim, stem.replace("_", " "))
    return f"{name} ({unit})" if unit else name


def _text_colour(rgba) -> str:
    """Black on light cells, white on dark ones (WCAG relative luminance)."""
    c = np.asarray(rgba[:3], float)
    c = np.where(c <= 0.03928, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return "k" if 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2] > 0.179 else "w"


def figure_sweep(ds, path: Path | None):
    """The optimum against the swept parameters: lines for one axis, heat maps for two (further
    axes fixed at their first value)."""
    dims = list(ds["objective"].dims)
    sel = {d: ds[d].values[0] for d in dims[2:]}

    def lab(a):
        return f"{a:g}" if isinstance(a, (int, float, np.integer, np.floating)) else str(a)
    sub = ds.sel(sel) if sel else ds
    fields = [("objective", "OBJ"), ("ctll_N", "optimal CTLL (N)"), ("cx_m", "optimal c_x (m)"),
              ("cz_m", "optimal c_z (m)"), ("E_m", "E (m)"), ("P_W", "P (W)")]
    fig, axes = plt.subplots(2, 3, figsize=(11, 6.4), layout="constrained")
    for ax, (f, label) in zip(axes.ravel(), fields):
        v = sub[f].values
        if len(dims) == 1:
            ax.plot(range(v.size), v, "k-o", ms=4)
            ax.set_xticks(range(v.size), [lab(a) for a in sub[dims[0]].values])
            ax.set_xlabel(sweep_axis_label(dims[0]))
            ax.set_ylabel(label)
        else:
            x, y = sub[dims[1]].values, sub[dims[0]].values
            im = ax.imshow(v, origin="lower", aspect="auto", cmap="viridis")
            ax.set_xticks(range(len(x)), [lab(a) for a in x])
            ax.set_yticks(range(len(y)), [lab(a) for a in y])
            ax.set_xlabel(sweep_axis_label(dims[1]))
            ax.set_ylabel(sweep_axis_label(dims[0]))
            for i in range(v.shape[0]):
                for j in range(v.shape[1]):
                    ax.text(j, i, f"{v[i, j]:.3g}", ha="center", va="center", fontsize=8,
                            color=_text_colour(im.cmap(im.norm(v[i, j]))))
            fig.colorbar(im, ax=ax)
            ax.grid(False)
        ax.set_title(label)
    title = "Optimum across the sweep" + (
        f" ({', '.join(f'{sweep_axis_label(k)} = {lab(v)}' for k, v in sel.items())})" if sel else "")
    fig.suptitle(title)
    return _finish(fig, path)


def write_sweep(results, ds, spec, out: Path) -> dict[str, Path]:
    out = Path(out)
    _save_netcdf(ds, out / "sweep.nc")
    _write_csv(sweep_frame(results, spec), out / "sweep.csv", float_format="%.9g")
    figure_sweep(ds, out / "figure_sweep.png")
    return {"sweep_nc": out / "sweep.nc", "sweep_csv": out / "sweep.csv", "figure": out / "figure_sweep.png"}
