"""Scalar metrics of sampled traces: RMS errors, reversal behaviour, peaks, step response.

Every function takes a time vector ``t`` [s] and one or more signals sampled on it
(torques in N m unless stated). Conventions shared by all functions:

* ``t`` is one-dimensional, finite, strictly increasing and uniformly spaced
  (``dt = (t[-1] - t[0]) / (n - 1)``; every step within ``1e-6 * dt`` of it), with
  at least 2 samples. Signals are one-dimensional, finite and as long as ``t``.
  Violations raise :class:`~twoinertia.params.ParameterError` (a ``ValueError``)
  naming the argument.
* Windows ``[t_start, t_end]`` are closed and select the samples whose time lies in
  them; ``None`` means the start or end of the record. A window that selects too
  few samples for the metric is an argument error and raises.
* A metric that the data cannot define although the arguments are valid (no
  reversal in the record, a response that never settles, a window after a
  reversal that runs past the end of the record) is returned as NaN; each
  docstring lists its NaN cases. No warnings are emitted.

Reversals
---------
The paper (Sections IV-B and V-B, Figs. 9, 12, 13) speaks of the "reversal points"
of a sinusoidal joint-torque reference, where "the response sticks to 0 Nm" until
the motor side has crossed the backlash gap. The gap is traversed when the
transmitted torque changes sign, i.e. where the torque *reference* crosses zero,
not at its extrema (at an extremum the torque keeps its sign and the gears stay
in contact). :func:`reversal_times` therefore returns the zero crossings of the
reference.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from twoinertia._docs import fill_doc
from twoinertia._jit import kernel
from twoinertia.params import ParameterError, check_finite, check_positive

__all__ = [
    "rms_error",
    "rms_after",
    "rms_estimation_error",
    "reversal_times",
    "max_error_after_reversal",
    "max_error_after_reversal_per_reversal",
    "stuck_time",
    "stuck_time_per_reversal",
    "peak_abs",
    "peak_abs_around_reversals",
    "step_metrics",
    "mean_over",
]

FloatArray = NDArray[np.float64]

# Relative tolerance on the spacing of ``t`` (fraction of dt); np.arange/linspace grids
# deviate by ~1e-12 relative, logged data with jitter beyond this is rejected.
_UNIFORM_RTOL = 1e-6
# Slack (fraction of dt) when deciding whether a window ends inside the record, so that
# a window ending exactly on the last sample is not lost to rounding.
_EDGE_SLACK = 1e-9


_T = "t : array_like, shape (n,)\n    Uniform sample times [s]."
_REVERSAL_PARAMETERS = (
    f"Parameters\n----------\n{_T}\n"
    "y, ref : array_like, shape (n,)\n    Joint-torque response and reference [N m].\n"
)
_DOCS = {
    "t": _T,
    "after_reversal": _REVERSAL_PARAMETERS
    + "window_s : float, optional\n"
    + "    Window length after each reversal [s], > 0. Default 0.05 s.",
    "stuck": _REVERSAL_PARAMETERS
    + "band_Nm : float\n"
    + '    Half-width of the band around 0 N m counted as "stuck" [N m], > 0.\n'
    + "window_s : float\n"
    + "    Length of the window examined after each reversal [s], > 0.",
    "window": """
        t_start, t_end : float, optional
            Closed evaluation window [s]; default the whole record.
        """,
    "raises_window": """
        Raises
        ------
        ParameterError
            Invalid traces, or a window holding no sample.
        """,
}
"""Docstring fragments shared by the metrics (`twoinertia._docs.fill_doc`)."""


# --------------------------------------------------------------------------- kernels
# ``t`` is validated (uniform, increasing) by the callers; kernels never allocate.


@kernel
def _first_at_or_after(t, v):
    """Index of the first sample with ``t[k] >= v`` (``len(t)`` if none)."""
    lo, hi = 0, t.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if t[mid] < v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@kernel
def window_span(t, lo, hi):
    """Samples ``i0 <= k < i1`` of the closed window ``lo <= t[k] <= hi`` [s]."""
    i0 = _first_at_or_after(t, lo)
    i1 = i0
    while i1 < t.shape[0] and t[i1] <= hi:
        i1 += 1
    return i0, i1


@kernel
def edge_slack(t):
    """Slack (`_EDGE_SLACK` of the mean period) when testing a window against the record's ends."""
    n = t.shape[0]
    return _EDGE_SLACK * ((t[n - 1] - t[0]) / (n - 1))


@kernel
def rms_span(t, e, i0, i1):
    """Trapezoidal RMS of ``e`` over the samples ``i0 .. i1 - 1`` (at least 2)."""
    acc = 0.0
    for k in range(i0, i1 - 1):
        acc += 0.5 * (e[k + 1] * e[k + 1] + e[k] * e[k]) * (t[k + 1] - t[k])
    return math.sqrt(acc / (t[i1 - 1] - t[i0]))


@kernel
def mean_span(x, i0, i1):
    """Mean of ``x[i0:i1]`` (at least one sample)."""
    acc = 0.0
    for k in range(i0, i1):
        acc += x[k]
    return acc / (i1 - i0)


@kernel
def peak_span(x, i0, i1):
    """``max |x[k]|`` over ``i0 <= k < i1`` (at least one sample)."""
    best = 0.0
    for k in range(i0, i1):
        a = abs(x[k])
        if a > best:
            best = a
    return best


@kernel
def reversals_into(t, ref, out):
    """Write the reversal times of ``ref`` (`reversal_times`) into ``out``; return their number."""
    m = 0
    prev = -1
    for k in range(ref.shape[0]):
        r = ref[k]
        if r == 0.0:
            continue
        if prev >= 0 and (r > 0.0) != (ref[prev] > 0.0):
            if k == prev + 1:
                ra, rb = ref[prev], r
                ta, tb = t[prev], t[k]
                out[m] = ta + (tb - ta) * ra / (ra - rb)
            else:
                out[m] = t[prev + 1]
            m += 1
        prev = k
    return m


@kernel
def peaks_in_windows(t, x, revs, m, before, after, out):
    """``out[i] = max |x|`` over ``[revs[i] - before, revs[i] + after]``; NaN past the record."""
    n = t.shape[0]
    slack = edge_slack(t)
    for i in range(m):
        lo = revs[i] - before
        hi = revs[i] + after
        out[i] = math.nan
        if lo < t[0] - slack or hi > t[n - 1] + slack:
            continue
        i0, i1 = window_span(t, lo, hi)
        if i1 > i0:
            out[i] = peak_span(x, i0, i1)


@kernel
def stuck_in_windows(t, y, ref, revs, m, band, window, out):
    """Stuck time after each reversal (`stuck_time_per_reversal`) into ``out`` [s]."""
    n = t.shape[0]
    dt = (t[n - 1] - t[0]) / (n - 1)
    slack = _EDGE_SLACK * dt
    for i in range(m):
        t_r = revs[i]
        end = t_r + window
        if i + 1 < m and revs[i + 1] < end:
            end = revs[i + 1]
        elif end > t[n - 1] + slack:
            out[i] = math.nan
            continue
        count = 0
        k = _first_at_or_after(t, t_r)
        while k < n and t[k] < end:
            if abs(y[k]) <= band and abs(ref[k]) > band:
                count += 1
            k += 1
        out[i] = dt * count


@kernel
def finite_mean(x, m):
    """Mean of the finite entries of ``x[:m]`` (NaN if none)."""
    acc = 0.0
    count = 0
    for i in range(m):
        if math.isfinite(x[i]):
            acc += x[i]
            count += 1
    return acc / count if count else math.nan


@kernel
def finite_max(x, m):
    """Largest finite entry of ``x[:m]`` (NaN if none)."""
    best = -math.inf
    found = False
    for i in range(m):
        if math.isfinite(x[i]) and x[i] > best:
            best = x[i]
            found = True
    return best if found else math.nan


@kernel
def _crossing(t, y, i0, y0, step, level):
    """First time ``(y - y0) / step`` reaches ``level`` from sample ``i0`` on, interpolated."""
    for k in range(i0, t.shape[0]):
        s = (y[k] - y0) / step
        if s >= level:
            if k == i0:
                return t[i0]
            sp = (y[k - 1] - y0) / step
            return t[k - 1] + (t[k] - t[k - 1]) * (level - sp) / (s - sp)
    return math.nan


@kernel
def step_into(t, y, i0, t_step, y0, yf, band, steady_s, out):
    """Step metrics of ``y`` from sample ``i0`` on into ``out`` (`step_metrics`).

    ``out = [rise_time_s, overshoot_pct, settling_time_s, steady_state_error]``;
    ``band`` is the settling band as a fraction of the step, ``steady_s`` the
    steady window [s].
    """
    n = t.shape[0]
    step = yf - y0
    t10 = _crossing(t, y, i0, y0, step, 0.1)
    t90 = _crossing(t, y, i0, y0, step, 0.9)
    out[0] = t90 - t10 if math.isfinite(t90) else math.nan
    s_max = -math.inf
    for k in range(i0, n):
        s = (y[k] - y0) / step
        if s > s_max:
            s_max = s
    out[1] = 100.0 * max(0.0, s_max - 1.0)
    tol = band * abs(step)
    last = -1
    for k in range(i0, n):
        if abs(y[k] - yf) - tol > 0.0:
            last = k
    if last < 0:
        out[2] = 0.0
    elif last == n - 1:
        out[2] = math.nan
    else:
        d0 = abs(y[last] - yf) - tol
        d1 = abs(y[last + 1] - yf) - tol
        t_in = t[last] + (t[last + 1] - t[last]) * d0 / (d0 - d1)
        out[2] = t_in - t_step
    j0 = _first_at_or_after(t, t[n - 1] - steady_s)
    if j0 < i0:
        j0 = i0
    out[3] = yf - mean_span(y, j0, n)


# --------------------------------------------------------------------------- validation


def _as_signal(name: str, x: Any) -> FloatArray:
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be an array of real numbers: {exc}") from None
    if arr.ndim != 1:
        raise ParameterError(f"{name} must be one-dimensional, got shape {arr.shape}")
    if arr.size < 2:
        raise ParameterError(f"{name} must have at least 2 samples, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise ParameterError(f"{name} must be finite, got {arr[bad]!r} at index {bad}")
    return np.ascontiguousarray(arr)  # one compiled specialisation of the kernels


def _as_time(t: Any) -> tuple[FloatArray, float]:
    tt = _as_signal("t", t)
    steps = np.diff(tt)
    if not np.all(steps > 0.0):
        raise ParameterError("t must be strictly increasing")
    dt = float((tt[-1] - tt[0]) / (tt.size - 1))
    if np.max(np.abs(steps - dt)) > _UNIFORM_RTOL * dt:
        raise ParameterError(
            f"t must be uniformly spaced (dt = {dt!r} s; worst step deviates by "
            f"{float(np.max(np.abs(steps - dt)))!r} s)"
        )
    return tt, dt


def _traces(t: Any, **signals: Any) -> tuple[FloatArray, float, list[FloatArray]]:
    tt, dt = _as_time(t)
    out = []
    for name, x in signals.items():
        arr = _as_signal(name, x)
        if arr.size != tt.size:
            raise ParameterError(f"{name} has {arr.size} samples but t has {tt.size}")
        out.append(arr)
    return tt, dt, out


def _window(
    t: FloatArray, t_start: float | None, t_end: float | None, min_samples: int
) -> tuple[int, int]:
    """Samples ``i0 <= k < i1`` of the closed window (`window_span`), checked."""
    lo = float(t[0]) if t_start is None else check_finite("t_start", t_start)
    hi = float(t[-1]) if t_end is None else check_finite("t_end", t_end)
    if hi < lo:
        raise ParameterError(f"t_end ({hi!r} s) must be >= t_start ({lo!r} s)")
    i0, i1 = window_span(t, lo, hi)
    n = i1 - i0
    if n < min_samples:
        raise ParameterError(
            f"window [t_start, t_end] = [{lo!r}, {hi!r}] s holds {n} samples of t "
            f"(record [{float(t[0])!r}, {float(t[-1])!r}] s); at least {min_samples} are needed"
        )
    return i0, i1


def _windowed(
    t: Any, t_start: float | None, t_end: float | None, min_samples: int, **signals: Any
) -> tuple[FloatArray, int, int, list[FloatArray]]:
    """Checked traces (`_traces`) and the samples ``i0 <= k < i1`` of their window (`_window`)."""
    tt, _, arrays = _traces(t, **signals)
    i0, i1 = _window(tt, t_start, t_end, min_samples)
    return tt, i0, i1, arrays


def _per_reversal(
    kernel: Any, t: FloatArray, ref: FloatArray, signals: tuple[Any, ...], args: tuple[Any, ...]
) -> FloatArray:
    """``kernel(t, *signals, revs, m, *args, out)`` over the ``m`` reversals of ``ref``; ``out``."""
    revs = _reversals(t, ref)
    out = np.empty(revs.size)
    kernel(t, *signals, revs, revs.size, *args, out)
    return out


@fill_doc(_DOCS)
def rms_error(
    t: Any, y: Any, ref: Any, t_start: float | None = None, t_end: float | None = None
) -> float:
    """Root-mean-square tracking error of ``y`` against ``ref``.

    Parameters
    ----------
    {{t}}
    y, ref : array_like, shape (n,)
        Response and reference [N m] (any unit; the result has the same unit).
    {{window}}

    Returns
    -------
    float
        RMS of ``y - ref`` [N m].

    Raises
    ------
    ParameterError
        Invalid traces, or a window holding fewer than 2 samples.

    Notes
    -----
    With ``e = y - ref`` and the selected samples ``t_a .. t_b``,

    .. math:: \\mathrm{RMS} = \\sqrt{\\frac{1}{t_b - t_a}\\int_{t_a}^{t_b} e^2\\,dt}

    with the integral by the trapezoidal rule. For a sine of amplitude ``A`` over a
    whole number of periods this is exactly ``A / sqrt(2)`` on any uniform grid.
    """
    tt, i0, i1, (yy, rr) = _windowed(t, t_start, t_end, 2, y=y, ref=ref)
    return float(rms_span(tt, yy - rr, i0, i1))


@fill_doc(_DOCS)
def rms_after(t: Any, err: Any, t_start: float, t_end: float | None = None) -> float:
    """RMS of an error trace from ``t_start`` on, e.g. after a load-side disturbance.

    Parameters
    ----------
    {{t}}
    err : array_like, shape (n,)
        Error trace [N m], e.g. ``T_s - T_s_ref`` or ``T_L - T_L_ref``.
    t_start : float
        Start of the closed window [s], e.g. the disturbance time (0.30 s in Fig. 10).
    t_end : float, optional
        End of the window [s]; default the end of the record.

    Returns
    -------
    float
        RMS of ``err`` over ``[t_start, t_end]`` [N m], as in :func:`rms_error`.
    """
    tt, i0, i1, (ee,) = _windowed(t, check_finite("t_start", t_start), t_end, 2, err=err)
    return float(rms_span(tt, ee, i0, i1))


@fill_doc(_DOCS)
def rms_estimation_error(
    t: Any,
    estimate: Any,
    measured: Any,
    t_start: float | None = None,
    t_end: float | None = None,
) -> float:
    """RMS difference between an estimated and a measured torque (e.g. RFOB vs sensor).

    An observer's estimate lags by its own low-pass (the RFOB's
    ``Q(s) = 1 / (s / w_c + 1)``, `twoinertia.observers`), and against the raw
    sensor that lag dominates; to judge the estimate itself, pass the sensor
    filtered by the same ``Q`` as ``measured`` (``rms_estimation_error_matched_Nm``
    of `twoinertia.scenarios.base`).

    Parameters
    ----------
    {{t}}
    estimate, measured : array_like, shape (n,)
        Estimated torque (``T_s_hat``) and measured torque [N m].
    {{window}}

    Returns
    -------
    float
        RMS of ``estimate - measured`` [N m], as in :func:`rms_error`.
    """
    tt, i0, i1, (ee, mm) = _windowed(t, t_start, t_end, 2, estimate=estimate, measured=measured)
    return float(rms_span(tt, ee - mm, i0, i1))


def _reversals(t: FloatArray, ref: FloatArray) -> FloatArray:
    out = np.empty(t.size)
    return out[: reversals_into(t, ref, out)]


@fill_doc(_DOCS)
def reversal_times(t: Any, ref: Any) -> FloatArray:
    """Times at which the torque reference reverses, i.e. crosses zero.

    Parameters
    ----------
    {{t}}
    ref : array_like, shape (n,)
        Joint-torque reference [N m]. Use the noise-free reference, not a measured
        torque: every sign change counts, there is no hysteresis.

    Returns
    -------
    ndarray, shape (m,)
        Reversal times [s], increasing; empty if the reference never changes sign.

    Notes
    -----
    A reversal is a change of sign between two successive non-zero samples of
    ``ref`` (samples exactly zero carry no sign and are skipped). Between adjacent
    samples of opposite sign the time is found by linear interpolation; when the
    reference rests exactly at zero in between, it is the time of the first zero
    sample (where the reference reaches zero). Touching zero and returning to the
    same sign, and a start or end at zero, are not reversals. Zero crossings rather
    than extrema are used because the backlash gap is traversed where the
    transmitted torque changes sign (module docstring; Figs. 9 and 12 of the paper).
    For ``sin(2 pi f t)`` the reversals are ``k / (2 f)``, ``k = 1, 2, ...``.
    """
    tt, _, (rr,) = _traces(t, ref=ref)
    return _reversals(tt, rr)


@fill_doc(_DOCS)
def max_error_after_reversal_per_reversal(
    t: Any, y: Any, ref: Any, window_s: float = 0.05
) -> FloatArray:
    """Largest tracking error in a window after each reversal.

    {{after_reversal}}

    Returns
    -------
    ndarray, shape (m,)
        For each reversal ``t_r`` of :func:`reversal_times`, ``max |y - ref|`` over
        the samples in ``[t_r, t_r + window_s]`` [N m]. NaN where that window runs
        past the end of the record (its maximum would be underestimated).
        Windows may overlap the next reversal; they are not clipped.
    """
    tt, _, (yy, rr) = _traces(t, y=y, ref=ref)
    w = check_positive("window_s", window_s, "s")
    return _per_reversal(peaks_in_windows, tt, rr, (yy - rr,), (0.0, w))


@fill_doc(_DOCS)
def max_error_after_reversal(t: Any, y: Any, ref: Any, window_s: float = 0.05) -> float:
    """Largest tracking error after any reversal [N m].

    The maximum over reversals of :func:`max_error_after_reversal_per_reversal`,
    i.e. ``max |y - ref|`` over all windows ``[t_r, t_r + window_s]`` that end
    inside the record. NaN if there is no such window (no reversal, or only one too
    close to the end of the record).

    {{after_reversal}}

    Returns
    -------
    float
    """
    per = max_error_after_reversal_per_reversal(t, y, ref, window_s)
    return float(finite_max(per, per.size))


@fill_doc(_DOCS)
def stuck_time_per_reversal(
    t: Any, y: Any, ref: Any, band_Nm: float, window_s: float
) -> FloatArray:
    """Time the response stays stuck near 0 N m after each reversal.

    {{stuck}}

    Returns
    -------
    ndarray, shape (m,)
        For each reversal ``t_r`` of :func:`reversal_times`, the stuck time [s].
        NaN where the window ends past the end of the record.

    Notes
    -----
    The window after reversal ``t_r`` is ``W = [t_r, min(t_r + window_s, t_next))``
    with ``t_next`` the next reversal (so a sample is never counted twice). The
    stuck time is the measure of

    .. math:: \\{t \\in W : |y(t)| \\le b \\ \\text{and}\\ |ref(t)| > b\\}

    with ``b = band_Nm``: the time the response sits at zero torque although the
    reference has already moved out of the band (the sticking of Figs. 9 and 12 while
    the motor side crosses the gap). The set need not be contiguous, so a lagging
    response that reaches zero late is still counted. Each sample ``t_k`` in ``W``
    stands for ``[t_k, t_k + dt)``, so the result is a multiple of ``dt`` and is
    accurate to about one sample.
    """
    tt, _, (yy, rr) = _traces(t, y=y, ref=ref)
    b = check_positive("band_Nm", band_Nm, "N m")
    w = check_positive("window_s", window_s, "s")
    return _per_reversal(stuck_in_windows, tt, rr, (yy, rr), (b, w))


@fill_doc(_DOCS)
def stuck_time(t: Any, y: Any, ref: Any, band_Nm: float, window_s: float) -> float:
    """Mean stuck time over reversals [s].

    The mean of the finite entries of :func:`stuck_time_per_reversal` (see there for
    the definition). NaN if no reversal has a complete window in the record.

    {{stuck}}

    Returns
    -------
    float
    """
    per = stuck_time_per_reversal(t, y, ref, band_Nm, window_s)
    return float(finite_mean(per, per.size))


@fill_doc(_DOCS)
def peak_abs(t: Any, x: Any, t_start: float | None = None, t_end: float | None = None) -> float:
    """Peak absolute value of a signal, e.g. the peak motor torque [N m].

    Sampled values only, not interpolated: for a signal held over each period
    (the motor torque ``T_M``) this is its exact peak, for a continuous signal a
    lower bound.

    Parameters
    ----------
    {{t}}
    x : array_like, shape (n,)
        Signal whose largest magnitude is taken, e.g. ``T_M`` [N m] (any unit;
        the result has the same unit).
    {{window}}

    Returns
    -------
    float
        ``max |x|`` over the samples in the window.

    {{raises_window}}
    """
    tt, i0, i1, (xx,) = _windowed(t, t_start, t_end, 1, x=x)
    return float(peak_span(xx, i0, i1))


@fill_doc(_DOCS)
def peak_abs_around_reversals(t: Any, x: Any, ref: Any, half_window_s: float) -> FloatArray:
    """Peak absolute value of a signal around each reversal of the reference.

    Parameters
    ----------
    {{t}}
    x : array_like, shape (n,)
        Signal, e.g. the motor torque [N m].
    ref : array_like, shape (n,)
        Joint-torque reference whose zero crossings are the reversals [N m].
    half_window_s : float
        Half-width of the window centred on each reversal [s], > 0.

    Returns
    -------
    ndarray, shape (m,)
        For each reversal ``t_r`` of :func:`reversal_times`, ``max |x|`` over the
        samples in ``[t_r - half_window_s, t_r + half_window_s]``. NaN where the
        window extends before the start or past the end of the record. Use
        ``np.nanmax`` for the peak over all reversals (e.g. the compensation spike
        of Fig. 14).
    """
    tt, _, (xx, rr) = _traces(t, x=x, ref=ref)
    h = check_positive("half_window_s", half_window_s, "s")
    return _per_reversal(peaks_in_windows, tt, rr, (xx,), (h, h))


@fill_doc(_DOCS)
def step_metrics(
    t: Any,
    y: Any,
    t_step: float,
    final_value: float,
    *,
    initial_value: float | None = None,
    settling_band: float = 0.02,
    steady_window_s: float | None = None,
) -> dict[str, float]:
    """Rise time, overshoot, settling time and steady-state error of a step response.

    Parameters
    ----------
    {{t}}
    y : array_like, shape (n,)
        Response [N m].
    t_step : float
        Time of the step [s], inside the record with at least 2 samples at or after it.
    final_value : float
        Value the response should reach, normally the step reference [N m].
    initial_value : float, optional
        Value before the step [N m]; default ``y`` at the last sample at or before
        ``t_step``. Must differ from ``final_value``.
    settling_band : float, optional
        Settling band as a fraction of the step size ``|final_value - initial_value|``;
        default 0.02 (2 %).
    steady_window_s : float, optional
        Length of the window at the end of the record averaged for the steady-state
        value [s]; default the last 10 % of the time after ``t_step``.

    Returns
    -------
    dict
        ``rise_time_s``: time from 10 % to 90 % of the step [s], each crossing time
        linearly interpolated at its first crossing after ``t_step``; NaN if 90 % is
        never reached.
        ``overshoot_pct``: ``100 * max(0, max(s) - 1)`` with the normalised response
        ``s = (y - initial_value) / (final_value - initial_value)`` over ``t >= t_step``
        [%]; measured against ``final_value``, not against the response's own end value.
        ``settling_time_s``: the time after ``t_step`` from which on
        ``|y - final_value| <= settling_band * |final_value - initial_value|`` for every
        remaining sample [s], the exit from the band interpolated linearly; 0 if always
        in the band; NaN if the last sample is outside the band (never settles).
        ``steady_state_error``: ``final_value - mean(y)`` over the steady window [N m].

    Notes
    -----
    For ``1 - exp(-t/tau)`` the rise time is ``tau ln 9`` and the 2 % settling time
    ``tau ln 50``; a second-order system with damping ratio ``zeta < 1`` overshoots by
    ``100 exp(-pi zeta / sqrt(1 - zeta^2))`` %.
    """
    tt, dt, (yy,) = _traces(t, y=y)
    ts = check_finite("t_step", t_step)
    yf = check_finite("final_value", final_value)
    after = tt >= ts - _EDGE_SLACK * dt
    if int(np.count_nonzero(after)) < 2 or ts < tt[0] - _EDGE_SLACK * dt:
        raise ParameterError(
            f"t_step = {ts!r} s must lie in the record [{float(tt[0])!r}, {float(tt[-1])!r}] s "
            "with at least 2 samples at or after it"
        )
    if initial_value is None:
        k0 = int(np.flatnonzero(tt <= ts + _EDGE_SLACK * dt)[-1])
        y0 = float(yy[k0])
    else:
        y0 = check_finite("initial_value", initial_value)
    step = yf - y0
    if step == 0.0:
        raise ParameterError(
            f"final_value ({yf!r}) must differ from initial_value ({y0!r}): no step"
        )
    band = check_positive("settling_band", settling_band, "(fraction of the step)")

    i0 = int(np.flatnonzero(after)[0])
    span = float(tt[-1] - tt[i0])
    w = (
        0.1 * span
        if steady_window_s is None
        else check_positive("steady_window_s", steady_window_s, "s")
    )
    out = np.empty(4)
    step_into(tt, yy, i0, ts, y0, yf, band, w, out)
    rise, overshoot, settling, steady_error = (float(v) for v in out)
    return {
        "rise_time_s": rise,
        "overshoot_pct": overshoot,
        "settling_time_s": settling,
        "steady_state_error": steady_error,
    }


@fill_doc(_DOCS)
def mean_over(t: Any, x: Any, t_start: float | None = None, t_end: float | None = None) -> float:
    """Mean of the samples of a signal in a window, e.g. its final value [N m].

    Every sample in the window weighs the same, ``sum(x[k]) / m`` over its ``m``
    samples, where `rms_error` integrates by the trapezoidal rule; a single
    sample is enough.

    Parameters
    ----------
    {{t}}
    x : array_like, shape (n,)
        Signal to average, e.g. the joint torque ``T_s`` over the end of a run
        [N m] (any unit; the result has the same unit).
    {{window}}

    Returns
    -------
    float
        The arithmetic mean of the samples in the window (not time-weighted).

    {{raises_window}}
    """
    tt, i0, i1, (xx,) = _windowed(t, t_start, t_end, 1, x=x)
    return float(mean_span(xx, i0, i1))
