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
    from twoinertia.analysis import summary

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

    for register in _EXTRA_COMMANDS:
        register(sub)
    return parser


# Other modules' commands register here (kept as a list so cli stays parsing only).
_EXTRA_COMMANDS: list[Callable[[Any], None]] = []


class _Parser(argparse.ArgumentParser):
    pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 2 user error)."""
    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its message
        return int(exc.code or 0)
    try:
        return int(args.func(args) or 0)
    except (ParameterError, CliError, OSError) as exc:
        print(f"twoinertia: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("twoinertia: interrupted", file=sys.stderr)
        return 130
