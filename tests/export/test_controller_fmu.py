"""The controller FMU (`twoinertia.export.controller_fmu`), alone and in a loop with the plant FMU.

Checked with a tool we did not write, fmpy: `fmpy.validate_fmu` must report no
problem and `fmpy.read_model_description` must read back the causalities,
units, the feedthrough and the fixed step. The loop test is a co-simulation
of two FMUs in fmpy (`fmpy.fmi2.FMU2Slave`, both stepped in lockstep by a
master written here): at each ``t_k`` the plant FMU's outputs feed the
controller FMU's inputs, the controller's ``T_M`` (feedthrough) goes to the
plant, then both step, the one-sample timing convention of `twoinertia.plant`.
The load-side servo of the case is the master's part (the PID of
`twoinertia.engine.LoadServo` on the plant FMU's ``theta_L``, as the engine
computes it). Reference: `twoinertia.simulate` on the Fig. 9 case
``fig09_sine_invdz`` (sine 1 N m 2 Hz, eps = 6 mrad, inverse dead zone,
ideal velocities, no delay, load servo), within 1e-9 relative per signal (the
issue's requirement; both FMUs are exact ports, so the loop agrees to the bit
in practice). The encoder-angle FMU of the bench design is driven open loop
by the inputs the bench's controller saw and must give the Python controller's
commands (`recorded.python_run`).
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from export.recorded import python_run, record
from twoinertia.controller import OUT, controller_step
from twoinertia.engine import LoadServo
from twoinertia.export.controller_fmu import build_controller_fmu
from twoinertia.export.plant_fmu import build_plant_fmu

RTOL_LOOP = 1e-9  # the requirement: FMU loop == twoinertia.simulate, relative
PLANT_OUT = ("theta_M", "theta_L", "omega_M", "omega_L", "T_s")
SIGNALS = tuple(OUT)


def relerr(x: np.ndarray, ref: np.ndarray) -> float:
    """max |x - ref| / max |ref| (0 when both are all zero)."""
    scale = float(np.max(np.abs(ref)))
    diff = float(np.max(np.abs(x - ref)))
    return diff if scale == 0.0 else diff / scale


class Slave:
    """An FMU instance under fmpy's FMI 2.0 co-simulation API, initialised at t = 0."""

    def __init__(self, path: Path, unzipped: Path, name: str) -> None:
        self.md = fmpy.read_model_description(str(path))
        fmpy.extract(str(path), str(unzipped))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=str(unzipped),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def get(self, names: tuple[str, ...]) -> list[float]:
        return list(self.fmu.getReal([self.vr[n] for n in names]))

    def set(self, values: dict[str, float]) -> None:
        self.fmu.setReal([self.vr[n] for n in values], list(values.values()))

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.fixture(scope="module")
def fig09() -> Any:
    return record("fig09_sine_invdz")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory, cc, fig09) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("controller-fmu")
    bench = record("fig13_sine_invdz_bench")
    return {
        "controller": build_controller_fmu(fig09.design, d / "controller.fmu"),
        "plant": build_plant_fmu(fig09.plant, d / "plant.fmu", fig09.design.dt),
        "angles": build_controller_fmu(bench.design, d / "controller_angles.fmu"),
    }


@pytest.fixture
def slaves(fmus: dict[str, Path], tmp_path: Path) -> Iterator[dict[str, Slave]]:
    out = {name: Slave(path, tmp_path / name, name) for name, path in fmus.items()}
    yield out
    for s in out.values():
        s.close()


def test_fmpy_validates_the_controller_fmus(fmus: dict[str, Path], fig09) -> None:
    for name in ("controller", "angles"):
        assert validate_fmu(str(fmus[name])) == [], name
    md = fmpy.read_model_description(str(fmus["controller"]), validate=True)
    assert md.coSimulation.canHandleVariableCommunicationStepSize is False
    assert float(md.defaultExperiment.stepSize) == fig09.design.dt
    var = {v.name: v for v in md.modelVariables}
    inputs = ["omega_M", "omega_L", "T_ref", "T_Lm"]
    assert [n for n, v in var.items() if v.causality == "input"] == inputs
    assert {n for n, v in var.items() if v.causality == "output"} == {"T_M", *SIGNALS}
    assert var["omega_M"].unit == "rad/s" and var["T_M"].unit == "N.m"
    assert var["f_torque_Hz"].unit == "Hz" and var["a"].unit == "1/rad"
    assert float(var["f_torque_Hz"].start) == fig09.design.f_torque_Hz
    assert "T_max" not in var  # no limit in the ideal simulation (T_max = inf)
    # T_M depends directly on every input of the same communication point (feedthrough).
    (t_m,) = [u for u in md.outputs if u.variable.name == "T_M"]
    assert {d.name for d in t_m.dependencies} == set(inputs)
    md_a = fmpy.read_model_description(str(fmus["angles"]))
    names = [v.name for v in md_a.modelVariables if v.causality in ("input", "output")]
    assert names[:2] == ["theta_M", "theta_L"] and "omega_M_hat" in names
    assert float({v.name: v for v in md_a.modelVariables}["T_max"].start) == 5.0


def test_plant_and_controller_fmus_in_lockstep_reproduce_simulate(slaves, fig09) -> None:
    """fig09_sine_invdz as an fmpy co-simulation of the two FMUs, against twoinertia.simulate."""
    plant, ctrl = slaves["plant"], slaves["controller"]
    tr, dt, n = fig09.trace, fig09.design.dt, fig09.n
    servo = LoadServo().pid(dt)
    servo_state = servo.initial_state()
    log = {name: np.empty(n) for name in (*PLANT_OUT, "T_M", "T_Lm", *SIGNALS)}
    outputs = ("T_M", *SIGNALS)
    for k in range(n):
        t = k * dt
        y = dict(zip(PLANT_OUT, plant.get(PLANT_OUT), strict=True))
        T_Lm = servo.step(servo_state, LoadServo().theta_L_ref - y["theta_L"])
        ctrl.set(
            {"omega_M": y["omega_M"], "omega_L": y["omega_L"], "T_ref": tr.extra["T_ref"][k]}
            | {"T_Lm": T_Lm}
        )
        u = dict(zip(outputs, ctrl.get(outputs), strict=True))
        plant.set({"T_M": u["T_M"], "T_ext": T_Lm})  # T_ext = T_Lm - d_L, d_L = 0
        for name, value in (*y.items(), *u.items(), ("T_Lm", T_Lm)):
            log[name][k] = value
        plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
        ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
    assert tr.events >= 14  # the gap is crossed at every reversal: the exact plant is exercised
    errors = {name: relerr(log[name], getattr(tr, name)) for name in (*PLANT_OUT, "T_M", "T_Lm")}
    errors |= {name: relerr(log[name], tr.extra[name]) for name in SIGNALS if name in tr.extra}
    errors["d_M_hat"] = relerr(log["d_M_hat"], python_run(fig09).state[:, OUT["d_M_hat"]])
    assert max(errors.values()) <= RTOL_LOOP, errors


def test_angle_input_fmu_gives_the_python_commands(slaves) -> None:
    """The bench design's FMU (encoder angles in, its estimator inside) on the bench's inputs."""
    rec = record("fig13_sine_invdz_bench")
    ref = python_run(rec)
    assert ref.omega_hat is not None
    ctrl, dt = slaves["angles"], rec.design.dt
    names = ("T_M", "omega_M_hat", "omega_L_hat", *SIGNALS)
    got = np.empty((rec.n, len(names)))
    for k in range(rec.n):
        ctrl.set(
            {"theta_M": rec.theta_M[k], "theta_L": rec.theta_L[k], "T_ref": rec.T_ref[k]}
            | {"T_Lm": rec.T_Lm[k]}
        )
        got[k] = ctrl.get(names)
        ctrl.fmu.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
    np.testing.assert_array_equal(got[:, 0], ref.T_M)
    np.testing.assert_array_equal(got[:, 1:3], ref.omega_hat)
    for i, name in enumerate(SIGNALS, start=3):
        np.testing.assert_array_equal(got[:, i], ref.state[:, OUT[name]], err_msg=name)


def test_outputs_are_read_without_stepping(slaves, fig09) -> None:
    """Reading the outputs twice does not advance the controller; fmi2DoStep does, once."""
    ctrl, dt = slaves["controller"], fig09.design.dt
    coef, state = fig09.design.coef, fig09.design.initial_state()
    inputs = [(1.0, 0.5, 0.2, 0.0), (1.5, 0.25, 0.3, 0.1), (-0.5, 0.0, 0.1, -0.2)]
    for k, (omega_M, omega_L, T_ref, T_Lm) in enumerate(inputs):
        ctrl.set({"omega_M": omega_M, "omega_L": omega_L, "T_ref": T_ref, "T_Lm": T_Lm})
        a, b = ctrl.get(("T_M",)), ctrl.get(("T_M",))
        assert a == b == [controller_step(coef, state, omega_M, omega_L, T_ref, T_Lm)]
        ctrl.fmu.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)


def test_nan_input_and_structural_parameters_are_refused(fmus: dict[str, Path], fig09) -> None:
    messages: list[bytes] = []

    def logger(env: Any, instance: Any, status: Any, category: Any, message: bytes) -> None:
        messages.append(message)

    signal = np.rec.fromarrays(
        [np.array([0.0, 0.01]), np.array([math.nan, math.nan])], names=["time", "omega_M"]
    )
    with pytest.raises(Exception, match="fmi2DoStep"):
        fmpy.simulate_fmu(str(fmus["controller"]), stop_time=0.01, input=signal, logger=logger)
    assert b"non-finite motor torque" in messages[-1]
    with pytest.raises(Exception, match="fmi2SetReal"):
        fmpy.simulate_fmu(
            str(fmus["controller"]),
            stop_time=0.01,
            start_values={"f_torque_Hz": 10.0},
            logger=logger,
        )
    assert b"f_torque_Hz is structural" in messages[-1]
    res = fmpy.simulate_fmu(
        str(fmus["controller"]),
        stop_time=0.01,
        start_values={"f_torque_Hz": fig09.design.f_torque_Hz},
    )
    assert res.shape == (21,) and np.all(res["T_M"] == 0.0)  # at rest with zero inputs


def test_sources_rebuild_with_fmpys_cmake_build(fmus: dict[str, Path], tmp_path: Path) -> None:
    """Another platform's route: the FMU's sources/ compile afresh into a working binary."""
    from fmpy.build import build_platform_binary

    if shutil.which("cmake") is None:
        pytest.skip("cmake (installed with fmpy) is not on PATH")
    unzipped = tmp_path / "unzipped"
    fmpy.extract(str(fmus["angles"]), str(unzipped))
    binary = unzipped / "binaries" / "linux64" / "twoinertia_controller.so"
    binary.unlink()
    (tmp_path / "build").mkdir()
    build_platform_binary(unzipped, tmp_path / "build")
    assert binary.is_file()
    rebuilt = tmp_path / "rebuilt.fmu"
    shutil.make_archive(str(rebuilt.with_suffix("")), "zip", unzipped)
    rebuilt.with_suffix(".zip").rename(rebuilt)
    rec = record("fig13_sine_invdz_bench")
    slave = Slave(rebuilt, tmp_path / "run", "rebuilt")
    try:
        T_M = []
        for k in range(400):
            slave.set(
                {"theta_M": rec.theta_M[k], "theta_L": rec.theta_L[k], "T_ref": rec.T_ref[k]}
                | {"T_Lm": rec.T_Lm[k]}
            )
            T_M += slave.get(("T_M",))
            slave.fmu.doStep(
                currentCommunicationPoint=k * rec.design.dt, communicationStepSize=rec.design.dt
            )
    finally:
        slave.close()
    np.testing.assert_array_equal(T_M, python_run(rec).T_M[:400])
