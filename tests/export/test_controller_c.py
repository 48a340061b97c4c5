"""The generated C controller (`twoinertia.export.controller_c`) against the Python controller.

Reference: the compiled Python step (`twoinertia.controller.controller_step`,
and `twoinertia.realtime.rt_step` from the encoder angles, as
`RealTimeController.step` runs it) on input sequences recorded from the
reproduction cases (`recorded.record`: reversals of Figs. 9, 13 and 17,
the LTC disturbance steps of Figs. 10 and 15, the bench's 5 N m limit hit
with the FF at 100 Hz, the inverse dead zone and the sigmoid, with the
one-sample delay alignment of the bench runs and without it in the ideal
runs), plus variants of the design on the same inputs (switches, the delay
alignment on the velocity path, a low torque limit, the backward-difference
estimator, a NaN input). The issue asks for max |T_M_C - T_M_Python| <= 1e-12
T_max and equal internal outputs; the C code performs the same IEEE
operations in the same order on the same doubles, so the tests require more:
T_M and the whole state vector (every filter state, register and internal
output: T_s_hat, d_L_hat, d_M_hat, omega_M*, dw_ff, dw_fb, T_s*) equal bit
for bit after every sample.
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from export.recorded import PythonRun, Recording, python_run, record
from twoinertia.compensation import tune_K_sig
from twoinertia.controller import COEF, OUT, STATE, ControllerDesign
from twoinertia.errors import ParameterError
from twoinertia.export import controller_c
from twoinertia.export.controller_c import (
    CONTROLLER_HEADER,
    CONTROLLER_SOURCE,
    controller_c_sources,
    write_controller_c,
)
from twoinertia.sensors import VelocityEstimator

SIGNALS = tuple(OUT)  # the internal outputs, each a slot of the state
MIN_AT_LIMIT = 5  # samples at the torque limit for a case that exercises the anti-windup


class CController:
    """The generated controller compiled and loaded through cffi."""

    def __init__(self, ffi: Any, lib: Any) -> None:
        self.ffi, self.lib = ffi, lib
        self.ctrl = ffi.new("twoinertia_controller_coef *")
        self.state = ffi.new("twoinertia_controller_state *")
        lib.twoinertia_controller_init(self.ctrl)
        lib.twoinertia_controller_reset(self.state)

    def array(self, cdata: Any) -> np.ndarray:
        return np.frombuffer(self.ffi.buffer(cdata), dtype=np.float64).copy()

    def run(self, rec: Recording) -> PythonRun:
        """The recording's inputs through the C step: T_M and the state after every sample."""
        lib, ctrl, st = self.lib, self.ctrl, self.state
        lib.twoinertia_controller_reset(st)
        if rec.angles:
            step, a, b = lib.twoinertia_controller_step_angles, rec.theta_M, rec.theta_L
        else:
            step, a, b = lib.twoinertia_controller_step, rec.omega_M, rec.omega_L
        n = rec.n
        T_M = np.empty(n)
        state = np.empty((n, STATE.size))
        vstate = np.empty((n, len(st.velocity)))
        omega = np.empty((n, 2))
        s_buf, v_buf = self.ffi.buffer(st.s), self.ffi.buffer(st.velocity)
        for k in range(n):
            T_M[k] = step(ctrl, st, float(a[k]), float(b[k]), float(rec.T_ref[k]), rec.T_Lm[k])
            state[k] = np.frombuffer(s_buf, dtype=np.float64)
            vstate[k] = np.frombuffer(v_buf, dtype=np.float64)
            omega[k] = (st.omega_M_hat, st.omega_L_hat)
        return PythonRun(T_M, state, vstate if rec.angles else None, omega if rec.angles else None)


@pytest.fixture(scope="module")
def c_controller(tmp_path_factory: pytest.TempPathFactory, load_c) -> Callable[..., CController]:
    """``c_controller(design)``: generate, compile strictly and load (one library per source)."""
    cache: dict[str, CController] = {}

    def make(design: ControllerDesign) -> CController:
        sources = controller_c_sources(design)
        key = hashlib.sha256("".join(sources.values()).encode()).hexdigest()[:16]
        if key not in cache:  # dlopen of a path already loaded would return the old library
            d = tmp_path_factory.mktemp(f"ctrl-{key}")
            write_controller_c(design, d)
            cache[key] = CController(*load_c(d, CONTROLLER_HEADER, [CONTROLLER_SOURCE]))
        return cache[key]

    return make


# --------------------------------------------------------------------------- the matrix


def _nan_inputs() -> Recording:
    rec = record("fig09_sine_invdz")
    omega_M = rec.omega_M.copy()
    omega_M[1500] = math.nan
    return replace(rec, name="fig09_nan_omega_M", omega_M=omega_M, trace=None)


def _fig09(name: str, **changes: Any) -> Callable[[], Recording]:
    return lambda: record("fig09_sine_invdz").with_design(name, **changes)


def _tuned_sigmoid() -> Recording:
    rec = record("fig09_sine_invdz")
    eps = rec.design.nominal.eps
    return rec.with_design(
        "fig09_inputs_sigmoid_tuned", compensation="sigmoid", K_sig=tune_K_sig(eps, 5000.0)
    )


# name -> (recording factory, whether the torque limit must be hit)
MATRIX: dict[str, tuple[Callable[[], Recording], bool]] = {
    # recorded closed loops of the reproduction cases
    "fig09_sine_invdz": (lambda: record("fig09_sine_invdz"), False),
    "fig10_disturbance_ltc": (lambda: record("fig10_disturbance_ltc"), False),
    "fig13_sine_invdz_bench": (lambda: record("fig13_sine_invdz_bench"), False),
    "fig13_bench_ff_100Hz_saturated": (
        lambda: record("fig13_sine_invdz_bench", f_pd_Hz=100.0),
        True,
    ),
    "fig15_disturbance_ltc_bench": (lambda: record("fig15_disturbance_ltc_bench"), False),
    "fig17_sine_sigmoid_tuned_bench": (lambda: record("fig17_sine_sigmoid_tuned_bench"), False),
    "fig17_sine_sigmoid_paper_bench": (lambda: record("fig17_sine_sigmoid_paper_bench"), False),
    # variants of the design on recorded inputs
    "fig09_inputs_delay_aligned": (_fig09("fig09_inputs_delay_aligned", delay=True), False),
    "fig09_inputs_T_max_1.5": (_fig09("fig09_inputs_T_max_1.5", T_max=1.5), True),
    "fig09_inputs_delay_T_max_1.5": (
        _fig09("fig09_inputs_delay_T_max_1.5", delay=True, T_max=1.5),
        True,
    ),
    "fig09_inputs_sigmoid_tuned": (_tuned_sigmoid, False),
    "fig09_inputs_ff_off": (_fig09("fig09_inputs_ff_off", feedforward=False), False),
    "fig09_inputs_fb_off": (_fig09("fig09_inputs_fb_off", feedback=False), False),
    "fig09_inputs_ltc_unmatched_unwarped": (
        _fig09("fig09_inputs_ltc_unmatched", mode="ltc", ldob_match=False, prewarp_above_Hz=None),
        False,
    ),
    "fig13_inputs_backward_difference": (
        lambda: record("fig13_sine_invdz_bench").with_design(
            "fig13_backward", velocity=VelocityEstimator("backward")
        ),
        False,
    ),
    "fig09_nan_omega_M": (_nan_inputs, False),
}


def max_differences(c: PythonRun, py: PythonRun) -> dict[str, float]:
    """max |C - Python| per signal over every sample (NaN where both are NaN counts as 0)."""

    def diff(a: np.ndarray, b: np.ndarray) -> float:
        same = (a == b) | (np.isnan(a) & np.isnan(b))
        return 0.0 if same.all() else float(np.nanmax(np.where(same, 0.0, np.abs(a - b))))

    out = {"T_M": diff(c.T_M, py.T_M)}
    out.update({name: diff(c.state[:, OUT[name]], py.state[:, OUT[name]]) for name in SIGNALS})
    out["state"] = diff(c.state, py.state)
    if py.velocity_state is not None:
        assert c.velocity_state is not None and c.omega_hat is not None
        out["omega_hat"] = diff(c.omega_hat, py.omega_hat)
        out["velocity_state"] = diff(c.velocity_state, py.velocity_state)
    return out


@pytest.mark.parametrize("case", list(MATRIX))
def test_c_controller_equals_python_bit_for_bit(c_controller, case: str) -> None:
    make, saturates = MATRIX[case]
    rec = make()
    py = python_run(rec)
    c = c_controller(rec.design).run(rec)
    diffs = max_differences(c, py)
    assert all(v == 0.0 for v in diffs.values()), f"{rec.name}: max |C - Python| {diffs}"
    # The paths the case is there for were taken.
    at_limit = int(np.count_nonzero(np.abs(py.T_M) == rec.design.T_max))
    assert (at_limit >= MIN_AT_LIMIT) == saturates, f"{rec.name}: {at_limit} samples at T_max"
    if np.isnan(py.T_M).any():
        assert case == "fig09_nan_omega_M" and np.isnan(py.T_M[1500:]).all()
    else:
        assert np.all(np.isfinite(py.state))


# --------------------------------------------------------------------------- the source


def test_compiled_coefficients_are_the_design_vector_bit_for_bit(c_controller) -> None:
    """The emitted literals (HUGE_VAL for the absent limits) read back as ControllerDesign.coef."""
    rec = record("fig17_sine_sigmoid_tuned_bench")
    for design in (rec.design, rec.design.replace(T_max=math.inf, mode="ltc", delay=False)):
        c = c_controller(design)
        np.testing.assert_array_equal(c.array(c.ctrl.c), design.coef)
        np.testing.assert_array_equal(
            c.array(c.ctrl.velocity), design.velocity.coefficients(design.dt)
        )
        c.run(rec)  # leaves a non-zero state; reset must clear it all
        c.lib.twoinertia_controller_reset(c.state)
        np.testing.assert_array_equal(c.array(c.state.s), np.zeros(STATE.size))
        np.testing.assert_array_equal(c.array(c.state.velocity), np.zeros(len(c.state.velocity)))


def test_header_layout_constants_are_the_python_layouts() -> None:
    header = controller_c_sources(ControllerDesign())[CONTROLLER_HEADER]
    defines = dict(re.findall(r"#define TWOINERTIA_CONTROLLER_(\w+) (\d+)\b", header))
    for prefix, layout in (("COEF_", COEF), ("STATE_", STATE)):
        for name in layout.names:
            assert int(defines[prefix + name.upper()]) == layout.offset(name), name
    assert int(defines["N_COEF"]) == COEF.size and int(defines["N_STATE"]) == STATE.size
    assert int(defines["HAS_ESTIMATOR"]) == 1


def test_ideal_velocity_design_has_no_angle_entry_point(c_controller) -> None:
    design = record("fig09_sine_invdz").design
    assert design.velocity.method == "ideal"
    header = controller_c_sources(design)[CONTROLLER_HEADER]
    assert "#define TWOINERTIA_CONTROLLER_HAS_ESTIMATOR 0" in header
    lib = c_controller(design).lib
    assert not hasattr(lib, "twoinertia_controller_step_angles")
    assert hasattr(lib, "twoinertia_controller_step")


def test_header_documents_the_design_units_and_timing() -> None:
    design = ControllerDesign(compensation="sigmoid", mode="ltc", T_max=5.0, delay=True)
    header = controller_c_sources(design)[CONTROLLER_HEADER]
    assert f"K_sig = {design.K_sig!r} rad" in header and "T_max = 5.0 N m" in header
    assert "LTC: load-side torque control" in header
    assert "aligned for one sample" in header and f"dt = {design.dt!r} s" in header
    assert "[t_k, t_{k+1})" in header and "[rad/s]" in header and "[N m]" in header


def test_a_controller_block_the_template_does_not_implement_is_refused(monkeypatch) -> None:
    monkeypatch.setattr(controller_c, "PORTED_STATE", controller_c.PORTED_STATE[:-1])
    with pytest.raises(ParameterError, match="port the new blocks"):
        controller_c_sources(ControllerDesign())


def test_bad_input_and_unwritable_output(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="ControllerDesign"):
        controller_c_sources("design")  # type: ignore[arg-type]
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    with pytest.raises(ParameterError, match="cannot write the C sources"):
        write_controller_c(ControllerDesign(), blocker / "c")
