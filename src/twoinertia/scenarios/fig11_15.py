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
* ``fig15_disturbance_jtc_ff_only_bench`` -- the stand-in of the Fig. 15 JTC
  claim: the same run without the joint-torque feedback.

Every bench case takes the noise ``seed`` (default 0). Claims: the RFOB
estimate agrees with the sensor (Figs. 11-12), the inverse dead zone spikes
(Figs. 13, 14(a)), and JTC/LTC hold their torques on the bench (Fig. 15).

The RFOB is judged against the sensor seen through the RFOB's own low-pass
(``rms_estimation_error_matched_Nm``, `twoinertia.scenarios.base`): the
estimate is ``Q_RFOB T_s`` by construction, and its 50 Hz lag is the design's,
not an error of the estimate (the raw difference, ``rms_estimation_error_Nm``,
is dominated by that lag: on the step the reference itself is closer to the
raw sensor than the RFOB is). Its stand-in is the reference ``T_ref`` in place
of the estimate, through the same metric.

A spike (Fig. 13) is a motor torque at the reversals above the largest motor
torque the uncompensated run needs anywhere (its ``peak_motor_torque_Nm``, the
envelope of the drive), by more than the motor-torque noise.
"""

from __future__ import annotations

from collections.abc import Mapping

from twoinertia.scenarios.base import (
    REVERSAL_HALF_WINDOW_S,
    sine_case,
    step_case,
)
from twoinertia.scenarios.claims import (
    MOTOR_TORQUE_NOISE_NM,
    TORQUE_NOISE_NM,
    Claim,
    Metrics,
    StandIn,
    at_least,
    at_most,
    quantity,
)
from twoinertia.scenarios.fig10 import (
    hold_claim,
    make_disturbance_case,
)
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS", "spikes"]


CASES = (
    step_case(
        "fig11_step_bench",
        "Fig. 11",
        "JTC step on the bench (eps = 0): RFOB estimate vs torque sensor",
        {"duration_s": 0.5, "eps_mrad": 0.0, "seed": 0},
        bench=True,
    ),
    sine_case(
        "fig12_sine_nocomp_bench",
        "Fig. 12",
        "sine 1 N m 2 Hz on the bench with backlash, no compensation (FF PD 100 Hz)",
        {"compensation": "none", "f_pd_Hz": 100.0},
        bench=True,
    ),
    sine_case(
        "fig13_sine_invdz_bench",
        "Figs. 13, 14(a)",
        "sine 1 N m 2 Hz on the bench, inverse dead zone, FF PD lowered to 10 Hz",
        {"compensation": "inverse_dead_zone", "f_pd_Hz": 10.0},
        bench=True,
    ),
    make_disturbance_case("fig15_disturbance_jtc_bench", "Fig. 15", "jtc", 0.25, bench=True),
    make_disturbance_case("fig15_disturbance_ltc_bench", "Fig. 15", "ltc", 0.25, bench=True),
    make_disturbance_case(
        "fig15_disturbance_jtc_ff_only_bench", "Fig. 15", "jtc", 0.25, bench=True, feedback=False
    ),
)


STEP, NOCOMP, INVDZ = "fig11_step_bench", "fig12_sine_nocomp_bench", "fig13_sine_invdz_bench"
_MATCHED = "rms_estimation_error_matched_Nm"


def _c_rfob(m: Metrics) -> tuple[bool, str]:
    e11, e12 = m[STEP][_MATCHED], m[NOCOMP][_MATCHED]
    ok = e11 <= TORQUE_NOISE_NM and e12 <= TORQUE_NOISE_NM
    return ok, (
        f"RMS(T_s_hat - Q_RFOB T_s_measured): step {quantity(e11)}, sine with backlash "
        f"{quantity(e12)} (raw RMS(T_s_hat - T_s_measured): "
        f"{quantity(m[STEP]['rms_estimation_error_Nm'])}, "
        f"{quantity(m[NOCOMP]['rms_estimation_error_Nm'])})"
    )


def spikes(case: Mapping[str, float], nocomp: Mapping[str, float]) -> tuple[bool, str]:
    """Whether ``case``'s motor torque spikes at the reversals (module docstring), and the numbers.

    Parameters
    ----------
    case, nocomp : mapping
        The metrics of the compensated run and of the uncompensated one.
    """
    return at_least(
        case,
        nocomp,
        {"peak_motor_torque_at_reversal_Nm": ("peak_motor_torque_Nm", MOTOR_TORQUE_NOISE_NM)},
    )


def _c_spike(m: Metrics) -> tuple[bool, str]:
    nc, iv = m[NOCOMP], m[INVDZ]
    spike, numbers = spikes(iv, nc)
    lower, errors = at_most(iv, nc, {"max_error_after_reversal_Nm": -TORQUE_NOISE_NM})
    return spike and lower, (
        f"within {REVERSAL_HALF_WINDOW_S * 1e3:g} ms of a reversal, inverse dead zone vs "
        f"none: {numbers}; {errors}"
    )


_FIG15 = ("fig15_disturbance_jtc_bench", "fig15_disturbance_ltc_bench")
_FF_ONLY = "fig15_disturbance_jtc_ff_only_bench"
_T_REF = "rms_T_ref_error_matched_Nm"
CLAIMS = (
    Claim(
        "fig11_12_rfob_agrees",
        "fig11",
        "The RFOB estimate agrees with the measured torque (Figs. 11-12)",
        (STEP, NOCOMP),
        f"RMS difference from the sensor seen through the RFOB's low-pass at most "
        f"{TORQUE_NOISE_NM:g} N m (the torque sensor's noise)",
        _c_rfob,
        (
            StandIn(
                "the reference T_ref in place of the RFOB estimate",
                metrics={STEP: {_MATCHED: _T_REF}, NOCOMP: {_MATCHED: _T_REF}},
            ),
        ),
    ),
    Claim(
        "fig13_invdz_spike",
        "fig12_13",
        "On the bench, the inverse dead zone with a 10 Hz FF pseudo-differential lowers the "
        "error after reversals but gives a motor-torque spike at them (Figs. 13, 14(a))",
        (NOCOMP, INVDZ),
        f"peak |T_M| at reversals at least {MOTOR_TORQUE_NOISE_NM:g} N m (the motor-torque "
        f"noise) above the uncompensated run's peak |T_M|; max error after reversal at least "
        f"{TORQUE_NOISE_NM:g} N m (the torque sensor's noise) lower",
        _c_spike,
        (StandIn("no compensation in place of the inverse dead zone", {INVDZ: NOCOMP}),),
    ),
    hold_claim(
        "fig15_jtc_holds_Ts_bench",
        "fig15",
        "On the bench JTC keeps T_s under the load disturbance (Fig. 15, as Fig. 10(a))",
        "T_s",
        _FIG15,
        _FF_ONLY,
    ),
    hold_claim(
        "fig15_ltc_holds_TL_bench",
        "fig15",
        "On the bench LTC keeps T_L under the load disturbance (Fig. 15, inferred)",
        "T_L",
        _FIG15,
        _FF_ONLY,
    ),
)
FINDINGS: tuple[Finding, ...] = ()
