"""Disturbance observers of Fig. 7: DOB, RFOB (reaction force observer) and LDOB.

DOB and RFOB (`TorqueObserver`) estimate an unknown torque from a torque input
``u`` and a velocity ``omega`` through a nominal one-inertia model
``J_n s + D_n``, low-pass filtered by ``Q(s) = 1 / (s / w_c + 1)``::

    estimate = Q u - Q (J_n s + D_n) omega

- DOB (drive side): ``u = T_M``, ``omega = omega_M``, nominal ``J_Mn, D_Mn``;
  the estimate is the motor-side disturbance (mainly the reaction ``T_s``),
  added to the motor torque to decouple the velocity loop.
- RFOB: the same model with its own cutoff (paper: 50 Hz); its estimate is the
  joint torque ``T_s_hat`` used by the joint-torque feedback.

The LDOB (`LoadDisturbanceObserver`) uses the load side,
``J_L domega_L/dt = T_s + T_Lm - D_L omega_L - d_L``, so
``d_L = (T_s + T_Lm) - (J_L s + D_L) omega_L``, with the joint torque replaced
by the RFOB's ``T_s_hat`` and the *known* load-side servo command ``T_Lm``
(leaving ``T_Lm`` out would make the LDOB report the servo torque as
disturbance, and load-side torque control would fight the servo). ``T_s_hat``
has already passed the RFOB's ``Q_RFOB``; lag-matching passes the other two
terms through ``Q_RFOB`` too::

    d_L_hat = Q_L T_s_hat + Q_L Q_RFOB T_Lm - Q_L Q_RFOB (J_Ln s + D_Ln) omega_L

so that ``d_L_hat = Q_L Q_RFOB d_L`` exactly for the linear plant (without it
a ramp of ``T_s`` of slope ``a`` leaves a bias of ``tau_RFOB a``).

Discretization is by Tustin at ``dt``; the ``prewarp`` option prewarps each
low-pass corner and keeps the model's ``J_n s`` exact at low frequency
(`twoinertia.discretize.filtered_model`). In the controller the torque inputs
are the torques applied over the last period ``[t_{k-1}, t_k)``, which moved
``omega`` from ``t_{k-1}`` to ``t_k`` (no algebraic loop).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from twoinertia._jit import kernel
from twoinertia.blocks import LowPass1, LowPassedModel, _frozen, tf2_step
from twoinertia.discretize import N_COEF, series, to_control
from twoinertia.errors import ParameterError
from twoinertia.params import check_nonnegative, check_positive

if TYPE_CHECKING:  # pragma: no cover
    import control

__all__ = ["LoadDisturbanceObserver", "TorqueObserver", "ldob_step", "observer_step"]


@kernel
def observer_step(coef: np.ndarray, state: np.ndarray, u: float, omega: float) -> float:
    """One sample of ``Q u - Q (J_n s + D_n) omega`` [N m] (`TorqueObserver`).

    Parameters
    ----------
    coef : numpy.ndarray
        `TorqueObserver.coef`: ``[Q (5), Q (J_n s + D_n) (5)]``.
    state : numpy.ndarray
        Length 4, updated in place.
    u : float
        Torque input over the last period [N m].
    omega : float
        Velocity at ``t_k`` [rad/s].

    Returns
    -------
    float
        The estimate [N m].
    """
    return tf2_step(coef[0:5], state[0:2], u) - tf2_step(coef[5:10], state[2:4], omega)


@kernel
def ldob_step(
    coef: np.ndarray, state: np.ndarray, T_s_hat: float, T_Lm: float, omega_L: float
) -> float:
    """One sample of the lag-matched LDOB (module docstring) [N m].

    Parameters
    ----------
    coef : numpy.ndarray
        `LoadDisturbanceObserver.coef`: three sections of 5.
    state : numpy.ndarray
        Length 6, updated in place.
    T_s_hat : float
        The RFOB's joint-torque estimate at ``t_k`` [N m].
    T_Lm : float
        Load-side motor torque applied over the last period [N m].
    omega_L : float
        Load velocity at ``t_k`` [rad/s].

    Returns
    -------
    float
        ``d_L_hat`` [N m].
    """
    return (
        tf2_step(coef[0:5], state[0:2], T_s_hat)
        + tf2_step(coef[5:10], state[2:4], T_Lm)
        - tf2_step(coef[10:15], state[4:6], omega_L)
    )


def _check(name: str, J_n: float, D_n: float, cutoff_Hz: float, dt: float) -> float:
    check_positive(f"{name}.J_n", J_n, "kg m^2")
    check_nonnegative(f"{name}.D_n", D_n, "N m s/rad")
    check_positive(f"{name}.dt", dt, "s")
    f = check_positive(f"{name}.cutoff_Hz", cutoff_Hz, "Hz")
    if f >= 0.5 / dt:
        raise ParameterError(
            f"{name}.cutoff_Hz = {f} Hz must be below the Nyquist frequency {0.5 / dt:g} Hz; "
            "lower it"
        )
    return f


@dataclass(frozen=True)
class TorqueObserver:
    """A DOB or RFOB design (see the module docstring).

    The estimate ``Q u - Q (J_n s + D_n) omega`` is two Tustin filters, `LowPass1`
    on ``u`` and `LowPassedModel` on ``omega``, whose coefficients are
    concatenated into ``coef``; `step` runs one sample of the compiled
    `observer_step` on them and `to_control` returns the same filter pair.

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
        Label used in error messages ("DOB", "RFOB").
    prewarp : bool
        Prewarp Q's corner (the model keeps its exact low-frequency gain).
    """

    J_n: float
    D_n: float
    cutoff_Hz: float
    dt: float
    name: str = "observer"
    prewarp: bool = False
    coef: np.ndarray = field(init=False, repr=False, compare=False)
    N_COEF: ClassVar[int] = 2 * N_COEF  # [Q on u, Q (J_n s + D_n) on omega]
    N_STATE: ClassVar[int] = 4

    def __post_init__(self) -> None:
        f = _check(self.name, self.J_n, self.D_n, self.cutoff_Hz, self.dt)
        q = LowPass1(f, self.dt, self.prewarp)
        q_model = LowPassedModel(self.J_n, self.D_n, f, self.dt, self.prewarp)
        object.__setattr__(self, "coef", _frozen(np.concatenate((q.coef, q_model.coef))))

    def initial_state(self) -> np.ndarray:
        """Zero state: observer at rest."""
        return np.zeros(self.N_STATE)

    def step(self, state: np.ndarray, u: float, omega: float) -> float:
        """One sample of the estimate (the compiled kernel `observer_step`).

        Parameters
        ----------
        state : numpy.ndarray
            From `initial_state`, updated in place.
        u : float
            Torque input [N m].
        omega : float
            Velocity [rad/s].

        Returns
        -------
        float
            The estimate [N m].
        """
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


@dataclass(frozen=True)
class LoadDisturbanceObserver:
    """The LDOB of Fig. 7, lag-matched to the RFOB (module docstring).

    Parameters
    ----------
    J_n : float
        Nominal load inertia ``J_Ln`` [kg m^2], > 0.
    D_n : float
        Nominal load viscosity ``D_Ln`` [N m s/rad], >= 0.
    cutoff_Hz : float
        Cutoff of the LDOB's low-pass ``Q_L`` [Hz].
    dt : float
        Sampling period [s].
    match_Hz : float or None
        Cutoff of the RFOB's ``Q_RFOB`` that ``T_s_hat`` has passed [Hz]; the
        ``T_Lm`` and ``omega_L`` paths are filtered by it too. None: no lag
        matching (``Q_L (T_s_hat + T_Lm) - Q_L (J s + D) omega_L``).
    prewarp : bool
        Prewarp the corners (as the RFOB does when ``prewarp_match``).
    prewarp_match : bool
        Whether the RFOB's ``Q_RFOB`` is prewarped (the copy here must be the same filter).
    name : str
        Label in error messages.
    """

    J_n: float
    D_n: float
    cutoff_Hz: float
    dt: float
    match_Hz: float | None = None
    prewarp: bool = False
    prewarp_match: bool = False
    name: str = "LDOB"
    coef: np.ndarray = field(init=False, repr=False, compare=False)
    N_COEF: ClassVar[int] = 3 * N_COEF  # [Q_L on T_s_hat, Q_L Q_R on T_Lm, ... on omega_L]
    N_STATE: ClassVar[int] = 6

    def __post_init__(self) -> None:
        f = _check(self.name, self.J_n, self.D_n, self.cutoff_Hz, self.dt)
        q = LowPass1(f, self.dt, self.prewarp).coef
        q_model = LowPassedModel(self.J_n, self.D_n, f, self.dt, self.prewarp).coef
        if self.match_Hz is None:
            c_lm, c_w = q, q_model
        else:
            q_r = LowPass1(
                _check(f"{self.name}.match", self.J_n, self.D_n, self.match_Hz, self.dt),
                self.dt,
                self.prewarp_match,
            ).coef
            c_lm, c_w = series(q, q_r), series(q_model, q_r)
        object.__setattr__(self, "coef", _frozen(np.concatenate((q, c_lm, c_w))))

    def initial_state(self) -> np.ndarray:
        """Zero state: observer at rest."""
        return np.zeros(self.N_STATE)

    def step(self, state: np.ndarray, T_s_hat: float, T_Lm: float, omega_L: float) -> float:
        """One sample of ``d_L_hat`` (the compiled kernel `ldob_step`).

        Parameters
        ----------
        state : numpy.ndarray
            From `initial_state`, updated in place.
        T_s_hat : float
            Joint-torque estimate [N m].
        T_Lm : float
            Load-side motor torque over the last period [N m].
        omega_L : float
            Load velocity [rad/s].

        Returns
        -------
        float
            ``d_L_hat`` [N m].
        """
        return ldob_step(self.coef, state, float(T_s_hat), float(T_Lm), float(omega_L))

    def to_control(self) -> control.TransferFunction:
        """Discrete MIMO transfer function ``[T_s_hat, T_Lm, omega_L] -> d_L_hat``."""
        import control

        parts = [to_control(self.coef[i : i + 5], self.dt) for i in (0, 5, 10)]
        parts[2] = -parts[2]
        return control.tf(
            [[h.num[0][0] for h in parts]],
            [[h.den[0][0] for h in parts]],
            self.dt,
            inputs=["T_s_hat", "T_Lm", "omega_L"],
            outputs=["d_L_hat"],
            name=self.name,
        )
