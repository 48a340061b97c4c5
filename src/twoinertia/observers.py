"""Disturbance observers of Fig. 7: DOB, RFOB (reaction force observer) and LDOB.

All three estimate an unknown torque from a torque input ``u`` and a velocity
``omega`` through a nominal one-inertia model ``J_n s + D_n``, low-pass
filtered by ``Q(s) = 1 / (s / w_c + 1)``::

    estimate = Q u - Q (J_n s + D_n) omega

- DOB (drive side): ``u = T_M``, ``omega = omega_M``, nominal ``J_Mn, D_Mn``;
  the estimate is the motor-side disturbance (mainly the reaction ``T_s``),
  added to the motor torque to decouple the velocity loop.
- RFOB: the same model with its own cutoff (paper: 50 Hz); its estimate is the
  joint torque ``T_s_hat`` used by the joint-torque feedback.
- LDOB (load side): ``J_L domega_L/dt = T_s + T_Lm - D_L omega_L - d_L`` gives
  ``d_L = (T_s + T_Lm) - (J_L s + D_L) omega_L``; so ``u = T_s_hat + T_Lm``
  (the joint-torque estimate plus the *known* load-side servo command) and the
  estimate is the external load disturbance ``d_L_hat`` only. Leaving ``T_Lm``
  out would make the LDOB report the servo torque as disturbance and the
  load-side torque loop would fight the servo.

Both filters are discretised by Tustin at ``dt``. In the controller the torque
input is the motor torque applied over the last period ``[t_{k-1}, t_k)``,
which is what moved ``omega`` from ``t_{k-1}`` to ``t_k`` (no algebraic loop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from twoinertia._jit import kernel
from twoinertia.blocks import DiscreteTF, LowPass1, tf2_step
from twoinertia.discretize import to_control
from twoinertia.errors import ParameterError
from twoinertia.params import check_nonnegative, check_positive

if TYPE_CHECKING:  # pragma: no cover
    import control

__all__ = ["TorqueObserver", "observer_step"]


@kernel
def observer_step(coef: np.ndarray, state: np.ndarray, u: float, omega: float) -> float:
    """One sample of ``Q u - Q (J_n s + D_n) omega`` [N m]; ``state`` updated in place."""
    return tf2_step(coef[0:5], state[0:2], u) - tf2_step(coef[5:10], state[2:4], omega)


@dataclass(frozen=True)
class TorqueObserver:
    """A DOB / RFOB / LDOB design (see the module docstring).

    Parameters
    ----------
    J_n : float
        Nominal inertia [kg m^2], > 0.
    D_n : float
        Nominal viscous friction [N m s/rad], >= 0.
    cutoff_Hz : float
        Cutoff of the low-pass ``Q`` [Hz], below the Nyquist frequency.
    dt : float
        Sampling period [s].
    name : str
        Label used in error messages ("DOB", "RFOB", "LDOB").
    """

    J_n: float
    D_n: float
    cutoff_Hz: float
    dt: float
    name: str = "observer"
    coef: np.ndarray = field(init=False, repr=False, compare=False)
    N_COEF: ClassVar[int] = 2 * LowPass1.N_COEF  # [Q on u, Q (J_n s + D_n) on omega]
    N_STATE: ClassVar[int] = 2 * LowPass1.N_STATE

    def __post_init__(self) -> None:
        check_positive(f"{self.name}.J_n", self.J_n, "kg m^2")
        check_nonnegative(f"{self.name}.D_n", self.D_n, "N m s/rad")
        check_positive(f"{self.name}.dt", self.dt, "s")
        f = check_positive(f"{self.name}.cutoff_Hz", self.cutoff_Hz, "Hz")
        if f >= 0.5 / self.dt:
            raise ParameterError(
                f"{self.name}.cutoff_Hz = {f} Hz must be below the Nyquist frequency "
                f"{0.5 / self.dt:g} Hz; lower it"
            )
        q = LowPass1(f, self.dt)
        tau = 1.0 / (2.0 * math.pi * f)
        q_model = DiscreteTF((self.J_n, self.D_n), (tau, 1.0), self.dt)
        c = np.concatenate((q.coef, q_model.coef))
        c.flags.writeable = False
        object.__setattr__(self, "coef", c)

    def initial_state(self) -> np.ndarray:
        """Zero state: observer at rest."""
        return np.zeros(self.N_STATE)

    def step(self, state: np.ndarray, u: float, omega: float) -> float:
        """One sample of the estimate [N m] (the compiled kernel)."""
        return observer_step(self.coef, state, float(u), float(omega))

    def to_control(self) -> control.TransferFunction:
        """Discrete MIMO transfer function ``[u, omega] -> estimate`` with named signals."""
        import control

        q_u = to_control(self.coef[0:5], self.dt)
        q_w = to_control(self.coef[5:10], self.dt)
        return control.tf(
            [[q_u.num[0][0], (-q_w).num[0][0]]],
            [[q_u.den[0][0], q_w.den[0][0]]],
            self.dt,
            inputs=["u", "omega"],
            outputs=[f"{self.name}_estimate"],
            name=self.name,
        )
