"""Frequency-response estimation and the two-inertia fit (paper Section II-B, Figs. 4-5, Table I).

`estimate_frf` turns a log of a torque excitation into FRFs from the motor
torque ``tau_M`` to the motor angle, the load angle and the torsion angle;
`fit_two_inertia` fits the linear model of Fig. 3 (backlash left out) to them.

Model (Fig. 3 without the dead zone), with the torque ``T`` held constant over
each sample period (zero-order hold):

    theta_M / T = (J_L s^2 + D_L s + K) / Delta(s)
    theta_L / T = K / Delta(s)
    Delta(s)    = (J_M s^2 + D_M s + K)(J_L s^2 + D_L s + K) - K^2

optionally times ``exp(-s T_d)``. Undamped antiresonance ``w_a^2 = K / J_L``
(the zero of theta_M/T) and resonance ``w_r^2 = K (1/J_M + 1/J_L)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal
from numpy.typing import NDArray

from twoinertia.ident.logs import Log, LogError, require_duration
from twoinertia.params import PlantParams

__all__ = ["FRF", "FitResult", "estimate_frf", "fit_two_inertia", "two_inertia_response"]

# Welch estimate: fewest averaged segments accepted (coherence of a single
# segment is identically 1 and says nothing).
MIN_AVERAGES = 4
# Periodic averaging: a bin counts as excited when its input amplitude exceeds
# this fraction of the largest one.
EXCITED_REL = 1e-2
# Fit weights 1/sqrt(rel_std^2 + REL_FLOOR^2): the floor stands for model error,
# so points measured better than 1 % all count alike (relative error) instead of
# a few ultra-clean low-frequency points dominating.
REL_FLOOR = 1e-2
# A fitted parameter whose relative standard error exceeds this is flagged.
POOR_REL_STD = 0.2
# Largest delay the automatic start looks for [samples].
MAX_DELAY_SAMPLES = 20

_NAMES = ("J_M", "J_L", "K", "D_M", "D_L")


@dataclass(frozen=True, eq=False)
class FRF:
    """Measured frequency responses from the motor torque.

    Attributes
    ----------
    f : ndarray
        Frequencies [Hz], > 0.
    H_M, H_L, H_tors : ndarray of complex
        theta_M/tau_M, theta_L/tau_M and (theta_M - theta_L)/tau_M [rad/(N m)].
    coh_M, coh_L, coh_tors : ndarray
        Magnitude-squared coherence [-] (Welch), or for periodic averaging the
        equivalent value ``1 / (1 + 2 n r^2)`` from the relative noise ``r``
        over ``n`` periods (the inverse of the Welch random-error formula).
    rel_std_M, rel_std_L, rel_std_tors : ndarray
        Relative standard error of each H [-].
    dt : float
        Sampling period of the log [s].
    n_averages : int
        Number of averaged segments or periods.
    method : str
        ``"welch"`` (H1 with coherence) or ``"periodic"``.
    """

    f: NDArray[np.float64]
    H_M: NDArray[np.complex128]
    H_L: NDArray[np.complex128]
    H_tors: NDArray[np.complex128]
    coh_M: NDArray[np.float64]
    coh_L: NDArray[np.float64]
    coh_tors: NDArray[np.float64]
    rel_std_M: NDArray[np.float64]
    rel_std_L: NDArray[np.float64]
    rel_std_tors: NDArray[np.float64]
    dt: float
    n_averages: int
    method: str

    def good_band(self, threshold: float = 0.9) -> tuple[float, float]:
        """Frequency band where H_M and H_L are both well measured.

        Parameters
        ----------
        threshold : float
            Coherence threshold [-].

        Returns
        -------
        (f_lo, f_hi) : tuple of float
            Start of the first and end of the last run of at least three
            consecutive frequencies with ``min(coh_M, coh_L) >= threshold``
            [Hz]. Narrower dips inside (the antiresonance of H_M) stay in the
            band; the fit down-weights them through ``rel_std``.

        Raises
        ------
        LogError
            If no such run exists.
        """
        ok = np.minimum(self.coh_M, self.coh_L) >= threshold
        run = ok[:-2] & ok[1:-1] & ok[2:] if ok.size >= 3 else np.zeros(0, bool)
        idx = np.flatnonzero(run)
        if idx.size == 0:
            best = float(np.max(np.minimum(self.coh_M, self.coh_L))) if self.f.size else 0.0
            raise LogError(
                f"no frequency band with coherence >= {threshold} (best {best:.3f}):"
                " excite harder, average longer, or check the columns"
            )
        return float(self.f[idx[0]]), float(self.f[idx[-1] + 2])

    def to_dict(self) -> dict[str, Any]:
        """Plain lists (complex as magnitude [rad/(N m)] and phase [rad]) for JSON."""
        out: dict[str, Any] = {"f": self.f.tolist(), "dt": self.dt, "method": self.method}
        out["n_averages"] = self.n_averages
        for k in ("M", "L", "tors"):
            h = getattr(self, f"H_{k}")
            out[f"mag_{k}"] = np.abs(h).tolist()
            out[f"phase_{k}"] = np.angle(h).tolist()
            out[f"coh_{k}"] = getattr(self, f"coh_{k}").tolist()
        return out


def _welch_frf(log: Log, nperseg: int | None, window: str) -> FRF:
    n, fs = log.n, 1.0 / log.dt
    if nperseg is None:
        nperseg = max(64, 2 ** int(math.floor(math.log2(max(n / 8.0, 1.0)))))
    nperseg = int(nperseg)
    if nperseg < 8:
        raise LogError(f"nperseg must be >= 8 samples, got {nperseg}")
    step = nperseg - nperseg // 2
    need = nperseg + (MIN_AVERAGES - 1) * step
    require_duration(
        log,
        need,
        f"nperseg={nperseg} (resolution {fs / nperseg:.4g} Hz) with {MIN_AVERAGES} averages",
    )
    n_avg = 1 + (n - nperseg) // step
    # Linear detrend per segment: the rigid-body mode makes the angles drift.
    kw = dict(fs=fs, window=window, nperseg=nperseg, noverlap=nperseg // 2, detrend="linear")
    u = log.tau_M
    f, Puu = scipy.signal.welch(u, **kw)
    keep = f > 0
    out: dict[str, Any] = {}
    # Estimate from the differenced angles, then divide the difference operator
    # out exactly: an LTI filter on the output leaves H and the coherence as
    # they are, but the flatter spectrum leaks far less from the rigid-body
    # drift into the low-frequency bins than the angles' 1/f^2 spectrum.
    diff = 1.0 - np.exp(-2j * np.pi * f * log.dt)
    for k, y in (("M", log.theta_M), ("L", log.theta_L), ("tors", log.dtheta)):
        yd = np.diff(y, prepend=y[0])
        _, Puy = scipy.signal.csd(u, yd, **kw)
        _, Pyy = scipy.signal.welch(yd, **kw)
        with np.errstate(divide="ignore", invalid="ignore"):
            H = Puy / Puu / diff
            coh = np.clip(np.abs(Puy) ** 2 / (Puu * Pyy), 0.0, 1.0)
            coh = np.where(np.isfinite(coh), coh, 0.0)
            rel = np.sqrt((1.0 - coh) / (2.0 * n_avg * coh))
        out[f"H_{k}"] = H[keep]
        out[f"coh_{k}"] = coh[keep]
        out[f"rel_std_{k}"] = np.where(np.isfinite(rel), rel, np.inf)[keep]
    return FRF(f=f[keep], dt=log.dt, n_averages=n_avg, method="welch", **out)


def _grid_step(y: NDArray[np.float64]) -> float:
    """Quantization step of ``y`` [its unit] if its values lie on a uniform grid, else 0."""
    d = np.abs(np.diff(y.ravel()))
    d = d[d > 0]
    if d.size == 0:
        return 0.0
    q = float(np.min(d))
    k = (y - y.flat[0]) / q
    return q if np.allclose(k, np.round(k), rtol=0.0, atol=1e-3) else 0.0


def _periodic_frf(log: Log, period: int, skip_periods: int) -> FRF:
    n, P = log.n, int(period)
    if P < 4:
        raise LogError(f"period must be >= 4 samples, got {period}")
    if n % P:
        raise LogError(
            f"{log.source}: record of {n} samples is not a whole number of periods of {P}"
            f" samples ({n % P} left over); trim it to {n - n % P} samples"
        )
    require_duration(
        log, (skip_periods + 2) * P, f"period={P} with {skip_periods} skipped + 2 averaged periods"
    )
    n_per = n // P - skip_periods
    seg = slice(skip_periods * P, n)
    U = np.fft.rfft(log.tau_M[seg].reshape(n_per, P), axis=1)
    Ubar = U.mean(axis=0)
    mag = np.abs(Ubar)
    bins = np.flatnonzero(mag > EXCITED_REL * np.max(mag[1:]))
    bins = bins[bins > 0]
    f = bins / (P * log.dt)
    out: dict[str, Any] = {}
    for k, y in (("M", log.theta_M), ("L", log.theta_L), ("tors", log.dtheta)):
        # Steady state is periodic plus the rigid-body drift. A line fitted to
        # the samples would itself contain a sawtooth of the periodic part;
        # fit it to the period means, which a periodic signal leaves flat.
        yp = y[seg].reshape(n_per, P)
        means = yp.mean(axis=1)
        slope = np.polyfit(np.arange(n_per) * P, means, 1)[0] if n_per > 1 else 0.0
        yp = yp - slope * np.arange(n_per * P).reshape(n_per, P)
        Y = np.fft.rfft(yp, axis=1)[:, bins]
        H = Y.mean(axis=0) / Ubar[bins]
        resid = Y - H * U[:, bins]
        # Without dither the quantization error repeats with the excitation and
        # the scatter over periods misses it: add the white-noise model of the
        # encoder step q, q^2/12 per sample, when the angles lie on a grid.
        q = _grid_step(y[seg])
        var = np.sum(np.abs(resid) ** 2, axis=0) / (n_per - 1) + P * q**2 / 12.0
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.sqrt(var / n_per) / np.abs(Ubar[bins]) / np.abs(H)
        rel = np.where(np.isfinite(rel), rel, np.inf)
        out[f"H_{k}"] = H
        out[f"rel_std_{k}"] = rel
        out[f"coh_{k}"] = 1.0 / (1.0 + 2.0 * n_per * rel**2)
    return FRF(f=f, dt=log.dt, n_averages=n_per, method="periodic", **out)


def estimate_frf(
    log: Log,
    *,
    nperseg: int | None = None,
    period: int | None = None,
    window: str = "hann",
    skip_periods: int = 1,
) -> FRF:
    """Estimate the FRFs from ``tau_M`` to ``theta_M``, ``theta_L`` and ``theta_M - theta_L``.

    Parameters
    ----------
    log : Log
        Record of a zero-mean torque excitation (random or multisine).
    nperseg : int, optional
        Welch segment length [samples]; resolution ``1/(nperseg dt)`` [Hz].
        Default: the largest power of two giving at least 15 segments.
    period : int, optional
        Period of a periodic (multisine) excitation [samples]. If given, the
        record must hold a whole number of periods; the periods are averaged
        and transformed (no window, no leakage) and only excited bins are kept.
    window : str
        Welch window (`scipy.signal.get_window` name).
    skip_periods : int
        Periodic mode: leading periods dropped as transient.

    Returns
    -------
    FRF

    Raises
    ------
    LogError
        If the record is too short for the requested resolution (the message
        says how long it must be) or not a whole number of periods.

    Notes
    -----
    Welch: H1 = S_uy / S_uu with coherence |S_uy|^2 / (S_uu S_yy), linear
    detrend per segment, 50 % overlap, computed for the differenced angle
    ``y[k] - y[k-1]`` and divided by ``1 - exp(-j w dt)`` (less leakage of the
    rigid-body drift); relative random error
    ``sqrt((1 - coh) / (2 n coh))`` (Bendat and Piersol). Periodic: H is the
    ratio of the period-averaged spectra, its noise the scatter of the
    per-period residuals ``Y_p - H U_p``.
    """
    if period is not None:
        return _periodic_frf(log, period, skip_periods)
    return _welch_frf(log, nperseg, window)


def _state_space(J_M: float, J_L: float, K: float, D_M: float, D_L: float):
    A = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [-K / J_M, -D_M / J_M, K / J_M, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [K / J_L, 0.0, -K / J_L, -D_L / J_L],
        ]
    )
    B = np.array([0.0, 1.0 / J_M, 0.0, 0.0])
    return A, B


def two_inertia_response(
    f: NDArray[np.float64],
    J_M: float,
    J_L: float,
    K: float,
    D_M: float,
    D_L: float,
    *,
    T_d: float = 0.0,
    dt: float | None = None,
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """Model FRFs theta_M/T and theta_L/T of the linear two-inertia plant.

    Parameters
    ----------
    f : ndarray
        Frequencies [Hz].
    J_M, J_L : float
        Inertias [kg m^2].
    K : float
        Torsional rigidity [N m/rad].
    D_M, D_L : float
        Viscous friction [N m s/rad].
    T_d : float
        Pure delay [s].
    dt : float, optional
        If given, the response of the sampled system with the torque held over
        each period ``dt`` [s] (exact zero-order-hold equivalent, as measured
        from sampled data); otherwise the continuous-time response.

    Returns
    -------
    (H_M, H_L) : tuple of ndarray of complex
        [rad/(N m)].
    """
    w = 2.0 * np.pi * np.asarray(f, dtype=float)
    if dt is None:
        s = 1j * w
        zm = J_M * s**2 + D_M * s + K
        zl = J_L * s**2 + D_L * s + K
        delta = zm * zl - K**2
        H_M, H_L = np.asarray(zl / delta, dtype=complex), np.asarray(K / delta, dtype=complex)
    else:
        A, B = _state_space(J_M, J_L, K, D_M, D_L)
        M = np.zeros((5, 5))
        M[:4, :4], M[:4, 4] = A, B
        E = scipy.linalg.expm(M * dt)
        Ad, Bd = E[:4, :4], E[:4, 4]
        z = np.exp(1j * w * dt)
        X = np.linalg.solve(
            z[:, None, None] * np.eye(4) - Ad, np.broadcast_to(Bd, (z.size, 4))[..., None]
        )
        H_M, H_L = X[:, 0, 0], X[:, 2, 0]
    if T_d:
        d = np.exp(-1j * w * T_d)
        H_M, H_L = H_M * d, H_L * d
    return H_M, H_L


@dataclass(frozen=True, eq=False)
class FitResult:
    """Two-inertia parameters fitted to an `FRF`.

    Attributes
    ----------
    J_M, J_L : float
        Inertias [kg m^2].
    K : float
        Torsional rigidity [N m/rad].
    D_M, D_L : float
        Viscous friction [N m s/rad].
    T_d : float or None
        Fitted pure delay [s] beyond the zero-order hold, None if not fitted.
    std : dict of str to float
        Standard errors in the parameters' units, from the Jacobian and the
        residual variance (approximate: neighbouring Welch bins correlate).
    rel_residual : float
        Weighted RMS of the relative error ``|H_fit - H| / |H|`` over the band
        of H_M and H_L [-].
    f_resonance_Hz, f_antiresonance_Hz : float
        Undamped ``sqrt(K (1/J_M + 1/J_L)) / (2 pi)`` and ``sqrt(K/J_L) / (2 pi)`` [Hz].
    band : tuple of float
        Fitted band (f_lo, f_hi) [Hz].
    n_points : int
        Frequencies used.
    dt : float or None
        Sampling period the zero-order-hold model used [s], None if continuous.
    notes : list of str
        What the data cannot determine, and poorly determined parameters.
    """

    J_M: float
    J_L: float
    K: float
    D_M: float
    D_L: float
    T_d: float | None
    std: dict[str, float]
    rel_residual: float
    f_resonance_Hz: float
    f_antiresonance_Hz: float
    band: tuple[float, float]
    n_points: int
    dt: float | None
    notes: list[str] = field(default_factory=list)

    def to_params(self, eps: float = PlantParams.eps, c_contact: float = 0.0) -> PlantParams:
        """`PlantParams` with the fitted values and the given backlash half-width ``eps`` [rad]."""
        return PlantParams(
            J_M=self.J_M,
            J_L=self.J_L,
            D_M=self.D_M,
            D_L=self.D_L,
            K=self.K,
            eps=eps,
            c_contact=c_contact,
        )

    def response(
        self, f: NDArray[np.float64]
    ) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
        """Fitted model FRFs (H_M, H_L) at ``f`` [Hz], as in the fit (hold and delay included)."""
        return two_inertia_response(
            f, self.J_M, self.J_L, self.K, self.D_M, self.D_L, T_d=self.T_d or 0.0, dt=self.dt
        )

    def to_dict(self) -> dict[str, Any]:
        """SI floats for JSON: parameters, ``std_<name>``, frequencies, residual, notes."""
        out: dict[str, Any] = {k: float(getattr(self, k)) for k in _NAMES}
        if self.T_d is not None:
            out["T_d"] = float(self.T_d)
        for k, v in self.std.items():
            out[f"std_{k}"] = float(v) if math.isfinite(v) else None
        out.update(
            f_resonance_Hz=self.f_resonance_Hz,
            f_antiresonance_Hz=self.f_antiresonance_Hz,
            rel_residual=self.rel_residual,
            band_Hz=list(self.band),
            n_points=self.n_points,
            notes=list(self.notes),
        )
        return out


def _peak_refine(x: NDArray[np.float64], y: NDArray[np.float64], i: int) -> float:
    """Parabolic vertex through (i-1, i, i+1) on a log-frequency axis."""
    if i <= 0 or i >= x.size - 1:
        return float(x[i])
    lx = np.log(x[i - 1 : i + 2])
    c = np.polyfit(lx - lx[1], y[i - 1 : i + 2], 2)
    if c[0] == 0:
        return float(x[i])
    v = -c[1] / (2 * c[0])
    return float(np.exp(lx[1] + np.clip(v, lx[0] - lx[1], lx[2] - lx[1])))


def _initial_guesses(f, H_M, H_L, dt, notes) -> list[NDArray[np.float64]]:
    w = 2 * np.pi * f
    if dt is not None:
        # Undo the hold's half-sample delay so the asymptotes have their continuous phase.
        h = np.exp(0.5j * w * dt)
        H_M, H_L = H_M * h, H_L * h
    gL = np.log(np.abs(H_L) * w**2)
    gM = np.log(np.abs(H_M) * w**2)
    ir = int(np.argmax(gL))
    w_r = 2 * np.pi * _peak_refine(f, gL, ir)
    below = np.flatnonzero(f < f[ir])
    if below.size < 3 or ir >= f.size - 1:
        raise LogError(
            f"fit band {f[0]:.4g}-{f[-1]:.4g} Hz does not bracket the resonance (peak of"
            f" |theta_L/T| w^2 at {f[ir]:.4g} Hz, the band edge); widen the band or the excitation"
        )
    ia = int(below[np.argmin(gM[below])])
    w_a = 2 * np.pi * _peak_refine(f, -gM, ia)
    if ia == 0:
        notes.append("antiresonance at the lower band edge: J_M/J_L split is uncertain")
    low = np.flatnonzero(w < 0.3 * w_a)
    if low.size < 3:
        low = below[: max(3, below.size // 4)]
    inv = 1.0 / H_L[low]
    wl = w[low]
    J_sum = float(np.median(-inv.real / (wl**2 * (1.0 - (wl / w_r) ** 2))))
    if not J_sum > 0:
        J_sum = float(np.median(1.0 / (np.abs(H_L[low]) * wl**2)))
    D_sum = float(np.median(inv.imag / wl))
    ratio = max(w_r**2 / w_a**2, 1.0 + 1e-3)
    J_M = J_sum / ratio
    J_L = J_sum - J_M
    K = J_L * w_a**2
    # Resonance damping from the half-power width of the load-side peak, split
    # in proportion to the inertias (mass-proportional damping D_i = 2 zeta w_r J_i).
    half = gL[ir] - 0.5 * math.log(2.0)
    lo = ir
    while lo > 0 and gL[lo] > half:
        lo -= 1
    hi = ir
    while hi < f.size - 1 and gL[hi] > half:
        hi += 1
    zeta = max((w[hi] - w[lo]) / (2 * w_r), 1e-4)
    guesses = [np.array([J_M, J_L, K, 2 * zeta * w_r * J_M, 2 * zeta * w_r * J_L])]
    if D_sum > 0:
        guesses.append(np.array([J_M, J_L, K, D_sum * J_M / J_sum, D_sum * J_L / J_sum]))
    guesses.append(np.array([J_M, J_L, K, 1e-3 * math.sqrt(K * J_M), 1e-3 * math.sqrt(K * J_L)]))
    return guesses


def fit_two_inertia(
    frf: FRF,
    *,
    band: tuple[float, float] | None = None,
    delay: bool = False,
    initial: PlantParams | Mapping[str, float] | None = None,
    zoh: bool = True,
) -> FitResult:
    """Fit J_M, J_L, K, D_M, D_L (and a delay) jointly to H_M and H_L.

    Parameters
    ----------
    frf : FRF
        Measured responses, e.g. from `estimate_frf`.
    band : (float, float), optional
        Frequency band [Hz]. Default ``frf.good_band(0.9)``.
    delay : bool
        Also fit a pure delay ``T_d`` [s].
    initial : PlantParams or mapping, optional
        Start values (keys J_M, J_L, K, D_M, D_L, optionally T_d) instead of
        the data-driven initialisation.
    zoh : bool
        Model the sampled system with the torque held over ``frf.dt`` (exact
        zero-order-hold equivalent). The hold delays by half a sample; with
        ``zoh=False`` that shows up in ``T_d`` or biases the damping.

    Returns
    -------
    FitResult

    Raises
    ------
    LogError
        If the band holds too few points or does not bracket the resonance.

    Notes
    -----
    Weighted nonlinear least squares (`scipy.optimize.least_squares`) on the
    log-parameters. Residuals are the real and imaginary parts of the relative
    complex error ``(H_fit - H) / |H|`` of both responses, weighted by
    ``1 / sqrt(rel_std^2 + REL_FLOOR^2)``, so low and high frequencies count
    alike and poorly coherent points (the antiresonance dip) little.

    Initialisation: resonance ``w_r`` at the peak of ``|H_L| w^2``,
    antiresonance ``w_a`` at the dip of ``|H_M| w^2`` below it, the total
    inertia from the low-frequency asymptote ``H ~ -1/((J_M + J_L) w^2)``;
    then ``J_M = (J_M + J_L) w_a^2 / w_r^2``, ``K = J_L w_a^2``. Several damping
    starts are tried and the lowest cost kept.
    """
    notes: list[str] = []
    if band is None:
        band = frf.good_band(0.9)
    f_lo, f_hi = float(band[0]), float(band[1])
    sel = (frf.f >= f_lo) & (frf.f <= f_hi)
    sel &= np.isfinite(frf.rel_std_M) & np.isfinite(frf.rel_std_L)
    n_par = 5 + int(delay)
    if np.count_nonzero(sel) < 2 * n_par:
        raise LogError(
            f"fit band {f_lo:.4g}-{f_hi:.4g} Hz holds {np.count_nonzero(sel)} usable points;"
            f" need >= {2 * n_par}"
        )
    f = frf.f[sel]
    H = np.concatenate([frf.H_M[sel], frf.H_L[sel]])
    rel = np.concatenate([frf.rel_std_M[sel], frf.rel_std_L[sel]])
    wgt = 1.0 / np.sqrt(rel**2 + REL_FLOOR**2) / np.abs(H)
    dt = frf.dt if zoh else None

    def model(q: NDArray[np.float64]) -> NDArray[np.complex128]:
        # q = log(J_M, J_L, K, D_M, D_L[, T_d]): the delay is fitted iff q has six entries.
        p = np.exp(q)
        hm, hl = two_inertia_response(f, *p[:5], T_d=p[5] if q.size == 6 else 0.0, dt=dt)
        return np.concatenate([hm, hl])

    def resid(q: NDArray[np.float64]) -> NDArray[np.float64]:
        e = (model(q) - H) * wgt
        return np.concatenate([e.real, e.imag])

    def solve(q0: NDArray[np.float64]):
        return scipy.optimize.least_squares(
            resid, q0, method="trf", x_scale=1.0, xtol=1e-10, ftol=1e-10, max_nfev=200 * q0.size
        )

    if initial is not None:
        init = initial.to_dict() if isinstance(initial, PlantParams) else dict(initial)
        missing = [k for k in _NAMES if k not in init]
        if missing:
            raise ValueError(f"initial lacks {missing}; give all of {list(_NAMES)}")
        starts = [np.array([float(init[k]) for k in _NAMES])]
        T_d0 = float(init.get("T_d", 0.0))
    else:
        starts = _initial_guesses(f, frf.H_M[sel], frf.H_L[sel], dt, notes)
        T_d0 = 0.0
    for p0 in starts:
        if not np.all(p0 > 0) or not np.all(np.isfinite(p0)):
            raise LogError(
                "initial parameters must be finite and > 0, got"
                f" {dict(zip(_NAMES, p0.tolist(), strict=True))}"
            )

    if delay:
        if T_d0 <= 0:
            # The cost is multimodal in T_d (phase wraps): start each guess from
            # the best delay on a grid of 0..MAX_DELAY_SAMPLES samples.
            grid = frf.dt * np.linspace(0.0, MAX_DELAY_SAMPLES, 4 * MAX_DELAY_SAMPLES + 1)[1:]

            def _cost(T: float, p: np.ndarray) -> float:
                return float(np.sum(resid(np.log(np.append(p, T))) ** 2))

            starts = [
                np.append(p, min(grid, key=lambda T, p=p: _cost(T, p)))  # type: ignore[misc]
                for p in starts
            ]
        else:
            starts = [np.append(p, T_d0) for p in starts]

    res = min((solve(np.log(p)) for p in starts), key=lambda r: r.cost)
    if not res.success:
        notes.append(f"least_squares stopped without converging: {res.message}")
    p = np.exp(res.x)
    names = list(_NAMES) + (["T_d"] if delay else [])
    m = res.fun.size
    s2 = 2.0 * res.cost / max(m - n_par, 1)
    cov = s2 * np.linalg.pinv(res.jac.T @ res.jac)
    rel_std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    std = {k: float(v * r) for k, v, r in zip(names, p, rel_std, strict=True)}
    e = (model(res.x) - H) / np.abs(H)
    w2 = (wgt * np.abs(H)) ** 2
    rel_residual = float(np.sqrt(np.sum(w2 * np.abs(e) ** 2) / np.sum(w2)))
    J_M, J_L, K, D_M, D_L = (float(v) for v in p[:5])
    for name, D, J in (("D_M", D_M, J_M), ("D_L", D_L, J_L)):
        corner = D / J / (2 * np.pi)
        if corner < f_lo:
            notes.append(
                f"{name}: viscous corner ({name}/{'J_' + name[-1]})/(2 pi) = {corner:.3g} Hz lies"
                f" below the band ({f_lo:.3g} Hz); {name} is set only by the modal damping"
            )
    for k, r in zip(names, rel_std, strict=True):
        if r > POOR_REL_STD:
            notes.append(f"{k} is poorly determined: relative standard error {100 * r:.0f} %")
    f_r = math.sqrt(K * (1 / J_M + 1 / J_L)) / (2 * np.pi)
    f_a = math.sqrt(K / J_L) / (2 * np.pi)
    if not f_lo <= f_a <= f_hi or not f_lo <= f_r <= f_hi:
        notes.append(
            f"resonance {f_r:.3g} Hz / antiresonance {f_a:.3g} Hz not both inside the band:"
            " K and the split J_M/J_L are extrapolated"
        )
    return FitResult(
        J_M=J_M,
        J_L=J_L,
        K=K,
        D_M=D_M,
        D_L=D_L,
        T_d=float(p[5]) if delay else None,
        std=std,
        rel_residual=rel_residual,
        f_resonance_Hz=f_r,
        f_antiresonance_Hz=f_a,
        band=(f_lo, f_hi),
        n_points=int(f.size),
        dt=dt,
        notes=notes,
    )
