"""Fig. 6: backlash identification on the bench (Section II-C, eq. (1)).

The run is `twoinertia.ident.experiments.backlash_experiment`: drive-side
velocity control (a 30 Hz PI on the 20-bit encoder's backward difference)
follows a triangular velocity reference of peak ``speed_rad_s`` and period
``reversal_period_s``, so the motor reverses twice per period and the free load
is left behind: the torsion angle crosses the gap each time.
`twoinertia.ident.identify_backlash` takes ``2 eps`` from the encoder angles at
separation (``t1``) and contact (``t2``), averaged over the reversals, as the
paper does ("using the angles at t1, t2 obtained by the encoders"); the eq. (1)
integral of the torsional velocity is reported alongside.

The impact at ``t2`` compresses the contact by about ``v_impact / omega``, so
the estimate is biased high by an amount that grows with the acceleration of
the reversal; the experiment's defaults (0.15 rad/s, 0.8 s) keep it below 1 %.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import DataResult, data_case
from twoinertia.scenarios.claims import EPS_RTOL, Claim, Metrics, quantity
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS"]

_DT = 5e-4


def _run(params: PlantParams, s: dict[str, Any]) -> DataResult:
    # The bench and the identification pull scipy.signal and python-control: imported here.
    from twoinertia.bench import BenchConfig
    from twoinertia.ident import Log, identify_backlash
    from twoinertia.ident.experiments import backlash_experiment

    run = backlash_experiment(
        params,
        duration=s["duration_s"],
        dt=_DT,
        speed_rad_s=s["speed_rad_s"],
        reversal_period_s=s["reversal_period_s"],
        encoder_bits=BenchConfig().encoder_bits,
        seed=s["seed"],
    )
    log = Log.from_columns(run, source="fig06 bench run")
    res = identify_backlash(log, method="angles")
    res_int = identify_backlash(log, method="integral")
    metrics = {
        "eps_true_mrad": params.eps * 1e3,
        "eps_identified_mrad": res.eps * 1e3,
        "eps_identified_integral_mrad": res_int.eps * 1e3,
        "eps_error_pct": 100.0 * (res.eps / params.eps - 1.0) if params.eps > 0 else math.nan,
        "eps_std_mrad": res.eps_std * 1e3,
        "n_traversals": float(res.n_traversals),
    }
    data = {
        "t_s": np.asarray(run["t"]),
        "theta_M_rad": np.asarray(run["theta_M"]),
        "theta_L_rad": np.asarray(run["theta_L"]),
        "dtheta_measured_rad": log.dtheta,
        "omega_ref_rad_s": np.asarray(run["omega_ref"]),
        "tau_M_Nm": np.asarray(run["tau_M"]),
        "T_s_Nm": np.asarray(run["T_s"]),
        "t1_s": np.array([a for a, _, _ in res.traversals]),
        "t2_s": np.array([b for _, b, _ in res.traversals]),
        "width_rad": np.array([w for _, _, w in res.traversals]),
    }
    settings = {**s, "identification": res.to_dict()}
    return metrics, settings, data


CASES = (
    data_case(
        "fig06_backlash",
        "Fig. 6",
        "backlash identification: drive-side velocity control reversing the motor, "
        "eps from the encoder angles at separation and contact",
        {"speed_rad_s": 0.15, "reversal_period_s": 0.8, "duration_s": 4.0, "seed": 0},
        _run,
    ),
)


def _c_eps(m: Metrics) -> tuple[bool, str]:
    b = m["fig06_backlash"]
    ok = abs(b["eps_identified_mrad"] / b["eps_true_mrad"] - 1.0) <= EPS_RTOL
    return ok, (
        f"identified eps {quantity(b['eps_identified_mrad'], 'mrad')} (eq. (1) integral "
        f"{quantity(b['eps_identified_integral_mrad'], 'mrad')}) over "
        f"{int(b['n_traversals'])} traversals, true {quantity(b['eps_true_mrad'], 'mrad')}"
    )


CLAIMS = (
    Claim(
        "fig06_backlash_identified",
        "fig06",
        "Averaging the reversals of drive-side velocity control identifies eps = 6.0 mrad "
        "(Fig. 6, eq. (1))",
        ("fig06_backlash",),
        f"within {EPS_RTOL:.0%} of the plant's true eps",
        _c_eps,
    ),
)
FINDINGS: tuple[Finding, ...] = ()
