"""`twoinertia.ident._stats.t_quantile` against `scipy.stats` (the reference distributions)."""

from __future__ import annotations

import math

import pytest
import scipy.stats

from twoinertia.ident._stats import CONFIDENCE, t_quantile


@pytest.mark.parametrize("dof", [1.0, 2.0, 4.5, 30.0, 1e4])
def test_t_quantile_is_scipy_stats_t_ppf(dof: float) -> None:
    assert t_quantile(dof) == scipy.stats.t.ppf(0.5 + CONFIDENCE / 2, dof)


def test_t_quantile_of_infinite_dof_is_the_normal_quantile() -> None:
    assert t_quantile(math.inf) == scipy.stats.norm.ppf(0.5 + CONFIDENCE / 2)


def test_t_quantile_clips_dof_below_one() -> None:
    assert t_quantile(0.2) == t_quantile(1.0)
