"""Output of a design sweep: sweep.nc, sweep.csv, the sweep figure and, with a ``[capture]``
table, the figure of the catch per case and the warnings of the cases over T_max."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..ground.files import save_netcdf, write_csv
from ..analyses.sweep import CAPTURE_METRICS
from .figures import finish, styled, subplots
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    import pandas as pd
    import xarray as xr
    from matplotlib.figure import Figure

    from ..analyses.sweep import SweepSpec

__all__ = ["sweep_frame", "sweep_axis_label", "figure_sweep", "figure_sweep_capture", "capture_warnings",
           "write_sweep", "OPTIMUM_PANELS", "CAPTURE_PANELS"]

# the catch's text next to its metrics in sweep.csv (a [capture] table): why not captured, why over T_max, the
# cable engine that computed it
_CAPTURE_TEXT = ("capture_reason", "capture_tension_reason", "capture_engine")


def sweep_frame(results: list[dict], spec: SweepSpec) -> pd.DataFrame:
    """One row per case: its swept values, status, the optimum's fields (and the mission's success
    rate, the catch's :data:`aircdpr.analyses.sweep.CAPTURE_METRICS` and reasons when computed) and the
    error (empty when ok)."""
    import pandas as pd
    from ..analyses.design import Design
    fields = list(Design.COLUMNS)
    if spec.compute["mission"]:
        fields.append("mission_success_rate")
    capture = spec.compute.get("capture") is not None
    if capture:
        fields += list(CAPTURE_METRICS)
    rows = []
    for r in results:
        row = {k.replace(".", "_"): (json.dumps(v) if isinstance(v, (list, dict)) else v) for k, v in r["case"].items()}
        row["status"] = r["status"]
        res = r.get("result") or {}
        row.update({k: np.nan if res.get(k) is None else res[k] for k in fields})
        if capture:
            row.update({k: res.get(k) or "" for k in _CAPTURE_TEXT})
        row["error"] = r.get("error") or ""
        rows.append(row)
    return pd.DataFrame(rows)


def capture_warnings(results: list[dict]) -> list[str]:
    """What ``aircdpr capture`` warns of, per case of a ``[capture]`` sweep: a line for each catch
    over T_max and for each that did not capture, 'case k (its swept values): the reason' (k counts
    from 1, as the rows of sweep.csv)."""
    out = []
    for k, r in enumerate(results, 1):
        res = r.get("result") or {}
        if r["status"] != "ok":
            continue
        where = f"case {k} (" + ", ".join(f"{name} = {json.dumps(v)}" for name, v in r["case"].items()) + ")"
        if res.get("over_tension_limit"):
            out.append(f"{where}: {res.get('capture_tension_reason') or 'the peak tension exceeds T_max'}")
        if res.get("captured") == 0:
            out.append(f"{where}: not captured: {res.get('capture_reason') or ''}")
    return out


_SWEEP_NAMES = {"robot_pb_m": "|PB|", "air_speed_mps": "airspeed v", "air_altitude_m": "altitude",
                "cable_diameter_m": "cable diameter D", "robot_span_x_m": "d1", "robot_span_y_m": "d2"}
_UNITS = (("_N_per_m", "N/m"), ("_kg_m3", "kg/m^3"), ("_kg", "kg"), ("_mps2", "m/s^2"), ("_mps", "m/s"), ("_Pa", "Pa"),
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


# the panels of the two sweep figures: (sweep.nc variable, panel title)
OPTIMUM_PANELS = (("objective", "OBJ"), ("ctll_N", "optimal CTLL (N)"), ("cx_m", "optimal c_x (m)"),
                  ("cz_m", "optimal c_z (m)"), ("E_m", "E (m)"), ("P_W", "P (W)"))
CAPTURE_PANELS = (("captured", "captured (1 yes, 0 no)"), ("peak_rope_force_N", "peak rope force (N)"),
                  ("peak_tension_N", "peak cable tension (N)"), ("over_tension_limit", "over T_max (1 yes, 0 no)"),
                  ("max_excursion_m", "largest excursion of P (m)"),
                  ("settle_time_s", "settle time (s; blank: not within the run)"))


@styled
def _figure_panels(ds, panels, title: str, path: Path | None):
    """Six variables of the sweep against the swept parameters: lines for one axis, heat maps for
    two (further axes fixed at their first value)."""
    dims = list(ds[panels[0][0]].dims)
    sel = {d: ds[d].values[0] for d in dims[2:]}

    def lab(a):
        return f"{a:g}" if isinstance(a, (int, float, np.integer, np.floating)) else str(a)
    sub = ds.sel(sel) if sel else ds
    fig, axes = subplots(2, 3, figsize=(11, 6.4), layout="constrained")
    for ax, (f, label) in zip(axes.ravel(), panels):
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
                    if np.isfinite(v[i, j]):
                        ax.text(j, i, f"{v[i, j]:.3g}", ha="center", va="center", fontsize=8,
                                color=_text_colour(im.cmap(im.norm(v[i, j]))))
            fig.colorbar(im, ax=ax)
            ax.grid(False)
        if not np.isfinite(v).any():  # e.g. no catch settled within its run
            ax.text(0.5, 0.5, "no case has a value", transform=ax.transAxes, ha="center", va="center")
        ax.set_title(label)
    fig.suptitle(title + (f" ({', '.join(f'{sweep_axis_label(k)} = {lab(v)}' for k, v in sel.items())})"
                          if sel else ""))
    return finish(fig, path)


def figure_sweep(ds: xr.Dataset, path: Path | None) -> Figure | None:
    """The optimum against the swept parameters (:data:`OPTIMUM_PANELS`)."""
    return _figure_panels(ds, OPTIMUM_PANELS, "Optimum across the sweep", path)


def figure_sweep_capture(ds: xr.Dataset, path: Path | None) -> Figure | None:
    """The catch of a ``[capture]`` table against the swept parameters (:data:`CAPTURE_PANELS`)."""
    return _figure_panels(ds, CAPTURE_PANELS, "The catch across the sweep", path)


def write_sweep(results: list[dict], ds: xr.Dataset, spec: SweepSpec, out: Path) -> dict[str, Path]:
    """sweep.nc, sweep.csv, figure_sweep.png and, with a ``[capture]`` table, figure_sweep_capture.png."""
    out = Path(out)
    save_netcdf(ds, out / "sweep.nc")
    write_csv(sweep_frame(results, spec), out / "sweep.csv", float_format="%.9g")
    figure_sweep(ds, out / "figure_sweep.png")
    files = {"sweep_nc": out / "sweep.nc", "sweep_csv": out / "sweep.csv", "figure": out / "figure_sweep.png"}
    if spec.compute.get("capture") is not None:
        figure_sweep_capture(ds, out / "figure_sweep_capture.png")
        files["figure_capture"] = out / "figure_sweep_capture.png"
    return files
