"""Backlash width from drive-side reversals (paper Section II-C, eq. (1), Fig. 6).

With drive-side velocity control reversing the motor, the load is left behind
at each reversal: it separates from one flank of the gap at ``t1`` and the
motor meets it with the other flank at ``t2``. Meanwhile the torsion angle
``dtheta = theta_M - theta_L`` travels across the dead zone, so

    2 eps = |dtheta(t2) - dtheta(t1)|                      (encoder angles, the paper's way)
    2 eps = |integral_{t1}^{t2} (omega_M - omega_L) dt|    (eq. (1))

Detection (``identify_backlash``)
---------------------------------
1. *Contact levels.* In contact the shaft is stiff and ``dtheta = +-eps + T_s/K``
   stays near one of two levels; a two-means split of ``dtheta`` gives them
   (``levels``) and the gap ``G`` between them. A log whose ``dtheta`` is not
   bimodal (gap < ``MIN_SEPARATION`` times the spread of the levels) has no
   usable reversal and is rejected.
2. *Traversals.* A hysteresis switch (thresholds ``HYSTERESIS * G`` inside each
   level) marks every passage from one level to the other; impact bounces
   smaller than that do not trigger it.
3. *Ends.* The torsion velocity is the Savitzky-Golay derivative of ``dtheta``
   over ``smooth`` seconds. From the passage, ``t1`` is found going back while
   the velocity (in the passage's direction) exceeds ``v_th = max(v_frac *
   v_peak, 4 sigma_v)``; ``t2`` going forward likewise, then moved to the
   extreme of the raw ``dtheta`` within one smoothing window (the instant of
   contact; later bounces move away from the flank and are ignored).
4. Widths far from the median (by more than 5 robust standard deviations and
   10 %) are dropped and counted in ``n_rejected``.

Bias
----
The plateau levels themselves are *not* used for the width: they contain the
elastic deflection ``T_s/K`` of the transmitted torque, which is zero only at
``t1`` and ``t2``. Remaining bias: (a) the free flight starts at zero relative
velocity, so ``t1`` is detected after ``dtheta`` moved ``v_th^2 / (2 a)``
(``a`` the relative acceleration; under 0.1 % of the gap in the tests): width
slightly low. (b) If the shaft unwinds faster than ``v_th`` before separating,
part of its deflection ``T_s/K`` is counted: width high by at most that. (c) In
a compliant contact the extreme at ``t2`` is the maximum impact compression,
about ``v_rel sqrt(J_eff/K)``: width high by at most that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.integrate
import scipy.signal
from numpy.typing import NDArray

from twoinertia.errors import LogError
from twoinertia.ident.logs import Log, require_duration

__all__ = ["BacklashResult", "identify_backlash"]

# Hysteresis of the traversal switch, as a fraction of the gap between the levels.
HYSTERESIS = 0.3
# The two contact levels must be apart by this many robust standard deviations.
MIN_SEPARATION = 8.0
# Velocity threshold floor in standard deviations of the differentiated noise.
NOISE_SIGMAS = 4.0
# Outlier rejection of widths: robust standard deviations, and relative floor.
OUTLIER_SIGMAS = 5.0
OUTLIER_REL = 0.1

_MAD_TO_STD = 1.4826


@dataclass(frozen=True, eq=False)
class BacklashResult:
    """Identified backlash.

    Attributes
    ----------
    traversals : list of (float, float, float)
        Per accepted gap crossing: separation time ``t1`` [s], contact time
        ``t2`` [s] and full width ``2 eps`` measured on it [rad].
    eps : float
        Dead-zone half-width, mean width / 2 [rad].
    eps_std : float
        Sample standard deviation of the half-widths [rad] (NaN for one traversal).
    n_traversals : int
        Accepted traversals.
    n_rejected : int
        Traversals dropped (outliers, or cut off by the ends of the record).
    method : str
        ``"angles"`` or ``"integral"``.
    levels : (float, float)
        The two contact levels of ``theta_M - theta_L`` [rad] (include ``T_s/K``).
    notes : list of str
        Remarks on the estimate.
    """

    traversals: list[tuple[float, float, float]]
    eps: float
    eps_std: float
    n_traversals: int
    n_rejected: int
    method: str
    levels: tuple[float, float]
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """SI floats for JSON (NaN becomes None)."""

        def num(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "eps": num(self.eps),
            "eps_std": num(self.eps_std),
            "n_traversals": self.n_traversals,
            "n_rejected": self.n_rejected,
            "method": self.method,
            "levels": [num(v) for v in self.levels],
            "traversals": [
                {"t1": num(a), "t2": num(b), "width": num(w)} for a, b, w in self.traversals
            ],
            "notes": list(self.notes),
        }


def _robust_std(x: NDArray[np.float64]) -> float:
    return float(_MAD_TO_STD * np.median(np.abs(x - np.median(x)))) if x.size else 0.0


def _two_levels(x: NDArray[np.float64]) -> tuple[float, float, float]:
    """Two-means split of ``x``; returns the levels (lo, hi) and their spread.

    Cluster medians and MADs keep the few samples in transit from pulling the levels.
    """
    lo, hi = np.percentile(x, [5.0, 95.0])
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        a, b = x[x < mid], x[x >= mid]
        if a.size == 0 or b.size == 0:
            break
        new = float(np.median(a)), float(np.median(b))
        if new == (lo, hi):
            break
        lo, hi = new
    mid = 0.5 * (lo + hi)
    spread = max(_robust_std(x[x < mid]), _robust_std(x[x >= mid]))
    return float(lo), float(hi), spread


def identify_backlash(
    log: Log,
    *,
    method: str = "angles",
    smooth: float = 2.5e-3,
    v_frac: float = 0.05,
) -> BacklashResult:
    """Identify the dead-zone half-width ``eps`` from a log with drive-side reversals.

    Parameters
    ----------
    log : Log
        Record of drive-side velocity control reversing the motor, so that
        ``theta_M - theta_L`` crosses the gap back and forth (Fig. 6).
    method : {"angles", "integral"}
        ``"angles"``: ``|dtheta(t2) - dtheta(t1)|`` from the encoder angles (the
        paper's experiments). ``"integral"``: eq. (1), the integral of
        ``omega_M - omega_L`` (angles differentiated with `numpy.gradient`)
        from ``t1`` to ``t2``.
    smooth : float
        Length of the Savitzky-Golay window for the torsion velocity [s]
        (at least 5 samples).
    v_frac : float
        Velocity threshold for the ends of a crossing, as a fraction of the
        crossing's peak torsion velocity [-].

    Returns
    -------
    BacklashResult

    Raises
    ------
    LogError
        If the log has no usable gap crossing (no reversal, no backlash, or
        crossings cut off by the ends of the record), or is too short.

    Notes
    -----
    Algorithm and its bias: see the module docstring.
    """
    if method not in ("angles", "integral"):
        raise ValueError(f"method must be 'angles' or 'integral', got {method!r}")
    if not 0.0 < v_frac < 1.0:
        raise ValueError(f"v_frac must be in (0, 1), got {v_frac!r}")
    win = max(5, int(round(smooth / log.dt)) | 1)
    require_duration(log, 4 * win, f"smooth={smooth} s ({win} samples)")
    dth = log.dtheta
    n = dth.size
    notes: list[str] = []

    d2 = np.diff(dth, 2)
    sigma = _robust_std(d2) / math.sqrt(6.0)
    step = np.abs(np.diff(dth))
    step = step[step > 0]
    q = float(np.min(step)) if step.size else 0.0
    sigma = max(sigma, q / math.sqrt(12.0), 1e-15)

    lo, hi, spread = _two_levels(dth)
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
    if method == "integral":
        w_rel = np.gradient(log.theta_M, log.dt) - np.gradient(log.theta_L, log.dt)

    found: list[tuple[float, float, float]] = []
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
        i2 = a + int(np.argmax(s * dth[a:b]))
        if method == "angles":
            width = abs(float(dth[i2] - dth[i1]))
        else:
            width = abs(float(scipy.integrate.trapezoid(w_rel[i1 : i2 + 1], dx=log.dt)))
        found.append((float(log.t[i1]), float(log.t[i2]), width))

    if not found:
        raise LogError(
            f"{log.source}: no usable backlash traversal: {switch.size} gap crossing(s) found,"
            f" {cut} cut off by the ends of the record; record complete reversals"
        )
    widths = np.array([w for _, _, w in found])
    med = float(np.median(widths))
    tol = max(OUTLIER_SIGMAS * _robust_std(widths), OUTLIER_REL * med)
    keep = np.abs(widths - med) <= tol
    traversals = [tr for tr, ok in zip(found, keep, strict=True) if ok]
    if cut:
        notes.append(f"{cut} crossing(s) cut off by the ends of the record were skipped")
    if np.count_nonzero(~keep):
        notes.append(f"{np.count_nonzero(~keep)} crossing(s) with outlying width were dropped")
    half = widths[keep] / 2.0
    if half.size == 1:
        notes.append("one traversal only: eps_std undefined")
    return BacklashResult(
        traversals=traversals,
        eps=float(np.mean(half)),
        eps_std=float(np.std(half, ddof=1)) if half.size > 1 else math.nan,
        n_traversals=int(half.size),
        n_rejected=int(cut + np.count_nonzero(~keep)),
        method=method,
        levels=(lo, hi),
        notes=notes,
    )
