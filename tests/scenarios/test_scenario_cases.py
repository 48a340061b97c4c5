"""Tests of the case registry `twoinertia.scenarios`: keys, settings, results, metric names."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twoinertia.compensation import tune_K_sig
from twoinertia.controller import ControllerDesign
from twoinertia.design import _LDOB_GRID_HZ as LDOB_GRID_HZ
from twoinertia.design import evaluate_design
from twoinertia.params import ParameterError, PlantParams
from twoinertia.scenarios import CASES, CaseResult, base_design, get_case
from twoinertia.scenarios.base import STUCK_BAND_NM, adopt_base_design

REQUIRED = (
    "fig04_frf",
    "fig06_backlash",
    "fig08_step_free",
    "fig08_step_servo",
    "fig09_sine_nocomp",
    "fig09_sine_invdz",
    "fig09_sine_linear",
    "fig10_disturbance_jtc",
    "fig10_disturbance_ltc",
    "fig11_step_bench",
    "fig12_sine_nocomp_bench",
    "fig13_sine_invdz_bench",
    "fig15_disturbance_jtc_bench",
    "fig15_disturbance_ltc_bench",
    "fig16_models",
    "fig17_sine_sigmoid_paper_bench",
    "fig17_sine_sigmoid_tuned_bench",
)
SINE_KEYS = (
    "rms_error_Nm",
    "max_error_after_reversal_Nm",
    "stuck_time_s",
    "peak_motor_torque_Nm",
    "peak_motor_torque_at_reversal_Nm",
)
STEP_KEYS = (
    "rms_error_Nm",
    "overshoot_pct",
    "rise_time_s",
    "settling_time_s",
    "transient_rms_error_Nm",
    "residual_vibration_Nm",
    "peak_motor_torque_Nm",
)
ESTIMATION_KEYS = (
    "rms_estimation_error_Nm",
    "rms_estimation_error_matched_Nm",
    "rms_T_ref_error_matched_Nm",
)
DIST_KEYS = ("rms_joint_torque_error_Nm", "rms_load_torque_error_Nm")


def test_registry_holds_every_required_case() -> None:
    missing = [k for k in REQUIRED if k not in CASES]
    assert missing == []
    for name, case in CASES.items():
        assert case.name == name
        assert name.startswith("fig")
        assert case.figure.startswith("Fig")
        assert case.description


def test_unknown_case_names_the_known_ones() -> None:
    with pytest.raises(ParameterError, match="fig09_sine_invdz"):
        get_case("fig99_nothing")


def test_unknown_setting_raises_naming_the_known_ones() -> None:
    with pytest.raises(ParameterError, match=r"unknown setting\(s\) bogus.*freq_Hz"):
        CASES["fig09_sine_invdz"].run(bogus=1)


@pytest.mark.parametrize(("value", "expected"), [("3", 3.0), (2, 2.0), ("1.5e0", 1.5)])
def test_settings_are_converted_to_the_default_type(value: object, expected: float) -> None:
    s = CASES["fig09_sine_invdz"].settings(freq_Hz=value)
    assert s["freq_Hz"] == expected
    assert isinstance(s["freq_Hz"], float)


def test_boolean_and_integer_settings_parse_cli_strings() -> None:
    s = CASES["fig08_step_servo"].settings(servo="false")
    assert s["servo"] is False
    s = CASES["fig13_sine_invdz_bench"].settings(seed="4")
    assert s["seed"] == 4
    with pytest.raises(ParameterError, match="integer"):
        CASES["fig13_sine_invdz_bench"].settings(seed="4.5")
    with pytest.raises(ParameterError, match="true or false"):
        CASES["fig08_step_servo"].settings(servo="maybe")
    with pytest.raises(ParameterError, match="number"):
        CASES["fig09_sine_invdz"].settings(freq_Hz="fast")


def test_defaults_are_shared_by_compared_cases() -> None:
    """The compared cases of one figure use the same reference (the brief's rule)."""
    groups = [
        (
            "fig09_sine_nocomp",
            "fig09_sine_invdz",
            "fig09_sine_linear",
            "fig12_sine_nocomp_bench",
            "fig13_sine_invdz_bench",
            "fig17_sine_sigmoid_paper_bench",
            "fig17_sine_sigmoid_tuned_bench",
        ),
        ("fig08_step_free", "fig08_step_servo", "fig11_step_bench"),
        (
            "fig10_disturbance_jtc",
            "fig10_disturbance_ltc",
            "fig15_disturbance_jtc_bench",
            "fig15_disturbance_ltc_bench",
        ),
    ]
    for group in groups:
        keys = ("amplitude_Nm", "freq_Hz", "duration_s", "t_step_s", "ref_cutoff_Hz", "d_L_Nm")
        for k in keys:
            values = {CASES[n].defaults.get(k) for n in group if k in CASES[n].defaults}
            assert len(values) <= 1, (group, k, values)
    assert CASES["fig10_disturbance_jtc"].defaults["t_dist_s"] == 0.30
    assert CASES["fig15_disturbance_ltc_bench"].defaults["t_dist_s"] == 0.25
    assert CASES["fig13_sine_invdz_bench"].defaults["f_pd_Hz"] == 10.0
    assert CASES["fig17_sine_sigmoid_paper_bench"].defaults["K_sig"] == 0.050
    assert CASES["fig17_sine_sigmoid_paper_bench"].defaults["a"] == 5000.0


def test_base_design_meets_the_design_criteria_in_both_modes() -> None:
    """The cases' controller meets every criterion of twoinertia.design; its LDOB cutoff is the
    highest on the grid that does (the next higher one breaks Ms_ltc)."""
    d = base_design(PlantParams())
    assert d.f_ldob_Hz in LDOB_GRID_HZ
    assert evaluate_design(d).ok
    higher = [f for f in LDOB_GRID_HZ if f > d.f_ldob_Hz]
    if higher:
        assert not evaluate_design(d.replace(f_ldob_Hz=min(higher))).meets["Ms_ltc"]


def test_an_adopted_base_design_is_returned_without_designing_again(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Reference: adopt_base_design's contract (twoinertia.reproduce hands its forked
    # workers the parent's design); the cache is emptied for the test and restored.
    import twoinertia.design
    import twoinertia.scenarios.base as base

    monkeypatch.setattr(base, "_BASE_DESIGNS", {})

    def no_design(*args: object, **kwargs: object) -> None:
        raise AssertionError("designed again")

    given = ControllerDesign(f_torque_Hz=7.0)
    plants = [PlantParams(K=100.0 + i) for i in range(base._N_BASE_DESIGNS + 1)]
    for p in plants:
        adopt_base_design(p, given)
    monkeypatch.setattr(twoinertia.design, "design_controller", no_design)
    assert base_design(plants[-1]) is given
    assert plants[0] not in base._BASE_DESIGNS  # the oldest left: the cache stays bounded
    assert len(base._BASE_DESIGNS) == base._N_BASE_DESIGNS
    with pytest.raises(ParameterError, match="design must be a ControllerDesign"):
        adopt_base_design(plants[1], "not a design")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="params must be a PlantParams"):
        adopt_base_design("plant", given)  # type: ignore[arg-type]


def test_the_cases_marked_free_of_the_base_design_run_without_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Reference: Case.uses_base_design, which twoinertia.reproduce relies on to hand
    # these cases out before the design exists; a closed-loop case shows the check bites.
    import twoinertia.design
    import twoinertia.scenarios.base as base

    def no_design(*args: object, **kwargs: object) -> None:
        raise AssertionError("designed")

    monkeypatch.setattr(base, "_BASE_DESIGNS", {})
    monkeypatch.setattr(twoinertia.design, "design_controller", no_design)
    free = [c for c in CASES.values() if not c.uses_base_design]
    assert [c.name for c in free] == ["fig04_frf", "fig06_backlash", "fig16_models"]
    for case in free:
        assert case.run().metrics
    with pytest.raises(AssertionError, match="designed"):
        CASES["fig11_step_bench"].run()


@pytest.fixture(scope="module")
def sine_invdz() -> CaseResult:
    return CASES["fig09_sine_invdz"].run()


def test_case_result_carries_traces_metrics_settings(sine_invdz: CaseResult) -> None:
    r = sine_invdz
    assert r.name == "fig09_sine_invdz"
    assert set(SINE_KEYS) <= set(r.metrics)
    assert all(isinstance(v, float) for v in r.metrics.values())
    assert r.settings["compensation"] == "inverse_dead_zone"
    assert r.settings["eps_mrad"] == 6.0
    tr = r.trace
    n = int(round(r.settings["duration_s"] / base_design(PlantParams()).dt))
    assert tr.t.size == n
    np.testing.assert_allclose(tr.extra["T_ref"], np.sin(2 * np.pi * 2.0 * tr.t), atol=1e-12)
    table = r.table()
    assert list(table)[:2] == ["t", "theta_M"]
    assert "T_s_hat" in table


def test_overrides_change_the_run() -> None:
    base = CASES["fig09_sine_nocomp"].run()
    other = CASES["fig09_sine_nocomp"].run(amplitude_Nm=0.5, duration_s=1.0)
    assert other.settings["amplitude_Nm"] == 0.5
    assert other.trace.t.size == base.trace.t.size // 2
    assert np.max(np.abs(other.trace.extra["T_ref"])) == pytest.approx(0.5, rel=1e-3)


def test_params_set_the_plant_and_eps_mrad_its_backlash() -> None:
    base = CASES["fig09_sine_nocomp"].run()
    heavier = CASES["fig09_sine_nocomp"].run(PlantParams(J_L=2.1e-3))
    assert not np.array_equal(base.trace.T_s, heavier.trace.T_s)
    # The plant's dead zone is the eps_mrad setting (the nominal eps stays the params' one).
    wider = CASES["fig09_sine_nocomp"].run(eps_mrad=12.0)
    assert wider.metrics["stuck_time_s"] > base.metrics["stuck_time_s"]


@pytest.mark.parametrize("name", ["fig08_step_free", "fig11_step_bench"])
def test_step_cases_report_step_metrics(name: str) -> None:
    r = CASES[name].run()
    assert set(STEP_KEYS) <= set(r.metrics)
    assert r.metrics["rise_time_s"] > 0
    assert r.trace.extra["T_ref"][-1] == pytest.approx(1.0, rel=1e-6)


def test_transient_rms_is_the_rms_over_the_first_tenth_of_a_second() -> None:
    """Reference: the trapezoidal RMS written here with numpy over [t_step, t_step + 0.1 s]."""
    r = CASES["fig08_step_servo"].run()
    tr = r.trace
    t0 = r.settings["t_step_s"]
    sel = (tr.t >= t0) & (tr.t <= t0 + 0.1)
    e2 = (tr.T_s - tr.extra["T_ref"])[sel] ** 2
    t = tr.t[sel]
    rms = math.sqrt(np.trapezoid(e2, t) / (t[-1] - t[0]))
    assert r.metrics["transient_rms_error_Nm"] == pytest.approx(rms, rel=1e-12)


def test_matched_estimation_error_filters_the_sensor_through_the_rfob_low_pass() -> None:
    """Reference: scipy.signal's bilinear transform of 1/(s/w + 1) at the RFOB cutoff (50 Hz,
    not prewarped), applied to the sensor with lfilter."""
    from scipy.signal import bilinear, lfilter

    r = CASES["fig11_step_bench"].run()
    tr, d = r.trace, base_design(PlantParams())
    assert not d.prewarped(d.f_rfob_Hz)
    w = 2 * math.pi * d.f_rfob_Hz
    b, a = bilinear([1.0], [1.0 / w, 1.0], fs=1.0 / d.dt)
    matched = lfilter(b, a, tr.extra["T_s_measured"])
    for key, est in (
        ("rms_estimation_error_matched_Nm", tr.extra["T_s_hat"]),
        ("rms_T_ref_error_matched_Nm", tr.extra["T_ref"]),
    ):
        e2 = (est - matched) ** 2
        rms = math.sqrt(np.trapezoid(e2, tr.t) / (tr.t[-1] - tr.t[0]))
        assert r.metrics[key] == pytest.approx(rms, rel=1e-9), key


def test_ff_only_stand_in_runs_jtc_without_the_torque_feedback() -> None:
    ff = CASES["fig10_disturbance_jtc_ff_only"]
    assert ff.defaults["feedback"] is False
    assert CASES["fig10_disturbance_jtc"].defaults["feedback"] is True
    a, b = ff.run(), CASES["fig10_disturbance_jtc"].run(feedback=False)
    np.testing.assert_array_equal(a.trace.T_s, b.trace.T_s)
    assert "stand-in" in ff.description


def test_bandwidth_sweep_keeps_the_design_s_dob_ratio_and_torque_pi() -> None:
    r = CASES["fig08_bandwidth"].run(n_bandwidths=3, f_vel_min_Hz=40.0, f_vel_max_Hz=80.0)
    d = base_design(PlantParams())
    f = r.data["f_vel_Hz"]
    np.testing.assert_allclose(f, sorted({40.0, 40.0 * 2**0.5, 80.0, d.f_vel_Hz}), rtol=1e-12)
    assert r.settings["f_dob_over_f_vel"] == pytest.approx(d.f_dob_Hz / d.f_vel_Hz)
    assert r.settings["f_torque_Hz"] == d.f_torque_Hz
    for q in ("overshoot_{}_pct", "transient_rms_{}_Nm", "settling_{}_s"):
        assert r.data[q.format("free")].shape == r.data[q.format("servo")].shape == f.shape
    # A run of the sweep is the fig08 case at that bandwidth (ideal loop, same reference).
    one = CASES["fig08_step_free"].run(duration_s=0.3)
    i = int(np.argmin(abs(f - d.f_vel_Hz)))
    assert r.data["overshoot_free_pct"][i] == pytest.approx(one.metrics["overshoot_pct"], rel=1e-12)


@pytest.mark.parametrize("name", ["fig10_disturbance_ltc", "fig15_disturbance_jtc_bench"])
def test_disturbance_cases_apply_the_step_disturbance(name: str) -> None:
    r = CASES[name].run()
    assert set(DIST_KEYS) <= set(r.metrics)
    tr = r.trace
    t_dist = r.settings["t_dist_s"]
    assert np.all(tr.d_L[tr.t < t_dist - 1e-9] == 0.0)
    assert np.all(tr.d_L[tr.t >= t_dist] == 0.5)


@pytest.mark.parametrize("name", ["fig12_sine_nocomp_bench", "fig17_sine_sigmoid_tuned_bench"])
def test_bench_cases_log_the_torque_sensor(name: str) -> None:
    r = CASES[name].run()
    assert "T_s_measured" in r.trace.extra
    assert set(ESTIMATION_KEYS) <= set(r.metrics)
    assert set(SINE_KEYS) <= set(r.metrics)


def test_tuned_sigmoid_uses_the_section_vi_rule() -> None:
    r = CASES["fig17_sine_sigmoid_tuned_bench"].run()
    assert r.settings["K_sig"] == pytest.approx(tune_K_sig(6e-3, 5000.0), rel=1e-12)
    assert r.settings["K_sig"] == pytest.approx(0.0141, abs=5e-5)  # compensation module docs
    assert r.settings["compensation"] == "sigmoid"


def test_bench_seed_changes_only_the_noise() -> None:
    a = CASES["fig13_sine_invdz_bench"].run(seed=1)
    b = CASES["fig13_sine_invdz_bench"].run(seed=2)
    assert not np.array_equal(a.trace.extra["T_s_measured"], b.trace.extra["T_s_measured"])
    # The noise is small: the errors agree to within a tenth of the stuck band.
    assert abs(a.metrics["rms_error_Nm"] - b.metrics["rms_error_Nm"]) < 0.1 * STUCK_BAND_NM


def test_frf_case_exports_its_data() -> None:
    r = CASES["fig04_frf"].run()
    table = r.table()
    assert "f_Hz" in table and "H_M_measured_re" in table and "H_M_measured_im" in table
    assert math.isfinite(r.metrics["f_resonance_fit_Hz"])


def test_models_case_curves_are_odd_and_the_tuned_intercept_is_eps() -> None:
    r = CASES["fig16_models"].run()
    x = r.data["x_rad"]
    for k in ("smoothed_paper_rad", "smoothed_tuned_rad", "inverse_dead_zone_rad"):
        np.testing.assert_allclose(r.data[k], -r.data[k][::-1], atol=1e-15)
    np.testing.assert_allclose(r.metrics["intercept_tuned_mrad"], 6.0, rtol=1e-9)
    np.testing.assert_allclose(r.metrics["intercept_paper_mrad"], 23.6965, rtol=1e-5)
    assert x.size == r.settings["n_points"]
