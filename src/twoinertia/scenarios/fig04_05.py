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
"""

from __future__ import annotations

from typing import Any

import numpy as np

from twoinertia.bench import BenchConfig
from twoinertia.ident import Log, estimate_frf, fit_two_inertia, two_inertia_response
from twoinertia.ident.experiments import frf_experiment
from twoinertia.model import frf, resonances
from twoinertia.params import PlantParams
from twoinertia.scenarios.base import Case, CaseResult

__all__ = ["CASES"]

_DT = 5e-4


def _db(x: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.abs(x))


def _run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
    bench = BenchConfig()
    run = frf_experiment(
        params,
        duration=s["duration_s"],
        dt=_DT,
        amplitude_Nm=s["amplitude_Nm"],
        period_s=s["period_s"],
        encoder_bits=bench.encoder_bits,
        noise_Nm=bench.motor_torque_noise_Nm,
        preload_Nm=s["preload_Nm"],
        seed=s["seed"],
    )
    log = Log.from_columns(run, source="fig04_frf bench run")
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
    metrics = {
        "f_resonance_model_Hz": model["f_resonance_Hz"],
        "f_antiresonance_model_Hz": model["f_antiresonance_Hz"],
        "f_resonance_fit_Hz": fit.f_resonance_Hz,
        "f_antiresonance_fit_Hz": fit.f_antiresonance_Hz,
        "J_M_fit_rel_error": fit.J_M / params.J_M - 1.0,
        "J_L_fit_rel_error": fit.J_L / params.J_L - 1.0,
        "K_fit_rel_error": fit.K / params.K - 1.0,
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
    return CaseResult("fig04_frf", "Figs. 4, 5", {}, metrics, settings, data, primary="data")


CASES = (
    Case(
        "fig04_frf",
        "Figs. 4, 5",
        "FRFs torque -> theta_M, theta_L: Table I analytic vs periodic-multisine estimate on "
        "the bench (preloaded gear, 20-bit encoders) and the fitted model",
        {"duration_s": 8.0, "amplitude_Nm": 0.05, "period_s": 1.0, "preload_Nm": 0.3, "seed": 0},
        _run,
    ),
)
