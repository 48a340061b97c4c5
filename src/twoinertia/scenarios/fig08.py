"""Fig. 8: joint-torque step response without and with the load-side servo (Section IV-A).

Ideal simulation on the linear plant (eps = 0, "neither nonlinear elements nor
modelling errors"): the 50 Hz low-passed 1 N m step, the load free
(``fig08_step_free``) or held by the PID servo (``fig08_step_servo``). The
paper: "With servo control, the response has larger vibration because it works
as a load-side disturbance."

The vibration is measured where it happens, over the transient: the RMS of
``T_s - T_ref`` over the first ``TRANSIENT_WINDOW_S`` after the step
(``transient_rms_error_Nm``), with the overshoot and the settling time beside
it. ``fig08_bandwidth`` shows why the result depends on the design: the same
free and servo steps for velocity-loop bandwidths from ``f_vel_min_Hz`` to
``f_vel_max_Hz`` (the default design's DOB ratio and torque PI kept; ideal
loop, `base.ideal_design`), so that the servo's effect on the overshoot and on
the transient can be read against the stiffness of the inner loop.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import (
    STEP_DEFAULTS,
    TRANSIENT_WINDOW_S,
    Case,
    DataResult,
    base_design,
    data_case,
    design_settings,
    run_loop,
    step_case,
    step_case_ref,
    step_metrics,
)
from twoinertia.scenarios.claims import (
    TORQUE_NOISE_NM,
    Claim,
    Metrics,
    StandIn,
    at_least,
    quantity,
    versus,
)
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS", "BANDWIDTH", "FREE", "SERVO"]

FREE = "fig08_step_free"
SERVO = "fig08_step_servo"
BANDWIDTH = "fig08_bandwidth"
_DEFAULTS: dict[str, Any] = {**STEP_DEFAULTS, "duration_s": 0.5, "eps_mrad": 0.0}


def _make(name: str, servo: bool) -> Case:
    what = "held by the load-side PID servo" if servo else "free (no load-side servo)"
    return step_case(
        name,
        "Fig. 8",
        f"JTC step response, ideal simulation, load {what}",
        {**_DEFAULTS, "servo": servo},
    )


_SWEEP_KEYS = {  # data array prefix -> (metric of the step, unit suffix)
    "overshoot": ("overshoot_pct", "pct"),
    "transient_rms": ("transient_rms_error_Nm", "Nm"),
    "settling": ("settling_time_s", "s"),
}


def _bandwidths(params: PlantParams, s: dict[str, Any]) -> np.ndarray:
    """The swept velocity bandwidths [Hz]: a geometric grid and the design's own."""
    grid = np.geomspace(s["f_vel_min_Hz"], s["f_vel_max_Hz"], int(s["n_bandwidths"]))
    return np.unique(np.append(grid, base_design(params).f_vel_Hz))


def _run_bandwidth(params: PlantParams, s: dict[str, Any]) -> DataResult:
    d0 = base_design(params)
    ratio = d0.f_dob_Hz / d0.f_vel_Hz
    f_vel = _bandwidths(params, s)
    data: dict[str, np.ndarray] = {"f_vel_Hz": f_vel}
    _, ref = step_case_ref(s, d0.dt)
    for servo in (False, True):
        rows = []
        for f in f_vel:
            design = d0.replace(f_vel_Hz=float(f), f_dob_Hz=min(float(f) * ratio, 0.45 / d0.dt))
            tr = run_loop(params, {**s, "servo": servo}, design, ref)
            rows.append(step_metrics(tr, s["t_step_s"], s["amplitude_Nm"]))
        side = "servo" if servo else "free"
        for q, (key, unit) in _SWEEP_KEYS.items():
            data[f"{q}_{side}_{unit}"] = np.array([r[key] for r in rows])
    added_os = data["overshoot_servo_pct"] - data["overshoot_free_pct"]
    added_rms = data["transient_rms_servo_Nm"] - data["transient_rms_free_Nm"]
    i_max = int(np.argmax(added_os))
    i_design = int(np.argmin(np.abs(f_vel - d0.f_vel_Hz)))
    metrics = {
        "f_vel_design_Hz": float(d0.f_vel_Hz),
        "f_vel_lowest_Hz": float(f_vel[0]),
        "f_vel_highest_Hz": float(f_vel[-1]),
        "added_overshoot_lowest_pct": float(added_os[0]),
        "added_overshoot_design_pct": float(added_os[i_design]),
        "added_overshoot_highest_pct": float(added_os[-1]),
        "added_overshoot_max_pct": float(added_os[i_max]),
        "f_vel_at_max_added_overshoot_Hz": float(f_vel[i_max]),
        "added_transient_rms_max_Nm": float(np.max(added_rms)),
        "f_vel_at_max_added_transient_rms_Hz": float(f_vel[int(np.argmax(added_rms))]),
        "overshoot_free_lowest_pct": float(data["overshoot_free_pct"][0]),
        "overshoot_free_highest_pct": float(data["overshoot_free_pct"][-1]),
    }
    data["added_overshoot_pct"] = added_os
    data["added_transient_rms_Nm"] = added_rms
    settings = {**s, "f_dob_over_f_vel": ratio, **design_settings(d0)}
    return metrics, settings, data


CASES = (
    _make(FREE, False),
    _make(SERVO, True),
    data_case(
        BANDWIDTH,
        "Fig. 8",
        "overshoot and transient RMS error of the Fig. 8 step, free and with the servo, "
        "against the velocity-loop bandwidth (DOB ratio and torque PI of the design; ideal loop)",
        {
            **_DEFAULTS,
            "duration_s": 0.3,
            "f_vel_min_Hz": 30.0,
            "f_vel_max_Hz": 200.0,
            "n_bandwidths": 7,
        },
        _run_bandwidth,
    ),
)


def _c_fig08(m: Metrics) -> tuple[bool, str]:
    free, servo = m[FREE], m[SERVO]
    ok, numbers = at_least(servo, free, {"transient_rms_error_Nm": TORQUE_NOISE_NM})
    return ok, (
        f"over the first {TRANSIENT_WINDOW_S:g} s after the step, with servo vs free: "
        f"{numbers}; overshoot {versus(servo, free, 'overshoot_pct', '%')}; settling time "
        f"{versus(servo, free, 'settling_time_s', 's')}"
    )


def _why_fig08(m: Metrics, params: PlantParams) -> str:
    free, servo = m[FREE], m[SERVO]
    added = servo["transient_rms_error_Nm"] - free["transient_rms_error_Nm"]
    text = (
        f"The servo adds {quantity(added)} RMS to the transient error, less than the "
        f"{quantity(TORQUE_NOISE_NM)} the bench's torque sensor resolves: with the default "
        "design the servo's load-side disturbance barely reaches T_s over the transient."
    )
    if BANDWIDTH in m:
        b = m[BANDWIDTH]
        text += (
            f" Over velocity bandwidths {b['f_vel_lowest_Hz']:.0f}-{b['f_vel_highest_Hz']:.0f} "
            f"Hz it adds at most {quantity(b['added_transient_rms_max_Nm'])} (at "
            f"{b['f_vel_at_max_added_transient_rms_Hz']:.0f} Hz) with this torque PI "
            f"({BANDWIDTH})."
        )
    return text


CLAIMS = (
    Claim(
        "fig08_servo_vibrates_more",
        "fig08",
        "With the load-side servo the step response has larger vibration (Fig. 8)",
        (FREE, SERVO),
        f"transient RMS error (first {TRANSIENT_WINDOW_S:g} s) with servo at least "
        f"{TORQUE_NOISE_NM:g} N m (the torque sensor's noise) above the free one",
        _c_fig08,
        (StandIn("the load left free in place of the servo", cases={SERVO: FREE}),),
        _why_fig08,
    ),
)


def _sign(x: float) -> str:
    return "adds" if x >= 0.0 else "removes"


def _bandwidth_finding(params: PlantParams, m: Metrics) -> dict[str, str]:
    b = m[BANDWIDTH]
    lo, hi = b["f_vel_lowest_Hz"], b["f_vel_highest_Hz"]
    a_lo, a_hi, a_d = (
        b["added_overshoot_lowest_pct"],
        b["added_overshoot_highest_pct"],
        b["added_overshoot_design_pct"],
    )
    peak, f_peak = b["added_overshoot_max_pct"], b["f_vel_at_max_added_overshoot_Hz"]
    if abs(a_hi) < abs(peak) and f_peak < hi:
        trend = (
            f"above {f_peak:.0f} Hz the servo's effect shrinks as the inner loop gets stiffer "
            f"({_sign(a_hi)} {abs(a_hi):.2g} points at {hi:.0f} Hz)"
        )
    else:
        trend = f"it does not shrink as the inner loop gets stiffer up to {hi:.0f} Hz"
    return {
        "topic": "Servo-induced vibration against the velocity-loop bandwidth (Fig. 8)",
        "paper": "the servo works as a load-side disturbance: larger vibration",
        "ours": f"the servo {_sign(a_d)} {abs(a_d):.2g} points of overshoot at the design's "
        f"{b['f_vel_design_Hz']:.0f} Hz; at most {peak:.2g} points (at {f_peak:.0f} Hz) over "
        f"{lo:.0f}-{hi:.0f} Hz; at {lo:.0f} Hz it {_sign(a_lo)} {abs(a_lo):.2g} points; "
        f"largest added transient RMS {quantity(b['added_transient_rms_max_Nm'])}",
        "comment": f"{trend}. The overshoot itself is set by the torque PI against the "
        f"velocity loop ({b['overshoot_free_lowest_pct']:.1f} % free at {lo:.0f} Hz, "
        f"{b['overshoot_free_highest_pct']:.1f} % at {hi:.0f} Hz with the design's PI kept); "
        "the paper gives neither the servo's gains nor the torque PI's.",
    }


FINDINGS = (Finding("fig08_servo_vs_bandwidth", (BANDWIDTH,), _bandwidth_finding),)
