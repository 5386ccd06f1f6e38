"""The main job's run time: `aircdpr report` on the paper preset with a cold and a warm cache.

Run: python bench/bench_report.py [--json FILE]

It ends with the sentence to paste into the README's "Measured" section (date, commit, cores and the
load average at the start: a run time means little without them). Measure on an idle machine.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _util import emit, parse_args

# the sentence readme_line writes; tests/test_readme_text.py finds exactly one in the README
README_LINE = re.compile(r"`python bench/bench_report\.py` \((\d{4}-\d\d-\d\d), commit ([0-9a-f]{7,40}), (\d+) cores, "
                         r"load (\d+\.\d)\): `aircdpr report` takes (\d+\.\d) s with a cold cache and (\d+\.\d) s with "
                         r"a warm one")


def readme_line(date: str, commit: str, cores: int, load: float, cold_s: float, warm_s: float, steps: dict) -> str:
    """The README's sentence for one measurement (``steps``: run.json's timings_s of the cold run)."""
    parts = ", ".join(f"{name} {t:.1f} s" for name, t in steps.items() if name != "total")
    return (f"`python bench/bench_report.py` ({date}, commit {commit}, {cores} cores, load {load:.1f}): "
            f"`aircdpr report` takes {cold_s:.1f} s with a cold cache and {warm_s:.1f} s with a warm one; "
            f"the steps (cold): {parts}.")


def run(out: Path, cache: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "aircdpr", "report", "--out", str(out), "--cache-dir", str(cache)],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def _commit() -> str:
    r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                       cwd=Path(__file__).parent)
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True,
                           cwd=Path(__file__).parent).stdout.strip()
    if r.returncode != 0:
        return "unknown"
    return r.stdout.strip() + (" (with uncommitted changes)" if dirty else "")


def main() -> None:
    args = parse_args()
    load = os.getloadavg()[0]
    base = Path(tempfile.mkdtemp())
    cold = run(base / "cold", base / "cache")
    steps = json.loads((base / "cold" / "run.json").read_text())["timings_s"]
    warm = run(base / "warm", base / "cache")
    res = {"report_cold_cache_s (target <= 90)": cold, "report_warm_cache_s": warm}
    emit(res, args.json, 42, extra={"steps_cold_s": steps, "load_average_at_start": load})
    for k, v in steps.items():
        print(f"  {k:>40s}: {v:.2f} s")
    print("\nREADME (## Measured):")
    print(readme_line(time.strftime("%Y-%m-%d"), _commit(), os.cpu_count() or 1, load, cold, warm, steps))


if __name__ == "__main__":
    main()
