"""Sampled-data runs of the plant under a controller.

`simulate_plant` drives the exact plant of `twoinertia.plant` with either a
plain Python callable ``controller(k, t, y) -> T_M`` or a compiled built-in
controller (`twoinertia.plant_controllers`). Both paths log and advance the
plant with the same compiled kernel, `log_and_advance`, so they produce the
same trace for the same control law. The timing convention is the one
documented in `twoinertia.plant`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from twoinertia._jit import kernel
from twoinertia.params import ParameterError, PlantParams, check_positive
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
]

# Columns of the compiled log.
_COLS = ("theta_M", "theta_L", "omega_M", "omega_L", "T_s", "T_M", "T_Lm", "d_L")
N_LOG = len(_COLS)
OK, BAD_INPUT, ZENO, BAD_STATE = 0, 1, 2, 3


class SimulationError(RuntimeError):
    """A run could not continue (non-finite controller output, diverging state, chatter)."""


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
        """Build from the compiled log array of shape (8, n) (rows become the arrays)."""
        n = log.shape[1]
        cols = {name: log[i] for i, name in enumerate(_COLS)}
        return cls(t=np.arange(n) * dt, dt=dt, events=events, extra=extra or {}, **cols)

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
        out = np.array([float(value(tk)) for tk in t])
    elif np.isscalar(value):
        out = np.full(n, float(value))
    else:
        out = np.asarray(value, dtype=float)
        if out.shape != (n,):
            raise ParameterError(f"{name} must have length n_steps = {n}, got shape {out.shape}")
    bad = np.flatnonzero(~np.isfinite(out))
    if bad.size:
        k = int(bad[0])
        raise ParameterError(f"{name} is not finite at step {k} (t = {k * dt:g} s): {out[k]!r}")
    return out


@kernel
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
        built-in from `twoinertia.plant_controllers` (runs fully compiled).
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
    if not isinstance(params, PlantParams):
        raise ParameterError(f"params must be a PlantParams, got {type(params).__name__}")
    n = n_steps(duration, dt)
    tab = plant_table(params, dt)
    xs = initial_state(params, x0)
    sensors = sensors or SensorConfig()
    sc, ss = sensors.coefficients(dt), sensors.initial_state()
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
    events = 0
    for k in range(n):
        t = k * dt
        sense(sc, ss, xs, y)
        try:
            T_M = float(controller(k, t, Measurement(*y.tolist())))
        except (TypeError, ValueError) as exc:
            raise SimulationError(
                f"controller output at step {k} (t = {t:.6g} s) is not a number: {exc}"
            ) from None
        r = log_and_advance(tab, xs, log, k, T_M, u_Lm[k], u_dL[k])
        if r < 0:
            raise_for_status(-r, k, dt)
        events += r
    return Trace.from_log(log, dt, events)
