"""Tests of the contact estimate of the backlash width (twoinertia.ident.contact).

Reference values: the true ``eps`` and transmitted torque ``T_s`` of the logs of
``tests/ident/generators.py`` (the exact plant under controllers written
there, not the project's experiments), and, for the torque balance, the
motor-side equation evaluated in the test from the generator's true
velocities. The matrix subset here is representative; the full matrix and the
200-cell coverage run in ``benchmarks/bench_ident.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize

from ident.generators import ReversalSpec, reversal_log
from ident.matrix import ISSUE_CELLS, LIMIT_REL, cell, evaluate, random_cells
from twoinertia.ident import Log, LogError, identify_backlash
from twoinertia.ident.contact import _level, backlash_angle, torque_balance

# The balance is exact up to O(dt^2) terms of the difference formulas; with the
# impacts' ringing at a few hundred Hz that is a few 1e-3 of the impact torque.
BALANCE_ATOL = 2e-3  # N m, in settled contact
# The backlash angle in settled contact equals +-eps up to the same terms / K.
ANGLE_ATOL = 2e-6  # rad
# A smaller coverage run than the benchmark's 200 cells: 30 cells, >= 80 %
# (95 % intervals; 24 of 30 has binomial probability < 1e-3 at 95 % coverage).
COVERAGE_CELLS = 30
COVERAGE_MIN = 0.8
# The paper's eq. (1) on the issue's cells: off by more than this.
PAPER_BIAS_MIN = {"issue: impact ringing": 0.15, "issue: Coulomb load, sine": 0.08}


def _log(d: dict) -> Log:
    return Log(t=d["t"], tau_M=d["tau_M"], theta_M=d["theta_M"], theta_L=d["theta_L"])


@pytest.fixture(scope="module")
def exact_run():
    # 48-bit encoders: angles exact for the purpose, no torque noise.
    spec = ReversalSpec(K=300.0, accel=40.0, speed=2.0, bits=48, F_c=0.02)
    return spec, reversal_log(spec)


def _settled(T_s: np.ndarray, dt: float, hold: float = 0.03) -> np.ndarray:
    """Samples in contact (T_s != 0) for at least ``hold`` seconds on both sides."""
    k = int(hold / dt)
    on = T_s != 0.0
    run = np.convolve(on, np.ones(2 * k + 1), mode="same") == 2 * k + 1
    return run


def test_torque_balance_is_the_motor_side_equation(exact_run):
    spec, d = exact_run
    log = _log(d)
    T_s = torque_balance(log, spec.params)
    # Independent: J_M domega/dt = tau - D_M omega - T_s with the true sampled
    # velocities (trapezoid over [t_{k-1}, t_{k+1}]), written here.
    w = d["omega_M"]
    tau = d["tau_M"]
    p = spec.params
    ref = 0.5 * (tau[1:-1] + tau[:-2]) - p.J_M * (w[2:] - w[:-2]) / (2 * spec.dt) - p.D_M * w[1:-1]
    ok = _settled(d["T_s"], spec.dt)[1:-1]
    assert np.count_nonzero(ok) > 200
    np.testing.assert_allclose(T_s[ok], d["T_s"][1:-1][ok], rtol=0, atol=BALANCE_ATOL)
    np.testing.assert_allclose(T_s[ok], ref[ok], rtol=0, atol=BALANCE_ATOL)


def test_backlash_angle_sits_at_plus_minus_eps_in_contact(exact_run):
    spec, d = exact_run
    log = _log(d)
    phi = backlash_angle(log, spec.params, torque_balance(log, spec.params))
    ok = _settled(d["T_s"], spec.dt)[1:-1]
    side = np.sign(d["T_s"][1:-1][ok])
    offset = np.median(phi[ok] - side * spec.eps)  # the encoders' zero offset
    np.testing.assert_allclose(phi[ok] - offset, side * spec.eps, rtol=0, atol=ANGLE_ATOL)
    # ... while the elastic deflection T_s/K on the same samples moves several times more.
    assert np.ptp(d["T_s"][1:-1][ok][side > 0] / spec.K) > 5 * ANGLE_ATOL


@pytest.mark.parametrize("side", [1, -1])
def test_level_of_a_chattering_window_counts_only_the_closed_samples(side):
    # Reference: the construction. Closed samples sit at phi = L with the open
    # angle x = L + T_s/K outside (T_s >= 0 pushing); open ones have phi = x
    # inside the gap. Two thirds open, as in the bouncing corner of the matrix.
    rng = np.random.default_rng(3)
    L, n = side * 5e-4 + 0.3, 300
    open_ = rng.random(n) < 2 / 3
    x = np.where(open_, L - side * rng.uniform(0, 8e-5, n), L + side * rng.uniform(0, 2e-5, n))
    phi = np.where(open_, x, L)
    assert abs(np.mean(phi) - L) > 1e-5  # the plain mean is pulled into the gap
    assert _level(phi, x, side) == pytest.approx(L, abs=1e-15)
    # With noise on phi the root still solves the fixed point, checked by brentq.
    noisy = phi + 1e-6 * rng.standard_normal(n)
    root = _level(noisy, x, side)

    def g(lv: float) -> float:
        return float(np.mean(noisy + side * np.maximum(side * (lv - x), 0.0))) - lv

    ref = scipy.optimize.brentq(g, L - 1e-3, L + 1e-3, xtol=1e-15)
    assert root == pytest.approx(ref, abs=1e-13)


REPRESENTATIVE = [
    "base",
    "a=500",
    "J_L/J_M=5",
    "K=30",
    "eps=0.5m",
    "sine",
    "16 bit",
    "noise=5mNm",
    "F_c=0.05",
    "damped contact",
    "P-pseudo, delay",
    "corner a=500 r=0.3 K=1000 eps=0.5m harsh",
    # A light load bouncing on a stiff gear through every contact phase.
    "corner a=5 r=0.3 K=1000 eps=0.5m",
    "corner a=5 r=5 K=30 eps=10m harsh",
    *ISSUE_CELLS,
]


def _cells() -> dict[str, ReversalSpec]:
    from ident.matrix import matrix_cells

    return matrix_cells()


@pytest.mark.parametrize("name", REPRESENTATIVE)
def test_contact_estimate_is_within_the_requirement(name):
    spec = _cells()[name]
    r = evaluate(spec)
    assert abs(r["bias_contact"]) <= r["limit"], (name, r["rel_contact"])
    assert r["n"] >= 5


@pytest.mark.parametrize("name", list(ISSUE_CELLS))
def test_the_issue_logs_fail_the_paper_estimators_not_the_contact_one(name):
    r = evaluate(ISSUE_CELLS[name])
    for m in ("angles", "integral"):
        assert r[f"rel_{m}"] > PAPER_BIAS_MIN[name], (m, r[f"rel_{m}"])
    assert abs(r["rel_contact"]) < LIMIT_REL


@pytest.mark.slow
def test_confidence_interval_coverage_on_random_cells():
    covered = 0
    for i, spec in enumerate(random_cells(COVERAGE_CELLS, seed=7)):
        try:
            covered += evaluate(spec, model_error=True, seed=i)["covered"]
        except LogError:
            pass  # counted as not covered
    assert covered / COVERAGE_CELLS >= COVERAGE_MIN


def test_model_uncertainty_widens_the_interval():
    spec = cell()
    log = _log(reversal_log(spec))
    plain = identify_backlash(log, model=spec.params)
    std = {"J_M": 0.01 * spec.J_M, "K": 0.01 * spec.K}
    wide = identify_backlash(log, model=spec.params, model_std=std)
    assert wide.eps == plain.eps
    half = (wide.eps_ci[1] - wide.eps_ci[0]) / 2
    assert half > 1.5 * (plain.eps_ci[1] - plain.eps_ci[0]) / 2
    # A model off by one standard error stays inside the wider interval.
    off = identify_backlash(log, model=spec.params.replace(J_M=1.01 * spec.J_M, K=1.01 * spec.K))
    assert wide.eps_ci[0] <= off.eps <= wide.eps_ci[1]
    assert abs(off.eps - plain.eps) > 0.1 * half
    with pytest.raises(ValueError, match="model_std key"):
        identify_backlash(log, model=spec.params, model_std={"J_L": 1.0})


def test_without_a_model_the_notes_say_how_large_the_bias_is():
    spec = ISSUE_CELLS["issue: impact ringing"]
    res = identify_backlash(_log(reversal_log(spec)))
    assert res.method == "angles" and "contact" not in res.estimates
    text = " ".join(res.notes)
    assert "impact compression" in text and "T_s/K" in text
    # The compression the note estimates explains most of the measured bias.
    comp = float(text.split("v_rel / (2 pi f_c) = ")[1].split(" mrad")[0]) * 1e-3
    assert 0.3 < comp / (res.eps - spec.eps) < 3.0


def test_default_is_the_contact_estimate_and_the_others_are_reported():
    spec = cell()
    res = identify_backlash(_log(reversal_log(spec)), model=spec.params)
    assert res.method == "contact"
    assert set(res.estimates) == {"contact", "angles", "integral"}
    d = res.to_dict()
    assert d["estimates"]["contact"]["eps"] == res.eps
    assert len(d["eps_ci"]) == 2 and d["eps_ci"][0] < spec.eps < d["eps_ci"][1]
    # t1 / t2 from T_s_hat: separation before contact, a crossing apart.
    for t1, t2, w in res.traversals:
        assert 0 < t2 - t1 < spec.period / 2
        assert w == pytest.approx(2 * spec.eps, rel=LIMIT_REL)


def test_a_model_that_does_not_fit_is_a_one_line_error():
    spec = cell()
    log = _log(reversal_log(spec))
    with pytest.raises(LogError) as info:
        identify_backlash(log, model=spec.params.replace(K=0.05 * spec.K), method="contact")
    assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match="needs the motor-side model"):
        identify_backlash(log, method="contact")


def test_requirement_limit_is_one_count_for_coarse_encoders():
    # The limit max(2 % eps, one count) of the matrix: a 16-bit count is 96 urad.
    assert math.isclose(cell(bits=16, eps=0.5e-3).count, 2 * math.pi / 2**16)
