"""What every command shares: the command parser with its example, options, output checks, JSON.

Nothing here imports numpy or the numerical modules, so building the parser
(``twoinertia --help``) stays light.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from twoinertia.errors import ParameterError
from twoinertia.params import PlantParams, load_params

__all__ = [
    "add_command",
    "add_json",
    "add_params",
    "atomic_open",
    "nonnegative_int",
    "output_dir",
    "output_file",
    "plant_params",
    "print_json",
    "progress",
]


def add_command(
    subparsers: Any, name: str, help: str, example: str, description: str | None = None
) -> argparse.ArgumentParser:
    """Add the sub-command ``name``; its ``--help`` ends with the line ``example: <example>``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``add_subparsers`` of the parent parser.
    name : str
        Command name.
    help : str
        One-line summary shown in the parent's help.
    example : str
        A complete command line (starting with ``twoinertia``) for the epilog.
    description : str, optional
        Longer text of the command's own help (default ``help``).

    Returns
    -------
    argparse.ArgumentParser
        The command's parser, with ``--debug`` (also accepted after the command).
    """
    p: argparse.ArgumentParser = subparsers.add_parser(
        name,
        help=help,
        description=description or help,
        epilog=f"example: {example}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    # SUPPRESS: absent here, the top-level --debug default stays in the namespace.
    p.add_argument(
        "--debug",
        action="store_true",
        default=argparse.SUPPRESS,
        help="show the traceback of an error",
    )
    return p


def add_json(p: argparse.ArgumentParser, what: str = "print one JSON object (SI units)") -> None:
    """Add ``--json``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    what : str
        Help text.
    """
    p.add_argument("--json", action="store_true", help=what)


def add_params(p: argparse.ArgumentParser) -> None:
    """Add ``--params FILE`` (plant parameters; default Table I).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    """
    p.add_argument(
        "--params",
        metavar="FILE",
        help="plant parameters (TOML, [plant] table; default Table I, eps = 6 mrad)",
    )


def plant_params(path: str | None) -> PlantParams:
    """Table I for None, else the parameters in the TOML file ``path``.

    Parameters
    ----------
    path : str or None
        Value of ``--params``.
    """
    return PlantParams() if path is None else load_params(path)


def nonnegative_int(text: str) -> int:
    """argparse type: an integer >= 0 (a random seed).

    Parameters
    ----------
    text : str
        The option's value.
    """
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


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


@contextlib.contextmanager
def atomic_open(path: Path) -> Iterator[IO[str]]:
    """Open a temporary text file next to ``path``, renamed over it only when complete.

    Parameters
    ----------
    path : pathlib.Path
        Target file.
    """
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as fh:
            yield fh
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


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
