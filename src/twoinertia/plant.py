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
guard as a polynomial in ``t``; unless a lower bound of that polynomial stays
positive over the step, a scan brackets the first crossing and safeguarded
Newton (from the secant point) locates it, the state is switched and the rest
of the step is propagated the same way. Separation and re-contact inside one sample
are handled, any number of times (up to `MAX_EVENTS_PER_STEP`).

All compiled kernels take the plant table ``tab`` (built by `plant_table`) as an
argument, so numba's on-disk cache (``cache=True``) serves every parameter set.

The table (for a port to another language)
-------------------------------------------
``tab`` has one row per location (`LOC_FREE_IN` .. `LOC_FREE_OUT_NEG`: the
mode plus the guards watched in it), each self-contained so that a step reads
one contiguous row; the column offsets are the ``_C_*`` constants. A row holds
rows on ``z`` (7 contiguous coefficients each): ``Phi`` (4 rows, the mode's
``exp(M h)``), per guard its time derivative at the start and at the end of
a step (both on the start ``z``; used with contact damping), ``M`` (4 rows,
``dx/dt = M z``); then scalars: the next location per guard, the number of
active guards, each guard's ``(alpha, beta, gamma)`` in
``g = alpha dtheta + beta domega + gamma >= 0`` (an inactive guard is
``(0, 0, 1)``, never firing), the mode,
``eps, K, c_contact`` (for `joint_torque`), the substep ``h``, ``n_sub`` and
the Taylor order. The numbers come from `plant_tables`, which also gives each
guard as a row on ``z`` (``[alpha, -alpha, beta, -beta, 0, 0, gamma]``) and
its value and slope at the end of a step as rows on the start ``z``, as the
generated C plant (`twoinertia.export.plant_c`) uses them. Every guard of the
backlash plant is such a function of ``dtheta = theta_M - theta_L`` and
``domega = omega_M - omega_L``, so the compiled fast path checks it on the
propagated state with a few flops. (Up to commit ad19e8c the table was one
(70, 7) array with a row block per quantity and each guard a row on ``z``.)
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
import scipy.linalg

from twoinertia import model
from twoinertia._docs import fill_doc
from twoinertia._jit import kernel, kernel_inline
from twoinertia._plant_docs import PLANT_DOCS
from twoinertia.params import PAPER_DT, ParameterError, PlantParams, check_positive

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


# Dynamic modes.
FREE, POS, NEG = 0, 1, 2
# Locations: mode plus which guards are watched.
LOC_FREE_IN, LOC_POS, LOC_NEG, LOC_FREE_OUT_POS, LOC_FREE_OUT_NEG = 0, 1, 2, 3, 4
_MODE_OF_LOC = (FREE, POS, NEG, FREE, FREE)

TAYLOR_ORDER = 20  # upper bound; the table picks the order its rho*h needs
MAX_EVENTS_PER_STEP = 200
_RHO_H_MAX = 0.5

# Columns of a row ``tab[loc]`` of the plant table (see the module docstring):
# rows on ``z = [x, T_M, T_ext, 1]`` (7 contiguous coefficients each), then scalars.
_NZ = 7
_C_PHI = 0  # 4 rows: x(h) = Phi z of the location's mode (h = dt / n_sub)
# Per guard j < 2 (used when its beta != 0, i.e. with contact damping): its
# time derivative at the start of the step and at the end, rows on the start z.
_C_GD = _C_PHI + 4 * _NZ  # rows j: Gd z
_C_GD1 = _C_GD + 2 * _NZ  # rows j: Gd [Phi z; u; 1]
_C_M = _C_GD1 + 2 * _NZ  # 4 rows: dx/dt = M z of the location's mode
_C_NEXT = _C_M + 4 * _NZ  # 2: next location when guard 0 / 1 fires
_C_NG = _C_NEXT + 2  # number of active guards
# Guard j (< 2) is g = alpha dtheta + beta domega + gamma >= 0 (dtheta =
# theta_M - theta_L, domega = omega_M - omega_L): 3 scalars each.
_C_GUARD = _C_NG + 1
_C_MODE = _C_GUARD + 6  # the location's dynamic mode
_C_EPS, _C_K, _C_C = _C_MODE + 1, _C_MODE + 2, _C_MODE + 3  # eps, K, c_contact
_C_H, _C_NSUB = _C_MODE + 4, _C_MODE + 5  # substep h = dt / n_sub, n_sub
_C_ORDER = _C_MODE + 6  # Taylor order used on the slow path
_N_COLS = _C_ORDER + 1
_N_LOC = 5  # rows: LOC_FREE_IN, LOC_POS, LOC_NEG, LOC_FREE_OUT_POS, LOC_FREE_OUT_NEG
_NT = TAYLOR_ORDER + 1
# State array: [theta_M, theta_L, omega_M, omega_L, location, scratch...]; the
# scratch holds the Taylor vectors (NT x 4) and two guard polynomials (NT each).
_W_S = 5
_W_G = _W_S + 4 * _NT
_W_DG = _W_G + _NT
STATE_SIZE = _W_DG + _NT


def mode_matrices(params: PlantParams) -> tuple[np.ndarray, np.ndarray]:
    """Continuous affine dynamics of each contact mode (from `twoinertia.model`).

    Parameters
    ----------
    params : PlantParams
        The plant (Table I and the backlash half-width eps).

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


class PlantTables(NamedTuple):
    """The plant's propagation data by name, for code generators (read-only arrays).

    ``z = [theta_M, theta_L, omega_M, omega_L, T_M, T_ext, 1]``; modes are
    FREE, POS, NEG (0, 1, 2); locations LOC_FREE_IN, LOC_POS, LOC_NEG,
    LOC_FREE_OUT_POS, LOC_FREE_OUT_NEG (0..4) are a mode plus the guards watched
    in it. Units follow from ``z``: angles [rad], velocities [rad/s], torques [N m].
    `plant_table` packs the compiled kernels' table from these numbers.

    Attributes
    ----------
    Phi : ndarray, shape (3, 4, 7)
        ``x(t + h) = Phi[m] z(t)`` over one substep ``h`` in mode ``m``.
    M : ndarray, shape (3, 4, 7)
        ``dx/dt = M[m] z``.
    G, Gd : ndarray, shape (5, 2, 7)
        Guard ``j`` of location ``l`` is ``G[l, j] z >= 0``; its time
        derivative is ``Gd[l, j] z``. Every guard row has the form
        ``[alpha, -alpha, beta, -beta, 0, 0, gamma]`` (a function of
        ``dtheta`` and ``domega``), which the compiled fast path uses.
    G_end, Gd_end : ndarray, shape (5, 2, 7)
        The guard and its derivative at the end of a substep without a switch,
        as rows on the start ``z`` (a fast path that checks the guards before
        propagating uses them; the compiled one checks the propagated state).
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


@functools.lru_cache(maxsize=256)
@fill_doc(PLANT_DOCS)
def plant_tables(params: PlantParams, dt: float = PAPER_DT) -> PlantTables:
    """The plant's matrix exponentials, dynamics and guards by name (cached, read-only).

    Parameters
    ----------
    {{params_dt}}

    Returns
    -------
    PlantTables
        The exact numbers of `plant_table` (the compiled kernels' table is
        packed from them), with the guards written as rows on ``z``.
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
    Phi, Mz = np.zeros((3, 4, _NZ)), np.zeros((3, 4, _NZ))
    for m in (FREE, POS, NEG):
        M = np.zeros((_NZ, _NZ))
        M[:4, :4] = A[m]
        M[:4, 4:] = B[m]
        Phi[m] = scipy.linalg.expm(M * h)[:4]
        Mz[m] = M[:4]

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
    G, Gd, G_end, Gd_end = (np.zeros((_N_LOC, 2, _NZ)) for _ in range(4))
    next_location = np.zeros((_N_LOC, 2), dtype=int)
    mode_of = np.zeros(_N_LOC, dtype=int)
    n_guards = np.zeros(_N_LOC, dtype=int)
    for loc, pair in guards.items():
        mode = _MODE_OF_LOC[loc]
        M = np.zeros((_NZ, _NZ))
        M[:4] = Mz[mode]
        for j, (g, nxt) in enumerate(pair):
            g = never if linear else np.asarray(g, dtype=float)
            G[loc, j] = g
            Gd[loc, j] = g @ M
            for rows, base in ((G_end, g), (Gd_end, g @ M)):
                end = base[:4] @ Phi[mode]
                end[4:] += base[4:]
                rows[loc, j] = end
            next_location[loc, j] = nxt
        mode_of[loc] = POS if linear else mode
        n_guards[loc] = 0 if linear else sum(g is not never for g, _ in pair)
    # Smallest order whose Taylor remainder (rho h)^(N+1)/(N+1)! is below 1e-18.
    order, remainder = 1, (rho * h) ** 2 / 2.0
    while remainder > 1e-18 and order < TAYLOR_ORDER:
        order += 1
        remainder *= rho * h / (order + 1)
    arrays = (Phi, Mz, G, Gd, G_end, Gd_end, next_location, mode_of, n_guards)
    for arr in arrays:
        arr.flags.writeable = False
    return PlantTables(*arrays, eps, K, c, h, n_sub, dt, linear, order)


@functools.lru_cache(maxsize=256)
@fill_doc(PLANT_DOCS)
def plant_table(params: PlantParams, dt: float = PAPER_DT) -> np.ndarray:
    """Precompute the table every compiled plant kernel takes (cached, read-only).

    Parameters
    ----------
    {{params_dt}}

    Returns
    -------
    ndarray, shape (5, 87)
        One row per location (layout in the module docstring; private),
        packed from `plant_tables`.
    """
    t = plant_tables(params, dt)
    tab = np.zeros((_N_LOC, _N_COLS))
    for loc, mode in enumerate(t.mode):
        tab[loc, _C_PHI:_C_GD] = t.Phi[mode].ravel()
        tab[loc, _C_GD:_C_GD1] = t.Gd[loc].ravel()
        tab[loc, _C_GD1:_C_M] = t.Gd_end[loc].ravel()
        tab[loc, _C_M : _C_M + 4 * _NZ] = t.M[mode].ravel()
        for j in range(2):
            g = t.G[loc, j]  # [alpha, -alpha, beta, -beta, 0, 0, gamma]
            tab[loc, _C_GUARD + 3 * j : _C_GUARD + 3 * j + 3] = (g[0], g[2], g[6])
        tab[loc, _C_NEXT : _C_NEXT + 2] = t.next_location[loc]
        tab[loc, _C_NG] = t.n_guards[loc]
        tab[loc, _C_MODE] = mode
        tab[loc, _C_EPS : _C_ORDER + 1] = [t.eps, t.K, t.c_contact, t.h, t.n_sub, t.taylor_order]
    tab.flags.writeable = False
    return tab


@functools.lru_cache(maxsize=256)
def _rest_state(params: PlantParams) -> np.ndarray:
    """The state at rest in the middle of the dead zone (cached template, read-only)."""
    xs = initial_state(params, (0.0, 0.0, 0.0, 0.0))
    xs.flags.writeable = False
    return xs


@fill_doc(PLANT_DOCS)
def initial_state(
    params: PlantParams, x0: tuple[float, float, float, float] | None = None
) -> np.ndarray:
    """Plant state array ``[theta_M, theta_L, omega_M, omega_L, location, scratch...]``.

    Parameters
    ----------
    params : PlantParams
        The plant; its eps and contact model decide the initial location.
    {{x0}}

    Returns
    -------
    ndarray, shape (STATE_SIZE,)
        The state the engine propagates (a fresh array).

    Raises
    ------
    ParameterError
        If ``x0`` is not 4 finite numbers.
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
    """Shaft torque ``T_s`` [N m] of the plant state ``xs`` (mode-consistent).

    Parameters
    ----------
    tab : ndarray
        The plant table (`plant_table`).
    xs : ndarray
        A plant state (`initial_state`, or one the engine propagated).

    Returns
    -------
    float
        ``K (dtheta -+ eps) + c domega`` in contact, 0 in the free zone.
    """
    row = tab[int(xs[4])]
    mode = int(row[_C_MODE])
    if mode == FREE:
        return 0.0
    eps, K, c = row[_C_EPS], row[_C_K], row[_C_C]
    dth = xs[0] - xs[1]
    ddth = xs[2] - xs[3]
    off = -eps if mode == POS else eps
    return K * (dth + off) + c * ddth


@kernel_inline
def _dot(row, o, z0, z1, z2, z3, z4, z5):
    """``sum_j row[o + j] z_j`` with ``z_6 = 1``: a row of the table on ``z``."""
    return (
        row[o] * z0
        + row[o + 1] * z1
        + row[o + 2] * z2
        + row[o + 3] * z3
        + row[o + 4] * z4
        + row[o + 5] * z5
        + row[o + 6]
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
def _root(p, o, lo, hi, nt, v_lo, v_hi, s):
    """Root of the polynomial at p[o:] on [lo, hi], where s p(lo) >= 0 > s p(hi) (s = +-1).

    ``v_lo, v_hi`` are its values at lo and hi. Safeguarded Newton from the
    secant point (bisection when Newton leaves the bracket).
    """
    t = lo + (hi - lo) * (v_lo / (v_lo - v_hi))
    if not (lo < t < hi):
        t = 0.5 * (lo + hi)
    for _ in range(200):
        v, d = _poly(p, o, t, nt)
        if s * v >= 0.0:
            lo = t
        else:
            hi = t
        if hi - lo <= 4e-16 * hi:
            break
        tn = t - v / d if d != 0.0 else 0.5 * (lo + hi)
        if abs(tn - t) <= 1e-15 * hi:
            # Converged. Tested before the bracket: a step onto an end of the
            # bracket (v == 0 exactly, say) is convergence, not a reason to bisect.
            return min(max(tn, lo), hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        t = tn
    return hi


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
    # No crossing if a lower bound stays positive on (0, T]: with
    # g(t) = sum_n a_n t^n and S = sum_{n >= 2} |a_n| T^n, the concave
    # a_0 + a_1 t - S t^2 / T^2 <= g(t) is positive there if it is at T
    # (a_0 >= 0). The margin covers the rounding of every evaluation below,
    # so the scan would find no crossing either.
    S = abs(w[_W_G + nt - 1])
    for n in range(nt - 2, 1, -1):
        S = S * T + abs(w[_W_G + n])
    S *= T * T
    if w[_W_G] + w[_W_G + 1] * T - S > 1e-12 * (w[_W_G] + abs(w[_W_G + 1]) * T + S):
        return np.inf
    # Scan a few points (far more than the <= 1 extremum per substep that
    # rho h <= 0.5 allows), then resolve the first sign change exactly.
    n_s = 4
    t_prev, g_prev, d_prev = 0.0, w[_W_G], w[_W_G + 1]
    for i in range(1, n_s + 1):
        ti = T * i / n_s
        gi, di = _poly(w, _W_G, ti, nt)
        if gi < 0.0:
            lo, g_lo = t_prev, g_prev
            if g_prev == 0.0 and d_prev > 0.0:
                # Starts on the boundary moving in, then leaves: bracket from its maximum.
                lo = _root(w, _W_DG, t_prev, ti, nt, d_prev, di, 1.0)
                g_lo, _ = _poly(w, _W_G, lo, nt)
            return _root(w, _W_G, lo, ti, nt, g_lo, gi, 1.0)
        if d_prev < 0.0 and di > 0.0:
            tm = _root(w, _W_DG, t_prev, ti, nt, d_prev, di, -1.0)
            gm, _ = _poly(w, _W_G, tm, nt)
            if gm < 0.0:
                return _root(w, _W_G, t_prev, tm, nt, g_prev, gm, 1.0)
        t_prev, g_prev, d_prev = ti, gi, di
    return np.inf


@kernel_inline
def _taylor(row, xs, T_M, T_ext, nt):
    """Taylor vectors ``s_n = M^n z / n!`` (n < nt) of the location's mode, into ``xs``.

    ``s_n[i]`` goes to ``xs[_W_S + 4 n + i]``: ``s_0 = x``, ``s_1 = M z``,
    then ``s_n = (M_x s_{n-1}) / n`` with ``M_x`` the state columns of ``M``
    (kept in registers across the recursion).
    """
    m = _C_M
    z0, z1, z2, z3 = xs[0], xs[1], xs[2], xs[3]
    xs[_W_S], xs[_W_S + 1], xs[_W_S + 2], xs[_W_S + 3] = z0, z1, z2, z3
    s0 = _dot(row, m, z0, z1, z2, z3, T_M, T_ext)
    s1 = _dot(row, m + _NZ, z0, z1, z2, z3, T_M, T_ext)
    s2 = _dot(row, m + 2 * _NZ, z0, z1, z2, z3, T_M, T_ext)
    s3 = _dot(row, m + 3 * _NZ, z0, z1, z2, z3, T_M, T_ext)
    a00, a01, a02, a03 = row[m], row[m + 1], row[m + 2], row[m + 3]
    m += _NZ
    a10, a11, a12, a13 = row[m], row[m + 1], row[m + 2], row[m + 3]
    m += _NZ
    a20, a21, a22, a23 = row[m], row[m + 1], row[m + 2], row[m + 3]
    m += _NZ
    a30, a31, a32, a33 = row[m], row[m + 1], row[m + 2], row[m + 3]
    o = _W_S + 4
    for n in range(2, nt):
        xs[o], xs[o + 1], xs[o + 2], xs[o + 3] = s0, s1, s2, s3
        o += 4
        r = 1.0 / n
        s0, s1, s2, s3 = (
            (a00 * s0 + a01 * s1 + a02 * s2 + a03 * s3) * r,
            (a10 * s0 + a11 * s1 + a12 * s2 + a13 * s3) * r,
            (a20 * s0 + a21 * s1 + a22 * s2 + a23 * s3) * r,
            (a30 * s0 + a31 * s1 + a32 * s2 + a33 * s3) * r,
        )
    xs[o], xs[o + 1], xs[o + 2], xs[o + 3] = s0, s1, s2, s3


@kernel
def _advance_events(tab, xs, T_M, T_ext, h):
    """Slow path: propagate over h with located guard crossings. Returns #events or -1.

    The Taylor vectors s_n = M^n z / n! live at xs[_W_S + 4 n + i].
    """
    t_left = h
    events = 0
    while True:
        row = tab[int(xs[4])]
        nt = int(row[_C_ORDER]) + 1
        _taylor(row, xs, T_M, T_ext, nt)
        tau, j_ev = np.inf, -1
        for j in range(int(row[_C_NG])):
            al, be = row[_C_GUARD + 3 * j], row[_C_GUARD + 3 * j + 1]
            for n in range(nt):
                o = _W_S + 4 * n
                xs[_W_G + n] = al * (xs[o] - xs[o + 1]) + be * (xs[o + 2] - xs[o + 3])
            xs[_W_G] += row[_C_GUARD + 3 * j + 2]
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
        xs[4] = row[_C_NEXT + j_ev]
        events += 1
        t_left -= tau
        if events > MAX_EVENTS_PER_STEP:
            return -1
        if t_left <= 0.0:
            return events


@kernel
def _guard_safe(g0, g1, d0, d1, h):
    """Whether a guard surely stays >= 0 over the step, so the fast path may be taken.

    ``g0, g1`` are its values at the start and the end of the step, ``d0, d1``
    its time derivatives there.
    """
    if g1 < 0.0:
        return False
    if d1 <= 0.0:  # no minimum can lie inside: g is falling at the end
        return True
    if d0 < 0.0:
        # The guard has a minimum inside the step. The cubic Hermite
        # interpolant of g bounds it to O((rho h)^4); only a minimum that
        # comes close to zero is resolved exactly on the slow path.
        bound = 0.01 * (abs(g0) + abs(g1)) + 0.05 * (abs(d0) + abs(d1)) * h
        return not _hermite_min(g0, g1, d0 * h, d1 * h) <= bound  # (NaN: safe, as before)
    return True


@kernel_inline
def _guard_ends(row, j, r1, v0, v1, z0, z1, z2, z3, T_M, T_ext):
    """Guard j's value at the end of the step and its slopes at the end and the start."""
    al, be, ga = row[_C_GUARD + 3 * j], row[_C_GUARD + 3 * j + 1], row[_C_GUARD + 3 * j + 2]
    g1 = al * r1 + be * v1 + ga
    if be == 0.0:
        return g1, al * v1, al * v0
    d1 = _dot(row, _C_GD1 + _NZ * j, z0, z1, z2, z3, T_M, T_ext)
    return g1, d1, _dot(row, _C_GD + _NZ * j, z0, z1, z2, z3, T_M, T_ext)


@kernel_inline
def _advance_interval(tab, xs, T_M, T_ext, h):
    row = tab[int(xs[4])]
    a0, a1, a2, a3 = xs[0], xs[1], xs[2], xs[3]
    b0 = _dot(row, _C_PHI, a0, a1, a2, a3, T_M, T_ext)
    b1 = _dot(row, _C_PHI + _NZ, a0, a1, a2, a3, T_M, T_ext)
    b2 = _dot(row, _C_PHI + 2 * _NZ, a0, a1, a2, a3, T_M, T_ext)
    b3 = _dot(row, _C_PHI + 3 * _NZ, a0, a1, a2, a3, T_M, T_ext)
    # A guard g = alpha dtheta + beta domega + gamma is evaluated on the
    # propagated state (r1, v1) and, when needed, the start state (r0, v0);
    # its slope is alpha domega (beta == 0) or, with contact damping, a row
    # of the table. Only the active guards are evaluated (inactive ones never
    # fire). The common case is decided without a branch per guard: every
    # guard ends >= 0 with no minimum inside the step (falling at the end, or
    # rising from the start); otherwise the minimum is bounded by `_guard_safe`.
    n_guards = int(row[_C_NG])
    safe = True
    if n_guards > 0:
        r0, v0, r1, v1 = a0 - a1, a2 - a3, b0 - b1, b2 - b3
        g1a, d1a, d0a = _guard_ends(row, 0, r1, v0, v1, a0, a1, a2, a3, T_M, T_ext)
        safe = (g1a >= 0.0) & ((d1a <= 0.0) | (d0a >= 0.0))
        g1b, d1b, d0b = 1.0, 0.0, 0.0
        if n_guards > 1:
            g1b, d1b, d0b = _guard_ends(row, 1, r1, v0, v1, a0, a1, a2, a3, T_M, T_ext)
            safe = safe & (g1b >= 0.0) & ((d1b <= 0.0) | (d0b >= 0.0))
        if not safe:
            g0a = row[_C_GUARD] * r0 + row[_C_GUARD + 1] * v0 + row[_C_GUARD + 2]
            safe = _guard_safe(g0a, g1a, d0a, d1a, h)
            if safe and n_guards > 1:
                g0b = row[_C_GUARD + 3] * r0 + row[_C_GUARD + 4] * v0 + row[_C_GUARD + 5]
                safe = _guard_safe(g0b, g1b, d0b, d1b, h)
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
    row = tab[0]
    h = row[_C_H]
    n_sub = int(row[_C_NSUB])
    if n_sub == 1:
        return _advance_interval(tab, xs, T_M, T_ext, h)
    total = 0
    for _ in range(n_sub):
        ev = _advance_interval(tab, xs, T_M, T_ext, h)
        if ev < 0:
            return -1
        total += ev
    return total
