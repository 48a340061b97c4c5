"""``twoinertia analyze`` in process; the references are the closed-form frequencies of Table I."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from twoinertia.cli import main
from twoinertia.params import PlantParams, save_params

# analyze reports the damped natural frequencies; for Table I they equal the
# closed forms sqrt(K (1/J_M + 1/J_L)) / 2 pi = 69.113 Hz and sqrt(K/J_L) / 2 pi = 48.870 Hz
# (see tests/test_model.py).
F_RES_HZ = 69.11
F_ANTI_HZ = 48.87
ATOL_HZ = 0.005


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
    out, err = capsys.readouterr()
    assert "69.11 Hz" in out and "48.87 Hz" in out
    assert "paper's text: resonance 71 Hz, antiresonance 57 Hz" in out
    assert err == ""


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
