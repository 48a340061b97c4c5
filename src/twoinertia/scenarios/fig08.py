"""Fig. 8: joint-torque step response without and with the load-side servo (Section IV-A).

Ideal simulation on the linear plant (eps = 0, "neither nonlinear elements nor
modelling errors"): the 50 Hz low-passed 1 N m step, the load free
(``fig08_step_free``) or held by the PID servo (``fig08_step_servo``). The
paper: "With servo control, the response has larger vibration because it works
as a load-side disturbance." The claim checks the direction; the finding
reports the size (small: the servo's disturbance is mostly rejected).
"""

from __future__ import annotations

import math
from typing import Any

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import (
    STEP_DEFAULTS,
    VIBRATION_DELAY_S,
    Case,
    CaseResult,
    design_for,
    design_settings,
    run_loop,
    step_case_ref,
    step_metrics,
)
from twoinertia.scenarios.claims import MORE_FACTOR, Claim, Metrics, quantity, versus
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS"]

_DEFAULTS: dict[str, Any] = {**STEP_DEFAULTS, "duration_s": 0.5, "eps_mrad": 0.0}


def _make(name: str, servo: bool) -> Case:
    def run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
        design = design_for(params, s)
        t, ref = step_case_ref(s, design.dt)
        tr = run_loop(params, s, design, ref)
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


def _c_fig08(m: Metrics) -> tuple[bool, str]:
    free, servo = m["fig08_step_free"], m["fig08_step_servo"]
    v0, v1 = free["residual_vibration_Nm"], servo["residual_vibration_Nm"]
    ok = v1 >= MORE_FACTOR * v0
    return ok, (
        f"residual vibration (RMS of T_s - T_ref from {VIBRATION_DELAY_S:g} s after the step): "
        f"with servo {quantity(v1)}, without {quantity(v0)} "
        f"(ratio {v1 / v0 if v0 else math.inf:.3g}); "
        f"settling time {versus(servo, free, 'settling_time_s', 's')}"
    )


CLAIMS = (
    Claim(
        "fig08_servo_vibrates_more",
        "fig08",
        "With the load-side servo the step response has larger vibration (Fig. 8)",
        ("fig08_step_free", "fig08_step_servo"),
        f"residual vibration with servo at least {MORE_FACTOR:g}x without",
        _c_fig08,
    ),
)


def _size_finding(params: PlantParams, m: Metrics) -> dict[str, str]:
    v0 = m["fig08_step_free"]["residual_vibration_Nm"]
    v = m["fig08_step_servo"]["residual_vibration_Nm"]
    amplitude = _DEFAULTS["amplitude_Nm"]
    passed = CLAIMS[0].check(m)[0]
    return {
        "topic": "Size of the servo-induced vibration (Fig. 8)",
        "paper": "clearly visible extra vibration with the load-side servo",
        "ours": f"residual vibration with servo {v:.2g} N m RMS "
        f"({100 * v / amplitude:.2g} % of the {amplitude:g} N m step), without {v0:.2g} N m",
        "comment": f"the direction is {'reproduced' if passed else 'not reproduced'} "
        f"({CLAIMS[0].id}), the size is not: with the default load-side PID servo "
        "(twoinertia.engine.LoadServo) and this controller the disturbance it injects is "
        "mostly rejected; the paper's servo gains are not given.",
    }


FINDINGS = (
    Finding("fig08_vibration_size", ("fig08_step_free", "fig08_step_servo"), _size_finding),
)
