"""The cable engines by name (``capture.engine``): :data:`ENGINES`, :func:`engine_factory`, and which runs the
quasi-static engine's compiled batch takes (:func:`batched`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...ground.params import Params
from .engine import EngineFactory
from .moordyn_engine import MoorDynEngine
from .quasi_static_engine import QuasiStaticEngine
from .uav import POINT

if TYPE_CHECKING:  # names of the annotations only (pdoc resolves them: docs/build_api.py)
    from .scenarios import PreparedCapture

__all__ = ["ENGINES", "engine_factory", "batched"]

ENGINES: dict[str, EngineFactory] = {MoorDynEngine.name: MoorDynEngine, QuasiStaticEngine.name: QuasiStaticEngine}


def engine_factory(engine: EngineFactory | str | None, params: Params) -> tuple[str, EngineFactory]:
    """(name, factory) of ``engine``: a name in :data:`ENGINES` (None: ``capture.engine``; ValueError naming
    ``engine`` if unknown) or a factory itself (its ``name`` attribute, '' if none)."""
    if engine is None:
        engine = params.capture.engine
    if isinstance(engine, str):
        if engine not in ENGINES:
            raise ValueError(f"engine: unknown '{engine}' ({'|'.join(ENGINES)})")
        return engine, ENGINES[engine]
    return getattr(engine, "name", ""), engine


def batched(prepared: PreparedCapture) -> bool:
    """Whether the quasi-static engine's compiled batch (:mod:`.batch`) runs ``prepared``: a catch of a point UAV
    in the steady airflow (else the generic loop does, on :class:`QuasiStaticEngine`)."""
    params = prepared.start.setup.params
    return (prepared.scenario.name == "catch" and prepared.start.setup.model.airflow is None
            and (params.uav is None or params.uav.model == POINT))
