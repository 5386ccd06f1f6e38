import json
import os
import signal

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from aircdpr.cli import main
from aircdpr.sweep import (EXAMPLE, SweepError, collect, isa_density, load_sweep, run_serial, run_sweep)

SMALL = '''preset = "paper"
[vary]
"air.speed_mps" = [70.0, 90.0]
"robot.pb_m" = {start = 0.75, stop = 0.85, num = 2}
[fixed]
"analysis.power_kinematics" = "b_with_p"
[compute]
ctll_step_N = 500.0
'''


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    c = Client(cluster, set_as_default=False)
    yield c
    c.close()
    cluster.close()


@pytest.fixture
def small(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    return load_sweep(f)


def test_isa_density():
    assert isa_density(0.0) == pytest.approx(1.225, rel=1e-3)
    assert isa_density(3000.0) == pytest.approx(0.9096, rel=1e-3)  # Table 3's air density at 3 km
    assert isa_density(15000.0) == pytest.approx(0.19367, rel=1e-3)  # geopotential altitude
    with pytest.raises(ValueError, match="altitude_m"):
        isa_density(30000.0)


def test_parallel_equals_serial_and_rerun_computes_nothing(small, tmp_path, client):
    serial = run_serial(small)
    out = tmp_path / "out"
    stats = run_sweep(small, out, client=client)
    assert stats == {**stats, "total": 4, "computed": 4, "skipped": 0, "failed": 0}
    results, ds = collect(small, out)
    strip = lambda r: {k: v for k, v in r.items() if k != "seconds"}  # noqa: E731
    assert [strip(r) for r in results] == [strip(json.loads(json.dumps(r, default=float))) for r in serial]
    assert ds["objective"].dims == ("air_speed_mps", "robot_pb_m") and ds["objective"].shape == (2, 2)
    again = run_sweep(small, out, client=client)
    assert again["computed"] == 0 and again["skipped"] == 4


def test_killed_worker_still_gives_every_case(small, tmp_path):
    from distributed import Client, LocalCluster
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    c = Client(cluster, set_as_default=False)
    killed = []
    try:
        def kill_one(i, res):
            if not killed:
                pids = c.run(os.getpid)
                pid = sorted(pids.values())[0]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
        stats = run_sweep(small, tmp_path / "out", client=c, on_result=kill_one)
    finally:
        c.close()
        cluster.close()
    assert killed and stats["computed"] == 4 and stats["failed"] == 0
    results, _ = collect(small, tmp_path / "out")
    assert all(r["status"] == "ok" for r in results)
    assert [r["objective"] for r in results] == pytest.approx([r["objective"] for r in run_serial(small)], rel=1e-12)


def test_failing_case_is_recorded_and_the_sweep_goes_on(tmp_path, client):
    f = tmp_path / "fail.toml"
    f.write_text('preset = "paper"\n[vary]\n"design.reference_center_m" = [[4.6, 0.0, 3.1], [9.0, 0.0, 3.1]]\n'
                 '[compute]\nctll_step_N = 750.0\n')
    spec = load_sweep(f)
    stats = run_sweep(spec, tmp_path / "o", client=client)
    assert stats["computed"] == 2 and stats["failed"] == 1
    results, ds = collect(spec, tmp_path / "o")
    assert [r["status"] for r in results] == ["ok", "error"]
    assert "reference" in results[1]["error"] or "center" in results[1]["error"]
    assert np.isnan(ds["objective"].values[1]) and ds["status"].values[1] == "error"


@pytest.mark.parametrize("text, needle", [
    ('preset = "paper"\n[vary]\n"robot.pb_mm" = [0.8]\n', "robot.pb_mm"),
    ('preset = "paper"\n[vary]\n"robot.pb_m" = [-0.8]\n', "robot.pb_m"),
    ('preset = "paper"\n[vary]\n"robot.pb_m" = {start = 0.7}\n', "vary.robot.pb_m"),
    ('preset = "paper"\n[vary]\n', "[vary]"),
    ('preset = "paper"\nvary_typo = 1\n[vary]\n"robot.pb_m" = [0.8]\n', "vary_typo"),
    ('preset = "paper"\n[vary]\n"robot.pb_m" = [0.8]\n[compute]\nmision = true\n', "compute.mision"),
    ('[vary\n', "malformed TOML"),
    ('preset = "paper"\n[vary]\n"altitude_m" = [50000.0]\n', "altitude_m"),
])
def test_malformed_sweep_file_refused_before_work(tmp_path, capsys, text, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(SweepError, match=None) as exc:
        load_sweep(f)
    assert needle in str(exc.value)
    out = tmp_path / "never"
    assert main(["sweep", str(f), "--out", str(out)]) == 2
    assert needle in capsys.readouterr().err and not out.exists()


def test_sweep_cli_example_and_outputs(tmp_path, capsys):
    assert main(["sweep", "--example"]) == 0
    printed = capsys.readouterr().out
    assert printed == EXAMPLE
    f = tmp_path / "ex.toml"
    f.write_text(SMALL.replace('"robot.pb_m" = {start = 0.75, stop = 0.85, num = 2}', '"robot.pb_m" = [0.8]'))
    out = tmp_path / "res"
    assert main(["sweep", str(f), "--out", str(out), "--workers", "1"]) == 0
    df = pd.read_csv(out / "sweep.csv")
    assert len(df) == 2 and (df.status == "ok").all() and {"air_speed_mps", "robot_pb_m", "ctll_N"} <= set(df.columns)
    ds = xr.open_dataset(out / "sweep.nc", engine="h5netcdf")
    assert ds["P_W"].attrs["units"] == "W"
    ds.close()
    assert (out / "figure_sweep.png").stat().st_size > 10_000
    assert not list((out / "cases").glob(".*tmp"))


def test_existing_scheduler_by_address_and_mission_column(tmp_path, client):
    f = tmp_path / "m.toml"
    f.write_text('preset = "paper"\n[vary]\n"robot.pb_m" = [0.8]\n[compute]\nctll_step_N = 750.0\n'
                 'mission = true\nmission_runs = 30\nmission_seed = 4\n')
    spec = load_sweep(f)
    stats = run_sweep(spec, tmp_path / "o", scheduler=client.scheduler.address)  # no other change
    assert stats["computed"] == 1 and stats["failed"] == 0
    results, ds = collect(spec, tmp_path / "o")
    assert 0.0 <= results[0]["mission_success_rate"] <= 1.0
    assert results[0]["mission_success_rate"] == run_serial(spec)[0]["mission_success_rate"]  # seeded
    assert "mission_success_rate" in ds
