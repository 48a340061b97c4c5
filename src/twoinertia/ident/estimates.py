"""One backlash-width estimate (of one method), as every estimator returns it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["BacklashEstimate", "num"]


def num(x: float) -> float | None:
    """``float(x)``, or None for NaN/inf (strict JSON)."""
    return float(x) if math.isfinite(x) else None


@dataclass(frozen=True, eq=False)
class BacklashEstimate:
    """The dead-zone half-width ``eps`` by one method.

    Attributes
    ----------
    method : str
        ``"contact"`` (backlash angle on the contact plateaus, needs the
        motor-side model), ``"angles"`` or ``"integral"`` (the paper's eq. (1)).
    eps : float
        Half-width [rad].
    eps_std : float
        Standard deviation of one traversal's half-width [rad] (NaN for one).
    ci : (float, float)
        95 % confidence interval of ``eps`` [rad]: the spread over traversals
        (Student t), widened by the propagated model uncertainty for
        ``"contact"``. It does not contain the bias of a method; for the
        paper's methods that bias is described in the result's notes.
    traversals : list of (float, float, float)
        Per gap crossing: separation ``t1`` [s], contact ``t2`` [s], full
        width ``2 eps`` on it [rad].
    n_rejected : int
        Crossings not used (cut by the record ends, unsettled, outliers).
    details : dict
        Method-specific values (SI), e.g. the plateau levels.
    """

    method: str
    eps: float
    eps_std: float
    ci: tuple[float, float]
    traversals: list[tuple[float, float, float]]
    n_rejected: int
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def n_traversals(self) -> int:
        """Number of crossings used."""
        return len(self.traversals)

    def to_dict(self) -> dict[str, Any]:
        """SI floats for JSON (NaN becomes None)."""
        return {
            "method": self.method,
            "eps": num(self.eps),
            "eps_std": num(self.eps_std),
            "eps_ci": [num(v) for v in self.ci],
            "n_traversals": self.n_traversals,
            "n_rejected": self.n_rejected,
            "traversals": [
                {"t1": num(a), "t2": num(b), "width": num(w)} for a, b, w in self.traversals
            ],
            **{k: _jsonable(v) for k, v in self.details.items()},
        }


def _jsonable(v: Any) -> Any:
    if isinstance(v, float):
        return num(v)
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    return v
