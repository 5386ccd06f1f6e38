"""Loads on the telescopic rod: the Appendix A fits (A1)-(A5).

The rod runs from the base joint O (origin) to the end-effector P. Angles (degrees, Appendix A):
alpha is the angle between OP and +x, beta the angle between the projection of OP on the yoz plane
and +y, so ``u = (cos a, sin a cos b, sin a sin b)``.

Two choices are ours and documented in docs/theory.md:

* **Direction of M_w.** (A5) prints the moment along (0, sin b, +cos b). The moment of forces that
  lie in the plane through the x axis and the rod is normal to that plane, i.e. along
  x_hat x u ∝ (0, -sin b, cos b); with the fit's sign (negative M_w,y at beta = 90 deg, a drag along
  -x below O) that is (0, sin b, -cos b). The two agree on y = 0 only. ``rod_fit.mw_direction``
  selects ``physical`` (default) or ``printed``.
* **Other flows.** The fits are for 80 m/s and 0.9096 kg/m^3 along -x. For another airspeed or air
  density we scale F_w and M_w by the dynamic pressure rho v^2 / (rho_ref v_ref^2) (drag
  coefficients unchanged: the Reynolds-number effect over 60-100 m/s is neglected).

Every function is vectorised over points and complex-step safe (see :mod:`aircdpr.csmath`). The
kernels take a :class:`RodModel`, built once from the parameters by :func:`rod_model` (which also
checks the flow direction), never the parameter tree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .csmath import arccos_deg, dot, rsign, sqrt
from .params import Params

__all__ = ["RodModel", "rod_model", "RodLoads", "rod_loads", "rod_frame", "mu_factor", "dynamic_pressure_ratio"]


def rod_frame(u: np.ndarray):
    """(alpha_deg, cos b, sin b, e_alpha, e_beta) for rod directions u (..., 3).

    e_alpha = du/dalpha and e_beta = (0, -sin b, cos b) = (du/dbeta)/sin a span the plane normal
    to u: the two moment directions the cables must balance (Eq. 11).
    """
    rho = sqrt(u[..., 1] ** 2 + u[..., 2] ** 2)
    cb, sb = u[..., 1] / rho, u[..., 2] / rho
    alpha = arccos_deg(u[..., 0])
    e_alpha = np.stack([-rho, u[..., 0] * cb, u[..., 0] * sb], axis=-1)
    e_beta = np.stack([np.zeros_like(cb), -sb, cb], axis=-1)
    return alpha, cb, sb, e_alpha, e_beta


@dataclass(frozen=True)
class RodModel:
    """What the rod kernels need, extracted once from :class:`Params` by :func:`rod_model`.

    The Appendix A coefficients as in :class:`aircdpr.params.RodFitParams`; ``q_ratio`` the
    dynamic-pressure ratio rho_a |V_w|^2 / (rho_ref v_ref^2) that scales F_w and M_w to the actual
    flow; ``mw_sign_z`` the z sign of the M_w direction (0, sin b, sign_z cos b): -1 ``physical``,
    +1 ``printed``; ``weight_N`` (3,) the rod's weight m g [N].
    """

    mu_coefficients: tuple[float, float, float]
    fx_amp_N_m: float
    fx_rate_per_deg: float
    fx_centre_deg: float
    fx_phase_rad: float
    fx_offset_N_m: float
    fyz_amp_N_m: float
    fyz_rate_per_deg: float
    fyz_phase_rad: float
    fyz_offset_N: float
    mw_amp_N_per_m: float
    mw_rate_per_deg: float
    mw_centre_deg: float
    mw_phase_rad: float
    mw_offset_N_per_m: float
    q_ratio: float
    mw_sign_z: float
    weight_N: np.ndarray


def dynamic_pressure_ratio(params: Params) -> float:
    """rho_a |V_w|^2 / (rho_ref v_ref^2): scales the Appendix A fits to the actual flow.

    Raises ValueError unless the airflow is along -x (the fits' domain)."""
    fit = params.rod_fit
    v = np.asarray(params.air.velocity_mps, float)
    if abs(v[1]) > 1e-12 * max(1.0, abs(v[0])) or abs(v[2]) > 1e-12 * max(1.0, abs(v[0])) or v[0] > 0:
        raise ValueError("air.velocity_mps: the Appendix A rod fits hold for airflow along -x only")
    return params.air.density_kg_m3 * float(v @ v) / (fit.reference_air_density_kg_m3 * fit.reference_speed_mps ** 2)


def rod_model(params: Params) -> RodModel:
    """Build the :class:`RodModel` of ``params`` (needs the ``robot`` and ``rod_fit`` sections); the
    flow direction is checked here, once (:func:`dynamic_pressure_ratio`)."""
    params.require("robot", "rod_fit")
    fit = params.rod_fit
    weight = params.robot.rod_mass_kg * np.asarray(params.gravity_mps2, float)
    weight.setflags(write=False)
    return RodModel(
        tuple(float(c) for c in fit.mu_coefficients), fit.fx_amp_N_m, fit.fx_rate_per_deg, fit.fx_centre_deg,
        fit.fx_phase_rad, fit.fx_offset_N_m, fit.fyz_amp_N_m, fit.fyz_rate_per_deg, fit.fyz_phase_rad,
        fit.fyz_offset_N, fit.mw_amp_N_per_m, fit.mw_rate_per_deg, fit.mw_centre_deg, fit.mw_phase_rad,
        fit.mw_offset_N_per_m, dynamic_pressure_ratio(params), -1.0 if fit.mw_direction == "physical" else 1.0,
        weight)


def mu_factor(length: np.ndarray, rod: RodModel) -> np.ndarray:
    """mu(|OP|) of (A1): OP_mg = mu OP locates the rod's centre of gravity."""
    c0, c1, c2 = rod.mu_coefficients
    return c0 * length ** 2 + c1 * length + c2


@dataclass(frozen=True)
class RodLoads:
    """Rod loads at points (...): F_w (A4) [N], M_w (A5) [N m], M_mg (A3) [N m], all about O."""

    F_w: np.ndarray
    M_w: np.ndarray
    M_mg: np.ndarray

    @property
    def moment(self) -> np.ndarray:
        """M_w + M_mg [N m]."""
        return self.M_w + self.M_mg


def rod_loads(OP: np.ndarray, rod: RodModel) -> RodLoads:
    """Aerodynamic force and moment and gravity moment on rods ending at P = OP (..., 3) [m]."""
    if not isinstance(rod, RodModel):  # e.g. the Params of the former signature
        raise TypeError(f"rod: expected a RodModel (rod_model(params)), got {type(rod).__name__}")
    L = sqrt(dot(OP, OP))
    u = OP / L[..., None]
    alpha, cb, sb, _, _ = rod_frame(u)
    qr = rod.q_ratio
    dx = alpha - rod.fx_centre_deg
    fx = (rod.fx_amp_N_m * np.cos(rod.fx_rate_per_deg * dx * rsign(dx) + rod.fx_phase_rad)
          + rod.fx_offset_N_m) * L
    fyz = rod.fyz_amp_N_m * np.sin(rod.fyz_rate_per_deg * alpha + rod.fyz_phase_rad) * L + rod.fyz_offset_N
    F_w = qr * np.stack([fx, fyz * cb, fyz * sb], axis=-1)
    dm = alpha - rod.mw_centre_deg
    mw = (rod.mw_amp_N_per_m * np.cos(rod.mw_rate_per_deg * dm * rsign(dm) + rod.mw_phase_rad)
          + rod.mw_offset_N_per_m) * L ** 2
    M_w = qr * mw[..., None] * np.stack([np.zeros_like(cb), sb, rod.mw_sign_z * cb], axis=-1)
    M_mg = mu_factor(L, rod)[..., None] * np.cross(OP, rod.weight_N)
    return RodLoads(F_w, M_w, M_mg)
