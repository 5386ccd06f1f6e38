"""Capture dynamics on MoorDyn (issue 15, item 1): four MoorDyn cables coupled to our rod.

The truths: the forward statics on the exact cable model (solved independently of MoorDyn), the
second-order convergence of MoorDyn's lumped-mass discretisation, and the natural frequencies of the
stiffness analysis of issue 14 (the forward statics' compliance and :func:`aircdpr.kernels.rod.natural_frequencies`)."""

import dataclasses
import json

import numpy as np
import pytest

from aircdpr.analyses import dynamics as dyn
from aircdpr.kernels.cable import solve_cable
from aircdpr.kernels.rod import natural_frequencies, rod_frame, rod_inertia_kg_m2, rod_loads
from aircdpr.kernels.statics import forward_statics, tension_distribution

pytest.importorskip("moordyn")

# The hardest hold we know: C1 (front bottom edge) at CTLL 100 N. The rear cables run nearly along
# the 80 m/s flow and are barely taut (lightly damped, most sag): the largest MoorDyn error.
C1 = np.array([4.8, 0.0, 2.5])


# the damping and inertia before issue 22: for the tests whose measured figures (a ring-down's band, a residual
# swing tuned to one period of the 2.0 Hz mode) were set with them; the new damping has its own tests
# (tests/test_damping.py, tests/test_catch_limits.py)
FORMER = {"capture.cable_damping": "per_segment", "capture.rod_aerodynamic_damping": "none",
          "robot.end_effector_mass_counting": "added"}


def _capture(params, **numerics):
    """``params`` with ``[capture]`` numerics replaced (segments, settle_s ...), as run_capture takes them."""
    return params.replace(**{f"capture.{k}": v for k, v in numerics.items()})


def _exact_pose(L, L0, robot, start_P=None):
    """The forward statics of one pose on the exact cable model (issue 14's kernel)."""
    fw = forward_statics(np.array([L]), np.asarray(L0, float)[None], robot,
                         start_P=None if start_P is None else np.asarray(start_P, float)[None], cable_model="exact")
    assert fw.converged[0], fw.reasons[0]
    return fw


@pytest.fixture(scope="module")
def hold_c1(paper):
    return dyn.run_capture(_capture(paper, settle_s=0.5), dyn.Hold(), point_m=C1, ctll_N=100.0, duration_s=0.3)


def test_frame_map_is_a_rotation_that_puts_gravity_down_and_everything_deep():
    E = dyn.from_moordyn(dyn.to_moordyn(np.eye(3))) - dyn.from_moordyn(dyn.to_moordyn(np.zeros(3)))
    np.testing.assert_allclose(E, np.eye(3), atol=1e-12)  # round trip
    R = dyn.to_moordyn(np.eye(3)) - dyn.to_moordyn(np.zeros(3))  # images of the body axes
    assert np.linalg.det(R) == pytest.approx(1.0)  # proper: a right-handed frame stays right-handed
    np.testing.assert_allclose(R[2], [0, 0, -1])  # body z (down, gravity) is MoorDyn's -z
    # the whole workspace (|OP| <= 6.22 m) is far below the surface and far above the seabed
    assert dyn.to_moordyn([0, 0, -6.22])[2] < -400 and dyn.to_moordyn([0, 0, 6.22])[2] > -dyn.WATER_DEPTH_M + 400


def test_hold_stays_at_the_exact_static_pose(hold_c1, paper):
    r = hold_c1
    assert r.success and r.reason == ""
    assert r.time_s[0] == 0 and r.time_s[-1] == pytest.approx(0.3)
    dP = np.linalg.norm(r.P_m - r.static_P_m, axis=1)
    # issue 15: never farther than 2 mm at the default segment count; measured 1.1e-5 m at most
    assert dP.max() < 2e-5
    rel = np.abs(r.tension_B_N - r.static_tension_B_N) / r.static_tension_B_N
    assert rel.max() < 3e-3  # issue 15: 0.5 %; measured 2.2e-3 at most, 1.0e-3 on average (rear cables)
    # the winches held the inverse-statics lengths (read back from MoorDyn)
    td = tension_distribution(C1[None], 100.0, dyn.capture_model(paper).robot)
    np.testing.assert_allclose(r.L0_m, np.broadcast_to(td.L0_m[0], r.L0_m.shape), rtol=1e-12)
    # the mirror cables (1, 2) and (3, 4) of a point on y = 0 carry the same tensions
    np.testing.assert_allclose(r.tension_B_N[:, [1, 3]], r.tension_B_N[:, [0, 2]], rtol=1e-8)
    assert np.all(r.tension_A_N > 0) and r.engine_time_s < r.wall_time_s


def test_exact_pose_balances_the_moments_and_differs_from_the_closed_model(paper):
    model = dyn.capture_model(paper)
    td = tension_distribution(C1[None], 100.0, model.robot)
    L = float(np.linalg.norm(C1))
    pose = _exact_pose(L, td.L0_m[0], model.robot)
    P = pose.P_m[0]
    assert np.linalg.norm(P) == pytest.approx(L, rel=1e-13)
    # the cables solved one by one on the exact model at this B carry the pose's end forces, and
    # their moment about O balances the rod's in the plane normal to it (Eq. 11)
    u = P / L
    B = (L - model.robot.pb_m) * u
    sol = solve_cable(model.robot.anchors_m, np.broadcast_to(B, (4, 3)), td.L0_m[0], model.robot.cable, model="exact")
    assert sol.success
    np.testing.assert_allclose(sol.t_B_N, pose.t_B_N[0], rtol=0, atol=1e-6)  # measured 9e-8 N
    M = np.cross(B, -sol.t_B_N.sum(0)) + rod_loads(P, model.robot.rod).moment
    _, _, _, ea, eb = rod_frame(u)
    assert max(abs(M @ ea), abs(M @ eb)) < 1e-5  # N m, against moments ~1e3 N m; measured 4e-7
    closed = forward_statics(np.array([L]), td.L0_m, model.robot)
    # Eq. 7's closed form is a few mm off here: the hold test could tell the two models apart
    assert 1e-3 < np.linalg.norm(closed.P_m[0] - P) < 1e-2


def test_result_as_xarray_carries_units_and_provenance(hold_c1, tmp_path):
    ds = hold_c1.to_xarray()
    assert ds["P_m"].dims == ("time_s", "axis") and ds["tension_B_N"].dims == ("time_s", "cable")
    assert ds["P_m"].attrs["units"] == "m" and ds["tension_A_N"].attrs["units"] == "N"
    assert ds["time_s"].attrs["units"] == "s" and ds["L0_m"].attrs["units"] == "m"
    assert ds.attrs["moordyn_version"].startswith("2.") and ds.attrs["segments"] == 20
    assert ds.attrs["success"] == 1 and len(ds.attrs["static_P_m"]) == 3
    ds.to_netcdf(tmp_path / "x.nc", engine="h5netcdf")  # every attribute is storable


def test_bad_input_is_refused_before_any_simulation(paper):
    from aircdpr.kernels.load import uav_model

    def never(*a, **k):  # the cable engine's factory: no run may get as far as making one
        raise AssertionError("a simulation started")

    def uav(mass):
        return dataclasses.replace(uav_model(paper), mass_kg=mass)

    for kw, msg in [(dict(segments=1), r"^segments: capture.segments: must be >= 2, got 1$"),
                    (dict(segments=True), r"^segments: "), (dict(rod_inertia_kg_m2=0.0), r"^rod_inertia_kg_m2: ")]:
        with pytest.raises(ValueError, match=msg):  # the model's numerics (run_capture takes them from [capture])
            dyn.capture_model(paper, **kw)
    cases = [  # scenarios are made inside the check: a scenario refuses its own bad fields when made
        (lambda: dict(duration_s=-1.0), r"^duration: "),
        (lambda: dict(point_m=[0.0, 0.0, 7.0]), r"^point: .* outside the workspace"),
        (lambda: dict(ctll_N=-5.0), r"^ctll: "),
        (lambda: dict(scenario="wobble"), r"^scenario: unknown"),
        (lambda: dict(scenario="impulse"), r"^impulse: "),  # the name of a scenario that needs its fields
        (lambda: dict(scenario=dyn.Impulse()), r"^impulse: "),
        (lambda: dict(scenario=dyn.Catch(uav(-20.0))), r"^uav_mass: uav.mass_kg: must be > 0"),
        (lambda: dict(scenario=dyn.Catch(closing_speed_mps=0.0)), r"^closing_speed: capture.closing_speed_mps: must be > 0"),
        (lambda: dict(scenario=dyn.Catch(closing_speed_mps=True)), r"^closing_speed: "),
        # 10 g on a 2e4 N/m rope: sqrt(m / k) = 0.7 ms, the 1 ms step cannot hold it
        (lambda: dict(scenario=dyn.Catch(uav(0.01))), r"^coupling_dt_s: 0.001 s is longer than 0.2 sqrt\(m / k\)"),
        (lambda: dict(scenario="catch", duration_s=0.1), r"^duration: .* before the hook crosses the rope"),
    ]
    for make, msg in cases:
        with pytest.raises(ValueError, match=msg):
            args = dict(scenario="hold", point_m=C1, ctll_N=100.0) | make()
            dyn.run_capture(paper, args.pop("scenario"), engine=never, **args)


def test_a_blow_up_stops_with_the_time_and_the_reason(paper):
    # past RK4's limit (the per-segment damping: the rope's BA would cap dtM at its own damping limit)
    model = dataclasses.replace(dyn.capture_model(paper, settle_s=0.0), axial_cfl=3.0, cable_damping="per_segment")
    td = tension_distribution(C1[None], 100.0, model.robot)
    L = float(np.linalg.norm(C1))
    pose = _exact_pose(L, td.L0_m[0], model.robot)
    r = dyn.simulate(model, td.L0_m[0], L, pose.P_m[0], 0.3, t_B_N=pose.t_B_N[0])
    assert not r.success and r.reason.startswith("blew up at t = ")
    assert r.time_s[-1] < 0.3 and len(r.time_s) == len(r.P_m)  # stopped there, nothing after


def test_ring_down_frequency_of_a_known_damped_signal():
    dt = 1e-3
    t = np.arange(0, 3.0 + dt / 2, dt)
    e = np.array([0.0, 0.6, 0.8])
    f_true = 2.345
    x = np.where(t > 1.0, 0.01 * np.exp(-0.3 * (t - 1)) * np.sin(2 * np.pi * f_true * (t - 1)), 0.0)
    P = np.array([1.0, 2.0, 3.0]) + x[:, None] * e
    n = len(t)
    r = dyn.CaptureResult("impulse", t, P, *[np.ones((n, 4))] * 5, True, "", 5.0, 1.0, 20, dt, 1e-4, 0.0, "test",
                          0.0, 0.0, records=(dyn.ImpulseRecord(np.zeros(3), 1.0),))
    assert dyn.ring_down_frequencies(r, e[None])[0] == pytest.approx(f_true, rel=1e-4)


def test_segment_study_shows_the_hold_error_is_moordyns_discretisation(paper):
    """20 vs 40 vs 80 segments: the deviation from the exact statics falls as N^-2, so it is
    MoorDyn's discretisation error (measured |dP| 4.7e-6 / 1.2e-6 / 3.0e-7 m, tension 1.0e-3 /
    2.6e-4 / 6.5e-5)."""
    dP, dT = {}, {}
    for n in (20, 40, 80):
        r = dyn.run_capture(_capture(paper.replace(**FORMER), segments=n, settle_s=0.3), "hold", point_m=C1,
                            ctll_N=100.0, duration_s=0.6)  # a hold: the damping does not enter; the former's step
        assert r.success
        late = r.time_s > 0.2
        dP[n] = np.linalg.norm(r.P_m[late].mean(0) - r.static_P_m)
        dT[n] = np.abs(r.tension_B_N[late].mean(0) / r.static_tension_B_N - 1).max()
    assert dP[20] < 2e-3 and dT[20] < 5e-3  # the acceptance at the default segment count
    for a, b in ((20, 40), (40, 80)):  # second order: halving the segment length quarters the error
        assert 3.3 < dP[a] / dP[b] < 4.7 and 3.3 < dT[a] / dT[b] < 4.7
    # Richardson's extrapolation removes nearly all of it: what is left is not a model difference
    assert abs(dT[80] - (dT[40] - dT[80]) / 3) < 0.1 * dT[80]


def test_impulse_ring_down_matches_the_natural_frequencies_of_the_stiffness_analysis(paper):
    """An impulse at P (t = 0.2 s here, to keep the run short): P's ring-down frequencies vs the
    stiffness analysis of issue 14 (the exact-model forward statics' compliance, by implicit
    differentiation, and :func:`aircdpr.kernels.rod.natural_frequencies` with I_O and the end-effector's
    mass); issue 15 asks 10 %; measured -0.48 % and -0.45 % (1.986 and 2.573 Hz against 1.996 and
    2.585 Hz), about the cables' own mass, which the analysis neglects."""
    P = np.array([4.6, 0.0, 3.1])  # the initial design of Table 4, CTLL 1000 N
    p = paper.replace(**{"capture.impulse_time_s": 0.2} | FORMER)  # J = (5, 10, -5) N s below
    model = dyn.capture_model(p)
    L0 = tension_distribution(P[None], 1000.0, model.robot).L0_m[0]
    L = float(np.linalg.norm(P))
    pose = _exact_pose(L, L0, model.robot)
    K = pose.compliance.stiffness_N_per_m  # (1, 2, 2) [N/m] in the frame (e_alpha, e_beta)
    # the plane y = 0 is a mirror plane: in-plane and sideways motions of P decouple
    assert abs(K[0, 0, 1]) < 1e-6 * abs(K).max() and abs(K[0, 1, 0]) < 1e-6 * abs(K).max()
    rod = model.robot.rod
    modes = natural_frequencies(K, rod_inertia_kg_m2(L, rod), rod.end_effector_mass_kg, L)
    assert modes.point_success[0]
    r = dyn.run_capture(_capture(p, settle_s=0.3), dyn.Impulse([5.0, 10.0, -5.0]), point_m=P, ctll_N=1000.0,
                        duration_s=2.2)
    assert r.success
    # the simulated rod carries the inertia the analysis assumes (rod and end-effector about O)
    assert r.inertia_kg_m2 == pytest.approx(modes.effective_mass_kg[0] * L ** 2, rel=1e-12)
    moves = modes.directions[0] @ pose.compliance.frame[0]  # (2, 3) P's motion in each mode
    f_sim = dyn.ring_down_frequencies(r, moves)
    np.testing.assert_allclose(f_sim, modes.frequencies_Hz[0], rtol=0.01)
    # P's swing in each mode is what the impulse gives an undamped oscillator, (J . d_k) / (m_eff w_k)
    # (P's velocity after it is J_n / m_eff; d_k the mode's direction), less two effects measured in
    # the run: the damping over the first quarter period (sqrt of the first half period's decay) and
    # the cables' mass (the frequency's deficit: with it m_eff w falls as w). Measured -0.60 % and
    # -0.65 % against bands of 0.98 % and 0.71 % (a doubled impulse: +100 %)
    x = (r.P_m - r.static_P_m) @ moves.T
    amp = np.abs(x).max(0)
    undamped = np.abs(moves @ np.array([5.0, 10.0, -5.0])) / (modes.effective_mass_kg[0] * 2 * np.pi * modes.frequencies_Hz[0])
    after = r.time_s - r.impulse_time_s
    for k in range(2):
        half = 0.5 / f_sim[k]
        first, second = (np.abs(x[(after > a) & (after <= a + half), k]).max() for a in (0.0, half))
        band = (1 - np.sqrt(second / first)) + abs(f_sim[k] / modes.frequencies_Hz[0][k] - 1)
        assert amp[k] == first and amp[k] / undamped[k] == pytest.approx(1.0, abs=band)


def _initial_design(paper, settle_s=0.3):
    P = np.array([4.6, 0.0, 3.1])  # Table 4's initial design, CTLL 1000 N
    model = dyn.capture_model(paper, settle_s=settle_s)
    L0 = tension_distribution(P[None], 1000.0, model.robot).L0_m[0]
    L = float(np.linalg.norm(P))
    return model, L0, L, _exact_pose(L, L0, model.robot)


def test_winch_steps_do_not_eat_references_to_none(paper):
    """MoorDyn 2.7.2's setters return None without a reference (measured: -1 per call); unpaid,
    Python 3.11 aborts after a few thousand winch steps. 0.2 s of reeling is 1600 setter calls."""
    import sys

    model, L0, L, pose = _initial_design(paper, settle_s=0.0)
    w = dyn.winch_move(L0, L0 - 0.003, 0.0, 0.01, 0.5)  # 0.32 s of reeling in
    before = sys.getrefcount(None)
    r = dyn.simulate(model, L0, L, pose.P_m[0], 0.2, [dyn.WinchSchedule(w)], t_B_N=pose.t_B_N[0])
    assert r.success and sys.getrefcount(None) >= before
    np.testing.assert_allclose(r.L0_m, w(r.time_s), rtol=0, atol=1e-12)  # MoorDyn has the commanded lengths
    assert np.all(r.reel_speed_mps[:-1] > 0)  # reeling in, all the way


def test_winch_move_is_within_its_limits_and_arrives():
    a, b = np.array([3.0, 3.0, 6.0, 6.0]), np.array([3.1, 2.95, 6.0, 5.9])
    w = dyn.winch_move(a, b, 0.5, 0.2, 1.0)
    t = np.arange(0.0, 2.0, 1e-4)
    L = w(t)
    v = np.diff(L, axis=0) / 1e-4
    acc = np.diff(v, axis=0) / 1e-4
    assert np.abs(v).max() <= 0.2 * (1 + 1e-9) and np.abs(v).max() > 0.199  # the most-moving cable cruises
    assert np.abs(acc).max() <= 1.0 * (1 + 1e-3)
    assert np.all(L[t < 0.5] == a) and np.all(L[t > 1.2 + 1e-9] == b)  # 0.1 m at 0.2 m/s + 0.2 s ramp: 0.7 s
    assert not np.allclose(L[t > 1.19], b)
    with pytest.raises(ValueError, match="^winch_speed_max_mps: "):
        dyn.winch_move(a, b, 0.0, -1.0, 1.0)


def test_reeling_moves_the_rod_to_the_exact_pose_of_the_new_lengths(paper):
    """Winches shorten the front cables 5 mm and pay out the rear ones 3 mm (one trapezoid,
    0.1-0.8 s); the rod moves 18.9 mm and settles on the exact-model pose of the new lengths
    (mean over 1-2 s: measured 2.9e-7 m, tensions 6.3e-6). The ring-down left is small (measured
    0.12 mm) because the trapezoid's two acceleration phases are 0.5 s apart, one period of the
    in-plane mode (2.0 Hz), and nearly cancel it: at 0.0125 m/s instead it is 2.9 mm."""
    model, L0, L, pose = _initial_design(paper.replace(**FORMER))
    L1 = L0 + np.array([-0.005, -0.005, 0.003, 0.003])
    target = _exact_pose(L, L1, model.robot, start_P=pose.P_m[0])
    w = dyn.winch_move(L0, L1, 0.1, 0.01, 0.05)
    r = dyn.simulate(model, L0, L, pose.P_m[0], 2.0, [dyn.WinchSchedule(w)], t_B_N=pose.t_B_N[0])
    assert r.success
    late = r.time_s >= 1.0
    assert np.linalg.norm(target.P_m[0] - pose.P_m[0]) > 0.015
    assert np.linalg.norm(r.P_m[late].mean(0) - target.P_m[0]) < 1e-6
    assert np.linalg.norm(r.P_m[late] - target.P_m[0], axis=1).max() < 3e-4
    rel = np.abs(r.tension_B_N[late].mean(0) / np.linalg.norm(target.t_B_N[0], axis=1) - 1)
    assert rel.max() < 2e-5


def _cli(capsys, *argv):
    from aircdpr.app.cli import main
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_capture_command_writes_capture_nc_and_capture_json(capsys, tmp_path, paper):
    out = tmp_path / "cap"
    code, stdout, err = _cli(capsys, "capture", "--scenario", "hold", "--point", "4.8,0,2.5", "--ctll", "100",
                             "--duration", "0.1",
                             "--set", "capture.settle_s=0.1", "--out", str(out))
    assert code == 0, err
    d = json.loads((out / "capture.json").read_text())
    assert {"scenario", "point_m", "ctll_N", "duration_s", "segments", "dt_s", "static_P_m", "final_P_m",
            "peak_tension_N", "peak_tension_cable", "tension_limit_N", "min_tension_N", "slack_time_s",
            "max_excursion_m", "min_clearance_m", "settle_time_s", "peak_winch_power_W", "moordyn_version",
            "wall_time_s", "parameters"} <= set(d)
    # the static pose in the file is the exact-model equilibrium, solved again here
    model = dyn.capture_model(paper)
    L0 = tension_distribution(C1[None], 100.0, model.robot).L0_m[0]
    pose = _exact_pose(float(np.linalg.norm(C1)), L0, model.robot)  # from straight down, not from C1
    np.testing.assert_allclose(d["static_P_m"], pose.P_m[0], atol=1e-9)
    assert d["max_excursion_m"] < 2e-5 and d["settle_time_s"] == 0.0 and d["slack_time_s"] is None
    assert d["min_clearance_m"] == pytest.approx(min(d["final_P_m"][2], d["static_P_m"][2]), abs=2e-5)
    assert d["peak_tension_cable"] in (1, 2) and d["peak_tension_N"] < d["tension_limit_N"]  # front cables pull most
    import xarray as xr
    with xr.open_dataset(out / "capture.nc", engine="h5netcdf") as ds:
        assert ds.sizes["time_s"] == 101 and ds["winch_power_W"].attrs["units"] == "W"
        np.testing.assert_allclose(ds["P_m"].values[-1], d["final_P_m"])
    assert "capture.json" in stdout and err.count("\n") <= 3  # progress lines only


@pytest.mark.parametrize("argv, message", [
    (["--segments", "1"], "--segments: capture.segments: must be >= 2, got 1"),
    (["--duration", "-1"], "--duration: capture.duration_s: must be > 0, got -1.0"),
    (["--point", "0,0,7"], "--point: 0,0,7 is outside the workspace"),
    (["--scenario", "dance"], "--scenario: unknown 'dance'"),
    (["--scenario", "move", "--speed", "0.1"], "--to: --scenario move needs --to X,Y,Z and --speed V"),
    (["--scenario", "move", "--to", "4.6,0,3.2"], "--speed: --scenario move needs --to X,Y,Z and --speed V"),
    (["--scenario", "move", "--to", "4.6,0,3.2", "--speed", "0"], "--speed: must be a finite number > 0, got 0"),
    (["--scenario", "move", "--to", "0,0,7", "--speed", "0.1"], "--to: 0,0,7 is outside the workspace"),
    (["--scenario", "move", "--point", "1,0,3", "--to", "-1,0,3", "--speed", "0.1", "--duration", "30"],
     "--to: the straight path from [1.0, 0.0, 3.0] to [-1.0, 0.0, 3.0] leaves the workspace at [0.85"),
    (["--scenario", "move", "--to", "4.6,0,3.2", "--speed", "0.01", "--duration", "5"],
     "--duration: 5 s ends before the move arrives (11 s at 0.01 m/s"),
    (["--scenario", "move", "--to", "4.6,0,3.2", "--speed", "0.1", "--feedback-gain", "-1"],
     "--feedback-gain: capture.feedback_gain: must be >= 0, got -1.0"),
    (["--to", "4.6,0,3.2"], "--to: only with --scenario move"),
    (["--uav-mass", "-1"], "--uav-mass: uav.mass_kg: must be > 0, got -1.0"),
    (["--closing-speed", "0"], "--closing-speed: capture.closing_speed_mps: must be > 0, got 0.0"),
    (["--scenario", "hold", "--uav-mass", "20"], "--uav-mass: only with --scenario catch"),
    (["--uav-mass", "0.01"], "capture.coupling_dt_s: 0.001 s is longer than 0.2 sqrt(m / k)"),
    (["--duration", "0.1"], "--duration: 0.1 s ends before the hook crosses the rope"),
    (["--scenario", "impulse"], "--impulse: --scenario impulse needs an impulse"),
    (["--impulse", "1,2,3"], "--impulse: only with --scenario impulse"),
    (["--ctll", "-3"], "--ctll: must be a finite number >= 0, got -3"),
    (["--scenario", "impulse", "--impulse", "1,2,3", "--duration", "0.5"], "--duration: 0.5 s ends before the impulse"),
    # beyond 1/50 of the rod's faster period at the pose (about 2.6 Hz at the initial design)
    (["--scenario", "hold", "--set", "capture.coupling_dt_s=0.02"],
     "capture.coupling_dt_s: 0.02 s is longer than 0.02 of the period of the rod's faster mode"),
])
def test_capture_command_refuses_bad_options_before_any_work(capsys, tmp_path, argv, message):
    code, _, err = _cli(capsys, "capture", *argv, "--out", str(tmp_path / "cap"))
    assert code == 2 and err.startswith(f"aircdpr: error: {message}") and err.count("\n") == 1
    assert not (tmp_path / "cap").exists()


def test_capture_command_that_blows_up_writes_no_file(capsys, tmp_path, monkeypatch):
    real = dyn.capture_model  # the model the capture runs on (the run's setup builds it)
    monkeypatch.setattr(dyn.setup, "capture_model", lambda *a, **k: dataclasses.replace(real(*a, **k), axial_cfl=3.0,
                                                                                          cable_damping="per_segment"))
    code, _, err = _cli(capsys, "capture", "--scenario", "hold", "--duration", "0.1", "--out", str(tmp_path / "cap"))
    assert code == 1 and "capture: blew up at t = " in err and "no files written" in err
    assert not (tmp_path / "cap").exists()


# ------------------------------------------------------------------ the catch (issue 15, item 3)

DESIGN_P = np.array([4.6, 0.0, 3.1])  # Table 4's initial design, CTLL 1000 N


def _rope_vectors(r):
    """The rope's force on the UAV (n, 3) from the recorded tension and the recorded P and hook."""
    sep = r.uav_position_m - r.P_m
    d = np.linalg.norm(sep, axis=1, keepdims=True)
    return -r.rope_force_N[:, None] * np.divide(sep, d, out=np.zeros_like(sep), where=d > 0)


@pytest.fixture(scope="module")
def catch_default(paper):
    return dyn.run_capture(_capture(paper, settle_s=0.3), dyn.Catch(), point_m=DESIGN_P, ctll_N=1000.0, duration_s=1.2)


def test_catch_rope_impulse_balances_the_uavs_momentum_change(catch_default, paper):
    """Measured from the recorded series alone (trapezoidal impulse, finite-difference velocities):
    rope impulse + drag and weight impulse = m (v_end - v_approach)."""
    r = catch_default
    assert r.success and r.captured and r.capture_reason == ""
    assert r.engage_time_s == pytest.approx(paper.capture.catch_time_s, abs=r.coupling_dt_s)
    t, x, m = r.time_s, r.uav_position_m, r.uav_mass_kg
    v = np.gradient(x, t, axis=0)
    after = t >= r.engage_time_s
    F_rope = _rope_vectors(r)
    v_rel = v - np.asarray(paper.air.velocity_mps)
    drag = -0.5 * paper.air.density_kg_m3 * paper.uav.drag_area_m2 * np.linalg.norm(v_rel, axis=1)[:, None] * v_rel
    weight = np.array([0.0, 0.0, m * (1 - paper.uav.lift_fraction) * paper.gravity_mps2[2]])
    J_rope = np.trapezoid(F_rope[after], t[after], axis=0)
    J_load = np.trapezoid(drag[after], t[after], axis=0) + weight * (t[-1] - r.engage_time_s)
    dp = m * (v[-1] - np.array([paper.capture.closing_speed_mps, 0, 0]))
    assert np.linalg.norm(J_rope) > 100  # the rope did hold the UAV against its drag and weight
    # issue 15: 1 %; measured 6.2e-4 of |J_rope| = 235 N s (the explicit drag against the trapezoid)
    assert np.linalg.norm(J_rope + J_load - dp) < 3e-3 * np.linalg.norm(J_rope)
    # the run's own account agrees with this one
    np.testing.assert_allclose(r.rope_impulse_Ns, J_rope, atol=0.01 * np.linalg.norm(J_rope))
    np.testing.assert_allclose(r.uav_momentum_change_Ns, dp, atol=0.01 * np.linalg.norm(J_rope))
    # the rope pulls only in tension, and only beyond its slack
    d = np.linalg.norm(r.uav_position_m - r.P_m, axis=1)
    assert np.all(r.rope_force_N >= 0) and np.all(r.rope_force_N[d < paper.capture.rope_slack_m] == 0)
    assert np.all(r.rope_force_N[t < r.engage_time_s] == 0)


def test_catch_settles_towards_the_pose_holding_the_uavs_load(catch_default, paper):
    from aircdpr.kernels.load import uav_load_N, uav_model

    r = catch_default
    model = dyn.capture_model(paper)
    L0 = tension_distribution(DESIGN_P[None], 1000.0, model.robot).L0_m[0]
    L = float(np.linalg.norm(DESIGN_P))
    held = forward_statics(np.array([L]), L0[None], model.robot, cable_model="exact", load_N=uav_load_N(uav_model(paper)))
    assert held.converged[0]
    np.testing.assert_allclose(r.static_P_m, held.P_m[0], atol=1e-9)
    unloaded = _exact_pose(L, L0, model.robot).P_m[0]
    np.testing.assert_allclose(r.P_m[0], unloaded, atol=1e-9)  # released before the catch, unloaded
    # the UAV's drag and weight pull P aft and down: P swings about the held pose (1 s is two of
    # its periods, barely damped), its mean after the catch 2.7 mm from it, 40 mm from the start
    mean = r.P_m[r.time_s >= r.engage_time_s].mean(0)
    assert np.linalg.norm(mean - r.static_P_m) < 0.1 * np.linalg.norm(unloaded - r.static_P_m)
    assert np.linalg.norm(unloaded - r.static_P_m) > 0.03


def test_catch_over_the_tension_limit_is_reported(catch_default, paper):
    s = catch_default.summary()
    T_max = paper.tension_limit_N
    assert s["tension_limit_N"] == T_max
    assert s["over_tension_limit"] == (s["peak_tension_N"] > T_max)
    if s["over_tension_limit"]:
        assert s["tension_reason"].startswith(f"peak tension {s['peak_tension_N']:.1f} N on cable")
    low = dataclasses.replace(catch_default, tension_limit_N=0.5 * s["peak_tension_N"])
    assert low.summary()["over_tension_limit"] and "exceeds T_max" in low.summary()["tension_reason"]
    assert s["peak_rope_force_N"] == pytest.approx(catch_default.rope_force_N.max())
    assert s["captured"] is True and s["min_clearance_m"] == pytest.approx(catch_default.P_m[:, 2].min())


def test_the_default_catch_at_the_initial_design_is_bound_by_t_max(catch_default, paper):
    """Issue 22's review: the initial design's catch exceeds T_max (3118 N > 2580 N, the paper's breaking strength
    over its safety factor) and nothing else comes near: the tension margin binds, the run does not hold, and the
    UAV (its hook, 5 cm of rope below P) stays |PB| = 0.8 m from the cables' meeting point B less the rope's travel."""
    m = catch_default.margins
    assert m.binding_margin == "tension" and not m.holds
    assert m.value["tension"] == pytest.approx(paper.tension_limit_N - catch_default.summary()["peak_tension_N"])
    assert m.fraction["tension"] < 0 < min(f for k, f in m.fraction.items() if k not in ("tension", "ctll"))
    assert 0.6 < m.rod_distance_m <= paper.robot.pb_m + paper.capture.rope_slack_m + 0.01  # B is the rod's end too
    assert catch_default.summary()["binding_margin"] == "tension"


def test_catch_without_air_and_damping_conserves_energy(paper):
    """No airflow (no M_w, no drag on cables or UAV), no cable, rope or UAV damping: the total energy
    (cables from MoorDyn's node states -- kinetic, elastic, gravity net of buoyancy; rod; UAV; rope)
    is conserved, to 0.11 % of the largest energy the UAV exchanges (66 J; 0.073 J); and, separately,
    the cables' energy changes by the work they receive at B (0.027 J of 80 J moved)."""
    from aircdpr.kernels.rod import mu_factor

    p = paper.replace(**{"air.velocity_mps": [0.0, 0.0, 0.0]})
    model = dataclasses.replace(dyn.capture_model(p, settle_s=0.2), drag_normal=0.0, drag_axial=0.0,
                                cable_damping="per_segment", cable_damping_ratio=0.0)
    catch = dataclasses.replace(dyn.catch_model(p, closing_speed_mps=2.0), rope_damping_N_s_per_m=0.0)
    L0 = tension_distribution(DESIGN_P[None], 1000.0, model.robot).L0_m[0]
    L = float(np.linalg.norm(DESIGN_P))
    pose = _exact_pose(L, L0, model.robot)
    r = dyn.simulate(model, L0, L, pose.P_m[0], 1.0, [dyn.CaughtUav(catch), dyn.CableEnergy()], t_B_N=pose.t_B_N[0])
    assert r.success and r.captured
    t, P, x = r.time_s, r.P_m, r.uav_position_m
    g = model.gravity_mps2
    rod = model.robot.rod
    Pd, xd = np.gradient(P, t, axis=0), np.gradient(x, t, axis=0)
    E_rod = 0.5 * r.inertia_kg_m2 / L ** 2 * (Pd ** 2).sum(1) - mu_factor(L, rod) * P @ rod.weight_N
    m = catch.mass_kg
    after = t >= r.engage_time_s  # before it, thrust and lift hold the UAV in equilibrium
    E_uav = 0.5 * m * (xd ** 2).sum(1) - m * (1 - catch.lift_fraction) * g * x[:, 2] * after
    stretch = np.maximum(np.linalg.norm(x - P, axis=1) - catch.rope_slack_m, 0.0)
    E_rope = 0.5 * catch.rope_stiffness_N_per_m * stretch ** 2 * after  # engaged only after the crossing
    B = (L - model.robot.pb_m) * P / L
    F = r.cable_force_B_N
    W_B = np.concatenate([[0.0], np.cumsum(((F[1:] + F[:-1]) / 2 * np.diff(B, axis=0)).sum(1))])
    inner = slice(1, -1)  # central differences need both neighbours
    E = (E_rod + E_uav + E_rope + r.cable_energy_J)[inner][after[inner]]
    moved = max(np.ptp(E_uav[after]), np.ptp(E_rope), 0.5 * m * 2.0 ** 2)
    assert np.ptp(E_rope) > 5.0 and np.ptp(W_B) > 50.0  # the rope stretched, the cables worked
    assert np.ptp(E) < 0.005 * moved  # issue 15: 1 %; measured 0.073 J of 66 J, 0.11 %
    # the cables' energy (MoorDyn's states) changes by the work done on them at B (the coupling)
    assert np.ptp((r.cable_energy_J + W_B)[inner]) < 1e-3 * np.ptp(W_B)  # measured 0.027 J of 80 J
    # no drag: the rope's impulse (recorded series, trapezoid) and the weight's are the momentum change
    J_rope = np.trapezoid(_rope_vectors(r)[after], t[after], axis=0)
    J_weight = np.array([0, 0, m * (1 - catch.lift_fraction) * g]) * (t[-1] - r.engage_time_s)
    dp = m * (xd[-1] - [2.0, 0, 0])
    # issue 15: 1 %; measured 1.5e-3 of |J_rope| = 188 N s: the forces start at the first step after
    # the crossing, up to one step (0.2 N s of weight) after engage_time_s
    assert np.linalg.norm(J_rope + J_weight - dp) < 5e-3 * np.linalg.norm(J_rope)


@pytest.mark.parametrize("offset, caught, why", [
    ((0.29, 0.0), True, ""),
    ((0.31, 0.0), False, "lateral offset 0.31 m from P, outside the hook window +-0.3 m (mission.rope_span_m / 2)"),
    ((0.0, -0.17), False, "m from P, outside the hook window +-0.15 m (mission.hook_height_m / 2)"),
])
def test_a_hook_outside_the_window_is_not_captured(paper, offset, caught, why):
    r = dyn.run_capture(_capture(paper, settle_s=0.0), dyn.Catch(hook_offset_m=offset), point_m=DESIGN_P,
                        ctll_N=1000.0, duration_s=0.3)
    assert r.success and r.captured is caught
    assert why in r.capture_reason and (r.capture_reason == "") is caught
    if not caught:
        assert np.all(r.rope_force_N == 0)
        assert r.summary()["settle_time_s"] == 0.0  # nothing caught: P stays at the unloaded pose
        # the UAV flew on past P at the closing speed, in equilibrium
        np.testing.assert_allclose(np.diff(r.uav_position_m, axis=0) / r.coupling_dt_s,
                                   np.broadcast_to([1.0, 0, 0], (len(r.time_s) - 1, 3)), atol=1e-9)


def test_capture_command_catch_writes_the_rope_and_the_uav(capsys, tmp_path):
    out = tmp_path / "cap"
    # T_max = 12.9 kN / 20 = 645 N, below the held tensions (~1.4-2.1 kN): the run says so, and still writes
    code, stdout, err = _cli(capsys, "capture", "--duration", "0.4", "--uav-mass", "15", "--closing-speed", "1.5",
                             "--set", "capture.settle_s=0.1", "--set", "analysis.safety_factor=20.0",
                             "--out", str(out))
    assert code == 0, err
    d = json.loads((out / "capture.json").read_text())
    assert d["scenario"] == "catch" and d["captured"] is True and d["uav_mass_kg"] == 15.0
    for key in ("peak_rope_force_N", "rope_impulse_Ns", "uav_momentum_change_Ns", "peak_tension_N",
                "peak_tension_cable", "tension_limit_N", "over_tension_limit", "min_tension_N", "slack_time_s",
                "max_excursion_m", "min_clearance_m", "settle_time_s", "peak_winch_power_W"):
        assert key in d
    assert d["tension_limit_N"] == pytest.approx(645.0) and d["over_tension_limit"] is True
    assert d["tension_reason"].endswith("exceeds T_max = 645.0 N") and f"capture: {d['tension_reason']}" in err
    # the options are the run's parameters (issue 19, item 6: they pass the rules of their keys)
    assert d["parameters"]["capture"]["closing_speed_mps"] == 1.5 and d["parameters"]["uav"]["mass_kg"] == 15.0
    import xarray as xr
    with xr.open_dataset(out / "capture.nc", engine="h5netcdf") as ds:
        assert ds["rope_force_N"].dims == ("time_s",) and ds["uav_position_m"].dims == ("time_s", "axis")
        assert ds["rope_force_N"].attrs["units"] == "N" and ds.attrs["captured"] == 1
        assert float(ds["rope_force_N"].max()) == pytest.approx(d["peak_rope_force_N"])
        v0 = (ds["uav_position_m"].values[1] - ds["uav_position_m"].values[0]) / d["dt_s"]
        np.testing.assert_allclose(v0, [1.5, 0, 0], atol=1e-9)
    assert "captured True" in stdout


def test_catch_on_an_immovable_rod_is_the_closed_form_spring_impact(paper):
    """No air, no weight, no rope damping, a rod too heavy to move: the UAV runs free over the rope's
    slack and is thrown back by a linear spring: peak force v sqrt(k m), contact time pi sqrt(m / k),
    rebound at -v (measured: peak -3.6e-5, contact time 1.3 ms (a step) short of 99.3 ms, rebound
    1e-4 m/s slow of 2 m/s)."""
    p = paper.replace(**{"air.velocity_mps": [0.0, 0.0, 0.0]})
    model = dataclasses.replace(dyn.capture_model(p, settle_s=0.0), drag_normal=0.0, drag_axial=0.0)
    v = 2.0
    catch = dataclasses.replace(dyn.catch_model(p, closing_speed_mps=v), rope_damping_N_s_per_m=0.0,
                                lift_fraction=1.0)
    L0 = tension_distribution(DESIGN_P[None], 1000.0, model.robot).L0_m[0]
    L = float(np.linalg.norm(DESIGN_P))
    pose = _exact_pose(L, L0, model.robot)
    heavy = dataclasses.replace(model, rod_inertia_kg_m2=1e12)
    r = dyn.simulate(heavy, L0, L, pose.P_m[0], 0.4, [dyn.CaughtUav(catch)], t_B_N=pose.t_B_N[0])
    assert r.success and r.captured and np.abs(r.P_m - r.P_m[0]).max() < 1e-9
    k, m, dt = catch.rope_stiffness_N_per_m, catch.mass_kg, r.coupling_dt_s
    pulling = np.nonzero(r.rope_force_N > 0)[0]
    first = pulling[: np.argmax(np.diff(pulling) > 1)] if (np.diff(pulling) > 1).any() else pulling
    # the rope takes hold after the slack has run out at the closing speed
    assert r.time_s[first[0]] == pytest.approx(r.engage_time_s + catch.rope_slack_m / v, abs=1.5 * dt)
    assert r.rope_force_N[first].max() == pytest.approx(v * np.sqrt(k * m), rel=2e-4)
    assert len(first) * dt == pytest.approx(np.pi * np.sqrt(m / k), abs=1.5 * dt)
    after = r.time_s[first[-1]] + 2 * dt < r.time_s
    back = np.diff(r.uav_position_m[after][:5], axis=0) / dt
    np.testing.assert_allclose(back, np.broadcast_to([-v, 0, 0], back.shape), atol=5e-4)


# ------------------------------------------------------------------ the telescopic rod, control, the move (items 1, 2, 4)

def test_telescopic_rod_follows_its_command_at_the_rate_limit(paper):
    """A 2 cm step of the commanded |OP| at rod_speed_max_mps = 0.05 m/s: the length ramps at
    exactly 0.05 m/s (0.4 s) and stays; P stays on the rod, |P| = |OP|; B = (|OP| - |PB|) u moves
    MoorDyn's coupled point radially (the cables' end force changes)."""
    model, L0, L, pose = _initial_design(paper, settle_s=0.1)
    model = dataclasses.replace(model, rod_speed_max_mps=0.05, segments=4)
    r = dyn.simulate(model, L0, L, pose.P_m[0], 0.5, [dyn.RodLengthSchedule(lambda t: np.full(np.shape(t), L + 0.02))],
                     t_B_N=pose.t_B_N[0])
    assert r.success
    rate = np.diff(r.rod_length_series_m) / r.coupling_dt_s
    moving = r.time_s[:-1] < 0.4 - 1e-9
    np.testing.assert_allclose(rate[moving], 0.05, rtol=1e-9)
    np.testing.assert_allclose(r.rod_length_series_m[r.time_s >= 0.4 + 1e-9], L + 0.02, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(r.P_m, axis=1), r.rod_length_series_m, rtol=1e-12)
    assert np.linalg.norm(r.cable_force_B_N[-1] - r.cable_force_B_N[0]) > 10.0  # the cables felt B move out
    with pytest.raises(ValueError, match="^rod_length_command: "):
        dyn.simulate(model, L0, L, pose.P_m[0], 0.5, [dyn.RodLengthSchedule(lambda t: np.full(np.shape(t), 0.1))])


def test_telescopic_extension_settles_at_the_exact_pose_of_the_new_length(paper):
    """|OP| extended 2 cm in 1 s along a smooth command (raised-cosine speed) with the winches held:
    the rod swings 4 cm and settles on the forward-statics pose of the exact cable model for the new
    length (2-2.5 s: measured 1.8e-4 m at most, a 2 Hz ring-down still decaying; the rod-end tensions
    to 3.5e-4; a command with an acceleration step, a half-sine speed, leaves 2.3 mm)."""
    model, L0, L, pose = _initial_design(paper.replace(**FORMER))
    model = dataclasses.replace(model, segments=10)
    cmd = lambda t: L + 0.02 * (np.minimum(t, 1.0) - np.sin(2 * np.pi * np.minimum(t, 1.0)) / (2 * np.pi))  # noqa: E731
    r = dyn.simulate(model, L0, L, pose.P_m[0], 2.5, [dyn.RodLengthSchedule(cmd)], t_B_N=pose.t_B_N[0])
    assert r.success and r.rod_length_series_m[-1] == pytest.approx(L + 0.02, abs=1e-12)
    target = _exact_pose(L + 0.02, L0, model.robot, start_P=pose.P_m[0])
    assert np.linalg.norm(target.P_m[0] - pose.P_m[0]) > 0.04
    late = r.time_s >= 2.0
    assert np.linalg.norm(r.P_m[late] - target.P_m[0], axis=1).max() < 2.5e-4
    rel = np.abs(r.tension_B_N[late] / np.linalg.norm(target.t_B_N[0], axis=1) - 1)
    assert rel.max() < 1e-3


def test_straight_path_is_the_closed_form_raised_cosine():
    p, T = dyn.straight_path([0, 0, 0], [1, 0, 0], 0.1, 1e-3, 12000, 1.0)
    assert T == pytest.approx(11.0)  # D / V + one ramp
    v = np.diff(p[:, 0]) / 1e-3
    assert v.max() == pytest.approx(0.1, rel=1e-9)
    assert np.abs(np.diff(v) / 1e-3).max() == pytest.approx(np.pi * 0.1 / 2, rel=1e-4)  # V pi / (2 T_ramp)
    assert p[500, 0] == pytest.approx(0.05 * (0.5 - 1 / np.pi), abs=1e-12)  # mid-ramp distance
    np.testing.assert_allclose(p[11000:], np.broadcast_to([1, 0, 0], (1001, 3)), atol=1e-12)
    q, Tq = dyn.straight_path([0, 0, 0], [0, 0.05, 0], 0.1, 1e-3, 3000, 1.0)  # too short to cruise
    assert Tq == pytest.approx(2.0) and np.diff(q[:, 1]).max() / 1e-3 == pytest.approx(0.05, rel=1e-5)


def straight_cable_inverse(P, ctll: float, robot) -> np.ndarray:
    """The paper's inverse statics (Eq. 11 without the rod's loads) at points P (n, 3), solved here:
    straight cables from B = (|P| - |PB|) P / |P| to the anchors, the tensions tau >= CTLL of least
    norm whose moment about O normal to the rod vanishes (scipy's SLSQP finds which tensions sit at
    the CTLL; the others are then solved exactly on that face, and the optimality conditions are
    checked: multipliers >= 0 on the tensions at the CTLL), and L0 = |A_i B| / (1 + tau / EA).
    Returns L0 (n, 4) [m], exact to round-off."""
    from scipy.optimize import minimize
    assert robot.ctll_upper_N is None and ctll > 0
    out = []
    for p in np.atleast_2d(np.asarray(P, float)):
        L = np.linalg.norm(p)
        B = (L - robot.pb_m) * p / L
        d = robot.anchors_m - B
        chord = np.linalg.norm(d, axis=1)
        normal = np.linalg.svd(p[None])[2][1:]  # two orthonormal directions normal to the rod
        A = normal @ np.cross(B, d / chord[:, None]).T  # (2, 4) the moment of a unit tension, B pulled to A_i
        As = A / np.abs(A).max()
        res = minimize(lambda x: x @ x, np.full(4, 2.0), jac=lambda x: 2 * x, method="SLSQP", bounds=[(1.0, None)] * 4,
                       constraints=[{"type": "eq", "fun": lambda x: As @ x, "jac": lambda x: As}], options={"ftol": 1e-12})
        assert res.success, res.message
        free = res.x > 1.0 + 1e-6  # in units of the CTLL
        tau = np.full(4, float(ctll))
        tau[free] = np.linalg.lstsq(A[:, free], -A[:, ~free] @ tau[~free], rcond=None)[0]
        lam = np.linalg.lstsq(A[:, free].T, tau[free], rcond=None)[0]  # tau = A^T lam + mu, mu >= 0 at the CTLL
        assert np.all(tau >= ctll) and np.abs(A @ tau).max() < 1e-9 * ctll * np.abs(A).max()
        assert np.allclose(A[:, free].T @ lam, tau[free], rtol=1e-12) and np.all(A[:, ~free].T @ lam <= ctll * (1 + 1e-12))
        out.append(chord / (1.0 + tau / robot.cable.EA))
    return np.array(out)


def test_winch_controller_feeds_forward_the_inverse_and_keeps_the_winch_limits(paper):
    robot = dyn.capture_model(paper).robot
    path, _ = dyn.straight_path(DESIGN_P, DESIGN_P + [0, 0.3, 0.3], 0.2, 1e-3, 8000, 0.5)  # 2.6 s, then held
    ctl = dyn.WinchController(robot, path, 1000.0, 1e-3, 1.0, 2.0)
    ff = ctl.L0_ff_m
    L = np.array([ctl.step(k, path[k])[0] for k in range(8000)])
    np.testing.assert_allclose(L, ff[1:], rtol=0, atol=1e-9)  # within the limits: the feed-forward exactly
    # and the feed-forward is the inverse statics of the path, solved independently (every 0.4 s):
    # round-off only (measured 3e-15 m; 1e-12 m is 4e-8 N of tension at EA / |A_i B|)
    np.testing.assert_allclose(np.vstack([ff[:1], L])[::400], straight_cable_inverse(path[::400], 1000.0, robot),
                               rtol=0, atol=1e-12)
    slow = dyn.WinchController(robot, path, 1000.0, 1e-3, 0.05, 0.5)  # too slow for the path: it lags
    L = np.array([slow.step(k, path[k])[0] for k in range(8000)])
    v = np.diff(np.vstack([ff[0], L]), axis=0) / 1e-3
    assert np.abs(v).max() <= 0.05 * (1 + 1e-12) and np.abs(np.diff(v, axis=0) / 1e-3).max() <= 0.5 * (1 + 1e-6)
    assert np.abs(L[-1] - ff[-1]).max() < 1e-9  # and arrives (0.20 m at 0.05 m/s: 4.0 s, by 8 s)
    # the catch-up brakes as if the reference stood still; it still decelerates here: a small overshoot
    assert (L - ff.max(0)).max() < 4e-5 and (ff.min(0) - L).max() < 1e-9  # measured 2.6e-5 m, once
    with pytest.raises(ValueError, match="^path: the inverse statics fails"):
        dyn.WinchController(robot, [[4.6, 0, 3.1], [-6.0, -6.0, 0.0]], 1000.0, 1e-3, 1.0, 2.0)  # P_z = 0: no balance


def test_slow_move_ends_at_the_exact_pose_of_the_final_commands(paper):
    """A quasi-static move of 2.8 cm at 0.02 m/s (1 s raised-cosine ramps): the end-effector ends
    on the forward statics (exact cable model) of the final commands, |OP| and L0 read from the run:
    measured 7.4e-5 m at most over the last 0.5 s at 10 segments, 7.1e-5 at 20, 7.0e-5 at 40 (so not
    MoorDyn's discretisation, 1.1e-5 m in the hold at 20: the ramps' ring-down, still decaying);
    tensions to 3.6e-4 (3.5e-4 at 20 and 40). The feed-forward's own error is the inverse's: 0.12 m from the commanded point (the
    paper's inverse knows no rod loads; --compensated: 1.3 cm)."""
    to = DESIGN_P + [0.0, 0.02, 0.02]
    r = dyn.run_capture(_capture(paper, segments=10, settle_s=0.3), dyn.Move(to, 0.02), point_m=DESIGN_P,
                        ctll_N=1000.0, duration_s=3.5)
    assert r.success
    assert np.abs(r.reel_speed_mps).max() < paper.capture.winch_speed_max_mps
    np.testing.assert_allclose(r.reel_speed_mps[:-1], -np.diff(r.L0_m, axis=0) / r.coupling_dt_s, atol=1e-9)
    np.testing.assert_allclose(r.rod_length_series_m[-1], np.linalg.norm(to), rtol=1e-12)
    robot = dyn.capture_model(paper).robot
    fw = _exact_pose(r.rod_length_series_m[-1], r.L0_m[-1], robot, start_P=to)
    late = r.time_s >= 3.0
    assert np.linalg.norm(r.P_m[late] - fw.P_m[0], axis=1).max() < 1e-4
    assert np.abs(r.tension_B_N[-1] / np.linalg.norm(fw.t_B_N[0], axis=1) - 1).max() < 1e-3
    np.testing.assert_allclose(r.static_P_m, fw.P_m[0], atol=1e-9)  # the file's static pose is the same one
    s = r.summary()
    err = np.linalg.norm(r.P_m - r.P_command_m, axis=1)
    assert s["tracking_error_final_m"] == err[-1] and 0.11 < err[-1] < 0.13  # the uncompensated inverse's error
    assert s["reach_time_s"] is None  # never within 1 cm of --to: the static error, reported as such
    np.testing.assert_allclose(r.P_command_m[-1], to, atol=1e-12)


def test_a_move_faster_than_the_winches_keeps_their_limits():
    """The reel speed limit 0.005 m/s, below the feed-forward's 0.0148 m/s: the recorded reel
    speeds (MoorDyn's lengths read back) never exceed it nor the acceleration limit."""
    from aircdpr.ground.params import load_params
    params = load_params("paper", overrides={"capture.winch_speed_max_mps": 0.005, "capture.move_ramp_s": 0.2})
    r = dyn.run_capture(_capture(params, segments=4, settle_s=0.05), dyn.Move(DESIGN_P + [0.0, 0.005, 0.005], 0.02),
                        point_m=DESIGN_P, ctll_N=1000.0, duration_s=0.8)
    assert r.success
    v = -np.diff(r.L0_m, axis=0) / r.coupling_dt_s
    assert 0.005 * (1 - 1e-6) < np.abs(v).max() <= 0.005 * (1 + 1e-6)  # the limit bites and holds
    assert np.abs(np.diff(v, axis=0)).max() / r.coupling_dt_s <= params.capture.winch_accel_max_mps2 * (1 + 1e-3)


def test_capture_command_move_writes_the_tracking_figures(capsys, tmp_path):
    out = tmp_path / "cap"
    code, stdout, err = _cli(capsys, "capture", "--scenario", "move", "--point", "4.6,0,3.1", "--to", "4.6,0,3.095",
                             "--speed", "0.05", "--ctll", "1000", "--compensated", "--feedback-gain", "1",
                             "--duration", "0.4", "--segments", "4", "--set", "capture.settle_s=0.05",
                             "--set", "capture.move_ramp_s=0.05", "--out", str(out))
    assert code == 0, err
    d = json.loads((out / "capture.json").read_text())
    assert d["scenario"] == "move" and d["move_to_m"] == [4.6, 0.0, 3.095] and d["feedback_gain"] == 1.0
    assert d["compensated"] is True and d["move_speed_mps"] == 0.05
    import xarray as xr
    with xr.open_dataset(out / "capture.nc", engine="h5netcdf") as ds:
        err_t = np.linalg.norm(ds["P_m"].values - ds["P_command_m"].values, axis=1)
        assert d["tracking_error_max_m"] == pytest.approx(err_t.max(), rel=1e-12)
        assert d["tracking_error_final_m"] == pytest.approx(err_t[-1], rel=1e-12)
        np.testing.assert_allclose(ds["P_command_m"].values[-1], [4.6, 0.0, 3.095], atol=1e-12)
        power = (ds["tension_A_N"] * ds["reel_speed_mps"]).sum("cable").values
        assert d["peak_winch_power_W"] == pytest.approx(power.max(), rel=1e-12) and power.max() > 0  # reeling in
        rate = np.diff(ds["rod_length_series_m"].values) / d["dt_s"]  # the feedback corrects |OP| too
        assert 0 < np.abs(rate).max() <= 0.5 * (1 + 1e-9) and d["final_rod_length_m"] == ds["rod_length_series_m"].values[-1]
    assert d["reach_time_s"] is None or 0 <= d["reach_time_s"] <= 0.4
    assert "tracking error max" in stdout


def test_feedback_divides_the_static_error_by_one_plus_the_gain(paper):
    """A hold-like move (1 mm) on the load-aware inverse: the exact-model pose of the feed-forward
    lengths (``static_P_m``, the forward statics) is e0 = 12.5 mm off the command (its approximate
    cable model). Feedback g = 1 (T_d = 0.1 s) leaves e0 / (1 + g), the closed loop's static error,
    the plant's static response to the corrected lengths being the correction (checked here on the
    forward statics): measured 6.2758 mm against e0 / 2 = 6.2752 mm (1.1e-4), settled to 0.1 mm by
    0.62 s and to 1.0e-5 m over 1-1.5 s (without feedback P rings 1.4 mm peak to peak)."""
    from aircdpr.ground.params import load_params
    params = load_params("paper", overrides={"capture.move_ramp_s": 0.1})
    P, to = DESIGN_P, DESIGN_P + [0, 0, 0.001]
    r = dyn.run_capture(_capture(params, segments=6, settle_s=0.2), dyn.Move(to, 0.01, feedback_gain=1.0), point_m=P,
                        ctll_N=1000.0, duration_s=1.5, compensated=True)
    e1 = np.linalg.norm(r.P_command_m - r.P_m, axis=1)
    e0 = np.linalg.norm(r.static_P_m - to)
    assert r.summary()["feedback_gain"] == 1.0 and 0.012 < e0 < 0.013
    assert e1[-1] == pytest.approx(e0 / 2, rel=1e-3)
    assert np.ptp(e1[r.time_s >= 1.0]) < 3e-5  # settled, no ring-down left
    # the static truth behind it: lengths L0 + J d move the exact-model pose by d (measured to 3e-5 m of 1 cm)
    robot = dyn.capture_model(paper).robot
    c = dyn.WinchController(robot, np.array([P, P]), 1000.0, 1e-3, 1.0, 2.0, gain=1.0, compensated=True)
    L = float(np.linalg.norm(P))
    base = _exact_pose(L, c.L0_ff_m[0], robot, start_P=P)
    d = np.array([0.0, 0.01, 0.0])
    moved = _exact_pose(L, c.L0_ff_m[0] + c.jacobian[0] @ d, robot, start_P=P)
    assert np.linalg.norm(moved.P_m[0] - base.P_m[0] - d) < 1e-4


# ------------------------------------------------------------------ sweeps of the catch (issue 15, item 5)

CAPTURE_SWEEP = '''preset = "paper"
[vary]
"uav.mass_kg" = [10.0, 30.0]
[fixed]
"analysis.power_kinematics" = "b_with_p"
[compute]
ctll_step_N = 500.0
[capture]
duration_s = 0.5
segments = 4
settle_s = 0.05
'''


def test_a_sweep_with_a_capture_table_runs_a_catch_per_case_on_dask(tmp_path, paper):
    """Two UAV masses, a 0.5 s catch each on an in-process Dask cluster: sweep.nc's capture
    metrics are those of the same catch run directly, and the heavier UAV pulls the rope harder."""
    from distributed import Client, LocalCluster

    from aircdpr.ground.params import load_params
    from aircdpr.analyses.sweep import CAPTURE_METRICS, collect, load_sweep, run_sweep
    f = tmp_path / "cap.toml"
    f.write_text(CAPTURE_SWEEP)
    spec = load_sweep(f)
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address="127.0.0.1:0",
                           scheduler_kwargs={"dashboard": False})
    client = Client(cluster, set_as_default=False)
    try:
        stats = run_sweep(spec, tmp_path / "o", client=client)
    finally:
        client.close()
        cluster.close()
    assert stats["computed"] == 2 and stats["failed"] == 0
    results, ds = collect(spec, tmp_path / "o")
    assert set(CAPTURE_METRICS) <= set(ds.data_vars) and ds["peak_rope_force_N"].attrs["units"] == "N"
    assert ds["captured"].values.tolist() == [1.0, 1.0]
    direct = dyn.run_capture(_capture(load_params("paper", overrides={"uav.mass_kg": 30.0}), segments=4, settle_s=0.05),
                             "catch", point_m=paper.design.reference_center_m, ctll_N=paper.design.reference_ctll_N,
                             duration_s=0.5).summary()
    heavy = ds.sel(uav_mass_kg=30.0)
    for k in ("peak_rope_force_N", "peak_tension_N", "max_excursion_m"):
        assert float(heavy[k]) == pytest.approx(direct[k], rel=1e-12)
    assert float(heavy["peak_rope_force_N"]) > float(ds.sel(uav_mass_kg=10.0)["peak_rope_force_N"])
    assert results[1]["result"]["capture_ctll_N"] == paper.design.reference_ctll_N


@pytest.mark.parametrize("table, needle", [
    ("duration_s = 0.1", "capture.duration_s: 0.1 s ends before the hook crosses the rope"),
    ("segments = 1", "capture.segments: must be >= 2, got 1"),
    ('at = "somewhere"', 'capture.at: must be "reference" or "optimum", got "somewhere"'),
    ("duration = 1.0", "capture.duration: unknown key"),
    ("duration_s = true", "capture.duration_s: must be a number, got true"),
])
def test_a_bad_capture_table_is_refused_before_work(tmp_path, table, needle):
    from aircdpr.analyses.sweep import SweepError, load_sweep
    f = tmp_path / "bad.toml"
    f.write_text(CAPTURE_SWEEP.split("[capture]")[0] + "[capture]\n" + table + "\n")
    with pytest.raises(SweepError, match=needle.replace("(", r"\(").replace(".", r"\.")):
        load_sweep(f)


def test_cable_node_snapshots_run_from_the_anchors_to_b(hold_c1, paper):
    """The kept cable shapes (MoorDyn's nodes, mapped to the body frame): node 0 on each anchor A_i,
    the last node on B = (|OP| - |PB|) P/|P| at that sample, the segments as long as the cable's
    stretched length / segments on average, and the snapshots spread over the whole run."""
    r = hold_c1
    k = r.node_sample_index
    assert k[0] == 0 and k[-1] == len(r.time_s) - 1 and len(k) == min(dyn.NODE_SNAPSHOTS, len(r.time_s))
    nodes = r.cable_nodes_m
    np.testing.assert_allclose(nodes[:, :, 0, :], np.broadcast_to(paper.robot.anchors(), nodes[:, :, 0, :].shape),
                               atol=1e-9)
    P = r.P_m[k]
    B = (np.linalg.norm(P, axis=-1, keepdims=True) - paper.robot.pb_m) * P / np.linalg.norm(P, axis=-1, keepdims=True)
    np.testing.assert_allclose(nodes[:, :, -1, :], np.broadcast_to(B[:, None, :], nodes[:, :, -1, :].shape), atol=1e-9)
    seg = np.linalg.norm(np.diff(nodes, axis=2), axis=-1).sum(-1)  # (snapshots, 4) the cables' stretched length
    EA = paper.cable.EA
    assert np.all(seg > r.L0_m[k]) and np.all(seg < r.L0_m[k] * (1 + 2 * r.tension_A_N[k].max() / EA))
    assert r.nodes_at(len(r.time_s) // 2).shape == (4, r.segments + 1, 3)


# ------------------------------------------------------------------ track: the mission tracker's command (item 2)

SHORT_MISSION = {"mission.start_distance_m": 2.0}  # the UAV starts 2 m behind: a path of ~1.8 s, not ~30 s


def test_track_winches_feed_forward_the_inverse_statics_of_the_missions_command(paper):
    from aircdpr.analyses import mission as ms
    # winch acceleration raised so that no limit bites: the lengths are then the feed-forward itself
    p = paper.replace(**SHORT_MISSION, **{"capture.winch_accel_max_mps2": 100.0})
    design = ms.recovery_design(p, DESIGN_P, 1000.0, label="initial")
    scenario = ms.scenario_from_params(p)
    # the truth from the mission's own recorded trace (run_seeds(0, 1)[0] is `mission --seed 0`'s recorded run)
    rec = ms.simulate_runs(design, scenario, ms.run_seeds(0, 1), record=True)
    t = np.concatenate([[0.0], rec.trace.t_s])
    cmd = np.concatenate([DESIGN_P[None], rec.trace.commanded_m[:, 0]])
    first = int(np.argmax(np.any(cmd != DESIGN_P, axis=1)))  # the first frame the command has moved
    t0, t_cross = t[first - 1], rec.capture_time_s[0]
    path = ms.commanded_path(design, scenario, 0)
    assert path.success and path.outcome == rec.outcome[0] and path.run_seed == ms.run_seeds(0, 1)[0]
    assert path.start_time_s == t0 and path.duration_s == pytest.approx(t_cross - t0, abs=1e-12)
    r = dyn.run_capture(_capture(p, segments=4, settle_s=0.1), dyn.Track((path.t_s, path.P_m)), point_m=DESIGN_P,
                        ctll_N=1000.0, duration_s=2.0)
    assert r.success, r.reason
    tm = np.minimum(r.time_s + t0, t_cross)  # the command after the settle, held from the crossing on
    P_cmd = np.stack([np.interp(tm, t, cmd[:, i]) for i in range(3)], axis=-1)
    np.testing.assert_allclose(r.P_command_m, P_cmd, rtol=0, atol=1e-12)
    assert np.ptp(P_cmd, axis=0).max() > 0.1  # the tracker really moved the command
    # the winches' lengths (read back from MoorDyn) are the inverse statics of the command, solved
    # independently here every 0.1 s: round-off only (measured 3e-15 m)
    robot = dyn.capture_model(p, segments=4).robot
    np.testing.assert_allclose(r.L0_m[::100], straight_cable_inverse(P_cmd[::100], 1000.0, robot), rtol=0, atol=1e-12)
    assert np.ptp(r.L0_m, axis=0).max() > 0.05
    v = np.diff(r.L0_m, axis=0) / r.coupling_dt_s  # no winch limit was hit
    assert np.abs(v).max() < p.capture.winch_speed_max_mps
    assert np.abs(np.diff(v, axis=0)).max() / r.coupling_dt_s < 100.0
    s = r.summary()
    err = np.linalg.norm(r.P_m - P_cmd, axis=1)
    assert s["tracking_error_max_m"] == err.max() and s["tracking_error_final_m"] == err[-1]


def test_track_command_is_deterministic_in_its_seed(capsys, tmp_path):
    import xarray as xr
    runs = []
    for name in ("a", "b"):
        code, stdout, err = _cli(capsys, "capture", "--scenario", "track", "--seed", "3", "--duration", "2",
                                 "--segments", "4", "--set", "mission.start_distance_m=2.0",
                                 "--set", "capture.settle_s=0.05", "--out", str(tmp_path / name))
        assert code == 0, err
        d = json.loads((tmp_path / name / "capture.json").read_text())
        with xr.open_dataset(tmp_path / name / "capture.nc", engine="h5netcdf") as ds:
            runs.append((d, ds["P_m"].values.copy(), ds["L0_m"].values.copy()))
    (a, Pa, La), (b, Pb, Lb) = runs
    np.testing.assert_array_equal(Pa, Pb)
    np.testing.assert_array_equal(La, Lb)
    skip = {"wall_time_s", "moordyn_time_s", "files", "parameters"}
    assert {k: v for k, v in a.items() if k not in skip} == {k: v for k, v in b.items() if k not in skip}
    assert a["mission_seed"] == 3 and a["mission_outcome"] in ("captured", "missed_lateral", "missed_vertical",
                                                                "outside_interception_space", "not_acquired")
    assert 0 < a["mission_path_duration_s"] <= 2 and a["scenario"] == "track"
    from aircdpr.analyses import mission as ms
    assert a["mission_run_seed"] == int(ms.run_seeds(3, 1)[0])
    assert f"mission --seed 3 ({a['mission_outcome']}" in stdout


@pytest.mark.parametrize("argv, message", [
    (["--seed", "-1"], "--seed: must be a whole number from 0 to 9223372036854775807, got -1"),
    (["--seed", "1.5"], "Invalid value for '--seed'"),
    (["--seed", "true"], "Invalid value for '--seed'"),
    (["--scenario", "hold", "--seed", "1"], "--seed: only with --scenario track (got --scenario hold)"),
    (["--duration", "1"], "--duration: 1 s is shorter than the mission's commanded path (1.73 s, --seed 0)"),
    (["--point", "4.6,0,2.5"], "--seed: the commanded path leaves the workspace at [4.6, 0.002"),
])
def test_track_command_refuses_bad_input_before_any_run(capsys, tmp_path, argv, message):
    code, _, err = _cli(capsys, "capture", "--scenario", "track", *argv, "--set", "mission.start_distance_m=2.0",
                        "--segments", "4", "--out", str(tmp_path / "cap"))
    assert code == 2 and err.startswith(f"aircdpr: error: {message}") and err.count("\n") == 1, err
    assert not (tmp_path / "cap").exists()

