"""Shared helpers of the benchmark scripts (run them as ``python bench/NAME.py [--json FILE]``)."""

from __future__ import annotations

import argparse
import json
import os
import platform
import time


def parse_args() -> argparse.Namespace:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", help="also write the figures to this JSON file")
    return ap.parse_args()


def best_of(fn, repeat: int = 3) -> float:
    """Least wall time of ``repeat`` calls [s]."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def emit(res: dict, json_path: str | None, width: int = 36, extra: dict | None = None) -> None:
    """Print the figures, one per line, and write them (and ``extra``) as JSON when asked, with
    the machine they were measured on."""
    for k, v in res.items():
        print(f"{k:>{width}s}: {v:,.4g}" if isinstance(v, float) else f"{k:>{width}s}: {v}")
    if json_path:
        with open(json_path, "w") as f:
            json.dump({"machine": f"{platform.machine()}, {os.cpu_count()} cores", **res, **(extra or {})},
                      f, indent=2)
