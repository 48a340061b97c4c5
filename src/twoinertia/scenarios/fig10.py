"""Fig. 10: load-side step disturbance, joint-torque vs load-side torque control (Section IV-C).

Ideal simulation, linear plant (eps = 0), load servo on, 1 N m low-passed step
reference at 0.05 s and a 0.5 N m step of ``d_L`` at 0.30 s. JTC
(``mode='jtc'``) keeps ``T_s`` at the reference; LTC (``mode='ltc'``, the LDOB
estimate fed back) keeps the load-side torque ``T_L = T_s - d_L`` there.
The claim factories `holds_T_s` and `holds_T_L` judge Fig. 15's bench pair too.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import (
    DISTURBANCE_NM,
    STEP_AMPLITUDE_NM,
    STEP_DEFAULTS,
    Case,
    CaseResult,
    design_for,
    design_settings,
    disturbance_metrics,
    estimation_metrics,
    run_loop,
    step_case_ref,
)
from twoinertia.scenarios.claims import FINAL_TOL_NM, HOLD_FACTOR, Claim, Metrics, quantity
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS", "holds_T_s", "holds_T_L", "make_disturbance_case"]


def make_disturbance_case(name: str, figure: str, mode: str, t_dist: float, bench: bool) -> Case:
    """A disturbance case of Fig. 10 (ideal) or Fig. 15 (bench).

    Parameters
    ----------
    name, figure : str
        The case's name and paper figure.
    mode : {'jtc', 'ltc'}
        Joint-torque or load-side torque control.
    t_dist : float
        Time of the load disturbance step [s].
    bench : bool
        Run on the simulated bench (else the ideal Section IV loop).
    """

    def run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
        design = design_for(params, s, mode=s["mode"])
        t, ref = step_case_ref(s, design.dt)
        d_L = np.where(t >= s["t_dist_s"] - 1e-12, s["d_L_Nm"], 0.0)
        tr = run_loop(params, s, design, ref, bench=bench, d_L=d_L)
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


def _holds(
    cases: tuple[str, str], names: tuple[str, str], rms_key: str, final_key: str, label: str
) -> Callable[[Metrics], tuple[bool, str]]:
    """Check: the first case (mode ``names[0]``) holds ``label`` at the step reference."""

    def check(m: Metrics) -> tuple[bool, str]:
        h, o = m[cases[0]], m[cases[1]]
        hn, on = names
        ok = (
            h[rms_key] <= HOLD_FACTOR * o[rms_key]
            and abs(h[final_key] - STEP_AMPLITUDE_NM) <= FINAL_TOL_NM
        )
        return ok, (
            f"RMS of {label} - T_ref after the disturbance: {hn} {quantity(h[rms_key])}, "
            f"{on} {quantity(o[rms_key])}; final {label}: {hn} {quantity(h[final_key])}, "
            f"{on} {quantity(o[final_key])}"
        )

    return check


def holds_T_s(jtc: str, ltc: str) -> Callable[[Metrics], tuple[bool, str]]:
    """Check of "JTC keeps the joint torque T_s at its reference".

    Parameters
    ----------
    jtc, ltc : str
        The cases of the pair (joint-torque and load-side torque control).
    """
    return _holds(
        (jtc, ltc), ("JTC", "LTC"), "rms_joint_torque_error_Nm", "final_joint_torque_Nm", "T_s"
    )


def holds_T_L(jtc: str, ltc: str) -> Callable[[Metrics], tuple[bool, str]]:
    """Check of "LTC keeps the load-side torque T_L at its reference".

    Parameters
    ----------
    jtc, ltc : str
        The cases of the pair (joint-torque and load-side torque control).
    """
    return _holds(
        (ltc, jtc), ("LTC", "JTC"), "rms_load_torque_error_Nm", "final_load_torque_Nm", "T_L"
    )


HOLD_T_S_MARGIN = (
    f"RMS T_s error at most {HOLD_FACTOR:g}x LTC's; final T_s within {FINAL_TOL_NM:g} N m"
)
HOLD_T_L_MARGIN = (
    f"RMS T_L error at most {HOLD_FACTOR:g}x JTC's; final T_L within {FINAL_TOL_NM:g} N m"
)
_PAIR = ("fig10_disturbance_jtc", "fig10_disturbance_ltc")
CLAIMS = (
    Claim(
        "fig10_jtc_holds_Ts",
        "fig10",
        "JTC keeps the joint torque at its reference under a load disturbance (Fig. 10)",
        _PAIR,
        HOLD_T_S_MARGIN,
        holds_T_s(*_PAIR),
    ),
    Claim(
        "fig10_ltc_holds_TL",
        "fig10",
        "LTC keeps the load-side torque at its reference under a load disturbance (Fig. 10)",
        _PAIR,
        HOLD_T_L_MARGIN,
        holds_T_L(*_PAIR),
    ),
)
FINDINGS: tuple[Finding, ...] = ()
