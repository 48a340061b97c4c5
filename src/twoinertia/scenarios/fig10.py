"""Fig. 10: load-side step disturbance, joint-torque vs load-side torque control (Section IV-C).

Ideal simulation, linear plant (eps = 0), load servo on, 1 N m low-passed step
reference at 0.05 s and a 0.5 N m step of ``d_L`` at 0.30 s. JTC
(``mode='jtc'``) keeps ``T_s`` at the reference; LTC (``mode='ltc'``, the LDOB
estimate fed back) keeps the load-side torque ``T_L = T_s - d_L`` there.
The claim factory `hold_claim` states Fig. 15's bench pair too.

"Keeps X at its reference" is judged where the two modes differ: once the
disturbance has been rejected, the held torque's final value (the mean over
the last ``FINAL_WINDOW_S``) is within the torque sensor's noise of the
reference, while the other torque is off by the whole ``d_L``. The RMS errors
after the disturbance are quoted as evidence. Stand-ins: for LTC the LDOB
feedback off, which is JTC; for JTC the joint-torque feedback off
(``fig10_disturbance_jtc_ff_only``: the feed-forward alone, ``feedback=False``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import (
    DISTURBANCE_NM,
    FINAL_WINDOW_S,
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
from twoinertia.scenarios.claims import TORQUE_NOISE_NM, Claim, Metrics, StandIn, quantity
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS", "hold_claim", "holds", "make_disturbance_case"]


def make_disturbance_case(
    name: str, figure: str, mode: str, t_dist: float, bench: bool, feedback: bool = True
) -> Case:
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
    feedback : bool
        The joint-torque feedback (the PI on the RFOB estimate) on; off leaves
        the feed-forward alone (the stand-in of the JTC claims).
    """

    def run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
        design = design_for(params, s, mode=s["mode"], feedback=s["feedback"])
        t, ref = step_case_ref(s, design.dt)
        d_L = np.where(t >= s["t_dist_s"] - 1e-12, s["d_L_Nm"], 0.0)
        tr = run_loop(params, s, design, ref, bench=bench, d_L=d_L)
        m = disturbance_metrics(tr, s["t_dist_s"])
        if bench:
            m.update(estimation_metrics(tr, design))
        return CaseResult(name, figure, {"response": tr}, m, {**s, **design_settings(design)})

    defaults: dict[str, Any] = {
        **STEP_DEFAULTS,
        "duration_s": 0.6,
        "eps_mrad": 0.0,
        "mode": mode,
        "feedback": feedback,
        "d_L_Nm": DISTURBANCE_NM,
        "t_dist_s": t_dist,
    }
    if bench:
        defaults["seed"] = 0
    else:
        defaults["servo"] = True
    label = {"jtc": "joint torque control", "ltc": "load-side torque control"}[mode]
    if not feedback:
        label = f"stand-in: {label} without the joint-torque feedback (feed-forward only)"
    where = "bench" if bench else "ideal simulation"
    return Case(
        name, figure, f"{label}, 0.5 N m load disturbance at {t_dist:g} s, {where}", defaults, run
    )


CASES = (
    make_disturbance_case("fig10_disturbance_jtc", "Fig. 10", "jtc", 0.30, bench=False),
    make_disturbance_case("fig10_disturbance_ltc", "Fig. 10", "ltc", 0.30, bench=False),
    make_disturbance_case(
        "fig10_disturbance_jtc_ff_only", "Fig. 10", "jtc", 0.30, bench=False, feedback=False
    ),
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
        ok = abs(h[final_key] - STEP_AMPLITUDE_NM) <= TORQUE_NOISE_NM
        return ok, (
            f"final {torque} (mean over the last {FINAL_WINDOW_S:g} s): {hn} "
            f"{quantity(h[final_key])}, {on} {quantity(o[final_key])}, reference "
            f"{quantity(STEP_AMPLITUDE_NM)}; RMS of {torque} - T_ref after the disturbance: "
            f"{hn} {quantity(h[rms_key])}, {on} {quantity(o[rms_key])}"
        )

    return check


def hold_claim(
    id: str, figure: str, statement: str, torque: str, pair: tuple[str, str], ff_only: str
) -> Claim:
    """The claim that a mode holds its torque under the load disturbance (`holds`).

    Parameters
    ----------
    id, figure, statement : str
        As `Claim`.
    torque : {'T_s', 'T_L'}
        The torque held (by JTC, by LTC).
    pair : (str, str)
        The JTC and LTC cases.
    ff_only : str
        The JTC case without the joint-torque feedback (the stand-in of the JTC claim).
    """
    jtc, ltc = pair
    margin = (
        f"final {torque} within {TORQUE_NOISE_NM:g} N m (the torque sensor's noise) of the "
        f"{STEP_AMPLITUDE_NM:g} N m reference"
    )
    if torque == "T_s":
        stand_in = StandIn(
            "the feed-forward alone (torque feedback off) in place of JTC", {jtc: ff_only}
        )
    else:
        stand_in = StandIn("the LDOB feedback off (that is JTC) in place of LTC", {ltc: jtc})
    return Claim(id, figure, statement, pair, margin, holds(torque, *pair), (stand_in,))


_PAIR = ("fig10_disturbance_jtc", "fig10_disturbance_ltc")
_FF_ONLY = "fig10_disturbance_jtc_ff_only"
CLAIMS = (
    hold_claim(
        "fig10_jtc_holds_Ts",
        "fig10",
        "JTC keeps the joint torque at its reference under a load disturbance (Fig. 10)",
        "T_s",
        _PAIR,
        _FF_ONLY,
    ),
    hold_claim(
        "fig10_ltc_holds_TL",
        "fig10",
        "LTC keeps the load-side torque at its reference under a load disturbance (Fig. 10)",
        "T_L",
        _PAIR,
        _FF_ONLY,
    ),
)
FINDINGS: tuple[Finding, ...] = ()
