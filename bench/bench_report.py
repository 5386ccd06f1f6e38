"""The main job's run time: `aircdpr report` on the paper preset with a cold and a warm cache.

Run: python bench/bench_report.py [--json FILE]
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _util import emit, parse_args


def run(out: Path, cache: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "aircdpr", "report", "--out", str(out), "--cache-dir", str(cache)],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    args = parse_args()
    base = Path(tempfile.mkdtemp())
    cold = run(base / "cold", base / "cache")
    steps = json.loads((base / "cold" / "run.json").read_text())["timings_s"]
    warm = run(base / "warm", base / "cache")
    res = {"report_cold_cache_s (target <= 90)": cold, "report_warm_cache_s": warm}
    emit(res, args.json, 42, extra={"steps_cold_s": steps})
    for k, v in steps.items():
        print(f"  {k:>40s}: {v:.2f} s")


if __name__ == "__main__":
    main()
