"""Small robust-statistics helpers shared by the identification modules."""

from __future__ import annotations

import math

import numpy as np
import scipy.special
from numpy.typing import NDArray

__all__ = ["CONFIDENCE", "grid_step", "mean_interval", "robust_std", "t_quantile", "two_levels"]

# Level of every confidence interval the identification reports.
CONFIDENCE = 0.95

_MAD_TO_STD = 1.4826


def robust_std(x: NDArray[np.float64]) -> float:
    """Standard deviation from the median absolute deviation (1.4826 MAD); 0 for no data."""
    return float(_MAD_TO_STD * np.median(np.abs(x - np.median(x)))) if x.size else 0.0


def two_levels(x: NDArray[np.float64]) -> tuple[float, float, float]:
    """Two-means split of ``x``; returns the levels (lo, hi) and their spread.

    Cluster medians and MADs keep the few samples in transit from pulling the levels.
    """
    lo, hi = np.percentile(x, [5.0, 95.0])
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        a, b = x[x < mid], x[x >= mid]
        if a.size == 0 or b.size == 0:
            break
        new = float(np.median(a)), float(np.median(b))
        if new == (lo, hi):
            break
        lo, hi = new
    mid = 0.5 * (lo + hi)
    spread = max(robust_std(x[x < mid]), robust_std(x[x >= mid]))
    return float(lo), float(hi), spread


def t_quantile(dof: float) -> float:
    """Two-sided Student-t quantile of `CONFIDENCE` (normal quantile for dof = inf).

    From `scipy.special` (the functions behind ``scipy.stats.t.ppf`` and
    ``norm.ppf``, same values): importing `scipy.stats` costs 0.4 s.
    """
    if not math.isfinite(dof):
        return float(scipy.special.ndtri(0.5 + CONFIDENCE / 2))
    return float(scipy.special.stdtrit(max(dof, 1.0), 0.5 + CONFIDENCE / 2))


def mean_interval(values: NDArray[np.float64]) -> tuple[float, float, tuple[float, float]]:
    """Mean, sample standard deviation and the `CONFIDENCE` t-interval of the mean.

    NaN standard deviation and interval for fewer than two values.
    """
    m = float(np.mean(values))
    if values.size < 2:
        return m, math.nan, (math.nan, math.nan)
    s = float(np.std(values, ddof=1))
    h = t_quantile(values.size - 1) * s / math.sqrt(values.size)
    return m, s, (m - h, m + h)


def grid_step(y: NDArray[np.float64]) -> float:
    """Quantization step of ``y`` [its unit] if its values lie on a uniform grid, else 0."""
    d = np.abs(np.diff(y.ravel()))
    d = d[d > 0]
    if d.size == 0:
        return 0.0
    q = float(np.min(d))
    k = (y - y.flat[0]) / q
    return q if np.allclose(k, np.round(k), rtol=0.0, atol=1e-3) else 0.0
