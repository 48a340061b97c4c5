"""Fig. 16: the backlash compensation models (Section VI, eq. (4)-(5)).

(a) the sigmoid ``zeta(x)`` of eq. (4) for several steepnesses ``a`` at the
preset ``K_sig = 0.050``; (b) the inverse dead zone ``x + eps sign(x)`` and the
smoothed inverse ``zeta'(x)`` of eq. (5), for the paper's preset and for
``K_sig`` tuned by the paper's rule (tangent intercept = eps), with the
slope-1 tangents at ``+-x1``. Memoryless curves, no simulation.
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
from twoinertia.scenarios.base import Case, CaseResult

__all__ = ["CASES", "A_VALUES"]

A_VALUES = (1000.0, 2500.0, 5000.0, 10000.0)
"""Steepnesses [1/rad] drawn in Fig. 16(a)."""


def _run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
    eps = params.eps  # the identified half-width the tuning rule matches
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
        "max_slope_paper": float(np.max(slope_paper)),
        "max_slope_tuned": float(np.max(slope_tuned)),
    }
    settings = {**s, "eps_mrad": eps * 1e3, "K_sig_tuned": tuned.K_sig}
    return CaseResult("fig16_models", "Fig. 16", {}, metrics, settings, data, primary="data")


CASES = (
    Case(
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
    ),
)
