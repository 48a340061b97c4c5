"""Tests of twoinertia.ident.backlash on synthetic reversal traces (paper Fig. 6).

Trace: the motor angle follows a smooth reversing trajectory (a sine on a slow
ramp). The load follows through a play operator of full width ``2 eps``
(kinematic backlash: the load stands still while the motor crosses the gap),
lagging further by an elastic deflection ``DEFL * omega_L`` (the torque that
drives the viscous load, through a 5 ms first-order lag) and bouncing off the
flank after each re-contact (a damped train of rebounds back into the gap).
Both angles get Gaussian noise and are quantized to 20-bit encoder counts.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

from twoinertia.ident import Log, LogError, identify_backlash

EPS = 4.5e-3  # rad, half-width (not Table I's 6 mrad)
DT = 5e-4  # s
Q = 2 * math.pi / 2**20  # rad, 20-bit encoder count
NOISE = 1e-6  # rad, per encoder before quantization
AMPLITUDE = 0.05  # rad, motor sine
FREQ = 1.0  # Hz, reversals twice per period
DURATION = 6.0  # s -> 12 reversals
DEFL = 1e-3  # s, elastic deflection per load speed [rad / (rad/s)]: 0.3 mrad at full speed
BOUNCE = 0.6e-3  # rad, first rebound height
BOUNCE_HZ = 40.0
BOUNCE_DECAY = 15e-3  # s

EPS_RTOL = 0.03  # the brief: eps within 3 %
# Contact instants: within two samples of the true re-contact.
CONTACT_ATOL = 2 * DT


def backlash_trace(
    eps: float = EPS, *, seed: int = 0, reverse: bool = True, duration: float = DURATION
) -> tuple[Log, np.ndarray]:
    """Synthetic reversal log and the true re-contact times [s]."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration / DT))) * DT
    if reverse:
        theta_M = AMPLITUDE * np.sin(2 * np.pi * FREQ * t) + 0.01 * t
    else:
        theta_M = 0.5 * t + 0.002 * np.sin(2 * np.pi * FREQ * t)  # never reverses
    play = np.empty_like(theta_M)
    play[0] = theta_M[0] - eps
    for i in range(1, t.size):
        play[i] = min(max(play[i - 1], theta_M[i] - eps), theta_M[i] + eps)
    b, a = scipy.signal.butter(1, 1 / (2 * np.pi * 5e-3), fs=1 / DT)
    deflection = scipy.signal.lfilter(b, a, DEFL * np.gradient(play, DT))
    kinematic = theta_M - play
    in_contact = np.abs(kinematic) >= eps * (1 - 1e-12)
    contact = np.flatnonzero(in_contact[1:] & ~in_contact[:-1]) + 1
    bounce = np.zeros_like(t)
    for c in contact:
        tau = t[c:] - t[c]
        bounce[c:] -= (
            np.sign(kinematic[c])
            * BOUNCE
            * np.exp(-tau / BOUNCE_DECAY)
            * np.abs(np.sin(2 * np.pi * BOUNCE_HZ * tau))
        )
    theta_L = theta_M - (kinematic + deflection + bounce)

    def encoder(x: np.ndarray) -> np.ndarray:
        return np.round((x + NOISE * rng.standard_normal(x.size)) / Q) * Q

    log = Log(
        t=t,
        tau_M=np.zeros_like(t),
        theta_M=encoder(theta_M),
        theta_L=encoder(theta_L),
        source="rev.csv",
    )
    return log, t[contact]


@pytest.fixture(scope="module")
def trace():
    return backlash_trace()


def test_the_trace_is_not_trivial(trace):
    # The contact plateaus sit outside +-eps by the elastic deflection, so
    # half the distance between them misses eps by more than the tolerance.
    log, _ = trace
    res = identify_backlash(log)
    lo, hi = res.levels
    assert abs((hi - lo) / 2 / EPS - 1) > EPS_RTOL
    assert np.ptp(log.dtheta) > 2 * EPS + BOUNCE  # bounces and deflection are visible


@pytest.mark.parametrize("method", ["angles", "integral"])
def test_eps_is_recovered(trace, method):
    log, contacts = trace
    res = identify_backlash(log, method=method)
    np.testing.assert_allclose(res.eps, EPS, rtol=EPS_RTOL)
    assert res.method == method
    assert res.n_traversals == contacts.size == 12
    assert res.n_rejected == 0
    assert res.eps_std < 0.01 * EPS
    t2 = np.array([tr[1] for tr in res.traversals])
    np.testing.assert_allclose(t2, contacts, atol=CONTACT_ATOL)
    for t1, t2_, width in res.traversals:
        assert t1 < t2_ and width == pytest.approx(2 * EPS, rel=EPS_RTOL)


@settings(max_examples=8, deadline=None)
@given(eps=st.floats(2e-3, 10e-3), seed=st.integers(0, 2**16))
def test_eps_is_recovered_for_any_width_and_noise_draw(eps, seed):
    log, _ = backlash_trace(eps, seed=seed, duration=2.0)
    np.testing.assert_allclose(identify_backlash(log).eps, eps, rtol=EPS_RTOL)


def test_log_without_reversal_is_rejected():
    log, contacts = backlash_trace(reverse=False)
    assert contacts.size == 0
    with pytest.raises(
        LogError, match=r"rev.csv: no usable backlash traversal: .*reversals"
    ) as info:
        identify_backlash(log)
    assert "\n" not in str(info.value)


def test_log_without_backlash_is_rejected():
    log, _ = backlash_trace(eps=0.0)
    with pytest.raises(LogError, match="no usable backlash traversal"):
        identify_backlash(log)


def test_crossings_cut_by_the_record_ends_are_skipped(trace):
    log, _ = trace
    # Start 0.3 s in: inside the first free flight (0.25 ... 0.35 s).
    k = int(0.3 / DT)
    cut = Log(t=log.t[k:], tau_M=log.tau_M[k:], theta_M=log.theta_M[k:], theta_L=log.theta_L[k:])
    res = identify_backlash(cut)
    assert res.n_traversals == 11 and res.n_rejected == 1
    np.testing.assert_allclose(res.eps, EPS, rtol=EPS_RTOL)


def test_bad_arguments():
    log, _ = backlash_trace(duration=1.0)
    with pytest.raises(ValueError, match="method"):
        identify_backlash(log, method="peaks")
    with pytest.raises(ValueError, match="v_frac"):
        identify_backlash(log, v_frac=1.5)


def test_result_serialises_to_json(trace):
    d = json.loads(json.dumps(identify_backlash(trace[0]).to_dict()))
    assert isinstance(d["eps"], float) and isinstance(d["eps_std"], float)
    assert d["n_traversals"] == 12 and len(d["traversals"]) == 12


def test_the_result_reads_its_values_from_the_chosen_estimate(trace):
    # Reference: BacklashResult's contract, the chosen method's BacklashEstimate.
    res = identify_backlash(trace[0], method="integral")
    est = res.estimates["integral"]
    assert res.chosen is est
    assert (res.eps, res.eps_std, res.eps_ci) == (est.eps, est.eps_std, est.ci)
    assert (res.n_traversals, res.n_rejected) == (est.n_traversals, est.n_rejected)
    assert res.traversals is est.traversals
    with pytest.raises(ValueError, match="method 'contact' has no estimate"):
        type(res)(method="contact", levels=res.levels, estimates=res.estimates)
