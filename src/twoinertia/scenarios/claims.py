"""How the paper's claims are judged: the `Claim` type, the margins, the evaluation.

Each figure module (`twoinertia.scenarios.fig04_05`, ...) states the claims
of its figure in ``CLAIMS`` next to the cases they need; `twoinertia.scenarios`
collects them in order. A claim is checked from case metrics
(``m[case][metric]``) against a margin named here, so that the report, the
claim tests and the docs quote the same numbers. Nothing is tuned to make a
claim pass.

A claim that fails says why where the reason is understood
(``why_if_failed``); that text, like the evidence, is computed from the
metrics and the model, never typed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from twoinertia.params import PlantParams

__all__ = ["Claim", "Metrics", "at_most", "evaluate", "quantity", "versus"]

Metrics = Mapping[str, Mapping[str, float]]
"""``m[case][metric]``: the metrics of the cases that ran."""

# Margins of the claims (named so that the report and the tests quote the same numbers).
MORE_FACTOR = 2.0  # "larger": at least twice
STUCK_EXTRA_S = 5e-3  # "sticks": at least 10 samples longer than the linear plant
HALF = 0.5  # "shortens": at most half
BETTER = 0.9  # "lowers the error": at least 10 % lower
NOT_WORSE = 1.1  # "without a worse error": at most 10 % higher
SUPPRESS = 0.95  # "suppress the maximum amplitude": at least 5 % lower
# "holds X under the disturbance": RMS error of X at most 1/4 of the other mode's.
HOLD_FACTOR = 0.25
FINAL_TOL_NM = 0.02  # final value within 2 % of the 1 N m reference
ESTIMATE_TOL_NM = 0.1  # RFOB vs sensor: RMS difference at most 10 % of the 1 N m amplitude
PEAK_LOWER = 0.75  # "lowers the peak motor torque": at least 25 % lower
FREQ_RTOL = 0.02  # fitted resonance/antiresonance within 2 % of Table I's
PARAM_RTOL = 0.05  # fitted J_M, J_L, K within 5 %
EPS_RTOL = 0.10  # identified eps within 10 % of the true 6 mrad
INTERCEPT_RTOL = 0.10  # preset's tangent intercept within 10 % of eps (the paper's own rule)

Check = Callable[[Metrics], tuple[bool, str]]
Why = Callable[[Metrics, PlantParams], str]


@dataclass(frozen=True)
class Claim:
    """A statement of the paper, checked from case metrics.

    Parameters
    ----------
    id : str
        Stable identifier, ``figNN_...``.
    figure : str
        Id of the figure of `twoinertia.plots.FIGURES` that shows it.
    statement : str
        The paper's statement (its own numbers, where it gives them).
    cases : tuple of str
        The cases whose metrics it needs; it is checked only when all ran.
    margin : str
        The tolerance in words (built from the named margins).
    check : callable
        ``check(m) -> (passed, evidence)``; ``evidence`` quotes the numbers.
    why_if_failed : callable, optional
        ``why_if_failed(m, params) -> str``: the understood reason, shown when
        the claim fails; computed from the metrics and the model.
    """

    id: str
    figure: str
    statement: str
    cases: tuple[str, ...]
    margin: str
    check: Check
    why_if_failed: Why | None = None


def quantity(x: float | None, unit: str = "N m", digits: int = 4) -> str:
    """``x`` with ``digits`` significant digits and its unit; ``NaN`` if not finite.

    Parameters
    ----------
    x : float or None
        The value.
    unit : str
        Its unit, appended after a space.
    digits : int
        Significant digits.
    """
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "NaN"
    return f"{x:.{digits}g} {unit}".rstrip()


def versus(a: Mapping[str, float], b: Mapping[str, float], metric: str, unit: str = "N m") -> str:
    """``"<a> vs <b>"``: one metric of two cases, as `quantity` writes them.

    Parameters
    ----------
    a, b : mapping
        The metrics of the two cases.
    metric : str
        The metric's name.
    unit : str
        Its unit.
    """
    return f"{quantity(a[metric], unit)} vs {quantity(b[metric], unit)}"


LABELS: dict[str, tuple[str, str]] = {
    "stuck_time_s": ("stuck time", "s"),
    "rms_error_Nm": ("RMS error", "N m"),
    "max_error_after_reversal_Nm": ("max error after reversal", "N m"),
    "peak_motor_torque_at_reversal_Nm": ("peak |T_M| at reversals", "N m"),
    "peak_motor_torque_Nm": ("peak |T_M|", "N m"),
}
"""How the evidence names a metric, and its unit."""


def at_most(
    a: Mapping[str, float], b: Mapping[str, float], factors: Mapping[str, float]
) -> tuple[bool, str]:
    """Whether ``a[k] <= factor * b[k]`` for every metric ``k`` of ``factors``, and the numbers.

    Parameters
    ----------
    a, b : mapping
        The metrics of the case judged and of the case it is compared with.
    factors : mapping
        Metric name (a key of `LABELS`) -> the margin factor.
    """
    ok = all(a[k] <= f * b[k] for k, f in factors.items())
    return ok, "; ".join(f"{LABELS[k][0]} {versus(a, b, k, LABELS[k][1])}" for k in factors)


def evaluate(
    claims: Iterable[Claim], metrics: Metrics, params: PlantParams | None = None
) -> list[dict[str, Any]]:
    """Check every claim whose cases are all in ``metrics`` (the others are skipped).

    Parameters
    ----------
    claims : iterable of Claim
        The claims, in report order.
    metrics : mapping
        ``metrics[case][metric]`` of the cases that ran.
    params : PlantParams, optional
        The plant the cases ran on (default Table I); the failure reasons use it.

    Returns
    -------
    list of dict
        One entry per checked claim: ``id``, ``figure``, ``statement``,
        ``passed``, ``evidence``, ``margin``, ``cases``, ``why_if_failed``
        (empty when it passed).
    """
    params = PlantParams() if params is None else params
    out = []
    for c in claims:
        if not all(k in metrics for k in c.cases):
            continue
        passed, evidence = c.check(metrics)
        why = "" if passed or c.why_if_failed is None else c.why_if_failed(metrics, params)
        out.append(
            {
                "id": c.id,
                "figure": c.figure,
                "statement": c.statement,
                "passed": bool(passed),
                "evidence": evidence,
                "margin": c.margin,
                "cases": list(c.cases),
                "why_if_failed": why,
            }
        )
    return out
