import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from aircdpr.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("spelling", [["--wind", "-80,0,0"], ["--wind=-80,0,0"]])
def test_profile_negative_vector_both_spellings(capsys, spelling):
    code, out, err = run(capsys, "cable", "profile", "--points", "5", *spelling)
    assert code == 0, err
    d = json.loads(out)
    assert set(d) >= {"l_m", "xyz_m", "tension_N", "t_A_N"}
    assert len(d["xyz_m"]) == 5 and d["xyz_m"][0] == [0.0, 0.0, 0.0]
    assert d["t_A_N"] == pytest.approx(d["tension_N"][0])


def test_profile_then_solve_round_trip(capsys):
    code, out, _ = run(capsys, "cable", "profile", "--L0", "4", "--tB", "300,-100,900", "--points", "2")
    end = json.loads(out)["xyz_m"][-1]
    code, out, err = run(capsys, "cable", "solve", "--anchor", "0,0,0", "--end", ",".join(map(str, end)), "--L0", "4")
    assert code == 0, err
    d = json.loads(out)
    assert d["converged"] and d["reason"] == "" and d["iterations"] >= 1
    np.testing.assert_allclose(d["t_B_N"], [300, -100, 900], rtol=1e-6)


@pytest.mark.parametrize("argv, needle", [
    (["cable", "profile", "--L0", "-2"], "--L0"),
    (["cable", "profile", "--tB", "1,2"], "--tB"),
    (["cable", "profile", "--model", "wrong"], "--model"),
    (["cable", "profile", "--preset", "nope"], "unknown preset"),
    (["cable", "profile", "--set", "cable.diameter_m=0"], "cable.diameter_m"),
    (["cable", "solve", "--L0", "3"], "--end"),
    (["cable", "profile", "--bogus"], "--bogus"),
])
def test_bad_input_is_one_line_exit_2(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err


def test_console_script_never_prints_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot\n")
    r = subprocess.run([sys.executable, "-m", "aircdpr", "cable", "profile", "--config", str(bad)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "bad.toml" in r.stderr and "Traceback" not in r.stderr


def test_reproduce_cable_writes_tables_and_figures(capsys, tmp_path):
    code, _, err = run(capsys, "reproduce", "cable", "--out", str(tmp_path))
    assert code == 0, err
    t1 = pd.read_csv(tmp_path / "table1.csv")
    assert list(t1.columns) == ["configuration", "v_mps", "p1", "p2", "p3", "p4", "p5", "p6"]
    assert list(t1.configuration) == [f"C{i}" for i in range(1, 7)]
    t2 = pd.read_csv(tmp_path / "table2_exact.csv")
    assert list(t2.columns) == ["configuration", "tension_kN"] + [f"p{i}_m" for i in range(1, 7)]
    assert list(t2.configuration) == [f"C5{k}" for k in range(10)]
    for name in ("figure10.png", "figure11.png", "figure_model_comparison.png", "table1_exact.csv",
                 "table2.csv", "model_comparison.csv"):
        assert (tmp_path / name).stat().st_size > 0
    assert not list(tmp_path.glob("*.tmp"))
