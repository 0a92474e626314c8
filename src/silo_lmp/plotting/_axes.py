"""Shared helper: an Axes on a new Agg figure when none is given."""

from __future__ import annotations

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: default figure size (inches)
FIGSIZE = (5.0, 4.0)


def get_axes(ax=None, figsize=FIGSIZE, aspect=None):
    """Return ``ax``, or a new Axes on its own Agg figure."""
    if ax is not None:
        return ax
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    if aspect:
        ax.set_aspect(aspect)
    return ax
