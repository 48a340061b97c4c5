"""Tests of `twoinertia.sensors`: the one encoder quantizer and the velocity estimators.

Reference values: the definition of an encoder reading (nearest multiple of
2 pi / 2**bits, error at most half a count), scipy.signal.lfilter of the
pseudo-differential H(z) = Tustin of s/(tau s + 1) on the absolute angles
(`twoinertia.blocks.PseudoDifferential`), and numpy's diff for the backward
difference.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from twoinertia.blocks import PseudoDifferential
from twoinertia.errors import ParameterError
from twoinertia.sensors import SensorConfig, VelocityEstimator, quantize, quantize_angles, sense

DT = 5e-4
Q20 = 2.0 * math.pi / 2**20  # rad per count of a 20-bit encoder


def test_quantize_angles_is_within_half_a_count_and_on_the_grid() -> None:
    x = np.random.default_rng(1).uniform(-3.0, 3.0, 1000)
    q = quantize_angles(x, 20)
    assert np.max(np.abs(q - x)) <= 0.5 * Q20 * (1 + 1e-9)
    np.testing.assert_allclose(np.round(q / Q20), q / Q20, atol=1e-6)


def test_array_quantizer_runs_the_scalar_kernel() -> None:
    x = np.random.default_rng(2).uniform(-50.0, 50.0, 300)
    np.testing.assert_array_equal(
        quantize_angles(x, 16), [quantize(v, 2 * math.pi / 2**16) for v in x]
    )
    np.testing.assert_array_equal(quantize_angles(x, None), x)


def _sensed_velocity(config: SensorConfig, theta: np.ndarray) -> np.ndarray:
    """Run `sense` on a motor-angle sequence (load angle = 0), return omega_M estimates."""
    coef, state = config.coefficients(DT), config.initial_state()
    xs, y, out = np.zeros(8), np.zeros(4), np.empty(theta.size)
    for k, th in enumerate(theta):
        xs[0] = th
        sense(coef, state, xs, y)
        out[k] = y[2]
    return out


@pytest.mark.parametrize("cutoff_Hz", [10.0, 500.0])
def test_pseudo_differential_on_increments_equals_lfilter_on_the_angles(cutoff_Hz: float) -> None:
    """G(z) on the increments from rest is H(z) on the angles started at rest on theta_0.

    Small angles (no cancellation) so both forms agree to rounding.
    """
    rng = np.random.default_rng(3)
    theta = np.cumsum(rng.standard_normal(4000)) * 1e-3 + 0.2
    est = _sensed_velocity(SensorConfig(velocity="pseudo", velocity_cutoff_Hz=cutoff_Hz), theta)
    h = PseudoDifferential(DT, cutoff_Hz=cutoff_Hz).coef
    ref = signal.lfilter(h[:3], [1.0, h[3], h[4]], theta - theta[0])
    np.testing.assert_allclose(est, ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


def test_estimated_velocity_keeps_its_digits_after_many_revolutions() -> None:
    """At 1e5 rad (16 000 turns) the backward difference of 20-bit readings is still exact."""
    theta = quantize_angles(1e5 + 10.0 * DT * np.arange(200), 20)
    est = _sensed_velocity(SensorConfig(encoder_bits=20, velocity="backward"), theta)
    np.testing.assert_allclose(est[1:], np.diff(theta) / DT, rtol=1e-15, atol=0)


def test_analysis_transfer_function_is_the_pseudo_differential_block() -> None:
    tf = VelocityEstimator("pseudo", 300.0).to_control(DT)
    ref = PseudoDifferential(DT, cutoff_Hz=300.0).to_control()
    z = np.exp(2j * np.pi * np.geomspace(1.0, 900.0, 40) * DT)
    np.testing.assert_allclose(tf(z), ref(z), rtol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"method": "spline"}, "velocity"),
        ({"cutoff_Hz": -5.0}, "velocity_cutoff_Hz"),
        ({"cutoff_Hz": math.nan}, "velocity_cutoff_Hz"),
    ],
)
def test_bad_estimator_settings_are_named(kwargs: dict, field: str) -> None:
    with pytest.raises(ParameterError, match=field):
        VelocityEstimator(**kwargs)


def test_cutoff_above_nyquist_is_rejected_at_the_sampling_rate() -> None:
    with pytest.raises(ParameterError, match="Nyquist"):
        VelocityEstimator("pseudo", 1500.0).coefficients(DT)
