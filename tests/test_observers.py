"""Observers of Fig. 7: invariants from theory."""

import numpy as np
import pytest
import scipy.signal

from twoinertia.observers import TorqueObserver
from twoinertia.params import ParameterError

DT = 5e-4
J, D = 1.05e-3, 1e-2
CONVERGED_TOL = 1e-9  # relative, after 60 time constants of Q


def _one_inertia_zoh():
    """Exact ZOH model of J domega/dt = u - D omega - d (inputs u, d)."""
    sysd = scipy.signal.cont2discrete(
        (np.array([[-D / J]]), np.array([[1 / J, -1 / J]]), np.eye(1), np.zeros((1, 2))), DT, "zoh"
    )
    return sysd[0][0, 0], sysd[1][0]


def test_dob_converges_to_a_constant_disturbance_with_exact_nominal_model():
    a, b = _one_inertia_zoh()
    obs = TorqueObserver(J, D, 200.0, DT, "DOB")
    s = obs.initial_state()
    d_true, u = 0.37, 0.8
    omega, u_prev, est = 0.0, 0.0, np.nan
    for _ in range(2000):
        est = obs.step(s, u_prev, omega)  # torque applied over the last period
        omega = a * omega + b[0] * u + b[1] * d_true
        u_prev = u
    assert est == pytest.approx(d_true, rel=CONVERGED_TOL)


def test_observer_tracks_a_slow_disturbance_with_first_order_lag():
    a, b = _one_inertia_zoh()
    fc = 50.0
    obs = TorqueObserver(J, D, fc, DT, "RFOB")
    s = obs.initial_state()
    t = np.arange(8000) * DT
    d = 0.5 * np.sin(2 * np.pi * 1.0 * t)  # 1 Hz << 50 Hz: lag about 1/50 of a rad
    omega, est = 0.0, np.empty_like(t)
    for k in range(t.size):
        est[k] = obs.step(s, 0.0, omega)
        omega = a * omega + b[1] * d[k]
    err = np.max(np.abs(est[4000:] - d[4000:]))
    # first-order lag at 1 Hz of a 50 Hz Q: |1 - Q| ~ f/fc = 0.02 -> 0.01 N m, plus half a sample
    assert err < 0.5 * (1.0 / fc) * 1.5 + 0.5 * 2 * np.pi * 1.0 * DT


@pytest.mark.parametrize(
    "kw", [dict(cutoff_Hz=0.0), dict(cutoff_Hz=1500.0), dict(J_n=-1.0), dict(D_n=float("nan"))]
)
def test_bad_observer_rejected(kw):
    base = dict(J_n=J, D_n=D, cutoff_Hz=50.0, dt=DT, name="RFOB")
    base.update(kw)
    with pytest.raises(ParameterError, match="RFOB"):
        TorqueObserver(**base)


# --------------------------------------------------------------------------- LDOB lag matching


def _ldob_ramp_bias(match: bool, slope: float = 20.0, n: int = 4000) -> float:
    """Steady d_L_hat of the LDOB on a torque ramp with no load disturbance.

    The load J_L domega_L/dt = T_s - D_L omega_L is driven by T_s = slope * t
    (exact ZOH), T_Lm = 0, d_L = 0; the RFOB's estimate is T_s through its own
    Q_RFOB (the LDOB's input in the controller). The true d_L is 0.
    """
    from twoinertia.blocks import LowPass1
    from twoinertia.observers import LoadDisturbanceObserver

    a, b = _one_inertia_zoh()
    f_rfob = 50.0
    ldob = LoadDisturbanceObserver(J, D, 20.0, DT, match_Hz=f_rfob if match else None)
    t = np.arange(n) * DT
    T_s = slope * t
    T_s_hat = LowPass1(f_rfob, DT).simulate(T_s)
    s = ldob.initial_state()
    omega, est = 0.0, np.nan
    for k in range(n):
        # omega[k] results from T_s over [t_{k-1}, t_k): the torque of the previous sample.
        est = ldob.step(s, T_s_hat[k], 0.0, omega)
        omega = a * omega + b[0] * T_s[k]
    return float(est)


def test_ldob_lag_matching_removes_the_steady_bias_of_a_ramp() -> None:
    """Without matching the LDOB compares a Q_RFOB-lagged T_s_hat with an unlagged J_L s omega_L:
    on a ramp of slope a it reports d_L = -tau_RFOB a (closed form, tau = 1/(2 pi 50 Hz)).
    Lag-matched, only the half-sample of the discrete pairing remains, a dt/2 (the Tustin
    derivative of the ZOH-driven velocity is the mean torque of the last period, which lags
    the sampled T_s by half a sample); 20 times smaller here."""
    slope = 20.0
    tau = 1.0 / (2 * np.pi * 50.0)
    unmatched = _ldob_ramp_bias(False, slope)
    matched = _ldob_ramp_bias(True, slope)
    assert unmatched == pytest.approx((DT / 2 - tau) * slope, rel=0.02)
    assert matched == pytest.approx(DT / 2 * slope, rel=0.02)
