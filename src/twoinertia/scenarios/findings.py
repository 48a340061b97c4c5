"""Where the paper does not add up: the `Finding` type and the discrepancy rows.

A finding is a place where the paper's text and this reproduction differ,
stated by the figure module it belongs to (``FINDINGS``, next to its cases and
claims) and computed from the case metrics and the model (`twoinertia.model`,
`twoinertia.compensation`): its prose carries no typed-in number of ours, only
the paper's own values, which are named constants. `rows` adds one row per
failed claim.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from twoinertia.params import PlantParams
from twoinertia.scenarios.claims import Metrics

__all__ = ["Finding", "rows", "plant_name"]

Row = dict[str, str]
"""One discrepancy: ``topic``, ``paper``, ``ours``, ``comment``."""


@dataclass(frozen=True)
class Finding:
    """A discrepancy between the paper and the reproduction, computed on demand.

    Parameters
    ----------
    id : str
        Stable identifier.
    cases : tuple of str
        The cases whose metrics it reads; it is reported only when all ran
        (empty: it reads only the model and is always reported).
    describe : callable
        ``describe(params, m) -> {"topic", "paper", "ours", "comment"}``.
    """

    id: str
    cases: tuple[str, ...]
    describe: Callable[[PlantParams, Metrics], Row]


def plant_name(params: PlantParams) -> str:
    """``"Table I"`` for the paper's plant (any eps), else ``"the given plant"``.

    Parameters
    ----------
    params : PlantParams
        The plant the cases ran on.
    """
    return (
        "Table I" if params.replace(eps=PlantParams().eps) == PlantParams() else "the given plant"
    )


def rows(
    findings: Iterable[Finding],
    params: PlantParams,
    metrics: Metrics,
    claims: Iterable[Mapping[str, Any]],
) -> list[Row]:
    """The findings whose cases ran, then one row per failed claim.

    Parameters
    ----------
    findings : iterable of Finding
        In report order.
    params : PlantParams
        The plant the cases ran on.
    metrics : mapping
        ``metrics[case][metric]`` of the cases that ran.
    claims : iterable of dict
        Checked claims (`twoinertia.scenarios.claims.evaluate`).
    """
    out = [f.describe(params, metrics) for f in findings if all(k in metrics for k in f.cases)]
    for c in claims:
        if not c["passed"]:
            out.append(
                {
                    "topic": f"Failed claim {c['id']}",
                    "paper": c["statement"],
                    "ours": c["evidence"],
                    "comment": c.get("why_if_failed")
                    or f"fails the stated margin ({c['margin']}); no model change was made "
                    "to make it pass.",
                }
            )
    return out
