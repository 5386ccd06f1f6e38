"""The batched catch's coupling steps, compiled (numba): :mod:`.batch`'s loop over runs and steps.

Why by hand and compiled: a coupling step of one run is ~150 small-vector operations (the rod's moment and
symplectic step, the strip theory, the point-mass UAV and its rope, the cables' first-order expansion and their
linearised damping); as numpy calls each costs a microsecond of dispatch whatever the number of runs, so a run
alone took ~2 ms a step and a 10 s catch at the 1 ms coupling step 20 s. Compiled, a run-step costs ~3 us. The
arithmetic is the single run's, operation for operation (:class:`~.rod_motion.Rod`, :func:`~.rod_motion.strip_moment`,
:class:`~.catch.CaughtUav` with a point body, :class:`~.quasi_static_engine.QuasiStaticCables`), with IEEE
semantics (no fast-math; ``error_model="numpy"``: a division by zero gives inf or NaN, as in numpy), so each batched
run's record equals the single run's to rounding (tests/test_batch.py); the re-anchoring
(:func:`.quasi_static_kernel.reanchor`) is the one both use.

Layout: every array's first axis is the run (R); ``active`` (R,) the runs still going. The caller owns all
state; :func:`steps` updates it in place from step ``k`` to ``k_stop`` and returns the next k.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .quasi_static_kernel import expansion, reanchor

__all__ = ["steps", "UAV_SERIES", "ROD_CONSTANTS", "FAIL_NONE", "FAIL_FORCE", "FAIL_UAV", "FAIL_CABLE", "FAIL_SLACK"]

# failure codes (fail_code): none, a cable end force beyond the loop's limit or not finite at a sample, the UAV's
# state not finite at a sample, a non-finite cable force in the step's loads, a cable gone slack at a re-anchoring
FAIL_NONE, FAIL_FORCE, FAIL_UAV, FAIL_CABLE, FAIL_SLACK = 0, 1, 2, 3, 4
# the caught UAV's series, the rows of ``uav_series`` (CatchRecord's names)
UAV_SERIES = ("uav_pitch_deg", "uav_alpha_deg", "uav_lift_N", "uav_drag_N", "uav_thrust_N", "hook_along_rope_m",
              "rope_angle_deg", "uav_energy_J", "uav_aero_work_J", "uav_thrust_work_J", "rope_damping_work_J",
              "rope_rod_work_J")
# the RodModel fields packed in ``rodc`` (kernels.rod.rod_loads' constants), in this order
ROD_CONSTANTS = ("mu0", "mu1", "mu2", "fx_amp_N_m", "fx_rate_per_deg", "fx_centre_deg", "fx_phase_rad",
                 "fx_offset_N_m", "fyz_amp_N_m", "fyz_rate_per_deg", "fyz_phase_rad", "fyz_offset_N",
                 "mw_amp_N_per_m", "mw_rate_per_deg", "mw_centre_deg", "mw_phase_rad", "mw_offset_N_per_m",
                 "q_ratio", "mw_sign_z", "weight_x", "weight_y", "weight_z")


@njit(cache=True, error_model="numpy")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, error_model="numpy")
def _rod_moment(P, rodc, out):
    """kernels.rod.rod_loads at P (3,): F_w into out[0:3], M_w + M_mg into out[3:6]."""
    L = math.sqrt(P[0] * P[0] + P[1] * P[1] + P[2] * P[2])
    u0, u1, u2 = P[0] / L, P[1] / L, P[2] / L
    rho = math.sqrt(u1 * u1 + u2 * u2)
    cb, sb = u1 / rho, u2 / rho
    alpha = math.degrees(math.acos(min(1.0, max(-1.0, u0))))
    qr = rodc[17]
    dx = alpha - rodc[5]
    fx = (rodc[3] * math.cos(rodc[4] * dx * (-1.0 if dx < 0 else 1.0) + rodc[6]) + rodc[7]) * L
    fyz = rodc[8] * math.sin(rodc[9] * alpha + rodc[10]) * L + rodc[11]
    out[0], out[1], out[2] = qr * fx, qr * (fyz * cb), qr * (fyz * sb)
    dm = alpha - rodc[14]
    mw = (rodc[12] * math.cos(rodc[13] * dm * (-1.0 if dm < 0 else 1.0) + rodc[15]) + rodc[16]) * L ** 2
    mu = rodc[0] * L ** 2 + rodc[1] * L + rodc[2]
    g0, g1, g2 = _cross(P[0], P[1], P[2], rodc[19], rodc[20], rodc[21])
    out[3] = qr * mw * 0.0 + mu * g0
    out[4] = qr * mw * sb + mu * g1
    out[5] = qr * mw * (rodc[18] * cb) + mu * g2


@njit(cache=True, error_model="numpy")
def _loads(i, A, B, v, L0, rate, C_drag, BA, y, force_B, tension_A, tension_B):
    """The cables' end loads of run i from its expansion y (QuasiStaticCables.loads); False if not finite."""
    ok = True
    for c in range(4):
        h0, h1, h2 = B[i, 0] - A[c, 0], B[i, 1] - A[c, 1], B[i, 2] - A[c, 2]
        l = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
        t0, t1, t2 = h0 / l, h1 / l, h2 / l
        strain_rate = ((t0 * v[i, 0] + t1 * v[i, 1] + t2 * v[i, 2]) - l / L0[i, c] * rate[i, c]) / L0[i, c]
        s = BA[i, c] * strain_rate
        d0 = C_drag[i, c, 0, 0] * -v[i, 0] + C_drag[i, c, 0, 1] * -v[i, 1] + C_drag[i, c, 0, 2] * -v[i, 2]
        d1 = C_drag[i, c, 1, 0] * -v[i, 0] + C_drag[i, c, 1, 1] * -v[i, 1] + C_drag[i, c, 1, 2] * -v[i, 2]
        d2 = C_drag[i, c, 2, 0] * -v[i, 0] + C_drag[i, c, 2, 1] * -v[i, 1] + C_drag[i, c, 2, 2] * -v[i, 2]
        f0, f1, f2 = d0 - y[c, 0] - s * t0, d1 - y[c, 1] - s * t1, d2 - y[c, 2] - s * t2
        force_B[i, c, 0], force_B[i, c, 1], force_B[i, c, 2] = f0, f1, f2
        tension_A[i, c] = math.sqrt(y[c, 3] * y[c, 3] + y[c, 4] * y[c, 4] + y[c, 5] * y[c, 5])
        tension_B[i, c] = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
        if not (math.isfinite(f0) and math.isfinite(f1) and math.isfinite(f2)):
            ok = False
    return ok


@njit(cache=True, error_model="numpy")
def _sample(i, k, length, u, force_B, P_s, fB_s, rod_s, tA_s, tB_s, L0_s, tension_A, tension_B, L0, snap_of, B,
            J, y_a, x_a, tB_snap, B_snap, kept, P, w, y, moved):
    """Sample k of run i (loop.RunSeries.sample): the common series, the cables' end forces and B at a
    snapshot; P (3,) the end-effector, w[0:3] the cables' total force on B."""
    Li = length[i]
    P[0], P[1], P[2] = Li * u[i, 0], Li * u[i, 1], Li * u[i, 2]
    fb0 = force_B[i, 0, 0] + force_B[i, 1, 0] + force_B[i, 2, 0] + force_B[i, 3, 0]
    fb1 = force_B[i, 0, 1] + force_B[i, 1, 1] + force_B[i, 2, 1] + force_B[i, 3, 1]
    fb2 = force_B[i, 0, 2] + force_B[i, 1, 2] + force_B[i, 2, 2] + force_B[i, 3, 2]
    for j in range(3):
        P_s[i, k, j] = P[j]
    fB_s[i, k, 0], fB_s[i, k, 1], fB_s[i, k, 2] = fb0, fb1, fb2
    rod_s[i, k] = Li
    for c in range(4):
        tA_s[i, k, c], tB_s[i, k, c], L0_s[i, k, c] = tension_A[i, c], tension_B[i, c], L0[i, c]
    j = snap_of[k]
    if j >= 0:  # the cables' shapes: their end forces and B, drawn by the caller after the run
        expansion(i, B, L0, J, y_a, x_a, y, moved)
        for c in range(4):
            for r in range(3):
                tB_snap[i, j, c, r] = y[c, r]
        for r in range(3):
            B_snap[i, j, r] = B[i, r]
    kept[i] = k + 1
    w[0], w[1], w[2] = fb0, fb1, fb2


@njit(cache=True, error_model="numpy")
def _observe(i, k, dt, P, omega, x, v, engaged, sliding, window, slack, k_rope, c_rope, t_engage, V, z_b, x_b, rho,
             cd, thrust_cut, thrust0, theta, m, g, works, z_prev, elastic_prev, rope_s, pos_s, uav_series, w):
    """The caught UAV at sample k (CaughtUav.observe, a point body): its series; into w the rope's force point
    (3), its velocity (4:7), the rope's direction (7:10), tension (10), stretch (11), force on the UAV (12:15),
    the air's load (15:18), the thrust (18:21). False where the UAV's state is not finite."""
    t = k * dt
    x0, x1, x2 = x[i, 0], x[i, 1], x[i, 2]
    v0, v1, v2 = v[i, 0], v[i, 1], v[i, 2]
    for r in range(3):
        pos_s[i, k, r] = x[i, r]
    eng = engaged[i]
    along = 0.0
    if sliding[i]:
        along = min(max(x1 - P[1], -window[i, 0]), window[i, 0])
    q0, q1, q2 = P[0], P[1] + along, P[2]
    pv0, pv1, pv2 = _cross(omega[i, 0], omega[i, 1], omega[i, 2], q0, q1, q2)
    r0, r1, r2 = x0 - q0, x1 - q1, x2 - q2
    d = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    e0, e1, e2 = (r0 / d, r1 / d, r2 / d) if d > 0 else (0.0, 0.0, 0.0)
    on = eng and d > slack[i]
    stretch = d - slack[i] if on else 0.0
    rrate = e0 * (v0 - pv0) + e1 * (v1 - pv1) + e2 * (v2 - pv2) if on else 0.0
    tension = max(0.0, k_rope[i] * stretch + c_rope[i] * rrate) if on else 0.0
    f0, f1, f2 = -tension * e0, -tension * e1, -tension * e2
    since = t - t_engage[i] if eng else -1.0
    w0, w1, w2 = v0 - V[0], v1 - V[1], v2 - V[2]
    speed = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    alpha = math.atan2(w0 * z_b[i, 0] + w1 * z_b[i, 1] + w2 * z_b[i, 2],
                       w0 * x_b[i, 0] + w1 * x_b[i, 1] + w2 * x_b[i, 2])
    a_ = 0.5 * rho * cd[i] * speed
    ae0, ae1, ae2 = -a_ * w0, -a_ * w1, -a_ * w2
    drag = 0.5 * rho * cd[i] * speed ** 2
    cut = thrust_cut[i]
    share = 1.0 if since < 0 else (0.0 if cut == 0 else max(0.0, 1.0 - since / cut))
    th0, th1, th2 = thrust0[i, 0] * share, thrust0[i, 1] * share, thrust0[i, 2] * share
    rope_s[i, k] = tension
    uav_series[i, 0, k] = math.degrees(theta[i])
    uav_series[i, 1, k] = math.degrees(alpha)
    uav_series[i, 2, k] = 0.0
    uav_series[i, 3, k] = drag
    uav_series[i, 4, k] = math.sqrt(th0 * th0 + th1 * th1 + th2 * th2)
    uav_series[i, 5, k] = along
    uav_series[i, 6, k] = math.degrees(math.atan2(e2, -e0))
    elastic = 0.5 * k_rope[i] * stretch ** 2
    zp, ep = z_prev[i], elastic_prev[i]
    z_prev[i], elastic_prev[i] = x2, elastic
    if eng:
        uav_series[i, 7, k] = (0.5 * m[i] * (v0 * v0 + v1 * v1 + v2 * v2) - m[i] * g[i] * (x2 + zp) / 2
                               + (elastic + ep) / 2)
        for r in range(4):
            uav_series[i, 8 + r, k] = works[i, r]
    w[3], w[4], w[5], w[6], w[7], w[8], w[9] = along, pv0, pv1, pv2, e0, e1, e2
    w[10], w[11], w[12], w[13], w[14] = tension, stretch, f0, f1, f2
    w[15], w[16], w[17], w[18], w[19], w[20] = ae0, ae1, ae2, th0, th1, th2
    return (math.isfinite(x0) and math.isfinite(x1) and math.isfinite(x2) and math.isfinite(v0)
            and math.isfinite(v1) and math.isfinite(v2) and math.isfinite(theta[i]))


@njit(cache=True, error_model="numpy")
def _moment(i, P, u, omega, length, lever, rodc, strip, V, gl_x, gl_w, rl, Vn, acc, w):
    """The moment about O (Rod.moment: the cables' force w[0:3] at B, the Appendix A loads, the strip theory;
    the rope's pull w[12:15] at its force point w[3], the catch's on_rod) into w[24:27]."""
    Li = length[i]
    fb0, fb1, fb2, along, f0, f1, f2 = w[0], w[1], w[2], w[3], w[12], w[13], w[14]
    b0, b1, b2 = lever[i] * u[i, 0], lever[i] * u[i, 1], lever[i] * u[i, 2]
    M0, M1, M2 = _cross(b0, b1, b2, fb0, fb1, fb2)
    _rod_moment(P, rodc, rl)
    M0, M1, M2 = M0 + rl[3], M1 + rl[4], M2 + rl[5]
    ui0, ui1, ui2 = u[i, 0], u[i, 1], u[i, 2]
    om0, om1, om2 = omega[i, 0], omega[i, 1], omega[i, 2]
    if strip and (om0 != 0.0 or om1 != 0.0 or om2 != 0.0):
        uV = ui0 * V[0] + ui1 * V[1] + ui2 * V[2]
        Vn[0], Vn[1], Vn[2] = V[0] - uV * ui0, V[1] - uV * ui1, V[2] - uV * ui2
        vn2 = Vn[0] * Vn[0] + Vn[1] * Vn[1] + Vn[2] * Vn[2]
        vnL = vn2 * Li
        ks = math.sqrt(rl[0] * rl[0] + rl[1] * rl[1] + rl[2] * rl[2]) / vnL if vnL > 0 else 0.0
        vn = math.sqrt(vn2)
        c0, c1, c2 = _cross(om0, om1, om2, ui0, ui1, ui2)
        acc[0], acc[1], acc[2] = 0.0, 0.0, 0.0
        for j in range(gl_x.shape[0]):
            s = Li * gl_x[j]
            ww0, ww1, ww2 = Vn[0] - s * c0, Vn[1] - s * c1, Vn[2] - s * c2
            wn = math.sqrt(ww0 * ww0 + ww1 * ww1 + ww2 * ww2)
            ws = gl_w[j] * s
            acc[0] += ws * (wn * ww0 - vn * Vn[0])
            acc[1] += ws * (wn * ww1 - vn * Vn[1])
            acc[2] += ws * (wn * ww2 - vn * Vn[2])
        d0, d1, d2 = _cross(ui0, ui1, ui2, acc[0], acc[1], acc[2])
        kl = ks * Li
        M0, M1, M2 = M0 + kl * d0, M1 + kl * d1, M2 + kl * d2
    F0, F1, F2 = -f0, -f1, -f2  # the rope's pull at its force point, moved to P
    if along != 0.0:
        a0, a1, a2 = _cross(0.0, along, 0.0, F0, F1, F2)
        au = a0 * ui0 + a1 * ui1 + a2 * ui2
        a0, a1, a2 = a0 - au * ui0, a1 - au * ui1, a2 - au * ui2
        PP = P[0] * P[0] + P[1] * P[1] + P[2] * P[2]
        h0, h1, h2 = _cross(a0, a1, a2, P[0], P[1], P[2])
        F0, F1, F2 = F0 + h0 / PP, F1 + h1 / PP, F2 + h2 / PP
    g0, g1, g2 = _cross(P[0], P[1], P[2], F0, F1, F2)
    M0, M1, M2 = M0 + g0, M1 + g1, M2 + g2
    w[24], w[25], w[26] = M0, M1, M2


@njit(cache=True, error_model="numpy")
def _rod_step(i, dt, u, omega, inertia, w):
    """The rod's step under the moment w[24:27] (Rod.step, the length held): symplectic Euler, Rodrigues; the new
    u into u[i] and w[21:24]."""
    M0, M1, M2 = w[24], w[25], w[26]
    ui0, ui1, ui2 = u[i, 0], u[i, 1], u[i, 2]
    om0, om1, om2 = omega[i, 0], omega[i, 1], omega[i, 2]
    Ii = inertia[i]
    Mu = M0 * ui0 + M1 * ui1 + M2 * ui2
    wn0 = (Ii * om0 + dt * (M0 - Mu * ui0)) / Ii
    wn1 = (Ii * om1 + dt * (M1 - Mu * ui1)) / Ii
    wn2 = (Ii * om2 + dt * (M2 - Mu * ui2)) / Ii
    aa0, aa1, aa2 = wn0 * dt, wn1 * dt, wn2 * dt
    th = math.sqrt(aa0 * aa0 + aa1 * aa1 + aa2 * aa2)
    if th > 0:
        kk0, kk1, kk2 = aa0 / th, aa1 / th, aa2 / th
        co, si = math.cos(th), math.sin(th)
        kx0, kx1, kx2 = _cross(kk0, kk1, kk2, ui0, ui1, ui2)
        kv = kk0 * ui0 + kk1 * ui1 + kk2 * ui2
        un0 = ui0 * co + kx0 * si + kk0 * kv * (1.0 - co)
        un1 = ui1 * co + kx1 * si + kk1 * kv * (1.0 - co)
        un2 = ui2 * co + kx2 * si + kk2 * kv * (1.0 - co)
    else:
        un0, un1, un2 = ui0, ui1, ui2
    nu = math.sqrt(un0 * un0 + un1 * un1 + un2 * un2)
    un0, un1, un2 = un0 / nu, un1 / nu, un2 / nu
    omega[i, 0], omega[i, 1], omega[i, 2] = wn0, wn1, wn2
    u[i, 0], u[i, 1], u[i, 2] = un0, un1, un2
    w[21], w[22], w[23] = un0, un1, un2


@njit(cache=True, error_model="numpy")
def _uav_step(i, k, dt, P, length, x, v, engaged, captured, t_engage, window, crossing, weight, m, k_rope, works,
              rope_J, load_J, w):
    """The caught UAV's step (CaughtUav.advance, a point body: leapfrog) from w, the hook's crossing of the rope
    plane from P to the rod's new P."""
    Li, eng = length[i], engaged[i]
    x0, x1, x2, v0, v1, v2 = x[i, 0], x[i, 1], x[i, 2], v[i, 0], v[i, 1], v[i, 2]
    pv0, pv1, pv2, e0, e1, e2 = w[4], w[5], w[6], w[7], w[8], w[9]
    tension, stretch, f0, f1, f2 = w[10], w[11], w[12], w[13], w[14]
    ae0, ae1, ae2, th0, th1, th2 = w[15], w[16], w[17], w[18], w[19], w[20]
    un0, un1, un2 = w[21], w[22], w[23]
    if eng:
        Fl0, Fl1, Fl2 = weight[i, 0] + ae0 + th0, weight[i, 1] + ae1 + th1, weight[i, 2] + ae2 + th2
        mi = m[i]
        vn_0, vn_1, vn_2 = v0 + dt * (Fl0 + f0) / mi, v1 + dt * (Fl1 + f1) / mi, v2 + dt * (Fl2 + f2) / mi
        v[i, 0], v[i, 1], v[i, 2] = vn_0, vn_1, vn_2
        vm0, vm1, vm2 = (v0 + vn_0) / 2, (v1 + vn_1) / 2, (v2 + vn_2) / 2
        damper = tension - k_rope[i] * stretch
        rate2 = e0 * (vm0 - pv0) + e1 * (vm1 - pv1) + e2 * (vm2 - pv2)
        works[i, 0] += dt * (ae0 * vm0 + ae1 * vm1 + ae2 * vm2)
        works[i, 1] += dt * (th0 * vm0 + th1 * vm1 + th2 * vm2)
        works[i, 2] += dt * (-damper * rate2)
        works[i, 3] += dt * ((-tension * e0) * pv0 + (-tension * e1) * pv1 + (-tension * e2) * pv2)
        rope_J[i, 0] += dt * f0
        rope_J[i, 1] += dt * f1
        rope_J[i, 2] += dt * f2
        load_J[i, 0] += dt * Fl0
        load_J[i, 1] += dt * Fl1
        load_J[i, 2] += dt * Fl2
    xn0, xn1, xn2 = x0 + dt * v[i, 0], x1 + dt * v[i, 1], x2 + dt * v[i, 2]
    Pn0, Pn1, Pn2 = Li * un0, Li * un1, Li * un2
    if captured[i] == -1 and x0 - P[0] < 0 and 0 <= xn0 - Pn0:  # the hook crosses the rope plane
        a = (P[0] - x0) / ((xn0 - x0) - (Pn0 - P[0]))
        lat = (x1 + a * (xn1 - x1)) - (P[1] + a * (Pn1 - P[1]))
        ver = (P[2] + a * (Pn2 - P[2])) - (x2 + a * (xn2 - x2))
        t_cross = (k + a) * dt
        crossing[i, 0], crossing[i, 1], crossing[i, 2] = t_cross, lat, ver
        if abs(lat) <= window[i, 0] and abs(ver) <= window[i, 1]:
            captured[i], engaged[i], t_engage[i] = 1, True, t_cross
        else:
            captured[i] = 0
    x[i, 0], x[i, 1], x[i, 2] = xn0, xn1, xn2


@njit(cache=True, error_model="numpy")
def _cable_step(i, k, dt, lever, A, B, vB, L0, rate, J, y_a, x_a, C_drag, BA, radius, force_B, tension_A, tension_B,
                cab, rk_a, rk_b, n_steps, anchorings, cache, y, moved, tp, w):
    """The cables' step (QuasiStaticCables.advance): B moved with the rod w[21:24], the expansion's radius
    checked (re-anchored beyond it), the loads. Returns 0 or the failure code."""
    un0, un1, un2 = w[21], w[22], w[23]
    bn0, bn1, bn2 = lever[i] * un0, lever[i] * un1, lever[i] * un2
    vB[i, 0], vB[i, 1], vB[i, 2] = (bn0 - B[i, 0]) / dt, (bn1 - B[i, 1]) / dt, (bn2 - B[i, 2]) / dt
    B[i, 0], B[i, 1], B[i, 2] = bn0, bn1, bn2
    for c in range(4):
        L0[i, c] = L0[i, c] + rate[i, c] * dt
    expansion(i, B, L0, J, y_a, x_a, y, moved)
    out = False
    for c in range(4):
        if moved[c] > radius[i, c]:
            out = True
    if out:  # beyond the trust radius: re-anchor at the expansion's prediction, then expand again
        for c in range(4):  # the prediction, contiguous: reanchor's one compiled signature (QuasiStaticCables')
            for r in range(3):
                tp[c, r] = y[c, r]
        why = reanchor(i, tp, moved, B, L0, A, cab, rk_a, rk_b, n_steps, radius, J, y_a, x_a, C_drag,
                       anchorings, cache)
        if why != 0:
            return FAIL_SLACK if why == 1 else FAIL_CABLE
        expansion(i, B, L0, J, y_a, x_a, y, moved)
    if not _loads(i, A, B, vB, L0, rate, C_drag, BA, y, force_B, tension_A, tension_B):
        return FAIL_CABLE
    return FAIL_NONE


@njit(cache=True, error_model="numpy")
def _run(i, k0, k1, n, dt, active,
          # the rod: u, omega (R, 3), |OP|, |OB|, I (R,); its loads' constants; the strip theory
          u, omega, length, lever, inertia, rodc, strip, V, gl_x, gl_w,
          # the cables: anchors (4, 3); B, v (R, 3); L0, rate (R, 4); the expansions; the damping; the loads; what
          # a re-anchoring needs (anchor_run)
          A, B, vB, L0, rate, J, y_a, x_a, C_drag, BA, radius, force_B, tension_A, tension_B, cab, rk_a, rk_b,
          n_steps, anchorings, cache,
          # the UAVs: constants (R,) / (R, 2) / (R, 3) and their state
          m, k_rope, c_rope, slack, window, thrust_cut, sliding, cd, theta, x_b, z_b, thrust0, weight, g, rho,
          x, v, engaged, captured, t_engage, works, rope_J, load_J, z_prev, elastic_prev, crossing,
          # the series (R, n + 1, ...), the snapshots (R, S, ...), the failures
          P_s, rod_s, fB_s, tA_s, tB_s, L0_s, uav_series, rope_s, pos_s, snap_of, tB_snap, B_snap,
          kept, limit, fail_code, fail_k, fail_val):
    """Run i's samples ``k0`` .. ``k1`` - 1 and the steps after them (:func:`steps`), until it fails or ends."""
    y = np.empty((4, 6))
    moved = np.empty(4)
    rl = np.empty(6)
    P = np.empty(3)
    Vn = np.empty(3)
    acc = np.empty(3)
    tp = np.empty((4, 3))
    w = np.empty(27)  # what one part of the step hands the next (the parts' docstrings)
    for k in range(k0, k1):
        if not active[i]:
            break
        _sample(i, k, length, u, force_B, P_s, fB_s, rod_s, tA_s, tB_s, L0_s, tension_A, tension_B, L0, snap_of, B, J,
                y_a, x_a, tB_snap, B_snap, kept, P, w, y, moved)
        if not _observe(i, k, dt, P, omega, x, v, engaged, sliding, window, slack, k_rope, c_rope, t_engage, V, z_b,
                        x_b, rho, cd, thrust_cut, thrust0, theta, m, g, works, z_prev, elastic_prev, rope_s, pos_s,
                        uav_series, w):
            fail_code[i], fail_k[i], active[i] = FAIL_UAV, k, False
            fail_val[i, :3], fail_val[i, 3:] = x[i], v[i]
            break
        big, finite = 0.0, True
        for c in range(4):
            for r in range(3):
                fv = force_B[i, c, r]
                if not math.isfinite(fv):
                    finite = False
                elif abs(fv) > big:
                    big = abs(fv)
        if not finite or not big < limit[i]:
            fail_code[i], fail_k[i], active[i] = FAIL_FORCE, k, False
            fail_val[i, 0], fail_val[i, 1] = big if finite else np.nan, limit[i]
            break
        if k == n:
            break  # the run's last sample
        _moment(i, P, u, omega, length, lever, rodc, strip, V, gl_x, gl_w, rl, Vn, acc, w)
        _rod_step(i, dt, u, omega, inertia, w)
        _uav_step(i, k, dt, P, length, x, v, engaged, captured, t_engage, window, crossing, weight, m, k_rope, works,
                  rope_J, load_J, w)
        why = _cable_step(i, k, dt, lever, A, B, vB, L0, rate, J, y_a, x_a, C_drag, BA, radius, force_B, tension_A,
                          tension_B, cab, rk_a, rk_b, n_steps, anchorings, cache, y, moved, tp, w)
        if why != FAIL_NONE:
            fail_code[i], fail_k[i], active[i] = why, k, False


@njit(cache=True, error_model="numpy")
def steps(k: int, k_stop: int, n: int, dt: float, active: np.ndarray,
          # the rod: u, omega (R, 3), |OP|, |OB|, I (R,); its loads' constants; the strip theory
          u: np.ndarray, omega: np.ndarray, length: np.ndarray, lever: np.ndarray, inertia: np.ndarray,
          rodc: np.ndarray, strip: bool, V: np.ndarray, gl_x: np.ndarray, gl_w: np.ndarray,
          # the cables: anchors (4, 3); B, v (R, 3); L0, rate (R, 4); the expansions; the damping; the loads; what
          # a re-anchoring needs (anchor_run)
          A: np.ndarray, B: np.ndarray, vB: np.ndarray, L0: np.ndarray, rate: np.ndarray, J: np.ndarray,
          y_a: np.ndarray, x_a: np.ndarray, C_drag: np.ndarray, BA: np.ndarray, radius: np.ndarray,
          force_B: np.ndarray, tension_A: np.ndarray, tension_B: np.ndarray, cab: np.ndarray, rk_a: np.ndarray,
          rk_b: np.ndarray,
          n_steps: np.ndarray, anchorings: np.ndarray, cache: tuple,
          # the UAVs: constants (R,) / (R, 2) / (R, 3) and their state
          m: np.ndarray, k_rope: np.ndarray, c_rope: np.ndarray, slack: np.ndarray, window: np.ndarray,
          thrust_cut: np.ndarray, sliding: np.ndarray, cd: np.ndarray, theta: np.ndarray, x_b: np.ndarray,
          z_b: np.ndarray, thrust0: np.ndarray, weight: np.ndarray, g: np.ndarray, rho: float,
          x: np.ndarray, v: np.ndarray, engaged: np.ndarray, captured: np.ndarray, t_engage: np.ndarray,
          works: np.ndarray, rope_J: np.ndarray, load_J: np.ndarray, z_prev: np.ndarray, elastic_prev: np.ndarray,
          crossing: np.ndarray,
          # the series (R, n + 1, ...), the snapshots (R, S, ...), the failures
          P_s: np.ndarray, rod_s: np.ndarray, fB_s: np.ndarray, tA_s: np.ndarray, tB_s: np.ndarray, L0_s: np.ndarray,
          uav_series: np.ndarray, rope_s: np.ndarray, pos_s: np.ndarray, snap_of: np.ndarray, tB_snap: np.ndarray,
          B_snap: np.ndarray,
          kept: np.ndarray, limit: np.ndarray, fail_code: np.ndarray, fail_k: np.ndarray, fail_val: np.ndarray) -> int:
    """Samples ``k`` .. ``k_stop`` - 1 (at most n) of the runs ``active`` and the steps after them (module
    docstring), a run at a time (each its own: its series written in one stretch; not in parallel threads: their
    compilation costs minutes and the machine's cores are shared); returns the next sample's k (n + 1: the runs'
    end). A run that fails is left with its ``fail_code``, ``fail_k`` and ``fail_val`` and made inactive."""
    k1 = min(k_stop, n + 1)
    for i in range(active.shape[0]):
        if active[i]:
            _run(i, k, k1, n, dt, active, u, omega, length, lever, inertia, rodc, strip, V, gl_x, gl_w, A, B, vB,
                 L0, rate, J, y_a, x_a, C_drag, BA, radius, force_B, tension_A, tension_B, cab, rk_a, rk_b, n_steps,
                 anchorings, cache, m, k_rope, c_rope, slack, window, thrust_cut, sliding, cd, theta, x_b, z_b,
                 thrust0, weight, g, rho, x, v, engaged, captured, t_engage, works, rope_J, load_J, z_prev,
                 elastic_prev, crossing, P_s, rod_s, fB_s, tA_s, tB_s, L0_s, uav_series, rope_s, pos_s, snap_of,
                 tB_snap, B_snap, kept, limit, fail_code, fail_k, fail_val)
    return k1
