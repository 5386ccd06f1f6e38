"""Output of the holding study (:mod:`aircdpr.holding`): its tables, the held maps as NetCDF, the
stiffness / frequency / capacity maps on Figure 12's sections, stiffness vs CTLL at C1-C3, and
holding.json saying how they were computed."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..files import save_netcdf, write_csv, write_json
from .figures import finish, styled, subplots
from .maps import figure_map

__all__ = ["FILES", "figure_stiffness_vs_ctll", "write_holding_maps", "write_holding"]

FILES = {"summary": "holding.csv", "designs": "holding_designs.csv", "reference": "holding_reference.csv",
         "optimum": "holding_optimum.csv", "maps": "holding_maps.nc", "json": "holding.json",
         "figure_stiffness": "figure_stiffness.png", "figure_frequency": "figure_frequency.png",
         "figure_capacity": "figure_capacity.png", "figure_stiffness_ctll": "figure_stiffness_ctll.png"}


def write_holding_maps(results, out: Path, subtitle: str) -> dict[str, Path]:
    """The stiffness, first-frequency and capacity-margin maps of ``results`` (a WorkspaceMap, or
    its levels) on the z-sections of Figure 12: figure_stiffness.png, figure_frequency.png,
    figure_capacity.png."""
    out = Path(out)
    paths = {k: out / FILES[k] for k in ("figure_stiffness", "figure_frequency", "figure_capacity")}
    figure_map(results, "stiffness_min_N_per_m", paths["figure_stiffness"], "smallest stiffness (N/m)",
               f"Smallest end-effector stiffness normal to the rod\n({subtitle})")
    figure_map(results, "f1_Hz", paths["figure_frequency"], "f1 (Hz)",
               f"First natural frequency of the rod + masses at P about O\n({subtitle})")
    figure_map(results, "capacity_margin_N", paths["figure_capacity"], "capacity margin (N)",
               f"Capacity margin, tensions in [CTLL, T_max] (< 0: the load cannot be held)\n({subtitle})",
               cmap="RdBu", symmetric=True)
    return paths


@styled
def figure_stiffness_vs_ctll(rows, path: Path | None, uav_mass_kg: float | None = None):
    """(a) smallest stiffness and (b) first frequency (free and with the UAV's mass) vs CTLL at the
    reference points, beside Figure 13. ``rows``: dicts point, ctll_N, stiffness_min_N_per_m, f1_Hz,
    f1_held_Hz (:attr:`aircdpr.holding.HoldingResult.reference`)."""
    fig, (a, b) = subplots(1, 2, figsize=(9.0, 3.6), layout="constrained")
    points = list(dict.fromkeys(r["point"] for r in rows))
    for k, name in enumerate(points):
        sel = [r for r in rows if r["point"] == name]
        c = np.array([r["ctll_N"] for r in sel])
        color = f"C{k}"
        a.plot(c, [r["stiffness_min_N_per_m"] for r in sel], "-o", ms=3, color=color, label=name)
        b.plot(c, [r["f1_Hz"] for r in sel], "-o", ms=3, color=color, label=f"{name}")
        b.plot(c, [r["f1_held_Hz"] for r in sel], "--", color=color,
               label=f"{name}, UAV held" + (f" ({uav_mass_kg:g} kg)" if uav_mass_kg is not None else ""))
    a.set_xlabel("CTLL (N)")
    a.set_ylabel("smallest stiffness (N/m)")
    a.set_title("(a) stiffness normal to the rod")
    b.set_xlabel("CTLL (N)")
    b.set_ylabel("f1 (Hz)")
    b.set_title("(b) first natural frequency")
    a.legend(fontsize=7)
    b.legend(fontsize=7, ncol=2)
    return finish(fig, path)


def write_holding(study, out: Path) -> dict[str, Path]:
    """Write the files of a :class:`~aircdpr.holding.HoldingResult` into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {k: out / v for k, v in FILES.items()}
    write_csv(study.to_frame(), paths["summary"], float_format="%.9g")
    write_csv(study.designs_frame(), paths["designs"], float_format="%.9g")
    write_csv(study.reference_frame(), paths["reference"], float_format="%.9g")
    write_csv(study.optimum_frame(), paths["optimum"], float_format="%.9g")
    save_netcdf(study.held.to_xarray(), paths["maps"])
    F = ", ".join(f"{v:.4g}" for v in study.uav_load_N)
    write_holding_maps(study.held, out, f"holding the UAV: F_P = ({F}) N, {study.uav_mass_kg:g} kg at P; "
                                        f"T_max {study.tension_limit_N:g} N")
    figure_stiffness_vs_ctll(study.reference, paths["figure_stiffness_ctll"], study.uav_mass_kg)
    prov = study.held.provenance()
    write_json(paths["json"], {
        "what": "the robot holding the [uav] UAV where it waits: the commanded lengths are the free ones, the UAV's "
                "load F_P acts at P and its mass joins the end-effector's in the natural frequencies",
        "success": study.success, "reason": study.reason,
        "uav_load_N": study.uav_load_N, "uav_mass_kg": study.uav_mass_kg, "tension_limit_N": study.tension_limit_N,
        "compared_levels_N": list(study.held.ctll_levels_N),
        "optimum": study.optimum.to_dict(split_center=False),
        "constrained_optimum": None if study.constrained is None else study.constrained.to_dict(split_center=False),
        "optimum_moves_under_the_capacity_constraint": study.optimum_moves,
        "cable_model": prov["cable_model"], "inverse_mode": prov["inverse_mode"],
        "params_sha256": prov["params_sha256"], "preset": prov["preset"],
        "files": {v: k for k, v in FILES.items() if k != "json"},
    })
    return paths
