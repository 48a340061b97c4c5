"""The figures of the report: id, caption, the cases each needs and how it is drawn.

`FIGURES` lists every figure group of the paper in report order; a figure is
drawn when all its cases ran (`PaperFigure.draw`), once, by the function of
`twoinertia.plots.paper` that draws it. Ids are the PNG file stems and the
HTML anchors the claims link to (`twoinertia.scenarios.claims.Claim.figure`).
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from twoinertia.plots import paper

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from twoinertia.scenarios.base import CaseResult

__all__ = ["FIGURES", "PaperFigure", "figures_for"]


@dataclass(frozen=True)
class PaperFigure:
    """One figure of the report.

    Parameters
    ----------
    id : str
        File stem and HTML anchor, e.g. ``"fig12_13"``.
    caption : str
        The caption under the figure.
    cases : tuple of str
        The cases it shows, in the order its plot function takes them.
    plot : callable
        ``plot(*results) -> Figure`` (a function of `twoinertia.plots.paper`).
    """

    id: str
    caption: str
    cases: tuple[str, ...]
    plot: Callable[..., Figure]

    def draw(self, results: Mapping[str, CaseResult]) -> Figure:
        """The figure, from the results of its `cases` (a new figure, not yet rendered).

        Parameters
        ----------
        results : mapping of str to CaseResult
            At least the results of `cases`.
        """
        return self.plot(*(results[name] for name in self.cases))


FIGURES: tuple[PaperFigure, ...] = (
    PaperFigure(
        "fig04_05",
        "FRFs from the motor torque to theta_M (Fig. 4) and theta_L (Fig. 5): "
        "Table I model (dotted), fitted model (blue), bench H1 estimate (red dashed).",
        ("fig04_frf",),
        paper.plot_fig04_05,
    ),
    PaperFigure(
        "fig06",
        "Backlash identification: torsion angle with separation (t1) and contact (t2) instants.",
        ("fig06_backlash",),
        paper.plot_fig06,
    ),
    PaperFigure(
        "fig08",
        "Step responses of the joint torque without (blue) and with (red dashed) "
        "the load-side servo, ideal simulation.",
        ("fig08_step_free", "fig08_step_servo"),
        paper.plot_fig08,
    ),
    PaperFigure(
        "fig08_bandwidth",
        "Why Fig. 8 depends on the design: overshoot (a) and transient RMS error (b) of the "
        "step without (blue) and with (red dashed) the load-side servo against the "
        "velocity-loop bandwidth, the design's DOB ratio and torque PI kept (ideal loop); the "
        "dotted line marks the default design.",
        ("fig08_bandwidth",),
        paper.plot_fig08_bandwidth,
    ),
    PaperFigure(
        "fig09",
        "Sinusoidal response with backlash: inverse dead zone (blue), no "
        "compensation (red dashed), linear plant (green).",
        ("fig09_sine_nocomp", "fig09_sine_invdz", "fig09_sine_linear"),
        paper.plot_fig09,
    ),
    PaperFigure(
        "fig10",
        "Load-side step disturbance: LTC (blue) vs JTC (red dashed), "
        "joint torque (a) and load-side torque (b).",
        ("fig10_disturbance_jtc", "fig10_disturbance_ltc"),
        paper.plot_fig10,
    ),
    PaperFigure(
        "fig11",
        "Bench step: RFOB estimate (blue) vs torque sensor (red dashed).",
        ("fig11_step_bench",),
        paper.plot_fig11,
    ),
    PaperFigure(
        "fig12_13",
        "Bench sine with backlash, no compensation (Fig. 12) and inverse dead "
        "zone with the lowered FF pseudo-differential (Fig. 13).",
        ("fig12_sine_nocomp_bench", "fig13_sine_invdz_bench"),
        paper.plot_fig12_13,
    ),
    PaperFigure(
        "fig14",
        "Motor torque: inverse dead zone (a) and sigmoid model (b).",
        (
            "fig13_sine_invdz_bench",
            "fig17_sine_sigmoid_tuned_bench",
            "fig17_sine_sigmoid_paper_bench",
        ),
        paper.plot_fig14,
    ),
    PaperFigure(
        "fig15",
        "Bench load disturbance: LTC (blue) vs JTC (red dashed).",
        ("fig15_disturbance_jtc_bench", "fig15_disturbance_ltc_bench"),
        paper.plot_fig15,
    ),
    PaperFigure(
        "fig16",
        "Compensation models: sigmoid for several a (a); inverse dead zone and "
        "smoothed inverse, tuned and paper K_sig (b).",
        ("fig16_models",),
        paper.plot_fig16,
    ),
    PaperFigure(
        "fig17_18",
        "Bench sine with and without compensation: sigmoid model with tuned K_sig (blue), "
        "no compensation (red dashed), inverse dead zone (grey), paper K_sig (green); zoom "
        "(Fig. 18).",
        (
            "fig12_sine_nocomp_bench",
            "fig13_sine_invdz_bench",
            "fig17_sine_sigmoid_tuned_bench",
            "fig17_sine_sigmoid_paper_bench",
        ),
        paper.plot_fig17_18,
    ),
)


def figures_for(cases: Collection[str]) -> list[PaperFigure]:
    """The figures of `FIGURES` whose cases are all in ``cases``, in report order.

    Parameters
    ----------
    cases : collection of str
        Names of the cases that ran (or will run).
    """
    return [f for f in FIGURES if all(c in cases for c in f.cases)]
