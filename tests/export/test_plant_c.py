"""The generated C plant (`twoinertia.export.plant_c`) against the Python engine.

Reference: the compiled Python plant (`twoinertia.plant.plant_advance`, through
`simulate_plant` where a whole run is compared), itself validated against
scipy's event-located solve_ivp and the exact ZOH map in tests/test_plant.py.
Both are exact propagations over the same tables, so they must agree to
rounding: 1e-12 relative (BENCH-A's figure of merit, max |C - Python| /
max |Python| per signal), over a matrix of plants: BENCH-A (Table I), damped
contact started in contact, a stiff plant that needs substeps, the linear
plant, and a tiny gap crossed many times per period under strong random
torques (the event counts per period must be equal too).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from conftest import BENCH_A, BENCH_A_KI, BENCH_A_KP, BENCH_A_N, DT, bench_a_omega_ref
from twoinertia.engine import TorqueInput, Trace, VelocityPI, simulate_plant
from twoinertia.export.plant_c import PLANT_HEADER, PLANT_SOURCE, write_plant_c
from twoinertia.params import PlantParams
from twoinertia.plant import initial_state, joint_torque, plant_advance, plant_table, plant_tables

RTOL_C = 1e-12  # the requirement: C == Python within 1e-12 relative
STATE = ("theta_M", "theta_L", "omega_M", "omega_L", "T_s")


def relerr(x: np.ndarray, ref: np.ndarray) -> float:
    """max |x - ref| / max |ref| (BENCH-A's figure of merit)."""
    return float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))


class CPlant:
    """The generated plant compiled and loaded through cffi."""

    def __init__(self, ffi: Any, lib: Any) -> None:
        self.ffi, self.lib = ffi, lib
        self.coef = ffi.new("twoinertia_plant_coef *")
        self.state = ffi.new("twoinertia_plant_state *")
        lib.twoinertia_plant_init(self.coef)

    def reset(self, x0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)) -> int:
        return int(self.lib.twoinertia_plant_reset(self.coef, self.state, *x0))

    def step(self, T_M: float, T_ext: float = 0.0) -> int:
        return int(self.lib.twoinertia_plant_step(self.coef, self.state, T_M, T_ext))

    def output(self) -> np.ndarray:
        y = self.ffi.new("double[5]")
        self.lib.twoinertia_plant_output(self.coef, self.state, y)
        return np.array(list(y))

    def run(
        self, T_M: np.ndarray, T_ext: np.ndarray, x0: tuple[float, float, float, float] | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rows y(t_k) = [theta_M, theta_L, omega_M, omega_L, T_s] and events per period."""
        assert self.reset(x0 or (0.0, 0.0, 0.0, 0.0)) == 0
        y = np.empty((T_M.size, 5))
        counts = np.empty(T_M.size, dtype=int)
        for k in range(T_M.size):
            y[k] = self.output()
            counts[k] = self.step(float(T_M[k]), float(T_ext[k]))
            assert counts[k] >= 0, f"C step {k} returned error {counts[k]}"
        return y, counts


@pytest.fixture
def c_plant(tmp_path: Path, load_c):
    def make(params: PlantParams, dt: float = DT) -> CPlant:
        write_plant_c(params, tmp_path, dt)
        return CPlant(*load_c(tmp_path, PLANT_HEADER, [PLANT_SOURCE]))

    return make


def trace_rows(tr: Trace) -> np.ndarray:
    return np.column_stack([getattr(tr, name) for name in STATE])


def python_per_period(
    params: PlantParams, T_M: np.ndarray, T_ext: np.ndarray, x0=None, dt: float = DT
) -> tuple[np.ndarray, np.ndarray]:
    """The Python kernel period by period: rows as `CPlant.run` and its event counts."""
    tab = plant_table(params, dt)
    xs = initial_state(params, x0)
    y = np.empty((T_M.size, 5))
    counts = np.empty(T_M.size, dtype=int)
    for k in range(T_M.size):
        y[k, :4] = xs[:4]
        y[k, 4] = joint_torque(tab, xs)
        counts[k] = plant_advance(tab, xs, float(T_M[k]), float(T_ext[k]))
    return y, counts


def assert_rows_equal(y_c: np.ndarray, y_py: np.ndarray) -> None:
    for i, name in enumerate(STATE):
        if np.max(np.abs(y_py[:, i])) == 0.0:
            np.testing.assert_array_equal(y_c[:, i], 0.0, err_msg=name)
        else:
            assert relerr(y_c[:, i], y_py[:, i]) <= RTOL_C, name


# --------------------------------------------------------------------------- tables


@pytest.mark.parametrize(
    "params",
    [BENCH_A, BENCH_A.replace(c_contact=0.02), PlantParams(eps=0.0, K=1.0e4, J_L=2e-3)],
    ids=["bench-a", "damped", "linear-substeps"],
)
def test_compiled_tables_equal_the_python_tables_bit_for_bit(c_plant, params) -> None:
    """The emitted literals round-trip: every constant the C code reads is the Python double."""
    c = c_plant(params)
    t = plant_tables(params, DT)
    ffi, coef = c.ffi, c.coef
    for name in ("Phi", "M", "G", "Gd", "G_end", "Gd_end"):
        arr = getattr(t, name)
        got = np.frombuffer(ffi.buffer(getattr(coef, name)), dtype=np.float64).reshape(arr.shape)
        np.testing.assert_array_equal(got, arr, err_msg=name)
    for name in ("next_location", "mode", "n_guards"):
        arr = getattr(t, name)
        got = np.frombuffer(ffi.buffer(getattr(coef, name)), dtype=np.intc).reshape(arr.shape)
        np.testing.assert_array_equal(got, arr, err_msg=name)
    for name in ("eps", "K", "c_contact", "h", "n_sub", "dt"):
        assert getattr(coef, name) == getattr(t, name), name
    assert coef.linear == int(t.linear) and coef.n_terms == t.taylor_order + 1


# --------------------------------------------------------------------------- runs


def test_bench_a_c_plant_equals_python_engine(c_plant) -> None:
    """BENCH-A: the C plant driven by the T_M the Python run recorded gives the same samples."""
    w_ref = bench_a_omega_ref()
    tr = simulate_plant(BENCH_A, VelocityPI(BENCH_A_KP, BENCH_A_KI, w_ref), BENCH_A_N * DT)
    y_c, counts = c_plant(BENCH_A).run(tr.T_M, np.zeros(BENCH_A_N), None)
    assert_rows_equal(y_c, trace_rows(tr))
    assert counts.sum() == tr.events >= 10


@pytest.mark.parametrize(
    ("params", "x0", "min_sub"),
    [
        pytest.param(
            PlantParams(
                J_M=2.0e-3, J_L=0.7e-3, D_M=5e-3, D_L=2e-2, K=150.0, eps=3e-3, c_contact=0.02
            ),
            (0.01, 0.0, 2.0, 0.0),  # dtheta = 10 mrad > eps: starts in positive contact
            1,
            id="damped-contact",
        ),
        # rho dt ~ 2: the period is split into substeps, with events inside them.
        pytest.param(PlantParams(K=1.0e4, D_M=3e-2, J_L=2e-3), None, 4, id="stiff-substeps"),
        pytest.param(PlantParams(eps=0.0), (0.01, -0.02, 3.0, -1.0), 1, id="linear"),
    ],
)
def test_c_plant_equals_python_engine_with_load_torque(c_plant, params, x0, min_sub) -> None:
    n = 2000
    rng = np.random.default_rng(20240611)
    T_M = 0.2 * rng.standard_normal(n) + 0.3 * np.sin(2.0 * np.pi * 3.0 * np.arange(n) * DT)
    T_ext = 0.05 * rng.standard_normal(n)
    assert plant_tables(params, DT).n_sub >= min_sub
    tr = simulate_plant(params, TorqueInput(T_M), n * DT, T_Lm=T_ext, x0=x0)
    y_c, counts = c_plant(params).run(T_M, T_ext, x0)
    assert_rows_equal(y_c, trace_rows(tr))
    assert counts.sum() == tr.events
    if params.eps > 0.0:
        assert tr.events >= 20


@pytest.mark.parametrize(
    ("K", "per_period", "periods"),
    [(99.0, 2, 100), (3.0e4, 4, 300)],
    ids=["table-I", "stiff-1.2kHz"],
)
def test_many_separations_inside_one_period(c_plant, K: float, per_period: int, periods: int):
    """eps = 1 urad, undamped, strong random torques: the gap is crossed within a period.

    With Table I the shaft leaves and re-enters contact in the same period; the
    stiff shaft (1.2 kHz contact resonance, 8 substeps) rattles through the gap
    four times in one period. The number of located events in every period must
    equal the Python kernel's.
    """
    p = BENCH_A.replace(eps=1e-6, D_M=0.0, D_L=0.0, K=K)
    n = 3000
    rng = np.random.default_rng(99)
    T_M = 2.0 * rng.standard_normal(n)
    T_ext = 2.0 * rng.standard_normal(n)
    x0 = (0.0, 0.0, 5.0, -5.0)
    y_py, counts_py = python_per_period(p, T_M, T_ext, x0)
    y_c, counts_c = c_plant(p).run(T_M, T_ext, x0)
    np.testing.assert_array_equal(counts_c, counts_py)
    assert np.count_nonzero(counts_py >= per_period) >= periods
    assert_rows_equal(y_c, y_py)


# --------------------------------------------------------------------------- API


@pytest.mark.parametrize("c_contact", [0.0, 0.05])
def test_reset_picks_the_python_contact_location(c_plant, c_contact: float) -> None:
    p = BENCH_A.replace(c_contact=c_contact)
    c = c_plant(p)
    cases = [
        (0.0, 0.0, 0.0, 0.0),  # in the gap
        (0.01, 0.0, 0.0, 0.0),  # positive contact, pushing
        (-0.01, 0.0, 0.0, 0.0),  # negative contact
        (0.0061, 0.0, -50.0, 0.0),  # beyond the gap but separating fast (pulls if damped)
        (-0.0061, 0.0, 50.0, 0.0),
    ]
    for x0 in cases:
        assert c.reset(x0) == 0
        assert c.state.location == int(initial_state(p, x0)[4]), x0
        assert c.output()[4] == joint_torque(plant_table(p, DT), initial_state(p, x0))


def test_bad_input_is_refused_and_leaves_the_state_unchanged(c_plant) -> None:
    c = c_plant(BENCH_A)
    err_input, err_state = -2, -3  # TWOINERTIA_PLANT_ERR_INPUT, _ERR_STATE
    assert c.reset((math.nan, 0.0, 0.0, 0.0)) == err_input
    assert c.reset((0.0, 0.0, 1.0, 0.0)) == 0
    before = c.output()
    assert c.step(math.nan) == err_input
    assert c.step(0.0, math.inf) == err_input
    np.testing.assert_array_equal(c.output(), before)
    # A torque that overflows the state: the step reports it and keeps the last state.
    assert c.step(1e308) == err_state
    np.testing.assert_array_equal(c.output(), before)
    assert c.step(0.0) >= 0
