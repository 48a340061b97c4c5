"""The Fig. 7 controller in closed loop on the exact plant."""

import numpy as np
import pytest

from twoinertia import PlantParams
from twoinertia.analysis import loop_report
from twoinertia.blocks import LowPass1
from twoinertia.controller import ControllerDesign, controller_step
from twoinertia.design import design_controller, evaluate_design
from twoinertia.engine import LoadServo, simulate
from twoinertia.errors import DesignError
from twoinertia.params import ParameterError
from twoinertia.realtime import RealTimeController

DT = 5e-4
P0 = PlantParams()
LINEAR = PlantParams(eps=0.0)
SS_TOL = 1e-3  # N m, steady-state error after 1 s for a 1 N m step


@pytest.fixture(scope="module")
def design():
    return design_controller(P0)


def _step(n, t0=0.05):
    return LowPass1(50.0, DT).simulate(np.where(np.arange(n) * DT >= t0, 1.0, 0.0))


@pytest.mark.parametrize("plant", [LINEAR, P0], ids=["linear", "backlash"])
def test_joint_torque_step_without_steady_state_error(design, plant):
    tr = simulate(plant, design, _step(3000), 1.5)
    assert abs(tr.T_s[-1] - 1.0) < SS_TOL
    assert abs(tr.extra["T_s_hat"][-1] - tr.T_s[-1]) < SS_TOL  # RFOB in steady state


def test_rfob_tracks_the_true_joint_torque_on_a_slow_sine(design):
    t = np.arange(4000) * DT
    tr = simulate(LINEAR, design, 0.5 * np.sin(2 * np.pi * 1.0 * t), 2.0, servo=LoadServo())
    err = np.max(np.abs(tr.extra["T_s_hat"][2000:] - tr.T_s[2000:]))
    A, f, fc = 0.5, 1.0, design.f_rfob_Hz
    # Lag of Q_RFOB, |1 - Q| ~ f/fc, plus the one-period pairing of T_M with omega_M.
    bound = A * (f / fc) + A * 2 * np.pi * f * DT
    assert err < bound


def test_ltc_removes_a_load_disturbance_from_T_L_and_jtc_keeps_T_s(design):
    n = 4000
    ref = _step(n)
    dist = np.where(np.arange(n) * DT >= 0.8, 0.5, 0.0)
    late = slice(int(1.6 / DT), n)
    jtc = simulate(LINEAR, design, ref, 2.0, d_L=dist, servo=LoadServo())
    ltc = simulate(LINEAR, design.replace(mode="ltc"), ref, 2.0, d_L=dist, servo=LoadServo())
    T_L_jtc = jtc.T_s - jtc.d_L
    T_L_ltc = ltc.T_s - ltc.d_L
    assert np.max(np.abs(jtc.T_s[late] - 1.0)) < 0.01  # JTC holds T_s
    assert np.max(np.abs(T_L_ltc[late] - 1.0)) < 0.01  # LTC holds T_L
    assert np.max(np.abs(T_L_jtc[late] - 1.0)) > 0.4  # JTC lets d_L through to T_L
    assert np.max(np.abs(ltc.d_L[late] - ltc.extra["d_L_hat"][late])) < 0.01


def test_torque_limit_respected_without_windup_overshoot(design):
    T_max = 1.2
    d = design.replace(T_max=T_max)
    n = 3000
    ref = np.where(np.arange(n) * DT >= 0.05, 3.0, 0.0)  # demands more than the limit can give
    ref[int(0.8 / DT) :] = 0.5
    tr = simulate(LINEAR, d, ref, 1.5, servo=LoadServo())
    assert np.max(np.abs(tr.T_M)) <= T_max + 1e-12
    saturated = np.mean(np.abs(tr.T_M[: int(0.8 / DT)]) >= T_max - 1e-9)
    assert saturated > 0.1  # the limit was really active
    after = tr.T_s[int(0.85 / DT) :]
    # Without anti-windup the PI would have integrated ~0.75 s of error and overshoot hugely.
    assert np.max(after) < 0.5 + 0.25
    assert abs(after[-1] - 0.5) < 0.01


def test_bad_designs_rejected_with_the_block_named():
    with pytest.raises(DesignError, match="torque"):
        design_controller(P0, f_vel_Hz=50.0, f_torque_Hz=150.0)
    with pytest.raises(ParameterError, match="f_rfob_Hz"):
        ControllerDesign(f_rfob_Hz=2000.0)
    with pytest.raises(ParameterError, match="compensation"):
        ControllerDesign(compensation="magic")


def test_default_design_is_stable_and_meets_its_criteria(design):
    rep = loop_report(design, LINEAR, sensors=design.sensors())
    assert rep.stable and evaluate_design(design).ok


def test_realtime_step_reproduces_the_simulated_controller(design):
    n = 1000
    ref = _step(n)
    tr = simulate(P0, design, ref, n * DT, servo=LoadServo(), sensors=design.sensors())
    rt = RealTimeController(design)
    T = np.array([rt.step(tr.theta_M[k], tr.theta_L[k], ref[k], tr.T_Lm[k]) for k in range(n)])
    np.testing.assert_allclose(T, tr.extra["T_M_cmd"], rtol=0, atol=1e-12)
    rt.reset()
    assert rt.step(0.0, 0.0, 0.0) == 0.0


@pytest.mark.parametrize("delay", [False, True], ids=["no-delay", "delay"])
def test_observers_and_anti_windup_use_the_torque_applied_over_the_last_period(delay):
    """Analytic one-step case: at rest, omega = 0, a saturating step reference.

    The command u_k is applied over [t_k, t_k+1) without delay and over
    [t_k+1, t_k+2) with it, so the torque that acted over the last period is
    u_{k-1} or u_{k-2}. Reference: the RFOB block stepped alone with that input
    sequence, and the PI block stepped with the saturation flags of the same
    applied torques; the controller's T_s_hat and dw_fb must equal them exactly.
    """
    from twoinertia.controller import OUT

    d = ControllerDesign(nominal=P0, f_vel_Hz=50.0, f_dob_Hz=50.0, T_max=0.05, delay=delay)
    state = d.initial_state()
    u, T_s_hat, dw_fb = [], [], []
    for _ in range(8):
        u.append(controller_step(d.coef, state, 0.0, 0.0, 1.0, 0.0))
        T_s_hat.append(state[OUT["T_s_hat"]])
        dw_fb.append(state[OUT["dw_fb"]])
    lag = 2 if delay else 1
    applied = [0.0] * lag + u[:-lag]
    rfob, s = d.blocks["RFOB"], d.blocks["RFOB"].initial_state()
    np.testing.assert_array_equal(T_s_hat, [rfob.step(s, a, 0.0) for a in applied])
    sat = [0] * lag + [int(np.sign(v)) if abs(v) >= d.T_max else 0 for v in u[:-lag]]
    pi, ps = d.blocks["PI"], d.blocks["PI"].initial_state()
    expected = [pi.step(ps, 1.0 - th, f) for th, f in zip(T_s_hat, sat, strict=True)]
    np.testing.assert_array_equal(dw_fb, expected)
    assert all(abs(v) == d.T_max for v in u)  # every command saturates


def test_settings_table_lists_exactly_the_numeric_settings() -> None:
    # Reference: the dataclass fields of ControllerDesign (what files and FMUs show).
    from dataclasses import fields

    from twoinertia.controller import SETTINGS

    numeric = {
        f.name for f in fields(ControllerDesign) if f.init and f.type in ("float", "float | None")
    }
    assert set(SETTINGS) == numeric
    assert all(
        s.text and s.unit in ("", "s", "Hz", "rad", "1/rad", "N m") for s in SETTINGS.values()
    )
