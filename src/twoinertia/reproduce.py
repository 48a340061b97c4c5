"""Reproduce the paper: run every case, check every claim, write figures, metrics and a report.

`reproduce` runs the cases of `twoinertia.scenarios.CASES`, draws one PNG
per figure group (`twoinertia.plots`), checks the paper's claims against the
metrics (each with its stated margin, `CLAIMS`) and writes into ``out_dir``:

* ``metrics.json`` -- ``{"params", "design", "cases": {case: {metric: value}},
  "claims": [...], "discrepancies": [...], "settings": {case: {...}}, "meta"}``;
* ``figNN....png`` -- one per figure group;
* ``index.html`` -- the self-contained report (`twoinertia.report.render_html`).

A claim that fails is reported as failed, with its numbers, and listed under
"Where the paper does not add up" with the reason where it is understood.
Nothing is tuned to make a claim pass: the cases run with the settings
documented in `twoinertia.scenarios.base` and `twoinertia.bench`.
"""

from __future__ import annotations

import math
import os
import platform
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from twoinertia.analysis import loop_report
from twoinertia.design import MAX_MS
from twoinertia.model import resonances
from twoinertia.params import ParameterError, PlantParams
from twoinertia.scenarios import CASES, CaseResult, base_design

__all__ = ["reproduce", "CLAIMS", "Claim", "Figure", "figures", "check_claims", "discrepancies"]

Metrics = Mapping[str, Mapping[str, float]]
Progress = Callable[[int, int, str], None]

# Margins of the claims (named so that the report and the tests quote the same numbers).
MORE_FACTOR = 2.0  # "larger": at least twice
STUCK_EXTRA_S = 5e-3  # "sticks": at least 10 samples longer than the linear plant
HALF = 0.5  # "shortens": at most half
BETTER = 0.9  # "lowers the error": at least 10 % lower
NOT_WORSE = 1.1  # "without a worse error": at most 10 % higher
SUPPRESS = 0.95  # "suppress the maximum amplitude": at least 5 % lower
# "holds X under the disturbance": RMS error of X at most 1/4 of the other mode's.
HOLD_FACTOR = 0.25
FINAL_TOL_NM = 0.02  # final value within 2 % of the 1 N m reference
ESTIMATE_TOL_NM = 0.1  # RFOB vs sensor: RMS difference at most 10 % of the 1 N m amplitude
PEAK_LOWER = 0.75  # "lowers the peak motor torque": at least 25 % lower
FREQ_RTOL = 0.02  # fitted resonance/antiresonance within 2 % of Table I's
PARAM_RTOL = 0.05  # fitted J_M, J_L, K within 5 %
EPS_RTOL = 0.10  # identified eps within 10 % of the true 6 mrad
INTERCEPT_RTOL = 0.10  # preset's tangent intercept within 10 % of eps (the paper's own rule)


@dataclass(frozen=True)
class Claim:
    """A statement of the paper, checked from case metrics.

    ``check(m) -> (passed, evidence)`` gets ``m[case][metric]``; ``margin``
    states the tolerance in words; ``why_if_failed`` the understood reason
    (shown when it fails).
    """

    id: str
    figure: str
    statement: str
    cases: tuple[str, ...]
    margin: str
    check: Callable[[Metrics], tuple[bool, str]]
    why_if_failed: str = ""


def _f(x: float, unit: str = "N m", digits: int = 4) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "NaN"
    return f"{x:.{digits}g} {unit}".rstrip()


def _c_fig08(m: Metrics) -> tuple[bool, str]:
    free, servo = m["fig08_step_free"], m["fig08_step_servo"]
    v0, v1 = free["residual_vibration_Nm"], servo["residual_vibration_Nm"]
    ok = v1 >= MORE_FACTOR * v0
    return ok, (
        f"residual vibration (RMS of T_s - T_ref from 0.1 s after the step): "
        f"with servo {_f(v1)}, without {_f(v0)} (ratio {v1 / v0 if v0 else math.inf:.3g}); "
        f"settling time {_f(servo['settling_time_s'], 's')} vs "
        f"{_f(free['settling_time_s'], 's')}"
    )


def _c_fig09_sticks(m: Metrics) -> tuple[bool, str]:
    nc, lin = m["fig09_sine_nocomp"], m["fig09_sine_linear"]
    ok = nc["stuck_time_s"] >= lin["stuck_time_s"] + STUCK_EXTRA_S
    return ok, (
        f"stuck time per reversal: no compensation {_f(nc['stuck_time_s'], 's')}, "
        f"linear plant {_f(lin['stuck_time_s'], 's')}; max error after reversal "
        f"{_f(nc['max_error_after_reversal_Nm'])} vs "
        f"{_f(lin['max_error_after_reversal_Nm'])}"
    )


def _c_fig09_invdz(m: Metrics) -> tuple[bool, str]:
    nc, iv = m["fig09_sine_nocomp"], m["fig09_sine_invdz"]
    ok = (
        iv["stuck_time_s"] <= HALF * nc["stuck_time_s"]
        and iv["rms_error_Nm"] <= BETTER * nc["rms_error_Nm"]
        and iv["max_error_after_reversal_Nm"] <= BETTER * nc["max_error_after_reversal_Nm"]
    )
    return ok, (
        f"inverse dead zone vs none: stuck time {_f(iv['stuck_time_s'], 's')} vs "
        f"{_f(nc['stuck_time_s'], 's')}; RMS error {_f(iv['rms_error_Nm'])} vs "
        f"{_f(nc['rms_error_Nm'])}; max error after reversal "
        f"{_f(iv['max_error_after_reversal_Nm'])} vs "
        f"{_f(nc['max_error_after_reversal_Nm'])}"
    )


def _hold_Ts(jtc: str, ltc: str) -> Callable[[Metrics], tuple[bool, str]]:
    def check(m: Metrics) -> tuple[bool, str]:
        j, lt = m[jtc], m[ltc]
        ok = (
            j["rms_joint_torque_error_Nm"] <= HOLD_FACTOR * lt["rms_joint_torque_error_Nm"]
            and abs(j["final_joint_torque_Nm"] - 1.0) <= FINAL_TOL_NM
        )
        return ok, (
            f"RMS of T_s - T_ref after the disturbance: JTC "
            f"{_f(j['rms_joint_torque_error_Nm'])}, LTC "
            f"{_f(lt['rms_joint_torque_error_Nm'])}; final T_s: JTC "
            f"{_f(j['final_joint_torque_Nm'])}, LTC {_f(lt['final_joint_torque_Nm'])}"
        )

    return check


def _hold_TL(jtc: str, ltc: str) -> Callable[[Metrics], tuple[bool, str]]:
    def check(m: Metrics) -> tuple[bool, str]:
        j, lt = m[jtc], m[ltc]
        ok = (
            lt["rms_load_torque_error_Nm"] <= HOLD_FACTOR * j["rms_load_torque_error_Nm"]
            and abs(lt["final_load_torque_Nm"] - 1.0) <= FINAL_TOL_NM
        )
        return ok, (
            f"RMS of T_L - T_ref after the disturbance: LTC "
            f"{_f(lt['rms_load_torque_error_Nm'])}, JTC "
            f"{_f(j['rms_load_torque_error_Nm'])}; final T_L: LTC "
            f"{_f(lt['final_load_torque_Nm'])}, JTC {_f(j['final_load_torque_Nm'])}"
        )

    return check


def _c_rfob(m: Metrics) -> tuple[bool, str]:
    e11 = m["fig11_step_bench"]["rms_estimation_error_Nm"]
    e12 = m["fig12_sine_nocomp_bench"]["rms_estimation_error_Nm"]
    ok = e11 <= ESTIMATE_TOL_NM and e12 <= ESTIMATE_TOL_NM
    return ok, f"RMS(T_s_hat - T_s_measured): step {_f(e11)}, sine with backlash {_f(e12)}"


def _c_spike(m: Metrics) -> tuple[bool, str]:
    nc, iv = m["fig12_sine_nocomp_bench"], m["fig13_sine_invdz_bench"]
    ok = (
        iv["peak_motor_torque_at_reversal_Nm"]
        >= MORE_FACTOR * nc["peak_motor_torque_at_reversal_Nm"]
        and iv["max_error_after_reversal_Nm"] <= SUPPRESS * nc["max_error_after_reversal_Nm"]
    )
    return ok, (
        f"peak |T_M| within 20 ms of a reversal: inverse dead zone "
        f"{_f(iv['peak_motor_torque_at_reversal_Nm'])}, none "
        f"{_f(nc['peak_motor_torque_at_reversal_Nm'])}; max error after reversal "
        f"{_f(iv['max_error_after_reversal_Nm'])} vs "
        f"{_f(nc['max_error_after_reversal_Nm'])}"
    )


def _sigmoid_vs_invdz(case: str) -> Callable[[Metrics], tuple[bool, str]]:
    def check(m: Metrics) -> tuple[bool, str]:
        sg, iv = m[case], m["fig13_sine_invdz_bench"]
        ok = (
            sg["peak_motor_torque_at_reversal_Nm"] <= HALF * iv["peak_motor_torque_at_reversal_Nm"]
            and sg["peak_motor_torque_Nm"] <= PEAK_LOWER * iv["peak_motor_torque_Nm"]
            and sg["rms_error_Nm"] <= NOT_WORSE * iv["rms_error_Nm"]
            and sg["max_error_after_reversal_Nm"] <= NOT_WORSE * iv["max_error_after_reversal_Nm"]
        )
        return ok, (
            f"sigmoid vs inverse dead zone: peak |T_M| at reversals "
            f"{_f(sg['peak_motor_torque_at_reversal_Nm'])} vs "
            f"{_f(iv['peak_motor_torque_at_reversal_Nm'])}; peak |T_M| "
            f"{_f(sg['peak_motor_torque_Nm'])} vs {_f(iv['peak_motor_torque_Nm'])}; "
            f"RMS error {_f(sg['rms_error_Nm'])} vs {_f(iv['rms_error_Nm'])}; "
            f"max error after reversal {_f(sg['max_error_after_reversal_Nm'])} vs "
            f"{_f(iv['max_error_after_reversal_Nm'])}"
        )

    return check


def _sigmoid_vs_none(case: str) -> Callable[[Metrics], tuple[bool, str]]:
    def check(m: Metrics) -> tuple[bool, str]:
        sg, nc = m[case], m["fig12_sine_nocomp_bench"]
        ok = sg["rms_error_Nm"] <= BETTER * nc["rms_error_Nm"]
        return ok, (
            f"RMS error: sigmoid {_f(sg['rms_error_Nm'])}, no compensation "
            f"{_f(nc['rms_error_Nm'])}; max error after reversal "
            f"{_f(sg['max_error_after_reversal_Nm'])} vs "
            f"{_f(nc['max_error_after_reversal_Nm'])}"
        )

    return check


def _c_frf(m: Metrics) -> tuple[bool, str]:
    f = m["fig04_frf"]
    fr = f["f_resonance_fit_Hz"] / f["f_resonance_model_Hz"] - 1.0
    fa = f["f_antiresonance_fit_Hz"] / f["f_antiresonance_model_Hz"] - 1.0
    rel = [f["J_M_fit_rel_error"], f["J_L_fit_rel_error"], f["K_fit_rel_error"]]
    ok = abs(fr) <= FREQ_RTOL and abs(fa) <= FREQ_RTOL and max(map(abs, rel)) <= PARAM_RTOL
    return ok, (
        f"fitted resonance {_f(f['f_resonance_fit_Hz'], 'Hz')} (model "
        f"{_f(f['f_resonance_model_Hz'], 'Hz')}), antiresonance "
        f"{_f(f['f_antiresonance_fit_Hz'], 'Hz')} (model "
        f"{_f(f['f_antiresonance_model_Hz'], 'Hz')}); relative errors J_M "
        f"{rel[0]:+.2%}, J_L {rel[1]:+.2%}, K {rel[2]:+.2%}"
    )


def _c_eps(m: Metrics) -> tuple[bool, str]:
    b = m["fig06_backlash"]
    ok = abs(b["eps_identified_mrad"] / b["eps_true_mrad"] - 1.0) <= EPS_RTOL
    return ok, (
        f"identified eps {_f(b['eps_identified_mrad'], 'mrad')} (eq. (1) integral "
        f"{_f(b['eps_identified_integral_mrad'], 'mrad')}) over "
        f"{int(b['n_traversals'])} traversals, true {_f(b['eps_true_mrad'], 'mrad')}"
    )


def _c_preset(m: Metrics) -> tuple[bool, str]:
    g = m["fig16_models"]
    ok = abs(g["intercept_paper_mrad"] / g["eps_mrad"] - 1.0) <= INTERCEPT_RTOL
    return ok, (
        f"tangent intercept of K_sig = 0.050, a = 5000: "
        f"{_f(g['intercept_paper_mrad'], 'mrad')}; identified eps "
        f"{_f(g['eps_mrad'], 'mrad')}; the rule gives K_sig = {g['K_sig_tuned']:.4f}"
    )


_PRESET_WHY = (
    "The preset K_sig = 0.050 (a = 5000) has a slope-1 tangent intercept of 23.7 mrad, "
    "about four times the identified eps = 6 mrad, so the FF pushes the motor across "
    "four times the gap at every reversal: T_s overshoots after each reversal. With "
    "K_sig tuned by the paper's own rule (0.0141) the sigmoid model behaves as claimed."
)

CLAIMS: tuple[Claim, ...] = (
    Claim(
        "fig04_model_fits",
        "fig04_05",
        "The bench behaves as a two-inertia system; the fitted model matches Table I "
        "(Figs. 4-5, Tab. I)",
        ("fig04_frf",),
        f"resonance and antiresonance within {FREQ_RTOL:.0%}, J_M, J_L, K within {PARAM_RTOL:.0%}",
        _c_frf,
    ),
    Claim(
        "fig06_backlash_identified",
        "fig06",
        "Averaging the reversals of drive-side velocity control identifies eps = 6.0 mrad "
        "(Fig. 6, eq. (1))",
        ("fig06_backlash",),
        f"within {EPS_RTOL:.0%} of the true 6 mrad",
        _c_eps,
    ),
    Claim(
        "fig08_servo_vibrates_more",
        "fig08",
        "With the load-side servo the step response has larger vibration (Fig. 8)",
        ("fig08_step_free", "fig08_step_servo"),
        f"residual vibration with servo at least {MORE_FACTOR:g}x without",
        _c_fig08,
    ),
    Claim(
        "fig09_nocomp_sticks",
        "fig09",
        "Without compensation T_s sticks at 0 N m after the reversals (Fig. 9)",
        ("fig09_sine_nocomp", "fig09_sine_linear"),
        f"stuck time at least {STUCK_EXTRA_S * 1e3:g} ms longer than on the linear plant",
        _c_fig09_sticks,
    ),
    Claim(
        "fig09_invdz_improves",
        "fig09",
        "The inverse dead zone shortens the sticking and lowers the error (Fig. 9)",
        ("fig09_sine_nocomp", "fig09_sine_invdz"),
        f"stuck time at most {HALF:g}x; RMS and post-reversal error at most {BETTER:g}x",
        _c_fig09_invdz,
    ),
    Claim(
        "fig10_jtc_holds_Ts",
        "fig10",
        "JTC keeps the joint torque at its reference under a load disturbance (Fig. 10)",
        ("fig10_disturbance_jtc", "fig10_disturbance_ltc"),
        f"RMS T_s error at most {HOLD_FACTOR:g}x LTC's; final T_s within {FINAL_TOL_NM:g} N m",
        _hold_Ts("fig10_disturbance_jtc", "fig10_disturbance_ltc"),
    ),
    Claim(
        "fig10_ltc_holds_TL",
        "fig10",
        "LTC keeps the load-side torque at its reference under a load disturbance (Fig. 10)",
        ("fig10_disturbance_jtc", "fig10_disturbance_ltc"),
        f"RMS T_L error at most {HOLD_FACTOR:g}x JTC's; final T_L within {FINAL_TOL_NM:g} N m",
        _hold_TL("fig10_disturbance_jtc", "fig10_disturbance_ltc"),
    ),
    Claim(
        "fig11_12_rfob_agrees",
        "fig11",
        "The RFOB estimate agrees with the measured torque (Figs. 11-12)",
        ("fig11_step_bench", "fig12_sine_nocomp_bench"),
        f"RMS difference at most {ESTIMATE_TOL_NM:g} N m (10 % of the 1 N m amplitude)",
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
    Claim(
        "fig15_jtc_holds_Ts_bench",
        "fig15",
        "On the bench JTC keeps T_s under the load disturbance (Fig. 15, as Fig. 10(a))",
        ("fig15_disturbance_jtc_bench", "fig15_disturbance_ltc_bench"),
        f"RMS T_s error at most {HOLD_FACTOR:g}x LTC's; final T_s within {FINAL_TOL_NM:g} N m",
        _hold_Ts("fig15_disturbance_jtc_bench", "fig15_disturbance_ltc_bench"),
    ),
    Claim(
        "fig15_ltc_holds_TL_bench",
        "fig15",
        "On the bench LTC keeps T_L under the load disturbance (Fig. 15, inferred)",
        ("fig15_disturbance_jtc_bench", "fig15_disturbance_ltc_bench"),
        f"RMS T_L error at most {HOLD_FACTOR:g}x JTC's; final T_L within {FINAL_TOL_NM:g} N m",
        _hold_TL("fig15_disturbance_jtc_bench", "fig15_disturbance_ltc_bench"),
    ),
    Claim(
        "fig16_preset_matches_rule",
        "fig16",
        "K_sig = 0.050 follows from the paper's tuning rule (tangent intercept = identified "
        "dead-zone width) at a = 5000 (Section VI)",
        ("fig16_models",),
        f"intercept within {INTERCEPT_RTOL:.0%} of eps",
        _c_preset,
        "The intercept of the preset is 23.7 mrad; neither eps = 6 mrad nor the full play "
        "2 eps = 12 mrad explains it. The rule with eps = 6 mrad gives K_sig = 0.0141.",
    ),
    Claim(
        "fig17_sigmoid_tuned_no_spike",
        "fig17_18",
        "The sigmoid model (K_sig tuned) removes the spike and lowers the peak motor torque "
        "without a worse error than the inverse dead zone (Figs. 14(b), 17-18)",
        ("fig13_sine_invdz_bench", "fig17_sine_sigmoid_tuned_bench"),
        f"peak |T_M| at reversals at most {HALF:g}x, peak |T_M| at most {PEAK_LOWER:g}x, "
        f"RMS and post-reversal error at most {NOT_WORSE:g}x the inverse dead zone's",
        _sigmoid_vs_invdz("fig17_sine_sigmoid_tuned_bench"),
    ),
    Claim(
        "fig17_sigmoid_paper_no_spike",
        "fig17_18",
        "The sigmoid model with the paper's K_sig = 0.050, a = 5000 removes the spike and "
        "lowers the peak motor torque without a worse error (Figs. 14(b), 17-18)",
        ("fig13_sine_invdz_bench", "fig17_sine_sigmoid_paper_bench"),
        f"as above: {HALF:g}x, {PEAK_LOWER:g}x, {NOT_WORSE:g}x",
        _sigmoid_vs_invdz("fig17_sine_sigmoid_paper_bench"),
        _PRESET_WHY,
    ),
    Claim(
        "fig17_sigmoid_tuned_improves",
        "fig17_18",
        "The sigmoid model (K_sig tuned) clearly improves on no compensation (Fig. 17)",
        ("fig12_sine_nocomp_bench", "fig17_sine_sigmoid_tuned_bench"),
        f"RMS error at most {BETTER:g}x uncompensated",
        _sigmoid_vs_none("fig17_sine_sigmoid_tuned_bench"),
    ),
    Claim(
        "fig17_sigmoid_paper_improves",
        "fig17_18",
        "The sigmoid model with the paper's preset clearly improves on no compensation (Fig. 17)",
        ("fig12_sine_nocomp_bench", "fig17_sine_sigmoid_paper_bench"),
        f"RMS error at most {BETTER:g}x uncompensated",
        _sigmoid_vs_none("fig17_sine_sigmoid_paper_bench"),
        _PRESET_WHY,
    ),
)


def check_claims(metrics: Metrics) -> list[dict[str, Any]]:
    """Evaluate every claim whose cases are in ``metrics`` (others are skipped)."""
    out = []
    for c in CLAIMS:
        if not all(k in metrics for k in c.cases):
            continue
        passed, evidence = c.check(metrics)
        out.append(
            {
                "id": c.id,
                "figure": c.figure,
                "statement": c.statement,
                "passed": bool(passed),
                "evidence": evidence,
                "margin": c.margin,
                "cases": list(c.cases),
                "why_if_failed": "" if passed else c.why_if_failed,
            }
        )
    return out


def discrepancies(
    params: PlantParams, metrics: Metrics, claims: Iterable[Mapping[str, Any]]
) -> list[dict[str, str]]:
    """Where the paper does not add up: fixed findings plus every failed claim."""
    r = resonances(params)
    out = [
        {
            "topic": "Resonance / antiresonance (Section II-B, Tab. I)",
            "paper": "text: resonance 71 Hz, antiresonance 57 Hz",
            "ours": f"Table I gives {r['f_resonance_undamped_Hz']:.1f} Hz and "
            f"{r['f_antiresonance_undamped_Hz']:.1f} Hz",
            "comment": "57 Hz would need J_L = 0.77e-3 kg m^2 or K = 135 N m/rad with the rest "
            "of Table I; the simulations use Table I as printed.",
        },
        {
            "topic": "Sigmoid preset K_sig = 0.050, a = 5000 (Section VI)",
            "paper": "K_sig tuned by matching the tangent intercept to the identified width",
            "ours": "intercept of the preset 23.7 mrad vs eps = 6.0 mrad; the rule gives "
            "K_sig = 0.0141",
            "comment": "both are run (fig17_sine_sigmoid_paper_bench and "
            "fig17_sine_sigmoid_tuned_bench); neither is corrected.",
        },
    ]
    if "fig08_step_servo" in metrics:
        v = metrics["fig08_step_servo"]["residual_vibration_Nm"]
        out.append(
            {
                "topic": "Size of the servo-induced vibration (Fig. 8)",
                "paper": "clearly visible extra vibration with the load-side servo",
                "ours": f"residual vibration with servo {v:.2g} N m RMS (of a 1 N m step)",
                "comment": "the direction is reproduced, the size is not: with the default 10 Hz "
                "PID servo and this controller the disturbance it injects is rejected "
                "almost entirely; the paper's servo gains are not given.",
            }
        )
    if "fig10_disturbance_ltc" in metrics or "fig15_disturbance_ltc_bench" in metrics:
        d = base_design(params)
        linear = params.replace(eps=0.0)
        at_50 = d.replace(mode="ltc", f_ldob_Hz=50.0)
        ideal_50 = loop_report(at_50, linear, True)
        bench_50 = loop_report(at_50, linear, True, at_50.sensors())
        bench_txt = (
            f"Ms {bench_50.sensitivity_peak:.1f}"
            if bench_50.stable
            else f"unstable (max |pole| {bench_50.max_pole_radius:.3f})"
        )
        out.append(
            {
                "topic": "LDOB cutoff (Section III-C; not stated)",
                "paper": "not given",
                "ours": f"f_ldob = {d.f_ldob_Hz:g} Hz",
                "comment": f"with a 50 Hz LDOB (the RFOB's cutoff) the LTC loop with the "
                f"one-sample delay has Ms {ideal_50.sensitivity_peak:.1f} with ideal velocities "
                f"and is {bench_txt} with the bench's pseudo-differential velocities; "
                f"design_controller lowers the LDOB to the highest cutoff meeting its rule "
                f"Ms <= {MAX_MS:g} in LTC on the bench's loop, used in both modes.",
            }
        )
    for c in claims:
        if not c["passed"]:
            out.append(
                {
                    "topic": f"Failed claim {c['id']}",
                    "paper": c["statement"],
                    "ours": c["evidence"],
                    "comment": c.get("why_if_failed")
                    or f"fails the stated margin ({c['margin']}); no model change was made "
                    "to make it pass.",
                }
            )
    return out


# --------------------------------------------------------------------------- figures


@dataclass(frozen=True)
class Figure:
    """One PNG: its id (file stem, HTML anchor), caption, the cases it needs, the plotter."""

    id: str
    caption: str
    cases: tuple[str, ...]
    draw: Callable[[dict[str, CaseResult], str], None]


def figures() -> tuple[Figure, ...]:
    """Every figure group (built on call: `twoinertia.plots` imports matplotlib)."""
    from twoinertia import plots

    def r(*names: str) -> Callable[[dict[str, CaseResult]], list[CaseResult]]:
        return lambda res: [res[n] for n in names]

    def fig(fid: str, caption: str, names: tuple[str, ...], fn: Callable[..., None]) -> Figure:
        return Figure(fid, caption, names, lambda res, path: fn(*r(*names)(res), path))

    return (
        fig(
            "fig04_05",
            "FRFs from the motor torque to theta_M (Fig. 4) and theta_L (Fig. 5): "
            "Table I model (dotted), fitted model (blue), bench H1 estimate (red dashed).",
            ("fig04_frf",),
            plots.plot_fig04_05,
        ),
        fig(
            "fig06",
            "Backlash identification: torsion angle with separation (t1) and contact "
            "(t2) instants.",
            ("fig06_backlash",),
            plots.plot_fig06,
        ),
        fig(
            "fig08",
            "Step responses of the joint torque without (blue) and with (red dashed) "
            "the load-side servo, ideal simulation.",
            ("fig08_step_free", "fig08_step_servo"),
            plots.plot_fig08,
        ),
        fig(
            "fig09",
            "Sinusoidal response with backlash: inverse dead zone (blue), no "
            "compensation (red dashed), linear plant (green).",
            ("fig09_sine_nocomp", "fig09_sine_invdz", "fig09_sine_linear"),
            plots.plot_fig09,
        ),
        fig(
            "fig10",
            "Load-side step disturbance at 0.30 s: LTC (blue) vs JTC (red dashed), "
            "joint torque (a) and load-side torque (b).",
            ("fig10_disturbance_jtc", "fig10_disturbance_ltc"),
            plots.plot_fig10,
        ),
        fig(
            "fig11",
            "Bench step: RFOB estimate (blue) vs torque sensor (red dashed).",
            ("fig11_step_bench",),
            plots.plot_fig11,
        ),
        fig(
            "fig12_13",
            "Bench sine with backlash, no compensation (Fig. 12) and inverse dead "
            "zone with 10 Hz FF pseudo-differential (Fig. 13).",
            ("fig12_sine_nocomp_bench", "fig13_sine_invdz_bench"),
            plots.plot_fig12_13,
        ),
        fig(
            "fig14",
            "Motor torque: inverse dead zone (a) and sigmoid model (b).",
            (
                "fig13_sine_invdz_bench",
                "fig17_sine_sigmoid_tuned_bench",
                "fig17_sine_sigmoid_paper_bench",
            ),
            lambda a, b, c, path: plots.plot_fig14(a, b, path, sigmoid_paper=c),
        ),
        fig(
            "fig15",
            "Bench load disturbance at 0.25 s: LTC (blue) vs JTC (red dashed).",
            ("fig15_disturbance_jtc_bench", "fig15_disturbance_ltc_bench"),
            plots.plot_fig15,
        ),
        fig(
            "fig16",
            "Compensation models: sigmoid for several a (a); inverse dead zone and "
            "smoothed inverse, tuned and paper K_sig (b).",
            ("fig16_models",),
            plots.plot_fig16,
        ),
        fig(
            "fig17_18",
            "Bench sine with the sigmoid model: tuned K_sig (blue), inverse dead "
            "zone (red dashed), paper K_sig (green); zoom (Fig. 18).",
            (
                "fig13_sine_invdz_bench",
                "fig17_sine_sigmoid_tuned_bench",
                "fig17_sine_sigmoid_paper_bench",
            ),
            plots.plot_fig17_18,
        ),
    )


# --------------------------------------------------------------------------- the run


def _design_table(params: PlantParams) -> dict[str, Any]:
    d = base_design(params)
    return {
        "dt": (d.dt, "s"),
        "f_vel_Hz (velocity P bandwidth)": (d.f_vel_Hz, "Hz"),
        "K_P": (d.K_P, "N m s/rad"),
        "f_dob_Hz": (d.f_dob_Hz, "Hz"),
        "f_rfob_Hz": (d.f_rfob_Hz, "Hz"),
        "f_ldob_Hz": (d.f_ldob_Hz, "Hz"),
        "f_ff_Hz (Q_FF)": (d.f_ff_Hz, "Hz"),
        "f_pd_Hz (FF pseudo-differential)": (d.f_pd_Hz, "Hz"),
        "f_torque_Hz (torque PI poles)": (d.f_torque_Hz, "Hz"),
        "torque PI K_p": (d.torque_pi["K_p"], "rad/(N m s)"),
        "torque PI K_i": (d.torque_pi["K_i"], "rad/(N m s^2)"),
    }


def reproduce(
    out_dir: str | os.PathLike[str],
    only: Iterable[str] | None = None,
    params: PlantParams | None = None,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Run the cases, check the claims, write metrics.json, the PNGs and index.html.

    Parameters
    ----------
    out_dir : str or PathLike
        Output directory (created if missing).
    only : iterable of str, optional
        Case names to run (default all); figures and claims whose cases did not
        all run are left out.
    params : PlantParams, optional
        The plant (default Table I, eps = 6 mrad).
    progress : callable, optional
        ``progress(done, total, message)`` after each step.

    Returns
    -------
    dict
        The content of metrics.json.
    """
    start = time.perf_counter()
    params = PlantParams() if params is None else params
    if not isinstance(params, PlantParams):
        raise ParameterError(f"params must be a PlantParams, got {type(params).__name__}")
    names = list(CASES) if only is None else list(dict.fromkeys(only))
    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise ParameterError(f"unknown case(s) {', '.join(unknown)}; known: {', '.join(CASES)}")
    if not names:
        raise ParameterError("no case selected")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    selected = [f for f in figures() if all(c in names for c in f.cases)]
    total = len(names) + len(selected) + 1
    done = 0

    def tick(msg: str) -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total, msg)

    results: dict[str, CaseResult] = {}
    for name in names:
        t0 = time.perf_counter()
        results[name] = CASES[name].run(params)
        tick(f"case {name} ({time.perf_counter() - t0:.2f} s)")
    metrics = {n: dict(r.metrics) for n, r in results.items()}
    claims = check_claims(metrics)
    fig_entries = []
    for f in selected:
        path = out / f"{f.id}.png"
        f.draw(results, str(path))
        fig_entries.append((f.caption, path, f.id))
        tick(f"figure {path.name}")
    disc = discrepancies(params, metrics, claims)
    design = base_design(params)
    linear = params.replace(eps=0.0)
    meta = {
        "package": "twoinertia",
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "cases run": len(names),
        "claims passed": f"{sum(c['passed'] for c in claims)} of {len(claims)}",
        "runtime_s": round(time.perf_counter() - start, 3),
    }
    from twoinertia import __version__
    from twoinertia.bench import BenchConfig

    meta["version"] = __version__
    payload: dict[str, Any] = {
        "params": params.to_dict(),
        "design": {
            **design.to_dict(),
            "loop_jtc_delay": loop_report(design, linear, True).to_dict(),
            "loop_ltc_delay": loop_report(design.replace(mode="ltc"), linear, True).to_dict(),
            "loop_jtc_bench": loop_report(design, linear, True, design.sensors()).to_dict(),
            "loop_ltc_bench": loop_report(
                design.replace(mode="ltc"), linear, True, design.sensors()
            ).to_dict(),
        },
        "bench": BenchConfig().to_dict(),
        "cases": metrics,
        "claims": claims,
        "discrepancies": disc,
        "settings": {n: r.settings for n, r in results.items()},
        "meta": meta,
    }
    from twoinertia.report import render_html, write_metrics_json

    write_metrics_json(out / "metrics.json", payload)
    units = PlantParams.units()
    render_html(
        out / "index.html",
        title="twoinertia: reproduction of Yamada, Fujimoto, Terada (ISIE 2016)",
        params={k: (v, units[k]) for k, v in params.to_dict().items()},
        design=_design_table(params),
        cases=metrics,
        claims=[
            {k: c[k] for k in ("id", "figure", "statement", "passed", "evidence", "margin")}
            for c in claims
        ],
        figures=fig_entries,
        discrepancies=disc,
        meta=meta,
    )
    tick("report index.html, metrics.json")
    return payload
