"""Fig. 7: the designed controller and the analysis of its sampled-data loop (Sections III-IV).

One case, ``fig07_loops``, on the linear plant (eps = 0):

* the design of every other case (`base_design`) against its criteria
  (`twoinertia.design.evaluate_design`): ``Ms_velocity``, ``Ms_jtc``,
  ``Ms_ltc``, the 1 N m step on the bench's loop and on the ideal loop
  (``step_*``), the predicted backlash limit cycles; the same for the paper's
  pole placement (``pp_*``, `twoinertia.design.design_controller` with
  ``method="pole_placement"``), so that its overshoot is reported beside;
* the loop analyses at the motor-torque input (`twoinertia.analysis.loop_report`)
  with the one-sample computation delay: ``jtc_delay``, ``ltc_delay`` with
  ideal velocities, ``jtc_bench``, ``ltc_bench`` with the velocities the
  controller estimates itself, and ``ltc_ldob_at_rfob_*`` with the LDOB at the
  RFOB's cutoff (the paper states no LDOB cutoff);
* ``dc_sensitivity`` of ``jtc_bench`` against the closed form ``1 + D_M/D_L``
  (`twoinertia.design` explains why the actuator-side ``Ms`` is not a
  criterion).

Each loop analysis ``<loop>`` gives the metrics ``<loop>_<quantity>`` for the
scalars of `twoinertia.analysis.LoopReport.to_dict` (booleans as 1 or 0) and
the data array ``<loop>_poles``; `loop_reports` turns a result back into the
``LoopReport.to_dict`` form of metrics.json's ``design`` block. The paper
claims nothing about margins, so there is no claim; the findings report the
design and the LDOB cutoff.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import CaseResult, DataResult, base_design, data_case, ideal_design
from twoinertia.scenarios.claims import Claim, Metrics
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS", "DESIGN_LOOPS", "QUANTITIES", "loop_reports"]

NAME = "fig07_loops"
QUANTITIES = (
    "stable",
    "max_pole_radius",
    "sensitivity_peak",
    "gain_margin_dB",
    "gain_margin_low_dB",
    "conditionally_stable",
    "phase_margin_deg",
    "gain_crossover_Hz",
    "phase_crossover_Hz",
)
"""The scalars of `twoinertia.analysis.LoopReport` reported per loop."""
DESIGN_LOOPS = ("jtc_delay", "ltc_delay", "jtc_bench", "ltc_bench")
"""The loops of the design itself (metrics.json ``design`` block, as ``loop_<name>``)."""


def _evaluation(prefix: str, ev: Any) -> dict[str, float]:
    return {
        f"{prefix}Ms_velocity": ev.Ms_velocity,
        f"{prefix}Ms_jtc": ev.Ms_jtc,
        f"{prefix}Ms_ltc": ev.Ms_ltc,
        f"{prefix}step_overshoot_bench_pct": ev.step_bench["overshoot_pct"],
        f"{prefix}step_settling_bench_s": ev.step_bench["settling_time_s"],
        f"{prefix}step_peak_T_M_bench_Nm": ev.step_bench["peak_T_M_Nm"],
        f"{prefix}step_overshoot_ideal_pct": ev.step_ideal["overshoot_pct"],
        f"{prefix}step_settling_ideal_s": ev.step_ideal["settling_time_s"],
        f"{prefix}criteria_met": float(ev.ok),
        f"{prefix}limit_cycles": float(len(ev.limit_cycles)),
    }


def _run(params: PlantParams, s: dict[str, Any]) -> DataResult:
    # The loop analysis is imported when the case runs (python-control, scipy).
    from twoinertia.analysis import linear_loop, loop_report
    from twoinertia.design import DesignCriteria, evaluate_design, pole_placement_beside

    design = base_design(params)
    linear = params.replace(eps=0.0)
    ltc = design.replace(mode="ltc")
    probe = ltc.replace(f_ldob_Hz=design.f_rfob_Hz)
    loops = {
        "jtc_delay": (design, None),
        "ltc_delay": (ltc, None),
        "jtc_bench": (design, design.sensors()),
        "ltc_bench": (ltc, ltc.sensors()),
        "ltc_ldob_at_rfob_delay": (probe, None),
        "ltc_ldob_at_rfob_bench": (probe, probe.sensors()),
    }
    c = DesignCriteria()
    metrics: dict[str, float] = {
        "f_vel_Hz": design.f_vel_Hz,
        "f_dob_Hz": design.f_dob_Hz,
        "f_torque_Hz": design.f_torque_Hz,
        "torque_zeta": design.torque_zeta,
        "f_ldob_Hz": design.f_ldob_Hz,
        "f_ldob_ideal_Hz": ideal_design(params, design).f_ldob_Hz,
        "f_rfob_Hz": design.f_rfob_Hz,
        "max_Ms": c.max_Ms,
        "max_overshoot_pct": c.max_overshoot_pct,
        **_evaluation("", evaluate_design(design, params, c)),
    }
    pp = pole_placement_beside(design, params, c)
    metrics.update(
        {"pp_f_vel_Hz": pp.f_vel_Hz, "pp_f_torque_Hz": pp.f_torque_Hz}
        | _evaluation("pp_", evaluate_design(pp, params, c))
    )
    data: dict[str, np.ndarray] = {}
    for name, (d, sensors) in loops.items():
        rep = loop_report(d, linear, True, sensors)
        summary = rep.to_dict()
        summary["gain_margin_low_dB"] = rep.gain_margin_low_dB
        metrics.update({f"{name}_{q}": float(summary[q]) for q in QUANTITIES})
        data[f"{name}_poles"] = np.asarray(rep.poles, dtype=complex)
    L0 = linear_loop(design, linear, True, design.sensors()).loop_response(np.array([1e-5]))[0]
    metrics["dc_sensitivity"] = float(1.0 / abs(1.0 + L0))
    metrics["dc_sensitivity_closed_form"] = 1.0 + params.D_M / params.D_L
    settings = {**s, "delay": True, "eps_mrad": 0.0}
    return metrics, settings, data


CASES = (
    data_case(
        NAME,
        "Fig. 7",
        "the designed controller against its criteria, the paper's pole placement beside it, "
        "and the loop analyses (one-sample delay, eps = 0): JTC and LTC, ideal and "
        "pseudo-differential velocities, LTC with the LDOB at the RFOB cutoff",
        {},
        _run,
        heavy=True,  # a second design search (the pole placement) and six loop analyses
    ),
)
CLAIMS: tuple[Claim, ...] = ()


def loop_reports(result: CaseResult) -> dict[str, dict[str, Any]]:
    """The design's loops of a ``fig07_loops`` result, as ``LoopReport.to_dict`` entries.

    Parameters
    ----------
    result : CaseResult
        The result of ``fig07_loops``.

    Returns
    -------
    dict
        ``{"loop_jtc_delay": {...}, ...}`` for `DESIGN_LOOPS`.
    """
    out: dict[str, dict[str, Any]] = {}
    for name in DESIGN_LOOPS:
        entry: dict[str, Any] = {q: result.metrics[f"{name}_{q}"] for q in QUANTITIES}
        entry["stable"] = bool(entry["stable"])
        entry["conditionally_stable"] = bool(entry["conditionally_stable"])
        entry["poles"] = [[float(z.real), float(z.imag)] for z in result.data[f"{name}_poles"]]
        out[f"loop_{name}"] = entry
    return out


def _loop_state(m: Mapping[str, float], name: str) -> str:
    if m[f"{name}_stable"]:
        return f"has Ms {m[f'{name}_sensitivity_peak']:.1f} at the motor-torque input"
    return f"is unstable (max |pole| {m[f'{name}_max_pole_radius']:.3f})"


def _ldob_finding(params: PlantParams, m: Metrics) -> dict[str, str]:
    r = m[NAME]
    probe, f_ldob, max_ms = r["f_rfob_Hz"], r["f_ldob_Hz"], r["max_Ms"]
    if f_ldob < probe:
        rule = (
            f"design_controller lowers the LDOB to the highest cutoff keeping the load-side "
            f"torque loop within Ms <= {max_ms:g} on the bench's loop ({f_ldob:g} Hz; "
            f"{r['f_ldob_ideal_Hz']:g} Hz for the ideal Section IV loop)."
        )
    else:
        rule = (
            f"with the LDOB lag-matched to the RFOB that cutoff keeps the load-side torque "
            f"loop within Ms <= {max_ms:g}, so the LDOB keeps it "
            f"({r['f_ldob_ideal_Hz']:g} Hz in the ideal Section IV loop)."
        )
    return {
        "topic": "LDOB cutoff (Section III-C; not stated)",
        "paper": "not given",
        "ours": f"f_ldob = {f_ldob:g} Hz",
        "comment": f"with a {probe:g} Hz LDOB (the RFOB's cutoff) the LTC loop with the "
        f"one-sample delay {_loop_state(r, 'ltc_ldob_at_rfob_delay')} with ideal velocities "
        f"and {_loop_state(r, 'ltc_ldob_at_rfob_bench')} with the bench's pseudo-differential "
        f"velocities; {rule}",
    }


def _gains_finding(params: PlantParams, m: Metrics) -> dict[str, str]:
    r = m[NAME]
    met = "meets" if r["criteria_met"] else "does NOT meet"
    pp_met = "meets" if r["pp_criteria_met"] else "misses"
    return {
        "topic": "Controller gains (Section IV-A: 'as high as possible considering the stable "
        "margin'; torque PI by pole placement on K/s)",
        "paper": "no gains given",
        "ours": f"velocity loop {r['f_vel_Hz']:.1f} Hz, DOB {r['f_dob_Hz']:.1f} Hz, torque PI "
        f"poles {r['f_torque_Hz']:.1f} Hz (zeta {r['torque_zeta']:.2g}); the design {met} its "
        f"criteria (Ms <= {r['max_Ms']:g}, overshoot <= {r['max_overshoot_pct']:g} %): "
        f"Ms {r['Ms_velocity']:.2f} (velocity loop), {r['Ms_jtc']:.2f} / {r['Ms_ltc']:.2f} "
        f"(torque loop JTC / LTC); step overshoot {r['step_overshoot_bench_pct']:.1f} % "
        f"on the bench's loop, {r['step_overshoot_ideal_pct']:.1f} % ideal",
        "comment": f"the PI is chosen on the loop that includes the RFOB's low-pass; the "
        f"paper's pole placement (a double pole, the fastest meeting the Ms criteria: "
        f"{r['pp_f_torque_Hz']:.0f} Hz with a {r['pp_f_vel_Hz']:.0f} Hz velocity loop) "
        f"overshoots {r['pp_step_overshoot_bench_pct']:.1f} % / "
        f"{r['pp_step_overshoot_ideal_pct']:.1f} % and {pp_met} them. At the motor-torque "
        f"input the sensitivity at DC is {r['dc_sensitivity']:.3g} whatever the gains "
        f"((D_M + D_L)/D_L = {r['dc_sensitivity_closed_form']:.3g}: JTC with a free load cancels "
        f"the motor's own viscosity), so Ms there is {r['jtc_bench_sensitivity_peak']:.2f} and "
        f"not a criterion. Margins there on the bench's loop: gain "
        f"{r['jtc_bench_gain_margin_dB']:.2f} dB and phase "
        f"{r['jtc_bench_phase_margin_deg']:.1f} deg in JTC, "
        f"{r['ltc_bench_gain_margin_dB']:.2f} dB and {r['ltc_bench_phase_margin_deg']:.1f} deg "
        "in LTC (scaling the motor torque by the gain margin makes the simulated loop lose "
        "stability there: tests/test_analysis.py). "
        f"{int(r['limit_cycles'])} backlash limit cycle(s) predicted.",
    }


FINDINGS = (
    Finding("controller_gains", (NAME,), _gains_finding),
    Finding("ldob_cutoff", (NAME,), _ldob_finding),
)
