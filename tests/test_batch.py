"""Catches batched over runs (issue 23, item 2): each run of a batch is the same run alone on the
QuasiStaticEngine (the single-run loop, an independent code path: scalar actors, one engine per run), a
failing run is flagged with its reason while the others go on, and what is not batched is refused.

Truth: :func:`aircdpr.analyses.dynamics.run_capture` with ``engine=QuasiStaticEngine`` per run. The batch
does the same operations in the same order on arrays, so the two differ by rounding only: the batched
reductions (sums and dot products over runs' axes) and the cables' initial Newton solved for all runs at
once, ~1e-16 relative per step, grown by the dynamics over the run (measured below)."""

import dataclasses

import numpy as np
import pytest

from aircdpr.analyses import dynamics as dyn
from aircdpr.analyses.dynamics import quasi_static_engine as qse
from aircdpr.analyses.dynamics.batch import CatchRun, run_catches
from aircdpr.analyses.dynamics.quasi_static_engine import QuasiStaticEngine
from aircdpr.kernels.load import uav_model

P_DESIGN = [4.6, 0.0, 3.1]  # Table 4's initial design
C1 = [4.8, 0.0, 2.5]  # tests/test_dynamics.py's hold point
DURATION_S = 1.5  # the first rope peaks and the rod's first swings (the catch at 0.2 s, the ~2 Hz mode)


def _runs(paper):
    heavy = dataclasses.replace(uav_model(paper), mass_kg=40.0)
    return [CatchRun(dyn.Catch(), P_DESIGN, 1000.0),  # the default catch
            # a heavier UAV, faster, its hook off P laterally (it slides along the rope), another point and CTLL
            CatchRun(dyn.Catch(uav=heavy, closing_speed_mps=3.0, hook_offset_m=(0.2, 0.05)), C1, 600.0),
            # a miss: the hook 0.25 m below P, outside the +-0.15 m hook window
            CatchRun(dyn.Catch(closing_speed_mps=1.0, hook_offset_m=(0.0, 0.25)), P_DESIGN, 800.0)]


def _alone(paper, run):
    return dyn.run_capture(paper, run.scenario, point_m=run.point_m, ctll_N=run.ctll_N, duration_s=DURATION_S,
                           engine=QuasiStaticEngine)


def _same(b, s, rtol=1e-9):
    """A batch's run ``b`` against the run alone ``s``: the series to rounding. Measured (3 runs, 1.5 s):
    P within 5e-14 m, tensions and the rope force within 1e-9 N (~1e-12 relative); the bounds leave the
    rounding room to grow over other runs, far below any physical effect (the engine's own 0.5 N)."""
    assert (b.success, b.reason) == (s.success, s.reason)
    assert b.time_s.shape == s.time_s.shape
    np.testing.assert_allclose(b.P_m, s.P_m, rtol=0, atol=1e-9)  # the brief's 1e-9 m
    for name in ("tension_A_N", "tension_B_N", "cable_force_B_N", "L0_m"):
        np.testing.assert_allclose(getattr(b, name), getattr(s, name), rtol=rtol, atol=rtol * 1e3)
    np.testing.assert_allclose(b.cable_nodes_m, s.cable_nodes_m, rtol=0, atol=1e-9)
    cb, cs = b.catch, s.catch
    assert (cb.captured, cb.capture_reason) == (cs.captured, cs.capture_reason)
    assert (cb.engage_time_s is None) == (cs.engage_time_s is None)
    if cs.engage_time_s is not None:
        assert cb.engage_time_s == pytest.approx(cs.engage_time_s, abs=1e-12)
    np.testing.assert_allclose(cb.rope_force_N, cs.rope_force_N, rtol=rtol, atol=rtol * 1e3)
    np.testing.assert_allclose(cb.uav_position_m, cs.uav_position_m, rtol=0, atol=1e-9)
    for name in ("uav_energy_J", "rope_rod_work_J", "hook_along_rope_m", "uav_drag_N", "uav_thrust_N"):
        np.testing.assert_allclose(getattr(cb, name), getattr(cs, name), rtol=rtol, atol=rtol * 1e3)
    qb, qs = b.summary(), s.summary()
    for key in ("peak_tension_N", "peak_rope_force_N", "max_excursion_m", "energy_residual_J"):
        assert (qb[key] is None) == (qs[key] is None)  # a miss has no energy budget
        if qs[key] is not None:
            assert qb[key] == pytest.approx(qs[key], rel=rtol, abs=1e-9)


def test_a_batch_is_each_run_alone(paper):
    """Three different catches in one call: each is its run alone (the default catch, a heavy fast UAV with a
    sliding hook at another point and CTLL, and a miss)."""
    runs = _runs(paper)
    batch = run_catches(paper, runs, duration_s=DURATION_S)
    assert [r.catch.captured for r in batch] == [True, True, False]
    for b, run in zip(batch, runs):
        assert b.cable_engine == QuasiStaticEngine.description and b.scenario == "catch"
        _same(b, _alone(paper, run))


def test_a_failing_run_is_flagged_and_the_others_go_on(paper, monkeypatch):
    """The second run's cables are made unresolvable at its next re-anchoring (their step count set beyond the
    exact kernel's limit, which is how a cable gone slack shows: kernels.cable._MAX_STEPS): that run ends there
    with the single loop's reason, its series up to it those of the run alone; the other two are unaffected
    (the same as alone)."""
    runs = _runs(paper)
    alone = [_alone(paper, r) for r in runs]
    real = qse.QuasiStaticCables.__init__

    def slack_second(self, *args, **kwargs):
        real(self, *args, **kwargs)
        if len(self.L0) == len(runs):  # the batch's cables, not a run alone's
            self.n_steps[1] = 10**6
            self.cache[6][1] = 0  # and no former anchor to fall back on

    monkeypatch.setattr(qse.QuasiStaticCables, "__init__", slack_second)
    batch = run_catches(paper, runs, duration_s=DURATION_S)
    monkeypatch.undo()
    bad = batch[1]
    assert not bad.success
    assert bad.reason.startswith("blew up at t = ") and "a cable went slack" in bad.reason
    k = bad.time_s.size
    assert 1 < k < alone[1].time_s.size
    np.testing.assert_allclose(bad.P_m, alone[1].P_m[:k], rtol=0, atol=1e-9)
    np.testing.assert_allclose(bad.catch.rope_force_N, alone[1].catch.rope_force_N[:k], rtol=1e-9, atol=1e-6)
    for i in (0, 2):
        _same(batch[i], alone[i])


def test_what_is_not_batched_is_refused(paper):
    with pytest.raises(ValueError, match=r"^uav.model: 'rigid'"):
        run_catches(paper.replace(**{"uav.model": "rigid"}), [CatchRun()], duration_s=0.5)
    with pytest.raises(ValueError, match="^scenario: "):
        run_catches(paper, [CatchRun(dyn.Hold())], duration_s=0.5)
    with pytest.raises(ValueError, match="^engine: the quasi-static engine holds the steady airflow only"):
        run_catches(paper.replace(**{"carrier.gust_amplitude_mps": 2.0}), [CatchRun()], duration_s=0.5)
    with pytest.raises(ValueError, match="^chunk_runs: "):
        run_catches(paper, [CatchRun()], duration_s=0.5, chunk_runs=0)
