"""Tests of `twoinertia.bench`: the simulated Section V bench around `simulate`."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from twoinertia.bench import BenchConfig, run_bench
from twoinertia.blocks import LowPass1
from twoinertia.controller import ControllerDesign
from twoinertia.engine import LoadServo, simulate
from twoinertia.params import ParameterError, PlantParams

P = PlantParams()
# A hand-set design (no design search: fast, and independent of twoinertia.design).
DESIGN = ControllerDesign(nominal=P, f_vel_Hz=70.0, f_dob_Hz=140.0, f_ldob_Hz=15.0)
DURATION = 0.5
N = int(round(DURATION / DESIGN.dt))
T = np.arange(N) * DESIGN.dt
SINE = np.sin(2.0 * np.pi * 2.0 * T)
Q20 = 2.0 * math.pi / 2**20  # rad per count of a 20-bit encoder
# Sample std of n = N Gaussian draws is within 4 standard errors sigma*sqrt(1/(2N)) of sigma.
STD_RTOL = 4.0 / math.sqrt(2.0 * N)


def test_defaults_are_the_documented_bench() -> None:
    c = BenchConfig()
    assert c.encoder_bits == 20
    assert c.delay is True
    assert c.T_max == 5.0
    assert isinstance(c.servo, LoadServo)
    np.testing.assert_allclose(c.resolution, Q20, rtol=1e-15)
    d = c.to_dict()
    assert d["servo"]["K_p"] == pytest.approx(LoadServo().K_p)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("torque_sensor_noise_Nm", -0.1),
        ("motor_torque_noise_Nm", math.nan),
        ("T_max", 0.0),
        ("encoder_bits", 0),
        ("torque_sensor_cutoff_Hz", 0.0),
        ("servo", "pid"),
    ],
)
def test_invalid_settings_are_rejected(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=field.split("_Hz")[0].split("_Nm")[0]):
        BenchConfig(**{field: value})


def test_measured_torque_is_the_sensor_model_of_the_true_torque() -> None:
    quiet = BenchConfig(torque_sensor_noise_Nm=0.0)
    tr = run_bench(P, DESIGN, SINE, DURATION, config=quiet)
    expected = LowPass1(quiet.torque_sensor_cutoff_Hz, DESIGN.dt).simulate(tr.T_s)
    np.testing.assert_allclose(tr.extra["T_s_measured"], expected, rtol=0, atol=1e-12)


def test_sensor_noise_has_the_configured_size() -> None:
    cfg = BenchConfig(torque_sensor_noise_Nm=0.02)
    tr = run_bench(P, DESIGN, SINE, DURATION, config=cfg, seed=3)
    lp = LowPass1(cfg.torque_sensor_cutoff_Hz, DESIGN.dt).simulate(tr.T_s)
    std = float(np.std(tr.extra["T_s_measured"] - lp))
    assert std == pytest.approx(0.02, rel=STD_RTOL)


def test_motor_noise_is_added_to_the_delayed_command() -> None:
    cfg = BenchConfig(motor_torque_noise_Nm=0.01)
    tr = run_bench(P, DESIGN, SINE, DURATION, config=cfg, seed=5)
    cmd = tr.extra["T_M_cmd"]
    # One-sample delay: the command of t_{k-1} is applied over [t_k, t_{k+1}).
    applied_noise = tr.T_M[1:] - cmd[:-1]
    assert float(np.std(applied_noise)) == pytest.approx(0.01, rel=STD_RTOL)
    assert abs(float(np.mean(applied_noise))) < 4 * 0.01 / math.sqrt(N)


def test_without_noise_the_applied_torque_is_the_command_one_sample_late() -> None:
    cfg = BenchConfig(motor_torque_noise_Nm=0.0, torque_sensor_noise_Nm=0.0)
    tr = run_bench(P, DESIGN, SINE, DURATION, config=cfg)
    assert tr.T_M[0] == 0.0
    np.testing.assert_array_equal(tr.T_M[1:], tr.extra["T_M_cmd"][:-1])


def test_same_seed_same_run_other_seed_other_noise() -> None:
    a = run_bench(P, DESIGN, SINE, DURATION, seed=7)
    b = run_bench(P, DESIGN, SINE, DURATION, seed=7)
    c = run_bench(P, DESIGN, SINE, DURATION, seed=8)
    np.testing.assert_array_equal(a.T_s, b.T_s)
    np.testing.assert_array_equal(a.extra["T_s_measured"], b.extra["T_s_measured"])
    assert not np.array_equal(a.extra["T_s_measured"], c.extra["T_s_measured"])


def test_bench_equals_simulate_with_the_same_ingredients() -> None:
    """run_bench adds only the sensor: the loop is simulate() with the bench's options.

    The controller measures the bench's 20-bit angles with its own velocity estimator.
    """
    cfg = BenchConfig(motor_torque_noise_Nm=0.0)
    tr = run_bench(P, DESIGN, SINE, DURATION, config=cfg)
    ref = simulate(
        P,
        DESIGN.replace(T_max=cfg.T_max),
        SINE,
        DURATION,
        servo=cfg.servo,
        sensors=DESIGN.sensors(cfg.encoder_bits),
        delay=True,
    )
    np.testing.assert_array_equal(tr.T_s, ref.T_s)
    np.testing.assert_array_equal(tr.T_M, ref.T_M)


def test_torque_limit_bounds_the_command() -> None:
    cfg = BenchConfig(T_max=0.8, motor_torque_noise_Nm=0.0)
    tr = run_bench(P, DESIGN, 2.0 * SINE, DURATION, config=cfg)
    assert np.max(np.abs(tr.extra["T_M_cmd"])) <= 0.8 + 1e-12
    assert np.max(np.abs(tr.extra["T_M_cmd"])) == pytest.approx(0.8)  # the limit is reached


def test_design_limit_below_the_bench_limit_is_kept() -> None:
    cfg = BenchConfig(motor_torque_noise_Nm=0.0)
    tr = run_bench(P, DESIGN.replace(T_max=0.5), 2.0 * SINE, DURATION, config=cfg)
    assert np.max(np.abs(tr.extra["T_M_cmd"])) <= 0.5 + 1e-12


def test_load_servo_is_on_by_default_and_can_be_removed() -> None:
    on = run_bench(P, DESIGN, SINE, DURATION)
    off = run_bench(P, DESIGN, SINE, DURATION, config=BenchConfig(servo=None))
    assert np.max(np.abs(on.T_Lm)) > 0.1
    assert np.all(off.T_Lm == 0.0)
    # Held by the servo, the load moves far less than when free.
    assert np.max(np.abs(on.theta_L)) < 0.5 * np.max(np.abs(off.theta_L))


def test_controller_sees_quantized_angles() -> None:
    """Coarser encoders change the run: the velocities are computed from the counts."""
    fine = run_bench(P, DESIGN, SINE, DURATION, config=BenchConfig(motor_torque_noise_Nm=0.0))
    coarse_cfg = replace(BenchConfig(motor_torque_noise_Nm=0.0), encoder_bits=12)
    coarse = run_bench(P, DESIGN, SINE, DURATION, config=coarse_cfg)
    assert not np.array_equal(fine.T_M, coarse.T_M)


def test_bad_config_type_is_rejected() -> None:
    with pytest.raises(ParameterError, match="BenchConfig"):
        run_bench(P, DESIGN, SINE, DURATION, config={"T_max": 3.0})  # type: ignore[arg-type]
