"""The output wing's figure helpers: one style, applied as a context around each figure function
(never at import: importing aircdpr leaves a notebook's matplotlib settings alone), and figures
made as ``matplotlib.figure.Figure`` objects, saved through the Agg canvas, so no backend is
selected or switched.
"""

from __future__ import annotations

import functools

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["FIGURE_DPI", "PNG_OPTIONS", "STYLE", "styled", "new_figure", "subplots", "finish"]

FIGURE_DPI = 150  # every PNG; the report shows them at 100 px per inch (9 pt text at 12.5 px)
# zlib level 1: a 1500 x 1300 px map figure encodes in 26 ms instead of PIL's default level 6's
# 40 ms, for a 9 % larger file
PNG_OPTIONS = {"compress_level": 1}
STYLE = {"font.family": "serif", "font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
         "savefig.dpi": FIGURE_DPI, "figure.dpi": 100}


def styled(fn):
    """Run a figure function under :data:`STYLE` (matplotlib.rc_context), restoring the caller's."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with matplotlib.rc_context(STYLE):
            return fn(*args, **kwargs)
    return wrapper


def new_figure(**kwargs) -> Figure:
    """A figure on an Agg canvas, not registered with pyplot: no backend is selected, nothing to close."""
    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def subplots(nrows: int = 1, ncols: int = 1, *, squeeze: bool = True, **kwargs):
    """(figure, axes) like ``pyplot.subplots``, without pyplot."""
    fig = new_figure(**kwargs)
    return fig, fig.subplots(nrows, ncols, squeeze=squeeze)


def finish(fig, path):
    """Save a figure; with ``path=None`` return it instead (tests measure its layout)."""
    if path is None:
        return fig
    fig.savefig(path, pil_kwargs=PNG_OPTIONS)
    return None
