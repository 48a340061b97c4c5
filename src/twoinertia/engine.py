"""The simulation engine: one compiled loop for every run of the exact plant.

`simulate_plant` drives the exact plant of `twoinertia.plant` with

* a built-in compiled controller -- `TorqueInput`, `VelocityPI`,
  `LinearController` (any discrete python-control ``StateSpace`` or
  ``TransferFunction``, which `simulate_plant` also accepts directly) or
  `JointTorqueControl` (the Fig. 7 controller of a
  `twoinertia.controller.ControllerDesign` with its reference): the whole run
  is one call of the compiled loop `_run`;
* a plain Python callable ``controller(k, t, y) -> T_M``, called once per
  sample between compiled steps.

Both paths measure with `twoinertia.sensors.sense`, apply the command the
same way and log and advance the plant with `log_and_advance`, so the same
control law gives the same trace bit for bit. `simulate` is the Fig. 7 closed
loop (`simulate_plant` with `JointTorqueControl`); the simulated bench and the
identification experiments run through it too.

One sample ``k`` (the timing convention is the one of `twoinertia.plant`):

1. ``y_k`` = what the controller measures of ``x(t_k)`` (encoders, velocity
   estimation; an injected `twoinertia.faults.Fault` corrupts the angles the
   controller's encoders read);
2. ``T_Lm,k = T_Lm[k]`` plus, with a `LoadServo`, its PID on ``theta_L_ref[k] - theta_L,k``;
3. ``u_k`` = the controller's command from ``y_k``, its reference and ``T_Lm,k``;
4. the applied motor torque is ``u_k`` (or, with ``delay``, ``u_{k-1}``: a
   one-sample computation delay, ``u_{-1} = 0``) plus ``T_M_add[k]`` (noise,
   excitation);
5. row ``k`` is logged (``x(t_k)``, ``T_s(t_k)``, the applied inputs) and the
   plant advanced over ``[t_k, t_k + dt)``; a state beyond `THETA_LIMIT` or
   `OMEGA_LIMIT` (or non-finite) stops the run with a `SimulationError`
   naming the step, its time and the signals out of bounds.

The Fig. 7 controller runs supervised (`twoinertia.controller.supervised_step`):
on a sensor fault it stops the drive safely and logs ``extra['fault_code']``.
A stop that no injected fault explains raises `SimulationError`.
"""

from __future__ import annotations

import functools
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from twoinertia import limits
from twoinertia._docs import fill_doc
from twoinertia._jit import kernel, kernel_inline
from twoinertia._plant_docs import PLANT_DOCS
from twoinertia.blocks import PID, pid_step
from twoinertia.controller import FAULT_CODE, OUT, ControllerDesign, supervised_step
from twoinertia.errors import ParameterError, SimulationError
from twoinertia.faults import N_COEF as FAULT_N_COEF
from twoinertia.faults import Fault, inject
from twoinertia.params import PAPER_DT, PlantParams, check_finite, check_positive, check_type
from twoinertia.plant import initial_state, joint_torque, plant_advance, plant_table
from twoinertia.sensors import VEL_IDEAL, SensorConfig, quantize, sense
from twoinertia.supervisor import describe

__all__ = [
    "CompiledController",
    "JointTorqueControl",
    "LinearController",
    "LoadServo",
    "Measurement",
    "TorqueInput",
    "Trace",
    "VelocityPI",
    "plant_iosystem",
    "plant_x0",
    "simulate",
    "simulate_plant",
]

# Columns of the compiled log.
_COLS = ("theta_M", "theta_L", "omega_M", "omega_L", "T_s", "T_M", "T_Lm", "d_L")
N_LOG = len(_COLS)
OK, BAD_INPUT, ZENO, BAD_STATE = 0, 1, 2, 3
THETA_LIMIT = 1e9
"""Divergence bound on ``|theta_M|, |theta_L|`` [rad]: beyond it a double cannot resolve
a 20-bit encoder count (its spacing there is 1.2e-7 rad, 50 times finer than a count)."""
OMEGA_LIMIT = 1e5
"""Divergence bound on ``|omega_M|, |omega_L|`` [rad/s] (about a million rpm: no drive)."""
_IDEAL = SensorConfig()  # the default (frozen: one instance serves every run)


class Measurement(NamedTuple):
    """What a controller callable receives at ``t_k`` (rad, rad/s)."""

    theta_M: float
    theta_L: float
    omega_M: float
    omega_L: float


@dataclass(frozen=True)
class Trace:
    """Logged samples at ``t_k = k dt`` (true plant state, inputs as applied).

    Attributes
    ----------
    t : ndarray
        Sample times [s].
    theta_M, theta_L : ndarray
        Motor- and load-side angles [rad].
    omega_M, omega_L : ndarray
        Angular velocities [rad/s].
    T_s : ndarray
        Joint (shaft) torque ``K dz(theta_M - theta_L)`` [N m].
    T_M : ndarray
        Motor torque held over ``[t_k, t_k + dt)`` [N m].
    T_Lm, d_L : ndarray
        Load-side motor torque and load disturbance [N m].
    dt : float
        Sampling period [s].
    events : int
        Number of located contact-mode switches.
    extra : dict
        Further logged signals of a closed-loop run (name -> array).
    """

    t: np.ndarray
    theta_M: np.ndarray
    theta_L: np.ndarray
    omega_M: np.ndarray
    omega_L: np.ndarray
    T_s: np.ndarray
    T_M: np.ndarray
    T_Lm: np.ndarray
    d_L: np.ndarray
    dt: float
    events: int = 0
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def from_log(
        cls, log: np.ndarray, dt: float, events: int, extra: dict[str, np.ndarray] | None = None
    ) -> Trace:
        """Build from the compiled log array of shape (8, n) (rows become the arrays).

        ``t`` is read-only: one array is shared by the traces of equal length and ``dt``.
        """
        # The fields set at once: a frozen dataclass's __init__ sets each through
        # object.__setattr__ (2.2 us for these twelve, measured: 2 % of a
        # compiled BENCH-A run). Same fields, same values as ``cls(...)``.
        trace = object.__new__(cls)
        trace.__dict__.update(
            zip(_COLS, log, strict=True),
            t=_sample_times(log.shape[1], dt),
            dt=dt,
            events=events,
            extra={} if extra is None else extra,
        )
        return trace

    @property
    def dtheta(self) -> np.ndarray:
        """Torsion angle ``theta_M - theta_L`` [rad]."""
        return self.theta_M - self.theta_L

    def to_dict(self) -> dict[str, np.ndarray]:
        """Signal name -> array (``t`` first, then the logged columns, then extras)."""
        d = {"t": self.t}
        d.update({name: getattr(self, name) for name in _COLS})
        d.update(self.extra)
        return d


@functools.lru_cache(maxsize=64)
def _sample_times(n: int, dt: float) -> np.ndarray:
    """``t_k = k dt``, k < n [s] (cached and read-only: building it took 4 us per run,
    5 % of a compiled BENCH-A run)."""
    t = np.arange(n, dtype=float)
    t *= dt
    t.flags.writeable = False
    return t


def n_steps(duration: float, dt: float) -> int:
    """Number of samples ``round(duration / dt)``; raises unless it is a whole, positive number."""
    duration = check_positive("duration", duration, "s")
    dt = check_positive("dt", dt, "s")
    n = round(duration / dt)
    if n < 1 or abs(duration / dt - n) > 1e-6 * max(n, 1):
        raise ParameterError(
            f"duration = {duration} s is not a whole number of periods dt = {dt} s; "
            f"use e.g. duration = {max(n, 1) * dt:g}"
        )
    return limits.check_samples(
        n,
        what=lambda: f"duration = {duration:g} s at dt = {dt:g} s",
        hint="give a shorter duration",
    )


@kernel
def _all_finite(a):
    """Whether every element of the 1-D array ``a`` is finite (``x - x`` is 0 only then).

    Compiled: 0.4 us for 4000 samples against 2.6 us for numpy's
    ``flatnonzero(~isfinite(a))``, which now only names the first bad sample.
    """
    ok = True
    for i in range(a.shape[0]):
        ok &= a[i] - a[i] == 0.0
    return ok


def input_array(name: str, value: Any, n: int, dt: float) -> np.ndarray:
    """Sample an input given as None (zero), a number, a length-n array or ``f(t)`` at ``t_k``."""
    if value is None:
        return np.zeros(n)
    array = isinstance(value, np.ndarray)  # asked first: np.isscalar(array) takes 0.9 us
    if not array and callable(value):
        t = np.arange(n) * dt
        samples = [value(tk) for tk in t]
        for k, v in enumerate(samples):
            if not _is_real(v):
                raise ParameterError(
                    f"{name}(t) must return a real number [N m]; at step {k} "
                    f"(t = {k * dt:g} s) it returned {type(v).__name__} {v!r}"
                )
        out = np.array(samples, dtype=float)
    elif not array and np.isscalar(value):
        if not _is_real(value):
            raise ParameterError(
                f"{name} must be a real number, got {type(value).__name__} {value!r}"
            )
        out = np.full(n, float(value))  # type: ignore[arg-type]
    else:
        arr = np.asarray(value)
        if arr.dtype.kind not in "iuf":
            raise ParameterError(f"{name} must be numeric, got an array of dtype {arr.dtype}")
        out = arr.astype(float, copy=False)
        if out.shape != (n,):
            raise ParameterError(f"{name} must have length n_steps = {n}, got shape {out.shape}")
    if _all_finite(out):
        return out
    bad = np.flatnonzero(~np.isfinite(out))
    if bad.size:
        k = int(bad[0])
        raise ParameterError(f"{name} is not finite at step {k} (t = {k * dt:g} s): {out[k]!r}")
    return out


@kernel_inline
def log_and_advance(tab, xs, log, k, T_M, T_Lm, d_L):
    """Log row ``k`` (state at ``t_k`` and the inputs), then advance over one period.

    Returns the number of located mode switches (>= 0), or minus a status
    code: -BAD_INPUT (non-finite T_M), -ZENO, -BAD_STATE (a non-finite state,
    or one beyond `THETA_LIMIT` or `OMEGA_LIMIT`: the loop diverges).
    """
    if not math.isfinite(T_M):
        return -BAD_INPUT
    log[0, k] = xs[0]
    log[1, k] = xs[1]
    log[2, k] = xs[2]
    log[3, k] = xs[3]
    log[4, k] = joint_torque(tab, xs)
    log[5, k] = T_M
    log[6, k] = T_Lm
    log[7, k] = d_L
    ev = plant_advance(tab, xs, T_M, T_Lm - d_L)
    if ev < 0:
        return -ZENO
    if not (  # also false for NaN
        abs(xs[0]) <= THETA_LIMIT
        and abs(xs[1]) <= THETA_LIMIT
        and abs(xs[2]) <= OMEGA_LIMIT
        and abs(xs[3]) <= OMEGA_LIMIT
    ):
        return -BAD_STATE
    return ev


def _is_real(v: Any) -> bool:
    """A real number that is not a bool or a string."""
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


# --------------------------------------------------------------------------- the loop

# Controller kinds of the compiled loop.
TORQUE_INPUT, VELOCITY_PI, LINEAR, FIG7 = 0, 1, 2, 3
EXTRA = (
    "T_s_hat",
    "d_L_hat",
    "T_s_ref",
    "omega_M_ref",
    "dw_ff",
    "dw_fb",
    "T_M_cmd",
    "T_ref",
    "fault_code",
)
"""Signals a `JointTorqueControl` run logs besides the plant's (``Trace.extra``);
``fault_code`` is the supervisor's latched `twoinertia.supervisor.FaultCode` (0: none)."""
_S_T_S_HAT, _S_D_L_HAT, _S_T_S_REF = OUT["T_s_hat"], OUT["d_L_hat"], OUT["T_s_ref"]
_S_W_REF, _S_DW_FF, _S_DW_FB = OUT["omega_M_ref"], OUT["dw_ff"], OUT["dw_fb"]
_S_FAULT = FAULT_CODE


@kernel
def _linear_step(c, s, y, ref, k):
    """``T_M = C x + D e``, ``x <- A x + B e`` with ``e_j = ref[j, k] - y[idx_j]``.

    ``c = [n_x, n_u, idx (n_u), A (n_x n_x), B (n_x n_u), C (n_x), D (n_u)]``,
    ``s = [x (n_x), e (n_u), x_next (n_x)]``.
    """
    nx = int(c[0])
    nu = int(c[1])
    oA = 2 + nu
    oB = oA + nx * nx
    oC = oB + nx * nu
    oD = oC + nx
    for j in range(nu):
        s[nx + j] = ref[j, k] - y[int(c[2 + j])]
    out = 0.0
    for i in range(nx):
        out += c[oC + i] * s[i]
    for j in range(nu):
        out += c[oD + j] * s[nx + j]
    for i in range(nx):
        acc = 0.0
        for m in range(nx):
            acc += c[oA + i * nx + m] * s[m]
        for j in range(nu):
            acc += c[oB + i * nu + j] * s[nx + j]
        s[nx + nu + i] = acc
    for i in range(nx):
        s[i] = s[nx + nu + i]
    return out


@kernel_inline
def _command(kind, c, s, y, ref, k, T_Lm, valid):
    """The controller's motor-torque command at sample ``k`` [N m]."""
    if kind == FIG7:
        return supervised_step(c, s, y, ref[0, k], T_Lm, valid)
    return _open_command(kind, c, s, y, ref, k)


@kernel_inline
def _open_command(kind, c, s, y, ref, k):
    """`_command` of the controllers that need no load torque and no validity flag."""
    if kind == VELOCITY_PI:
        e = ref[0, k] - y[2]
        u = c[0] * e + c[1] * s[0]
        s[0] += c[2] * e
        return u
    if kind == LINEAR:
        return _linear_step(c, s, y, ref, k)
    return ref[0, k]


@kernel_inline
def _plain_loop(kind, ideal, plain, tab, xs, sc, ss, y, c, s, ref, T_Lm, d_L, T_add, gain, log):
    """`_run` without servo, delay, fault or extra log; returns (status, last step, events).

    ``ideal``: the controller reads the plant state itself (its first four entries
    are ``y``'s); ``plain``: unit gain and nothing added to the command (no
    multiply-add on the loop's critical path, 2 us of BENCH-A).
    """
    events = 0
    yv = xs if ideal else y
    for k in range(log.shape[1]):
        if not ideal:
            sense(sc, ss, xs, y)
        u = _open_command(kind, c, s, yv, ref, k)  # FIG7 never takes this loop
        T_M = u if plain else gain * u + T_add[k]
        r = log_and_advance(tab, xs, log, k, T_M, T_Lm[k], d_L[k])
        if r < 0:
            return -r, k, events
        events += r
    return 0, log.shape[1], events


@kernel
def _run(
    kind,
    tab,
    xs,
    sc,
    ss,
    y,
    c,
    s,
    ref,
    T_Lm,
    d_L,
    T_add,
    servo_coef,
    servo_state,
    use_servo,
    theta_L_ref,
    delay,
    gain,
    fault,
    fault_state,
    xm,
    log,
    extra,
):
    """The whole run; returns (status, last step, events). See the module docstring."""
    events = 0
    held = 0.0
    valid = 1.0
    faulty = fault[0] != 0.0
    if kind != FIG7 and not use_servo and not delay and not faulty:
        # The same loop without the servo, the delay register and the extra log
        # (BENCH-A's case: 9 us of a 109 us run, measured).
        plain = gain == 1.0
        for k in range(T_add.shape[0]):
            plain &= T_add[k] == 0.0
        ideal = sc[1] == VEL_IDEAL and sc[0] == 0.0
        # With ideal sensing and nothing added to the command (the usual open
        # simulation) a copy of the loop with these two conditions constant:
        # LLVM does not unswitch the loop on them itself. Measured: 4-8 % of
        # BENCH-A's kernel, for about 6 s more of the first compilation of each
        # signature of this kernel; a copy per controller kind gained nothing
        # more and cost 17 s.
        if ideal and plain:
            return _plain_loop(kind, True, True, tab, xs, sc, ss, y, c, s, ref, T_Lm, d_L,
                               T_add, gain, log)  # fmt: skip
        return _plain_loop(kind, ideal, plain, tab, xs, sc, ss, y, c, s, ref, T_Lm, d_L, T_add,
                           gain, log)  # fmt: skip
    for k in range(log.shape[1]):
        if faulty:  # the controller's encoders see xm; the servo reads its own
            valid = inject(fault, fault_state, k, xs, xm)
            sense(sc, ss, xm, y)
            theta_L_servo = quantize(xs[1], sc[0])
        else:
            sense(sc, ss, xs, y)
            theta_L_servo = y[1]
        T_Lm_k = T_Lm[k]
        if use_servo:
            T_Lm_k += pid_step(servo_coef, servo_state, theta_L_ref[k] - theta_L_servo, 0)
        u = _command(kind, c, s, y, ref, k, T_Lm_k, valid)
        if delay:
            T_apply = held
            held = u
        else:
            T_apply = u
        if kind == FIG7:
            extra[0, k] = s[_S_T_S_HAT]
            extra[1, k] = s[_S_D_L_HAT]
            extra[2, k] = s[_S_T_S_REF]
            extra[3, k] = s[_S_W_REF]
            extra[4, k] = s[_S_DW_FF]
            extra[5, k] = s[_S_DW_FB]
            extra[6, k] = u
            extra[7, k] = ref[0, k]
            extra[8, k] = s[_S_FAULT]
        r = log_and_advance(tab, xs, log, k, gain * T_apply + T_add[k], T_Lm_k, d_L[k])
        if r < 0:
            return -r, k, events
        events += r
    return 0, log.shape[1], events


@kernel
def _external_step(tab, xs, sc, ss, y, log, k, u, hold, delay, gain, T_add, T_Lm, d_L):
    """Python-callable path, one dispatch per sample: apply, log, advance, measure the next."""
    if delay:
        T_apply = hold[0]
        hold[0] = u
    else:
        T_apply = u
    r = log_and_advance(tab, xs, log, k, gain * T_apply + T_add, T_Lm, d_L)
    if r >= 0:
        sense(sc, ss, xs, y)
    return r


def _raise_for_trip(codes: np.ndarray, dt: float, k_fault: float | None) -> None:
    """Raise if the supervisor stopped the drive with no fault injected, or before it."""
    hit = np.flatnonzero(codes)
    if hit.size == 0 or (k_fault is not None and hit[0] >= k_fault):
        return
    k = int(hit[0])
    when = "with no fault injected" if k_fault is None else "before the injected fault"
    raise SimulationError(
        f"the controller's supervisor stopped the drive at step {k} (t = {k * dt:.6g} s) "
        f"{when}: {describe(int(codes[k]))}; the loop is unstable or the plant is outside "
        "the supervisor's model (twoinertia.supervisor.Supervisor: omega_max, model_error; "
        "enabled=False to see the unsupervised run)"
    )


_BOUNDS = (
    ("theta_M", "rad", THETA_LIMIT),
    ("theta_L", "rad", THETA_LIMIT),
    ("omega_M", "rad/s", OMEGA_LIMIT),
    ("omega_L", "rad/s", OMEGA_LIMIT),
)


def raise_for_status(
    status: int, k: int, dt: float, what: str = "controller", state: np.ndarray | None = None
) -> None:
    """Turn a kernel status code into a `SimulationError` naming the step, time and signal.

    Parameters
    ----------
    status : int
        A status code of `log_and_advance` (``OK`` returns).
    k : int
        The step it occurred at.
    dt : float
        Sampling period [s].
    what : str
        The controller's name, for a non-finite command.
    state : ndarray, optional
        The plant state after the failed step: a divergence names its signals.
    """
    if status == OK:
        return
    t = k * dt
    if status == BAD_INPUT:
        msg = (
            f"{what} returned a non-finite motor torque at step {k} (t = {t:.6g} s); "
            "check its gains and inputs"
        )
    elif status == ZENO:
        msg = (
            f"contact chatter: more events than allowed in one period at step {k} "
            f"(t = {t:.6g} s); add contact damping (c_contact) or reduce dt"
        )
    else:
        bad = (
            []
            if state is None
            else [
                f"{name} = {state[i]:.4g} {unit} (bound {limit:g})"
                for i, (name, unit, limit) in enumerate(_BOUNDS)
                if not abs(state[i]) <= limit
            ]
        )
        msg = (
            f"the plant state under {what} diverged over step {k} "
            f"(t = {t:.6g} to {t + dt:.6g} s): "
            f"{', '.join(bad) or 'non-finite'}; the loop is unstable"
        )
    raise SimulationError(msg)


# --------------------------------------------------------------------------- built-in controllers


class _Compiled(NamedTuple):
    """What a built-in controller hands the compiled loop (a tuple: 0.3 us to build
    against 1.0 us for a frozen dataclass, on every run)."""

    kind: int
    coef: np.ndarray
    state: np.ndarray
    ref: np.ndarray  # (n_ref, n)
    extra: tuple[str, ...] = ()


class CompiledController:
    """Base of the built-in controllers: what `simulate_plant` runs in its compiled loop."""

    def compiled(self, n: int, dt: float) -> _Compiled:
        """The compiled loop's arguments for this controller.

        Parameters
        ----------
        n : int
            Number of samples of the run.
        dt : float
            Sampling period [s].

        Returns
        -------
        _Compiled
            Controller kind, coefficients, initial state and references
            sampled at ``t_k`` (one row per reference).
        """
        raise NotImplementedError


@dataclass(frozen=True)
class TorqueInput(CompiledController):
    """Open loop: the motor torque applied as given.

    Parameters
    ----------
    T_M : float, array or callable ``f(t)``
        Motor torque [N m] sampled at ``t_k``.
    """

    T_M: Any

    def compiled(self, n: int, dt: float) -> _Compiled:
        u = input_array("T_M", self.T_M, n, dt)
        return _Compiled(TORQUE_INPUT, np.zeros(1), np.zeros(1), u[None, :])


@dataclass(frozen=True)
class VelocityPI(CompiledController):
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

    def compiled(self, n: int, dt: float) -> _Compiled:
        w = input_array("omega_ref", self.omega_ref, n, dt)
        coef = np.array([float(self.K_p), float(self.K_i), dt])
        return _Compiled(VELOCITY_PI, coef, np.zeros(1), w[None, :])


_MEASURED = ("theta_M", "theta_L", "omega_M", "omega_L")


@dataclass(frozen=True)
class LinearController(CompiledController):
    """A discrete python-control system as a compiled controller: ``T_M = C(z) (r - y)``.

    Parameters
    ----------
    system : control.StateSpace or control.TransferFunction
        Discrete (``dt`` equal to the run's, or ``True`` for unspecified), one
        output (the motor torque [N m]). Its inputs are named after the
        measurements they act on (``theta_M``, ``theta_L``, ``omega_M``,
        ``omega_L``); a single input with another name acts on ``omega_M``.
    reference : float, array, callable or sequence of these
        The references ``r`` of the inputs (one per input, or one for all),
        sampled at ``t_k``; default 0 (regulation).

    Notes
    -----
    Each input sees the error ``e_j = r_j - y_j``; ``x[k+1] = A x[k] + B e[k]``,
    ``T_M,k = C x[k] + D e[k]`` from the zero state. BENCH-A's PI is
    ``control.tf([K_p, K_i dt - K_p], [1, -1], dt)`` on ``omega_M`` with
    ``reference = omega_ref``.
    """

    system: Any
    reference: Any = 0.0

    def _matrices(self, dt: float) -> tuple[np.ndarray, ...]:
        import control

        sys_ = self.system
        if not isinstance(sys_, (control.StateSpace, control.TransferFunction)):
            raise ParameterError(
                f"controller is a python-control {type(sys_).__name__}; simulate_plant runs "
                "discrete StateSpace or TransferFunction controllers (convert it with "
                "control.ss or control.tf)"
            )
        if not sys_.isdtime():
            raise ParameterError(
                "the python-control controller is continuous-time; discretize it at the "
                f"run's dt = {dt:g} s first, e.g. control.c2d(C, {dt:g}, 'tustin')"
            )
        if sys_.dt is not True and not math.isclose(float(sys_.dt), dt, rel_tol=1e-9):
            raise ParameterError(
                f"the python-control controller has dt = {sys_.dt} s but the run has "
                f"dt = {dt} s; discretize it at the run's sampling period"
            )
        if sys_.noutputs != 1:
            raise ParameterError(
                f"the python-control controller has {sys_.noutputs} outputs; it must have one, "
                "the motor torque T_M [N m]"
            )
        ss_ = control.ss(sys_)
        labels = list(ss_.input_labels)
        if all(name in _MEASURED for name in labels):
            idx = [_MEASURED.index(name) for name in labels]
        elif len(labels) == 1:
            idx = [_MEASURED.index("omega_M")]
        else:
            raise ParameterError(
                f"the python-control controller's inputs {labels} must be named after the "
                f"measurements {list(_MEASURED)} (a single input acts on omega_M)"
            )
        return (
            np.asarray(ss_.A, dtype=float),
            np.asarray(ss_.B, dtype=float),
            np.asarray(ss_.C, dtype=float),
            np.asarray(ss_.D, dtype=float),
            np.asarray(idx, dtype=float),
        )

    def compiled(self, n: int, dt: float) -> _Compiled:
        A, B, C, D, idx = self._matrices(dt)
        nx, nu = A.shape[0], idx.size
        coef = np.concatenate(([nx, nu], idx, A.ravel(), B.ravel(), C.ravel(), D.ravel()))
        refs = self.reference
        if isinstance(refs, (list, tuple)) and len(refs) == nu and nu > 1:
            rows = [input_array(f"reference[{j}]", r, n, dt) for j, r in enumerate(refs)]
        else:
            rows = [input_array("reference", refs, n, dt)] * nu
        return _Compiled(LINEAR, coef, np.zeros(2 * nx + nu), np.array(rows).reshape(nu, n))


@dataclass(frozen=True)
class JointTorqueControl(CompiledController):
    """The Fig. 7 controller of a design with its reference, as a compiled controller.

    Parameters
    ----------
    design : ControllerDesign
        The controller; its ``dt`` must be the run's.
    T_ref : float, array or callable f(t)
        Joint-torque reference T_s* [N m] (JTC), or load-side torque reference
        T_L* (LTC), sampled at ``t_k``.
    """

    design: ControllerDesign
    T_ref: Any = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.design, ControllerDesign):
            raise ParameterError(
                f"design must be a ControllerDesign, got {type(self.design).__name__}"
            )

    def compiled(self, n: int, dt: float) -> _Compiled:
        if not math.isclose(dt, self.design.dt, rel_tol=1e-12):
            raise ParameterError(
                f"the design has dt = {self.design.dt} s but the run has dt = {dt} s"
            )
        ref = input_array("T_ref", self.T_ref, n, dt)
        return _Compiled(FIG7, self.design.coef, self.design.initial_state(), ref[None, :], EXTRA)


@dataclass(frozen=True)
class LoadServo:
    """Load-side PID position servo holding the load (paper Sections IV-A, V).

    ``T_Lm = PID(theta_L_ref - theta_L)``. Defaults: a 10 Hz, critically
    damped position loop on the nominal load inertia (``K_p = J_L w^2``,
    ``K_d = 2 J_L w``, ``K_i = K_p w / 10``), which holds the load against the
    joint torques of the paper's figures within a fraction of a radian.

    Parameters
    ----------
    K_p : float
        Proportional gain [N m/rad].
    K_i : float
        Integral gain [N m/(rad s)].
    K_d : float
        Derivative gain [N m s/rad].
    theta_L_ref : float, array or callable ``f(t)``
        Load angle reference [rad] sampled at ``t_k``.
    T_max : float
        Saturation of the servo torque [N m] (default none).
    """

    K_p: float = 1.05e-3 * (2 * math.pi * 10.0) ** 2
    K_i: float = 1.05e-3 * (2 * math.pi * 10.0) ** 3 / 10.0
    K_d: float = 2.0 * 1.05e-3 * (2 * math.pi * 10.0)
    theta_L_ref: Any = 0.0
    T_max: float = math.inf

    def pid(self, dt: float) -> PID:
        """The discrete PID block of this servo.

        Parameters
        ----------
        dt : float
            Sampling period [s].

        Returns
        -------
        PID
            The `twoinertia.blocks.PID` with this servo's gains and saturation.
        """
        return PID(self.K_p, self.K_i, self.K_d, dt, u_min=-self.T_max, u_max=self.T_max)


# --------------------------------------------------------------------------- entry points


def _setup(
    params: PlantParams, duration: float, dt: float, x0: Any, sensors: SensorConfig | None
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Validated run set-up: n, plant table and state, sensor coefficients and state."""
    check_type("params", params, PlantParams)
    if sensors is not None and not isinstance(sensors, SensorConfig):
        raise ParameterError(f"sensors must be a SensorConfig, got {type(sensors).__name__}")
    n = n_steps(duration, dt)
    limits.check_plant(params, dt=dt)
    sensors = sensors or _IDEAL
    return (
        n,
        plant_table(params, dt),
        initial_state(params, x0),
        sensors.coefficients(dt),
        sensors.initial_state(),
    )


def _as_builtin(controller: Any) -> Any:
    """A built-in compiled controller for ``controller``, or None for a Python callable."""
    if isinstance(controller, CompiledController):
        return controller
    ctl = sys.modules.get("control")
    if ctl is not None and isinstance(controller, ctl.LTI):
        return LinearController(controller)
    return None


@fill_doc(PLANT_DOCS)
def simulate_plant(
    params: PlantParams,
    controller: Callable[[int, float, Measurement], float] | Any,
    duration: float,
    dt: float = PAPER_DT,
    *,
    T_Lm: Any = None,
    d_L: Any = None,
    x0: tuple[float, float, float, float] | None = None,
    sensors: SensorConfig | None = None,
    servo: LoadServo | None = None,
    delay: bool = False,
    T_M_add: Any = None,
    torque_gain: float = 1.0,
    fault: Fault | None = None,
) -> Trace:
    """Run the plant under a controller and log it at ``t_k = k dt``.

    The exact backlash plant of `twoinertia.plant` is advanced over each period
    with its inputs held; one sample's order (measure, command, apply, log,
    advance) is in the module docstring. A built-in controller or python-control
    system runs the whole loop compiled; a Python callable is called once per
    sample and gives the same trace for the same control law.

    Parameters
    ----------
    params : PlantParams
        The plant.
    controller : callable, built-in controller or python-control system
        ``controller(k, t, y) -> T_M`` [N m] with ``y`` a `Measurement`; a
        built-in (`TorqueInput`, `VelocityPI`, `LinearController`,
        `JointTorqueControl`; runs fully compiled); or a discrete
        python-control ``StateSpace``/``TransferFunction`` (see `LinearController`).
    duration : float
        Run length [s]; a whole number of periods.
    dt : float
        Sampling period [s] (default 0.5 ms, 2 kHz).
    T_Lm, d_L : None, float, array of length n or callable ``f(t)``
        Load-side motor torque and load disturbance [N m], sampled at ``t_k``.
    {{x0}}
    sensors : SensorConfig, optional
        Encoders and velocity estimation (default ideal).
    servo : LoadServo, optional
        Load-side PID position servo added to ``T_Lm`` (built-in controllers only).
    delay : bool
        One-sample computation delay: the command computed at ``t_k`` is
        applied from ``t_{k+1}`` (zero before).
    T_M_add : None, float, array or callable, optional
        Torque added to the applied motor torque [N m] (current noise, excitation).
    torque_gain : float
        Factor between the command and the torque the motor produces (a
        torque-constant error; 1 = exact), applied before ``T_M_add``.
    fault : Fault, optional
        A sensor fault applied to what the controller measures
        (`twoinertia.faults`; built-in controllers only).

    Returns
    -------
    Trace
        The logged samples (``T_M`` is the torque applied to the plant).

    Raises
    ------
    SimulationError
        If the controller returns NaN/inf, the state diverges, or contacts
        chatter; or if the supervisor of a `JointTorqueControl` stops the
        drive before ``fault`` starts (or with no fault injected): the loop
        itself misbehaved.
    """
    n, tab, xs, sc, ss = _setup(params, duration, dt, x0, sensors)
    u_Lm = input_array("T_Lm", T_Lm, n, dt)
    u_dL = input_array("d_L", d_L, n, dt)
    u_add = input_array("T_M_add", T_M_add, n, dt)
    gain = check_finite("torque_gain", torque_gain)
    log = np.empty((N_LOG, n))
    builtin = _as_builtin(controller)
    if fault is not None and not isinstance(fault, Fault):
        raise ParameterError(f"fault must be a twoinertia.faults.Fault, got {type(fault).__name__}")
    if builtin is not None:
        run = builtin.compiled(n, dt)
        if fault is None:
            fault_coef = np.zeros(FAULT_N_COEF)
        else:
            fault_coef = fault.coefficients(dt, n, float(sc[0]))
        if servo is not None:
            check_type("servo", servo, LoadServo)
            pid = servo.pid(dt)
            servo_coef, servo_state = np.asarray(pid.coef), pid.initial_state()
            theta_ref = input_array("theta_L_ref", servo.theta_L_ref, n, dt)
        else:
            servo_coef, servo_state, theta_ref = np.zeros(PID.N_COEF), np.zeros(4), u_Lm
        extra = np.empty((len(run.extra), n))
        status, k, events = _run(
            run.kind,
            tab,
            xs,
            sc,
            ss,
            np.empty(4),
            run.coef,
            run.state,
            run.ref,
            u_Lm,
            u_dL,
            u_add,
            servo_coef,
            servo_state,
            servo is not None,
            theta_ref,
            bool(delay),
            gain,
            fault_coef,
            Fault.initial_state(),
            np.empty(4),
            log,
            extra,
        )
        raise_for_status(status, k, dt, type(builtin).__name__, xs)
        logged = {name: extra[i] for i, name in enumerate(run.extra)}
        if run.kind == FIG7:
            _raise_for_trip(logged["fault_code"], dt, None if fault is None else fault_coef[1])
        return Trace.from_log(log, dt, events, logged)
    if not callable(controller):
        raise ParameterError(
            "controller must be a callable controller(k, t, y) -> T_M, a built-in compiled "
            f"controller or a python-control system, got {type(controller).__name__}"
        )
    if servo is not None or fault is not None:
        raise ParameterError(
            "servo and fault are supported with built-in controllers only; add the load-side "
            "command through T_Lm, or use a built-in controller"
        )
    y = np.empty(4)
    sense(sc, ss, xs, y)
    T_Lm_k, d_L_k, add_k = u_Lm.tolist(), u_dL.tolist(), u_add.tolist()
    hold = np.zeros(1)
    events = 0
    for k in range(n):
        t = k * dt
        out = controller(k, t, Measurement(*y.tolist()))
        if type(out) is not float and not _is_real(out):
            raise SimulationError(
                f"controller output at step {k} (t = {t:.6g} s) is not a number "
                f"(need a real number in N m), got {type(out).__name__} {out!r}"
            )
        r = _external_step(
            tab,
            xs,
            sc,
            ss,
            y,
            log,
            k,
            float(out),
            hold,
            bool(delay),
            gain,
            add_k[k],
            T_Lm_k[k],
            d_L_k[k],
        )
        if r < 0:
            raise_for_status(-r, k, dt, state=xs)
        events += r
    return Trace.from_log(log, dt, events)


def simulate(
    params: PlantParams,
    design: ControllerDesign,
    T_ref: Any,
    duration: float,
    *,
    servo: LoadServo | None = None,
    d_L: Any = None,
    sensors: SensorConfig | None = None,
    delay: bool | None = None,
    T_M_noise: Any = None,
    x0: tuple[float, float, float, float] | None = None,
    torque_gain: float = 1.0,
    fault: Fault | None = None,
) -> Trace:
    """Closed-loop run of the Fig. 7 controller on the plant, fully compiled.

    `simulate_plant` with `JointTorqueControl(design, T_ref)` at ``design.dt``.
    The controller runs supervised (`twoinertia.controller.supervised_step`);
    with encoders in ``sensors`` its supervisor assumes their resolution.

    Parameters
    ----------
    params : PlantParams
        The true plant (the design holds the nominal one).
    design : ControllerDesign
        The controller; its ``dt`` is the sampling period.
    T_ref : float, array or callable f(t)
        Joint-torque reference T_s* [N m] (JTC), or load-side torque
        reference T_L* (LTC), sampled at ``t_k``.
    duration : float
        Run length [s].
    servo : LoadServo, optional
        Load-side PID position servo driving ``T_Lm``; None = load free.
    d_L : float, array or callable, optional
        Load-side disturbance [N m].
    sensors : SensorConfig, optional
        What the controller measures (default ideal).
    delay : bool, optional
        One-sample computation delay (the command computed at t_k is applied
        from t_{k+1}); default ``design.delay``, the delay the controller is
        aligned for.
    T_M_noise : array of length n, optional
        Added to the applied motor torque [N m].
    x0 : 4-tuple, optional
        Initial plant state (default at rest, middle of the dead zone).
    torque_gain : float
        Torque-constant error of the motor (see `simulate_plant`).
    fault : Fault, optional
        A sensor fault injected into what the controller measures (`twoinertia.faults`).

    Returns
    -------
    Trace
        With ``extra`` signals: T_s_hat, d_L_hat, T_s_ref, omega_M_ref, dw_ff,
        dw_fb, T_M_cmd (command before delay/noise), T_ref, fault_code.

    Raises
    ------
    SimulationError
        As `simulate_plant` (a supervisor trip that no injected fault explains included).
    """
    check_type("design", design, ControllerDesign)
    bits = sensors.encoder_bits if isinstance(sensors, SensorConfig) else None
    if bits is not None and bits != design.supervisor.encoder_bits:
        design = design.replace(supervisor=design.supervisor.replace(encoder_bits=bits))
    return simulate_plant(
        params,
        JointTorqueControl(design, T_ref),
        duration,
        design.dt,
        d_L=d_L,
        x0=x0,
        sensors=sensors,
        servo=servo,
        delay=design.delay if delay is None else delay,
        T_M_add=T_M_noise,
        torque_gain=torque_gain,
        fault=fault,
    )


# --------------------------------------------------------------------------- python-control


@fill_doc(PLANT_DOCS)
def plant_x0(
    params: PlantParams, x0: tuple[float, float, float, float] | None = None
) -> np.ndarray:
    """Initial state of `plant_iosystem`.

    The first five entries of `twoinertia.plant.initial_state` (the engine's
    scratch entries are not states of the I/O system), for
    ``control.input_output_response(sys, T, U, X0=plant_x0(params, x0))``.

    Parameters
    ----------
    params : PlantParams
        The plant (its backlash decides the initial contact location).
    {{x0}}

    Returns
    -------
    numpy.ndarray
        ``[theta_M, theta_L, omega_M, omega_L, location]``.

    Raises
    ------
    ParameterError
        If ``x0`` is not 4 finite numbers.
    """
    return np.array(initial_state(params, x0)[:5])


@fill_doc(PLANT_DOCS)
def plant_iosystem(params: PlantParams, dt: float = PAPER_DT, *, name: str = "plant") -> Any:
    """The exact backlash plant as a discrete python-control ``NonlinearIOSystem``.

    One update is one period of the exact event-located propagation
    (`twoinertia.plant.plant_advance`) with the inputs held, so
    ``control.interconnect`` and ``control.input_output_response`` simulate
    the same plant as `simulate_plant` (slower: Python calls per sample).

    Parameters
    ----------
    {{params_dt}}
    name : str
        System name in interconnections.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``T_M``, ``T_ext`` (= ``T_Lm - d_L``) [N m]; outputs ``theta_M``,
        ``theta_L`` [rad], ``omega_M``, ``omega_L`` [rad/s], ``T_s`` [N m];
        states the four of `twoinertia.model` plus the contact location (an
        integer code; start from `plant_x0`).
    """
    import control

    tab = plant_table(params, dt)
    work = initial_state(params)

    def _load(x: np.ndarray) -> np.ndarray:
        work[:5] = x[:5]
        return work

    def update(t: float, x: np.ndarray, u: np.ndarray, p: Any) -> np.ndarray:
        xs = _load(x)
        if plant_advance(tab, xs, float(u[0]), float(u[1])) < 0:
            raise SimulationError(f"contact chatter at t = {t:.6g} s; add c_contact or reduce dt")
        return xs[:5].copy()

    def output(t: float, x: np.ndarray, u: np.ndarray, p: Any) -> np.ndarray:
        xs = _load(x)
        return np.array([xs[0], xs[1], xs[2], xs[3], joint_torque(tab, xs)])

    return control.NonlinearIOSystem(
        update,
        output,
        inputs=["T_M", "T_ext"],
        outputs=["theta_M", "theta_L", "omega_M", "omega_L", "T_s"],
        states=["theta_M", "theta_L", "omega_M", "omega_L", "location"],
        dt=dt,
        name=name,
    )
