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

from conftest import run_python
from twoinertia.cli import main
from twoinertia.errors import ParameterError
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
    # stderr: nothing, or the one line of a cold numba cache (the first run compiles)
    assert [ln for ln in captured.err.splitlines() if not ln.startswith("compiling kernels")] == []
    with out.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:3] == ["t_s", "theta_M_rad", "theta_L_rad"]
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
    start = captured.err.index("running case fig09_sine_nocomp ...")  # when it starts
    assert start < captured.err.index("[ 1/5] case fig09_sine_nocomp")  # and when it ends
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


def test_run_json_settings_are_exactly_what_set_accepts(capsys) -> None:
    assert main(["run", "fig16_models", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    case = CASES["fig16_models"]
    assert list(res["settings"]) == list(case.defaults)
    assert case.settings(**res["settings"]) == res["settings"]  # every one is accepted back
    assert "K_sig_tuned" in res["derived"] and "K_sig_tuned" not in res["settings"]


@pytest.mark.slow
def test_csv_columns_of_every_case_follow_one_scheme() -> None:
    # The scheme of the metrics and settings: <name>_<unit>, dimensionless without a unit.
    from twoinertia.cli.cases import UNIT_SUFFIXES, csv_column

    for name, case in CASES.items():
        cols = [csv_column(k) for k in case.run().table()]
        assert len(set(cols)) == len(cols), name
        for c in cols:
            dimensionless = c == "fault_code" or "coh" in c or "poles" in c
            assert c.endswith(UNIT_SUFFIXES) or dimensionless, (name, c)


def test_csv_column_names_by_symbol() -> None:
    from twoinertia.cli.cases import csv_column

    expected = {
        "t": "t_s",
        "T_s": "T_s_Nm",  # the joint torque, not seconds
        "T_s_hat": "T_s_hat_Nm",
        "theta_M": "theta_M_rad",
        "omega_M_ref": "omega_M_ref_rad_s",
        "d_L": "d_L_Nm",
        "H_M_fit_re": "H_M_fit_re_rad_per_Nm",
        "t_s": "t_s",
        "width_rad": "width_rad",
        "coh_M": "coh_M",
        "fault_code": "fault_code",  # the supervisor's bit field: no unit
    }
    assert {k: csv_column(k) for k in expected} == expected
    with pytest.raises(ParameterError, match="speed"):
        csv_column("speed")


def test_partial_reproduce_names_what_it_did_not_check(
    tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    import twoinertia.cli.cases
    from twoinertia.scenarios import CLAIMS

    argv = ["reproduce", "--out", str(tmp_path / "rep"), "--only", "fig16_models"]
    monkeypatch.setattr(twoinertia.cli.cases, "kernels_cold", lambda: True)
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert err.startswith("compiling kernels (first run only")
    assert "not checked or drawn: their cases did not run (add them to --only)" in out
    claim = next(c for c in CLAIMS if "fig16_models" not in c.cases)
    assert f"claim {claim.id}: needs {', '.join(claim.cases)}" in out
    assert main([*argv, "--json"]) == 0
    skipped = json.loads(capsys.readouterr().out)["not_checked"]
    assert skipped["claims"][claim.id] == list(claim.cases)
    assert "fig16_preset_matches_rule" not in skipped["claims"]


def test_cold_kernel_cache_is_detected(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from twoinertia.cli.cases import kernels_cold

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    assert kernels_cold(tmp_path)
    (tmp_path / "__pycache__").mkdir()
    assert kernels_cold(tmp_path)
    (tmp_path / "__pycache__" / "engine._run-284.py311.nbi").write_bytes(b"")
    assert not kernels_cold(tmp_path)


@pytest.mark.parametrize(
    ("cold", "given", "expected"),
    [(True, None, 1), (True, 3, 3), (False, None, None), (False, 2, 2)],
)
def test_a_cold_cache_is_compiled_in_one_process(
    cold, given, expected, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Two processes compiling at once would write numba's cache index over each other.
    import twoinertia.cli.cases
    import twoinertia.reproduce

    seen = {}

    def fake(out, **kw):
        seen.update(kw)
        return {"claims": [], "cases": {}}

    monkeypatch.setattr(twoinertia.cli.cases, "kernels_cold", lambda: cold)
    monkeypatch.setattr(twoinertia.reproduce, "reproduce", fake)
    argv = ["reproduce", "--out", str(tmp_path / "r"), "--only", "fig16_models"]
    assert main(argv + ([] if given is None else ["--workers", str(given)])) == 0
    assert seen["workers"] == expected


def test_only_the_script_leaves_the_collector_off_after_reproduce(tmp_path: Path) -> None:
    # Reference: reproduce's contract (it pauses Python's cyclic garbage collector and
    # turns it back on for a caller that goes on, as `main` returns) and `cli.run`'s,
    # which ends the process after `main(..., ends_process=True)`.
    script = (
        "import gc, sys\n"
        "from twoinertia.cli import main\n"
        "argv = ['reproduce', '--only', 'fig16_models', '--out', sys.argv[1]]\n"
        "code = main(argv, ends_process=sys.argv[2] == 'ends')\n"
        "print(code, gc.isenabled())\n"
    )
    for ends, enabled in (("returns", "True"), ("ends", "False")):
        proc = run_python(script, str(tmp_path / ends), ends)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.splitlines()[-1].split() == ["0", enabled]
