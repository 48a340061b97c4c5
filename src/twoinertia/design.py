"""Design of the Fig. 7 controller by explicit criteria, and the figures a drive engineer signs off.

The paper gives no gains: the velocity P and the DOB are "as high as possible
considering the stable margin", the RFOB is at 50 Hz and the torque PI is
placed on ``T_s = (K/s) dw`` (Section IV-A). Placed that way, the PI ignores
the RFOB's low-pass that ``T_s_hat`` has passed: with the joint-torque
feed-forward doing most of the work, the PI keeps integrating the lag of its
measurement and the 1 N m step of Fig. 8 overshoots by 30-50 %. So the gains
are chosen here on the loop that includes the RFOB filter, the computation
delay and the velocity estimator (`twoinertia.analysis`), by these criteria
(`DesignCriteria`):

* **velocity loop**: sensitivity peak ``Ms_velocity <= max_Ms`` (2.0) at the
  motor-torque input with the torque loop open;
* **joint-torque loop**: ``Ms_jtc`` and ``Ms_ltc <= max_Ms``, the loop broken
  at the torque-PI output, in joint-torque and load-side torque control;
* **step**: the 1 N m joint-torque step through the 50 Hz reference filter
  overshoots by at most ``max_overshoot_pct`` (20 %), both in the ideal loop
  (no delay, ideal velocities: Section IV) and in the bench's loop (one-sample
  delay, velocities from the encoder angles: Section V);
* **objective**: among the designs that meet them, the shortest 2 % settling
  time of that step on the bench's loop.

Why not the sensitivity at the motor-torque input with every loop closed: in
joint-torque control with the load free, the PI regulates ``T_s_hat = 0`` at
DC, so the controller cancels the motor's own viscosity and the rigid-body
motion sees the loop gain ``-D_M / (D_M + D_L)``: ``S(0) = 1 + D_M / D_L``,
exactly 2 for Table I whatever the gains (an actuator-gain error of x2 makes
the rigid body marginally stable). That sensitivity, the gain-margin interval
and the phase margins there are reported (`design_summary`), not designed.

Search (`design_controller`): velocity bandwidths from 200 Hz down, DOB cutoff
2, 1.5 or 1 times it; per ratio the fastest two that meet the velocity-loop
criterion; for each, the torque PI ``K_p = 2 zeta w/K_n``, ``K_i = w^2/K_n``
with ``zeta`` in (1, 1.5, 2, 0.7) and the fastest ``w`` on a grid from 30 Hz
down that meets the torque and step criteria (bisection); the best settling
time wins. The LDOB cutoff is then the
highest of 50 ... 5 Hz that keeps the load-side torque loop within ``max_Ms``
on the bench's loop (`ideal_variant` finds its own for the ideal Section IV
loop). ``method="pole_placement"`` keeps the paper's rule instead (zeta = 1,
the fastest pole in 20 ... 5 Hz and the fastest velocity loop meeting the Ms
criteria, no step criterion) so that its overshoot can be reported beside.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from twoinertia import limits
from twoinertia.analysis import (
    STEP_AMPLITUDE_NM,
    STEP_CUTOFF_HZ,
    LinearLoop,
    limit_cycles,
    linear_loop,
    loop_report,
    step_response,
)
from twoinertia.controller import ControllerDesign
from twoinertia.errors import DesignError, ParameterError
from twoinertia.params import PAPER_DT, PlantParams, check_finite, check_positive, check_type
from twoinertia.sensors import VelocityEstimator

__all__ = [
    "DesignCriteria",
    "check_design",
    "design_controller",
    "design_summary",
    "evaluate_design",
    "ideal_loop",
    "ideal_variant",
    "pole_placement_beside",
    "pole_placement_summary",
]

_VEL_GRID_HZ = tuple(float(f) for f in np.geomspace(200.0, 20.0, 11))
_DOB_RATIOS = (2.0, 1.5, 1.0)
_TORQUE_GRID_HZ = tuple(float(f) for f in np.geomspace(30.0, 3.0, 11))
_ZETAS = (1.0, 1.5, 2.0, 0.7)
_LDOB_GRID_HZ = (50.0, 40.0, 30.0, 25.0, 20.0, 15.0, 10.0, 7.0, 5.0)
_PAPER_TORQUE_GRID_HZ = (20.0, 15.0, 10.0, 7.0, 5.0)
_N_FREQ_SEARCH = 400
_MARGINAL = 1.0 + 1e-6  # without the torque PI, T_s integrates: radius 1 is fine there


@dataclass(frozen=True)
class DesignCriteria:
    """The acceptance criteria of a design (module docstring).

    Parameters
    ----------
    max_Ms : float
        Largest sensitivity peak of the velocity loop and of the joint-torque
        loop (JTC and LTC) [-], > 1. ``Ms <= 2`` guarantees a gain margin of
        at least 6 dB and a phase margin of at least 29 deg at that point.
    max_overshoot_pct : float
        Largest overshoot of the joint-torque step [%], >= 0.
    step_amplitude_Nm : float
        Amplitude of the step [N m], > 0.
    ref_cutoff_Hz : float
        First-order low-pass of the step reference [Hz] (Section IV-A: 50 Hz).
    step_duration_s : float
        Length of the step response evaluated [s].
    """

    max_Ms: float = 2.0
    max_overshoot_pct: float = 20.0
    step_amplitude_Nm: float = STEP_AMPLITUDE_NM
    ref_cutoff_Hz: float = STEP_CUTOFF_HZ
    step_duration_s: float = 0.5

    def __post_init__(self) -> None:
        if not check_positive("max_Ms", self.max_Ms) > 1.0:
            raise ParameterError(f"max_Ms must be > 1 (a sensitivity peak), got {self.max_Ms!r}")
        if not self.max_overshoot_pct >= 0.0:
            raise ParameterError(
                f"max_overshoot_pct must be >= 0 %, got {self.max_overshoot_pct!r}"
            )
        check_positive("step_amplitude_Nm", self.step_amplitude_Nm, "N m")
        check_positive("ref_cutoff_Hz", self.ref_cutoff_Hz, "Hz")
        check_positive("step_duration_s", self.step_duration_s, "s")


def _peak(L: np.ndarray) -> float:
    return float(np.max(1.0 / np.abs(1.0 + L)))


def _grid(dt: float, n: int = _N_FREQ_SEARCH) -> np.ndarray:
    return np.geomspace(0.01, 0.5 / dt * 0.999, n)


def _velocity_ms(loop: LinearLoop) -> tuple[float, float]:
    """Ms of the velocity loop (torque PI off) at the motor-torque input, and its pole radius."""
    inner = linear_loop(loop.design.replace(feedback=False), loop.params, loop.delay, loop.sensors)
    return _peak(inner.loop_response(_grid(loop.dt))), inner.max_pole_radius()


def _torque_ms(loop: LinearLoop) -> float:
    return _peak(loop.torque_loop_response(_grid(loop.dt)))


def _bench_loop(design: ControllerDesign, params: PlantParams) -> LinearLoop:
    """The bench's loop: the design's computation delay and its velocity estimator."""
    return linear_loop(design, params.replace(eps=0.0), design.delay, design.sensors())


def ideal_loop(design: ControllerDesign, params: PlantParams) -> LinearLoop:
    """The ideal Section IV loop: no delay (observers aligned for it), ideal velocities.

    Parameters
    ----------
    design : ControllerDesign
        The controller (its delay is dropped).
    params : PlantParams
        The plant (its backlash closed).

    Returns
    -------
    LinearLoop
    """
    return linear_loop(design.replace(delay=False), params.replace(eps=0.0), False, None)


def _step(loop: LinearLoop, c: DesignCriteria) -> Any:
    return step_response(loop, c.step_amplitude_Nm, c.ref_cutoff_Hz, c.step_duration_s)


def _fits_torque_loop(cand: ControllerDesign, params: PlantParams, c: DesignCriteria) -> Any:
    """The bench step of ``cand`` if its JTC loop meets the torque and step criteria, else None."""
    loop = _bench_loop(cand, params)
    if loop.max_pole_radius() >= 1.0 or _torque_ms(loop) > c.max_Ms:
        return None
    st = _step(loop, c)
    if not (st.overshoot_pct <= c.max_overshoot_pct and math.isfinite(st.settling_time_s)):
        return None
    return st


def _fit_ldob(
    design: ControllerDesign, params: PlantParams, c: DesignCriteria, ideal: bool
) -> ControllerDesign | None:
    """Highest LDOB cutoff whose LTC loop is stable with ``Ms_ltc <= max_Ms`` (None if none)."""
    for f in _LDOB_GRID_HZ:
        cand = design.replace(f_ldob_Hz=f)
        ltc = cand.replace(mode="ltc")
        loop = ideal_loop(ltc, params) if ideal else _bench_loop(ltc, params)
        if loop.max_pole_radius() < 1.0 and _torque_ms(loop) <= c.max_Ms:
            return cand
    return None


def _candidates(
    params: PlantParams,
    dt: float,
    delay: bool,
    f_vel_Hz: float | None,
    dob_ratio: float | None,
    c: DesignCriteria,
    options: dict[str, Any],
) -> list[ControllerDesign]:
    """Velocity-loop candidates: per DOB ratio, the fastest two that meet the velocity criterion.

    "As high as possible considering the stable margin" (Section IV-A): for
    each DOB ratio the grid is scanned from the fastest bandwidth down; the
    first that passes and the next slower one are kept (the torque loop may
    settle faster on the slightly slower one).
    """
    vels = _VEL_GRID_HZ if f_vel_Hz is None else (float(f_vel_Hz),)
    ratios = _DOB_RATIOS if dob_ratio is None else (float(dob_ratio),)
    fixed_dob: Any = options.get("f_dob_Hz")
    rest = {k: v for k, v in options.items() if k != "f_dob_Hz"}  # the caller's stay whole
    out = []
    for ratio in ratios if fixed_dob is None else (None,):
        kept = 0
        for f_vel in vels:
            f_dob = fixed_dob if ratio is None else min(f_vel * ratio, 0.45 / dt)
            cand = ControllerDesign(
                nominal=params, dt=dt, f_vel_Hz=f_vel, f_dob_Hz=f_dob, delay=delay, **rest
            )
            ms, radius = _velocity_ms(_bench_loop(cand, params))
            if ms <= c.max_Ms and radius <= _MARGINAL:
                out.append(cand)
                kept += 1
                if kept == 2:
                    break
    return out


def _fastest_pi(
    cand: ControllerDesign, params: PlantParams, c: DesignCriteria, zeta: float
) -> tuple[float, ControllerDesign] | None:
    """(bench settling time, design) of the fastest torque pole on the grid meeting the criteria.

    Bisection on the grid (30 ... 3 Hz): a slower pole overshoots less (the PI
    integrates less of the RFOB's lag) and has a smaller Ms, so feasibility is
    taken as monotone in the pole frequency.
    """

    def trial(i: int) -> tuple[float, ControllerDesign] | None:
        d = cand.replace(f_torque_Hz=_TORQUE_GRID_HZ[i], torque_zeta=zeta)
        st = _fits_torque_loop(d, params, c)
        if st is None:
            return None
        if _step(ideal_loop(d, params), c).overshoot_pct > c.max_overshoot_pct:
            return None
        return st.settling_time_s, d

    lo, hi = 0, len(_TORQUE_GRID_HZ) - 1  # indices: 0 is the fastest pole
    last = trial(hi)
    if last is None:
        return None
    best = last
    while hi - lo > 1:
        mid = (lo + hi) // 2
        r = trial(mid)
        if r is None:
            lo = mid
        else:
            hi, best = mid, r
    if lo == 0 and hi == 1:
        r = trial(0)
        if r is not None:
            best = r
    return best


def design_controller(
    params: PlantParams | None = None,
    *,
    dt: float = PAPER_DT,
    delay: bool = True,
    criteria: DesignCriteria | None = None,
    method: str = "criteria",
    f_vel_Hz: float | None = None,
    dob_ratio: float | None = None,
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
    delay : bool
        The controller runs with a one-sample computation delay (the bench
        has one); the design's observers are aligned for it (`ControllerDesign.delay`).
    criteria : DesignCriteria, optional
        The acceptance criteria (default `DesignCriteria()`).
    method : {'criteria', 'pole_placement'}
        The search by criteria, or the paper's pole placement (zeta = 1 on
        ``K_n/s``, the fastest pole and velocity loop meeting the Ms criteria).
    f_vel_Hz : float, optional
        Fix the velocity bandwidth [Hz] instead of searching it.
    dob_ratio : float, optional
        Fix the DOB cutoff as this multiple of the velocity bandwidth.
    force : bool
        Return the best candidate with a warning instead of raising when no
        design meets the criteria (or when the fixed settings violate them).
    **options
        Any other `ControllerDesign` field (``f_torque_Hz`` and ``torque_zeta``
        fix the torque PI; ``f_ldob_Hz`` the LDOB; ``velocity``,
        ``compensation``, ``mode``, ...). The loop is checked with the
        design's velocity estimator (default the deployed pseudo-differential;
        ``VelocityEstimator('ideal')`` for ideal velocities).

    Returns
    -------
    ControllerDesign

    Raises
    ------
    DesignError
        No candidate meets the criteria (the message says which criterion
        failed and what to change), unless ``force``.
    """
    params = params or PlantParams()
    check_type("params", params, PlantParams)
    dt = check_positive("dt", dt, "s")
    limits.check_plant(params, dt=dt, force=force)
    for key, f in {"f_vel_Hz": f_vel_Hz, **options}.items():
        if key.endswith("_Hz") and f is not None:
            limits.check_frequency(key, check_finite(key, f), dt, force=force)
    c = criteria or DesignCriteria()
    if method not in ("criteria", "pole_placement"):
        raise ParameterError(f"method must be 'criteria' or 'pole_placement', got {method!r}")
    options = dict(options)

    def fail(message: str, fallback: ControllerDesign | None = None) -> ControllerDesign:
        """Raise `DesignError`; with ``force``, warn and return a design instead.

        That design is ``fallback``, else one at the fixed settings and
        ``f_vel_Hz`` (default the slowest bandwidth of the grid).
        """
        if not force:
            raise DesignError(message)
        warnings.warn(message, RuntimeWarning, stacklevel=3)
        if fallback is not None:
            return fallback
        kw = {"f_vel_Hz": f_vel_Hz or _VEL_GRID_HZ[-1], **options}
        kw.setdefault("f_dob_Hz", min(2.0 * kw["f_vel_Hz"], 0.45 / dt))
        return ControllerDesign(nominal=params, dt=dt, delay=delay, **kw)

    fixed_ldob = "f_ldob_Hz" in options
    options.setdefault("f_ldob_Hz", 10.0)  # refitted below unless fixed
    cands = _candidates(params, dt, delay, f_vel_Hz, dob_ratio, c, options)
    if not cands:
        return fail(
            "no velocity bandwidth keeps the velocity loop's sensitivity peak "
            f"within Ms <= {c.max_Ms:g}{_stiffness_hint(params, dt)}; lower f_vel_Hz or sample "
            "faster"
        )
    best: tuple[float, ControllerDesign] | None = None
    fixed_pi = "f_torque_Hz" in options
    for cand in cands:
        if method == "pole_placement":
            for f_t in [cand.f_torque_Hz] if fixed_pi else _PAPER_TORQUE_GRID_HZ:
                trial = cand.replace(f_torque_Hz=f_t, torque_zeta=1.0)
                loop = _bench_loop(trial, params)
                if loop.max_pole_radius() < 1.0 and _torque_ms(loop) <= c.max_Ms:
                    best = (0.0, trial)
                    break
            if best is not None:
                break
            continue
        if fixed_pi:
            st = _fits_torque_loop(cand, params, c)
            found = None if st is None else (st.settling_time_s, cand)
            results = [found]
        else:
            results = [_fastest_pi(cand, params, c, z) for z in _ZETAS]
        for r in results:
            if r is not None and (best is None or r[0] < best[0]):
                best = r
    if best is None:
        what = "the torque loop and step" if method == "criteria" else "the torque loop"
        return fail(
            f"no torque PI meets the criteria of {what} (Ms <= {c.max_Ms:g}, overshoot <= "
            f"{c.max_overshoot_pct:g} %) with any acceptable velocity loop; relax the criteria, "
            "lower f_rfob_Hz's lag (raise it) or check the plant parameters"
        )
    design = best[1]
    if fixed_ldob:
        return design
    fitted = _fit_ldob(design, params, c, ideal=False)
    if fitted is None:
        return fail(
            f"no LDOB cutoff in {list(_LDOB_GRID_HZ)} Hz keeps the load-side torque loop within "
            f"Ms <= {c.max_Ms:g}; set f_ldob_Hz or relax max_Ms",
            design,
        )
    return fitted


def _stiffness_hint(params: PlantParams, dt: float) -> str:
    f_res = math.sqrt(params.K * (1.0 / params.J_M + 1.0 / params.J_L)) / (2.0 * math.pi)
    if f_res <= 0.1 / dt:
        return ""
    return (
        f" (the resonance, {f_res:.0f} Hz, is above a tenth of the sampling rate "
        f"{1.0 / dt:.0f} Hz: with the computation delay the torsional-velocity loop loses its "
        "phase there)"
    )


def ideal_variant(
    design: ControllerDesign,
    params: PlantParams | None = None,
    criteria: DesignCriteria | None = None,
) -> ControllerDesign:
    """The design for the ideal Section IV loop: no delay, ideal velocities, its own LDOB.

    The gains are kept as designed for the bench. Only the observers'
    alignment changes (``delay=False``), the velocities become the plant's own
    (``VelocityEstimator('ideal')``), and the LDOB cutoff is searched again on
    that loop, over the grid of `design_controller` (50 ... 5 Hz).

    Parameters
    ----------
    design : ControllerDesign
        A design (usually for the bench, with ``delay=True``).
    params : PlantParams, optional
        The plant (default the nominal model).
    criteria : DesignCriteria, optional
        For the LDOB cutoff (the highest meeting ``max_Ms`` in LTC).

    Returns
    -------
    ControllerDesign
        Same gains, ``delay=False``, ``velocity='ideal'``, LDOB cutoff refitted
        (kept if none qualifies).
    """
    params = params or design.nominal
    ideal = design.replace(delay=False, velocity=VelocityEstimator("ideal"))
    return _fit_ldob(ideal, params, criteria or DesignCriteria(), ideal=True) or ideal


@dataclass(frozen=True)
class DesignEvaluation:
    """What a design achieves against `DesignCriteria` (see `evaluate_design`).

    Attributes
    ----------
    Ms_velocity, Ms_jtc, Ms_ltc : float
        Sensitivity peaks of the velocity loop and of the torque loop (JTC, LTC), bench loop.
    step_bench, step_ideal : dict
        ``overshoot_pct``, ``settling_time_s``, ``peak_T_M_Nm`` of the step.
    actuator : dict
        `twoinertia.analysis.LoopReport.to_dict` at the motor-torque input (bench loop).
    limit_cycles : list of dict
        Predicted backlash limit cycles of the bench loop (JTC, load free).
    meets : dict of str to bool
        Each criterion, met or not.
    """

    Ms_velocity: float
    Ms_jtc: float
    Ms_ltc: float
    step_bench: dict[str, float]
    step_ideal: dict[str, float]
    actuator: dict[str, Any]
    limit_cycles: list[dict[str, Any]]
    meets: dict[str, bool]

    @property
    def ok(self) -> bool:
        """All criteria met."""
        return all(self.meets.values())


def evaluate_design(
    design: ControllerDesign,
    params: PlantParams | None = None,
    criteria: DesignCriteria | None = None,
) -> DesignEvaluation:
    """Every criterion of ``design`` on the plant ``params`` (default its nominal model).

    The sensitivity peaks, the actuator-side loop report and the bench step
    come from the bench loop (the design's own delay and velocity estimator,
    in JTC, and in LTC for ``Ms_ltc``), the ideal step from `ideal_loop`; the
    limit cycles are those the dead zone of ``params.eps`` can sustain in the
    bench loop. A missed criterion does not raise: ``meets`` records it
    (`check_design` raises).

    Parameters
    ----------
    design : ControllerDesign
        The controller (its ``delay`` and ``velocity`` define the bench loop).
    params : PlantParams, optional
        The plant analysed (its backlash closed; eps enters the limit cycles).
    criteria : DesignCriteria, optional
        Default `DesignCriteria()`.

    Returns
    -------
    DesignEvaluation
    """
    params = params or design.nominal
    c = criteria or DesignCriteria()
    jtc = _bench_loop(design.replace(mode="jtc"), params)
    ltc = _bench_loop(design.replace(mode="ltc"), params)
    ms_v, r_v = _velocity_ms(jtc)
    ms_j, ms_l = _torque_ms(jtc), _torque_ms(ltc)
    bench, ideal = _step(jtc, c), _step(ideal_loop(design, params), c)
    rep = loop_report(design.replace(mode="jtc"), params.replace(eps=0.0), design.delay,
                      design.sensors())  # fmt: skip
    stable_ltc = ltc.max_pole_radius() < 1.0
    meets = {
        "stable_jtc": rep.stable,
        "stable_ltc": stable_ltc,
        "Ms_velocity": ms_v <= c.max_Ms and r_v <= _MARGINAL,
        "Ms_jtc": ms_j <= c.max_Ms,
        "Ms_ltc": ms_l <= c.max_Ms,
        "overshoot_bench": bench.overshoot_pct <= c.max_overshoot_pct,
        "overshoot_ideal": ideal.overshoot_pct <= c.max_overshoot_pct,
    }
    cycles = limit_cycles(linear_loop(design.replace(mode="jtc"), params, design.delay,
                                      design.sensors()))  # fmt: skip
    return DesignEvaluation(
        Ms_velocity=ms_v,
        Ms_jtc=ms_j,
        Ms_ltc=ms_l,
        step_bench=bench.to_dict(),
        step_ideal=ideal.to_dict(),
        actuator=rep.to_dict(),
        limit_cycles=[lc.to_dict() for lc in cycles],
        meets=meets,
    )


def check_design(
    design: ControllerDesign,
    params: PlantParams | None = None,
    *,
    criteria: DesignCriteria | None = None,
    force: bool = False,
) -> DesignEvaluation:
    """Raise `DesignError` (or warn, with ``force``) when ``design`` misses a criterion.

    The criteria are judged by `evaluate_design`. The message names every
    missed criterion with what the design reached, the criteria it was held
    to, and what to lower: the velocity bandwidth or the DOB cutoff when the
    velocity loop fails or the JTC loop is unstable, else the torque pole, the
    LDOB cutoff or the damping ratio.

    Parameters
    ----------
    design : ControllerDesign
        The controller.
    params : PlantParams, optional
        The plant (default the nominal model).
    criteria : DesignCriteria, optional
        Default `DesignCriteria()`.
    force : bool
        Warn instead of raising.

    Returns
    -------
    DesignEvaluation
    """
    ev = evaluate_design(design, params, criteria)
    failed = [k for k, v in ev.meets.items() if not v]
    if failed:
        c = criteria or DesignCriteria()
        numbers = {
            "stable_jtc": f"max |pole| {ev.actuator['max_pole_radius']:.4f}",
            "stable_ltc": "the LTC loop is unstable",
            "Ms_velocity": f"Ms_velocity {ev.Ms_velocity:.2f}",
            "Ms_jtc": f"Ms_jtc {ev.Ms_jtc:.2f}",
            "Ms_ltc": f"Ms_ltc {ev.Ms_ltc:.2f}",
            "overshoot_bench": f"bench overshoot {ev.step_bench['overshoot_pct']:.1f} %",
            "overshoot_ideal": f"ideal overshoot {ev.step_ideal['overshoot_pct']:.1f} %",
        }
        hint = (
            "lower f_vel_Hz or f_dob_Hz"
            if not (ev.meets["Ms_velocity"] and ev.meets["stable_jtc"])
            else "lower f_torque_Hz, f_ldob_Hz or torque_zeta"
        )
        msg = (
            f"the design misses {', '.join(failed)} ({'; '.join(numbers[k] for k in failed)}; "
            f"criteria Ms <= {c.max_Ms:g}, overshoot <= {c.max_overshoot_pct:g} %); {hint}"
        )
        if ev.meets["stable_jtc"] is False:
            msg = "the linearised loop is unstable: " + msg
        if force:
            warnings.warn(msg, RuntimeWarning, stacklevel=2)
        else:
            raise DesignError(msg)
    return ev


def design_summary(
    design: ControllerDesign,
    params: PlantParams | None = None,
    *,
    criteria: DesignCriteria | None = None,
    sigmoid_a: float | None = None,
) -> dict[str, Any]:
    """Everything ``twoinertia design`` reports about ``design``, JSON-ready.

    The command adds `pole_placement_summary` under ``paper_pole_placement``
    when ``design`` is not itself the paper's pole placement.

    Parameters
    ----------
    design : ControllerDesign
        The designed controller; its loop is analysed with its own delay and
        velocity estimator (``design.delay``, ``design.velocity``).
    params : PlantParams, optional
        Plant the loop is analysed on (default ``design.nominal``).
    criteria : DesignCriteria, optional
        The criteria the design is checked against.
    sigmoid_a : float, optional
        Steepness ``a`` [1/rad] of the sigmoid model tuned for ``params.eps``
        by the Section VI rule (default that of the paper's preset).

    Returns
    -------
    dict
        ``params``, ``design``, ``torque_pi``, ``velocity``, ``observers``,
        ``filters``, ``criteria``, ``meets``, ``step`` (bench loop:
        ``overshoot_pct``, ``settling_time_s``, ``peak_T_M_Nm``), ``step_ideal``,
        ``margins`` (``Ms_jtc``, ``Ms_ltc``, ``Ms_velocity``, ``Ms_actuator``,
        ``gain_margin_dB``, ``gain_margin_interval_dB``, ``conditionally_stable``,
        ``phase_margin_deg``, ``phase_margins``), ``limit_cycles``, ``loop``
        (the actuator-side loop report), ``sigmoid`` (the tuned model) and
        ``sigmoid_paper_preset``; SI units, frequencies in Hz.
    """
    from twoinertia.compensation import PAPER_SIGMOID, SigmoidModel

    params = params or design.nominal
    c = criteria or DesignCriteria()
    ev = evaluate_design(design, params, c)
    sig = SigmoidModel.tuned(params.eps, PAPER_SIGMOID.a if sigmoid_a is None else sigmoid_a)

    def sigmoid(m: SigmoidModel) -> dict[str, float]:
        return {k: getattr(m, k) for k in ("K_sig", "a", "x1", "intercept")}

    act = ev.actuator
    out: dict[str, Any] = {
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
        "criteria": asdict(c),
        "meets": ev.meets,
        "step": ev.step_bench,
        "step_ideal": ev.step_ideal,
        "margins": {
            "Ms_jtc": ev.Ms_jtc,
            "Ms_ltc": ev.Ms_ltc,
            "Ms_velocity": ev.Ms_velocity,
            "Ms_actuator": act["sensitivity_peak"],
            "gain_margin_dB": act["gain_margin_dB"],
            "gain_margin_interval_dB": act["gain_margin_interval_dB"],
            "conditionally_stable": act["conditionally_stable"],
            "phase_margin_deg": act["phase_margin_deg"],
            "phase_margins": act["phase_margins"],
        },
        "limit_cycles": ev.limit_cycles,
        "loop": {
            **act,
            "velocity_cutoff_Hz": (
                design.velocity.cutoff_Hz if design.velocity.method == "pseudo" else None
            ),
        },
        "sigmoid": {**sigmoid(sig), "eps": params.eps},
        "sigmoid_paper_preset": sigmoid(PAPER_SIGMOID),
    }
    return out


def pole_placement_beside(
    design: ControllerDesign, params: PlantParams, criteria: DesignCriteria
) -> ControllerDesign:
    """The paper's pole placement (``method="pole_placement"``) for the loop of ``design``.

    Same plant ``params``, sampling period, delay and velocity estimator, and
    the same ``criteria`` for its velocity loop: what ``design`` is compared
    with (`pole_placement_summary`, the Fig. 7 case).

    Parameters
    ----------
    design : ControllerDesign
        The design whose loop is kept.
    params : PlantParams
        The plant.
    criteria : DesignCriteria
        The criteria.

    Raises
    ------
    DesignError
        If the paper's rule finds no stable design.
    """
    return design_controller(
        params,
        dt=design.dt,
        delay=design.delay,
        criteria=criteria,
        method="pole_placement",
        velocity=design.velocity,
    )


def pole_placement_summary(
    design: ControllerDesign,
    params: PlantParams | None = None,
    criteria: DesignCriteria | None = None,
) -> dict[str, Any]:
    """The paper's pole-placement design beside ``design``: its settings, steps and margins.

    Designed by `pole_placement_beside` and evaluated against the same
    criteria; JSON-ready.

    Parameters
    ----------
    design : ControllerDesign
        The design it is compared with.
    params : PlantParams, optional
        Plant of both (default ``design.nominal``).
    criteria : DesignCriteria, optional
        Default `DesignCriteria()`.

    Returns
    -------
    dict
        ``f_vel_Hz``, ``f_dob_Hz``, ``f_torque_Hz``, ``torque_pi``, ``step``,
        ``step_ideal``, ``margins`` (``Ms_jtc``, ``Ms_ltc``, ``Ms_velocity``) and
        ``meets``; or ``{"error": ...}`` when the paper's rule finds no design.
    """
    params = params or design.nominal
    c = criteria or DesignCriteria()
    try:
        pp = pole_placement_beside(design, params, c)
    except DesignError as exc:
        return {"error": str(exc)}
    pev = evaluate_design(pp, params, c)
    return {
        "f_vel_Hz": pp.f_vel_Hz,
        "f_dob_Hz": pp.f_dob_Hz,
        "f_torque_Hz": pp.f_torque_Hz,
        "torque_pi": pp.torque_pi,
        "step": pev.step_bench,
        "step_ideal": pev.step_ideal,
        "margins": {"Ms_jtc": pev.Ms_jtc, "Ms_ltc": pev.Ms_ltc, "Ms_velocity": pev.Ms_velocity},
        "meets": pev.meets,
    }
