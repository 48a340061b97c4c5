"""The joint-torque controller of Fig. 7 (and its load-side torque mode), composed of its blocks.

One sample ``k`` of `controller_step` (inputs at ``t_k``; ``T_M_last`` and
``T_Lm_last`` are the motor and load-side torques applied over
``[t_{k-1}, t_k)``, which moved the velocities to their values at ``t_k``)::

    d_M_hat  = DOB (T_M_last, omega_M)                 drive-side disturbance
    T_s_hat  = RFOB(T_M_last, omega_M)                 joint torque (Q_RFOB, 50 Hz)
    d_L_hat  = LDOB(T_s_hat, T_Lm_last, omega_L)       load disturbance (T_Lm known)
    T_s_ref  = T_ref                 (joint-torque control, JTC)
             = T_ref + d_L_hat       (load-side torque control, LTC: T_ref is T_L*)
    dw_ff    = PD[ comp(inv_K T_s_ref) ]                FF: 1/K, inverse model, s/(tau_p s+1)
    dw_fb    = PI(T_s_ref - T_s_hat)                    FB: pole placement on K/s
    omega_M* = dw_ff + dw_fb + omega_L                  eq. (3)
    T_M      = sat( C_P (omega_M* - omega_M) + Q_FF (J_Mn s + D_Mn) omega_M* + d_M_hat )

The load-side torque is defined as ``T_L = T_s - d_L``: the torque that drives
the load apart from the (known) load-side servo command, so LTC makes
``T_s - d_L`` follow ``T_ref``.

Timing. Without a computation delay the command ``T_M,k`` is applied over
``[t_k, t_{k+1})``, so ``T_M_last = T_M,k-1``. With the one-sample delay of
the bench (``ControllerDesign.delay``) it is applied one period later, so the
torque that acted over ``[t_{k-1}, t_k)`` is ``T_M,k-2``: the controller keeps
both registers and feeds DOB and RFOB the one actually applied. ``T_Lm`` is
applied without delay (the load-side servo), ``T_Lm_last = T_Lm,k-1``.
Anti-windup: when the torque applied over the last period was saturated, the
torque PI stops integrating in that direction (``freeze``); the observers see
the torque actually applied, so they do not wind up.

Composition
-----------
`ControllerDesign` holds the block objects of Fig. 7 (`ControllerDesign.blocks`):

===========  ==========================================  ================================
name         block                                       in Fig. 7
===========  ==========================================  ================================
``C_P``      `PGain` ``J_Mn 2 pi f_vel``                 drive-side velocity P
``Q_FF``     `DiscreteTF` ``(J_Mn s + D_Mn)/(s/w_ff+1)`` velocity feed-forward
``DOB``      `TorqueObserver` (J_Mn, D_Mn, f_dob)        disturbance observer
``RFOB``     `TorqueObserver` (J_Mn, D_Mn, f_rfob)       reaction force observer
``LDOB``     `TorqueObserver` (J_Ln, D_Ln, f_ldob)       load-side disturbance observer
``PD``       `PseudoDifferential` (f_pd)                 ``s/(tau_p s + 1)`` of the FF
``PI``       `PI` (pole placement on ``K_n/s``)          joint-torque feedback
``inv_K``    `PGain` ``1/K_n``                           torque -> torsion angle
``comp``     `BacklashCompensation`                      inverse backlash model
``velocity`` `VelocityEstimator`                         omega from the encoder angles
===========  ==========================================  ================================

The coefficient vector `ControllerDesign.coef` that the compiled step reads is
the concatenation of the blocks' own coefficient arrays in the order of
`COEF`, followed by the switches ``options = [ff_on, fb_on, ltc, T_max,
delay]`` and the supervisor's coefficients; the state vector follows
`STATE`. Both layouts are computed once from the blocks' sizes
(`twoinertia.blocks.Layout`). The velocity estimator is not part
of `controller_step` (which takes velocities); the real-time API and the bench
run it before the step.

Supervision. `supervised_step` is what runs in the deployed controller
(`twoinertia.realtime`) and in the simulator (`twoinertia.engine`): the
`twoinertia.supervisor` checks the sample's angles, velocities and references,
runs `controller_step` if they pass and otherwise latches a fault and holds,
then ramps the command to zero. Its coefficients and state are the parts
``supervisor`` of `COEF` and `STATE` (settings `ControllerDesign.supervisor`).
Without a fault it returns `controller_step`'s command unchanged, bit for bit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any, NamedTuple

import numpy as np

from twoinertia._docs import fill_doc
from twoinertia._jit import kernel, kernel_inline
from twoinertia.blocks import (
    PI,
    DiscreteTF,
    Layout,
    LowPassedModel,
    PGain,
    PseudoDifferential,
    pi_step,
    tf2_step,
)
from twoinertia.compensation import (
    PAPER_SIGMOID,
    BacklashCompensation,
    compensate_scalar,
    tune_K_sig,
)
from twoinertia.errors import ParameterError
from twoinertia.observers import (
    LoadDisturbanceObserver,
    TorqueObserver,
    ldob_step,
    observer_step,
)
from twoinertia.params import PAPER_DT, PlantParams, check_positive
from twoinertia.sensors import SensorConfig, VelocityEstimator
from twoinertia.supervisor import (
    COMMAND_NONFINITE,
    S_CODE,
    S_LATCHED,
    Supervisor,
    check_inputs,
    latch,
    safe_output,
    supervising,
)

__all__ = [
    "BLOCK_SIGNALS",
    "COEF",
    "FAULT_CODE",
    "FAULT_LATCHED",
    "OUT",
    "SETTINGS",
    "STATE",
    "Setting",
    "ControllerDesign",
    "controller_step",
    "supervised_step",
]


class Setting(NamedTuple):
    """How a numeric setting of `ControllerDesign` is shown."""

    unit: str
    """SI unit ("" dimensionless)."""
    text: str
    """What it sets, in a few words."""


SETTINGS: dict[str, Setting] = {
    "dt": Setting("s", "sampling period"),
    "f_vel_Hz": Setting("Hz", "drive-side velocity bandwidth"),
    "f_dob_Hz": Setting("Hz", "DOB cutoff"),
    "f_rfob_Hz": Setting("Hz", "RFOB cutoff"),
    "f_ldob_Hz": Setting("Hz", "LDOB cutoff"),
    "f_ff_Hz": Setting("Hz", "velocity feed-forward Q_FF cutoff"),
    "f_pd_Hz": Setting("Hz", "FF pseudo-differential cutoff"),
    "f_torque_Hz": Setting("Hz", "torque PI closed-loop poles"),
    "torque_zeta": Setting("", "torque PI damping ratio"),
    "K_sig": Setting("rad", "sigmoid gain (eq. 4)"),
    "a": Setting("1/rad", "sigmoid steepness (eq. 4)"),
    "T_max": Setting("N m", "motor torque limit"),
    "prewarp_above_Hz": Setting("Hz", "Tustin maps of low-pass corners above it prewarped"),
}
"""The numeric settings of `ControllerDesign`, for the files and FMUs that show them
(`twoinertia.export`)."""

_DOCS = {
    "coef_state": """
        coef : numpy.ndarray
            `ControllerDesign.coef` (layout `COEF`).
        state : numpy.ndarray
            Length `STATE_SIZE` (layout `STATE`), updated in place.
        """,
}
"""Docstring fragments shared by this module (`twoinertia._docs.fill_doc`)."""

_N_OPTIONS = 5  # [ff_on, fb_on, ltc, T_max, delay]

_BLOCK_TYPES: tuple[tuple[str, Any], ...] = (
    ("C_P", PGain),
    ("Q_FF", DiscreteTF),
    ("DOB", TorqueObserver),
    ("RFOB", TorqueObserver),
    ("LDOB", LoadDisturbanceObserver),
    ("PD", PseudoDifferential),
    ("PI", PI),
    ("inv_K", PGain),
    ("comp", BacklashCompensation),
)
"""The blocks of `controller_step` and their types, in storage order (`COEF`, `STATE`)."""

COEF = Layout(
    [
        *((name, cls.N_COEF) for name, cls in _BLOCK_TYPES),
        ("options", _N_OPTIONS),
        ("supervisor", Supervisor.N_COEF),
    ]
)
"""Coefficient layout of `controller_step`: the blocks' arrays, concatenated."""

# The registers after the blocks' states: the first three belong to the linear
# dynamics (the analysis probes everything before "sat_prev"), the rest are the
# saturation flags and the latest outputs.
_OUTPUTS = ("T_s_hat", "d_L_hat", "d_M_hat", "omega_M_ref", "dw_ff", "dw_fb", "T_s_ref")
STATE = Layout(
    [
        *((name, cls.N_STATE) for name, cls in _BLOCK_TYPES if cls.N_STATE),
        ("T_M_prev", 1),
        ("T_M_prev2", 1),
        ("T_Lm_prev", 1),
        ("sat_prev", 1),
        ("sat_prev2", 1),
        *((name, 1) for name in _OUTPUTS),
        ("supervisor", Supervisor.N_STATE),
    ]
)
"""State layout of `controller_step`: the blocks' states, then the registers."""

N_DYN = STATE.offset("sat_prev")
"""Length of the linear dynamic part of the state (what `twoinertia.analysis` probes)."""
STATE_SIZE = STATE.size
OUT = {name: STATE.offset(name) for name in _OUTPUTS}
"""Signal name -> state slot holding its latest value."""
FAULT_CODE = STATE.offset("supervisor") + S_CODE
"""State slot of the latched fault code (`twoinertia.supervisor.FaultCode`; 0 = no fault)."""
FAULT_LATCHED = STATE.offset("supervisor") + S_LATCHED
"""State slot of the latch flag (1.0 while a fault is latched)."""

# Offsets as module constants: numba compiles the global tuples' ints as constants.
_C = COEF.offsets()
_S = STATE.offsets()
_N_TF2, _NS_TF2 = DiscreteTF.N_COEF, DiscreteTF.N_STATE
_N_OBS, _NS_OBS = TorqueObserver.N_COEF, TorqueObserver.N_STATE
_N_LDOB, _NS_LDOB = LoadDisturbanceObserver.N_COEF, LoadDisturbanceObserver.N_STATE
_N_PI, _NS_PI = PI.N_COEF, PI.N_STATE
_N_SUP, _NS_SUP = Supervisor.N_COEF, Supervisor.N_STATE


@kernel
@fill_doc(_DOCS)
def controller_step(coef, state, omega_M, omega_L, T_ref, T_Lm):
    """One sample of the Fig. 7 controller; returns the motor torque command T_M [N m].

    Parameters
    ----------
    {{coef_state}}
    omega_M, omega_L : float
        Measured (or estimated) velocities at ``t_k`` [rad/s].
    T_ref : float
        Joint-torque reference T_s* (JTC) or load-side torque reference T_L* (LTC) [N m].
    T_Lm : float
        Load-side motor torque applied from ``t_k`` on [N m] (0 without a servo).

    Returns
    -------
    float
        The saturated motor-torque command [N m] (module docstring for its timing).
    """
    ff_on = coef[_C.options]
    fb_on = coef[_C.options + 1]
    ltc = coef[_C.options + 2]
    T_max = coef[_C.options + 3]
    if coef[_C.options + 4] != 0.0:  # computation delay: T_M,k-2 acted over [t_{k-1}, t_k)
        T_last = state[_S.T_M_prev2]
        freeze = int(state[_S.sat_prev2])
    else:
        T_last = state[_S.T_M_prev]
        freeze = int(state[_S.sat_prev])
    d_M = observer_step(
        coef[_C.DOB : _C.DOB + _N_OBS], state[_S.DOB : _S.DOB + _NS_OBS], T_last, omega_M
    )
    T_s_hat = observer_step(
        coef[_C.RFOB : _C.RFOB + _N_OBS], state[_S.RFOB : _S.RFOB + _NS_OBS], T_last, omega_M
    )
    d_L = ldob_step(
        coef[_C.LDOB : _C.LDOB + _N_LDOB],
        state[_S.LDOB : _S.LDOB + _NS_LDOB],
        T_s_hat,
        state[_S.T_Lm_prev],
        omega_L,
    )
    T_s_ref = T_ref + d_L if ltc != 0.0 else T_ref
    x = compensate_scalar(
        int(coef[_C.comp]),
        T_s_ref * coef[_C.inv_K],
        coef[_C.comp + 1],
        coef[_C.comp + 2],
        coef[_C.comp + 3],
    )
    dw_ff = tf2_step(coef[_C.PD : _C.PD + _N_TF2], state[_S.PD : _S.PD + _NS_TF2], x) * ff_on
    dw_fb = 0.0
    if fb_on != 0.0:
        dw_fb = pi_step(
            coef[_C.PI : _C.PI + _N_PI],
            state[_S.PI : _S.PI + _NS_PI],
            T_s_ref - T_s_hat,
            freeze,
        )
    w_ref = dw_ff + dw_fb + omega_L
    T_M = (
        coef[_C.C_P] * (w_ref - omega_M)
        + tf2_step(coef[_C.Q_FF : _C.Q_FF + _N_TF2], state[_S.Q_FF : _S.Q_FF + _NS_TF2], w_ref)
        + d_M
    )
    sat = 0.0
    if T_M > T_max:
        T_M = T_max
        sat = 1.0
    elif T_M < -T_max:
        T_M = -T_max
        sat = -1.0
    state[_S.T_M_prev2] = state[_S.T_M_prev]
    state[_S.T_M_prev] = T_M
    state[_S.sat_prev2] = state[_S.sat_prev]
    state[_S.sat_prev] = sat
    state[_S.T_Lm_prev] = T_Lm
    state[_S.T_s_hat] = T_s_hat
    state[_S.d_L_hat] = d_L
    state[_S.d_M_hat] = d_M
    state[_S.omega_M_ref] = w_ref
    state[_S.dw_ff] = dw_ff
    state[_S.dw_fb] = dw_fb
    state[_S.T_s_ref] = T_s_ref
    return T_M


@kernel_inline
@fill_doc(_DOCS)
def supervised_step(coef, state, y, T_ref, T_Lm, valid):
    """One sample of the supervised controller; returns the motor torque command [N m].

    `controller_step` behind the checks of `twoinertia.supervisor`: on a
    failed check the fault latches (`FAULT_CODE`) and the command holds the
    last good one, then ramps to zero; the controller's state is left as it
    was before the faulty sample.

    Parameters
    ----------
    {{coef_state}}
    y : numpy.ndarray
        ``[theta_M, theta_L, omega_M, omega_L]`` received at ``t_k`` [rad, rad/s].
    T_ref, T_Lm : float
        As `controller_step` [N m].
    valid : float
        1.0 for a received sample, 0.0 for a dropped one (its ``y`` is ignored).

    Returns
    -------
    float
        The motor-torque command [N m]: finite and within ``T_max`` whatever the inputs.
    """
    sc = coef[_C.supervisor : _C.supervisor + _N_SUP]
    ss = state[_S.supervisor : _S.supervisor + _NS_SUP]
    if not supervising(sc):
        return controller_step(coef, state, y[2], y[3], T_ref, T_Lm)
    if ss[S_LATCHED] == 0.0:
        T_prev = state[_S.T_M_prev]
        T_last = state[_S.T_M_prev2] if coef[_C.options + 4] != 0.0 else T_prev
        code = check_inputs(sc, ss, y, T_ref, T_Lm, valid, T_last)
        if code == 0:
            T_M = controller_step(coef, state, y[2], y[3], T_ref, T_Lm)
            if math.isfinite(T_M):
                return T_M
            code = COMMAND_NONFINITE
        latch(ss, code, T_prev)
    return safe_output(sc, ss)


BLOCK_SIGNALS: dict[str, tuple[list[str], list[str]]] = {
    "C_P": (["omega_M_err"], ["T_P"]),
    "Q_FF": (["omega_M_ref"], ["T_ff"]),
    "DOB": (["T_M", "omega_M"], ["d_M_hat"]),
    "RFOB": (["T_M", "omega_M"], ["T_s_hat"]),
    "LDOB": (["T_s_hat", "T_Lm", "omega_L"], ["d_L_hat"]),
    "PD": (["theta_ff"], ["dw_ff"]),
    "PI": (["T_s_err"], ["dw_fb"]),
    "inv_K": (["T_s_ref"], ["dtheta_ref"]),
    "velocity": (["theta"], ["omega_hat"]),
}
"""Input and output names of each linear block (Fig. 7) in `ControllerDesign.to_control`."""
_NEEDS_DT = ("C_P", "inv_K", "velocity")  # blocks that do not know dt themselves

_MODES = ("jtc", "ltc")


@functools.lru_cache(maxsize=2048)
def _block(cls: Any, *args: Any, **kwargs: Any) -> Any:
    """A block built once per set of arguments (blocks are immutable; designs share them)."""
    return cls(*args, **kwargs)


_CUTOFFS = ("f_dob_Hz", "f_rfob_Hz", "f_ldob_Hz", "f_ff_Hz", "f_pd_Hz", "f_torque_Hz")


@dataclass(frozen=True)
class ControllerDesign:
    """Every gain and option of the Fig. 7 controller (immutable), and its blocks.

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
    f_torque_Hz, torque_zeta : float
        Closed-loop poles ``s^2 + 2 zeta w s + w^2`` of the torque PI on ``K_n/s``:
        ``K_p = 2 zeta w / K_n``, ``K_i = w^2 / K_n``, ``w = 2 pi f_torque``
        (the paper's pole placement with a double pole is ``zeta = 1``).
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
    delay : bool
        The controller runs with a one-sample computation delay (its command
        is applied one period after the sample it was computed from); DOB,
        RFOB and the anti-windup then use the command two samples back (the
        torque actually applied over the last period).
    ldob_match : bool
        Lag-match the LDOB to the RFOB (`twoinertia.observers`).
    prewarp_above_Hz : float or None
        Prewarp the Tustin map of every low-pass corner above this frequency
        [Hz] (DOB, Q_FF, and any other cutoff above it); None: never.
    velocity : VelocityEstimator
        How the deployed controller (`twoinertia.realtime`, the simulated
        bench) gets omega_M, omega_L from the encoder angles; default the
        pseudo-differential at `twoinertia.sensors.DEFAULT_VELOCITY_CUTOFF_HZ`.
    supervisor : Supervisor
        Fault detection and safe stop of `supervised_step`
        (`twoinertia.supervisor`; its thresholds use ``nominal`` and ``dt``).

    Attributes
    ----------
    blocks : dict of str to block
        The blocks of Fig. 7 (module docstring), built from the settings.
    coef : ndarray
        The coefficient vector of `controller_step` (layout `COEF`), read-only.
    """

    nominal: PlantParams = field(default_factory=PlantParams)
    dt: float = PAPER_DT
    f_vel_Hz: float = 100.0
    f_dob_Hz: float = 200.0
    f_rfob_Hz: float = 50.0
    f_ldob_Hz: float = 50.0
    f_ff_Hz: float = 500.0
    f_pd_Hz: float = 100.0
    f_torque_Hz: float = 20.0
    torque_zeta: float = 1.0
    compensation: str = "none"
    K_sig: float = PAPER_SIGMOID.K_sig
    a: float = PAPER_SIGMOID.a
    feedforward: bool = True
    feedback: bool = True
    mode: str = "jtc"
    T_max: float = math.inf
    delay: bool = False
    ldob_match: bool = True
    prewarp_above_Hz: float | None = 100.0
    velocity: VelocityEstimator = field(default_factory=VelocityEstimator)
    supervisor: Supervisor = field(default_factory=Supervisor)
    blocks: dict[str, Any] = field(init=False, repr=False, compare=False)
    coef: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.nominal, PlantParams):
            raise ParameterError(
                f"nominal must be a PlantParams, got {type(self.nominal).__name__}"
            )
        if not isinstance(self.velocity, VelocityEstimator):
            raise ParameterError(
                "velocity must be a twoinertia.sensors.VelocityEstimator, got "
                f"{type(self.velocity).__name__} {self.velocity!r}"
            )
        if not isinstance(self.supervisor, Supervisor):
            raise ParameterError(
                "supervisor must be a twoinertia.supervisor.Supervisor, got "
                f"{type(self.supervisor).__name__} {self.supervisor!r}"
            )
        dt = check_positive("dt", self.dt, "s")
        check_positive("f_vel_Hz", self.f_vel_Hz, "Hz")
        nyq = 0.5 / dt
        for name in _CUTOFFS:
            f = check_positive(name, getattr(self, name), "Hz")
            if f >= nyq:
                raise ParameterError(
                    f"{name} = {f} Hz must be below the Nyquist frequency {nyq:g} Hz; lower it"
                )
        if self.mode not in _MODES:
            raise ParameterError(f"mode must be 'jtc' or 'ltc', got {self.mode!r}")
        if not (isinstance(self.T_max, (int, float)) and self.T_max > 0):
            raise ParameterError(f"T_max must be > 0 N m (inf for no limit), got {self.T_max!r}")
        check_positive("torque_zeta", self.torque_zeta)
        if self.prewarp_above_Hz is not None:
            check_positive("prewarp_above_Hz", self.prewarp_above_Hz, "Hz")
        blocks = self._blocks()
        parts = {name: blocks[name].coef for name in COEF.names if name in blocks}
        parts["options"] = np.array(
            [
                1.0 if self.feedforward else 0.0,
                1.0 if self.feedback else 0.0,
                1.0 if self.mode == "ltc" else 0.0,
                self.T_max,
                1.0 if self.delay else 0.0,
            ]
        )
        parts["supervisor"] = self.supervisor.coefficients(dt, self.nominal)
        coef = COEF.pack(parts)
        coef.flags.writeable = False
        object.__setattr__(self, "blocks", blocks)
        object.__setattr__(self, "coef", coef)

    def prewarped(self, f_Hz: float) -> bool:
        """Whether a corner at ``f_Hz`` [Hz] is prewarped (``prewarp_above_Hz``).

        Parameters
        ----------
        f_Hz : float
            A corner frequency [Hz].

        Returns
        -------
        bool
        """
        return self.prewarp_above_Hz is not None and f_Hz > self.prewarp_above_Hz

    def _blocks(self) -> dict[str, Any]:
        n, dt, warp, b = self.nominal, self.dt, self.prewarped, _block
        pi = self.torque_pi
        f_ff, f_dob, f_rfob, f_ldob = self.f_ff_Hz, self.f_dob_Hz, self.f_rfob_Hz, self.f_ldob_Hz
        return {
            "C_P": b(PGain, self.K_P),
            "Q_FF": b(LowPassedModel, n.J_M, n.D_M, f_ff, dt, warp(f_ff)),
            "DOB": b(TorqueObserver, n.J_M, n.D_M, f_dob, dt, "DOB", warp(f_dob)),
            "RFOB": b(TorqueObserver, n.J_M, n.D_M, f_rfob, dt, "RFOB", warp(f_rfob)),
            "LDOB": b(
                LoadDisturbanceObserver,
                n.J_L,
                n.D_L,
                f_ldob,
                dt,
                match_Hz=f_rfob if self.ldob_match else None,
                prewarp=warp(f_ldob),
                prewarp_match=warp(f_rfob),
            ),
            "PD": b(PseudoDifferential, dt, cutoff_Hz=self.f_pd_Hz, prewarp=warp(self.f_pd_Hz)),
            "PI": b(PI, pi["K_p"], pi["K_i"], dt),
            "inv_K": b(PGain, 1.0 / n.K),
            "comp": b(BacklashCompensation, self.compensation, n.eps, self.K_sig, self.a),
            "velocity": self.velocity,
        }

    # Derived gains -----------------------------------------------------------------
    @property
    def K_P(self) -> float:
        """Velocity P gain ``J_Mn 2 pi f_vel`` [N m s/rad]."""
        return self.nominal.J_M * 2.0 * math.pi * self.f_vel_Hz

    @property
    def torque_pi(self) -> dict[str, float]:
        """Torque PI ``K_p = 2 zeta w/K_n`` [rad/(N m s)], ``K_i = w^2/K_n`` [rad/(N m s^2)]."""
        w = 2.0 * math.pi * self.f_torque_Hz
        return {
            "K_p": 2.0 * self.torque_zeta * w / self.nominal.K,
            "K_i": w * w / self.nominal.K,
            "pole_Hz": self.f_torque_Hz,
            "zeta": self.torque_zeta,
        }

    @property
    def tau_p(self) -> float:
        """Pseudo-differential time constant [s]."""
        return float(self.blocks["PD"].tau_p)

    def observers(self) -> dict[str, TorqueObserver]:
        """The DOB, RFOB and LDOB blocks."""
        return {k: self.blocks[k] for k in ("DOB", "RFOB", "LDOB")}

    def sensors(self, encoder_bits: int | None = None) -> SensorConfig:
        """The sensor configuration this controller measures with.

        Parameters
        ----------
        encoder_bits : int, optional
            Encoder resolution [bits per revolution]; default ideal angles.

        Returns
        -------
        SensorConfig
            The encoders and this design's velocity estimator (what the
            deployed controller computes from the angles).
        """
        return SensorConfig(
            encoder_bits=encoder_bits,
            velocity=self.velocity.method,
            velocity_cutoff_Hz=self.velocity.cutoff_Hz,
        )

    def to_control(self) -> dict[str, Any]:
        """Each linear block as a discrete python-control system (``dt``) with named signals.

        Keys are the block names of the module docstring (all but ``comp``, the
        memoryless nonlinearity, and ``velocity`` when it is 'ideal'); the
        signal names are those of Fig. 7 (`BLOCK_SIGNALS`).
        """
        import control

        out: dict[str, Any] = {}
        for name, block in self.blocks.items():
            if name == "comp" or (name == "velocity" and block.method == "ideal"):
                continue
            H = block.to_control(self.dt) if name in _NEEDS_DT else block.to_control()
            ins, outs = BLOCK_SIGNALS[name]
            out[name] = control.tf(H.num, H.den, self.dt, inputs=ins, outputs=outs, name=name)
        return out

    def replace(self, **changes: Any) -> ControllerDesign:
        """A copy with some settings changed.

        Parameters
        ----------
        **changes
            Field names of `ControllerDesign` and their new values; the gains
            and blocks are derived and validated again.

        Returns
        -------
        ControllerDesign
        """
        return replace(self, **changes)

    def with_tuned_sigmoid(self, a: float | None = None) -> ControllerDesign:
        """This design with sigmoid compensation tuned to the nominal backlash.

        Parameters
        ----------
        a : float, optional
            Sigmoid gain of eq. (5) [1/rad]; default this design's ``a``.

        Returns
        -------
        ControllerDesign
            ``compensation='sigmoid'`` with ``K_sig`` from `tune_K_sig` for the
            nominal eps (the Section VI rule).
        """
        a = self.a if a is None else a
        return self.replace(compensation="sigmoid", a=a, K_sig=tune_K_sig(self.nominal.eps, a))

    def to_dict(self) -> dict[str, Any]:
        """All settings and derived gains, JSON-ready."""
        d: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        d["nominal"] = self.nominal.to_dict()
        d["velocity"] = asdict(self.velocity)
        d["supervisor"] = asdict(self.supervisor)
        d["K_P"] = self.K_P
        d["tau_p"] = self.tau_p
        d["torque_pi"] = self.torque_pi
        return d

    @staticmethod
    def initial_state() -> np.ndarray:
        """Controller at rest."""
        return np.zeros(STATE_SIZE)
