"""Static equilibrium of the 4-cable + telescopic-rod robot (Section 3.2, Eq. 11).

The rod runs from the joint O (origin) to P; its length |OP| is commanded exactly and its direction
u is free. The four cables from the anchors A_i meet the rod at B = (|OP| - |PB|) u. The joint at O
reacts any force and any moment along u, so only the two moment components normal to u,
along e_alpha and e_beta (:func:`aircdpr.kernels.rod.rod_frame`), constrain the cable forces:

    [ (|OP| - |PB|) u x (-sum t_Bi) + M_w + M_mg ] . e_k = 0,   k = alpha, beta      (11)

* :func:`tension_distribution` -- the inverse step: straight cables, tensions tau_i >= CTLL
  (optional upper limit), minimum 2-norm. As in the paper, the rod's own loads are left out
  (``compensated=False``); ``compensated=True`` includes M_w + M_mg (a load-aware controller).
  Commanded unstretched lengths L0_i = |A_i B| / (1 + tau_i/EA).
* :func:`forward_statics` -- the forward step: rod length and L0_i fixed, find the true rod
  direction and the four end forces t_Bi from the 12 cable-closure equations (closed-form cable
  model with mass and aerodynamics) and the two moment equations, batched Newton.

The kernels take a :class:`RobotModel` (anchors, |PB|, limits, the cable and rod models), built
once per analysis by :func:`robot_model`, never the parameter tree.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from .cable import (CableEnv, cable_end, cable_end_jacobian, cable_env, distributed_load, exact_cable_ends,
                    initial_end_force, max_tension, strength_failures)
from ..ground.newton import ConvergedResult, NewtonResult, damped_newton
from ..ground import door
from ..ground.params import Params
from ..ground.results import PerPoint
from .rod import RodModel, rod_frame, rod_loads, rod_model
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    from numpy.typing import ArrayLike

__all__ = ["RobotModel", "robot_model", "external_load", "Compliance", "compliance", "moment_matrix", "required_moment", "TensionDistribution", "ForwardResult", "tension_distribution",
           "forward_statics", "direction", "cable_geometry"]


@dataclass(frozen=True)
class RobotModel:
    """What the statics kernels need, extracted once from :class:`Params` by :func:`robot_model`.

    ``anchors_m`` (4, 3) the A_i; ``pb_m`` |PB|; ``rod_length_min_m``/``rod_length_max_m`` |OP|min/max;
    ``ctll_upper_N`` the optional tension upper limit of the inverse step (None: none);
    ``tension_limit_N`` T_max of the capacity margin (None without an ``[analysis]`` section); ``cable`` the cable model
    (EA, loads, breaking strength); ``rod`` the Appendix A rod model; ``cable_model`` the cable
    model of the forward step: 'closed' (the paper's Eq. 10 with Eq. 7) or 'exact' (the load on
    the local tangent, :func:`aircdpr.kernels.cable.exact_cable_ends`), ``analysis.cable_model``.
    """

    anchors_m: np.ndarray
    pb_m: float
    rod_length_min_m: float
    rod_length_max_m: float
    ctll_upper_N: float | None
    cable: CableEnv
    rod: RodModel
    cable_model: Literal["closed", "exact"] = "closed"
    tension_limit_N: float | None = None  # T_max = breaking strength / analysis.safety_factor

    @property
    def breaking_strength_N(self) -> float:
        return self.cable.breaking_strength_N


def robot_model(params: Params) -> RobotModel:
    """Build the :class:`RobotModel` of ``params`` (needs the ``robot`` and ``rod_fit`` sections);
    every check on the parameters happens here, once. The cable model is ``analysis.cable_model``
    ('closed' without an ``[analysis]`` section)."""
    door.expect(params, Params, "params", usage="robot_model(params)")
    params.require("robot", "rod_fit")
    r = params.robot
    anchors = r.anchors()
    anchors.setflags(write=False)
    model = params.analysis.cable_model if params.analysis is not None else "closed"
    t_max = params.tension_limit_N if params.analysis is not None else None
    return RobotModel(anchors, r.pb_m, r.rod_length_min_m, r.rod_length_max_m, r.ctll_upper_N,
                      cable_env(params), rod_model(params), model, t_max)


def direction(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """u = (cos a, sin a cos b, sin a sin b) for angles in radians."""
    sa = np.sin(alpha)
    return np.stack([np.cos(alpha), sa * np.cos(beta), sa * np.sin(beta)], axis=-1)


def _angles(u: np.ndarray):
    return np.arccos(np.clip(u[..., 0], -1, 1)), np.arctan2(u[..., 2], u[..., 1])


def _check_model(robot: object, usage: str | None = None) -> None:
    door.expect(robot, RobotModel, "robot", usage=usage)  # e.g. the Params of the former signature


def external_load(load_N: ArrayLike | None, n: int) -> np.ndarray | None:
    """The external force F_P [N] at n points as an (n, 3) array (a (3,) load is the same at every
    point), or None when absent or zero everywhere (no term is added then: results unchanged)."""
    if load_N is None:
        return None
    F = np.asarray(load_N, float)
    if F.shape == (3,):
        F = np.broadcast_to(F, (n, 3))
    if F.shape != (n, 3):
        raise ValueError(f"load_N: expected shape (3,) or ({n}, 3), got {F.shape}")
    if not np.isfinite(F).all():
        raise ValueError("load_N: the external load must be finite")
    return None if not F.any() else np.ascontiguousarray(F)


def cable_geometry(P: np.ndarray, robot: RobotModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rod length |OP| (N,), u (N,3), B (N,3) and straight-cable unit vectors e_i (N,4,3) and
    lengths |A_i B| (N,4) for end-effector points P (N,3) [m]."""
    P = np.asarray(P, float)
    L = np.linalg.norm(P, axis=-1)
    u = P / L[..., None]
    B = (L - robot.pb_m)[..., None] * u
    d = B[..., None, :] - robot.anchors_m
    chord = np.linalg.norm(d, axis=-1)
    return L, u, B, d / chord[..., None], chord


@dataclass(frozen=True, repr=False)
class TensionDistribution(PerPoint):
    """Inverse step at N points: tau_N (N,4) straight-cable tensions, L0_m (N,4) commanded
    unstretched lengths, feasible (N,), reasons (N,) ('' if feasible), ctll_N (a number, or (N,) one per
    point), compensated;
    ``success`` every point feasible, ``reason`` why not (the result protocol)."""

    P_m: np.ndarray
    tau_N: np.ndarray
    L0_m: np.ndarray
    feasible: np.ndarray
    reasons: np.ndarray
    ctll_N: float
    compensated: bool

    POINT_FLAGS = ("feasible", "reasons", "points")

    def headline(self) -> dict:
        return {"points": int(self.feasible.size), "feasible": int(np.sum(self.feasible)), "ctll_N": self.ctll_N,
                "compensated": bool(self.compensated), "tau_max_N": float(np.nanmax(self.tau_N))}


def _normal_components(M: np.ndarray, ea: np.ndarray, eb: np.ndarray) -> np.ndarray:
    """(M . e_alpha, M . e_beta) (..., 2): the moment components the cables must balance."""
    return np.stack([(M * ea).sum(-1), (M * eb).sum(-1)], -1)


def moment_matrix(B: np.ndarray, e: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """W (N,2,4): normal moment about O per unit tension of each straight cable (unit vectors e
    (N,4,3) from the anchors to B (N,3), rod direction u (N,3)), and the frame e_alpha, e_beta."""
    _, _, _, ea, eb = rod_frame(u)
    m = np.cross(B[:, None, :], -e)  # moment of a unit pull -e_i applied at B
    W = np.stack([(m * ea[:, None, :]).sum(-1), (m * eb[:, None, :]).sum(-1)], axis=1)
    return W, ea, eb


def _min_norm_bounded(W: np.ndarray, b: np.ndarray, lo: float | np.ndarray, hi: float | None, tol: float = 1e-9):
    """min ||tau||_2 s.t. W tau = b, lo <= tau <= hi, for N problems with W (N,2,4), b (N,2), lo a number or (N,).

    Written by hand because no library solves many tiny QPs at once: the optimum is the
    minimum-norm solution on one face of the box, so we enumerate the faces with >= 2 free
    tensions (11 without an upper limit, 33 with one), solve each in closed form for all points,
    and keep the feasible one of least norm (convexity makes it the global optimum).
    """
    n = W.shape[0]
    best = np.full((n, 4), np.nan)
    best_norm = np.full(n, np.inf)
    states = (0, 1) if hi is None else (0, 1, 2)  # 0 free, 1 at lo, 2 at hi
    lo = np.broadcast_to(np.asarray(lo, float), (n,))
    scale = np.maximum(np.abs(b).max(-1), np.abs(W).max((-1, -2)) * np.maximum(lo, 1.0))
    for combo in itertools.product(states, repeat=4):
        free = np.array([c == 0 for c in combo])
        if free.sum() < 2:
            continue
        at = np.array(combo)
        fixed_val = np.where(at == 1, lo[:, None], np.where(at == 2, hi if hi is not None else 0.0, 0.0))  # (N, 4)
        WF = W[:, :, free]
        r = b - (W @ fixed_val[..., None])[..., 0]
        G = WF @ np.swapaxes(WF, 1, 2)  # (N,2,2)
        det = G[:, 0, 0] * G[:, 1, 1] - G[:, 0, 1] * G[:, 1, 0]
        ok = np.abs(det) > 1e-14 * (G[:, 0, 0] * G[:, 1, 1] + 1e-300)
        inv = np.stack([np.stack([G[:, 1, 1], -G[:, 0, 1]], -1), np.stack([-G[:, 1, 0], G[:, 0, 0]], -1)], 1)
        y = (inv @ r[..., None])[..., 0] / np.where(ok, det, 1.0)[:, None]
        tau_f = (np.swapaxes(WF, 1, 2) @ y[..., None])[..., 0]
        tau = fixed_val.copy()
        tau[:, free] = tau_f
        slack_tol = tol * np.maximum(1.0, np.abs(tau).max(-1))
        feas = ok & np.all(tau >= (lo - slack_tol)[:, None], -1)
        if hi is not None:
            feas &= np.all(tau <= hi + slack_tol[:, None], -1)
        feas &= np.abs((W @ tau[..., None])[..., 0] - b).max(-1) <= 1e-9 * scale
        nrm = (tau * tau).sum(-1)
        better = feas & (nrm < best_norm)
        best[better] = np.clip(tau[better], lo[better, None], hi if hi is not None else np.inf)
        best_norm[better] = nrm[better]
    return best, np.isfinite(best_norm)


def required_moment(P: np.ndarray, robot: RobotModel, load: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """W (N,2,4) of the straight cables at the target points P (N,3) and b (N,2) the normal moment
    they must supply to hold the rod's own loads M_w + M_mg and the external force ``load`` (N,3)
    at P: W tau = b is the compensated inverse step's equation (Eq. 11)."""
    L, u, B, e, _ = cable_geometry(P, robot)
    W, ea, eb = moment_matrix(B, e, u)
    M = rod_loads(P, robot.rod).moment
    if load is not None:
        M = M + np.cross(P, load)
    return W, -_normal_components(M, ea, eb)


def tension_distribution(P: np.ndarray, ctll_N: float | np.ndarray, robot: RobotModel, compensated: bool = False,
                         upper: float | None = None, load_N: np.ndarray | None = None) -> TensionDistribution:
    """Inverse step: cable tensions and commanded lengths that hold the rod end at P.

    Parameters
    ----------
    P : (N, 3) target end-effector points [m] (body frame, z down).
    ctll_N : cable tension lower limit [N], >= 0: one for all points, or (N,) one per point.
    compensated : include the rod's own loads M_w + M_mg (the paper does not).
    upper : optional tension upper limit [N] (default ``robot.ctll_upper_N``).
    load_N : (3,) or (N, 3) external force F_P at P [N]; balanced only when ``compensated`` (a
        load-aware controller knows what it holds; the paper's inverse step knows no load).
    """
    _check_model(robot, "tension_distribution(P, ctll_N, robot)")
    P = door.points(P, "P")
    P = np.atleast_2d(np.asarray(P, float))
    if isinstance(ctll_N, np.ndarray) and ctll_N.ndim == 1:  # one per point
        ctll = door.array(ctll_N, "ctll_N", "N", "CTLLs (N,)")
        if ctll.shape != (P.shape[0],) or not np.all(np.isfinite(ctll)) or np.any(ctll < 0):
            raise ValueError(f"ctll_N: expected {P.shape[0]} finite CTLLs >= 0 (one per point), got shape {ctll.shape}")
    else:
        ctll = door.number(ctll_N, "ctll_N", "N", minimum=0.0)
    door.flag(compensated, "compensated")
    hi = robot.ctll_upper_N if upper is None else upper
    if hi is not None and hi < np.max(ctll):
        raise ValueError(f"upper: tension upper limit {hi} N is below the CTLL {np.max(ctll)} N")
    chord = cable_geometry(P, robot)[4]
    load = external_load(load_N, P.shape[0])  # checked even when not used
    W, b = required_moment(P, robot, load)
    if not compensated:
        b = np.zeros_like(b)
    tau, feasible = _min_norm_bounded(W, b, ctll, hi)
    lows = np.broadcast_to(ctll, feasible.shape)
    reason = np.array(["" if ok else f"infeasible: no tensions in [{lo:g}, {hi if hi else 'inf'}] N balance the moment "
                       "normal to the rod" for ok, lo in zip(feasible, lows)], dtype=object)
    L0 = chord / (1.0 + tau / robot.cable.EA)
    return TensionDistribution(P, tau, L0, feasible, reason, ctll if np.ndim(ctll) else float(ctll), compensated)


@dataclass(frozen=True, repr=False)
class ForwardResult(ConvergedResult):
    """Forward step at N points.

    P_m (N,3) true equilibrium end point; t_B_N (N,4,3) end forces; t_A_N (N,4) drive-end tension
    magnitudes; converged (N,); iterations (N,); residual_m (N,) max cable-closure error;
    residual_Nm (N,) max normal-moment error; reasons (N,) ('' if converged); retries (N,);
    max_tension_N (N,4) the largest tension along each cable [N] (at an end for the closed form,
    from the integration for the exact model); compliance the :class:`Compliance` at the roots
    (from the Newton's last Jacobian, see :func:`compliance`).
    """

    P_m: np.ndarray
    t_B_N: np.ndarray
    t_A_N: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    residual_m: np.ndarray
    residual_Nm: np.ndarray
    reasons: np.ndarray
    retries: np.ndarray
    max_tension_N: np.ndarray | None = None
    compliance: "Compliance | None" = None



def _residual(x, L, L0, robot: RobotModel, jac: bool, load=None):
    """Residual (N,14) [closure (m) x12, normal moment / lever (N) x2] and its Jacobian, for the
    unknowns x = (alpha, beta, t_B1..4) at rod lengths L (N,) and cable lengths L0 (N,4), on the
    cable model ``robot.cable_model`` (the exact kernel gives NaN for a cable it cannot resolve,
    which the line search refuses); ``load`` (N,3) the external force F_P at P [N] or None."""
    n = x.shape[0]
    alpha, beta = x[:, 0], x[:, 1]
    tB = x[:, 2:].reshape(n, 4, 3)
    u = direction(alpha, beta)
    lever = (L - robot.pb_m)
    Bp = lever[:, None] * u
    if jac:
        end, Jc = cable_end_jacobian(tB, L0, robot.cable, model=robot.cable_model)
    else:
        end = cable_end(tB, L0, robot.cable, model=robot.cable_model)
    closure = robot.anchors_m + end - Bp[:, None, :]
    tsum = tB.sum(1)

    def moments(a, b):
        uu = direction(a, b)
        _, _, _, ea, eb = rod_frame(uu)
        M = np.cross(lever[:, None] * uu, -tsum) + rod_loads(L[:, None] * uu, robot.rod).moment
        if load is not None:  # F_P of Eq. (11), applied at P = |OP| u
            M = M + np.cross(L[:, None] * uu, load)
        return _normal_components(M, ea, eb) / lever[:, None]

    mom = moments(alpha, beta)
    F = np.concatenate([closure.reshape(n, 12), mom], axis=1)
    if not jac:
        return F, None
    J = np.zeros((n, 14, 14))
    for i in range(4):
        J[:, 3 * i:3 * i + 3, 2 + 3 * i:5 + 3 * i] = Jc[:, i]
    sa, ca, sb, cb = np.sin(alpha), np.cos(alpha), np.sin(beta), np.cos(beta)
    du_da = np.stack([-sa, ca * cb, ca * sb], -1)
    du_db = np.stack([np.zeros_like(sa), -sa * sb, sa * cb], -1)
    J[:, :12, 0] = np.tile(-lever[:, None] * du_da, 4)
    J[:, :12, 1] = np.tile(-lever[:, None] * du_db, 4)
    _, _, _, ea, eb = rod_frame(u)
    for k, ek in enumerate((ea, eb)):
        J[:, 12 + k, 2:] = np.tile(-np.cross(ek, u), 4)
    h = 1e-30  # complex step in the two angles, through frame, lever arm and Appendix A fits
    J[:, 12:, 0] = moments(alpha + 1j * h, beta + 0j).imag / h
    J[:, 12:, 1] = moments(alpha + 0j, beta + 1j * h).imag / h
    return F, J


@dataclass(frozen=True)
class _Tolerances:
    """Newton settings of one forward solve: ``w`` weights the moment rows in the merit function
    (m per N); ``t_floor`` [N] the end tension below which a root is spurious."""

    w: float
    tol_m: float
    tol_Nm: float
    max_iter: int
    t_floor: float


def _newton(x, L, L0, robot: RobotModel, tol: _Tolerances, load=None) -> NewtonResult:
    """Damped batched Newton on the 14 equations of :func:`_residual`."""
    lever = L - robot.pb_m
    w = tol.w

    def evaluate(xr, idx, jac):
        return _residual(xr, L[idx], L0[idx], robot, jac, None if load is None else load[idx])

    def merit(F, idx):
        return np.sqrt((F[:, :12] ** 2).sum(-1) + ((w * F[:, 12:]) ** 2).sum(-1))

    def done(F, idx):
        return (np.abs(F[:, :12]).max(-1) <= tol.tol_m) & (np.abs(F[:, 12:]).max(-1) * lever[idx] <= tol.tol_Nm)

    def tensions_positive(xr, idx):
        return np.linalg.norm(xr[:, 2:].reshape(-1, 4, 3), axis=-1).min(-1) > 0

    r = damped_newton(x, evaluate, merit, done, max_iter=tol.max_iter, admissible=tensions_positive,
                      max_halvings=25)
    # a root where an end tension vanishes is spurious: Eq. (7) has no tangent there
    tmin = np.linalg.norm(r.x[:, 2:].reshape(-1, 4, 3), axis=-1).min(-1)
    spurious = r.converged & (tmin < tol.t_floor)
    reason = r.reasons.copy()
    reason[spurious] = "rejected spurious root: an end tension |t_B| vanishes (Eq. 7 undefined)"
    return NewtonResult(r.x, r.residual, r.converged & ~spurious, r.iterations, reason, r.jacobian)


def _residual_norms(F: np.ndarray, lever: np.ndarray):
    """Largest closure error (m) and largest normal-moment error (N m) per point."""
    return np.abs(F[:, :12]).max(-1), np.abs(F[:, 12:]).max(-1) * lever


def forward_statics(rod_length: np.ndarray, L0: np.ndarray, robot: RobotModel,
                    start_P: np.ndarray | None = None, start_tB: np.ndarray | None = None,
                    tol_m: float = 1e-10, tol_Nm: float = 1e-8, max_iter: int = 40,
                    retry: bool = True, cable_model: Literal["closed", "exact"] | None = None,
                    load_N: np.ndarray | None = None) -> ForwardResult:
    """Forward step: true equilibrium of the rod for commanded rod lengths and cable lengths.

    Parameters
    ----------
    rod_length : (N,) commanded |OP| [m].
    L0 : (N, 4) commanded unstretched cable lengths [m].
    start_P : (N, 3) a point along the expected rod direction (default: straight down).
    start_tB : (N, 4, 3) starting end forces (default: the taut-string estimate per cable).
    retry : on failure or a spurious root, retry from a larger starting tension, then by
        continuation in L0 from taut cables.
    cable_model : 'closed' (Eq. 10 with Eq. 7, the paper's) or 'exact' (no small-bending
        approximation); default ``robot.cable_model``. The exact solve starts from the converged
        closed-form equilibrium (within the Eq. 7 error of the exact one) and, where that fails,
        runs the same retries on the exact model; t_A and the largest tension then come from the
        exact integration.
    load_N : (3,) or (N, 3) external force F_P at P [N], body frame (Eq. 11; the captured UAV's
        load): its moment L u x F_P joins the two normal-moment equations. None: no load.
    """
    rod_length = door.array(rod_length, "rod_length", "m", "commanded rod lengths (N,)")
    L0 = door.array(L0, "L0", "m", "commanded cable lengths (N, 4)")
    _check_model(robot, "forward_statics(rod_length, L0, robot)")
    door.flag(retry, "retry")
    model = robot.cable_model if cable_model is None else cable_model
    if model not in ("closed", "exact"):
        raise ValueError(f"cable_model: unknown cable model '{model}' (closed|exact)")
    L = np.atleast_1d(np.asarray(rod_length, float))
    L0 = np.atleast_2d(np.asarray(L0, float))
    n = L.size
    if L0.shape != (n, 4):
        raise ValueError(f"L0: expected shape ({n}, 4), got {L0.shape}")
    if np.any(~np.isfinite(L0)) or np.any(L0 <= 0):
        raise ValueError("L0: commanded cable lengths must be finite and > 0")
    pb = robot.pb_m
    if np.any(~np.isfinite(L)) or np.any(L <= pb):
        raise ValueError("rod_length: must be finite and longer than |PB|")
    load = external_load(load_N, n)
    env = robot.cable
    lever = L - pb
    u0 = np.tile([0.0, 0.0, 1.0], (n, 1)) if start_P is None else \
        np.asarray(start_P, float) / np.linalg.norm(start_P, axis=-1, keepdims=True)
    a0, b0 = _angles(u0)
    B0 = lever[:, None] * u0
    if start_tB is None:
        start_tB = initial_end_force(B0[:, None, :] - robot.anchors_m, L0, env)
    tol = _Tolerances((np.mean(L0) if L0.size else 0.0) / env.EA, tol_m, tol_Nm, max_iter, 1e-9 * env.EA)
    x0 = np.concatenate([a0[:, None], b0[:, None], np.asarray(start_tB, float).reshape(n, 12)], 1)
    closed = replace(robot, cable_model="closed")
    x, conv, it, rm, rN, reason, retries, J = _solve(x0, L, L0, B0, closed, tol, retry, load)
    if model == "exact":
        exact = replace(robot, cable_model="exact")
        x0e = np.where(conv[:, None], x, x0)  # the closed-form root, else the caller's start
        xe, conv, ite, rm, rN, reason, retries_e, J = _solve(x0e, L, L0, B0, exact, tol, retry, load)
        x, it, retries = xe, it + ite, np.maximum(retries, retries_e)
    alpha, beta = x[:, 0], x[:, 1]
    P = L[:, None] * direction(alpha, beta)
    tB = x[:, 2:].reshape(n, 4, 3)
    if model == "exact":
        ends = exact_cable_ends(np.where(conv[:, None, None], tB, 1.0), L0, env, derivatives=False)
        tA_vec, t_max = ends.t_A_N, ends.max_tension_N
        lost = conv & ~ends.resolved.all(-1)  # cannot happen at a root the line search accepted: say so if it does
        reason = np.where(lost, "exact cable kernel could not resolve a cable at the root", reason)
        conv = conv & ~lost
    else:
        tA_vec = tB + distributed_load(tB, env) * L0[..., None]
        t_max = max_tension(tB, tA_vec)
    t_A = np.linalg.norm(tA_vec, axis=-1)
    reason = np.where(conv, "", reason)
    # a cable above its breaking strength is no equilibrium: fail the point with the cable's reason
    broken, why = strength_failures(t_max, env)
    for i, j in zip(*np.nonzero(broken & conv[:, None])):
        reason[i] = f"cable {j + 1}: {why[i, j]}"
    conv = conv & ~broken.any(-1)
    stiff = _compliance(J, alpha, beta, L, robot, conv, reason.astype(object))
    return ForwardResult(P, tB, t_A, conv, it, rm, rN, reason.astype(object), retries, t_max, stiff)


def _solve(x0, L, L0, B0, robot: RobotModel, tol: _Tolerances, retry: bool, load=None):
    """Newton from ``x0`` on ``robot.cable_model``, then (``retry``) a larger starting tension,
    then continuation in L0 from taut cables, for the points still failing. Returns the unknowns,
    converged, iterations, residual norms (m, N m), reason and the retry level per point."""
    env, anchors = robot.cable, robot.anchors_m
    lever = L - robot.pb_m
    a0, b0 = _angles(B0 / np.linalg.norm(B0, axis=-1, keepdims=True))
    n = L.size
    sub = (lambda idx: None) if load is None else (lambda idx: load[idx])
    r = _newton(x0.copy(), L, L0, robot, tol, load)
    x, conv, it, reason = r.x.copy(), r.converged.copy(), r.iterations.copy(), r.reasons.copy()
    J = r.jacobian.copy()
    rm, rN = _residual_norms(r.residual, lever)
    retries = np.zeros(n, int)
    if retry and not conv.all():
        # 1) a larger starting tension: the taut-string start for cables 0.5 % shorter
        bad = np.nonzero(~conv)[0]
        tB1 = initial_end_force(B0[bad, None, :] - anchors, L0[bad] * 0.995, env)
        x1 = np.concatenate([a0[bad, None], b0[bad, None], tB1.reshape(-1, 12)], 1)
        r = _newton(x1, L[bad], L0[bad], robot, tol, sub(bad))
        _merge(bad, r, lever[bad], x, conv, it, rm, rN, reason, J)
        retries[bad] = 1
    if retry and not conv.all():
        # 2) continuation in L0: from cables shortened until taut to the commanded lengths
        bad = np.nonzero(~conv)[0]
        chord = np.linalg.norm(B0[bad, None, :] - anchors, axis=-1)
        L_taut = np.minimum(L0[bad], chord / 1.01)
        xb = np.concatenate([a0[bad, None], b0[bad, None],
                             initial_end_force(B0[bad, None, :] - anchors, L_taut, env).reshape(-1, 12)], 1)
        ok = np.ones(bad.size, bool)
        steps = 8
        total_it = np.zeros(bad.size, int)
        for k in range(1, steps + 1):
            Lk = L_taut + (L0[bad] - L_taut) * (k / steps)
            r = _newton(xb.copy(), L[bad], Lk, robot, tol, sub(bad))
            ok &= r.converged
            total_it += r.iterations
            xb = np.where(r.converged[:, None], r.x, xb)
        done = ok & r.converged
        final = NewtonResult(r.x, r.residual, done, total_it, np.where(done, "", np.where(
            r.reasons == "", "continuation in L0 failed", r.reasons)), r.jacobian)
        _merge(bad, final, lever[bad], x, conv, it, rm, rN, reason, J, keep_reason_if_failed=True)
        retries[bad] = 2
    return x, conv, it, rm, rN, reason, retries, J


def _merge(idx, r: NewtonResult, lever, x, conv, it, rm, rN, reason, J, keep_reason_if_failed=False):
    """Write the retry ``r`` at points ``idx`` (lever arms ``lever``) into the running arrays."""
    rms, rNs = _residual_norms(r.residual, lever)
    it[idx] += r.iterations
    take = r.converged
    sel = idx[take]
    x[sel], conv[sel], rm[sel], rN[sel], reason[sel], J[sel] = r.x[take], True, rms[take], rNs[take], "", \
        r.jacobian[take]
    if keep_reason_if_failed:
        nf = idx[~take]
        reason[nf] = r.reasons[~take]
        rm[nf], rN[nf] = rms[~take], rNs[~take]
        x[nf], J[nf] = r.x[~take], r.jacobian[~take]


@dataclass(frozen=True, repr=False)
class Compliance(PerPoint):
    """How the equilibrium end point moves under a change of the external load F_P, at N points.

    ``compliance_m_per_N`` (N,3,3) dP/dF_P in the body frame (rank 2: the commanded rod length makes
    the axial direction rigid, so its row and column along u vanish); ``frame`` (N,2,3) the unit
    vectors e_alpha, e_beta spanning the plane normal to the rod; ``stiffness_N_per_m`` (N,2,2) the
    inverse of the compliance in that plane (not symmetric in airflow: the aerodynamic loads are not
    conservative); ``stiffness_min_N_per_m`` (N,) 1 / the largest displacement per unit force in the
    plane, and ``weakest_direction`` (N,3) the force direction giving it; ``point_success``/``reasons``
    per point (False where the forward step failed or its Jacobian is singular).
    """

    compliance_m_per_N: np.ndarray
    frame: np.ndarray
    stiffness_N_per_m: np.ndarray
    stiffness_min_N_per_m: np.ndarray
    weakest_direction: np.ndarray
    point_success: np.ndarray
    reasons: np.ndarray

    POINT_FLAGS = ("point_success", "reasons", "points")


def compliance(result: ForwardResult, rod_length: np.ndarray, L0: np.ndarray, robot: RobotModel,
               load_N: np.ndarray | None = None, cable_model: Literal["closed", "exact"] | None = None) -> Compliance:
    """Compliance dP/dF_P at the equilibria of ``result`` (a :func:`forward_statics` solution for these
    rod lengths, cable lengths, load and cable model), by implicit differentiation of its 14 equations
    with the Jacobian evaluated afresh at the root. :func:`forward_statics` gives the same in its
    result's ``compliance`` from the Newton's own last Jacobian (no extra evaluation)."""
    _check_model(robot)
    model = robot.cable_model if cable_model is None else cable_model
    L = np.atleast_1d(np.asarray(rod_length, float))
    L0 = np.atleast_2d(np.asarray(L0, float))
    n = L.size
    ok = np.asarray(result.converged, bool)
    u = result.P_m / np.linalg.norm(result.P_m, axis=-1, keepdims=True)
    alpha, beta = _angles(u)
    tB = np.where(ok[:, None, None], result.t_B_N, 1.0)  # failed points: any admissible value, masked below
    x = np.concatenate([alpha[:, None], beta[:, None], tB.reshape(n, 12)], 1)
    _, J = _residual(x, L, L0, replace(robot, cable_model=model), True, external_load(load_N, n))
    return _compliance(J, alpha, beta, L, robot, ok, np.asarray(result.reasons, object))


def _compliance(J, alpha, beta, L, robot: RobotModel, ok, reason) -> Compliance:
    """The implicit differentiation of :func:`compliance` from the forward Jacobian J (N,14,14) at the
    roots (angles alpha, beta): with F(x; F_P) = 0, dx/dF_P = -J^-1 dF/dF_P, F_P entering only the two
    moment rows, through (L u x F_P) . e_k / lever; then dP/dF_P = |OP| [du/dalpha, du/dbeta] dx_(alpha,beta)/dF_P."""
    n = L.size
    u = direction(alpha, beta)
    lever = L - robot.pb_m
    _, _, _, ea, eb = rod_frame(u)
    dF = np.zeros((n, 14, 3))
    dF[:, 12] = L[:, None] * np.cross(ea, u) / lever[:, None]
    dF[:, 13] = L[:, None] * np.cross(eb, u) / lever[:, None]
    converged = np.asarray(ok, bool)
    ok = converged & np.isfinite(J).all((-1, -2))
    Js = np.where(ok[:, None, None], J, np.eye(14))
    with np.errstate(all="ignore"):
        try:
            dx = -np.linalg.solve(Js, dF)
        except np.linalg.LinAlgError:  # an exactly singular one somewhere: least squares, checked below
            dx = -np.stack([np.linalg.lstsq(j, f, rcond=None)[0] for j, f in zip(Js, dF)])
        # a (nearly) singular Jacobian shows in the solve's residual: no compliance there
        solved = np.abs(Js @ dx + dF).max((-1, -2)) <= 1e-8 * (np.abs(Js).max((-1, -2)) * np.abs(dx).max((-1, -2))
                                                                + np.abs(dF).max((-1, -2)))
    sa, ca, sb, cb = np.sin(alpha), np.cos(alpha), np.sin(beta), np.cos(beta)
    du = np.stack([np.stack([-sa, ca * cb, ca * sb], -1), np.stack([np.zeros_like(sa), -sa * sb, sa * cb], -1)], -1)
    C = L[:, None, None] * (du @ dx[:, :2, :])  # (n, 3, 3)
    E = np.stack([ea, eb], 1)  # (n, 2, 3)
    Cn = E @ C @ np.swapaxes(E, 1, 2)
    good = ok & solved & np.isfinite(Cn).all((-1, -2))
    Cn_safe = np.where(good[:, None, None], Cn, np.eye(2))
    K = np.linalg.inv(Cn_safe)
    _, S, Vt = np.linalg.svd(Cn_safe)
    kmin = 1.0 / S[:, 0]
    weakest = (Vt[:, 0, None, :] @ E)[:, 0]  # the force direction of the largest displacement
    why = np.where(converged, np.where(good, "", "singular or non-finite forward Jacobian at the root: no "
                                                 "compliance"), reason)
    nan = np.nan
    return Compliance(np.where(good[:, None, None], C, nan), E, np.where(good[:, None, None], K, nan),
                      np.where(good, kmin, nan), np.where(good[:, None], weakest, nan), good, why.astype(object))
