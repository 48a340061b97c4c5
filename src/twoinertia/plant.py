"""Two-inertia plant with dead-zone backlash and its exact sampled-data propagation.

Dynamics (paper Fig. 3), state ``x = [theta_M, theta_L, omega_M, omega_L]``::

    J_M domega_M/dt = T_M - D_M omega_M - T_s
    J_L domega_L/dt = T_s - D_L omega_L + T_Lm - d_L
    T_s = K dz(theta_M - theta_L)                      (pure dead zone, the paper's model)

``dz`` is the dead zone of half-width ``eps`` (total play ``2 eps``). With
``PlantParams.c_contact > 0`` the contact law becomes Modelica's ElastoBacklash:
``T_s = K dz(dtheta) + c_contact domega`` in contact, clipped so that it never
pulls (``T_s >= 0`` for ``dtheta > eps``, ``T_s <= 0`` for ``dtheta < -eps``).

Timing convention (the one place it is defined; BENCH-A)
---------------------------------------------------------
Sample ``k`` is taken at ``t_k = k dt``. The measurement ``y_k = x(t_k)`` is
read *before* the plant is advanced; the inputs computed from it (``T_M,k``,
``T_Lm,k``, ``d_L,k``) are held constant (zero-order hold) over
``[t_k, t_k + dt)``; then the plant is advanced to ``t_{k+1}``. A logged row
``k`` therefore holds ``x(t_k)`` and the input applied from ``t_k`` on. A
one-sample computation delay, where modelled (the bench), is an explicit extra
register in the controller loop, not a change of this convention.

Exact propagation
-----------------
The right-hand side is affine in ``z = [x, T_M, T_ext, 1]`` (``T_ext = T_Lm - d_L``)
inside each of three contact modes (free, positive contact, negative contact),
so between mode switches ``x(t) = exp(M_m t) z``. The step over ``dt`` uses
precomputed matrix exponentials (scipy.linalg.expm) on the fast path; when a
guard (a linear function of ``z`` that must stay >= 0 in the current location)
may cross zero, the step is redone on the slow path: the degree-`TAYLOR_ORDER`
Taylor polynomial of ``exp(M_m t) z`` (remainder below 1e-18 relative: every
substep has ``rho(M_m) h <= 0.5`` and the order is chosen for it) gives the
guard as a polynomial in ``t``, the first
crossing is located by safeguarded Newton, the state is switched and the rest of
the step is propagated the same way. Separation and re-contact inside one sample
are handled, any number of times (up to `MAX_EVENTS_PER_STEP`).

All compiled kernels take the plant table ``tab`` (built by `plant_table`) as an
argument, so numba's on-disk cache (``cache=True``) serves every parameter set.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
import scipy.linalg

from twoinertia import model
from twoinertia._jit import kernel, kernel_inline
from twoinertia.params import ParameterError, PlantParams, check_positive

__all__ = [
    "FREE",
    "POS",
    "NEG",
    "TAYLOR_ORDER",
    "MAX_EVENTS_PER_STEP",
    "STATE_SIZE",
    "mode_matrices",
    "plant_table",
    "PlantTables",
    "plant_tables",
    "initial_state",
    "plant_advance",
    "joint_torque",
]

# Dynamic modes (rows of the dynamics tables).
FREE, POS, NEG = 0, 1, 2
# Locations: mode plus which guards are watched.
LOC_FREE_IN, LOC_POS, LOC_NEG, LOC_FREE_OUT_POS, LOC_FREE_OUT_NEG = 0, 1, 2, 3, 4
_MODE_OF_LOC = (FREE, POS, NEG, FREE, FREE)

TAYLOR_ORDER = 20  # upper bound; the table picks the order its rho*h needs
MAX_EVENTS_PER_STEP = 200
_RHO_H_MAX = 0.5

# Row layout of the plant table (columns: the 7 entries of z).
_ROW_PHI = 0  # 3 modes x 4 rows: x(h) = Phi z
_ROW_M = 12  # 3 modes x 4 rows: dx/dt = M z
_ROW_G = 24  # 5 locations x 2 guards: g = G z >= 0
_ROW_GD = 34  # 5 locations x 2 guards: dg/dt = Gd z
_ROW_MISC = 44  # [eps, K, c_contact, h, n_sub, dt, linear]
_ROW_NEXT = 45  # 2 rows: next location when guard j fires, per location
_ROW_MODE = 47  # mode of each location
_ROW_NG = 48  # number of active guards of each location
_ROW_ORDER = 49  # [Taylor order used on the slow path]
_ROW_GPHI = 50  # 5 x 2: guard at the end of the step as a row on the start z: G [Phi z; u; 1]
_ROW_GDPHI = 60  # 5 x 2: the same for the guard's derivative
_N_ROWS = 70
_NZ = 7
_NT = TAYLOR_ORDER + 1
# State array: [theta_M, theta_L, omega_M, omega_L, location, scratch...]; the
# scratch holds the Taylor vectors (NT x 4) and two guard polynomials (NT each).
_W_S = 5
_W_G = _W_S + 4 * _NT
_W_DG = _W_G + _NT
STATE_SIZE = _W_DG + _NT


def mode_matrices(params: PlantParams) -> tuple[np.ndarray, np.ndarray]:
    """Continuous affine dynamics of each contact mode (from `twoinertia.model`).

    Returns
    -------
    A : ndarray, shape (3, 4, 4)
        ``A[m]`` for modes FREE, POS, NEG acting on ``x``.
    B : ndarray, shape (3, 4, 3)
        ``B[m]`` acting on ``[T_M, T_ext, 1]`` (the last column is the
        contact offset: ``T_s = K (dtheta -+ eps) + c domega``).
    """
    A_free, B_in = model.matrices(params, contact=False)
    A_contact, _ = model.matrices(params, contact=True)
    _, effect = model.shaft_torque(params)
    A = np.stack([A_free, A_contact, A_contact])
    B = np.zeros((3, 4, 3))
    B[:, :, :2] = B_in
    B[POS, :, 2] = -params.K * params.eps * effect
    B[NEG, :, 2] = params.K * params.eps * effect
    return A, B


@functools.lru_cache(maxsize=256)
def plant_table(params: PlantParams, dt: float = 5e-4) -> np.ndarray:
    """Precompute the table every compiled plant kernel takes (cached, read-only).

    Parameters
    ----------
    params : PlantParams
        The plant.
    dt : float
        Sampling period [s], > 0.

    Returns
    -------
    ndarray, shape (48, 7)
        Opaque table (layout private to this module).
    """
    dt = check_positive("dt", dt, "s")
    A, B = mode_matrices(params)
    rho = max(float(np.max(np.abs(np.linalg.eigvals(A[m])))) for m in (FREE, POS, NEG))
    n_sub = max(1, math.ceil(rho * dt / _RHO_H_MAX))
    if n_sub > 10_000:
        raise ParameterError(
            f"dt = {dt} s is too long for this plant (spectral radius {rho:.3g} rad/s "
            f"would need {n_sub} substeps); choose dt < {1000 * _RHO_H_MAX / rho:.3g} ms"
        )
    h = dt / n_sub
    tab = np.zeros((_N_ROWS, _NZ))
    for m in (FREE, POS, NEG):
        M = np.zeros((_NZ, _NZ))
        M[:4, :4] = A[m]
        M[:4, 4:] = B[m]
        tab[_ROW_PHI + 4 * m : _ROW_PHI + 4 * m + 4] = scipy.linalg.expm(M * h)[:4]
        tab[_ROW_M + 4 * m : _ROW_M + 4 * m + 4] = M[:4]

    K, eps, c = params.K, params.eps, params.c_contact
    linear = eps == 0.0 and c == 0.0
    never = np.array([0, 0, 0, 0, 0, 0, 1.0])  # g == 1: a guard that cannot fire
    free_in = LOC_FREE_OUT_POS if c > 0.0 else LOC_FREE_IN
    free_in_neg = LOC_FREE_OUT_NEG if c > 0.0 else LOC_FREE_IN
    guards = {
        LOC_FREE_IN: (
            (np.array([-1, 1, 0, 0, 0, 0, eps]), LOC_POS),
            (np.array([1, -1, 0, 0, 0, 0, eps]), LOC_NEG),
        ),
        LOC_POS: ((np.array([K, -K, c, -c, 0, 0, -K * eps]), free_in), (never, LOC_POS)),
        LOC_NEG: ((np.array([-K, K, -c, c, 0, 0, -K * eps]), free_in_neg), (never, LOC_NEG)),
        LOC_FREE_OUT_POS: (
            (np.array([-K, K, -c, c, 0, 0, K * eps]), LOC_POS),
            (np.array([1, -1, 0, 0, 0, 0, -eps]), LOC_FREE_IN),
        ),
        LOC_FREE_OUT_NEG: (
            (np.array([K, -K, c, -c, 0, 0, K * eps]), LOC_NEG),
            (np.array([-1, 1, 0, 0, 0, 0, -eps]), LOC_FREE_IN),
        ),
    }
    for loc, pair in guards.items():
        mode = _MODE_OF_LOC[loc]
        M = np.zeros((_NZ, _NZ))
        M[:4] = tab[_ROW_M + 4 * mode : _ROW_M + 4 * mode + 4]
        for j, (g, nxt) in enumerate(pair):
            g = never if linear else np.asarray(g, dtype=float)
            tab[_ROW_G + 2 * loc + j] = g
            tab[_ROW_GD + 2 * loc + j] = g @ M
            # Rows on the start state giving the end-of-step values directly, so the
            # fast path's guard checks do not wait for the propagated state.
            Phi = tab[_ROW_PHI + 4 * mode : _ROW_PHI + 4 * mode + 4]
            for row, base in ((_ROW_GPHI, g), (_ROW_GDPHI, g @ M)):
                end = base[:4] @ Phi
                end[4:] += base[4:]
                tab[row + 2 * loc + j] = end
            tab[_ROW_NEXT + j, loc] = nxt
        tab[_ROW_MODE, loc] = POS if linear else mode
        tab[_ROW_NG, loc] = 0 if linear else sum(g is not never for g, _ in pair)
    tab[_ROW_MISC, :] = [eps, K, c, h, n_sub, dt, 1.0 if linear else 0.0]
    # Smallest order whose Taylor remainder (rho h)^(N+1)/(N+1)! is below 1e-18.
    order, remainder = 1, (rho * h) ** 2 / 2.0
    while remainder > 1e-18 and order < TAYLOR_ORDER:
        order += 1
        remainder *= rho * h / (order + 1)
    tab[_ROW_ORDER, 0] = order
    tab.flags.writeable = False
    return tab


class PlantTables(NamedTuple):
    """The contents of `plant_table` by name, for code generators (read-only views).

    ``z = [theta_M, theta_L, omega_M, omega_L, T_M, T_ext, 1]``; modes are
    FREE, POS, NEG (0, 1, 2); locations LOC_FREE_IN, LOC_POS, LOC_NEG,
    LOC_FREE_OUT_POS, LOC_FREE_OUT_NEG (0..4) are a mode plus the guards watched
    in it. Units follow from ``z``: angles [rad], velocities [rad/s], torques [N m].

    Attributes
    ----------
    Phi : ndarray, shape (3, 4, 7)
        ``x(t + h) = Phi[m] z(t)`` over one substep ``h`` in mode ``m``.
    M : ndarray, shape (3, 4, 7)
        ``dx/dt = M[m] z``.
    G, Gd : ndarray, shape (5, 2, 7)
        Guard ``j`` of location ``l`` is ``G[l, j] z >= 0``; its time
        derivative is ``Gd[l, j] z``.
    G_end, Gd_end : ndarray, shape (5, 2, 7)
        The guard and its derivative at the end of a substep without a switch,
        as rows on the start ``z``.
    next_location : ndarray of int, shape (5, 2)
        Location entered when guard ``j`` of location ``l`` crosses zero.
    mode : ndarray of int, shape (5,)
        Mode of each location.
    n_guards : ndarray of int, shape (5,)
        Number of guards watched in each location (0 for the linear plant).
    eps, K, c_contact : float
        The backlash half-width [rad], stiffness [N m/rad], contact damping [N m s/rad].
    h : float
        Substep [s]; ``dt = n_sub h``.
    n_sub : int
        Substeps per sampling period.
    dt : float
        Sampling period [s].
    linear : bool
        ``eps == 0`` and ``c_contact == 0``: always in contact, no guards.
    taylor_order : int
        Order of the Taylor polynomial of the slow (event-locating) path.
    """

    Phi: np.ndarray
    M: np.ndarray
    G: np.ndarray
    Gd: np.ndarray
    G_end: np.ndarray
    Gd_end: np.ndarray
    next_location: np.ndarray
    mode: np.ndarray
    n_guards: np.ndarray
    eps: float
    K: float
    c_contact: float
    h: float
    n_sub: int
    dt: float
    linear: bool
    taylor_order: int


def plant_tables(params: PlantParams, dt: float = 5e-4) -> PlantTables:
    """The table of `plant_table` unpacked into named arrays (see `PlantTables`).

    Parameters
    ----------
    params : PlantParams
        The plant.
    dt : float
        Sampling period [s], > 0.

    Returns
    -------
    PlantTables
        Views of the cached, read-only table: the exact numbers the compiled
        kernels use.
    """
    tab = plant_table(params, dt)
    n_loc = len(_MODE_OF_LOC)

    def rows(start: int, shape: tuple[int, ...]) -> np.ndarray:
        return tab[start : start + shape[0] * shape[1]].reshape(*shape, _NZ)

    misc = tab[_ROW_MISC]
    return PlantTables(
        Phi=rows(_ROW_PHI, (3, 4)),
        M=rows(_ROW_M, (3, 4)),
        G=rows(_ROW_G, (n_loc, 2)),
        Gd=rows(_ROW_GD, (n_loc, 2)),
        G_end=rows(_ROW_GPHI, (n_loc, 2)),
        Gd_end=rows(_ROW_GDPHI, (n_loc, 2)),
        next_location=tab[_ROW_NEXT : _ROW_NEXT + 2, :n_loc].T.astype(int),
        mode=tab[_ROW_MODE, :n_loc].astype(int),
        n_guards=tab[_ROW_NG, :n_loc].astype(int),
        eps=float(misc[0]),
        K=float(misc[1]),
        c_contact=float(misc[2]),
        h=float(misc[3]),
        n_sub=int(misc[4]),
        dt=float(misc[5]),
        linear=bool(misc[6]),
        taylor_order=int(tab[_ROW_ORDER, 0]),
    )


@functools.lru_cache(maxsize=256)
def _rest_state(params: PlantParams) -> np.ndarray:
    """The state at rest in the middle of the dead zone (cached template, read-only)."""
    xs = initial_state(params, (0.0, 0.0, 0.0, 0.0))
    xs.flags.writeable = False
    return xs


def initial_state(
    params: PlantParams, x0: tuple[float, float, float, float] | None = None
) -> np.ndarray:
    """Plant state array ``[theta_M, theta_L, omega_M, omega_L, location, scratch...]``.

    ``x0`` defaults to all zeros: at rest in the middle of the dead zone.
    """
    if x0 is None:
        return _rest_state(params).copy()
    x = np.asarray(x0, dtype=float)
    if x.shape != (4,) or not np.all(np.isfinite(x)):
        raise ParameterError(
            f"x0 must be 4 finite numbers (theta_M, theta_L, omega_M, omega_L), got {x0!r}"
        )
    dth, ddth = x[0] - x[1], x[2] - x[3]
    p = params
    if p.eps == 0.0 and p.c_contact == 0.0:
        loc = LOC_POS
    elif dth > p.eps:
        loc = LOC_POS if p.K * (dth - p.eps) + p.c_contact * ddth > 0 else LOC_FREE_OUT_POS
    elif dth < -p.eps:
        loc = LOC_NEG if p.K * (dth + p.eps) + p.c_contact * ddth < 0 else LOC_FREE_OUT_NEG
    else:
        loc = LOC_FREE_IN
    xs = np.zeros(STATE_SIZE)
    xs[:5] = (x[0], x[1], x[2], x[3], float(loc))
    return xs


@kernel_inline
def joint_torque(tab: np.ndarray, xs: np.ndarray) -> float:
    """Shaft torque ``T_s`` [N m] of the plant state ``xs`` (mode-consistent)."""
    mode = int(tab[_ROW_MODE, int(xs[4])])
    if mode == FREE:
        return 0.0
    eps, K, c = tab[_ROW_MISC, 0], tab[_ROW_MISC, 1], tab[_ROW_MISC, 2]
    dth = xs[0] - xs[1]
    ddth = xs[2] - xs[3]
    off = -eps if mode == POS else eps
    return K * (dth + off) + c * ddth


@kernel_inline
def _row_dot(tab, r, z0, z1, z2, z3, z4, z5):
    return (
        tab[r, 0] * z0
        + tab[r, 1] * z1
        + tab[r, 2] * z2
        + tab[r, 3] * z3
        + tab[r, 4] * z4
        + tab[r, 5] * z5
        + tab[r, 6]
    )


@kernel
def _poly(p, o, t, nt):
    """Value and derivative at t of the polynomial sum_n p[o + n] t^n, n < nt."""
    v = p[o + nt - 1]
    d = 0.0
    for n in range(nt - 2, -1, -1):
        d = d * t + v
        v = v * t + p[o + n]
    return v, d


@kernel
def _root(p, o, lo, hi, nt):
    """Root of the polynomial at p[o:] on [lo, hi], where p(lo) >= 0 > p(hi).

    Safeguarded Newton (bisection when Newton leaves the bracket).
    """
    t = 0.5 * (lo + hi)
    for _ in range(200):
        v, d = _poly(p, o, t, nt)
        if v >= 0.0:
            lo = t
        else:
            hi = t
        if hi - lo <= 4e-16 * hi:
            break
        tn = t - v / d if d != 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        elif abs(tn - t) <= 1e-15 * hi:
            return tn
        t = tn
    return hi


@kernel
def _root_of_derivative(p, o, lo, hi, nt):
    """A zero inside (lo, hi) of the polynomial at p[o:], which changes sign there."""
    vlo, _ = _poly(p, o, lo, nt)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        vm, _ = _poly(p, o, mid, nt)
        if (vm >= 0.0) == (vlo >= 0.0):
            lo, vlo = mid, vm
        else:
            hi = mid
        if hi - lo <= 4e-16 * hi:
            break
    return 0.5 * (lo + hi)


@kernel
def _first_crossing(w, T, nt):
    """Earliest t in [0, T] where the guard polynomial becomes negative, or inf.

    The guard polynomial is at ``w[_W_G:]`` and its derivative at
    ``w[_W_DG:]``. Its value at 0 is clipped at 0: a guard that starts a hair
    below zero because of rounding at a just-located event is on the boundary.
    """
    if w[_W_G] < 0.0:
        w[_W_G] = 0.0
    if w[_W_G] == 0.0 and w[_W_G + 1] < 0.0:
        return 0.0
    # Scan a few points (far more than the <= 1 extremum per substep that
    # rho h <= 0.5 allows), then resolve the first sign change exactly.
    n_s = 4
    t_prev, g_prev, d_prev = 0.0, w[_W_G], w[_W_G + 1]
    for i in range(1, n_s + 1):
        ti = T * i / n_s
        gi, di = _poly(w, _W_G, ti, nt)
        if gi < 0.0:
            lo = t_prev
            if g_prev == 0.0 and d_prev > 0.0:
                lo = _root_of_derivative(w, _W_DG, t_prev, ti, nt)
            return _root(w, _W_G, lo, ti, nt)
        if d_prev < 0.0 and di > 0.0:
            tm = _root_of_derivative(w, _W_DG, t_prev, ti, nt)
            gm, _ = _poly(w, _W_G, tm, nt)
            if gm < 0.0:
                return _root(w, _W_G, t_prev, tm, nt)
        t_prev, g_prev, d_prev = ti, gi, di
    return np.inf


@kernel
def _advance_events(tab, xs, T_M, T_ext, h):
    """Slow path: propagate over h with located guard crossings. Returns #events or -1.

    The Taylor vectors s_n = M^n z / n! live at xs[_W_S + 4 n + i].
    """
    t_left = h
    events = 0
    nt = int(tab[_ROW_ORDER, 0]) + 1
    while True:
        loc = int(xs[4])
        r = _ROW_M + 4 * int(tab[_ROW_MODE, loc])
        for i in range(4):
            xs[_W_S + i] = xs[i]
            xs[_W_S + 4 + i] = _row_dot(tab, r + i, xs[0], xs[1], xs[2], xs[3], T_M, T_ext)
        for n in range(2, nt):
            for i in range(4):
                acc = 0.0
                for j in range(4):
                    acc += tab[r + i, j] * xs[_W_S + 4 * (n - 1) + j]
                xs[_W_S + 4 * n + i] = acc / n
        tau, j_ev = np.inf, -1
        for j in range(int(tab[_ROW_NG, loc])):
            rg = _ROW_G + 2 * loc + j
            for n in range(nt):
                o = _W_S + 4 * n
                xs[_W_G + n] = (
                    tab[rg, 0] * xs[o]
                    + tab[rg, 1] * xs[o + 1]
                    + tab[rg, 2] * xs[o + 2]
                    + tab[rg, 3] * xs[o + 3]
                )
            xs[_W_G] += tab[rg, 6]
            for n in range(nt - 1):
                xs[_W_DG + n] = (n + 1) * xs[_W_G + n + 1]
            xs[_W_DG + nt - 1] = 0.0
            tj = _first_crossing(xs, t_left, nt)
            if tj < tau:
                tau, j_ev = tj, j
        t_end = t_left if j_ev < 0 else tau
        for i in range(4):
            acc = xs[_W_S + 4 * (nt - 1) + i]
            for n in range(nt - 2, -1, -1):
                acc = acc * t_end + xs[_W_S + 4 * n + i]
            xs[i] = acc
        if j_ev < 0:
            return events
        xs[4] = tab[_ROW_NEXT + j_ev, loc]
        events += 1
        t_left -= tau
        if events > MAX_EVENTS_PER_STEP:
            return -1
        if t_left <= 0.0:
            return events


@kernel_inline
def _advance_interval(tab, xs, T_M, T_ext, h):
    loc = int(xs[4])
    r = _ROW_PHI + 4 * int(tab[_ROW_MODE, loc])
    a0, a1, a2, a3 = xs[0], xs[1], xs[2], xs[3]
    b0 = _row_dot(tab, r, a0, a1, a2, a3, T_M, T_ext)
    b1 = _row_dot(tab, r + 1, a0, a1, a2, a3, T_M, T_ext)
    b2 = _row_dot(tab, r + 2, a0, a1, a2, a3, T_M, T_ext)
    b3 = _row_dot(tab, r + 3, a0, a1, a2, a3, T_M, T_ext)
    safe = True
    for j in range(int(tab[_ROW_NG, loc])):
        i = 2 * loc + j
        g1 = _row_dot(tab, _ROW_GPHI + i, a0, a1, a2, a3, T_M, T_ext)
        if g1 < 0.0:
            safe = False
            break
        d1 = _row_dot(tab, _ROW_GDPHI + i, a0, a1, a2, a3, T_M, T_ext)
        if d1 <= 0.0:  # no minimum can lie inside: g is falling at the end
            continue
        d0 = _row_dot(tab, _ROW_GD + i, a0, a1, a2, a3, T_M, T_ext)
        if d0 < 0.0:
            # The guard has a minimum inside the step. The cubic Hermite
            # interpolant of g bounds it to O((rho h)^4); only a minimum that
            # comes close to zero is resolved exactly on the slow path.
            g0 = _row_dot(tab, _ROW_G + i, a0, a1, a2, a3, T_M, T_ext)
            if (
                _hermite_min(g0, g1, d0 * h, d1 * h)
                <= 0.01 * (abs(g0) + abs(g1)) + 0.05 * (abs(d0) + abs(d1)) * h
            ):
                safe = False
                break
    if safe:
        xs[0], xs[1], xs[2], xs[3] = b0, b1, b2, b3
        return 0
    return _advance_events(tab, xs, T_M, T_ext, h)


@kernel
def _hermite_min(g0, g1, m0, m1):
    """Minimum over s in [0, 1] of the cubic Hermite with values g0, g1, slopes m0, m1."""
    # p(s) = g0 + m0 s + c2 s^2 + c3 s^3
    c2 = 3.0 * (g1 - g0) - 2.0 * m0 - m1
    c3 = 2.0 * (g0 - g1) + m0 + m1
    best = min(g0, g1)
    # p'(s) = m0 + 2 c2 s + 3 c3 s^2 = 0
    qa, qb, qc = 3.0 * c3, 2.0 * c2, m0
    if qa == 0.0:
        roots = (-qc / qb if qb != 0.0 else -1.0, -1.0)
    else:
        disc = qb * qb - 4.0 * qa * qc
        if disc < 0.0:
            return best
        sq = math.sqrt(disc)
        roots = ((-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa))
    for s in roots:
        if 0.0 < s < 1.0:
            v = g0 + s * (m0 + s * (c2 + s * c3))
            if v < best:
                best = v
    return best


@kernel_inline
def plant_advance(tab: np.ndarray, xs: np.ndarray, T_M: float, T_ext: float) -> int:
    """Advance the plant state ``xs`` in place by one sampling period ``dt``.

    Parameters
    ----------
    tab : ndarray
        Table from `plant_table`.
    xs : ndarray, shape (STATE_SIZE,)
        From `initial_state`: ``[theta_M, theta_L, omega_M, omega_L, location]``
        followed by scratch space; updated in place.
    T_M : float
        Motor torque [N m], held over the period.
    T_ext : float
        External load-side torque ``T_Lm - d_L`` [N m], held over the period.

    Returns
    -------
    int
        Number of mode switches located in the period, or -1 if more than
        `MAX_EVENTS_PER_STEP` occurred in one substep (a Zeno-like chatter).
    """
    h = tab[_ROW_MISC, 3]
    n_sub = int(tab[_ROW_MISC, 4])
    total = 0
    for _ in range(n_sub):
        ev = _advance_interval(tab, xs, T_M, T_ext, h)
        if ev < 0:
            return -1
        total += ev
    return total
