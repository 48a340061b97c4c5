"""Encoders and velocity estimation (what a controller sees of the plant).

An encoder of ``bits`` bits per revolution quantizes an angle to the nearest
multiple of ``2 pi / 2**bits`` rad (error at most half a count): `quantize` is
the one quantizer of the package (the simulated bench, the identification
experiments and the engine all call it). Velocities given to a controller are
either ideal (the true ``omega``) or computed from the quantized angles by a
`VelocityEstimator`: the backward difference ``(theta_k - theta_{k-1}) / dt``
or the pseudo-differential ``s / (tau_p s + 1)`` discretized by Tustin
(`twoinertia.blocks.PseudoDifferential`). Both are differentiators
``H(z) = (1 - z^-1) G(z)``; the kernel runs ``G`` (a section of
`twoinertia.blocks.tf2_step`) on the angle increments ``theta_k - theta_{k-1}``,
which are exact for encoder readings and stay small however far the shaft has
turned (``H`` on the absolute angle would lose digits to cancellation after
many revolutions). ``G`` is derived from ``H`` by deflating the root at
``z = 1`` (`VelocityEstimator.coefficients`); the loop analysis converts ``H``
itself (`VelocityEstimator.to_control`).

The simulation sections of the paper (IV) use ideal measurements, the default
of `SensorConfig`. The deployed controller estimates its velocities with the
estimator of its design (`twoinertia.controller.ControllerDesign.velocity`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from twoinertia._docs import fill_doc
from twoinertia._jit import kernel, kernel_inline
from twoinertia.blocks import PseudoDifferential, tf2_step
from twoinertia.discretize import state_space, to_control
from twoinertia.errors import ParameterError
from twoinertia.params import check_positive

if TYPE_CHECKING:  # pragma: no cover
    import control

__all__ = [
    "DEFAULT_VELOCITY_CUTOFF_HZ",
    "PAPER_ENCODER_BITS",
    "SensorConfig",
    "VelocityEstimator",
    "quantize",
    "quantize_angles",
    "sense",
]

PAPER_ENCODER_BITS = 20
"""The bench's encoders, both sides [bits per revolution]: "20 bit high resolution
encoders" (Section V), 6.0e-6 rad a count; the default of the simulated bench, its
supervisor and the identification experiments."""

_DT_PARAM = "Parameters\n----------\ndt : float\n    Sampling period [s]."
_DOCS = {
    "dt_param": _DT_PARAM,
    "dt_array": _DT_PARAM + "\n\nReturns\n-------\nnumpy.ndarray",
}
"""Docstring sections the sampled-coefficient methods share (`twoinertia._docs.fill_doc`)."""

DEFAULT_VELOCITY_CUTOFF_HZ = 500.0
"""Cutoff of the pseudo-differential velocity estimator [Hz] (the bench's and the
deployed controller's): 2.5 times the 200 Hz velocity loop, half the Nyquist
frequency at 2 kHz."""

VEL_IDEAL, VEL_ESTIMATED = 0, 1
_METHODS = ("ideal", "backward", "pseudo")
# coef layout of `sense`: [q, velocity mode, G: b0, b1, b2, a1, a2]
# state layout: [initialised, theta_M prev, theta_L prev, G_M s0, s1, G_L s0, s1]
_N_STATE = 7


@kernel
def quantize(theta: float, q: float) -> float:
    """The encoder reading of an angle: the nearest multiple of the resolution.

    Parameters
    ----------
    theta : float
        Angle [rad].
    q : float
        Resolution [rad per count]; 0 means no quantization.

    Returns
    -------
    float
    """
    if q == 0.0:
        return theta
    return q * np.round(theta / q)


@kernel
def _quantize_loop(theta: np.ndarray, q: float, out: np.ndarray) -> None:
    for i in range(theta.size):
        out[i] = quantize(theta[i], q)


def quantize_angles(theta: Any, bits: int | None) -> np.ndarray:
    """Encoder readings of angles (`quantize` on every sample).

    Parameters
    ----------
    theta : array_like
        Angles [rad].
    bits : int or None
        Encoder resolution [bits per revolution]; None returns a copy of the exact angles.

    Returns
    -------
    numpy.ndarray
        Same shape as ``theta``.
    """
    arr = np.ascontiguousarray(np.asarray(theta, dtype=np.float64)).ravel()
    out = np.empty_like(arr)
    _quantize_loop(arr, SensorConfig(encoder_bits=bits).resolution, out)
    return out.reshape(np.shape(theta))


@dataclass(frozen=True)
class VelocityEstimator:
    """How velocities are obtained: true values, or estimated from the encoder angles.

    Parameters
    ----------
    method : {'ideal', 'backward', 'pseudo'}
        True velocity (a simulation only), backward difference
        ``(theta_k - theta_{k-1})/dt``, or the pseudo-differential
        ``s/(tau_p s + 1)`` (Tustin) with cutoff ``cutoff_Hz``.
    cutoff_Hz : float
        Pseudo-differential cutoff ``1/(2 pi tau_p)`` [Hz], below the Nyquist
        frequency of the ``dt`` it is used at.
    """

    method: str = "pseudo"
    cutoff_Hz: float = DEFAULT_VELOCITY_CUTOFF_HZ

    def __post_init__(self) -> None:
        if self.method not in _METHODS:
            raise ParameterError(f"velocity must be one of {list(_METHODS)}, got {self.method!r}")
        object.__setattr__(
            self, "cutoff_Hz", check_positive("velocity_cutoff_Hz", self.cutoff_Hz, "Hz")
        )

    @fill_doc(_DOCS)
    def angle_coefficients(self, dt: float) -> np.ndarray:
        """``[b0, b1, b2, a1, a2]`` of ``H(z)``, angle -> velocity (zeros when ideal).

        {{dt_array}}
        """
        dt = check_positive("dt", dt, "s")
        if self.method == "pseudo":
            if not self.cutoff_Hz < 0.5 / dt:
                raise ParameterError(
                    f"velocity_cutoff_Hz = {self.cutoff_Hz} Hz must be below the Nyquist "
                    f"frequency {0.5 / dt:g} Hz; lower it"
                )
            return np.array(PseudoDifferential(dt, cutoff_Hz=self.cutoff_Hz).coef)
        if self.method == "backward":
            return np.array([1.0 / dt, -1.0 / dt, 0.0, 0.0, 0.0])
        return np.zeros(5)

    @fill_doc(_DOCS)
    def coefficients(self, dt: float) -> np.ndarray:
        """``[b0, b1, b2, a1, a2]`` of ``G(z) = H(z)/(1 - z^-1)``, increment -> velocity.

        ``H`` is a differentiator (``b0 + b1 + b2 = 0``), so
        ``b0 + b1 z^-1 + b2 z^-2 = (1 - z^-1)(b0 - b2 z^-1)``.

        {{dt_array}}
        """
        h = self.angle_coefficients(dt)
        return np.array([h[0], -h[2], 0.0, h[3], h[4]])

    @fill_doc(_DOCS)
    def to_control(self, dt: float) -> control.TransferFunction:
        """The estimator ``theta -> omega_hat`` as a discrete transfer function (not 'ideal').

        {{dt_param}}

        Returns
        -------
        control.TransferFunction
        """
        return to_control(self._filter(dt), dt)

    @fill_doc(_DOCS)
    def state_space(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The estimator ``theta -> omega_hat`` as matrices ``(A, B, C, D)`` (not 'ideal').

        The realization of `twoinertia.discretize.state_space`, for the loop analyses.

        {{dt_param}}

        Returns
        -------
        (A, B, C, D) : tuple of numpy.ndarray
        """
        return state_space(self._filter(dt))

    def _filter(self, dt: float) -> np.ndarray:
        if self.method == "ideal":
            raise ParameterError("the ideal velocity 'estimator' has no transfer function")
        return self.angle_coefficients(dt)


@dataclass(frozen=True)
class SensorConfig:
    """What the controller measures.

    Parameters
    ----------
    encoder_bits : int or None
        Encoder resolution in bits per revolution (both sides); None = ideal
        angles. The paper's bench has `PAPER_ENCODER_BITS` (20, 6.0e-6 rad per count).
    velocity : {'ideal', 'backward', 'pseudo'}
        How omega_M, omega_L are obtained (`VelocityEstimator`).
    velocity_cutoff_Hz : float
        Cutoff ``1 / (2 pi tau_p)`` of the pseudo-differential [Hz].
    """

    encoder_bits: int | None = None
    velocity: str = "ideal"
    velocity_cutoff_Hz: float = DEFAULT_VELOCITY_CUTOFF_HZ

    def __post_init__(self) -> None:
        b = self.encoder_bits
        if b is not None and (isinstance(b, bool) or not isinstance(b, int) or not 1 <= b <= 64):
            raise ParameterError(f"encoder_bits must be an integer in [1, 64] or None, got {b!r}")
        _ = self.estimator  # validates velocity and velocity_cutoff_Hz

    @property
    def estimator(self) -> VelocityEstimator:
        """The velocity estimator of this configuration."""
        return VelocityEstimator(self.velocity, self.velocity_cutoff_Hz)

    @property
    def resolution(self) -> float:
        """Angle per count [rad] (0 for ideal angles)."""
        return 0.0 if self.encoder_bits is None else 2.0 * math.pi / 2.0**self.encoder_bits

    @property
    def ideal(self) -> bool:
        """True when the controller sees the true state."""
        return self.encoder_bits is None and self.velocity == "ideal"

    @fill_doc(_DOCS)
    def coefficients(self, dt: float) -> np.ndarray:
        """Coefficient array of the compiled `sense` kernel (read-only).

        {{dt_array}}
        """
        return _coefficients(self, float(dt))

    @staticmethod
    def initial_state() -> np.ndarray:
        """A fresh state for `sense` (initialised on the first sample)."""
        return np.zeros(_N_STATE)


@functools.lru_cache(maxsize=64)
def _coefficients(config: SensorConfig, dt: float) -> np.ndarray:
    mode = VEL_IDEAL if config.velocity == "ideal" else VEL_ESTIMATED
    coef = np.concatenate(([config.resolution, mode], config.estimator.coefficients(dt)))
    coef.flags.writeable = False
    return coef


@kernel_inline
def sense(coef: np.ndarray, state: np.ndarray, xs: np.ndarray, y: np.ndarray) -> None:
    """Measure the plant state into ``y = [theta_M, theta_L, omega_M, omega_L]``.

    On the first call the velocity estimators start at rest on the first
    angle sample (velocity 0 if estimated, true velocity if ideal).

    Parameters
    ----------
    coef : numpy.ndarray
        `SensorConfig.coefficients`.
    state : numpy.ndarray
        From `SensorConfig.initial_state`, updated in place.
    xs : numpy.ndarray
        Plant state (`twoinertia.plant.initial_state` layout).
    y : numpy.ndarray
        Length 4, written.
    """
    q = coef[0]
    if coef[1] == VEL_IDEAL and q == 0.0:
        # Ideal sensing, the default: a copy. Tested first so that the
        # quantizer's divisions are not computed (and then discarded) per sample.
        y[0] = xs[0]
        y[1] = xs[1]
        y[2] = xs[2]
        y[3] = xs[3]
        return
    th_M = quantize(xs[0], q)
    th_L = quantize(xs[1], q)
    y[0] = th_M
    y[1] = th_L
    if coef[1] == VEL_IDEAL:
        y[2] = xs[2]
        y[3] = xs[3]
        return
    if state[0] == 0.0:  # at rest on the first sample: zero increments, zero filter state
        state[0] = 1.0
        state[1] = th_M
        state[2] = th_L
    g = coef[2:7]
    y[2] = tf2_step(g, state[3:5], th_M - state[1])
    y[3] = tf2_step(g, state[5:7], th_L - state[2])
    state[1] = th_M
    state[2] = th_L
