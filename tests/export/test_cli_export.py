"""``twoinertia export {c,fmu} {plant,controller}``: in process, once as a subprocess, bad input.

What the files contain is checked in test_plant_c.py, test_fmu.py,
test_controller_c.py and test_controller_fmu.py; here the command writes them
from a parameter file or a design file (the generated header must carry the
file's values, fmpy must accept the FMU, the written design file must read
back as the design that was exported) and refuses bad input with one line on
stderr, exit code 2 and no file written.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import fmpy
import pytest
from fmpy.validation import validate_fmu

from twoinertia.cli import main
from twoinertia.export.controller_c import controller_c_sources
from twoinertia.export.design_file import load_design, save_design
from twoinertia.params import PlantParams, save_params

PARAMS = PlantParams(K=150.0, eps=3e-3, c_contact=0.01)
SUBPROCESS_TIMEOUT_S = 300


@pytest.fixture
def params_file(tmp_path: Path) -> Path:
    path = tmp_path / "bench.toml"
    save_params(PARAMS, path)
    return path


def test_export_c_writes_the_header_and_source(tmp_path: Path, params_file: Path, capsys) -> None:
    out = tmp_path / "c"
    assert main(["export", "c", "plant", "--params", str(params_file), "--out", str(out)]) == 0
    written = capsys.readouterr().out.split()
    assert sorted(Path(p).name for p in written) == ["twoinertia_plant.c", "twoinertia_plant.h"]
    header = (out / "twoinertia_plant.h").read_text(encoding="utf-8")
    assert "K = 150.0 N m/rad" in header and "eps = 0.003 rad" in header
    assert "dt = 0.0005 s" in header


def test_export_fmu_writes_a_valid_fmu_with_the_given_step(
    tmp_path: Path, params_file: Path, cc
) -> None:
    out = tmp_path / "plant.fmu"
    args = ["export", "fmu", "plant", "--params", str(params_file), "--dt", "1e-3"]
    assert main([*args, "--out", str(out)]) == 0
    assert validate_fmu(str(out)) == []
    md = fmpy.read_model_description(str(out))
    assert float(md.defaultExperiment.stepSize) == 1e-3
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert start == PARAMS.to_dict()


def test_export_controller_from_params_then_from_the_written_design(
    tmp_path: Path, params_file: Path, capsys, cc
) -> None:
    """bench.toml -> C source and a design file -> the same controller as an FMU."""
    out, design_file = tmp_path / "c", tmp_path / "design.toml"
    argv = ["export", "c", "controller", "--params", str(params_file)]
    argv += ["--compensation", "inverse_dead_zone", "--write-design", str(design_file)]
    assert main([*argv, "--out", str(out)]) == 0
    written = capsys.readouterr().out.split()
    assert [Path(p).name for p in written] == [
        "twoinertia_controller.h",
        "twoinertia_controller.c",
        "design.toml",
    ]
    design = load_design(design_file)
    assert design.nominal == PARAMS and design.compensation == "inverse_dead_zone"
    assert (out / "twoinertia_controller.c").read_text(encoding="utf-8") == controller_c_sources(
        design
    )["twoinertia_controller.c"]
    header = (out / "twoinertia_controller.h").read_text(encoding="utf-8")
    assert "K_n = 150.0 N m/rad" in header and "eps_n = 0.003 rad" in header
    fmu = tmp_path / "controller.fmu"
    argv = ["export", "fmu", "controller", "--design", str(design_file), "--json"]
    assert main([*argv, "--out", str(fmu)]) == 0
    assert '"design_file": null' in capsys.readouterr().out
    assert validate_fmu(str(fmu)) == []
    md = fmpy.read_model_description(str(fmu))
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert start["K_n"] == 150.0 and start["f_torque_Hz"] == design.f_torque_Hz


@pytest.fixture
def design_file(tmp_path: Path) -> Path:
    from twoinertia.controller import ControllerDesign

    return save_design(ControllerDesign(), tmp_path / "design.toml")


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["export", "fmu", "plant", "--dt", "-1"], "dt must be > 0"),
        (["export", "fmu", "plant", "--dt", "nan"], "dt must be finite"),
        (["export", "fmu", "plant", "--params", "missing.toml"], "cannot read"),
        (["export", "c", "plant", "--dt", "0"], "dt must be > 0"),
        (["export", "c", "plant", "--design", "DESIGN"], "--design is for the controller"),
        (["export", "c", "controller", "--design", "missing.toml"], "cannot read design file"),
        (["export", "c", "controller", "--design", "DESIGN", "--mode", "ltc"], "exclude each"),
        (["export", "fmu", "controller", "--write-design", "d.txt"], "ending in .toml or .json"),
        (["export", "c", "controller", "--dt", "-1"], "dt must be > 0"),
    ],
    ids=[
        "negative-dt",
        "nan-dt",
        "missing-params",
        "zero-dt",
        "plant-design",
        "missing-design",
        "design-and-mode",
        "write-design-suffix",
        "controller-dt",
    ],
)
def test_bad_input_is_one_line_exit_2_and_no_file(
    tmp_path: Path, capsys, argv: list[str], expected: str, design_file: Path
) -> None:
    out = tmp_path / ("x.fmu" if argv[1] == "fmu" else "c")
    argv = [str(design_file) if a == "DESIGN" else a for a in argv]
    argv = [str(tmp_path / a) if a == "d.txt" else a for a in argv]
    assert main([*argv, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert captured.out == "" and len(lines) == 1, captured.err
    assert lines[0].startswith("twoinertia: error: ") and expected in lines[0]
    assert list(tmp_path.iterdir()) == [design_file]


def test_unwritable_output_and_missing_compiler(
    tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory", encoding="utf-8")
    cases = [
        (["export", "c", "plant", "--out", str(blocker / "c")], "cannot write the C sources"),
        (["export", "fmu", "plant", "--out", str(tmp_path / "no" / "x.fmu")], "does not exist"),
    ]
    for argv, expected in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and expected in err, err
    monkeypatch.setenv("CC", "/nonexistent/cc")
    assert main(["export", "fmu", "plant", "--out", str(tmp_path / "x.fmu")]) == 2
    assert "CC" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_export_fmu_end_to_end_as_a_subprocess(tmp_path: Path, cc) -> None:
    out = tmp_path / "plant.fmu"
    proc = subprocess.run(
        [sys.executable, "-m", "twoinertia", "export", "fmu", "plant", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == str(out)
    assert validate_fmu(str(out)) == []
