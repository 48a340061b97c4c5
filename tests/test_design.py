"""Tests of `twoinertia.design`: the criteria-based design and its report.

References: the criteria themselves (`DesignCriteria`: Ms <= 2, overshoot <=
20 %), checked on the linear loop of `twoinertia.analysis` (itself tested
against the compiled closed loop in tests/test_analysis.py); the wave-1 design
(200 Hz velocity loop, 400 Hz DOB, torque PI placed at 20 Hz on K/s) whose
53 % overshoot the issue measured; the closed form of the torque-PI poles; the
paper's Section IV-A (RFOB at 50 Hz).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import TABLE_I
from twoinertia.controller import ControllerDesign
from twoinertia.design import (
    DesignCriteria,
    check_design,
    design_controller,
    design_summary,
    evaluate_design,
    ideal_variant,
    pole_placement_beside,
    pole_placement_summary,
)
from twoinertia.errors import DesignError, ParameterError
from twoinertia.params import PlantParams
from twoinertia.sensors import VelocityEstimator

CRITERIA = DesignCriteria()
OTHER = PlantParams(J_M=1.6e-3, J_L=2.4e-3, D_M=1.5e-2, D_L=5e-3, K=150.0, eps=4e-3)
_VEL_GRID = tuple(float(f) for f in np.geomspace(200.0, 20.0, 11))


@pytest.fixture(scope="module")
def design() -> ControllerDesign:
    return design_controller(TABLE_I)


@pytest.mark.parametrize("plant", ["table_I", "other"])
def test_default_design_meets_every_criterion(design: ControllerDesign, plant: str) -> None:
    d = design if plant == "table_I" else design_controller(OTHER)
    ev = evaluate_design(d)
    assert ev.ok, ev.meets
    assert max(ev.Ms_velocity, ev.Ms_jtc, ev.Ms_ltc) <= CRITERIA.max_Ms
    assert ev.step_bench["overshoot_pct"] <= CRITERIA.max_overshoot_pct
    assert ev.step_ideal["overshoot_pct"] <= CRITERIA.max_overshoot_pct
    assert math.isfinite(ev.step_bench["settling_time_s"])
    assert d.delay is True and d.f_rfob_Hz == 50.0  # the bench's delay; the paper's RFOB


def test_the_velocity_loop_is_as_fast_as_its_criterion_allows(design: ControllerDesign) -> None:
    """ "As high as possible considering the stable margin" (Section IV-A), per DOB ratio.

    Scanning the grid down at the chosen DOB ratio, every bandwidth above the
    first that meets Ms_velocity <= 2 breaks it, and the design uses that first
    one or the next slower (the one whose torque loop settles faster).
    """
    ratio = design.f_dob_Hz / design.f_vel_Hz

    def meets(f: float) -> bool:
        return evaluate_design(design.replace(f_vel_Hz=f, f_dob_Hz=ratio * f)).meets["Ms_velocity"]

    i = next(i for i, f in enumerate(_VEL_GRID) if meets(f))
    assert not any(meets(f) for f in _VEL_GRID[:i])
    assert design.f_vel_Hz in _VEL_GRID[i : i + 2]


def test_the_torque_pi_is_the_fastest_meeting_the_step_criterion(
    design: ControllerDesign,
) -> None:
    """A 30 % faster pole (same zeta) overshoots beyond 20 % or breaks Ms_jtc."""
    ev = evaluate_design(design.replace(f_torque_Hz=1.3 * design.f_torque_Hz))
    assert not (ev.meets["overshoot_bench"] and ev.meets["overshoot_ideal"] and ev.meets["Ms_jtc"])


def test_torque_pi_poles_are_where_the_design_placed_them(design: ControllerDesign) -> None:
    """K_p = 2 zeta w / K, K_i = w^2 / K give s^2 + 2 zeta w s + w^2 on the plant K/s."""
    pi, K = design.torque_pi, design.nominal.K
    w, zeta = 2 * math.pi * design.f_torque_Hz, design.torque_zeta
    poles = np.sort_complex(np.roots([1.0, K * pi["K_p"], K * pi["K_i"]]))
    np.testing.assert_allclose(poles, np.sort_complex(np.roots([1, 2 * zeta * w, w * w])))


def test_the_wave_1_design_fails_the_step_criterion_as_the_issue_measured() -> None:
    """200 Hz velocity loop, 400 Hz DOB, pole placement at 20 Hz: about 50 % overshoot (ideal)."""
    old = ControllerDesign(
        nominal=TABLE_I, f_vel_Hz=200.0, f_dob_Hz=400.0, f_torque_Hz=20.0, delay=True
    )
    ev = evaluate_design(old)
    assert ev.step_ideal["overshoot_pct"] > 40.0
    with pytest.raises(DesignError, match="overshoot"):
        check_design(old)


def test_the_paper_s_pole_placement_is_available_and_reported(design: ControllerDesign) -> None:
    pp = design_controller(TABLE_I, method="pole_placement")
    assert pp.torque_zeta == 1.0
    s = pole_placement_summary(design)
    assert s["f_torque_Hz"] == pp.f_torque_Hz
    assert set(s["step"]) == {"overshoot_pct", "settling_time_s", "peak_T_M_Nm"}


def test_the_pole_placement_beside_a_design_keeps_its_loop() -> None:
    # Reference: the loop of the design compared with (its sampling period, delay and
    # velocity estimator), which the Fig. 7 case once replaced by the defaults.
    d = design_controller(TABLE_I, dt=2.5e-4, delay=False, velocity=VelocityEstimator("ideal"))
    pp = pole_placement_beside(d, TABLE_I, CRITERIA)
    assert (pp.dt, pp.delay, pp.velocity) == (d.dt, d.delay, d.velocity)
    assert pp.torque_zeta == 1.0  # the paper's rule


def test_summary_has_the_keys_a_drive_engineer_reads(design: ControllerDesign) -> None:
    s = design_summary(design)
    assert set(s["step"]) == {"overshoot_pct", "settling_time_s", "peak_T_M_Nm"}
    assert {"Ms_jtc", "Ms_ltc", "gain_margin_dB", "phase_margin_deg"} <= set(s["margins"])
    assert isinstance(s["limit_cycles"], list)
    assert s["meets"] == evaluate_design(design).meets


def test_ideal_variant_drops_the_delay_and_refits_the_ldob(design: ControllerDesign) -> None:
    iv = ideal_variant(design)
    assert iv.delay is False and iv.velocity.method == "ideal"
    assert iv.f_vel_Hz == design.f_vel_Hz and iv.f_torque_Hz == design.f_torque_Hz
    assert iv.f_ldob_Hz >= design.f_ldob_Hz  # no delay, no estimator: at least as much margin


def test_unstable_design_is_an_error_or_a_loud_warning() -> None:
    bad = ControllerDesign(nominal=TABLE_I, f_torque_Hz=150.0, delay=True)
    with pytest.raises(DesignError, match="unstable"):
        check_design(bad)
    with pytest.warns(RuntimeWarning, match="unstable"):
        check_design(bad, force=True)


def test_fixed_settings_that_break_the_criteria_are_rejected() -> None:
    with pytest.raises(DesignError, match="torque"):
        design_controller(TABLE_I, f_vel_Hz=50.0, f_torque_Hz=150.0)


def test_forced_design_keeps_the_settings_the_caller_fixed() -> None:
    # Reference: the caller's own arguments. With force, a failed design warns and returns
    # one at the fixed settings: each must be the one asked for (the DOB cutoff was once
    # lost on the way, and replaced by the grid's 2 f_vel).
    with pytest.warns(RuntimeWarning, match="torque"):
        d = design_controller(TABLE_I, f_vel_Hz=50.0, f_torque_Hz=150.0, f_dob_Hz=123.0, force=True)
    assert (d.f_vel_Hz, d.f_torque_Hz, d.f_dob_Hz) == (50.0, 150.0, 123.0)


def test_a_plant_too_stiff_for_the_sampling_rate_is_rejected_with_the_reason() -> None:
    stiff = PlantParams(K=3000.0)  # resonance 380 Hz at 2 kHz sampling
    with pytest.raises(DesignError, match="resonance, 380 Hz"):
        design_controller(stiff)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"max_Ms": 0.9}, "max_Ms"), ({"max_overshoot_pct": -1.0}, "max_overshoot_pct")],
)
def test_bad_criteria_are_named(kwargs: dict, field: str) -> None:
    with pytest.raises(ParameterError, match=field):
        DesignCriteria(**kwargs)
