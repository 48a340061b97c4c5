"""Frequency-response estimation from a torque-excitation log (paper Section II-B, Figs. 4-5).

`estimate_frf` turns a log of a torque excitation into FRFs from the motor
torque ``tau_M`` to the motor angle, the load angle and the torsion angle:
Welch's H1 with coherence, or periodic averaging for a periodic excitation.
`twoinertia.ident.fit` fits the two-inertia model to them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.signal
from numpy.typing import NDArray

from twoinertia.errors import LogError, ParameterError
from twoinertia.ident._stats import grid_step
from twoinertia.ident.logs import Log, require_duration

__all__ = ["FRF", "estimate_frf"]

# Welch estimate: fewest averaged segments accepted (coherence of a single
# segment is identically 1 and says nothing).
MIN_AVERAGES = 4
# Periodic averaging: a bin counts as excited when its input amplitude exceeds
# this fraction of the largest one.
EXCITED_REL = 1e-2
# ... and its averaged amplitude this many standard deviations of its noise.
EXCITED_SNR = 4.0


@dataclass(frozen=True, eq=False)
class PeriodicSpectra:
    """Period-averaged spectra at the excited bins, with the noise of the averages.

    Attributes
    ----------
    U : ndarray of complex
        Mean DFT of ``tau_M`` over the periods [N m].
    Y : ndarray of complex, shape (3, n)
        Mean DFTs of ``theta_M``, ``theta_L``, ``theta_M - theta_L`` [rad].
    var_U, var_Y : ndarray
        Variances of those means (scatter over periods / number of periods;
        ``var_Y`` includes the encoder quantization) [N^2 m^2], [rad^2].
    cov_UY : ndarray of complex, shape (3, n)
        Covariances ``E[conj(dU) dY]`` of the means [N m rad].
    """

    U: NDArray[np.complex128]
    Y: NDArray[np.complex128]
    var_U: NDArray[np.float64]
    var_Y: NDArray[np.float64]
    cov_UY: NDArray[np.complex128]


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
        ``"welch"`` (H1 with coherence), ``"welch-r"`` (joint input-output
        ``S_ry / S_ru`` with the log's excitation or reference column ``r``)
        or ``"periodic"``.
    spectra : PeriodicSpectra or None
        For ``"periodic"``: the averaged spectra and their noise, which the
        errors-in-variables fit (`twoinertia.ident.fit`) uses.
    notes : tuple of str
        What the estimator did to the record beyond the method (e.g. the
        samples it dropped to keep whole periods).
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
    spectra: PeriodicSpectra | None = None
    notes: tuple[str, ...] = ()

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

    def to_control(self) -> Any:
        """The measured responses as a python-control ``FrequencyResponseData``.

        Returns
        -------
        control.FrequencyResponseData
            Input ``tau_M``, outputs ``theta_M``, ``theta_L``, ``dtheta``
            [rad/(N m)], at ``2 pi f`` [rad/s].
        """
        import control

        H = np.stack([self.H_M, self.H_L, self.H_tors])[:, None, :]
        return control.frd(
            H,
            2.0 * np.pi * self.f,
            inputs=["tau_M"],
            outputs=["theta_M", "theta_L", "dtheta"],
            name="measured",
        )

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


def _welch_frf(log: Log, nperseg: int | None, window: str, use_r: bool) -> FRF:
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
    if use_r:
        if log.r is None:
            raise LogError(f"{log.source}: no excitation/reference column r for the joint estimate")
        # Joint input-output: with the external r the noise on tau_M and the
        # feedback of the loop drop out of S_ry / S_ru (both are uncorrelated with r).
        _, Prr = scipy.signal.welch(log.r, **kw)
        _, Pru = scipy.signal.csd(log.r, u, **kw)
        with np.errstate(divide="ignore", invalid="ignore"):
            coh_ru = np.clip(np.abs(Pru) ** 2 / (Prr * Puu), 0.0, 1.0)
    # Estimate from the differenced angles, then divide the difference operator
    # out exactly: an LTI filter on the output leaves H and the coherence as
    # they are, but the flatter spectrum leaks far less from the rigid-body
    # drift into the low-frequency bins than the angles' 1/f^2 spectrum.
    diff = 1.0 - np.exp(-2j * np.pi * f * log.dt)
    for k, y in (("M", log.theta_M), ("L", log.theta_L), ("tors", log.dtheta)):
        yd = np.diff(y, prepend=y[0])
        _, Pyy = scipy.signal.welch(yd, **kw)
        if use_r:
            _, Pry = scipy.signal.csd(log.r, yd, **kw)
            with np.errstate(divide="ignore", invalid="ignore"):
                H = Pry / Pru / diff
                coh_ry = np.clip(np.abs(Pry) ** 2 / (Prr * Pyy), 0.0, 1.0)
                # Random error of a ratio of two cross-spectra with r (Bendat and
                # Piersol), reported as the equivalent coherence 1 / (1 + 2 n rel^2).
                rel = np.sqrt(((1.0 - coh_ry) / coh_ry + (1.0 - coh_ru) / coh_ru) / (2.0 * n_avg))
                coh = 1.0 / (1.0 + 2.0 * n_avg * rel**2)
                coh = np.where(np.isfinite(coh), coh, 0.0)
        else:
            _, Puy = scipy.signal.csd(u, yd, **kw)
            with np.errstate(divide="ignore", invalid="ignore"):
                H = Puy / Puu / diff
                coh = np.clip(np.abs(Puy) ** 2 / (Puu * Pyy), 0.0, 1.0)
                coh = np.where(np.isfinite(coh), coh, 0.0)
                rel = np.sqrt((1.0 - coh) / (2.0 * n_avg * coh))
        out[f"H_{k}"] = H[keep]
        out[f"coh_{k}"] = coh[keep]
        out[f"rel_std_{k}"] = np.where(np.isfinite(rel), rel, np.inf)[keep]
    method = "welch-r" if use_r else "welch"
    return FRF(f=f[keep], dt=log.dt, n_averages=n_avg, method=method, **out)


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
    var_U = np.sum(np.abs(U - Ubar) ** 2, axis=0) / (n_per - 1) / n_per
    # Excited: well above the largest line's EXCITED_REL and above the noise of
    # the average itself (noise on tau_M fills the lines a multisine leaves out).
    excited = (mag > EXCITED_REL * np.max(mag[1:])) & (mag**2 > EXCITED_SNR**2 * var_U)
    bins = np.flatnonzero(excited)
    bins = bins[bins > 0]
    f = bins / (P * log.dt)
    U, Ubar, var_U = U[:, bins], Ubar[bins], var_U[bins]
    dU = U - Ubar
    out: dict[str, Any] = {}
    Ys, var_Y, cov_UY = [], [], []
    for k, y in (("M", log.theta_M), ("L", log.theta_L), ("tors", log.dtheta)):
        # Steady state is periodic plus the rigid-body drift. A line fitted to
        # the samples would itself contain a sawtooth of the periodic part;
        # fit it to the period means, which a periodic signal leaves flat.
        yp = y[seg].reshape(n_per, P)
        means = yp.mean(axis=1)
        slope = np.polyfit(np.arange(n_per) * P, means, 1)[0] if n_per > 1 else 0.0
        yp = yp - slope * np.arange(n_per * P).reshape(n_per, P)
        Y = np.fft.rfft(yp, axis=1)[:, bins]
        Ybar = Y.mean(axis=0)
        dY = Y - Ybar
        # Variances of the period means. Without dither the quantization error
        # repeats with the excitation and the scatter over periods misses it:
        # add the white-noise model of the encoder step q, q^2/12 per sample,
        # when the angles lie on a grid.
        q = grid_step(y[seg])
        vY = (np.sum(np.abs(dY) ** 2, axis=0) / (n_per - 1) + P * q**2 / 12.0) / n_per
        cUY = np.sum(np.conj(dU) * dY, axis=0) / (n_per - 1) / n_per
        H = Ybar / Ubar
        # Errors in variables: the noise on tau_M enters through |H|^2 var_U.
        var_H = (vY + np.abs(H) ** 2 * var_U - 2.0 * np.real(np.conj(H) * cUY)) / mag[bins] ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.sqrt(np.clip(var_H, 0.0, None)) / np.abs(H)
        rel = np.where(np.isfinite(rel), rel, np.inf)
        out[f"H_{k}"] = H
        out[f"rel_std_{k}"] = rel
        out[f"coh_{k}"] = 1.0 / (1.0 + 2.0 * n_per * rel**2)
        Ys.append(Ybar)
        var_Y.append(vY)
        cov_UY.append(cUY)
    spectra = PeriodicSpectra(
        U=Ubar, Y=np.array(Ys), var_U=var_U, var_Y=np.array(var_Y), cov_UY=np.array(cov_UY)
    )
    return FRF(f=f, dt=log.dt, n_averages=n_per, method="periodic", spectra=spectra, **out)


def _period_samples(period_s: float, dt: float) -> int:
    """The excitation period ``period_s`` [s] as a whole number of samples of step ``dt`` [s].

    Parameters
    ----------
    period_s : float
        Period of the excitation [s].
    dt : float
        Sampling period of the log [s].

    Returns
    -------
    int
        ``period_s / dt``, at least 4.

    Raises
    ------
    ParameterError
        If ``period_s`` is not positive and finite, or not a whole number
        (>= 4) of sample steps (to 1e-6 relative).
    """
    if not (isinstance(period_s, (int, float)) and math.isfinite(period_s) and period_s > 0):
        raise ParameterError(f"period_s must be a positive number of seconds, got {period_s!r}")
    period = round(period_s / dt)
    if period < 4 or abs(period_s / dt - period) > 1e-6 * period:
        raise ParameterError(
            f"period_s = {period_s:g} s is not a whole number (>= 4) of the log's sample steps"
            f" dt = {dt:g} s; give the excitation's period"
        )
    return int(period)


def estimate_frf(
    log: Log,
    *,
    nperseg: int | None = None,
    period: int | None = None,
    period_s: float | None = None,
    trim: bool = False,
    window: str = "hann",
    skip_periods: int = 1,
    use_r: bool | None = None,
) -> FRF:
    """Estimate the FRFs from ``tau_M`` to ``theta_M``, ``theta_L`` and ``theta_M - theta_L``.

    Without a period, by Welch's averaged periodograms (for a random or any
    non-periodic excitation, open or closed loop); with ``period`` or
    ``period_s``, from the spectra averaged over the periods of a multisine.
    The Notes give both estimators and their error measures.

    Parameters
    ----------
    log : Log
        Record of a zero-mean torque excitation (random or multisine).
    nperseg : int, optional
        Welch segment length [samples]; resolution ``1/(nperseg dt)`` [Hz].
        Default: the largest power of two giving at least 15 segments.
    period : int, optional
        Period of a periodic (multisine) excitation [samples]. If given, the
        record must hold a whole number of periods (or see ``trim``); the
        periods are averaged and transformed (no window, no leakage) and only
        excited bins are kept.
    period_s : float, optional
        The same period in seconds [s]; it must be a whole number of the
        log's sample steps (to 1e-6 relative, at least 4). Give ``period`` or
        ``period_s``, not both.
    trim : bool
        Periodic mode: drop the samples after the last whole period instead of
        raising; the returned ``FRF.notes`` say how many were dropped.
    window : str
        Welch window (`scipy.signal.get_window` name).
    skip_periods : int
        Periodic mode: leading periods dropped as transient.
    use_r : bool, optional
        Welch mode: the joint input-output estimate ``S_ry / S_ru`` with the
        log's excitation/reference column ``r`` (closed-loop logs; unbiased by
        noise on ``tau_M``). Default: whenever the log has ``r``. Periodic
        averaging needs no ``r``: the averaged spectra are free of the
        non-periodic noise and the fit weighs the input noise that is left.

    Returns
    -------
    FRF

    Raises
    ------
    LogError
        If the record is too short for the requested resolution (the message
        says how long it must be) or, without ``trim``, not a whole number of
        periods.
    ParameterError
        For a bad ``period_s``, or both ``period`` and ``period_s``.

    Notes
    -----
    Welch: H1 = S_uy / S_uu with coherence |S_uy|^2 / (S_uu S_yy), linear
    detrend per segment, 50 % overlap, computed for the differenced angle
    ``y[k] - y[k-1]`` and divided by ``1 - exp(-j w dt)`` (less leakage of the
    rigid-body drift); relative random error
    ``sqrt((1 - coh) / (2 n coh))`` (Bendat and Piersol); H1 is biased low by
    noise on ``tau_M`` (errors in variables) and, in closed loop, by noise fed
    back into ``tau_M``: with an ``r`` column the estimate is ``S_ry / S_ru``.
    Periodic: H is the ratio of the period-averaged spectra ``Ybar / Ubar``; its
    variance ``(var_Y + |H|^2 var_U - 2 Re(conj(H) cov_UY)) / |Ubar|^2`` comes
    from the scatter over periods of both spectra (errors in variables), and
    `twoinertia.ident.fit` fits the spectra themselves, weighted by that noise.
    """
    if period_s is not None:
        if period is not None:
            raise ParameterError("give the excitation period as period or period_s, not both")
        period = _period_samples(period_s, log.dt)
    if period is None:
        return _welch_frf(log, nperseg, window, log.r is not None if use_r is None else use_r)
    extra = log.n % int(period) if period >= 4 else 0  # else _periodic_frf says why
    if not (trim and extra):
        return _periodic_frf(log, period, skip_periods)
    frf = _periodic_frf(log.head(log.n - extra), period, skip_periods)
    return dataclasses.replace(
        frf, notes=(f"dropped the last {extra} samples to keep whole periods",)
    )
