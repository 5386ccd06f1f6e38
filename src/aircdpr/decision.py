"""Decision making on a set of alternatives (pymoo's ``mcdm`` role): which designs no other beats
(Pareto mask) and which one to take (TOPSIS). Pure numpy on criteria arrays: it knows nothing of
databases or optimisers, so any front (NSGA-II's, the exact one) can be judged the same way."""

from __future__ import annotations

import numpy as np

__all__ = ["pareto_mask", "topsis"]

_CHUNK = 256  # rows compared against all others at once: (256, n, k) booleans, ~5 MB for n = 6912


def pareto_mask(F) -> np.ndarray:
    """True for rows of F (n, k) (all criteria minimised) that no other row dominates.

    Row j dominates row i when it is no worse in every criterion and better in one; equal rows do
    not dominate each other (both are kept)."""
    F = np.asarray(F, float)
    if F.ndim != 2:
        raise ValueError("pareto_mask: F must be (n, k)")
    mask = np.empty(F.shape[0], bool)
    for i in range(0, F.shape[0], _CHUNK):
        f = F[i:i + _CHUNK, None, :]  # (c, 1, k) against (1, n, k)
        dominated = (np.all(F[None] <= f, -1) & np.any(F[None] < f, -1)).any(1)
        mask[i:i + _CHUNK] = ~dominated
    return mask


def topsis(F, weights, benefit) -> tuple[int, np.ndarray]:
    """TOPSIS (Hwang and Yoon): index of the alternative closest to the ideal, and all closeness
    coefficients. F (n, k) criteria values, weights (k,), benefit (k,) True where larger is better.

    Vector normalisation r_ij = f_ij / ||f_j||, weighted v = w r; ideal = best per criterion,
    anti-ideal = worst; closeness = d- / (d+ + d-). Ours because pymoo has no TOPSIS.
    """
    F = np.asarray(F, float)
    w = np.asarray(weights, float)
    benefit = np.asarray(benefit, bool)
    if F.ndim != 2 or F.shape[1] != w.size or benefit.size != w.size:
        raise ValueError("topsis: F must be (n, k) with k weights and k benefit flags")
    norm = np.linalg.norm(F, axis=0)
    V = w * F / np.where(norm > 0, norm, 1.0)
    ideal = np.where(benefit, V.max(0), V.min(0))
    anti = np.where(benefit, V.min(0), V.max(0))
    d_plus = np.linalg.norm(V - ideal, axis=1)
    d_minus = np.linalg.norm(V - anti, axis=1)
    closeness = d_minus / np.where(d_plus + d_minus > 0, d_plus + d_minus, 1.0)
    return int(np.argmax(closeness)), closeness
