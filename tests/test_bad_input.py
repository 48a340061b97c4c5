"""The catalogue of bad inputs (issue 13): no traceback, no silent nonsense, nothing half-written.

Each entry is an input a careless user gives: a parameter file, a TOML text, a
log (CSV, NPZ, MAT, Parquet), a command line, a Python call. The reference is
the contract of `twoinertia.cli` and `twoinertia.errors`: a user error is one
line ``twoinertia: error: ...`` on stderr that names the culprit, exit code 2,
no "Traceback" and no "internal error"; the Python API raises a
`TwoInertiaError` kind naming it; no output file is left behind. The issue's
own examples are marked ``# issue`` (binary file, K = 1e300, J_M = 1e-300,
J = 1e300 "resonance nan Hz", eps = 1 rad and 100 rad, duration 1e12, negative
seeds, --plot out.xyz, a log in ms, angles in degrees, a duplicated column, a
log without excitation, freq_Hz = 5000, --eps without --write-params,
identify --plot x.xyz, experiment frf --duration 1e9).

The fuzz tests (hypothesis, bounded example counts) check the property "a
`TwoInertiaError` or success, never anything else" of the TOML and log loaders.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from twoinertia import cli, limits
from twoinertia.errors import LogError, ParameterError, TwoInertiaError
from twoinertia.ident.logs import COLUMNS, read_log, write_log_csv
from twoinertia.params import PlantParams, load_params, save_params

Q20 = 2.0 * math.pi / 2**20  # rad per count of a 20-bit encoder
SUBPROCESS_TIMEOUT_S = 120
FUZZ_EXAMPLES = 40  # per fuzz test: bounded, the suite stays fast

# --------------------------------------------------------------------------- inputs

PARAM_FILES: dict[str, bytes] = {
    "binary.toml": bytes(range(256)) * 2,  # issue
    "k1e300.toml": b"[plant]\nK = 1e300\n",  # issue
    "jm1e-300.toml": b"[plant]\nJ_M = 1e-300\n",  # issue
    "j1e300.toml": b"[plant]\nJ_M = 1e300\nJ_L = 1e300\n",  # issue: "resonance nan Hz"
    "eps1.toml": b"[plant]\neps = 1.0\n",  # issue
    "eps100.toml": b"[plant]\neps = 100.0\n",  # issue
    "jm1e9.toml": b"[plant]\nJ_M = 1e9\n",
    "kneg.toml": b"[plant]\nK = -1\n",
    "kstr.toml": b'[plant]\nK = "stiff"\n',
    "knan.toml": b"[plant]\nK = nan\n",
    "karray.toml": b"[plant]\nK = [1, 2]\n",
    "kbool.toml": b"[plant]\nK = true\n",
    "unknown_key.toml": b"[plant]\nstifness = 3\n",
    "unknown_unit.toml": b'[plant]\neps = "6 furlong"\n',
    "malformed.toml": b"[plant\nK = 99\n",
    "no_plant.toml": b"K = 99\n",
    "empty.toml": b"",
    "bad_uncertainty.toml": b"[plant]\nK = 99\n[uncertainty]\nK = -1\n",
    "stiff.toml": b"[plant]\nK = 1e5\n",  # resonance 2.2 kHz: above Nyquist at 2 kHz
}

# (file, culprit in the message)
PARAM_CASES = [
    ("binary.toml", "not a text file"),
    ("k1e300.toml", r"K = 1e\+300"),
    ("jm1e-300.toml", "J_M = 1e-300"),
    ("j1e300.toml", "J_M = 1e\\+300"),
    ("eps1.toml", r"eps = 1 rad.*--force"),
    ("eps100.toml", r"eps = 100 rad.*--force"),
    ("jm1e9.toml", r"J_M = 1e\+09.*--force"),
    ("kneg.toml", r"\bK\b"),
    ("kstr.toml", r"\bK\b.*stiff"),
    ("knan.toml", r"\bK\b"),
    ("karray.toml", r"\bK\b"),
    ("kbool.toml", r"\bK\b"),
    ("unknown_key.toml", "stifness"),
    ("unknown_unit.toml", "furlong"),
    ("malformed.toml", "malformed TOML"),
    ("no_plant.toml", r"\[plant\]|'K'"),
    ("empty.toml", r"\[plant\]"),
    ("bad_uncertainty.toml", r"uncertainty.*\bK\b"),
    ("missing.toml", "missing.toml"),
]


def _frf_data() -> dict[str, np.ndarray]:
    from twoinertia.ident.experiments import frf_experiment

    return frf_experiment(PlantParams(), duration=4.0, seed=0)


def _csv_text(cols: dict[str, np.ndarray], header: list[str] | None = None, sep: str = ",") -> str:
    names = header or list(cols)
    rows = np.column_stack([np.asarray(v, dtype=float) for v in cols.values()])
    lines = [sep.join(names)] + [sep.join(repr(float(x)) for x in row) for row in rows]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A directory with every bad input file (and a few good ones)."""
    d = tmp_path_factory.mktemp("bad_inputs")
    for name, raw in PARAM_FILES.items():
        (d / name).write_bytes(raw)
    data = _frf_data()
    std = {k: data[k] for k in ("t", "tau_M", "theta_M", "theta_L")}
    write_log_csv(d / "good.csv", **std)
    n = data["t"].size
    small = {k: v[:2000] for k, v in std.items()}
    (d / "ms.csv").write_text(_csv_text({**std, "t": 1e3 * std["t"]}))  # issue
    deg = {k: np.degrees(v) if k.startswith("theta") else v for k, v in std.items()}
    (d / "deg.csv").write_text(_csv_text(deg))  # issue: 20-bit steps in degrees
    bl = _backlash_data()
    deg_bl = {k: np.degrees(v) if k.startswith("theta") else v for k, v in bl.items()}
    (d / "deg_backlash.csv").write_text(_csv_text(deg_bl))  # issue: eps = 345 mrad
    counts = {k: np.round(v / Q20) if k.startswith("theta") else v for k, v in std.items()}
    (d / "counts.csv").write_text(_csv_text(counts))
    dup = {**small, "theta_L2": small["theta_L"]}
    (d / "dup_header.csv").write_text(
        _csv_text(dup, header=["t", "tau_M", "theta_M", "theta_L", "theta_L"])
    )  # issue
    (d / "dup_data.csv").write_text(_csv_text({**std, "theta_L": std["theta_M"]}))  # issue
    (d / "semicolon.csv").write_text(_csv_text(small, sep=";"))
    (d / "tab.csv").write_text(_csv_text(small, sep="\t"))
    (d / "bom.csv").write_bytes(b"\xef\xbb\xbf" + _csv_text(std).encode())
    text = _csv_text(small).splitlines()
    (d / "nan_cell.csv").write_text("\n".join([*text[:10], "0.1,nan,0,0", *text[11:]]) + "\n")
    (d / "word_cell.csv").write_text("\n".join([*text[:10], "0.1,abc,0,0", *text[11:]]) + "\n")
    (d / "empty.csv").write_text("")
    (d / "header_only.csv").write_text("t,tau_M,theta_M,theta_L\n")
    t_bad = small["t"].copy()
    t_bad[500:] += 0.3 * (t_bad[1] - t_bad[0])
    (d / "jitter.csv").write_text(_csv_text({**small, "t": t_bad}))
    (d / "backwards.csv").write_text(_csv_text({**small, "t": small["t"][::-1]}))
    (d / "binary.csv").write_bytes(bytes(range(256)) * 4)
    (d / "missing_col.csv").write_text(_csv_text({k: small[k] for k in ("t", "tau_M", "theta_M")}))
    (d / "flat.csv").write_text(_csv_text({**std, "tau_M": np.full(n, 0.3)}))  # issue
    rng = np.random.default_rng(13)
    noise = {  # excitation and angles unrelated: no transfer to fit
        "t": std["t"],
        "tau_M": 0.05 * rng.standard_normal(n),
        "theta_M": 1e-3 * rng.standard_normal(n),
        "theta_L": 1e-3 * rng.standard_normal(n),
    }
    write_log_csv(d / "noise.csv", **noise)
    # Both encoders counting the other way: coherent, but no two-inertia plant (the fit of
    # issue 13: relative residual 1.0, resonance far above Nyquist).
    write_log_csv(d / "reversed.csv", std["t"], std["tau_M"], -std["theta_M"], -std["theta_L"])
    np.savez(d / "good.npz", **std)
    np.savez(d / "missing_col.npz", t=std["t"], tau_M=std["tau_M"])
    np.savez(d / "ms.npz", **{**std, "t": 1e3 * std["t"]})
    (d / "truncated.npz").write_bytes((d / "good.npz").read_bytes()[:300])
    (d / "garbage.mat").write_bytes(b"MATLAB 5.0 MAT-file" + bytes(200))
    (d / "garbage.parquet").write_bytes(b"PAR1" + bytes(100))
    (d / "log.xyz").write_text(_csv_text(small))
    (d / "adir.png").mkdir()
    save_params(PlantParams(), d / "table1.toml")
    return d


def _backlash_data() -> dict[str, np.ndarray]:
    from twoinertia.ident.experiments import backlash_experiment

    data = backlash_experiment(PlantParams(), duration=1.6, seed=0)
    return {k: data[k] for k in ("t", "tau_M", "theta_M", "theta_L")}


# --------------------------------------------------------------------------- CLI runs

# (id, argv, culprit regex); {d} is the directory of `files`. Every run must exit 2.
CLI_CASES: list[tuple[str, list[str], str]] = [
    *[(f"analyze-{f}", ["analyze", "--params", "{d}/" + f], what) for f, what in PARAM_CASES],
    ("design-k1e300", ["design", "--params", "{d}/k1e300.toml"], "K = "),  # issue
    ("run-k1e300", ["run", "fig09_sine_invdz", "--params", "{d}/k1e300.toml"], "K = "),  # issue
    ("run-eps1", ["run", "fig09_sine_invdz", "--params", "{d}/eps1.toml"], "eps = 1 rad"),
    ("run-stiff", ["run", "fig09_sine_invdz", "--params", "{d}/stiff.toml"], "Nyquist"),
    (
        "export-stiff",
        ["export", "c", "plant", "--params", "{d}/stiff.toml", "--out", "g"],
        "Nyquist",
    ),
    ("design-binary", ["design", "--params", "{d}/binary.toml"], "not a text file"),
    (
        "experiment-eps100",
        ["experiment", "frf", "--params", "{d}/eps100.toml", "--out", "x.csv"],
        "eps",
    ),
    # --set
    (
        "set-duration-1e12",
        ["run", "fig09_sine_invdz", "--set", "duration_s=1e12"],
        "duration_s",
    ),  # issue
    (
        "set-freq-5000",
        ["run", "fig09_sine_invdz", "--set", "freq_Hz=5000"],
        "freq_Hz.*Nyquist",
    ),  # issue
    ("set-seed-neg", ["run", "fig13_sine_invdz_bench", "--set", "seed=-3"], "seed = -3"),  # issue
    ("set-eps-mrad", ["run", "fig09_sine_invdz", "--set", "eps_mrad=1000"], "eps_mrad"),
    ("set-freq-nan", ["run", "fig09_sine_invdz", "--set", "freq_Hz=nan"], "freq_Hz"),
    ("set-duration-neg", ["run", "fig09_sine_invdz", "--set", "duration_s=-1"], "duration_s"),
    ("set-unknown", ["run", "fig09_sine_invdz", "--set", "speed=3"], "speed"),
    ("set-duration-tiny", ["run", "fig09_sine_invdz", "--set", "duration_s=0.0001"], "duration_s"),
    ("set-duration-odd", ["run", "fig09_sine_invdz", "--set", "duration_s=0.10003"], "duration_s"),
    ("set-amplitude-inf", ["run", "fig09_sine_invdz", "--set", "amplitude_Nm=inf"], "amplitude_Nm"),
    ("set-seed-word", ["run", "fig13_sine_invdz_bench", "--set", "seed=abc"], "seed"),
    ("set-n-points", ["run", "fig16_models", "--set", "n_points=1"], "n_points"),
    ("set-ksig-neg", ["run", "fig16_models", "--set", "K_sig=-1"], "K_sig"),
    ("reproduce-k1e300", ["reproduce", "--params", "{d}/k1e300.toml", "--out", "rep"], "K = "),
    ("backlash-eps1", ["identify", "backlash", "{d}/good.csv", "--params", "{d}/eps1.toml"], "eps"),
    (
        "export-fmu-eps100",
        ["export", "fmu", "plant", "--params", "{d}/eps100.toml", "--out", "p.fmu"],
        "eps",
    ),
    (
        "identify-time-unit",
        ["identify", "frf", "{d}/good.csv", "--time-unit", "min"],
        "--time-unit",
    ),
    ("set-no-equals", ["run", "fig09_sine_invdz", "--set", "freq_Hz"], "KEY=VALUE"),
    ("set-bool", ["run", "fig08_step_servo", "--set", "servo=maybe"], "servo"),
    ("set-seed-float", ["run", "fig13_sine_invdz_bench", "--set", "seed=4.5"], "seed"),
    ("set-step-after-end", ["run", "fig08_step_servo", "--set", "t_step_s=10"], "t_step_s"),
    ("set-fpd-zero", ["run", "fig09_sine_invdz", "--set", "f_pd_Hz=0"], "f_pd_Hz"),
    (
        "set-compensation",
        ["run", "fig09_sine_invdz", "--set", "compensation=magic"],
        "compensation",
    ),
    ("set-mode", ["run", "fig11_step_jtc", "--set", "mode=xyz"], "mode"),
    ("unknown-case", ["run", "fig99_nothing"], "fig99_nothing"),
    (
        "reproduce-unknown",
        ["reproduce", "--only", "fig99_nothing", "--out", "rep"],
        "fig99_nothing",
    ),
    # output paths and formats
    ("run-plot-xyz", ["run", "fig09_sine_invdz", "--plot", "out.xyz"], r"--plot out\.xyz"),  # issue
    ("run-out-txt", ["run", "fig09_sine_invdz", "--out", "out.txt"], "--out out.txt"),
    ("run-out-nodir", ["run", "fig09_sine_invdz", "--out", "nodir/x.csv"], "nodir"),
    ("run-plot-dir", ["run", "fig09_sine_invdz", "--plot", "{d}/adir.png"], "directory"),
    ("reproduce-out-file", ["reproduce", "--out", "{d}/table1.toml"], "--out"),
    ("reproduce-workers-0", ["reproduce", "--workers", "0", "--out", "rep"], "workers"),
    ("reproduce-workers-text", ["reproduce", "--workers", "two", "--out", "rep"], "--workers"),
    (
        "identify-plot-xyz",
        ["identify", "frf", "{d}/good.csv", "--plot", "x.xyz"],
        "--plot x.xyz",
    ),  # issue
    (
        "identify-write-txt",
        ["identify", "frf", "{d}/good.csv", "--write-params", "p.txt"],
        "--write-params",
    ),
    (
        "identify-eps-big",
        ["identify", "frf", "{d}/good.csv", "--write-params", "p.toml", "--eps", "0.5"],
        r"fit of .*eps = 0\.5 rad",
    ),
    ("identify-eps-alone", ["identify", "frf", "{d}/good.csv", "--eps", "0.004"], "--eps"),  # issue
    ("experiment-out-txt", ["experiment", "frf", "--out", "x.txt"], "--out"),
    ("export-fmu-zip", ["export", "fmu", "plant", "--out", "x.zip"], r"\.fmu"),
    ("export-c-file", ["export", "c", "plant", "--out", "{d}/table1.toml"], "--out"),
    (
        "bench-write-json",
        [
            "identify",
            "bench",
            "--frf",
            "{d}/good.csv",
            "--backlash",
            "{d}/good.csv",
            "--write-params",
            "p.json",
        ],
        "--write-params",
    ),
    # numbers and options
    (
        "experiment-1e9",
        ["experiment", "frf", "--duration", "1e9", "--out", "x.csv"],
        "duration",
    ),  # issue
    ("experiment-neg", ["experiment", "frf", "--duration", "-1", "--out", "x.csv"], "duration"),
    (
        "experiment-nan",
        ["experiment", "backlash", "--duration", "nan", "--out", "x.csv"],
        "duration",
    ),
    ("experiment-seed", ["experiment", "frf", "--seed", "-1", "--out", "x.csv"], "--seed"),  # issue
    (
        "experiment-odd",
        ["experiment", "backlash", "--duration", "0.00012", "--out", "x.csv"],
        "duration",
    ),
    ("export-dt-neg", ["export", "c", "plant", "--out", "g", "--dt", "-1"], "dt"),
    ("export-dt-zero", ["export", "c", "plant", "--out", "g", "--dt", "0"], "dt"),
    ("design-sigmoid", ["design", "--sigmoid-a", "-1"], r"\ba\b"),
    ("design-ms", ["design", "--max-Ms", "0.5"], "max_Ms"),
    ("design-cutoff", ["design", "--velocity-cutoff-Hz", "5000"], "cutoff"),
    (
        "contact-no-params",
        ["identify", "backlash", "{d}/good.csv", "--method", "contact"],
        "--params",
    ),
    ("identify-kt", ["identify", "frf", "{d}/good.csv", "--kt", "-1"], r"\bkt\b"),
    ("identify-bits", ["identify", "frf", "{d}/good.csv", "--encoder-bits", "0"], "encoder_bits"),
    ("identify-col", ["identify", "frf", "{d}/good.csv", "--col", "speed=x"], "--col"),
    ("identify-period", ["identify", "frf", "{d}/good.csv", "--period-s", "-1"], "period"),
    # logs
    ("log-missing", ["identify", "frf", "{d}/nope.csv"], "nope.csv"),
    ("log-suffix", ["identify", "frf", "{d}/log.xyz"], "file type"),
    ("log-ms", ["identify", "frf", "{d}/ms.csv"], "--time-unit ms"),  # issue
    ("log-ms-npz", ["identify", "frf", "{d}/ms.npz"], "--time-unit ms"),
    ("log-deg", ["identify", "frf", "{d}/deg.csv"], "degrees"),  # issue
    ("log-deg-backlash", ["identify", "backlash", "{d}/deg_backlash.csv"], "degrees"),  # issue
    ("log-counts", ["identify", "frf", "{d}/counts.csv"], "--encoder-bits"),
    (
        "log-dup-header",
        ["identify", "frf", "{d}/dup_header.csv"],
        "'theta_L' appears 2 times",
    ),  # issue
    ("log-dup-data", ["identify", "frf", "{d}/dup_data.csv"], "identical"),  # issue
    ("log-semicolon", ["identify", "frf", "{d}/semicolon.csv"], "';'-separated"),
    ("log-tab", ["identify", "frf", "{d}/tab.csv"], "tab-separated"),
    ("log-nan", ["identify", "frf", "{d}/nan_cell.csv"], "row 10.*'tau_M'"),
    ("log-word", ["identify", "frf", "{d}/word_cell.csv"], "row 10.*'abc'"),
    ("log-empty", ["identify", "frf", "{d}/empty.csv"], "empty"),
    ("log-header-only", ["identify", "frf", "{d}/header_only.csv"], "no data rows"),
    ("log-jitter", ["identify", "frf", "{d}/jitter.csv"], "uniformly"),
    ("log-backwards", ["identify", "frf", "{d}/backwards.csv"], "increasing"),
    ("log-binary", ["identify", "frf", "{d}/binary.csv"], "not a text file"),
    ("log-missing-col", ["identify", "frf", "{d}/missing_col.csv"], "'theta_L'"),
    ("log-npz-missing-col", ["identify", "frf", "{d}/missing_col.npz"], "'theta_M'"),
    ("log-npz-truncated", ["identify", "frf", "{d}/truncated.npz"], "truncated.npz"),
    ("log-mat-garbage", ["identify", "frf", "{d}/garbage.mat"], "garbage.mat"),
    ("log-parquet-garbage", ["identify", "frf", "{d}/garbage.parquet"], "garbage.parquet"),
    (
        "log-flat",
        ["identify", "frf", "{d}/flat.csv", "--write-params", "p.toml"],
        "no excitation",
    ),  # issue
    ("fit-noise", ["identify", "frf", "{d}/noise.csv", "--write-params", "p.toml"], "coherence"),
    (
        "fit-reversed",
        ["identify", "frf", "{d}/reversed.csv", "--period-s", "1", "--write-params", "p.toml"],
        "fit failed.*residual 1 .*Nyquist",
    ),  # issue
    (
        "bench-reversed",
        [
            "identify",
            "bench",
            "--frf",
            "{d}/reversed.csv",
            "--period-s",
            "1",
            "--backlash",
            "{d}/good.csv",
            "--write-params",
            "p.toml",
        ],
        "fit failed",
    ),
]


def _argv(argv: list[str], d: Path) -> list[str]:
    return [a.replace("{d}", str(d)) for a in argv]


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    capsys.readouterr()
    rc = cli.main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize(
    ("argv", "culprit"), [c[1:] for c in CLI_CASES], ids=[c[0] for c in CLI_CASES]
)
def test_cli_bad_input_is_one_line_exit_2_and_writes_nothing(
    files: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    argv: list[str],
    culprit: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    before = sorted(files.iterdir())
    rc, out, err = _run(_argv(argv, files), capsys)
    assert rc == 2, err
    assert "Traceback" not in err and "internal error" not in err
    lines = [ln for ln in err.splitlines() if ln.startswith("twoinertia")]
    assert lines[-1].startswith(("twoinertia: error: ", "twoinertia ")), err
    import re

    assert re.search(culprit, lines[-1]), lines[-1]
    assert not any(ln.startswith("twoinertia: warning") for ln in err.splitlines())
    assert list(tmp_path.iterdir()) == [], "output left behind"
    assert sorted(files.iterdir()) == before


def test_enough_cases_in_the_catalogue() -> None:
    assert len(CLI_CASES) + len(API_CASES) >= 80


# --------------------------------------------------------------------------- --force


def test_force_turns_plausibility_into_a_warning(
    files: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rc, out, err = _run(["analyze", "--params", f"{files}/eps1.toml", "--force", "--json"], capsys)
    assert rc == 0
    assert err.count("twoinertia: warning: ") == 1 and "eps = 1 rad" in err
    assert json.loads(out)["f_resonance_Hz"] > 0


def test_force_never_overrides_a_hard_limit(
    files: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for f in ("k1e300.toml", "jm1e-300.toml", "knan.toml", "binary.toml"):
        rc, _, err = _run(["analyze", "--params", f"{files}/{f}", "--force"], capsys)
        assert rc == 2 and "twoinertia: error:" in err, f
    rc, _, err = _run(["run", "fig09_sine_invdz", "--set", "duration_s=1e12", "--force"], capsys)
    assert rc == 2 and "duration_s" in err


def test_a_forced_failed_fit_is_written_with_a_warning(
    files: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "p.toml"
    rc, _, err = _run(
        [
            "identify",
            "frf",
            f"{files}/reversed.csv",
            "--period-s",
            "1",
            "--write-params",
            str(out),
            "--force",
        ],
        capsys,  # fmt: skip
    )
    assert rc == 0 and "fit failed" in err and "warning" in err
    assert out.is_file()


def test_the_bom_log_reads_as_the_plain_one(files: Path) -> None:
    a, b = read_log(files / "bom.csv"), read_log(files / "good.csv")
    np.testing.assert_array_equal(a.theta_L, b.theta_L)


def test_the_unit_options_fix_the_flagged_logs(files: Path) -> None:
    good = read_log(files / "good.csv")
    ms = read_log(files / "ms.csv", time_unit="ms")
    np.testing.assert_allclose(ms.dt, good.dt, rtol=1e-12)
    deg = read_log(files / "deg.csv", angle_unit="deg")
    np.testing.assert_allclose(deg.theta_M, good.theta_M, rtol=1e-12, atol=1e-15)
    counts = read_log(files / "counts.csv", encoder_bits=20)
    np.testing.assert_allclose(counts.theta_M, good.theta_M, rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- subprocesses


@pytest.mark.parametrize(
    "argv",
    [
        ["analyze", "--params", "{d}/binary.toml"],
        ["run", "fig09_sine_invdz", "--set", "duration_s=1e12"],
        ["experiment", "frf", "--duration", "1e9", "--out", "x.csv"],
    ],
    ids=["binary", "duration", "experiment-1e9"],
)
def test_no_traceback_from_a_real_process(files: Path, tmp_path: Path, argv: list[str]) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "twoinertia", *_argv(argv, files)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=SUBPROCESS_TIMEOUT_S,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("twoinertia: error: ")
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- Python API


def _sim(params: PlantParams, duration: float = 0.01, dt: float = 5e-4) -> Any:
    from twoinertia.engine import TorqueInput, simulate_plant

    return simulate_plant(params, TorqueInput(0.0), duration, dt)


def _case(name: str, **kw: Any) -> Callable[[], Any]:
    from twoinertia.scenarios import CASES

    return lambda: CASES[name].settings(**kw)


def _design(**kw: Any) -> Callable[[], Any]:
    from twoinertia.design import design_controller

    return lambda: design_controller(**kw)


def _exp(**kw: Any) -> Callable[[], Any]:
    from twoinertia.ident.experiments import frf_experiment

    return lambda: frf_experiment(PlantParams(), **kw)


class _Fit:  # the attributes limits.check_fit reads, as a failed fit has them
    J_M, J_L, K, D_M, D_L = 1e-3, 1e-3, 99.0, 0.01, 0.01
    rel_residual, f_resonance_Hz, dt = 1.0, 3000.0, 5e-4


# (id, call, exception kind, culprit regex)
API_CASES: list[tuple[str, Callable[[], Any], type[Exception], str]] = [
    ("K=1e300", lambda: PlantParams(K=1e300), ParameterError, "K = "),  # issue
    ("J_M=1e-300", lambda: PlantParams(J_M=1e-300), ParameterError, "J_M"),  # issue
    ("J=1e300", lambda: PlantParams(J_M=1e300, J_L=1e300), ParameterError, "J_M"),  # issue
    ("J_M=str", lambda: PlantParams(J_M="heavy"), ParameterError, "J_M"),
    ("eps=nan", lambda: PlantParams(eps=math.nan), ParameterError, "eps"),
    ("K=inf", lambda: PlantParams(K=math.inf), ParameterError, r"\bK\b"),
    ("K=huge-int", lambda: PlantParams(K=10**400), ParameterError, r"\bK\b"),
    ("replace-unknown", lambda: PlantParams().replace(stiffness=1), ParameterError, "stiffness"),
    ("sim-eps1", lambda: _sim(PlantParams(eps=1.0)), ParameterError, "eps = 1 rad"),  # issue
    ("sim-eps100", lambda: _sim(PlantParams(eps=100.0)), ParameterError, "eps = 100"),  # issue
    ("sim-stiff", lambda: _sim(PlantParams(K=1e5)), ParameterError, "Nyquist"),
    ("sim-1e12", lambda: _sim(PlantParams(), duration=1e12), ParameterError, "duration"),  # issue
    ("sim-dt-neg", lambda: _sim(PlantParams(), dt=-1.0), ParameterError, r"\bdt\b"),
    ("case-freq", _case("fig09_sine_invdz", freq_Hz=5000), ParameterError, "freq_Hz"),  # issue
    ("case-seed", _case("fig13_sine_invdz_bench", seed=-1), ParameterError, "seed"),  # issue
    ("case-duration", _case("fig09_sine_invdz", duration_s=1e12), ParameterError, "duration_s"),
    ("case-eps", _case("fig09_sine_invdz", eps_mrad=1e5), ParameterError, "eps_mrad"),
    ("design-eps", _design(params=PlantParams(eps=1.0)), ParameterError, "eps"),
    ("design-dt", _design(dt=-1.0), ParameterError, r"\bdt\b"),
    ("design-fvel", _design(f_vel_Hz=5000.0), ParameterError, "f_vel_Hz"),
    ("experiment-1e9", _exp(duration=1e9), ParameterError, "duration"),  # issue
    ("experiment-seed-api", _exp(seed=-1), ParameterError, "seed = -1"),
    ("experiment-seed-float", _exp(seed=1.5), ParameterError, "seed = 1.5"),
    (
        "backlash-experiment-seed",
        lambda: __import__("twoinertia.ident.experiments").ident.experiments.backlash_experiment(
            PlantParams(), seed=-2
        ),
        ParameterError,
        "seed = -2",
    ),
    (
        "run_bench-seed",
        lambda: __import__("twoinertia").run_bench(
            PlantParams(),
            __import__("twoinertia").design_controller(PlantParams()),
            0.0,
            0.01,
            seed=-4,
        ),
        ParameterError,
        "seed = -4",
    ),
    (
        "n_steps",
        lambda: __import__("twoinertia.engine").engine.n_steps(1e12, 5e-4),
        ParameterError,
        "duration",
    ),
    ("check_fit", lambda: limits.check_fit(_Fit()), LogError, "fit failed.*residual"),
    ("check_seed", lambda: limits.check_seed("seed", -3), ParameterError, "seed = -3"),
    (
        "check_resonance-dt",
        lambda: limits.check_resonance(PlantParams(), math.nan),
        ParameterError,
        r"\bdt\b",
    ),
    ("read_log-time_unit", lambda: read_log("x.csv", time_unit="min"), LogError, "time_unit"),
    ("read_log-angle_unit", lambda: read_log("x.csv", angle_unit="grad"), LogError, "angle_unit"),
    (
        "read_log-both",
        lambda: read_log("x.csv", angle_unit="deg", encoder_bits=20),
        LogError,
        "encoder_bits",
    ),
    (
        "write_log-column",
        lambda: write_log_csv("w.csv", [0, 1], [0, 0], [0, 0], [0, 0], extra={"a,b": [1, 2]}),
        LogError,
        "'a,b'",
    ),
    (
        "write_log-nan",
        lambda: write_log_csv("w.csv", [0, 1], [0, math.nan], [0, 0], [0, 0]),
        LogError,
        "tau_M",
    ),
]


@pytest.mark.parametrize(
    ("call", "kind", "culprit"), [c[1:] for c in API_CASES], ids=[c[0] for c in API_CASES]
)
def test_api_bad_input_raises_a_twoinertia_error_naming_it(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    call: Callable[[], Any],
    kind: type[Exception],
    culprit: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(kind, match=culprit) as info:
        call()
    assert isinstance(info.value, TwoInertiaError)
    assert "\n" not in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_forced_runs_warn_and_go_on() -> None:
    with pytest.warns(limits.PlausibilityWarning, match="eps = 0.2"), limits.forced():
        tr = _sim(PlantParams(eps=0.2))
    assert np.all(np.isfinite(tr.theta_M))
    with pytest.raises(ParameterError, match="eps"):
        _sim(PlantParams(eps=0.2))  # outside the block: refused again


def test_an_interrupted_atomic_write_leaves_nothing(tmp_path: Path) -> None:
    from twoinertia._files import atomic_open

    target = tmp_path / "out.csv"
    target.write_text("old\n")
    with pytest.raises(RuntimeError), atomic_open(target) as fh:
        fh.write("half")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["out.csv"]


# --------------------------------------------------------------------------- fuzzing

_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.text(max_size=12),
    st.booleans(),
    st.lists(st.floats(allow_nan=False), max_size=2),
)
_keys = st.sampled_from([*PlantParams.units(), "stiffness", "K ", ""])


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return (
            "nan"
            if math.isnan(v)
            else ("inf" if v == math.inf else "-inf")
            if math.isinf(v)
            else repr(v)
        )
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return str(v)


def _load_or_twoinertia_error(path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            assert isinstance(load_params(path), PlantParams)
        except TwoInertiaError as exc:
            assert "\n" not in str(exc)


_fuzz = settings(
    max_examples=FUZZ_EXAMPLES, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


@_fuzz
@given(table=st.dictionaries(_keys, _values, max_size=4), uncertainty=st.booleans())
def test_fuzz_toml_tables(tmp_path: Path, table: dict[str, Any], uncertainty: bool) -> None:
    lines = ["[uncertainty]" if uncertainty else "[plant]"]
    lines += [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in table.items()]
    path = tmp_path / "fuzz.toml"
    path.write_text("[plant]\nK = 99\n" * uncertainty + "\n".join(lines) + "\n", encoding="utf-8")
    _load_or_twoinertia_error(path)


@_fuzz
@given(raw=st.binary(max_size=200))
def test_fuzz_toml_bytes(tmp_path: Path, raw: bytes) -> None:
    path = tmp_path / "fuzz.toml"
    path.write_bytes(b"[plant]\n" + raw)
    _load_or_twoinertia_error(path)


_cell = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["", " ", "abc", '"1"', "1e999", "0x10", "1,2", "#", "\t"]),
)


def _read_or_log_error(path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            read_log(path)
        except TwoInertiaError as exc:
            assert "\n" not in str(exc)


@_fuzz
@given(
    header=st.lists(st.sampled_from([*COLUMNS, "x", ""]), min_size=1, max_size=6),
    rows=st.lists(st.lists(_cell, min_size=0, max_size=6), max_size=6),
    sep=st.sampled_from([",", ";", "\t"]),
)
def test_fuzz_csv_logs(tmp_path: Path, header: list[str], rows: list[list[str]], sep: str) -> None:
    path = tmp_path / "fuzz.csv"
    path.write_text("\n".join(sep.join(r) for r in [header, *rows]) + "\n", encoding="utf-8")
    _read_or_log_error(path)


@_fuzz
@given(
    suffix=st.sampled_from([".csv", ".npz", ".mat", ".parquet"]),
    raw=st.binary(max_size=300),
    prefix=st.sampled_from(
        [b"", b"PK\x03\x04", b"MATLAB 5.0 MAT-file", b"PAR1", b"\x89HDF\r\n\x1a\n"]
    ),
)
def test_fuzz_log_bytes(tmp_path: Path, suffix: str, raw: bytes, prefix: bytes) -> None:
    path = tmp_path / f"fuzz{suffix}"
    path.write_bytes(prefix + raw)
    _read_or_log_error(path)


@_fuzz
@given(
    columns=st.dictionaries(
        st.sampled_from(["t", "tau_M", "theta_M", "theta_L", "r"]),
        st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=5),
        max_size=5,
    )
)
def test_fuzz_npz_logs(tmp_path: Path, columns: dict[str, list[float]]) -> None:
    path = tmp_path / "fuzz.npz"
    np.savez(path, **{k: np.asarray(v, dtype=float) for k, v in columns.items()})
    _read_or_log_error(path)
