"""The one result protocol of the package: what every result class offers, written once.

A *result* is what an analysis returns to its caller (the list is :data:`RESULT_CLASSES`):

* ``success`` -- one bool: did the whole computation succeed (per-point detail stays in named
  arrays: ``valid``, ``converged``, ``feasible``, ``inside``, ``point_success``);
* ``reason`` -- one str, '' on success, else why not (:func:`failure_summary` sums per-point
  reasons up);
* ``.to_frame()`` -- a pandas DataFrame, ``.to_xarray()`` -- an xarray Dataset;
* ``repr`` -- one screen (:data:`REPR_MAX_LINES` lines, :data:`REPR_MAX_CHARS` characters at most):
  the type, success, reason, the sizes and a few headline numbers, never the arrays; ``_repr_html_``
  the same as a small HTML table (notebooks);
* ``.plot(**options)`` -- a matplotlib ``Figure`` drawn by the output wing
  (:mod:`aircdpr.ground.plotting` finds the wing's function for the result's type).

The per-point *records* of the kernels (:data:`RECORD_CLASSES`: one inverse cable problem, one
forward statics, one tension distribution, the capacity margins, the modes) carry the same
``success``/``reason``/``to_frame``/``to_xarray``/``repr``; they have no figure of their own (the
output wing draws the analyses' results they are parts of), so their ``plot`` says which to plot.
"""

from __future__ import annotations

import dataclasses
import html

import numpy as np

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them)
    import pandas as pd
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = ["Result", "PerPoint", "failure_summary", "frame_dataset", "RESULT_CLASSES", "RECORD_CLASSES", "REPR_MAX_LINES", "REPR_MAX_CHARS"]

REPR_MAX_LINES = 20  # one screen of a terminal or a notebook cell
REPR_MAX_CHARS = 2000
_REASON_CHARS = 300  # a reason longer than this is cut in the repr (the attribute keeps it whole)

# Every result class, by module and name (the test walks them; the namespace ``aircdpr`` exports them):
RESULT_CLASSES = {
    "aircdpr.analyses.workspace": ("WorkspaceMap", "PointResult"),
    "aircdpr.analyses.reference": ("ReferenceSweep",),
    "aircdpr.analyses.optimizers": ("DesignResult",),
    "aircdpr.analyses.approximation": ("ApproximationCost",),
    "aircdpr.analyses.holding": ("HoldingResult",),
    "aircdpr.analyses.mission": ("MissionResult",),
    "aircdpr.analyses.dynamics.result": ("CaptureResult",),
}
RECORD_CLASSES = {
    "aircdpr.kernels.cable": ("CableSolution",),
    "aircdpr.kernels.statics": ("TensionDistribution", "ForwardResult"),
    "aircdpr.kernels.capacity": ("CapacityResult",),
    "aircdpr.kernels.rod": ("ModesResult",),
}


def failure_summary(ok: np.ndarray, reasons: np.ndarray, noun: str = "points") -> str:
    """'' if every ``ok``, the one reason if there is one row, else e.g. '12 of 21888 points failed:
    infeasible: ... (10); ... (2)' (the reasons of the failed rows, most frequent first)."""
    ok = np.asarray(ok, bool).ravel()
    if ok.all():
        return ""
    reasons = np.asarray(reasons, object).ravel()
    if ok.size == 1:
        return str(reasons[0])
    names, counts = np.unique(reasons[~ok].astype(str), return_counts=True)
    order = np.argsort(-counts, kind="stable")
    return f"{int((~ok).sum())} of {ok.size} {noun} failed: " + "; ".join(f"{names[k]} ({counts[k]})" for k in order)


def frame_dataset(frame: pd.DataFrame, dim: str = "row", attrs: dict | None = None) -> xr.Dataset:
    """A pandas DataFrame as an xarray Dataset: one variable per column along ``dim`` (text columns as str)."""
    import xarray as xr
    data = {}
    for c in frame.columns:
        v = frame[c].to_numpy()
        data[str(c)] = (dim, v.astype(str) if v.dtype == object else v)
    from .names import annotate
    return annotate(xr.Dataset(data, attrs=dict(attrs or {})))


def _fmt(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.6g}"
    if isinstance(v, np.ndarray):
        return f"array{v.shape}" if v.size > 6 else np.array2string(v, precision=4, separator=", ")
    text = str(v)
    return text if len(text) <= 80 else text[:77] + "..."


class Result:
    """The shared part of every result (see the module docstring). A result class derives from it
    (its dataclass with ``repr=False``, so the repr below is kept), has ``success`` and ``reason``,
    and overrides :meth:`headline` (a few numbers) and, where it has better ones, :meth:`sizes`,
    :meth:`to_frame` and :meth:`to_xarray` (the defaults: one row per entry of the leading axis of
    its array fields)."""

    def headline(self) -> dict:
        """A few numbers that say what the result is (the repr shows them)."""
        return {}

    def sizes(self) -> dict:
        """{name: shape} of the array fields (the repr shows them, never the arrays)."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                out[f.name] = v.shape
        return out

    def _array_columns(self) -> dict:
        """{column: (n,) values} of the array fields sharing the leading length n (the first's)."""
        cols, n = {}, None
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, np.ndarray) or v.ndim == 0:
                continue
            n = v.shape[0] if n is None else n
            if v.shape[0] != n:
                continue
            flat = v.reshape(n, -1)
            if flat.shape[1] == 1 and v.ndim == 1:
                cols[f.name] = v
            else:
                idx = np.stack(np.unravel_index(np.arange(flat.shape[1]), v.shape[1:]), -1) + 1
                for j in range(flat.shape[1]):
                    cols[f"{f.name}_{'_'.join(map(str, idx[j]))}"] = flat[:, j]
        return cols

    def to_frame(self) -> pd.DataFrame:
        """One row per entry of the leading axis of the array fields (a (n, k) field: k columns)."""
        import pandas as pd
        return pd.DataFrame(self._array_columns())

    def to_xarray(self) -> xr.Dataset:
        """The array fields as an xarray Dataset over their leading axis ``row`` (other axes their own)."""
        import xarray as xr
        data = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray) and v.ndim >= 1:
                data[f.name] = (("row",) + tuple(f"{f.name}_axis{i}" for i in range(1, v.ndim)),
                                v.astype(str) if v.dtype == object else v)
        return xr.Dataset(data, attrs={"success": int(self.success), "reason": self.reason})

    def _lines(self) -> list[tuple[str, str]]:
        reason = self.reason if len(self.reason) <= _REASON_CHARS else self.reason[:_REASON_CHARS - 3] + "..."
        rows = [("success", str(bool(self.success))), ("reason", repr(reason))]
        sizes = ", ".join(f"{k} {'x'.join(map(str, s)) if s else 'scalar'}" for k, s in self.sizes().items())
        if sizes:
            rows.append(("sizes", sizes if len(sizes) <= 160 else sizes[:157] + "..."))
        rows += [(k, _fmt(v)) for k, v in self.headline().items()]
        return rows[:REPR_MAX_LINES - 1]

    def __repr__(self) -> str:
        text = "\n".join([f"{type(self).__name__}"] + [f"  {k}: {v}" for k, v in self._lines()])
        return text if len(text) <= REPR_MAX_CHARS else text[:REPR_MAX_CHARS - 3] + "..."

    def _repr_html_(self) -> str:
        rows = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>"
                       f"{html.escape(v)}</td></tr>" for k, v in self._lines())
        return f"<b>{html.escape(type(self).__name__)}</b><table>{rows}</table>"

    def plot(self, **options: Any) -> Figure:
        """A matplotlib ``Figure`` of this result, drawn by the output wing (:mod:`aircdpr.ground.plotting`)."""
        from .plotting import plot
        return plot(self, **options)


class PerPoint(Result):
    """A result over points (rows, cables, levels): ``success`` is the all() of its per-point flag
    array and ``reason`` sums its per-point reasons up; :attr:`POINT_FLAGS` names them (flag array,
    reasons array, what a row is called in the reason)."""

    POINT_FLAGS = ("valid", "reasons", "points")

    @property
    def success(self) -> bool:
        return bool(np.all(getattr(self, self.POINT_FLAGS[0])))

    @property
    def reason(self) -> str:
        flag, reasons, noun = self.POINT_FLAGS
        return failure_summary(getattr(self, flag), getattr(self, reasons), noun)

    def take(self, i: int) -> "PerPoint":
        """The result of point i alone (every per-point array at rows [i:i+1], per-point results within too)."""
        n = len(getattr(self, self.POINT_FLAGS[0]))
        rows = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, PerPoint):
                rows[f.name] = v.take(i)
            elif isinstance(v, np.ndarray) and v.ndim and v.shape[0] == n:
                rows[f.name] = v[i:i + 1]
        return dataclasses.replace(self, **rows)
