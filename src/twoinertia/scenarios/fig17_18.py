"""Figs. 17-18 and 14(b): the sigmoid-smoothed inverse dead zone on the bench (Section VI).

Same sine, bench and 10 Hz FF pseudo-differential as ``fig13_sine_invdz_bench``
(the inverse dead zone these are compared with):

* ``fig17_sine_sigmoid_paper_bench`` -- the paper's preset ``K_sig = 0.050``,
  ``a = 5000``.
* ``fig17_sine_sigmoid_tuned_bench`` -- ``a = 5000`` with ``K_sig`` tuned by the
  paper's own rule (slope-1 tangent intercept = identified eps = 6 mrad),
  ``K_sig`` = 0.0141. The preset's intercept is 23.7 mrad (see
  `twoinertia.compensation`), so the two differ by a factor 3.5 in ``K_sig``.
"""

from __future__ import annotations

from twoinertia.compensation import PAPER_SIGMOID
from twoinertia.scenarios.fig11_15 import make_sine_bench_case

__all__ = ["CASES"]

CASES = (
    make_sine_bench_case(
        "fig17_sine_sigmoid_paper_bench",
        "Figs. 17, 18, 14(b)",
        "sine 1 N m 2 Hz on the bench, sigmoid model, paper preset K_sig = 0.050, a = 5000, "
        "FF PD 10 Hz",
        {
            "compensation": "sigmoid",
            "f_pd_Hz": 10.0,
            "K_sig": float(PAPER_SIGMOID.K_sig),
            "a": float(PAPER_SIGMOID.a),
        },
    ),
    make_sine_bench_case(
        "fig17_sine_sigmoid_tuned_bench",
        "Figs. 17, 18, 14(b)",
        "sine 1 N m 2 Hz on the bench, sigmoid model, a = 5000 and K_sig tuned to eps "
        "(Section VI rule), FF PD 10 Hz",
        {"compensation": "sigmoid", "f_pd_Hz": 10.0, "a": float(PAPER_SIGMOID.a)},
        tuned=True,
    ),
)
