"""The joint-torque controller of Fig. 7 (and its load-side torque mode).

One sample ``k`` of `controller_step` (inputs at ``t_k``; ``T_M_prev`` is the
motor torque applied over ``[t_{k-1}, t_k)``)::

    d_M_hat  = DOB (T_M_prev, omega_M)                 drive-side disturbance
    T_s_hat  = RFOB(T_M_prev, omega_M)                 joint torque (Q_RFOB, 50 Hz)
    d_L_hat  = LDOB(T_s_hat + T_Lm, omega_L)           load disturbance (T_Lm known)
    T_s_ref  = T_ref                 (joint-torque control, JTC)
             = T_ref + d_L_hat       (load-side torque control, LTC: T_ref is T_L*)
    dw_ff    = PD[ comp(T_s_ref / K_n) ]                FF: 1/K, inverse model, s/(tau_p s+1)
    dw_fb    = PI(T_s_ref - T_s_hat)                    FB: pole placement on K/s
    omega_M* = dw_ff + dw_fb + omega_L                  eq. (3)
    T_M      = sat( C_P (omega_M* - omega_M) + Q_FF (J_Mn s + D_Mn) omega_M* + d_M_hat )

The load-side torque is defined as ``T_L = T_s - d_L``: the torque that drives
the load apart from the (known) load-side servo command, so LTC makes
``T_s - d_L`` follow ``T_ref``. Anti-windup: when ``T_M`` saturates, the torque
PI stops integrating in that direction (``freeze``); the observers see the
torque actually applied, so they do not wind up.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from twoinertia._jit import kernel
from twoinertia.blocks import pi_step, tf2_step
from twoinertia.compensation import (
    PAPER_SIGMOID,
    compensate_scalar,
    compensation_code,
    tune_K_sig,
)
from twoinertia.discretize import tustin
from twoinertia.observers import TorqueObserver, observer_step
from twoinertia.params import ParameterError, PlantParams, check_positive

__all__ = [
    "ControllerDesign",
    "controller_step",
    "STATE_SIZE",
    "OUT",
]

# Coefficient layout.
C_KP = 0
C_QFF = 1  # 5: Q_FF (J_Mn s + D_Mn)
C_DOB = 6  # 10
C_RFOB = 16  # 10
C_LDOB = 26  # 10
C_PD = 36  # 5: pseudo-differential of the FF
C_PI = 41  # 4: torque PI
C_INV_K = 45
C_COMP = 46  # code, eps, K_sig, a
C_FF_ON = 50
C_FB_ON = 51
C_LTC = 52
C_TMAX = 53
N_COEF = 54

# State layout: dynamic part first (the linearisation probes it), then outputs.
S_QFF = 0
S_DOB = 2
S_RFOB = 6
S_LDOB = 10
S_PD = 14
S_PI = 16
S_TM_PREV = 18
N_DYN = 19
S_FREEZE = 19
S_T_S_HAT, S_D_L_HAT, S_D_M_HAT, S_W_REF, S_DW_FF, S_DW_FB, S_T_S_REF = range(20, 27)
OUT = {  # name -> state slot holding the latest value
    "T_s_hat": S_T_S_HAT,
    "d_L_hat": S_D_L_HAT,
    "d_M_hat": S_D_M_HAT,
    "omega_M_ref": S_W_REF,
    "dw_ff": S_DW_FF,
    "dw_fb": S_DW_FB,
    "T_s_ref": S_T_S_REF,
}
STATE_SIZE = 27


@kernel
def controller_step(coef, state, omega_M, omega_L, T_ref, T_Lm):
    """One sample of the Fig. 7 controller; returns the motor torque T_M [N m]."""
    T_prev = state[S_TM_PREV]
    d_M = observer_step(coef[C_DOB : C_DOB + 10], state[S_DOB : S_DOB + 4], T_prev, omega_M)
    T_s_hat = observer_step(coef[C_RFOB : C_RFOB + 10], state[S_RFOB : S_RFOB + 4], T_prev, omega_M)
    d_L = observer_step(
        coef[C_LDOB : C_LDOB + 10], state[S_LDOB : S_LDOB + 4], T_s_hat + T_Lm, omega_L
    )
    T_s_ref = T_ref + d_L if coef[C_LTC] != 0.0 else T_ref
    x = compensate_scalar(
        int(coef[C_COMP]),
        T_s_ref * coef[C_INV_K],
        coef[C_COMP + 1],
        coef[C_COMP + 2],
        coef[C_COMP + 3],
    )
    dw_ff = tf2_step(coef[C_PD : C_PD + 5], state[S_PD : S_PD + 2], x) * coef[C_FF_ON]
    dw_fb = 0.0
    if coef[C_FB_ON] != 0.0:
        dw_fb = pi_step(
            coef[C_PI : C_PI + 4],
            state[S_PI : S_PI + 2],
            T_s_ref - T_s_hat,
            int(state[S_FREEZE]),
        )
    w_ref = dw_ff + dw_fb + omega_L
    T_M = (
        coef[C_KP] * (w_ref - omega_M)
        + tf2_step(coef[C_QFF : C_QFF + 5], state[S_QFF : S_QFF + 2], w_ref)
        + d_M
    )
    T_max = coef[C_TMAX]
    freeze = 0.0
    if T_M > T_max:
        T_M = T_max
        freeze = 1.0
    elif T_M < -T_max:
        T_M = -T_max
        freeze = -1.0
    state[S_FREEZE] = freeze
    state[S_TM_PREV] = T_M
    state[S_T_S_HAT] = T_s_hat
    state[S_D_L_HAT] = d_L
    state[S_D_M_HAT] = d_M
    state[S_W_REF] = w_ref
    state[S_DW_FF] = dw_ff
    state[S_DW_FB] = dw_fb
    state[S_T_S_REF] = T_s_ref
    return T_M


_COMPENSATIONS = ("none", "inverse_dead_zone", "sigmoid")
_MODES = ("jtc", "ltc")


@dataclass(frozen=True)
class ControllerDesign:
    """Every gain and option of the Fig. 7 controller (immutable).

    Build it with `twoinertia.design.design_controller`, which picks the
    bandwidths; construct it directly to set everything by hand.

    Parameters
    ----------
    nominal : PlantParams
        Nominal model ``J_Mn, J_Ln, D_Mn, D_Ln, K_n`` (and the eps used by the
        inverse dead zone). Differs from the plant to model modelling error.
    dt : float
        Controller sampling period [s] (2 kHz in the paper).
    f_vel_Hz : float
        Drive-side velocity bandwidth: ``C_P = J_Mn 2 pi f_vel`` [N m s/rad].
    f_dob_Hz, f_rfob_Hz, f_ldob_Hz : float
        Cutoffs of Q (DOB), Q_RFOB (paper: 50 Hz) and Q of the LDOB [Hz].
    f_ff_Hz : float
        Cutoff of Q_FF, making the velocity FF ``J_Mn s + D_Mn`` proper [Hz].
    f_pd_Hz : float
        Cutoff ``1/(2 pi tau_p)`` of the FF pseudo-differential [Hz]
        (the paper lowers it to 10 Hz on the bench).
    f_torque_Hz : float
        Double closed-loop pole of the torque PI on ``K_n/s``:
        ``K_p = 2 w / K_n``, ``K_i = w^2 / K_n``, ``w = 2 pi f_torque``.
    compensation : {'none', 'inverse_dead_zone', 'sigmoid'}
        Backlash inverse model in the FF.
    K_sig, a : float
        Sigmoid model parameters (eq. 4-5), used when compensation='sigmoid'.
    feedforward, feedback : bool
        Switch the joint-torque FF and the PI FB.
    mode : {'jtc', 'ltc'}
        Joint-torque control, or load-side torque control (LDOB fed back).
    T_max : float
        Motor torque limit [N m] (inf = none).
    """

    nominal: PlantParams = field(default_factory=PlantParams)
    dt: float = 5e-4
    f_vel_Hz: float = 100.0
    f_dob_Hz: float = 200.0
    f_rfob_Hz: float = 50.0
    f_ldob_Hz: float = 50.0
    f_ff_Hz: float = 500.0
    f_pd_Hz: float = 100.0
    f_torque_Hz: float = 20.0
    compensation: str = "none"
    K_sig: float = PAPER_SIGMOID.K_sig
    a: float = PAPER_SIGMOID.a
    feedforward: bool = True
    feedback: bool = True
    mode: str = "jtc"
    T_max: float = math.inf
    coef: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.nominal, PlantParams):
            raise ParameterError("nominal must be a PlantParams")
        dt = check_positive("dt", self.dt, "s")
        nyq = 0.5 / dt
        for name in (
            "f_vel_Hz",
            "f_dob_Hz",
            "f_rfob_Hz",
            "f_ldob_Hz",
            "f_ff_Hz",
            "f_pd_Hz",
            "f_torque_Hz",
        ):
            f = check_positive(name, getattr(self, name), "Hz")
            if name != "f_vel_Hz" and f >= nyq:
                raise ParameterError(
                    f"{name} = {f} Hz must be below the Nyquist frequency {nyq:g} Hz"
                )
        if self.compensation not in _COMPENSATIONS:
            raise ParameterError(
                f"compensation must be one of {list(_COMPENSATIONS)}, got {self.compensation!r}"
            )
        if self.mode not in _MODES:
            raise ParameterError(f"mode must be 'jtc' or 'ltc', got {self.mode!r}")
        check_positive("K_sig", self.K_sig)
        check_positive("a", self.a, "1/rad")
        if self.compensation == "sigmoid" and self.K_sig * self.a <= 4.0:
            raise ParameterError(
                f"sigmoid: K_sig * a = {self.K_sig * self.a:g} must exceed 4 (the slope of "
                "zeta never reaches 1 otherwise); raise K_sig or a"
            )
        if not (isinstance(self.T_max, (int, float)) and self.T_max > 0):
            raise ParameterError(f"T_max must be > 0 N m (inf for no limit), got {self.T_max!r}")
        object.__setattr__(self, "coef", self._coefficients())

    # Derived gains -----------------------------------------------------------------
    @property
    def K_P(self) -> float:
        """Velocity P gain ``J_Mn 2 pi f_vel`` [N m s/rad]."""
        return self.nominal.J_M * 2.0 * math.pi * self.f_vel_Hz

    @property
    def torque_pi(self) -> dict[str, float]:
        """Torque PI ``K_p = 2 w/K_n`` [rad/(N m s)], ``K_i = w^2/K_n`` [rad/(N m s^2)]."""
        w = 2.0 * math.pi * self.f_torque_Hz
        return {
            "K_p": 2.0 * w / self.nominal.K,
            "K_i": w * w / self.nominal.K,
            "pole_Hz": self.f_torque_Hz,
        }

    @property
    def tau_p(self) -> float:
        """Pseudo-differential time constant [s]."""
        return 1.0 / (2.0 * math.pi * self.f_pd_Hz)

    def observers(self) -> dict[str, TorqueObserver]:
        """The DOB, RFOB and LDOB designs."""
        n = self.nominal
        return {
            "DOB": TorqueObserver(n.J_M, n.D_M, self.f_dob_Hz, self.dt, "DOB"),
            "RFOB": TorqueObserver(n.J_M, n.D_M, self.f_rfob_Hz, self.dt, "RFOB"),
            "LDOB": TorqueObserver(n.J_L, n.D_L, self.f_ldob_Hz, self.dt, "LDOB"),
        }

    def _coefficients(self) -> np.ndarray:
        n = self.nominal
        c = np.zeros(N_COEF)
        c[C_KP] = self.K_P
        tau_ff = 1.0 / (2.0 * math.pi * self.f_ff_Hz)
        c[C_QFF : C_QFF + 5] = tustin([n.J_M, n.D_M], [tau_ff, 1.0], self.dt)
        obs = self.observers()
        c[C_DOB : C_DOB + 10] = obs["DOB"].coef
        c[C_RFOB : C_RFOB + 10] = obs["RFOB"].coef
        c[C_LDOB : C_LDOB + 10] = obs["LDOB"].coef
        c[C_PD : C_PD + 5] = tustin([1.0, 0.0], [self.tau_p, 1.0], self.dt)
        pi = self.torque_pi
        c[C_PI : C_PI + 4] = [pi["K_p"], pi["K_i"] * self.dt / 2.0, -math.inf, math.inf]
        c[C_INV_K] = 1.0 / n.K
        c[C_COMP : C_COMP + 4] = [compensation_code(self.compensation), n.eps, self.K_sig, self.a]
        c[C_FF_ON] = 1.0 if self.feedforward else 0.0
        c[C_FB_ON] = 1.0 if self.feedback else 0.0
        c[C_LTC] = 1.0 if self.mode == "ltc" else 0.0
        c[C_TMAX] = self.T_max
        c.flags.writeable = False
        return c

    def replace(self, **changes: Any) -> ControllerDesign:
        """A copy with ``changes`` (validated)."""
        return replace(self, **changes)

    def with_tuned_sigmoid(self, a: float | None = None) -> ControllerDesign:
        """Sigmoid compensation with ``K_sig`` tuned to the nominal eps (Section VI rule)."""
        a = self.a if a is None else a
        return self.replace(compensation="sigmoid", a=a, K_sig=tune_K_sig(self.nominal.eps, a))

    def to_dict(self) -> dict[str, Any]:
        """All settings and derived gains, JSON-ready."""
        d = asdict(self)
        d.pop("coef", None)
        d["nominal"] = self.nominal.to_dict()
        d["K_P"] = self.K_P
        d["tau_p"] = self.tau_p
        d["torque_pi"] = self.torque_pi
        return d

    @staticmethod
    def initial_state() -> np.ndarray:
        """Controller at rest."""
        return np.zeros(STATE_SIZE)
