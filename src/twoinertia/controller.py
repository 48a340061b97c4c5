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
`COEF`, followed by the switches ``options = [ff_on, fb_on, ltc, T_max]``;
the state vector follows `STATE`. Both layouts are computed once from the
blocks' sizes (`twoinertia.blocks.Layout`). The velocity estimator is not part
of `controller_step` (which takes velocities); the real-time API and the bench
run it before the step.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np

from twoinertia._jit import kernel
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
from twoinertia.params import PlantParams, check_positive
from twoinertia.sensors import SensorConfig, VelocityEstimator

__all__ = ["BLOCK_SIGNALS", "COEF", "OUT", "STATE", "ControllerDesign", "controller_step"]

_N_OPTIONS = 5  # [ff_on, fb_on, ltc, T_max, delay]

COEF = Layout(
    [
        ("C_P", PGain.N_COEF),
        ("Q_FF", DiscreteTF.N_COEF),
        ("DOB", TorqueObserver.N_COEF),
        ("RFOB", TorqueObserver.N_COEF),
        ("LDOB", LoadDisturbanceObserver.N_COEF),
        ("PD", PseudoDifferential.N_COEF),
        ("PI", PI.N_COEF),
        ("inv_K", PGain.N_COEF),
        ("comp", BacklashCompensation.N_COEF),
        ("options", _N_OPTIONS),
    ]
)
"""Coefficient layout of `controller_step`: the blocks' arrays, concatenated."""

# The registers after the blocks' states: the first three belong to the linear
# dynamics (the analysis probes everything before "sat_prev"), the rest are the
# saturation flags and the latest outputs.
_OUTPUTS = ("T_s_hat", "d_L_hat", "d_M_hat", "omega_M_ref", "dw_ff", "dw_fb", "T_s_ref")
STATE = Layout(
    [
        ("Q_FF", DiscreteTF.N_STATE),
        ("DOB", TorqueObserver.N_STATE),
        ("RFOB", TorqueObserver.N_STATE),
        ("LDOB", LoadDisturbanceObserver.N_STATE),
        ("PD", PseudoDifferential.N_STATE),
        ("PI", PI.N_STATE),
        ("T_M_prev", 1),
        ("T_M_prev2", 1),
        ("T_Lm_prev", 1),
        ("sat_prev", 1),
        ("sat_prev2", 1),
        *((name, 1) for name in _OUTPUTS),
    ]
)
"""State layout of `controller_step`: the blocks' states, then the registers."""

N_DYN = STATE.offset("sat_prev")
"""Length of the linear dynamic part of the state (what `twoinertia.analysis` probes)."""
STATE_SIZE = STATE.size
OUT = {name: STATE.offset(name) for name in _OUTPUTS}
"""Signal name -> state slot holding its latest value."""

# Offsets as module constants: numba compiles module-level ints as constants.
_C_P = COEF.offset("C_P")
_C_QFF = COEF.offset("Q_FF")
_C_DOB = COEF.offset("DOB")
_C_RFOB = COEF.offset("RFOB")
_C_LDOB = COEF.offset("LDOB")
_C_PD = COEF.offset("PD")
_C_PI = COEF.offset("PI")
_C_INV_K = COEF.offset("inv_K")
_C_COMP = COEF.offset("comp")
_C_OPT = COEF.offset("options")
_N_TF2 = DiscreteTF.N_COEF
_N_OBS = TorqueObserver.N_COEF
_N_LDOB = LoadDisturbanceObserver.N_COEF
_N_PI = PI.N_COEF
_S_QFF = STATE.offset("Q_FF")
_S_DOB = STATE.offset("DOB")
_S_RFOB = STATE.offset("RFOB")
_S_LDOB = STATE.offset("LDOB")
_S_PD = STATE.offset("PD")
_S_PI = STATE.offset("PI")
_NS_TF2 = DiscreteTF.N_STATE
_NS_OBS = TorqueObserver.N_STATE
_NS_LDOB = LoadDisturbanceObserver.N_STATE
_NS_PI = PI.N_STATE
_S_TM_PREV = STATE.offset("T_M_prev")
_S_TM_PREV2 = STATE.offset("T_M_prev2")
_S_TLM_PREV = STATE.offset("T_Lm_prev")
_S_SAT_PREV = STATE.offset("sat_prev")
_S_SAT_PREV2 = STATE.offset("sat_prev2")
_S_T_S_HAT = OUT["T_s_hat"]
_S_D_L_HAT = OUT["d_L_hat"]
_S_D_M_HAT = OUT["d_M_hat"]
_S_W_REF = OUT["omega_M_ref"]
_S_DW_FF = OUT["dw_ff"]
_S_DW_FB = OUT["dw_fb"]
_S_T_S_REF = OUT["T_s_ref"]


@kernel
def controller_step(coef, state, omega_M, omega_L, T_ref, T_Lm):
    """One sample of the Fig. 7 controller; returns the motor torque command T_M [N m].

    Parameters
    ----------
    coef : numpy.ndarray
        `ControllerDesign.coef` (layout `COEF`).
    state : numpy.ndarray
        Length `STATE_SIZE` (layout `STATE`), updated in place.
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
    ff_on = coef[_C_OPT]
    fb_on = coef[_C_OPT + 1]
    ltc = coef[_C_OPT + 2]
    T_max = coef[_C_OPT + 3]
    if coef[_C_OPT + 4] != 0.0:  # computation delay: T_M,k-2 acted over [t_{k-1}, t_k)
        T_last = state[_S_TM_PREV2]
        freeze = int(state[_S_SAT_PREV2])
    else:
        T_last = state[_S_TM_PREV]
        freeze = int(state[_S_SAT_PREV])
    d_M = observer_step(
        coef[_C_DOB : _C_DOB + _N_OBS], state[_S_DOB : _S_DOB + _NS_OBS], T_last, omega_M
    )
    T_s_hat = observer_step(
        coef[_C_RFOB : _C_RFOB + _N_OBS], state[_S_RFOB : _S_RFOB + _NS_OBS], T_last, omega_M
    )
    d_L = ldob_step(
        coef[_C_LDOB : _C_LDOB + _N_LDOB],
        state[_S_LDOB : _S_LDOB + _NS_LDOB],
        T_s_hat,
        state[_S_TLM_PREV],
        omega_L,
    )
    T_s_ref = T_ref + d_L if ltc != 0.0 else T_ref
    x = compensate_scalar(
        int(coef[_C_COMP]),
        T_s_ref * coef[_C_INV_K],
        coef[_C_COMP + 1],
        coef[_C_COMP + 2],
        coef[_C_COMP + 3],
    )
    dw_ff = tf2_step(coef[_C_PD : _C_PD + _N_TF2], state[_S_PD : _S_PD + _NS_TF2], x) * ff_on
    dw_fb = 0.0
    if fb_on != 0.0:
        dw_fb = pi_step(
            coef[_C_PI : _C_PI + _N_PI],
            state[_S_PI : _S_PI + _NS_PI],
            T_s_ref - T_s_hat,
            freeze,
        )
    w_ref = dw_ff + dw_fb + omega_L
    T_M = (
        coef[_C_P] * (w_ref - omega_M)
        + tf2_step(coef[_C_QFF : _C_QFF + _N_TF2], state[_S_QFF : _S_QFF + _NS_TF2], w_ref)
        + d_M
    )
    sat = 0.0
    if T_M > T_max:
        T_M = T_max
        sat = 1.0
    elif T_M < -T_max:
        T_M = -T_max
        sat = -1.0
    state[_S_TM_PREV2] = state[_S_TM_PREV]
    state[_S_TM_PREV] = T_M
    state[_S_SAT_PREV2] = state[_S_SAT_PREV]
    state[_S_SAT_PREV] = sat
    state[_S_TLM_PREV] = T_Lm
    state[_S_T_S_HAT] = T_s_hat
    state[_S_D_L_HAT] = d_L
    state[_S_D_M_HAT] = d_M
    state[_S_W_REF] = w_ref
    state[_S_DW_FF] = dw_ff
    state[_S_DW_FB] = dw_fb
    state[_S_T_S_REF] = T_s_ref
    return T_M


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

    Attributes
    ----------
    blocks : dict of str to block
        The blocks of Fig. 7 (module docstring), built from the settings.
    coef : ndarray
        The coefficient vector of `controller_step` (layout `COEF`), read-only.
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
        """What the deployed controller computes from ``encoder_bits`` encoders (its estimator)."""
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
        """A copy with ``changes`` (validated)."""
        return replace(self, **changes)

    def with_tuned_sigmoid(self, a: float | None = None) -> ControllerDesign:
        """Sigmoid compensation with ``K_sig`` tuned to the nominal eps (Section VI rule)."""
        a = self.a if a is None else a
        return self.replace(compensation="sigmoid", a=a, K_sig=tune_K_sig(self.nominal.eps, a))

    def to_dict(self) -> dict[str, Any]:
        """All settings and derived gains, JSON-ready."""
        d: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        d["nominal"] = self.nominal.to_dict()
        d["velocity"] = asdict(self.velocity)
        d["K_P"] = self.K_P
        d["tau_p"] = self.tau_p
        d["torque_pi"] = self.torque_pi
        return d

    @staticmethod
    def initial_state() -> np.ndarray:
        """Controller at rest."""
        return np.zeros(STATE_SIZE)
