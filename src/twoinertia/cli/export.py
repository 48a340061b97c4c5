"""``twoinertia export {c,fmu} plant``: the exact backlash plant as C99 source or an FMI 2.0 FMU."""

from __future__ import annotations

import argparse
from typing import Any

from twoinertia.cli._common import (
    add_command,
    add_force,
    add_json,
    add_params,
    output_file,
    plant_params,
    print_json,
)

__all__ = ["register"]


def run_export(args: argparse.Namespace) -> int:
    """Write the plant's C source (``c``) or build its FMU (``fmu``) and print the paths.

    Parameters
    ----------
    args : argparse.Namespace
        ``format``, ``model``, ``params``, ``dt``, ``out``, ``json``.
    """
    from twoinertia.export import build_plant_fmu, write_plant_c

    params = plant_params(args.params, dt=args.dt)
    if args.format == "c":
        paths = write_plant_c(params, args.out, args.dt)  # checks the directory itself
    else:
        paths = [build_plant_fmu(params, output_file(args.out, "--out", ".fmu"), args.dt)]
    if args.json:
        print_json({"format": args.format, "model": args.model, "files": [str(p) for p in paths]})
        return 0
    for path in paths:
        print(path)
    return 0


def register(subparsers: Any) -> None:
    """Add ``export`` to the top-level sub-parsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From the top-level parser.
    """
    p = add_command(
        subparsers,
        "export",
        "the plant as C99 source or an FMI 2.0 co-simulation FMU",
        "twoinertia export fmu plant --params bench.toml --out plant.fmu",
    )
    formats = p.add_subparsers(dest="format", metavar="FORMAT", required=True)
    for fmt, what, out, example in (
        ("c", "C99 source twoinertia_plant.h/.c", "DIR", "twoinertia export c plant --out gen"),
        (
            "fmu",
            "FMI 2.0 co-simulation FMU (built with the system C compiler)",
            "X.fmu",
            "twoinertia export fmu plant --out plant.fmu",
        ),
    ):
        q = add_command(formats, fmt, what, example)
        q.add_argument("model", choices=["plant"], help="what to export")
        add_params(q)
        add_force(q)
        q.add_argument(
            "--dt", type=float, default=5e-4, metavar="S", help="sampling period [s] (0.0005)"
        )
        q.add_argument("--out", required=True, metavar=out, help=f"output {out}")
        add_json(q)
        q.set_defaults(func=run_export)
