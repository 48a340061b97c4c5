"""Tests for twoinertia.compensation: dead zone, inverse, sigmoid model of eq. (4)-(5), tuning."""

from __future__ import annotations

import doctest
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import optimize
from scipy.special import expit

from twoinertia import compensation
from twoinertia.compensation import (
    COMP_INVERSE_DEAD_ZONE,
    COMP_NONE,
    COMP_SIGMOID,
    PAPER_SIGMOID,
    SigmoidModel,
    compensate_scalar,
    compensation_code,
    dead_zone,
    inverse_dead_zone,
    sigmoid,
    sigmoid_x1,
    smoothed_inverse,
    tangent_intercept,
    tune_K_sig,
)
from twoinertia.params import ParameterError

EPS_PAPER = 6.0e-3  # identified dead-zone half-width [rad], Section II-C
MACHINE_EPS = np.finfo(float).eps

xs = st.floats(-1.0, 1.0, allow_nan=False)
half_widths = st.floats(0.0, 0.1, allow_nan=False)
# (eps, a) pairs spanning the tuning rule's domain; K_sig a > 4 always holds once tuned.
eps_values = st.floats(1e-5, 0.2, allow_nan=False)
a_values = st.floats(1.0, 1e6, allow_nan=False)


# --------------------------------------------------------------------------- dead zone


@settings(deadline=None)  # the first example may compile or load numba kernels
@given(xs, half_widths)
def test_dead_zone_is_odd(x, eps):
    assert dead_zone(-x, eps) == -dead_zone(x, eps)


@settings(deadline=None)
@given(xs, xs, half_widths)
def test_dead_zone_is_1_lipschitz(x, y, eps):
    rounding = 4 * MACHINE_EPS * (abs(x) + abs(y) + eps)
    assert abs(dead_zone(x, eps) - dead_zone(y, eps)) <= abs(x - y) + rounding


def test_dead_zone_values():
    x = np.array([-0.02, -0.006, -0.001, 0.0, 0.001, 0.006, 0.02])
    np.testing.assert_allclose(dead_zone(x, EPS_PAPER), [-0.014, 0, 0, 0, 0, 0, 0.014], atol=1e-17)
    np.testing.assert_array_equal(
        inverse_dead_zone(np.array([-1.0, 0.0, 2.0]), 0.5), [-1.5, 0, 2.5]
    )


@settings(deadline=None)
@given(xs, half_widths)
def test_dead_zone_undoes_inverse_dead_zone(x, eps):
    rounding = 2 * MACHINE_EPS * (abs(x) + eps)
    assert abs(dead_zone(inverse_dead_zone(x, eps), eps) - x) <= rounding


ULP_TOL = 4 * np.finfo(float).eps


def test_shapes_are_preserved():
    assert isinstance(dead_zone(0.5, 0.1), float)
    assert isinstance(smoothed_inverse(0.5, 0.05, 5000.0), float)
    x = np.linspace(-0.1, 0.1, 12).reshape(3, 4)
    for f, p in [
        (dead_zone, (0.01,)),
        (inverse_dead_zone, (0.01,)),
        (sigmoid, (0.05, 5000.0)),
        (smoothed_inverse, (0.05, 5000.0)),
    ]:
        y = f(x, *p)
        assert y.shape == (3, 4)
        # Same kernel; the compiled array loop may vectorise tanh (1 ulp apart).
        np.testing.assert_allclose(
            y.ravel(), [f(float(v), *p) for v in x.ravel()], rtol=ULP_TOL, atol=0
        )
    x_strided = x[:, ::2]  # a non-contiguous view
    np.testing.assert_array_equal(dead_zone(x_strided, 0.01), dead_zone(x_strided.copy(), 0.01))


# --------------------------------------------------------------------------- sigmoid, eq. (4)-(5)


def test_sigmoid_matches_eq4_and_is_safe_for_large_arguments():
    x = np.linspace(-2e-3, 2e-3, 101)
    ref = 0.05 * (expit(5000.0 * x) - 0.5)  # eq. (4) literally, via scipy
    np.testing.assert_allclose(sigmoid(x, 0.05, 5000.0), ref, rtol=1e-12, atol=1e-17)
    big = sigmoid(np.array([-1.0, 1.0]), 0.05, 1e9)  # a x = 1e9: exp(-a x) would overflow
    np.testing.assert_array_equal(big, [-0.025, 0.025])
    assert sigmoid(1e-300, 0.05, 5000.0) > 0.0  # no cancellation to 0 near the origin


@settings(deadline=None)
@given(eps_values, a_values)
def test_x1_closed_form_is_the_unit_slope_root(eps, a):
    K_sig = tune_K_sig(eps, a)
    x1 = sigmoid_x1(K_sig, a)

    def slope_minus_one(x: float) -> float:  # d/dx of eq. (4), written from the logistic form
        s = expit(a * x)
        return K_sig * a * s * (1.0 - s) - 1.0

    root = optimize.brentq(slope_minus_one, 0.0, 50.0 / a, xtol=1e-300, rtol=1e-14)
    np.testing.assert_allclose(x1, root, rtol=1e-9)
    s = (1.0 + math.sqrt(1.0 - 4.0 / (K_sig * a))) / 2.0  # the logistic closed form
    np.testing.assert_allclose(x1, math.log(s / (1.0 - s)) / a, rtol=1e-8)


@settings(deadline=None)
@given(xs, st.sampled_from([PAPER_SIGMOID, SigmoidModel(0.2, 50.0), SigmoidModel(1e-3, 1e4)]))
def test_smoothed_inverse_is_odd(x, m):
    assert m.smoothed_inverse(-x) == -m.smoothed_inverse(x)


@settings(deadline=None)
@given(st.lists(xs, min_size=2, max_size=50), eps_values, a_values)
def test_smoothed_inverse_is_non_decreasing(values, eps, a):
    m = SigmoidModel.tuned(eps, a)
    x = np.sort(np.array(values) * max(1.0, 10 * m.x1))  # cover the sigmoid part too
    y = m.smoothed_inverse(x)
    assert np.all(np.diff(y) >= -4 * MACHINE_EPS * (1.0 + np.abs(y[1:])))


@pytest.mark.parametrize(
    "m", [PAPER_SIGMOID, SigmoidModel.tuned(EPS_PAPER), SigmoidModel(0.2, 50.0)]
)
@pytest.mark.parametrize("side", [+1.0, -1.0])
def test_smoothed_inverse_is_c1_at_x1(m, side):
    x1 = side * m.x1
    f = m.smoothed_inverse
    # Continuous: the value right across x1 differs only by rounding.
    step = 4 * np.spacing(abs(x1))
    assert abs(f(x1 + step) - f(x1 - step)) <= 4 * step
    # Slope 1 from both sides; the one-sided quotients converge linearly in h (zeta'' != 0).
    errors = []
    for h in abs(x1) * np.array([1e-2, 1e-3, 1e-4]):
        left = (f(x1) - f(x1 - h)) / h
        right = (f(x1 + h) - f(x1)) / h
        errors.append(max(abs(left - 1.0), abs(right - 1.0)))
    assert errors[-1] < 1e-3
    assert errors[0] > errors[1] > errors[2]


def test_smoothed_inverse_tends_to_inverse_dead_zone_as_a_grows():
    """With K_sig tuned to eps, zeta' equals x + eps sign(x) for |x| > x1, and x1 -> 0.

    The sup distance stays eps (the inverse dead zone jumps at 0), so convergence is
    measured in L1 over the region where the two differ.
    """
    a_values = [1e3, 5e3, 2e4, 1e5, 1e6]
    l1, widths = [], []
    for a in a_values:
        m = SigmoidModel.tuned(EPS_PAPER, a)
        x = np.linspace(-3 * m.x1, 3 * m.x1, 60001)
        diff = np.abs(m.smoothed_inverse(x) - inverse_dead_zone(x, EPS_PAPER))
        outside = np.abs(x) > m.x1 * (1 + 1e-9)
        assert diff[outside].max() < 1e-14  # the tangent branches are exactly x +- eps
        np.testing.assert_allclose(diff.max(), EPS_PAPER, rtol=1e-3)  # the jump at 0
        l1.append(np.sum(diff) * (x[1] - x[0]))
        widths.append(m.x1)
    assert all(np.diff(l1) < 0)
    assert all(np.diff(widths) < 0)
    assert l1[-1] < 1e-2 * l1[0]


# --------------------------------------------------------------------------- tuning rule


@settings(deadline=None)
@given(eps_values, a_values)
def test_tune_K_sig_round_trip(eps, a):
    K_sig = tune_K_sig(eps, a)
    assert K_sig * a > 4.0
    np.testing.assert_allclose(tangent_intercept(K_sig, a), eps, rtol=1e-12, atol=1e-12)


def test_tangent_intercept_matches_closed_form():
    # zeta(x1) = (K_sig/2) sqrt(1 - 4/(K_sig a)) from tanh(arccosh c) = sqrt(1 - 1/c^2).
    for K_sig, a in [(0.05, 5000.0), (0.3, 20.0), (1e-3, 1e5)]:
        s = (1.0 + math.sqrt(1.0 - 4.0 / (K_sig * a))) / 2.0
        x1 = math.log(s / (1.0 - s)) / a
        ref = 0.5 * K_sig * math.sqrt(1.0 - 4.0 / (K_sig * a)) - x1
        np.testing.assert_allclose(tangent_intercept(K_sig, a), ref, rtol=1e-10)


def test_paper_preset_numbers_in_module_docstring():
    """The preset vs eps = 6 mrad and the tuned K_sig, as documented (and printed) in the module."""
    result = doctest.testmod(compensation)
    assert result.attempted == 3
    assert result.failed == 0
    # The paper's preset intercept is about 4 eps, so its K_sig is not the tuned value.
    assert 3.9 < PAPER_SIGMOID.intercept / EPS_PAPER < 4.0
    np.testing.assert_allclose(SigmoidModel.tuned(EPS_PAPER).intercept, EPS_PAPER, rtol=1e-12)


# --------------------------------------------------------------------------- selector


def test_compensate_scalar_dispatches_to_the_same_kernels():
    eps, K_sig, a = EPS_PAPER, 0.05, 5000.0
    for x in [-0.02, -1e-4, 0.0, 3e-4, 0.01]:
        assert compensate_scalar(COMP_NONE, x, eps, K_sig, a) == x
        assert compensate_scalar(COMP_INVERSE_DEAD_ZONE, x, eps, K_sig, a) == inverse_dead_zone(
            x, eps
        )
        assert compensate_scalar(COMP_SIGMOID, x, eps, K_sig, a) == smoothed_inverse(x, K_sig, a)
    assert math.isnan(compensate_scalar(99, 0.01, eps, K_sig, a))


def test_compensation_code():
    assert compensation_code("none") == COMP_NONE
    assert compensation_code("inverse_dead_zone") == COMP_INVERSE_DEAD_ZONE
    assert compensation_code("sigmoid") == COMP_SIGMOID
    with pytest.raises(ParameterError, match="'none', 'inverse_dead_zone', 'sigmoid'"):
        compensation_code("Sigmoid")


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: dead_zone(1.0, -1e-3), "eps"),
        (lambda: dead_zone(1.0, np.nan), "eps"),
        (lambda: inverse_dead_zone(1.0, -1e-3), "eps"),
        (lambda: sigmoid(1.0, 0.0, 5000.0), "K_sig"),
        (lambda: sigmoid(1.0, 0.05, -1.0), "a"),
        (lambda: sigmoid_x1(0.05, 50.0), "raise K_sig or a"),
        (lambda: smoothed_inverse(0.0, 1e-3, 4000.0), "K_sig \\* a must be > 4"),
        (lambda: tangent_intercept(np.nan, 5000.0), "K_sig"),
        (lambda: tune_K_sig(0.0, 5000.0), "eps"),
        (lambda: tune_K_sig(-1e-3, 5000.0), "eps"),
        (lambda: tune_K_sig(6e-3, 0.0), "a"),
        (lambda: tune_K_sig(6e-3, np.inf), "a"),
        (lambda: SigmoidModel(0.05, 10.0), "K_sig \\* a"),
        (lambda: SigmoidModel.tuned(np.nan), "eps"),
    ],
)
def test_bad_inputs_rejected_naming_the_field(call, match):
    with pytest.raises(ParameterError, match=match):
        call()


_FRESH = """
import numpy as np
from twoinertia import compensation as c
x = np.ones(3)
c.dead_zone(x, 0.1), c.inverse_dead_zone(x, 0.1), c.sigmoid(x, 0.05, 5e3)
c.smoothed_inverse(x, 0.05, 5e3), c.tune_K_sig(6e-3, 5e3), c.sigmoid_x1(0.05, 5e3)
scalars = [(c.dead_zone_scalar, (0.1, 0.05)), (c.inverse_dead_zone_scalar, (0.1, 0.05)),
           (c.sigmoid_scalar, (0.1, 0.05, 5e3)), (c.smoothed_inverse_scalar, (0.1, 0.05, 5e3)),
           (c.compensate_scalar, (2, 0.1, 0.1, 0.05, 5e3))]
for k, args in scalars:
    k(*args)
kernels = [k for k, _ in scalars] + [c.sigmoid_x1_scalar, c.tangent_intercept_scalar,
           c._dead_zone_loop, c._compensate_loop, c._sigmoid_loop]
print(min(sum(k.stats.cache_hits.values()) for k in kernels))
"""


def test_numba_cache_loads_in_a_fresh_process():
    runs = [
        subprocess.run(
            [sys.executable, "-W", "error", "-c", _FRESH],
            capture_output=True,
            text=True,
            check=True,
        )
        for _ in range(2)
    ]
    assert all(r.stderr == "" for r in runs)
    assert int(runs[1].stdout) >= 1  # every kernel was loaded from the cache the second time
