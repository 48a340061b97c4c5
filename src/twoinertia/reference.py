"""Slow, high-accuracy reference simulator of the sampled-data two-inertia loop.

This module exists to validate the compiled simulator; it deliberately shares
no code with `twoinertia.plant` or `twoinertia.engine` (only the parameter
dataclass). Between samples the plant is integrated with
`scipy.integrate.solve_ivp` to tight tolerances, and every switch of the
backlash law is located as a terminal event and the integration restarted
there, so that within each integration segment the right-hand side is linear
(smooth) and the solver's error estimate is valid.

Timing convention (BENCH-A)
---------------------------
At each sample instant ``t_k = k*dt`` (``k = 0 .. n-1``, ``n = round(duration/dt)``):

1. the state is measured exactly (no sensor model, no quantisation);
2. the controller is called, ``T_M,k = controller(k, t_k, y_k)``, with no
   computation delay;
3. the logged row k holds the state at ``t_k``, ``T_s(t_k)`` and ``T_M,k``;
4. ``T_M,k``, ``T_Lm(t_k)`` and ``d_L(t_k)`` are held constant (zero-order
   hold) over ``[t_k, t_k + dt)`` while the plant is integrated to ``t_{k+1}``.

Solver choice
-------------
``DOP853`` (explicit Runge-Kutta of order 8 with a 7th-order dense output).
Between switches the plant is linear and not stiff: its fastest mode is the
69 Hz resonance (``|lambda| ~ 434 1/s``, ``|lambda|*dt ~ 0.2``) and the viscous
time constants are ~0.1 s, so an implicit method (``Radau``, order 5, one LU
per step) buys nothing and costs more per digit. At ``rtol=1e-11`` a high
order pays off, and the 7th-order dense output locates events to about the
same accuracy as the steps themselves.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from twoinertia.params import PAPER_DT, ParameterError, PlantParams

__all__ = ["Measurement", "simulate_plant_reference", "MODE_FREE", "MODE_PLUS", "MODE_MINUS"]

MODE_FREE = 0
"""Backlash mode: no shaft torque (in the gap, or in contact with the clipped force at 0)."""
MODE_PLUS = 1
"""Backlash mode: contact on the ``dtheta > eps`` side, shaft torque pushing (> 0)."""
MODE_MINUS = -1
"""Backlash mode: contact on the ``dtheta < -eps`` side, shaft torque pushing (< 0)."""

_KEYS = ("t", "theta_M", "theta_L", "omega_M", "omega_L", "T_s", "T_M", "T_Lm", "d_L")
_METHOD = "DOP853"
# A restart closer than this (relative to |t|) to the end of a control period
# is skipped: the state can move by at most |dx/dt| * 4 ulp(t) over the rest.
_TIME_ULPS = 4.0
# Safeguard against a chattering loop of events inside one control period.
_MAX_EVENTS_PER_PERIOD = 1000


@dataclass(frozen=True, slots=True)
class Measurement:
    """The exact plant state at a sample instant, as handed to the controller.

    Attributes
    ----------
    theta_M, theta_L : float
        Motor- and load-side angles [rad].
    omega_M, omega_L : float
        Motor- and load-side velocities [rad/s].
    """

    theta_M: float
    theta_L: float
    omega_M: float
    omega_L: float


InputSpec = None | float | np.ndarray | Callable[[float], float]


def _input_sampler(name: str, value: Any, n: int) -> Callable[[int, float], float]:
    """Turn ``None`` / float / array of length ``n`` / ``f(t)`` into ``u(k, t_k)``."""
    if value is None:
        return lambda k, t: 0.0
    if callable(value):
        return lambda k, t: float(value(t))
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        c = float(arr)
        if not math.isfinite(c):
            raise ParameterError(f"{name} must be finite, got {c!r}")
        return lambda k, t: c
    if arr.shape != (n,):
        raise ParameterError(
            f"{name}: an array input must have shape ({n},) (one value per step), got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise ParameterError(f"{name}[{bad}] is not finite ({arr[bad]!r})")
    values = arr.tolist()
    return lambda k, t: values[k]


def _dead_zone(x: float, eps: float) -> float:
    if x > eps:
        return x - eps
    if x < -eps:
        return x + eps
    return 0.0


def _shaft_torque(p: PlantParams, dtheta: float, domega: float) -> float:
    """Shaft torque by the law itself (used for logging, independent of the mode)."""
    ts = p.K * _dead_zone(dtheta, p.eps)
    if p.c_contact > 0.0:
        if dtheta > p.eps:
            ts = max(ts + p.c_contact * domega, 0.0)
        elif dtheta < -p.eps:
            ts = min(ts + p.c_contact * domega, 0.0)
    return ts


class _Plant:
    """Mode-wise linear right-hand sides and the event functions that end each mode.

    In mode m the shaft torque is ``T_s = k_m*(dtheta - off_m) + c_m*domega``
    with no clipping; the events guarantee the state stays (to within the
    event tolerance) where that expression equals the backlash law.

    The switching functions, in angle units, are
    ``g_plus = min(dtheta - eps, dtheta - eps + (c/K) domega)`` (> 0 iff the
    plus-side contact pushes) and
    ``g_minus = max(dtheta + eps, dtheta + eps + (c/K) domega)`` (< 0 iff the
    minus-side contact pushes). Both are continuous, so a sign change over a
    step brackets the switch for the root finder.
    """

    def __init__(self, p: PlantParams) -> None:
        self.p = p
        J_M, J_L, D_M, D_L, K, eps, c = p.J_M, p.J_L, p.D_M, p.D_L, p.K, p.eps, p.c_contact
        self.tau = c / K  # [s]: damping-to-stiffness ratio in g_plus / g_minus

        def make_rhs(k_s: float, off: float, c_s: float) -> Callable[..., list[float]]:
            def rhs(t: float, x: np.ndarray, u_M: float, u_L: float) -> list[float]:
                th_M, th_L, w_M, w_L = x.tolist()
                ts = k_s * (th_M - th_L - off) + c_s * (w_M - w_L)
                return [w_M, w_L, (u_M - D_M * w_M - ts) / J_M, (ts - D_L * w_L + u_L) / J_L]

            return rhs

        self.rhs = {
            MODE_FREE: make_rhs(0.0, 0.0, 0.0),
            MODE_PLUS: make_rhs(K, eps, c),
            MODE_MINUS: make_rhs(K, -eps, c),
        }
        tau = self.tau

        def g_plus(t: float, x: np.ndarray, u_M: float, u_L: float) -> float:
            a = x[0] - x[1] - eps
            return min(a, a + tau * (x[2] - x[3])) if tau > 0.0 else a

        def g_minus(t: float, x: np.ndarray, u_M: float, u_L: float) -> float:
            a = x[0] - x[1] + eps
            return max(a, a + tau * (x[2] - x[3])) if tau > 0.0 else a

        def event(fun: Callable[..., float], direction: float) -> Callable[..., float]:
            def ev(t: float, x: np.ndarray, u_M: float, u_L: float) -> float:
                return fun(t, x, u_M, u_L)

            ev.terminal = True  # type: ignore[attr-defined]
            ev.direction = direction  # type: ignore[attr-defined]
            return ev

        self.g_plus = g_plus
        self.g_minus = g_minus
        # (event function, mode it leads to as a first guess)
        self.events = {
            MODE_FREE: [event(g_plus, +1.0), event(g_minus, -1.0)],
            MODE_PLUS: [event(g_plus, -1.0)],
            MODE_MINUS: [event(g_minus, +1.0)],
        }

    def _tol(self, t: float, x: np.ndarray) -> float:
        """Width [rad] within which a state counts as on a switching surface.

        A located event leaves ``|g|`` at about ``|dg/dt| * 4 ulp(t)`` (brentq's
        tolerance in time) plus rounding of ``theta_M - theta_L``.
        """
        th_M, th_L, w_M, w_L = x.tolist()
        scale = abs(th_M) + abs(th_L) + self.p.eps + (abs(w_M) + abs(w_L)) * (1.0 + abs(t))
        return 256.0 * np.finfo(float).eps * scale

    def _free_relative_acceleration(self, x: np.ndarray, u_M: float, u_L: float) -> float:
        p = self.p
        _, _, w_M, w_L = x.tolist()
        return (u_M - p.D_M * w_M) / p.J_M - (u_L - p.D_L * w_L) / p.J_L

    def _active(self, side: int, t: float, x: np.ndarray, u_M: float, u_L: float) -> bool:
        """Does the contact on ``side`` push at (or just after) this state?

        Off the surface the sign of g decides; on it (within `_tol`) the sign
        of dg/dt, and of the relative acceleration at a grazing contact. On
        the surface the shaft torque is 0 in both adjacent modes, so the free
        relative acceleration is the right one to use.
        """
        g = self.g_plus(t, x, u_M, u_L) if side > 0 else self.g_minus(t, x, u_M, u_L)
        if abs(g) > self._tol(t, x):
            return g > 0.0 if side > 0 else g < 0.0
        dw = float(x[2] - x[3])
        a_rel = self._free_relative_acceleration(x, u_M, u_L)
        # Which branch of the min/max binds decides the derivative of g.
        rate = dw if (dw > 0.0) == (side > 0) or self.tau == 0.0 else dw + self.tau * a_rel
        if rate == 0.0:
            rate = a_rel
        return rate > 0.0 if side > 0 else rate < 0.0

    def initial_mode(self, t: float, x: np.ndarray, u_M: float, u_L: float) -> int:
        if self._active(+1, t, x, u_M, u_L):
            return MODE_PLUS
        if self._active(-1, t, x, u_M, u_L):
            return MODE_MINUS
        return MODE_FREE

    def next_mode(self, mode: int, t: float, x: np.ndarray, u_M: float, u_L: float) -> int:
        """Mode after a terminal event fired in ``mode`` (the mode always changes).

        Leaving a contact goes to the gap, or straight to the opposite contact
        when the gap is closed (``eps = 0``) and the motion carries through.
        """
        if mode == MODE_PLUS:
            return MODE_MINUS if self._active(-1, t, x, u_M, u_L) else MODE_FREE
        if mode == MODE_MINUS:
            return MODE_PLUS if self._active(+1, t, x, u_M, u_L) else MODE_FREE
        raise AssertionError("next_mode from MODE_FREE is decided by the event that fired")


def simulate_plant_reference(
    params: PlantParams,
    controller: Callable[[int, float, Measurement], float],
    duration: float,
    dt: float = PAPER_DT,
    *,
    T_Lm: InputSpec = None,
    d_L: InputSpec = None,
    x0: Any = None,
    rtol: float = 1e-11,
    atol: float = 1e-13,
    return_events: bool = False,
) -> dict[str, np.ndarray]:
    """Simulate the sampled-data loop with event-located backlash switches.

    Parameters
    ----------
    params : PlantParams
        Plant: ``J_M``, ``J_L`` [kg m^2], ``D_M``, ``D_L`` [N m s/rad], ``K``
        [N m/rad], ``eps`` [rad] (dead-zone half-width), ``c_contact`` [N m s/rad].
    controller : callable
        ``controller(k, t_k, y) -> T_M`` [N m], called once per sample with
        ``y`` a `Measurement` of the exact state at ``t_k`` [s]. Any internal
        state (integrators) belongs to the callable.
    duration : float
        Simulated time [s]; ``n = round(duration/dt)`` samples are logged.
    dt : float
        Sampling period of the controller [s] (zero-order hold on its output).
    T_Lm, d_L : None, float, array of shape (n,), or callable ``f(t)``
        Load-side motor torque and load disturbance [N m], sampled at ``t_k``
        and held over ``[t_k, t_k + dt)``. ``None`` means 0.
    x0 : sequence of 4 floats, optional
        ``(theta_M, theta_L, omega_M, omega_L)`` at ``t = 0`` [rad, rad/s];
        default zeros (the middle of the dead zone).
    rtol, atol : float
        Tolerances passed to `scipy.integrate.solve_ivp` (DOP853).
    return_events : bool
        Also return, for every located switch, ``t_event`` [s],
        ``dtheta_event`` [rad], ``domega_event`` [rad/s] (``omega_M - omega_L``)
        and ``mode_event`` (the mode entered: -1, 0, +1).

    Returns
    -------
    dict of numpy arrays of shape (n,)
        ``t, theta_M, theta_L, omega_M, omega_L, T_s, T_M, T_Lm, d_L`` at the
        sample instants ``t_k = k*dt``, each row logged before the plant is
        advanced (``T_M[k]`` is the torque held over ``[t_k, t_k + dt)``).

    Raises
    ------
    ParameterError
        Bad arguments, or a non-finite controller output or input (the message
        names the step and the time).
    RuntimeError
        The integrator failed, or more than 1000 switches in one period.

    Notes
    -----
    Plant (paper Fig. 3 with the load-side inputs of the bench)::

        J_M dw_M/dt = T_M - D_M w_M - T_s
        J_L dw_L/dt = T_s - D_L w_L + T_Lm - d_L
        T_s = K dz(theta_M - theta_L)
        dz(x) = x - eps (x > eps), 0 (|x| <= eps), x + eps (x < -eps)

    With ``c_contact = c > 0`` the contact torque is
    ``K dz + c (w_M - w_L)`` clipped to never pull (Modelica ElastoBacklash);
    the instants where the clipped torque reaches zero are events too.

    Each segment between switches is integrated with the law of one mode
    (free, plus contact, minus contact), so the right-hand side is linear in
    the segment. A limitation shared by all event-detecting integrators: a
    contact that is entered and left again within one internal step (a graze
    shorter than the step, ~0.1 ms here) is not detected.
    """
    if not isinstance(params, PlantParams):
        raise TypeError(f"params must be a PlantParams, got {type(params).__name__}")
    if not callable(controller):
        raise TypeError("controller must be callable as controller(k, t, y) -> T_M")
    for name, v in (("duration", duration), ("dt", dt), ("rtol", rtol), ("atol", atol)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be a finite number > 0, got {v!r}")
    n = round(duration / dt)
    if n < 1:
        raise ParameterError(
            f"duration={duration!r} s is shorter than one sample period dt={dt!r} s"
        )
    if x0 is None:
        x = np.zeros(4)
    else:
        x = np.array(x0, dtype=float).reshape(-1)
        if x.shape != (4,) or not np.all(np.isfinite(x)):
            raise ParameterError(
                f"x0 must be 4 finite floats (theta_M, theta_L, omega_M, omega_L), got {x0!r}"
            )
    sample_TLm = _input_sampler("T_Lm", T_Lm, n)
    sample_dL = _input_sampler("d_L", d_L, n)

    plant = _Plant(params)
    out = {key: np.empty(n) for key in _KEYS}
    ev_t: list[float] = []
    ev_dth: list[float] = []
    ev_mode: list[int] = []
    ev_dw: list[float] = []
    mode: int | None = None
    time_ulp = _TIME_ULPS * np.finfo(float).eps

    for k in range(n):
        t_k = k * dt
        t_next = (k + 1) * dt
        th_M, th_L, w_M, w_L = x.tolist()
        y = Measurement(th_M, th_L, w_M, w_L)
        u = controller(k, t_k, y)
        try:
            T_M = float(u)
        except (TypeError, ValueError):
            raise ParameterError(
                f"controller returned {u!r} at step k={k} (t={t_k!r} s); expected a float"
            ) from None
        if not math.isfinite(T_M):
            raise ParameterError(
                f"controller returned non-finite T_M={T_M!r} at step k={k} (t={t_k!r} s)"
            )
        tlm = sample_TLm(k, t_k)
        dl = sample_dL(k, t_k)
        if not (math.isfinite(tlm) and math.isfinite(dl)):
            raise ParameterError(
                f"non-finite load input T_Lm={tlm!r}, d_L={dl!r} at step k={k} (t={t_k!r} s)"
            )
        out["t"][k] = t_k
        out["theta_M"][k] = th_M
        out["theta_L"][k] = th_L
        out["omega_M"][k] = w_M
        out["omega_L"][k] = w_L
        out["T_s"][k] = _shaft_torque(params, th_M - th_L, w_M - w_L)
        out["T_M"][k] = T_M
        out["T_Lm"][k] = tlm
        out["d_L"][k] = dl

        args = (T_M, tlm - dl)
        if mode is None:
            mode = plant.initial_mode(t_k, x, *args)
        t = t_k
        for _ in range(_MAX_EVENTS_PER_PERIOD):
            if t_next - t <= time_ulp * max(1.0, abs(t_next)):
                break
            sol = solve_ivp(
                plant.rhs[mode],
                (t, t_next),
                x,
                method=_METHOD,
                rtol=rtol,
                atol=atol,
                events=plant.events[mode],
                args=args,
            )
            if sol.status == -1:
                raise RuntimeError(f"solve_ivp failed in step k={k} (t={t!r} s): {sol.message}")
            t = float(sol.t[-1])
            x = sol.y[:, -1].copy()
            if sol.status == 0:
                break
            fired = [i for i, te in enumerate(sol.t_events) if te.size]
            if mode == MODE_FREE:
                # events[MODE_FREE] = [g_plus rising, g_minus falling]
                mode = MODE_PLUS if fired[0] == 0 else MODE_MINUS
            else:
                mode = plant.next_mode(mode, t, x, *args)
            if return_events:
                ev_t.append(t)
                ev_dth.append(float(x[0] - x[1]))
                ev_mode.append(mode)
                ev_dw.append(float(x[2] - x[3]))
        else:
            raise RuntimeError(
                f"more than {_MAX_EVENTS_PER_PERIOD} backlash switches in step k={k} (t={t_k!r} s)"
            )

    if return_events:
        out["t_event"] = np.array(ev_t)
        out["dtheta_event"] = np.array(ev_dth)
        out["mode_event"] = np.array(ev_mode, dtype=int)
        out["domega_event"] = np.array(ev_dw)
    return out
