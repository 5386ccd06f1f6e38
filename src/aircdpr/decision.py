"""Decision making on a set of alternatives (pymoo's ``mcdm`` role): which designs no other beats
(Pareto mask) and which one to take (TOPSIS). Pure numpy on criteria arrays: it knows nothing of
databases or optimisers, so any front (NSGA-II's, the exact one) can be judged the same way."""

from __future__ import annotations

import numpy as np

__all__ = ["pareto_mask", "topsis"]

def pareto_mask(F) -> np.ndarray:
    """True for rows of F (n, k) (all criteria minimised) that no other row dominates.

    Row j dominates row i when it is no worse in every criterion and better in one; equal rows do
    not dominate each other (both are kept). Rows are visited in lexicographic order, in which no
    row is dominated by a later one: every visited row is on the front and removes the rows it
    dominates, so the work is (front size) x n, not n^2 (6912 designs: 40 ms)."""
    F = np.asarray(F, float)
    if F.ndim != 2:
        raise ValueError("pareto_mask: F must be (n, k)")
    alive = np.lexsort(F.T[::-1])
    i = 0
    while i < alive.size:
        f = F[alive[i]]
        rest = F[alive]
        keep = np.any(rest < f, 1) | np.all(rest == f, 1)  # not dominated by f (f itself stays)
        i = int(keep[:i].sum()) + 1  # the survivors before i were processed already
        alive = alive[keep]
    mask = np.zeros(F.shape[0], bool)
    mask[alive] = True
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
