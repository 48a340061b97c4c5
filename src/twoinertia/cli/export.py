"""``twoinertia export {c,fmu} {plant,controller}``: C99 source or an FMI 2.0 FMU of a model."""

from __future__ import annotations

import argparse
from functools import partial
from pathlib import Path
from typing import Any

from twoinertia.cli._common import (
    Command,
    add_json,
    add_params,
    output_file,
    plant_params,
    print_json,
)
from twoinertia.errors import ParameterError
from twoinertia.params import PAPER_DT

__all__ = ["COMMANDS"]


_DESIGN_SUFFIXES = (".toml", ".json")


def _controller_design(args: argparse.Namespace) -> Any:
    """The design of ``--design FILE``, or `design_controller` on ``--params`` (Table I)."""
    if args.design is not None:
        for option, value in (
            ("--params", args.params),
            ("--dt", args.dt),
            ("--compensation", args.compensation),
            ("--mode", args.mode),
        ):
            if value is not None:
                raise ParameterError(
                    f"{option} and --design exclude each other: the design file sets every "
                    "value; edit it, or design from --params"
                )
        from twoinertia.export.design_file import load_design

        return load_design(args.design)
    from twoinertia.design import design_controller

    options = {"mode": args.mode} if args.mode is not None else {}
    compensation = args.compensation or "none"
    dt = PAPER_DT if args.dt is None else args.dt
    design = design_controller(
        plant_params(args.params, dt=dt),
        dt=dt,
        compensation="none" if compensation == "sigmoid" else compensation,
        **options,
    )
    return design.with_tuned_sigmoid() if compensation == "sigmoid" else design


def run_export(args: argparse.Namespace) -> int:
    """Write the C sources (``c``) or build the FMU (``fmu``) of the model; print the paths.

    Parameters
    ----------
    args : argparse.Namespace
        ``format``, ``model``, ``params``, ``dt``, ``out``, ``json``; for the controller
        also ``design``, ``compensation``, ``mode``, ``write_design``.
    """
    written: list[Path] = []
    if args.format == "fmu":
        output_file(args.out, "--out", ".fmu")  # before any work (the C directory: by write_*_c)
    if args.model == "plant":
        from twoinertia.export import build_plant_fmu, write_plant_c

        for option in ("design", "compensation", "mode", "write_design"):
            if getattr(args, option) is not None:
                flag = "--" + option.replace("_", "-")
                raise ParameterError(f"{flag} is for the controller; drop it to export the plant")
        dt = PAPER_DT if args.dt is None else args.dt
        params = plant_params(args.params, dt=dt)
        if args.format == "c":
            paths = write_plant_c(params, args.out, dt)  # checks the directory itself
        else:
            paths = [build_plant_fmu(params, args.out, dt)]
    else:
        from twoinertia.export import build_controller_fmu, write_controller_c
        from twoinertia.export.design_file import save_design

        if args.write_design is not None:
            suffix = Path(args.write_design).suffix.lower()
            if suffix not in _DESIGN_SUFFIXES:
                raise ParameterError(
                    f"--write-design {args.write_design}: give a file name ending in .toml or .json"
                )
            output_file(args.write_design, "--write-design", suffix)
        design = _controller_design(args)
        if args.format == "c":
            paths = write_controller_c(design, args.out)
        else:
            paths = [build_controller_fmu(design, args.out)]
        if args.write_design is not None:
            source = args.design or args.params or "Table I"
            written = [save_design(design, args.write_design, [f"designed for {source}"])]
    if args.json:
        print_json(
            {
                "format": args.format,
                "model": args.model,
                "files": [str(p) for p in paths],
                "design_file": str(written[0]) if written else None,
            }
        )
        return 0
    for path in [*paths, *written]:
        print(path)
    return 0


def _options(p: argparse.ArgumentParser, out: str) -> None:
    """The options of ``export c`` and ``export fmu``; ``out``: the metavar of ``--out``."""
    p.add_argument(
        "model",
        choices=["plant", "controller"],
        help="the exact backlash plant, or the Fig. 7 controller",
    )
    add_params(p)
    p.add_argument(
        "--dt",
        type=float,
        default=None,
        metavar="S",
        help=f"sampling period [s] ({PAPER_DT:g})",
    )
    p.add_argument(
        "--design",
        metavar="FILE",
        help="controller only: a design file (.toml or .json, twoinertia.export."
        "design_file) instead of designing from --params",
    )
    p.add_argument(
        "--compensation",
        choices=["none", "inverse_dead_zone", "sigmoid"],
        default=None,
        help="controller from --params: the backlash compensation (default none; sigmoid "
        "with K_sig tuned to the plant's eps by the Section VI rule)",
    )
    p.add_argument(
        "--mode",
        choices=["jtc", "ltc"],
        default=None,
        help="controller from --params: joint-torque (default) or load-side torque control",
    )
    p.add_argument(
        "--write-design",
        metavar="FILE",
        help="controller only: also write the design used as a design file (.toml/.json)",
    )
    p.add_argument("--out", required=True, metavar=out, help=f"output {out}")
    add_json(p)


# Each format: name, help, example, what --out names.
_FORMATS = (
    (
        "c",
        "C99 source: twoinertia_plant.h/.c or twoinertia_controller.h/.c",
        "twoinertia export c controller --params bench.toml --out gen",
        "DIR",
    ),
    (
        "fmu",
        "FMI 2.0 co-simulation FMU (built with the system C compiler)",
        "twoinertia export fmu plant --params bench.toml --out plant.fmu",
        "X.fmu",
    ),
)
COMMANDS = (
    Command(
        "export",
        "the plant or the Fig. 7 controller as C99 source or an FMI 2.0 co-simulation FMU",
        "twoinertia export fmu controller --params bench.toml --out controller.fmu",
        commands=tuple(
            Command(fmt, what, example, run=run_export, options=(partial(_options, out=out),))
            for fmt, what, example, out in _FORMATS
        ),
        dest="format",
        metavar="FORMAT",
    ),
)
