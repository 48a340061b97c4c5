"""The command line's frame (`twoinertia.cli.main`, `run`): commands, errors, exit codes, pipes.

The references are the contract written in `twoinertia.cli`'s docstring: the
command list typed here, exit codes 0 / 1 / 2 / 130, one line on stderr, and a
quiet end on a closed pipe.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import runpy
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

import twoinertia.cli
import twoinertia.model
from conftest import run_python
from twoinertia.cli import build_parser, main
from twoinertia.errors import (
    DesignError,
    LogError,
    ParameterError,
    SimulationError,
    TwoInertiaError,
)

EXPECTED = {
    "analyze": (),
    "design": (),
    "list": (),
    "run": (),
    "reproduce": (),
    "identify": ("frf", "backlash", "bench"),
    "experiment": ("frf", "backlash"),
    "export": ("c", "fmu"),
    "sweep": (),
}
SUBPROCESS_TIMEOUT_S = 120
_CLI_MODULES = ("analyze", "cases", "design", "export", "ident", "sweep")


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(actions[0].choices) if actions else {}


def _leaves() -> list[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    out = []
    for name, p in _subcommands(build_parser()).items():
        out.append(((name,), p))
        out += [((name, sub), q) for sub, q in _subcommands(p).items()]
    return out


def test_the_parser_has_exactly_the_commands() -> None:
    top = _subcommands(build_parser())
    assert tuple(top) == tuple(EXPECTED)
    for name, subs in EXPECTED.items():
        assert tuple(_subcommands(top[name])) == subs, name


def test_a_broken_command_module_fails_the_import(monkeypatch: pytest.MonkeyPatch) -> None:
    # The old CLI skipped a command module whose import failed; now the package
    # import itself fails. Re-run the package's source with one module broken.
    monkeypatch.delattr(twoinertia.cli, "ident")
    monkeypatch.setitem(sys.modules, "twoinertia.cli.ident", None)
    with pytest.raises(ImportError, match=r"twoinertia\.cli\.ident"):
        runpy.run_path(twoinertia.cli.__file__, run_name="twoinertia_cli_probe")


# Run in a fresh interpreter: the package's __init__ is skipped (a bare module with its
# __path__), so only what the CLI itself imports is seen.
_PARSER_IMPORTS = """
import importlib.util, sys, types
pkg = types.ModuleType("twoinertia")
pkg.__path__ = list(importlib.util.find_spec("twoinertia").submodule_search_locations)
pkg.__version__ = "probe"
sys.modules["twoinertia"] = pkg
from twoinertia.cli import build_parser
build_parser().parse_args(["run", "fig09_sine_invdz"])
print(" ".join(sorted(m for m in sys.modules if m.split(".")[0] in sys.argv[1:]
                      or m.startswith("twoinertia."))))
"""
HEAVY = ("numpy", "scipy", "control", "matplotlib", "numba")
LIGHT = {"twoinertia.errors", "twoinertia.params", "twoinertia.limits", "twoinertia._files",
         "twoinertia._blas",
         "twoinertia.units", "twoinertia._docs", "twoinertia._plant_docs"}  # fmt: skip


def test_building_the_parser_imports_no_numerical_module() -> None:
    proc = run_python(_PARSER_IMPORTS, *HEAVY, check=True)
    loaded = set(proc.stdout.split())
    assert loaded - LIGHT == {f"twoinertia.cli.{m}" for m in ("_common", *_CLI_MODULES)} | {
        "twoinertia.cli"
    }


def test_console_script_is_run() -> None:
    (ep,) = [e for e in importlib.metadata.entry_points(group="console_scripts")
             if e.name == "twoinertia"]  # fmt: skip
    assert ep.load() is twoinertia.cli.run


@pytest.mark.parametrize("path", [p for p, _ in _leaves()], ids=" ".join)
def test_every_help_ends_with_a_working_example(
    path: tuple[str, ...], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*path, "--help"]) == 0
    last = capsys.readouterr().out.rstrip().splitlines()[-1]
    prefix = f"example: twoinertia {' '.join(path)}"
    assert last.startswith(prefix), last
    # The example parses (a sub-command group's example names one of its sub-commands).
    args = build_parser().parse_args(shlex.split(last)[2:])
    assert callable(args.func)


def test_every_command_that_prints_results_has_json() -> None:
    leaves = [(p, q) for p, q in _leaves() if not _subcommands(q)]
    assert len(leaves) == 13
    for path, q in leaves:
        assert "--json" in q._option_string_actions, path


def _boom(exc: BaseException):
    def summary(params):
        raise exc

    return summary


@pytest.mark.parametrize(
    "exc",
    [
        TwoInertiaError("plain\nkind"),
        ParameterError("bad value K = -1\nset K > 0"),
        LogError("log.csv: row 3\nnot finite"),
        SimulationError("diverged at\nstep 7"),
        DesignError("unstable\nloop"),
    ],
    ids=lambda e: type(e).__name__,
)
def test_every_error_kind_is_one_line_and_exit_2(
    exc: TwoInertiaError, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(twoinertia.model, "summary", _boom(exc))
    assert main(["analyze"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err == f"twoinertia: error: {' '.join(str(exc).split())}\n"


def test_os_error_is_one_line_naming_the_file(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    exc = PermissionError(13, "Permission denied", "/root/p.toml")
    monkeypatch.setattr(twoinertia.model, "summary", _boom(exc))
    assert main(["analyze"]) == 2
    assert capsys.readouterr().err == "twoinertia: error: /root/p.toml: Permission denied\n"


def test_an_unexpected_exception_is_an_internal_error_exit_1(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(twoinertia.model, "summary", _boom(ZeroDivisionError("float\ndivision")))
    assert main(["analyze"]) == 1
    err = capsys.readouterr().err
    assert err == (
        "twoinertia: internal error: ZeroDivisionError: float division"
        " (rerun with --debug for the traceback)\n"
    )


@pytest.mark.parametrize(
    "argv", [["--debug", "analyze"], ["analyze", "--debug"]], ids=["before", "after"]
)
@pytest.mark.parametrize("exc", [ZeroDivisionError("bug"), ParameterError("user")], ids=str)
def test_debug_shows_the_traceback(
    argv: list[str], exc: Exception, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(twoinertia.model, "summary", _boom(exc))
    with pytest.raises(type(exc)) as info:
        main(argv)
    assert info.value is exc


def test_interrupt_exits_130(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(twoinertia.model, "summary", _boom(KeyboardInterrupt()))
    assert main(["analyze"]) == 130
    assert capsys.readouterr().err == "twoinertia: interrupted\n"


def test_usage_errors_return_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert main(["analyse"]) == 2
    assert main(["analyze", "--frobnicate"]) == 2
    assert main(["experiment", "frf", "--out", "x.csv", "--seed", "-1"]) == 2
    err = capsys.readouterr().err
    assert "usage" in err and "expected an integer >= 0, got -1" in err


def test_version_returns_0(capsys: pytest.CaptureFixture[str]) -> None:
    from twoinertia import __version__

    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"twoinertia {__version__}\n"


def test_closed_pipe_ends_quietly() -> None:
    # The reader is gone before the first byte (as `twoinertia list --json | head -c 0`):
    # every write fails with EPIPE, deterministically.
    r, w = os.pipe()
    os.close(r)
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "twoinertia", "list", "--json"],
            stdout=w,
            stderr=subprocess.PIPE,
            text=True,
            timeout=SUBPROCESS_TIMEOUT_S,
            check=False,
        )
    finally:
        os.close(w)
    assert proc.returncode == 0
    assert proc.stderr == ""


def test_script_exit_keeps_output_code_and_exit_handlers(tmp_path: Path) -> None:
    # `twoinertia.cli.run` (the console script) leaves through os._exit after the exit
    # handlers and a flush: the piped stdout must be whole, the code main's, and an
    # atexit handler must still have run.
    marker = tmp_path / "atexit.txt"
    script = (
        "import atexit, sys\n"
        "marker = sys.argv[1]\n"
        "atexit.register(lambda: open(marker, 'w').write('ran'))\n"
        "sys.argv = ['twoinertia', *sys.argv[2:]]\n"
        "from twoinertia.cli import run\n"
        "run()\n"
    )
    ok = run_python(script, str(marker), "list", "--json")
    assert ok.returncode == 0, ok.stderr
    # the same command through `main`, returning normally
    listed = run_python(
        "import sys; from twoinertia.cli import main; sys.exit(main(['list', '--json']))"
    )
    assert listed.returncode == 0, listed.stderr
    assert ok.stdout == listed.stdout
    assert json.loads(ok.stdout)
    assert marker.read_text() == "ran"
    bad = run_python(script, str(marker), "list", "--no-such-flag")
    assert bad.returncode == 2
    assert "--no-such-flag" in bad.stderr
