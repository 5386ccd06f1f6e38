"""MoorDyn as the cable engine (NREL's lumped-mass mooring dynamics, ``pip install moordyn``): four
lines from the fixed anchors A_i to one *coupled* point at B; every MoorDyn detail lives here.

Air instead of water (measured on MoorDyn 2.7.2, see docs/theory.md):

* the fluid density is the air density; the airflow is a uniform steady current (``Currents 1``
  with a ``current_profile.txt`` beside the input file), or, with the carrier's gust or turbulence
  (:meth:`CaptureModel.airflow_at`), a uniform current in time (``Currents 2``, the dynamic current grid:
  ``current_profile_dynamic.txt``, one row per coupling step from the start of the settling, MoorDyn's
  t = 0, to two steps past the run's end; MoorDyn 2.7 interpolates it linearly in time and wraps
  around past its last row, hence the margin; it sets the current's acceleration to zero, so the
  air's inertia force rho A du/dt on the cables, 2e-3 of their weight at its peak in a 5 m/s gust over
  H = 30 m (21 m/s^2), is left out);
* MoorDyn's normal drag 0.5 rho d Cd |v_n| v_n and axial drag 0.5 rho d pi CdAx |v_t| v_t are the
  paper's Eq. (4): Cd = c_n, CdAx = c_t; both act per unstretched length, like Eq. (8);
* MoorDyn subtracts the buoyancy rho (pi/4) d^2 g per length: the line's mass per length is raised
  by rho_air (pi/4) d^2 so that its net weight is rho_c A g (its inertia grows by 0.1 %,
  :func:`moordyn_mass_per_length`);
* MoorDyn's z points up with the water surface at z = 0: the body frame (x forward, z down) maps
  to (x, -y, -z) with O placed :data:`DEPTH_M` below the surface, in water :data:`WATER_DEPTH_M` deep.

Quirks of 2.7.2 designed around: the ``dtM`` option of the input file is not applied (``GetDt``
of the C library reads 0 after ``Create``; the wrapper's ``GetDt`` returns None) so we call
``SetDt``; the default CFL step (0.5 of a segment's natural period) is beyond RK4's stability limit
for the axial modes, so dtM = ``axial_cfl`` x segment length / sqrt(EA / m) (:func:`moordyn_dt`); the
default RK2 scheme slowly blows up on barely damped transverse modes, so ``tScheme RK4``; the
initial-condition solver ignores currents and took seconds per line, so we skip it (``Init_NoIC``),
load the exact static cable shapes in the airflow as MoorDyn's state (:func:`_load_cable_shapes`)
and the coupling loop lets the lumped model settle by time-stepping with B held
(``capture.settle_s``); ``GetPointForce`` stays zero for fixed points, so every end force is read
from the line's end node (``GetLineNodeForce``); the setters leak a reference to None
(:func:`_md_call`); the C++ library prints on file descriptor 1 (:func:`_quiet_stdout`); a NaN state
raises RuntimeError, reported as :class:`~aircdpr.analyses.dynamics.engine.CableEngineError`. MoorDyn has
no energy output: the cables' energy is summed from its node states on request
(:meth:`MoorDynEngine.energy`).
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib.metadata
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ...ground.params import capture_work, capture_work_problem, moordyn_line_mass_kg_m, moordyn_step_s
from .engine import CableEngineError, EndLoads
from .model import CaptureModel, settling_steps

__all__ = ["MoorDynEngine", "DEPTH_M", "WATER_DEPTH_M", "to_moordyn", "from_moordyn", "moordyn_version",
           "moordyn_mass_per_length", "moordyn_dt", "check_work", "write_moordyn_input"]

DEPTH_M = 500.0  # O this far below MoorDyn's water surface: the whole robot stays far under it
WATER_DEPTH_M = 1000.0  # and far above its seabed (no contact forces)
_FLIP = np.array([1.0, -1.0, -1.0])  # body (x fwd, z down) <-> MoorDyn (z up), a proper rotation


def moordyn_version() -> str:
    return importlib.metadata.version("moordyn")


def to_moordyn(p: np.ndarray) -> np.ndarray:
    """Body-frame points (..., 3) [m] to MoorDyn's frame."""
    return np.asarray(p, float) * _FLIP + np.array([0.0, 0.0, -DEPTH_M])


def from_moordyn(p: np.ndarray) -> np.ndarray:
    """MoorDyn points (..., 3) [m] to the body frame (vectors: multiply by (1, -1, -1) only)."""
    return (np.asarray(p, float) - np.array([0.0, 0.0, -DEPTH_M])) * _FLIP


def moordyn_mass_per_length(model: CaptureModel) -> float:
    """rho_c A + rho_air (pi/4) d^2: MoorDyn's buoyancy then leaves the net weight rho_c A g
    (:func:`aircdpr.ground.params.moordyn_line_mass_kg_m`)."""
    return moordyn_line_mass_kg_m(model.mass_per_length_kg_m, model.air_density_kg_m3, model.diameter_m)


def moordyn_dt(model: CaptureModel, L0: np.ndarray) -> float:
    """MoorDyn's internal step dtM [s]: ``axial_cfl`` x the shortest segment / axial wave speed
    sqrt(EA / m) (m MoorDyn's mass per length), shortened if the cables' internal damping needs it
    (:func:`aircdpr.ground.params.moordyn_step_s`)."""
    L0 = np.atleast_1d(np.asarray(L0, float))
    m = moordyn_mass_per_length(model)
    # the damping limit for the rope's BA only: the per-segment damping keeps the former step exactly
    BA = model.internal_damping_N_s(L0) if model.cable_damping == "material" else np.zeros(L0.shape)
    return min(moordyn_step_s(model.axial_cfl, float(L), model.segments, model.EA_N, m, float(b))
               for L, b in zip(L0, BA))


def check_work(model: CaptureModel, L0: np.ndarray, dt_s: float, duration_s: float) -> None:
    """Refuse (ValueError naming the key) a run whose work on MoorDyn (:func:`aircdpr.ground.params.capture_work`
    with MoorDyn's step ``dt_s`` of this run) is beyond the bounds of the parameters, on its own cables."""
    problem = capture_work_problem(capture_work(model.segments, model.coupling_dt_s, duration_s, model.settle_s, dt_s),
                                   float(np.min(L0)) / model.segments)
    if problem is not None:
        raise ValueError(f"{problem[0]}: {problem[1]}")


def _f(x: float) -> str:
    return repr(float(x))


def write_moordyn_input(model: CaptureModel, L0: np.ndarray, B_m: np.ndarray, directory: str | Path,
                        duration_s: float | None = None) -> Path:
    """Write MoorDyn's input file (and ``current_profile.txt`` beside it, or with the carrier's gust or
    turbulence ``current_profile_dynamic.txt`` over the settling and ``duration_s``) into ``directory``
    for cables of unstretched lengths ``L0`` (4,) [m] from the anchors to a coupled point at ``B_m``
    (3,) [m, body frame]. Returns the input file's path."""
    directory = Path(directory)
    if model.airflow is not None and duration_s is None:
        raise ValueError("duration_s: an airflow that varies in time needs the run's duration for MoorDyn's currents")
    anchors = to_moordyn(model.robot.anchors_m)
    B = to_moordyn(B_m)
    # MoorDyn's BA/-zeta: the rope's BA [N s] (positive: the axial force BA x strain rate, Line.cpp), or
    # -zeta, a fraction of each segment's critical damping (capture.cable_damping = 'per_segment')
    BA = model.cable_internal_damping_N_s if model.cable_damping == "material" else -model.cable_damping_ratio
    lines = [
        "--------------------- MoorDyn Input File ------------------------------------",
        "aircdpr capture: four cables A_i -> coupled point B, in air (see aircdpr.analyses.dynamics)",
        "---------------------- LINE TYPES ----------------------------------------------------------",
        "TypeName Diam Mass/m EA BA/-zeta EI Cd Ca CdAx CaAx",
        "(name) (m) (kg/m) (N) (N-s/-) (N-m^2) (-) (-) (-) (-)",
        f"cable {_f(model.diameter_m)} {_f(moordyn_mass_per_length(model))} {_f(model.EA_N)} {_f(BA)} 0 "
        f"{_f(model.drag_normal)} 0 {_f(model.drag_axial)} 0",
        "---------------------- POINTS --------------------------------------------------------------",
        "ID Attachment X Y Z Mass Volume CdA Ca",
        "(#) (word/ID) (m) (m) (m) (kg) (m^3) (m^2) (-)",
    ]
    lines += [f"{i + 1} Fixed {_f(p[0])} {_f(p[1])} {_f(p[2])} 0 0 0 0" for i, p in enumerate(anchors)]
    lines += [f"5 Coupled {_f(B[0])} {_f(B[1])} {_f(B[2])} 0 0 0 0",
              "---------------------- LINES ---------------------------------------------------------------",
              "ID LineType AttachA AttachB UnstrLen NumSegs LineOutputs",
              "(#) (name) (ID) (ID) (m) (-) (-)"]
    lines += [f"{i + 1} cable {i + 1} 5 {_f(L)} {model.segments} -" for i, L in enumerate(np.asarray(L0, float))]
    lines += ["---------------------- OPTIONS -------------------------------------------------------------",
              f"{_f(moordyn_dt(model, L0))} dtM  (not applied by 2.7.2: set again with SetDt)",
              "RK4 tScheme",
              f"{_f(model.air_density_kg_m3)} rho",
              f"{_f(model.gravity_mps2)} g",
              f"{_f(WATER_DEPTH_M)} WtrDpth",
              f"{1 if model.airflow is None else 2} Currents",
              "0 writeLog",
              "1 disableOutput",
              "1 disableOutTime",
              "------------------------- END -------------------------------------------------------------", ""]
    path = directory / "capture.dat"
    path.write_text("\n".join(lines))
    if model.airflow is None:
        v = model.airflow_mps * _FLIP  # uniform: the same velocity above and below the whole system
        rows = [f"{_f(z)} {_f(v[0])} {_f(v[1])} {_f(v[2])}" for z in (-WATER_DEPTH_M, -DEPTH_M, 0.0)]
        (directory / "current_profile.txt").write_text(
            "--- MoorDyn steady currents: the airflow, uniform ---\nz (m), ux (m/s), uy (m/s), uz (m/s)\n---\n"
            + "\n".join(rows) + "\n")
    else:
        _write_dynamic_currents(model, float(duration_s), directory)
    return path


def _write_dynamic_currents(model: CaptureModel, duration_s: float, directory: Path) -> None:
    """``current_profile_dynamic.txt``: the airflow at every coupling step of MoorDyn's time (0 at the
    start of the settling, the release at the settling's steps), uniform in depth (its value at the
    seabed and at the surface), two steps past the run's end."""
    dt = model.coupling_dt_s
    n_settle = settling_steps(model.settle_s, dt)
    steps = n_settle + int(round(duration_s / dt)) + 2
    depths = (-WATER_DEPTH_M, 0.0)
    rows = []
    for k in range(steps + 1):
        v = model.airflow_at((k - n_settle) * dt) * _FLIP
        rows.append(" ".join([_f(k * dt)] + [_f(c) for c in v for _ in depths]))  # x, then y, then z per depth
    (directory / "current_profile_dynamic.txt").write_text(
        "--- MoorDyn dynamic currents: the airflow in time, uniform ---\n"
        "time (s), then ux, uy, uz (m/s) at each depth\n---\n---\n"
        + " ".join(_f(z) for z in depths) + "\n---\n" + "\n".join(rows) + "\n")


def _md_call(fn, *args) -> None:
    """Call a MoorDyn setter that returns None, and give back the reference it takes.

    2.7.2's ``cmoordyn`` returns ``Py_None`` without a new reference from ``SetDt``,
    ``SetLineUnstretchedLength(Vel)``, ``SaveState`` and ``LoadState`` (measured: None's reference
    count falls by one per call); below Python 3.12 None is not immortal and the interpreter aborts
    ("none_dealloc") once a few thousand winch steps have taken them all. A fixed wrapper loses
    nothing and gets nothing back."""
    before = sys.getrefcount(None)
    fn(*args)  # the result is dropped here, so a stolen reference shows in the count
    for _ in range(before - sys.getrefcount(None)):
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(None))


@contextlib.contextmanager
def _quiet_stdout():
    """Silence MoorDyn's banner and log, which the C++ library prints on file descriptor 1."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def _load_cable_shapes(system, model: CaptureModel, L0: np.ndarray, t_B: np.ndarray, directory: str) -> None:
    """Put the exact static profiles of cables with end forces ``t_B`` (4, 3) [N] into MoorDyn's
    state as its initial shape, at rest (MoorDyn's own initial-condition solver ignores the airflow).

    The Python wrapper cannot set node positions, so this goes through ``SaveState`` /
    ``LoadState``: a file ``MoorDyn`` + 2 version bytes, then uint64 (size, count) and per object
    uint64 (rows, columns) and float64 rows; 2.7.2 writes the 5 points (1 x 6 each) and then each
    line's N - 1 interior nodes (position, velocity). Anything else is refused, not guessed."""
    import moordyn

    from ...kernels.cable import cable_profile

    n = model.segments
    prof = cable_profile(np.asarray(t_B, float), L0, n + 1, model.robot.cable, model="exact")
    nodes = to_moordyn(model.robot.anchors_m[:, None, :] + prof.xyz_m)  # (4, n + 1, 3)
    path = os.path.join(directory, "state.bin")
    _md_call(moordyn.SaveState, system, path)
    raw = bytearray(Path(path).read_bytes())
    if raw[:7] != b"MoorDyn":
        raise RuntimeError(f"MoorDyn {moordyn_version()}: unexpected state file header {bytes(raw[:9])!r}")
    _, count = np.frombuffer(raw, "<u8", 2, 9)
    off, blocks = 25, []
    for _ in range(int(count)):
        r, c = (int(v) for v in np.frombuffer(raw, "<u8", 2, off))
        blocks.append((off + 16, r, c))
        off += 16 + 8 * r * c
    shapes = [(r, c) for _, r, c in blocks]
    if off != len(raw) or shapes[-4:] != [(n - 1, 6)] * 4:
        raise RuntimeError(f"MoorDyn {moordyn_version()}: state layout {shapes} is not the expected points and "
                           f"4 lines of {n - 1} interior nodes")
    for (start, r, c), xyz in zip(blocks[-4:], nodes):
        state = np.zeros((r, c))
        state[:, :3] = xyz[1:-1]
        raw[start:start + 8 * r * c] = state.astype("<f8").tobytes()
    Path(path).write_bytes(bytes(raw))
    _md_call(moordyn.LoadState, system, path)


def _line_energy(moordyn, line, nseg: int, EA: float) -> float:
    """One MoorDyn line's energy [J]: nodes' kinetic 0.5 v.M v (MoorDyn's node mass matrices), the
    segments' elastic EA (l - l0)^2 / (2 l0) when stretched (MoorDyn's lines carry no compression)
    and the nodes' gravity net of buoyancy, -W.r (MoorDyn's node weights; any frame, up to a constant)."""
    r = np.array([moordyn.GetLineNodePos(line, i) for i in range(nseg + 1)])
    v = np.array([moordyn.GetLineNodeVel(line, i) for i in range(nseg + 1)])
    M = np.array([moordyn.GetLineNodeM(line, i) for i in range(nseg + 1)]).reshape(nseg + 1, 3, 3)
    W = np.array([moordyn.GetLineNodeWeight(line, i) for i in range(nseg + 1)])
    l0 = moordyn.GetLineUnstretchedLength(line) / nseg
    stretch = np.maximum(np.linalg.norm(np.diff(r, axis=0), axis=1) - l0, 0.0)
    return float(0.5 * np.einsum("ni,nij,nj->", v, M, v) + EA / (2 * l0) * (stretch ** 2).sum() - (W * r).sum())


class MoorDynEngine:
    """The cables on MoorDyn for one run (a :class:`~aircdpr.analyses.dynamics.engine.CableEngine`; the class
    is its :class:`~aircdpr.analyses.dynamics.engine.EngineFactory`): the input file in a temporary folder,
    the system created silently with dtM = :func:`moordyn_dt` of the shortest lengths ``L0_min_m``
    (at most the coupling step), B coupled at ``B_m``, and the cables in the exact static shapes
    under ``t_B_N`` (None: MoorDyn's windless straight start); a run of ``duration_s`` is first checked
(:func:`check_work`). Use as a context manager."""

    name = "moordyn"
    description = "MoorDyn (lumped mass, RK4), air as the fluid"

    def __init__(self, model: CaptureModel, L0_m: np.ndarray, B_m: np.ndarray, t_B_N: np.ndarray | None = None,
                 L0_min_m: np.ndarray | None = None, *, duration_s: float | None = None):
        L0 = np.asarray(L0_m, float).reshape(4)
        self.dt_s = min(moordyn_dt(model, L0 if L0_min_m is None else L0_min_m), model.coupling_dt_s)
        if duration_s is not None:
            check_work(model, L0, self.dt_s, duration_s)
        import moordyn

        self._md, self._nseg, self._EA = moordyn, model.segments, model.EA_N
        self.version = moordyn_version()
        self.compute_time_s, self._t = 0.0, 0.0
        self._tmp = tempfile.TemporaryDirectory(prefix="aircdpr-moordyn-")
        try:
            path = write_moordyn_input(model, L0, B_m, self._tmp.name, duration_s)
            with _quiet_stdout():
                self._system = moordyn.Create(str(path))
                if self._system is None:
                    raise RuntimeError(f"MoorDyn could not read its input file {path}")
                _md_call(moordyn.SetDt, self._system, self.dt_s)
                moordyn.SetVerbosity(self._system, moordyn.LEVEL_NONE)  # its NaN report is ours to give, in one line
                self._B = to_moordyn(B_m)
                moordyn.Init_NoIC(self._system, list(self._B), [0.0, 0.0, 0.0])
                if t_B_N is not None:
                    _load_cable_shapes(self._system, model, L0, t_B_N, self._tmp.name)
            self._lines = [moordyn.GetLine(self._system, i + 1) for i in range(4)]
        except BaseException:
            if getattr(self, "_system", None) is not None:
                moordyn.Close(self._system)
            self._tmp.cleanup()
            raise

    def __enter__(self) -> "MoorDynEngine":
        return self

    def __exit__(self, *exc) -> None:
        try:
            self._md.Close(self._system)
        finally:
            self._tmp.cleanup()

    def set_lengths(self, L0_m: np.ndarray, rate_mps: np.ndarray) -> None:
        for ln, L, rate in zip(self._lines, L0_m, rate_mps):
            _md_call(self._md.SetLineUnstretchedLength, ln, float(L))
            _md_call(self._md.SetLineUnstretchedLengthVel, ln, float(rate))

    def advance(self, B_m: np.ndarray, dt_s: float) -> None:
        B_new = to_moordyn(B_m)
        v = (B_new - self._B) / dt_s
        t0 = time.perf_counter()
        try:
            self._md.Step(self._system, list(self._B), list(v), self._t, dt_s)
        except RuntimeError as err:  # MoorDyn raises on NaN states
            raise CableEngineError(f"MoorDyn: {err}") from None
        finally:
            self.compute_time_s += time.perf_counter() - t0
        self._t += dt_s
        self._B = B_new

    def end_loads(self) -> EndLoads:
        md, n = self._md, self._nseg
        fB = np.array([md.GetLineNodeForce(ln, n) for ln in self._lines]) * _FLIP  # on B, body frame
        fA = np.array([md.GetLineNodeForce(ln, 0) for ln in self._lines])
        return EndLoads(fB, np.linalg.norm(fA, axis=1), np.linalg.norm(fB, axis=1))

    def lengths(self) -> np.ndarray:
        return np.array([self._md.GetLineUnstretchedLength(ln) for ln in self._lines])

    def nodes(self) -> np.ndarray:
        md = self._md
        return np.array([[from_moordyn(md.GetLineNodePos(ln, i)) for i in range(self._nseg + 1)]
                         for ln in self._lines])

    def energy(self) -> float:
        return sum(_line_energy(self._md, ln, self._nseg, self._EA) for ln in self._lines)
