"""Choosing the cable engine (issue 23, item 4): ``capture.engine``, ``run_capture(engine=...)``, ``aircdpr
capture --engine``, a sweep's ``[capture] engine``; the engine recorded in every output. And the pieces the
compiled quasi-static engine rests on, against independent code paths: the compiled right-hand side of the exact
cable model against the numpy one (:func:`aircdpr.kernels.cable._exact_rhs`), the per-point CTLL of the inverse
statics against one call per point, a point taken out of a batched forward statics against the batch's row."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from aircdpr.analyses import dynamics as dyn
from aircdpr.analyses.dynamics.quasi_static_engine import QuasiStaticEngine
from aircdpr.app.cli import app
from aircdpr.kernels.cable import _exact_rhs, cable_env
from aircdpr.kernels.statics import forward_statics, robot_model, tension_distribution

P_DESIGN = [4.6, 0.0, 3.1]  # Table 4's initial design


def test_compiled_rhs_is_the_numpy_rhs(paper):
    """cable_rk's scalar right-hand side (the compiled integrator's) against _exact_rhs's whole-array one, real
    tensions and complex-step ones (imaginary parts 1e-30 N: the derivative's carrier), also a tension along
    the airflow (no normal flow) and one across it: the same algebra, so equal to rounding (measured 2e-16)."""
    from aircdpr.kernels import cable_rk
    env = cable_env(paper)
    rng = np.random.default_rng(5)
    T = np.concatenate([rng.normal(size=(3, 200)) * 800.0, [[-500.0, 0.0], [0.0, 300.0], [0.0, 0.0]]], axis=1)
    for Tc in (T.astype(complex), T + 1e-30j * rng.normal(size=T.shape)):
        q_ref, dr_ref = _exact_rhs(Tc, env)
        q, dr = cable_rk.rhs_columns(np.ascontiguousarray(Tc), env.wind, env.weight, env.kn, env.kt, env.EA)
        np.testing.assert_allclose(q.real, np.real(q_ref), rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(dr.real, np.real(dr_ref), rtol=1e-13, atol=1e-15)
        scale = np.abs(np.imag(q_ref)).max()
        if scale > 0:  # the complex step's parts: the derivative, to rounding of its own size
            np.testing.assert_allclose(q.imag, np.imag(q_ref), rtol=1e-12, atol=1e-12 * scale)


def test_per_point_ctll_is_one_inverse_statics_per_point(paper):
    """tension_distribution with a CTLL per point: each row is the scalar call's at that point and CTLL, exactly
    (the same closed-form face enumeration, row by row)."""
    robot = robot_model(paper)
    P = np.array([P_DESIGN, [4.8, 0.0, 2.5], [4.2, 0.3, 3.3]])
    ctll = np.array([0.0, 600.0, 1500.0])
    many = tension_distribution(P, ctll, robot)
    for j in range(3):
        one = tension_distribution(P[j:j + 1], float(ctll[j]), robot)
        assert np.array_equal(many.tau_N[j], one.tau_N[0]) and np.array_equal(many.L0_m[j], one.L0_m[0])
        assert many.feasible[j] == one.feasible[0] and many.reasons[j] == one.reasons[0]
    with pytest.raises(ValueError, match="^ctll_N: expected 3 finite CTLLs"):
        tension_distribution(P, np.array([0.0, -1.0, 5.0]), robot)


def test_a_point_taken_out_of_a_forward_statics_is_its_row(paper):
    """ForwardResult.take(i): every per-point array at row i (its compliance too), the rest as it was."""
    robot = robot_model(paper)
    P = np.array([P_DESIGN, [4.8, 0.0, 2.5]])
    L0 = tension_distribution(P, 1000.0, robot).L0_m
    fw = forward_statics(np.linalg.norm(P, axis=1), L0, robot, start_P=P, cable_model="exact")
    one = fw.take(1)
    assert one.P_m.shape == (1, 3) and np.array_equal(one.P_m[0], fw.P_m[1])
    assert np.array_equal(one.t_B_N[0], fw.t_B_N[1]) and one.converged.tolist() == [True]
    assert np.array_equal(one.compliance.stiffness_N_per_m[0], fw.compliance.stiffness_N_per_m[1])


def test_the_engine_is_chosen_by_name_by_the_parameters_or_by_a_factory(paper):
    """A name runs that engine (the quasi-static one's catch: the compiled batch of one run, the same run as the
    generic loop on the class: tests/test_batch.py), None takes ``capture.engine``, an unknown name is refused;
    the result records the engine's name."""
    qs = paper.replace(**{"capture.engine": "quasi-static"})
    by_name = dyn.run_capture(paper, dyn.Catch(), point_m=P_DESIGN, ctll_N=1000.0, duration_s=0.5, engine="quasi-static")
    by_params = dyn.run_capture(qs, dyn.Catch(), point_m=P_DESIGN, ctll_N=1000.0, duration_s=0.5)
    by_class = dyn.run_capture(paper, dyn.Catch(), point_m=P_DESIGN, ctll_N=1000.0, duration_s=0.5,
                               engine=QuasiStaticEngine)
    assert by_name.engine == by_params.engine == by_class.engine == "quasi-static"
    assert by_name.summary()["engine"] == "quasi-static" and by_name.to_xarray().attrs["engine"] == "quasi-static"
    np.testing.assert_array_equal(by_name.P_m, by_params.P_m)  # the same path
    np.testing.assert_allclose(by_name.P_m, by_class.P_m, rtol=0, atol=1e-9)  # rounding (tests/test_batch.py)
    with pytest.raises(ValueError, match=r"^engine: unknown 'lumped' \(moordyn\|quasi-static\)"):
        dyn.run_capture(paper, dyn.Catch(), duration_s=0.5, engine="lumped")
    assert paper.capture.engine == "moordyn"  # the default: the reference
    gusty = qs.replace(**{"carrier.gust_amplitude_mps": 3.0})
    with pytest.raises(ValueError, match="^engine: the quasi-static engine holds the steady airflow only"):
        dyn.prepare_capture(gusty, dyn.Catch(), duration_s=0.5)  # before any work


def test_capture_command_takes_the_engine_and_records_it(tmp_path):
    """--engine quasi-static runs the catch on it and capture.json says so; with a gust it is refused (exit 2,
    the option named, no folder); an unknown engine too."""
    runner = CliRunner()
    out = tmp_path / "qs"
    r = runner.invoke(app, ["capture", "--engine", "quasi-static", "--duration", "1", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "quasi-static engine" in r.output
    summary = json.loads((out / "capture.json").read_text())
    assert summary["engine"] == "quasi-static" and summary["cable_engine"] == QuasiStaticEngine.description
    for argv, what in ((["--gust", "3,20"], "--engine: the quasi-static engine holds the steady airflow only"),
                       ([], "--engine: capture.engine: must be one of 'moordyn' or 'quasi-static'")):
        bad = tmp_path / "bad"
        engine = "quasi-static" if argv else "lumped"
        r = runner.invoke(app, ["capture", "--engine", engine, "--duration", "1", "--out", str(bad)] + argv)
        assert r.exit_code == 2 and what in r.output, r.output
        assert not bad.exists()
