import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from aircdpr.cli import main
from aircdpr.report import reference_sweep
from aircdpr.workspace import (cable_speeds, evaluate_points, in_workspace, interception_centers,
                               interception_metrics, interception_space, workspace_grid, workspace_map)


@pytest.fixture(scope="module")
def grid(paper):
    return workspace_grid(paper)


def _mirror_index(P):
    key = {tuple(np.round(x, 6)): i for i, x in enumerate(P)}
    return np.array([key[tuple(np.round(x * [1, -1, 1], 6))] for x in P])


def test_grid_and_interception_centres(paper, grid):
    assert grid.shape == (1368, 3)
    assert in_workspace(grid, paper).all()
    C = interception_centers(paper, grid)
    assert C.shape == (432, 3)
    for c in ([4.6, 0, 3.1], [-3.4, 0, 4.3]):
        assert np.any(np.all(np.isclose(C, c), 1))
        pts = interception_space(c, paper)
        assert pts.shape == (24, 3) and in_workspace(pts, paper).all()
    with pytest.raises(ValueError, match="center"):
        interception_space([6.0, 0, 3.1], paper)


@pytest.mark.parametrize("center, ctll, E, P_paper", [((4.6, 0, 3.1), 1000.0, 0.124, 389.0),
                                                     ((-3.4, 0, 4.3), 500.0, 0.021, 146.5)])
def test_paper_error_and_power_at_table4_designs(paper, center, ctll, E, P_paper):
    pts = interception_space(center, paper)
    exact = evaluate_points(pts, ctll, paper)
    assert exact.valid.all()
    tolE = 0.03 if ctll == 1000 else 0.05
    assert exact.error_m.mean() == pytest.approx(E, rel=tolE)
    assert exact.power_W.mean() == pytest.approx(P_paper, rel=0.05)
    paper_kin = evaluate_points(pts, ctll, paper, kinematics="b_with_p")
    assert paper_kin.power_W.mean() == pytest.approx(P_paper, rel=0.01)
    # the exact kinematics of B give a few per cent less than "B moves with P"
    assert 0.95 < exact.power_W.mean() / paper_kin.power_W.mean() < 0.99


def test_error_plateaus_at_reference_points(paper):
    sweep = reference_sweep(paper)
    assert {k: v["plateau_ctll_N"] for k, v in sweep.items()} == {"C1": 300.0, "C2": 200.0, "C3": 1200.0}
    for d in sweep.values():
        assert d["converged"].all()
        assert d["error_m"][0] > d["error_m"][-1]


def test_maps_symmetric_in_y_and_never_silently_nan(paper, grid):
    mi = _mirror_index(grid)
    for r in workspace_map(paper, [0.0, 100.0, 200.0, 1500.0], grid=grid):
        assert r.valid.all()
        assert np.abs(r.error_m - r.error_m[mi]).max() < 1e-9
        assert np.abs(r.power_W - r.power_W[mi]).max() < 1e-9 * r.power_W.max()
        assert np.isnan(r.error_m).sum() == (~r.valid).sum()


def test_error_falls_and_power_rises_with_ctll(paper, grid):
    lo, hi = workspace_map(paper, [0.0, 1500.0], grid=grid)
    assert np.mean(hi.error_m) < np.mean(lo.error_m)
    assert np.mean(hi.power_W) > 2 * np.mean(lo.power_W)


def test_cable_speeds_are_finite_differences_of_cable_lengths(paper, grid):
    """Both kinematics against a central difference of the cable lengths |A_i B| along the tuning
    motion v_P = 0.1 m/s in x, y, z, with B and the anchors written out here: ``exact`` moves P
    (B stays on the rod, |PB| before P), ``b_with_p`` translates B with P."""
    P = grid[::97]
    pb, v = paper.robot.pb_m, paper.analysis.tuning_speed_mps
    a, b = paper.robot.span_x_m / 2, paper.robot.span_y_m / 2
    A = np.array([[a, b, 0], [a, -b, 0], [-a, -b, 0], [-a, b, 0]])

    def lengths_exact(Q):
        n = np.linalg.norm(Q, axis=1, keepdims=True)
        return np.linalg.norm(Q * (1 - pb / n) - A[:, None, :], axis=-1).T  # (N, 4)

    def lengths_b_with_p(shift):
        n = np.linalg.norm(P, axis=1, keepdims=True)
        return np.linalg.norm(P * (1 - pb / n) + shift - A[:, None, :], axis=-1).T

    h = 1e-5
    for j, d in enumerate(np.eye(3)):
        fd_exact = (lengths_exact(P + h * d) - lengths_exact(P - h * d)) / (2 * h) * v
        fd_b = (lengths_b_with_p(h * d) - lengths_b_with_p(-h * d)) / (2 * h) * v
        np.testing.assert_allclose(cable_speeds(P, paper, "exact")[:, j, :], fd_exact, rtol=1e-7, atol=1e-10)
        np.testing.assert_allclose(cable_speeds(P, paper, "b_with_p")[:, j, :], fd_b, rtol=1e-7, atol=1e-10)
    # the two readings differ (B does not move like P): by ~|PB|/|P| of the transverse motion
    assert np.abs(cable_speeds(P, paper, "exact") - cable_speeds(P, paper, "b_with_p")).max() > 1e-3 * v


def test_interception_metrics_are_means_over_24_points(paper, grid):
    r = evaluate_points(grid, 800.0, paper)
    C = interception_centers(paper, grid)
    E, Pw, ok = interception_metrics(r, C, paper)
    assert ok.all()
    k = 17
    pts = interception_space(C[k], paper)
    direct = evaluate_points(pts, 800.0, paper)
    assert E[k] == pytest.approx(direct.error_m.mean(), rel=1e-9)
    assert Pw[k] == pytest.approx(direct.power_W.mean(), rel=1e-9)


def test_map_cli_writes_csv_netcdf_and_figures(tmp_path, capsys):
    assert main(["map", "--ctll", "0", "--ctll", "1000", "--out", str(tmp_path)]) == 0
    df = pd.read_csv(tmp_path / "map.csv", keep_default_na=False)
    assert list(df.columns) == ["x_m", "y_m", "z_m", "ctll_N", "error_m", "power_W", "tA1_N", "tA2_N",
                                "tA3_N", "tA4_N", "converged", "reason"]
    assert len(df) == 2 * 1368 and df.converged.all()
    ds = xr.open_dataset(tmp_path / "map.nc", engine="h5netcdf")
    assert ds.error.attrs["units"] == "m" and ds.power.attrs["units"] == "W"
    np.testing.assert_allclose(ds.error.sel(ctll=1000.0).values, df[df.ctll_N == 1000].error_m.values)
    ds.close()
    for f in ("figure12.png", "figure13.png", "figure14.png", "figure15.png"):
        assert (tmp_path / f).stat().st_size > 10_000
    assert not list(tmp_path.glob(".staging-*"))


def test_map_point_json_and_refusals(capsys):
    assert main(["map", "--point", "-3.4,0,4.3", "--ctll", "500"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["converged"] and d["error_m"] < 0.05 and len(d["t_A_N"]) == 4 and d["reason"] == ""
    assert main(["map", "--point", "0,0,1"]) == 2
    assert "outside the workspace" in capsys.readouterr().err
    assert main(["map", "--point", "0,0,4", "--ctll", "-5"]) == 2
    assert "--ctll" in capsys.readouterr().err
