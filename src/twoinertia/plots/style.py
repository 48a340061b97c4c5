"""The paper's plot style, the figure and axes every plot draws on, and PNG output.

Conventions (the paper's): the reference is a dotted black line (`REF`), the
response of interest a solid blue line (`MAIN`), the compared response a
dashed red line (`OTHER`), a third one a dash-dotted green line (`THIRD`), a
fourth a thin grey line (`FOURTH`).
Every axis carries its unit.

Figures are bare `matplotlib.figure.Figure` objects with an Agg canvas
(`FigureCanvasAgg`): pyplot is never imported and the backend never switched,
so drawing touches no global state and needs no display. matplotlib is
imported when the first figure is made, not with this module.

Layout: fixed margins in inches (`Margins`), set once when the axes are made.
A layout engine (``tight_layout`` or ``layout="constrained"``) would measure
every text and, because it leaves an engine on the figure, make ``savefig``
draw the figure twice; the fixed margins cost nothing and the figures are
drawn once, when they are encoded.
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from twoinertia._files import atomic_write
from twoinertia.params import ParameterError

if TYPE_CHECKING:
    from typing import TypeAlias

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    AxesLike: TypeAlias = Axes | Sequence[Axes] | np.ndarray | None
    """Where a plot draws: one Axes, several (row by row), or None for a new figure."""

__all__ = [
    "DPI",
    "MAIN",
    "Margins",
    "OTHER",
    "REF",
    "SHARED_X",
    "THIRD",
    "FOURTH",
    "png_bytes",
    "save_png",
    "subplots",
    "warm_up",
]

REF: dict[str, Any] = {"color": "k", "linestyle": ":", "linewidth": 1.4}
MAIN: dict[str, Any] = {"color": "tab:blue", "linestyle": "-", "linewidth": 1.2}
OTHER: dict[str, Any] = {"color": "tab:red", "linestyle": "--", "linewidth": 1.2}
THIRD: dict[str, Any] = {"color": "tab:green", "linestyle": "-.", "linewidth": 1.1}
FOURTH: dict[str, Any] = {"color": "tab:gray", "linestyle": "-", "linewidth": 0.9}

DPI = 90
"""Resolution of the PNGs [dots per inch]."""
PNG_COMPRESS_LEVEL = 3
"""zlib level of the PNGs: a third faster to encode than the default 6, 3 % larger."""


@dataclass(frozen=True)
class Margins:
    """Space around and between the axes of a figure [inch].

    ``left`` holds the y tick labels and y label, ``bottom`` the x ones,
    ``top`` the title; ``hgap`` separates rows (title of the lower panel plus
    the x labels of the upper one, unless they share x), ``wgap`` columns.

    Parameters
    ----------
    left, right, bottom, top, hgap, wgap : float
        The margins and gaps [inch].
    """

    left: float = 0.8
    right: float = 0.2
    bottom: float = 0.5
    top: float = 0.35
    hgap: float = 0.8
    wgap: float = 0.85

    def gridspec(self, size: tuple[float, float], nrows: int, ncols: int) -> dict[str, float]:
        """The `matplotlib.gridspec.GridSpec` fractions for a figure of ``size`` [inch].

        Parameters
        ----------
        size : (float, float)
            Width and height of the figure [inch].
        nrows, ncols : int
            The grid of axes.
        """
        W, H = size
        w = (W - self.left - self.right - (ncols - 1) * self.wgap) / ncols
        h = (H - self.top - self.bottom - (nrows - 1) * self.hgap) / nrows
        if w <= 0.0 or h <= 0.0:
            raise ParameterError(f"margins {self} leave no room for the axes in {W} x {H} in")
        return {
            "left": self.left / W,
            "right": 1.0 - self.right / W,
            "bottom": self.bottom / H,
            "top": 1.0 - self.top / H,
            "wspace": self.wgap / w,
            "hspace": self.hgap / h,
        }


SHARED_X = Margins(hgap=0.35)
"""Margins of panels stacked on one time or frequency axis (x labels on the lowest only)."""


def subplots(
    ax: AxesLike,
    shape: tuple[int, int],
    size: tuple[float, float],
    *,
    sharex: bool = False,
    margins: Margins = Margins(),
) -> tuple[Figure, np.ndarray]:
    """The figure and its ``shape`` grid of axes: the caller's ``ax``, or new ones.

    Parameters
    ----------
    ax : Axes, sequence of Axes or None
        Where to draw (``shape[0] * shape[1]`` axes, row by row), or None for a
        new figure of ``size`` with its own Agg canvas.
    shape : (int, int)
        Rows and columns of panels the plot draws.
    size : (float, float)
        Width and height of a new figure [inch].
    sharex : bool
        New axes share their x axis (tick labels on the lowest row only).
    margins : Margins
        Fixed margins of a new figure.

    Returns
    -------
    (Figure, ndarray of Axes)
        The root figure and the axes with ``shape``.
    """
    nrows, ncols = shape
    if ax is None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=size, dpi=DPI)
        FigureCanvasAgg(fig)
        axes = fig.subplots(
            nrows,
            ncols,
            squeeze=False,
            sharex=sharex,
            gridspec_kw=margins.gridspec(size, nrows, ncols),
        )
        return fig, axes
    axes = np.asarray(ax, dtype=object).reshape(-1)
    if axes.size != nrows * ncols:
        raise ParameterError(
            f"ax must be {nrows * ncols} matplotlib Axes for this plot ({nrows} x {ncols}), "
            f"got {axes.size}"
        )
    return axes[0].figure.figure, axes.reshape(nrows, ncols)


def warm_up() -> None:
    """Import matplotlib's Agg path and load the fonts the figures use, once.

    What the first figure of a process would pay; called before worker processes
    are forked, so that they inherit it instead of each paying it again.
    """
    fig, axes = subplots(None, (1, 1), (1.5, 1.0))
    axes[0, 0].set_title("warm up")
    png_bytes(fig)


def png_bytes(fig: Figure) -> bytes:
    """``fig`` encoded as PNG at `DPI` (one draw of the figure).

    Parameters
    ----------
    fig : Figure
        The figure (any canvas; it is rendered by Agg).
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    return buf.getvalue()


def save_png(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` as a PNG file, atomically (`png_bytes`).

    Parameters
    ----------
    fig : Figure
        The figure.
    path : str or PathLike
        Destination file; its directory must exist.

    Returns
    -------
    pathlib.Path
        The written file.
    """
    return atomic_write(path, png_bytes(fig))
