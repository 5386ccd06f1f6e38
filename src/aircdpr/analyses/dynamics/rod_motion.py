"""The rod about the spherical joint O: its state, the moment on it, its step; its linearised modes.

The rod is slender, axisymmetric and has no spin about its axis: angular momentum about O is
I omega with omega normal to u, so I d(omega)/dt = M - (M . u) u (the joint reacts the axial moment,
Eq. 11) and du/dt = omega x u. M = B x F_cables + M_w + M_mg + dM_strip + P x F_P: the Appendix A fits
quasi-steady at the instantaneous pose (:func:`aircdpr.kernels.rod.rod_loads`), the strip-theory change
of the rod's drag by its own motion (below) and whatever acts at P (a caught UAV's rope).

The end-effector's mass m_ee (``robot.end_effector_mass_kg``) is counted once, consistently with the
paper's M_mg fit (``robot.end_effector_mass_counting``):

* ``in_rod_fit`` (default): it is part of the paper's rod mass m = 122 kg. The paper's rod statics
  (its Figure 7, Eq. 11) has the cables, F_w, the gravity of m at mu |OP| (A1-A3) and F_P only (0 before
  a catch): the camera and the blocking rope at P are in m and in its centre of gravity. So the weight is
  the M_mg fit's (nothing added; a held rod rests at the forward-statics pose) and the inertia is
  I = I_O(rest) + m_ee |OP|^2: the rest, m - m_ee, with the centre of gravity that keeps (A1)'s for the
  whole (:func:`aircdpr.kernels.rod.rod_inertia_kg_m2`).
* ``added`` (the former model): I = I_O(all of m) + m_ee |OP|^2, the weight not added: the mass counted
  twice in the inertia, once in the weight.

Either way I is :meth:`CaptureModel.inertia`, as in :func:`aircdpr.kernels.rod.natural_frequencies`.

The rod's aerodynamic damping (``capture.rod_aerodynamic_damping = "strip"``): the fits are loads at
rest (computed at rest by the paper's finite elements), so they stay, and the rod's own motion adds,
by strip theory on the rod as a cylinder, the change of a normal drag per length f(w) = k |w_n| w_n
at the air velocity w = V - omega x (s u) relative to the rod at distance s from O (w_n its part normal
to the rod: the cross-flow principle; the axial part, skin friction, is small and left out):
dM = int_0^|OP| s u x (f(w) - f(V)) ds, zero for a rod at rest. k is calibrated at each pose so that
the strip load at rest is the fit's: k |V_n|^2 |OP| = |F_w| (no rod diameter or drag coefficient in
the parameters; F_w is mostly the normal pressure drag, so this is the cylinder's C_d d / 2 rho_a).
The integral is by Gauss-Legendre (:data:`STRIP_POINTS`). Linearised about the pose, dM = -D omega with
D = -k |V_n| |OP|^3 / 3 [u]x (1 + n n^T) [u]x, n = V_n / |V_n| (:func:`strip_damping_matrix`): the
swing in the plane of u and the flow is damped twice as much as the swing across it. ``"none"``: the
fits only (the damping then comes from the cables alone).

The telescopic drive: the rod's length |OP| follows a command at most at
``capture.rod_speed_max_mps``, kinematically (the drive's radial force goes into the joint), so
B = (|OP| - |PB|) u moves radially; the angular momentum I(|OP|) omega is carried across the change
of inertia. The step is symplectic Euler: omega from the moment at the start of the step, then u.

:func:`linear_modes`: the rod's two modes about a static pose with the damping modelled here and in
the cables (their internal dashpots and their drag), the linear counterpart of a ring-down.
"""

from __future__ import annotations

import numpy as np

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ...kernels.rod import damped_modes, rod_loads
from .model import CaptureModel

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    from ...kernels.statics import ForwardResult

__all__ = ["RodState", "Rod", "rotate", "normal_part", "STRIP_POINTS", "strip_coefficient", "strip_moment",
           "strip_damping_matrix", "LinearModes", "linear_modes", "STRIP_X", "STRIP_W",
           "cable_damping_matrices"]

# Gauss-Legendre points along the rod for the strip integral: exact for polynomials of degree 15 in s; the
# integrand s |w_n| w_n is smooth unless the rod's own speed reaches the cross-flow's (|omega| |OP| ~ |V_n|)
STRIP_POINTS = 8
STRIP_X, STRIP_W = np.polynomial.legendre.leggauss(STRIP_POINTS)
STRIP_X, STRIP_W = 0.5 * (STRIP_X + 1.0), 0.5 * STRIP_W  # the points and weights on [0, 1]


def strip_coefficient(F_w_N: np.ndarray, u: np.ndarray, length_m: float, airflow_mps: np.ndarray) -> float:
    """k [kg/m^2] of the strip drag k |w_n| w_n per length: the fit's |F_w| (3,) [N] at the rod
    ``u`` (3,), |OP| = ``length_m``, spread as a normal drag of the fits' airflow (3,) [m/s] along the rod
    (k |V_n|^2 |OP| = |F_w|); 0 where that flow has no normal part (no airflow: the fits give no load)."""
    Vn = normal_part(np.asarray(airflow_mps, float), u)
    vn2 = float(Vn @ Vn)
    return float(np.linalg.norm(F_w_N)) / (vn2 * length_m) if vn2 * length_m > 0 else 0.0


def strip_moment(k: float, u: np.ndarray, omega: np.ndarray, length_m: float, airflow_mps: np.ndarray,
                 rest_airflow_mps: np.ndarray | None = None) -> np.ndarray:
    """dM (3,) [N m] about O: int_0^|OP| s u x k (|w_n| w_n - |V0_n| V0_n) ds, w_n = V_n - s omega x u,
    the change of the rod's strip drag by its angular velocity ``omega`` (3,, normal to ``u``) in the
    airflow V (3,) [m/s] from the drag at rest in the fits' airflow V0 ``rest_airflow_mps`` (None: V itself:
    the motion's part only; a gust's V - V0 adds its own load on the rod) (Gauss-Legendre,
    :data:`STRIP_POINTS`)."""
    Vn = normal_part(np.asarray(airflow_mps, float), u)
    V0n = Vn if rest_airflow_mps is None else normal_part(np.asarray(rest_airflow_mps, float), u)
    s = length_m * STRIP_X
    w = Vn[None, :] - s[:, None] * np.cross(omega, u)[None, :]
    f = np.linalg.norm(w, axis=1)[:, None] * w - np.linalg.norm(V0n) * V0n
    return k * length_m * np.cross(u, (STRIP_W * s) @ f)


def _cross_matrix(u: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


def strip_damping_matrix(k: float, u: np.ndarray, length_m: float, airflow_mps: np.ndarray) -> np.ndarray:
    """D (3, 3) [N m s]: :func:`strip_moment` = -D omega + O(omega^2) for omega normal to u;
    D = -k |V_n| |OP|^3 / 3 [u]x (1 + n n^T) [u]x, n = V_n / |V_n| (0 without cross-flow)."""
    Vn = normal_part(np.asarray(airflow_mps, float), u)
    v = float(np.linalg.norm(Vn))
    if v == 0.0:
        return np.zeros((3, 3))
    n = Vn / v
    X = _cross_matrix(u)
    return -k * v * length_m ** 3 / 3.0 * X @ (np.eye(3) + np.outer(n, n)) @ X


def rotate(v: np.ndarray, axis_angle: np.ndarray) -> np.ndarray:
    """Rodrigues: v (3,) rotated by the rotation vector ``axis_angle`` (3,) [rad]."""
    th = float(np.linalg.norm(axis_angle))
    if th == 0.0:
        return v.copy()
    k = axis_angle / th
    return v * np.cos(th) + np.cross(k, v) * np.sin(th) + k * (k @ v) * (1.0 - np.cos(th))


def normal_part(M: np.ndarray, u: np.ndarray) -> np.ndarray:
    """M (3,) without its component along the unit vector u."""
    return M - (M @ u) * u


class RodState:
    """The rod at one instant: ``u`` (3,) its unit axis, ``omega`` (3,) [rad/s] its angular velocity
    (normal to u), ``length_m`` |OP|, ``lever_m`` |OB| = |OP| - |PB|, ``inertia_kg_m2`` I about O,
    ``P_m`` (3,) the end-effector, body frame."""

    __slots__ = ("u", "omega", "length_m", "lever_m", "inertia_kg_m2", "P_m")

    def __init__(self, u: np.ndarray, omega: np.ndarray, length_m: float, lever_m: float, inertia_kg_m2: float):
        self.u, self.omega, self.length_m, self.lever_m, self.inertia_kg_m2 = u, omega, length_m, lever_m, inertia_kg_m2
        self.P_m = length_m * u

    @property
    def B_m(self) -> np.ndarray:
        """The cables' attachment point B (3,) [m]."""
        return self.lever_m * self.u


class Rod:
    """The rod of ``model`` (its inertia, its Appendix A loads, its telescopic drive) and its step."""

    def __init__(self, model: CaptureModel):
        self.model = model
        self._loads_model, self._pb = model.robot.rod, model.robot.pb_m
        self._step_limit = model.rod_speed_max_mps * model.coupling_dt_s  # the drive's largest change per step
        self._strip = model.rod_aerodynamic_damping == "strip"

    def at_rest(self, length_m: float, u0: np.ndarray) -> RodState:
        """The rod at rest along ``u0`` (3,), |OP| = ``length_m``."""
        u = np.asarray(u0, float) / np.linalg.norm(u0)
        length_m = float(length_m)
        return RodState(u, np.zeros(3), length_m, length_m - self._pb, self.model.inertia(length_m))

    def kick(self, s: RodState, impulse_Ns: np.ndarray) -> RodState:
        """The rod just after an impulse (3,) [N s] at P: I omega gains (P x J) normal to u."""
        omega = s.omega + normal_part(np.cross(s.P_m, impulse_Ns), s.u) / s.inertia_kg_m2
        return RodState(s.u, omega, s.length_m, s.lever_m, s.inertia_kg_m2)

    def moment(self, s: RodState, cable_force_B_N: np.ndarray, force_P_N: np.ndarray | None, *,
               airflow_mps: np.ndarray | None = None) -> np.ndarray:
        """M about O (3,) [N m]: the cables' total force (3,) at B, the Appendix A loads at the pose,
        the strip-theory change by the rod's motion in the airflow ``airflow_mps`` (3,) [m/s] at the step's time
        (:meth:`CaptureModel.airflow_at`, with the carrier's gust and turbulence; None: the steady one;
        ``capture.rod_aerodynamic_damping``) and ``force_P_N`` (3,) at P (None: nothing acts there). The
        Appendix A fits hold at the steady airflow; a gust's change of the flow acts through the strip theory
        (with ``rod_aerodynamic_damping = "none"`` the rod does not feel it)."""
        loads = rod_loads(s.P_m, self._loads_model)
        M = np.cross(s.lever_m * s.u, cable_force_B_N) + loads.moment
        steady = self.model.airflow_mps
        flow = steady if airflow_mps is None else np.asarray(airflow_mps, float)
        if self._strip and (s.omega.any() or flow is not steady):  # at rest in the steady flow: the fits alone
            k = strip_coefficient(loads.F_w, s.u, s.length_m, steady)
            M = M + strip_moment(k, s.u, s.omega, s.length_m, flow, steady)
        return M if force_P_N is None else M + np.cross(s.P_m, force_P_N)

    def step(self, s: RodState, M: np.ndarray, length_command_m: float | None, dt: float) -> RodState:
        """The rod after one step ``dt`` [s] under the moment ``M`` (3,) [N m], its length following
        ``length_command_m`` (None: held) within the drive's rate limit; I omega carried across."""
        length = s.length_m
        if length_command_m is not None:
            length = s.length_m + float(np.clip(length_command_m - s.length_m, -self._step_limit, self._step_limit))
        inertia = s.inertia_kg_m2 if length == s.length_m else self.model.inertia(length)
        omega = (s.inertia_kg_m2 * s.omega + dt * normal_part(M, s.u)) / inertia  # angular momentum about O
        u = rotate(s.u, omega * dt)
        u /= np.linalg.norm(u)
        return RodState(u, omega, length, length - self._pb, inertia)


@dataclass(frozen=True)
class LinearModes:
    """The rod's two damped modes about a static pose (:func:`linear_modes`), by frequency.

    ``frequencies_Hz`` (2,) undamped; ``damping_ratios`` (2,) with all the damping; ``by_source`` the
    damping ratios (2,) with one source alone: ``"rod_aerodynamic"`` (the strip theory),
    ``"cable_internal"`` (the axial dashpots BA / L0_i) and ``"cable_drag"`` (the cables' drag);
    ``directions`` (2, 3) P's motion in each mode (unit, undamped); ``C_theta`` (2, 2) the whole
    damping [N m s] and ``K_theta`` (2, 2) the stiffness [N m] in the rotations of the pose's frame;
    ``inertia_kg_m2`` I about O."""

    frequencies_Hz: np.ndarray
    damping_ratios: np.ndarray
    by_source: dict
    directions: np.ndarray
    C_theta: np.ndarray
    K_theta: np.ndarray
    inertia_kg_m2: float


def linear_modes(model: CaptureModel, pose: ForwardResult, L0_m: np.ndarray) -> LinearModes:
    """The rod's small oscillations about the static ``pose`` (a ForwardResult of one point, with its
    compliance, e.g. the exact-model forward statics) with cables of unstretched lengths ``L0_m`` (4,):
    I q'' + C q' + K q = 0 for the rotations q of P in the pose's frame (e_alpha, e_beta), |dP| = |OP| |q|.

    K = |OP|^2 K_P (the compliance's stiffness, as :func:`aircdpr.kernels.rod.natural_frequencies`),
    I = :meth:`CaptureModel.inertia`; C: the rod's strip damping (:func:`strip_damping_matrix`, when
    ``capture.rod_aerodynamic_damping = "strip"``) and at B, |OB|^2 E C_B E^T, the cables' straight
    chords A_i -> B (tangent t_i): their internal damping, an axial dashpot BA_i / L0_i t_i t_i^T
    (MoorDyn's BA x strain rate over a uniformly stretching cable), and their drag linearised about the
    airflow V for a cable whose velocity grows linearly from 0 at A_i to B's, projected on B by the same
    shape (virtual work): L0_i / 3 x 0.5 rho_a d [c_n (|V_n| (1 - t t^T) + V_n V_n^T / |V_n|) + 2 pi c_t
    |V_t| t t^T] (MoorDyn's drag per unstretched length). The cables' mass is neglected, as in the
    natural frequencies. Raises ValueError without a compliance or if the modes are not underdamped."""
    c = pose.compliance
    if c is None or not c.point_success[0]:
        raise ValueError("pose: no stiffness at the pose (a forward statics with its compliance is needed)")
    P = np.asarray(pose.P_m[0], float)
    L = float(np.linalg.norm(P))
    u = P / L
    OB = L - model.robot.pb_m
    B = OB * u
    E = np.asarray(c.frame[0], float)  # (2, 3)
    K_theta = L * L * np.asarray(c.stiffness_N_per_m[0], float)
    inertia = model.inertia(L)
    V = np.asarray(model.airflow_mps, float)
    C_int, C_drag = (C.sum(0) for C in cable_damping_matrices(model, B, L0_m))
    R = np.cross(u[None, :], E)  # (2, 3): omega = R^T q' for P's velocity |OP| E^T q'
    parts = {"cable_internal": OB * OB * E @ C_int @ E.T, "cable_drag": OB * OB * E @ C_drag @ E.T,
             "rod_aerodynamic": np.zeros((2, 2))}
    if model.rod_aerodynamic_damping == "strip":
        k = strip_coefficient(rod_loads(P, model.robot.rod).F_w, u, L, V)
        parts["rod_aerodynamic"] = R @ strip_damping_matrix(k, u, L, V) @ R.T
    C_theta = sum(parts.values())
    f, zeta = damped_modes(K_theta, C_theta, inertia)
    by_source = {name: damped_modes(K_theta, C, inertia)[1] for name, C in parts.items()}
    w, vecs = np.linalg.eig(K_theta / inertia)
    order = np.argsort(w.real)
    directions = (np.real(vecs[:, order]).T @ E)
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    return LinearModes(f, zeta, by_source, directions, C_theta, K_theta, inertia)


def cable_damping_matrices(model: CaptureModel, B_m: np.ndarray, L0_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The four cables' damping of B's motion, linearised, per cable: (C_int, C_drag) (..., 4, 3, 3) [N s/m],
    force on B -C v_B, for straight chords A_i -> B_m (..., 3) (tangent t_i) of unstretched lengths ``L0_m``
    (..., 4) in the steady airflow V: the internal damping, an axial dashpot BA_i / L0_i t_i t_i^T (MoorDyn's BA x
    strain rate over a uniformly stretching cable), and the drag linearised about V for a cable whose
    velocity grows linearly from 0 at A_i to B's, projected on B by the same shape (virtual work):
    L0_i / 3 x 0.5 rho_a d [c_n (|V_n| (1 - t t^T) + V_n V_n^T / |V_n|) + 2 pi c_t |V_t| t t^T]
    (MoorDyn's drag per unstretched length). Used by :func:`linear_modes` and the quasi-static engine."""
    B = np.asarray(B_m, float)
    L0 = np.asarray(L0_m, float).reshape(B.shape[:-1] + (4,))
    t = B[..., None, :] - model.robot.anchors_m
    t /= np.linalg.norm(t, axis=-1)[..., None]
    tt = t[..., :, None] * t[..., None, :]
    V = np.asarray(model.airflow_mps, float)
    Vt = t @ V
    Vn = V - Vt[..., None] * t
    vn = np.linalg.norm(Vn, axis=-1)
    VnVn = Vn[..., :, None] * Vn[..., None, :] / np.where(vn > 0, vn, 1.0)[..., None, None]
    normal = model.drag_normal * (vn[..., None, None] * (np.eye(3) - tt) + VnVn)
    half_rho_d = 0.5 * model.air_density_kg_m3 * model.diameter_m
    C_drag = (L0 / 3.0 * half_rho_d)[..., None, None] * (normal + (2.0 * np.pi * model.drag_axial * np.abs(Vt))[..., None, None] * tt)
    C_int = (model.internal_damping_N_s(L0) / L0)[..., None, None] * tt
    return C_int, C_drag
