"""The figures of the paper, drawn from case results on bare matplotlib figures.

* `twoinertia.plots.style` -- line styles, the figure and axes every plot draws
  on (an Agg canvas, never pyplot, no backend switch), fixed margins, PNG output
  (`save_png`, the one place figures are written);
* `twoinertia.plots.paper` -- one function per figure group: results and an
  optional ``ax`` in, the `matplotlib.figure.Figure` out;
* `twoinertia.plots.registry` -- `FIGURES`: id, caption, cases and plot of each
  figure of the report.

matplotlib is imported when the first figure is made, not with this package.
"""

from twoinertia.plots.paper import (
    plot_case,
    plot_fig04_05,
    plot_fig06,
    plot_fig08,
    plot_fig09,
    plot_fig10,
    plot_fig11,
    plot_fig12_13,
    plot_fig14,
    plot_fig15,
    plot_fig16,
    plot_fig17_18,
)
from twoinertia.plots.registry import FIGURES, PaperFigure, figures_for
from twoinertia.plots.style import MAIN, OTHER, REF, THIRD, png_bytes, save_png

__all__ = [
    "FIGURES",
    "MAIN",
    "OTHER",
    "PaperFigure",
    "REF",
    "THIRD",
    "figures_for",
    "plot_case",
    "plot_fig04_05",
    "plot_fig06",
    "plot_fig08",
    "plot_fig09",
    "plot_fig10",
    "plot_fig11",
    "plot_fig12_13",
    "plot_fig14",
    "plot_fig15",
    "plot_fig16",
    "plot_fig17_18",
    "png_bytes",
    "save_png",
]
