"""What every command shares: the command table, common options, output checks, JSON.

Nothing here imports numpy or the numerical modules, so building the parser
(``twoinertia --help``) stays light.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from twoinertia import limits
from twoinertia._docs import fill_doc
from twoinertia._files import atomic_open
from twoinertia.errors import ParameterError
from twoinertia.params import PlantParams, load_params

__all__ = [
    "Command",
    "add_force",
    "add_int",
    "add_json",
    "add_params",
    "atomic_open",
    "output_dir",
    "output_file",
    "plant_params",
    "print_json",
    "progress",
]

_DOCS = {
    "p": """
        p : argparse.ArgumentParser
            The command's parser.
        """,
}
"""Documentation the option adders share (`twoinertia._docs.fill_doc`)."""


@dataclass(frozen=True)
class Command:
    """A command: its help, its example, its options and what it runs (or its sub-commands).

    Each command module lists its commands as ``COMMANDS``; `add_to` is the one
    place that turns them into parsers.

    Parameters
    ----------
    name : str
        Command name.
    help : str
        One-line summary shown in the parent's help.
    example : str
        A complete command line (starting with ``twoinertia``): the last line of the
        command's ``--help``, ``example: <example>``.
    run : callable, optional
        ``run(args) -> int``, the exit code; None for a group of sub-commands.
    options : tuple of callable
        Each adds options to the command's parser (e.g. `add_json`), in this order.
    commands : tuple of Command
        The sub-commands of a group.
    dest : str, optional
        A group: the attribute of the parsed arguments naming the sub-command
        (default ``<name>_command``).
    metavar : str
        A group: what its usage calls the sub-command.
    description : str, optional
        Longer text of the command's own help (default ``help``).
    """

    name: str
    help: str
    example: str
    run: Callable[[argparse.Namespace], int] | None = None
    options: tuple[Callable[[argparse.ArgumentParser], None], ...] = ()
    commands: tuple[Command, ...] = ()
    dest: str | None = None
    metavar: str = "WHAT"
    description: str | None = None

    def __post_init__(self) -> None:
        if (self.run is None) == (not self.commands):
            raise TypeError(f"command {self.name!r}: give either run or sub-commands")

    def add_to(self, subparsers: Any) -> argparse.ArgumentParser:
        """Add the command (and its sub-commands) to ``subparsers``.

        Parameters
        ----------
        subparsers : argparse._SubParsersAction
            From ``add_subparsers`` of the parent parser.

        Returns
        -------
        argparse.ArgumentParser
            The command's parser, with ``--debug`` (also accepted after the
            command) and its options; a leaf sets ``func`` to `run`.
        """
        p: argparse.ArgumentParser = subparsers.add_parser(
            self.name,
            help=self.help,
            description=self.description or self.help,
            epilog=f"example: {self.example}",
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        # SUPPRESS: absent here, the top-level --debug default stays in the namespace.
        p.add_argument(
            "--debug",
            action="store_true",
            default=argparse.SUPPRESS,
            help="show the traceback of an error",
        )
        for add in self.options:
            add(p)
        if self.run is not None:
            p.set_defaults(func=self.run)
        else:
            dest = self.dest or f"{self.name}_command"
            sub = p.add_subparsers(dest=dest, metavar=self.metavar, required=True)
            for command in self.commands:
                command.add_to(sub)
        return p


@fill_doc(_DOCS)
def add_json(p: argparse.ArgumentParser, what: str = "print one JSON object (SI units)") -> None:
    """Add ``--json``: the command prints one JSON object (`print_json`) instead of text.

    Parameters
    ----------
    {{p}}
    what : str
        The flag's help: what that object holds.
    """
    p.add_argument("--json", action="store_true", help=what)


@fill_doc(_DOCS)
def add_params(p: argparse.ArgumentParser, force_also: str = "") -> None:
    """Add ``--params FILE`` (plant parameters; default Table I) and its `add_force`.

    The command reads the file with `plant_params`, which checks it against
    `twoinertia.limits.ENVELOPE`; ``--force`` turns an implausible value into a warning.

    Parameters
    ----------
    {{p}}
    force_also : str
        What else ``--force`` overrides (`add_force`'s ``also``).
    """
    p.add_argument(
        "--params",
        metavar="FILE",
        help="plant parameters (TOML, [plant] table; default Table I, eps = 6 mrad)",
    )
    add_force(p, also=force_also)


@fill_doc(_DOCS)
def add_force(p: argparse.ArgumentParser, also: str = "") -> None:
    """Add ``--force``: implausible values (never non-finite ones) warn instead of failing.

    `twoinertia.cli.main` runs the command inside `twoinertia.limits.forced`.

    Parameters
    ----------
    {{p}}
    also : str
        What else the flag overrides, appended to the help (e.g. "a weak design").
    """
    what = "parameters outside the plausible envelope (twoinertia.limits)"
    p.add_argument(
        "--force",
        action="store_true",
        help=f"warn instead of failing on {what}{', ' + also if also else ''}",
    )


def plant_params(path: str | None, *, dt: float | None = None) -> PlantParams:
    """Table I for None, else the parameters in the TOML file ``path``, checked.

    The values are checked against `twoinertia.limits.ENVELOPE` and, given
    ``dt``, the resonance against the Nyquist frequency (warnings instead of
    errors under ``--force``).

    Parameters
    ----------
    path : str or None
        Value of ``--params``.
    dt : float, optional
        Sampling period [s] the command runs the plant at.
    """
    params = PlantParams() if path is None else load_params(path)  # checks the envelope
    if dt is not None:
        limits.check_resonance(params, dt, source=path or "")
    return params


def _int_at_least(text: str, lowest: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= {lowest}, got {text!r}") from None
    if value < lowest:
        raise argparse.ArgumentTypeError(f"expected an integer >= {lowest}, got {value}")
    return value


@fill_doc(_DOCS)
def add_int(
    p: argparse.ArgumentParser, flag: str, help: str, *, lowest: int = 1, default: int | None = None
) -> None:
    """Add the integer option ``flag N``; a value below ``lowest`` is a one-line usage error.

    Parameters
    ----------
    {{p}}
    flag : str
        The option, e.g. ``"--workers"``.
    help : str
        Help text.
    lowest : int
        The smallest value accepted (1 for a count, 0 for a random seed).
    default : int, optional
        The value without the option.
    """

    def integer(text: str) -> int:
        return _int_at_least(text, lowest)

    p.add_argument(flag, type=integer, default=default, metavar="N", help=help)


def output_file(path: str, option: str, suffix: str) -> Path:
    """Check, before any work, that the file ``path`` can be written as ``suffix``.

    Parameters
    ----------
    path : str
        The option's value.
    option : str
        The option, for the message (e.g. ``"--plot"``).
    suffix : str
        Required file name ending, e.g. ``".png"`` (case-insensitive).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ParameterError
        For another ending, an existing directory, or a parent directory that
        does not exist or is not writable.
    """
    p = Path(path)
    if p.suffix.lower() != suffix:
        raise ParameterError(
            f"{option} {path}: this writes {suffix[1:].upper()}; give a file name ending"
            f" in {suffix}"
        )
    if p.is_dir():
        raise ParameterError(f"{option} {path} is a directory; give a file name")
    parent = p.parent
    if not parent.is_dir():
        raise ParameterError(f"{option} {path}: directory {parent} does not exist; create it")
    if not os.access(parent, os.W_OK):
        raise ParameterError(f"{option} {path}: directory {parent} is not writable")
    return p


def output_dir(path: str, option: str) -> Path:
    """Check that ``path`` is a directory or can be created as one.

    Parameters
    ----------
    path : str
        The option's value.
    option : str
        The option, for the message.

    Raises
    ------
    ParameterError
        If ``path`` or one of its parents is an existing file.
    """
    p = Path(path)
    for q in (p, *p.parents):
        if q.exists():
            if not q.is_dir():
                raise ParameterError(f"{option} {path}: {q} is a file, not a directory")
            break
    return p


def _strict(obj: Any) -> Any:
    """Replace NaN/inf by None so the output is strict JSON."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_strict(v) for v in obj]
    if hasattr(obj, "tolist"):  # numpy arrays and scalars, without importing numpy here
        return _strict(obj.tolist())
    return obj


def print_json(obj: Any) -> None:
    """Print ``obj`` as one strict JSON object on stdout (NaN and inf -> null).

    Parameters
    ----------
    obj : Any
        dicts, lists, numbers, strings, numpy arrays and scalars.
    """
    print(json.dumps(_strict(obj), indent=2, allow_nan=False))


def progress(message: str) -> None:
    """Print a progress line on stderr (stdout carries only results).

    Parameters
    ----------
    message : str
        The line.
    """
    print(message, file=sys.stderr, flush=True)
