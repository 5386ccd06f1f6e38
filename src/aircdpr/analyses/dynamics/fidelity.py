"""The quasi-static engine's range of validity: whether a run stayed where the engine was
measured to agree with MoorDyn (``bench/compare_engines.py``).

The quasi-static engine puts each cable in its static shape at every step: right while the cables' own
dynamics are fast beside the rod's motion. Two figures say how far a run is from that:

* the frequency ratio: the cables' first transverse (taut-string) frequency f_c = sqrt(T / mu) / (2 l)
  (T the cable's tension, mu its mass per length, l its chord) over the rod's highest natural frequency,
  the lowest over the run's samples and the four cables. T is the lower of the cable's two end tensions
  at each sample: the string's frequency with its least tension is the lowest it can have (the two differ
  by the cable's weight along the chord, a few N); l the chord |B - A_i| with B = P - |PB| P / |P|;
  mu the cable's own mass per length (``CaptureModel.mass_per_length_kg_m``; the air moving with it
  adds rho_a pi d^2 / 4, 0.1 % of it). The rod's frequency is the higher of its two modes about the
  release pose (:func:`~aircdpr.analyses.dynamics.rod_motion.linear_modes`: the exact-cable stiffness of
  the forward statics and the rod's inertia with the end-effector, without the UAV: the rod's highest
  frequency, so the ratio is the lowest).
* the length rate: the largest |dL0/dt| over the run and the cables, from the result's L0 series: a cable
  reeled fast is not in its static shape.

:func:`fidelity_of` says whether both are inside the measured range (:data:`FREQUENCY_RATIO_MIN`,
:data:`LENGTH_RATE_MAX_MPS`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ...kernels.statics import ForwardResult, forward_statics
from .model import CaptureModel
from .result import CaptureResult
from .rod_motion import linear_modes

__all__ = ["Fidelity", "fidelity_of", "cable_frequencies_Hz", "rod_frequency_Hz", "pose_frequency_Hz",
           "FidelityWarning", "warn_outside", "FREQUENCY_RATIO_MIN",
           "LENGTH_RATE_MAX_MPS"]

# Measured with bench/compare_engines.py (2026-12-18, the engines of commit 7859277; 32 catches of 10 s and
# 13 probes, the acceptance's six tolerances): every run whose ratio was 3.4 or more agreed on all six
# figures; the failing runs with the highest ratios were catches (3.37, 2.91, 2.67, 2.12 at CTLL 214, 321,
# 107, 750 N: the ring-down's damping ratio 26-31 % low, its frequency 1.4 % high, the settled pose 2.3 mm
# off), the probes' below 1.31 (impulses at CTLL 0, moves at 4-8 m/s). The peaks alone (tension, rope
# force, excursion) agreed in every catch down to 0.83 and failed first at 0.99 (an impulse of 200 N s at
# CTLL 0: peak tension +3.02 %).
FREQUENCY_RATIO_MIN = 3.4
# the fastest reeling measured to agree on all six: a move at 4 m/s with taut cables (CTLL 1500 N): 3.0 m/s;
# the faster moves failed, each with a ratio of 1.30 or less; beyond 3 m/s the engine is not measured
LENGTH_RATE_MAX_MPS = 3.0


@dataclass(frozen=True)
class Fidelity:
    """Whether a run on the quasi-static engine stayed in its measured range: ``ok``, ``reason`` ('' when
    ok; else what left the range), ``frequency_ratio`` the lowest over the run and the cables of the
    cables' first transverse frequency over the rod's highest natural frequency (``rod_frequency_Hz``),
    ``length_rate_mps`` the largest |dL0/dt| over the run and the cables, and the thresholds used:
    ``frequency_ratio_min``, ``length_rate_max_mps``."""

    ok: bool
    reason: str
    frequency_ratio: float
    length_rate_mps: float
    rod_frequency_Hz: float
    frequency_ratio_min: float
    length_rate_max_mps: float

    def summary(self) -> dict:
        """capture.json's ``fidelity_*`` keys."""
        return {f"fidelity_{k}": (bool(v) if k == "ok" else v) for k, v in dataclasses.asdict(self).items()}


class FidelityWarning(UserWarning):
    """Runs on the quasi-static engine outside its measured range of validity (their ``fidelity``)."""


def warn_outside(results: list[CaptureResult]) -> None:
    """One warning (:class:`FidelityWarning`) for the ``results`` whose ``fidelity`` is not ok: how many, the
    first one's reason."""
    bad = [r for r in results if r.fidelity is not None and not r.fidelity.ok]
    if bad:
        import warnings
        warnings.warn(FidelityWarning(f"{len(bad)} of {len(results)} quasi-static run(s) outside the engine's measured "
                                      f"range (result.fidelity): {bad[0].fidelity.reason}"), stacklevel=3)


def cable_frequencies_Hz(tension_N: np.ndarray, mass_per_length_kg_m: float, chord_m: np.ndarray) -> np.ndarray:
    """The first transverse frequency of a taut string, sqrt(T / mu) / (2 l) [Hz], elementwise (T < 0: 0)."""
    T = np.maximum(np.asarray(tension_N, float), 0.0)
    return np.sqrt(T / mass_per_length_kg_m) / (2.0 * np.asarray(chord_m, float))


def pose_frequency_Hz(model: CaptureModel, pose: ForwardResult, L0_m: np.ndarray) -> float:
    """The rod's highest natural frequency [Hz] about the static ``pose`` (a ForwardResult of one point with its
    compliance) of the unstretched lengths ``L0_m`` (4,) (:func:`~aircdpr.analyses.dynamics.rod_motion.linear_modes`)."""
    return float(np.max(linear_modes(model, pose, np.asarray(L0_m, float).reshape(4)).frequencies_Hz))


def rod_frequency_Hz(model: CaptureModel, P_m: np.ndarray, L0_m: np.ndarray) -> float:
    """The rod's highest natural frequency [Hz] about the exact-cable static pose of the unstretched lengths
    ``L0_m`` (4,) near ``P_m`` (3,) (:func:`~aircdpr.analyses.dynamics.rod_motion.linear_modes`). Raises
    ValueError if the statics do not converge."""
    P = np.asarray(P_m, float).reshape(3)
    pose = forward_statics(np.array([np.linalg.norm(P)]), np.asarray(L0_m, float).reshape(1, 4), model.robot,
                           start_P=P[None], cable_model="exact")
    if not pose.converged[0]:
        raise ValueError(f"pose: no exact static pose near {P.tolist()}: {pose.reasons[0]}")
    return pose_frequency_Hz(model, pose, L0_m)


def fidelity_of(result: CaptureResult, model: CaptureModel, *, rod_frequency: float | None = None,
                frequency_ratio_min: float = FREQUENCY_RATIO_MIN,
                length_rate_max_mps: float = LENGTH_RATE_MAX_MPS) -> Fidelity:
    """The :class:`Fidelity` of ``result`` (any engine's :class:`CaptureResult`) on ``model`` (its
    :class:`CaptureModel`): ``rod_frequency`` [Hz] the rod's highest natural frequency (None: from
    :func:`rod_frequency_Hz` at the release, the first sample's P and L0). A run without samples is not ok."""
    rate_max, ratio_min = float(length_rate_max_mps), float(frequency_ratio_min)
    t = np.asarray(result.time_s, float)
    if t.size < 2:
        return Fidelity(False, "no samples to judge", float("nan"), float("nan"), float("nan"), ratio_min, rate_max)
    P = np.asarray(result.P_m, float)
    L0 = np.asarray(result.L0_m, float)
    f_rod = rod_frequency_Hz(model, P[0], L0[0]) if rod_frequency is None else float(rod_frequency)
    B = P - model.robot.pb_m * P / np.linalg.norm(P, axis=1, keepdims=True)
    chord = np.linalg.norm(B[:, None, :] - np.asarray(model.robot.anchors_m, float)[None], axis=2)  # (n, 4)
    T = np.minimum(np.asarray(result.tension_A_N, float), np.asarray(result.tension_B_N, float))
    ratio = float(np.min(cable_frequencies_Hz(T, model.mass_per_length_kg_m, chord)) / f_rod)
    rate = float(np.max(np.abs(np.diff(L0, axis=0)) / np.diff(t)[:, None]))
    why = []
    if not ratio >= ratio_min:  # NaN fails too
        why.append(f"the cables' first transverse frequency falls to {ratio:.3g} x the rod's highest "
                   f"({f_rod:.3g} Hz), below {ratio_min:g}")
    if not rate <= rate_max:
        why.append(f"a cable is reeled at {rate:.3g} m/s, above {rate_max:g} m/s")
    return Fidelity(not why, "; ".join(why), ratio, rate, f_rod, ratio_min, rate_max)
