"""Encoders and velocity estimation (what a controller sees of the plant).

An encoder of ``bits`` bits per revolution quantizes an angle to the nearest
multiple of ``2 pi / 2**bits`` rad (error at most half a count). Velocities
given to a controller are either ideal (the true ``omega``) or computed from the
quantized angles, by backward difference ``(theta_k - theta_{k-1}) / dt`` or by
the pseudo-differential ``s / (tau_p s + 1)`` discretized by Tustin.

The simulation sections of the paper (IV) use ideal measurements, the default.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from twoinertia._jit import kernel, kernel_inline
from twoinertia.blocks import tf2_step
from twoinertia.discretize import tustin
from twoinertia.params import ParameterError, check_positive

__all__ = ["SensorConfig", "sense", "quantize"]

VEL_IDEAL, VEL_BACKWARD, VEL_PSEUDO = 0, 1, 2
_VELOCITY_MODES = {"ideal": VEL_IDEAL, "backward": VEL_BACKWARD, "pseudo": VEL_PSEUDO}
# coef layout: [q, velocity mode, dt, b0, b1, b2, a1, a2]
# state layout: [initialised, theta_M prev, theta_L prev, pd_M s1, s2, pd_L s1, s2]
_N_STATE = 7


@kernel
def quantize(theta: float, q: float) -> float:
    """Nearest multiple of the resolution ``q`` [rad]; ``q == 0`` means no quantization."""
    if q == 0.0:
        return theta
    return q * np.round(theta / q)


@dataclass(frozen=True)
class SensorConfig:
    """What the controller measures.

    Parameters
    ----------
    encoder_bits : int or None
        Encoder resolution in bits per revolution (both sides); None = ideal
        angles. The paper's bench has 20 bits (6.0e-6 rad per count).
    velocity : {'ideal', 'backward', 'pseudo'}
        How omega_M, omega_L are obtained: true values, backward difference of
        the (quantized) angles, or a pseudo-differential.
    velocity_cutoff_Hz : float
        Cutoff ``1 / (2 pi tau_p)`` of the pseudo-differential [Hz].
    """

    encoder_bits: int | None = None
    velocity: str = "ideal"
    velocity_cutoff_Hz: float = 500.0

    def __post_init__(self) -> None:
        b = self.encoder_bits
        if b is not None and (isinstance(b, bool) or not isinstance(b, int) or not 1 <= b <= 64):
            raise ParameterError(f"encoder_bits must be an integer in [1, 64] or None, got {b!r}")
        if self.velocity not in _VELOCITY_MODES:
            raise ParameterError(
                f"velocity must be one of {sorted(_VELOCITY_MODES)}, got {self.velocity!r}"
            )
        check_positive("velocity_cutoff_Hz", self.velocity_cutoff_Hz, "Hz")

    @property
    def resolution(self) -> float:
        """Angle per count [rad] (0 for ideal angles)."""
        return 0.0 if self.encoder_bits is None else 2.0 * math.pi / 2.0**self.encoder_bits

    @property
    def ideal(self) -> bool:
        """True when the controller sees the true state."""
        return self.encoder_bits is None and self.velocity == "ideal"

    def coefficients(self, dt: float) -> np.ndarray:
        """Coefficient array of the compiled `sense` kernel for period ``dt`` [s] (read-only)."""
        return _coefficients(self, float(dt))

    def _coefficients(self, dt: float) -> np.ndarray:
        pd = np.zeros(5)
        if self.velocity == "pseudo":
            if self.velocity_cutoff_Hz >= 0.5 / dt:
                raise ParameterError(
                    f"velocity_cutoff_Hz = {self.velocity_cutoff_Hz} Hz must be below the "
                    f"Nyquist frequency {0.5 / dt:g} Hz"
                )
            tau_p = 1.0 / (2.0 * math.pi * self.velocity_cutoff_Hz)
            pd = tustin([1.0, 0.0], [tau_p, 1.0], dt)
        coef = np.concatenate(([self.resolution, _VELOCITY_MODES[self.velocity], dt], pd))
        coef.flags.writeable = False
        return coef

    @staticmethod
    def initial_state() -> np.ndarray:
        """A fresh state for `sense` (initialised on the first sample)."""
        return np.zeros(_N_STATE)


@functools.lru_cache(maxsize=64)
def _coefficients(config: SensorConfig, dt: float) -> np.ndarray:
    return config._coefficients(dt)


@kernel_inline
def sense(coef: np.ndarray, state: np.ndarray, xs: np.ndarray, y: np.ndarray) -> None:
    """Measure the plant state ``xs`` into ``y = [theta_M, theta_L, omega_M, omega_L]``.

    On the first call the velocity estimators start at rest on the first
    angle sample (velocity 0 if estimated, true velocity if ideal).
    """
    q = coef[0]
    mode = int(coef[1])
    if mode == VEL_IDEAL and q == 0.0:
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
    if mode == VEL_IDEAL:
        y[2] = xs[2]
        y[3] = xs[3]
        return
    pd = coef[3:8]
    if state[0] == 0.0:
        state[0] = 1.0
        state[1] = th_M
        state[2] = th_L
        # Pseudo-differential at rest on a constant input: zero output.
        state[3] = (pd[1] + pd[2]) * th_M
        state[4] = pd[2] * th_M
        state[5] = (pd[1] + pd[2]) * th_L
        state[6] = pd[2] * th_L
    if mode == VEL_BACKWARD:
        dt = coef[2]
        y[2] = (th_M - state[1]) / dt
        y[3] = (th_L - state[2]) / dt
        state[1] = th_M
        state[2] = th_L
    else:
        y[2] = tf2_step(pd, state[3:5], th_M)
        y[3] = tf2_step(pd, state[5:7], th_L)
