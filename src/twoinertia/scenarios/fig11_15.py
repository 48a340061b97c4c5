"""Figs. 11-15: the Section V experiments, run on the simulated bench (`twoinertia.bench`).

* ``fig11_step_bench`` -- Fig. 11: the 1 N m step (eps = 0), the RFOB estimate
  ``T_s_hat`` against the torque sensor.
* ``fig12_sine_nocomp_bench`` -- Fig. 12: the 1 N m, 2 Hz sine through the
  6 mrad backlash, no compensation, the design's 100 Hz FF pseudo-differential
  (the paper lowers it only for the compensated runs).
* ``fig13_sine_invdz_bench`` -- Figs. 13 and 14(a): inverse dead zone with the
  FF pseudo-differential lowered to 10 Hz; the motor torque shows the spike.
* ``fig15_disturbance_jtc_bench`` / ``fig15_disturbance_ltc_bench`` -- Fig. 15:
  0.5 N m load disturbance at 0.25 s (eps = 0).

Every bench case takes the noise ``seed`` (default 0).
"""

from __future__ import annotations

from typing import Any

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import (
    EPS_PAPER_MRAD,
    SINE_DEFAULTS,
    STEP_DEFAULTS,
    Case,
    CaseResult,
    design_for,
    design_settings,
    estimation_metrics,
    run_on_bench,
    sine_metrics,
    sine_reference,
    step_case_ref,
    step_metrics,
    time_vector,
)
from twoinertia.scenarios.fig10 import make_disturbance_case

__all__ = ["CASES", "make_sine_bench_case"]


def _run_step(params: PlantParams, s: dict[str, Any]) -> CaseResult:
    design = design_for(params, s)
    t, ref = step_case_ref(s, design.dt)
    tr = run_on_bench(params, s, design, ref)
    m = step_metrics(tr, s["t_step_s"], s["amplitude_Nm"])
    m.update(estimation_metrics(tr))
    return CaseResult(
        "fig11_step_bench", "Fig. 11", {"response": tr}, m, {**s, **design_settings(design)}
    )


def make_sine_bench_case(
    name: str, figure: str, description: str, defaults: dict[str, Any], tuned: bool = False
) -> Case:
    """A sine case on the bench; ``tuned`` sets ``K_sig`` by the Section VI rule."""

    def run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
        changes: dict[str, Any] = {"compensation": s["compensation"]}
        if "K_sig" in s:
            changes["K_sig"] = s["K_sig"]
        if "a" in s:
            changes["a"] = s["a"]
        design = design_for(params, s, **changes)
        if tuned:
            design = design.with_tuned_sigmoid(s["a"])
        t = time_vector(s["duration_s"], design.dt)
        ref = sine_reference(t, s["amplitude_Nm"], s["freq_Hz"])
        tr = run_on_bench(params, s, design, ref)
        m = sine_metrics(tr)
        m.update(estimation_metrics(tr))
        return CaseResult(name, figure, {"response": tr}, m, {**s, **design_settings(design)})

    full = {**SINE_DEFAULTS, "eps_mrad": EPS_PAPER_MRAD, "seed": 0, **defaults}
    return Case(name, figure, description, full, run)


CASES = (
    Case(
        "fig11_step_bench",
        "Fig. 11",
        "JTC step on the bench (eps = 0): RFOB estimate vs torque sensor",
        {**STEP_DEFAULTS, "duration_s": 0.5, "eps_mrad": 0.0, "seed": 0},
        _run_step,
    ),
    make_sine_bench_case(
        "fig12_sine_nocomp_bench",
        "Fig. 12",
        "sine 1 N m 2 Hz on the bench with backlash, no compensation (FF PD 100 Hz)",
        {"compensation": "none", "f_pd_Hz": 100.0},
    ),
    make_sine_bench_case(
        "fig13_sine_invdz_bench",
        "Figs. 13, 14(a)",
        "sine 1 N m 2 Hz on the bench, inverse dead zone, FF PD lowered to 10 Hz",
        {"compensation": "inverse_dead_zone", "f_pd_Hz": 10.0},
    ),
    make_disturbance_case("fig15_disturbance_jtc_bench", "Fig. 15", "jtc", 0.25, bench=True),
    make_disturbance_case("fig15_disturbance_ltc_bench", "Fig. 15", "ltc", 0.25, bench=True),
)
