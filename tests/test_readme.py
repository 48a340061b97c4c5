"""The README is true: its quickstart, its Python examples and its command lines work.

Reference: the README itself (a newcomer copies these lines). The Python blocks
run as written in a fresh interpreter; every ``twoinertia`` line of a shell
block parses; the identification-to-deployment chain runs end to end.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
from pathlib import Path

import pytest

from conftest import run_python
from twoinertia.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, re.S)


def _command_lines() -> list[str]:
    """Every ``twoinertia ...`` command of the shell blocks, continuation lines joined."""
    lines = []
    for block in _blocks("bash"):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split("#", 1)[0].strip()
            if line.startswith("twoinertia "):
                lines.append(line)
    return lines


def test_the_quickstart_is_two_commands_and_ci_runs_the_second() -> None:
    commands = [c for c in _blocks("bash")[0].splitlines() if c.strip()]
    assert README.index("```bash") > README.index("## Quickstart")
    assert len(commands) == 2, commands
    assert commands[0].endswith("twoinertia reproduce")
    assert "pytest" in commands[1]
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert commands[1] in ci.splitlines(), "'.ci/run' must run the README's test command verbatim"


@pytest.mark.parametrize("line", _command_lines())
def test_every_command_line_parses(line: str) -> None:
    args = build_parser().parse_args(shlex.split(line)[1:])
    assert callable(args.func)


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(_blocks("python"))))
def test_every_python_example_runs(index: int, tmp_path: Path) -> None:
    code = _blocks("python")[index]
    if 'read_parquet("results")' in code:  # the sweep example reads a sweep's output
        assert main(["sweep", "ksig_vs_eps", "--out", str(tmp_path / "results"),
                     "--max-runs", "4", "--workers", "1"]) == 0  # fmt: skip
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = run_python(code, cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]


@pytest.mark.slow
def test_the_identify_design_export_chain_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    chain = [
        line
        for line in _command_lines()
        if line.split()[1] in ("experiment", "identify", "design", "export")
    ]
    assert len(chain) >= 6
    for line in chain:
        if "fmu" in line.split() and shutil.which("cc") is None:
            continue  # an FMU needs a C compiler to build its binary
        assert main(shlex.split(line)[1:]) == 0, line
        capsys.readouterr()
    assert (tmp_path / "bench.toml").is_file() and (tmp_path / "ctrl_c").is_dir()
