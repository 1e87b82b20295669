"""The figure helpers every plot module shares: a Matplotlib figure on the Agg
canvas (no pyplot state, safe in worker processes) and an atomic PNG save."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .files import atomic_file

__all__ = ["new_figure", "save_png"]


def new_figure(**kw) -> Figure:
    """A figure with its own Agg canvas; ``kw`` go to :class:`Figure`."""
    fig = Figure(**kw)
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, path: Path) -> Path:
    """Save atomically so a reader never sees half a PNG."""
    return atomic_file(path, lambda tmp: fig.savefig(tmp, dpi=130, format="png"), suffix=".png")
