"""Determinism: the same command twice gives the same bytes; the tests draw the same examples.

References: the outputs of a first fresh process (the second must equal them
byte for byte: CSV logs and traces, JSON on stdout, metrics.json less the two
fields of its ``meta`` that say when and how long, ``date`` and ``runtime_s``),
and the hypothesis profile of tests/conftest.py (``derandomize=True`` under CI).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

SUBPROCESS_TIMEOUT_S = 300
TESTS = Path(__file__).resolve().parents[1]
REPO = TESTS.parent
TIME_FIELDS = ("date", "runtime_s")  # metrics.json meta: when and how long, nothing else


def _twice(tmp_path: Path, argv: list[str]) -> list[tuple[str, dict[str, bytes]]]:
    runs = []
    for k in range(2):
        d = tmp_path / f"run{k}"
        d.mkdir()
        proc = subprocess.run(
            [sys.executable, "-m", "twoinertia", *argv],
            capture_output=True,
            cwd=d,
            timeout=SUBPROCESS_TIMEOUT_S,
            check=False,
        )
        assert proc.returncode == 0, proc.stderr.decode()
        files = {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}
        runs.append((proc.stdout.decode(), files))
    return runs


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "fig13_sine_invdz_bench", "--set", "duration_s=0.5", "--out", "r.csv", "--json"],
        ["experiment", "frf", "--duration", "2", "--seed", "3", "--out", "frf.csv", "--json"],
        ["experiment", "backlash", "--duration", "1.6", "--out", "bl.csv", "--json"],
    ],
    ids=["run-bench-case", "experiment-frf", "experiment-backlash"],
)
def test_same_command_twice_gives_the_same_bytes(tmp_path: Path, argv: list[str]) -> None:
    (out_a, files_a), (out_b, files_b) = _twice(tmp_path, argv)
    assert files_a and files_a == files_b
    # The JSON names the output by its (relative) path: identical too.
    assert json.loads(out_a) == json.loads(out_b) and out_a == out_b


def test_reproduce_twice_differs_only_in_when_and_how_long(tmp_path: Path) -> None:
    argv = ["reproduce", "--only", "fig16_models", "--out", "rep", "--json"]
    (out_a, files_a), (out_b, files_b) = _twice(tmp_path, argv)
    metrics = [json.loads(f["rep/metrics.json"]) for f in (files_a, files_b)]
    for m in metrics:
        for key in TIME_FIELDS:
            m["meta"].pop(key)
    assert metrics[0] == metrics[1]
    assert files_a["rep/fig16.png"] == files_b["rep/fig16.png"]
    assert out_a == out_b


def test_property_tests_use_the_profile_of_conftest() -> None:
    # No test overrides derandomize, seeds or the example database locally: the ci
    # profile (derandomize=True) then decides every property test under CI.
    pattern = re.compile(r"derandomize\s*=|@seed\(|database\s*=|settings\.load_profile")
    offenders = [
        str(p.relative_to(TESTS))
        for p in TESTS.rglob("*.py")
        if p.name != "conftest.py"
        and pattern.search(p.read_text(encoding="utf-8"))
        and p.name != Path(__file__).name
    ]
    assert offenders == []
    if os.environ.get("CI"):
        assert settings.default.derandomize is True


def test_ci_runs_the_readme_test_command_with_ci_set() -> None:
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    block = readme.split("## Quickstart", 1)[1].split("```bash", 1)[1].split("```", 1)[0]
    lines = [ln for ln in block.strip().splitlines() if ln.strip()]
    assert len(lines) == 2
    for line in lines:  # each creates and activates a virtual environment first
        assert line.startswith("python3 -m venv .venv && . .venv/bin/activate && pip install ")
    ci = (REPO / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert lines[1] in ci  # the test command, verbatim
    assert any(ln.split("#")[0].strip() == "export CI=true" for ln in ci)
