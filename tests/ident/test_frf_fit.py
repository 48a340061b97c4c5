"""Tests of twoinertia.ident.frf on synthetic bench data.

Data: the linear two-inertia plant of Fig. 3 (no backlash), discretised with
`scipy.signal.cont2discrete` (ZOH, 2 kHz) and simulated with
`scipy.signal.dlsim`, driven by a zero-mean random or multisine torque; the
angles get Gaussian noise and are quantized to 20-bit encoder counts. The
parameters differ from Table I so that defaults cannot pass by accident.
"""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest
import scipy.signal

from twoinertia.ident import FRF, Log, LogError, estimate_frf, fit_two_inertia, two_inertia_response
from twoinertia.params import PlantParams


def _state_space(J_M: float, J_L: float, K: float, D_M: float, D_L: float):
    """Fig. 3 in contact, states [theta_M, omega_M, theta_L, omega_L] (written here)."""
    A = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [-K / J_M, -D_M / J_M, K / J_M, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [K / J_L, 0.0, -K / J_L, -D_L / J_L],
        ]
    )
    return A, np.array([0.0, 1.0 / J_M, 0.0, 0.0])


TRUE = {"J_M": 2e-3, "J_L": 0.8e-3, "K": 150.0, "D_M": 5e-3, "D_L": 2e-2}
DT = 5e-4  # s, 2 kHz
Q = 2 * math.pi / 2**20  # rad, one count of a 20-bit encoder
NOISE = 2e-6  # rad, encoder noise before quantization
TORQUE = 0.2  # N m, RMS excitation
N = 40_000  # samples, 20 s
NPERSEG = 2048
DELAY_SAMPLES = 3

INERTIA_RTOL = 0.03  # the brief: J_M, J_L, K within 3 %
FREQ_RTOL = 0.01  # resonance / antiresonance within 1 %
DELAY_RTOL = 0.02
# Calibration of the Welch error estimate: RMS of |H - H_true| / (|H_true| rel_std).
Z_RMS_RANGE = (0.8, 2.5)
# The sampled FRF equals the exact ZOH equivalent up to leakage and noise.
FRF_RTOL = 0.02
# Two tools computing the same ZOH frequency response: rounding only.
ZOH_RTOL = 1e-9

F_R = math.sqrt(TRUE["K"] * (1 / TRUE["J_M"] + 1 / TRUE["J_L"])) / (2 * math.pi)  # 81.54 Hz
F_A = math.sqrt(TRUE["K"] / TRUE["J_L"]) / (2 * math.pi)  # 68.92 Hz


def _discrete_plant():
    A, B = _state_space(**TRUE)
    C = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])
    return scipy.signal.cont2discrete((A, B[:, None], C, np.zeros((2, 1))), DT, method="zoh")[:4]


def _simulate(u: np.ndarray, rng: np.random.Generator, delay_samples: int = 0) -> Log:
    applied = np.concatenate([np.zeros(delay_samples), u])[: u.size]
    _, y, _ = scipy.signal.dlsim((*_discrete_plant(), DT), applied)
    y = np.round((y + NOISE * rng.standard_normal(y.shape)) / Q) * Q
    return Log(
        t=np.arange(u.size) * DT, tau_M=u, theta_M=y[:, 0], theta_L=y[:, 1], source="synthetic"
    )


@pytest.fixture(scope="module")
def random_log() -> Log:
    rng = np.random.default_rng(20160101)
    return _simulate(TORQUE * rng.standard_normal(N), rng)


@pytest.fixture(scope="module")
def random_fit(random_log):
    return fit_two_inertia(estimate_frf(random_log, nperseg=NPERSEG))


def _assert_plant_recovered(fit) -> None:
    for k in ("J_M", "J_L", "K"):
        np.testing.assert_allclose(getattr(fit, k), TRUE[k], rtol=INERTIA_RTOL, err_msg=k)
    np.testing.assert_allclose(fit.f_resonance_Hz, F_R, rtol=FREQ_RTOL)
    np.testing.assert_allclose(fit.f_antiresonance_Hz, F_A, rtol=FREQ_RTOL)


def test_zoh_response_matches_python_control():
    f = np.geomspace(0.5, 900.0, 50)
    sysd = control.ss(*_discrete_plant(), DT)
    ref = sysd(np.exp(2j * np.pi * f * DT))  # (outputs, inputs, frequencies)
    H_M, H_L = two_inertia_response(f, **TRUE, dt=DT)
    np.testing.assert_allclose(H_M, ref[0, 0], rtol=ZOH_RTOL)
    np.testing.assert_allclose(H_L, ref[1, 0], rtol=ZOH_RTOL)


def test_continuous_response_has_the_textbook_zero_and_asymptote():
    # theta_M/T vanishes at the undamped antiresonance when D_L = 0, and both
    # responses approach -1/((J_M + J_L) w^2) well below it.
    lossless = {**TRUE, "D_L": 0.0}
    H_M, _ = two_inertia_response(np.array([F_A]), **lossless)
    assert abs(H_M[0]) < 1e-9
    f = np.array([0.5])
    w = 2 * np.pi * f
    H_M, H_L = two_inertia_response(f, **{**TRUE, "D_M": 0.0, "D_L": 0.0})
    np.testing.assert_allclose(
        [H_M[0], H_L[0]], -1 / ((TRUE["J_M"] + TRUE["J_L"]) * w[0] ** 2), rtol=1e-3
    )


def test_welch_frf_matches_the_sampled_plant_within_its_error_estimate(random_log):
    frf = estimate_frf(random_log, nperseg=NPERSEG)
    assert isinstance(frf, FRF) and frf.method == "welch"
    f_lo, f_hi = frf.good_band(0.9)
    assert f_lo < 5.0 and f_hi > 2.0 * F_R
    sel = (frf.f >= f_lo) & (frf.f <= f_hi)
    H_M, H_L = two_inertia_response(frf.f[sel], **TRUE, dt=DT)
    for name, ref in (("M", H_M), ("L", H_L), ("tors", H_M - H_L)):
        H, rel = getattr(frf, f"H_{name}")[sel], getattr(frf, f"rel_std_{name}")[sel]
        z = np.abs(H - ref) / (np.abs(ref) * rel)
        # rel_std is the std of |H| (and of the phase); the complex error is
        # ~sqrt(2) of it, overlapping segments add a little: RMS z ~ 1.4-1.7.
        assert Z_RMS_RANGE[0] < np.sqrt(np.mean(z**2)) < Z_RMS_RANGE[1], name
        clean = rel < FRF_RTOL / 4
        assert np.count_nonzero(clean) > 50
        np.testing.assert_allclose(H[clean], ref[clean], rtol=FRF_RTOL, err_msg=name)


def test_fit_recovers_two_inertia_parameters(random_fit):
    _assert_plant_recovered(random_fit)
    assert random_fit.T_d is None
    assert random_fit.rel_residual < 0.05
    for k in ("J_M", "J_L", "K"):
        assert 0 < random_fit.std[k] < 0.01 * getattr(random_fit, k)


def test_fit_notes_what_the_band_cannot_determine(random_fit):
    # (D_M/J_M)/(2 pi) = 0.40 Hz lies far below the coherent band (from ~5 Hz).
    corner = TRUE["D_M"] / TRUE["J_M"] / (2 * math.pi)
    assert corner < random_fit.band[0]
    assert any(n.startswith("D_M: viscous corner") for n in random_fit.notes)


def test_fit_flags_poorly_determined_parameters(random_log):
    # Below the antiresonance only: the modes are extrapolated and D_M, whose
    # corner lies below the band, has a relative standard error above 20 %.
    frf = estimate_frf(random_log, nperseg=NPERSEG)
    fit = fit_two_inertia(frf, band=(2.0, 40.0), initial=TRUE)
    assert any(n.startswith("D_M is poorly determined") for n in fit.notes)
    assert any("not both inside the band" in n for n in fit.notes)
    assert fit.std["D_M"] > 0.2 * fit.D_M


def test_fit_recovers_a_pure_delay():
    rng = np.random.default_rng(7)
    log = _simulate(TORQUE * rng.standard_normal(N), rng, delay_samples=DELAY_SAMPLES)
    frf = estimate_frf(log, nperseg=NPERSEG)
    fit = fit_two_inertia(frf, delay=True)
    np.testing.assert_allclose(fit.T_d, DELAY_SAMPLES * DT, rtol=DELAY_RTOL)
    _assert_plant_recovered(fit)
    without = fit_two_inertia(frf, delay=False)
    assert without.rel_residual > 10 * fit.rel_residual


def test_periodic_averaging_of_a_multisine():
    rng = np.random.default_rng(11)
    period = 2000  # samples: 1 s, 1 Hz lines
    k = np.arange(1, period // 2)
    t = np.arange(period) * DT
    one = np.cos(
        2 * np.pi * np.outer(k, t) / (period * DT) + rng.uniform(0, 2 * np.pi, k.size)[:, None]
    ).sum(0)
    u = np.tile(TORQUE * one / one.std(), 10)
    frf = estimate_frf(_simulate(u, rng), period=period)
    assert frf.method == "periodic" and frf.n_averages == 9
    np.testing.assert_allclose(frf.f[:3], [1.0, 2.0, 3.0])
    _assert_plant_recovered(fit_two_inertia(frf))


def test_too_short_record_says_how_long_it_must_be(random_log):
    short = Log(
        t=random_log.t[:5000],
        tau_M=random_log.tau_M[:5000],
        theta_M=random_log.theta_M[:5000],
        theta_L=random_log.theta_L[:5000],
        source="short.csv",
    )
    # 4 segments of 4096 with 50 % overlap: 4096 + 3 * 2048 = 10240 samples = 5.12 s
    with pytest.raises(
        LogError,
        match=r"short.csv: record too short: 5000 samples .*at least 10240 samples \(5.12 s\)",
    ):
        estimate_frf(short, nperseg=4096)
    with pytest.raises(LogError, match="not a whole number of periods of 3000"):
        estimate_frf(short, period=3000)


def test_uncorrelated_data_has_no_good_band():
    rng = np.random.default_rng(3)
    t = np.arange(8192) * DT
    log = Log(
        t=t,
        tau_M=rng.standard_normal(t.size),
        theta_M=rng.standard_normal(t.size),
        theta_L=rng.standard_normal(t.size),
    )
    with pytest.raises(LogError, match="no frequency band with coherence >= 0.9"):
        estimate_frf(log).good_band()


def test_results_serialise_to_json_and_params(random_fit):
    d = json.loads(json.dumps(random_fit.to_dict()))
    for k in ("J_M", "J_L", "K", "D_M", "D_L", "f_resonance_Hz", "f_antiresonance_Hz"):
        assert isinstance(d[k], float)
    assert d["J_M"] == random_fit.J_M
    p = random_fit.to_params(eps=4e-3)
    assert isinstance(p, PlantParams) and p.eps == 4e-3 and p.K == random_fit.K


def test_incomplete_initial_values_are_rejected(random_log):
    frf = estimate_frf(random_log, nperseg=NPERSEG)
    with pytest.raises(ValueError, match=r"initial lacks \['D_L'\]"):
        fit_two_inertia(frf, initial={k: v for k, v in TRUE.items() if k != "D_L"})


def test_frf_and_fit_convert_to_python_control() -> None:
    """FRF.to_control is control.frd of the measured H; FitResult.to_control evaluates the fit.

    Reference: the arrays themselves and FitResult.response (the fit's own model).
    """
    import control

    rng = np.random.default_rng(11)
    u = TORQUE * rng.standard_normal(N)
    frf = estimate_frf(_simulate(u, rng), nperseg=NPERSEG)
    frd = frf.to_control()
    assert isinstance(frd, control.FrequencyResponseData)
    np.testing.assert_allclose(frd.omega, 2 * np.pi * frf.f)
    np.testing.assert_allclose(np.asarray(frd.complex)[1, 0], frf.H_L)
    assert list(frd.output_labels) == ["theta_M", "theta_L", "dtheta"]
    fit = fit_two_inertia(frf)
    sys_ = fit.to_control()
    assert sys_.dt == frf.dt
    f = frf.f[(frf.f > 5.0) & (frf.f < 300.0)]
    H = np.asarray(control.frequency_response(sys_, 2 * np.pi * f).complex)
    H_M, H_L = fit.response(f)
    np.testing.assert_allclose(H[0, 0], H_M, rtol=1e-9)
    np.testing.assert_allclose(H[1, 0], H_L, rtol=1e-9)
