"""Design and linear analysis of the Fig. 7 loop (reference values from python-control)."""

import control
import numpy as np
import pytest

from twoinertia import PlantParams
from twoinertia.analysis import controller_ss, export_control, loop_report
from twoinertia.controller import ControllerDesign, controller_step
from twoinertia.design import MAX_MS, check_design, design_controller
from twoinertia.errors import DesignError

P = PlantParams()
LIN_TOL = 1e-12


def test_controller_ss_is_the_compiled_step_exactly():
    d = ControllerDesign(nominal=P)
    ss = controller_ss(d)
    rng = np.random.default_rng(4)
    u = rng.normal(size=(4, 300))
    t = np.arange(300) * d.dt
    y_lti = control.forced_response(ss, T=t, U=u).outputs
    state = d.initial_state()
    y = np.array([controller_step(d.coef, state, *u[:, k]) for k in range(300)])
    np.testing.assert_allclose(y, np.ravel(y_lti), rtol=LIN_TOL, atol=LIN_TOL * np.max(abs(y)))


def test_closed_loop_tracks_a_constant_reference_exactly():
    rep = loop_report(ControllerDesign(nominal=P), P, delay=True)
    T_s_dc = control.dcgain(rep.closed_loop[0, 0])
    assert T_s_dc == pytest.approx(1.0, rel=1e-9)  # integral action of the torque PI


def test_default_design_picks_the_highest_bandwidth_meeting_the_margin():
    d = design_controller(P)
    rep = loop_report(d, P, delay=True)
    assert rep.stable and rep.sensitivity_peak <= MAX_MS
    assert d.f_rfob_Hz == 50.0  # the paper's RFOB cutoff


def test_export_control_gives_discrete_python_control_systems():
    out = export_control(ControllerDesign(nominal=P))
    for key in (
        "DOB",
        "RFOB",
        "LDOB",
        "Q_FF",
        "PD",
        "PI",
        "C_P",
        "inv_K",
        "velocity",
        "controller",
        "plant",
        "loop",
        "closed_loop",
    ):
        assert out[key].dt == pytest.approx(5e-4), key
    # Named signals of Fig. 7 on every block.
    assert list(out["RFOB"].input_labels) == ["T_M", "omega_M"]
    assert list(out["RFOB"].output_labels) == ["T_s_hat"]
    assert list(out["PI"].input_labels) == ["T_s_err"]
    # RFOB at DC: Q u - Q (J s + D) omega -> [1, -D_Mn].
    np.testing.assert_allclose(np.ravel(control.dcgain(out["RFOB"])), [1.0, -P.D_M], rtol=1e-9)


def test_unstable_design_is_an_error_or_a_loud_warning():
    bad = ControllerDesign(nominal=P, f_torque_Hz=150.0)
    with pytest.raises(DesignError, match="f_torque_Hz"):
        check_design(bad)
    with pytest.warns(RuntimeWarning, match="unstable"):
        check_design(bad, force=True)


def test_a_plant_too_stiff_for_the_sampling_rate_is_rejected_with_the_reason():
    stiff = PlantParams(K=3000.0)  # resonance 380 Hz at 2 kHz sampling
    with pytest.raises(DesignError, match="resonance, 380 Hz"):
        design_controller(stiff)
