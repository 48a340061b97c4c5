"""Tests of `twoinertia.supervisor`: its thresholds, the safe stop, and the real-time API.

References: the thresholds as the module docstring derives them, written out
here from the settings and the Table I nominal model (closed forms, not the
packed coefficients); the safe-stop profile as documented (hold ``N_hold``
samples, then ``T_hold (1 - j / N_ramp)``, then 0); the simulated closed loop
(`twoinertia.engine.simulate`), whose recorded commands the real-time
controller must reproduce bit for bit on the same readings.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DT, TABLE_I
from twoinertia.controller import ControllerDesign
from twoinertia.engine import LoadServo, simulate
from twoinertia.params import ParameterError
from twoinertia.realtime import RealTimeController
from twoinertia.sensors import quantize_angles
from twoinertia.supervisor import FaultCode, Supervisor, check_inputs, describe

SUP = Supervisor()
Q = SUP.resolution
KAPPA, M, T_F = SUP.model_error, SUP.count_margin, SUP.friction_Nm
J_N, K_N, D_N = TABLE_I.J_M, TABLE_I.K, TABLE_I.D_M
# A hand-set bench design (no design search: fast), torque limit of the bench.
DESIGN = ControllerDesign(
    nominal=TABLE_I, f_vel_Hz=70.0, f_dob_Hz=140.0, f_ldob_Hz=15.0, delay=True, T_max=5.0
)
N = 1200  # 0.6 s
K0 = 600  # the fault sample (0.3 s)
N_HOLD, N_RAMP = SUP.samples(DT)


def _checks(thetas: list[tuple[float, float]], T_last: float) -> list[int]:
    """`check_inputs` on a sequence of (theta_M, theta_L) readings with one applied torque."""
    c, s = SUP.coefficients(DT, TABLE_I), np.zeros(Supervisor.N_STATE)
    return [
        int(check_inputs(c, s, np.array([a, b, 0.0, 0.0]), 0.0, 0.0, 1.0, T_last))
        for a, b in thetas
    ]


def _expected_stop(T_hold: float, n: int) -> np.ndarray:
    """The documented safe stop, ``n`` samples from the latch."""
    j = np.arange(n)
    ramp = T_hold * np.maximum(0.0, 1.0 - (j - N_HOLD + 1.0) / N_RAMP)
    return np.where(j < N_HOLD, T_hold, ramp)


def test_hold_and_ramp_lengths_are_the_settings_in_samples() -> None:
    assert (N_HOLD, N_RAMP) == (20, 100)  # 10 ms and 50 ms at 2 kHz
    assert Supervisor(hold_s=1e-5, ramp_s=1e-5).samples(DT) == (1, 1)  # at least one each


def test_overspeed_threshold_is_the_speed_limit_plus_a_count_per_margin() -> None:
    """Load side (no model bound there): ``omega_max dt + (1 + m) q`` per sample."""
    step = SUP.omega_max * DT + (1 + M) * Q
    below = _checks([(0.0, k * step * (1 - 1e-9)) for k in range(4)], 0.0)
    above = _checks([(0.0, k * step * (1 + 1e-9)) for k in range(2)], 0.0)
    assert below == [0, 0, 0, 0]
    assert above == [0, FaultCode.THETA_L_OVERSPEED]


def _jump_bound(n: int) -> float:
    """The docstring's bound on the motor's second difference at rest (T = 0), after a
    jump of ``n`` counts (torsion reading n q, increment n q)."""
    a = DT**2 / ((1 - KAPPA) * J_N)
    return a * ((1 + KAPPA) * (K_N * (n * Q + Q) + D_N * n * Q / DT) + T_F) + (2 + M) * Q


def test_motor_jump_threshold_is_the_model_bound_on_the_second_difference() -> None:
    n_star = next(n for n in range(1, 10**6) if n * Q > _jump_bound(n))
    assert 5 < n_star < 100  # a few tens of counts at rest
    rest = [(0.0, 0.0)] * 3
    assert _checks([*rest, ((n_star - 1) * Q, 0.0)], 0.0) == [0, 0, 0, 0]
    assert _checks([*rest, (n_star * Q, 0.0)], 0.0) == [0, 0, 0, FaultCode.THETA_M_JUMP]


def _stuck_sample(T: float) -> int:
    """First sample flagged stuck with the motor reading frozen at 0, theta_L = 0 and the
    applied torque T: the push F = (1 - kappa) T - (1 + kappa) K_n q - T_f over n periods
    gives F floor(n/2)^2 dt^2 / ((1 + kappa) J_n) >= (2 + m) q (docstring)."""
    F = (1 - KAPPA) * T - (1 + KAPPA) * K_N * Q - T_F
    limit = (2 + M) * Q * (1 + KAPPA) * J_N / DT**2
    return next(n for n in range(1, 10**6) if F * (n // 2) ** 2 >= limit)


@pytest.mark.parametrize("T", [0.21, 0.3, -0.25, 2.0])
def test_stuck_motor_is_flagged_when_the_model_guarantees_motion(T: float) -> None:
    n = _stuck_sample(abs(T))
    codes = _checks([(0.0, 0.0)] * (n + 1), T)
    assert codes[:n] == [0] * n
    assert codes[n] == FaultCode.THETA_M_STUCK


def test_no_stuck_alarm_without_a_guaranteed_push_or_with_alternating_pushes() -> None:
    assert set(_checks([(0.0, 0.0)] * 2000, 0.2)) == {0}  # F < 0: friction may hold it
    # The shaft can hold the motor: torsion 1.5 T / K_n with T = 1 N m.
    assert set(_checks([(1.5 / K_N, 0.0)] * 2000, 1.0)) == {0}
    c, s = SUP.coefficients(DT, TABLE_I), np.zeros(Supervisor.N_STATE)
    y = np.zeros(4)
    codes = [int(check_inputs(c, s, y, 0.0, 0.0, 1.0, (-1.0) ** k)) for k in range(2000)]
    assert set(codes) == {0}  # the push changes sign every period: no window


@pytest.mark.parametrize(
    ("y", "T_ref", "T_Lm", "valid", "code"),
    [
        ((math.nan, 0.0, 0.0, 0.0), 0.0, 0.0, 1.0, FaultCode.THETA_M_NONFINITE),
        ((0.0, math.inf, 0.0, 0.0), 0.0, 0.0, 1.0, FaultCode.THETA_L_NONFINITE),
        ((0.0, 0.0, -math.inf, 0.0), 0.0, 0.0, 1.0, FaultCode.OMEGA_NONFINITE),
        ((0.0, 0.0, 0.0, 0.0), math.nan, 0.0, 1.0, FaultCode.REFERENCE_NONFINITE),
        ((0.0, 0.0, 0.0, 0.0), 0.0, math.inf, 1.0, FaultCode.REFERENCE_NONFINITE),
        ((0.0, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0, FaultCode.DROPPED),
        ((math.nan, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0, FaultCode.DROPPED | FaultCode.THETA_M_NONFINITE),
    ],
)
def test_each_non_finite_input_and_a_dropped_sample_have_their_bit(y, T_ref, T_Lm, valid, code):
    c, s = SUP.coefficients(DT, TABLE_I), np.zeros(Supervisor.N_STATE)
    assert check_inputs(c, s, np.array(y), T_ref, T_Lm, valid, 0.0) == code


def test_describe_names_every_bit() -> None:
    text = describe(FaultCode.THETA_M_JUMP | FaultCode.DROPPED)
    assert "THETA_M_JUMP" in text and "DROPPED" in text and describe(0) == ""


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("omega_max", 0.0),
        ("encoder_bits", 0),
        ("encoder_bits", 20.0),
        ("count_margin", -1),
        ("model_error", 1.0),
        ("friction_Nm", -0.1),
        ("hold_s", 0.0),
        ("ramp_s", math.nan),
        ("enabled", 1),
    ],
)
def test_bad_settings_name_the_field(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=field):
        Supervisor(**{field: value})


def test_a_design_needs_a_supervisor_object() -> None:
    with pytest.raises(ParameterError, match="Supervisor"):
        DESIGN.replace(supervisor="strict")


# --------------------------------------------------------------------------- real-time API


@pytest.fixture(scope="module")
def run() -> tuple[np.ndarray, ...]:
    """A bench-like closed loop (20-bit readings, delay, servo): readings, ref, T_Lm, commands."""
    t = np.arange(N) * DT
    ref = np.sin(2.0 * np.pi * 2.0 * t)
    tr = simulate(TABLE_I, DESIGN, ref, N * DT, servo=LoadServo(), sensors=DESIGN.sensors(20))
    th_M, th_L = quantize_angles(tr.theta_M, 20), quantize_angles(tr.theta_L, 20)
    return th_M, th_L, ref, tr.T_Lm, tr.extra["T_M_cmd"]


def _replay(rt: RealTimeController, th_M, th_L, ref, T_Lm, valid=None) -> np.ndarray:
    ok = np.ones(len(ref), bool) if valid is None else valid
    return np.array(
        [rt.step(th_M[k], th_L[k], ref[k], T_Lm[k], valid=bool(ok[k])) for k in range(len(ref))]
    )


def test_realtime_reproduces_the_compiled_loop_and_raises_no_alarm(run) -> None:
    th_M, th_L, ref, T_Lm, cmd = run
    rt = RealTimeController(DESIGN)
    np.testing.assert_array_equal(_replay(rt, th_M, th_L, ref, T_Lm), cmd)
    assert not rt.fault_active and rt.fault_code == 0


def _faulty(kind: str, run) -> tuple[list[np.ndarray], np.ndarray | None, int]:
    """The run's inputs with fault ``kind`` from sample K0, the valid flags, and the latest
    sample by which the fault must be flagged (the stuck motor: when the model says so)."""
    th_M, th_L, ref, T_Lm, _ = (np.array(a, dtype=float) for a in run)
    valid = None
    by = K0
    if kind == "nan_theta_M":
        th_M[K0] = math.nan
    elif kind == "inf_theta_L":
        th_L[K0:] = math.inf
    elif kind == "nan_T_ref":
        ref[K0] = math.nan
    elif kind == "dropped":
        valid = np.ones(N, bool)
        valid[K0] = False
    elif kind == "jump_theta_M":
        th_M[K0:] += 4096 * Q
    elif kind == "jump_theta_L":  # beyond the speed limit: 2**17 counts = 0.79 rad
        th_L[K0:] += 2**17 * Q
    elif kind == "stuck_theta_M":
        th_M[K0:] = th_M[K0]
        by = K0 + 100  # 50 ms
    return [th_M, th_L, ref, T_Lm], valid, by


KINDS = {
    "nan_theta_M": FaultCode.THETA_M_NONFINITE | FaultCode.OMEGA_NONFINITE,
    "inf_theta_L": FaultCode.THETA_L_NONFINITE | FaultCode.OMEGA_NONFINITE,
    "nan_T_ref": FaultCode.REFERENCE_NONFINITE,
    "dropped": FaultCode.DROPPED,
    "jump_theta_M": FaultCode.THETA_M_JUMP,
    "jump_theta_L": FaultCode.THETA_L_OVERSPEED,
    "stuck_theta_M": FaultCode.THETA_M_STUCK,
}


@pytest.mark.parametrize("kind", list(KINDS))
def test_realtime_fault_stops_safely_and_reset_clears_it(kind: str, run) -> None:
    inputs, valid, by = _faulty(kind, run)
    rt = RealTimeController(DESIGN)
    flags, codes, T = [], [], []
    for k in range(N):
        ok = True if valid is None else bool(valid[k])
        T.append(rt.step(*(a[k] for a in inputs), valid=ok))
        flags.append(rt.fault_active)
        codes.append(int(rt.fault_code))
    T_arr = np.array(T)
    assert np.all(np.isfinite(T_arr)) and np.max(np.abs(T_arr)) <= DESIGN.T_max
    k_latch = flags.index(True)
    assert K0 <= k_latch <= by
    assert all(flags[k_latch:]) and set(codes[k_latch:]) == {KINDS[kind]}
    # Before the fault: the fault-free commands; from the latch: hold, ramp, zero.
    np.testing.assert_array_equal(T_arr[:K0], run[4][:K0])
    np.testing.assert_array_equal(T_arr[k_latch:], _expected_stop(T_arr[k_latch - 1], N - k_latch))
    rt.reset()
    assert not rt.fault_active and rt.fault_code == 0
    np.testing.assert_array_equal(_replay(rt, *run[:4]), run[4])  # as new


def test_bare_controller_still_raises_on_a_non_finite_command() -> None:
    rt = RealTimeController(DESIGN.replace(supervisor=Supervisor(enabled=False)))
    rt.step(0.0, 0.0, 0.0)
    with pytest.raises(ParameterError, match="supervisor disabled"):
        rt.step(math.nan, 0.0, 0.0)
