"""One-call identification of a bench: FRF fit, then the backlash with that model.

`identify_bench` runs what ``twoinertia identify bench`` does: estimate the
FRFs of a torque-excitation log (periodic averaging with the errors-in-
variables fit when the period is given), fit the two-inertia model, hand
the fitted ``J_M, D_M, K`` with their standard errors to the contact estimate
of the backlash (`twoinertia.ident.contact`) on a reversal log, and collect a
`PlantParams` with the standard errors of every value. `BenchResult.write_params`
writes them as a parameter file with an ``[uncertainty]`` table that
``twoinertia design --params`` and ``reproduce --params`` read.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from twoinertia import limits
from twoinertia.ident._stats import t_quantile
from twoinertia.ident.backlash import BacklashResult, identify_backlash
from twoinertia.ident.estimates import num
from twoinertia.ident.fit import FitResult, fit_two_inertia
from twoinertia.ident.frf import FRF, estimate_frf
from twoinertia.ident.logs import Log
from twoinertia.params import PlantParams, save_params

__all__ = ["BenchResult", "identify_bench"]


@dataclass(frozen=True, eq=False)
class BenchResult:
    """Identified bench.

    Attributes
    ----------
    params : PlantParams
        Fitted ``J_M, J_L, K, D_M, D_L``, identified ``eps``, the given ``c_contact``.
    uncertainty : dict of str to float
        Standard errors in SI units: the fit's, and for ``eps`` the half-width
        of its 95 % interval over the normal quantile.
    frf : FRF
        Measured responses.
    fit : FitResult
        Two-inertia fit (modal quantities and their CIs included).
    backlash : BacklashResult
        Backlash estimates (``"contact"`` with the fitted model, the paper's beside).
    frf_log, backlash_log : Log
        The inputs.
    notes : list of str
        What was trimmed or could not be determined.
    """

    params: PlantParams
    uncertainty: dict[str, float]
    frf: FRF
    fit: FitResult
    backlash: BacklashResult
    frf_log: Log
    backlash_log: Log
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: parameters, standard errors, the fit, the backlash, notes."""
        return {
            "params": self.params.to_dict(),
            "uncertainty": {k: num(v) for k, v in self.uncertainty.items()},
            "frf": {"source": self.frf_log.source, "method": self.frf.method, **self.fit.to_dict()},
            "backlash": {"source": self.backlash_log.source, **self.backlash.to_dict()},
            "notes": list(self.notes) + list(self.fit.notes) + list(self.backlash.notes),
        }

    def write_params(self, path: str | os.PathLike[str]) -> Path:
        """Write the parameter file with its ``[uncertainty]`` table (atomically)."""
        m = self.fit.modal
        comments = [
            f"identified from {self.frf_log.source} (FRF, {self.frf.method}) and"
            f" {self.backlash_log.source} (backlash, {self.backlash.method})",
            f"resonance {m['f_resonance_Hz']:.4g} Hz (zeta {m['zeta_resonance']:.4g}),"
            f" antiresonance {m['f_antiresonance_Hz']:.4g} Hz"
            f" (zeta {m['zeta_antiresonance']:.4g})",
        ]
        finite = {k: v for k, v in self.uncertainty.items() if math.isfinite(v)}
        out = Path(path)
        save_params(self.params, out, uncertainty=finite, comments=comments)
        return out


def identify_bench(
    frf_log: Log,
    backlash_log: Log,
    *,
    period_s: float | None = None,
    band: tuple[float, float] | None = None,
    delay: bool = False,
    c_contact: float = 0.0,
    backlash_method: str | None = None,
    cutoff_Hz: float | None = None,
) -> BenchResult:
    """FRF fit and backlash of a bench; the fitted model feeds the backlash estimate.

    Parameters
    ----------
    frf_log : Log
        Torque-excitation record (gear kept in contact), with ``r`` for the
        joint input-output estimate of a non-periodic closed-loop run.
    backlash_log : Log
        Drive-side velocity-control reversals (Fig. 6).
    period_s : float, optional
        Period of a periodic excitation [s]: periodic averaging and the
        errors-in-variables fit (the log is trimmed to whole periods).
        Default: Welch.
    band : (float, float), optional
        Fit band [Hz] (default: where the coherence is >= 0.9).
    delay : bool
        Also fit a pure delay.
    c_contact : float
        Contact damping of the gear [N m s/rad] for the backlash angle (the
        FRF cannot tell it from the D's; default 0, the pure dead zone).
    backlash_method : str, optional
        Headline backlash method (default ``"contact"``).
    cutoff_Hz : float, optional
        Smoothing cutoff of the contact estimate [Hz] (default automatic).

    Returns
    -------
    BenchResult

    Raises
    ------
    LogError
        For logs the estimators cannot use (messages name the file), and a
        fit that failed (`twoinertia.limits.check_fit`; a warning inside
        `twoinertia.limits.forced`).
    ParameterError
        For a ``period_s`` that is not a whole number of sample steps.
    """
    frf = estimate_frf(frf_log, period_s=period_s, trim=True)
    notes = [f"{frf_log.source}: {n}" for n in frf.notes]
    fit = fit_two_inertia(frf, band=band, delay=delay)
    limits.check_fit(fit, source=frf_log.source)  # a failed fit must not feed the backlash
    model = fit.to_params(eps=0.0, c_contact=c_contact)
    model_std = {k: fit.std[k] for k in ("J_M", "D_M", "K")}
    backlash = identify_backlash(
        backlash_log,
        model=model,
        model_std=model_std,
        method=backlash_method,
        cutoff_Hz=cutoff_Hz,
    )
    lo, hi = backlash.eps_ci
    uncertainty = {k: fit.std[k] for k in ("J_M", "J_L", "D_M", "D_L", "K")}
    uncertainty["eps"] = (hi - lo) / (2.0 * t_quantile(math.inf))
    params = fit.to_params(eps=backlash.eps, c_contact=c_contact)
    return BenchResult(
        params=params,
        uncertainty=uncertainty,
        frf=frf,
        fit=fit,
        backlash=backlash,
        frf_log=frf_log,
        backlash_log=backlash_log,
        notes=notes,
    )
