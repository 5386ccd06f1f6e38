"""One coupled run's result: the common series and figures (:class:`CaptureResult`), each actor's own
record (:class:`Record`: a scenario's series and figures), the run's figures for capture.json
(:meth:`CaptureResult.summary`), its Dataset for capture.nc (:meth:`CaptureResult.to_xarray`) and the
ring-down analysis of an impulse (:func:`ring_down_frequencies`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    import pandas as pd
    import xarray as xr

    from .fidelity import Fidelity
    from .margins import Margins

from ...ground.names import annotate
from ...ground.results import Result

__all__ = ["CaptureResult", "Record", "ring_down_frequencies", "SLACK_N"]

SLACK_N = 1.0  # a cable end below this tension is slack (the summary's slack time, the margins' slack limit)


class Record:
    """What one actor of the loop recorded (a frozen dataclass subclass with a ``key``): the result
    gives it as an attribute of that name (``result.catch``; None when the run has no such record),
    and its fields too (``result.rope_force_N``: no two kinds share a field name).

    A record writes its own part of capture.json (:meth:`summary`; :meth:`absent_summary`: the keys
    every capture.json carries, null, when the run has none) at ``summary_slot`` of the common keys
    (0 after ``inertia_kg_m2``, 1 after ``max_excursion_m``, 2 after ``settle_time_s``, 3 at the
    end), and its own part of capture.nc (:meth:`add_to`). Subclassing registers the kind."""

    key: ClassVar[str] = ""
    summary_slot: ClassVar[int] = 3
    _kinds: ClassVar[dict[str, type]] = {}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.key:
            Record._kinds[cls.key] = cls

    @classmethod
    def kinds(cls) -> dict[str, type]:
        """Every registered record kind by its key, in the order they were defined."""
        return dict(Record._kinds)

    @classmethod
    def absent_summary(cls) -> dict:
        return {}

    def summary(self, result: "CaptureResult", settle_band_m: float) -> dict:
        return {}

    def add_to(self, ds: xr.Dataset, result: "CaptureResult") -> None:
        """Add this record's variables and attributes to the run's Dataset ``ds``."""


def _floats(v) -> list[float] | None:
    return None if v is None else list(map(float, v))


@dataclass(frozen=True, repr=False)
class CaptureResult(Result):
    """One coupled simulation; time 0 is the release of the rod (after ``settle_s`` with B held).

    time_s (n,); P_m (n, 3) end-effector, body frame; tension_A_N, tension_B_N (n, 4) drive-end and
    rod-end tensions (the cable engine's end loads); L0_m (n, 4) unstretched lengths as the engine has
    them; reel_speed_mps (n, 4) commanded reel speed from each sample to the next (reeling in > 0);
    winch_power_W (n, 4) drive power tension_A x reel speed (Eq. 12); success, reason ('' if the run
    ended); the numerics (``engine_dt_s`` the engine's own step) and provenance (``engine_version``,
    ``engine`` the cable engine's name (``capture.engine``), ``cable_engine`` what computed the cables,
    ``engine_time_s`` the wall time in the engine);
    ``records`` each actor's own record (:class:`Record`), also by key: ``result.impulse``,
    ``result.catch``, ``result.path``, ``result.energy`` (None when absent), and their fields through
    the result (``result.rope_force_N``, ``result.P_command_m``, ...: None when absent); static_P_m (3,) the
    static pose the run should settle at (None if not computed; for a catch, the pose holding the UAV's
    load if it was captured; for a move or track, that of the final feed-forward commands) and
    static_tension_B_N (4,) its rod-end tensions; ``tension_limit_N`` T_max, ``breaking_strength_N``;
    ``point_m``, ``ctll_N`` the commanded point and CTLL; cable_force_B_N (n, 3) the four cables' force
    on B; rod_length_series_m (n,) the telescopic rod's length |OP|; cable_nodes_m (m, 4, nodes, 3)
    the cables' node positions (body frame, from A to B) at the samples ``node_sample_index`` (m,):
    snapshots evenly spread over the run (the frames of the animation), for drawing the cables' shape;
    ``margins`` every limit's margin and the binding one (:class:`~aircdpr.analyses.dynamics.margins.Margins`;
    None: not computed, e.g. a bare :func:`~aircdpr.analyses.dynamics.loop.simulate`); ``fidelity`` a quasi-static
    run's range of validity (:class:`~aircdpr.analyses.dynamics.fidelity.Fidelity`; None: another engine's run).
    """

    scenario: str
    time_s: np.ndarray
    P_m: np.ndarray
    tension_A_N: np.ndarray
    tension_B_N: np.ndarray
    L0_m: np.ndarray
    reel_speed_mps: np.ndarray
    winch_power_W: np.ndarray
    success: bool
    reason: str
    rod_length_m: float
    inertia_kg_m2: float
    segments: int
    coupling_dt_s: float
    engine_dt_s: float
    settle_s: float
    engine_version: str
    wall_time_s: float
    engine_time_s: float
    cable_engine: str = ""
    records: tuple = ()
    engine: str = ""
    static_P_m: np.ndarray | None = None
    static_tension_B_N: np.ndarray | None = None
    tension_limit_N: float = np.inf
    point_m: np.ndarray | None = None
    ctll_N: float | None = None
    breaking_strength_N: float = np.inf
    cable_force_B_N: np.ndarray | None = None
    rod_length_series_m: np.ndarray | None = None
    node_sample_index: np.ndarray | None = None
    cable_nodes_m: np.ndarray | None = None
    margins: Margins | None = None
    fidelity: Fidelity | None = None

    def __getattr__(self, name: str):
        """A record by its key (``result.catch``), or a field of a record kind through the result
        (``result.rope_force_N`` is ``result.catch.rope_force_N``): None if the run has no such record."""
        if name.startswith("_") or name == "records":  # not a record (and no recursion while unpickling)
            raise AttributeError(name)
        kinds = Record.kinds()
        kind = kinds.get(name)
        if kind is not None:
            return next((r for r in self.records if isinstance(r, kind)), None)
        for key, kind in kinds.items():
            if name in {f.name for f in dataclasses.fields(kind)}:
                record = getattr(self, key)
                return None if record is None else getattr(record, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def nodes_at(self, k: int) -> np.ndarray | None:
        """(4, nodes, 3) the cables' node positions [m, body frame] at the snapshot nearest to
        sample ``k`` (None when none were kept), from the drive end A (node 0) to B."""
        if self.cable_nodes_m is None or len(self.node_sample_index) == 0:
            return None
        return self.cable_nodes_m[int(np.argmin(np.abs(self.node_sample_index - k)))]

    def tension_check(self) -> tuple[bool, str]:
        """(passed, reason): True when the peak end tension stays within T_max (``tension_limit_N``);
        False with where and when it exceeds it ('' when it passes)."""
        ends = np.maximum(self.tension_A_N, self.tension_B_N)
        k, c = np.unravel_index(np.argmax(ends), ends.shape)
        peak = float(ends[k, c])
        if not peak > self.tension_limit_N:
            return True, ""
        why = "breaking strength" if peak > self.breaking_strength_N else "T_max"
        return False, (f"peak tension {peak:.1f} N on cable {c + 1} at t = {self.time_s[k]:.4g} s exceeds "
                      f"T_max = {self.tension_limit_N:.1f} N" + (f" and the {why} {self.breaking_strength_N:.1f} N"
                                                                  if why == "breaking strength" else ""))

    def _slot(self, slot: int, settle_band_m: float) -> dict:
        """The records' parts of capture.json at ``slot`` (an absent kind: its null keys)."""
        out = {}
        for key, kind in Record.kinds().items():
            if kind.summary_slot == slot:
                rec = getattr(self, key)
                out.update(kind.absent_summary() if rec is None else rec.summary(self, settle_band_m))
        return out

    def summary(self, settle_band_m: float = 0.01, slack_N: float = SLACK_N) -> dict:
        """The run's figures (the keys of capture.json): peak and least end tension (and which
        cable), when a cable first went slack (an end tension below ``slack_N``), the largest
        excursion of P from its pose at the release, the closest approach of P to the platform plane
        z = 0, the settle time (after which P stays within ``settle_band_m`` of the static pose),
        the peak total winch power, and each record's own. Units in the names; None where a figure
        does not exist."""
        if not self.time_s.size:
            raise ValueError(f"summary: the run recorded nothing ({self.reason})")
        ends = np.maximum(self.tension_A_N, self.tension_B_N)
        k, c = np.unravel_index(np.argmax(ends), ends.shape)
        low = np.minimum(self.tension_A_N, self.tension_B_N)
        slack = np.nonzero((low < slack_N).any(1))[0]
        within, why = self.tension_check()
        over = not within
        out = {"scenario": self.scenario, "success": self.success, "reason": self.reason,
               "point_m": _floats(self.point_m), "ctll_N": self.ctll_N, "duration_s": float(self.time_s[-1]),
               "segments": self.segments, "dt_s": self.coupling_dt_s, "moordyn_dt_s": self.engine_dt_s,
               "settle_s": self.settle_s, "rod_length_m": self.rod_length_m, "inertia_kg_m2": self.inertia_kg_m2}
        out.update(self._slot(0, settle_band_m))
        out.update({"static_P_m": _floats(self.static_P_m), "final_P_m": _floats(self.P_m[-1]),
                    "peak_tension_N": float(ends[k, c]), "peak_tension_cable": int(c) + 1,
                    "peak_tension_time_s": float(self.time_s[k]), "tension_limit_N": float(self.tension_limit_N),
                    "over_tension_limit": over, "tension_reason": why,
                    "breaking_strength_N": float(self.breaking_strength_N),
                    "broken": bool(ends[k, c] > self.breaking_strength_N), "min_tension_N": float(low.min()),
                    "slack_N": float(slack_N), "settle_band_m": float(settle_band_m),
                    "slack_time_s": float(self.time_s[slack[0]]) if slack.size else None,
                    "min_clearance_m": float(self.P_m[:, 2].min()),
                    "peak_winch_power_W": float(self.winch_power_W.sum(1).max()),
                    "engine": self.engine, "cable_engine": self.cable_engine, "moordyn_version": self.engine_version, "wall_time_s": self.wall_time_s,
                    "moordyn_time_s": self.engine_time_s,
                    "max_excursion_m": float(np.linalg.norm(self.P_m - self.P_m[0], axis=1).max())})
        out.update(self._slot(1, settle_band_m))
        if self.static_P_m is not None:
            out["settle_time_s"] = self.stays_within(self.static_P_m, settle_band_m)
        out.update(self._slot(2, settle_band_m))
        if self.rod_length_series_m is not None:
            out["final_rod_length_m"] = float(self.rod_length_series_m[-1])
        out.update(self._slot(3, settle_band_m))
        if self.margins is not None:
            out.update(self.margins.summary())
        if self.fidelity is not None:
            out.update(self.fidelity.summary())
        return out

    def stays_within(self, target: np.ndarray, band_m: float) -> float | None:
        """The time after which P stays within ``band_m`` of ``target`` (None: it does not by the end)."""
        outside = np.nonzero(np.linalg.norm(self.P_m - target, axis=1) > band_m)[0]
        return 0.0 if not outside.size else None if outside[-1] == len(self.P_m) - 1 \
            else float(self.time_s[outside[-1] + 1])

    def headline(self) -> dict:
        out = {"scenario": self.scenario, "duration_s": float(self.time_s[-1]) if self.time_s.size else 0.0,
               "point_m": self.point_m, "ctll_N": self.ctll_N, "segments": self.segments}
        if self.time_s.size:
            out.update({"peak_tension_N": float(np.maximum(self.tension_A_N, self.tension_B_N).max()),
                        "tension_limit_N": float(self.tension_limit_N),
                        "max_excursion_m": float(np.linalg.norm(self.P_m - self.P_m[0], axis=1).max())})
        if self.catch is not None:
            out["captured"] = bool(self.catch.captured)
        if self.margins is not None:
            out.update({"binding_margin": self.margins.binding_margin, "holds": self.margins.holds})
        out["engine"], out["cable_engine"] = self.engine, self.cable_engine
        return out

    def sizes(self) -> dict:
        return {"time_s": self.time_s.shape, "records": (len(self.records),)}

    def to_frame(self) -> pd.DataFrame:
        """One row per sample: time_s, P_m (x, y, z) and each cable's series of :meth:`to_xarray`
        (``tension_A_N_1`` ... ``_4``), the records' own series not included."""
        import pandas as pd
        cols = {"time_s": self.time_s}
        cols.update({f"P_m_{a}": self.P_m[:, i] for i, a in enumerate("xyz")})
        for name in ("tension_A_N", "tension_B_N", "L0_m", "reel_speed_mps", "winch_power_W"):
            cols.update({f"{name}_{c + 1}": getattr(self, name)[:, c] for c in range(4)})
        if self.rod_length_series_m is not None:
            cols["rod_length_series_m"] = self.rod_length_series_m
        return pd.DataFrame(cols)

    def to_xarray(self) -> xr.Dataset:
        """The run as an :class:`xarray.Dataset` (units and provenance in the attributes)."""
        import xarray as xr

        def per_cable(v, units, name):
            return ("time_s", "cable"), v, {"units": units, "long_name": name}

        ds = xr.Dataset(
            {"P_m": (("time_s", "axis"), self.P_m, {"units": "m", "long_name": "end-effector P, body frame"}),
             "tension_A_N": per_cable(self.tension_A_N, "N", "drive-end tension"),
             "tension_B_N": per_cable(self.tension_B_N, "N", "rod-end tension"),
             "L0_m": per_cable(self.L0_m, "m", "unstretched cable length"),
             "reel_speed_mps": per_cable(self.reel_speed_mps, "m/s", "reel speed, reeling in positive"),
             "winch_power_W": per_cable(self.winch_power_W, "W", "drive power, drive-end tension x reel speed")},
            coords={"time_s": ("time_s", self.time_s, {"units": "s", "long_name": "time after the release"}),
                    "axis": ["x", "y", "z"], "cable": np.arange(1, 5)})
        ds.attrs.update({
            "scenario": self.scenario, "success": int(self.success), "reason": self.reason,
            "rod_length_m": self.rod_length_m, "inertia_kg_m2": self.inertia_kg_m2, "segments": self.segments,
            "coupling_dt_s": self.coupling_dt_s, "moordyn_dt_s": self.engine_dt_s, "settle_s": self.settle_s,
            "moordyn_version": self.engine_version, "wall_time_s": self.wall_time_s,
            "moordyn_time_s": self.engine_time_s, "tension_limit_N": float(self.tension_limit_N),
            "engine": self.engine, "cable_engine": f"{self.cable_engine}; rod: symplectic Euler about O",
            "breaking_strength_N": float(self.breaking_strength_N)})
        if self.cable_force_B_N is not None:
            ds["cable_force_B_N"] = (("time_s", "axis"), self.cable_force_B_N,
                                     {"units": "N", "long_name": "the four cables' force on B, body frame"})
        if self.rod_length_series_m is not None:
            ds["rod_length_series_m"] = ("time_s", self.rod_length_series_m,
                                         {"units": "m", "long_name": "telescopic rod length |OP|"})
        if self.cable_nodes_m is not None:
            ds = ds.assign_coords(snapshot_time_s=("snapshot", self.time_s[self.node_sample_index],
                                                   {"units": "s", "long_name": "time of a cable-shape snapshot"}))
            ds["cable_nodes_m"] = (("snapshot", "cable", "node", "axis"), self.cable_nodes_m,
                                   {"units": "m", "long_name": "MoorDyn's cable node positions, body frame, "
                                                               "node 0 at the drive end A"})
        for rec in self.records:
            rec.add_to(ds, self)
        if self.margins is not None:
            ds["joint_load_N"] = (("time_s", "axis"), self.margins.joint_load_N)  # units, name: the table
            ds.attrs.update({k: ("" if v is None else v if not isinstance(v, bool) else int(v))
                             for k, v in self.margins.summary().items() if not isinstance(v, list)})
        if self.fidelity is not None:
            ds.attrs.update({k: int(v) if isinstance(v, bool) else v for k, v in self.fidelity.summary().items()})
        annotate(ds)  # the table's units and long names (aircdpr.ground.names)
        if self.point_m is not None:
            ds.attrs.update({"point_m": _floats(self.point_m), "ctll_N": float(self.ctll_N)})
        if self.static_P_m is not None:
            ds.attrs["static_P_m"] = _floats(self.static_P_m)  # the held static pose
            ds.attrs["static_tension_B_N"] = _floats(self.static_tension_B_N)
        return ds


def ring_down_frequencies(result: CaptureResult, E: np.ndarray, after_s: float | None = None) -> np.ndarray:
    """Dominant frequency [Hz] of P's motion along each row of E (k, 3) after the impulse (or after
    ``after_s``): the FFT peak (Hann window, zero-padded x16, parabolic interpolation), refined by a
    least-squares fit of one damped sinusoid."""
    from scipy.optimize import curve_fit

    t0 = result.impulse.impulse_time_s if after_s is None else after_s
    sel = result.time_s > t0 + 0.5 * result.coupling_dt_s
    t = result.time_s[sel] - result.time_s[sel][0]
    out = []
    for e in np.atleast_2d(E):
        x = result.P_m[sel] @ e
        x = x - x[len(x) // 2:].mean()
        n = len(x)
        nfft = 16 * int(2 ** np.ceil(np.log2(n)))
        spec = np.abs(np.fft.rfft(x * np.hanning(n), nfft))
        spec[0] = 0.0
        i = int(np.argmax(spec))
        if 0 < i < len(spec) - 1:
            a, b, c = np.log(spec[i - 1:i + 2] + 1e-300)
            i = i + 0.5 * (a - c) / (a - 2 * b + c)
        f0 = i / (nfft * result.coupling_dt_s)

        def ring(tt, A, zeta_w, f, ph, c0):
            return A * np.exp(-zeta_w * tt) * np.cos(2 * np.pi * f * tt + ph) + c0

        A0 = np.abs(x).max()
        try:
            p, _ = curve_fit(ring, t, x, p0=[A0, 1.0, f0, 0.0, 0.0], maxfev=20000)
            f = abs(p[2]) if abs(abs(p[2]) - f0) < 0.2 * f0 else f0  # keep the FFT peak if the fit wandered
        except RuntimeError:
            f = f0
        out.append(f)
    return np.array(out)
