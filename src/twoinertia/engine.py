"""Sampled-data runs of the plant under a controller.

`simulate_plant` drives the exact plant of `twoinertia.plant` with either a
plain Python callable ``controller(k, t, y) -> T_M`` or a compiled built-in
controller (`VelocityPI`, `TorqueInput`). Both paths log and advance the
plant with the same compiled kernel, `log_and_advance`, so they produce the
same trace for the same control law. The timing convention is the one
documented in `twoinertia.plant`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from twoinertia._jit import kernel, kernel_inline
from twoinertia.blocks import PID, pid_step
from twoinertia.controller import OUT, ControllerDesign, controller_step
from twoinertia.errors import ParameterError, SimulationError
from twoinertia.params import PlantParams, check_finite, check_positive
from twoinertia.plant import initial_state, joint_torque, plant_advance, plant_table
from twoinertia.sensors import SensorConfig, sense

__all__ = [
    "Measurement",
    "SimulationError",
    "Trace",
    "simulate_plant",
    "log_and_advance",
    "input_array",
    "n_steps",
    "LoadServo",
    "simulate",
    "VelocityPI",
    "TorqueInput",
]

# Columns of the compiled log.
_COLS = ("theta_M", "theta_L", "omega_M", "omega_L", "T_s", "T_M", "T_Lm", "d_L")
N_LOG = len(_COLS)
OK, BAD_INPUT, ZENO, BAD_STATE = 0, 1, 2, 3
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
        cols = {name: log[i] for i, name in enumerate(_COLS)}
        t = _sample_times(log.shape[1], dt)
        return cls(t=t, dt=dt, events=events, extra=extra or {}, **cols)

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
    return n


def input_array(name: str, value: Any, n: int, dt: float) -> np.ndarray:
    """Sample an input given as None (zero), a number, a length-n array or ``f(t)`` at ``t_k``."""
    if value is None:
        return np.zeros(n)
    if callable(value):
        t = np.arange(n) * dt
        samples = [value(tk) for tk in t]
        for k, v in enumerate(samples):
            if not _is_real(v):
                raise ParameterError(
                    f"{name}(t) must return a real number [N m]; at step {k} "
                    f"(t = {k * dt:g} s) it returned {type(v).__name__} {v!r}"
                )
        out = np.array(samples, dtype=float)
    elif np.isscalar(value):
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
    bad = np.flatnonzero(~np.isfinite(out))
    if bad.size:
        k = int(bad[0])
        raise ParameterError(f"{name} is not finite at step {k} (t = {k * dt:g} s): {out[k]!r}")
    return out


@kernel_inline
def log_and_advance(tab, xs, log, k, T_M, T_Lm, d_L):
    """Log row ``k`` (state at ``t_k`` and the inputs), then advance over one period.

    Returns the number of located mode switches (>= 0), or minus a status
    code: -BAD_INPUT (non-finite T_M), -ZENO, -BAD_STATE.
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
    if not (
        math.isfinite(xs[0])
        and math.isfinite(xs[1])
        and math.isfinite(xs[2])
        and math.isfinite(xs[3])
    ):
        return -BAD_STATE
    return ev


def _is_real(v: Any) -> bool:
    """A real number that is not a bool or a string."""
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


@kernel
def _callable_step(tab, xs, sc, ss, y, log, k, T_M, T_Lm, d_L):
    """Python-callable path, one dispatch per sample: log, advance, measure the next sample."""
    r = log_and_advance(tab, xs, log, k, T_M, T_Lm, d_L)
    if r >= 0:
        sense(sc, ss, xs, y)
    return r


def raise_for_status(status: int, k: int, dt: float, what: str = "controller") -> None:
    """Turn a kernel status code into a `SimulationError` naming the step and time."""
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
        msg = f"the plant state diverged at step {k} (t = {t:.6g} s); the loop is unstable"
    raise SimulationError(msg)


def _setup(
    params: PlantParams, duration: float, dt: float, x0: Any, sensors: SensorConfig | None
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Validated run set-up shared by both entry points: n, plant table and state, sensors."""
    if not isinstance(params, PlantParams):
        raise ParameterError(f"params must be a PlantParams, got {type(params).__name__}")
    n = n_steps(duration, dt)
    sensors = sensors or _IDEAL
    return (
        n,
        plant_table(params, dt),
        initial_state(params, x0),
        sensors.coefficients(dt),
        sensors.initial_state(),
    )


def simulate_plant(
    params: PlantParams,
    controller: Callable[[int, float, Measurement], float] | Any,
    duration: float,
    dt: float = 5e-4,
    *,
    T_Lm: Any = None,
    d_L: Any = None,
    x0: tuple[float, float, float, float] | None = None,
    sensors: SensorConfig | None = None,
) -> Trace:
    """Run the plant under a controller and log it at ``t_k = k dt``.

    Parameters
    ----------
    params : PlantParams
        The plant.
    controller : callable or compiled controller
        ``controller(k, t, y) -> T_M`` [N m] with ``y`` a `Measurement`, or a
        built-in (`VelocityPI`, `TorqueInput`; runs fully compiled).
    duration : float
        Run length [s]; a whole number of periods.
    dt : float
        Sampling period [s] (default 0.5 ms, 2 kHz).
    T_Lm, d_L : None, float, array of length n or callable ``f(t)``
        Load-side motor torque and load disturbance [N m], sampled at ``t_k``.
    x0 : 4-tuple, optional
        Initial ``(theta_M, theta_L, omega_M, omega_L)``; default at rest in
        the middle of the dead zone.
    sensors : SensorConfig, optional
        Encoders and velocity estimation (default ideal).

    Returns
    -------
    Trace
        The logged samples.

    Raises
    ------
    SimulationError
        If the controller returns NaN/inf, the state diverges, or contacts chatter.
    """
    n, tab, xs, sc, ss = _setup(params, duration, dt, x0, sensors)
    u_Lm = input_array("T_Lm", T_Lm, n, dt)
    u_dL = input_array("d_L", d_L, n, dt)
    log = np.empty((N_LOG, n))
    run = getattr(controller, "run_compiled", None)
    if run is not None:
        status, k, events = run(tab, xs, sc, ss, u_Lm, u_dL, log, dt)
        raise_for_status(status, k, dt, type(controller).__name__)
        return Trace.from_log(log, dt, events)
    if not callable(controller):
        raise ParameterError(
            "controller must be a callable controller(k, t, y) -> T_M or a built-in "
            f"compiled controller, got {type(controller).__name__}"
        )
    y = np.empty(4)
    sense(sc, ss, xs, y)
    T_Lm_k, d_L_k = u_Lm.tolist(), u_dL.tolist()
    events = 0
    for k in range(n):
        t = k * dt
        out = controller(k, t, Measurement(*y.tolist()))
        if type(out) is not float and not _is_real(out):
            raise SimulationError(
                f"controller output at step {k} (t = {t:.6g} s) is not a number "
                f"(need a real number in N m), got {type(out).__name__} {out!r}"
            )
        r = _callable_step(tab, xs, sc, ss, y, log, k, float(out), T_Lm_k[k], d_L_k[k])
        if r < 0:
            raise_for_status(-r, k, dt)
        events += r
    return Trace.from_log(log, dt, events)


# --------------------------------------------------------------------------- closed loop

EXTRA = ("T_s_hat", "d_L_hat", "T_s_ref", "omega_M_ref", "dw_ff", "dw_fb", "T_M_cmd", "T_ref")
_S_T_S_HAT, _S_D_L_HAT, _S_T_S_REF = OUT["T_s_hat"], OUT["d_L_hat"], OUT["T_s_ref"]
_S_W_REF, _S_DW_FF, _S_DW_FB = OUT["omega_M_ref"], OUT["dw_ff"], OUT["dw_fb"]


@kernel
def _run_closed_loop(
    tab,
    xs,
    sc,
    ss,
    y,
    coef,
    cs,
    servo_coef,
    servo_state,
    use_servo,
    theta_L_ref,
    T_ref,
    d_L,
    noise,
    delay,
    log,
    extra,
):
    events = 0
    T_hold = 0.0
    for k in range(log.shape[1]):
        sense(sc, ss, xs, y)
        T_Lm = 0.0
        if use_servo:
            T_Lm = pid_step(servo_coef, servo_state, theta_L_ref[k] - y[1], 0)
        T_cmd = controller_step(coef, cs, y[2], y[3], T_ref[k], T_Lm)
        if delay:
            T_apply = T_hold
            T_hold = T_cmd
        else:
            T_apply = T_cmd
        extra[0, k] = cs[_S_T_S_HAT]
        extra[1, k] = cs[_S_D_L_HAT]
        extra[2, k] = cs[_S_T_S_REF]
        extra[3, k] = cs[_S_W_REF]
        extra[4, k] = cs[_S_DW_FF]
        extra[5, k] = cs[_S_DW_FB]
        extra[6, k] = T_cmd
        extra[7, k] = T_ref[k]
        r = log_and_advance(tab, xs, log, k, T_apply + noise[k], T_Lm, d_L[k])
        if r < 0:
            return -r, k, events
        events += r
    return 0, log.shape[1], events


@dataclass(frozen=True)
class LoadServo:
    """Load-side PID position servo holding the load (paper Sections IV-A, V).

    ``T_Lm = PID(theta_L_ref - theta_L)``. Defaults: a 10 Hz, critically
    damped position loop on the nominal load inertia (``K_p = J_L w^2``,
    ``K_d = 2 J_L w``, ``K_i = K_p w / 10``), which holds the load against the
    joint torques of the paper's figures within a fraction of a radian.
    """

    K_p: float = 1.05e-3 * (2 * math.pi * 10.0) ** 2
    K_i: float = 1.05e-3 * (2 * math.pi * 10.0) ** 3 / 10.0
    K_d: float = 2.0 * 1.05e-3 * (2 * math.pi * 10.0)
    theta_L_ref: Any = 0.0
    T_max: float = math.inf

    def pid(self, dt: float) -> PID:
        """The discrete PID block at ``dt``."""
        return PID(self.K_p, self.K_i, self.K_d, dt, u_min=-self.T_max, u_max=self.T_max)


def simulate(
    params: PlantParams,
    design: ControllerDesign,
    T_ref: Any,
    duration: float,
    *,
    servo: LoadServo | None = None,
    d_L: Any = None,
    sensors: SensorConfig | None = None,
    delay: bool = False,
    T_M_noise: Any = None,
    x0: tuple[float, float, float, float] | None = None,
) -> Trace:
    """Closed-loop run of the Fig. 7 controller on the plant, fully compiled.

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
    delay : bool
        One-sample computation delay (the command computed at t_k is applied
        from t_{k+1}).
    T_M_noise : array of length n, optional
        Added to the applied motor torque [N m].
    x0 : 4-tuple, optional
        Initial plant state (default at rest, middle of the dead zone).

    Returns
    -------
    Trace
        With ``extra`` signals: T_s_hat, d_L_hat, T_s_ref, omega_M_ref, dw_ff,
        dw_fb, T_M_cmd (command before delay/noise), T_ref.
    """
    if not isinstance(design, ControllerDesign):
        raise ParameterError(f"design must be a ControllerDesign, got {type(design).__name__}")
    dt = design.dt
    n, tab, xs, sc, ss = _setup(params, duration, dt, x0, sensors)
    ref = input_array("T_ref", T_ref, n, dt)
    dist = input_array("d_L", d_L, n, dt)
    noise = input_array("T_M_noise", T_M_noise, n, dt)
    if servo is not None:
        pid = servo.pid(dt)
        servo_coef, servo_state = np.asarray(pid.coef), pid.initial_state()
        theta_ref = input_array("theta_L_ref", servo.theta_L_ref, n, dt)
    else:
        servo_coef, servo_state, theta_ref = np.zeros(9), np.zeros(4), np.zeros(n)
    log = np.empty((N_LOG, n))
    extra = np.empty((len(EXTRA), n))
    status, k, events = _run_closed_loop(
        tab,
        xs,
        sc,
        ss,
        np.empty(4),
        design.coef,
        design.initial_state(),
        servo_coef,
        servo_state,
        servo is not None,
        theta_ref,
        ref,
        dist,
        noise,
        bool(delay),
        log,
        extra,
    )
    raise_for_status(status, k, dt, "the closed loop")
    return Trace.from_log(log, dt, events, {name: extra[i] for i, name in enumerate(EXTRA)})


# --------------------------------------------------------------------------- built-in controllers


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
