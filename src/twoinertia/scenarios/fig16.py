"""Fig. 16: the backlash compensation models (Section VI, eq. (4)-(5)).

(a) the sigmoid ``zeta(x)`` of eq. (4) for several steepnesses ``a`` at the
preset ``K_sig = 0.050``; (b) the inverse dead zone ``x + eps sign(x)`` and the
smoothed inverse ``zeta'(x)`` of eq. (5), for the paper's preset and for
``K_sig`` tuned by the paper's rule (tangent intercept = eps), with the
slope-1 tangents at ``+-x1``. Memoryless curves, no simulation.

Claim: the preset follows the paper's own tuning rule (it does not): its
intercept matches eps within the resolution eps is identified to
(`twoinertia.scenarios.fig06.eps_resolution` at that experiment's settings).
Stand-in: the rule applied to the full play 2 eps instead of the half-width.
Finding: the preset's intercept against the identified eps, from
`twoinertia.compensation`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from twoinertia.compensation import (
    PAPER_SIGMOID,
    SigmoidModel,
    inverse_dead_zone,
    sigmoid,
)
from twoinertia.params import PlantParams
from twoinertia.scenarios.base import DataResult, data_case
from twoinertia.scenarios.claims import Claim, Metrics, StandIn, quantity, within_resolution
from twoinertia.scenarios.fig06 import experiment_resolution
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS", "A_VALUES", "preset_label"]

A_VALUES = (1000.0, 2500.0, 5000.0, 10000.0)
"""Steepnesses [1/rad] drawn in Fig. 16(a)."""


def _run(params: PlantParams, s: dict[str, Any]) -> DataResult:
    eps = params.eps  # the identified half-width the tuning rule matches
    resolution = experiment_resolution()
    paper = SigmoidModel(s["K_sig"], s["a"])
    tuned = SigmoidModel.tuned(eps, s["a"])
    x = np.linspace(-s["x_max_mrad"], s["x_max_mrad"], int(s["n_points"])) * 1e-3
    data: dict[str, np.ndarray] = {"x_rad": x}
    for a in A_VALUES:
        data[f"sigmoid_a{a:g}_rad"] = np.asarray(sigmoid(x, s["K_sig"], a))
    data["inverse_dead_zone_rad"] = np.asarray(inverse_dead_zone(x, eps))
    data["smoothed_paper_rad"] = np.asarray(paper.smoothed_inverse(x))
    data["smoothed_tuned_rad"] = np.asarray(tuned.smoothed_inverse(x))
    slope_paper = np.gradient(data["smoothed_paper_rad"], x)
    slope_tuned = np.gradient(data["smoothed_tuned_rad"], x)
    metrics = {
        "eps_mrad": eps * 1e3,
        "x1_paper_mrad": paper.x1 * 1e3,
        "intercept_paper_mrad": paper.intercept * 1e3,
        "intercept_paper_over_eps": paper.intercept / eps,
        "K_sig_tuned": tuned.K_sig,
        "x1_tuned_mrad": tuned.x1 * 1e3,
        "intercept_tuned_mrad": tuned.intercept * 1e3,
        "intercept_full_play_mrad": SigmoidModel.tuned(2.0 * eps, s["a"]).intercept * 1e3,
        "eps_resolution_mrad": resolution * 1e3,
        "max_slope_paper": float(np.max(slope_paper)),
        "max_slope_tuned": float(np.max(slope_tuned)),
    }
    settings = {**s, "eps_mrad": eps * 1e3, "K_sig_tuned": tuned.K_sig}
    return metrics, settings, data


CASES = (
    data_case(
        "fig16_models",
        "Fig. 16",
        "sigmoid (eq. 4) for several a; inverse dead zone vs smoothed inverse (eq. 5), "
        "paper preset and tuned K_sig",
        {
            "K_sig": float(PAPER_SIGMOID.K_sig),
            "a": float(PAPER_SIGMOID.a),
            "x_max_mrad": 30.0,
            "n_points": 1201,
        },
        _run,
        uses_base_design=False,
    ),
)


def preset_label(model: SigmoidModel = PAPER_SIGMOID) -> str:
    """``"K_sig = 0.050, a = 5000"``: a sigmoid model's parameters as the paper writes them.

    Parameters
    ----------
    model : SigmoidModel
        Default the paper's preset.
    """
    return f"K_sig = {model.K_sig:.3f}, a = {model.a:g}"


def _c_preset(m: Metrics) -> tuple[bool, str]:
    g = m["fig16_models"]
    x, eps, res = g["intercept_paper_mrad"], g["eps_mrad"], g["eps_resolution_mrad"]
    parts = [
        f"tangent intercept of {preset_label()}: {quantity(x, 'mrad')}",
        f"identified eps {quantity(eps, 'mrad')} (resolved to {quantity(res, 'mrad')})",
        f"the rule gives K_sig = {g['K_sig_tuned']:.4f}",
    ]
    return within_resolution(x, eps, res), "; ".join(parts)


def _why_preset(m: Metrics, params: PlantParams) -> str:
    g = m["fig16_models"]
    x, eps = g["intercept_paper_mrad"], g["eps_mrad"]
    if within_resolution(x, 2.0 * eps, g["eps_resolution_mrad"]):
        what = (
            f"it matches the full play 2 eps = {2.0 * eps:g} mrad: the rule applied to the "
            "full play instead of the half-width."
        )
    else:
        what = (
            f"neither eps = {eps:g} mrad nor the full play 2 eps = {2.0 * eps:g} mrad explains it."
        )
    return (
        f"The intercept of the preset is {x:.1f} mrad; {what} "
        f"The rule with eps = {eps:g} mrad gives K_sig = {g['K_sig_tuned']:.4f}."
    )


CLAIMS = (
    Claim(
        "fig16_preset_matches_rule",
        "fig16",
        "K_sig = 0.050 follows from the paper's tuning rule (tangent intercept = identified "
        "dead-zone width) at a = 5000 (Section VI)",
        ("fig16_models",),
        "intercept within the resolution of the identified eps (fig06's: one sample at twice "
        "the reversal speed, two encoder counts)",
        _c_preset,
        (
            StandIn(
                "the rule applied to the full play 2 eps",
                metrics={"fig16_models": {"intercept_paper_mrad": "intercept_full_play_mrad"}},
            ),
        ),
        _why_preset,
    ),
)


def _preset_finding(params: PlantParams, m: Metrics) -> dict[str, str]:
    eps_mrad = params.eps * 1e3
    if params.eps > 0.0:
        tuned = SigmoidModel.tuned(params.eps, PAPER_SIGMOID.a)
        rule = f"the rule gives K_sig = {tuned.K_sig:.4f}"
    else:
        rule = "without backlash the rule has no width to match"
    return {
        "topic": f"Sigmoid preset {preset_label()} (Section VI)",
        "paper": "K_sig tuned by matching the tangent intercept to the identified width",
        "ours": f"intercept of the preset {PAPER_SIGMOID.intercept * 1e3:.1f} mrad vs "
        f"eps = {eps_mrad:.1f} mrad; {rule}",
        "comment": "both are run (fig17_sine_sigmoid_paper_bench and "
        "fig17_sine_sigmoid_tuned_bench); neither is corrected.",
    }


FINDINGS = (Finding("sigmoid_preset", (), _preset_finding),)
