"""``twoinertia design``: the Fig. 7 controller's gains, its loop margins and the sigmoid tuning."""

from __future__ import annotations

import argparse
from typing import Any

from twoinertia.cli._common import add_command, add_json, add_params, plant_params, print_json

__all__ = ["register"]


def run_design(args: argparse.Namespace) -> int:
    """Design for the plant and print `twoinertia.design.design_summary` (``--json``) or text.

    Parameters
    ----------
    args : argparse.Namespace
        ``params``, ``json``, ``sigmoid_a``, ``velocity``, ``velocity_cutoff_Hz``,
        ``no_delay``, ``force``.
    """
    from twoinertia.design import design_controller, design_summary
    from twoinertia.sensors import VelocityEstimator

    params = plant_params(args.params)
    cutoff = {} if args.velocity_cutoff_Hz is None else {"cutoff_Hz": args.velocity_cutoff_Hz}
    velocity = VelocityEstimator(args.velocity, **cutoff)
    delay = not args.no_delay
    design = design_controller(params, delay=delay, velocity=velocity, force=args.force)
    out = design_summary(design, params, delay=delay, sigmoid_a=args.sigmoid_a)
    if args.json:
        print_json(out)
        return 0
    pi, loop, sig, pre = out["torque_pi"], out["loop"], out["sigmoid"], out["sigmoid_paper_preset"]
    vel, obs, filt = out["velocity"], out["observers"], out["filters"]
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
        f"rad/(N m s^2), double pole {pi['pole_Hz']:.1f} Hz"
    )
    print(
        f"  loop (delay {'on' if delay else 'off'}, velocity {velocity}): "
        f"stable={loop['stable']}, "
        f"max|pole| = {loop['max_pole_radius']:.5f}, Ms = {loop['sensitivity_peak']:.2f}, "
        f"GM = {loop['gain_margin_dB']:.1f} dB, PM = {loop['phase_margin_deg']:.1f} deg"
    )
    if loop["stable"] and loop["phase_margin_deg"] < 0:
        print(
            "  note: stable with a negative crossover phase margin: the loop is conditionally"
            " stable (the torque PI and the DOB integrate); the criterion is Ms"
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
    return 0


def register(subparsers: Any) -> None:
    """Add ``design`` to the top-level sub-parsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From the top-level parser.
    """
    p = add_command(
        subparsers,
        "design",
        "design the Fig. 7 controller: gains, margins, sigmoid",
        "twoinertia design --params bench.toml --velocity ideal --json",
    )
    add_params(p)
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
    p.add_argument("--force", action="store_true", help="warn instead of failing on a weak design")
    p.set_defaults(func=run_design)
