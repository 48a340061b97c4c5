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


# ----------------------------------------------------------------------------- issue 10 glue


@pytest.fixture(scope="module")
def fitted(workdir, frf_log):
    """The FRF fit of the bench written with its [uncertainty] table."""
    out = workdir / "fitted.toml"
    rc = cli.main(
        ["identify", "frf", str(frf_log), "--period-s", "1", "--write-params", str(out),
         "--eps", "0.004"]
    )  # fmt: skip
    assert rc == 0
    return out


def test_identify_frf_prints_modal_damping_with_intervals(frf_log, capsys):
    capsys.readouterr()
    assert cli.main(["identify", "frf", str(frf_log), "--period-s", "1"]) == 0
    text = capsys.readouterr().out
    line = next(ln for ln in text.splitlines() if ln.split()[:1] == ["zeta_resonance"])
    value, std = (float(x) for x in line.split()[1:3])
    lo, hi = (float(x) for x in line.split("[")[1].rstrip("]").split(","))
    assert lo < value < hi and std > 0
    res = _json(capsys, ["identify", "frf", str(frf_log), "--period-s", "1", "--json"])
    assert res["eiv"] is True and res["ci"]["K"][0] < TRUE.K < res["ci"]["K"][1]


def test_identify_backlash_with_the_fitted_model_is_the_contact_estimate(
    backlash_log, fitted, capsys
):
    from twoinertia.params import load_uncertainty

    assert load_uncertainty(fitted)["K"] > 0  # the fit wrote its standard errors
    res = _json(capsys, ["identify", "backlash", str(backlash_log), "--params", str(fitted),
                         "--json"])  # fmt: skip
    assert res["method"] == "contact"
    np.testing.assert_allclose(res["eps"], TRUE.eps, rtol=0.02)
    assert res["eps_ci"][0] < TRUE.eps < res["eps_ci"][1]
    assert set(res["estimates"]) == {"contact", "angles", "integral"}
    capsys.readouterr()
    assert cli.main(["identify", "backlash", str(backlash_log), "--params", str(fitted)]) == 0
    text = capsys.readouterr().out
    assert "95 % CI" in text and "contact" in text and "angles" in text
    msg = _error(capsys, ["identify", "backlash", str(backlash_log), "--method", "contact"])
    assert "--params" in msg


def test_col_maps_every_column(frf_log, capsys, tmp_path):
    path = tmp_path / "renamed.csv"
    lines = frf_log.read_text().splitlines()
    header = lines[0].split(",")
    new = {"t": "time", "tau_M": "iq", "theta_M": "enc1", "theta_L": "enc2"}
    path.write_text(",".join(new.get(h, h) for h in header) + "\n" + "\n".join(lines[1:]) + "\n")
    argv = ["identify", "frf", str(path), "--period-s", "1", "--json"]
    cols = [a for k, v in new.items() for a in ("--col", f"{k}={v}")]
    res = _json(capsys, [*argv, *cols])
    np.testing.assert_allclose(res["K"], TRUE.K, rtol=INERTIA_RTOL)
    assert "missing column 'theta_M'" in _error(capsys, [*argv, *cols[:4]])
    # A malformed option is argparse's usage error (usage, then the message; exit 2).
    capsys.readouterr()
    assert cli.main([*argv, "--col", "torque=iq"]) == 2
    assert "NAME=COLUMN" in capsys.readouterr().err.splitlines()[-1]


def test_identify_bench_writes_a_file_that_design_reads(frf_log, backlash_log, capsys, tmp_path):
    out, png = tmp_path / "bench.toml", tmp_path / "bench.png"
    res = _json(capsys, ["identify", "bench", "--frf", str(frf_log), "--period-s", "1",
                         "--backlash", str(backlash_log), "--write-params", str(out),
                         "--plot", str(png), "--json"])  # fmt: skip
    p = load_params(out)
    np.testing.assert_allclose(p.K, TRUE.K, rtol=INERTIA_RTOL)
    np.testing.assert_allclose(p.eps, TRUE.eps, rtol=0.02)
    assert res["params_file"] == str(out) and res["uncertainty"]["eps"] > 0
    assert png.read_bytes()[:8] == PNG_SIGNATURE
    capsys.readouterr()
    assert cli.main(["design", "--params", str(out), "--json"]) == 0
    design = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(design["design"]["nominal"]["K"], TRUE.K, rtol=INERTIA_RTOL)
    capsys.readouterr()
    assert cli.main(["identify", "bench", "--frf", str(frf_log), "--period-s", "1",
                     "--backlash", str(backlash_log), "--write-params", str(out)]) == 0  # fmt: skip
    assert "zeta_antiresonance" in capsys.readouterr().out


def test_identify_bench_bad_log_is_one_line(frf_log, capsys, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,tau_M,theta_M\n0,0,0\n")
    msg = _error(capsys, ["identify", "bench", "--frf", str(bad), "--backlash", str(frf_log),
                          "--write-params", str(tmp_path / "x.toml")])  # fmt: skip
    assert "missing column 'theta_L'" in msg
    assert not (tmp_path / "x.toml").exists()
    argv = ["identify", "bench", "--frf", str(frf_log), "--backlash", str(frf_log)]
    msg = _error(capsys, [*argv, "--period-s", "1", "--write-params", str(tmp_path / "x.toml")])
    assert "no usable backlash traversal" in msg
    assert not (tmp_path / "x.toml").exists()
