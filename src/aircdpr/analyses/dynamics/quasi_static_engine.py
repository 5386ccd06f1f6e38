"""The quasi-static cable engine: each cable in its exact static shape at every coupling step (a second
:class:`~aircdpr.analyses.dynamics.engine.CableEngine`; MoorDyn stays the default).

The force on B of cable i is the exact elastic catenary's in the steady airflow (weight, elasticity and the
drag on the local tangent: :func:`aircdpr.kernels.cable.exact_cable_ends`) for the current chord
B - A_i and unstretched length L0_i; the cables have no mass of their own in the dynamics (their inertia,
about 1 % of the rod's effective mass, and their transverse modes, above the rod's, are left out: the
range where this holds, measured against MoorDyn, is :mod:`.fidelity`'s). Two damping forces are added to it, from B's velocity v_B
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

How the exact force is made fast (measured: bench/bench_batch.py, the README's "Measured"): an exact solution of
four cables with its derivatives costs ~60 us compiled, beyond the ~2 us a step may take, so the engine keeps per
cable a *first-order expansion about an exact solution* (t_a, c_a = end(t_a, L_a), L_a) with the kernel's
exact derivatives (complex step): t_B = t_a + G (c - c_a - d end/d L0 (L0 - L_a)), G = (d end/d t_B)^-1.
It is re-anchored, without iteration, at the expansion's own prediction t_p: (end(t_p), L0, t_p) is again an
exact solution, next to the current chord. The distance between anchors adapts so that the expansion's error
stays near :data:`FORCE_TOLERANCE_N`: at each re-anchoring the force error the old expansion made
(|G (c - end(t_p))|, second order in the distance d from the old anchor) gives its curvature h = error / d^2 and
the next radius sqrt(tol / h). A run keeps its last :data:`ANCHOR_CACHE` anchors and goes back to the nearest
that covers its state (a ring-down revisits them). The expansion, the re-anchoring and the loads are compiled
(:mod:`.quasi_static_kernel`, numba); a (much slower) table of the end force over (B - A, L0) or the batched
Newton at every step were the alternatives: the first needs a 4-D table per airflow at 0.05 % accuracy, the
second ~5 kernel calls a step.
"""

from __future__ import annotations

import time

import numpy as np

from ... import __version__
from ...kernels.cable import EXACT_STEPS, cable_profile, exact_tableau, solve_cable
from .engine import CableEngineError, EndLoads
from .model import CaptureModel

__all__ = ["QuasiStaticEngine", "QuasiStaticCables", "check_steady", "FORCE_TOLERANCE_N", "RADIUS_M", "PROFILE_POINTS",
           "SLACK_REASON", "NON_FINITE_REASON"]

# The expansion's target force error [N] per cable between anchors: 0.05 % of the initial design's
# ~1000 N tensions, far inside the 3 % on the peak tension asked of it (measured in tests/test_cable_engine_quasi_static.py)
FORCE_TOLERANCE_N = 0.5
# Bounds of the distance [m] (chord and unstretched length together) between anchors: the first radius
# before any curvature is measured, the smallest (a floor on the work) and the largest (the curvature
# estimate comes from one sample: never trusted beyond a few of the measured ~1 cm radii)
RADIUS_M = {"first": 5e-3, "min": 1e-3, "max": 5e-2}
PROFILE_POINTS = 11  # points of each cable's drawn profile (nodes())
# former anchors a run keeps (quasi_static_kernel.reanchor): a catch's ring-down revisits the same few centimetres;
# 16 of the ~1 cm radii cover its swing (more only lengthen the search, a few ns each)
ANCHOR_CACHE = 16
SLACK_REASON = "quasi-static engine: a cable went slack (the exact kernel cannot resolve it)"
NON_FINITE_REASON = "quasi-static engine: non-finite cable force"


class QuasiStaticCables:
    """The four cables of R runs at once, quasi-static on the exact cable model (the state and the step of
    :class:`QuasiStaticEngine`, batched over runs for :mod:`.batch`): unstretched lengths ``L0_m`` (R, 4),
    B ``B_m`` (R, 3), the exact static shapes under ``t_B_N`` (R, 4, 3) at the start (None: solved here).
    :meth:`advance` steps the runs ``rows`` (indices into R; None: all) and returns why those that failed did
    ({position in rows: reason}, empty when none did): a failed run's loads are left as they were, the
    others go on."""

    def __init__(self, model: CaptureModel, L0_m: np.ndarray, B_m: np.ndarray, t_B_N: np.ndarray | None = None):
        self._model, self._env = model, model.robot.cable
        self.A = np.asarray(model.robot.anchors_m, float)
        self.L0 = np.array(L0_m, float).reshape(-1, 4)
        R = self.L0.shape[0]
        self.B, self.rate, self.v = np.array(B_m, float).reshape(R, 3), np.zeros((R, 4)), np.zeros((R, 3))
        self.anchorings = np.zeros(R, int)  # re-anchorings of each run's expansion
        sol = solve_cable(np.zeros(3), self.B[:, None, :] - self.A, self.L0, self._env,
                          t_B0=None if t_B_N is None else np.asarray(t_B_N, float).reshape(R, 4, 3),
                          model="exact", tol=1e-13)
        if not np.all(sol.success):
            raise CableEngineError(f"quasi-static engine: no exact static shape at the start: {sol.reason}")
        self.radius = np.full((R, 4), RADIUS_M["first"])
        self.J, self.y_a, self.x_a = np.zeros((R, 4, 6, 4)), np.zeros((R, 4, 6)), np.zeros((R, 4, 4))
        self.C_drag, self.BA = np.zeros((R, 4, 3, 3)), np.zeros((R, 4))
        self.force_B_N, self.tension_A_N, self.tension_B_N = np.zeros((R, 4, 3)), np.zeros((R, 4)), np.zeros((R, 4))
        self.n_steps = np.ones((R, 4), np.int64)  # each cable's first step count at its next anchoring (refined there)
        env = self._env
        self.rk_a, self.rk_b = exact_tableau()
        self.cab = np.array([*env.wind, *env.weight, env.kn, env.kt, env.EA, *EXACT_STEPS, model.drag_normal,
                             model.drag_axial, 0.5 * model.air_density_kg_m3 * model.diameter_m, FORCE_TOLERANCE_N,
                             RADIUS_M["min"], RADIUS_M["max"]], float)  # quasi_static_kernel.anchor_run's constants
        K = ANCHOR_CACHE
        self.cache = (np.zeros((R, K, 4, 4)), np.zeros((R, K, 4, 6, 4)), np.zeros((R, K, 4, 6)), np.ones((R, K, 4)),
                      np.zeros((R, K, 4, 3, 3)), np.ones((R, K, 4), np.int64), np.zeros(R, np.int64),
                      np.zeros(R, np.int64))  # quasi_static_kernel.reanchor's former anchors
        rows = np.arange(R)
        self.anchor(rows, np.asarray(sol.t_B_N, float).reshape(R, 4, 3), np.zeros((R, 4)))
        why = self.loads(rows)
        if why:
            raise CableEngineError(next(iter(why.values())))

    def anchor(self, rows: np.ndarray, t_p: np.ndarray, moved_m: np.ndarray) -> np.ndarray:
        """Expand runs ``rows`` about the exact solutions (end(t_p), L0, t_p) (t_p (r, 4, 3)); ``moved_m``
        (r, 4) how far each cable was from its former anchor (0: none), to measure the former expansion's
        curvature and set the next radius. Returns (r,) True where a cable went slack (not anchored).

        The expansion is one affine map per cable from x = (c - c_a, L0 - L_a) (4,) to (t_B, t_A) (6,):
        t_B = t_a + G (dc - e_L dL), t_A = t_A,a + (d t_A / d t_B) (t_B - t_a) + (d t_A / d L0) dL
        (:func:`.quasi_static_kernel.reanchor`, the batch's too: a former anchor whose radius covers the
        current state, else a new one). A non-finite prediction or result raises
        :class:`CableEngineError`."""
        from .quasi_static_kernel import reanchor  # compiled (numba): imported when an engine runs

        slack = np.zeros(len(rows), bool)
        for j, i in enumerate(rows):
            why = reanchor(int(i), np.ascontiguousarray(t_p[j], float), np.ascontiguousarray(moved_m[j], float),
                           self.B, self.L0, self.A, self.cab, self.rk_a, self.rk_b, self.n_steps, self.radius,
                           self.J, self.y_a, self.x_a, self.C_drag, self.anchorings, self.cache)
            if why == 2:
                raise CableEngineError(NON_FINITE_REASON)
            slack[j] = why == 1
        done = rows[~slack]
        self.BA[done] = self._model.internal_damping_N_s(self.L0[done])
        return slack

    def expansion(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(t_B, t_A) (r, 4, 6) and the distance from the anchor (r, 4) of the expansion of runs ``rows``
        at their current B and L0."""
        x = np.concatenate([np.broadcast_to(self.B[rows][:, None, :], (len(self.B[rows]), 4, 3)),
                            self.L0[rows][..., None]], axis=-1) - self.x_a[rows]
        return self.y_a[rows] + (self.J[rows] @ x[..., None])[..., 0], np.sqrt((x * x).sum(-1))

    def loads(self, rows: np.ndarray) -> dict[int, str]:
        """The end loads of runs ``rows`` at their current state (re-anchoring where beyond the radius);
        why those that failed did ({position in rows: reason})."""
        y, moved = self.expansion(rows)
        out = (moved > self.radius[rows]).any(axis=1)
        why = {}
        if out.any():
            slack = self.anchor(rows[out], y[out][..., :3], moved[out])
            for j in np.flatnonzero(out)[slack]:
                why[int(j)] = SLACK_REASON
            y, _ = self.expansion(rows)
        chord = self.B[rows][:, None, :] - self.A
        l = np.sqrt((chord * chord).sum(-1))
        t = chord / l[..., None]
        L0, v = self.L0[rows], self.v[rows]
        strain_rate = ((t @ v[:, :, None])[..., 0] - l / L0 * self.rate[rows]) / L0
        f_B = (self.C_drag[rows] @ -v[:, None, :, None])[..., 0] - y[..., :3] - (self.BA[rows] * strain_rate)[..., None] * t
        tA = y[..., 3:]
        ok = np.ones(len(rows), bool)
        ok[list(why)] = False
        for j in np.flatnonzero(ok & ~np.all(np.isfinite(f_B), axis=(1, 2))):
            why[int(j)], ok[j] = NON_FINITE_REASON, False
        keep = rows[ok]
        self.force_B_N[keep], self.tension_A_N[keep] = f_B[ok], np.sqrt((tA[ok] * tA[ok]).sum(-1))
        self.tension_B_N[keep] = np.sqrt((f_B[ok] * f_B[ok]).sum(-1))
        return why

    def advance(self, B_m: np.ndarray, dt_s: float, rows: np.ndarray | None = None) -> dict[int, str]:
        """B of runs ``rows`` (None: all) moved to ``B_m`` (r, 3) over the step ``dt_s``, the lengths at their
        rates; their end loads; why those that failed did ({position in rows: reason})."""
        rows = np.arange(len(self.B)) if rows is None else np.asarray(rows)
        B = np.asarray(B_m, float).reshape(len(rows), 3)
        self.v[rows] = (B - self.B[rows]) / dt_s
        self.B[rows], self.L0[rows] = B, self.L0[rows] + self.rate[rows] * dt_s
        return self.loads(rows)

    def nodes(self, rows: np.ndarray) -> np.ndarray:
        """(r, 4, :data:`PROFILE_POINTS`, 3): a drawing of the cables of runs ``rows``, the closed-form
        (Eq. 10) profile under the exact end force, its end's distance to B (the Eq. 7 error, mm) spread
        linearly along the cable, so that it runs from A to B."""
        return self.draw(self.expansion(rows)[0][..., :3], self.L0[rows], self.B[rows])

    def draw(self, t_B_N: np.ndarray, L0_m: np.ndarray, B_m: np.ndarray) -> np.ndarray:
        """(..., 4, :data:`PROFILE_POINTS`, 3): cables of end forces ``t_B_N`` (..., 4, 3) and lengths ``L0_m``
        (..., 4) ending at ``B_m`` (..., 3), drawn as :meth:`nodes` says."""
        prof = cable_profile(t_B_N.reshape(-1, 3), L0_m.reshape(-1), PROFILE_POINTS, self._env, model="closed")
        xyz = prof.xyz_m.reshape(t_B_N.shape[:-1] + prof.xyz_m.shape[-2:])
        s = np.linspace(0.0, 1.0, PROFILE_POINTS)[:, None]
        end = B_m[..., None, :] - self.A
        return self.A[..., None, :] + xyz + s * (end - xyz[..., -1, :])[..., None, :]


class QuasiStaticEngine:
    """The four cables quasi-static on the exact cable model for one run (a
    :class:`~aircdpr.analyses.dynamics.engine.CableEngine`; the class is its
    :class:`~aircdpr.analyses.dynamics.engine.EngineFactory`): the cables start in the exact static
    shapes under ``t_B_N`` (None: solved here from B and L0); the step is the coupling step. The carrier's
    gust or turbulence (an airflow varying in time) is refused: ValueError naming ``carrier``. One run of
    :class:`QuasiStaticCables`."""

    name = "quasi-static"
    description = "quasi-static exact cables (elastic catenary in the airflow, linearised drag and internal damping)"

    def __init__(self, model: CaptureModel, L0_m: np.ndarray, B_m: np.ndarray, t_B_N: np.ndarray | None = None,
                 L0_min_m: np.ndarray | None = None, *, duration_s: float | None = None):
        check_steady(model)
        self.dt_s, self.version, self.compute_time_s = model.coupling_dt_s, f"aircdpr {__version__}", 0.0
        self._c = QuasiStaticCables(model, np.reshape(L0_m, (1, 4)), np.reshape(B_m, (1, 3)),
                                    None if t_B_N is None else np.reshape(t_B_N, (1, 4, 3)))
        self._rows = np.zeros(1, int)

    @property
    def anchorings(self) -> int:
        """Re-anchorings of the expansion (each one batched kernel call)."""
        return int(self._c.anchorings[0])

    @property
    def _B(self) -> np.ndarray:
        return self._c.B[0]

    @property
    def _v(self) -> np.ndarray:
        return self._c.v[0]

    def __enter__(self) -> "QuasiStaticEngine":
        return self

    def __exit__(self, *exc) -> None:
        pass

    def _loads(self) -> None:
        why = self._c.loads(self._rows).get(0)
        if why:
            raise CableEngineError(why)

    def set_lengths(self, L0_m: np.ndarray, rate_mps: np.ndarray) -> None:
        self._c.L0[0], self._c.rate[0] = np.asarray(L0_m, float).reshape(4), np.asarray(rate_mps, float).reshape(4)

    def advance(self, B_m: np.ndarray, dt_s: float) -> None:
        t0 = time.perf_counter()
        try:
            why = self._c.advance(np.reshape(B_m, (1, 3)), dt_s, self._rows).get(0)
            if why:
                raise CableEngineError(why)
        finally:
            self.compute_time_s += time.perf_counter() - t0

    def end_loads(self) -> EndLoads:
        c = self._c
        return EndLoads(c.force_B_N[0].copy(), c.tension_A_N[0].copy(), c.tension_B_N[0].copy())

    def lengths(self) -> np.ndarray:
        return self._c.L0[0].copy()

    def nodes(self) -> np.ndarray:
        """(4, :data:`PROFILE_POINTS`, 3): :meth:`QuasiStaticCables.nodes` of this run."""
        return self._c.nodes(self._rows)[0]

    def energy(self) -> float:
        raise NotImplementedError("the quasi-static engine has no energy output (its cables have no kinetic energy "
                                  "and their drag is not conservative): use the MoorDyn engine for an energy record")


def check_steady(model: CaptureModel) -> None:
    """Refuse (ValueError naming ``engine``) a carrier's gust or turbulence: the quasi-static cables hold the
    steady airflow only."""
    if model.airflow is not None:
        raise ValueError("engine: the quasi-static engine holds the steady airflow only: the carrier's gust or "
                         "turbulence (carrier.gust_amplitude_mps, carrier.turbulence_intensity_mps) needs the MoorDyn engine")
