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

The claim's margin is the identification's resolution (`eps_resolution`):
the instants t1 and t2 are known to one sample, during which the torsion
angle moves by at most the largest relative speed, twice the reversal speed
(motor and load each at most ``speed_rad_s``, in opposite directions), and
each encoder angle to one count; so ``eps = |dtheta(t2) - dtheta(t1)| / 2``
is known to ``2 speed dt + 2 counts`` (0.16 mrad, 2.7 % of 6 mrad, at the
defaults). The stand-in is half the peak-to-peak torsion angle of the whole
run (``eps_peak_to_peak_mrad``), which needs no separation or contact
instants but includes the compression at each impact.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from twoinertia.params import PAPER_DT, PlantParams
from twoinertia.scenarios.base import DataResult, bench_experiment, data_case
from twoinertia.scenarios.claims import Claim, Metrics, StandIn, quantity, within_resolution
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS", "DEFAULTS", "eps_resolution", "experiment_resolution"]

_DT = PAPER_DT
DEFAULTS: dict[str, Any] = {
    "speed_rad_s": 0.15,
    "reversal_period_s": 0.8,
    "duration_s": 4.0,
    "seed": 0,
}
"""The settings of ``fig06_backlash``."""


def eps_resolution(speed_rad_s: float, dt: float, encoder_bits: int) -> float:
    """How well the identification resolves the half-width eps [rad] (module docstring).

    Parameters
    ----------
    speed_rad_s : float
        Peak speed of the reversing velocity reference [rad/s].
    dt : float
        Sampling period [s].
    encoder_bits : int
        Encoder resolution on both sides [bits per revolution].

    Returns
    -------
    float
        ``2 speed dt + 2 * 2 pi / 2**encoder_bits`` [rad].
    """
    return 2.0 * speed_rad_s * dt + 2.0 * (2.0 * math.pi / 2**encoder_bits)


def experiment_resolution() -> float:
    """`eps_resolution` of the ``fig06_backlash`` experiment at its defaults on the bench [rad]."""
    from twoinertia.bench import BenchConfig

    return eps_resolution(DEFAULTS["speed_rad_s"], _DT, BenchConfig().encoder_bits)


def _run(params: PlantParams, s: dict[str, Any]) -> DataResult:
    # The bench and the identification pull scipy.signal and python-control: imported here.
    from twoinertia.bench import BenchConfig
    from twoinertia.ident import identify_backlash
    from twoinertia.ident.experiments import backlash_experiment

    bench = BenchConfig()
    keys = ("speed_rad_s", "reversal_period_s")
    run, log = bench_experiment(backlash_experiment, params, s, keys, _DT, "fig06 bench run")
    res = identify_backlash(log, method="angles")
    res_int = identify_backlash(log, method="integral")
    metrics = {
        "eps_true_mrad": params.eps * 1e3,
        "eps_identified_mrad": res.eps * 1e3,
        "eps_identified_integral_mrad": res_int.eps * 1e3,
        "eps_error_pct": 100.0 * (res.eps / params.eps - 1.0) if params.eps > 0 else math.nan,
        "eps_std_mrad": res.eps_std * 1e3,
        "n_traversals": float(res.n_traversals),
        "eps_resolution_mrad": eps_resolution(s["speed_rad_s"], _DT, bench.encoder_bits) * 1e3,
        "eps_peak_to_peak_mrad": 0.5 * float(np.ptp(log.dtheta)) * 1e3,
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
        DEFAULTS,
        _run,
        uses_base_design=False,
    ),
)


def _c_eps(m: Metrics) -> tuple[bool, str]:
    b = m["fig06_backlash"]
    ok = within_resolution(b["eps_identified_mrad"], b["eps_true_mrad"], b["eps_resolution_mrad"])
    return ok, (
        f"identified eps {quantity(b['eps_identified_mrad'], 'mrad')} (eq. (1) integral "
        f"{quantity(b['eps_identified_integral_mrad'], 'mrad')}) over "
        f"{int(b['n_traversals'])} traversals, true {quantity(b['eps_true_mrad'], 'mrad')}, "
        f"resolution {quantity(b['eps_resolution_mrad'], 'mrad')}"
    )


CLAIMS = (
    Claim(
        "fig06_backlash_identified",
        "fig06",
        "Averaging the reversals of drive-side velocity control identifies eps = 6.0 mrad "
        "(Fig. 6, eq. (1))",
        ("fig06_backlash",),
        "within the identification's resolution of the plant's true eps (one sample at twice "
        "the reversal speed, two encoder counts)",
        _c_eps,
        (
            StandIn(
                "half the peak-to-peak torsion angle in place of the separation/contact angles",
                metrics={"fig06_backlash": {"eps_identified_mrad": "eps_peak_to_peak_mrad"}},
            ),
        ),
    ),
)
FINDINGS: tuple[Finding, ...] = ()
