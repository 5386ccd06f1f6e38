"""The main job's run time: `aircdpr report` on the paper preset with a cold and a warm cache.

Run: python bench/bench_report.py [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(out: Path, cache: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "aircdpr", "report", "--out", str(out), "--cache-dir", str(cache)],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json")
    args = ap.parse_args()
    base = Path(tempfile.mkdtemp())
    cold = run(base / "cold", base / "cache")
    steps = json.loads((base / "cold" / "run.json").read_text())["timings_s"]
    warm = run(base / "warm", base / "cache")
    res = {"report_cold_cache_s": cold, "report_warm_cache_s": warm, "steps_cold_s": steps}
    print(f"report, cold cache: {cold:.1f} s (target <= 90 s)")
    print(f"report, warm cache: {warm:.1f} s")
    for k, v in steps.items():
        print(f"  {k:>42s}: {v:.2f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
