"""Figures and files for people: paper-style plots (PNG) and the steps that write them.

This is the top layer: it calls the analysis modules and owns all plotting and file output.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import cable_study  # noqa: E402
from .cable import cable_profile  # noqa: E402
from .params import Params  # noqa: E402

__all__ = ["reproduce_cable", "figure_cable_configurations", "figure_model_comparison", "write_json"]

plt.rcParams.update({"font.family": "serif", "font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
                     "savefig.dpi": 150, "figure.dpi": 100})


def write_json(path: Path, obj) -> None:
    """Write JSON atomically (a temporary file renamed into place)."""
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2, default=_jsonable))
    tmp.replace(path)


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
            env = dataclasses.replace(study.env, weight=np.zeros(3))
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
