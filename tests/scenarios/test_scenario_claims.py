"""The paper's claims as tests on the case metrics, each with its stated margin.

The margins are the named constants of `twoinertia.scenarios.claims` (so the report
and these tests quote the same numbers). Claims that this reproduction finds
false are tested as such (``test_..._fails``): they document the finding, and
fail loudly if a change to the model makes the finding go away, so that the
report's "Where the paper does not add up" list gets revisited.
"""

from __future__ import annotations

import pytest

from twoinertia import scenarios
from twoinertia.scenarios import CASES
from twoinertia.scenarios import claims as rp


@pytest.fixture(scope="module")
def m() -> dict[str, dict[str, float]]:
    return {name: case.run().metrics for name, case in CASES.items()}


def test_fig04_fitted_model_matches_table_i(m) -> None:
    f = m["fig04_frf"]
    assert f["f_resonance_fit_Hz"] == pytest.approx(f["f_resonance_model_Hz"], rel=rp.FREQ_RTOL)
    assert f["f_antiresonance_fit_Hz"] == pytest.approx(
        f["f_antiresonance_model_Hz"], rel=rp.FREQ_RTOL
    )
    for k in ("J_M_fit_rel_error", "J_L_fit_rel_error", "K_fit_rel_error"):
        assert abs(f[k]) <= rp.PARAM_RTOL


def test_fig04_table_i_does_not_give_the_texts_71_and_57_hz(m) -> None:
    f = m["fig04_frf"]
    assert abs(f["f_resonance_model_Hz"] - 71.0) > 1.0
    assert abs(f["f_antiresonance_model_Hz"] - 57.0) > 5.0


def test_fig06_backlash_identified_within_margin(m) -> None:
    b = m["fig06_backlash"]
    assert b["eps_identified_mrad"] == pytest.approx(6.0, rel=rp.EPS_RTOL)
    assert b["n_traversals"] >= 4


def test_fig08_servo_makes_the_step_vibrate_more_but_not_twice(m) -> None:
    """The direction holds; with the criteria-based design the residual vibration grows by
    less than the claim's factor 2 (the claim is reported failing)."""
    free, servo = m["fig08_step_free"], m["fig08_step_servo"]
    assert free["residual_vibration_Nm"] < servo["residual_vibration_Nm"]
    assert servo["residual_vibration_Nm"] < rp.MORE_FACTOR * free["residual_vibration_Nm"]


def test_fig09_without_compensation_the_torque_sticks_at_zero(m) -> None:
    assert (
        m["fig09_sine_nocomp"]["stuck_time_s"]
        >= m["fig09_sine_linear"]["stuck_time_s"] + rp.STUCK_EXTRA_S
    )


def test_fig09_inverse_dead_zone_shortens_sticking_and_lowers_error(m) -> None:
    nc, iv = m["fig09_sine_nocomp"], m["fig09_sine_invdz"]
    assert iv["stuck_time_s"] <= rp.HALF * nc["stuck_time_s"]
    assert iv["rms_error_Nm"] <= rp.BETTER * nc["rms_error_Nm"]
    assert iv["max_error_after_reversal_Nm"] <= rp.BETTER * nc["max_error_after_reversal_Nm"]


@pytest.mark.parametrize(
    ("jtc", "ltc"),
    [
        ("fig10_disturbance_jtc", "fig10_disturbance_ltc"),
        ("fig15_disturbance_jtc_bench", "fig15_disturbance_ltc_bench"),
    ],
)
def test_jtc_holds_T_s_and_ltc_holds_T_L(m, jtc: str, ltc: str) -> None:
    j, lt = m[jtc], m[ltc]
    assert j["rms_joint_torque_error_Nm"] <= rp.HOLD_FACTOR * lt["rms_joint_torque_error_Nm"]
    assert lt["rms_load_torque_error_Nm"] <= rp.HOLD_FACTOR * j["rms_load_torque_error_Nm"]
    assert j["final_joint_torque_Nm"] == pytest.approx(1.0, abs=rp.FINAL_TOL_NM)
    assert lt["final_load_torque_Nm"] == pytest.approx(1.0, abs=rp.FINAL_TOL_NM)
    # Each mode lets the other torque take the whole 0.5 N m disturbance.
    assert j["final_load_torque_Nm"] == pytest.approx(0.5, abs=rp.FINAL_TOL_NM)
    assert lt["final_joint_torque_Nm"] == pytest.approx(1.5, abs=rp.FINAL_TOL_NM)


def test_fig15_bench_coincides_with_fig10(m) -> None:
    for mode in ("jtc", "ltc"):
        sim, bench = m[f"fig10_disturbance_{mode}"], m[f"fig15_disturbance_{mode}_bench"]
        assert bench["final_joint_torque_Nm"] == pytest.approx(
            sim["final_joint_torque_Nm"], abs=rp.FINAL_TOL_NM
        )


def test_fig11_12_rfob_estimate_agrees_with_the_sensor(m) -> None:
    assert m["fig11_step_bench"]["rms_estimation_error_Nm"] <= rp.ESTIMATE_TOL_NM
    assert m["fig12_sine_nocomp_bench"]["rms_estimation_error_Nm"] <= rp.ESTIMATE_TOL_NM


def test_fig13_14a_inverse_dead_zone_spikes_at_reversals(m) -> None:
    nc, iv = m["fig12_sine_nocomp_bench"], m["fig13_sine_invdz_bench"]
    assert (
        iv["peak_motor_torque_at_reversal_Nm"]
        >= rp.MORE_FACTOR * nc["peak_motor_torque_at_reversal_Nm"]
    )
    # The spike is the largest motor torque of the run.
    assert iv["peak_motor_torque_at_reversal_Nm"] == iv["peak_motor_torque_Nm"]
    assert iv["max_error_after_reversal_Nm"] <= rp.SUPPRESS * nc["max_error_after_reversal_Nm"]


def test_fig13_10_hz_pd_stays_below_the_bench_torque_limit(m) -> None:
    """The paper's reason for 10 Hz: it avoids exceeding the maximum motor torque."""
    from twoinertia.bench import BenchConfig

    assert m["fig13_sine_invdz_bench"]["peak_motor_torque_Nm"] < BenchConfig().T_max
    # At the design's 100 Hz the ideal inverse dead zone asks for far more.
    assert m["fig09_sine_invdz"]["peak_motor_torque_Nm"] > 2 * BenchConfig().T_max


def test_fig17_tuned_sigmoid_removes_the_spike_without_a_worse_error(m) -> None:
    sg, iv = m["fig17_sine_sigmoid_tuned_bench"], m["fig13_sine_invdz_bench"]
    assert (
        sg["peak_motor_torque_at_reversal_Nm"] <= rp.HALF * iv["peak_motor_torque_at_reversal_Nm"]
    )
    assert sg["peak_motor_torque_Nm"] <= rp.PEAK_LOWER * iv["peak_motor_torque_Nm"]
    assert sg["rms_error_Nm"] <= rp.NOT_WORSE * iv["rms_error_Nm"]
    assert sg["max_error_after_reversal_Nm"] <= rp.NOT_WORSE * iv["max_error_after_reversal_Nm"]
    assert sg["rms_error_Nm"] <= rp.BETTER * m["fig12_sine_nocomp_bench"]["rms_error_Nm"]


def test_fig17_paper_preset_lowers_the_spike_but_not_to_half(m) -> None:
    sg, iv = m["fig17_sine_sigmoid_paper_bench"], m["fig13_sine_invdz_bench"]
    peak_sg, peak_iv = (
        sg["peak_motor_torque_at_reversal_Nm"],
        iv["peak_motor_torque_at_reversal_Nm"],
    )
    assert rp.HALF * peak_iv < peak_sg < peak_iv


def test_fig17_paper_preset_error_claim_fails(m) -> None:
    """Finding: K_sig = 0.050 overcompensates (intercept 23.7 mrad vs eps 6 mrad)."""
    sg, iv = m["fig17_sine_sigmoid_paper_bench"], m["fig13_sine_invdz_bench"]
    assert sg["rms_error_Nm"] > rp.NOT_WORSE * iv["rms_error_Nm"]
    assert sg["rms_error_Nm"] > m["fig12_sine_nocomp_bench"]["rms_error_Nm"]


def test_fig16_paper_preset_does_not_follow_its_tuning_rule_fails(m) -> None:
    g = m["fig16_models"]
    assert abs(g["intercept_paper_mrad"] / g["eps_mrad"] - 1.0) > rp.INTERCEPT_RTOL
    assert g["K_sig_tuned"] == pytest.approx(0.0141, abs=5e-5)


def test_check_claims_agrees_with_these_tests(m) -> None:
    status = {c["id"]: c["passed"] for c in scenarios.check_claims(m)}
    assert set(status) == {c.id for c in scenarios.CLAIMS}
    expected_failures = {
        "fig08_servo_vibrates_more",
        "fig16_preset_matches_rule",
        "fig17_sigmoid_paper_no_spike",
        "fig17_sigmoid_paper_improves",
    }
    assert {k for k, ok in status.items() if not ok} == expected_failures
