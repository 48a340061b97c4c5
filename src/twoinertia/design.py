"""Design of the Fig. 7 controller and the stability check of its sampled-data loop.

The linear analysis uses the *implemented* controller: its compiled step is
linear when the backlash compensation is off and the torque is not limited, so
probing it with unit states and inputs gives its exact discrete state-space
model (no second, hand-written model of the controller). The plant is the
zero-order-hold model of `twoinertia.model` with the backlash closed
(`twoinertia.analysis`).

Default bandwidths ("as high as possible considering the stability margin",
Section IV-A): `design_controller` picks the fastest torque-PI pole in
(20, 15, 10, 7, 5) Hz and, for it, the highest drive-side velocity bandwidth
on a grid from 10 to 200 Hz, at least twice the torque pole (DOB cutoff twice
the velocity bandwidth), whose loop, broken at the motor-torque input, is
stable with a sensitivity peak ``Ms = max |1/(1+L)| <= 3`` (distance >= 1/3
from -1: gain margin >= 3.5 dB, phase margin >= 19 deg), with the one-sample
computation delay of the bench included. The LDOB cutoff is then the highest
of 50, 40, ... 5 Hz for which the load-side torque control loop meets the same
rule (Table I, ideal velocities: 25 Hz; at 50 Hz that loop has Ms of about
8; with the bench's 500 Hz pseudo-differential velocities: 10 Hz). The loop is
analysed with the design's own velocity estimation from the encoder angles
(`ControllerDesign.velocity`; ``VelocityEstimator('ideal')`` for the paper's
Section IV with ideal velocities). A candidate
whose LTC loop cannot meet the rule with any of these cutoffs is passed over
for the next slower one, so every design serves both modes.

These are modest margins: the paper's pole placement of the torque PI on
``K/s`` ignores the RFOB low-pass and the velocity-loop lag, which lowers the
damping of the torque loop (Table I: Ms = 2.46 at 200 Hz / 20 Hz, and a 1 N m
step overshoots by about 50 %). The cap of 200 Hz keeps the 20-bit encoder
quantization, amplified by ``C_P``, small in the motor torque. With Table I
the loop is conditionally stable (the joint-torque PI and the DOB integrate),
so classical crossover margins are reported but the criterion is ``Ms``; its
peak sits near the torque-loop crossover (about 16 Hz), not the velocity loop.
The torsional-velocity loop needs the resonance well below the sampling
rate: at 2 kHz with the one-sample delay, Table I (69 Hz) designs with
Ms = 2.4, while K = 3000 N m/rad (380 Hz) gives Ms >= 14 for every gain on
the grid and is rejected with that explanation.
RFOB 50 Hz (paper), torque PI double pole at most 20 Hz (below the 48.9 Hz
antiresonance of Table I and the RFOB cutoff), velocity FF filter
Q_FF at 500 Hz, FF pseudo-differential at 100 Hz (the paper lowers it to 10 Hz
on the bench to stay within the motor torque).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from twoinertia.analysis import LoopReport, loop_report
from twoinertia.controller import ControllerDesign
from twoinertia.errors import DesignError
from twoinertia.params import PlantParams
from twoinertia.sensors import SensorConfig

__all__ = ["MAX_MS", "check_design", "design_controller", "design_summary"]

MAX_MS = 3.0  # sensitivity peak: guarantees GM >= 3.5 dB and PM >= 19 deg (disk)


def _culprit(
    design: ControllerDesign, params: PlantParams, delay: bool, sensors: SensorConfig | None
) -> str:
    inner = loop_report(design.replace(feedback=False), params, delay, sensors)
    if inner.max_pole_radius > 1.0 + 1e-6:  # without the PI, T_s integrates: radius 1 is fine
        return "the drive-side velocity loop: lower f_vel_Hz or f_dob_Hz"
    return "the joint-torque PI: lower f_torque_Hz (or raise f_rfob_Hz)"


def check_design(
    design: ControllerDesign,
    params: PlantParams | None = None,
    *,
    delay: bool = False,
    sensors: SensorConfig | None = None,
    force: bool = False,
    max_Ms: float = MAX_MS,
) -> LoopReport:
    """Raise `DesignError` (or warn, with ``force``) for an unstable or marginal loop."""
    params = params or design.nominal
    rep = loop_report(design, params, delay, sensors)
    problem = None
    if not rep.stable:
        problem = (
            f"the linearised loop is unstable (max |pole| = {rep.max_pole_radius:.4f}); "
            f"change {_culprit(design, params, delay, sensors)}"
        )
    elif rep.sensitivity_peak > max_Ms:
        problem = (
            f"the loop is marginal: sensitivity peak Ms = {rep.sensitivity_peak:.2f} "
            f"> {max_Ms} (near {rep.gain_crossover_Hz:.0f} Hz); change "
            f"{_culprit(design, params, delay, sensors)}"
        )
    if problem:
        if force:
            warnings.warn(problem, RuntimeWarning, stacklevel=2)
        else:
            raise DesignError(problem)
    return rep


_VEL_GRID_HZ = np.geomspace(10.0, 200.0, 14)
_TORQUE_GRID_HZ = (20.0, 15.0, 10.0, 7.0, 5.0)


def design_controller(
    params: PlantParams | None = None,
    *,
    dt: float = 5e-4,
    f_vel_Hz: float | None = None,
    dob_ratio: float = 2.0,
    delay: bool = True,
    force: bool = False,
    **options: Any,
) -> ControllerDesign:
    """Pick every gain of the Fig. 7 controller for ``params`` (see the module docstring).

    Parameters
    ----------
    params : PlantParams, optional
        Nominal plant (default Table I, eps = 6 mrad).
    dt : float
        Sampling period [s].
    f_vel_Hz : float, optional
        Velocity bandwidth; None picks the highest on a grid with the margins.
    dob_ratio : float
        DOB cutoff / velocity bandwidth when ``f_vel_Hz`` is picked.
    delay : bool
        Design for a one-sample computation delay (the bench has one).
    force : bool
        Warn instead of raising on an unstable or marginal design.
    **options
        Any other `ControllerDesign` field (f_torque_Hz, compensation, mode,
        velocity, ...). The loop is checked with the design's velocity
        estimator (``velocity``, default the deployed pseudo-differential;
        ``VelocityEstimator('ideal')`` for ideal velocities, the paper's Section IV).
    """
    params = params or PlantParams()
    if f_vel_Hz is not None:
        options.setdefault("f_dob_Hz", min(f_vel_Hz * dob_ratio, 0.45 / dt))
        design = ControllerDesign(nominal=params, dt=dt, f_vel_Hz=f_vel_Hz, **options)
        check_design(design, params, delay=delay, sensors=design.sensors(), force=force)
        return design
    torque_grid = [options.pop("f_torque_Hz")] if "f_torque_Hz" in options else _TORQUE_GRID_HZ
    for f_t in torque_grid:  # the fastest torque loop first, then the fastest velocity loop
        for f in _VEL_GRID_HZ[::-1]:
            if f < 2.0 * f_t:  # the inner velocity loop must stay faster than the torque loop
                break
            cand = ControllerDesign(
                nominal=params,
                dt=dt,
                f_vel_Hz=float(f),
                f_dob_Hz=min(float(f) * dob_ratio, 0.45 / dt),
                f_torque_Hz=float(f_t),
                **options,
            )
            rep = loop_report(cand, params, delay, cand.sensors())
            if not (rep.stable and rep.sensitivity_peak <= MAX_MS):
                continue
            if "f_ldob_Hz" in options:
                return cand
            fitted = _fit_ldob(cand, params, delay, cand.sensors())
            if fitted is not None:  # else: too little margin left for LTC, go slower
                return fitted
    f_res = math.sqrt(params.K * (1.0 / params.J_M + 1.0 / params.J_L)) / (2.0 * math.pi)
    hint = (
        f" (the resonance, {f_res:.0f} Hz, is above a tenth of the sampling rate "
        f"{1.0 / dt:.0f} Hz: with the computation delay the torsional-velocity loop loses its "
        "phase there; sample faster)"
        if f_res > 0.1 / dt
        else ""
    )
    raise DesignError(
        f"no velocity bandwidth in 10-200 Hz with a torque pole in {list(torque_grid)} Hz gives "
        f"a stable loop with Ms <= {MAX_MS} in both joint-torque and load-side torque control"
        f"{hint}; lower f_torque_Hz, set f_ldob_Hz, or check the plant parameters"
    )


_LDOB_GRID_HZ = (50.0, 40.0, 30.0, 25.0, 20.0, 15.0, 10.0, 5.0)


def _fit_ldob(
    design: ControllerDesign, params: PlantParams, delay: bool, sensors: SensorConfig | None
) -> ControllerDesign | None:
    """Highest LDOB cutoff (50 to 5 Hz) whose load-side torque control loop meets ``MAX_MS``.

    In LTC the LDOB estimate closes a further loop through the reference; with
    a 50 Hz LDOB and the computation delay, Table I gives Ms of about 8 there.
    The same cutoff serves both modes (in JTC the LDOB is only an observer).
    None if no cutoff in the grid qualifies.
    """
    for f in _LDOB_GRID_HZ:
        cand = design.replace(f_ldob_Hz=f)
        rep = loop_report(cand.replace(mode="ltc"), params, delay, sensors)
        if rep.stable and rep.sensitivity_peak <= MAX_MS:
            return cand
    return None


def design_summary(
    design: ControllerDesign,
    params: PlantParams | None = None,
    *,
    delay: bool = True,
    sigmoid_a: float | None = None,
) -> dict[str, Any]:
    """Everything ``twoinertia design`` reports about ``design``, JSON-ready.

    Parameters
    ----------
    design : ControllerDesign
        The designed controller; its loop is analysed with its own velocity
        estimator (``design.velocity``).
    params : PlantParams, optional
        Plant the loop is analysed on (default ``design.nominal``).
    delay : bool
        Analyse with the one-sample computation delay.
    sigmoid_a : float, optional
        Steepness ``a`` [1/rad] of the sigmoid model tuned for ``params.eps``
        by the Section VI rule (default that of the paper's preset).

    Returns
    -------
    dict
        ``params``, ``design``, ``torque_pi``, ``velocity``, ``observers``,
        ``filters``, ``loop`` (the `loop_report` with the analysis settings:
        delay, velocity method and pseudo-differential cutoff), ``sigmoid``
        (the tuned model) and ``sigmoid_paper_preset``; SI units, frequencies
        in Hz.
    """
    from twoinertia.compensation import PAPER_SIGMOID, SigmoidModel

    params = params or design.nominal
    rep = loop_report(design, params, delay, design.sensors())
    sig = SigmoidModel.tuned(params.eps, PAPER_SIGMOID.a if sigmoid_a is None else sigmoid_a)
    velocity = design.velocity

    def sigmoid(m: SigmoidModel) -> dict[str, float]:
        return {k: getattr(m, k) for k in ("K_sig", "a", "x1", "intercept")}

    return {
        "params": params.to_dict(),
        "design": design.to_dict(),
        "torque_pi": design.torque_pi,
        "velocity": {"K_P": design.K_P, "f_vel_Hz": design.f_vel_Hz, "f_dob_Hz": design.f_dob_Hz},
        "observers": {
            "f_dob_Hz": design.f_dob_Hz,
            "f_rfob_Hz": design.f_rfob_Hz,
            "f_ldob_Hz": design.f_ldob_Hz,
        },
        "filters": {"f_ff_Hz": design.f_ff_Hz, "f_pd_Hz": design.f_pd_Hz, "tau_p": design.tau_p},
        "loop": {
            **rep.to_dict(),
            "computation_delay": delay,
            "velocity": velocity.method,
            "velocity_cutoff_Hz": velocity.cutoff_Hz if velocity.method == "pseudo" else None,
        },
        "sigmoid": {**sigmoid(sig), "eps": params.eps},
        "sigmoid_paper_preset": sigmoid(PAPER_SIGMOID),
    }
