"""Tests of `twoinertia.model`: the one linear two-inertia model, its FRFs, poles and resonances.

Reference values: the transfer-function polynomials of Fig. 3 written out in
this file (`closed_form_tf`, independent of the state-space matrices),
python-control (frequency response of `state_space`, ``c2d`` of it), numpy
eigenvalues and roots, and the closed forms sqrt(K (1/J_M + 1/J_L)) / 2 pi and
sqrt(K / J_L) / 2 pi (Table I: 69.11 Hz, 48.87 Hz).
"""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest

from twoinertia.model import discretize, frf, resonances, state_space, summary
from twoinertia.params import PlantParams
from twoinertia.plant import POS, mode_matrices

TABLE_I = PlantParams()
OTHER = PlantParams(J_M=2.0e-3, J_L=0.7e-3, D_M=5e-3, D_L=2e-2, K=150.0)
DAMPED = OTHER.replace(c_contact=0.03)


def closed_form_tf(p: PlantParams) -> tuple[control.TransferFunction, control.TransferFunction]:
    """theta_M/T_M and theta_L/T_M from the equations of Fig. 3 (contact, damping c)."""
    c = p.c_contact
    zm = [p.J_M, p.D_M + c, p.K]
    zl = [p.J_L, p.D_L + c, p.K]
    coupling = [c, p.K]
    delta = np.polysub(np.polymul(zm, zl), np.polymul(coupling, coupling))
    return control.tf(zl, delta), control.tf(coupling, delta)


def plant_tf(p: PlantParams) -> tuple[control.TransferFunction, control.TransferFunction]:
    return closed_form_tf(p)


def plant_ss(p: PlantParams) -> control.StateSpace:
    return state_space(p)


# Closed form vs (sI - A)^-1 B solved by python-control: both well conditioned
# away from DC (the lightly damped zero keeps |G| >= ~1e-2 of its neighbours);
# measured <= 1e-13.
RTOL_FRF = 1e-10
# Roots of a quartic vs eigenvalues of the 4x4 A: a few ulp of the spectral radius.
ATOL_POLES_REL = 1e-10
# The closed forms printed in the paper's Table I discussion, to 0.01 Hz.
F_RES_TABLE_I_HZ = 69.11
F_ANTI_TABLE_I_HZ = 48.87
ATOL_HZ_2_DECIMALS = 0.005


@pytest.mark.parametrize("params", [TABLE_I, OTHER, DAMPED], ids=["table-I", "other", "c_contact"])
def test_frf_matches_python_control_state_space(params: PlantParams) -> None:
    f_Hz = np.logspace(-1, 3, 400)
    G_M, G_L = frf(params, f_Hz)
    resp = control.frequency_response(plant_ss(params), 2 * np.pi * f_Hz)
    H = np.asarray(resp.complex)  # (outputs, inputs, frequencies)
    np.testing.assert_allclose(G_M, H[0, 0], rtol=RTOL_FRF, atol=0)
    np.testing.assert_allclose(G_L, H[1, 0], rtol=RTOL_FRF, atol=0)


@pytest.mark.parametrize("params", [TABLE_I, DAMPED], ids=["table-I", "c_contact"])
def test_frf_matches_the_closed_form_transfer_functions(params: PlantParams) -> None:
    f_Hz = np.linspace(1.0, 500.0, 300)
    G_M, G_L = frf(params, f_Hz)
    tf_M, tf_L = closed_form_tf(params)
    s = 2j * np.pi * f_Hz
    np.testing.assert_allclose(G_M, tf_M(s), rtol=RTOL_FRF, atol=0)
    np.testing.assert_allclose(G_L, tf_L(s), rtol=RTOL_FRF, atol=0)


def test_frf_shape_follows_the_resonance() -> None:
    """|theta_M/T_M| peaks at the resonance and dips at the antiresonance."""
    f_Hz = np.linspace(20.0, 120.0, 100_001)
    G_M, G_L = frf(TABLE_I, f_Hz)
    r = resonances(TABLE_I)
    assert abs(f_Hz[np.argmax(np.abs(G_M))] - r["f_resonance_Hz"]) < 0.1
    assert abs(f_Hz[np.argmin(np.abs(G_M))] - r["f_antiresonance_Hz"]) < 0.1
    assert abs(f_Hz[np.argmax(np.abs(G_L))] - r["f_resonance_Hz"]) < 0.1


@pytest.mark.parametrize("params", [TABLE_I, OTHER], ids=["table-I", "other"])
def test_poles_of_transfer_function_are_eigenvalues_of_the_contact_mode(
    params: PlantParams,
) -> None:
    A, _ = mode_matrices(params)
    eig = np.linalg.eigvals(A[POS])
    scale = np.max(np.abs(eig))
    for G in plant_tf(params):
        poles = G.poles()
        assert poles.size == 4
        # Match each pole to its nearest eigenvalue (both sets are simple).
        for z in poles:
            assert np.min(np.abs(eig - z)) <= ATOL_POLES_REL * scale
    np.testing.assert_allclose(
        np.sort_complex(control.poles(plant_ss(params))),
        np.sort_complex(eig),
        rtol=0,
        atol=ATOL_POLES_REL * scale,
    )


@pytest.mark.parametrize("p", [TABLE_I, DAMPED], ids=["table-I", "c_contact"])
def test_antiresonance_is_the_load_resonator_against_a_locked_motor(p: PlantParams) -> None:
    """The zeros of theta_M/T_M are the roots of J_L s^2 + (D_L + c) s + K."""
    z = np.roots([p.J_L, p.D_L + p.c_contact, p.K])
    z = z[z.imag > 0][0]
    r = resonances(p)
    np.testing.assert_allclose(r["f_antiresonance_Hz"], abs(z) / (2 * math.pi), rtol=1e-12)
    np.testing.assert_allclose(r["zeta_antiresonance"], -z.real / abs(z), rtol=1e-10)


@pytest.mark.parametrize("p", [TABLE_I, DAMPED], ids=["table-I", "c_contact"])
def test_resonance_damping_includes_the_contact_damping(p: PlantParams) -> None:
    """The pole pair of the closed-form Delta(s) (which includes c) sets zeta_r."""
    poles = closed_form_tf(p)[0].poles()
    z = max((q for q in poles if q.imag > 0), key=abs)
    r = resonances(p)
    np.testing.assert_allclose(r["f_resonance_Hz"], abs(z) / (2 * math.pi), rtol=1e-10)
    np.testing.assert_allclose(r["zeta_resonance"], -z.real / abs(z), rtol=1e-8)


def test_zoh_frf_and_discretize_match_python_control_c2d() -> None:
    """The sampled FRF is the response of control.c2d(state_space, dt, 'zoh') on the unit circle."""
    dt = 5e-4
    f_Hz = np.geomspace(0.5, 900.0, 200)
    ref = control.c2d(state_space(DAMPED), dt, method="zoh")
    H = np.asarray(control.frequency_response(ref, 2 * np.pi * f_Hz).complex)
    G_M, G_L = frf(DAMPED, f_Hz, dt=dt)
    np.testing.assert_allclose(G_M, H[0, 0], rtol=1e-9)
    np.testing.assert_allclose(G_L, H[1, 0], rtol=1e-9)
    d = discretize(DAMPED, dt, outputs=("theta_M", "theta_L"))
    np.testing.assert_allclose(d.A, ref.A, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d.B, ref.B, rtol=1e-10, atol=1e-16)
    assert d.dt == dt and list(d.input_labels) == ["T_M"]


def test_table_I_resonance_and_antiresonance() -> None:
    r = resonances(TABLE_I)
    p = TABLE_I
    f_res = math.sqrt(p.K * (1 / p.J_M + 1 / p.J_L)) / (2 * math.pi)
    f_anti = math.sqrt(p.K / p.J_L) / (2 * math.pi)
    np.testing.assert_allclose(r["f_resonance_undamped_Hz"], f_res, rtol=1e-15)
    np.testing.assert_allclose(r["f_antiresonance_undamped_Hz"], f_anti, rtol=1e-15)
    for key, value in (
        ("f_resonance_undamped_Hz", F_RES_TABLE_I_HZ),
        ("f_resonance_Hz", F_RES_TABLE_I_HZ),
        ("f_antiresonance_undamped_Hz", F_ANTI_TABLE_I_HZ),
        ("f_antiresonance_Hz", F_ANTI_TABLE_I_HZ),
    ):
        np.testing.assert_allclose(r[key], value, rtol=0, atol=ATOL_HZ_2_DECIMALS, err_msg=key)


def test_damped_values_for_proportional_damping() -> None:
    """D_M/J_M = D_L/J_L (Table I): the flexible mode is s^2 + (D/J) s + w_r^2.

    So |pole| is exactly the undamped resonance and zeta = (D/J) / (2 w_r);
    the zeros are J_L s^2 + D_L s + K, zeta_a = D_L / (2 sqrt(K J_L)).
    """
    p = TABLE_I
    r = resonances(p)
    w_r = 2 * math.pi * r["f_resonance_undamped_Hz"]
    np.testing.assert_allclose(r["f_resonance_Hz"], r["f_resonance_undamped_Hz"], rtol=1e-12)
    np.testing.assert_allclose(r["zeta_resonance"], p.D_M / p.J_M / (2 * w_r), rtol=1e-12)
    np.testing.assert_allclose(
        r["f_antiresonance_Hz"], r["f_antiresonance_undamped_Hz"], rtol=1e-12
    )
    np.testing.assert_allclose(
        r["zeta_antiresonance"], p.D_L / (2 * math.sqrt(p.K * p.J_L)), rtol=1e-12
    )


def test_paper_text_antiresonance_needs_other_values() -> None:
    """Module docstring: 57 Hz would need J_L = 0.77e-3 kg m^2 or K = 135 N m/rad."""
    for p in (TABLE_I.replace(J_L=0.77e-3), TABLE_I.replace(K=135.0)):
        np.testing.assert_allclose(resonances(p)["f_antiresonance_undamped_Hz"], 57.0, atol=0.1)


def test_undamped_plant_has_nan_free_resonances() -> None:
    r = resonances(TABLE_I.replace(D_M=0.0, D_L=0.0))
    np.testing.assert_allclose(r["f_resonance_Hz"], F_RES_TABLE_I_HZ, atol=ATOL_HZ_2_DECIMALS)
    np.testing.assert_allclose(r["zeta_resonance"], 0.0, atol=1e-12)


def test_summary_is_strict_json_with_params_and_poles() -> None:
    s = summary(OTHER)
    text = json.dumps(s, allow_nan=False)
    back = json.loads(text)
    assert back["params"] == OTHER.to_dict()
    assert set(back["units"]) == set(OTHER.to_dict())
    poles = np.array([complex(re, im) for re, im in back["poles"]])
    A, _ = mode_matrices(OTHER)
    eig = np.linalg.eigvals(A[POS])
    assert poles.size == 4
    for z in poles:
        assert np.min(np.abs(eig - z)) <= ATOL_POLES_REL * np.max(np.abs(eig))
