"""Tests of `twoinertia.analysis`: the linear loop against the compiled engine and the theory.

References: the compiled closed loop (`twoinertia.engine.simulate`) on the
linear plant, which shares the controller kernel but not the linear model;
closed-loop eigenvalues with the loop gain scaled (the definition of a gain
margin); python-control (controller model, DC gain); the closed form of the
rigid-body loop gain ``-D_M/(D_M + D_L)`` derived in `twoinertia.design`; the
describing function of a dead zone from python-control's numerical
`describing_function`; long simulations with backlash for the limit cycles.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from conftest import DT, TABLE_I
from twoinertia.analysis import (
    controller_ss,
    dead_zone_describing_function,
    limit_cycles,
    linear_loop,
    loop_report,
    step_response,
)
from twoinertia.blocks import LowPass1
from twoinertia.controller import ControllerDesign, controller_step
from twoinertia.engine import simulate
from twoinertia.params import PlantParams

LINEAR = TABLE_I.replace(eps=0.0)
DESIGN = ControllerDesign(
    nominal=TABLE_I, f_vel_Hz=50.0, f_dob_Hz=50.0, f_torque_Hz=20.0, f_ldob_Hz=20.0, delay=True
)
# Linear model vs the compiled loop on the linear plant: both exact, rounding only.
MODEL_ATOL_NM = 1e-9
# Gain bounds are checked 10 % inside and outside (the brief's tolerance).
GAIN_FACTOR = 1.1


def test_controller_ss_is_the_compiled_step_exactly() -> None:
    ss = controller_ss(DESIGN)
    rng = np.random.default_rng(4)
    u = rng.normal(size=(4, 300))
    t = np.arange(300) * DT
    y_lti = control.forced_response(ss, T=t, U=u).outputs
    state = DESIGN.initial_state()
    y = np.array([controller_step(DESIGN.coef, state, *u[:, k]) for k in range(300)])
    np.testing.assert_allclose(y, np.ravel(y_lti), rtol=1e-12, atol=1e-12 * np.max(abs(y)))


def test_closed_loop_tracks_a_constant_reference_exactly() -> None:
    rep = loop_report(DESIGN, LINEAR, sensors=DESIGN.sensors())
    T_s_dc = control.dcgain(rep.closed_loop_ss()[0, 0])
    assert T_s_dc == pytest.approx(1.0, rel=1e-9)  # integral action of the torque PI


@pytest.mark.parametrize("velocity", ["estimated", "ideal"])
def test_step_response_of_the_linear_loop_is_the_compiled_closed_loop(velocity: str) -> None:
    """The analysed model is the code that runs: same step, same joint torque."""
    sensors = DESIGN.sensors() if velocity == "estimated" else None
    loop = linear_loop(DESIGN, LINEAR, True, sensors)
    st = step_response(loop, 1.0, 50.0, 0.3)
    n = st.t.size
    ref = LowPass1(50.0, DT).simulate(np.ones(n))
    tr = simulate(LINEAR, DESIGN, ref, n * DT, sensors=sensors)
    np.testing.assert_allclose(tr.T_s, st.T_s, rtol=0, atol=MODEL_ATOL_NM)
    np.testing.assert_allclose(tr.extra["T_M_cmd"], st.T_M, rtol=0, atol=MODEL_ATOL_NM)


def _growth(torque_gain: float, n: int = 6000) -> float:
    """RMS of T_s in the last quarter over the second quarter after a torsion kick."""
    tr = simulate(
        LINEAR,
        DESIGN,
        np.zeros(n),
        n * DT,
        sensors=DESIGN.sensors(),
        torque_gain=torque_gain,
        x0=(0.01, 0.0, 0.0, 0.0),
    )
    q = n // 4
    a = np.sqrt(np.mean(tr.T_s[q : 2 * q] ** 2))
    b = np.sqrt(np.mean(tr.T_s[-q:] ** 2))
    return float(b / a)


def test_reported_gain_margin_is_where_the_simulated_loop_loses_stability() -> None:
    """Scale the motor's torque constant to the gain margin: stable 10 % below, unstable above."""
    rep = loop_report(DESIGN, LINEAR, sensors=DESIGN.sensors())
    k = 10.0 ** (rep.gain_margin_dB / 20.0)
    assert math.isfinite(k) and k > 1.0
    assert _growth(k / GAIN_FACTOR) < 1.0
    assert _growth(k * GAIN_FACTOR) > 1e3


def test_conditional_stability_is_reported_only_when_lower_gains_destabilize() -> None:
    """The definition, checked by eigenvalues on a dense grid of gains below 1."""
    rep = loop_report(DESIGN, LINEAR, sensors=DESIGN.sensors())
    unstable_below = [
        k for k in np.geomspace(1e-3, 0.999, 200) if rep.loop.max_pole_radius(k) >= 1.0
    ]
    assert rep.conditionally_stable == bool(unstable_below)
    if not unstable_below:
        assert rep.gain_margin_low_dB == -math.inf


def test_phase_margin_is_given_at_every_gain_crossover() -> None:
    rep = loop_report(DESIGN, LINEAR, sensors=DESIGN.sensors())
    L = rep.loop.loop_response(np.array([f for f, _ in rep.phase_margins]))
    np.testing.assert_allclose(np.abs(L), 1.0, atol=2e-2)  # linear interpolation on the grid
    for (_, pm), Lw in zip(rep.phase_margins, L, strict=True):
        assert abs(((math.degrees(np.angle(Lw)) + 180.0 - pm) + 180.0) % 360.0 - 180.0) < 2.0


@pytest.mark.parametrize(("D_M", "D_L"), [(1e-2, 1e-2), (3e-2, 1e-2), (5e-3, 2e-2)])
def test_actuator_loop_gain_at_dc_is_the_motor_share_of_the_damping(D_M: float, D_L: float) -> None:
    """JTC with a free load regulates T_s_hat = 0, so u = D_M omega: L(0) = -D_M/(D_M + D_L)."""
    p = TABLE_I.replace(D_M=D_M, D_L=D_L, eps=0.0)
    d = DESIGN.replace(nominal=p.replace(eps=6e-3))
    L0 = complex(linear_loop(d, p, True, d.sensors()).loop_response(np.array([1e-5]))[0])
    assert L0.real == pytest.approx(-D_M / (D_M + D_L), rel=1e-4)
    assert abs(L0.imag) < 1e-4 * abs(L0)


def test_torque_loop_gain_margin_is_where_scaled_pi_gains_destabilize() -> None:
    """L_t at the PI output: scaling both PI gains by g destabilizes at g = 1/|L_t| on -1's axis.

    K_p and K_i scale by g when w -> w sqrt(g) and zeta -> zeta sqrt(g).
    """
    d = DESIGN.replace(f_vel_Hz=100.0, f_dob_Hz=150.0)
    loop = linear_loop(d, LINEAR, True, d.sensors())
    f = np.geomspace(0.1, 999.0, 3000)
    Lt = loop.torque_loop_response(f)
    crossings = [
        -1.0 / Lt.real[i] for i in np.flatnonzero(np.diff(np.sign(Lt.imag)) != 0) if Lt.real[i] < 0
    ]
    g = min(c for c in crossings if c > 1.0)

    def radius(factor: float) -> float:
        s = math.sqrt(factor)
        scaled = d.replace(f_torque_Hz=d.f_torque_Hz * s, torque_zeta=d.torque_zeta * s)
        return linear_loop(scaled, LINEAR, True, d.sensors()).max_pole_radius()

    assert radius(g / GAIN_FACTOR) < 1.0
    assert radius(g * GAIN_FACTOR) > 1.0


# --------------------------------------------------------------------------- limit cycles


@pytest.mark.parametrize("eps", [1e-3, 6e-3])
def test_dead_zone_describing_function_matches_python_control(eps: float) -> None:
    """Closed form vs python-control's numerical describing function of the same dead zone."""
    A = np.array([1.2, 2.0, 5.0, 20.0]) * eps

    def dz(x: float) -> float:
        return x - eps if x > eps else (x + eps if x < -eps else 0.0)

    numeric = np.ravel([control.describing_function(dz, a, num_points=2000).real for a in A])
    np.testing.assert_allclose(dead_zone_describing_function(A, eps), numeric, atol=2e-4)
    assert dead_zone_describing_function(0.5 * eps, eps) == 0.0


def _torsion_amplitude(
    p: PlantParams, d: ControllerDesign, x0: tuple[float, float, float, float], n: int
) -> float:
    """Half the peak-to-peak torsion over the last fifth of a run with T_ref = 0 from ``x0``."""
    tr = simulate(p, d, np.zeros(n), n * DT, sensors=d.sensors(), x0=x0)
    dth = tr.dtheta[-n // 5 :]
    return float(0.5 * (np.max(dth) - np.min(dth)))


def _on_cycle(amplitude: float, f_Hz: float) -> tuple[float, float, float, float]:
    """Start of ``dtheta = A sin(w t)``: zero torsion, torsion rate A w split between the sides."""
    v = 0.5 * amplitude * 2.0 * math.pi * f_Hz
    return (0.0, 0.0, v, -v)


def test_no_limit_cycle_is_predicted_for_a_well_damped_design_and_none_appears() -> None:
    """A kick across the gap decays: the torsion ends at rest inside the dead zone."""
    p = TABLE_I
    assert limit_cycles(linear_loop(DESIGN, p, True, DESIGN.sensors())) == []
    assert _torsion_amplitude(p, DESIGN, (3.0 * p.eps, 0.0, 0.0, 0.0), 20000) < 0.1 * p.eps
    assert _torsion_amplitude(p, DESIGN, _on_cycle(5.0 * p.eps, 100.0), 20000) < 0.1 * p.eps


def test_predicted_unstable_cycle_separates_decay_from_growth_in_simulation() -> None:
    """An aggressive velocity loop (250 Hz, unstable in contact) has a threshold amplitude.

    The describing function predicts an unstable cycle of amplitude A* at f*:
    smaller oscillations fall into the gap (where the motor is decoupled and the
    loop stable) and die out, larger ones grow (the contact loop is unstable).
    Started on the cycle (torsion rate A 2 pi f*), the simulated threshold lies
    between 0.7 and 0.9 A* (measured); the prediction is approximate (sampled
    nonlinearity, first harmonic only), so it is checked at 0.6 A* and 1.5 A*.
    """
    p = TABLE_I
    d = ControllerDesign(
        nominal=p, f_vel_Hz=250.0, f_dob_Hz=250.0, f_torque_Hz=10.0, f_ldob_Hz=20.0, delay=True
    )
    (lc,) = limit_cycles(linear_loop(d, p, True, d.sensors()))
    assert not lc.stable and lc.amplitude_rad > p.eps
    assert _torsion_amplitude(p, d, _on_cycle(0.6 * lc.amplitude_rad, lc.f_Hz), 8000) < p.eps
    grown = _torsion_amplitude(p, d, _on_cycle(1.5 * lc.amplitude_rad, lc.f_Hz), 8000)
    assert grown > 100.0 * lc.amplitude_rad
