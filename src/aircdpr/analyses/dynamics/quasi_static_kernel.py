"""The quasi-static cables' expansion and re-anchoring, compiled (numba): what
:class:`~.quasi_static_engine.QuasiStaticCables` and the batched catch (:mod:`.batch_kernel`) both run.

Why by hand and compiled: a re-anchoring is four exact-cable integrations with their derivatives and the expansion's
algebra, thousands of times a run; as numpy calls it cost ~5 ms, compiled ~0.1 ms. IEEE semantics (no fast-math);
``error_model="numpy"``: a division by zero gives inf or NaN, as in numpy, which the callers' checks catch.

Layout: every array's first axis is the run (R); the caller owns all state, updated in place.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...kernels.cable_rk import cable_ends

__all__ = ["anchor_run", "reanchor", "expansion"]


@njit(cache=True, error_model="numpy")
def expansion(i: int, B: np.ndarray, L0: np.ndarray, J: np.ndarray, y_a: np.ndarray, x_a: np.ndarray, y: np.ndarray,
              moved: np.ndarray) -> None:
    """The cables' expansion of run i at its B and L0: y (4, 6) = (t_B, t_A), moved (4,) the distance from the
    anchor."""
    for c in range(4):
        x0, x1, x2, x3 = B[i, 0] - x_a[i, c, 0], B[i, 1] - x_a[i, c, 1], B[i, 2] - x_a[i, c, 2], L0[i, c] - x_a[i, c, 3]
        moved[c] = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2 + x3 * x3)
        for r in range(6):
            y[c, r] = y_a[i, c, r] + (J[i, c, r, 0] * x0 + J[i, c, r, 1] * x1 + J[i, c, r, 2] * x2 + J[i, c, r, 3] * x3)


@njit(cache=True, error_model="numpy")
def _inverse3(M):
    """The inverse of a 3 x 3 matrix by its adjugate (LAPACK's general inverse compiles slowly in numba; the
    Jacobian d end / d t_B of a taut cable is well conditioned: EA / L0 against the tension's geometric
    stiffness, a condition number of ~1e3)."""
    a, b, c, d, e, f, g, h, k = M[0, 0], M[0, 1], M[0, 2], M[1, 0], M[1, 1], M[1, 2], M[2, 0], M[2, 1], M[2, 2]
    A0, B0, C0 = e * k - f * h, f * g - d * k, d * h - e * g
    det = a * A0 + b * B0 + c * C0
    out = np.empty((3, 3))
    out[0, 0], out[0, 1], out[0, 2] = A0 / det, (c * h - b * k) / det, (b * f - c * e) / det
    out[1, 0], out[1, 1], out[1, 2] = B0 / det, (a * k - c * g) / det, (c * d - a * f) / det
    out[2, 0], out[2, 1], out[2, 2] = C0 / det, (b * g - a * h) / det, (a * e - b * d) / det
    return out


@njit(cache=True, error_model="numpy")
def anchor_run(i: int, t_p: np.ndarray, moved: np.ndarray, B: np.ndarray, L0: np.ndarray, A: np.ndarray,
               cab: np.ndarray, rk_a: np.ndarray, rk_b: np.ndarray, n_steps: np.ndarray, radius: np.ndarray,
               J: np.ndarray, y_a: np.ndarray, x_a: np.ndarray, C_drag: np.ndarray, anchorings: np.ndarray) -> int:
    """Re-anchor the four cables of run i at the exact solutions (end(t_p), L0, t_p) (t_p (4, 3) the expansion's
    prediction; moved (4,) each cable's distance from its former anchor, 0: none): the expansion
    QuasiStaticCables.anchor describes, its radius from the former expansion's error, the cables' linearised
    drag C_drag (rod_motion.cable_damping_matrices' formula), each cable's step count for the next time.
    ``cab`` the constants (airflow (3), weight (3), kn, kt, EA, the complex step, the turn per step, the
    largest and the unresolved step counts, c_n, c_t, 0.5 rho_a d, the force tolerance, the smallest and the
    largest radius). Returns 0, or 1 where a cable is slack (unresolved) or 2 not finite: nothing changed then."""
    V, w = cab[0:3].copy(), cab[3:6].copy()  # contiguous: cable_ends' one compiled signature (exact_cable_ends')
    tb = np.empty((4, 3))
    for c in range(4):
        for r in range(3):
            tb[c, r] = t_p[c, r]
            if not math.isfinite(t_p[c, r]):
                return 2
        if tb[c, 0] == 0.0 and tb[c, 1] == 0.0 and tb[c, 2] == 0.0:
            return 2
    L = np.empty(4)
    for c in range(4):
        L[c] = L0[i, c]
    end, tA, jac = np.empty((4, 3)), np.empty((4, 3)), np.empty((4, 6, 4))
    used, n_final, tmax = np.empty(4, np.int64), np.empty(4, np.int64), np.empty(4)
    cable_ends(tb, L, n_steps[i].copy(), True, True, V, w, cab[6], cab[7], cab[8], rk_a, rk_b, cab[9], cab[10],
               int(cab[11]), int(cab[12]), end, tA, jac, used, n_final, tmax)
    for c in range(4):
        if n_final[c] > cab[11]:
            return 1
        for r in range(3):
            if not (math.isfinite(end[c, r]) and math.isfinite(tA[c, r])):
                return 2
    cn, ct, half_rho_d, tol, r_min, r_max = cab[13], cab[14], cab[15], cab[16], cab[17], cab[18]
    for c in range(4):
        G = _inverse3(jac[c, :3, :3])
        eL = np.empty(3)
        for r in range(3):
            eL[r] = G[r, 0] * jac[c, 0, 3] + G[r, 1] * jac[c, 1, 3] + G[r, 2] * jac[c, 2, 3]
        if moved[c] > 0:  # the former expansion's force error at this chord: second order in the move
            e0, e1, e2 = B[i, 0] - A[c, 0] - end[c, 0], B[i, 1] - A[c, 1] - end[c, 1], B[i, 2] - A[c, 2] - end[c, 2]
            g0 = G[0, 0] * e0 + G[0, 1] * e1 + G[0, 2] * e2
            g1 = G[1, 0] * e0 + G[1, 1] * e1 + G[1, 2] * e2
            g2 = G[2, 0] * e0 + G[2, 1] * e1 + G[2, 2] * e2
            err = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
            radius[i, c] = min(max(math.sqrt(tol / max(err, 1e-300)) * moved[c], r_min), r_max)
        for r in range(3):  # t_B = t_a + G (dc - e_L dL); t_A = t_A,a + (d t_A / d t_B) (t_B - t_a) + (d t_A / d L0) dL
            for q in range(3):
                J[i, c, r, q] = G[r, q]
            J[i, c, r, 3] = -eL[r]
        for r in range(3):
            for q in range(4):
                acc = 0.0
                for p in range(3):
                    acc += jac[c, 3 + r, p] * J[i, c, p, q]
                J[i, c, 3 + r, q] = acc
            J[i, c, 3 + r, 3] += jac[c, 3 + r, 3]
        for r in range(3):
            y_a[i, c, r], y_a[i, c, 3 + r] = tb[c, r], tA[c, r]
            x_a[i, c, r] = end[c, r] + A[c, r]
        x_a[i, c, 3] = L[c]
        n_steps[i, c] = n_final[c]
        # the cable's drag, linearised about the airflow, projected on B (rod_motion.cable_damping_matrices)
        h0, h1, h2 = B[i, 0] - A[c, 0], B[i, 1] - A[c, 1], B[i, 2] - A[c, 2]
        l = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
        t = (h0 / l, h1 / l, h2 / l)
        Vt = t[0] * V[0] + t[1] * V[1] + t[2] * V[2]
        Vn = (V[0] - Vt * t[0], V[1] - Vt * t[1], V[2] - Vt * t[2])
        vn = math.sqrt(Vn[0] * Vn[0] + Vn[1] * Vn[1] + Vn[2] * Vn[2])
        vd = vn if vn > 0 else 1.0
        f = L[c] / 3.0 * half_rho_d
        for r in range(3):
            for q in range(3):
                tt = t[r] * t[q]
                normal = cn * (vn * ((1.0 if r == q else 0.0) - tt) + Vn[r] * Vn[q] / vd)
                C_drag[i, c, r, q] = f * (normal + (2.0 * np.pi * ct * abs(Vt)) * tt)
    anchorings[i] += 1
    return 0


@njit(cache=True, error_model="numpy")
def reanchor(i: int, t_p: np.ndarray, moved: np.ndarray, B: np.ndarray, L0: np.ndarray, A: np.ndarray,
             cab: np.ndarray, rk_a: np.ndarray, rk_b: np.ndarray, n_steps: np.ndarray, radius: np.ndarray,
             J: np.ndarray, y_a: np.ndarray, x_a: np.ndarray, C_drag: np.ndarray, anchorings: np.ndarray,
             cache: tuple) -> int:
    """Run i's expansion beyond its radius: take the nearest of its former anchors whose radius covers the
    current (B, L0) for all four cables (the ratio of distance to radius, the worst cable's, the least), else
    :func:`anchor_run` a new one at the prediction ``t_p`` and keep it. ``cache`` = (x_a (R, K, 4, 4), J (R, K, 4,
    6, 4), y_a (R, K, 4, 6), radius (R, K, 4), C_drag (R, K, 4, 3, 3), n_steps (R, K, 4), filled (R,), next (R,)):
    the run's last K anchors. Why: a ring-down swings B back and forth over the same few centimetres, each
    former anchor exact within its radius there. Returns :func:`anchor_run`'s status (0 for a former anchor)."""
    cx, cJ, cy, cr, cC, cn, filled, nxt = cache
    best, best_k = 1.0, -1
    for k in range(filled[i]):
        worst = 0.0
        for c in range(4):
            d0, d1, d2 = B[i, 0] - cx[i, k, c, 0], B[i, 1] - cx[i, k, c, 1], B[i, 2] - cx[i, k, c, 2]
            d3 = L0[i, c] - cx[i, k, c, 3]
            worst = max(worst, math.sqrt(d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3) / cr[i, k, c])
        if worst <= best:
            best, best_k = worst, k
    if best_k >= 0:
        J[i], y_a[i], x_a[i] = cJ[i, best_k], cy[i, best_k], cx[i, best_k]
        radius[i], C_drag[i] = cr[i, best_k], cC[i, best_k]
        n_steps[i] = cn[i, best_k]
        return 0
    why = anchor_run(i, t_p, moved, B, L0, A, cab, rk_a, rk_b, n_steps, radius, J, y_a, x_a, C_drag, anchorings)
    if why == 0:
        k = nxt[i]
        cJ[i, k], cy[i, k], cx[i, k] = J[i], y_a[i], x_a[i]
        cr[i, k], cC[i, k], cn[i, k] = radius[i], C_drag[i], n_steps[i]
        nxt[i] = (k + 1) % cx.shape[1]
        filled[i] = min(filled[i] + 1, cx.shape[1])
    return why
