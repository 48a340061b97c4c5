"""Tests for twoinertia.blocks: responses against python-control/scipy, saturation, anti-windup."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import control
import numba
import numpy as np
import pytest
from scipy import signal

from twoinertia.blocks import (
    PI,
    PID,
    DiscreteTF,
    LowPass1,
    LowPass2,
    PGain,
    PseudoDifferential,
    pi_step,
    pid_step,
    tf2_step,
)
from twoinertia.params import ParameterError

DT = 5.0e-4  # 2 kHz, paper Section V
N = 400
RTOL = 1e-10
ATOL = 1e-12

TF_BLOCKS = [
    LowPass1(50.0, DT),
    LowPass2(120.0, DT),
    LowPass2(30.0, DT, zeta=0.2),
    PseudoDifferential(DT, cutoff_Hz=10.0),
    PseudoDifferential(DT, tau_p=1e-3),
    DiscreteTF((1.0, 3.0, 2.0e4), (2.0, 40.0, 1.0e5), DT, prewarp_Hz=70.0),
    DiscreteTF((5.0,), (1.0, 0.0), DT),
]
TF_IDS = [repr(b) for b in TF_BLOCKS]


def _inputs() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(12345)
    impulse = np.zeros(N)
    impulse[0] = 1.0
    return {"impulse": impulse, "step": np.ones(N), "noise": rng.standard_normal(N)}


def _forced(sys: control.TransferFunction, u: np.ndarray) -> np.ndarray:
    t = np.arange(u.size) * DT
    return control.forced_response(sys, T=t, U=u).outputs


@pytest.mark.parametrize("block", TF_BLOCKS, ids=TF_IDS)
@pytest.mark.parametrize("kind", ["impulse", "step", "noise"])
def test_tf2_block_matches_lfilter_and_python_control(block, kind):
    u = _inputs()[kind]
    y = block.simulate(u)
    b, a = block.coef[:3], np.concatenate(([1.0], block.coef[3:]))
    scale = 1.0 + np.max(np.abs(y))
    np.testing.assert_allclose(y, signal.lfilter(b, a, u), rtol=RTOL, atol=ATOL * scale)
    np.testing.assert_allclose(y, _forced(block.to_control(), u), rtol=1e-9, atol=1e-9 * scale)


@pytest.mark.parametrize("block", TF_BLOCKS, ids=TF_IDS)
def test_step_api_equals_simulate(block):
    u = _inputs()["noise"][:50]
    state = block.initial_state()
    np.testing.assert_array_equal([block.step(state, uk) for uk in u], block.simulate(u))


@pytest.mark.parametrize("block", [LowPass1(50.0, DT), LowPass2(200.0, DT)])
def test_lowpass_unit_dc_and_half_power_at_warped_cutoff(block):
    sys = block.to_control()
    np.testing.assert_allclose(sys(1.0), 1.0, rtol=1e-12)
    # Tustin maps the analog w to (2/dt) atan(w dt/2); the -3 dB point of 1/(s/w+1) and of
    # the Butterworth LowPass2 lands exactly there.
    w = 2 * math.pi * block.cutoff_Hz
    w_d = 2.0 / DT * math.atan(w * DT / 2.0)
    np.testing.assert_allclose(abs(sys(np.exp(1j * w_d * DT))), 1 / math.sqrt(2), rtol=1e-12)


def test_pseudo_differential_differentiates_a_ramp():
    pd = PseudoDifferential(DT, cutoff_Hz=10.0)
    slope = 3.0  # [unit/s]
    y = pd.simulate(slope * DT * np.arange(4000))
    np.testing.assert_allclose(y[-1], slope, rtol=1e-6)  # transient e^{-2 s/tau_p} is gone
    np.testing.assert_allclose(pd.tau_p, 1.0 / (2 * math.pi * 10.0), rtol=1e-15)
    np.testing.assert_array_equal(pd.coef, PseudoDifferential(DT, tau_p=pd.tau_p).coef)


def test_pgain():
    g = PGain(2.5)
    np.testing.assert_array_equal(g.simulate([1.0, -2.0]), [2.5, -5.0])
    assert g.step(g.initial_state(), 4.0) == 10.0
    np.testing.assert_array_equal(_forced(g.to_control(DT), np.array([1.0, -2.0])), [2.5, -5.0])


def _tustin_control(num, den) -> control.TransferFunction:
    return control.sample_system(control.tf(num, den), DT, method="tustin")


def test_pi_without_limits_is_tustin_of_kp_plus_ki_over_s():
    e = _inputs()["noise"]
    pi = PI(K_p=2.0, K_i=300.0, dt=DT)
    ref = _forced(_tustin_control([2.0, 300.0], [1.0, 0.0]), e)
    np.testing.assert_allclose(pi.simulate(e), ref, rtol=RTOL, atol=1e-9)
    np.testing.assert_allclose(pi.simulate(e), _forced(pi.to_control(), e), rtol=RTOL, atol=1e-9)


def test_pid_without_limits_is_tustin_of_parallel_pid():
    e = _inputs()["noise"]
    K_p, K_i, K_d, tau_d = 2.0, 300.0, 0.01, 2.0e-3
    pid = PID(K_p, K_i, K_d, DT, tau_d=tau_d)
    ref_c = control.tf([K_p], [1]) + control.tf([K_i], [1, 0]) + control.tf([K_d, 0], [tau_d, 1])
    ref = _forced(control.sample_system(ref_c, DT, method="tustin"), e)
    scale = np.max(np.abs(ref))
    np.testing.assert_allclose(pid.simulate(e), ref, rtol=1e-9, atol=1e-9 * scale)
    np.testing.assert_allclose(pid.simulate(e), _forced(pid.to_control(), e), atol=1e-9 * scale)


def test_pid_default_derivative_filter_is_four_samples():
    assert PID(1.0, 0.0, 0.01, DT).tau_d == 4 * DT


@pytest.mark.parametrize(
    "block", [PI(5.0, 2000.0, DT, -1.0, 0.5), PID(5.0, 2000.0, 0.05, DT, u_min=-1.0, u_max=0.5)]
)
def test_output_respects_limits(block):
    e = 3.0 * _inputs()["noise"]
    u = block.simulate(e)
    assert u.min() == -1.0
    assert u.max() == 0.5
    assert np.all((u >= -1.0) & (u <= 0.5))


@pytest.mark.parametrize("make", [PI, lambda *a, **k: PID(*a[:2], 1e-4, *a[2:], **k)])
def test_anti_windup_leaves_limit_promptly(make):
    """After 1 s at the limit the output leaves it within 2 samples of the error reversal."""
    K_p, K_i, u_max = 0.5, 200.0, 1.0
    n_sat, n_rev = 2000, 600
    e = np.concatenate((np.full(n_sat, 4.0), np.full(n_rev, -0.5)))
    u = make(K_p, K_i, DT, u_min=-u_max, u_max=u_max).simulate(e)
    naive = np.clip(
        make(K_p, K_i, DT).simulate(e), -u_max, u_max
    )  # clamped output, free integrator
    assert np.all(u[n_sat - 10 : n_sat] == u_max)
    assert np.all(u[n_sat + 2 :] < u_max)
    # The naive integrator wound up to ~K_i*4*1 s = 800 and stays saturated for ~8 s.
    assert np.all(naive[n_sat:] == u_max)


@pytest.mark.parametrize("block", [PI(1.0, 100.0, DT), PID(1.0, 100.0, 1e-3, DT)])
def test_freeze_blocks_integration_in_the_saturated_direction_only(block):
    state = block.initial_state()
    block.step(state, 1.0)
    i0 = state[0]
    for _ in range(5):
        block.step(state, 1.0, freeze=+1)
    assert state[0] == i0  # positive increments dropped while the downstream is at its max
    for _ in range(2):  # the Tustin increment (e_k + e_{k-1}) is 0 at the reversal itself
        block.step(state, -1.0, freeze=+1)
    assert state[0] < i0  # integrating out of the limit is allowed
    i1 = state[0]
    for _ in range(5):
        block.step(state, -1.0, freeze=-1)
    assert state[0] == i1
    for _ in range(2):
        block.step(state, 1.0, freeze=-1)
    assert state[0] > i1
    # simulate() with a per-sample freeze: a frozen positive error keeps I at 0, as if K_i = 0.
    e = np.ones(10)
    no_integral = dataclasses.replace(block, K_i=0.0).simulate(e)
    np.testing.assert_array_equal(block.simulate(e, freeze=np.ones(10, dtype=int)), no_integral)
    assert np.all(block.simulate(e) > no_integral + 1e-3)


def test_kernels_callable_from_compiled_code():
    @numba.njit
    def loop(c_lp, c_pi, c_pid, e):
        s_lp, s_pi, s_pid = np.zeros(2), np.zeros(2), np.zeros(4)
        out = np.empty((e.size, 3))
        for k in range(e.size):
            out[k, 0] = tf2_step(c_lp, s_lp, e[k])
            out[k, 1] = pi_step(c_pi, s_pi, e[k], 0)
            out[k, 2] = pid_step(c_pid, s_pid, e[k], 0)
        return out

    lp, pi, pid = LowPass1(50.0, DT), PI(1.0, 10.0, DT, -0.5, 0.5), PID(1.0, 10.0, 1e-3, DT)
    e = _inputs()["noise"][:100]
    out = loop(lp.coef, pi.coef, pid.coef, e)
    np.testing.assert_array_equal(out[:, 0], lp.simulate(e))
    np.testing.assert_array_equal(out[:, 1], pi.simulate(e))
    np.testing.assert_array_equal(out[:, 2], pid.simulate(e))


def test_designs_are_immutable_and_hashable():
    lp = LowPass1(50.0, DT)
    with pytest.raises(dataclasses.FrozenInstanceError):
        lp.cutoff_Hz = 60.0
    with pytest.raises(ValueError, match="read-only"):
        lp.coef[0] = 1.0
    assert lp == LowPass1(50.0, DT)
    assert hash(lp) == hash(LowPass1(50.0, DT))
    np.testing.assert_array_equal(
        dataclasses.replace(lp, cutoff_Hz=60.0).coef, LowPass1(60, DT).coef
    )


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: LowPass1(-10.0, DT), "cutoff_Hz"),
        (lambda: LowPass1(1000.0, DT), "cutoff_Hz.*Nyquist"),
        (lambda: LowPass1(50.0, 0.0), "dt"),
        (lambda: LowPass2(50.0, DT, zeta=0.0), "zeta"),
        (lambda: LowPass2(np.nan, DT), "cutoff_Hz"),
        (lambda: PseudoDifferential(DT), "exactly one"),
        (lambda: PseudoDifferential(DT, cutoff_Hz=10.0, tau_p=1.0), "exactly one"),
        (lambda: PseudoDifferential(DT, tau_p=DT / 4), "tau_p"),
        (lambda: PseudoDifferential(DT, cutoff_Hz=2000.0), "cutoff_Hz"),
        (lambda: DiscreteTF((1.0, 0.0), (1.0,), DT), "improper"),
        (lambda: PGain(np.nan), "K_p"),
        (lambda: PI(np.nan, 1.0, DT), "K_p"),
        (lambda: PI(1.0, np.inf, DT), "K_i"),
        (lambda: PI(1.0, -1.0, DT), "K_i"),
        (lambda: PI(1.0, 1.0, DT, u_min=1.0, u_max=1.0), "u_min < u_max"),
        (lambda: PI(1.0, 1.0, DT, u_min=np.nan), "u_min < u_max"),
        (lambda: PID(1.0, 1.0, np.nan, DT), "K_d"),
        (lambda: PID(1.0, 1.0, 1.0, DT, tau_d=DT / 10), "tau_d"),
        (lambda: PID(1.0, 1.0, 1.0, DT, u_min=2.0, u_max=-2.0), "u_min < u_max"),
    ],
)
def test_bad_designs_rejected_naming_the_field(make, match):
    with pytest.raises(ParameterError, match=match):
        make()


def test_wrong_state_rejected():
    with pytest.raises(ParameterError, match="state"):
        LowPass1(50.0, DT).step(np.zeros(1), 1.0)
    with pytest.raises(ParameterError, match="state"):
        PID(1.0, 1.0, 1.0, DT).step(np.zeros(2), 1.0)
    with pytest.raises(ParameterError, match="state"):
        PI(1.0, 1.0, DT).step(np.zeros(2, dtype=np.int64), 1.0)


_FRESH = """
import numpy as np
from twoinertia import blocks as b
lp = b.LowPass1(50.0, 5e-4)
lp.step(lp.initial_state(), 1.0)
b.PI(1.0, 1.0, 5e-4, -1.0, 1.0).simulate(np.ones(3))
b.PID(1.0, 1.0, 1e-3, 5e-4).simulate(np.ones(3))
b.PGain(1.0).simulate(np.ones(3))
kernels = (b.tf2_step, b.p_step, b.pi_step, b.pid_step)
print(min(sum(k.stats.cache_hits.values()) + sum(k.stats.cache_misses.values()) for k in kernels),
      min(sum(k.stats.cache_hits.values()) for k in kernels))
"""


def test_numba_cache_loads_in_a_fresh_process():
    runs = [
        subprocess.run(
            [sys.executable, "-W", "error", "-c", _FRESH],
            capture_output=True,
            text=True,
            check=True,
        )
        for _ in range(2)
    ]
    for r in runs:
        assert r.stderr == ""
    seen, hits = map(int, runs[1].stdout.split())
    assert seen >= 1  # every kernel went through the cache machinery
    assert hits >= 1  # and the second process loaded every kernel from the cache


@pytest.mark.parametrize(
    "block",
    [
        LowPass1(50.0, 5e-4),
        LowPass2(120.0, 5e-4, zeta=0.3),
        PseudoDifferential(5e-4, cutoff_Hz=10.0),
        DiscreteTF((1.05e-3, 1e-2), (1.0 / (2 * np.pi * 500.0), 1.0), 5e-4),
    ],
    ids=["lp1", "lp2", "pd", "tf"],
)
def test_whole_signal_filtering_equals_the_per_sample_kernel_bit_for_bit(block) -> None:
    """simulate() is scipy.signal.lfilter on the block's coefficients; step() is tf2_step.

    Both evaluate direct form II transposed with the same order of operations,
    so the results must be identical, not merely close.
    """
    u = np.random.default_rng(7).standard_normal(5000) * 10.0 ** np.linspace(-3, 3, 5000)
    state = block.initial_state()
    per_sample = np.array([block.step(state, uk) for uk in u])
    np.testing.assert_array_equal(block.simulate(u), per_sample)


# --------------------------------------------------------------------------- prewarping

PREWARP_DT = 5e-4


def _gain(block, f_Hz: float) -> float:
    return float(abs(block.to_control()(np.exp(2j * math.pi * f_Hz * PREWARP_DT))))


def test_prewarped_low_pass_is_minus_3_dB_at_its_cutoff() -> None:
    """Reference: the continuous 1/(s/w + 1), |H(j w)| = 1/sqrt(2).

    Without prewarping Tustin moves the -3 dB point of a 400 Hz filter at 2 kHz to
    atan(pi f dt)/(pi dt) = 357 Hz (the issue's "effectively 357 Hz").
    """
    f = 400.0
    assert _gain(LowPass1(f, PREWARP_DT, prewarp=True), f) == pytest.approx(2**-0.5, rel=1e-12)
    f_eff = math.atan(math.pi * f * PREWARP_DT) / (math.pi * PREWARP_DT)
    assert f_eff == pytest.approx(357.1, abs=0.1)
    assert _gain(LowPass1(f, PREWARP_DT), f_eff) == pytest.approx(2**-0.5, rel=1e-12)


def test_prewarping_the_corner_keeps_the_model_s_low_frequency_gain() -> None:
    """Q (J s + D) with Q prewarped at 400 Hz: the corner moves, J s stays exact below it.

    Reference: the continuous J 2 pi f at 1 Hz (Q = 1 there to 1e-5). Prewarping the whole
    product instead (scipy's bilinear with fs scaled) would scale J by
    w dt/2 / tan(w dt/2) = 0.865.
    """
    from twoinertia.blocks import LowPassedModel

    J, f = 1.05e-3, 400.0
    for prewarp in (False, True):
        m = LowPassedModel(J, 0.0, f, PREWARP_DT, prewarp)
        assert _gain(m, 1.0) == pytest.approx(J * 2 * math.pi * 1.0, rel=1e-5)
    whole = DiscreteTF((J, 0.0), (1.0 / (2 * math.pi * f), 1.0), PREWARP_DT, prewarp_Hz=f)
    w = 2 * math.pi * f
    ratio = (w * PREWARP_DT / 2) / math.tan(w * PREWARP_DT / 2)
    assert _gain(whole, 1.0) / (J * 2 * math.pi) == pytest.approx(ratio, rel=1e-4)
    assert ratio == pytest.approx(0.865, abs=1e-3)
    # At the corner: |Q| = 1/sqrt(2) (prewarped) times the plain Tustin derivative's gain
    # there, (2/dt) tan(w dt/2) (the model keeps the plain map at every frequency).
    m = LowPassedModel(J, 0.0, f, PREWARP_DT, prewarp=True)
    s_gain = 2.0 / PREWARP_DT * math.tan(w * PREWARP_DT / 2)
    assert _gain(m, f) == pytest.approx(J * s_gain * 2**-0.5, rel=1e-12)


def test_the_design_prewarps_the_corners_above_its_threshold() -> None:
    from twoinertia.controller import ControllerDesign

    d = ControllerDesign(f_vel_Hz=200.0, f_dob_Hz=400.0)  # default prewarp_above_Hz = 100
    assert d.blocks["DOB"].prewarp and d.blocks["Q_FF"].prewarp
    assert not d.blocks["RFOB"].prewarp and not d.blocks["PD"].prewarp
    off = d.replace(prewarp_above_Hz=None)
    assert not off.blocks["DOB"].prewarp
    assert not np.array_equal(off.coef, d.coef)
