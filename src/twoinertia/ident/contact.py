"""Backlash width from the backlash angle on the contact plateaus (needs the motor-side model).

Principle
---------
The motor-side equation ``J_M domega_M/dt = tau_M - D_M omega_M - T_s`` turns
the logged torque and motor angle into the transmitted torque ``T_s`` (what
the reaction force observer, RFOB, of Fig. 7 estimates). In contact the gear
law is ``T_s = K dz(dtheta) + c domega`` (`twoinertia.model`; ``c`` is
``PlantParams.c_contact``), so the *backlash angle*

    phi = dtheta - (T_s - c domega) / K

is ``+eps`` or ``-eps`` (plus the encoder zero offset) whenever the gear is in
contact, whatever the load torque (friction, inertia, impacts, ringing), and
travels between them in the gap. The width is the distance between the two
plateau levels of ``phi``: no instant has to be hit, nothing elastic is left.

Discrete form
-------------
The RFOB (`twoinertia.observers.TorqueObserver`, Tustin) is driven as in the
controller: torque input ``tau_M[k-1]`` (held over the last period) and the
backward-difference velocity ``(theta_M[k] - theta_M[k-1]) / dt``. Its
numerator, normalised by the DC gain of its denominator, is then exactly the
zero-order-hold torque balance centred on ``t_{k-1}``::

    T_s ~ (tau_M[k-1] + tau_M[k-2]) / 2 - J_M d2theta_M / dt^2 - D_M dtheta_M / (2 dt)

(second and central differences: exact for the held torque up to
``O(dt^2)`` terms that cancel in plateau means), aligned sample by sample
with ``dtheta[k-1]``. `torque_balance` evaluates it with `scipy.signal.lfilter`
on the observer's coefficients; its low-pass ``Q_RFOB``, applied forward and
backward (`scipy.signal.filtfilt`, zero phase), gives the smoothed ``T_s_hat``
and ``phi_s`` that classify the samples. Means are taken of the unsmoothed
``phi``: the quantization noise of the second difference telescopes in a mean.

Plateaus
--------
1. The two levels of ``phi_s`` (two-means split) and a hysteresis switch at
   ``HYSTERESIS`` of the gap mark the traversals; between two traversals lies
   one contact phase.
2. The gear lets go where ``T_s_hat`` last exceeds ``TORQUE_SIGMAS`` times its
   noise in the phase (the noise measured where ``phi_s`` is deep inside the
   gap, ``T_s = 0`` there). The phase's *settled window* is the last run of
   samples before that where ``phi_s`` stays within ``tol`` of the phase's
   level, shortened by ``MARGIN_START_TAUS`` / ``MARGIN_END_TAUS`` filter time
   constants: impact bounces and the separation fall outside. ``tol`` is
   ``TOL_SIGMAS`` times the scatter of ``phi_s`` in the windows (iterated from
   a tenth of the gap, at least ``TOL_FLOOR`` of it).
3. The level of a phase is the mean of ``phi`` over its window, corrected for
   the samples where the gear was open (`_level`): a light load on a stiff
   gear bounces off the flank through the whole phase (elastic impacts, the
   motor catching up), and in the gap ``phi`` is the plain torsion, inside
   ``+-eps``. ``eps`` is half the distance between the mean levels of the
   two sides.
4. Separation ``t1`` and contact ``t2`` of each crossing are where ``T_s_hat``
   returns to and leaves zero (the same noise-aware threshold).

The smoothing cutoff follows the reversals (`auto_cutoff`: the median contact
phase over `TAUS_PER_PHASE` filter time constants), lower when noise hides the
two levels, and is doubled while a side has no settled window (a contact that
settles late needs shorter margins).

Uncertainty
-----------
The 95 % interval combines, in quadrature: the scatter of the plateau levels
(Student t, both sides); the encoder resolution (each level may keep up to a
count of quantization error); a settling term, the difference of the levels
of the two halves of each window (bounces or a departure left in the window);
and the model's uncertainty (``model_std`` of ``J_M, D_M, K, c_contact``)
propagated through the exact sensitivities of the plateau means.

Where it stops holding
----------------------
It needs the motor-side model: a relative error ``r`` in ``J_M`` biases eps by
``r J_M (a_+ - a_-) / (2 K)`` (``a_+-`` the mean motor accelerations on the two
plateaus, opposite under a triangle reference) and one in ``K`` by ``r`` times
the mean ``T_s / K`` difference; both are in the propagated interval when
``model_std`` is given. Unmodelled motor-side friction (Coulomb) or a torque
that is not the applied one (a delay between command and log) bias it
likewise. A contact phase must show a plateau: a window of ``MIN_WINDOW_TAUS``
filter time constants where ``phi_s`` stays in the band (bounces within it are
corrected for by `_level`, which takes the angles' error to be zero-mean on
open samples, as quantization is). Measured bias and coverage: the tables in
`twoinertia.ident.backlash` and ``docs/identification.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import scipy.signal
from numpy.typing import NDArray

from twoinertia.blocks import LowPass1
from twoinertia.errors import LogError
from twoinertia.ident._stats import grid_step, robust_std, t_quantile, two_levels
from twoinertia.ident.estimates import BacklashEstimate
from twoinertia.ident.logs import Log
from twoinertia.observers import TorqueObserver
from twoinertia.params import PlantParams

__all__ = ["ContactSignals", "backlash_angle", "contact_estimate", "torque_balance"]

# Cutoffs of the RFOB low-pass tried, in turn, by the first pass, which finds
# the contact phases (lower ones when noise hides the two levels) [Hz].
FIRST_CUTOFFS_HZ = (100.0, 30.0, 10.0, 3.0)
# Automatic cutoff: the filter time constant is the median contact phase over
# this number (so that margins and the shortest window fit several times), and
# the cutoff stays within [MIN_CUTOFF_HZ, MAX_CUTOFF_NYQUIST * Nyquist].
TAUS_PER_PHASE = 30.0
MIN_CUTOFF_HZ = 2.0
MAX_CUTOFF_NYQUIST = 0.5
# Hysteresis of the traversal switch, as a fraction of the gap between the levels.
HYSTERESIS = 0.3
# The two plateau levels must be apart by this many robust standard deviations.
MIN_SEPARATION = 8.0
# Band around a plateau level, in standard deviations of phi_s on the plateaus,
# and at least this fraction of the gap (in noise-free data phi_s still shows
# the O(dt^2) ringing residue of the difference formulas).
TOL_SIGMAS = 6.0
TOL_FLOOR = 0.01
# Settled windows are shortened by this many filter time constants after their
# start and before their end. Impact bounces crowd the start: each is short
# enough for the smoothing to hide it in the band, but together they pull the
# mean towards the gap. Before the end the band does the work: a sample of the
# departure that passes it deviates by less than tol.
MARGIN_START_TAUS = 5.0
MARGIN_END_TAUS = 1.0
# Shortest settled window, in filter time constants (and at least MIN_WINDOW samples).
MIN_WINDOW_TAUS = 2.0
MIN_WINDOW = 8
# Contact is |T_s_hat| above this many standard deviations of its noise.
TORQUE_SIGMAS = 5.0
# Iterations of the level / window / tolerance refinement.
ITERATIONS = 3
# Relative step of the finite differences for the model sensitivities.
_REL_STEP = 1e-6
_MODEL_KEYS = ("J_M", "D_M", "K", "c_contact")


def torque_balance(log: Log, model: PlantParams) -> NDArray[np.float64]:
    """The transmitted torque from the motor side at ``t_1 .. t_{n-2}`` [N m].

    Parameters
    ----------
    log : Log
        The record (``tau_M`` held over each sample period, as logged by the plant).
    model : PlantParams
        Motor-side model: ``J_M`` [kg m^2], ``D_M`` [N m s/rad] are used.

    Returns
    -------
    ndarray
        ``(tau_M[k] + tau_M[k-1]) / 2 - J_M d2theta_M / dt^2 - D_M dtheta_M / (2 dt)``
        centred on ``t_k``, ``k = 1 .. n-2``: the RFOB numerator over the DC
        gain of its denominator (see the module docstring); smooth it with
        `smooth` for the RFOB estimate ``T_s_hat``.
    """
    # The numerator over the denominator's DC gain does not depend on the cutoff.
    obs = TorqueObserver(J_n=model.J_M, D_n=model.D_M, cutoff_Hz=FIRST_CUTOFFS_HZ[0], dt=log.dt)
    c = obs.coef
    gain = 1.0 + c[3] + c[4]
    u = log.tau_M[:-1]  # torque held over [t_{k-1}, t_k), k = 1 .. n-1
    w = np.diff(log.theta_M) / log.dt  # mean velocity over the same period
    raw = scipy.signal.lfilter(c[0:3], [gain], u) - scipy.signal.lfilter(c[5:8], [gain], w)
    return np.asarray(raw[1:])  # entry k is centred on t_{k+1}; the first needs one more sample


def smooth(x: NDArray[np.float64], cutoff_Hz: float, dt: float) -> NDArray[np.float64]:
    """``x`` through the RFOB low-pass ``Q_RFOB`` (``cutoff_Hz`` [Hz]) forward and backward.

    Zero phase: an edge is spread symmetrically by a few ``1/(2 pi cutoff_Hz)``.
    """
    c = LowPass1(cutoff_Hz, dt).coef  # the observer's Q: Tustin of 1 / (s / w + 1)
    return np.asarray(scipy.signal.filtfilt(c[0:3], [1.0, c[3], c[4]], x))


def backlash_angle(log: Log, model: PlantParams, T_s: NDArray[np.float64]) -> NDArray[np.float64]:
    """``phi = dtheta - (T_s - c domega) / K`` at ``t_1 .. t_{n-2}`` [rad].

    Parameters
    ----------
    log : Log
        The record.
    model : PlantParams
        ``K`` [N m/rad] and ``c_contact`` [N m s/rad] are used.
    T_s : ndarray
        Transmitted torque at ``t_1 .. t_{n-2}`` from `torque_balance` [N m].
    """
    dth = log.dtheta
    phi = dth[1:-1] - T_s / model.K
    if model.c_contact > 0.0:
        phi += model.c_contact / model.K * (dth[2:] - dth[:-2]) / (2.0 * log.dt)
    return phi


@dataclass(frozen=True, eq=False)
class ContactSignals:
    """What the contact estimate saw, for plots (not serialised).

    `contact_estimate` returns it beside its estimate, and
    `twoinertia.ident.backlash.identify_backlash` keeps it as the result's
    ``signals``; `twoinertia.ident.plots.plot_backlash` draws the smoothed angle,
    the settled windows and ``T_s_hat`` from it.

    Attributes
    ----------
    t : ndarray
        Times ``t_1 .. t_{n-2}`` [s].
    phi, phi_s : ndarray
        Backlash angle, raw and smoothed [rad].
    T_s_hat : ndarray
        Smoothed transmitted torque [N m].
    windows : list of (int, int)
        Settled windows, inclusive index ranges into ``t``.
    """

    t: NDArray[np.float64]
    phi: NDArray[np.float64]
    phi_s: NDArray[np.float64]
    T_s_hat: NDArray[np.float64]
    windows: list[tuple[int, int]]


def _window(
    phi_s: NDArray[np.float64],
    i0: int,
    i1: int,
    level: float,
    tol: float,
    margin: tuple[int, int],
    shortest: int,
) -> tuple[int, int] | None:
    """Last run of ``|phi_s - level| <= tol`` in ``[i0, i1]``, shortened by ``margin``."""
    inband = np.abs(phi_s[i0 : i1 + 1] - level) <= tol
    idx = np.flatnonzero(inband)
    if idx.size == 0:
        return None
    e = int(idx[-1])
    out = np.flatnonzero(~inband[:e])
    b = int(out[-1]) + 1 if out.size else 0
    b, e = i0 + b + margin[0], i0 + e - margin[1]
    return (b, e) if e - b + 1 >= shortest else None


def _level(phi: NDArray[np.float64], x: NDArray[np.float64], side: int) -> float:
    """Contact level ``L`` of one window: the root of ``L = mean(phi + side max(side (L - x), 0))``.

    ``phi`` is ``L`` in contact, where ``side (x - L) = T_s / K >= 0``, and
    ``x`` (`backlash_angle` with ``T_s = 0``) in the gap, where ``side (L - x)
    > 0``; so ``phi = L - side max(side (L - x), 0)`` on every sample, open or
    closed, and the mean of ``phi`` alone is pulled into the gap by the open
    samples of a chattering contact. The right side is piecewise linear in
    ``L`` with slope the open fraction: with ``k`` of the ``n`` sorted
    ``side x`` below it, ``side L = (n side mean(phi) - S_k) / (n - k)``
    (``S_k`` their sum), the one ``k`` that brackets it. Quantization noise of
    ``x`` averages out on open samples; on closed ones with ``T_s / K`` below
    a count it adds at most a sixth of a count (inside the resolution term).
    """
    n = phi.size
    m = side * float(np.mean(phi))
    xs = np.sort(side * x)
    S = np.concatenate(([0.0], np.cumsum(xs)))
    k = np.arange(n)
    L = (n * m - S[:-1]) / (n - k)
    below = np.concatenate(([-np.inf], xs[:-1]))
    ok = np.flatnonzero((below <= L) & (L <= xs))
    # No root (mean T_s of the wrong sign, noise only): the plain mean.
    return side * float(L[ok[0]]) if ok.size else side * m


def _levels(
    phi: NDArray[np.float64],
    x: NDArray[np.float64],
    windows: list[tuple[int, int]],
    sides: NDArray[np.int_],
) -> NDArray[np.float64]:
    return np.array(
        [
            _level(phi[b : e + 1], x[b : e + 1], int(s))
            for (b, e), s in zip(windows, sides, strict=True)
        ]
    )


def _phases(
    phi_s: NDArray[np.float64], source: str
) -> tuple[float, float, list[tuple[int, int, int]]]:
    """Plateau levels (lo, hi) of ``phi_s`` and its contact phases ``(first, last, side)``.

    Phase ``p`` ends at traversal ``p``; the phase after the last traversal
    (no separation in the record) is left out.
    """
    lo, hi, spread = two_levels(phi_s)
    gap = hi - lo
    if not gap > MIN_SEPARATION * spread:
        raise LogError(
            f"{source}: no usable backlash traversal: the backlash angle"
            f" theta_M - theta_L - T_s/K does not switch between two levels (levels {lo:.4g}"
            f" and {hi:.4g} rad, spread {spread:.3g} rad); the log needs drive-side reversals"
            " that cross the gap (or the model J_M, D_M, K does not fit the log)"
        )
    zone = np.zeros(phi_s.size, dtype=np.int8)
    zone[phi_s < lo + HYSTERESIS * gap] = -1
    zone[phi_s > hi - HYSTERESIS * gap] = 1
    lab = np.flatnonzero(zone)
    z = zone[lab]
    sw = np.flatnonzero(z[1:] != z[:-1])
    phases = [
        (int(lab[sw[p - 1] + 1]) if p else int(lab[0]), int(lab[sw[p]]), int(z[sw[p]]))
        for p in range(sw.size)
    ]
    return lo, hi, phases


def auto_cutoff(phases: list[tuple[int, int, int]], dt: float) -> float:
    """Smoothing cutoff [Hz] matched to the median contact phase (see `TAUS_PER_PHASE`)."""
    if not phases:
        return FIRST_CUTOFFS_HZ[0]
    median = float(np.median([e - b + 1 for b, e, _ in phases])) * dt
    f = TAUS_PER_PHASE / (2.0 * math.pi * median)
    return float(min(max(f, MIN_CUTOFF_HZ), MAX_CUTOFF_NYQUIST * 0.5 / dt))


def _first_pass(phi: NDArray[np.float64], log: Log) -> float:
    """`auto_cutoff` of the phases at the first of `FIRST_CUTOFFS_HZ` that has them (at most it)."""
    tried = [f for f in FIRST_CUTOFFS_HZ if f < MAX_CUTOFF_NYQUIST * 0.5 / log.dt]
    for f in tried[:-1]:
        try:
            phases = _phases(smooth(phi, f, log.dt), log.source)[2]
        except LogError:
            continue
        return min(f, auto_cutoff(phases, log.dt))
    f = tried[-1]
    return min(f, auto_cutoff(_phases(smooth(phi, f, log.dt), log.source)[2], log.dt))


@dataclass(frozen=True)
class _Plateaus:
    cutoff_Hz: float
    phi_s: NDArray[np.float64]
    T_hat: NDArray[np.float64]
    thr: float
    lo: float
    hi: float
    phases: list[tuple[int, int, int]]
    found: list[tuple[int, tuple[int, int]]]  # (phase index, settled window)
    tol: float


def _plateaus(
    phi: NDArray[np.float64], T_s: NDArray[np.float64], cutoff_Hz: float, log: Log
) -> _Plateaus:
    """Contact phases and their settled windows at one smoothing cutoff (module docstring)."""
    phi_s = smooth(phi, cutoff_Hz, log.dt)
    lo, hi, phases = _phases(phi_s, log.source)
    gap = hi - lo
    T_hat = smooth(T_s, cutoff_Hz, log.dt)
    # Torque noise where phi_s is deep in the gap (T_s = 0 there); the gear has
    # let go where T_s_hat last exceeds TORQUE_SIGMAS of it in a phase.
    deep = (phi_s > lo + 0.25 * gap) & (phi_s < hi - 0.25 * gap)
    sigma_T = robust_std(T_hat[deep]) if np.count_nonzero(deep) >= 4 else robust_std(np.diff(T_hat))
    thr = TORQUE_SIGMAS * sigma_T
    ends = []
    for i0, i1, side in phases:
        pushing = np.flatnonzero(side * T_hat[i0 : i1 + 1] > thr)
        ends.append(i0 + int(pushing[-1]) if pushing.size else i1)
    tau = 1.0 / (2.0 * math.pi * cutoff_Hz)
    margin = (
        int(math.ceil(MARGIN_START_TAUS * tau / log.dt)),
        int(math.ceil(MARGIN_END_TAUS * tau / log.dt)),
    )
    shortest = max(MIN_WINDOW, int(math.ceil(MIN_WINDOW_TAUS * tau / log.dt)))
    tol = 0.1 * gap
    found: list[tuple[int, tuple[int, int]]] = []
    for _ in range(ITERATIONS):
        found = []
        for p, (i0, _, side) in enumerate(phases):
            level = hi if side > 0 else lo
            win = None
            for _ in range(ITERATIONS):
                win = _window(phi_s, i0, ends[p], level, tol, margin, shortest)
                if win is None:
                    break
                level = float(np.mean(phi_s[win[0] : win[1] + 1]))
            if win is not None:
                found.append((p, win))
        if not found:
            break
        resid = np.concatenate(
            [phi_s[b : e + 1] - np.mean(phi_s[b : e + 1]) for _, (b, e) in found]
        )
        tol = max(TOL_SIGMAS * robust_std(resid), TOL_FLOOR * gap)
    sides = {phases[p][2] for p, _ in found}
    if sides != {-1, 1}:
        raise LogError(
            f"{log.source}: no settled contact plateau on {'one side' if sides else 'either side'}"
            f" of the gap ({len(phases)} contact phase(s), smoothing cutoff {cutoff_Hz:.3g} Hz);"
            " slow the reversals so that each contact settles after its impact"
        )
    return _Plateaus(cutoff_Hz, phi_s, T_hat, thr, lo, hi, phases, found, tol)


def contact_estimate(
    log: Log,
    model: PlantParams,
    *,
    model_std: Mapping[str, float] | None = None,
    cutoff_Hz: float | None = None,
) -> tuple[BacklashEstimate, ContactSignals]:
    """``eps`` from the plateaus of the backlash angle (see the module docstring).

    Parameters
    ----------
    log : Log
        Record of drive-side velocity control reversing the motor (Fig. 6).
    model : PlantParams
        Motor-side model and gear: ``J_M``, ``D_M``, ``K``, ``c_contact`` (its
        ``eps``, ``J_L``, ``D_L`` are not used).
    model_std : mapping of str to float, optional
        Standard errors of ``J_M, D_M, K, c_contact`` in their SI units
        (missing keys: exact), propagated into the confidence interval.
    cutoff_Hz : float, optional
        Cutoff of the RFOB low-pass that smooths ``T_s_hat`` and ``phi`` for the
        classification [Hz]. Default: `auto_cutoff` of the contact phases
        found with the first of `FIRST_CUTOFFS_HZ` that shows two levels,
        doubled (up to `MAX_CUTOFF_NYQUIST` of Nyquist) while a side has no
        settled window: a contact that settles late needs shorter margins.

    Returns
    -------
    estimate : BacklashEstimate
        Method ``"contact"``; ``details`` holds the plateau ``levels`` [rad] and
        ``sides``, the separate ``ci_statistical`` and ``ci_model`` half-widths
        [rad], the torque noise ``sigma_T_s_hat`` [N m], ``tol`` [rad] and the
        ``cutoff_Hz`` used.
    signals : ContactSignals

    Raises
    ------
    LogError
        If ``phi`` has no two plateau levels, or no settled plateau on one side.
    """
    T_s = torque_balance(log, model)
    phi = backlash_angle(log, model, T_s)
    if cutoff_Hz is not None:
        pl = _plateaus(phi, T_s, cutoff_Hz, log)
    else:
        f, f_max = _first_pass(phi, log), MAX_CUTOFF_NYQUIST * 0.5 / log.dt
        while True:
            try:
                pl = _plateaus(phi, T_s, f, log)
                break
            except LogError:
                if 2.0 * f > f_max:
                    raise
                f *= 2.0
    windows = [w for _, w in pl.found]
    sides = np.array([pl.phases[p][2] for p, _ in pl.found])
    # The angle the samples would show were the gear open (`_level`).
    x_open = backlash_angle(log, model, np.zeros_like(T_s))
    levels = _levels(phi, x_open, windows, sides)

    def eps_of(lv: NDArray[np.float64]) -> float:
        return 0.5 * float(np.mean(lv[sides > 0]) - np.mean(lv[sides < 0]))

    eps = eps_of(levels)
    # Statistical: scatter of the plateau levels of each side (Welch-Satterthwaite
    # dof), plus the encoder resolution: a level may keep up to a count of
    # quantization error when the angles move little during its window, taken
    # as uniform in +-q/2 and independent between plateaus.
    var = {s: _var_of_mean(levels[sides == s]) for s in (1, -1)}
    count = max(grid_step(log.theta_M), grid_step(log.theta_L))
    n_side = {s: np.count_nonzero(sides == s) for s in (1, -1)}
    se2 = 0.25 * (var[1][0] + var[-1][0] + count**2 / 12.0 * (1.0 / n_side[1] + 1.0 / n_side[-1]))
    # Settling: a window that still holds impact bounces or the start of the
    # departure has halves with different levels; their mean difference, taken
    # as a standard error, stands for the bias the band may have let through.
    middle = [(b + e) // 2 for b, e in windows]
    halves = _levels(
        phi, x_open, [(m + 1, e) for m, (_, e) in zip(middle, windows, strict=True)], sides
    ) - _levels(phi, x_open, [(b, m) for m, (b, _) in zip(middle, windows, strict=True)], sides)
    se2 += 0.25 * float(np.mean(halves**2)) * (1.0 / n_side[1] + 1.0 / n_side[-1])
    dof = _welch_dof(var[1], var[-1])
    h_stat = t_quantile(dof) * math.sqrt(se2) if math.isfinite(se2) else math.nan
    # Model: exact sensitivities of the plateau means (phi is linear in J_M, D_M, 1/K, c).
    var_model = 0.0
    for key, std in (model_std or {}).items():
        if key not in _MODEL_KEYS:
            raise ValueError(f"model_std key {key!r} is not one of {list(_MODEL_KEYS)}")
        if not std:
            continue
        step = _REL_STEP * _scale(model, key, log.dt)
        pert = model.replace(**{key: getattr(model, key) + step})
        phi_pert = backlash_angle(log, pert, torque_balance(log, pert))
        x_pert = backlash_angle(log, pert, np.zeros_like(T_s))
        lv = _levels(phi_pert, x_pert, windows, sides)
        var_model += ((eps_of(lv) - eps) / step * float(std)) ** 2
    h_model = t_quantile(math.inf) * math.sqrt(var_model)
    half = math.hypot(h_stat, h_model) if math.isfinite(h_stat) else math.nan

    # Traversal instants from the smoothed torque.
    T_hat, thr = pl.T_hat, pl.thr
    t = log.t[1:-1]
    traversals = []
    for (p, (_, e)), (p_next, (b_next, _)), lv, lv_next in zip(
        pl.found[:-1], pl.found[1:], levels[:-1], levels[1:], strict=True
    ):
        if p_next != p + 1:
            continue
        side = pl.phases[p][2]
        i1 = e
        while i1 + 1 < t.size and side * T_hat[i1 + 1] > thr:
            i1 += 1
        i2 = pl.phases[p][1]
        while i2 < b_next and -side * T_hat[i2] <= thr:
            i2 += 1
        traversals.append((float(t[i1]), float(t[i2]), abs(lv_next - lv)))
    half_widths = np.array([w for _, _, w in traversals]) / 2.0
    estimate = BacklashEstimate(
        method="contact",
        eps=eps,
        eps_std=float(np.std(half_widths, ddof=1)) if half_widths.size > 1 else math.nan,
        ci=(eps - half, eps + half),
        traversals=traversals,
        # The phase after the last traversal has no separation in the record.
        n_rejected=len(pl.phases) + 1 - len(pl.found),
        details={
            "levels": levels.tolist(),
            "sides": sides.tolist(),
            "ci_statistical": h_stat,
            "ci_model": h_model,
            "sigma_T_s_hat": thr / TORQUE_SIGMAS,
            "tol": pl.tol,
            "cutoff_Hz": pl.cutoff_Hz,
        },
    )
    signals = ContactSignals(t=t, phi=phi, phi_s=pl.phi_s, T_s_hat=T_hat, windows=windows)
    return estimate, signals


def _scale(model: PlantParams, key: str, dt: float) -> float:
    """A size of parameter ``key`` for finite differences (phi is linear in each)."""
    floor = {"J_M": 0.0, "D_M": model.J_M / 1.0, "K": 0.0, "c_contact": model.K * dt}[key]
    return max(abs(float(getattr(model, key))), floor)


def _var_of_mean(x: NDArray[np.float64]) -> tuple[float, int]:
    """Variance of the mean of ``x`` and its degrees of freedom (NaN for one value)."""
    if x.size < 2:
        return math.nan, 0
    return float(np.var(x, ddof=1)) / x.size, x.size - 1


def _welch_dof(a: tuple[float, int], b: tuple[float, int]) -> float:
    (va, da), (vb, db) = a, b
    if not (math.isfinite(va) and math.isfinite(vb)) or va + vb == 0.0:
        return math.inf
    return (va + vb) ** 2 / (va**2 / da + vb**2 / db)
