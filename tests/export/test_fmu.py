"""The FMI 2.0 co-simulation FMU of the plant (`twoinertia.export.plant_fmu`, `.fmu`).

Checked with a tool we did not write, fmpy: `fmpy.validate_fmu` (XML schema,
model structure, start values, causality/variability, units) must report no
problem, `fmpy.read_model_description` must read back the units, causalities
and the fixed step, and `fmpy.simulate_fmu` driven by an input signal must
reproduce the Python engine (`simulate_plant`) within 1e-9 relative (it is the
same exact propagation, so it agrees to rounding). The sources in the FMU must
rebuild into a working binary with fmpy's own CMake build
(`fmpy.build.build_platform_binary`), as another platform would. The vendored
FMI headers must be the released v2.0.5 files: their git blob ids are those of
modelica/fmi-standard at that tag.
"""

from __future__ import annotations

import hashlib
import math
import shutil
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from conftest import DT
from twoinertia.engine import TorqueInput, simulate_plant
from twoinertia.errors import ParameterError
from twoinertia.export.fmu import fmi2_headers
from twoinertia.export.plant_fmu import build_plant_fmu
from twoinertia.params import PlantParams

N = 2000
RTOL_FMU = 1e-9  # the requirement for the FMU against the Python engine
OUTPUTS = ("theta_M", "theta_L", "omega_M", "omega_L", "T_s")
PLANT = PlantParams(c_contact=0.01)  # Table I with a lightly damped contact
# git blob ids of headers/ at modelica/fmi-standard tag v2.0.5 (git ls-tree v2.0.5 headers/).
FMI_STANDARD_BLOBS = {
    "fmi2Functions.h": "ec537023f8b84c37c855a02e27085bd679ee8808",
    "fmi2FunctionTypes.h": "d5c8cfbca268343c34b6380cb9fb755936b8355a",
    "fmi2TypesPlatform.h": "1c915fffcf8db8fee4dce4e11db27fc8eda04394",
}


def git_blob_id(data: bytes) -> str:
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


def relerr(x: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))


@pytest.fixture(scope="module")
def plant_fmu(tmp_path_factory: pytest.TempPathFactory, cc) -> Path:
    return build_plant_fmu(PLANT, tmp_path_factory.mktemp("fmu") / "plant.fmu", DT)


@pytest.fixture(scope="module")
def inputs() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(314)
    t = np.arange(N) * DT
    T_M = 0.3 * np.sign(np.sin(2.0 * np.pi * 4.0 * t)) + 0.1 * rng.standard_normal(N)
    T_ext = 0.05 * np.sin(2.0 * np.pi * 7.0 * t)
    return T_M, T_ext


def simulate(fmu: Path, T_M: np.ndarray, T_ext: np.ndarray) -> np.ndarray:
    """The FMU under fmpy's master: inputs sampled at t_k (held), outputs at t_k."""
    t = np.arange(N) * DT
    signal = np.rec.fromarrays([t, T_M, T_ext], names=["time", "T_M", "T_ext"])
    return fmpy.simulate_fmu(
        str(fmu), stop_time=(N - 1) * DT, input=signal, output_interval=DT, output=list(OUTPUTS)
    )


def test_vendored_fmi_headers_are_the_released_ones() -> None:
    headers = fmi2_headers()
    assert {name: git_blob_id(raw) for name, raw in headers.items()} == FMI_STANDARD_BLOBS
    for raw in headers.values():
        assert b"2-Clause BSD License" in raw


def test_fmpy_validates_the_plant_fmu(plant_fmu: Path) -> None:
    assert validate_fmu(str(plant_fmu)) == []
    md = fmpy.read_model_description(str(plant_fmu), validate=True)
    assert md.fmiVersion == "2.0" and md.coSimulation is not None
    assert md.coSimulation.canHandleVariableCommunicationStepSize is False
    assert float(md.defaultExperiment.stepSize) == DT
    units = {u.name: u.baseUnit for u in md.unitDefinitions}
    assert (units["N.m"].kg, units["N.m"].m, units["N.m"].s) == (1, 2, -2)
    var = {v.name: v for v in md.modelVariables}
    assert {n for n, v in var.items() if v.causality == "input"} == {"T_M", "T_ext"}
    assert {n for n, v in var.items() if v.causality == "output"} == set(OUTPUTS)
    assert var["T_M"].unit == "N.m" and var["omega_L"].unit == "rad/s"
    for name, value in PLANT.to_dict().items():
        assert var[name].causality == "parameter" and var[name].variability == "fixed"
        assert float(var[name].start) == value
    with zipfile.ZipFile(plant_fmu) as zf:
        names = set(zf.namelist())
    assert "binaries/linux64/twoinertia_plant.so" in names
    (build,) = md.buildConfigurations  # fmpy's reading of <SourceFiles>
    listed = {f for fs in build.sourceFileSets for f in fs.sourceFiles}
    assert "twoinertia_plant.c" in listed and "fmi2_cosim.c" in listed
    assert {f"sources/{f}" for f in listed} <= names
    assert {f"sources/{h}" for h in FMI_STANDARD_BLOBS} <= names


def test_simulate_fmu_reproduces_the_python_engine(plant_fmu: Path, inputs) -> None:
    T_M, T_ext = inputs
    res = simulate(plant_fmu, T_M, T_ext)
    tr = simulate_plant(PLANT, TorqueInput(T_M), N * DT, T_Lm=T_ext)
    np.testing.assert_allclose(res["time"], tr.t, rtol=0, atol=1e-12)
    assert tr.events >= 20
    for name in OUTPUTS:
        assert relerr(res[name], getattr(tr, name)) <= RTOL_FMU, name


def test_other_step_sizes_and_structural_parameters_are_refused(plant_fmu: Path) -> None:
    messages: list[bytes] = []

    def logger(env, instance, status, category, message):
        messages.append(message)

    with pytest.raises(Exception, match="fmi2DoStep"):
        fmpy.simulate_fmu(str(plant_fmu), stop_time=0.01, output_interval=2 * DT, logger=logger)
    assert b"communicationStepSize = 0.001 s" in messages[-1]
    assert b"dt = 0.0005 s" in messages[-1]
    with pytest.raises(Exception, match="fmi2SetReal"):
        fmpy.simulate_fmu(str(plant_fmu), stop_time=0.01, start_values={"K": 100.0}, logger=logger)
    assert b"K is structural" in messages[-1]
    # The value it was exported with is accepted.
    res = fmpy.simulate_fmu(str(plant_fmu), stop_time=0.01, start_values={"K": PLANT.K})
    assert res.shape == (21,)


def test_sources_rebuild_with_fmpys_cmake_build(plant_fmu: Path, tmp_path: Path, inputs) -> None:
    """Another platform's route: compile sources/ (modelDescription's SourceFiles) afresh."""
    from fmpy.build import build_platform_binary

    if shutil.which("cmake") is None:
        pytest.skip("cmake (installed with fmpy) is not on PATH")
    unzipped = tmp_path / "unzipped"
    fmpy.extract(str(plant_fmu), str(unzipped))
    binary = unzipped / "binaries" / "linux64" / "twoinertia_plant.so"
    binary.unlink()
    (tmp_path / "build").mkdir()
    build_platform_binary(unzipped, tmp_path / "build")
    assert binary.is_file()
    rebuilt = tmp_path / "rebuilt.fmu"
    shutil.make_archive(str(rebuilt.with_suffix("")), "zip", unzipped)
    rebuilt.with_suffix(".zip").rename(rebuilt)
    T_M, T_ext = inputs
    a, b = simulate(plant_fmu, T_M, T_ext), simulate(rebuilt, T_M, T_ext)
    for name in OUTPUTS:
        assert relerr(b[name], a[name]) <= RTOL_FMU, name


def test_failed_builds_leave_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "plant.fmu"
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    with pytest.raises(ParameterError, match="CC"):
        build_plant_fmu(PLANT, out, DT)
    monkeypatch.delenv("CC")
    with pytest.raises(ParameterError, match="does not exist"):
        build_plant_fmu(PLANT, tmp_path / "missing" / "plant.fmu", DT)
    with pytest.raises(ParameterError, match=r"\.fmu"):
        build_plant_fmu(PLANT, tmp_path / "plant.zip", DT)
    with pytest.raises(ParameterError, match="dt"):
        build_plant_fmu(PLANT, out, math.nan)
    assert list(tmp_path.iterdir()) == []
