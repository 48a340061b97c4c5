"""Fig. 8: joint-torque step response without and with the load-side servo (Section IV-A).

Ideal simulation on the linear plant (eps = 0, "neither nonlinear elements nor
modelling errors"): the 50 Hz low-passed 1 N m step, the load free
(``fig08_step_free``) or held by the PID servo (``fig08_step_servo``). The
paper: "With servo control, the response has larger vibration because it works
as a load-side disturbance."
"""

from __future__ import annotations

from typing import Any

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import (
    STEP_DEFAULTS,
    Case,
    CaseResult,
    design_for,
    design_settings,
    run_ideal,
    step_case_ref,
    step_metrics,
)

__all__ = ["CASES"]

_DEFAULTS: dict[str, Any] = {**STEP_DEFAULTS, "duration_s": 0.5, "eps_mrad": 0.0}


def _make(name: str, servo: bool) -> Case:
    def run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
        design = design_for(params, s)
        t, ref = step_case_ref(s, design.dt)
        tr = run_ideal(params, s, design, ref)
        return CaseResult(
            name,
            "Fig. 8",
            {"response": tr},
            step_metrics(tr, s["t_step_s"], s["amplitude_Nm"]),
            {**s, **design_settings(design)},
        )

    what = "held by the load-side PID servo" if servo else "free (no load-side servo)"
    return Case(
        name,
        "Fig. 8",
        f"JTC step response, ideal simulation, load {what}",
        {**_DEFAULTS, "servo": servo},
        run,
    )


CASES = (_make("fig08_step_free", False), _make("fig08_step_servo", True))
