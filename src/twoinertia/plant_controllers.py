"""Compiled built-in controllers for `twoinertia.simulate_plant`.

A built-in controller is an immutable object with a ``run_compiled`` method
that runs the whole loop in one compiled function, calling the same
`twoinertia.simulate.log_and_advance` kernel as the Python-callable path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from twoinertia._jit import kernel
from twoinertia.params import check_finite
from twoinertia.sensors import sense
from twoinertia.simulate import input_array, log_and_advance

__all__ = ["VelocityPI", "TorqueInput"]


@kernel
def _run_velocity_pi(tab, xs, sc, ss, y, K_p, K_i, dt, w_ref, T_Lm, d_L, log):
    integ = 0.0
    events = 0
    for k in range(log.shape[1]):
        sense(sc, ss, xs, y)
        e = w_ref[k] - y[2]
        T_M = K_p * e + K_i * integ
        integ += dt * e
        r = log_and_advance(tab, xs, log, k, T_M, T_Lm[k], d_L[k])
        if r < 0:
            return -r, k, events
        events += r
    return 0, log.shape[1], events


@kernel
def _run_torque_input(tab, xs, T_M, T_Lm, d_L, log):
    events = 0
    for k in range(log.shape[1]):
        r = log_and_advance(tab, xs, log, k, T_M[k], T_Lm[k], d_L[k])
        if r < 0:
            return -r, k, events
        events += r
    return 0, log.shape[1], events


@dataclass(frozen=True)
class VelocityPI:
    """Drive-side velocity PI with a forward-rectangular integral (BENCH-A).

    ``e_k = omega_ref(t_k) - omega_M,k``, ``T_M,k = K_p e_k + K_i I_k``,
    ``I_{k+1} = I_k + dt e_k``, i.e. ``C(z) = K_p + K_i dt / (z - 1)``.

    Parameters
    ----------
    K_p : float
        Proportional gain [N m s/rad].
    K_i : float
        Integral gain [N m/rad].
    omega_ref : float, array or callable ``f(t)``
        Velocity reference [rad/s] sampled at ``t_k``.
    """

    K_p: float
    K_i: float
    omega_ref: Any = 0.0

    def __post_init__(self) -> None:
        check_finite("K_p", self.K_p)
        check_finite("K_i", self.K_i)

    def run_compiled(self, tab, xs, sc, ss, T_Lm, d_L, log, dt):
        w = input_array("omega_ref", self.omega_ref, log.shape[1], dt)
        return _run_velocity_pi(
            tab, xs, sc, ss, np.empty(4), float(self.K_p), float(self.K_i), dt, w, T_Lm, d_L, log
        )


@dataclass(frozen=True)
class TorqueInput:
    """Open loop: the motor torque [N m] given as a number, an array or ``f(t)``."""

    T_M: Any

    def run_compiled(self, tab, xs, sc, ss, T_Lm, d_L, log, dt):
        u = input_array("T_M", self.T_M, log.shape[1], dt)
        return _run_torque_input(tab, xs, u, T_Lm, d_L, log)
