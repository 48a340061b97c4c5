"""Figs. 17-18 and 14(b): the sigmoid-smoothed inverse dead zone on the bench (Section VI).

Same sine, bench and 10 Hz FF pseudo-differential as ``fig13_sine_invdz_bench``
(the inverse dead zone these are compared with):

* ``fig17_sine_sigmoid_paper_bench`` -- the paper's preset ``K_sig = 0.050``,
  ``a = 5000``.
* ``fig17_sine_sigmoid_tuned_bench`` -- ``a = 5000`` with ``K_sig`` tuned by the
  paper's own rule (slope-1 tangent intercept = identified eps = 6 mrad),
  ``K_sig`` = 0.0141. The preset's intercept is 23.7 mrad (see
  `twoinertia.compensation`), so the two differ by a factor 3.5 in ``K_sig``.

Claims: each sigmoid model removes the spike without a worse error than the
inverse dead zone, and improves on no compensation. The preset fails the
error claims; the reason is computed from its intercept and the metrics.
"""

from __future__ import annotations

from collections.abc import Callable

from twoinertia.compensation import PAPER_SIGMOID, SigmoidModel
from twoinertia.params import PlantParams
from twoinertia.scenarios.claims import (
    BETTER,
    HALF,
    NOT_WORSE,
    PEAK_LOWER,
    Claim,
    Metrics,
    Why,
    at_most,
    quantity,
    versus,
)
from twoinertia.scenarios.fig11_15 import make_sine_bench_case
from twoinertia.scenarios.fig16 import preset_label
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS"]

PAPER = "fig17_sine_sigmoid_paper_bench"
TUNED = "fig17_sine_sigmoid_tuned_bench"
INVDZ = "fig13_sine_invdz_bench"
NOCOMP = "fig12_sine_nocomp_bench"

CASES = (
    make_sine_bench_case(
        PAPER,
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
        TUNED,
        "Figs. 17, 18, 14(b)",
        "sine 1 N m 2 Hz on the bench, sigmoid model, a = 5000 and K_sig tuned to eps "
        "(Section VI rule), FF PD 10 Hz",
        {"compensation": "sigmoid", "f_pd_Hz": 10.0, "a": float(PAPER_SIGMOID.a)},
        tuned=True,
    ),
)


_NO_SPIKE = {
    "peak_motor_torque_at_reversal_Nm": HALF,
    "peak_motor_torque_Nm": PEAK_LOWER,
    "rms_error_Nm": NOT_WORSE,
    "max_error_after_reversal_Nm": NOT_WORSE,
}


def _vs_invdz(case: str) -> Callable[[Metrics], tuple[bool, str]]:
    def check(m: Metrics) -> tuple[bool, str]:
        ok, numbers = at_most(m[case], m[INVDZ], _NO_SPIKE)
        return ok, f"sigmoid vs inverse dead zone: {numbers}"

    return check


def _vs_none(case: str) -> Callable[[Metrics], tuple[bool, str]]:
    def check(m: Metrics) -> tuple[bool, str]:
        sg, nc = m[case], m[NOCOMP]
        ok = sg["rms_error_Nm"] <= BETTER * nc["rms_error_Nm"]
        return ok, (
            f"RMS error: sigmoid {quantity(sg['rms_error_Nm'])}, no compensation "
            f"{quantity(nc['rms_error_Nm'])}; max error after reversal "
            f"{versus(sg, nc, 'max_error_after_reversal_Nm')}"
        )

    return check


def _why_preset(other: str, other_name: str, tuned_claim: str) -> Why:
    """Why a claim of the preset fails: its intercept against eps, and the tuned model's result."""

    def why(m: Metrics, params: PlantParams) -> str:
        x, eps = PAPER_SIGMOID.intercept, params.eps
        if eps > 0.0:
            ratio = f"{x / eps:.1f} times"
            K_sig = SigmoidModel.tuned(eps, PAPER_SIGMOID.a).K_sig
            rule = f"K_sig tuned by the paper's own rule ({K_sig:.4f})"
        else:
            ratio, rule = "more than", "K_sig tuned by the paper's own rule"
        sibling = next(c for c in CLAIMS if c.id == tuned_claim)
        if all(k in m for k in sibling.cases):
            verdict = "passes" if sibling.check(m)[0] else "fails"
            tuned = f"the sigmoid model {verdict} the same claim ({tuned_claim})"
        else:
            tuned = f"see {tuned_claim} (not run here)"
        p, o = m[PAPER], m[other]
        return (
            f"The preset {preset_label()} has a slope-1 tangent intercept of {x * 1e3:.1f} mrad, "
            f"{ratio} the identified eps = {eps * 1e3:g} mrad, so the FF pushes the motor "
            f"across {ratio} the gap at every reversal: T_s overshoots after each reversal "
            f"(max error after reversal {quantity(p['max_error_after_reversal_Nm'])} against "
            f"{quantity(o['max_error_after_reversal_Nm'])} with {other_name}). With {rule} "
            f"{tuned}."
        )

    return why


CLAIMS = (
    Claim(
        "fig17_sigmoid_tuned_no_spike",
        "fig17_18",
        "The sigmoid model (K_sig tuned) removes the spike and lowers the peak motor torque "
        "without a worse error than the inverse dead zone (Figs. 14(b), 17-18)",
        (INVDZ, TUNED),
        f"peak |T_M| at reversals at most {HALF:g}x, peak |T_M| at most {PEAK_LOWER:g}x, "
        f"RMS and post-reversal error at most {NOT_WORSE:g}x the inverse dead zone's",
        _vs_invdz(TUNED),
    ),
    Claim(
        "fig17_sigmoid_paper_no_spike",
        "fig17_18",
        "The sigmoid model with the paper's K_sig = 0.050, a = 5000 removes the spike and "
        "lowers the peak motor torque without a worse error (Figs. 14(b), 17-18)",
        (INVDZ, PAPER),
        f"as above: {HALF:g}x, {PEAK_LOWER:g}x, {NOT_WORSE:g}x",
        _vs_invdz(PAPER),
        _why_preset(INVDZ, "the inverse dead zone", "fig17_sigmoid_tuned_no_spike"),
    ),
    Claim(
        "fig17_sigmoid_tuned_improves",
        "fig17_18",
        "The sigmoid model (K_sig tuned) clearly improves on no compensation (Fig. 17)",
        (NOCOMP, TUNED),
        f"RMS error at most {BETTER:g}x uncompensated",
        _vs_none(TUNED),
    ),
    Claim(
        "fig17_sigmoid_paper_improves",
        "fig17_18",
        "The sigmoid model with the paper's preset clearly improves on no compensation (Fig. 17)",
        (NOCOMP, PAPER),
        f"RMS error at most {BETTER:g}x uncompensated",
        _vs_none(PAPER),
        _why_preset(NOCOMP, "no compensation", "fig17_sigmoid_tuned_improves"),
    ),
)
FINDINGS: tuple[Finding, ...] = ()
