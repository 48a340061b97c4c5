"""The two-inertia fit to measured FRFs (paper Section II-B, Figs. 4-5, Table I).

`fit_two_inertia` fits the linear model of Fig. 3 (backlash left out,
`twoinertia.model`, with the torque held over each sample period: the
zero-order-hold model that sampled data measure) to the FRFs of
`twoinertia.ident.frf.estimate_frf`. Undamped antiresonance
``w_a^2 = K / J_L`` (the zero of theta_M/T) and resonance
``w_r^2 = K (1/J_M + 1/J_L)``.

Periodic FRFs are fitted on their averaged spectra with errors-in-variables
weights (`fit_two_inertia`, Notes); the result reports the modal quantities
(damped frequencies and damping ratios, `twoinertia.model.resonances`) with
their standard errors and intervals, then the parameters, flagging those
poorly determined.

Validation (``benchmarks/bench_ident.py``, tables in ``docs/identification.md``)
-------------------------------------------------------------------------------
Closed-loop logs (light 3 Hz PI velocity loop on quantized angles, 2e-3 N m
measurement noise on ``tau_M``) of four plants from an independent generator.
Largest errors over the four plants, in %::

    excitation 0.05 N m RMS       J, K    zeta_r   zeta_a
    periodic, EIV fit             0.18     0.83     1.47
    random, Welch H1              0.25    11.9      2.4
    random, Welch S_ry/S_ru       0.06     2.3      4.7
    excitation 0.01 N m RMS
    periodic, EIV fit             1.00     1.6      9.9
    periodic, ratio fit (no EIV)  1.65     1.1     18.1
    random, Welch H1              4.9    137       47
    random, Welch S_ry/S_ru       0.57     6.4      5.1

Welch estimates smear lightly damped peaks (leakage) whatever the noise: use
a periodic excitation for damping.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.optimize
from numpy.typing import NDArray

from twoinertia import model
from twoinertia._docs import fill_doc
from twoinertia.errors import LogError
from twoinertia.ident._stats import t_quantile
from twoinertia.ident.estimates import num
from twoinertia.ident.frf import FRF
from twoinertia.params import PlantParams

__all__ = ["FitResult", "fit_two_inertia", "two_inertia_response"]

# Fit weights 1/sqrt(rel_std^2 + REL_FLOOR^2): the floor stands for model error,
# so points measured better than 1 % all count alike (relative error) instead of
# a few ultra-clean low-frequency points dominating.
REL_FLOOR = 1e-2
# A fitted parameter whose relative standard error exceeds this is flagged.
POOR_REL_STD = 0.2
# Largest delay the automatic start looks for [samples].
MAX_DELAY_SAMPLES = 20

_NAMES = ("J_M", "J_L", "K", "D_M", "D_L")
_DOC = {
    "two_inertia": """
        J_M, J_L : float
            Inertias [kg m^2].
        K : float
            Torsional rigidity [N m/rad].
        D_M, D_L : float
            Viscous friction [N m s/rad].
        """
}


@fill_doc(_DOC)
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
    """Model FRFs theta_M/T and theta_L/T of the linear two-inertia plant (`twoinertia.model.frf`).

    Parameters
    ----------
    f : ndarray
        Frequencies [Hz].
    {{two_inertia}}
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
    p = PlantParams(J_M=J_M, J_L=J_L, K=K, D_M=D_M, D_L=D_L, eps=0.0)
    H_M, H_L = model.frf(p, f, dt=dt, T_d=T_d)
    return H_M, H_L


@fill_doc(_DOC)
@dataclass(frozen=True, eq=False)
class FitResult:
    """Two-inertia parameters fitted to an `FRF`.

    Attributes
    ----------
    {{two_inertia}}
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
    modal : dict of str to float
        ``f_resonance_Hz``, ``zeta_resonance``, ``f_antiresonance_Hz``,
        ``zeta_antiresonance`` of the fitted model (damped, from the poles and
        zeros: `twoinertia.model.resonances`) [Hz, -].
    modal_std : dict of str to float
        Their standard errors (delta method).
    poorly_determined : list of str
        Parameters whose relative standard error exceeds `POOR_REL_STD`.
    eiv : bool
        True if the errors-in-variables fit of the averaged spectra was used.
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
    modal: dict[str, float] = field(default_factory=dict)
    modal_std: dict[str, float] = field(default_factory=dict)
    poorly_determined: list[str] = field(default_factory=list)
    eiv: bool = False

    def ci(self, name: str) -> tuple[float, float]:
        """95 % confidence interval of a parameter or modal quantity (normal, from its std).

        Parameters
        ----------
        name : str
            A parameter (``J_M``, ...) or a modal quantity (``zeta_resonance``, ...).

        Returns
        -------
        (float, float)
        """
        z = t_quantile(math.inf)
        if name in self.modal:
            v, sd = self.modal[name], self.modal_std[name]
        else:
            v, sd = float(getattr(self, name)), self.std[name]
        return v - z * sd, v + z * sd

    def to_params(self, eps: float = PlantParams.eps, c_contact: float = 0.0) -> PlantParams:
        """`PlantParams` with the fitted values.

        Parameters
        ----------
        eps : float
            Backlash half-width [rad] (the FRF cannot see it).
        c_contact : float
            Contact damping [N m s/rad].

        Returns
        -------
        PlantParams
        """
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
        """Fitted model FRFs (H_M, H_L), as in the fit (hold and delay included).

        Parameters
        ----------
        f : ndarray
            Frequencies [Hz].

        Returns
        -------
        (ndarray, ndarray) of complex
            [rad/(N m)].
        """
        return two_inertia_response(
            f, self.J_M, self.J_L, self.K, self.D_M, self.D_L, T_d=self.T_d or 0.0, dt=self.dt
        )

    def to_control(self) -> Any:
        """The fitted plant as a python-control system (`twoinertia.model`).

        Returns
        -------
        control.StateSpace
            Discrete at the fit's ``dt`` (the zero-order-hold model the fit
            used) or continuous if the fit was continuous; input ``T_M``,
            outputs ``theta_M``, ``theta_L`` [rad]. A fitted delay is not included.
        """
        from twoinertia import model

        p = self.to_params(eps=0.0)
        outputs = ("theta_M", "theta_L")
        if self.dt is None:
            return model.state_space(p, outputs=outputs)
        return model.discretize(p, self.dt, outputs=outputs)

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
        for k, v in self.modal.items():
            out[k] = num(v)
            out[f"std_{k}"] = num(self.modal_std[k])
        out["ci"] = {k: [num(x) for x in self.ci(k)] for k in (*self.modal, *self.std)}
        out["poorly_determined"] = list(self.poorly_determined)
        out["eiv"] = self.eiv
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


MODAL = ("f_resonance_Hz", "zeta_resonance", "f_antiresonance_Hz", "zeta_antiresonance")


def _modal_values(q: NDArray[np.float64]) -> NDArray[np.float64]:
    J_M, J_L, K, D_M, D_L = np.exp(q)
    r = model.resonances(PlantParams(J_M=J_M, J_L=J_L, K=K, D_M=D_M, D_L=D_L, eps=0.0))
    return np.array([r[k] for k in MODAL])


def _modal(
    q: NDArray[np.float64], cov: NDArray[np.float64]
) -> tuple[dict[str, float], dict[str, float]]:
    """Modal quantities at log-parameters ``q`` and their std from the covariance of ``q``."""
    g0 = _modal_values(q)
    jac = np.empty((g0.size, q.size))
    for j in range(q.size):
        h = 1e-6
        dq = np.zeros(q.size)
        dq[j] = h
        jac[:, j] = (_modal_values(q + dq) - _modal_values(q - dq)) / (2.0 * h)
    var = np.einsum("ij,jk,ik->i", jac, cov, jac)
    std = np.sqrt(np.clip(var, 0.0, None))
    return (
        {k: float(v) for k, v in zip(MODAL, g0, strict=True)},
        {k: float(v) for k, v in zip(MODAL, std, strict=True)},
    )


def fit_two_inertia(
    frf: FRF,
    *,
    band: tuple[float, float] | None = None,
    delay: bool = False,
    initial: PlantParams | Mapping[str, float] | None = None,
    zoh: bool = True,
    eiv: bool = True,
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
    eiv : bool
        For a periodic FRF (with `FRF.spectra`): fit the averaged spectra with
        the errors-in-variables weights (see Notes). False: fit the ratio H
        like a Welch FRF.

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
    alike and poorly coherent points (the antiresonance dip) little. For a
    periodic FRF (``eiv=True``) they are instead ``(Ybar - G Ubar) / sigma`` with
    ``sigma^2 = var_Y + |G|^2 var_U - 2 Re(conj(G) cov_UY) + (REL_FLOOR |G Ubar|)^2``
    (sample maximum likelihood, Pintelon and Schoukens): the weights follow the
    model, not the noisy measured H, and noise on ``tau_M`` does not pull the
    fit (the ratio H weighted by its own magnitude does: low-SNR bins near the
    resonance bias the damping).

    Modal quantities: ``modal`` holds the damped resonance and antiresonance
    and their damping ratios of the fitted model (`twoinertia.model.resonances`),
    ``modal_std`` their standard errors by the delta method on the
    parameters' covariance. These are what the FRF determines directly; the
    viscous D's are derived from them and flagged when poorly determined.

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
    spectra = frf.spectra if eiv else None
    if spectra is not None:
        U = np.concatenate([spectra.U[sel], spectra.U[sel]])
        Y = np.concatenate([spectra.Y[0, sel], spectra.Y[1, sel]])
        var_U = np.concatenate([spectra.var_U[sel], spectra.var_U[sel]])
        var_Y = np.concatenate([spectra.var_Y[0, sel], spectra.var_Y[1, sel]])
        cov_UY = np.concatenate([spectra.cov_UY[0, sel], spectra.cov_UY[1, sel]])

    def response(q: NDArray[np.float64]) -> NDArray[np.complex128]:
        # q = log(J_M, J_L, K, D_M, D_L[, T_d]): the delay is fitted iff q has six entries.
        p = np.exp(q)
        hm, hl = two_inertia_response(f, *p[:5], T_d=p[5] if q.size == 6 else 0.0, dt=dt)
        return np.concatenate([hm, hl])

    def resid(q: NDArray[np.float64]) -> NDArray[np.float64]:
        G = response(q)
        if spectra is None:
            e = (G - H) * wgt
        else:
            # Errors in variables (sample maximum likelihood): the residual of the
            # averaged spectra Ybar - G Ubar over its standard deviation, in which
            # the input noise enters through |G|^2 var_U; plus the model-error floor.
            var = var_Y + np.abs(G) ** 2 * var_U - 2.0 * np.real(np.conj(G) * cov_UY)
            var = np.clip(var, 0.0, None) + (REL_FLOOR * np.abs(G * U)) ** 2
            e = (Y - G * U) / np.sqrt(var)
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
    modal, modal_std = _modal(res.x[:5], cov[:5, :5])
    e = (response(res.x) - H) / np.abs(H)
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
    poor = [k for k, r in zip(names, rel_std, strict=True) if r > POOR_REL_STD]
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
        modal=modal,
        modal_std=modal_std,
        poorly_determined=poor,
        eiv=spectra is not None,
    )
