"""Tests of the event-driven solve_ivp reference simulator (`twoinertia.reference`)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import cont2discrete

from conftest import BENCH_A, DT, bench_a_pi
from twoinertia.params import PlantParams
from twoinertia.reference import (
    MODE_FREE,
    MODE_PLUS,
    Measurement,
    simulate_plant_reference,
)

# solve_ivp at rtol=1e-11 against the matrix-exponential ZOH map: both are
# accurate to ~1e-12, so 1e-9 leaves room for accumulation over 1000 steps.
RTOL_ZOH = 1e-9
# Energy of an undamped plant: same integrator error budget.
RTOL_ENERGY = 1e-9
# A located event sits within brentq's time tolerance (4 ulp) of the
# surface, i.e. |g| <~ |domega| * 1e-15 rad; 1e-12 rad is far above that and
# far below eps = 6e-3 rad.
ATOL_EVENT_RAD = 1e-12


_pi = bench_a_pi


def _energy(p: PlantParams, res: dict[str, np.ndarray]) -> np.ndarray:
    """Kinetic energy of both inertias plus the energy stored in the shaft [J]."""
    dth = res["theta_M"] - res["theta_L"]
    spring = np.where(dth > p.eps, dth - p.eps, np.where(dth < -p.eps, dth + p.eps, 0.0))
    return 0.5 * (p.J_M * res["omega_M"] ** 2 + p.J_L * res["omega_L"] ** 2 + p.K * spring**2)


def _w_ref(n: int, dt: float = DT) -> np.ndarray:
    return 10.0 * np.sin(2.0 * np.pi * 2.0 * np.arange(n) * dt)


def test_linear_case_matches_exact_zoh_discretisation() -> None:
    """eps = 0: the sampled loop must equal the exact ZOH map of the 4-state model.

    Provenance: scipy.signal.cont2discrete(method="zoh") (matrix exponential),
    an independent route to the same sampled-data solution. The load inputs
    go through the second input column (T_Lm - d_L).
    """
    p = BENCH_A.replace(eps=0.0)
    n = 1000
    w_ref = _w_ref(n)
    t = np.arange(n) * DT
    d_L = 0.05 * np.cos(2.0 * np.pi * 3.0 * t)

    def T_Lm(tt: float) -> float:
        return 0.02 * math.sin(2.0 * np.pi * 5.0 * tt)

    ref = simulate_plant_reference(p, _pi(w_ref), n * DT, DT, T_Lm=T_Lm, d_L=d_L)

    A = np.array(
        [
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [-p.K / p.J_M, p.K / p.J_M, -p.D_M / p.J_M, 0.0],
            [p.K / p.J_L, -p.K / p.J_L, 0.0, -p.D_L / p.J_L],
        ]
    )
    B = np.array([[0.0, 0.0], [0.0, 0.0], [1.0 / p.J_M, 0.0], [0.0, 1.0 / p.J_L]])
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(4), np.zeros((4, 2))), DT, method="zoh")
    ctrl = _pi(w_ref)
    x = np.zeros(4)
    X = np.empty((n, 4))
    T_M = np.empty(n)
    for k in range(n):
        X[k] = x
        T_M[k] = ctrl(k, t[k], Measurement(*x.tolist()))
        x = Ad @ x + Bd @ np.array([T_M[k], T_Lm(t[k]) - d_L[k]])

    for i, name in enumerate(("theta_M", "theta_L", "omega_M", "omega_L")):
        scale = np.max(np.abs(X[:, i]))
        np.testing.assert_allclose(ref[name], X[:, i], rtol=0, atol=RTOL_ZOH * scale, err_msg=name)
    T_s = p.K * (X[:, 0] - X[:, 1])
    np.testing.assert_allclose(ref["T_s"], T_s, rtol=0, atol=RTOL_ZOH * np.max(np.abs(T_s)))
    np.testing.assert_allclose(ref["T_M"], T_M, rtol=0, atol=RTOL_ZOH * np.max(np.abs(T_M)))
    np.testing.assert_array_equal(ref["t"], t)
    np.testing.assert_array_equal(ref["d_L"], d_L)
    np.testing.assert_allclose(ref["T_Lm"], [T_Lm(tt) for tt in t], rtol=0, atol=0)


def test_energy_of_undamped_free_plant_is_conserved_through_impacts() -> None:
    """D = 0, T_M = 0, omega_M(0) = 1 rad/s: kinetic + spring energy is invariant.

    The motor crosses the gap (12 ms at 1 rad/s for the full play 2*eps), the
    shaft then winds up and rebounds; energy 0.5 J_M omega0^2 must survive
    every contact and release.
    """
    p = BENCH_A.replace(D_M=0.0, D_L=0.0)
    omega0 = 1.0
    res = simulate_plant_reference(
        p, lambda k, t, y: 0.0, 0.3, DT, x0=(0.0, 0.0, omega0, 0.0), return_events=True
    )
    energy = _energy(p, res)
    e0 = 0.5 * p.J_M * omega0**2
    # Not vacuous: there are contacts, and spring energy is a large share at times.
    assert res["t_event"].size >= 4
    assert np.max(res["T_s"] ** 2 / (2.0 * p.K)) > 0.1 * e0
    np.testing.assert_allclose(energy, e0, rtol=RTOL_ENERGY, atol=0)


def test_events_land_on_the_dead_zone_boundaries() -> None:
    """Every restart of the BENCH-A loop is at dtheta = +-eps, in the right order."""
    p = BENCH_A
    n = 1000
    res = simulate_plant_reference(p, _pi(_w_ref(n)), n * DT, DT, return_events=True)
    t_ev, dth_ev, mode_ev = res["t_event"], res["dtheta_event"], res["mode_event"]
    assert t_ev.size >= 4
    assert np.all(np.diff(t_ev) > 0)
    # Entering or leaving the plus contact happens at +eps, the minus contact at -eps.
    previous = np.concatenate(([MODE_FREE], mode_ev[:-1]))
    side = np.where((mode_ev == MODE_PLUS) | (previous == MODE_PLUS), 1.0, -1.0)
    assert np.all((mode_ev == MODE_FREE) | (previous == MODE_FREE))  # eps > 0: no direct swap
    np.testing.assert_allclose(dth_ev, side * p.eps, rtol=0, atol=ATOL_EVENT_RAD)
    # Cross-check with the samples: each change of the sampled contact state
    # must be preceded by a located event in that sample interval.
    dth = res["theta_M"] - res["theta_L"]
    state = np.where(dth > p.eps, 1, np.where(dth < -p.eps, -1, 0))
    for k in np.flatnonzero(np.diff(state)):
        assert np.any((t_ev > res["t"][k]) & (t_ev <= res["t"][k + 1])), k


def test_contact_damping_releases_where_clipped_torque_reaches_zero() -> None:
    """c_contact > 0, undamped bearings: impacts dissipate, releases are zero-force events.

    Invariants of the ElastoBacklash law: energy never increases, the logged
    shaft torque never pulls, and a release from inside the contact region
    happens where K dz(dtheta) + c domega crosses zero.
    """
    p = BENCH_A.replace(D_M=0.0, D_L=0.0, c_contact=0.05)
    res = simulate_plant_reference(
        p, lambda k, t, y: 0.0, 0.1, DT, x0=(0.0, 0.0, 1.0, 0.0), return_events=True
    )
    dth = res["theta_M"] - res["theta_L"]
    T_s = res["T_s"]
    assert np.all(T_s[dth > p.eps] >= 0.0)
    assert np.all(T_s[dth < -p.eps] <= 0.0)
    energy = _energy(p, res)
    assert energy[-1] < 0.99 * energy[0]  # not vacuous: the contacts dissipate
    assert np.all(np.diff(energy) <= RTOL_ENERGY * energy[0])

    dth_ev, dw_ev, mode_ev = res["dtheta_event"], res["domega_event"], res["mode_event"]
    inside = np.abs(dth_ev) > p.eps + ATOL_EVENT_RAD
    release = mode_ev == MODE_FREE
    # With c > 0 a separating contact (domega of the opening sign) reaches zero
    # force strictly before dtheta = +-eps: every release is inside, on both
    # sides, and every impact is on the surface.
    assert np.any(release & (dth_ev > 0)) and np.any(release & (dth_ev < 0))
    np.testing.assert_array_equal(inside, release)
    force = p.K * (dth_ev[inside] - np.sign(dth_ev[inside]) * p.eps) + p.c_contact * dw_ev[inside]
    np.testing.assert_allclose(force, 0.0, rtol=0, atol=p.K * ATOL_EVENT_RAD)


def test_nonfinite_controller_output_names_step_and_time() -> None:
    def bad(k: int, t: float, y: Measurement) -> float:
        return float("nan") if k == 3 else 0.0

    with pytest.raises(ValueError, match=r"k=3 \(t=0\.0015"):
        simulate_plant_reference(BENCH_A, bad, 0.01, DT)


def test_sampling_grid_and_rest_state() -> None:
    res = simulate_plant_reference(BENCH_A, lambda k, t, y: 0.0, 0.01, DT)
    keys = {"t", "theta_M", "theta_L", "omega_M", "omega_L", "T_s", "T_M", "T_Lm", "d_L"}
    assert set(res) == keys
    np.testing.assert_array_equal(res["t"], np.arange(20) * DT)
    # At rest in the middle of the gap with no input, nothing may move.
    for key in ("theta_M", "theta_L", "omega_M", "omega_L", "T_s", "T_M", "T_Lm", "d_L"):
        np.testing.assert_array_equal(res[key], 0.0, err_msg=key)
