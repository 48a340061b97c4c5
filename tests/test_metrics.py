"""Tests of twoinertia.metrics: closed forms, a second tool (python-control), bad inputs."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from twoinertia import metrics
from twoinertia.params import ParameterError

DT = 1e-4  # s, sample period of the synthetic traces
# Trapezoidal RMS of a sine over whole periods is exact up to rounding.
RMS_RTOL = 1e-12
# Linear interpolation at a sine's zero crossing (an inflection point) is third-order
# accurate: (2 pi f dt)^3 / 6 / (2 pi f) << dt for f dt << 1.
REVERSAL_ATOL = 1e-3 * DT
# Interpolated 10 %/90 % crossings and band entry: second-order interpolation error.
STEP_TIME_ATOL = 1e-3 * DT
# One sample period, with rounding slack: the resolution of sample-counted durations.
ONE_SAMPLE = 1.0 + 1e-9


def _grid(t_end: float, dt: float = DT) -> np.ndarray:
    return np.linspace(0.0, t_end, round(t_end / dt) + 1)


# --- RMS -------------------------------------------------------------------------------


@pytest.mark.parametrize("n_periods", [1, 3, 10])
def test_rms_of_sine_is_amplitude_over_sqrt2(n_periods: int) -> None:
    f, amp = 5.0, 2.5
    t = _grid(n_periods / f)
    y = amp * np.sin(2 * np.pi * f * t)
    got = metrics.rms_error(t, y, np.zeros_like(t))
    np.testing.assert_allclose(got, amp / math.sqrt(2.0), rtol=RMS_RTOL)


def test_rms_error_window_selects_closed_interval() -> None:
    t = _grid(1.0)
    ref = np.sin(2 * np.pi * 3 * t)
    y = ref + np.where(t < 0.5, 0.0, 0.3)
    np.testing.assert_allclose(metrics.rms_error(t, y, ref, t_start=0.5), 0.3, rtol=RMS_RTOL)
    np.testing.assert_allclose(
        metrics.rms_error(t, y, ref, t_start=0.0, t_end=0.4999), 0.0, atol=1e-15
    )


def test_rms_after_matches_rms_error_with_zero_reference() -> None:
    t = _grid(0.6)
    f, amp = 10.0, 0.7
    err = np.where(t >= 0.3, amp * np.sin(2 * np.pi * f * (t - 0.3)), 5.0)
    np.testing.assert_allclose(metrics.rms_after(t, err, 0.3), amp / math.sqrt(2.0), rtol=1e-9)
    np.testing.assert_allclose(
        metrics.rms_after(t, err, 0.3, t_end=0.5),
        metrics.rms_error(t, err, np.zeros_like(t), t_start=0.3, t_end=0.5),
        rtol=RMS_RTOL,
    )


def test_rms_estimation_error_is_rms_of_difference() -> None:
    rng = np.random.default_rng(20160601)
    t = _grid(0.2)
    measured = np.sin(2 * np.pi * 5 * t)
    estimate = measured + 0.05
    np.testing.assert_allclose(metrics.rms_estimation_error(t, estimate, measured), 0.05)
    noisy = measured + rng.normal(0.0, 0.01, t.size)
    np.testing.assert_allclose(
        metrics.rms_estimation_error(t, noisy, measured, t_start=0.05),
        metrics.rms_error(t, noisy, measured, t_start=0.05),
        rtol=RMS_RTOL,
    )


@settings(max_examples=50, deadline=None)
@given(
    e=arrays(np.float64, st.integers(2, 50), elements=st.floats(-1e3, 1e3)),
    shift=st.floats(-1e3, 1e3),
)
def test_rms_bounded_by_peak_and_shift_invariant(e: np.ndarray, shift: float) -> None:
    t = np.arange(e.size) * 1e-3
    r = metrics.rms_error(t, e, np.zeros_like(e))
    assert 0.0 <= r <= metrics.peak_abs(t, e) * (1 + 1e-12)
    np.testing.assert_allclose(
        metrics.rms_error(t, e + shift, np.full_like(e, shift)), r, rtol=1e-9, atol=1e-9
    )


# --- reversals -------------------------------------------------------------------------


@pytest.mark.parametrize("phase", [0.0, 0.3, -1.1])
def test_reversal_times_of_sine_are_its_zero_crossings(phase: float) -> None:
    f = 2.0
    t = _grid(2.0)
    ref = np.sin(2 * np.pi * f * t + phase)
    got = metrics.reversal_times(t, ref)
    k = np.arange(-2, 20)
    expected = (k * np.pi - phase) / (2 * np.pi * f)
    expected = expected[(expected > 0.0) & (expected < t[-1])]
    np.testing.assert_allclose(got, expected, rtol=0, atol=REVERSAL_ATOL)
    if phase == 0.0:
        # sin(2 pi f t): k / (2 f), k = 1, 2, ...; t = 0 (start at zero) is not a reversal.
        np.testing.assert_allclose(got, np.arange(1, 8) / (2 * f), rtol=0, atol=REVERSAL_ATOL)


def test_reversal_times_exact_zeros() -> None:
    t = np.arange(6) * 0.1
    # Rests at zero between opposite signs: reversal at the first zero sample.
    np.testing.assert_allclose(metrics.reversal_times(t, [1, 1, 0, 0, -1, -1]), [0.2])
    # Touches zero and returns: not a reversal. Starting or ending at zero: not either.
    assert metrics.reversal_times(t, [1, 0, 1, 0.5, 0, 0]).size == 0
    assert metrics.reversal_times(t, [0, 0, 0, 0, 0, 0]).size == 0
    # Interpolated crossing between 1 at t=0.1 and -3 at t=0.2.
    np.testing.assert_allclose(metrics.reversal_times(t, [1, 1, -3, -3, -3, -3]), [0.125])


def _reversing_case() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sine reference at 2 Hz over 1.6 s: reversals at 0.25, 0.5, ..., 1.5 s."""
    t = _grid(1.6)
    ref = np.sin(2 * np.pi * 2.0 * t)
    return t, ref, metrics.reversal_times(t, ref)


def test_max_error_after_reversal_recovers_injected_errors() -> None:
    t, ref, revs = _reversing_case()
    heights = np.arange(1, revs.size + 1) * 0.1
    y = ref.copy()
    for t_r, h in zip(revs, heights, strict=True):
        # An error pulse 10-20 ms after the reversal, inside the 50 ms window.
        y[(t >= t_r + 0.01) & (t <= t_r + 0.02)] += h
    per = metrics.max_error_after_reversal_per_reversal(t, y, ref, window_s=0.05)
    np.testing.assert_allclose(per, heights, rtol=1e-12)
    np.testing.assert_allclose(metrics.max_error_after_reversal(t, y, ref), heights.max())
    # A pulse outside the window does not count.
    assert metrics.max_error_after_reversal(t, y, ref, window_s=0.005) < 1e-12


def test_max_error_after_reversal_window_past_end_is_nan() -> None:
    t, ref, revs = _reversing_case()
    per = metrics.max_error_after_reversal_per_reversal(t, ref, ref, window_s=0.2)
    assert revs[-1] + 0.2 > t[-1]
    assert np.isnan(per[-1])
    assert np.all(np.isfinite(per[:-1]))
    # No reversal at all: undefined.
    t2 = _grid(0.1)
    assert math.isnan(metrics.max_error_after_reversal(t2, t2, np.ones_like(t2)))


def _held_at_zero(t: np.ndarray, ref: np.ndarray, hold_s: float) -> np.ndarray:
    y = ref.copy()
    for t_r in metrics.reversal_times(t, ref):
        y[(t >= t_r) & (t < t_r + hold_s)] = 0.0
    return y


def test_stuck_time_of_response_held_at_zero() -> None:
    dt = 1e-3
    t = _grid(1.6, dt)
    f = 2.0
    ref = np.sin(2 * np.pi * f * t)
    hold = 0.02
    y = _held_at_zero(t, ref, hold)
    # A band so narrow that the reference leaves it within a fraction of a sample.
    band = 1e-4
    assert math.asin(band) / (2 * np.pi * f) < 0.1 * dt
    per = metrics.stuck_time_per_reversal(t, y, ref, band_Nm=band, window_s=0.1)
    assert per.size == 6
    np.testing.assert_allclose(per, hold, rtol=0, atol=ONE_SAMPLE * dt)
    np.testing.assert_allclose(
        metrics.stuck_time(t, y, ref, band_Nm=band, window_s=0.1),
        hold,
        rtol=0,
        atol=ONE_SAMPLE * dt,
    )
    # A wider band: the time the reference itself spends inside it is not "stuck".
    band = 0.05
    t_band = math.asin(band) / (2 * np.pi * f)
    per = metrics.stuck_time_per_reversal(t, y, ref, band_Nm=band, window_s=0.1)
    np.testing.assert_allclose(per, hold - t_band, rtol=0, atol=ONE_SAMPLE * dt)


def test_stuck_time_is_zero_for_perfect_tracking_and_nan_past_end() -> None:
    t, ref, _ = _reversing_case()
    per = metrics.stuck_time_per_reversal(t, ref, ref, band_Nm=0.05, window_s=0.2)
    np.testing.assert_array_equal(per[:-1], 0.0)
    assert np.isnan(per[-1])  # 1.5 s + 0.2 s is past the 1.6 s record
    # The window is clipped at the next reversal, so a zero response counts each
    # half-period once: the whole time |ref| > band.
    zero = np.zeros_like(t)
    per = metrics.stuck_time_per_reversal(t, zero, ref, band_Nm=0.05, window_s=10.0)
    t_band = math.asin(0.05) / (2 * np.pi * 2.0)
    np.testing.assert_allclose(per[:-1], 0.25 - 2 * t_band, rtol=0, atol=2 * DT)


# --- peaks -----------------------------------------------------------------------------


def test_peak_abs_overall_and_windowed() -> None:
    t = _grid(1.0)
    x = -3.0 * np.sin(2 * np.pi * 1.0 * t)  # -3 at t = 0.25 s
    np.testing.assert_allclose(metrics.peak_abs(t, x), 3.0, rtol=1e-12)
    np.testing.assert_allclose(
        metrics.peak_abs(t, x, t_start=0.0, t_end=0.1), 3.0 * math.sin(0.2 * np.pi), rtol=1e-12
    )


def test_peak_abs_around_reversals_finds_spikes() -> None:
    t, ref, revs = _reversing_case()
    x = 0.1 * ref
    spikes = -(np.arange(revs.size) + 1.0)
    for t_r, s in zip(revs, spikes, strict=True):
        x[np.argmin(np.abs(t - (t_r + 0.003)))] = s
    got = metrics.peak_abs_around_reversals(t, x, ref, half_window_s=0.01)
    np.testing.assert_allclose(got, np.abs(spikes), rtol=1e-12)
    # Windows that do not fit in the record are NaN.
    got = metrics.peak_abs_around_reversals(t, x, ref, half_window_s=0.3)
    assert np.isnan(got[0]) and np.isnan(got[-1])


# --- step response ---------------------------------------------------------------------


def test_step_metrics_first_order() -> None:
    tau, t_step, amp = 0.01, 0.05, 2.0
    t = _grid(0.3)
    y = np.where(t >= t_step, amp * (1.0 - np.exp(-(t - t_step) / tau)), 0.0)
    m = metrics.step_metrics(t, y, t_step, amp)
    np.testing.assert_allclose(m["rise_time_s"], tau * math.log(9.0), rtol=0, atol=STEP_TIME_ATOL)
    np.testing.assert_allclose(
        m["settling_time_s"], tau * math.log(50.0), rtol=0, atol=STEP_TIME_ATOL
    )
    assert m["overshoot_pct"] == 0.0
    np.testing.assert_allclose(m["steady_state_error"], 0.0, atol=amp * 1e-9)


def _second_order(zeta: float, wn: float, t: np.ndarray) -> np.ndarray:
    wd = wn * math.sqrt(1.0 - zeta**2)
    phi = math.acos(zeta)
    return 1.0 - np.exp(-zeta * wn * t) / math.sqrt(1.0 - zeta**2) * np.sin(wd * t + phi)


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.7])
def test_step_metrics_second_order_overshoot(zeta: float) -> None:
    wn = 2 * np.pi * 20.0
    t = _grid(1.5)
    y = _second_order(zeta, wn, t)
    m = metrics.step_metrics(t, y, 0.0, 1.0)
    expected = 100.0 * math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2))
    # The sampled maximum lies below the true peak by at most |y''| (dt/2)^2 / 2 <= wn^2 dt^2 / 8.
    atol_pct = 100.0 * (wn * DT) ** 2 / 8.0
    assert m["overshoot_pct"] <= expected
    np.testing.assert_allclose(m["overshoot_pct"], expected, rtol=0, atol=atol_pct)


@pytest.mark.parametrize("zeta", [0.2, 0.5])
def test_step_metrics_agree_with_python_control(zeta: float) -> None:
    """Second tool: control.step_info on the exact step response of wn^2/(s^2+2 zeta wn s+wn^2)."""
    wn = 2 * np.pi * 15.0
    sys = control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])
    t = _grid(1.0)
    resp = control.step_response(sys, T=t)
    y = np.squeeze(resp.outputs)
    info = control.step_info(y, T=t, yfinal=1.0)
    m = metrics.step_metrics(t, y, 0.0, 1.0)
    # step_info reports sample times without interpolation: agreement to a sample.
    np.testing.assert_allclose(m["rise_time_s"], info["RiseTime"], rtol=0, atol=2 * DT)
    np.testing.assert_allclose(m["settling_time_s"], info["SettlingTime"], rtol=0, atol=2 * DT)
    np.testing.assert_allclose(m["overshoot_pct"], info["Overshoot"], rtol=1e-6)


def test_step_metrics_undefined_cases_are_nan() -> None:
    t = _grid(0.5)
    # Undamped oscillation about the target: never settles.
    y = 1.0 - np.cos(2 * np.pi * 10.0 * t)
    m = metrics.step_metrics(t, y, 0.0, 1.0)
    assert math.isnan(m["settling_time_s"])
    # Stuck at half the step: no 90 % crossing.
    m = metrics.step_metrics(t, np.where(t > 0.1, 0.5, 0.0), 0.1, 1.0)
    assert math.isnan(m["rise_time_s"])
    assert math.isnan(m["settling_time_s"])
    np.testing.assert_allclose(m["steady_state_error"], 0.5)


def test_step_metrics_negative_step_and_initial_value() -> None:
    tau = 0.02
    t = _grid(0.4)
    y = 1.0 - 3.0 * (1.0 - np.exp(-t / tau))  # from 1 to -2
    m = metrics.step_metrics(t, y, 0.0, -2.0, initial_value=1.0)
    np.testing.assert_allclose(m["rise_time_s"], tau * math.log(9.0), rtol=0, atol=STEP_TIME_ATOL)
    assert m["overshoot_pct"] == 0.0


# --- bad inputs ------------------------------------------------------------------------


def test_parameter_error_is_value_error() -> None:
    assert issubclass(ParameterError, ValueError)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda t, y: metrics.rms_error(t, y, y[:-1]), "ref"),
        (lambda t, y: metrics.rms_error(t, np.where(t > 0.5, np.nan, y), y), "y"),
        (lambda t, y: metrics.rms_error(t, y, np.where(t > 0.5, np.inf, y)), "ref"),
        (lambda t, y: metrics.rms_error(t[:1], y[:1], y[:1]), "t"),
        (lambda t, y: metrics.rms_error(t[::-1], y, y), "t"),
        (lambda t, y: metrics.rms_error(t**2, y, y), "uniformly"),
        (lambda t, y: metrics.rms_error(np.stack([t, t]), y, y), "t"),
        (lambda t, y: metrics.rms_error(t, y, y, t_start=2.0), "t_start"),
        (lambda t, y: metrics.rms_error(t, y, y, t_start=0.5, t_end=0.5), "window"),
        (lambda t, y: metrics.rms_error(t, y, y, t_start=0.5, t_end=0.4), "t_end"),
        (lambda t, y: metrics.rms_error(t, y, y, t_start=math.nan), "t_start"),
        (lambda t, y: metrics.rms_error(t, ["a"] * t.size, y), "y"),
        (lambda t, y: metrics.rms_after(t, y, "soon"), "t_start"),
        (lambda t, y: metrics.rms_estimation_error(t, y, y[1:]), "measured"),
        (lambda t, y: metrics.reversal_times(t, y[:-2]), "ref"),
        (lambda t, y: metrics.max_error_after_reversal(t, y, y, window_s=0.0), "window_s"),
        (lambda t, y: metrics.stuck_time(t, y, y, band_Nm=-1.0, window_s=0.1), "band_Nm"),
        (lambda t, y: metrics.stuck_time(t, y, y, band_Nm=0.1, window_s=math.inf), "window_s"),
        (lambda t, y: metrics.peak_abs(t, y, t_start=0.3101, t_end=0.3105), "window"),
        (lambda t, y: metrics.peak_abs_around_reversals(t, y, y, 0.0), "half_window_s"),
        (lambda t, y: metrics.step_metrics(t, y, 5.0, 1.0), "t_step"),
        (lambda t, y: metrics.step_metrics(t, y, 1.0, 1.0), "t_step"),
        (lambda t, y: metrics.step_metrics(t, y, 0.0, 0.0), "final_value"),
        (lambda t, y: metrics.step_metrics(t, y, 0.0, 1.0, settling_band=0), "settling_band"),
        (lambda t, y: metrics.step_metrics(t, y, 0.0, True), "final_value"),
    ],
)
def test_bad_inputs_raise_naming_the_argument(call, name: str) -> None:
    t = np.linspace(0.0, 1.0, 1001)
    y = np.sin(2 * np.pi * 3 * t)
    with pytest.raises(ParameterError, match=name):
        call(t, y)


# --- the compiled kernels against an independent numpy implementation ------------------
# The numpy code below is the vectorised formulation the kernels replaced (masks over the
# whole record, pairwise sums); the kernels must agree with it on random records with
# exact zeros, plateaus at zero and reversals near the ends.

KERNEL_RTOL = 1e-12  # sequential vs pairwise summation of a few thousand terms


def _np_reversals(t: np.ndarray, ref: np.ndarray) -> np.ndarray:
    nz = np.flatnonzero(ref != 0.0)
    a, b = nz[:-1], nz[1:]
    flip = np.sign(ref[a]) != np.sign(ref[b])
    a, b = a[flip], b[flip]
    adj = b == a + 1
    out = np.empty(a.size)
    ra, rb, ta, tb = ref[a[adj]], ref[b[adj]], t[a[adj]], t[b[adj]]
    out[adj] = ta + (tb - ta) * ra / (ra - rb)
    out[~adj] = t[a[~adj] + 1]
    return out


def _random_record(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(200, 3000))
    t = np.arange(n) * 1e-3
    ref = np.sin(2 * np.pi * rng.uniform(1.0, 20.0) * t + rng.uniform(0, 2 * np.pi))
    ref[rng.random(n) < 0.05] = 0.0  # exact zeros between samples of opposite sign
    y = ref + 0.1 * rng.standard_normal(n)
    return t, y, ref


@pytest.mark.parametrize("seed", range(6))
def test_kernels_match_numpy_formulation(seed: int) -> None:
    t, y, ref = _random_record(seed)
    dt = (t[-1] - t[0]) / (t.size - 1)
    revs = metrics.reversal_times(t, ref)
    np.testing.assert_array_equal(revs, _np_reversals(t, ref))
    assert revs.size > 2
    w, b = 0.02, 0.05
    slack = 1e-9 * dt
    err = np.abs(y - ref)
    peaks = [
        np.max(err[(t >= r) & (t <= r + w)]) if r + w <= t[-1] + slack else np.nan for r in revs
    ]
    np.testing.assert_array_equal(
        metrics.max_error_after_reversal_per_reversal(t, y, ref, w), peaks
    )
    stuck_mask = (np.abs(y) <= b) & (np.abs(ref) > b)
    stuck = []
    for i, r in enumerate(revs):
        end = min(r + w, revs[i + 1]) if i + 1 < revs.size else r + w
        ok = i + 1 < revs.size and revs[i + 1] < r + w or end <= t[-1] + slack
        stuck.append(dt * np.count_nonzero(stuck_mask & (t >= r) & (t < end)) if ok else np.nan)
    np.testing.assert_array_equal(metrics.stuck_time_per_reversal(t, y, ref, b, w), stuck)
    np.testing.assert_allclose(
        metrics.stuck_time(t, y, ref, b, w), np.nanmean(stuck), rtol=KERNEL_RTOL
    )
    e2 = (y - ref) ** 2
    rms = math.sqrt(np.sum(0.5 * (e2[1:] + e2[:-1]) * np.diff(t)) / (t[-1] - t[0]))
    np.testing.assert_allclose(metrics.rms_error(t, y, ref), rms, rtol=KERNEL_RTOL)
    sel = t >= t[-1] - 0.1
    np.testing.assert_allclose(
        metrics.mean_over(t, y, t[-1] - 0.1), np.mean(y[sel]), rtol=KERNEL_RTOL
    )
