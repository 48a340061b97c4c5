"""Tests for twoinertia.discretize: Tustin coefficients against python-control, and invariants."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from twoinertia.discretize import response, state_space, to_control, tustin
from twoinertia.params import ParameterError

DT = 5.0e-4  # 2 kHz, paper Section V
RTOL = 1e-12

# (num, den) in descending powers of s: orders 0, 1 and 2, strictly proper and biproper.
CASES = [
    ([3.0], [1.0]),
    ([1.0], [1.0 / (2 * math.pi * 50), 1.0]),
    ([1.0, 0.0], [1.0 / (2 * math.pi * 10), 1.0]),
    ([2.0, 5.0], [1.0, 0.0]),
    ([(2 * math.pi * 30) ** 2], [1.0, 2 * 0.7 * 2 * math.pi * 30, (2 * math.pi * 30) ** 2]),
    ([1.0, 3.0, 2.0e4], [2.0, 40.0, 1.0e5]),
]


def _coef_of(sys: control.TransferFunction) -> np.ndarray:
    """[b0, b1, b2, a1, a2] of a python-control discrete SISO transfer function."""
    num = np.atleast_1d(np.asarray(sys.num[0][0], dtype=float))
    den = np.atleast_1d(np.asarray(sys.den[0][0], dtype=float))
    n = den.size
    num = np.pad(num, (n - num.size, 0)) / den[0]
    den = den / den[0]
    return np.concatenate((np.pad(num, (0, 3 - n)), np.pad(den[1:], (0, 3 - n))))


# CASES[0] is left out: sample_system returns a static gain as the uncancelled (3z - 3)/(z - 1).
@pytest.mark.parametrize(("num", "den"), CASES[1:])
@pytest.mark.parametrize("prewarp_Hz", [None, 40.0])
def test_tustin_matches_python_control_sample_system(num, den, prewarp_Hz):
    w0 = None if prewarp_Hz is None else 2 * math.pi * prewarp_Hz
    ref = control.sample_system(control.tf(num, den), DT, method="tustin", prewarp_frequency=w0)
    np.testing.assert_allclose(
        tustin(num, den, DT, prewarp_Hz), _coef_of(ref), rtol=RTOL, atol=1e-9
    )


@pytest.mark.parametrize(("num", "den"), CASES[1:])
def test_tustin_exact_at_prewarp_frequency_only(num, den):
    f0 = 300.0  # far enough up that plain Tustin visibly warps
    z = np.exp(1j * 2 * math.pi * f0 * DT)
    h_c = control.tf(num, den)(1j * 2 * math.pi * f0)
    h_warp = to_control(tustin(num, den, DT, prewarp_Hz=f0), DT)(z)
    h_plain = to_control(tustin(num, den, DT), DT)(z)
    np.testing.assert_allclose(h_warp, h_c, rtol=1e-10)
    # Without prewarping the match is not exact, so the assertion above can fail.
    assert abs(h_plain - h_c) > 1e-6 * abs(h_c)


@pytest.mark.parametrize(("num", "den"), [c for c in CASES if c[1][-1] != 0.0])
@pytest.mark.parametrize("prewarp_Hz", [None, 123.0])
def test_tustin_preserves_dc_gain(num, den, prewarp_Hz):
    coef = tustin(num, den, DT, prewarp_Hz)
    dc_discrete = coef[:3].sum() / (1.0 + coef[3:].sum())
    np.testing.assert_allclose(dc_discrete, num[-1] / den[-1], rtol=RTOL, atol=1e-12)


def test_layout_is_zero_padded_and_a0_normalised():
    # 1/(tau s + 1), tau = 1e-3, dt = 5e-4: b = [0.2, 0.2], a = [1, -0.6] by hand.
    np.testing.assert_allclose(tustin([1.0], [1e-3, 1.0], DT), [0.2, 0.2, 0.0, -0.6, 0.0])
    np.testing.assert_allclose(tustin([0.0, 0.0, 3.0], [0.0, 2.0], DT), [1.5, 0, 0, 0, 0])
    np.testing.assert_array_equal(tustin([0.0], [1.0, 1.0], DT), np.zeros(5))


def test_to_control_drops_padding():
    sys1 = to_control(tustin([1.0], [1e-3, 1.0], DT), DT)
    assert sys1.dt == DT
    assert len(sys1.den[0][0]) == 2  # no spurious pole at z = 0
    assert len(to_control(tustin([3.0], [1.0], DT), DT).den[0][0]) == 1
    sys2 = to_control(tustin(*CASES[4], DT), DT)
    assert len(sys2.den[0][0]) == 3


@pytest.mark.parametrize(
    ("num", "den", "dt", "prewarp", "match"),
    [
        ([1.0, 0.0], [1.0], DT, None, "improper"),
        ([1.0], [1.0, 1.0, 1.0, 1.0], DT, None, "degree 3"),
        ([1.0], [0.0, 0.0], DT, None, "den"),
        ([1.0], [1.0, np.nan], DT, None, "finite"),
        ([1.0], [1.0, 1.0], 0.0, None, "dt"),
        ([1.0], [1.0, 1.0], -1e-3, None, "dt"),
        ([1.0], [1.0, 1.0], np.nan, None, "dt"),
        ([1.0], [1.0, 1.0], DT, 1000.0, "prewarp_Hz"),
        ([1.0], [1.0, 1.0], DT, -5.0, "prewarp_Hz"),
        ([1.0], [1.0, -2.0 / DT], DT, None, "z = infinity"),
    ],
)
def test_tustin_rejects_bad_input(num, den, dt, prewarp, match):
    with pytest.raises(ParameterError, match=match):
        tustin(num, den, dt, prewarp)


def test_to_control_rejects_bad_input():
    with pytest.raises(ParameterError, match="coef"):
        to_control([1.0, 2.0], DT)
    with pytest.raises(ParameterError, match="dt"):
        to_control(np.zeros(5), 0.0)


FREQS_HZ = np.array([0.1, 7.0, 55.0, 300.0, 999.0])  # below the 1 kHz Nyquist frequency


@pytest.mark.parametrize(("num", "den"), CASES)
def test_response_equals_python_control(num, den):
    # Reference: python-control's evaluation of the same transfer function at z.
    coef = tustin(num, den, DT)
    z = np.exp(2j * np.pi * FREQS_HZ * DT)
    expected = np.asarray(to_control(coef, DT)(z)).ravel()
    # near a zero of H the two evaluations cancel differently: compare to max |H|
    scale = np.max(np.abs(expected))
    np.testing.assert_allclose(response(coef, z), expected, rtol=RTOL, atol=RTOL * scale)


@pytest.mark.parametrize(("num", "den"), CASES)
def test_state_space_realizes_the_section(num, den):
    # Reference: C (zI - A)^-1 B + D against python-control's transfer function;
    # the order is the section's own (no state for the zero padding).
    coef = tustin(num, den, DT)
    A, B, C, D = state_space(coef)
    z = np.exp(2j * np.pi * FREQS_HZ * DT)
    n = A.shape[0]
    got = np.array([(C @ np.linalg.solve(zk * np.eye(n) - A, B) + D)[0, 0] for zk in z])
    expected = np.asarray(to_control(coef, DT)(z)).ravel()
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-10 * np.max(np.abs(expected)))
    assert n == len(to_control(coef, DT).den[0][0]) - 1


def test_state_space_rejects_bad_input():
    with pytest.raises(ParameterError, match="coef"):
        state_space([1.0, np.nan, 0.0, 0.0, 0.0])
