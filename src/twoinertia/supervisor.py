"""The fault supervisor of the Fig. 7 controller: sensor-fault detection and a safe stop.

The deployed controller reads two encoder angles (and derives its velocities
from them, `twoinertia.sensors`); its reference and the load-side command come
from the application. Before each controller sample runs, `check_inputs` looks
at what arrived; on the first sample that fails a check the supervisor
*latches*: it records the failed checks as a `FaultCode`, stops running the
controller (integrators, observers and filters keep their last good values:
no wind-up on garbage) and commands

* **hold** -- the last good command ``T_hold`` for ``N_hold = round(hold_s / dt)``
  samples (at least one), the latching sample included: a glitch does not
  drop a held load at once;
* **ramp** -- then ``T_hold (1 - j / N_ramp)``, ``j = 1 .. N_ramp``
  (``N_ramp = round(ramp_s / dt)``, at least one), reaching 0 at sample
  ``N_hold + N_ramp - 1`` after the latch;
* **zero** -- from then on, until the controller is reset.

Every output is finite and within the torque limit (``T_hold`` is a
saturated command). The fault stays latched until the caller resets the
controller (`twoinertia.realtime.RealTimeController.reset`).

Checks (`FaultCode`), thresholds and their derivation
-----------------------------------------------------
``q`` is one encoder count (``2 pi / 2**encoder_bits``), ``m`` the
``count_margin``, ``kappa`` the ``model_error`` (the true motor inertia,
stiffness, damping and torque constant lie within ``(1 +- kappa)`` of the
nominal model) and ``T_f`` the ``friction_Nm`` allowance (unmodelled friction,
torque ripple, sensor noise).

* ``DROPPED`` -- the caller flagged the sample as not received (``valid = 0``).
* ``THETA_M_NONFINITE``, ``THETA_L_NONFINITE``, ``OMEGA_NONFINITE``,
  ``REFERENCE_NONFINITE`` -- NaN or inf in an angle, a velocity, ``T_ref`` or ``T_Lm``.
* ``THETA_M_OVERSPEED``, ``THETA_L_OVERSPEED`` -- an increment
  ``|theta_k - theta_{k-1}| > omega_max dt + (1 + m) q``: faster than the
  drive's speed limit ``omega_max`` (one count for the quantization of two
  readings): an encoder jump, or a real overspeed.
* ``THETA_M_JUMP`` -- the motor angle's second difference exceeds what the
  nominal motor model allows. ``theta_k - 2 theta_{k-1} + theta_{k-2}`` is
  ``dt^2`` times a weighted mean of the acceleration over two periods, and
  ``J_M |domega_M/dt| <= |T_M| + |T_s| + D_M |omega_M|`` with
  ``|T_s| = K |dz(dtheta)| <= K |dtheta|`` for any backlash. With the model
  error, the bound is ``dt^2 / ((1 - kappa) J_Mn) [(1 + kappa)(|T| + K_n
  (|dtheta| + q) + D_Mn |dtheta_M| / dt) + T_f] + (2 + m) q`` (``|T|`` the
  larger of the two applied torques, ``|dtheta|`` the largest of the three
  torsion readings, ``|dtheta_M|`` the larger increment; ``2 q`` is the
  quantization of a second difference). The load side has no such bound: its
  disturbance ``d_L`` is unknown.
* ``THETA_M_STUCK`` -- the motor reading has not changed for ``n`` samples
  while the model guarantees motion. Over ``[t_{k-1}, t_k)`` the motor is
  pushed forward by at least ``F = (1 - kappa) T - (1 + kappa) K_n
  (max(dtheta, 0) + q) - T_f`` (``T`` the torque applied over that period;
  the shaft cannot push back harder than ``K dtheta`` whatever the backlash),
  backward likewise. If the push keeps one sign with ``F >= F_min > 0`` over
  ``n`` periods, the samples ``0, h, 2h`` (``h = floor(n/2)``) of that window
  have a second difference of at least ``F_min (h dt)^2 / ((1 + kappa) J_Mn)``,
  but three readings in one count bin differ by less than ``2 q``. Stuck when
  ``F_min (h dt)^2 / ((1 + kappa) J_Mn) >= (2 + m) q``. A stuck load encoder
  cannot be told from a load held by an unknown disturbance: not detected.
* ``COMMAND_NONFINITE`` -- the controller computed a non-finite command from
  finite inputs (a diverging design); the state it left is not reused.

The supervisor watches only the controller's inputs: the bench's torque
sensor is not one of them (the controller uses the RFOB estimate), so a
torque-sensor failure cannot corrupt the command and is not checked
(`twoinertia.faults`).

Measured on the simulated bench (the design of the cases, 20-bit encoders,
T_max = 5 N m; tests/test_faults.py, the case ``fig11_fault_jump_bench``): a
NaN, a dropped sample, a load-encoder jump beyond the speed limit and a motor
jump above about 250 counts (at 1 N m; 16 counts at rest) are flagged on the
faulty sample itself; a motor encoder that sticks while the shaft moves fast
reads as a jump at once, one that sticks at low speed is flagged 3 to 92 ms
later (bench step and sine, several sticking times), after the blind velocity
loop has wound the joint torque up to 2.9 N m. In every fault-free case of the
reproduction the largest test statistic is 0.28 of its threshold (the motor
jump bound), and no case trips.

Where it stops holding: a plant outside ``model_error`` of the nominal one (a
torque-constant study with ``torque_gain`` 4, say) or encoders coarser than
``encoder_bits`` trip the motor-model checks without a sensor fault
(`twoinertia.engine.simulate` then raises instead of stopping silently, and
tells its ``encoder_bits`` to the supervisor); contact damping
(``c_contact > 0``) is not in the shaft-torque bound; motor jumps below the
model bound and load jumps below the speed limit pass (their velocity spike
reaches the controller once).

Defaults: ``omega_max = 1000 rad/s`` (about 9500 rpm, above the rated speed of
servo motors of this size; the fastest case of the paper's reproduction, the
free-load step of Fig. 8, reaches 99 rad/s); ``encoder_bits = 20`` (the
bench's, `twoinertia.sensors.PAPER_ENCODER_BITS`); ``count_margin = 4``;
``model_error = 0.5``; ``friction_Nm = 0.1`` (twenty times the bench's
motor-torque noise); ``hold_s = 10 ms``; ``ramp_s = 50 ms`` (3.5 periods of
the 69 Hz resonance: the ramp's residual vibration is about
``1/(pi f_r ramp_s) = 9 %`` of a torque step's).
"""

from __future__ import annotations

import enum
import functools
import math
from dataclasses import dataclass
from dataclasses import replace as _replace
from typing import Any, ClassVar

import numpy as np

from twoinertia._jit import kernel_inline
from twoinertia.blocks import Layout
from twoinertia.errors import ParameterError
from twoinertia.params import PlantParams, check_nonnegative, check_positive
from twoinertia.sensors import PAPER_ENCODER_BITS

__all__ = [
    "MEANING",
    "FaultCode",
    "Supervisor",
    "check_inputs",
    "describe",
    "latch",
    "safe_output",
    "supervising",
]

# Fault bits (module constants: numba compiles them as constants).
DROPPED = 1
THETA_M_NONFINITE = 2
THETA_L_NONFINITE = 4
OMEGA_NONFINITE = 8
REFERENCE_NONFINITE = 16
THETA_M_OVERSPEED = 32
THETA_L_OVERSPEED = 64
THETA_M_JUMP = 128
THETA_M_STUCK = 256
COMMAND_NONFINITE = 512


class FaultCode(enum.IntFlag):
    """The checks that failed on the sample that latched the fault (module docstring)."""

    DROPPED = DROPPED
    THETA_M_NONFINITE = THETA_M_NONFINITE
    THETA_L_NONFINITE = THETA_L_NONFINITE
    OMEGA_NONFINITE = OMEGA_NONFINITE
    REFERENCE_NONFINITE = REFERENCE_NONFINITE
    THETA_M_OVERSPEED = THETA_M_OVERSPEED
    THETA_L_OVERSPEED = THETA_L_OVERSPEED
    THETA_M_JUMP = THETA_M_JUMP
    THETA_M_STUCK = THETA_M_STUCK
    COMMAND_NONFINITE = COMMAND_NONFINITE


MEANING = {
    FaultCode.DROPPED: "the sample was flagged as not received",
    FaultCode.THETA_M_NONFINITE: "theta_M is not finite",
    FaultCode.THETA_L_NONFINITE: "theta_L is not finite",
    FaultCode.OMEGA_NONFINITE: "a velocity estimate is not finite",
    FaultCode.REFERENCE_NONFINITE: "T_ref or T_Lm is not finite",
    FaultCode.THETA_M_OVERSPEED: "theta_M moved faster than omega_max in one sample",
    FaultCode.THETA_L_OVERSPEED: "theta_L moved faster than omega_max in one sample",
    FaultCode.THETA_M_JUMP: "theta_M jumped by more than the motor model allows",
    FaultCode.THETA_M_STUCK: "theta_M stayed on one count while the motor had to move",
    FaultCode.COMMAND_NONFINITE: "the controller computed a non-finite command",
}
"""What each `FaultCode` bit means, one line each."""


def describe(code: int) -> str:
    """One line naming every failed check of ``code`` (empty for 0).

    Parameters
    ----------
    code : int
        A fault code (`FaultCode` bits).
    """
    parts = [f"{flag.name} ({text})" for flag, text in MEANING.items() if int(code) & flag]
    return "; ".join(parts)


# Coefficient and state layouts of the kernels below (``a = dt^2 / ((1 - kappa) J_Mn)``).
COEF = Layout(
    [
        (name, 1)
        for name in (
            "enabled",
            "step_max",  # omega_max dt + (1 + m) q [rad]
            "J_T",  # jump bound per N m of torque: (1 + kappa) a [rad/(N m)]
            "J_K",  # per rad of torsion: (1 + kappa) K_n a [1]
            "J_D",  # per rad of increment: (1 + kappa) D_Mn / dt a [1]
            "J_0",  # constant: a (T_f + (1 + kappa) K_n q) + (2 + m) q [rad]
            "lo",  # stuck push per N m: 1 - kappa
            "K_hi",  # shaft's reaction per rad of torsion: (1 + kappa) K_n [N m/rad]
            "F_0",  # constant: T_f + (1 + kappa) K_n q [N m]
            "stuck",  # (2 + m) q (1 + kappa) J_Mn / dt^2 [N m]
            "n_hold",
            "n_ramp",
        )
    ]
)
STATE = Layout(
    [
        (name, 1)
        for name in (
            "latched",
            "code",
            "age",  # samples since the latch
            "T_hold",  # the last good command [N m]
            "seen",  # good samples seen, at most 2
            "theta_M1",  # previous readings
            "theta_L1",
            "inc_M1",  # previous motor increment
            "dtheta1",  # previous torsion readings
            "dtheta2",
            "T_last1",  # the applied torque the previous sample saw
            "stuck_n",  # stuck window: periods, smallest push, its sign
            "stuck_F",
            "stuck_sign",
        )
    ]
)
_C_ON = COEF.offset("enabled")
_C_STEP = COEF.offset("step_max")
_C_J_T = COEF.offset("J_T")
_C_J_K = COEF.offset("J_K")
_C_J_D = COEF.offset("J_D")
_C_J_0 = COEF.offset("J_0")
_C_LO = COEF.offset("lo")
_C_K_HI = COEF.offset("K_hi")
_C_F_0 = COEF.offset("F_0")
_C_STUCK = COEF.offset("stuck")
_C_N_HOLD = COEF.offset("n_hold")
_C_N_RAMP = COEF.offset("n_ramp")
S_LATCHED = STATE.offset("latched")
S_CODE = STATE.offset("code")
_S_AGE = STATE.offset("age")
_S_T_HOLD = STATE.offset("T_hold")
_S_SEEN = STATE.offset("seen")
_S_TH_M1 = STATE.offset("theta_M1")
_S_TH_L1 = STATE.offset("theta_L1")
_S_INC_M1 = STATE.offset("inc_M1")
_S_DTH1 = STATE.offset("dtheta1")
_S_DTH2 = STATE.offset("dtheta2")
_S_T_LAST1 = STATE.offset("T_last1")
_S_STUCK_N = STATE.offset("stuck_n")
_S_STUCK_F = STATE.offset("stuck_F")
_S_STUCK_SIGN = STATE.offset("stuck_sign")


@dataclass(frozen=True)
class Supervisor:
    """Settings of the fault supervisor (thresholds derived in the module docstring).

    Parameters
    ----------
    enabled : bool
        Check the inputs and stop safely on a fault; False runs the bare
        controller (a non-finite input then reaches the command).
    omega_max : float
        Speed limit of both shafts [rad/s].
    encoder_bits : int
        Resolution of the encoders the controller reads [bits per revolution].
    count_margin : int
        Counts added to every angle threshold beyond the quantization, >= 0.
    model_error : float
        Relative uncertainty of the nominal J_M, K, D_M and torque constant, in [0, 1).
    friction_Nm : float
        Unmodelled motor-side torque allowance [N m], >= 0.
    hold_s : float
        How long the last good command is held after a fault [s], > 0.
    ramp_s : float
        Duration of the ramp from the held command to zero [s], > 0.
    """

    N_COEF: ClassVar[int] = COEF.size
    N_STATE: ClassVar[int] = STATE.size

    enabled: bool = True
    omega_max: float = 1000.0
    encoder_bits: int = PAPER_ENCODER_BITS
    count_margin: int = 4
    model_error: float = 0.5
    friction_Nm: float = 0.1
    hold_s: float = 0.01
    ramp_s: float = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ParameterError(f"supervisor enabled must be True or False, got {self.enabled!r}")
        check_positive("omega_max", self.omega_max, "rad/s")
        for name, lo, hi in (("encoder_bits", 1, 64), ("count_margin", 0, 2**20)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise ParameterError(f"{name} must be an integer in [{lo}, {hi}], got {v!r}")
        kappa = check_nonnegative("model_error", self.model_error)
        if not kappa < 1.0:
            raise ParameterError(f"model_error must be in [0, 1), got {kappa!r}")
        check_nonnegative("friction_Nm", self.friction_Nm, "N m")
        check_positive("hold_s", self.hold_s, "s")
        check_positive("ramp_s", self.ramp_s, "s")

    @property
    def resolution(self) -> float:
        """One encoder count [rad]."""
        return 2.0 * math.pi / 2.0**self.encoder_bits

    def samples(self, dt: float) -> tuple[int, int]:
        """``(N_hold, N_ramp)``: the hold and ramp lengths in samples at ``dt`` [s] (each >= 1).

        Parameters
        ----------
        dt : float
            Sampling period [s].
        """
        return max(1, round(self.hold_s / dt)), max(1, round(self.ramp_s / dt))

    def coefficients(self, dt: float, nominal: PlantParams) -> np.ndarray:
        """The coefficient array of the kernels (layout `COEF`), read-only.

        Parameters
        ----------
        dt : float
            Controller sampling period [s].
        nominal : PlantParams
            The nominal model (``J_M``, ``D_M``, ``K``).
        """
        return _coefficients(self, float(dt), nominal)

    def replace(self, **changes: Any) -> Supervisor:
        """A copy with ``changes`` (validated).

        Parameters
        ----------
        **changes
            New values of the fields.
        """
        return _replace(self, **changes)


@functools.lru_cache(maxsize=256)
def _coefficients(sup: Supervisor, dt: float, n: PlantParams) -> np.ndarray:
    q, m, kappa = sup.resolution, sup.count_margin, sup.model_error
    n_hold, n_ramp = sup.samples(dt)
    a = dt * dt / ((1.0 - kappa) * n.J_M)
    K_hi = (1.0 + kappa) * n.K
    coef = COEF.pack(
        {
            "enabled": [1.0 if sup.enabled else 0.0],
            "step_max": [sup.omega_max * dt + (1 + m) * q],
            "J_T": [(1.0 + kappa) * a],
            "J_K": [K_hi * a],
            "J_D": [(1.0 + kappa) * n.D_M / dt * a],
            "J_0": [a * (sup.friction_Nm + K_hi * q) + (2 + m) * q],
            "lo": [1.0 - kappa],
            "K_hi": [K_hi],
            "F_0": [sup.friction_Nm + K_hi * q],
            "stuck": [(2 + m) * q * (1.0 + kappa) * n.J_M / (dt * dt)],
            "n_hold": [n_hold],
            "n_ramp": [n_ramp],
        }
    )
    coef.flags.writeable = False
    return coef


# --------------------------------------------------------------------------- kernels


@kernel_inline
def _nonfinite_code(y, T_ref, T_Lm, valid):
    """The bits of the dropped and non-finite checks (the cold path of `check_inputs`)."""
    code = 0
    if valid == 0.0:
        code |= DROPPED
    if not math.isfinite(y[0]):
        code |= THETA_M_NONFINITE
    if not math.isfinite(y[1]):
        code |= THETA_L_NONFINITE
    if not (math.isfinite(y[2]) and math.isfinite(y[3])):
        code |= OMEGA_NONFINITE
    if not (math.isfinite(T_ref) and math.isfinite(T_Lm)):
        code |= REFERENCE_NONFINITE
    return code


@kernel_inline
def check_inputs(c, s, y, T_ref, T_Lm, valid, T_last):
    """Check sample ``k``'s inputs; returns the failed checks (`FaultCode` bits), 0 if none.

    Parameters
    ----------
    c, s : ndarray
        Coefficients (`Supervisor.coefficients`) and state (layout `STATE`);
        the state's history advances on a good sample.
    y : ndarray
        ``[theta_M, theta_L, omega_M, omega_L]`` as the controller received them.
    T_ref, T_Lm : float
        Reference and load-side motor torque of the sample [N m].
    valid : float
        0 when the caller flagged the sample as not received.
    T_last : float
        The motor torque applied over ``[t_{k-1}, t_k)`` [N m].
    """
    th_M = y[0]
    th_L = y[1]
    # x - x is 0 for a finite x and NaN otherwise: one test for the six inputs.
    zero = (th_M - th_M) + (th_L - th_L) + (y[2] - y[2]) + (y[3] - y[3])
    if valid == 0.0 or not (zero + (T_ref - T_ref) + (T_Lm - T_Lm)) == 0.0:
        return _nonfinite_code(y, T_ref, T_Lm, valid)
    dth = th_M - th_L
    seen = s[_S_SEEN]
    code = 0
    if seen >= 1.0:
        inc_M = th_M - s[_S_TH_M1]
        if abs(inc_M) > c[_C_STEP]:
            code |= THETA_M_OVERSPEED
        if abs(th_L - s[_S_TH_L1]) > c[_C_STEP]:
            code |= THETA_L_OVERSPEED
        if seen >= 2.0:
            inc_M1 = s[_S_INC_M1]
            bound = (
                c[_C_J_T] * max(abs(T_last), abs(s[_S_T_LAST1]))
                + c[_C_J_K] * max(abs(dth), abs(s[_S_DTH1]), abs(s[_S_DTH2]))
                + c[_C_J_D] * max(abs(inc_M), abs(inc_M1))
                + c[_C_J_0]
            )
            if abs(inc_M - inc_M1) > bound:
                code |= THETA_M_JUMP
        if inc_M == 0.0:  # the motor reading stayed on its count over the last period
            code |= _stuck(c, s, dth, T_last)
        else:
            s[_S_STUCK_N] = 0.0
        if code != 0:
            return code
        s[_S_INC_M1] = inc_M
        if seen < 2.0:
            s[_S_SEEN] = 2.0
    else:
        s[_S_SEEN] = 1.0
    s[_S_TH_M1] = th_M
    s[_S_TH_L1] = th_L
    s[_S_DTH2] = s[_S_DTH1]
    s[_S_DTH1] = dth
    s[_S_T_LAST1] = T_last
    return 0


@kernel_inline
def _stuck(c, s, dth, T_last):
    """The stuck-encoder test of a period without a count change (module docstring)."""
    push = c[_C_LO] * T_last
    F = push - c[_C_K_HI] * max(dth, s[_S_DTH1], 0.0) - c[_C_F_0]
    sign = 1.0
    if not F > 0.0:
        F = -push - c[_C_K_HI] * max(-dth, -s[_S_DTH1], 0.0) - c[_C_F_0]
        sign = -1.0
        if not F > 0.0:
            s[_S_STUCK_N] = 0.0
            return 0
    if s[_S_STUCK_N] > 0.0 and sign == s[_S_STUCK_SIGN]:
        s[_S_STUCK_N] += 1.0
        s[_S_STUCK_F] = min(s[_S_STUCK_F], F)
    else:
        s[_S_STUCK_N] = 1.0
        s[_S_STUCK_F] = F
        s[_S_STUCK_SIGN] = sign
    h = math.floor(0.5 * s[_S_STUCK_N])
    if s[_S_STUCK_F] * h * h >= c[_C_STUCK]:
        return THETA_M_STUCK
    return 0


@kernel_inline
def latch(s, code, T_hold):
    """Latch a fault: from now on the supervisor commands `safe_output`.

    Parameters
    ----------
    s : numpy.ndarray
        Supervisor state (``Supervisor.N_STATE`` entries, zero at start), updated in place.
    code : float
        The fault bits (`FaultCode`) that tripped it.
    T_hold : float
        The last good command [N m], held then ramped to zero.
    """
    s[S_LATCHED] = 1.0
    s[S_CODE] = code
    s[_S_AGE] = 0.0
    s[_S_T_HOLD] = T_hold


@kernel_inline
def safe_output(c, s):
    """The command of a latched supervisor: hold, ramp, zero (module docstring).

    Parameters
    ----------
    c : numpy.ndarray
        Supervisor coefficients (`Supervisor.coefficients`).
    s : numpy.ndarray
        Supervisor state; its age advances by one sample.

    Returns
    -------
    float
        The safe motor torque command [N m].
    """
    j = s[_S_AGE]
    s[_S_AGE] = j + 1.0
    n_hold = c[_C_N_HOLD]
    if j < n_hold:
        return s[_S_T_HOLD]
    r = 1.0 - (j - n_hold + 1.0) / c[_C_N_RAMP]
    if r > 0.0:
        return s[_S_T_HOLD] * r
    return 0.0


@kernel_inline
def supervising(c):
    """Whether the supervisor is enabled.

    Parameters
    ----------
    c : numpy.ndarray
        Supervisor coefficients (`Supervisor.coefficients`).

    Returns
    -------
    bool
    """
    return c[_C_ON] != 0.0
