"""Command-line interface: argument parsing and printing only, no numerics.

Every user error (bad parameter file, bad option, bad log) is printed as one
line ``twoinertia: error: ...`` with exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any

from twoinertia.engine import SimulationError
from twoinertia.errors import LogError
from twoinertia.params import ParameterError, PlantParams, load_params

__all__ = ["main"]


class CliError(Exception):
    """A user error reported as one line with exit code 2."""


def _params(path: str | None) -> PlantParams:
    return PlantParams() if path is None else load_params(path)


def _json_default(obj: Any) -> Any:
    try:
        import numpy as np

        if isinstance(obj, np.ndarray):
            return obj.tolist()
        if isinstance(obj, np.generic):
            return obj.item()
    except ImportError:  # pragma: no cover
        pass
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _clean(obj: Any) -> Any:
    """Replace NaN/inf by None so the output is strict JSON."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def print_json(obj: Any) -> None:
    """Print ``obj`` as strict JSON (NaN -> null)."""
    print(json.dumps(_clean(obj), indent=2, default=_json_default, allow_nan=False))


def _cmd_analyze(args: argparse.Namespace) -> int:
    from twoinertia.model import summary

    params = _params(args.params)
    s = summary(params)
    if args.json:
        print_json(s)
        return 0
    units = PlantParams.units()
    print("Two-inertia plant (Fig. 3)")
    for k, v in params.to_dict().items():
        print(f"  {k:10s} = {v:<12.6g} {units[k]}")
    print(f"  resonance      {s['f_resonance_Hz']:8.2f} Hz  (zeta {s['zeta_resonance']:.4f})")
    print(
        f"  antiresonance  {s['f_antiresonance_Hz']:8.2f} Hz  (zeta {s['zeta_antiresonance']:.4f})"
    )
    print("  paper's text: resonance 71 Hz, antiresonance 57 Hz (Table I gives the values above)")
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    from twoinertia.analysis import loop_report
    from twoinertia.compensation import PAPER_SIGMOID, SigmoidModel
    from twoinertia.design import design_controller
    from twoinertia.sensors import VelocityEstimator

    params = _params(args.params)
    velocity = VelocityEstimator(args.velocity, args.velocity_cutoff_Hz)
    design = design_controller(params, delay=not args.no_delay, velocity=velocity, force=args.force)
    rep = loop_report(design, params, delay=not args.no_delay, sensors=design.sensors())
    sig = SigmoidModel.tuned(params.eps, args.sigmoid_a)
    out = {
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
            "computation_delay": not args.no_delay,
            "velocity": args.velocity,
            "velocity_cutoff_Hz": args.velocity_cutoff_Hz,
        },
        "sigmoid": {
            "K_sig": sig.K_sig,
            "a": sig.a,
            "x1": sig.x1,
            "intercept": sig.intercept,
            "eps": params.eps,
        },
        "sigmoid_paper_preset": {
            "K_sig": PAPER_SIGMOID.K_sig,
            "a": PAPER_SIGMOID.a,
            "x1": PAPER_SIGMOID.x1,
            "intercept": PAPER_SIGMOID.intercept,
        },
    }
    if args.json:
        print_json(out)
        return 0
    pi = design.torque_pi
    print("Fig. 7 controller design")
    print(f"  velocity P      C_P = {design.K_P:.4g} N m s/rad  ({design.f_vel_Hz:.1f} Hz)")
    print(
        f"  DOB / RFOB / LDOB cutoffs  {design.f_dob_Hz:.1f} / {design.f_rfob_Hz:.1f} / "
        f"{design.f_ldob_Hz:.1f} Hz"
    )
    print(
        f"  Q_FF {design.f_ff_Hz:.1f} Hz, FF pseudo-differential {design.f_pd_Hz:.1f} Hz "
        f"(tau_p = {design.tau_p * 1e3:.3f} ms)"
    )
    print(
        f"  torque PI       K_p = {pi['K_p']:.4g} rad/(N m s), K_i = {pi['K_i']:.4g} "
        f"rad/(N m s^2), double pole {pi['pole_Hz']:.1f} Hz"
    )
    print(
        f"  loop (delay {'on' if not args.no_delay else 'off'}, velocity {args.velocity}): "
        f"stable={rep.stable}, "
        f"max|pole| = {rep.max_pole_radius:.5f}, Ms = {rep.sensitivity_peak:.2f}, "
        f"GM = {rep.gain_margin_dB:.1f} dB, PM = {rep.phase_margin_deg:.1f} deg"
    )
    print(
        f"  sigmoid tuned for eps = {params.eps * 1e3:.3g} mrad, a = {sig.a:g}: "
        f"K_sig = {sig.K_sig:.5g}, x1 = {sig.x1 * 1e3:.4g} mrad, "
        f"intercept = {sig.intercept * 1e3:.4g} mrad"
    )
    print(
        f"  paper preset K_sig = {PAPER_SIGMOID.K_sig}, a = {PAPER_SIGMOID.a:g}: "
        f"intercept = {PAPER_SIGMOID.intercept * 1e3:.4g} mrad"
    )
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from twoinertia.export import build_plant_fmu, write_plant_c

    params = _params(args.params)
    if args.format == "c":
        paths = write_plant_c(params, args.out, args.dt)
    else:
        paths = [build_plant_fmu(params, args.out, args.dt)]
    for path in paths:
        print(path)
    return 0


def _build_parser() -> argparse.ArgumentParser:
    from twoinertia import __version__

    parser = argparse.ArgumentParser(
        prog="twoinertia",
        description="Joint torque control and backlash compensation for two-inertia drives.",
    )
    parser.add_argument("--version", action="version", version=f"twoinertia {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("analyze", help="FRF resonance/antiresonance and poles of the plant")
    p.add_argument("--params", metavar="FILE", help="plant parameters (TOML, [plant] table)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_analyze)

    p = sub.add_parser("design", help="design the Fig. 7 controller: gains, margins, sigmoid")
    p.add_argument("--params", metavar="FILE", help="plant parameters (TOML, [plant] table)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--sigmoid-a",
        type=float,
        default=5000.0,
        metavar="A",
        help="sigmoid gain a [1/rad] for the K_sig tuning (default 5000)",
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
        default=500.0,
        metavar="F",
        help="pseudo-differential cutoff [Hz] (default 500)",
    )
    p.add_argument(
        "--no-delay", action="store_true", help="design without the one-sample computation delay"
    )
    p.add_argument("--force", action="store_true", help="warn instead of failing on a weak design")
    p.set_defaults(func=_cmd_design)

    p = sub.add_parser("export", help="the plant as C99 source or an FMI 2.0 co-simulation FMU")
    formats = p.add_subparsers(dest="format", metavar="FORMAT", required=True)
    for fmt, what, out in (
        ("c", "C99 source twoinertia_plant.h/.c", "DIR"),
        ("fmu", "FMI 2.0 co-simulation FMU (built with the system C compiler)", "X.fmu"),
    ):
        q = formats.add_parser(fmt, help=what)
        q.add_argument("model", choices=["plant"], help="what to export")
        q.add_argument("--params", metavar="FILE", help="plant parameters (TOML, [plant] table)")
        q.add_argument(
            "--dt", type=float, default=5e-4, metavar="S", help="sampling period [s] (0.0005)"
        )
        q.add_argument("--out", required=True, metavar=out, help=f"output {out}")
        q.set_defaults(func=_cmd_export)

    for register in _registered_commands():
        register(sub)
    return parser


# Other modules' commands register here (kept as a list so cli stays parsing only).
_EXTRA_COMMANDS: list[Callable[[Any], None]] = []


def _registered_commands() -> list[Callable[[Any], None]]:
    regs = list(_EXTRA_COMMANDS)
    for mod in ("twoinertia.ident.cli", "twoinertia.scenarios.cli"):
        try:
            module = __import__(mod, fromlist=["register"])
        except ImportError:
            continue
        if module.register not in regs:
            regs.append(module.register)
    return regs


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 2 user error)."""
    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its message
        return int(exc.code or 0)
    try:
        return int(args.func(args) or 0)
    except (ParameterError, CliError, OSError, LogError, SimulationError) as exc:
        print(f"twoinertia: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("twoinertia: interrupted", file=sys.stderr)
        return 130
