"""FRF fit that gets the damping right: errors in variables, closed loop, modal CIs.

Logs from ``tests/ident/generators.py`` (`frf_log`: the linear plant written
there, ZOH by scipy, a light PI velocity loop on quantized angles, white
measurement noise on the logged torque). Truth: the modal quantities of the
generating parameters by `twoinertia.model.resonances` (poles and zeros of
the state space). Plants differ from Table I in ratio, stiffness and damping.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ident.generators import FrfSpec, frf_log
from twoinertia import model
from twoinertia.ident import Log, estimate_frf, fit_two_inertia

NOISE = 2e-3  # N m, measurement noise on tau_M (the issue's)
# The requirement.
ZETA_RTOL = 0.10
J_K_RTOL = 0.01
# A modal estimate within this many of its standard errors (plus rounding).
Z_MAX = 4.0

PLANTS = {
    "Table I": FrfSpec(torque_noise=NOISE),
    "heavy load": FrfSpec(J_M=2e-3, J_L=5e-3, K=300.0, D_M=5e-3, D_L=2e-2, torque_noise=NOISE),
    "light load": FrfSpec(
        J_M=1.6e-3, J_L=0.8e-3, K=120.0, D_M=8e-3, D_L=1.5e-2, torque_noise=NOISE
    ),
    "stiff": FrfSpec(
        J_M=1e-3, J_L=2e-3, K=1000.0, D_M=2e-2, D_L=5e-3, f_max=800.0, torque_noise=NOISE
    ),
}
MODAL = ("f_resonance_Hz", "zeta_resonance", "f_antiresonance_Hz", "zeta_antiresonance")


def _log(d: dict, with_r: bool = False) -> Log:
    return Log(
        t=d["t"],
        tau_M=d["tau_M"],
        theta_M=d["theta_M"],
        theta_L=d["theta_L"],
        r=d["r"] if with_r else None,
    )


@pytest.mark.parametrize("name", list(PLANTS))
def test_periodic_errors_in_variables_fit_meets_the_requirement(name):
    spec = PLANTS[name]
    frf = estimate_frf(_log(frf_log(spec)), period=round(spec.period / spec.dt))
    fit = fit_two_inertia(frf)
    assert fit.eiv
    for k in ("J_M", "J_L", "K"):
        np.testing.assert_allclose(getattr(fit, k), getattr(spec, k), rtol=J_K_RTOL, err_msg=k)
    truth = model.resonances(spec.params)
    for k in ("zeta_resonance", "zeta_antiresonance"):
        np.testing.assert_allclose(fit.modal[k], truth[k], rtol=ZETA_RTOL, err_msg=k)
    for k in MODAL:
        z = abs(fit.modal[k] - truth[k]) / fit.modal_std[k]
        assert z < Z_MAX, (k, z)
        lo, hi = fit.ci(k)
        assert lo < fit.modal[k] < hi


def test_input_noise_biases_the_plain_ratio_fit_not_the_eiv_one():
    # Weak excitation: at 0.01 N m RMS over 800 lines the 2e-3 N m noise on
    # tau_M is felt; weighting the ratio by its own noisy magnitude pulls J, K.
    spec = replace(PLANTS["Table I"], amplitude=0.01)
    frf = estimate_frf(_log(frf_log(spec)), period=round(spec.period / spec.dt))
    eiv, ratio = fit_two_inertia(frf), fit_two_inertia(frf, eiv=False)
    err = {f: abs(f.K / spec.K - 1) for f in (eiv, ratio)}
    assert err[eiv] < 0.3 * err[ratio]
    assert err[eiv] < J_K_RTOL


def test_joint_input_output_estimate_removes_the_h1_bias_of_a_closed_loop_log():
    spec = replace(PLANTS["Table I"], excitation="random", amplitude=0.01, n_periods=16)
    d = frf_log(spec)
    h1 = estimate_frf(_log(d))
    joint = estimate_frf(_log(d, with_r=True))
    assert h1.method == "welch" and joint.method == "welch-r"
    k_h1 = fit_two_inertia(h1).K / spec.K - 1
    k_joint = fit_two_inertia(joint).K / spec.K - 1
    # H1 = S_uy / S_uu is attenuated by the noise on u: |H| low, K high.
    assert k_h1 > 2 * J_K_RTOL
    assert abs(k_joint) < J_K_RTOL


def test_poorly_determined_dampings_are_flagged():
    # The stiff plant's antiresonance damping (zeta 0.0018) is barely seen at
    # weak excitation: D_L's relative standard error exceeds 20 %.
    spec = replace(PLANTS["stiff"], amplitude=0.01)
    fit = fit_two_inertia(estimate_frf(_log(frf_log(spec)), period=round(spec.period / spec.dt)))
    assert "D_L" in fit.poorly_determined
    assert any(n.startswith("D_L is poorly determined") for n in fit.notes)
    d = fit.to_dict()
    assert d["poorly_determined"] == fit.poorly_determined
    assert (
        d["ci"]["zeta_antiresonance"][0]
        < d["zeta_antiresonance"]
        < d["ci"]["zeta_antiresonance"][1]
    )
