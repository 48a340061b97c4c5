"""In-process tests of ``twoinertia experiment ...`` and ``twoinertia identify ...``.

Round trip through files: simulate a bench run with known non-default
parameters, write the CSV log, identify it from the command line and compare
with the truth.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from twoinertia import PlantParams, cli, load_params, save_params
from twoinertia.ident import write_log_csv

TRUE = PlantParams(J_M=1.6e-3, J_L=0.8e-3, K=120.0, D_M=8e-3, D_L=1.5e-2, eps=4e-3)
F_R = math.sqrt(TRUE.K * (1 / TRUE.J_M + 1 / TRUE.J_L)) / (2 * math.pi)
F_A = math.sqrt(TRUE.K / TRUE.J_L) / (2 * math.pi)
INERTIA_RTOL = 0.03
FREQ_RTOL = 0.01
EPS_RTOL = 0.03
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("ident_cli")
    save_params(TRUE, d / "bench.toml")
    return d


@pytest.fixture(scope="module")
def frf_log(workdir):
    out = workdir / "frf.csv"
    rc = cli.main(
        ["experiment", "frf", "--out", str(out), "--params", str(workdir / "bench.toml"),
         "--duration", "5", "--seed", "2"]
    )  # fmt: skip
    assert rc == 0
    return out


@pytest.fixture(scope="module")
def backlash_log(workdir):
    out = workdir / "backlash.csv"
    rc = cli.main(
        ["experiment", "backlash", "--out", str(out), "--params", str(workdir / "bench.toml"),
         "--duration", "4", "--seed", "1"]
    )  # fmt: skip
    assert rc == 0
    return out


def _json(capsys, argv):
    capsys.readouterr()
    assert cli.main(argv) == 0
    return json.loads(capsys.readouterr().out)


def _error(capsys, argv) -> str:
    capsys.readouterr()
    assert cli.main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    # stderr: progress lines (an experiment says what it simulates), then the one error line.
    lines = [ln for ln in captured.err.strip().splitlines() if not ln.startswith("simulating ")]
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("twoinertia: error: ")
    assert "Traceback" not in captured.err
    return lines[0]


def test_experiment_frf_says_what_it_wrote(frf_log, capsys):
    out = frf_log.parent / "frf2.csv"
    assert cli.main(["experiment", "frf", "--out", str(out), "--duration", "2"]) == 0
    captured = capsys.readouterr()
    assert f"wrote {out}" in captured.out and "4000 samples" in captured.out
    assert f"identify with: twoinertia identify frf {out} --period-s 1" in captured.out
    assert captured.err == "simulating FRF experiment: multisine excitation, 2 s, seed 0 ...\n"
    assert out.read_text().splitlines()[0].startswith("t,tau_M,theta_M,theta_L")


def test_experiment_json(frf_log, capsys):
    out = frf_log.parent / "frf3.csv"
    argv = ["experiment", "frf", "--out", str(out), "--duration", "1", "--excitation", "chirp"]
    res = _json(capsys, [*argv, "--seed", "4", "--json"])
    assert res["out"] == str(out) and res["samples"] == 2000 and res["dt"] == 5e-4
    assert (res["duration_s"], res["seed"], res["excitation"]) == (1.0, 4, "chirp")
    assert res["columns"] == out.read_text().splitlines()[0].split(",")
    assert res["next"] == f"twoinertia identify frf {out} --period-s 1"


@pytest.mark.parametrize("period", [["--period-s", "1"], []], ids=["periodic", "welch"])
def test_identify_frf_json_round_trip(frf_log, capsys, period):
    res = _json(capsys, ["identify", "frf", str(frf_log), "--json", *period])
    for k in ("J_M", "J_L", "K"):
        np.testing.assert_allclose(res[k], getattr(TRUE, k), rtol=INERTIA_RTOL, err_msg=k)
    for k in ("D_M", "D_L", "std_J_M", "std_K"):
        assert res[k] > 0
    np.testing.assert_allclose(res["f_resonance_Hz"], F_R, rtol=FREQ_RTOL)
    np.testing.assert_allclose(res["f_antiresonance_Hz"], F_A, rtol=FREQ_RTOL)
    assert res["frf_method"] == ("periodic" if period else "welch")


def test_identify_frf_table(frf_log, capsys):
    capsys.readouterr()
    assert cli.main(["identify", "frf", str(frf_log), "--period-s", "1"]) == 0
    text = capsys.readouterr().out
    for k, unit in (("J_M", "kg m^2"), ("J_L", "kg m^2"), ("K", "N m/rad"), ("D_L", "N m s/rad")):
        line = next(ln for ln in text.splitlines() if ln.split()[:1] == [k])
        assert line.rstrip().endswith(unit), line
        value, std = (float(x) for x in line.split()[1:3])
        np.testing.assert_allclose(value, getattr(TRUE, k), rtol=max(INERTIA_RTOL, 0.2))
        assert 0 < std < 0.1 * value
    assert "resonance" in text and "antiresonance" in text


def test_identify_frf_trims_to_whole_periods(frf_log, capsys, tmp_path):
    import twoinertia.ident as ident

    log = ident.read_log(frf_log)
    short = write_log_csv(
        tmp_path / "short.csv", log.t[:-123], log.tau_M[:-123], log.theta_M[:-123],
        log.theta_L[:-123],
    )  # fmt: skip
    res = _json(capsys, ["identify", "frf", str(short), "--json", "--period-s", "1"])
    assert any("dropped the last 1877 samples" in n for n in res["notes"])
    np.testing.assert_allclose(res["K"], TRUE.K, rtol=INERTIA_RTOL)


@pytest.mark.parametrize("eps", [None, "0.004"])
def test_identify_frf_write_params(frf_log, capsys, tmp_path, eps):
    out = tmp_path / "fitted.toml"
    argv = ["identify", "frf", str(frf_log), "--period-s", "1", "--write-params", str(out)]
    if eps is not None:
        argv += ["--eps", eps]
    capsys.readouterr()
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    p = load_params(out)
    for k in ("J_M", "J_L", "K"):
        np.testing.assert_allclose(getattr(p, k), getattr(TRUE, k), rtol=INERTIA_RTOL, err_msg=k)
    if eps is None:
        assert p.eps == PlantParams.eps
        assert "PlantParams default eps" in text
    else:
        assert p.eps == float(eps)
        assert "PlantParams default eps" not in text
    # The written file feeds the controller design for this bench.
    capsys.readouterr()
    assert cli.main(["design", "--params", str(out), "--json"]) == 0
    design = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(design["design"]["nominal"]["K"], TRUE.K, rtol=INERTIA_RTOL)


def test_identify_frf_plot_writes_png(frf_log, capsys, tmp_path):
    png = tmp_path / "frf.png"
    assert cli.main(["identify", "frf", str(frf_log), "--period-s", "1", "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == PNG_SIGNATURE
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize("method", ["angles", "integral"])
def test_identify_backlash_json_round_trip(backlash_log, capsys, method):
    res = _json(capsys, ["identify", "backlash", str(backlash_log), "--json", "--method", method])
    np.testing.assert_allclose(res["eps"], TRUE.eps, rtol=EPS_RTOL)
    assert 0 < res["eps_std"] < 0.01 * TRUE.eps
    assert res["n_traversals"] >= 8
    assert res["method"] == method


def test_identify_backlash_table_and_plot(backlash_log, capsys, tmp_path):
    png = tmp_path / "backlash.png"
    capsys.readouterr()
    assert cli.main(["identify", "backlash", str(backlash_log), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    line = next(ln for ln in text.splitlines() if ln.strip().startswith("eps "))
    np.testing.assert_allclose(float(line.split()[2]) * 1e-3, TRUE.eps, rtol=EPS_RTOL)
    assert png.read_bytes()[:8] == PNG_SIGNATURE


def test_experiment_backlash_reports_separation(backlash_log, capsys):
    out = backlash_log.parent / "b2.csv"
    assert cli.main(["experiment", "backlash", "--out", str(out), "--duration", "2"]) == 0
    captured = capsys.readouterr()
    assert "load separated (T_s = 0)" in captured.out and f"wrote {out}" in captured.out
    assert captured.err.startswith("simulating backlash experiment: 2 s, seed 0")
    res = _json(capsys, ["experiment", "backlash", "--out", str(out), "--duration", "2", "--json"])
    assert 0 < res["separated_fraction"] < 1
    assert f"{100 * res['separated_fraction']:.0f} % of the time" in captured.out


def _copy_with(src, dst, edit):
    lines = src.read_text().splitlines()
    dst.write_text("\n".join(edit(lines)) + "\n")
    return dst


def test_missing_column_is_one_line_naming_it(frf_log, capsys, tmp_path):
    msg = _error(capsys, ["identify", "frf", str(frf_log), "--col-tau", "current"])
    assert "'current'" in msg
    # A log without the load angle: rename its header.
    bad = _copy_with(
        frf_log, tmp_path / "noload.csv",
        lambda ls: [ls[0].replace("theta_L", "theta_X"), *ls[1:50]],
    )  # fmt: skip
    for cmd in ("frf", "backlash"):
        msg = _error(capsys, ["identify", cmd, str(bad)])
        assert "missing column 'theta_L'" in msg


def test_nan_cell_is_one_line(frf_log, capsys, tmp_path):
    def put_nan(ls):
        row = ls[11].split(",")
        row[2] = "nan"
        return [*ls[:11], ",".join(row), *ls[12:200]]

    bad = _copy_with(frf_log, tmp_path / "nan.csv", put_nan)
    msg = _error(capsys, ["identify", "frf", str(bad), "--json"])
    assert "row 11" in msg and "'theta_M'" in msg and "not finite" in msg
    _error(capsys, ["identify", "backlash", str(bad)])


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["identify", "frf", "{frf}", "--period-s", "0.00033"], "period_s = 0.00033 s"),
        (["identify", "frf", "{frf}", "--period-s", "-1"], "period_s must be a positive"),
        (["identify", "frf", "{missing}"], "no such file"),
        (["identify", "backlash", "{frf}"], "no usable backlash traversal"),
        (["identify", "frf", "{frf}", "--write-params", "{toml}", "--eps", "-1"], "eps"),
        (["identify", "frf", "{frf}", "--eps", "0.004"], "add that option"),
        (["identify", "frf", "{frf}", "--write-params", "{out}"], "ending in .toml"),
        (["identify", "frf", "{frf}", "--plot", "{toml}"], "ending in .png"),
        (["identify", "backlash", "{frf}", "--plot", "{nodir_png}"], "does not exist"),
        (["experiment", "frf", "--out", "{out}", "--params", "{missing}"], "parameter file"),
        (["experiment", "frf", "--out", "{out}", "--duration", "1.00003"], "duration"),
        (["experiment", "backlash", "--out", "{nodir}"], "--out"),
        (["experiment", "backlash", "--out", "{toml}"], "ending in .csv"),
    ],
)
def test_user_errors_exit_2(frf_log, capsys, tmp_path, argv, needle):
    names = {
        "frf": str(frf_log),
        "missing": str(tmp_path / "missing.csv"),
        "out": str(tmp_path / "out.csv"),
        "toml": str(tmp_path / "out.toml"),
        "nodir": str(tmp_path / "no" / "such" / "dir.csv"),
        "nodir_png": str(tmp_path / "no" / "such" / "dir.png"),
    }
    msg = _error(capsys, [a.format(**names) for a in argv])
    assert needle in msg
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_identify_needs_a_subcommand(capsys):
    assert cli.main(["identify"]) == 2
    assert cli.main(["experiment", "frf"]) == 2  # --out is required
