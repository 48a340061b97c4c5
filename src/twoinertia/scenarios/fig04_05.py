"""Figs. 4-5: frequency responses from the motor torque to the motor and load angles.

The analytic FRFs of Table I (`twoinertia.model.frf`) against the
estimates "measured" on the simulated bench and the two-inertia model fitted
to them (`twoinertia.ident.fit_two_inertia`), as in Section II-B.

The bench run is `twoinertia.ident.experiments.frf_experiment`: a periodic
multisine torque (peak ``amplitude_Nm``, 1-400 Hz, period ``period_s``) on top
of a weak (3 Hz) drive-side velocity loop that only keeps the rigid-body drift
bounded, the load-side motor holding a constant preload ``preload_Nm`` so that
the gear stays on one flank of the backlash (the plant is then the linear
two-inertia model), 20-bit encoders, and white motor-torque noise of the
bench's ``motor_torque_noise_Nm``. The FRF is the period average
(`twoinertia.ident.estimate_frf` with ``period``). The paper excites with the
motor current; the torque constant is taken as known, so torque stands for
current.

Claim: the fitted model matches Table I: the resonance and antiresonance
within half a frequency bin of the estimate (``1/(2 period_s)``, what the FRF
resolves) and J_M, J_L, K within `STANDARD_ERRORS` standard errors of the fit
(the estimate's own noise floor). Its stand-in is the fit's own starting
point, read off the FRF's bins (peak and dip, low-frequency asymptote): it
shows what the least-squares fit of the two-inertia model adds. Finding: the
paper's text gives a resonance of 71 Hz and an antiresonance of 57 Hz, which
Table I does not.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from twoinertia.model import resonances
from twoinertia.params import PAPER_DT, PlantParams
from twoinertia.scenarios.base import DataResult, bench_experiment, data_case
from twoinertia.scenarios.claims import STANDARD_ERRORS, Claim, Metrics, StandIn, quantity
from twoinertia.scenarios.findings import Finding, plant_name

__all__ = ["CASES", "CLAIMS", "FINDINGS", "PAPER_F_RESONANCE_HZ", "PAPER_F_ANTIRESONANCE_HZ"]

_DT = PAPER_DT
PAPER_F_RESONANCE_HZ = 71.0
"""Resonance [Hz] the paper's text (Section II-B) gives for Table I."""
PAPER_F_ANTIRESONANCE_HZ = 57.0
"""Antiresonance [Hz] the paper's text (Section II-B) gives for Table I."""


def _db(x: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.abs(x))


def _run(params: PlantParams, s: dict[str, Any]) -> DataResult:
    # The bench and the identification pull scipy.signal and python-control: imported here.
    from twoinertia.bench import BenchConfig
    from twoinertia.ident import estimate_frf, fit_two_inertia, two_inertia_response
    from twoinertia.ident.experiments import frf_experiment
    from twoinertia.ident.fit import _initial_guesses
    from twoinertia.model import frf

    keys = ("amplitude_Nm", "period_s", "preload_Nm")
    noise_Nm = BenchConfig().motor_torque_noise_Nm
    _, log = bench_experiment(
        frf_experiment, params, s, keys, _DT, "fig04_frf bench run", noise_Nm=noise_Nm
    )
    est = estimate_frf(log, period=int(round(s["period_s"] / _DT)))
    fit = fit_two_inertia(est)
    f = est.f
    H_M, H_L = frf(params, f)
    Hz_M, Hz_L = two_inertia_response(
        f, params.J_M, params.J_L, params.K, params.D_M, params.D_L, dt=_DT
    )
    F_M, F_L = fit.response(f)
    lo, hi = fit.band
    band = (f >= lo) & (f <= hi)
    model = resonances(params)
    # The fit's own starting point (peak-picking on the bins): the stand-in of the claim.
    start = _initial_guesses(f[band], est.H_M[band], est.H_L[band], _DT, [])[0]
    picked = params.replace(J_M=start[0], J_L=start[1], K=start[2], eps=0.0)
    picked_f = resonances(picked)
    metrics = {
        "f_resonance_model_Hz": model["f_resonance_Hz"],
        "f_antiresonance_model_Hz": model["f_antiresonance_Hz"],
        "f_resonance_fit_Hz": fit.f_resonance_Hz,
        "f_antiresonance_fit_Hz": fit.f_antiresonance_Hz,
        "J_M_fit_rel_error": fit.J_M / params.J_M - 1.0,
        "J_L_fit_rel_error": fit.J_L / params.J_L - 1.0,
        "K_fit_rel_error": fit.K / params.K - 1.0,
        "J_M_fit_rel_std": fit.std["J_M"] / fit.J_M,
        "J_L_fit_rel_std": fit.std["J_L"] / fit.J_L,
        "K_fit_rel_std": fit.std["K"] / fit.K,
        "frequency_resolution_Hz": 1.0 / s["period_s"],
        "f_resonance_picked_Hz": picked_f["f_resonance_undamped_Hz"],
        "f_antiresonance_picked_Hz": picked_f["f_antiresonance_undamped_Hz"],
        "J_M_picked_rel_error": picked.J_M / params.J_M - 1.0,
        "J_L_picked_rel_error": picked.J_L / params.J_L - 1.0,
        "K_picked_rel_error": picked.K / params.K - 1.0,
        # Against the sampled (zero-order-hold) model, which is what sampled data measure.
        "frf_M_rms_dB_error": float(np.sqrt(np.mean((_db(est.H_M) - _db(Hz_M))[band] ** 2))),
        "frf_L_rms_dB_error": float(np.sqrt(np.mean((_db(est.H_L) - _db(Hz_L))[band] ** 2))),
        "fit_band_low_Hz": lo,
        "fit_band_high_Hz": hi,
    }
    data = {
        "f_Hz": f,
        "H_M_measured": est.H_M,
        "H_L_measured": est.H_L,
        "H_M_model": H_M,
        "H_L_model": H_L,
        "H_M_fit": F_M,
        "H_L_fit": F_L,
        "coh_M": est.coh_M,
        "coh_L": est.coh_L,
    }
    settings = {
        **s,
        "fit": fit.to_dict(),
        "n_averages": est.n_averages,
        "eps_mrad": params.eps * 1e3,
    }
    return metrics, settings, data


CASES = (
    data_case(
        "fig04_frf",
        "Figs. 4, 5",
        "FRFs torque -> theta_M, theta_L: Table I analytic vs periodic-multisine estimate on "
        "the bench (preloaded gear, 20-bit encoders) and the fitted model",
        {"duration_s": 8.0, "amplitude_Nm": 0.05, "period_s": 1.0, "preload_Nm": 0.3, "seed": 0},
        _run,
        uses_base_design=False,
    ),
)


_PARAMS = ("J_M", "J_L", "K")


def _c_frf(m: Metrics) -> tuple[bool, str]:
    f = m["fig04_frf"]
    half_bin = 0.5 * f["frequency_resolution_Hz"]
    fr = f["f_resonance_fit_Hz"] - f["f_resonance_model_Hz"]
    fa = f["f_antiresonance_fit_Hz"] - f["f_antiresonance_model_Hz"]
    z = [f[f"{k}_fit_rel_error"] / f[f"{k}_fit_rel_std"] for k in _PARAMS]
    ok = abs(fr) <= half_bin and abs(fa) <= half_bin and max(map(abs, z)) <= STANDARD_ERRORS
    errors = ", ".join(
        f"{k} {f[f'{k}_fit_rel_error']:+.2%} ({zk:+.2g} std)"
        for k, zk in zip(_PARAMS, z, strict=True)
    )
    return ok, (
        f"fitted resonance {quantity(f['f_resonance_fit_Hz'], 'Hz')} (model "
        f"{quantity(f['f_resonance_model_Hz'], 'Hz')}), antiresonance "
        f"{quantity(f['f_antiresonance_fit_Hz'], 'Hz')} (model "
        f"{quantity(f['f_antiresonance_model_Hz'], 'Hz')}), half a bin "
        f"{quantity(half_bin, 'Hz')}; relative errors {errors}"
    )


_PICKED = {
    "f_resonance_fit_Hz": "f_resonance_picked_Hz",
    "f_antiresonance_fit_Hz": "f_antiresonance_picked_Hz",
    **{f"{k}_fit_rel_error": f"{k}_picked_rel_error" for k in _PARAMS},
}
CLAIMS = (
    Claim(
        "fig04_model_fits",
        "fig04_05",
        "The bench behaves as a two-inertia system; the fitted model matches Table I "
        "(Figs. 4-5, Tab. I)",
        ("fig04_frf",),
        "resonance and antiresonance within half a frequency bin of the FRF estimate; J_M, "
        f"J_L, K within {STANDARD_ERRORS:g} standard errors of the fit",
        _c_frf,
        (
            StandIn(
                "the fit's starting point read off the FRF bins in place of the fit",
                metrics={"fig04_frf": _PICKED},
            ),
        ),
    ),
)


def value_for_antiresonance(params: PlantParams, name: str, f_Hz: float) -> float:
    """The value of parameter ``name`` that puts the undamped antiresonance at ``f_Hz``.

    The rest of ``params`` is kept; solved on `twoinertia.model.resonances`
    (Brent's method on the logarithm of the parameter).

    Parameters
    ----------
    params : PlantParams
        The plant.
    name : str
        A positive field of `PlantParams`, e.g. ``"J_L"`` [kg m^2] or ``"K"`` [N m/rad].
    f_Hz : float
        The wanted antiresonance [Hz].
    """
    from scipy.optimize import brentq

    x0 = float(getattr(params, name))

    def gap(log_scale: float) -> float:
        p = params.replace(**{name: x0 * math.exp(log_scale)})
        return resonances(p)["f_antiresonance_undamped_Hz"] - f_Hz

    return x0 * math.exp(brentq(gap, -20.0, 20.0, xtol=1e-12))


def _resonance_finding(params: PlantParams, m: Metrics) -> dict[str, str]:
    r = resonances(params)
    J_L = value_for_antiresonance(params, "J_L", PAPER_F_ANTIRESONANCE_HZ)
    K = value_for_antiresonance(params, "K", PAPER_F_ANTIRESONANCE_HZ)
    name = plant_name(params)
    return {
        "topic": "Resonance / antiresonance (Section II-B, Tab. I)",
        "paper": f"text: resonance {PAPER_F_RESONANCE_HZ:g} Hz, antiresonance "
        f"{PAPER_F_ANTIRESONANCE_HZ:g} Hz",
        "ours": f"{name} gives {r['f_resonance_undamped_Hz']:.1f} Hz and "
        f"{r['f_antiresonance_undamped_Hz']:.1f} Hz",
        "comment": f"{PAPER_F_ANTIRESONANCE_HZ:g} Hz would need J_L = {J_L * 1e3:.2f}e-3 kg m^2 "
        f"or K = {K:.0f} N m/rad with the rest of {name}; the simulations use {name} as "
        f"{'printed' if name == 'Table I' else 'given'}.",
    }


FINDINGS = (Finding("resonance_text", (), _resonance_finding),)
