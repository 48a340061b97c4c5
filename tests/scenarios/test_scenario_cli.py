"""The ``list``, ``run`` and ``reproduce`` commands, in process and once as a subprocess."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from twoinertia import cli
from twoinertia.scenarios import CASES
from twoinertia.scenarios.cli import register

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(autouse=True)
def wired() -> None:
    """The lead wires `register` into the CLI permanently; until then the tests do."""
    if register not in cli._EXTRA_COMMANDS:
        cli._EXTRA_COMMANDS.append(register)


def test_list_prints_every_case(capsys) -> None:
    assert cli.main(["list"]) == 0
    out = capsys.readouterr().out
    for name in CASES:
        assert name in out


def test_list_json_has_defaults(capsys) -> None:
    assert cli.main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["fig09_sine_invdz"]["defaults"]["freq_Hz"] == 2.0


def test_run_prints_metrics_and_writes_csv_and_png(tmp_path: Path, capsys) -> None:
    out, png = tmp_path / "t.csv", tmp_path / "t.png"
    code = cli.main(
        [
            "run",
            "fig09_sine_invdz",
            "--set",
            "duration_s=1.0",
            "--set",
            "freq_Hz=4",
            "--out",
            str(out),
            "--plot",
            str(png),
        ]
    )
    assert code == 0
    res = json.loads(capsys.readouterr().out)
    assert res["case"] == "fig09_sine_invdz"
    assert res["settings"]["freq_Hz"] == 4.0
    assert res["metrics"]["rms_error_Nm"] > 0
    with out.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:3] == ["t", "theta_M", "theta_L"]
    assert len(rows) == 1 + 2000  # header + 1 s at 2 kHz
    assert png.read_bytes().startswith(PNG)


def test_run_data_case_writes_its_data(tmp_path: Path, capsys) -> None:
    out, png = tmp_path / "m.csv", tmp_path / "m.png"
    assert cli.main(["run", "fig16_models", "--out", str(out), "--plot", str(png)]) == 0
    header = out.read_text().splitlines()[0].split(",")
    assert header[0] == "x_rad" and "smoothed_paper_rad" in header
    assert png.read_bytes().startswith(PNG)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "fig99_nope"], "unknown case 'fig99_nope'"),
        (["run", "fig09_sine_invdz", "--set", "bogus=1"], "unknown setting(s) bogus"),
        (["run", "fig09_sine_invdz", "--set", "freq_Hz"], "--set expects key=value"),
        (["run", "fig09_sine_invdz", "--set", "freq_Hz=fast"], "must be a number"),
        (["run", "fig09_sine_invdz", "--params", "/nonexistent/p.toml"], "cannot read"),
        (["reproduce", "--only", "fig99_nope"], "unknown case(s) fig99_nope"),
    ],
)
def test_user_errors_are_one_line_with_exit_code_2(argv, message, capsys, tmp_path) -> None:
    if argv[0] == "reproduce":
        argv = [*argv, "--out", str(tmp_path / "r")]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("twoinertia: error:")
    assert message in err
    assert len(err.splitlines()) == 1


def test_reproduce_subset_shows_progress_and_writes_the_report(tmp_path: Path, capsys) -> None:
    out = tmp_path / "rep"
    code = cli.main(
        [
            "reproduce",
            "--out",
            str(out),
            "--only",
            "fig09_sine_nocomp,fig09_sine_invdz",
            "--only",
            "fig09_sine_linear",
        ]
    )
    assert code == 0
    captured = capsys.readouterr()
    assert "[ 1/5] case fig09_sine_nocomp" in captured.err
    assert "figure fig09.png" in captured.err
    assert "2 of 2 claims pass" in captured.out
    data = json.loads((out / "metrics.json").read_text())
    assert set(data["cases"]) == {"fig09_sine_nocomp", "fig09_sine_invdz", "fig09_sine_linear"}
    assert (out / "fig09.png").read_bytes().startswith(PNG)
    assert (out / "index.html").exists()


def test_reproduce_reads_a_params_file(tmp_path: Path, capsys) -> None:
    p = tmp_path / "p.toml"
    p.write_text('[plant]\nK = 120.0\neps = "6 mrad"\n')
    out = tmp_path / "rep"
    assert (
        cli.main(
            ["reproduce", "--out", str(out), "--only", "fig09_sine_nocomp", "--params", str(p)]
        )
        == 0
    )
    data = json.loads((out / "metrics.json").read_text())
    assert data["params"]["K"] == 120.0


def test_end_to_end_subprocess(tmp_path: Path) -> None:
    script = (
        "import sys; from twoinertia import cli; from twoinertia.scenarios.cli import register\n"
        "cli._EXTRA_COMMANDS.append(register) if register not in cli._EXTRA_COMMANDS else None\n"
        "sys.exit(cli.main(sys.argv[1:]))\n"
    )
    out = tmp_path / "s.csv"
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            script,
            "run",
            "fig12_sine_nocomp_bench",
            "--set",
            "seed=3",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["settings"]["seed"] == 3
    assert "T_s_measured" in out.read_text().splitlines()[0]
    bad = subprocess.run(
        [sys.executable, "-c", script, "run", "nope"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert bad.returncode == 2
    assert bad.stderr.strip().startswith("twoinertia: error: unknown case")
