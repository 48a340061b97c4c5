"""The ``twoinertia`` command line: argument parsing and printing only, no numerics.

One module per command group, imported statically (a broken module fails the
import loudly instead of removing its commands); each lists its commands as
``COMMANDS`` (`twoinertia.cli._common.Command`: help, example, options, run):

=================  =======================================================
module             commands
=================  =======================================================
`analyze`          ``analyze``: resonances and poles of the plant
`design`           ``design``: gains, loop margins, sigmoid tuning
`cases`            ``list``, ``run``, ``reproduce``: the paper's figures
`ident`            ``identify {frf,backlash}``, ``experiment {frf,backlash}``
`export`           ``export {c,fmu} {plant,controller}``: C99 source, FMI 2.0 FMU
`sweep`            ``sweep``: parameter sweeps on Dask, Parquet results, maps
=================  =======================================================

Each command imports the numerical modules (numpy, scipy, python-control,
numba, matplotlib) when it runs, so ``twoinertia --help`` stays light.
Results go to stdout (one JSON object with ``--json``), progress to stderr.

Exit codes: 0 success; 1 ``reproduce --strict`` with a failed claim, or an
internal error (a bug: one line, ``--debug`` shows the traceback); 2 a user
error (any `twoinertia.errors.TwoInertiaError`, a file that cannot be read or
written, a bad option), as one line ``twoinertia: error: ...``; 130 interrupted.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import os
import sys
import warnings
from collections.abc import Sequence
from typing import Any

from twoinertia._blas import limit_blas_threads

limit_blas_threads()  # before numpy loads: see twoinertia._blas

from twoinertia import limits  # noqa: E402
from twoinertia.cli import analyze, cases, design, export, ident, sweep  # noqa: E402
from twoinertia.errors import TwoInertiaError  # noqa: E402

__all__ = ["build_parser", "main", "run"]

PROG = "twoinertia"


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command.

    Returns
    -------
    argparse.ArgumentParser
        Each command's parser sets ``func(args) -> int``.
    """
    from twoinertia import __version__

    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Joint torque control and backlash compensation for two-inertia drives.",
        epilog="example: twoinertia run fig09_sine_invdz --set f_pd_Hz=10 --plot f.png",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in (analyze, design, cases, ident, export, sweep):
        for command in module.COMMANDS:
            command.add_to(sub)
    return parser


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror and exc.filename is not None:
        return f"{exc.filename}: {exc.strerror}"
    return " ".join(str(exc).split()) or type(exc).__name__


def _show_warning(message: Any, category: Any, *args: Any, **kwargs: Any) -> None:
    print(f"{PROG}: warning: {_one_line(message)}", file=sys.stderr)


def _quiet_stdout() -> None:
    """After a closed pipe: point stdout at /dev/null so the final flush cannot fail."""
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def main(argv: Sequence[str] | None = None, *, ends_process: bool = False) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program name.
    ends_process : bool
        The process ends right after (the script, `run`): a command may then
        skip clean-up nobody would see (``args.ends_process``).

    Returns
    -------
    int
        0 success, 1 failed claims with ``reproduce --strict`` or an internal
        error, 2 a user error (one line on stderr), 130 interrupted. A closed
        stdout pipe (``twoinertia list | head -1``) ends quietly with 0.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse printed usage and message, or --help / --version
        return exc.code if isinstance(exc.code, int) else 2
    args.ends_process = ends_process
    try:
        # --force: implausible values warn instead of failing, in every check the command reaches.
        force = limits.forced() if getattr(args, "force", False) else contextlib.nullcontext()
        with warnings.catch_warnings(), force:
            warnings.showwarning = _show_warning
            warnings.simplefilter("always", limits.PlausibilityWarning)  # --force's contract
            code = int(args.func(args))
        sys.stdout.flush()  # here, not at exit: a closed pipe is caught below
        return code
    except BrokenPipeError:
        _quiet_stdout()
        return 0
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except (TwoInertiaError, OSError) as exc:
        if args.debug:
            raise
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:
        if args.debug:
            raise
        print(
            f"{PROG}: internal error: {type(exc).__name__}: {_one_line(exc)}"
            " (rerun with --debug for the traceback)",
            file=sys.stderr,
        )
        return 1


def run() -> None:
    """The ``twoinertia`` script: `main`, then exit without tearing the interpreter down.

    Once a command is done, finalizing the interpreter (freeing every module
    and object numpy, scipy, numba and matplotlib made) takes 0.2-0.4 s, as
    long as a whole ``design`` and about a tenth of a warm ``reproduce``. So
    the script runs the exit handlers (`atexit`: `weakref.finalize`, logging,
    multiprocessing, Dask's cluster), flushes stdout and stderr, and ends the
    process with `os._exit`. Every file the commands write is closed by then
    (`twoinertia._files.atomic_write`). `main` itself returns normally, for
    tests and embedding; ``--debug`` tracebacks exit the usual way.
    """
    code = main(ends_process=True)
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing left to say
            if stream is sys.stdout:
                _quiet_stdout()
    os._exit(code)
