"""Round trips on the simulated bench: experiment -> identification -> known parameters.

The bench is the exact plant of `twoinertia.simulate_plant` with dead-zone
backlash; the parameters are not Table I's, so defaults cannot pass by
accident. The FRF run keeps the gear preloaded on one flank, where the plant
is the linear two-inertia model of `twoinertia.ident.frf`; the backlash run
reverses a velocity-controlled motor so that the load separates and crosses
the gap.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from twoinertia import ParameterError, PlantParams
from twoinertia.ident import Log, estimate_frf, fit_two_inertia, identify_backlash
from twoinertia.ident.experiments import (
    backlash_experiment,
    excitation_signal,
    frf_experiment,
)

TRUE = PlantParams(J_M=1.6e-3, J_L=0.8e-3, K=120.0, D_M=8e-3, D_L=1.5e-2, eps=4e-3)
F_R = math.sqrt(TRUE.K * (1 / TRUE.J_M + 1 / TRUE.J_L)) / (2 * math.pi)  # 75.5 Hz
F_A = math.sqrt(TRUE.K / TRUE.J_L) / (2 * math.pi)  # 61.6 Hz
DT = 5e-4
Q = 2 * math.pi / 2**20  # rad, one 20-bit count
FRF_DURATION = 6.0  # s: 1 skipped + 5 averaged periods of 1 s
BACKLASH_DURATION = 4.0  # s: 9 traversals at the default reversal period

INERTIA_RTOL = 0.03  # the brief: J_M, J_L, K within 3 %
FREQ_RTOL = 0.01  # resonance / antiresonance within 1 %
EPS_RTOL = 0.03  # eps within 3 %
# Damping is set by the modal damping alone (viscous corners below 1 Hz), so
# only a loose check: the fit must not be off by a factor.
DAMPING_RTOL = 0.2


def _log(d: dict) -> Log:
    return Log(t=d["t"], tau_M=d["tau_M"], theta_M=d["theta_M"], theta_L=d["theta_L"])


@pytest.fixture(scope="module", params=["multisine", "chirp"])
def frf_run(request):
    return request.param, frf_experiment(
        TRUE, duration=FRF_DURATION, excitation=request.param, seed=3
    )


@pytest.fixture(scope="module")
def backlash_run():
    return backlash_experiment(TRUE, duration=BACKLASH_DURATION, seed=5)


def test_frf_experiment_log_columns(frf_run):
    _, d = frf_run
    n = round(FRF_DURATION / DT)
    for k in ("t", "tau_M", "theta_M", "theta_L", "T_s", "T_Lm"):
        assert d[k].shape == (n,), k
    np.testing.assert_allclose(np.diff(d["t"]), DT, rtol=1e-9)
    for k in ("theta_M", "theta_L"):  # 20-bit encoder counts
        np.testing.assert_allclose(d[k] / Q, np.round(d[k] / Q), atol=1e-6)


def test_frf_experiment_keeps_the_gear_in_contact(frf_run):
    # The preload keeps the shaft on one flank: the FRF sees no backlash.
    _, d = frf_run
    assert np.min(d["T_s"]) > 0.0
    np.testing.assert_allclose(d["T_Lm"], -0.3)


def test_frf_experiment_drift_is_bounded(frf_run):
    # The weak velocity loop holds the rigid-body mode: the angles stay within
    # a few tens of mrad over the run instead of drifting away.
    _, d = frf_run
    assert np.ptp(d["theta_M"]) < 0.05
    assert np.ptp(d["theta_L"]) < 0.05


def test_frf_round_trip_periodic(frf_run):
    name, d = frf_run
    fit = fit_two_inertia(estimate_frf(_log(d), period=round(1.0 / DT)))
    for k in ("J_M", "J_L", "K"):
        np.testing.assert_allclose(getattr(fit, k), getattr(TRUE, k), rtol=INERTIA_RTOL, err_msg=k)
    for k in ("D_M", "D_L"):
        np.testing.assert_allclose(getattr(fit, k), getattr(TRUE, k), rtol=DAMPING_RTOL, err_msg=k)
    np.testing.assert_allclose(fit.f_resonance_Hz, F_R, rtol=FREQ_RTOL)
    np.testing.assert_allclose(fit.f_antiresonance_Hz, F_A, rtol=FREQ_RTOL)
    assert fit.band[0] < F_A < F_R < fit.band[1]


def test_frf_round_trip_welch():
    # Welch (no periodic averaging) on the same kind of run also recovers the plant.
    d = frf_experiment(TRUE, duration=FRF_DURATION, seed=4)
    fit = fit_two_inertia(estimate_frf(_log(d), nperseg=1000))
    for k in ("J_M", "J_L", "K"):
        np.testing.assert_allclose(getattr(fit, k), getattr(TRUE, k), rtol=INERTIA_RTOL, err_msg=k)
    np.testing.assert_allclose(fit.f_resonance_Hz, F_R, rtol=FREQ_RTOL)
    np.testing.assert_allclose(fit.f_antiresonance_Hz, F_A, rtol=FREQ_RTOL)


def test_frf_experiment_rejects_lost_contact():
    with pytest.raises(ParameterError, match="lost gear contact"):
        frf_experiment(TRUE, duration=2.0, preload_Nm=0.005)


def test_frf_experiment_without_backlash_needs_no_preload():
    d = frf_experiment(TRUE.replace(eps=0.0), duration=2.0, preload_Nm=0.0)
    assert np.all(np.isfinite(d["theta_L"]))


def test_excitation_is_periodic_with_the_given_peak_and_band():
    P = 2000
    for kind in ("multisine", "chirp"):
        u = excitation_signal(3 * P, DT, kind=kind, amplitude_Nm=0.07, f_min_Hz=5, f_max_Hz=200)
        np.testing.assert_allclose(np.max(np.abs(u)), 0.07, rtol=1e-12)
        np.testing.assert_array_equal(u[:P], u[P : 2 * P])
    u = excitation_signal(P, DT, kind="multisine", f_min_Hz=5, f_max_Hz=200)
    U = np.abs(np.fft.rfft(u))
    lines = np.flatnonzero(U > 1e-6 * U.max())
    np.testing.assert_array_equal(lines, np.arange(5, 201))  # 1 Hz bins
    np.testing.assert_allclose(U[lines], U[lines[0]], rtol=1e-9)  # flat amplitude


@pytest.mark.parametrize(
    "kw",
    [
        {"kind": "noise"},
        {"f_min_Hz": 10, "f_max_Hz": 5},
        {"f_max_Hz": 1500},
        {"amplitude_Nm": -1.0},
        {"period_s": 1.00001},
    ],
)
def test_excitation_rejects_bad_arguments(kw):
    with pytest.raises(ParameterError):
        excitation_signal(2000, DT, **kw)


def test_backlash_experiment_loses_contact_on_both_flanks(backlash_run):
    # Free flight (T_s == 0, exactly, in the dead zone) alternates with
    # contact on the positive and the negative flank, several times.
    T_s = backlash_run["T_s"]
    side = np.sign(T_s)
    changes = side[1:] != side[:-1]
    free_runs = np.count_nonzero(changes & (side[1:] == 0))
    assert free_runs >= 8
    pos_runs = np.count_nonzero(changes & (side[1:] > 0))
    neg_runs = np.count_nonzero(changes & (side[1:] < 0))
    assert pos_runs >= 4 and neg_runs >= 4
    # Sustained contact (not just bounces) on both sides: 50 ms stretches.
    for s in (1, -1):
        on = np.concatenate(([0], (side == s).astype(int), [0]))
        lengths = np.flatnonzero(np.diff(on) == -1) - np.flatnonzero(np.diff(on) == 1)
        assert np.count_nonzero(lengths * DT > 0.05) >= 4, s
    # The load really lags: the torsion angle spans the whole gap.
    dth = backlash_run["theta_M"] - backlash_run["theta_L"]
    assert np.max(dth) > TRUE.eps and np.min(dth) < -TRUE.eps


@pytest.mark.parametrize("method", ["angles", "integral"])
def test_backlash_round_trip(backlash_run, method):
    res = identify_backlash(_log(backlash_run), method=method)
    np.testing.assert_allclose(res.eps, TRUE.eps, rtol=EPS_RTOL)
    assert res.n_traversals >= 8
    assert res.n_rejected == 0
    assert res.eps_std < 0.01 * TRUE.eps


def test_backlash_round_trip_table_I():
    d = backlash_experiment(PlantParams(), duration=BACKLASH_DURATION, seed=1)
    res = identify_backlash(_log(d))
    np.testing.assert_allclose(res.eps, PlantParams().eps, rtol=EPS_RTOL)


def test_backlash_experiment_seed_changes_the_run():
    a = backlash_experiment(TRUE, duration=1.0, seed=0)
    b = backlash_experiment(TRUE, duration=1.0, seed=1)
    assert not np.array_equal(a["theta_M"], b["theta_M"])
    c = backlash_experiment(TRUE, duration=1.0, seed=0)
    np.testing.assert_array_equal(a["theta_M"], c["theta_M"])


def test_backlash_experiment_rejects_bad_arguments():
    with pytest.raises(ParameterError, match="speed_rad_s"):
        backlash_experiment(TRUE, duration=1.0, speed_rad_s=0.0)
