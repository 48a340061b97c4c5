"""Sampling a sweep's parameter space: grids, random draws, Latin hypercubes; evenly spread subsets.

* ``grid``: the Cartesian product of each axis's points (``points`` over the
  range, linear or logarithmic, or the explicit ``values``), the first axis
  varying slowest.
* ``random``: ``n`` independent uniform draws per axis (``numpy.random.default_rng(seed)``),
  uniform in the logarithm on a log axis.
* ``lhs``: ``n`` points of a scrambled Latin hypercube (`scipy.stats.qmc.LatinHypercube`,
  seeded): each axis's range cut into ``n`` equal strata, one sample in each.

Run ``i`` of a sweep is row ``i`` of the full sample, whatever subset is run,
so ``--max-runs`` (`spread`) and ``--resume`` keep run numbers and values.
"""

from __future__ import annotations

import inspect
import math

import numpy as np

from twoinertia.errors import ParameterError
from twoinertia.sweep.spec import Axis, SweepSpec

__all__ = ["axis_points", "sample", "spread"]


def axis_points(axis: Axis) -> np.ndarray:
    """The grid points of one axis, in its unit (an object array for choices).

    Parameters
    ----------
    axis : Axis
        A grid axis (explicit values, or a range with points).
    """
    if axis.values is not None:
        if all(isinstance(v, str) for v in axis.values):
            return np.array(axis.values, dtype=object)
        return np.array(axis.values)
    assert axis.low is not None and axis.high is not None and axis.points is not None
    if axis.scale == "log":
        return np.geomspace(axis.low, axis.high, axis.points)
    return np.linspace(axis.low, axis.high, axis.points)


def _unit_to_axis(axis: Axis, u: np.ndarray) -> np.ndarray:
    assert axis.low is not None and axis.high is not None
    if axis.scale == "log":
        lo, hi = math.log(axis.low), math.log(axis.high)
        return np.exp(lo + u * (hi - lo))
    return axis.low + u * (axis.high - axis.low)


def _latin_hypercube(d: int, n: int, seed: int) -> np.ndarray:
    from scipy.stats import qmc

    # scipy >= 1.15 names the generator `rng` (and deprecates `seed`).
    key = "rng" if "rng" in inspect.signature(qmc.LatinHypercube).parameters else "seed"
    return np.asarray(qmc.LatinHypercube(d, **{key: np.random.default_rng(seed)}).random(n))


def sample(spec: SweepSpec) -> dict[str, np.ndarray]:
    """Every run's value of every swept parameter (row ``i`` is run ``i``).

    Parameters
    ----------
    spec : SweepSpec
        The sweep: its ``axes``, ``sampling`` and, for random and LHS sampling,
        ``n`` and ``seed`` (module docstring).

    Returns
    -------
    dict of str to ndarray
        Axis name -> values, all of the same length (the number of runs).
    """
    axes = spec.axes
    if spec.sampling == "grid":
        points = [axis_points(a) for a in axes]
        index = np.indices([p.size for p in points]).reshape(len(axes), -1)
        return {a.name: p[i] for a, p, i in zip(axes, points, index, strict=True)}
    n = spec.n
    assert n is not None
    if spec.sampling == "random":
        u = np.random.default_rng(spec.seed).random((n, len(axes)))
    else:
        u = _latin_hypercube(len(axes), n, spec.seed)
    return {a.name: _unit_to_axis(a, u[:, j]) for j, a in enumerate(axes)}


def spread(n_runs: int, max_runs: int | None) -> np.ndarray:
    """Run numbers of an evenly spread subset of ``max_runs`` of ``n_runs`` (all if None).

    Parameters
    ----------
    n_runs : int
        Size of the full sample.
    max_runs : int or None
        Size of the subset, >= 1; None or >= ``n_runs`` keeps every run.

    Returns
    -------
    ndarray of int64
        Increasing run numbers, the first and the last run included.
    """
    if max_runs is None or max_runs >= n_runs:
        return np.arange(n_runs, dtype=np.int64)
    if max_runs < 1:
        raise ParameterError(f"--max-runs must be >= 1, got {max_runs}")
    if max_runs == 1:
        return np.zeros(1, dtype=np.int64)
    # Spacing (n - 1)/(m - 1) >= 1, so the rounded positions are distinct.
    return np.round(np.linspace(0, n_runs - 1, max_runs)).astype(np.int64)
