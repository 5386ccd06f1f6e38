"""The exact cable model's fixed-step Runge-Kutta integration, compiled (numba): the loop of
:func:`aircdpr.kernels.cable.exact_cable_ends` over cables and steps.

Why by hand and compiled: the integration is our own scheme (DOP853's tableau at fixed steps, the kink of the
friction term split out, the complex step carried through for exact derivatives), and as whole-array numpy
operations a call costs ~5 ms whatever the number of cables (a dozen stages of a few dozen small-array
operations per step): the quasi-static cable engine re-anchors its expansions thousands of times a run and the
statics call it in every Newton iteration. Compiled, a cable costs microseconds. The algebra is
:func:`aircdpr.kernels.cable._exact_rhs`'s (a test checks the two agree), in scalar form; every quantity is
complex (a real input has a zero imaginary part, which changes no real part: the complex-step rules of
:mod:`aircdpr.ground.csmath` decide on real parts and carry the imaginary part to first order).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["cable_ends", "steps_needed", "steps_needed_many", "rhs_columns"]


@njit(cache=True, error_model="numpy")
def _csqrt(z):
    """csmath.sqrt: the first-order complex-step rule."""
    r = math.sqrt(z.real)
    return complex(r, z.imag / (2.0 * r))


@njit(cache=True, error_model="numpy")
def _crsqrt(z):
    """csmath.rsqrt: 1/sqrt, the first-order complex-step rule."""
    r = 1.0 / math.sqrt(z.real)
    return complex(r, (-0.5 * z.imag) * (r * r * r))


@njit(cache=True, error_model="numpy")
def _rhs(T, V, w, kn, kt, EA, a3, q, d):
    """_exact_rhs of one tension T (3,) complex: the load q (3,) and, when d is not None, dr/dl (3,)."""
    a2 = T[0] * T[0] + T[1] * T[1] + T[2] * T[2]
    itm = _crsqrt(a2)  # 1/|T|
    if a3 == 0.0:
        for k in range(3):
            q[k] = w[k]
    else:
        a1 = T[0] * V[0] + T[1] * V[1] + T[2] * V[2]
        ratio = a1 * (itm * itm)
        inside = a3 - a1 * ratio  # |V_wn|^2
        c0 = kn * _csqrt(inside) if inside.real > 1e-300 * a3 else 0.0j
        abs_a1 = -a1 if a1.real < 0 else a1
        c1 = ratio * (kt * abs_a1 * itm - c0)
        for k in range(3):
            q[k] = c0 * V[k] + c1 * T[k] + w[k]
    f = 1.0 / EA + itm
    for k in range(3):
        d[k] = f * T[k]


@njit(cache=True, error_model="numpy")
def rhs_columns(T: np.ndarray, V: np.ndarray, w: np.ndarray, kn: float, kt: float, EA: float) -> tuple[np.ndarray,
                np.ndarray]:
    """(q, dr) (3, m) complex of tensions T (3, m) complex: :func:`_rhs` per column."""
    m = T.shape[1]
    q, dr = np.empty((3, m), np.complex128), np.empty((3, m), np.complex128)
    t, qc, dc = np.empty(3, np.complex128), np.empty(3, np.complex128), np.empty(3, np.complex128)
    a3 = V[0] * V[0] + V[1] * V[1] + V[2] * V[2]
    for j in range(m):
        for k in range(3):
            t[k] = T[k, j]
        _rhs(t, V, w, kn, kt, EA, a3, qc, dc)
        for k in range(3):
            q[k, j], dr[k, j] = qc[k], dc[k]
    return q, dr


@njit(cache=True, error_model="numpy")
def _rk_step(T0, hL, A, B, V, w, kn, kt, EA, a3, K, Ts, d, T1, dr):
    """One step of length hL [m] from T0 (3,): T1 (3,) after it, dr (3,) the position's increment, K[0] the
    load at T0 (K (stages, 3) the stages)."""
    stages = B.shape[0]
    for k in range(3):
        dr[k] = 0.0
    for s in range(stages):
        for k in range(3):
            acc = 0.0j
            for j in range(s):
                acc += A[s, j] * K[j, k]
            Ts[k] = T0[k] + hL * acc if s > 0 else T0[k]
        _rhs(Ts, V, w, kn, kt, EA, a3, K[s], d)
        if B[s] != 0.0:
            for k in range(3):
                dr[k] = dr[k] + B[s] * d[k]
    for k in range(3):
        acc = 0.0j
        for j in range(stages):
            acc += B[j] * K[j, k]
        T1[k] = T0[k] + hL * acc
        dr[k] = hL * dr[k]


@njit(cache=True, error_model="numpy")
def _integrate_one(tb, L, n_steps, V, w, kn, kt, EA, A, B, a3, S, K, K2, T_out, r_out):
    """One cable (tb (3,) complex, L [m]) from B to A in ``n_steps`` equal steps of the tableau's scheme
    into T_out (t_A), r_out (r_B - r_A) (3,); returns the smallest and largest |T| at the step points. Where
    V_w . T changes sign within a step, the friction term kt |V_w.T| V_wt has a kink (its second derivative
    jumps), which costs an 8th-order step its order: the crossing is located on the step's cubic Hermite
    interpolant of V_w . T (a few Newton iterations; the kink is then O(h^4) from the split, an error of
    O(h^12)) and the step redone as two. S (12, 3), K, K2 (stages, 3): scratch."""
    kinks = kt > 0 and a3 > 0
    T, T1, Tm, T2, r, dr = S[0], S[1], S[2], S[3], S[4], S[5]
    dr1, dr2, Ts, d, f0, f1 = S[6], S[7], S[8], S[9], S[10], S[11]
    hL = L / n_steps
    for k in range(3):
        T[k], r[k] = tb[k], 0.0j
    tm = math.sqrt((T[0] * T[0] + T[1] * T[1] + T[2] * T[2]).real)
    tmin = tmax = tm
    for _ in range(n_steps):
        _rk_step(T, hL, A, B, V, w, kn, kt, EA, a3, K, Ts, d, T1, dr)
        if kinks:
            a0 = T[0] * V[0] + T[1] * V[1] + T[2] * V[2]
            a1 = T1[0] * V[0] + T1[1] * V[1] + T1[2] * V[2]
            if a0.real * a1.real < 0.0:  # the kink of kt |V_w.T| within the step: split it there
                for k in range(3):
                    f0[k] = K[0, k]
                _rhs(T1, V, w, kn, kt, EA, a3, f1, d)
                d0 = hL * (f0[0] * V[0] + f0[1] * V[1] + f0[2] * V[2])
                d1 = hL * (f1[0] * V[0] + f1[1] * V[1] + f1[2] * V[2])
                th = a0 / (a0 - a1)
                for _i in range(4):  # Newton on the step's cubic Hermite interpolant of V_w . T
                    t2, t3 = th * th, th * th * th
                    p = (2 * t3 - 3 * t2 + 1) * a0 + (t3 - 2 * t2 + th) * d0 + (3 * t2 - 2 * t3) * a1 + (t3 - t2) * d1
                    dp = (6 * t2 - 6 * th) * (a0 - a1) + (3 * t2 - 4 * th + 1) * d0 + (3 * t2 - 2 * th) * d1
                    th = th - p / dp
                if not (th.real > 0.0 and th.real < 1.0):
                    th = a0 / (a0 - a1)
                _rk_step(T, hL * th, A, B, V, w, kn, kt, EA, a3, K2, Ts, d, Tm, dr1)
                _rk_step(Tm, hL * (1.0 - th), A, B, V, w, kn, kt, EA, a3, K2, Ts, d, T2, dr2)
                for k in range(3):
                    T1[k], dr[k] = T2[k], dr1[k] + dr2[k]
        for k in range(3):
            T[k], r[k] = T1[k], r[k] + dr[k]
        tm = math.sqrt((T[0] * T[0] + T[1] * T[1] + T[2] * T[2]).real)
        tmin, tmax = min(tmin, tm), max(tmax, tm)
    for k in range(3):
        T_out[k], r_out[k] = T[k], r[k]
    return tmin, tmax


@njit(cache=True, error_model="numpy")
def steps_needed(L: float, tmin: float, qmax: float, turn_per_step: float, max_steps: int) -> int:
    """kernels.cable._steps_needed for one cable: the step count from the curvature (2^k or 3 2^k), 2 max_steps
    beyond the limit."""
    turn = qmax * L / tmin if tmin > 0 else math.inf
    n = math.ceil(max(turn / turn_per_step, 1.0)) if math.isfinite(turn) else math.inf
    if not (math.isfinite(n) and n <= max_steps):
        return 2 * max_steps
    p2 = 2.0 ** math.ceil(math.log2(n))
    return int(0.75 * p2 if 0.75 * p2 >= n else p2)


@njit(cache=True, error_model="numpy")
def steps_needed_many(L: np.ndarray, tmin: np.ndarray, qmax: float, turn_per_step: float, max_steps: int) -> np.ndarray:
    """:func:`steps_needed` of cables L, tmin (m,)."""
    out = np.empty(L.shape[0], np.int64)
    for j in range(L.shape[0]):
        out[j] = steps_needed(L[j], tmin[j], qmax, turn_per_step, max_steps)
    return out


@njit(cache=True, error_model="numpy")
def cable_ends(tb: np.ndarray, L: np.ndarray, n_first: np.ndarray, check: bool, derivatives: bool, V: np.ndarray,
               w: np.ndarray, kn: float, kt: float, EA: float, A: np.ndarray, B: np.ndarray, h: float,
               turn_per_step: float, max_steps: int,
               unresolved_steps: int, end: np.ndarray, tA: np.ndarray, jac: np.ndarray, used: np.ndarray,
               n_final: np.ndarray, tmax: np.ndarray) -> None:
    """kernels.cable.exact_cable_ends's integrations: cables tb (m, 3) real, L (m,), each from ``n_first`` (m,)
    steps, with ``check`` redone finer while the smallest tension met says the count was optimistic (up to
    ``max_steps``; beyond, unresolved: integrated with ``unresolved_steps``). Fills end, tA (m, 3), with
    ``derivatives`` jac (m, 6, 4) (the complex step ``h`` along t_B: 3 copies; L0's column from the integrands
    at A), used (m,) the steps of the result, n_final (m,) the count asked last (> max_steps: unresolved),
    tmax (m,)."""
    m = tb.shape[0]
    stages = B.shape[0]
    a3 = V[0] * V[0] + V[1] * V[1] + V[2] * V[2]
    qmax = max(kn, kt) * a3 + math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    S = np.empty((12, 3), np.complex128)
    K, K2 = np.empty((stages, 3), np.complex128), np.empty((stages, 3), np.complex128)
    t3 = np.empty(3, np.complex128)
    TA, R = np.empty((3, 3), np.complex128), np.empty((3, 3), np.complex128)
    q, d = np.empty(3, np.complex128), np.empty(3, np.complex128)
    copies = 3 if derivatives else 1
    for j in range(m):
        n = n_first[j]
        while True:
            nr = n if n <= max_steps else unresolved_steps
            tlo, thi = 0.0, 0.0
            for c in range(copies):  # the copies t_B + ih e_c
                for k in range(3):
                    t3[k] = complex(tb[j, k], h if (derivatives and k == c) else 0.0)
                lo, hi = _integrate_one(t3, L[j], nr, V, w, kn, kt, EA, A, B, a3, S, K, K2, TA[c], R[c])
                if c == 0:
                    tlo, thi = lo, hi
            for k in range(3):
                end[j, k], tA[j, k] = R[0, k].real, TA[0, k].real
            used[j], tmax[j] = nr, thi
            if not check:
                break
            need = steps_needed(L[j], tlo, qmax, turn_per_step, max_steps)
            if need > n and n <= max_steps:
                n = need
                if need <= max_steps:
                    continue
            break
        n_final[j] = n
        if derivatives:
            for c in range(3):
                for k in range(3):
                    jac[j, k, c] = R[c, k].imag / h
                    jac[j, 3 + k, c] = TA[c, k].imag / h
            # L0 only sets where the integration stops: the integrands at A, dr/dl = T/EA + T/|T| and dT/du = q(T)
            for k in range(3):
                t3[k] = complex(tA[j, k], 0.0)
            _rhs(t3, V, w, kn, kt, EA, a3, q, d)
            for k in range(3):
                jac[j, k, 3], jac[j, 3 + k, 3] = d[k].real, q[k].real
