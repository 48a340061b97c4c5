"""Tests of the exact sampled-data plant (`twoinertia.plant`) through `simulate_plant`.

Reference values: the exact ZOH map of scipy.signal.cont2discrete for the linear
plant, and the independent event-located solve_ivp reference
(`twoinertia.reference`) for the backlash plant. Invariants: energy of the
undamped plant through impacts, the power balance of the damped plant, the
contact law (never pulls, zero in the gap), and the rest state in the middle of
the dead zone. Properties (hypothesis): the dead zone and the encoder quantizer. The event
locator's kernels are checked against roots placed exactly (a factor
``(r - t)`` written into the polynomial) and against a dense scan refined by
scipy's brentq.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq
from scipy.signal import cont2discrete

from twoinertia.compensation import dead_zone
from twoinertia.engine import TorqueInput, Trace, VelocityPI, simulate_plant
from twoinertia.params import ParameterError, PlantParams
from twoinertia.plant import (
    _W_DG,
    _W_G,
    LOC_FREE_IN,
    LOC_POS,
    POS,
    STATE_SIZE,
    _first_crossing,
    _root,
    initial_state,
    mode_matrices,
    plant_advance,
    plant_table,
)
from twoinertia.reference import simulate_plant_reference
from twoinertia.sensors import quantize

DT = 5e-4
# BENCH-A.md: Table I plant, eps = 6 mrad, PI on omega_M, 2 s at 2 kHz.
BENCH_A = PlantParams(J_M=1.05e-3, J_L=1.05e-3, D_M=1.0e-2, D_L=1.0e-2, K=99.0, eps=6.0e-3)
BENCH_A_KP, BENCH_A_KI, BENCH_A_N = 0.2, 2.0, 4000

# Matrix exponentials (ours: expm of the augmented matrix, per substep;
# cont2discrete: expm of its own block matrix) agree to a few ulp per step;
# over 2000 steps of a lightly damped plant that grows to ~1e-13 (measured
# 2e-14 .. 2e-13).
RTOL_ZOH = 1e-12
# solve_ivp (DOP853, rtol=1e-11, atol=1e-13) is the less accurate of the two:
# tightening it to rtol=1e-13 brings the difference from 6e-11 down to 6e-12
# on the hardest case here, so the difference measures the reference's error.
# BENCH-A's figure of merit (max |dT_s| / max |T_s_truth|) must be <= 1e-10.
RELERR_REF = 1e-10
# BENCH-A runs the reference at the benchmark's own tolerances; the other
# cases tighten it so the reference error (measured up to 9e-11 at the default
# on the non-default plant) stays well below RELERR_REF (then <= 3e-11).
TIGHT_REF = {"rtol": 1e-12, "atol": 1e-15}
# Exact propagation conserves the undamped energy up to rounding and the
# event location (Newton to ~4 ulp in time); measured 9e-12 over 208 impacts.
RTOL_ENERGY = 1e-10


def relerr(x: np.ndarray, ref: np.ndarray) -> float:
    """BENCH-A figure of merit: max |x - ref| / max |ref|."""
    return float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))


def pi_controller(w_ref: np.ndarray, K_p: float, K_i: float, dt: float = DT):
    """BENCH-A PI, e_k = w_ref_k - w_M,k; T_M,k = K_p e_k + K_i I_k; I_{k+1} = I_k + dt e_k."""
    integral = [0.0]

    def controller(k: int, t: float, y) -> float:
        e = w_ref[k] - y.omega_M
        T_M = K_p * e + K_i * integral[0]
        integral[0] += dt * e
        return T_M

    return controller


def dz_numpy(x: np.ndarray, eps: float) -> np.ndarray:
    return np.where(x > eps, x - eps, np.where(x < -eps, x + eps, 0.0))


def energy(p: PlantParams, tr: Trace) -> np.ndarray:
    """Kinetic energy of both inertias plus the spring energy of the shaft [J]."""
    spring = dz_numpy(tr.dtheta, p.eps)
    return 0.5 * (p.J_M * tr.omega_M**2 + p.J_L * tr.omega_L**2 + p.K * spring**2)


def events_per_period(t_event: np.ndarray, n: int, dt: float = DT) -> np.ndarray:
    return np.bincount(np.floor(t_event / dt).astype(int), minlength=n)[:n]


# --------------------------------------------------------------------------- linear: exact ZOH


@pytest.mark.parametrize(
    "params",
    [
        pytest.param(PlantParams(eps=0.0), id="table-I"),
        # rho*dt ~ 2.2: the period is split into 5 substeps.
        pytest.param(PlantParams(eps=0.0, K=1.0e4, D_M=3e-2, J_L=2e-3), id="stiff-substeps"),
    ],
)
def test_linear_plant_equals_exact_zoh_discretisation(params: PlantParams) -> None:
    """eps = 0: each period is the ZOH map exp(A dt), int exp(A s) ds B (cont2discrete)."""
    n = 2000
    rng = np.random.default_rng(20240601)
    T_M = 0.05 * rng.standard_normal(n)
    T_Lm = 0.02 * rng.standard_normal(n)
    d_L = 0.01 * rng.standard_normal(n)
    x0 = (0.01, -0.02, 3.0, -1.0)
    tr = simulate_plant(params, TorqueInput(T_M), n * DT, T_Lm=T_Lm, d_L=d_L, x0=x0)

    A, B = mode_matrices(params)
    Ad, Bd, *_ = cont2discrete((A[POS], B[POS][:, :2], np.eye(4), np.zeros((4, 2))), DT, "zoh")
    x = np.empty((n, 4))
    x[0] = x0
    u = np.column_stack([T_M, T_Lm - d_L])
    for k in range(n - 1):
        x[k + 1] = Ad @ x[k] + Bd @ u[k]

    for i, name in enumerate(("theta_M", "theta_L", "omega_M", "omega_L")):
        assert relerr(getattr(tr, name), x[:, i]) <= RTOL_ZOH, name
    T_s = params.K * (x[:, 0] - x[:, 1])
    assert relerr(tr.T_s, T_s) <= RTOL_ZOH
    assert tr.events == 0


# --------------------------------------------------------------------------- backlash: reference


@pytest.fixture(scope="module")
def bench_a() -> tuple[Trace, dict[str, np.ndarray]]:
    w_ref = 10.0 * np.sin(2.0 * np.pi * 2.0 * np.arange(BENCH_A_N) * DT)
    tr = simulate_plant(BENCH_A, VelocityPI(BENCH_A_KP, BENCH_A_KI, w_ref), BENCH_A_N * DT)
    ref = simulate_plant_reference(
        BENCH_A,
        pi_controller(w_ref, BENCH_A_KP, BENCH_A_KI),
        BENCH_A_N * DT,
        return_events=True,
    )
    return tr, ref


def test_bench_a_matches_event_located_reference(bench_a) -> None:
    tr, ref = bench_a
    assert tr.t.shape == (BENCH_A_N,)
    np.testing.assert_allclose(tr.t, ref["t"], rtol=0, atol=1e-15)
    assert relerr(tr.T_s, ref["T_s"]) <= RELERR_REF
    for name in ("theta_M", "theta_L", "omega_M", "omega_L", "T_M"):
        assert relerr(getattr(tr, name), ref[name]) <= RELERR_REF, name
    # The benchmark exercises the backlash: every located switch is found by both.
    assert tr.events == ref["t_event"].size
    assert tr.events >= 10


def test_bench_a_row_convention(bench_a) -> None:
    """Row k holds the state at t_k and T_M,k computed from it (no delay)."""
    tr, _ = bench_a
    w_ref = 10.0 * np.sin(2.0 * np.pi * 2.0 * tr.t)
    e = w_ref - tr.omega_M
    integral = np.concatenate(([0.0], np.cumsum(DT * e)[:-1]))
    np.testing.assert_allclose(tr.T_M, BENCH_A_KP * e + BENCH_A_KI * integral, rtol=0, atol=1e-12)
    assert tr.T_s[0] == 0.0 and tr.theta_M[0] == 0.0 and tr.omega_M[0] == 0.0


@pytest.mark.parametrize("c_contact", [0.0, 0.02], ids=["pure-dead-zone", "damped-contact"])
def test_non_default_plant_with_load_inputs_and_contact_start(c_contact: float) -> None:
    p = PlantParams(
        J_M=2.0e-3, J_L=0.7e-3, D_M=5e-3, D_L=2e-2, K=150.0, eps=3e-3, c_contact=c_contact
    )
    n = 2000
    rng = np.random.default_rng(7)
    T_Lm = 0.05 * rng.standard_normal(n)

    def d_L(t: float) -> float:
        return 0.1 * math.sin(2.0 * math.pi * 3.0 * t)

    w_ref = 15.0 * np.sin(2.0 * np.pi * 3.0 * np.arange(n) * DT)
    x0 = (0.01, 0.0, 2.0, 0.0)  # dtheta = 10 mrad > eps: starts in positive contact
    kwargs = {"T_Lm": T_Lm, "d_L": d_L, "x0": x0}
    tr = simulate_plant(p, pi_controller(w_ref, 0.3, 3.0), n * DT, **kwargs)
    ref = simulate_plant_reference(p, pi_controller(w_ref, 0.3, 3.0), n * DT, **kwargs, **TIGHT_REF)

    np.testing.assert_allclose(tr.T_s[0], p.K * (0.01 - p.eps) + c_contact * 2.0, rtol=1e-14)
    assert relerr(tr.T_s, ref["T_s"]) <= RELERR_REF
    for name in ("theta_M", "theta_L", "omega_M", "omega_L", "T_Lm", "d_L"):
        assert relerr(getattr(tr, name), ref[name]) <= RELERR_REF, name
    assert tr.events >= 10


@pytest.mark.parametrize(
    ("case", "n", "n_crossings"),
    [("undamped-rattle", 1000, 50), ("bench-a-pi", 1200, 2)],
)
def test_separation_and_recontact_inside_one_period(case: str, n: int, n_crossings: int) -> None:
    """eps = 0.1 urad: the gap is crossed in microseconds, far inside one 0.5 ms period.

    The per-period event counts of the compiled plant must equal those of the
    reference, including periods holding a separation and the opposite contact.
    """
    eps = 1e-7
    if case == "undamped-rattle":
        p = PlantParams(D_M=0.0, D_L=0.0, eps=eps)
        x0 = (0.0, 0.0, 1.0, 0.0)

        def ctrl(k, t, y):
            return 0.0
    else:
        p = BENCH_A.replace(eps=eps)
        x0 = None
        ctrl = pi_controller(10.0 * np.sin(2.0 * np.pi * 2.0 * np.arange(n) * DT), 0.2, 2.0)
    ref = simulate_plant_reference(p, ctrl, n * DT, x0=x0, return_events=True, **TIGHT_REF)

    # Replay the reference's torques through the compiled kernel, period by period.
    tab = plant_table(p, DT)
    xs = initial_state(p, x0)
    counts = np.empty(n, dtype=int)
    T_s = np.empty(n)
    for k in range(n):
        T_s[k] = p.K * float(dead_zone(xs[0] - xs[1], eps))
        counts[k] = plant_advance(tab, xs, ref["T_M"][k], 0.0)

    ref_counts = events_per_period(ref["t_event"], n)
    np.testing.assert_array_equal(counts, ref_counts)
    assert np.count_nonzero(counts >= 2) >= n_crossings
    # Sign of the shaft torque flips between consecutive samples: crossed in one period.
    flips = np.count_nonzero(ref["T_s"][:-1] * ref["T_s"][1:] < 0.0)
    assert flips >= n_crossings
    assert relerr(T_s, ref["T_s"]) <= RELERR_REF


# --------------------------------------------------------------------------- invariants


def test_energy_of_undamped_plant_is_conserved_through_impacts() -> None:
    p = PlantParams(D_M=0.0, D_L=0.0, eps=6e-3)
    tr = simulate_plant(p, TorqueInput(0.0), 2.0, x0=(0.0, 0.0, 1.0, 0.0))
    E = energy(p, tr)
    assert tr.events >= 100
    np.testing.assert_allclose(E, E[0], rtol=RTOL_ENERGY, atol=0.0)
    # Momentum is conserved too (no external torque): a second, independent invariant.
    L = p.J_M * tr.omega_M + p.J_L * tr.omega_L
    np.testing.assert_allclose(L, p.J_M * 1.0, rtol=RTOL_ENERGY, atol=0.0)


def _trapezoid_cumulative(f: np.ndarray, dt: float) -> np.ndarray:
    return np.concatenate(([0.0], np.cumsum(0.5 * dt * (f[1:] + f[:-1]))))


def test_power_balance_with_constant_torque_and_damping() -> None:
    """E(t) - E(0) = int T_M w_M - D_M w_M^2 - D_L w_L^2 dt (T_s does no net work).

    The integral is a trapezoid on the samples, whose error is O(dt^2). Its
    smooth leading term is estimated by Richardson, (I_dt - I_2dt) / 3, from the
    same samples. What Richardson leaves is O(dt^4) plus O(dt^3) from each panel
    holding an impact (where the integrand's second derivative jumps): measured
    8 %, 2.5 %, 1.5 % of the estimate at dt = 0.5, 0.1, 0.05 ms. At dt = 0.1 ms
    10 % is allowed; a wrong damping or input term would leave a residual
    orders of magnitude above the estimate.
    """
    p = PlantParams(eps=6e-3)
    T_M = 0.05
    dt = 1e-4
    n = 10_000
    tr = simulate_plant(p, TorqueInput(T_M), n * dt, dt=dt, x0=(0.0, 0.0, 0.0, -2.0))
    assert tr.events >= 20
    power = T_M * tr.omega_M - p.D_M * tr.omega_M**2 - p.D_L * tr.omega_L**2
    E = energy(p, tr)
    dE = E - E[0]
    fine = _trapezoid_cumulative(power, dt)[::2]
    coarse = _trapezoid_cumulative(power[::2], 2 * dt)
    richardson = (fine - coarse) / 3.0
    residual = dE[::2] - fine
    # The trapezoid error is resolvable (not lost in rounding) but small
    # compared with the energy exchanged ...
    assert 1e-12 < np.max(np.abs(richardson)) < 1e-4 * np.max(np.abs(dE))
    # ... and the balance closes once it is accounted for.
    np.testing.assert_allclose(residual, richardson, rtol=0, atol=0.1 * np.max(np.abs(richardson)))


def test_damped_contact_never_pulls_and_is_zero_in_the_gap() -> None:
    p = BENCH_A.replace(c_contact=0.05)
    n = 4000
    w_ref = 10.0 * np.sin(2.0 * np.pi * 2.0 * np.arange(n) * DT)
    tr = simulate_plant(p, VelocityPI(0.2, 2.0, w_ref), n * DT)
    dth = tr.dtheta
    inside = np.abs(dth) <= p.eps
    assert np.all(tr.T_s * np.sign(dth) >= 0.0)
    assert np.all(tr.T_s[inside] == 0.0)
    assert np.count_nonzero(inside) > 100
    # Contact samples: the unclipped law K dz + c ddth where it pushes.
    law = p.K * dz_numpy(dth, p.eps) + p.c_contact * (tr.omega_M - tr.omega_L)
    pushing = ~inside & (law * np.sign(dth) > 0.0)
    np.testing.assert_allclose(tr.T_s[pushing], law[pushing], rtol=1e-12, atol=1e-14)
    assert np.count_nonzero(pushing) > 100


def test_rest_in_the_middle_of_the_dead_zone_transmits_nothing_until_contact() -> None:
    """Free motor run-up J_M w' = T - D_M w until theta_M = eps (closed form)."""
    p = BENCH_A
    T = 0.02
    n = 200
    tr = simulate_plant(p, TorqueInput(T), n * DT)
    tau = p.J_M / p.D_M

    def theta_free(t: float) -> float:
        # (T/D_M) tau (x - 1 + exp(-x)), x = t/tau, summed as its series to
        # avoid the cancellation of the closed form at small t.
        x, term, acc = t / tau, 1.0, 0.0
        for m in range(1, 60):
            term *= -x / m
            if m >= 2:
                acc += term
        return T / p.D_M * tau * acc

    t_contact = brentq(lambda t: theta_free(t) - p.eps, 0.0, 1.0, xtol=1e-15)
    free = tr.t < t_contact
    assert 10 < np.count_nonzero(free) < n - 10
    assert tr.T_s[0] == 0.0
    assert np.all(tr.T_s[free] == 0.0)
    assert np.all(tr.theta_L[free] == 0.0) and np.all(tr.omega_L[free] == 0.0)
    theta_M = np.array([theta_free(t) for t in tr.t[free]])
    np.testing.assert_allclose(tr.theta_M[free], theta_M, rtol=1e-12, atol=1e-18)
    # The first sample after the closed-form contact instant is in contact
    # (the load is then knocked ahead and may separate again).
    k_c = int(np.count_nonzero(free))
    assert tr.T_s[k_c] > 0.0 and tr.omega_L[k_c] > 0.0
    assert tr.events >= 1


def test_initial_state_locations_and_validation() -> None:
    p = BENCH_A
    assert int(initial_state(p)[4]) == LOC_FREE_IN
    assert int(initial_state(p, (0.01, 0.0, 0.0, 0.0))[4]) == LOC_POS
    with pytest.raises(ParameterError, match="x0"):
        initial_state(p, (0.0, 0.0, 0.0))
    with pytest.raises(ParameterError, match="x0"):
        initial_state(p, (0.0, math.nan, 0.0, 0.0))
    with pytest.raises(ParameterError, match="dt"):
        plant_table(p, 100.0)


# --------------------------------------------------------------------------- event location

# Degree 12, as the slow path uses for BENCH-A (rho h = 0.22); h = 0.5 ms.
NT_EVENT, T_EVENT = 13, 5e-4
# Newton stops at |step| <= 1e-15 of the interval end; the polynomial's
# rounding (13 terms, coefficients of one sign order) moves its zero by a few
# 1e-16 T: 1e-13 T leaves a wide margin and is still far below what a located
# event needs (the plant's states change by ~1e-13 relative over it).
ATOL_ROOT = 1e-13 * T_EVENT


def _poly_coefficients(rng: np.random.Generator, r: float, sign: float) -> np.ndarray:
    """sign (r - t) q(t) with q > 0 on [0, T] (q = 1 + small random terms in t / T)."""
    q = np.zeros(NT_EVENT - 1)
    q[0] = 1.0
    q[1:] = rng.uniform(-0.4, 0.4, NT_EVENT - 2) / np.arange(1, NT_EVENT - 1) ** 2
    q /= T_EVENT ** np.arange(NT_EVENT - 1)
    return sign * np.convolve([r, -1.0], q)  # ascending powers of t


def test_root_finder_locates_a_placed_root() -> None:
    """_root on [0, T] with an exact factor (r - t): found to ATOL_ROOT, both sign conventions."""
    rng = np.random.default_rng(20240611)
    for case in range(400):
        sign = 1.0 if case % 2 == 0 else -1.0
        r = rng.uniform(0.02, 0.98) * T_EVENT
        w = np.zeros(STATE_SIZE)
        w[:NT_EVENT] = rng.uniform(0.5, 20.0) * _poly_coefficients(rng, r, sign)
        v_lo, v_hi = w[0], np.polynomial.polynomial.polyval(T_EVENT, w[:NT_EVENT])
        t = _root(w, 0, 0.0, T_EVENT, NT_EVENT, v_lo, v_hi, sign)
        assert abs(t - r) <= ATOL_ROOT, (case, t, r)


def _first_negative(a: np.ndarray, T: float) -> float:
    """Earliest t in [0, T] with sum a_n t^n < 0: a dense scan refined by brentq, or inf."""
    t = np.linspace(0.0, T, 20_001)
    g = np.polynomial.polynomial.polyval(t, a)
    neg = np.flatnonzero(g < 0.0)
    if neg.size == 0:
        return math.inf
    i = int(neg[0])
    if i == 0:
        return 0.0
    return brentq(lambda x: np.polynomial.polynomial.polyval(x, a), t[i - 1], t[i], xtol=1e-20)


def test_first_crossing_equals_a_dense_scan() -> None:
    """_first_crossing on guards with one extremum in the step (as rho h <= 0.5 gives).

    The guards are quadratics a + b t + c t^2 plus small higher terms: far from
    zero (the bound's shortcut), crossing once, dipping below zero and back
    (the first root counts), starting on the boundary moving in or out. The
    reference is a dense scan (20001 points) refined by brentq; cases whose
    extremum comes within 1e-6 of zero are skipped (a dip that narrow could
    fall between the scan points of the reference).
    """
    rng = np.random.default_rng(20240612)
    kinds = ("far", "cross", "dip", "boundary")
    seen = {"inf": 0, "root": 0}
    for case in range(800):
        kind = kinds[case % len(kinds)]
        u = rng.uniform(-1.0, 1.0, 3)
        a = np.zeros(NT_EVENT)
        if kind == "far":
            a[:3] = 3.0 + u[0], u[1], u[2]
        elif kind == "cross":
            a[:3] = 0.5 + 0.5 * u[0], -2.0 + u[1], u[2]
        elif kind == "dip":
            a[:3] = 0.2 + 0.1 * u[0], -2.0 + 0.5 * u[1], 3.0 + u[2]
        else:
            a[:3] = 0.0, u[1], 2.0 * u[2]
        a[3:] = 0.05 * rng.uniform(-1.0, 1.0, NT_EVENT - 3) / np.arange(3, NT_EVENT) ** 2
        a /= T_EVENT ** np.arange(NT_EVENT)  # the features fall inside [0, T]
        tc = np.linspace(0.0, T_EVENT, 20_001)
        gmin = np.polynomial.polynomial.polyval(tc, a).min()
        if kind != "boundary" and abs(gmin) < 1e-6:
            continue
        w = np.zeros(STATE_SIZE)
        w[_W_G : _W_G + NT_EVENT] = a
        w[_W_DG : _W_DG + NT_EVENT - 1] = np.arange(1, NT_EVENT) * a[1:]
        t = _first_crossing(w, T_EVENT, NT_EVENT)
        ref = _first_negative(a, T_EVENT)
        if math.isinf(ref):
            assert math.isinf(t), (case, kind, t)
            seen["inf"] += 1
        else:
            assert abs(t - ref) <= ATOL_ROOT, (case, kind, t, ref)
            seen["root"] += 1
    # Both outcomes are exercised, most cases are kept.
    assert min(seen.values()) >= 100 and sum(seen.values()) >= 600, seen


# --------------------------------------------------------------------------- properties

reals = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)
half_widths = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)


@settings(deadline=None)
@given(x=reals, eps=half_widths)
def test_dead_zone_is_odd_and_zero_inside(x: float, eps: float) -> None:
    assert dead_zone(-x, eps) == -dead_zone(x, eps)
    if abs(x) <= eps:
        assert dead_zone(x, eps) == 0.0
    else:
        assert np.sign(dead_zone(x, eps)) in (np.sign(x), 0.0)
        assert abs(dead_zone(x, eps)) <= abs(x)


@settings(deadline=None)
@given(x=reals, y=reals, eps=half_widths)
def test_dead_zone_is_1_lipschitz(x: float, y: float, eps: float) -> None:
    # x -/+ eps rounds once per operand: allow 2 ulp of the largest magnitude.
    ulp = 2.0 * np.spacing(max(abs(x), abs(y), eps))
    assert abs(dead_zone(x, eps) - dead_zone(y, eps)) <= abs(x - y) + ulp


@settings(deadline=None)
@given(theta=st.floats(min_value=-1e3, max_value=1e3, allow_nan=False), bits=st.integers(1, 32))
def test_quantize_error_is_at_most_half_a_count(theta: float, bits: int) -> None:
    q = 2.0 * math.pi / 2.0**bits
    y = quantize(theta, q)
    counts = y / q
    # theta / q and q * n each round once: a relative 4 ulp of |theta| suffices.
    slack = 4.0 * np.spacing(abs(theta) + q)
    assert abs(y - theta) <= 0.5 * q + slack
    assert abs(counts - round(counts)) <= 4.0 * np.spacing(abs(counts))
    assert quantize(theta, 0.0) == theta


def _rk4_clipped_contact(p: PlantParams, x0, T_M: float, T_ext: float, h: float, n: int):
    """Fine fixed-step RK4 of the ElastoBacklash law written out directly.

    Returns the state after n steps and the number of contact on/off toggles.
    """
    J_M, J_L, D_M, D_L, K, eps, c = p.J_M, p.J_L, p.D_M, p.D_L, p.K, p.eps, p.c_contact

    def f(x):
        dth, dw = x[0] - x[1], x[2] - x[3]
        if dth > eps:
            ts = max(K * (dth - eps) + c * dw, 0.0)
        elif dth < -eps:
            ts = min(K * (dth + eps) + c * dw, 0.0)
        else:
            ts = 0.0
        return (x[2], x[3], (T_M - D_M * x[2] - ts) / J_M, (ts - D_L * x[3] + T_ext) / J_L), ts

    x = list(x0)
    toggles, was_on = 0, None
    for _ in range(n):
        k1, ts = f(x)
        k2, _ = f([x[j] + 0.5 * h * k1[j] for j in range(4)])
        k3, _ = f([x[j] + 0.5 * h * k2[j] for j in range(4)])
        k4, _ = f([x[j] + h * k3[j] for j in range(4)])
        x = [x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]) for j in range(4)]
        on = ts != 0.0
        toggles += was_on is not None and on != was_on
        was_on = on
    return np.array(x), toggles


def test_two_damped_contacts_inside_one_period_match_fine_rk4() -> None:
    """Clipped (released) contact that re-engages twice within one 0.5 ms period.

    Found by a random search against `simulate_plant_reference`, which misses
    the short first contact here (its documented graze limitation: off by
    1.3e-4 rad/s). Provenance of the truth: fixed-step RK4 of the contact law
    with 20000 steps per period; 5000 -> 20000 -> 80000 steps change the state
    by < 1e-7 rad/s and 3e-11 rad (first order at the law's kinks).
    """
    p = PlantParams(
        J_M=5.333e-4, J_L=1.56e-3, D_M=0.0, D_L=0.0, K=551.6, eps=1e-7, c_contact=0.0615
    )
    x0 = (-7.0318e-6, 0.0, 4.4581, 4.3810)  # dtheta < -eps, clipped: released
    T_M, T_ext = -0.1697, 0.0828
    tr = simulate_plant(p, TorqueInput(T_M), 2 * DT, T_Lm=T_ext, x0=x0)
    assert tr.T_s[0] == 0.0
    x1 = np.array([tr.theta_M[1], tr.theta_L[1], tr.omega_M[1], tr.omega_L[1]])
    truth, toggles = _rk4_clipped_contact(p, x0, T_M, T_ext, DT / 20_000, 20_000)
    assert toggles >= 3  # on, off, on again: two contacts in the period
    np.testing.assert_allclose(x1[:2], truth[:2], rtol=0, atol=1e-10)
    np.testing.assert_allclose(x1[2:], truth[2:], rtol=0, atol=1e-6)
