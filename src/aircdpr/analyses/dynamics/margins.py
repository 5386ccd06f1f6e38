"""Margins of one coupled run: how far each limit the catch must respect stayed from being reached,
and the binding one (:func:`capture_margins`, :class:`Margins`).

Every margin is the run's worst value against its limit, signed (>= 0: within the limit), in its own unit
and as a fraction of its scale, so that margins of different kinds compare:

=====================  =================================================  ===========================
margin                 value                                              fraction of
=====================  =================================================  ===========================
``tension``            T_max - peak end tension                           T_max
``breaking``           breaking strength - peak end tension               the breaking strength
``slack``              least end tension - ``slack_N``                    T_max
``ctll``               least end tension - CTLL (reported, not a limit)   the CTLL (None if CTLL = 0)
``cable_strike``       least distance UAV-cable - ``strike_clearance_m``  ``strike_clearance_m``
``rod_strike``         least distance UAV-rod - ``strike_clearance_m``    ``strike_clearance_m``
``platform``           least P_z - ``platform_clearance_m``               ``platform_clearance_m``
=====================  =================================================  ===========================

The binding margin is the smallest fraction among the limits (every row but ``ctll``: a dynamic tension
below the statics' lower limit is no failure while the cable stays taut); the run holds when it is >= 0.

Distances: the UAV is its c.g. (``uav_cg_m`` when the catch records one, else its hook, the point mass);
a cable is its chord A_i-B at every sample and its MoorDyn nodes at the shape snapshots (the smaller
distance counts: the chord misses the sag, the snapshots the instants between them); the rod is the
segment O-B (the end-effector part B-P carries the rope the hook hangs on). Only samples after the hook's
engagement count (before it the UAV is still flying in).

The joint load at O: Newton's second law for the rod and the end-effector,
F_O = m a_G + m_ee a_P - F_B - F_w - m g - m_ee g - F_rope (m g the rod's weight as the statics have it, ``RodModel.weight_N``), with a_G, a_P
second differences of the c.g. (mu(|OP|) OP, Eq. A1) and of P over the samples, F_B the cables' force on B,
F_w the Appendix A aerodynamic force (A4) at the pose and F_rope the blocking rope's pull, along the rope from
its force point (P, or the sliding hook's place on it). Reported (its peak and when), not a limit: the
parameters give the joint no capacity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...kernels.rod import mu_factor, rod_loads
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    import pandas as pd
    import xarray as xr

    from .model import CaptureModel
    from .result import CaptureResult

__all__ = ["Margins", "MarginLimits", "capture_margins", "segment_distances", "LIMIT_MARGINS"]

LIMIT_MARGINS = ("tension", "breaking", "slack", "cable_strike", "rod_strike", "platform")  # the binding candidates


@dataclass(frozen=True)
class MarginLimits:
    """The limits the margins are measured against: ``tension_limit_N`` T_max, ``breaking_strength_N``,
    ``slack_N`` (a cable end below it is slack), ``ctll_N`` the commanded CTLL, ``strike_clearance_m``
    (``capture.strike_clearance_m``: the least distance from the UAV to a cable or the rod),
    ``platform_clearance_m`` (``capture.platform_clearance_m``: the least P_z, the platform plane z = 0)."""

    tension_limit_N: float
    breaking_strength_N: float
    slack_N: float
    ctll_N: float
    strike_clearance_m: float
    platform_clearance_m: float


@dataclass(frozen=True)
class Margins:
    """The margins of one run (see the module's table): ``value`` name -> the signed margin in its unit
    (N or m), ``fraction`` name -> as a fraction of its scale (None: not defined, e.g. the CTLL margin at
    CTLL 0, the strike margins of a run without a caught UAV), ``at_s`` name -> when the worst value
    occurred; ``binding_margin`` the limit with the smallest fraction, ``holds`` (every limit kept),
    ``binding_reason`` the binding limit's one line (it says how it holds or breaks); the least distance of the UAV to each
    cable ``cable_distance_m`` (4,), to the rod ``rod_distance_m``; the joint load at O
    ``joint_load_N`` (n, 3) and its peak ``peak_joint_load_N`` at ``peak_joint_load_time_s``."""

    value: dict
    fraction: dict
    at_s: dict
    binding_margin: str
    holds: bool
    binding_reason: str
    cable_distance_m: np.ndarray
    rod_distance_m: float | None
    joint_load_N: np.ndarray
    peak_joint_load_N: float
    peak_joint_load_time_s: float

    def summary(self) -> dict:
        """The margins for capture.json: ``margin_<name>`` (unit) and ``margin_<name>_fraction``, the binding
        one, whether the run holds and why, the distances and the joint load's peak."""
        out = {}
        for name, v in self.value.items():
            unit = "m" if name in ("cable_strike", "rod_strike", "platform") else "N"
            out[f"margin_{name}_{unit}"] = None if v is None else float(v)
            out[f"margin_{name}_fraction"] = None if self.fraction[name] is None else float(self.fraction[name])
        return out | {"binding_margin": self.binding_margin, "holds": self.holds, "binding_reason": self.binding_reason,
                      "uav_cable_distance_m": [None if not np.isfinite(d) else float(d) for d in self.cable_distance_m],
                      "uav_rod_distance_m": self.rod_distance_m, "peak_joint_load_N": self.peak_joint_load_N,
                      "peak_joint_load_time_s": self.peak_joint_load_time_s}

    def to_frame(self) -> pd.DataFrame:
        """One row per margin: name, value, unit, fraction, when, whether it is a limit (binds)."""
        import pandas as pd
        return pd.DataFrame([{"margin": k, "value": v, "unit": "m" if k.endswith("strike") or k == "platform" else "N",
                              "fraction": self.fraction[k], "time_s": self.at_s[k], "limit": k in LIMIT_MARGINS}
                             for k, v in self.value.items()])

    def to_xarray(self) -> xr.Dataset:
        import xarray as xr
        frame = self.to_frame().set_index("margin")
        ds = xr.Dataset.from_dataframe(frame.astype({"value": float, "fraction": float, "time_s": float}))
        ds.attrs.update({"binding_margin": self.binding_margin, "holds": int(self.holds), "binding_reason": self.binding_reason})
        return ds


def segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance [m] from points (..., 3) to the segments a-b (..., 3), broadcast: the projection onto each
    segment's line clipped to its ends (a zero-length segment: the distance to its point)."""
    d = b - a
    pa = points - a
    d0, d1, d2 = d[..., 0], d[..., 1], d[..., 2]  # components: a reduction over a length-3 axis is slower
    dd = d0 * d0 + d1 * d1 + d2 * d2
    t = (pa[..., 0] * d0 + pa[..., 1] * d1 + pa[..., 2] * d2) / np.where(dd > 0, dd, 1.0)
    t = np.clip(np.where(dd > 0, t, 0.0), 0.0, 1.0)
    r0, r1, r2 = pa[..., 0] - t * d0, pa[..., 1] - t * d1, pa[..., 2] - t * d2
    return np.sqrt(r0 * r0 + r1 * r1 + r2 * r2)


def _polyline_distances(points: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Distance from points (m, 3) to each of the polylines nodes (m, c, k, 3): (m, c)."""
    return segment_distances(points[:, None, None, :], nodes[:, :, :-1], nodes[:, :, 1:]).min(-1)


def _worst(values: np.ndarray, time_s: np.ndarray, lowest: bool = True) -> tuple[float, float]:
    k = int(np.argmin(values) if lowest else np.argmax(values))
    return float(values[k]), float(time_s[k])


def _joint_load(result: CaptureResult, model: CaptureModel) -> np.ndarray:
    """F_O (n, 3) [N]: see the module docstring. Accelerations by central second differences (the ends
    repeat their neighbours'); the coupling step is the samples' spacing."""
    rod, P, dt = model.robot.rod, result.P_m, result.coupling_dt_s
    length = np.linalg.norm(P, axis=1) if result.rod_length_series_m is None else result.rod_length_series_m
    G = mu_factor(length, rod)[:, None] * P

    def accel(x):
        a = np.zeros_like(x)
        if len(x) >= 3:
            a[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / dt ** 2
            a[0], a[-1] = a[1], a[-2]
        return a

    g = np.array([0.0, 0.0, model.gravity_mps2])
    F = rod.mass_kg * accel(G) + rod.end_effector_mass_kg * (accel(P) - g) - rod.weight_N
    F -= rod_loads(P, rod).F_w
    if result.cable_force_B_N is not None:
        F -= result.cable_force_B_N
    catch = result.catch
    if catch is not None:  # the rope pulls from its force point (P, or where the sliding hook is) towards the hook
        along = getattr(catch, "hook_along_rope_m", None)
        point = P.copy()
        if along is not None:
            point[:, 1] += np.nan_to_num(along)
        r = catch.uav_position_m - point
        d = np.linalg.norm(r, axis=1)
        e = np.divide(r, d[:, None], out=np.zeros_like(r), where=d[:, None] > 0)
        F -= np.nan_to_num(catch.rope_force_N)[:, None] * e
    return F


def _distances(result: CaptureResult, model: CaptureModel) -> tuple[np.ndarray, float | None, np.ndarray, float]:
    """The UAV's least distance to each cable (4,) and to the rod after the engagement, the time of the
    least cable distance, and the rod's; NaN / None without an engaged UAV."""
    catch = result.catch
    if catch is None or catch.engage_time_s is None:
        return np.full(4, np.nan), None, np.nan, np.nan
    after = result.time_s >= catch.engage_time_s
    uav = getattr(catch, "uav_cg_m", None)
    uav = catch.uav_position_m if uav is None else uav
    P = result.P_m[after]
    u = P / np.linalg.norm(P, axis=1)[:, None]
    length = np.linalg.norm(P, axis=1) if result.rod_length_series_m is None else result.rod_length_series_m[after]
    B = (length - model.robot.pb_m)[:, None] * u
    x, t = uav[after], result.time_s[after]
    # (m, 4), a cable at a time: broadcasting (m, 1, 3) against (1, 4, 3) is ~4x slower in numpy
    chords = np.stack([segment_distances(x, A, B) for A in model.robot.anchors_m], axis=1)
    rod = segment_distances(x, np.zeros_like(B), B)
    per_cable = chords.min(0)
    snaps = result.node_sample_index
    if result.cable_nodes_m is not None and len(snaps):
        keep = after[snaps]
        if keep.any():
            nodes = _polyline_distances(uav[snaps[keep]], result.cable_nodes_m[keep])
            per_cable = np.minimum(per_cable, nodes.min(0))
    k = int(np.argmin(chords.min(1)))
    return per_cable, float(rod.min()), float(t[k]), float(t[int(np.argmin(rod))])


def capture_margins(result: CaptureResult, model: CaptureModel, limits: MarginLimits) -> Margins:
    """The :class:`Margins` of ``result`` (a run of ``model``) against ``limits``."""
    t = result.time_s
    ends = np.maximum(result.tension_A_N, result.tension_B_N).max(1)
    low = np.minimum(result.tension_A_N, result.tension_B_N).min(1)
    peak, t_peak = _worst(ends, t, lowest=False)
    least, t_least = _worst(low, t)
    P_z, t_z = _worst(result.P_m[:, 2], t)
    cables, rod_d, t_cable, t_rod = _distances(result, model)
    lim = limits
    value = {"tension": lim.tension_limit_N - peak, "breaking": lim.breaking_strength_N - peak,
             "slack": least - lim.slack_N, "ctll": least - lim.ctll_N,
             "cable_strike": None if not np.isfinite(cables).any() else float(np.nanmin(cables)) - lim.strike_clearance_m,
             "rod_strike": None if rod_d is None else rod_d - lim.strike_clearance_m,
             "platform": P_z - lim.platform_clearance_m}
    scale = {"tension": lim.tension_limit_N, "breaking": lim.breaking_strength_N, "slack": lim.tension_limit_N,
             "ctll": lim.ctll_N, "cable_strike": lim.strike_clearance_m, "rod_strike": lim.strike_clearance_m,
             "platform": lim.platform_clearance_m}
    fraction = {k: None if v is None or not (np.isfinite(scale[k]) and scale[k] > 0) else v / scale[k]
                for k, v in value.items()}
    at = {"tension": t_peak, "breaking": t_peak, "slack": t_least, "ctll": t_least, "cable_strike": t_cable,
          "rod_strike": t_rod, "platform": t_z}
    candidates = {k: fraction[k] for k in LIMIT_MARGINS if fraction[k] is not None}
    binding = min(candidates, key=candidates.get)
    holds = candidates[binding] >= 0
    reason = _reason(binding, value[binding], fraction[binding], at[binding], limits, holds)
    F_O = _joint_load(result, model)
    norm = np.linalg.norm(F_O, axis=1)
    k = int(np.argmax(norm))
    return Margins(value, fraction, at, binding, bool(holds), reason, cables, rod_d, F_O, float(norm[k]), float(t[k]))


_WHAT = {"tension": ("the peak end tension", "T_max", "tension_limit_N", "N"),
         "breaking": ("the peak end tension", "the breaking strength", "breaking_strength_N", "N"),
         "slack": ("the least end tension", "the slack threshold", "slack_N", "N"),
         "cable_strike": ("the UAV's least distance to a cable", "capture.strike_clearance_m", "strike_clearance_m", "m"),
         "rod_strike": ("the UAV's least distance to the rod", "capture.strike_clearance_m", "strike_clearance_m", "m"),
         "platform": ("P's least distance below the platform", "capture.platform_clearance_m", "platform_clearance_m",
                      "m")}


def _reason(name: str, value: float, fraction: float, at_s: float, limits: MarginLimits, holds: bool) -> str:
    what, limit_name, field, unit = _WHAT[name]
    limit = getattr(limits, field)
    sign = 1.0 if name in ("tension", "breaking") else -1.0  # the worst value from the margin and the limit
    worst = limit - value if sign > 0 else limit + value
    verb = "stays within" if holds else "breaks"
    return (f"binding: {name} ({fraction:+.1%} of its scale): {what} {worst:.4g} {unit} at t = {at_s:.4g} s "
            f"{verb} {limit_name} = {limit:.4g} {unit}")
