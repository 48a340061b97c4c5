"""Tustin discretization of low-order continuous transfer functions.

A thin layer over `scipy.signal.bilinear`: it validates the continuous
transfer function, applies optional frequency prewarping, and packs the
result into the fixed 5-vector that the compiled kernels of
`twoinertia.blocks` consume.

Coefficient layout
------------------
``coef = [b0, b1, b2, a1, a2]`` (float64) for

    H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2),

i.e. ``a0`` normalised to 1. Orders 0 and 1 are zero-padded, so one layout
holds every proper transfer function of order <= 2. The paper discretizes
all controllers by Tustin conversion at 2 kHz (Section V).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from twoinertia.errors import ParameterError
from twoinertia.params import check_positive

if TYPE_CHECKING:  # pragma: no cover
    import control

__all__ = [
    "MAX_ORDER",
    "N_COEF",
    "filtered_model",
    "response",
    "series",
    "state_space",
    "to_control",
    "tustin",
]

MAX_ORDER = 2
"""Highest continuous transfer-function order the coefficient layout holds."""

N_COEF = 5
"""Length of a coefficient vector ``[b0, b1, b2, a1, a2]``."""


def _polynomial(name: str, p: Sequence[float] | np.ndarray) -> np.ndarray:
    """Return ``p`` as a 1-D float array in descending powers of s, leading zeros removed."""
    arr = np.atleast_1d(np.asarray(p, dtype=np.float64))
    if arr.ndim != 1 or arr.size == 0:
        raise ParameterError(
            f"{name} must be a 1-D sequence of coefficients in descending powers of s, got {p!r}"
        )
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} coefficients must be finite, got {p!r}")
    return np.trim_zeros(arr, "f")


def tustin(
    num: Sequence[float] | np.ndarray,
    den: Sequence[float] | np.ndarray,
    dt: float,
    prewarp_Hz: float | None = None,
) -> np.ndarray:
    """Discretize ``num(s)/den(s)`` by the Tustin (bilinear) transform.

    Parameters
    ----------
    num, den : sequence of float
        Numerator and denominator coefficients in descending powers of s
        (SI units of the transfer function). Proper: ``deg num <= deg den <= 2``.
    dt : float
        Sampling period [s], > 0.
    prewarp_Hz : float, optional
        Prewarp frequency [Hz], in (0, 1/(2 dt)). When given, the discrete
        response equals the continuous one exactly at this frequency.

    Returns
    -------
    numpy.ndarray
        ``[b0, b1, b2, a1, a2]`` (see the module docstring).

    Raises
    ------
    ParameterError
        If the transfer function is improper, of order > 2, has a zero
        denominator, or has a pole at ``s = 2/dt`` (mapped to z = infinity);
        if ``dt`` or ``prewarp_Hz`` is out of range.

    Notes
    -----
    Tustin maps ``s = (2/dt) (z - 1)/(z + 1)``. Prewarping at ``w0 = 2 pi f0``
    replaces ``2/dt`` by ``w0 / tan(w0 dt / 2)``, which is the same bilinear
    map with the scaled sampling rate ``fs' = w0 / (2 tan(w0 dt / 2))``
    passed to `scipy.signal.bilinear`.
    """
    dt = check_positive("dt", dt, "s")
    b = _polynomial("num", num)
    a = _polynomial("den", den)
    if a.size == 0:
        raise ParameterError(f"den must not be identically zero, got {den!r}")
    if a.size - 1 > MAX_ORDER:
        raise ParameterError(
            f"den has degree {a.size - 1}; only orders <= {MAX_ORDER} are supported "
            "(split the transfer function into a cascade of second-order sections)"
        )
    if b.size > a.size:
        raise ParameterError(
            f"transfer function is improper: deg num = {b.size - 1} > deg den = {a.size - 1}; "
            "add a low-pass factor (e.g. a pseudo-differential) to make it proper"
        )

    fs = 1.0 / dt
    if prewarp_Hz is not None:
        f0 = check_positive("prewarp_Hz", prewarp_Hz, "Hz")
        if not f0 < 0.5 / dt:
            raise ParameterError(
                f"prewarp_Hz must be below the Nyquist frequency 1/(2 dt) = {0.5 / dt:g} Hz, "
                f"got {f0!r}"
            )
        w0 = 2.0 * math.pi * f0
        fs = w0 / (2.0 * math.tan(w0 * dt / 2.0))

    # a0 of the discrete denominator is den evaluated at s = 2 fs; zero means a pole at z = inf.
    a0 = np.polyval(a, 2.0 * fs)
    if abs(a0) <= 1e-12 * np.sum(np.abs(a) * (2.0 * fs) ** np.arange(a.size - 1, -1, -1)):
        raise ParameterError(
            f"den has a root at s = 2/dt = {2.0 * fs:g} rad/s, which Tustin maps to z = infinity; "
            "change dt or the pole"
        )

    if b.size == 0:
        return np.zeros(N_COEF)  # the zero transfer function
    return np.array(_bilinear(tuple(b.tolist()), tuple(a.tolist()), fs))


@functools.lru_cache(maxsize=4096)
def _bilinear(b: tuple[float, ...], a: tuple[float, ...], fs: float) -> tuple[float, ...]:
    """`scipy.signal.bilinear` packed into the layout (cached: designs rebuild the same blocks)."""
    from scipy import signal

    bz, az = signal.bilinear(np.array(b), np.array(a), fs=fs)
    coef = np.zeros(N_COEF)
    n = az.size
    coef[:n] = bz[-n:] if bz.size >= n else np.pad(bz, (n - bz.size, 0))
    coef[MAX_ORDER + 1 : MAX_ORDER + n] = az[1:]
    return tuple(coef.tolist())


def _discrete_order(coef: np.ndarray) -> int:
    """Smallest order n such that ``coef`` holds no nonzero term beyond z^-n."""
    b, a = coef[:3], np.concatenate(([1.0], coef[3:]))
    for n in (2, 1):
        if b[n] != 0.0 or a[n] != 0.0:
            return n
    return 0


def _num_den(coef: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(num, den)`` of ``coef`` in positive powers of z, the padding's zero terms removed."""
    c = np.asarray(coef, dtype=np.float64)
    if c.shape != (N_COEF,) or not np.all(np.isfinite(c)):
        raise ParameterError(
            f"coef must be {N_COEF} finite floats [b0, b1, b2, a1, a2], got {coef!r}"
        )
    n = _discrete_order(c)
    return c[: n + 1], np.concatenate(([1.0], c[3 : 3 + n]))


def to_control(coef: Sequence[float] | np.ndarray, dt: float | bool) -> control.TransferFunction:
    """Return the python-control discrete transfer function of ``coef``.

    Parameters
    ----------
    coef : sequence of float
        ``[b0, b1, b2, a1, a2]`` (see the module docstring).
    dt : float or True
        Sampling period [s], > 0, or ``True`` for a discrete system of
        unspecified period (python-control's convention).

    Returns
    -------
    control.TransferFunction
        ``H(z)`` in positive powers of z, with trailing zero terms of the
        padded layout removed so no spurious pole/zero at z = 0 appears.
    """
    import control

    num, den = _num_den(coef)
    if dt is not True:
        dt = check_positive("dt", dt, "s")
    return control.tf(num, den, dt)


def state_space(
    coef: Sequence[float] | np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A minimal discrete state-space realization ``(A, B, C, D)`` of ``coef``.

    The same ``H(z)`` as `to_control` (zero terms of the padding removed, so the
    order is the section's own), realized by `scipy.signal.tf2ss` (controllable
    canonical form); for the loop analyses, which need matrices, not a
    python-control object.

    Parameters
    ----------
    coef : sequence of float
        ``[b0, b1, b2, a1, a2]`` (see the module docstring).

    Returns
    -------
    (A, B, C, D) : tuple of numpy.ndarray
        Shapes ``(n, n), (n, 1), (1, n), (1, 1)`` for a section of order ``n``.
    """
    from scipy.signal import tf2ss

    num, den = _num_den(coef)
    if den.size == 1:  # a gain (tf2ss would give it a dead state)
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[num[0]]])
    return tf2ss(num, den)


def response(coef: Sequence[float] | np.ndarray, z: np.ndarray) -> np.ndarray:
    """``H(z)`` of the section ``coef`` at the complex points ``z``.

    Parameters
    ----------
    coef : sequence of float
        ``[b0, b1, b2, a1, a2]`` (see the module docstring).
    z : ndarray of complex
        Points of the z-plane, nonzero (``exp(j 2 pi f dt)`` for a frequency response).

    Returns
    -------
    ndarray of complex
        ``(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)``, the shape of ``z``.
    """
    b0, b1, b2, a1, a2 = np.asarray(coef, dtype=np.float64)
    zi = 1.0 / np.asarray(z, dtype=np.complex128)
    return (b0 + zi * (b1 + zi * b2)) / (1.0 + zi * (a1 + zi * a2))


def series(first: Sequence[float] | np.ndarray, second: Sequence[float] | np.ndarray) -> np.ndarray:
    """The series connection of two discrete sections, as one section.

    Parameters
    ----------
    first, second : sequence of float
        ``[b0, b1, b2, a1, a2]`` each; the product must still be of order <= 2.

    Returns
    -------
    numpy.ndarray
        ``[b0, b1, b2, a1, a2]`` of ``H1(z) H2(z)`` (polynomial products in ``z^-1``).
    """
    c1, c2 = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    num = np.convolve(c1[:3], c2[:3])
    den = np.convolve(np.concatenate(([1.0], c1[3:])), np.concatenate(([1.0], c2[3:])))
    if np.any(num[3:] != 0.0) or np.any(den[3:] != 0.0):
        raise ParameterError("the series connection is of order > 2; split it into two sections")
    return np.concatenate((num[:3], den[1:3]))


def filtered_model(
    model: Sequence[float], cutoff_Hz: float, dt: float, prewarp: bool = False
) -> np.ndarray:
    """Tustin of ``model(s) Q(s)``, ``Q = 1/(s/w + 1)``, with the corner of Q optionally prewarped.

    The observers' ``Q (J_n s + D_n)``, the velocity FF ``Q_FF (J_Mn s + D_Mn)`` and
    the pseudo-differential ``s Q`` are a first-order model times a low-pass.
    Prewarping the whole product at the corner would also scale the model's
    ``s`` at low frequency (by ``w dt/2 / tan(w dt/2)``: 0.87 at 400 Hz and 2 kHz,
    a 13 % inertia error in a DOB). So only Q is prewarped (its -3 dB point is
    then exactly at ``cutoff_Hz``) and the model is mapped by the plain Tustin
    ``s = (2/dt)(1 - z^-1)/(1 + z^-1)``, whose pole at ``z = -1`` cancels the zero
    of ``Q(z)`` there, leaving a first-order section.

    Parameters
    ----------
    model : sequence of float
        ``[m1, m0]`` of ``m1 s + m0`` (e.g. ``[J_n, D_n]``, or ``[1, 0]`` for ``s``).
    cutoff_Hz : float
        Corner of Q [Hz], below the Nyquist frequency.
    dt : float
        Sampling period [s].
    prewarp : bool
        Prewarp Q's corner.

    Returns
    -------
    numpy.ndarray
        ``[b0, b1, 0, a1, 0]``. Without ``prewarp`` this is `tustin` of
        ``(m1 s + m0)/(s/w + 1)`` up to rounding.
    """
    m1, m0 = (float(v) for v in model)
    w = 2.0 * math.pi * check_positive("cutoff_Hz", cutoff_Hz, "Hz")
    q = tustin([1.0], [1.0 / w, 1.0], dt, cutoff_Hz if prewarp else None)
    # Q(z) = q0 (1 + z^-1)/(1 + a1 z^-1); model(z) = (2 m1/dt (1 - z^-1) + m0 (1 + z^-1))/(1 + z^-1)
    k = 2.0 * m1 / dt
    return np.array([q[0] * (k + m0), q[0] * (m0 - k), 0.0, q[3], 0.0])
