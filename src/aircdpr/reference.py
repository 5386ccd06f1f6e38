"""The Figure 13 analysis: error and cable tensions vs CTLL at the reference points C1, C2, C3, and
the plateau rule that says where the error curve levels off (:data:`PLATEAU_RULE`).

An analysis: it takes parameters (or computed maps) and returns plain results; it writes no file.
"""

from __future__ import annotations

import numpy as np

from .params import Params

__all__ = ["PLATEAU_FRACTION", "PLATEAU_FRACTIONS", "PLATEAU_RULE", "plateau_ctll", "levelling", "reference_sweep"]


PLATEAU_FRACTION = 0.05  # the plateau rule's band (reference_points.csv: plateau_ctll_N)
PLATEAU_FRACTIONS = (0.03, 0.05, 0.07)  # the rule at other bands, to show how the result moves
PLATEAU_RULE = ("plateau CTLL = the lowest CTLL level from which the error stays within {pct:g} % of its total "
                "drop (error at the lowest level - error at the highest) above the error at the highest level")


def plateau_ctll(levels, error, fraction: float = PLATEAU_FRACTION) -> float:
    """The CTLL [N] where an error curve levels off, by the rule of :data:`PLATEAU_RULE`.

    The lowest level from which e - e[-1] <= fraction (e[0] - e[-1]) holds at every higher level.
    NaN with fewer than 3 levels or a failed point; the lowest level if the error does not fall.
    The result depends on the band, the level spacing and the highest level (it is measured from
    the error there): :func:`levelling` says whether the curve has levelled off within the range.
    """
    c, e = np.asarray(levels, float), np.asarray(error, float)
    if c.size < 3 or not np.isfinite(e).all():
        return float("nan")
    drop = e[0] - e[-1]
    if drop <= 0:
        return float(c[0])
    inside = e - e[-1] <= fraction * drop
    # the first index of the final run of True (the last level is always inside)
    outside = np.nonzero(~inside)[0]
    return float(c[0 if outside.size == 0 else outside[-1] + 1])


def levelling(levels, error, fraction: float = PLATEAU_FRACTION) -> tuple[bool, str]:
    """(levelled_off, note): has the error curve levelled off within the CTLL range?

    Not levelled off when there are fewer than 3 levels, a point failed, the error does not fall,
    or the curve is still falling at the top: continued at its last step's slope over another range
    of the same width, the error would fall by more than the plateau band (fraction x total drop),
    so a wider range would move the plateau. A minimum followed by a rise larger than the band is
    noted (the curve has levelled off, the plateau is measured from a higher top value).
    """
    c, e = np.asarray(levels, float), np.asarray(error, float)
    if c.size < 3:
        return False, f"only {c.size} CTLL level(s): no plateau (needs at least 3)"
    if not np.isfinite(e).all():
        return False, f"the solution failed at {int((~np.isfinite(e)).sum())} of {c.size} levels: no plateau"
    drop = e[0] - e[-1]
    if drop <= 0:
        return False, f"the error does not fall from {c[0]:g} to {c[-1]:g} N: no plateau"
    last = e[-2] - e[-1]
    projected = last / (c[-1] - c[-2]) * (c[-1] - c[0])
    if projected > fraction * drop:
        return False, (f"still falling at the top level: the last step ({c[-2]:g} to {c[-1]:g} N) lowers the error "
                       f"by {100 * last / drop:.2g} % of the total drop; at that slope it would fall "
                       f"{100 * projected / drop:.2g} % more over another {c[-1] - c[0]:g} N "
                       f"(band {100 * fraction:g} %)")
    j = int(np.argmin(e))
    rise = e[-1] - e[j]
    if j < c.size - 1 and rise > fraction * drop:
        return True, (f"minimum at {c[j]:g} N, then rises by {100 * rise / drop:.2g} % of the total drop "
                      f"to {c[-1]:g} N")
    return True, ""


def reference_sweep(params: Params, levels=None, compensated: bool = False, kinematics: str | None = None,
                    maps=None):
    """Error and cable tensions vs CTLL at the reference points C1, C2, C3 (Figure 13).

    With ``maps`` (results of :func:`aircdpr.workspace.workspace_map`), the values are read from
    them at the reference points (the very numbers of map.csv), with their levels, inverse mode and
    power kinematics; a reference point off their grid is evaluated alone in the same mode. Else
    only the three points are evaluated at ``levels`` (default the preset's). Each point also
    gets its plateau CTLL (:func:`plateau_ctll`) at 3, 5, 7 % and :func:`levelling`'s verdict.
    """
    from .statics import robot_model
    from .workspace import evaluate_points, reference_points
    refs = reference_points(params)
    robot = robot_model(params)
    P = np.stack(list(refs.values()))
    if maps is not None:
        levels = np.array([r.ctll_N for r in maps], float)
        compensated = bool(maps[0].inverse.compensated)
        kinematics = maps[0].kinematics
        res = []
        for r in maps:
            hit = np.all(np.isclose(r.P_m[None, :, :], P[:, None, :], atol=1e-9), -1)
            if hit.any(1).all():
                idx = hit.argmax(1)
                res.append((r, idx))
            else:
                res.append((evaluate_points(P, r.ctll_N, params, compensated, kinematics, robot), np.arange(len(P))))
    else:
        levels = np.asarray(params.analysis.ctll_levels_N if levels is None else levels, float)
        res = [(evaluate_points(P, c, params, compensated, kinematics, robot), np.arange(len(P))) for c in levels]
    kin = res[0][0].kinematics
    out = {}
    for j, name in enumerate(refs):
        d = {
            "point_m": P[j], "ctll_N": levels, "compensated": compensated, "kinematics": kin,
            "error_m": np.array([r.error_m[i[j]] for r, i in res]),
            "t_A_N": np.array([np.where(r.valid[i[j]], r.forward.t_A_N[i[j]], np.nan) for r, i in res]),
            "tau_N": np.array([r.inverse.tau_N[i[j]] for r, i in res]),
            "converged": np.array([bool(r.valid[i[j]]) for r, i in res]),
            "reason": np.array([str(r.reason[i[j]]) for r, i in res], dtype=object),
        }
        d["plateau_ctll_N"] = plateau_ctll(levels, d["error_m"])
        d["plateau_by_fraction"] = {f: plateau_ctll(levels, d["error_m"], f) for f in PLATEAU_FRACTIONS}
        d["levelled_off"], d["plateau_note"] = levelling(levels, d["error_m"])
        out[name] = d
    return out

