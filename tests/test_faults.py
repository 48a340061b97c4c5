"""Tests of `twoinertia.faults` and of the supervised compiled loop under injected faults.

References: the fault semantics of the `twoinertia.faults` docstring, applied
here to the readings by hand (NaN, frozen, offset by counts, dropped) and fed
to `twoinertia.realtime.RealTimeController`, which must give the compiled
loop's commands bit for bit (one kernel for both); the safe stop as
`twoinertia.supervisor` documents it; the unsupervised run of the same case
(the fault-free commands must be identical to it: the supervisor only watches).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DT, Q20, TABLE_I
from twoinertia.bench import BenchConfig, run_bench
from twoinertia.controller import ControllerDesign
from twoinertia.engine import LoadServo, simulate
from twoinertia.errors import ParameterError, SimulationError
from twoinertia.faults import Fault
from twoinertia.realtime import RealTimeController
from twoinertia.scenarios import CASES
from twoinertia.sensors import quantize_angles
from twoinertia.supervisor import FaultCode, Supervisor

DESIGN = ControllerDesign(
    nominal=TABLE_I, f_vel_Hz=70.0, f_dob_Hz=140.0, f_ldob_Hz=15.0, delay=True, T_max=5.0
)
N = 1200  # 0.6 s of a 2 Hz sine
REF = np.sin(2.0 * np.pi * 2.0 * np.arange(N) * DT)
T0, K0 = 0.3, 600
N_HOLD, N_RAMP = Supervisor().samples(DT)
# Latest sample (after K0) by which each fault is flagged: on the faulty sample itself,
# except the stuck motor, flagged once the model guarantees motion (measured: 6 samples).
FAULTS = {
    "nan motor": (Fault("nan", T0), FaultCode.THETA_M_NONFINITE | FaultCode.OMEGA_NONFINITE, 0),
    "nan load": (
        Fault("nan", T0, duration=DT, encoder="load"),
        FaultCode.THETA_L_NONFINITE | FaultCode.OMEGA_NONFINITE,
        0,
    ),
    "dropped": (Fault("dropped", T0, duration=DT), FaultCode.DROPPED, 0),
    "jump motor": (Fault("jump", T0, counts=4096), FaultCode.THETA_M_JUMP, 0),
    "glitch motor": (Fault("jump", T0, duration=DT, counts=-300), FaultCode.THETA_M_JUMP, 0),
    "jump load": (
        Fault("jump", T0, encoder="load", counts=2**17),
        FaultCode.THETA_L_OVERSPEED,
        0,
    ),
    "stuck motor": (Fault("stuck", T0), FaultCode.THETA_M_STUCK, 100),
}


def _bench(fault: Fault | None, design: ControllerDesign = DESIGN, seed: int = 0):
    return run_bench(TABLE_I, design, REF, N * DT, config=BenchConfig(fault=fault), seed=seed)


def _stop(T_hold: float, n: int) -> np.ndarray:
    j = np.arange(n)
    return np.where(j < N_HOLD, T_hold, T_hold * np.maximum(0.0, 1.0 - (j - N_HOLD + 1.0) / N_RAMP))


@pytest.fixture(scope="module")
def clean():
    return _bench(None)


@pytest.mark.parametrize("name", list(FAULTS))
def test_compiled_loop_flags_the_fault_and_stops_safely(name: str, clean) -> None:
    fault, code, within = FAULTS[name]
    tr = _bench(fault)
    cmd, fc = tr.extra["T_M_cmd"], tr.extra["fault_code"]
    assert np.all(np.isfinite(cmd)) and np.max(np.abs(cmd)) <= DESIGN.T_max
    assert np.all(np.isfinite(tr.T_M))
    k = int(np.flatnonzero(fc)[0])
    assert K0 <= k <= K0 + within
    assert set(fc[k:]) == {float(code)}
    np.testing.assert_array_equal(cmd[:K0], clean.extra["T_M_cmd"][:K0])
    np.testing.assert_array_equal(cmd[k:], _stop(cmd[k - 1], N - k))


def _readings(tr, fault: Fault) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What the controller's encoders read under ``fault``, applied here from its docstring."""
    th = [quantize_angles(tr.theta_M, 20), quantize_angles(tr.theta_L, 20)]
    valid = np.ones(N, bool)
    k0, k1 = fault.samples(DT, N)
    i = 0 if fault.encoder == "motor" else 1
    if fault.kind == "nan":
        th[i][k0:k1] = math.nan
    elif fault.kind == "stuck":
        th[i][k0:k1] = th[i][k0]
    elif fault.kind == "jump":
        th[i][k0:k1] += fault.counts * Q20
    elif fault.kind == "dropped":
        valid[k0:k1] = False
    return th[0], th[1], valid


@pytest.mark.parametrize("name", list(FAULTS))
def test_realtime_controller_gives_the_compiled_commands_under_the_same_fault(name: str) -> None:
    fault = FAULTS[name][0]
    tr = _bench(fault)
    th_M, th_L, valid = _readings(tr, fault)
    rt = RealTimeController(DESIGN)
    T = [rt.step(th_M[k], th_L[k], REF[k], tr.T_Lm[k], valid=bool(valid[k])) for k in range(N)]
    np.testing.assert_array_equal(T, tr.extra["T_M_cmd"])
    assert int(rt.fault_code) == int(tr.extra["fault_code"][-1])


def test_a_failed_torque_sensor_changes_only_the_logged_reading(clean) -> None:
    fault = Fault("torque_sensor", T0, duration=0.1)
    tr = _bench(fault)
    np.testing.assert_array_equal(tr.T_M, clean.T_M)  # the controller does not read it
    assert not np.any(tr.extra["fault_code"])
    meas = tr.extra["T_s_measured"]
    assert np.all(np.isnan(meas[K0 : K0 + 200]))
    np.testing.assert_array_equal(meas[:K0], clean.extra["T_s_measured"][:K0])
    np.testing.assert_array_equal(meas[K0 + 200 :], clean.extra["T_s_measured"][K0 + 200 :])
    stuck = _bench(Fault("torque_sensor", T0, reading_Nm=0.25))
    assert np.all(stuck.extra["T_s_measured"][K0:] == 0.25)


def test_without_a_fault_the_supervised_commands_are_the_bare_ones(clean) -> None:
    bare = _bench(None, DESIGN.replace(supervisor=Supervisor(enabled=False)))
    np.testing.assert_array_equal(clean.extra["T_M_cmd"], bare.extra["T_M_cmd"])
    np.testing.assert_array_equal(clean.T_s, bare.T_s)
    assert not np.any(clean.extra["fault_code"])


def test_no_false_alarm_in_any_case_or_on_noisy_benches() -> None:
    """Every case (its fault-free traces) and the bench cases with other noise seeds."""
    for name, case in CASES.items():
        if name == "fig11_fault_jump_bench":
            continue
        for tr in case.run().traces.values():
            assert not np.any(tr.extra.get("fault_code", 0.0)), name
    for name in ("fig11_step_bench", "fig13_sine_invdz_bench", "fig17_sine_sigmoid_tuned_bench"):
        for seed in (1, 2, 3):
            tr = CASES[name].run(seed=seed).trace
            assert not np.any(tr.extra["fault_code"]), (name, seed)


def test_a_supervisor_trip_without_an_injected_fault_is_a_simulation_error() -> None:
    """A torque constant 4x the nominal one breaks the supervisor's motor model at once."""
    with pytest.raises(SimulationError, match=r"supervisor stopped the drive at step \d+ \(t = "):
        simulate(TABLE_I, DESIGN, REF, N * DT, sensors=DESIGN.sensors(20), torque_gain=4.0)
    with pytest.raises(SimulationError, match="before the injected fault"):
        simulate(
            TABLE_I,
            DESIGN,
            REF,
            N * DT,
            sensors=DESIGN.sensors(20),
            torque_gain=4.0,
            fault=Fault("dropped", 0.5),
        )


def test_the_supervisor_assumes_the_runs_encoder_resolution() -> None:
    """12-bit encoders (1.5 mrad a count): a 20-bit supervisor would call a count a jump."""
    coarse = DESIGN.sensors(12)
    tr = simulate(TABLE_I, DESIGN, REF, N * DT, servo=LoadServo(), sensors=coarse)
    assert not np.any(tr.extra["fault_code"])
    rt = RealTimeController(DESIGN)
    th_M = quantize_angles(tr.theta_M, 12)
    th_L = quantize_angles(tr.theta_L, 12)
    for k in range(N):
        rt.step(th_M[k], th_L[k], REF[k], tr.T_Lm[k])
    assert rt.fault_code & FaultCode.THETA_M_JUMP


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"kind": "smoke", "time": 0.1}, "kind"),
        ({"kind": "nan", "time": -1.0}, "time"),
        ({"kind": "nan", "time": 0.1, "duration": 0.0}, "duration"),
        ({"kind": "nan", "time": 0.1, "encoder": "left"}, "encoder"),
        ({"kind": "jump", "time": 0.1}, "counts"),
        ({"kind": "jump", "time": 0.1, "counts": 1.5}, "counts"),
        ({"kind": "torque_sensor", "time": 0.1, "reading_Nm": "0"}, "reading_Nm"),
    ],
)
def test_bad_faults_are_rejected_naming_the_field(kwargs: dict, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        Fault(**kwargs)


def test_faults_the_run_cannot_apply_are_rejected() -> None:
    with pytest.raises(ParameterError, match="after the run"):
        _bench(Fault("nan", 1.0))
    with pytest.raises(ParameterError, match="covers no sample"):
        _bench(Fault("nan", 0.30001, duration=1e-4))
    with pytest.raises(ParameterError, match="torque sensor"):
        simulate(TABLE_I, DESIGN, REF, N * DT, fault=Fault("torque_sensor", T0))
    with pytest.raises(ParameterError, match="encoders"):
        simulate(TABLE_I, DESIGN, REF, N * DT, fault=Fault("jump", T0, counts=5))
    with pytest.raises(ParameterError, match="built-in"):
        from twoinertia.engine import simulate_plant

        simulate_plant(TABLE_I, lambda k, t, y: 0.0, 0.1, fault=Fault("nan", 0.05))
    with pytest.raises(ParameterError, match="Fault"):
        BenchConfig(fault="nan")  # type: ignore[arg-type]


def test_fault_samples_are_the_documented_window() -> None:
    assert Fault("nan", 0.3).samples(DT, N) == (600, N)
    assert Fault("nan", 0.3, duration=DT).samples(DT, N) == (600, 601)
    assert Fault("nan", 0.30025, duration=0.001).samples(DT, N) == (601, 603)
