"""A capture's common inputs and its release, checked and solved before any run (:mod:`.scenarios` plans the
scenario on them): :class:`CaptureSetup`, :class:`CaptureStart`, :class:`Plan`; the statics of many runs at once."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from ...ground.params import Params, check_ctll, workspace_mask
from ...kernels.statics import forward_statics, tension_distribution
from .carrier import apparent_params
from .model import CaptureModel, capture_model, check_number, check_rod_step, with_arguments
from .result import CaptureResult

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    from collections.abc import Sequence

__all__ = ["CaptureSetup", "CaptureStart", "Plan", "common_inputs", "run_setup", "release_many"]


@dataclass(frozen=True)
class CaptureSetup:
    """One run's common inputs, checked: ``params``, ``model``, ``point_m`` (3,) the commanded point,
    ``ctll_N`` (as given), ``duration_s``, ``compensated`` (the load-aware inverse for the winches)."""

    params: Params
    model: CaptureModel
    point_m: np.ndarray
    ctll_N: float
    duration_s: float
    compensated: bool


@dataclass(frozen=True)
class CaptureStart:
    """The release: the held lengths ``L0_m`` (4,), the rod's length ``rod_length_m`` = |point| and
    the forward-statics ``pose`` (one point) it is released at."""

    setup: CaptureSetup
    L0_m: np.ndarray
    rod_length_m: float
    pose: object


@dataclass(frozen=True)
class Plan:
    """A scenario planned for one run: the loop's ``actors``; ``at_release(start)`` its checks against
    the release (ValueError naming the option) and the static pose the run should settle at instead
    of the release pose (a ForwardResult of one point; None: the release pose), taken only if
    ``held_if(result)`` (None: always). ``held_load_N`` (3,): that pose is instead the forward statics
    (exact cable model) at the release's lengths under this load at P (solved for many runs at once by
    :func:`prepare_captures`), ``held_failure(reason)`` the ValueError's message where it has none."""

    actors: tuple = ()
    at_release: Callable[[CaptureStart], object] | None = None
    held_if: Callable[[CaptureResult], bool] | None = None
    held_load_N: np.ndarray | None = None
    held_failure: Callable[[str], str] | None = None


def common_inputs(params: Params, duration_s: float | None) -> tuple[Params, CaptureModel]:
    """The parameters every run of a call shares (``duration_s`` by the rules of ``capture.duration_s``:
    :func:`~aircdpr.analyses.dynamics.model.with_arguments`; the carrier's load factor on every mass the
    scenario's statics see, the UAV's) and the capture model."""
    params = with_arguments(params, duration=duration_s)
    model = capture_model(params)
    return apparent_params(params), model


def run_setup(params: Params, model: CaptureModel, point_m: Sequence[float] | None, ctll_N: float | None,
              compensated: bool) -> CaptureSetup:
    """One run's inputs with their defaults, checked (ValueError naming the option): the point in the
    workspace, the CTLL below the breaking strength (:func:`aircdpr.ground.params.check_ctll`)."""
    if point_m is None:
        params.require("design")
        point_m = params.design.reference_center_m
    P = np.asarray(point_m, float).reshape(3)
    if params.workspace is not None and not workspace_mask(P[None], params.robot, params.workspace)[0]:
        raise ValueError(f"point: {P.tolist()} is outside the workspace")
    if ctll_N is None:
        params.require("design")
        ctll_N = params.design.reference_ctll_N
    check_number("ctll", ctll_N, strict=False)
    check_ctll(params, [ctll_N], "ctll")
    return CaptureSetup(params, model, P, ctll_N, params.capture.duration_s, bool(compensated))


def release_many(setups: Sequence[CaptureSetup]) -> list[CaptureStart]:
    """The held lengths and the release poses of the commanded points (ValueError naming ``point``, the first
    that has none), the inverse and the forward statics of all in one call each (one ``compensated`` for all)."""
    model = setups[0].model
    P = np.array([st.point_m for st in setups])
    td = tension_distribution(P, np.array([float(st.ctll_N) for st in setups]), model.robot,
                              compensated=setups[0].compensated)
    for j, st in enumerate(setups):
        if not td.feasible[j]:
            raise ValueError(f"point: {P[j].tolist()} at ctll {st.ctll_N} N: {td.reasons[j]}")
    L0 = td.L0_m
    rod_length = np.linalg.norm(P, axis=1)
    poses = forward_statics(rod_length, L0, model.robot, start_P=P, cable_model="exact")
    starts = []
    for j, st in enumerate(setups):
        if not poses.converged[j]:
            raise ValueError(f"point: {P[j].tolist()} at ctll {st.ctll_N} N has no static pose on the exact cable "
                             f"model: {poses.reasons[j]}")
        pose = poses.take(j)
        check_rod_step(model, pose, float(rod_length[j]))
        starts.append(CaptureStart(st, L0[j], float(rod_length[j]), pose))
    return starts
