"""The cable engine interface: what the coupled system needs from the four cables.

The coupling loop (:func:`aircdpr.analyses.dynamics.loop.simulate`) owns the rod and the time; an engine owns
the cables between the fixed anchors A_i and the one attachment point B on the rod, and everything
about how they are computed. Per coupling step the loop sets the winches' unstretched lengths and
their rates (:meth:`CableEngine.set_lengths`), moves B to its new position over the step while the
engine advances (:meth:`CableEngine.advance`), and reads back the end loads
(:meth:`CableEngine.end_loads`: the force on B and the tensions at both ends); node positions and
the cables' energy only when asked. Positions and forces are in the body frame (x forward, z down).

An engine is made for one run by an :class:`EngineFactory` (a class is one: ``MoorDynEngine``) and
used as a context manager (it may hold files or a library's state until the run ends). A second
engine is one new module with a class implementing both; nothing else changes: pass it as
``engine=`` to :func:`aircdpr.analyses.dynamics.run_capture` or :func:`aircdpr.analyses.dynamics.simulate`.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

from .model import CaptureModel

__all__ = ["CableEngine", "EngineFactory", "EndLoads", "CableEngineError"]


class CableEngineError(RuntimeError):
    """The engine failed to advance (e.g. its state became NaN); the message says what it reported."""


class EndLoads(NamedTuple):
    """The cables' loads after the last step: ``force_B_N`` (4, 3) each cable's force on B [N, body
    frame]; ``tension_A_N``, ``tension_B_N`` (4,) the tensions at the drive end A and at B [N]."""

    force_B_N: np.ndarray
    tension_A_N: np.ndarray
    tension_B_N: np.ndarray


# a NamedTuple's constructor is made in no module: this one's, so its annotations (strings here)
# resolve to this module's names (for pdoc and inspect.getmodule; docs/build_api.py)
EndLoads.__new__.__module__ = __name__


class CableEngine(Protocol):
    """Four cables from the anchors to B, for one run.

    ``version``: provenance of the engine (e.g. the library's version), recorded with the run;
    ``name``: its name in ``capture.engine`` ('moordyn', 'quasi-static'; another engine: its own);
    ``description``: one line on what computes the cables; ``dt_s``: its internal step [s];
    ``compute_time_s``: wall time spent in :meth:`advance` so far [s]."""

    version: str
    name: str
    description: str
    dt_s: float
    compute_time_s: float

    def set_lengths(self, L0_m: np.ndarray, rate_mps: np.ndarray) -> None:
        """Unstretched lengths (4,) [m] now, changing at ``rate_mps`` (4,) [m/s] over the next step."""

    def advance(self, B_m: np.ndarray, dt_s: float) -> None:
        """Move B from where it is to ``B_m`` (3,) [m] at constant velocity over ``dt_s`` and advance
        the cables by it. Raises :class:`CableEngineError` if the cables cannot be advanced."""

    def end_loads(self) -> EndLoads:
        """The end loads at the current time."""

    def lengths(self) -> np.ndarray:
        """The unstretched lengths (4,) [m] the engine has now."""

    def nodes(self) -> np.ndarray:
        """Node positions (4, m, 3) [m, body frame] of each cable, from A (node 0) to B."""

    def energy(self) -> float:
        """The cables' mechanical energy [J] (kinetic, elastic, gravity; up to a constant)."""

    def __enter__(self) -> "CableEngine": ...

    def __exit__(self, *exc) -> None: ...


class EngineFactory(Protocol):
    """Makes the engine of one run: cables of unstretched lengths ``L0_m`` (4,) [m] from the anchors of
    ``model.robot`` to B at ``B_m`` (3,) [m], at rest in their static shapes under the end forces
    ``t_B_N`` (4, 3) [N] (None: the engine's own initial shapes); ``L0_min_m`` (4,) the shortest
    lengths the run will command (an engine whose step depends on the segment length sizes it on
    them); ``duration_s`` the run's simulated time after the settling (an engine whose work depends on
    it refuses a run beyond its bounds: ValueError naming the key)."""

    def __call__(self, model: CaptureModel, L0_m: np.ndarray, B_m: np.ndarray, t_B_N: np.ndarray | None,
                 L0_min_m: np.ndarray, *, duration_s: float | None = None) -> CableEngine: ...
