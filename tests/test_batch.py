"""Tests of twoinertia.batch: each batched run equals its single run bit for bit.

Reference values: the single-run engine (`twoinertia.engine.simulate`,
`twoinertia.bench.run_bench`) and the case metrics of `twoinertia.scenarios.base`
(`sine_metrics`, `step_metrics`, `disturbance_metrics`) computed from the single
run's `Trace`. Equality is exact (``==`` / ``np.array_equal``): the batch calls
the engine's compiled loop and the metric kernels themselves.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from twoinertia.batch import STATUS, MetricSpec, Run, Signal, run_batch
from twoinertia.bench import BenchConfig, run_bench
from twoinertia.engine import LoadServo, simulate
from twoinertia.errors import ParameterError, SimulationError
from twoinertia.params import PlantParams
from twoinertia.scenarios import base

P = PlantParams()
SINE = MetricSpec(
    "sine",
    reversal_window_s=base.REVERSAL_WINDOW_S,
    reversal_half_window_s=base.REVERSAL_HALF_WINDOW_S,
    stuck_band_Nm=base.STUCK_BAND_NM,
    stuck_window_s=base.STUCK_WINDOW_S,
)
T_STEP = 0.05
STEP = MetricSpec(
    "step",
    t_step_s=T_STEP,
    transient_window_s=base.TRANSIENT_WINDOW_S,
    vibration_delay_s=base.VIBRATION_DELAY_S,
)
T_DIST = 0.3
DIST = MetricSpec("disturbance", t_dist_s=T_DIST, final_window_s=base.FINAL_WINDOW_S)
PLANT_COLS = ("theta_M", "theta_L", "omega_M", "omega_L", "T_s", "T_M", "T_Lm", "d_L")


@pytest.fixture(scope="module")
def design():
    return base.base_design(P)


def _same_trace(single, batched) -> None:
    for col in PLANT_COLS:
        assert np.array_equal(getattr(single, col), getattr(batched, col)), col
    for name, values in batched.extra.items():
        assert np.array_equal(single.extra[name], values), name
    assert single.events == batched.events


def _sine(duration: float, dt: float) -> np.ndarray:
    return np.sin(2 * np.pi * 2.0 * base.time_vector(duration, dt))


def test_ideal_sine_runs_equal_single_runs(design) -> None:
    """Plant, nominal model and design settings vary run to run (ideal Section IV loop)."""
    shape = _sine(1.0, design.dt)
    ideal = base.ideal_design(P, design)
    variants = [
        (P, ideal.replace(compensation="inverse_dead_zone"), 1.0),
        (P.replace(eps=0.0), ideal, 0.5),
        (P.replace(eps=9e-3, K=70.0), ideal.replace(compensation="sigmoid", K_sig=0.02), 1.0),
        (P.replace(J_L=2e-3, D_L=5e-3), ideal.replace(nominal=P.replace(J_L=1.5e-3)), 2.0),
        (P.replace(c_contact=0.05), ideal.replace(f_torque_Hz=12.0, torque_zeta=0.7), -1.0),
        (P, ideal.replace(mode="ltc", f_ldob_Hz=20.0, f_pd_Hz=10.0), 1.0),
    ]
    runs = [Run(plant, d, Signal(shape, a)) for plant, d, a in variants]
    res = run_batch(runs, 1.0, SINE, servo=LoadServo(), keep_traces=True, block=4)
    assert res.traces is not None
    for i, r in enumerate(runs):
        single = simulate(r.plant, r.design, r.T_ref.values(), 1.0, servo=LoadServo())
        _same_trace(single, res.traces[i])
        expected = base.sine_metrics(single)
        assert {k: res.metrics[k][i] for k in expected} == expected
        assert STATUS[res.status[i]] == "ok" and res.step[i] == shape.size


def test_bench_runs_equal_run_bench_with_their_seeds(design) -> None:
    """On the bench: torque limit, encoders, the design's velocity estimator, noise per seed."""
    dt = design.dt
    shape = base.step_reference(base.time_vector(0.4, dt), dt, 1.0, T_STEP, base.STEP_CUTOFF_HZ)
    runs = [
        Run(P.replace(eps=0.0), design, Signal(shape, 1.0), seed=0),
        Run(P.replace(eps=0.0), design.replace(f_torque_Hz=10.0), Signal(shape, 0.5), seed=7),
        Run(P, design.replace(f_pd_Hz=10.0), Signal(shape, 2.0), seed=3),
    ]
    res = run_batch(runs, 0.4, STEP, bench=BenchConfig(), keep_traces=True)
    assert res.traces is not None
    for i, r in enumerate(runs):
        single = run_bench(r.plant, r.design, r.T_ref.values(), 0.4, seed=r.seed)
        _same_trace(single, res.traces[i])
        expected = base.step_metrics(single, T_STEP, r.T_ref.scale)
        assert {k: res.metrics[k][i] for k in expected} == expected
    # Different seeds give different noise: the check above could fail on a seed mix-up.
    assert not np.array_equal(res.traces[0].T_M, res.traces[1].T_M)


def test_disturbance_metrics_equal_and_traces_optional(design) -> None:
    dt = design.dt
    t = base.time_vector(0.6, dt)
    ref = base.step_reference(t, dt, 1.0, T_STEP, base.STEP_CUTOFF_HZ)
    dist = np.where(t >= T_DIST - 1e-12, 1.0, 0.0)
    runs = [
        Run(P.replace(eps=0.0), design.replace(mode=m), Signal(ref, 1.0), Signal(dist, a))
        for m, a in (("jtc", 0.5), ("ltc", 0.5), ("ltc", -0.25))
    ]
    kept = run_batch(runs, 0.6, DIST, servo=LoadServo(), keep_traces=True)
    lean = run_batch(runs, 0.6, DIST, servo=LoadServo())
    assert lean.traces is None
    for i, r in enumerate(runs):
        single = simulate(
            r.plant, r.design, r.T_ref.values(), 0.6, servo=LoadServo(), d_L=r.d_L.values()
        )
        expected = base.disturbance_metrics(single, T_DIST)
        assert {k: lean.metrics[k][i] for k in expected} == expected
        assert {k: kept.metrics[k][i] for k in expected} == expected


def test_unstable_runs_have_a_status_and_nan_metrics(design) -> None:
    """A loop that overflows, one that grows past the bound, and a stable one."""
    shape = _sine(0.5, design.dt)
    overflow = design.replace(f_torque_Hz=200.0, f_ldob_Hz=200.0, mode="ltc")
    grows = design.replace(f_vel_Hz=900.0, f_dob_Hz=900.0)
    runs = [Run(P, d, Signal(shape, 1.0)) for d in (overflow, grows, design)]
    res = run_batch(runs, 0.5, SINE, servo=LoadServo(), keep_traces=True)
    assert res.status_names == ["non_finite_state", "diverged", "ok"]
    for i in (0, 1):
        assert all(math.isnan(v[i]) for v in res.metrics.values())
        assert 0 < res.step[i] < shape.size
        assert res.t_fail[i] == res.step[i] * design.dt
    assert all(math.isfinite(v[2]) for v in res.metrics.values())
    assert math.isnan(res.t_fail[2])
    # The single run of the first stops with the engine's error at the same step.
    with pytest.raises(SimulationError, match=f"step {res.step[0]} "):
        simulate(P, overflow, shape, 0.5, servo=LoadServo())
    # The second runs to the end in the engine; the bound is first crossed where recorded.
    single = simulate(P, grows, shape, 0.5, servo=LoadServo())
    over = np.flatnonzero(np.abs(single.T_s) > SINE.diverged_Nm)
    assert over[0] == res.step[1]


def test_bad_batches_raise_one_line_errors(design) -> None:
    shape = _sine(0.5, design.dt)
    ok = Run(P, design, Signal(shape))
    with pytest.raises(ParameterError, match="runs is empty"):
        run_batch([], 0.5, SINE)
    with pytest.raises(ParameterError, match="dt"):
        run_batch([ok, Run(P, design.replace(dt=2.5e-4), Signal(shape))], 0.5, SINE)
    with pytest.raises(ParameterError, match="T_ref.shape must be 1000 finite samples"):
        run_batch([Run(P, design, Signal(shape[:-1]))], 0.5, SINE)
    with pytest.raises(ParameterError, match="stuck_band_Nm"):
        MetricSpec("sine", reversal_window_s=0.05, reversal_half_window_s=0.02)
    with pytest.raises(ParameterError, match="metric kind"):
        MetricSpec("ramp")
    with pytest.raises(ParameterError, match="Run"):
        run_batch([ok, "run"], 0.5, SINE)  # type: ignore[list-item]
