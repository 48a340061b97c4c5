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

Every bench case takes the noise ``seed`` (default 0). Claims: the RFOB
estimate agrees with the sensor (Figs. 11-12), the inverse dead zone spikes
(Figs. 13, 14(a)), and JTC/LTC hold their torques on the bench (Fig. 15).
"""

from __future__ import annotations

from typing import Any

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import (
    EPS_PAPER_MRAD,
    REVERSAL_HALF_WINDOW_S,
    SINE_DEFAULTS,
    STEP_AMPLITUDE_NM,
    STEP_DEFAULTS,
    Case,
    CaseResult,
    design_for,
    design_settings,
    estimation_metrics,
    run_loop,
    sine_metrics,
    sine_reference,
    step_case_ref,
    step_metrics,
    time_vector,
)
from twoinertia.scenarios.claims import (
    ESTIMATE_TOL_NM,
    MORE_FACTOR,
    SUPPRESS,
    Claim,
    Metrics,
    quantity,
    versus,
)
from twoinertia.scenarios.fig10 import (
    hold_claim,
    make_disturbance_case,
)
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS", "make_sine_bench_case"]


def _run_step(params: PlantParams, s: dict[str, Any]) -> CaseResult:
    design = design_for(params, s)
    t, ref = step_case_ref(s, design.dt)
    tr = run_loop(params, s, design, ref, bench=True)
    m = step_metrics(tr, s["t_step_s"], s["amplitude_Nm"])
    m.update(estimation_metrics(tr))
    return CaseResult(
        "fig11_step_bench", "Fig. 11", {"response": tr}, m, {**s, **design_settings(design)}
    )


def make_sine_bench_case(
    name: str, figure: str, description: str, defaults: dict[str, Any], tuned: bool = False
) -> Case:
    """A sine case on the bench; ``tuned`` sets ``K_sig`` by the Section VI rule.

    Parameters
    ----------
    name, figure, description : str
        The case's name, paper figure and one-line description.
    defaults : dict
        Settings on top of the sine's and the bench's (``compensation``, ``f_pd_Hz``...).
    tuned : bool
        Tune ``K_sig`` to the nominal eps (`ControllerDesign.with_tuned_sigmoid`).
    """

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
        tr = run_loop(params, s, design, ref, bench=True)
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


def _c_rfob(m: Metrics) -> tuple[bool, str]:
    e11 = m["fig11_step_bench"]["rms_estimation_error_Nm"]
    e12 = m["fig12_sine_nocomp_bench"]["rms_estimation_error_Nm"]
    ok = e11 <= ESTIMATE_TOL_NM and e12 <= ESTIMATE_TOL_NM
    return ok, (
        f"RMS(T_s_hat - T_s_measured): step {quantity(e11)}, sine with backlash {quantity(e12)}"
    )


def _c_spike(m: Metrics) -> tuple[bool, str]:
    nc, iv = m["fig12_sine_nocomp_bench"], m["fig13_sine_invdz_bench"]
    ok = (
        iv["peak_motor_torque_at_reversal_Nm"]
        >= MORE_FACTOR * nc["peak_motor_torque_at_reversal_Nm"]
        and iv["max_error_after_reversal_Nm"] <= SUPPRESS * nc["max_error_after_reversal_Nm"]
    )
    return ok, (
        f"peak |T_M| within {REVERSAL_HALF_WINDOW_S * 1e3:g} ms of a reversal: inverse dead "
        f"zone {quantity(iv['peak_motor_torque_at_reversal_Nm'])}, none "
        f"{quantity(nc['peak_motor_torque_at_reversal_Nm'])}; max error after reversal "
        f"{versus(iv, nc, 'max_error_after_reversal_Nm')}"
    )


_FIG15 = ("fig15_disturbance_jtc_bench", "fig15_disturbance_ltc_bench")
CLAIMS = (
    Claim(
        "fig11_12_rfob_agrees",
        "fig11",
        "The RFOB estimate agrees with the measured torque (Figs. 11-12)",
        ("fig11_step_bench", "fig12_sine_nocomp_bench"),
        f"RMS difference at most {ESTIMATE_TOL_NM:g} N m "
        f"({100 * ESTIMATE_TOL_NM / STEP_AMPLITUDE_NM:g} % of the {STEP_AMPLITUDE_NM:g} N m "
        "amplitude)",
        _c_rfob,
    ),
    Claim(
        "fig13_invdz_spike",
        "fig12_13",
        "On the bench, the inverse dead zone with a 10 Hz FF pseudo-differential lowers the "
        "error after reversals but gives a motor-torque spike at them (Figs. 13, 14(a))",
        ("fig12_sine_nocomp_bench", "fig13_sine_invdz_bench"),
        f"peak |T_M| at reversals at least {MORE_FACTOR:g}x uncompensated; max error after "
        f"reversal at most {SUPPRESS:g}x",
        _c_spike,
    ),
    hold_claim(
        "fig15_jtc_holds_Ts_bench",
        "fig15",
        "On the bench JTC keeps T_s under the load disturbance (Fig. 15, as Fig. 10(a))",
        "T_s",
        _FIG15,
    ),
    hold_claim(
        "fig15_ltc_holds_TL_bench",
        "fig15",
        "On the bench LTC keeps T_L under the load disturbance (Fig. 15, inferred)",
        "T_L",
        _FIG15,
    ),
)
FINDINGS: tuple[Finding, ...] = ()
