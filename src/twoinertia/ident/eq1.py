"""The paper's backlash estimators, eq. (1): angles at t1, t2 and the integral (Section II-C).

With drive-side velocity control reversing the motor, the load is left behind
at each reversal: it separates from one flank of the gap at ``t1`` and the
motor meets it with the other flank at ``t2``. Meanwhile the torsion angle
``dtheta = theta_M - theta_L`` travels across the dead zone, so

    2 eps = |dtheta(t2) - dtheta(t1)|                      (encoder angles, the paper's way)
    2 eps = |integral_{t1}^{t2} (omega_M - omega_L) dt|    (eq. (1))

Detection, from the angles alone
--------------------------------
1. *Contact levels.* In contact the shaft is stiff and ``dtheta = +-eps + T_s/K``
   stays near one of two levels; a two-means split of ``dtheta`` gives them
   and the gap ``G`` between them. A log whose ``dtheta`` is not bimodal (gap
   < ``MIN_SEPARATION`` times the spread of the levels) has no usable reversal.
2. *Traversals.* A hysteresis switch (thresholds ``HYSTERESIS * G`` inside each
   level) marks every passage from one level to the other.
3. *Ends.* The torsion velocity is the Savitzky-Golay derivative of ``dtheta``
   over ``smooth`` seconds. From the passage, ``t1`` is found going back while
   the velocity (in the passage's direction) exceeds ``v_th = max(v_frac *
   v_peak, 4 sigma_v)``; ``t2`` going forward likewise, then moved to the
   extreme of the raw ``dtheta`` within one smoothing window.
4. Widths far from the median (by more than 5 robust standard deviations and
   10 %) are dropped.

Where they stop holding
-----------------------
Both count elastic deflection: ``t2`` at the extreme of the torsion after
contact includes the impact compression ``v_rel sqrt(J_eff / K)`` (``v_rel``
the relative velocity at contact, ``J_eff = J_M J_L / (J_M + J_L)`` for a
free motor, more when the motor is held by its loop), and ``t1`` at the start
of the unwinding includes part of the deflection ``T_s / K``. Both grow with
the reversal acceleration (``v_rel ~ sqrt(4 a eps)``) and fall with ``K``:
within 2 % only for gentle reversals on stiff gears (the measured table is in
`twoinertia.ident.backlash`). `twoinertia.ident.contact` has no such bias.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.integrate
import scipy.signal
from numpy.typing import NDArray

from twoinertia.errors import LogError
from twoinertia.ident._stats import mean_interval, robust_std, two_levels
from twoinertia.ident.estimates import BacklashEstimate
from twoinertia.ident.logs import Log, require_duration

__all__ = ["METHODS", "paper_estimates"]

METHODS = ("angles", "integral")
# Hysteresis of the traversal switch, as a fraction of the gap between the levels.
HYSTERESIS = 0.3
# The two contact levels must be apart by this many robust standard deviations.
MIN_SEPARATION = 8.0
# Velocity threshold floor in standard deviations of the differentiated noise.
NOISE_SIGMAS = 4.0
# Outlier rejection of widths: robust standard deviations, and relative floor.
OUTLIER_SIGMAS = 5.0
OUTLIER_REL = 0.1
# Window after contact searched for the torsion ringing [s].
RING_WINDOW = 0.05


def _noise_sigma(dth: NDArray[np.float64]) -> float:
    """Per-sample noise of ``dth`` [rad]: white-noise part, floored by the quantization step."""
    sigma = robust_std(np.diff(dth, 2)) / math.sqrt(6.0)
    step = np.abs(np.diff(dth))
    step = step[step > 0]
    q = float(np.min(step)) if step.size else 0.0
    return max(sigma, q / math.sqrt(12.0), 1e-15)


def paper_estimates(
    log: Log, *, smooth: float = 2.5e-3, v_frac: float = 0.05
) -> tuple[dict[str, BacklashEstimate], tuple[float, float], dict[str, float]]:
    """Eq. (1) by both of the paper's methods on the same detected traversals.

    Parameters
    ----------
    log : Log
        Record of drive-side velocity control reversing the motor (Fig. 6).
    smooth : float
        Length of the Savitzky-Golay window for the torsion velocity [s]
        (at least 5 samples).
    v_frac : float
        Velocity threshold for the ends of a crossing, as a fraction of the
        crossing's peak torsion velocity [-].

    Returns
    -------
    estimates : dict of str to BacklashEstimate
        ``"angles"`` and ``"integral"``.
    levels : (float, float)
        The two contact levels of ``dtheta`` [rad] (they include ``T_s/K``).
    impact : dict of str to float
        ``v_rel`` (median torsion velocity at ``t2`` [rad/s]) and
        ``f_ring_Hz`` (median frequency of the torsion ringing after contact,
        NaN if not seen), for the bias notes of `twoinertia.ident.backlash`.

    Raises
    ------
    LogError
        If the log has no usable gap crossing, or is too short.
    """
    if not 0.0 < v_frac < 1.0:
        raise ValueError(f"v_frac must be in (0, 1), got {v_frac!r}")
    win = max(5, int(round(smooth / log.dt)) | 1)
    require_duration(log, 4 * win, f"smooth={smooth} s ({win} samples)")
    dth = log.dtheta
    n = dth.size
    sigma = _noise_sigma(dth)

    lo, hi, spread = two_levels(dth)
    gap = hi - lo
    if not gap > MIN_SEPARATION * max(spread, sigma):
        raise LogError(
            f"{log.source}: no usable backlash traversal: theta_M - theta_L does not switch between"
            f" two contact levels (levels {lo:.4g} and {hi:.4g} rad,"
            f" spread {max(spread, sigma):.3g} rad);"
            " the log needs drive-side reversals that cross the gap"
        )

    zone = np.zeros(n, dtype=np.int8)
    zone[dth < lo + HYSTERESIS * gap] = -1
    zone[dth > hi - HYSTERESIS * gap] = 1
    labelled = np.flatnonzero(zone)
    z = zone[labelled]
    switch = np.flatnonzero(z[1:] != z[:-1])

    v = scipy.signal.savgol_filter(dth, win, 2, deriv=1, delta=log.dt)
    sigma_v = sigma * math.sqrt(12.0 / (win * (win**2 - 1))) / log.dt
    w_rel = np.gradient(log.theta_M, log.dt) - np.gradient(log.theta_L, log.dt)

    found: list[tuple[int, int]] = []
    v_contact: list[float] = []
    f_ring: list[float] = []
    cut = 0
    for m in switch:
        j, k = int(labelled[m]), int(labelled[m + 1])
        s = float(z[m + 1])
        sv = s * v
        v_th = max(v_frac * float(np.max(sv[j : k + 1])), NOISE_SIGMAS * sigma_v)
        i1 = j
        while i1 > 0 and sv[i1 - 1] > v_th:
            i1 -= 1
        i2 = k
        while i2 < n - 1 and sv[i2 + 1] > v_th:
            i2 += 1
        if i1 == 0 or i2 >= n - 1 - win:
            cut += 1
            continue
        a, b = max(i2 - win, k), min(i2 + win + 1, n)
        i_ext = a + int(np.argmax(s * dth[a:b]))
        # Impact speed: the torsion velocity where it crosses the contact level's
        # hysteresis line (the other flank is met shortly after).
        v_contact.append(float(np.max(sv[k : i_ext + 1])))
        f_ring.append(_ring_frequency(sv[i_ext:], log.dt))
        found.append((i1, i_ext))

    if not found:
        raise LogError(
            f"{log.source}: no usable backlash traversal: {switch.size} gap crossing(s) found,"
            f" {cut} cut off by the ends of the record; record complete reversals"
        )
    widths = {
        "angles": np.array([abs(float(dth[i2] - dth[i1])) for i1, i2 in found]),
        "integral": np.array(
            [
                abs(float(scipy.integrate.trapezoid(w_rel[i1 : i2 + 1], dx=log.dt)))
                for i1, i2 in found
            ]
        ),
    }
    out: dict[str, BacklashEstimate] = {}
    for method, w in widths.items():
        med = float(np.median(w))
        keep = np.abs(w - med) <= max(OUTLIER_SIGMAS * robust_std(w), OUTLIER_REL * med)
        eps, eps_std, ci = mean_interval(w[keep] / 2.0)
        out[method] = BacklashEstimate(
            method=method,
            eps=eps,
            eps_std=eps_std,
            ci=ci,
            traversals=[
                (float(log.t[i1]), float(log.t[i2]), float(wi))
                for (i1, i2), wi, ok in zip(found, w, keep, strict=True)
                if ok
            ],
            n_rejected=int(cut + np.count_nonzero(~keep)),
        )
    rings = np.array([f for f in f_ring if math.isfinite(f)])
    impact = {
        "v_rel": float(np.median(v_contact)),
        "f_ring_Hz": float(np.median(rings)) if rings.size else math.nan,
    }
    return out, (lo, hi), impact


def _ring_frequency(v: NDArray[np.float64], dt: float) -> float:
    """Frequency [Hz] of the oscillation starting at the first sample of ``v`` (NaN if none).

    ``v`` is the torsion velocity from the torsion's extreme after contact: its
    sign changes at each later extreme; the second change closes one period.
    Only the first `RING_WINDOW` seconds are searched.
    """
    s = np.signbit(v[1 : 1 + int(RING_WINDOW / dt)])
    flips = np.flatnonzero(s[1:] != s[:-1]) + 1  # v changes sign between [k] and [k + 1]
    if flips.size < 2 or flips[0] < 2:
        return math.nan
    return 1.0 / ((float(flips[1]) + 0.5) * dt)
