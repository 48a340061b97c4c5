"""Fig. 9: sinusoidal joint-torque reference through backlash, ideal simulation (Section IV-B).

The plant has the identified dead zone eps = 6 mrad and starts in its middle;
the load-side servo is on ("all simulation and experimental results below are
the results with load-side servo"). Three cases with the same 1 N m, 2 Hz
reference: no compensation, the inverse dead zone in the FF (the paper's
method), and the linear plant (eps = 0, no compensation) as the baseline the
compensation tries to recover. The FF pseudo-differential is the design's
100 Hz and the motor torque is not limited (a simulation).
"""

from __future__ import annotations

from typing import Any

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import (
    EPS_PAPER_MRAD,
    SINE_DEFAULTS,
    Case,
    CaseResult,
    design_for,
    design_settings,
    run_ideal,
    sine_metrics,
    sine_reference,
    time_vector,
)

__all__ = ["CASES"]


def _make(name: str, compensation: str, eps_mrad: float, what: str) -> Case:
    def run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
        design = design_for(params, s, compensation=s["compensation"])
        t = time_vector(s["duration_s"], design.dt)
        ref = sine_reference(t, s["amplitude_Nm"], s["freq_Hz"])
        tr = run_ideal(params, s, design, ref)
        return CaseResult(
            name, "Fig. 9", {"response": tr}, sine_metrics(tr), {**s, **design_settings(design)}
        )

    defaults = {
        **SINE_DEFAULTS,
        "eps_mrad": eps_mrad,
        "compensation": compensation,
        "f_pd_Hz": 100.0,
        "servo": True,
    }
    return Case(name, "Fig. 9", f"sine 1 N m 2 Hz, ideal simulation, {what}", defaults, run)


CASES = (
    _make("fig09_sine_nocomp", "none", EPS_PAPER_MRAD, "backlash, no compensation"),
    _make(
        "fig09_sine_invdz",
        "inverse_dead_zone",
        EPS_PAPER_MRAD,
        "backlash, inverse dead zone compensation",
    ),
    _make("fig09_sine_linear", "none", 0.0, "linear plant (eps = 0) baseline"),
)
