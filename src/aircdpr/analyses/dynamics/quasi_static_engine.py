"""The quasi-static cable engine: each cable in its exact static shape at every coupling step (a second
:class:`~aircdpr.analyses.dynamics.engine.CableEngine`; MoorDyn stays the default).

The force on B of cable i is the exact elastic catenary's in the steady airflow (weight, elasticity and the
drag on the local tangent: :func:`aircdpr.kernels.cable.exact_cable_ends`) for the current chord
B - A_i and unstretched length L0_i; the cables have no mass of their own in the dynamics (their inertia,
about 1 % of the rod's effective mass, and their transverse modes, above the rod's, are left out: the
range where this holds is issue 23's item 3). Two damping forces are added to it, from B's velocity v_B
over the step (the cables at rest in the air contribute their steady drag through the static shape):

* the cables' drag at the relative velocity, linearised about the airflow for a cable whose velocity grows
  linearly from 0 at A to v_B, projected on B by the same shape (virtual work):
  -C_drag v_B with C_drag = L0 / 3 x 0.5 rho d [c_n (|V_n| (1 - t t^T) + V_n V_n^T / |V_n|)
  + 2 pi c_t |V_t| t t^T] on the chord's tangent t (:func:`.rod_motion.cable_damping_matrices`, the
  matrices of :func:`.rod_motion.linear_modes`); linear because B's speed (< 2 m/s in a catch) is small
  against the 80 m/s airflow, so the quadratic drag's next term is ~(v_B / V)^2 of it;
* the rope's internal damping along the chord, MoorDyn's axial dashpot BA x strain rate:
  -BA / L0 (t . v_B - (l / L0) dL0/dt) t (``model.internal_damping_N_s``), the material strain rate
  d(l / L0)/dt of a uniformly stretching cable of chord length l.

How the exact force is made fast (measured, see the README's engine row and issue 23's report): the exact
kernel costs ~2 ms per call on four cables, far beyond the ~50 us a step may take, so the engine keeps per
cable a *first-order expansion about an exact solution* (t_a, c_a = end(t_a, L_a), L_a) with the kernel's
exact derivatives (complex step): t_B = t_a + G (c - c_a - d end/d L0 (L0 - L_a)), G = (d end/d t_B)^-1.
It is re-anchored, in one batched kernel call without iteration, at the expansion's own prediction t_p:
(end(t_p), L0, t_p) is again an exact solution, next to the current chord. The distance between anchors
adapts so that the expansion's error stays near :data:`FORCE_TOLERANCE_N`: at each re-anchoring the
force error the old expansion made (|G (c - end(t_p))|, second order in the distance d from the old
anchor) gives its curvature h = error / d^2 and the next radius sqrt(tol / h).
"""

from __future__ import annotations

import time

import numpy as np

from ... import __version__
from ...kernels.cable import cable_profile, exact_cable_ends, solve_cable
from .engine import CableEngineError, EndLoads
from .model import CaptureModel
from .rod_motion import cable_damping_matrices

__all__ = ["QuasiStaticEngine", "FORCE_TOLERANCE_N", "RADIUS_M", "PROFILE_POINTS"]

# The expansion's target force error [N] per cable between anchors: 0.05 % of the initial design's
# ~1000 N tensions, far inside issue 23's 3 % on the peak tension (measured in tests/test_quasi_static_engine.py)
FORCE_TOLERANCE_N = 0.5
# Bounds of the distance [m] (chord and unstretched length together) between anchors: the first radius
# before any curvature is measured, the smallest (a floor on the work) and the largest (the curvature
# estimate comes from one sample: never trusted beyond a few of the measured ~1 cm radii)
RADIUS_M = {"first": 5e-3, "min": 1e-3, "max": 5e-2}
PROFILE_POINTS = 11  # points of each cable's drawn profile (nodes())


class QuasiStaticEngine:
    """The four cables quasi-static on the exact cable model for one run (a
    :class:`~aircdpr.analyses.dynamics.engine.CableEngine`; the class is its
    :class:`~aircdpr.analyses.dynamics.engine.EngineFactory`): the cables start in the exact static
    shapes under ``t_B_N`` (None: solved here from B and L0); the step is the coupling step. The carrier's
    gust or turbulence (an airflow varying in time) is refused: ValueError naming ``carrier``."""

    description = "quasi-static exact cables (elastic catenary in the airflow, linearised drag and internal damping)"

    def __init__(self, model: CaptureModel, L0_m: np.ndarray, B_m: np.ndarray, t_B_N: np.ndarray | None = None,
                 L0_min_m: np.ndarray | None = None, *, duration_s: float | None = None):
        if model.airflow is not None:
            raise ValueError("carrier: the quasi-static engine holds the steady airflow only (no gust or turbulence);"
                             " use the MoorDyn engine")
        self._model, self._env = model, model.robot.cable
        self._A = np.asarray(model.robot.anchors_m, float)
        self.dt_s, self.version, self.compute_time_s = model.coupling_dt_s, f"aircdpr {__version__}", 0.0
        self.anchorings = 0  # re-anchorings of the expansion (each one batched kernel call)
        self._L0 = np.asarray(L0_m, float).reshape(4).copy()
        self._rate, self._B, self._v = np.zeros(4), np.asarray(B_m, float).reshape(3).copy(), np.zeros(3)
        chord = self._B[None, :] - self._A
        sol = solve_cable(np.zeros(3), chord, self._L0, self._env, t_B0=t_B_N, model="exact", tol=1e-13)
        if not sol.success:
            raise CableEngineError(f"quasi-static engine: no exact static shape at the start: {sol.reason}")
        self._radius = np.full(4, RADIUS_M["first"])
        self._anchor(sol.t_B_N, np.zeros(4))
        self._loads()

    def __enter__(self) -> "QuasiStaticEngine":
        return self

    def __exit__(self, *exc) -> None:
        pass

    def _anchor(self, t_p: np.ndarray, moved_m: np.ndarray) -> None:
        """Expand about the exact solutions (end(t_p), L0, t_p); ``moved_m`` (4,) how far each cable was from
        its former anchor (0: none), to measure the former expansion's curvature and set the next radius.

        The expansion is one affine map per cable from x = (c - c_a, L0 - L_a) (4,) to (t_B, t_A) (6,):
        t_B = t_a + G (dc - e_L dL), t_A = t_A,a + (d t_A / d t_B) (t_B - t_a) + (d t_A / d L0) dL."""
        r = exact_cable_ends(t_p, self._L0, self._env)
        if not np.all(r.resolved):
            raise CableEngineError("quasi-static engine: a cable went slack (the exact kernel cannot resolve it)")
        G = np.linalg.inv(r.d_end_d_tB)
        chord = self._B[None, :] - self._A
        if np.any(moved_m > 0):  # the former expansion's force error at this chord: second order in the move
            err = np.linalg.norm((G @ (chord - r.end_m)[:, :, None])[:, :, 0], axis=1)
            with np.errstate(divide="ignore"):
                radius = np.sqrt(FORCE_TOLERANCE_N / np.maximum(err, 1e-300)) * moved_m
            self._radius = np.where(moved_m > 0, np.clip(radius, RADIUS_M["min"], RADIUS_M["max"]), self._radius)
        J_B = np.concatenate([G, -(G @ r.d_end_d_L0[:, :, None])], axis=2)  # (4, 3, 4)
        J_A = r.d_tA_d_tB @ J_B
        J_A[:, :, 3] += r.d_tA_d_L0
        self._J = np.concatenate([J_B, J_A], axis=1)  # (4, 6, 4)
        self._y_a = np.concatenate([t_p, r.t_A_N], axis=1)  # (4, 6)
        self._x_a = np.concatenate([r.end_m + self._A, self._L0[:, None]], axis=1)  # B and L0 at the anchors
        self._C_int, self._C_drag = cable_damping_matrices(self._model, self._B, self._L0)
        self._BA = self._model.internal_damping_N_s(self._L0)
        self.anchorings += 1

    def _expansion(self) -> tuple[np.ndarray, np.ndarray]:
        """(t_B, t_A) (4, 6) and the distance from the anchor (4,) of the expansion at the current B and L0."""
        x = np.concatenate([np.broadcast_to(self._B, (4, 3)), self._L0[:, None]], axis=1) - self._x_a
        return self._y_a + (self._J @ x[:, :, None])[:, :, 0], np.sqrt((x * x).sum(1))

    def _loads(self) -> None:
        y, moved = self._expansion()
        if (moved > self._radius).any():
            self._anchor(y[:, :3], moved)
            y, _ = self._expansion()
        chord = self._B - self._A
        l = np.sqrt((chord * chord).sum(1))
        t = chord / l[:, None]
        strain_rate = (t @ self._v - l / self._L0 * self._rate) / self._L0
        f_B = (self._C_drag @ -self._v) - y[:, :3] - (self._BA * strain_rate)[:, None] * t
        tA = y[:, 3:]
        self._end = EndLoads(f_B, np.sqrt((tA * tA).sum(1)), np.sqrt((f_B * f_B).sum(1)))

    def set_lengths(self, L0_m: np.ndarray, rate_mps: np.ndarray) -> None:
        self._L0, self._rate = np.asarray(L0_m, float).reshape(4).copy(), np.asarray(rate_mps, float).reshape(4).copy()

    def advance(self, B_m: np.ndarray, dt_s: float) -> None:
        t0 = time.perf_counter()
        try:
            B = np.asarray(B_m, float).reshape(3)
            self._v = (B - self._B) / dt_s
            self._B, self._L0 = B.copy(), self._L0 + self._rate * dt_s
            self._loads()
            if not np.all(np.isfinite(self._end.force_B_N)):
                raise CableEngineError("quasi-static engine: non-finite cable force")
        finally:
            self.compute_time_s += time.perf_counter() - t0

    def end_loads(self) -> EndLoads:
        return self._end

    def lengths(self) -> np.ndarray:
        return self._L0.copy()

    def nodes(self) -> np.ndarray:
        """(4, :data:`PROFILE_POINTS`, 3): a drawing of the cables, the closed-form (Eq. 10) profile under the
        exact end force, its end's distance to B (the Eq. 7 error, mm) spread linearly along the cable, so
        that it runs from A to B."""
        t_B = self._expansion()[0][:, :3]
        prof = cable_profile(t_B, self._L0, PROFILE_POINTS, self._env, model="closed")
        xyz = prof.xyz_m
        s = np.linspace(0.0, 1.0, PROFILE_POINTS)[None, :, None]
        return self._A[:, None, :] + xyz + s * ((self._B[None, :] - self._A) - xyz[:, -1])[:, None, :]

    def energy(self) -> float:
        raise NotImplementedError("the quasi-static engine has no energy output (its cables have no kinetic energy "
                                  "and their drag is not conservative): use the MoorDyn engine for an energy record")
