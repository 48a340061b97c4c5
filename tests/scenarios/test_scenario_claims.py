"""The paper's claims: their margins, their logic, their stand-ins, and the real outcome.

Where the thresholds come from (written here from their derivation, never imported from
`twoinertia.scenarios.claims`, so that loosening a margin there fails these tests):

* the torque floor is the bench's torque-sensor noise and the motor-torque floor the
  motor-torque noise, `twoinertia.bench.BenchConfig` defaults (0.01 and 0.005 N m);
* "sticks" is the time the 1 N m, 2 Hz sine needs to cross the 0.05 N m stuck band,
  0.05 / (2 pi 2 1) s;
* eps is resolved to one sample (5e-4 s) at twice the reversal speed (0.15 rad/s) plus two
  counts of the 20-bit encoder;
* the FRF resolves half a bin of its 1 s period (0.5 Hz); a fitted parameter is within
  3 standard errors of the fit.

Claims that this reproduction finds false are tested as such: they document the finding
and fail loudly if a change makes it go away, so that the report gets revisited.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import pytest

from twoinertia import scenarios
from twoinertia.bench import BenchConfig
from twoinertia.scenarios import CASES, CLAIMS, StandIn
from twoinertia.scenarios.claims import evaluate

BENCH = BenchConfig()
TORQUE_FLOOR_NM = BENCH.torque_sensor_noise_Nm
MOTOR_FLOOR_NM = BENCH.motor_torque_noise_Nm
STUCK_EXTRA_S = 0.05 / (2.0 * math.pi * 2.0 * 1.0)
EPS_RESOLUTION_MRAD = 1e3 * (2.0 * 0.15 * 5e-4 + 2.0 * 2.0 * math.pi / 2**20)
HALF_BIN_HZ = 0.5 / 1.0
STANDARD_ERRORS = 3.0
EDGE = 1e-9  # a synthetic value this far on either side of a threshold
EXPECTED_FAILURES = {
    # The servo's added transient vibration is below the torque sensor's noise.
    "fig08_servo_vibrates_more",
    # The preset's intercept is 23.7 mrad, not eps = 6 mrad; it over-compensates.
    "fig16_preset_matches_rule",
    "fig17_sigmoid_paper_no_spike",
    "fig17_sigmoid_paper_improves",
}


@pytest.fixture(scope="module")
def m() -> dict[str, dict[str, float]]:
    return {name: case.run().metrics for name, case in CASES.items()}


def _claim(claim_id: str) -> scenarios.Claim:
    return next(c for c in CLAIMS if c.id == claim_id)


# --------------------------------------------------------------------------- real outcome


def test_check_claims_agrees_with_the_expected_failures(m) -> None:
    status = {c["id"]: c["passed"] for c in scenarios.check_claims(m)}
    assert set(status) == {c.id for c in CLAIMS}
    assert {k for k, ok in status.items() if not ok} == EXPECTED_FAILURES


def test_every_failed_claim_says_why(m) -> None:
    for c in scenarios.check_claims(m):
        if not c["passed"]:
            assert c["why_if_failed"], c["id"]


@pytest.mark.parametrize("claim", CLAIMS, ids=[c.id for c in CLAIMS])
def test_every_stand_in_fails_its_claim(m, claim) -> None:
    """A claim must be able to fail: with what it credits replaced by a trivial stand-in
    (computed by a run), the same check fails."""
    assert claim.stand_ins, f"{claim.id} has no stand-in"
    for s in claim.stand_ins:
        assert set(s.needs) <= set(CASES), (claim.id, s.what)
        passed, evidence = claim.check(s.apply(m))
        assert not passed, (claim.id, s.what, evidence)


def test_stand_ins_are_reported_with_their_claims(m) -> None:
    for c in scenarios.check_claims(m):
        claim = _claim(c["id"])
        assert [s["what"] for s in c["stand_ins"]] == [s.what for s in claim.stand_ins]
        assert not any(s["passed"] for s in c["stand_ins"])


def test_fig04_fit_within_half_a_bin_and_three_standard_errors(m) -> None:
    f = m["fig04_frf"]
    assert f["frequency_resolution_Hz"] == 1.0  # the multisine's 1 s period
    assert abs(f["f_resonance_fit_Hz"] - f["f_resonance_model_Hz"]) <= HALF_BIN_HZ
    assert abs(f["f_antiresonance_fit_Hz"] - f["f_antiresonance_model_Hz"]) <= HALF_BIN_HZ
    for k in ("J_M", "J_L", "K"):
        assert abs(f[f"{k}_fit_rel_error"]) <= STANDARD_ERRORS * f[f"{k}_fit_rel_std"], k


def test_fig04_the_fit_s_starting_point_is_off_by_more_than_three_standard_errors(m) -> None:
    """The stand-in: peak-picking on the bins is within the bin resolution, but the fit
    is what brings J_M and J_L within their standard errors."""
    f = m["fig04_frf"]
    assert abs(f["f_antiresonance_picked_Hz"] - f["f_antiresonance_model_Hz"]) <= HALF_BIN_HZ
    assert any(
        abs(f[f"{k}_picked_rel_error"]) > STANDARD_ERRORS * f[f"{k}_fit_rel_std"]
        for k in ("J_M", "J_L", "K")
    )


def test_fig04_table_i_does_not_give_the_texts_71_and_57_hz(m) -> None:
    f = m["fig04_frf"]
    assert abs(f["f_resonance_model_Hz"] - 71.0) > 1.0
    assert abs(f["f_antiresonance_model_Hz"] - 57.0) > 5.0


def test_fig06_eps_within_one_sample_at_twice_the_speed(m) -> None:
    b = m["fig06_backlash"]
    assert b["eps_resolution_mrad"] == pytest.approx(EPS_RESOLUTION_MRAD, rel=1e-12)
    assert abs(b["eps_identified_mrad"] - 6.0) <= EPS_RESOLUTION_MRAD
    assert b["n_traversals"] >= 4
    # The stand-in includes the impact compression: off by more than the resolution.
    assert abs(b["eps_peak_to_peak_mrad"] - 6.0) > EPS_RESOLUTION_MRAD


def test_fig08_the_servo_adds_less_transient_vibration_than_the_sensor_resolves(m) -> None:
    """Finding: with the default design the servo adds under a millinewton-metre of RMS
    error over the transient (the claim is reported failing)."""
    free, servo = m["fig08_step_free"], m["fig08_step_servo"]
    added = servo["transient_rms_error_Nm"] - free["transient_rms_error_Nm"]
    assert 0.0 < added < TORQUE_FLOOR_NM
    assert servo["overshoot_pct"] > free["overshoot_pct"]


def test_fig08_bandwidth_sweep_contains_the_fig08_cases(m) -> None:
    """The sweep's point at the design's bandwidth is the Fig. 8 pair (same loop, same
    reference; 0.3 s instead of 0.5 s, longer than the peak and the transient window)."""
    r = CASES["fig08_bandwidth"].run()
    i = list(r.data["f_vel_Hz"]).index(r.metrics["f_vel_design_Hz"])
    for side, case in (("free", "fig08_step_free"), ("servo", "fig08_step_servo")):
        assert r.data[f"overshoot_{side}_pct"][i] == pytest.approx(
            m[case]["overshoot_pct"], rel=1e-9
        )
        assert r.data[f"transient_rms_{side}_Nm"][i] == pytest.approx(
            m[case]["transient_rms_error_Nm"], rel=1e-9
        )
    added = r.data["overshoot_servo_pct"] - r.data["overshoot_free_pct"]
    assert r.metrics["added_overshoot_max_pct"] == max(added)
    assert r.metrics["added_overshoot_design_pct"] == pytest.approx(
        m["fig08_step_servo"]["overshoot_pct"] - m["fig08_step_free"]["overshoot_pct"], rel=1e-9
    )


def test_fig09_without_compensation_the_torque_sticks_at_zero(m) -> None:
    nc, lin = m["fig09_sine_nocomp"], m["fig09_sine_linear"]
    assert nc["stuck_time_s"] >= lin["stuck_time_s"] + STUCK_EXTRA_S


def test_fig09_inverse_dead_zone_shortens_sticking_and_lowers_error(m) -> None:
    nc, iv = m["fig09_sine_nocomp"], m["fig09_sine_invdz"]
    assert iv["stuck_time_s"] <= nc["stuck_time_s"] - STUCK_EXTRA_S
    assert iv["rms_error_Nm"] <= nc["rms_error_Nm"] - TORQUE_FLOOR_NM
    assert iv["max_error_after_reversal_Nm"] <= nc["max_error_after_reversal_Nm"] - TORQUE_FLOOR_NM


@pytest.mark.parametrize(
    ("jtc", "ltc", "ff_only"),
    [
        ("fig10_disturbance_jtc", "fig10_disturbance_ltc", "fig10_disturbance_jtc_ff_only"),
        (
            "fig15_disturbance_jtc_bench",
            "fig15_disturbance_ltc_bench",
            "fig15_disturbance_jtc_ff_only_bench",
        ),
    ],
)
def test_jtc_holds_T_s_and_ltc_holds_T_L(m, jtc: str, ltc: str, ff_only: str) -> None:
    j, lt, ff = m[jtc], m[ltc], m[ff_only]
    assert j["final_joint_torque_Nm"] == pytest.approx(1.0, abs=TORQUE_FLOOR_NM)
    assert lt["final_load_torque_Nm"] == pytest.approx(1.0, abs=TORQUE_FLOOR_NM)
    # Each mode lets the other torque take the whole 0.5 N m disturbance...
    assert j["final_load_torque_Nm"] == pytest.approx(0.5, abs=TORQUE_FLOOR_NM)
    assert lt["final_joint_torque_Nm"] == pytest.approx(1.5, abs=TORQUE_FLOOR_NM)
    # ... and without the torque feedback the joint torque is not held.
    assert abs(ff["final_joint_torque_Nm"] - 1.0) > 0.5 * 0.5


def test_fig15_bench_coincides_with_fig10(m) -> None:
    for mode in ("jtc", "ltc"):
        sim, bench = m[f"fig10_disturbance_{mode}"], m[f"fig15_disturbance_{mode}_bench"]
        assert bench["final_joint_torque_Nm"] == pytest.approx(
            sim["final_joint_torque_Nm"], abs=TORQUE_FLOOR_NM
        )


def test_fig11_12_rfob_estimate_agrees_with_the_sensor_and_the_reference_does_not(m) -> None:
    for case in ("fig11_step_bench", "fig12_sine_nocomp_bench"):
        r = m[case]
        assert r["rms_estimation_error_matched_Nm"] <= TORQUE_FLOOR_NM, case
        assert r["rms_T_ref_error_matched_Nm"] > TORQUE_FLOOR_NM, case


def test_fig11_the_raw_comparison_is_dominated_by_the_rfob_lag(m) -> None:
    """Why the claim compares at the RFOB's bandwidth: on the step, against the raw sensor,
    the reference itself is closer than the estimate (the estimate's 50 Hz lag)."""
    r = m["fig11_step_bench"]
    assert r["rms_estimation_error_Nm"] > 5.0 * r["rms_estimation_error_matched_Nm"]


def test_fig13_14a_inverse_dead_zone_spikes_at_reversals(m) -> None:
    nc, iv = m["fig12_sine_nocomp_bench"], m["fig13_sine_invdz_bench"]
    assert iv["peak_motor_torque_at_reversal_Nm"] >= nc["peak_motor_torque_Nm"] + MOTOR_FLOOR_NM
    # The spike is the largest motor torque of the run.
    assert iv["peak_motor_torque_at_reversal_Nm"] == iv["peak_motor_torque_Nm"]
    assert iv["max_error_after_reversal_Nm"] <= nc["max_error_after_reversal_Nm"] - TORQUE_FLOOR_NM


def test_fig13_10_hz_pd_stays_below_the_bench_torque_limit(m) -> None:
    """The paper's reason for 10 Hz: it avoids exceeding the maximum motor torque."""
    assert m["fig13_sine_invdz_bench"]["peak_motor_torque_Nm"] < BENCH.T_max
    # At the design's 100 Hz the ideal inverse dead zone asks for far more.
    assert m["fig09_sine_invdz"]["peak_motor_torque_Nm"] > 2 * BENCH.T_max


def test_fig17_tuned_sigmoid_removes_the_spike_without_a_worse_error(m) -> None:
    sg, iv = m["fig17_sine_sigmoid_tuned_bench"], m["fig13_sine_invdz_bench"]
    nc = m["fig12_sine_nocomp_bench"]
    assert sg["peak_motor_torque_at_reversal_Nm"] < nc["peak_motor_torque_Nm"] + MOTOR_FLOOR_NM
    assert sg["peak_motor_torque_Nm"] <= iv["peak_motor_torque_Nm"] - MOTOR_FLOOR_NM
    assert sg["rms_error_Nm"] <= iv["rms_error_Nm"] + TORQUE_FLOOR_NM
    assert sg["max_error_after_reversal_Nm"] <= iv["max_error_after_reversal_Nm"] + TORQUE_FLOOR_NM
    assert sg["rms_error_Nm"] <= nc["rms_error_Nm"] - TORQUE_FLOOR_NM


def test_fig17_tuned_sigmoid_keeps_the_inverse_dead_zone_s_accuracy(m) -> None:
    """Equal to 3 decimals of N m (half a millinewton-metre)."""
    sg, iv = m["fig17_sine_sigmoid_tuned_bench"], m["fig13_sine_invdz_bench"]
    assert abs(sg["rms_error_Nm"] - iv["rms_error_Nm"]) < 0.5e-3


def test_fig17_paper_preset_over_compensates(m) -> None:
    """Finding: K_sig = 0.050 (intercept 23.7 mrad vs eps 6 mrad) has a worse error than
    both the inverse dead zone and no compensation."""
    sg, iv = m["fig17_sine_sigmoid_paper_bench"], m["fig13_sine_invdz_bench"]
    nc = m["fig12_sine_nocomp_bench"]
    assert sg["rms_error_Nm"] > iv["rms_error_Nm"] + TORQUE_FLOOR_NM
    assert sg["rms_error_Nm"] > nc["rms_error_Nm"]
    assert sg["max_error_after_reversal_Nm"] > nc["max_error_after_reversal_Nm"]


def test_fig16_paper_preset_does_not_follow_its_tuning_rule(m) -> None:
    g = m["fig16_models"]
    assert g["eps_resolution_mrad"] == pytest.approx(EPS_RESOLUTION_MRAD, rel=1e-12)
    assert abs(g["intercept_paper_mrad"] - g["eps_mrad"]) > EPS_RESOLUTION_MRAD
    assert g["K_sig_tuned"] == pytest.approx(0.0141, abs=5e-5)


# --------------------------------------------------------------------------- margins


def test_the_margin_constants_follow_their_derivation() -> None:
    """The floors of `twoinertia.scenarios.claims` are the bench's (its one source)."""
    from twoinertia.scenarios import claims

    assert claims.TORQUE_NOISE_NM == BENCH.torque_sensor_noise_Nm
    assert claims.MOTOR_TORQUE_NOISE_NM == BENCH.motor_torque_noise_Nm
    assert claims.STUCK_EXTRA_S == pytest.approx(STUCK_EXTRA_S, rel=1e-15)
    assert claims.STANDARD_ERRORS == STANDARD_ERRORS


# --------------------------------------------------------------------------- logic


def _metrics(**cases: Mapping[str, float]) -> dict[str, dict[str, float]]:
    return {k: dict(v) for k, v in cases.items()}


def _edit(m: Mapping[str, Mapping[str, float]], case: str, **values: float) -> dict[str, Any]:
    out = {k: dict(v) for k, v in m.items()}
    out[case].update(values)
    return out


def _hold(torque_key: str, jtc: str, ltc: str, holder: str) -> tuple[dict, list]:
    base = {
        "rms_joint_torque_error_Nm": 0.01,
        "rms_load_torque_error_Nm": 0.01,
        "final_joint_torque_Nm": 1.0,
        "final_load_torque_Nm": 1.0,
    }
    ok = _metrics(**{jtc: base, ltc: base})
    ok[holder][torque_key] = 1.0 + TORQUE_FLOOR_NM - EDGE
    return ok, [
        _edit(ok, holder, **{torque_key: 1.0 + TORQUE_FLOOR_NM + EDGE}),
        _edit(ok, holder, **{torque_key: 1.0 - TORQUE_FLOOR_NM - EDGE}),
    ]


def _no_spike(case: str) -> tuple[dict, list]:
    nc = {"peak_motor_torque_Nm": 1.0, "peak_motor_torque_at_reversal_Nm": 0.4}
    iv = {
        "peak_motor_torque_Nm": 1.8,
        "peak_motor_torque_at_reversal_Nm": 1.8,
        "rms_error_Nm": 0.05,
        "max_error_after_reversal_Nm": 0.17,
    }
    sg = {
        "peak_motor_torque_at_reversal_Nm": 1.0 + MOTOR_FLOOR_NM - EDGE,
        "peak_motor_torque_Nm": 1.8 - MOTOR_FLOOR_NM - EDGE,
        "rms_error_Nm": 0.05 + TORQUE_FLOOR_NM - EDGE,
        "max_error_after_reversal_Nm": 0.17 + TORQUE_FLOOR_NM - EDGE,
    }
    ok = _metrics(fig12_sine_nocomp_bench=nc, fig13_sine_invdz_bench=iv, **{case: sg})
    return ok, [
        _edit(ok, case, peak_motor_torque_at_reversal_Nm=1.0 + MOTOR_FLOOR_NM + EDGE),
        _edit(ok, case, peak_motor_torque_Nm=1.8 - MOTOR_FLOOR_NM + EDGE),
        _edit(ok, case, rms_error_Nm=0.05 + TORQUE_FLOOR_NM + EDGE),
        _edit(ok, case, max_error_after_reversal_Nm=0.17 + TORQUE_FLOOR_NM + EDGE),
    ]


def _improves(case: str) -> tuple[dict, list]:
    nc = {"rms_error_Nm": 0.06, "max_error_after_reversal_Nm": 0.2}
    sg = {
        "rms_error_Nm": 0.06 - TORQUE_FLOOR_NM - EDGE,
        "max_error_after_reversal_Nm": 0.2 - TORQUE_FLOOR_NM - EDGE,
    }
    ok = _metrics(fig12_sine_nocomp_bench=nc, **{case: sg})
    return ok, [
        _edit(ok, case, rms_error_Nm=0.06 - TORQUE_FLOOR_NM + EDGE),
        _edit(ok, case, max_error_after_reversal_Nm=0.2 - TORQUE_FLOOR_NM + EDGE),
    ]


def _synthetic() -> dict[str, tuple[dict, list]]:
    """Per claim: metrics just inside its margin, and variants each just outside one part."""
    out: dict[str, tuple[dict, list]] = {}
    frf = {
        "frequency_resolution_Hz": 1.0,
        "f_resonance_model_Hz": 69.0,
        "f_resonance_fit_Hz": 69.0 + HALF_BIN_HZ - EDGE,
        "f_antiresonance_model_Hz": 49.0,
        "f_antiresonance_fit_Hz": 49.0 - HALF_BIN_HZ + EDGE,
    }
    for k, sign in (("J_M", 1.0), ("J_L", -1.0), ("K", 1.0)):
        frf[f"{k}_fit_rel_std"] = 1e-3
        frf[f"{k}_fit_rel_error"] = sign * (STANDARD_ERRORS * 1e-3 - EDGE)
    ok = {"fig04_frf": frf}
    out["fig04_model_fits"] = (
        ok,
        [
            _edit(ok, "fig04_frf", f_resonance_fit_Hz=69.0 + HALF_BIN_HZ + EDGE),
            _edit(ok, "fig04_frf", f_antiresonance_fit_Hz=49.0 - HALF_BIN_HZ - EDGE),
            _edit(ok, "fig04_frf", J_M_fit_rel_error=STANDARD_ERRORS * 1e-3 + EDGE),
            _edit(ok, "fig04_frf", K_fit_rel_error=-STANDARD_ERRORS * 1e-3 - EDGE),
        ],
    )
    res = 0.16
    bl = {"eps_true_mrad": 6.0, "eps_identified_integral_mrad": 6.0, "n_traversals": 9.0}
    bl |= {"eps_resolution_mrad": res, "eps_identified_mrad": 6.0 + res - EDGE}
    ok = {"fig06_backlash": bl}
    out["fig06_backlash_identified"] = (
        ok,
        [
            _edit(ok, "fig06_backlash", eps_identified_mrad=6.0 + res + EDGE),
            _edit(ok, "fig06_backlash", eps_identified_mrad=6.0 - res - EDGE),
        ],
    )
    step = {"overshoot_pct": 18.0, "settling_time_s": 0.04, "transient_rms_error_Nm": 0.08}
    ok = _metrics(
        fig08_step_free=step,
        fig08_step_servo={**step, "transient_rms_error_Nm": 0.08 + TORQUE_FLOOR_NM + EDGE},
    )
    out["fig08_servo_vibrates_more"] = (
        ok,
        [_edit(ok, "fig08_step_servo", transient_rms_error_Nm=0.08 + TORQUE_FLOOR_NM - EDGE)],
    )
    lin = {"stuck_time_s": 1e-3, "max_error_after_reversal_Nm": 0.04}
    ok = _metrics(
        fig09_sine_linear=lin,
        fig09_sine_nocomp={**lin, "stuck_time_s": 1e-3 + STUCK_EXTRA_S + EDGE},
    )
    out["fig09_nocomp_sticks"] = (
        ok,
        [_edit(ok, "fig09_sine_nocomp", stuck_time_s=1e-3 + STUCK_EXTRA_S - EDGE)],
    )
    nc = {"stuck_time_s": 0.013, "rms_error_Nm": 0.06, "max_error_after_reversal_Nm": 0.2}
    iv = {
        "stuck_time_s": 0.013 - STUCK_EXTRA_S - EDGE,
        "rms_error_Nm": 0.06 - TORQUE_FLOOR_NM - EDGE,
        "max_error_after_reversal_Nm": 0.2 - TORQUE_FLOOR_NM - EDGE,
    }
    ok = _metrics(fig09_sine_nocomp=nc, fig09_sine_invdz=iv)
    out["fig09_invdz_improves"] = (
        ok,
        [
            _edit(ok, "fig09_sine_invdz", stuck_time_s=0.013 - STUCK_EXTRA_S + EDGE),
            _edit(ok, "fig09_sine_invdz", rms_error_Nm=0.06 - TORQUE_FLOOR_NM + EDGE),
            _edit(ok, "fig09_sine_invdz", max_error_after_reversal_Nm=0.2 - TORQUE_FLOOR_NM + EDGE),
        ],
    )
    for fig, suffix in (("fig10", ""), ("fig15", "_bench")):
        jtc, ltc = f"{fig}_disturbance_jtc{suffix}", f"{fig}_disturbance_ltc{suffix}"
        b = "_bench" if suffix else ""
        out[f"{fig}_jtc_holds_Ts{b}"] = _hold("final_joint_torque_Nm", jtc, ltc, jtc)
        out[f"{fig}_ltc_holds_TL{b}"] = _hold("final_load_torque_Nm", jtc, ltc, ltc)
    est = {"rms_estimation_error_Nm": 0.05, "rms_estimation_error_matched_Nm": TORQUE_FLOOR_NM}
    ok = _metrics(fig11_step_bench=est, fig12_sine_nocomp_bench=est)
    out["fig11_12_rfob_agrees"] = (
        ok,
        [
            _edit(ok, case, rms_estimation_error_matched_Nm=TORQUE_FLOOR_NM + EDGE)
            for case in ("fig11_step_bench", "fig12_sine_nocomp_bench")
        ],
    )
    nc = {
        "peak_motor_torque_Nm": 1.0,
        "peak_motor_torque_at_reversal_Nm": 0.4,
        "max_error_after_reversal_Nm": 0.2,
    }
    iv = {
        "peak_motor_torque_Nm": 1.0 + MOTOR_FLOOR_NM + EDGE,
        "peak_motor_torque_at_reversal_Nm": 1.0 + MOTOR_FLOOR_NM + EDGE,
        "max_error_after_reversal_Nm": 0.2 - TORQUE_FLOOR_NM - EDGE,
    }
    ok = _metrics(fig12_sine_nocomp_bench=nc, fig13_sine_invdz_bench=iv)
    out["fig13_invdz_spike"] = (
        ok,
        [
            _edit(
                ok,
                "fig13_sine_invdz_bench",
                peak_motor_torque_at_reversal_Nm=1.0 + MOTOR_FLOOR_NM - EDGE,
            ),
            _edit(
                ok,
                "fig13_sine_invdz_bench",
                max_error_after_reversal_Nm=0.2 - TORQUE_FLOOR_NM + EDGE,
            ),
        ],
    )
    models = {"eps_mrad": 6.0, "eps_resolution_mrad": res, "K_sig_tuned": 0.0141}
    ok = {"fig16_models": {**models, "intercept_paper_mrad": 6.0 - res + EDGE}}
    out["fig16_preset_matches_rule"] = (
        ok,
        [
            _edit(ok, "fig16_models", intercept_paper_mrad=6.0 + res + EDGE),
            _edit(ok, "fig16_models", intercept_paper_mrad=6.0 - res - EDGE),
        ],
    )
    for which in ("tuned", "paper"):
        case = f"fig17_sine_sigmoid_{which}_bench"
        out[f"fig17_sigmoid_{which}_no_spike"] = _no_spike(case)
        out[f"fig17_sigmoid_{which}_improves"] = _improves(case)
    return out


SYNTHETIC = _synthetic()


def test_every_claim_has_synthetic_cases() -> None:
    assert set(SYNTHETIC) == {c.id for c in CLAIMS}


@pytest.mark.parametrize("claim_id", sorted(SYNTHETIC))
def test_claim_logic_on_synthetic_metrics_both_ways(claim_id: str) -> None:
    """Just inside the derived margin the claim passes; just outside any part, it fails."""
    claim = _claim(claim_id)
    ok, failing = SYNTHETIC[claim_id]
    assert claim.check(ok)[0], claim.check(ok)[1]
    assert failing
    for bad in failing:
        passed, evidence = claim.check(bad)
        assert not passed, evidence


def test_evaluate_reports_a_stand_in_that_passes() -> None:
    """A claim whose stand-in is as good as the mechanism is flagged, not hidden."""
    claim = _claim("fig09_invdz_improves")
    m = SYNTHETIC["fig09_nocomp_sticks"][0] | SYNTHETIC["fig09_invdz_improves"][0]
    # A stand-in identical to the credited case passes by construction.
    same = StandIn("the inverse dead zone itself", {"fig09_sine_invdz": "fig09_sine_invdz"})
    out = evaluate([replace(claim, stand_ins=(same,))], m)
    assert out[0]["passed"] and out[0]["stand_ins"][0]["passed"]
