"""The quasi-static engine against MoorDyn (20 segments) on catches of bench/compare_engines.py's seeded list
(issue 23, acceptance): peak tension within 3 %, peak rope force 3 %, largest excursion of P 5 %, settled pose
2 mm, ring-down frequency 1 %, damping ratio 25 %, with the bench's definitions of each figure (its
``figures``, ``errors``). The tolerances are the issue's acceptance; the truth is MoorDyn's lumped-mass cables
(its impulse ring-down at 20 segments is 0.5 % below the stiffness analysis's massless cables, about the
cables' own mass: README, tests/test_dynamics.py). SLOW (tests/conftest.py): MoorDyn, ~30 s a catch."""

import importlib.util
import sys
from pathlib import Path

import pytest

from aircdpr.analyses.dynamics.fidelity import fidelity_of

BENCH = Path(__file__).resolve().parents[1] / "bench"
DURATION_S = 4.0  # enough for four periods of the ring-down after the fit's start (engagement + 1 s)


@pytest.fixture(scope="module")
def bench():
    sys.path.insert(0, str(BENCH))  # its `from _util import emit`
    try:
        spec = importlib.util.spec_from_file_location("compare_engines", BENCH / "compare_engines.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(BENCH))
    return module


@pytest.fixture(scope="module")
def catches(bench, paper):
    return bench.cases(paper)


# case numbers of the bench's list (python bench/compare_engines.py --list): the initial design's own catch,
# a corner of its interception space with a heavy, fast UAV off the rope's middle, the optimal design's own
# catch; all three inside the validity range (fidelity.py). Measured errors at 4 s (peak tension, rope force,
# excursion, settled [mm], frequency, damping ratio; python bench/compare_engines.py --only 0 8 16 --duration 4):
#   0: +0.05 %, -0.15 %, +0.21 %, 0.02 mm, +0.29 %, -0.83 %
#   8: +0.23 %, +0.08 %, +0.43 %, 0.07 mm, +0.20 %, -2.3 %
#  16: +0.22 %, -0.05 %, +0.91 %, 0.06 mm, +0.44 %, -9.4 %
# The tolerances are the acceptance, not fitted to these: the largest measured error is within a factor
# 2.3 of its tolerance (case 16's frequency).
CASES = (0, 8, 16)


@pytest.mark.parametrize("number", CASES)
def test_a_catch_on_the_quasi_static_engine_agrees_with_moordyn(bench, catches, paper, number):
    case = catches[number]
    row = bench.run_case(paper, case, DURATION_S)
    assert row["success"], row.get("reason")
    err = row["errors"]
    assert abs(err["peak_tension"]) <= 0.03
    assert abs(err["rope_force"]) <= 0.03
    assert abs(err["excursion"]) <= 0.05
    assert err["settled_mm"] <= 2.0
    assert abs(err["frequency"]) <= 0.01
    assert abs(err["damping"]) <= 0.25
    assert row["fidelity"]["ok"], row["fidelity"]["reason"]  # inside the measured range: the flag trusts it
