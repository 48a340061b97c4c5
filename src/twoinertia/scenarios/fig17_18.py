"""Figs. 17-18 and 14(b): the sigmoid-smoothed inverse dead zone on the bench (Section VI).

Same sine, bench and 10 Hz FF pseudo-differential as ``fig13_sine_invdz_bench``
(the inverse dead zone these are compared with):

* ``fig17_sine_sigmoid_paper_bench`` -- the paper's preset ``K_sig = 0.050``,
  ``a = 5000``.
* ``fig17_sine_sigmoid_tuned_bench`` -- ``a = 5000`` with ``K_sig`` tuned by the
  paper's own rule (slope-1 tangent intercept = identified eps = 6 mrad),
  ``K_sig`` = 0.0141. The preset's intercept is 23.7 mrad (see
  `twoinertia.compensation`), so the two differ by a factor 3.5 in ``K_sig``.

Claims: each sigmoid model removes the spike (no motor torque at the
reversals above the uncompensated drive's envelope, `fig11_15.spikes`) and
lowers the peak motor torque without a worse error than the inverse dead
zone, and it clearly improves on no compensation (the paper draws Fig. 17
"with and without" compensation). Stand-ins: the inverse dead zone and no
compensation in place of the sigmoid model. The preset fails the error
claims; the reason is computed from its intercept and the metrics, and the
finding states the tuned model's accuracy against the inverse dead zone's.
"""

from __future__ import annotations

from collections.abc import Callable

from twoinertia.compensation import PAPER_SIGMOID, SigmoidModel
from twoinertia.params import PlantParams
from twoinertia.scenarios.base import sine_case
from twoinertia.scenarios.claims import (
    MOTOR_TORQUE_NOISE_NM,
    TORQUE_NOISE_NM,
    Claim,
    Metrics,
    StandIn,
    Why,
    at_most,
    quantity,
)
from twoinertia.scenarios.fig11_15 import spikes
from twoinertia.scenarios.fig16 import preset_label
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS", "RMS_DECIMALS"]

PAPER = "fig17_sine_sigmoid_paper_bench"
TUNED = "fig17_sine_sigmoid_tuned_bench"
INVDZ = "fig13_sine_invdz_bench"
NOCOMP = "fig12_sine_nocomp_bench"

CASES = (
    sine_case(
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
        bench=True,
    ),
    sine_case(
        TUNED,
        "Figs. 17, 18, 14(b)",
        "sine 1 N m 2 Hz on the bench, sigmoid model, a = 5000 and K_sig tuned to eps "
        "(Section VI rule), FF PD 10 Hz",
        {"compensation": "sigmoid", "f_pd_Hz": 10.0, "a": float(PAPER_SIGMOID.a)},
        tuned=True,
        bench=True,
    ),
)


_NOT_WORSE = {
    "peak_motor_torque_Nm": -MOTOR_TORQUE_NOISE_NM,
    "rms_error_Nm": TORQUE_NOISE_NM,
    "max_error_after_reversal_Nm": TORQUE_NOISE_NM,
}
_IMPROVES = {"rms_error_Nm": -TORQUE_NOISE_NM, "max_error_after_reversal_Nm": -TORQUE_NOISE_NM}


def _vs_invdz(case: str) -> Callable[[Metrics], tuple[bool, str]]:
    def check(m: Metrics) -> tuple[bool, str]:
        spike, at_rev = spikes(m[case], m[NOCOMP])
        ok, numbers = at_most(m[case], m[INVDZ], _NOT_WORSE)
        return ok and not spike, (
            f"sigmoid vs no compensation: {at_rev}; sigmoid vs inverse dead zone: {numbers}"
        )

    return check


def _vs_none(case: str) -> Callable[[Metrics], tuple[bool, str]]:
    def check(m: Metrics) -> tuple[bool, str]:
        ok, numbers = at_most(m[case], m[NOCOMP], _IMPROVES)
        return ok, f"sigmoid vs no compensation: {numbers}"

    return check


def _stand_ins(case: str) -> tuple[StandIn, ...]:
    return (
        StandIn("the inverse dead zone in place of the sigmoid model", {case: INVDZ}),
        StandIn("no compensation in place of the sigmoid model", {case: NOCOMP}),
    )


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


_NO_SPIKE_MARGIN = (
    f"peak |T_M| at reversals not above the uncompensated run's peak |T_M| + "
    f"{MOTOR_TORQUE_NOISE_NM:g} N m (the motor-torque noise); peak |T_M| at least that much "
    f"lower than the inverse dead zone's; RMS and post-reversal error at most "
    f"{TORQUE_NOISE_NM:g} N m (the torque sensor's noise) above it"
)
_IMPROVES_MARGIN = (
    f"RMS and post-reversal error at least {TORQUE_NOISE_NM:g} N m (the torque sensor's noise) "
    "below the uncompensated run's"
)
CLAIMS = (
    Claim(
        "fig17_sigmoid_tuned_no_spike",
        "fig17_18",
        "The sigmoid model (K_sig tuned) removes the spike and lowers the peak motor torque "
        "without a worse error than the inverse dead zone (Figs. 14(b), 17-18)",
        (INVDZ, NOCOMP, TUNED),
        _NO_SPIKE_MARGIN,
        _vs_invdz(TUNED),
        _stand_ins(TUNED),
    ),
    Claim(
        "fig17_sigmoid_paper_no_spike",
        "fig17_18",
        "The sigmoid model with the paper's K_sig = 0.050, a = 5000 removes the spike and "
        "lowers the peak motor torque without a worse error (Figs. 14(b), 17-18)",
        (INVDZ, NOCOMP, PAPER),
        _NO_SPIKE_MARGIN,
        _vs_invdz(PAPER),
        _stand_ins(PAPER),
        _why_preset(INVDZ, "the inverse dead zone", "fig17_sigmoid_tuned_no_spike"),
    ),
    Claim(
        "fig17_sigmoid_tuned_improves",
        "fig17_18",
        "The sigmoid model (K_sig tuned) clearly improves on no compensation (Fig. 17)",
        (NOCOMP, TUNED),
        _IMPROVES_MARGIN,
        _vs_none(TUNED),
        _stand_ins(TUNED)[1:],
    ),
    Claim(
        "fig17_sigmoid_paper_improves",
        "fig17_18",
        "The sigmoid model with the paper's preset clearly improves on no compensation (Fig. 17)",
        (NOCOMP, PAPER),
        _IMPROVES_MARGIN,
        _vs_none(PAPER),
        _stand_ins(PAPER)[1:],
        _why_preset(NOCOMP, "no compensation", "fig17_sigmoid_tuned_improves"),
    ),
)


RMS_DECIMALS = 3
"""Decimals of N m to which the finding compares the RMS errors (within half a unit of the last)."""


def _accuracy_finding(params: PlantParams, m: Metrics) -> dict[str, str]:
    tu, iv, nc, pa = m[TUNED], m[INVDZ], m[NOCOMP], m[PAPER]
    r_tu, r_iv = tu["rms_error_Nm"], iv["rms_error_Nm"]
    unit = 10.0**-RMS_DECIMALS
    differ = quantity(abs(r_tu - r_iv) / 1e-3, "mN m", 2)
    equal = abs(r_tu - r_iv) < 0.5 * unit
    same = f"{'equal' if equal else 'not equal'} to {RMS_DECIMALS} decimals"
    x, eps = PAPER_SIGMOID.intercept, params.eps
    over = f"{x / eps:.1f} times eps" if eps > 0.0 else "more than eps"
    verb = "over-compensates" if x > eps else "under-compensates"
    keeps = "keeps" if equal else "does not keep"
    if spikes(iv, nc)[0] and not spikes(tu, nc)[0]:
        spike = "only removes its motor-torque spike" if equal else "removes its spike"
    else:
        spike = "does not remove a motor-torque spike (see the claims)"
    return {
        "topic": "What the sigmoid model buys (Figs. 14, 17-18)",
        "paper": "clear improvement and no spike; the required maximum motor torque decreases "
        "drastically",
        "ours": f"tuned K_sig: RMS error {quantity(r_tu)} against the inverse dead zone's "
        f"{quantity(r_iv)} ({same}: they differ by {differ}), "
        f"without compensation {quantity(nc['rms_error_Nm'])}; "
        f"peak |T_M| {quantity(tu['peak_motor_torque_Nm'])} against "
        f"{quantity(iv['peak_motor_torque_Nm'])} (at reversals "
        f"{quantity(tu['peak_motor_torque_at_reversal_Nm'])} against "
        f"{quantity(iv['peak_motor_torque_at_reversal_Nm'])})",
        "comment": f"the tuned sigmoid {keeps} the inverse dead zone's accuracy and {spike}. "
        f"The preset {preset_label()} {verb}: its tangent "
        f"intercept is {x * 1e3:.1f} mrad, {over} (max error after reversal "
        f"{quantity(pa['max_error_after_reversal_Nm'])} against "
        f"{quantity(nc['max_error_after_reversal_Nm'])} without compensation, RMS error "
        f"{quantity(pa['rms_error_Nm'])}).",
    }


FINDINGS = (Finding("sigmoid_accuracy", (INVDZ, NOCOMP, TUNED, PAPER), _accuracy_finding),)
