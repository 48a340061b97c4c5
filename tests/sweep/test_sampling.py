"""Sampling: grid order and points, seeded random draws, the Latin hypercube's strata, subsets.

References: the definitions (a Cartesian product with the first axis slowest;
``numpy.geomspace`` spacing; one LHS sample per stratum ``[k/n, (k+1)/n)`` of
each axis, McKay, Beckman and Conover 1979), and evenly spread integers.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from twoinertia.sweep import plan, spec_from_mapping
from twoinertia.sweep.sampling import sample, spread


def _spec(sampling: str, parameters: dict, **kw):
    return spec_from_mapping(
        {"scenario": "sine", "sampling": sampling, "parameters": parameters, **kw}
    )


def test_grid_is_the_cartesian_product_first_axis_slowest() -> None:
    spec = _spec(
        "grid",
        {
            "eps": {"range": ["1 mrad", "3 mrad"], "points": 3},
            "K_sig": {"range": [0.01, 0.04], "points": 3, "scale": "log"},
            "compensation": {"values": ["none", "sigmoid"]},
        },
    )
    got = sample(spec)
    eps, ksig = np.linspace(1e-3, 3e-3, 3), np.geomspace(0.01, 0.04, 3)
    rows = list(itertools.product(eps, ksig, ["none", "sigmoid"]))
    assert len(got["eps"]) == 18
    assert list(zip(got["eps"], got["K_sig"], got["compensation"], strict=True)) == rows


@pytest.mark.parametrize("sampling", ["random", "lhs"])
def test_random_samples_are_seeded_and_in_range(sampling: str) -> None:
    params = {
        "J_L": {"range": ["-50 %", "50 %"]},
        "f_pd_Hz": {"range": [5, 500], "scale": "log"},
    }
    a = sample(_spec(sampling, params, n=200, seed=3))
    b = sample(_spec(sampling, params, n=200, seed=3))
    c = sample(_spec(sampling, params, n=200, seed=4))
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not np.array_equal(a["J_L"], c["J_L"])
    assert np.all((a["J_L"] >= 0.525e-3) & (a["J_L"] <= 1.575e-3))
    assert np.all((a["f_pd_Hz"] >= 5) & (a["f_pd_Hz"] <= 500))


def test_latin_hypercube_has_one_sample_per_stratum() -> None:
    n = 64
    params = {"K": {"range": [50, 150]}, "f_pd_Hz": {"range": [1, 100], "scale": "log"}}
    got = sample(_spec("lhs", params, n=n, seed=0))
    u_K = (got["K"] - 50) / 100
    u_f = np.log(got["f_pd_Hz"]) / np.log(100)
    for u in (u_K, u_f):
        assert sorted(np.floor(u * n).astype(int)) == list(range(n))


def test_spread_subset_is_even_distinct_and_keeps_the_ends() -> None:
    for n, m in ((1000, 7), (10, 10), (11, 10), (5, 1), (3, 100)):
        got = spread(n, m)
        assert got.size == min(n, m) and np.all(np.diff(got) > 0)
        assert got[0] == 0 and (m == 1 or got[-1] == n - 1)
        if m < n and m > 1:
            gaps = np.diff(got)
            assert gaps.max() - gaps.min() <= 1


def test_max_runs_keeps_run_numbers_and_values() -> None:
    spec = _spec("lhs", {"K": {"range": [50, 150]}}, n=100, seed=2, chunk_size=7)
    full, part = plan(spec), plan(spec, max_runs=20)
    assert np.array_equal(part.runs, spread(100, 20))
    assert np.array_equal(part.values["K"], full.values["K"][part.runs])
    assert part.n_chunks == 3
    runs, values = part.chunk(2)
    assert np.array_equal(runs, part.runs[14:]) and values["K"].size == 6
