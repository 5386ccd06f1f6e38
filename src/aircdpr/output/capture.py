"""Output of the capture dynamics (issue 15): capture.nc (the time series) and capture.json (the
run's figures and how they were computed). Handed a :class:`aircdpr.dynamics.CaptureResult` and its
summary; computes nothing."""

from __future__ import annotations

from pathlib import Path

from ..files import save_netcdf, write_json

__all__ = ["write_capture"]


def write_capture(result, summary: dict, parameters: dict, out: Path) -> dict[str, Path]:
    """capture.nc (``result.to_xarray()``, units in the attributes) and capture.json (``summary``
    plus the whole parameter tree ``parameters``) in ``out``."""
    out = Path(out)
    save_netcdf(result.to_xarray(), out / "capture.nc")
    write_json(out / "capture.json", {**summary, "parameters": parameters})
    return {"capture_nc": out / "capture.nc", "capture_json": out / "capture.json"}
