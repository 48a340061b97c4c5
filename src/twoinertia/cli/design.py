"""``twoinertia design``: the Fig. 7 controller's gains, its loop margins and the sigmoid tuning."""

from __future__ import annotations

import argparse
from typing import Any

from twoinertia import limits
from twoinertia.cli._common import Command, add_json, add_params, plant_params, print_json

__all__ = ["COMMANDS"]


def run_design(args: argparse.Namespace) -> int:
    """Design for the plant; print `twoinertia.design.design_summary` (``--json``) or text.

    Unless the design is the paper's pole placement, the summary carries that one
    beside it (`twoinertia.design.pole_placement_summary`, ``paper_pole_placement``).

    Parameters
    ----------
    args : argparse.Namespace
        ``params``, ``json``, ``sigmoid_a``, ``velocity``, ``velocity_cutoff_Hz``,
        ``no_delay``, ``method``, ``max_Ms``, ``max_overshoot_pct``, ``force``.
    """
    from twoinertia.design import (
        DesignCriteria,
        design_controller,
        design_summary,
        pole_placement_summary,
    )
    from twoinertia.sensors import VelocityEstimator

    params = plant_params(args.params, dt=limits.default_dt())
    cutoff = {} if args.velocity_cutoff_Hz is None else {"cutoff_Hz": args.velocity_cutoff_Hz}
    velocity = VelocityEstimator(args.velocity, **cutoff)
    chosen = {}
    if args.max_Ms is not None:
        chosen["max_Ms"] = args.max_Ms
    if args.max_overshoot_pct is not None:
        chosen["max_overshoot_pct"] = args.max_overshoot_pct
    criteria = DesignCriteria(**chosen)
    delay = not args.no_delay
    design = design_controller(
        params,
        delay=delay,
        velocity=velocity,
        criteria=criteria,
        method=args.method,
        force=args.force,
    )
    out = design_summary(design, params, criteria=criteria, sigmoid_a=args.sigmoid_a)
    if args.method != "pole_placement":
        out["paper_pole_placement"] = pole_placement_summary(design, params, criteria)
    if args.json:
        print_json(out)
        return 0
    _print_text(out, delay)
    return 0


def _print_text(out: dict[str, Any], delay: bool) -> None:
    pi, loop, sig, pre = out["torque_pi"], out["loop"], out["sigmoid"], out["sigmoid_paper_preset"]
    vel, obs, filt, m = out["velocity"], out["observers"], out["filters"], out["margins"]
    crit, step, ideal = out["criteria"], out["step"], out["step_ideal"]
    velocity = loop["velocity"]
    if loop["velocity_cutoff_Hz"] is not None and velocity == "pseudo":
        velocity += f" {loop['velocity_cutoff_Hz']:g} Hz"
    print("Fig. 7 controller design")
    print(f"  velocity P      C_P = {vel['K_P']:.4g} N m s/rad  ({vel['f_vel_Hz']:.1f} Hz)")
    print(
        f"  DOB / RFOB / LDOB cutoffs  {obs['f_dob_Hz']:.1f} / {obs['f_rfob_Hz']:.1f} / "
        f"{obs['f_ldob_Hz']:.1f} Hz"
    )
    print(
        f"  Q_FF {filt['f_ff_Hz']:.1f} Hz, FF pseudo-differential {filt['f_pd_Hz']:.1f} Hz "
        f"(tau_p = {filt['tau_p'] * 1e3:.3f} ms)"
    )
    print(
        f"  torque PI       K_p = {pi['K_p']:.4g} rad/(N m s), K_i = {pi['K_i']:.4g} "
        f"rad/(N m s^2) (poles {pi['pole_Hz']:.1f} Hz, zeta {pi['zeta']:.2g})"
    )
    missed = [k for k, v in out["meets"].items() if not v]
    print(
        f"  criteria        Ms <= {crit['max_Ms']:g}, overshoot <= {crit['max_overshoot_pct']:g} %"
        f" ({'NOT met: ' + ', '.join(missed) if missed else 'all met'})"
    )
    print(
        f"  sensitivity     velocity loop {m['Ms_velocity']:.2f}, torque loop JTC {m['Ms_jtc']:.2f}"
        f", LTC {m['Ms_ltc']:.2f}"
    )
    print(
        f"  1 N m step      bench loop: overshoot {step['overshoot_pct']:.1f} %, settling "
        f"{step['settling_time_s'] * 1e3:.1f} ms, peak T_M {step['peak_T_M_Nm']:.3g} N m; "
        f"ideal: {ideal['overshoot_pct']:.1f} %, {ideal['settling_time_s'] * 1e3:.1f} ms"
    )
    gm_lo, gm_hi = m["gain_margin_interval_dB"]
    pms = ", ".join(f"{p['pm_deg']:.0f} deg at {p['f_Hz']:.0f} Hz" for p in m["phase_margins"])
    print(
        f"  at the motor-torque input (delay {'on' if delay else 'off'}, velocity {velocity}): "
        f"stable={loop['stable']}, max|pole| = {loop['max_pole_radius']:.5f}, "
        f"Ms = {m['Ms_actuator']:.2f}"
    )
    print(
        f"    gain margin interval [{gm_lo:.1f}, {gm_hi:.1f}] dB"
        f" ({'conditionally stable' if m['conditionally_stable'] else 'not conditionally stable'})"
        f"; phase margins: {pms or 'no gain crossover'}"
    )
    if loop["stable"] and any(p["pm_deg"] < 0 for p in m["phase_margins"]):
        print(
            "    note: a negative phase margin at one crossing of |L| = 1 does not make a stable "
            "loop unstable: with several crossings the Nyquist count decides (the closed-loop "
            "poles are all inside the unit circle)"
        )
    cycles = out["limit_cycles"]
    print(
        "  limit cycles    "
        + (
            "none predicted (dead-zone describing function)"
            if not cycles
            else "; ".join(
                f"{c['amplitude_rad'] * 1e3:.3g} mrad at {c['f_Hz']:.1f} Hz"
                f" ({'stable' if c['stable'] else 'unstable'})"
                for c in cycles
            )
        )
    )
    pp = out.get("paper_pole_placement")
    if pp is not None and "step" in pp:
        print(
            f"  paper's pole placement (zeta = 1, {pp['f_torque_Hz']:.0f} Hz, velocity "
            f"{pp['f_vel_Hz']:.0f} Hz): overshoot {pp['step']['overshoot_pct']:.1f} % bench, "
            f"{pp['step_ideal']['overshoot_pct']:.1f} % ideal"
        )
    print(
        f"  sigmoid tuned for eps = {sig['eps'] * 1e3:.3g} mrad, a = {sig['a']:g}: "
        f"K_sig = {sig['K_sig']:.5g}, x1 = {sig['x1'] * 1e3:.4g} mrad, "
        f"intercept = {sig['intercept'] * 1e3:.4g} mrad"
    )
    print(
        f"  paper preset K_sig = {pre['K_sig']:g}, a = {pre['a']:g}: "
        f"intercept = {pre['intercept'] * 1e3:.4g} mrad"
    )


def _options(p: argparse.ArgumentParser) -> None:
    add_params(p, force_also="a weak design")
    add_json(p)
    p.add_argument(
        "--sigmoid-a",
        type=float,
        metavar="A",
        help="sigmoid gain a [1/rad] for the K_sig tuning (default: that of the paper's preset)",
    )
    p.add_argument(
        "--velocity",
        choices=["pseudo", "backward", "ideal"],
        default="pseudo",
        help="velocity estimation the loop runs with (default pseudo, as the real-time "
        "controller and the bench)",
    )
    p.add_argument(
        "--velocity-cutoff-Hz",
        type=float,
        metavar="F",
        help="pseudo-differential cutoff [Hz] (default: that of the real-time controller "
        "and the bench, twoinertia.sensors.DEFAULT_VELOCITY_CUTOFF_HZ)",
    )
    p.add_argument(
        "--no-delay", action="store_true", help="design without the one-sample computation delay"
    )
    p.add_argument(
        "--method",
        choices=["criteria", "pole_placement"],
        default="criteria",
        help="search by the criteria (default) or the paper's pole placement on K/s",
    )
    p.add_argument("--max-Ms", type=float, metavar="MS", help="sensitivity-peak criterion (2)")
    p.add_argument(
        "--max-overshoot-pct", type=float, metavar="PCT", help="step-overshoot criterion [%%] (20)"
    )


COMMANDS = (
    Command(
        "design",
        "design the Fig. 7 controller: gains, margins, sigmoid",
        "twoinertia design --params bench.toml --velocity ideal --json",
        run=run_design,
        options=(_options,),
    ),
)
