"""The spatial cable with elasticity, mass and aerodynamic drag (Section 3.1, Eqs. 1-10).

Conventions
-----------
A cable runs from its anchor A (Lagrangian coordinate l = 0) to its end B (l = L0, the unstretched
length). ``t_B`` [N] is the force applied to the cable at B; the tension vector at l is
``T(l) = t_B + q (L0 - l)`` (Eq. 5 with Eq. 8), where ``q`` [N/m] is the distributed load per unit
*unstretched* length: the aerodynamic load ``k_w`` (Eq. 4) plus the weight ``rho_c A g``.
Every array function is batched: ``t_B`` of shape (..., 3), ``L0`` of shape (...); no Python loop
runs over cables.

Two models share one interface:

* ``closed`` -- the paper's closed form (Eq. 10): the aerodynamic load is evaluated once, on the
  tangent ``e_t = t_B/|t_B|`` (Eq. 7), so ``q`` is constant along the cable. With no airflow this is
  exact (the elastic catenary). We evaluate Eq. 10 in a rearranged, cancellation-free form
  (see :func:`_tangent_integral`): the printed form is 0/0 when ``b3 -> 0`` and loses digits when
  ``b3 L0^2 << b1``.
* ``exact`` -- Eqs. (5)-(6) integrated with the aerodynamic load on the local tangent
  ``T(l)/|T(l)|`` (no Eq. 7): profiles with :func:`scipy.integrate.solve_ivp`, ends (and their
  Jacobians, for Newton) with :func:`exact_cable_ends`, a fixed-step 8th-order Runge-Kutta over
  l/L0 that integrates every cable in one batch (end point within 1e-10 L0, tests/test_cable_exact.py).

Derivatives for Newton use the complex step: every kernel here is written to be complex-analytic
(no ``abs``, no ``conj``; branches decided on real parts), so ``f(x + i h)`` gives the exact
directional derivative ``Im f / h`` to round-off -- forward-mode automatic differentiation without
a dependency, and cheap because one batched call carries all cables.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..ground.csmath import arcsinh, dot, rsign, rsqrt, sqrt
from ..ground.newton import ConvergedResult, damped_newton
from ..ground import door
from ..ground.params import Params
from ..ground.results import PerPoint

__all__ = [
    "EXACT_STEPS",
    "exact_tableau",
    "CableEnv",
    "CableProfile",
    "CableSolution",
    "cable_env",
    "aero_load",
    "distributed_load",
    "cable_end",
    "cable_end_jacobian",
    "cable_profile",
    "solve_cable",
    "initial_end_force",
    "straight_elastic_end",
    "strength_failures",
    "max_tension",
    "eq7_indicator",
    "EQ7_LIMIT",
    "EXACT_ACCURACY",
    "SCALE_MAX",
    "ExactCableEnds",
    "exact_cable_ends",
]

_CS_STEP = 1e-30  # complex-step size [N]: no subtractive error, so it can be tiny
# Largest force [N] or length [m] the kernels accept: squares (|t_B|^2, b3 L0^2) must stay far from
# the float overflow at 1.8e308. Physical inputs are ~20 orders below (see breaking_strength_N).
SCALE_MAX = 1e100


@dataclass(frozen=True)
class CableEnv:
    """The constants one cable model needs, extracted once from :class:`Params`.

    ``wind`` [m/s] is the airflow velocity V_w, ``weight`` [N/m] is rho_c A g (per unstretched
    length), ``EA`` [N], and the two drag prefactors of Eq. (4): ``kn = rho_a D c_n / 2`` and
    ``kt = rho_a pi D c_t / 2`` [kg/m^2]. ``breaking_strength_N``: a solution with a larger
    tension anywhere along the cable is reported as a failure (inf: no limit).
    """

    EA: float
    weight: np.ndarray
    wind: np.ndarray
    kn: float
    kt: float
    breaking_strength_N: float = np.inf

    def with_wind(self, wind: np.ndarray) -> "CableEnv":
        return dataclasses.replace(self, wind=np.asarray(wind, float))

    def check_finite(self) -> None:
        """Refuse a non-finite airflow or weight (NaN would make the exact integrator loop)."""
        if not (np.all(np.isfinite(self.wind)) and np.all(np.isfinite(self.weight))):
            raise ValueError(f"air.velocity_mps / gravity_mps2: airflow {self.wind} and weight {self.weight} "
                             "must be finite")


def cable_env(params: Params, wind: np.ndarray | None = None) -> CableEnv:
    """Build a :class:`CableEnv` from ``params`` (``wind`` overrides ``params.air.velocity_mps``)."""
    door.expect(params, Params, "params", usage="cable_env(params)")
    if wind is not None:
        wind = door.vector(wind, "wind", unit="m/s")
    c, a = params.cable, params.air
    weight = c.mass_per_length_kg_m * np.asarray(params.gravity_mps2, float)
    w = np.asarray(a.velocity_mps if wind is None else wind, float)
    kn = 0.5 * a.density_kg_m3 * c.diameter_m * a.drag_coefficient
    kt = 0.5 * a.density_kg_m3 * np.pi * c.diameter_m * a.friction_coefficient
    return CableEnv(c.EA, weight, w, kn, kt, c.breaking_strength_N)


def max_tension(t_B: np.ndarray, t_A: np.ndarray) -> np.ndarray:
    """Largest tension magnitude along cables with end forces t_B and t_A (..., 3) [N].

    For constant q (the closed form) |T(u)|^2 = |t_B + q u|^2 is a convex quadratic in u, so the
    maximum is at an end. Computed without overflow for any finite input.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        return np.maximum(np.linalg.norm(t_B, axis=-1), np.linalg.norm(t_A, axis=-1))


def strength_failures(t_max: np.ndarray, env: CableEnv) -> tuple[np.ndarray, np.ndarray]:
    """Cables whose largest tension ``t_max`` [N] exceeds the breaking strength: (mask, reason).

    Tension and strain bounds are the same test here: the cable is linear elastic, so the strain at
    the breaking strength is breaking_strength_N / EA.
    """
    t_max = np.asarray(t_max, float)
    over = ~(t_max <= env.breaking_strength_N)  # NaN counts as over
    reason = np.full(t_max.size, "", dtype=object)
    S = env.breaking_strength_N
    flat = t_max.reshape(-1)
    for i in np.flatnonzero(over):  # only the failing cables need a message
        reason[i] = (f"tension {flat[i]:.4g} N exceeds the breaking strength {S:.4g} N "
                     f"(cable.breaking_strength_N): strain {flat[i] / env.EA:.3g} > {S / env.EA:.3g}")
    return over, reason.reshape(t_max.shape)


EQ7_LIMIT = 0.04  # eta above which the closed form is flagged: expected difference eta L0/8 > 0.5 % of L0


def eq7_indicator(t_B: np.ndarray, L0: np.ndarray, env: CableEnv) -> np.ndarray:
    """How far outside its range Eq. (7) is: eta = |k_w(t_A) - k_w(t_B)| L0 / |T|min [-].

    Eq. (7) evaluates the aerodynamic load k_w once, on the direction of t_B. Along the cable the
    tangent turns (weight and drag both turn it) towards t_A, where the true load is k_w(t_A); the
    closed form misses a load of up to dk = |k_w(t_A) - k_w(t_B)|, growing from 0 at B. Like a
    string of length L0 under a load dk and a tension of at least |T|min, the shape is then off by
    about dk L0^2 / (8 |T|min) = eta L0 / 8. (A turn within the plane normal to the flow leaves
    k_w unchanged and costs nothing: the weight alone makes no error.) Measured against the exact
    model on 1600 random cables per preset (seed 1; airflow 0-120 m/s in random directions, |t_B|
    30 N-10 kN, L0 1-30 m): the largest profile difference is 0.13 eta L0 (median), at most
    0.41 eta L0, and every cable off by more than 1 % of L0 has eta > 0.05 (tests/test_cable.py
    repeats this on another sample). A cable slack in an airflow gets eta = inf.
    """
    t_B = np.asarray(t_B, float)
    L0 = np.asarray(L0, float)
    with np.errstate(all="ignore"):
        kw = aero_load(t_B, env)
        q = kw + env.weight
        t_A = t_B + q * L0[..., None]
        dk = np.linalg.norm(aero_load(t_A, env) - kw, axis=-1)
        qq = dot(q, q)
        u = np.clip(-dot(t_B, q) / np.where(qq > 0, qq, 1.0), 0.0, L0)  # nearest approach to zero
        tmin = np.linalg.norm(t_B + q * u[..., None], axis=-1)
        eta = dk * L0 / tmin
    return np.where(tmin > 0, np.where(dk == 0, 0.0, eta), np.where(dk == 0, 0.0, np.inf))


def _check_scale(t_B: np.ndarray, L0: np.ndarray, env: CableEnv) -> None:
    """Refuse inputs whose squares overflow (they would give NaN, not a profile)."""
    env.check_finite()
    with np.errstate(over="ignore", invalid="ignore"):
        tb = np.abs(t_B).max() if t_B.size else 0.0
        qmax = (env.kn + env.kt) * float(env.wind @ env.wind) + float(np.abs(env.weight).max())
        ql = qmax * (np.max(L0) if L0.size else 0.0)
    if not tb <= SCALE_MAX:
        raise ValueError(f"t_B: end force {tb:.3g} N is beyond what the cable model evaluates ({SCALE_MAX:.0e} N)")
    if not (np.max(L0, initial=0.0) <= SCALE_MAX and ql <= SCALE_MAX):
        raise ValueError(f"L0: {np.max(L0):.3g} m is beyond what the cable model evaluates "
                         f"(L0 and the load |q| L0 must stay below {SCALE_MAX:.0e})")


def aero_load(tangent: np.ndarray, env: CableEnv) -> np.ndarray:
    """Aerodynamic load per unit length k_w [N/m] on a cable with the given tangent (Eq. 4).

    ``tangent`` (..., 3) need not be unit length (the paper passes t_B, Eq. 7). The tangential
    flow is V_wt = (V_w . e_t) e_t (the paper's "x" is a dot product) and V_wn = V_w - V_wt.
    """
    V = env.wind
    a1 = dot(tangent, V)
    a2 = dot(tangent, tangent)
    a3 = float(V @ V)
    if a3 == 0.0:
        return np.zeros_like(tangent)
    ratio = a1 / a2
    vt = ratio[..., None] * tangent
    vn = V - vt
    inside = a3 * a2 - a1 * a1
    ok = np.real(inside) > 1e-300
    vn_mag = np.where(ok, sqrt(np.where(ok, inside, 1.0)) / sqrt(a2), 0.0)
    vt_mag = a1 * rsign(a1) / sqrt(a2)
    return env.kn * vn_mag[..., None] * vn + env.kt * vt_mag[..., None] * vt


def distributed_load(t_B: np.ndarray, env: CableEnv) -> np.ndarray:
    """q = k_w(e_t = t_B/|t_B|) + rho_c A g [N/m] (Eqs. 7-8): constant along the cable."""
    return aero_load(t_B, env) + env.weight


def _asinhc(z: np.ndarray) -> np.ndarray:
    """asinh(z)/z, accurate for small z (series below 1e-3)."""
    small = np.abs(np.real(z)) < 1e-3
    if not small.any():
        return arcsinh(z) / z
    zs = np.where(small, 1.0, z)
    z2 = z * z
    return np.where(small, 1.0 - z2 / 6.0 + 3.0 * z2 * z2 / 40.0, arcsinh(zs) / zs)


def _tangent_integral(t_B: np.ndarray, q: np.ndarray, u0: np.ndarray, u1: np.ndarray):
    """Integral of T/|T| du over [u0, u1] for T(u) = t_B + q u (u = L0 - l), cancellation-free.

    Write q = |q| q_hat, t_B = t_par q_hat + t_perp with t_perp . q_hat = 0, s(u) = t_par + |q| u,
    so |T| = sqrt(h^2 + s^2), h = |t_perp|. Then the integral is t_perp I0 + q_hat J with

      J  = (|T1| - |T0|)/|q| = du (s1 + s0)/(|T1| + |T0|),
      I0 = (asinh(s1/h) - asinh(s0/h))/|q|
         = du R asinh(z)/z,  z = |q| du R,  R = (s1 + s0)/(s1|T0| + s0|T1|)   (s0 s1 >= 0),

    the last from asinh(a) - asinh(b) = asinh(a sqrt(1+b^2) - b sqrt(1+a^2)). Neither form divides
    by |q| where it is small, so b3 = |q|^2 -> 0 returns the straight cable and no digit is lost
    when b3 L0^2 << b1. This is Eq. (10)'s Psi* and (b5 - b4)/b3 terms, rearranged.
    Returns (integral (..., 3), |T(u0)|, |T(u1)|, slack) where ``slack`` marks a tension zero
    inside the interval (the integral diverges; Eq. 7 has no direction there).
    """
    qq = dot(q, q)
    has_q = np.real(qq) > 0.0
    qn = sqrt(np.where(has_q, qq, 1.0))
    q_hat = np.where(has_q[..., None], q / qn[..., None], 0.0)
    qn = np.where(has_q, qn, 0.0)
    t_par = dot(t_B, q_hat)
    t_perp = t_B - t_par[..., None] * q_hat
    hh = dot(t_perp, t_perp)
    du = u1 - u0
    s0 = t_par + qn * u0
    s1 = t_par + qn * u1
    T0 = sqrt(hh + s0 * s0)
    T1 = sqrt(hh + s1 * s1)
    J = du * (s1 + s0) / (T1 + T0)
    same = np.real(s0) * np.real(s1) >= 0.0
    den = s1 * T0 + s0 * T1
    both_zero = np.real(den) == 0.0
    R = np.where(both_zero, 1.0 / np.where(np.real(T0) > 0, T0, 1.0), (s1 + s0) /
                 np.where(both_zero, 1.0, den))
    I_same = du * R * _asinhc(qn * du * R)
    slack = (~same) & (np.real(hh) <= 0.0)
    if np.all(same):
        I0 = I_same
    else:  # the tension's q-component changes sign along the cable: no cancellation here
        h = sqrt(np.where(np.real(hh) > 0, hh, 1.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            I_opp = (arcsinh(s1 / h) - arcsinh(s0 / h)) / np.where(has_q, qn, 1.0)
        I0 = np.where(same, I_same, I_opp)
    integral = t_perp * I0[..., None] + q_hat * J[..., None]
    return integral, T0, T1, slack


def _closed_position(t_B, q, L0, l, EA):
    """Eq. (10): position at l relative to A, for constant load q (broadcast over (...))."""
    u0 = L0 - l
    elastic = (t_B * l[..., None] + q * (L0 * l - 0.5 * l * l)[..., None]) / EA
    integral, _, _, slack = _tangent_integral(t_B, q, u0, L0 + 0.0 * l)
    return elastic + integral, slack


def cable_end(t_B: np.ndarray, L0: np.ndarray, env: CableEnv,
              model: Literal["closed", "exact"] = "closed") -> np.ndarray:
    """End point B - A [m] of cables under end force t_B [N] (closed form, Eq. 10 at l = L0).

    ``t_B`` (..., 3), ``L0`` (...) [m]. Complex-step safe. ``model="exact"``: the batched exact
    kernel (:func:`exact_cable_ends`, real input); a cable it cannot resolve (the tension vanishes
    along it: slack) comes back as NaN, so a Newton line search refuses the step (the flag itself
    is ``exact_cable_ends(...).resolved``).
    """
    if model == "exact":
        r = exact_cable_ends(t_B, L0, env, derivatives=False)
        return np.where(r.resolved[..., None], r.end_m, np.nan)
    if model != "closed":
        raise ValueError(f"model: unknown cable model '{model}' (closed|exact)")
    L0 = np.asarray(L0)
    q = distributed_load(t_B, env)
    pos, _ = _closed_position(t_B, q, L0, L0, env.EA)
    return pos


def cable_end_jacobian(t_B: np.ndarray, L0: np.ndarray, env: CableEnv,
                       model: Literal["closed", "exact"] = "closed") -> tuple[np.ndarray, np.ndarray]:
    """End point (..., 3) and its Jacobian d(B - A)/d t_B (..., 3, 3) [m/N], by complex step
    (through Eq. 10, or through the exact kernel's integrator with ``model="exact"``; NaN where
    it cannot resolve the cable, as :func:`cable_end`)."""
    if model == "exact":
        r = exact_cable_ends(t_B, L0, env)
        ok = r.resolved[..., None]
        return np.where(ok, r.end_m, np.nan), np.where(ok[..., None], r.d_end_d_tB, np.nan)
    if model != "closed":
        raise ValueError(f"model: unknown cable model '{model}' (closed|exact)")
    t_B = np.asarray(t_B, float)
    L0 = np.asarray(L0, float)
    eye = np.eye(3) * (1j * _CS_STEP)
    tc = t_B[..., None, :] + eye  # (..., 3 perturbations, 3)
    end_c = cable_end(tc, L0[..., None], env)  # (..., 3, 3): [pert j, coord i]
    jac = np.swapaxes(end_c.imag, -1, -2) / _CS_STEP
    return end_c.real[..., 0, :], jac


def straight_elastic_end(t_B: np.ndarray, L0: np.ndarray, EA: float) -> np.ndarray:
    """End point of the massless cable in still air: L0 (1 + |t_B|/EA) t_B/|t_B| [m]."""
    t = np.linalg.norm(t_B, axis=-1)
    return (np.asarray(L0) * (1.0 + t / EA) / t)[..., None] * t_B


@dataclass(frozen=True, repr=False)
class CableProfile(PerPoint):
    """Shape and tension of cables, all arrays batched over cables (...) and points (M).

    l_m (..., M) Lagrangian coordinate [m]; xyz_m (..., M, 3) position relative to A [m];
    tension_N (..., M, 3) tension vector T(l) [N]; t_A_N (..., 3) tension vector at the drive end A;
    model 'closed' or 'exact'; slack (...) True where the tension vanishes along the cable;
    max_tension_N (...) the largest tension magnitude along each cable; over_strength (...) True
    where it exceeds the breaking strength (the cable breaks: the profile is not physical).
    """

    l_m: np.ndarray
    xyz_m: np.ndarray
    tension_N: np.ndarray
    t_A_N: np.ndarray
    model: str
    slack: np.ndarray
    info: dict = field(default_factory=dict)
    max_tension_N: np.ndarray | None = None
    over_strength: np.ndarray | None = None

    @property
    def tension_magnitude_N(self) -> np.ndarray:
        return np.linalg.norm(self.tension_N, axis=-1)

    @property
    def physical(self) -> np.ndarray:
        """Per cable: False where the profile is not physical (``over_strength``: the cable breaks)."""
        over = np.zeros(self.t_A_N.shape[:-1], bool) if self.over_strength is None else np.asarray(self.over_strength)
        return ~over

    @property
    def reasons(self) -> np.ndarray:
        """Per cable: why the profile is not physical ('' where it is)."""
        return np.where(self.physical, "", "tension exceeds the breaking strength").astype(object)

    POINT_FLAGS = ("physical", "reasons", "cables")  # success: every cable's profile physical


def cable_profile(t_B: np.ndarray, L0: np.ndarray, l: np.ndarray | int, env: CableEnv,
                  model: Literal["closed", "exact"] = "closed", rtol: float = 1e-10) -> CableProfile:
    """Profile x(l), y(l), z(l) of cables with end force ``t_B`` (Eq. 10, or Eqs. 5-6 exactly).

    Parameters
    ----------
    t_B : (..., 3) end force at B [N].
    L0 : (...) unstretched length [m], > 0.
    l : points along each cable: an int M (M equally spaced points 0..L0) or an array (..., M) of
        Lagrangian coordinates in [0, L0] [m].
    env : constants from :func:`cable_env`.
    model : 'closed' (the paper's Eq. 10) or 'exact' (no small-bending approximation).
    """
    t_B = door.array(t_B, "t_B", "N", "end forces (..., 3)")
    L0 = door.array(L0, "L0", "m", "unstretched lengths (...)")
    if not isinstance(l, (int, np.integer)) or isinstance(l, bool):
        l = door.array(l, "l", "m", "a number of points or Lagrangian coordinates (..., M)")
    door.expect(env, CableEnv, "env", usage="cable_profile(t_B, L0, l, env)")
    if np.any(~np.isfinite(L0)) or np.any(L0 <= 0):
        raise ValueError("L0: unstretched length must be finite and > 0")
    if np.any(~np.isfinite(t_B)):
        raise ValueError("t_B: end force must be finite")
    _check_scale(t_B, L0, env)
    if isinstance(l, (int, np.integer)):
        if l < 2:
            raise ValueError("l: need at least 2 points")
        l = L0[..., None] * np.linspace(0.0, 1.0, int(l))
    l = np.asarray(l, float) + np.zeros(L0.shape + (1,))
    if np.any(l < -1e-12 * L0[..., None]) or np.any(l > L0[..., None] * (1 + 1e-12)):
        raise ValueError("l: points must lie in [0, L0]")
    if model == "closed":
        q = distributed_load(t_B, env)
        pos, slack = _closed_position(t_B[..., None, :], q[..., None, :], L0[..., None], l, env.EA)
        tension = t_B[..., None, :] + q[..., None, :] * (L0[..., None] - l)[..., None]
        prof = CableProfile(l, pos, tension, t_B + q * L0[..., None], "closed", slack.any(-1),
                            {"q_N_m": q})
        tmax = max_tension(t_B, prof.t_A_N)
    elif model == "exact":
        if np.any(dot(t_B, t_B) == 0):
            raise ValueError("t_B: the exact model needs a non-zero end force (the tangent T/|T| is undefined at B)")
        prof = _exact_profile(t_B, L0, l, env, rtol)
        tmax = np.maximum(max_tension(t_B, prof.t_A_N), prof.info.pop("max_tension_N"))
    else:
        raise ValueError(f"model: unknown cable model '{model}' (closed|exact)")
    if not (np.all(np.isfinite(prof.xyz_m)) and np.all(np.isfinite(prof.tension_N))):
        raise RuntimeError("cable profile: non-finite result for finite, in-range input")
    return dataclasses.replace(prof, max_tension_N=tmax, over_strength=strength_failures(tmax, env)[0])


def _exact_profile(t_B, L0, l, env: CableEnv, rtol: float) -> CableProfile:
    """Integrate dT/dl = -q(T/|T|), dr/dl = T/EA + T/|T| from B (l = L0) to A (l = 0).

    The independent variable is sigma = l/L0 so all cables share one integration; loads are per
    unit unstretched length, as in the closed form, so the two differ only by Eq. (7).
    """
    shape = L0.shape
    tb = t_B.reshape(-1, 3)
    L = L0.reshape(-1)
    n = tb.shape[0]

    def rhs(_sigma, y):
        Y = y.reshape(n, 6)
        q, dr = _exact_rhs(Y[:, :3].T, env)  # per unit length; d/dsigma of T = -L q (sigma decreasing)
        return np.concatenate([-(q * L).T, (dr * L).T], axis=1).ravel()

    from scipy.integrate import solve_ivp  # here, not at import: scipy.integrate costs 0.7 s; the closed form needs none
    y0 = np.concatenate([tb, np.zeros((n, 3))], axis=1).ravel()
    sol = solve_ivp(rhs, (1.0, 0.0), y0, method="DOP853", rtol=rtol, atol=1e-12 * max(1.0, np.max(L)),
                    dense_output=True)
    if not sol.success:
        raise RuntimeError(f"exact cable integration failed: {sol.message}")
    sig = (l.reshape(n, -1) / L[:, None])
    uniq, inv = np.unique(sig, return_inverse=True)
    dense = sol.sol(uniq).reshape(n, 6, -1)  # (n, 6, K)
    rows = np.arange(n)[:, None]
    states = dense[rows, :, inv.reshape(sig.shape)]  # (n, M, 6)
    r_A = sol.y[:, -1].reshape(n, 6)[:, 3:]  # position of A relative to B
    xyz = states[..., 3:] - r_A[:, None, :]
    tension = states[..., :3]
    t_A = sol.y[:, -1].reshape(n, 6)[:, :3]
    tmag = np.sqrt((sol.y.reshape(n, 6, -1)[:, :3] ** 2).sum(1))
    m = sig.shape[1]
    return CableProfile(l, xyz.reshape(shape + (m, 3)), tension.reshape(shape + (m, 3)),
                        t_A.reshape(shape + (3,)), "exact", (tmag.min(1) <= 0).reshape(shape),
                        {"nfev": sol.nfev, "rtol": rtol, "max_tension_N": tmag.max(1).reshape(shape)})


def _exact_rhs(T, env: CableEnv, with_dr: bool = True, out: np.ndarray | None = None):
    """Right-hand side of the exact model per unit unstretched length, components first.

    ``T`` (3, ...) tension vectors. Returns (q, dr), both (3, ...): the load q(T) = k_w(T/|T|) +
    rho_c A g of Eqs. (4), (8) with the load on the local tangent (dT/du = q for u = L0 - l, Eq. 5)
    and the stretched tangent dr/dl = T/EA + T/|T| (Eq. 6). The same algebra as :func:`aero_load`,
    regrouped as q = c0 V_w + c1 T + weight with scalars c0 = kn |V_wn|, c1 = (V_w.T/|T|^2)
    (kt |V_w.T|/|T| - kn |V_wn|), so a call is a few dozen whole-array operations. Complex-step
    safe (first-order rules, as :func:`aircdpr.ground.csmath.sqrt`). ``out`` (3, ...) receives q if given.
    """
    Tx, Ty, Tz = T[0], T[1], T[2]
    a2 = Tx * Tx + Ty * Ty + Tz * Tz
    itm = rsqrt(a2)  # 1/|T|
    V, w = env.wind, env.weight
    a3 = float(V @ V)
    q = np.empty(T.shape, dtype=T.dtype) if out is None else out
    if a3 == 0.0:
        q[...] = w.reshape((3,) + (1,) * (T.ndim - 1))
    else:
        a1 = Tx * V[0] + Ty * V[1] + Tz * V[2]
        ratio = a1 * (itm * itm)
        inside = a3 - a1 * ratio  # |V_wn|^2
        ok = np.real(inside) > 1e-300 * a3
        c0 = env.kn * np.where(ok, sqrt(np.where(ok, inside, 1.0)), 0.0)
        abs_a1 = np.where(np.real(a1) < 0, -a1, a1)
        c1 = ratio * (env.kt * abs_a1 * itm - c0)
        for k in range(3):
            q[k] = c0 * V[k] + c1 * T[k] + w[k]
    if not with_dr:
        return q, None
    return q, (1.0 / env.EA + itm) * T


# ---- the batched exact kernel: fixed-step 8th-order Runge-Kutta over u = 1 - l/L0 --------------------
# The Dormand-Prince 8(5,3) tableau (12 stages, order 8), the same scheme as solve_ivp's DOP853, used
# here with fixed steps so that one call integrates every cable at once and the complex step goes
# straight through it (step counts are decided on real parts, so the imaginary parts carry the exact
# derivative of the discrete solution).
def exact_tableau() -> tuple[np.ndarray, np.ndarray]:
    """(A (12, 12), B (12,)) of the exact kernel's Runge-Kutta scheme (DOP853)."""
    return _rk_tableau()[:2]


@functools.cache
def _rk_tableau() -> tuple[np.ndarray, np.ndarray, int]:
    """(A, B, stages) of DOP853, read from scipy when the exact kernel first runs (importing
    scipy.integrate costs 0.7 s that a closed-form command never needs)."""
    from scipy.integrate._ivp.dop853_coefficients import A, B, N_STAGES
    return np.ascontiguousarray(A[:N_STAGES, :N_STAGES]), np.ascontiguousarray(B), N_STAGES


_TURN_PER_STEP = 0.2  # [rad] largest tangent turn per step (tests/test_cable_exact.py: error <= 1e-10 L0)
_MAX_STEPS = 1024  # beyond: the cable is (nearly) slack; it gets _UNRESOLVED_STEPS and resolved = False
_UNRESOLVED_STEPS = 64
# the complex step, the turn per step and the largest and the unresolved step counts: what cable_rk.cable_ends
# takes besides the cable (for callers that integrate without exact_cable_ends: the quasi-static engine)
EXACT_STEPS = (_CS_STEP, _TURN_PER_STEP, _MAX_STEPS, _UNRESOLVED_STEPS)
# What tests/test_cable_exact.py proves (measured in brackets): against solve_ivp (DOP853, rtol 1e-12)
# on random cables (|t_B| 50 N-10 kN, L0 1-10 m, airflow 0-120 m/s) end points to 5e-10 m (3.0e-10)
# and t_A to 5e-10 relative (3.7e-10); refining the steps 8x moves them by < 1e-10 L0 (5.9e-11 L0).
EXACT_ACCURACY = "end point within 1e-10 L0 and t_A within 1e-10 relative of the converged integral"


def _steps_needed(L, tmin, env: CableEnv):
    """Step count from the curvature: the tangent turns at |q_n|/|T| <= q_max/|T| per metre, so
    over the cable by at most q_max L0/|T|min; allow _TURN_PER_STEP per step (rounded up to 2^k or 3 2^k:
    1, 2, 3, 4, 6, 8, 12, ...: few distinct counts, little excess; 2 _MAX_STEPS beyond the limit).
    q_max/|T| also bounds how fast the load changes with the tension's direction (the right-hand
    side's Lipschitz constant), so h L0 q_max/|T|min <= 0.2 bounds the step on both counts.
    (:func:`aircdpr.kernels.cable_rk.steps_needed`, which also checks each integration.)"""
    from . import cable_rk

    return cable_rk.steps_needed_many(np.ascontiguousarray(L, float), np.ascontiguousarray(tmin, float),
                                      _qmax(env), _TURN_PER_STEP, _MAX_STEPS)


def _qmax(env: CableEnv) -> float:
    """The largest load per length a cable of ``env`` can carry [N/m]: the drag at the whole airflow and the weight."""
    return max(env.kn, env.kt) * float(env.wind @ env.wind) + float(np.linalg.norm(env.weight))


@dataclass(frozen=True)
class ExactCableEnds:
    """Ends of cables on the exact model, batched over (...), with derivatives when asked.

    end_m (..., 3) r_B - r_A [m]; t_A_N (..., 3) tension vector at the drive end A [N];
    d_end_d_tB (..., 3, 3) [i, j] = d end_i / d t_B,j [m/N]; d_end_d_L0 (..., 3) [-];
    d_tA_d_tB (..., 3, 3) [-]; d_tA_d_L0 (..., 3) [N/m] (the derivatives are None if not asked);
    steps (...) Runge-Kutta steps used; max_tension_N (...) the largest |T| at the step points;
    resolved (...) False where the tension (nearly) vanishes along the cable so the step count
    needed exceeds the kernel's limit (the cable is slack: the numbers there are not accurate).
    """

    end_m: np.ndarray
    t_A_N: np.ndarray
    d_end_d_tB: np.ndarray | None
    d_end_d_L0: np.ndarray | None
    d_tA_d_tB: np.ndarray | None
    d_tA_d_L0: np.ndarray | None
    steps: np.ndarray
    max_tension_N: np.ndarray
    resolved: np.ndarray


def exact_cable_ends(t_B: np.ndarray, L0: np.ndarray, env: CableEnv, derivatives: bool = True,
                     steps: np.ndarray | int | None = None) -> ExactCableEnds:
    """End point and drive-end force of cables on the exact model (Eqs. 5-6, the load on the local
    tangent), all cables in one batched fixed-step integration: :data:`EXACT_ACCURACY`.

    ``t_B`` (..., 3) [N], ``L0`` (...) [m]. With ``derivatives`` the Jacobians with respect to t_B
    and L0 come from the complex step through the integrator (4 perturbed copies of every cable),
    exact to round-off for the discrete scheme. ``steps`` forces the step count (tests only).
    Each cable's step count (2^k or 3 2^k) is chosen from the curvature, checked after the integration
    against the smallest tension met and redone finer if that was optimistic (the integrations compiled:
    :func:`aircdpr.kernels.cable_rk.cable_ends`).
    """
    if np.iscomplexobj(t_B) or np.iscomplexobj(L0):  # never drop an imaginary part silently
        raise TypeError("exact_cable_ends: real input only (its derivatives come with derivatives=True)")
    t_B = np.asarray(t_B, float)
    L0 = np.asarray(L0, float)
    shape = np.broadcast_shapes(t_B.shape[:-1], L0.shape)
    tb = np.broadcast_to(t_B, shape + (3,)).reshape(-1, 3)
    L = np.broadcast_to(L0, shape).reshape(-1).copy()
    m = L.size
    env.check_finite()
    if np.any(~np.isfinite(L)) or np.any(L <= 0):
        raise ValueError("L0: unstretched length must be finite and > 0")
    if np.any(~np.isfinite(tb)):
        raise ValueError("t_B: end force must be finite")
    if np.any(dot(tb, tb) == 0):
        raise ValueError("t_B: the exact model needs a non-zero end force (the tangent T/|T| is undefined at B)")
    _check_scale(tb, L, env)
    # first guess of the smallest tension: the closed form's T(u) = t_B + q u at its nearest approach
    q = distributed_load(tb, env)
    qq = dot(q, q)
    u = np.clip(-dot(tb, q) / np.where(qq > 0, qq, 1.0), 0.0, L)
    tmin_guess = np.linalg.norm(tb + q * u[:, None], axis=1)
    n_steps = (_steps_needed(L, tmin_guess, env) if steps is None else
               np.broadcast_to(np.asarray(steps, int), shape).reshape(-1).copy())
    from . import cable_rk  # numba: compiled on first use, cached on disk

    end, tA, tmax = np.empty((m, 3)), np.empty((m, 3)), np.empty(m)
    jac = np.empty((m, 6, 4)) if derivatives else np.empty((0, 6, 4))  # rows: end, t_A; columns: t_B, L0
    used, n_final = np.empty(m, np.int64), np.empty(m, np.int64)
    rk_a, rk_b, _ = _rk_tableau()
    cable_rk.cable_ends(np.ascontiguousarray(tb), L, np.ascontiguousarray(n_steps, np.int64), steps is None,
                        bool(derivatives), np.asarray(env.wind, float), np.asarray(env.weight, float), float(env.kn),
                        float(env.kt), float(env.EA), rk_a, rk_b, _CS_STEP, _TURN_PER_STEP, _MAX_STEPS,
                        _UNRESOLVED_STEPS, end, tA, jac, used, n_final, tmax)
    n_steps = n_final
    if not derivatives:
        jac = None
    resolved = n_steps <= _MAX_STEPS
    if not (np.all(np.isfinite(end[resolved])) and np.all(np.isfinite(tA[resolved]))):
        raise RuntimeError("exact cable kernel: non-finite result for finite, in-range input")
    out = dict(end_m=end.reshape(shape + (3,)), t_A_N=tA.reshape(shape + (3,)), d_end_d_tB=None, d_end_d_L0=None,
               d_tA_d_tB=None, d_tA_d_L0=None, steps=used.reshape(shape), max_tension_N=tmax.reshape(shape),
               resolved=resolved.reshape(shape))
    if derivatives:
        out.update(d_end_d_tB=jac[:, :3, :3].reshape(shape + (3, 3)), d_end_d_L0=jac[:, :3, 3].reshape(shape + (3,)),
                   d_tA_d_tB=jac[:, 3:, :3].reshape(shape + (3, 3)), d_tA_d_L0=jac[:, 3:, 3].reshape(shape + (3,)))
    return ExactCableEnds(**out)


@dataclass(frozen=True, repr=False)
class CableSolution(ConvergedResult):
    """Result of the inverse cable problem, per cable.

    t_B_N (..., 3) end force; t_A_N (...) drive-end tension magnitude; converged (...) bool;
    iterations (...) int; residual_m (...) |end(t_B) - (B - A)|; reasons (...) str ('' if converged);
    ``success`` every cable converged, ``reason`` why not (the result protocol).
    """

    t_B_N: np.ndarray
    t_A_N: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    residual_m: np.ndarray
    reasons: np.ndarray

    def headline(self) -> dict:
        c = np.asarray(self.converged)
        return {"cables": int(c.size), "converged": int(c.sum()), "t_A_max_N": float(np.nanmax(self.t_A_N)),
                "residual_max_m": float(np.nanmax(self.residual_m))}



def initial_end_force(chord: np.ndarray, L0: np.ndarray, env: CableEnv) -> np.ndarray:
    """A starting t_B from the taut-string (parabolic sag) approximation.

    The load q depends only on the tangent direction, so evaluate it on the chord e. Its normal part
    q_n bows the cable; a shallow parabola of horizontal tension H over span d has arc-length excess
    q_n^2 d^3 / (24 H^2), so H solves  L0 (1 + H/EA) - q_n^2 d^3/(24 H^2) = d  (increasing in H, a
    unique root, found by safeguarded Newton). The mean tension T(L0/2) = t_B + q L0/2 is put along
    the chord, giving t_B = H e - q L0/2.
    """
    d = np.linalg.norm(chord, axis=-1)
    e = chord / d[..., None]
    q = distributed_load(e, env)
    qn2 = np.maximum(dot(q, q) - dot(q, e) ** 2, 0.0)
    EA = env.EA
    c = qn2 * d ** 3 / 24.0
    H = np.maximum(EA * (d / L0 - 1.0), 0.0) + np.sqrt(c / np.maximum(np.abs(L0 - d), 1e-6 * L0))
    H = np.maximum(H, 1e-6 * EA)
    for _ in range(30):
        g = L0 * (1.0 + H / EA) - c / H ** 2 - d
        dg = L0 / EA + 2.0 * c / H ** 3
        H = np.maximum(H - g / dg, 0.1 * H)
    return H[..., None] * e - 0.5 * q * L0[..., None]


def solve_cable(anchor: np.ndarray, end: np.ndarray, L0: np.ndarray, env: CableEnv,
                t_B0: np.ndarray | None = None, tol: float = 1e-11, max_iter: int = 50,
                min_tension_N: float | None = None,
                model: Literal["closed", "exact"] = "closed") -> CableSolution:
    """Inverse cable problem: the end force t_B that puts the end of a cable of unstretched length
    L0 anchored at A on the point B (closed-form model, or ``model="exact"``).

    Batched damped Newton on ``end(t_B) - (B - A) = 0`` with the complex-step Jacobian; each cable
    has its own step length, convergence flag and reason. A root whose end tension is below
    ``min_tension_N`` (default 1e-9 EA) is rejected: Eq. (7) has no tangent there. So is a root
    whose largest tension exceeds ``env.breaking_strength_N``: the cable would break.
    The exact model runs the same Newton on :func:`exact_cable_ends`, started from the closed-form
    solution (unless ``t_B0`` is given); a cable that goes slack along the way is refused as such.

    ``anchor``, ``end`` (..., 3) [m]; ``L0`` (...) [m]; ``tol`` on |residual| relative to the chord.
    """
    anchor = door.array(anchor, "anchor", "m", "anchor points (..., 3)")
    end = door.array(end, "end", "m", "end points (..., 3)")
    L0 = door.array(L0, "L0", "m", "unstretched lengths (...)")
    door.expect(env, CableEnv, "env", usage="solve_cable(anchor, end, L0, env)")
    if model not in ("closed", "exact"):
        raise ValueError(f"model: unknown cable model '{model}' (closed|exact)")
    shape = np.broadcast_shapes(anchor.shape[:-1], end.shape[:-1], L0.shape)
    chord = np.broadcast_to(end - anchor, shape + (3,)).reshape(-1, 3)
    L = np.broadcast_to(L0, shape).reshape(-1)
    bad_len = ~np.isfinite(L) | (L <= 0)
    if np.any(bad_len):
        raise ValueError("L0: unstretched length must be finite and > 0")
    dist = np.linalg.norm(chord, axis=1)
    if np.any(dist <= 0):
        raise ValueError("end: coincides with the anchor")
    if np.any(~np.isfinite(chord)) or np.any(np.abs(chord) > SCALE_MAX) or np.any(L > SCALE_MAX):
        raise ValueError(f"end, L0: coordinates and lengths must be finite and below {SCALE_MAX:.0e} m")
    env.check_finite()
    tmin = 1e-9 * env.EA if min_tension_N is None else min_tension_N
    if t_B0 is not None:
        t0 = np.broadcast_to(np.asarray(t_B0, float), shape + (3,)).reshape(-1, 3).copy()
    elif model == "exact":  # the closed-form root is within the Eq. 7 error of the exact one
        t0 = solve_cable(np.zeros(3), chord, L, env, tol=tol, max_iter=max_iter, min_tension_N=min_tension_N).t_B_N
        t0 = np.where(np.isfinite(t0) & (np.linalg.norm(t0, axis=1) > 0)[:, None], t0,
                      initial_end_force(chord, L, env))
    else:
        t0 = initial_end_force(chord, L, env)
    scale = np.maximum(dist, 1.0)
    slack_seen = np.zeros(L.size, bool)

    def evaluate(t, idx, jac):
        if model == "exact":
            r = exact_cable_ends(t, L[idx], env, derivatives=jac)
            # a slack cable's end is not resolved: make the line search refuse the step
            F = np.where(r.resolved[:, None], r.end_m - chord[idx], np.inf)
            slack_seen[idx[~r.resolved]] = True
            return F, r.d_end_d_tB
        if jac:
            f, J = cable_end_jacobian(t, L[idx], env)
            return f - chord[idx], J
        return cable_end(t, L[idx], env) - chord[idx], None

    def norm(F, idx):
        return np.linalg.norm(F, axis=1)

    sol = damped_newton(
        t0, evaluate, norm, lambda F, idx: norm(F, idx) <= tol * scale[idx], max_iter=max_iter,
        admissible=lambda t, idx: np.linalg.norm(t, axis=1) > 0,
        done_loose=lambda F, idx: norm(F, idx) <= 1e3 * tol * scale[idx])
    t, F, conv, it, reason = sol.x, sol.residual, sol.converged.copy(), sol.iterations, sol.reasons.copy()
    rn = np.linalg.norm(F, axis=1)
    tmag = np.linalg.norm(t, axis=1)
    vanishing = conv & (tmag < tmin)
    conv &= ~vanishing
    reason[vanishing] = (f"rejected root: end tension below {tmin:.3g} N (Eq. 7 undefined)" if model == "closed"
                         else f"rejected root: end tension below {tmin:.3g} N (the tangent T/|T| is undefined)")
    nonfinite = ~np.isfinite(rn)
    if model == "exact":
        ok = np.linalg.norm(t, axis=1) > 0
        tA_vec = np.full(t.shape, np.nan)
        t_hi = np.full(L.size, np.nan)
        if ok.any():
            r = exact_cable_ends(t[ok], L[ok], env, derivatives=False)
            tA_vec[ok] = r.t_A_N
            t_hi[ok] = np.where(r.resolved, r.max_tension_N, np.nan)
        slack = nonfinite & slack_seen
        reason[slack & ~conv] = "the tension vanishes along the cable (slack) on the way to this end"
        t_max = np.maximum(max_tension(t, tA_vec), t_hi)
    else:
        q = distributed_load(t, env)
        tA_vec = t + q * L[:, None]
        t_max = max_tension(t, tA_vec)
    t_A = np.linalg.norm(tA_vec, axis=1)
    reason[nonfinite & (reason == "")] = "non-finite residual"
    conv &= ~nonfinite
    broken, why = strength_failures(t_max, env)
    broken &= conv
    reason[broken] = why[broken]
    conv &= ~broken
    return CableSolution(t.reshape(shape + (3,)), t_A.reshape(shape), conv.reshape(shape),
                         it.reshape(shape), rn.reshape(shape), reason.reshape(shape))
