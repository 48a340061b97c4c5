"""Fig. 10: load-side step disturbance, joint-torque vs load-side torque control (Section IV-C).

Ideal simulation, linear plant (eps = 0), load servo on, 1 N m low-passed step
reference at 0.05 s and a 0.5 N m step of ``d_L`` at 0.30 s. JTC
(``mode='jtc'``) keeps ``T_s`` at the reference; LTC (``mode='ltc'``, the LDOB
estimate fed back) keeps the load-side torque ``T_L = T_s - d_L`` there.
The claim factory `hold_claim` states Fig. 15's bench pair too.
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

__all__ = ["CASES", "CLAIMS", "FINDINGS", "hold_claim", "holds", "make_disturbance_case"]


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


_HOLDS = {  # torque -> (the mode that holds it, the other, its RMS error and final metrics)
    "T_s": ("JTC", "LTC", "rms_joint_torque_error_Nm", "final_joint_torque_Nm"),
    "T_L": ("LTC", "JTC", "rms_load_torque_error_Nm", "final_load_torque_Nm"),
}


def holds(torque: str, jtc: str, ltc: str) -> Callable[[Metrics], tuple[bool, str]]:
    """Check of "JTC keeps T_s" (``torque="T_s"``) or "LTC keeps T_L" (``"T_L"``) at the reference.

    Parameters
    ----------
    torque : {'T_s', 'T_L'}
        The torque held: the joint torque by JTC, the load-side torque by LTC.
    jtc, ltc : str
        The cases of the pair (joint-torque and load-side torque control).
    """
    hn, on, rms_key, final_key = _HOLDS[torque]
    holder, other = (jtc, ltc) if hn == "JTC" else (ltc, jtc)

    def check(m: Metrics) -> tuple[bool, str]:
        h, o = m[holder], m[other]
        ok = (
            h[rms_key] <= HOLD_FACTOR * o[rms_key]
            and abs(h[final_key] - STEP_AMPLITUDE_NM) <= FINAL_TOL_NM
        )
        return ok, (
            f"RMS of {torque} - T_ref after the disturbance: {hn} {quantity(h[rms_key])}, "
            f"{on} {quantity(o[rms_key])}; final {torque}: {hn} {quantity(h[final_key])}, "
            f"{on} {quantity(o[final_key])}"
        )

    return check


def hold_claim(id: str, figure: str, statement: str, torque: str, pair: tuple[str, str]) -> Claim:
    """The claim that a mode holds its torque under the load disturbance (`holds`).

    Parameters
    ----------
    id, figure, statement : str
        As `Claim`.
    torque : {'T_s', 'T_L'}
        The torque held (by JTC, by LTC).
    pair : (str, str)
        The JTC and LTC cases.
    """
    _, other, _, _ = _HOLDS[torque]
    margin = (
        f"RMS {torque} error at most {HOLD_FACTOR:g}x {other}'s; final {torque} within "
        f"{FINAL_TOL_NM:g} N m"
    )
    return Claim(id, figure, statement, pair, margin, holds(torque, *pair))


_PAIR = ("fig10_disturbance_jtc", "fig10_disturbance_ltc")
CLAIMS = (
    hold_claim(
        "fig10_jtc_holds_Ts",
        "fig10",
        "JTC keeps the joint torque at its reference under a load disturbance (Fig. 10)",
        "T_s",
        _PAIR,
    ),
    hold_claim(
        "fig10_ltc_holds_TL",
        "fig10",
        "LTC keeps the load-side torque at its reference under a load disturbance (Fig. 10)",
        "T_L",
        _PAIR,
    ),
)
FINDINGS: tuple[Finding, ...] = ()
