"""`estimate_frf` with the period in seconds and trimming to whole periods.

Reference: the same estimator on the record cut by hand to whole periods
(``Log.head``), so trimming must give bit-identical FRFs; the period in samples
is ``period_s / dt`` by definition.
"""

from __future__ import annotations

import numpy as np
import pytest

from twoinertia.errors import LogError, ParameterError
from twoinertia.ident import Log, estimate_frf

DT = 5e-4  # s
PERIOD = 400  # samples, 0.2 s
EXTRA = 123  # samples after the last whole period


@pytest.fixture(scope="module")
def log() -> Log:
    rng = np.random.default_rng(8)
    n = 6 * PERIOD + EXTRA
    u = np.tile(rng.standard_normal(PERIOD), 7)[:n]
    # Any causal response will do: the test compares two paths through one estimator.
    theta_M = np.convolve(u, np.exp(-np.arange(50) / 10.0))[:n] * 1e-3
    theta_L = np.convolve(u, np.exp(-np.arange(50) / 20.0))[:n] * 1e-3
    t = np.arange(n) * DT
    return Log(t=t, tau_M=u, theta_M=theta_M, theta_L=theta_L, source="synthetic.csv")


def test_trim_equals_cutting_by_hand(log: Log) -> None:
    got = estimate_frf(log, period_s=PERIOD * DT, trim=True)
    ref = estimate_frf(log.head(log.n - EXTRA), period=PERIOD)
    for k in ("f", "H_M", "H_L", "H_tors", "rel_std_M"):
        np.testing.assert_array_equal(getattr(got, k), getattr(ref, k), err_msg=k)
    assert got.n_averages == ref.n_averages == 5
    assert got.notes == (f"dropped the last {EXTRA} samples to keep whole periods",)
    assert ref.notes == ()


def test_whole_periods_are_not_trimmed(log: Log) -> None:
    whole = log.head(log.n - EXTRA)
    assert estimate_frf(whole, period_s=PERIOD * DT, trim=True).notes == ()


def test_without_trim_a_partial_period_is_an_error(log: Log) -> None:
    with pytest.raises(LogError, match=f"{EXTRA} left over"):
        estimate_frf(log, period_s=PERIOD * DT)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"period_s": 0.0}, "period_s must be a positive number of seconds, got 0.0"),
        ({"period_s": float("nan")}, "period_s must be a positive"),
        ({"period_s": 1.00003}, r"period_s = 1.00003 s is not a whole number .* dt = 0.0005 s"),
        ({"period_s": 1.5e-3}, r"not a whole number \(>= 4\)"),  # 3 samples
        ({"period_s": 0.2, "period": 400}, "not both"),
    ],
)
def test_bad_period_is_a_parameter_error(log: Log, kw: dict, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        estimate_frf(log, trim=True, **kw)
