"""The validation generators checked against what they did not use.

`reversal_log` steps the exact plant of `twoinertia.plant` under its own
controller and a per-sample Coulomb friction. Its trajectory is replayed here
through `twoinertia.reference.simulate_plant_reference` (scipy solve_ivp with
event location; shares no code with the plant) with the same applied torque
and friction sequences: the states must agree. `frf_log`'s plant (its own
state space, scipy ZOH) must have the FRF of `twoinertia.model`.
"""

from __future__ import annotations

import numpy as np
import pytest

from ident.generators import FrfSpec, ReversalSpec, frf_log, reversal_log
from twoinertia import model
from twoinertia.reference import simulate_plant_reference

# Exact plant vs solve_ivp at rtol 1e-11 over a few hundred samples with contact
# switches: far below anything the estimators resolve.
STATE_ATOL = 1e-8  # rad/s, N m
# FRF: the generator's ZOH model against twoinertia.model's, rounding only.
ZOH_RTOL = 1e-9


@pytest.mark.slow
def test_reversal_generator_matches_the_solve_ivp_reference():
    spec = ReversalSpec(
        accel=200.0, speed=3.0, eps=2e-3, F_c=0.03, n_crossings=2, bits=20, torque_noise=0.0
    )
    d = reversal_log(spec)
    n = 700  # 0.35 s: the lead and the first crossing with its impacts
    assert np.count_nonzero(np.diff(np.sign(d["T_s"][:n])) != 0) >= 2
    applied = d["tau_M"][:n]
    x0 = (d["T_s"][0] / spec.K + spec.eps, 0.0, d["omega_M"][0], d["omega_L"][0])
    ref = simulate_plant_reference(
        spec.params,
        lambda k, t, y: applied[k],
        n * spec.dt,
        spec.dt,
        d_L=d["d_L"][:n],
        x0=x0,
    )
    np.testing.assert_allclose(ref["omega_M"], d["omega_M"][:n], rtol=0, atol=STATE_ATOL)
    np.testing.assert_allclose(ref["omega_L"], d["omega_L"][:n], rtol=0, atol=STATE_ATOL)
    np.testing.assert_allclose(ref["T_s"], d["T_s"][:n], rtol=0, atol=STATE_ATOL * spec.K)


def test_reversal_generator_crosses_the_gap_with_friction_holding_the_load():
    spec = ReversalSpec(F_c=0.05, accel=20.0, speed=0.5, n_crossings=4)
    d = reversal_log(spec)
    free = d["T_s"] == 0.0
    assert 0.05 < np.mean(free) < 0.9
    # Karnopp model: friction never exceeds F_c; sliding friction opposes the motion.
    assert np.max(np.abs(d["d_L"])) <= spec.F_c * (1 + 1e-12)
    sliding = np.abs(d["omega_L"]) > spec.F_c * spec.dt / spec.params.J_L  # out of the stick zone
    assert np.all(d["d_L"][sliding] * d["omega_L"][sliding] > 0)


def test_frf_generator_plant_is_the_two_inertia_model():
    from ident.generators import _zoh_plant

    spec = FrfSpec(J_M=2e-3, J_L=5e-3, K=300.0, D_M=5e-3, D_L=2e-2)
    Ad, Bd = _zoh_plant(spec)
    f = np.geomspace(1.0, 900.0, 40)
    z = np.exp(2j * np.pi * f * spec.dt)
    X = np.linalg.solve(
        z[:, None, None] * np.eye(4) - Ad, np.broadcast_to(Bd, (f.size, 4))[..., None]
    )
    H_M, H_L = model.frf(spec.params, f, dt=spec.dt)
    np.testing.assert_allclose(X[:, 0, 0], H_M, rtol=ZOH_RTOL)
    np.testing.assert_allclose(X[:, 1, 0], H_L, rtol=ZOH_RTOL)
    d = frf_log(FrfSpec(n_periods=2, period=0.5))
    assert d["t"].size == 2000 and np.all(np.isfinite(d["tau_M"]))
