"""``twoinertia list``, ``run`` and ``reproduce``, in process and once as a subprocess.

References: the case registry `twoinertia.scenarios.CASES` (names, defaults),
the trace length ``duration / dt``, the claims of `twoinertia.scenarios` (the
paper's sigmoid preset fails its tuning-rule claim: tangent intercept 23.7 mrad
against eps = 6 mrad, see the README), and the PNG signature.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from twoinertia.cli import main
from twoinertia.scenarios import CASES

PNG = b"\x89PNG\r\n\x1a\n"
SUBPROCESS_TIMEOUT_S = 300


def test_list_prints_every_case(capsys) -> None:
    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[0] for ln in lines] == list(CASES)


def test_list_json_has_defaults(capsys) -> None:
    assert main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert list(data) == list(CASES)
    assert data["fig09_sine_invdz"]["defaults"] == dict(CASES["fig09_sine_invdz"].defaults)


def test_run_json_and_writes_csv_and_png(tmp_path: Path, capsys) -> None:
    out, png = tmp_path / "t.csv", tmp_path / "t.png"
    argv = ["run", "fig09_sine_invdz", "--set", "duration_s=1.0", "--set", "freq_Hz=4"]
    assert main([*argv, "--out", str(out), "--plot", str(png), "--json"]) == 0
    captured = capsys.readouterr()
    res = json.loads(captured.out)
    assert res["case"] == "fig09_sine_invdz"
    assert res["settings"]["freq_Hz"] == 4.0
    assert res["metrics"]["rms_error_Nm"] > 0
    assert res["out"] == str(out) and res["plot"] == str(png)
    assert captured.err == ""
    with out.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:3] == ["t", "theta_M", "theta_L"]
    assert len(rows) == 1 + 2000  # header + 1 s at 2 kHz
    assert png.read_bytes().startswith(PNG)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv", "t.png"]  # no temp files


def test_run_text_separates_settable_from_derived(tmp_path: Path, capsys) -> None:
    out, png = tmp_path / "m.csv", tmp_path / "m.png"
    assert main(["run", "fig16_models", "--out", str(out), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    head, _, derived = text.partition("derived from the settings")
    settable = head.partition("settings (change with --set KEY=VALUE)")[2]
    defaults = CASES["fig16_models"].defaults
    assert [ln.split()[0] for ln in settable.strip().splitlines()] == list(defaults)
    assert "K_sig_tuned" in derived and "K_sig_tuned" not in defaults
    assert f"wrote {out} (trace)" in text and f"wrote {png} (plot)" in text
    header = out.read_text().splitlines()[0].split(",")
    assert header[0] == "x_rad" and "smoothed_paper_rad" in header
    assert png.read_bytes().startswith(PNG)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "fig99_nope"], "unknown case 'fig99_nope'"),
        (["run", "fig09_sine_invdz", "--set", "bogus=1"], "unknown setting(s) bogus"),
        (["run", "fig09_sine_invdz", "--set", "freq_Hz"], "--set expects KEY=VALUE"),
        (["run", "fig09_sine_invdz", "--set", "freq_Hz=fast"], "must be a number"),
        (["run", "fig09_sine_invdz", "--params", "/nonexistent/p.toml"], "cannot read"),
        (["run", "fig16_models", "--plot", "{tmp}/f.xyz"], "give a file name ending in .png"),
        (["run", "fig16_models", "--out", "{tmp}/no/dir.csv"], "does not exist"),
        (["run", "fig16_models", "--out", "{tmp}"], "ending in .csv"),
        (["reproduce", "--only", "fig99_nope", "--out", "{tmp}/r"], "unknown case(s) fig99_nope"),
        (["reproduce", "--out", "{tmp}/file.txt/r"], "is a file, not a directory"),
    ],
)
def test_user_errors_are_one_line_with_exit_code_2(argv, message, capsys, tmp_path) -> None:
    (tmp_path / "file.txt").write_text("x")
    assert main([a.format(tmp=tmp_path) for a in argv]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.startswith("twoinertia: error:")
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]  # nothing written


def test_reproduce_subset_shows_progress_and_passes_strict(tmp_path: Path, capsys) -> None:
    out = tmp_path / "rep"
    argv = ["reproduce", "--out", str(out), "--only", "fig09_sine_nocomp,fig09_sine_invdz"]
    assert main([*argv, "--only", "fig09_sine_linear", "--strict"]) == 0
    captured = capsys.readouterr()
    assert "[ 1/5] case fig09_sine_nocomp" in captured.err
    assert "figure fig09.png" in captured.err
    assert "2 of 2 claims pass" in captured.out
    assert "[" not in captured.out  # progress only on stderr
    data = json.loads((out / "metrics.json").read_text())
    assert set(data["cases"]) == {"fig09_sine_nocomp", "fig09_sine_invdz", "fig09_sine_linear"}
    assert (out / "fig09.png").read_bytes().startswith(PNG)
    assert (out / "index.html").exists()


def test_reproduce_strict_fails_on_a_failed_claim_after_writing(tmp_path: Path, capsys) -> None:
    out = tmp_path / "rep"
    p = tmp_path / "p.toml"
    p.write_text('[plant]\nK = 120.0\neps = "6 mrad"\n')
    argv = ["reproduce", "--out", str(out), "--only", "fig16_models", "--params", str(p)]
    assert main([*argv, "--strict", "--json"]) == 1
    captured = capsys.readouterr()
    res = json.loads(captured.out)
    assert res["failed"] == ["fig16_preset_matches_rule"]
    assert (res["claims_passed"], res["claims_total"]) == (0, 1)
    assert res["claims"][0]["id"] == "fig16_preset_matches_rule"
    assert not res["claims"][0]["passed"]
    assert res["cases"]["fig16_models"]["eps_mrad"] == pytest.approx(6.0)
    assert res["report"] == str(out / "index.html") and (out / "index.html").exists()
    assert "case fig16_models" in captured.err
    data = json.loads((out / "metrics.json").read_text())
    assert data["params"]["K"] == 120.0
    # Without --strict the same failed claim is reported, exit 0.
    assert main(argv) == 0
    assert "FAIL  fig16_preset_matches_rule" in capsys.readouterr().out


def test_end_to_end_subprocess(tmp_path: Path) -> None:
    out = tmp_path / "s.csv"
    argv = ["run", "fig12_sine_nocomp_bench", "--set", "seed=3", "--out", str(out), "--json"]
    proc = subprocess.run(
        [sys.executable, "-m", "twoinertia", *argv],
        capture_output=True,
        text=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["settings"]["seed"] == 3
    assert "T_s_measured" in out.read_text().splitlines()[0]
    bad = subprocess.run(
        [sys.executable, "-m", "twoinertia", "run", "nope"],
        capture_output=True,
        text=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        check=False,
    )
    assert bad.returncode == 2
    assert bad.stderr.startswith("twoinertia: error: unknown case 'nope'")
    assert len(bad.stderr.strip().splitlines()) == 1
