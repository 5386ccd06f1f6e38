"""Output of the capture dynamics: capture.nc (the time series), the figures (tensions,
the end-effector's path, the rope force, the cables in 3-D at a few instants), a self-contained
animation page and capture.json (the run's figures, its files and how they were computed). Handed
a :class:`aircdpr.analyses.dynamics.CaptureResult`, its summary and the robot's anchors; computes nothing
but the drawing's geometry (B on the rod, the rod's normal plane)."""

from __future__ import annotations

import contextlib
import html
from pathlib import Path

import numpy as np

from ..ground.files import json_text, save_netcdf, write_csv, write_json, write_text
from .figures import PngWriter, finish, new_figure, styled, subplots
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    from matplotlib.figure import Figure

    from ..analyses.dynamics import CaptureResult

__all__ = ["write_capture", "figure_tensions", "figure_path", "figure_rope", "figure_uav", "figure_cables", "animation_html",
           "CAPTURE_FIGURES", "CATCH_FOLDERS", "ANIMATION_FRAMES", "STATIC_POSE_LABELS", "frame_indices", "cables_drawn"]

# the report's catches ("The catch, in time"): the folder of each design's files
CATCH_FOLDERS = {"optimum": "capture", "initial": "capture_initial"}
CAPTURE_FIGURES = {"capture_tensions": "capture_tensions.png", "capture_path": "capture_path.png",
                   "capture_rope": "capture_rope.png", "capture_uav": "capture_uav.png",
                   "capture_cables": "capture_cables.png"}
SLIDE_AXIS_MIN_MM = 10.0  # capture_uav.png: the hook's slide axis spans at least +-10 mm
ANIMATION_FRAMES = 300  # frames of the animation page (decimated from the coupling steps)
_CABLE_COLOURS = ("C0", "C1", "C2", "C3")
_CABLE_STYLES = ("-", "--", "-", "--")  # a symmetric pose puts cable 2 on 1 and 4 on 3: dashed, both show
_HEX = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728")  # matplotlib's C0-C3, for the animation


def _B(P: np.ndarray, pb_m: float) -> np.ndarray:
    """B on the rod O-P, |PB| short of P (the rod runs from the joint O at the origin)."""
    L = np.linalg.norm(P, axis=-1, keepdims=True)
    return P * (1.0 - pb_m / L)


def _normal_plane(P0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors normal to the rod along ``P0`` in the body frame (z down): e_h horizontal (towards
    +y where it has a y part), e_v in the rod's vertical plane, pointing up (towards -z)."""
    u = P0 / np.linalg.norm(P0)
    e_h = np.cross([0.0, 0.0, 1.0], u)
    e_h = e_h / np.linalg.norm(e_h) if np.linalg.norm(e_h) > 1e-12 else np.array([0.0, 1.0, 0.0])
    e_h = -e_h if e_h[1] < 0 else e_h
    e_v = np.cross(u, e_h)
    return e_h, (-e_v if e_v[2] > 0 else e_v)


def _subtitle(summary: dict) -> str:
    P = summary.get("point_m")
    where = "" if P is None else f" at ({', '.join(f'{v:g}' for v in P)}) m"
    if summary.get("engine", "moordyn") == "moordyn":
        cables = f"{summary['segments']} segments, MoorDyn {summary['moordyn_version']}"
    else:
        cables = f"{summary['engine']} cables, {summary['moordyn_version']}"
    return f"{summary['scenario']}{where}, CTLL {summary['ctll_N']:g} N, {cables}"


def cables_drawn(snapshots: int) -> str:
    """How the figure and the animation draw the cables, from the number of MoorDyn node snapshots
    the run kept (capture.json's ``cable_snapshots``; 0: none, so straight chords A_i-B)."""
    return (f"MoorDyn's nodes at the nearest of {snapshots} snapshots" if snapshots else
            "straight chords A_i-B (the run kept no cable node positions)")


def _snapshots(result) -> int:
    return 0 if result.cable_nodes_m is None else len(result.cable_nodes_m)


def _mark_engage(ax, summary: dict) -> None:
    if summary.get("engage_time_s") is not None:
        ax.axvline(summary["engage_time_s"], color="0.4", ls=":", lw=0.9, label="hook engages")


@styled
def figure_tensions(result: CaptureResult, summary: dict, path: Path | None,
                    save: PngWriter | None = None) -> Figure | None:
    """Drive-end tension of the four cables vs time, with the CTLL and T_max (``tension_limit_N``)."""
    fig, ax = subplots(figsize=(6.5, 3.6), layout="constrained")
    for c in range(4):
        ax.plot(result.time_s, result.tension_A_N[:, c], color=_CABLE_COLOURS[c], ls=_CABLE_STYLES[c], lw=1.0,
                label=f"cable {c + 1}")
    ax.axhline(summary["ctll_N"], color="k", ls="--", lw=0.9, label=f"CTLL {summary['ctll_N']:g} N")
    if np.isfinite(summary["tension_limit_N"]):
        ax.axhline(summary["tension_limit_N"], color="r", ls="-.", lw=0.9,
                   label=f"T_max {summary['tension_limit_N']:g} N")
    _mark_engage(ax, summary)
    ax.set(xlabel="time after the release (s)", ylabel="drive-end tension (N)", ylim=(0, None),
           title=f"Cable tensions at the winches\n({_subtitle(summary)})")
    ax.legend(fontsize=7, ncol=3, loc="best")
    return finish(fig, path, save)


# what the static pose marked in capture_path.png is, per scenario (capture.json's static_P_m)
STATIC_POSE_LABELS = {"catch": "static pose holding the UAV", "move": "static pose of the final commands",
                      "track": "static pose of the final commands", "hold": "static pose", "impulse": "static pose"}


@styled
def figure_path(result: CaptureResult, summary: dict, path: Path | None,
                save: PngWriter | None = None) -> Figure | None:
    """The end-effector's path: (a) P's displacement from its release pose in the rod's normal plane
    (the static pose marked, :data:`STATIC_POSE_LABELS`; a move's or track's commanded path and its
    target too; their legend below the panels, clear of the path), (b) x, y, z of P minus the
    release pose vs time [mm] (and the commanded ones)."""
    fig, (a, b) = subplots(1, 2, figsize=(9.0, 3.8), layout="constrained")
    P0 = result.P_m[0]
    d = (result.P_m - P0) * 1e3
    e_h, e_v = _normal_plane(P0)
    plane = np.c_[e_h, e_v]
    cmd = None if result.P_command_m is None else (np.asarray(result.P_command_m) - P0) * 1e3
    if cmd is not None:
        a.plot(*(cmd @ plane).T, color="k", ls="--", lw=1.0, label="commanded path", zorder=3)
    a.plot(*(d @ plane).T, lw=0.8, color="C0", label="P")
    a.plot(0, 0, "ko", ms=4, label="release (t = 0)")
    a.plot(*(d[-1] @ plane), "s", color="C0", ms=4, label=f"end (t = {result.time_s[-1]:g} s)")
    if result.static_P_m is not None:
        a.plot(*((np.asarray(result.static_P_m) - P0) * 1e3 @ plane), "r+", ms=9, mew=1.5,
               label=STATIC_POSE_LABELS.get(summary["scenario"], "static pose"))
    if summary.get("move_to_m") is not None:
        a.plot(*((np.asarray(summary["move_to_m"]) - P0) * 1e3 @ plane), "D", mfc="none", mec="m", ms=8, mew=1.2,
               label="target" + (" (--to)" if summary["scenario"] == "move" else " (the path's end)"))
    a.set(xlabel="sideways (+y), normal to the rod (mm)", ylabel="up (-z), normal to the rod (mm)",
          title="(a) P in the rod's normal plane")
    a.set_aspect("equal", adjustable="datalim")
    fig.legend(*a.get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=7, frameon=False)
    for k, name in enumerate("xyz"):
        b.plot(result.time_s, d[:, k], color=f"C{k}", lw=1.0,
               label=f"{name} - {name}(0)" + (" (down)" if name == "z" else ""))
        if cmd is not None:
            b.plot(result.time_s, cmd[:, k], color=f"C{k}", ls="--", lw=0.9, label="commanded (dashed)" if k == 0 else None)
    _mark_engage(b, summary)
    b.set(xlabel="time after the release (s)", ylabel="displacement of P (mm)", title="(b) P vs time")
    b.legend(fontsize=7)
    fig.suptitle(f"End-effector path ({_subtitle(summary)})", fontsize=8)
    return finish(fig, path, save)


@styled
def figure_rope(result: CaptureResult, summary: dict, path: Path | None,
                save: PngWriter | None = None) -> Figure | None:
    """The blocking rope's tension between P and the UAV's hook vs time (a catch only)."""
    fig, ax = subplots(figsize=(6.5, 3.3), layout="constrained")
    ax.plot(result.time_s, result.rope_force_N, color="C4", lw=1.0, label="rope force")
    _mark_engage(ax, summary)
    peak = summary.get("peak_rope_force_N")
    if peak is not None:
        ax.plot(summary["peak_rope_force_time_s"], peak, "v", color="C3", ms=5, label=f"peak {peak:.4g} N")
    cap = {True: "captured", False: "not captured", None: ""}[summary.get("captured")]
    ax.set(xlabel="time after the release (s)", ylabel="rope force (N)", ylim=(0, None),
           title=f"Blocking rope force, UAV {summary.get('uav_mass_kg') or 0:g} kg, {cap}\n({_subtitle(summary)})")
    ax.legend(fontsize=7)
    return finish(fig, path, save)


@styled
def figure_uav(result: CaptureResult, summary: dict, path: Path | None,
               save: PngWriter | None = None) -> Figure | None:
    """The caught UAV (a catch only): (a) its pitch and angle of attack, (b) the hook's slide along the rope
    and the rope's angle, (c) its lift, drag and thrust, vs time, from its record."""
    c = result.catch
    fig = new_figure(figsize=(6.5, 6.6), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    t = result.time_s
    a = axes[0]
    a.plot(t, c.uav_pitch_deg, color="C0", lw=1.0, label="pitch, nose up")
    a.plot(t, c.uav_alpha_deg, color="C1", lw=1.0, ls="--", label="angle of attack")
    a.set(ylabel="angle (deg)", title=f"The caught UAV ({c.uav_model} model, {c.hook_contact} hook)\n"
                                      f"({_subtitle(summary)})")
    b = axes[1]
    slide_mm = 1e3 * c.hook_along_rope_m
    b.plot(t, slide_mm, color="C2", lw=1.0, label="hook along the rope, from P (mm)")
    reach = np.nanmax(np.abs(slide_mm)) if np.isfinite(slide_mm).any() else 0.0
    lim = max(SLIDE_AXIS_MIN_MM, 1.2 * reach)  # a centred hook: a flat line, not its round-off magnified
    b.set(ylabel="slide (mm)", ylim=(-lim, lim))
    b2 = b.twinx()
    engaged = t >= summary["engage_time_s"] if summary.get("engage_time_s") is not None else np.zeros(t.shape, bool)
    b2.plot(t, np.where(engaged, c.rope_angle_deg, np.nan), color="C4", lw=0.9, ls="-.",
            label="rope angle above +x (deg), once engaged")
    b2.set_ylabel("rope angle (deg)")
    lines = b.get_lines() + b2.get_lines()
    b.legend(lines, [ln.get_label() for ln in lines], fontsize=7, loc="best")
    f = axes[2]
    for name, label, colour in (("uav_lift_N", "lift", "C0"), ("uav_drag_N", "drag", "C3"), ("uav_thrust_N", "thrust", "C7")):
        f.plot(t, getattr(c, name), color=colour, lw=1.0, label=label)
    f.set(xlabel="time after the release (s)", ylabel="force (N)")
    for ax in (a, f):
        _mark_engage(ax, summary)
        ax.legend(fontsize=7, loc="best")
    return finish(fig, path, save)


def cable_instants(result: CaptureResult, summary: dict) -> list[tuple[str, int]]:
    """(label, sample index) of the instants the 3-D figure shows: the release, the engagement, the
    peak rope force or tension, the end."""
    t = result.time_s
    picks = [("release", 0)]
    if summary.get("engage_time_s") is not None:
        picks.append(("hook engages", int(np.searchsorted(t, summary["engage_time_s"]))))
    if summary.get("peak_rope_force_time_s") is not None:
        picks.append(("peak rope force", int(np.searchsorted(t, summary["peak_rope_force_time_s"]))))
    else:
        picks.append(("peak tension", int(np.searchsorted(t, summary["peak_tension_time_s"]))))
    picks.append(("end", len(t) - 1))
    seen, out = set(), []
    for label, k in picks:
        k = min(k, len(t) - 1)
        if k not in seen:
            seen.add(k)
            out.append((label, k))
    return out


@styled
def figure_cables(result: CaptureResult, summary: dict, anchors_m: np.ndarray, pb_m: float, path: Path | None,
                  save: PngWriter | None = None) -> Figure | None:
    """The robot in 3-D at a few instants (:func:`cable_instants`): the rod O-P, the cables (MoorDyn's
    nodes at the nearest kept snapshot; the straight chords A_i-B if the result kept none), the UAV's
    hook and the rope."""
    picks = cable_instants(result, summary)
    rows = 1 if len(picks) < 3 else 2
    cols = -(-len(picks) // rows)
    fig = new_figure(figsize=(3.6 * cols, 3.3 * rows + 0.5), layout="constrained")
    A = np.asarray(anchors_m, float)
    uav = result.uav_position_m
    every = np.vstack([A, [[0.0, 0.0, 0.0]], result.P_m[[k for _, k in picks]]]
                      + ([uav[[k for _, k in picks]]] if uav is not None else []))
    lo, hi = every.min(0), every.max(0)
    mid, half = (lo + hi) / 2, (hi - lo).max() / 2 * 1.05
    P0 = result.P_m[0]
    for j, (label, k) in enumerate(picks):
        ax = fig.add_subplot(rows, cols, j + 1, projection="3d")
        P = result.P_m[k]
        B = _B(P, pb_m)
        nodes = result.nodes_at(k)
        for c in range(4):
            line = np.c_[A[c], B] if nodes is None else nodes[c].T
            ax.plot(*line, color=_CABLE_COLOURS[c], ls=_CABLE_STYLES[c], lw=1.0,
                    label=f"cable {c + 1}" if j == 0 else None)
        ax.plot(*np.c_[[0, 0, 0], P], color="k", lw=2.0)
        ax.scatter(*A.T, color="0.3", s=8, marker="^")
        if uav is not None:
            ax.plot(*np.c_[P, uav[k]], color="C4", lw=1.0)
            ax.scatter(*uav[k], color="C4", s=14)
        ax.set(xlim=(mid[0] - half, mid[0] + half), ylim=(mid[1] - half, mid[1] + half),
               zlim=(mid[2] - half, mid[2] + half), xlabel="x (m, forward)", ylabel="y (m)",
               zlabel="z (m, down)")
        ax.invert_zaxis()  # the body frame's z points down: the robot hangs below the carrier
        ax.tick_params(labelsize=6, pad=0)
        ax.set_box_aspect(None, zoom=0.85)  # room for the z label inside the panel
        ax.view_init(elev=18, azim=-60)
        moved = np.linalg.norm(P - P0) * 1e3
        ax.set_title(f"{label}, t = {result.time_s[k]:.3g} s, |P - P(0)| = {moved:.3g} mm", fontsize=8)
        if j == 0:
            ax.legend(fontsize=6, loc="upper left")
    fig.suptitle(f"Rod, cables ({cables_drawn(_snapshots(result))})" + (", UAV and rope" if uav is not None else "")
                 + f"\n({_subtitle(summary)})", fontsize=8)
    return finish(fig, path, save)


def frame_indices(n: int, frames: int = ANIMATION_FRAMES) -> np.ndarray:
    """The samples the animation shows: ``frames`` evenly spread over ``n`` (the first and last included)."""
    return np.unique(np.linspace(0, n - 1, min(frames, n)).round().astype(int))


_PLAYER_JS = r"""
const D = JSON.parse(document.getElementById('capture-data').textContent);
const N = D.time_s.length, NS = 'http://www.w3.org/2000/svg';
function el(parent, tag, attrs) { const e = document.createElementNS(NS, tag);
  for (const k in attrs) e.setAttribute(k, attrs[k]); parent.appendChild(e); return e; }
// two views of the robot in the body frame, z down on the screen (side: x-z, looking along -y; rear:
// y-z, looking forward along +x) and P magnified
function view(svg, ix, bounds) {
  const [lo0, hi0, lo1, hi1] = bounds, W = 380, H = 300, pad = 20;
  const s = Math.min((W - 2 * pad) / (hi0 - lo0 || 1), (H - 2 * pad) / (hi1 - lo1 || 1));
  return p => [pad + (p[ix[0]] - lo0) * s, pad + (p[ix[1]] - lo1) * s];
}
function box(pts, i, j) { let a = [1e9, -1e9, 1e9, -1e9];
  for (const p of pts) { if (p === null) continue; a = [Math.min(a[0], p[i]), Math.max(a[1], p[i]),
    Math.min(a[2], p[j]), Math.max(a[3], p[j])]; } return a; }
const all = D.anchors_m.concat([[0, 0, 0]], D.P_m, D.uav_position_m ? D.uav_position_m.filter(p => p) : []);
const scenes = [];
for (const [id, i, j, name] of [['side', 0, 2, 'side: x forward right, z down'], ['front', 1, 2, 'rear: y right, z down']]) {
  const svg = document.getElementById(id), b = box(all, i, j), f = view(svg, [i, j], b);
  const z0 = f([0, 0, 0])[1];  // the platform plane z = 0
  el(svg, 'line', {x1: 0, y1: z0, x2: 380, y2: z0, stroke: '#999', 'stroke-dasharray': '4 3'});
  el(svg, 'text', {x: 6, y: 294, 'font-size': 11}).textContent = name;
  const cables = D.anchors_m.map((a, c) => el(svg, 'polyline', {stroke: D.colours[c], 'stroke-width': 1.5, fill: 'none'}));
  D.anchors_m.forEach(a => { const q = f(a); el(svg, 'circle', {cx: q[0], cy: q[1], r: 3, fill: '#555'}); });
  const o = f([0, 0, 0]); el(svg, 'circle', {cx: o[0], cy: o[1], r: 3, fill: '#000'});
  const rod = el(svg, 'line', {stroke: '#000', 'stroke-width': 3});
  const rope = el(svg, 'line', {stroke: '#9467bd', 'stroke-width': 1.5});
  const uav = el(svg, 'circle', {r: 5, fill: '#9467bd'});
  scenes.push({f, cables, rod, rope, uav});
}
const mag = document.getElementById('mag'), e = D.normal_plane, P0 = D.P_m[0];
const dn = D.P_m.map(p => { const d = [0, 1, 2].map(k => (p[k] - P0[k]) * 1e3);
  return [d[0] * e[0][0] + d[1] * e[0][1] + d[2] * e[0][2], d[0] * e[1][0] + d[1] * e[1][1] + d[2] * e[1][2]]; });
let r = 1e-9; for (const d of dn) r = Math.max(r, Math.abs(d[0]), Math.abs(d[1]));
const g = d => [150 + d[0] / r * 130, 150 - d[1] / r * 130];
el(mag, 'line', {x1: 150, y1: 10, x2: 150, y2: 290, stroke: '#bbb'}); el(mag, 'line', {x1: 10, y1: 150, x2: 290, y2: 150, stroke: '#bbb'});
el(mag, 'polyline', {points: dn.map(d => g(d).join(',')).join(' '), fill: 'none', stroke: '#1f77b4', 'stroke-width': 1});
el(mag, 'text', {x: 6, y: 14, 'font-size': 11}).textContent = 'P - P(0) normal to the rod (mm)';
el(mag, 'text', {x: 8, y: 296, 'font-size': 11}).textContent = 'half width ' + r.toPrecision(3) + ' mm';
const dot = el(mag, 'circle', {r: 4, fill: '#d62728'});
const slider = document.getElementById('t'), label = document.getElementById('label');
slider.max = N - 1;
function show(k) {
  const P = D.P_m[k], B = D.B_m[k], U = D.uav_position_m ? D.uav_position_m[k] : null;
  for (const s of scenes) {
    const p = s.f(P), b = s.f(B), o = s.f([0, 0, 0]);
    s.cables.forEach((ln, c) => { const pts = D.cable_nodes_m ? D.cable_nodes_m[k][c] : [D.anchors_m[c], B];
      ln.setAttribute('points', pts.map(q => s.f(q).join(',')).join(' ')); });
    s.rod.setAttribute('x1', o[0]); s.rod.setAttribute('y1', o[1]); s.rod.setAttribute('x2', p[0]); s.rod.setAttribute('y2', p[1]);
    if (U) { const u = s.f(U); s.uav.setAttribute('cx', u[0]); s.uav.setAttribute('cy', u[1]);
      s.rope.setAttribute('x1', p[0]); s.rope.setAttribute('y1', p[1]); s.rope.setAttribute('x2', u[0]); s.rope.setAttribute('y2', u[1]); }
    else { s.uav.setAttribute('r', 0); }
  }
  const q = g(dn[k]); dot.setAttribute('cx', q[0]); dot.setAttribute('cy', q[1]);
  const T = D.tension_A_N[k].map(v => v.toFixed(0)).join(', ');
  const F = D.rope_force_N ? ', rope ' + (D.rope_force_N[k] === null ? 'n/a' : D.rope_force_N[k].toFixed(1)) + ' N' : '';
  label.textContent = 't = ' + D.time_s[k].toFixed(3) + ' s; |P - P(0)| = ' + Math.hypot(...dn[k]).toFixed(2) +
    ' mm; drive-end tensions ' + T + ' N' + F;
}
let timer = null;
document.getElementById('play').onclick = function () {
  if (timer) { clearInterval(timer); timer = null; this.textContent = 'play'; return; }
  if (+slider.value >= N - 1) slider.value = 0;
  this.textContent = 'pause';
  timer = setInterval(() => { if (+slider.value >= N - 1) { clearInterval(timer); timer = null;
    document.getElementById('play').textContent = 'play'; return; } slider.value = +slider.value + 1; show(+slider.value); },
    1000 * D.playback_s / N);
};
slider.oninput = () => show(+slider.value);
show(0);
"""


def animation_data(result: CaptureResult, summary: dict, anchors_m: np.ndarray, pb_m: float, frames: int = ANIMATION_FRAMES) -> dict:
    """What the animation page embeds: the decimated series (:func:`frame_indices`) and the scene."""
    k = frame_indices(len(result.time_s), frames)
    P = result.P_m[k]
    e_h, e_v = _normal_plane(result.P_m[0])
    data = {"time_s": result.time_s[k], "P_m": P, "B_m": _B(P, pb_m), "tension_A_N": result.tension_A_N[k],
            "anchors_m": np.asarray(anchors_m, float), "normal_plane": [e_h, e_v], "colours": list(_HEX),
            "sample_index": k, "playback_s": float(min(20.0, max(5.0, result.time_s[-1]))),
            "rope_force_N": None if result.rope_force_N is None else result.rope_force_N[k],
            "uav_position_m": None if result.uav_position_m is None else result.uav_position_m[k],
            # the cables' shape at each frame: MoorDyn's nodes at the nearest snapshot (None: chords)
            "cable_nodes_m": None if result.cable_nodes_m is None else np.stack([result.nodes_at(i) for i in k])}
    return data


def animation_html(result: CaptureResult, summary: dict, anchors_m: np.ndarray, pb_m: float, frames: int = ANIMATION_FRAMES) -> str:
    """A self-contained page (no network) that plays the run: the data inline as JSON, a small SVG
    player with a time slider and a play button; the cables as MoorDyn's nodes (straight chords A_i-B
    if the result kept no node positions)."""
    data = json_text(animation_data(result, summary, anchors_m, pb_m, frames), indent=None).replace("</", "<\\/")
    title = html.escape(f"The catch, in time: {_subtitle(summary)}")
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>" + title + "</title>"
            "<style>body{font-family:Georgia,serif;margin:1em}svg{border:1px solid #ccc;margin:2px;background:#fff}"
            "figcaption{font-size:0.85em;color:#444}#label{font-family:monospace;font-size:0.85em}</style></head><body>"
            f"<h3>{title}</h3><div><svg id='side' width='380' height='300'></svg>"
            "<svg id='front' width='380' height='300'></svg><svg id='mag' width='300' height='300'></svg></div>"
            "<div><button id='play'>play</button> <input id='t' type='range' min='0' value='0' step='1' style='width:60%'>"
            " <span id='label'></span></div>"
            "<p><small>Body frame, z down (the robot hangs below the carrier; dashed: the platform plane z = 0). "
            "Left: side view (x forward to the right, z down; the airflow along -x); middle: rear view, looking "
            "forward (y right, z down); right: P's displacement from its release pose in the rod's normal plane "
            "(sideways +y to the right, up), "
            f"magnified. Black: the rod O-P; coloured: cables 1-4 ({cables_drawn(_snapshots(result))})"
            "; purple: the UAV's hook and the blocking rope. "
            f"{len(frame_indices(len(result.time_s), frames))} frames of {len(result.time_s)} coupling steps; "
            "the data are in the page (script #capture-data).</small></p>"
            f"<script type='application/json' id='capture-data'>{data}</script><script>{_PLAYER_JS}</script>"
            "</body></html>")


def write_capture(result: CaptureResult, summary: dict, parameters: dict, out: Path,
                  anchors_m: np.ndarray | None = None, pb_m: float | None = None,
                  figures: bool = True) -> dict[str, Path]:
    """capture.nc (``result.to_xarray()``, units in the attributes), the figures
    (:data:`CAPTURE_FIGURES`; capture_rope.png and capture_uav.png only for a catch), capture_animation.html and
    capture.json (``summary``, its ``files`` and the whole parameter tree ``parameters``) and, when the run has
    its margins, capture_margins.csv (one row per margin) in ``out``.
    The 3-D figure and the animation need the robot's ``anchors_m`` (4, 3) and ``pb_m`` |PB|;
    ``figures=False`` writes only the two data files."""
    out = Path(out)
    save_netcdf(result.to_xarray(), out / "capture.nc")
    files = {"capture_nc": out / "capture.nc"}
    if result.margins is not None:  # one row per margin (aircdpr.analyses.dynamics.margins)
        write_csv(result.margins.to_frame(), out / "capture_margins.csv")
        files["capture_margins"] = out / "capture_margins.csv"
    if figures:
        with contextlib.ExitStack() as stack:
            png = stack.enter_context(PngWriter())
            names = dict(CAPTURE_FIGURES)
            figure_tensions(result, summary, out / names["capture_tensions"], save=png)
            figure_path(result, summary, out / names["capture_path"], save=png)
            if result.rope_force_N is not None:
                figure_rope(result, summary, out / names["capture_rope"], save=png)
                figure_uav(result, summary, out / names["capture_uav"], save=png)
            else:
                names.pop("capture_rope")
                names.pop("capture_uav")
            if anchors_m is not None:
                figure_cables(result, summary, anchors_m, pb_m, out / names["capture_cables"], save=png)
            else:
                names.pop("capture_cables")
            files.update({k: out / v for k, v in names.items()})
        if anchors_m is not None:
            write_text(out / "capture_animation.html", animation_html(result, summary, anchors_m, pb_m))
            files["capture_animation"] = out / "capture_animation.html"
    files["capture_json"] = out / "capture.json"
    drawn = {"cable_snapshots": _snapshots(result)} if "capture_cables" not in files else {
        "cable_snapshots": _snapshots(result),
        "figure_instants": [[label, float(result.time_s[k])] for label, k in cable_instants(result, summary)]}
    write_json(out / "capture.json", {**summary, **drawn, "files": {k: p.name for k, p in files.items()},
                                      "parameters": parameters})
    return files
