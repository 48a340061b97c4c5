"""The figures of the paper, drawn from case results on bare matplotlib figures.

* `twoinertia.plots.style` -- line styles, the figure and axes every plot draws
  on (an Agg canvas, never pyplot, no backend switch), fixed margins, PNG output
  (`save_png`, the one place figures are written);
* `twoinertia.plots.paper` -- one function per figure group (``plot_fig09``...):
  results and an optional ``ax`` in, the `matplotlib.figure.Figure` out, and
  `plot_case` for any case;
* `twoinertia.plots.registry` -- `FIGURES`: id, caption, cases and plot of each
  figure of the report.

matplotlib is imported when the first figure is made, not with this package.
"""

from twoinertia.plots.paper import plot_case
from twoinertia.plots.registry import FIGURES, PaperFigure, figures_for
from twoinertia.plots.style import png_bytes, save_png

__all__ = ["FIGURES", "PaperFigure", "figures_for", "plot_case", "png_bytes", "save_png"]
