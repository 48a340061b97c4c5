"""Identification experiments on the simulated bench (paper Section II-B/C).

Two generators produce logs like the bench's, from the exact plant of
`twoinertia.simulate_plant` (dead-zone backlash included):

`frf_experiment` (Figs. 4-5, Table I)
    A torque excitation (periodic multisine or periodic chirp) on top of a weak
    drive-side velocity PI. The loop keeps the rigid-body drift bounded; it
    does not bias the FRF estimate because the log holds the *total* motor
    torque ``tau_M`` actually applied (PI output + excitation + torque noise),
    and ``theta/tau_M`` is the open-loop plant whatever produced ``tau_M``.
    Backlash would make the response nonlinear, so the load-side motor holds a
    constant preload torque ``-preload_Nm`` and the run starts at its contact
    equilibrium: the shaft stays on one flank, where the plant is the linear
    two-inertia model. The run is rejected if contact is ever lost.

`backlash_experiment` (Fig. 6)
    Drive-side velocity PI (`twoinertia.engine.VelocityPI`) with a
    triangular velocity reference, the load free (``T_Lm = 0``). At each
    reversal the motor decelerates faster than the load's own viscous friction
    can stop it, so the load separates (``T_s = 0``), travels across the gap
    and is met by the other flank. The triangle's constant acceleration keeps
    the impacts gentle: the impact overshoot ``v_impact / omega`` (``omega``
    the contact mode) is what biases the width estimate, and
    ``v_impact ~ sqrt(2 a 2 eps)`` grows with the acceleration ``a``.

Both return a dict of equal-length arrays: ``t`` [s], ``tau_M`` [N m],
``theta_M``, ``theta_L`` [rad] (quantized to the encoder counts) -- the columns
of `twoinertia.ident.write_log_csv` -- plus ``T_s`` [N m] (the bench's torque
sensor, exact) and ``T_Lm`` [N m].
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.signal
from numpy.typing import NDArray

from twoinertia.engine import Trace, VelocityPI, n_steps, simulate_plant
from twoinertia.limits import check_seed
from twoinertia.params import (
    PAPER_DT,
    ParameterError,
    PlantParams,
    check_nonnegative,
    check_positive,
)
from twoinertia.sensors import PAPER_ENCODER_BITS, SensorConfig, quantize_angles

__all__ = ["backlash_experiment", "excitation_signal", "frf_experiment"]

EXCITATIONS = ("multisine", "chirp")
# Velocity-loop bandwidth of the FRF experiment [Hz]: a few Hz, so that the
# rigid-body drift stays bounded but the loop hardly shapes the response.
FRF_LOOP_HZ = 3.0
# Velocity-loop bandwidth of the backlash experiment, on the motor inertia alone [Hz].
BACKLASH_LOOP_HZ = 30.0


def _logged(tr: Trace, encoder_bits: int | None) -> dict[str, NDArray[np.float64]]:
    """What the bench logs of a run: the applied torque and the encoders' angles."""
    return {
        "t": tr.t,
        "tau_M": tr.T_M.copy(),
        "theta_M": quantize_angles(tr.theta_M, encoder_bits),
        "theta_L": quantize_angles(tr.theta_L, encoder_bits),
        "T_s": tr.T_s.copy(),
        "T_Lm": tr.T_Lm.copy(),
    }


def excitation_signal(
    n: int,
    dt: float,
    *,
    kind: str = "multisine",
    amplitude_Nm: float = 0.05,
    f_min_Hz: float = 1.0,
    f_max_Hz: float = 400.0,
    period_s: float = 1.0,
) -> NDArray[np.float64]:
    """Periodic torque excitation of peak ``amplitude_Nm`` [N m].

    Parameters
    ----------
    n : int
        Number of samples.
    dt : float
        Sampling period [s].
    kind : {"multisine", "chirp"}
        ``"multisine"``: every harmonic of ``1/period_s`` in [f_min_Hz,
        f_max_Hz] with equal amplitude and Schroeder phases (low crest
        factor). ``"chirp"``: a linear sweep f_min_Hz -> f_max_Hz over each
        period, repeated.
    amplitude_Nm : float
        Peak of the signal [N m].
    f_min_Hz, f_max_Hz : float
        Excited band [Hz], ``0 < f_min_Hz < f_max_Hz < 0.5/dt``.
    period_s : float
        Period [s]; a whole number of samples.

    Returns
    -------
    ndarray
        ``n`` samples, zero mean over each period.
    """
    if kind not in EXCITATIONS:
        raise ParameterError(f"excitation must be one of {list(EXCITATIONS)}, got {kind!r}")
    check_positive("amplitude_Nm", amplitude_Nm, "N m")
    check_positive("f_min_Hz", f_min_Hz, "Hz")
    check_positive("f_max_Hz", f_max_Hz, "Hz")
    P = n_steps(period_s, dt)
    if not f_min_Hz < f_max_Hz < 0.5 / dt:
        raise ParameterError(
            f"need f_min_Hz < f_max_Hz < Nyquist {0.5 / dt:g} Hz, got {f_min_Hz} and {f_max_Hz}"
        )
    tp = np.arange(P) * dt
    if kind == "multisine":
        k = np.arange(
            math.ceil(f_min_Hz * period_s - 1e-9), math.floor(f_max_Hz * period_s + 1e-9) + 1
        )
        k = k[k > 0]
        if k.size == 0:
            raise ParameterError(
                f"no harmonic of 1/period_s = {1 / period_s:g} Hz in [{f_min_Hz}, {f_max_Hz}] Hz"
            )
        i = np.arange(1, k.size + 1)
        phase = -math.pi * i * (i - 1) / k.size
        one = np.cos(2.0 * math.pi * np.outer(tp, k) / period_s + phase).sum(axis=1)
    else:
        # Linear sine sweep f_min -> f_max over one period (phi=-90: starts at 0).
        one = scipy.signal.chirp(tp, f0=f_min_Hz, t1=period_s, f1=f_max_Hz, phi=-90.0)
        one -= one.mean()
    one *= amplitude_Nm / np.max(np.abs(one))
    return np.resize(one, n)


def frf_experiment(
    params: PlantParams,
    *,
    duration: float = 8.0,
    dt: float = PAPER_DT,
    excitation: str = "multisine",
    amplitude_Nm: float = 0.05,
    f_min_Hz: float = 1.0,
    f_max_Hz: float = 400.0,
    period_s: float = 1.0,
    encoder_bits: int | None = PAPER_ENCODER_BITS,
    noise_Nm: float = 1e-3,
    preload_Nm: float = 0.3,
    seed: int = 0,
) -> dict[str, NDArray[np.float64]]:
    """Torque-excitation run for the FRFs of Figs. 4-5.

    Parameters
    ----------
    params : PlantParams
        The simulated bench.
    duration : float
        Run length [s]; for periodic averaging a whole number of ``period_s``.
    dt : float
        Sampling period [s].
    excitation : {"multisine", "chirp"}
        See `excitation_signal`; both are periodic with ``period_s``.
    amplitude_Nm : float
        Peak of the excitation [N m].
    f_min_Hz, f_max_Hz : float
        Excited band [Hz].
    period_s : float
        Excitation period [s] (frequency resolution ``1/period_s``).
    encoder_bits : int or None
        Encoder resolution of both the logged angles and the angles the
        velocity loop differentiates [bit/rev]; None = exact angles.
    noise_Nm : float
        RMS of a white torque disturbance added to the motor torque [N m]
        (current-loop noise); it is part of the applied, logged ``tau_M``.
    preload_Nm : float
        Constant load-side motor torque ``T_Lm = -preload_Nm`` [N m] that keeps
        the gear on one flank; 0 to leave the load free (only sensible
        without backlash).
    seed : int
        Seed of the torque noise.

    Returns
    -------
    dict of str to ndarray
        ``t, tau_M, theta_M, theta_L, T_s, T_Lm``.

    Raises
    ------
    ParameterError
        For bad arguments, or if the shaft lost contact during the run (the
        excitation then sees the backlash; raise ``preload_Nm`` or lower
        ``amplitude_Nm``).

    Notes
    -----
    Velocity loop: `twoinertia.engine.VelocityPI` with ``e = -omega_M``
    (backward difference of the encoder angle), ``K_p = (J_M + J_L) w_c``,
    ``K_i = K_p w_c / 4``, ``w_c = 2 pi FRF_LOOP_HZ``; the preload (as
    feedforward), the excitation and the noise are added to its output
    (``T_M_add``).
    """
    seed = check_seed("seed", seed)
    check_nonnegative("noise_Nm", noise_Nm, "N m")
    check_nonnegative("preload_Nm", preload_Nm, "N m")
    n = n_steps(duration, dt)
    exc = excitation_signal(
        n,
        dt,
        kind=excitation,
        amplitude_Nm=amplitude_Nm,
        f_min_Hz=f_min_Hz,
        f_max_Hz=f_max_Hz,
        period_s=period_s,
    )
    rng = np.random.default_rng(seed)
    u = exc + noise_Nm * rng.standard_normal(n)
    w_c = 2.0 * math.pi * FRF_LOOP_HZ
    K_p = (params.J_M + params.J_L) * w_c
    K_i = K_p * w_c / 4.0
    # Start at the preloaded contact equilibrium, shaft twisted by eps + preload/K.
    x0 = (params.eps + preload_Nm / params.K, 0.0, 0.0, 0.0)
    sensors = SensorConfig(encoder_bits=encoder_bits, velocity="backward")
    tr = simulate_plant(
        params,
        VelocityPI(K_p=K_p, K_i=K_i, omega_ref=0.0),
        duration,
        dt,
        T_Lm=-preload_Nm,
        x0=x0,
        sensors=sensors,
        T_M_add=preload_Nm + u,
    )
    if params.eps > 0.0 or params.c_contact > 0.0:
        lost = np.flatnonzero(tr.T_s <= 0.0)
        if lost.size or tr.events:
            k = int(lost[0]) if lost.size else 0
            raise ParameterError(
                f"frf experiment lost gear contact (T_s <= 0 first at t = {k * dt:.4g} s,"
                f" min T_s {float(np.min(tr.T_s)):.3g} N m): raise preload_Nm ({preload_Nm})"
                f" or lower amplitude_Nm ({amplitude_Nm})"
            )
    return _logged(tr, encoder_bits)


def triangle_velocity(t: NDArray[np.float64], speed: float, period: float) -> NDArray[np.float64]:
    """Triangle wave of peak ``speed`` and period ``period``, starting at 0 and rising [rad/s]."""
    x = np.asarray(t, dtype=float) / period
    return speed * (2.0 / math.pi) * np.arcsin(np.sin(2.0 * math.pi * x))


def backlash_experiment(
    params: PlantParams,
    *,
    duration: float = 4.0,
    dt: float = PAPER_DT,
    speed_rad_s: float = 0.15,
    reversal_period_s: float = 0.8,
    encoder_bits: int | None = PAPER_ENCODER_BITS,
    seed: int = 0,
    loop_Hz: float = BACKLASH_LOOP_HZ,
) -> dict[str, Any]:
    """Drive-side velocity-control run with reversals, for eq. (1) and Fig. 6.

    Parameters
    ----------
    params : PlantParams
        The simulated bench.
    duration : float
        Run length [s]; two reversals per ``reversal_period_s``.
    dt : float
        Sampling period [s].
    speed_rad_s : float
        Peak of the triangular velocity reference [rad/s]. With the period it
        sets the acceleration ``4 speed / period`` and so the impact speed.
        The defaults (0.75 rad/s^2) keep the width estimate of
        `identify_backlash` within about 1 % (measured +0.9 % at eps = 4 mrad,
        +0.4 % at Table I); 1 rad/s at 1 s gives about +5 %. The peak speed
        must also outlast the crossing: 0.1 rad/s at 0.5 s leaves crossings
        unfinished (-6 %).
    reversal_period_s : float
        Period of the velocity reference [s].
    encoder_bits : int or None
        Encoder resolution [bit/rev] of the logged angles and of the
        velocity loop's backward difference; None = exact angles.
    seed : int
        Seed of a random start phase in ``[0, 0.1]`` of the period (so that
        different seeds give different runs).
    loop_Hz : float
        Velocity-loop bandwidth on the motor inertia [Hz]:
        ``K_p = J_M 2 pi loop_Hz``, ``K_i = K_p 2 pi loop_Hz / 4``.

    Returns
    -------
    dict of str to ndarray
        ``t, tau_M, theta_M, theta_L, T_s, T_Lm, omega_ref``.

    Notes
    -----
    The load (``T_Lm = 0``) separates when the motor's deceleration exceeds
    what the load's own friction gives it, ``a > omega_L D_L / J_L``; it then
    coasts while the motor reverses, and the other flank catches it. The
    crossing is free flight, ``T_s == 0`` (check ``T_s`` in the result).
    """
    seed = check_seed("seed", seed)
    check_positive("speed_rad_s", speed_rad_s, "rad/s")
    check_positive("reversal_period_s", reversal_period_s, "s")
    check_positive("loop_Hz", loop_Hz, "Hz")
    n = n_steps(duration, dt)
    rng = np.random.default_rng(seed)
    t0 = 0.1 * reversal_period_s * float(rng.uniform())
    t = np.arange(n, dtype=float) * dt
    w_ref = triangle_velocity(np.asarray(t + t0, dtype=np.float64), speed_rad_s, reversal_period_s)
    w_c = 2.0 * math.pi * loop_Hz
    K_p = params.J_M * w_c
    ctrl = VelocityPI(K_p=K_p, K_i=K_p * w_c / 4.0, omega_ref=w_ref)
    sensors = SensorConfig(encoder_bits=encoder_bits, velocity="backward")
    # Start in contact on the flank the first acceleration pushes against.
    x0 = (params.eps, 0.0, 0.0, 0.0)
    tr = simulate_plant(params, ctrl, duration, dt, x0=x0, sensors=sensors)
    return {**_logged(tr, encoder_bits), "omega_ref": w_ref}
