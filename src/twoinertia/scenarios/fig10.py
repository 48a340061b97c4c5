"""Fig. 10: load-side step disturbance, joint-torque vs load-side torque control (Section IV-C).

Ideal simulation, linear plant (eps = 0), load servo on, 1 N m low-passed step
reference at 0.05 s and a 0.5 N m step of ``d_L`` at 0.30 s. JTC
(``mode='jtc'``) keeps ``T_s`` at the reference; LTC (``mode='ltc'``, the LDOB
estimate fed back) keeps the load-side torque ``T_L = T_s - d_L`` there.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import (
    DISTURBANCE_NM,
    STEP_DEFAULTS,
    Case,
    CaseResult,
    design_for,
    design_settings,
    disturbance_metrics,
    estimation_metrics,
    run_ideal,
    run_on_bench,
    step_case_ref,
)

__all__ = ["CASES", "make_disturbance_case"]


def make_disturbance_case(name: str, figure: str, mode: str, t_dist: float, bench: bool) -> Case:
    """A disturbance case of Fig. 10 (ideal) or Fig. 15 (bench)."""

    def run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
        design = design_for(params, s, mode=s["mode"])
        t, ref = step_case_ref(s, design.dt)
        d_L = np.where(t >= s["t_dist_s"] - 1e-12, s["d_L_Nm"], 0.0)
        runner = run_on_bench if bench else run_ideal
        tr = runner(params, s, design, ref, d_L=d_L)
        m = disturbance_metrics(tr, s["t_dist_s"])
        if bench:
            m.update(estimation_metrics(tr))
        return CaseResult(name, figure, {"response": tr}, m, {**s, **design_settings(design)})

    defaults: dict[str, Any] = {
        **STEP_DEFAULTS,
        "duration_s": 0.6,
        "eps_mrad": 0.0,
        "mode": mode,
        "d_L_Nm": DISTURBANCE_NM,
        "t_dist_s": t_dist,
    }
    if bench:
        defaults["seed"] = 0
    else:
        defaults["servo"] = True
    label = {"jtc": "joint torque control", "ltc": "load-side torque control"}[mode]
    where = "bench" if bench else "ideal simulation"
    return Case(
        name, figure, f"{label}, 0.5 N m load disturbance at {t_dist:g} s, {where}", defaults, run
    )


CASES = (
    make_disturbance_case("fig10_disturbance_jtc", "Fig. 10", "jtc", 0.30, bench=False),
    make_disturbance_case("fig10_disturbance_ltc", "Fig. 10", "ltc", 0.30, bench=False),
)
