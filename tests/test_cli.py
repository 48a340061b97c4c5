"""Tests of the command-line interface (`twoinertia.cli`), in process and end to end."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from twoinertia.cli import main
from twoinertia.params import PlantParams, save_params

# analyze reports the damped natural frequencies; for Table I they equal the
# closed forms 69.113 Hz and 48.870 Hz (see tests/test_analysis.py).
F_RES_HZ = 69.11
F_ANTI_HZ = 48.87
ATOL_HZ = 0.005
SUBPROCESS_TIMEOUT_S = 120


def test_analyze_json_reports_table_I_resonances(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", "--json"]) == 0
    out, err = capsys.readouterr()
    data = json.loads(out)
    np.testing.assert_allclose(data["f_resonance_Hz"], F_RES_HZ, rtol=0, atol=ATOL_HZ)
    np.testing.assert_allclose(data["f_antiresonance_Hz"], F_ANTI_HZ, rtol=0, atol=ATOL_HZ)
    assert data["params"] == PlantParams().to_dict()
    assert err == ""


def test_analyze_reads_a_parameter_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "stiff.toml"
    save_params(PlantParams(K=4 * 99.0), path)
    assert main(["analyze", "--params", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    # Both frequencies scale with sqrt(K): doubled.
    np.testing.assert_allclose(data["f_resonance_Hz"], 2 * 69.1127346, rtol=1e-7)
    np.testing.assert_allclose(data["f_antiresonance_Hz"], 2 * 48.8700833, rtol=1e-7)


def test_analyze_text_output(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze"]) == 0
    out = capsys.readouterr().out
    assert "69.11 Hz" in out and "48.87 Hz" in out


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("[plant\nK = 99\n", "malformed TOML"),
        ("[plant]\nK = -1\n", "K"),
        ("[plant]\nstiffness = 1\n", "stiffness"),
        ('[plant]\neps = "6 parsec"\n', "parsec"),
        ("[other]\nK = 1\n", "other"),
        (None, "cannot read"),
    ],
    ids=["malformed", "negative", "unknown-key", "unknown-unit", "extra-table", "missing-file"],
)
def test_bad_params_file_returns_2_with_one_line_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str | None, expected: str
) -> None:
    path = tmp_path / "bad.toml"
    if text is not None:
        path.write_text(text, encoding="utf-8")
    assert main(["analyze", "--params", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("twoinertia: error: ")
    assert "bad.toml" in lines[0] and expected in lines[0]
    assert "Traceback" not in err


def test_usage_errors_return_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert main(["analyse"]) == 2
    assert main(["analyze", "--frobnicate"]) == 2
    assert "usage" in capsys.readouterr().err


def test_version_returns_0(capsys: pytest.CaptureFixture[str]) -> None:
    from twoinertia import __version__

    assert main(["--version"]) == 0
    assert __version__ in capsys.readouterr().out


def test_python_m_twoinertia_analyze_end_to_end() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "twoinertia", "analyze", "--json"],
        capture_output=True,
        text=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    np.testing.assert_allclose(data["f_resonance_Hz"], F_RES_HZ, rtol=0, atol=ATOL_HZ)
