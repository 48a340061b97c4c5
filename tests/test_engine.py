"""Tests of `twoinertia.engine.simulate_plant`: controller paths, inputs, errors, sensors."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from conftest import (
    BENCH_A,
    BENCH_A_KI,
    BENCH_A_KP,
    DT,
    TABLE_I,
    bench_a_omega_ref,
    bench_a_pi,
)
from twoinertia.design import design_controller
from twoinertia.engine import (
    OMEGA_LIMIT,
    LinearController,
    LoadServo,
    Measurement,
    TorqueInput,
    Trace,
    VelocityPI,
    plant_iosystem,
    plant_x0,
    simulate,
    simulate_plant,
)
from twoinertia.errors import SimulationError
from twoinertia.params import ParameterError, PlantParams
from twoinertia.sensors import SensorConfig, quantize
from twoinertia.supervisor import Supervisor

P = TABLE_I
N = 1000
W_REF = 10.0 * np.sin(2.0 * np.pi * 2.0 * np.arange(N) * DT)
SIGNALS = ("theta_M", "theta_L", "omega_M", "omega_L", "T_s", "T_M", "T_Lm", "d_L")


pi_controller = bench_a_pi


class Recorder:
    """Controller wrapper that records the measurements it is given."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.y: list[tuple[float, ...]] = []
        self.t: list[float] = []

    def __call__(self, k: int, t: float, y: Measurement) -> float:
        assert isinstance(y, Measurement)
        self.y.append(tuple(y))
        self.t.append(t)
        return self.inner(k, t, y)

    def array(self) -> np.ndarray:
        return np.array(self.y)


def assert_same_trace(a: Trace, b: Trace) -> None:
    for name in ("t", *SIGNALS):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.events == b.events


# --------------------------------------------------------------------------- controller paths


@pytest.mark.parametrize(
    "sensors",
    [
        None,
        SensorConfig(encoder_bits=14, velocity="backward"),
        SensorConfig(encoder_bits=16, velocity="pseudo", velocity_cutoff_Hz=300.0),
    ],
    ids=["ideal", "backward", "pseudo"],
)
def test_callable_and_compiled_velocity_pi_give_identical_traces(sensors) -> None:
    compiled = simulate_plant(P, VelocityPI(0.2, 2.0, W_REF), N * DT, sensors=sensors)
    python = simulate_plant(P, pi_controller(W_REF), N * DT, sensors=sensors)
    assert_same_trace(compiled, python)
    assert compiled.events >= 2


def test_velocity_pi_reference_as_float_array_callable_agree() -> None:
    w = 3.0
    a = simulate_plant(P, VelocityPI(0.2, 2.0, w), N * DT)
    b = simulate_plant(P, VelocityPI(0.2, 2.0, np.full(N, w)), N * DT)
    c = simulate_plant(P, VelocityPI(0.2, 2.0, lambda t: w), N * DT)
    assert_same_trace(a, b)
    assert_same_trace(a, c)
    assert np.max(np.abs(a.omega_M)) > 1.0


def test_torque_input_equals_callable_returning_the_same_torque() -> None:
    rng = np.random.default_rng(3)
    T_M = 0.05 * rng.standard_normal(N)
    a = simulate_plant(P, TorqueInput(T_M), N * DT)
    b = simulate_plant(P, lambda k, t, y: T_M[k], N * DT)
    assert_same_trace(a, b)
    np.testing.assert_array_equal(a.T_M, T_M)


def test_controller_is_called_at_the_sample_instants() -> None:
    rec = Recorder(lambda k, t, y: 0.01)
    tr = simulate_plant(P, rec, 0.05)
    np.testing.assert_allclose(rec.t, np.arange(100) * DT, rtol=0, atol=1e-15)
    np.testing.assert_allclose(tr.t, rec.t, rtol=0, atol=1e-15)
    # Ideal sensors: the controller sees the logged true state.
    y = rec.array()
    for i, name in enumerate(("theta_M", "theta_L", "omega_M", "omega_L")):
        np.testing.assert_array_equal(y[:, i], getattr(tr, name))


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_controller_output_names_step_and_time(bad: float) -> None:
    def ctrl(k, t, y):
        return bad if k == 7 else 0.01

    with pytest.raises(SimulationError, match=r"step 7\b.*t = 0\.0035 s"):
        simulate_plant(P, ctrl, 0.01)


@pytest.mark.parametrize("bad", ["abc", None, [0.1, 0.2], 1 + 1j, np.array([0.1, 0.2])])
def test_non_numeric_controller_output_is_a_clear_error(bad: object) -> None:
    def ctrl(k, t, y):
        return bad if k == 3 else 0.0

    with pytest.raises(SimulationError, match=r"step 3\b.*not a number"):
        simulate_plant(P, ctrl, 0.01)


def test_numeric_string_controller_output_is_rejected() -> None:
    with pytest.raises(SimulationError, match="step 0"):
        simulate_plant(P, lambda k, t, y: "0.1", 0.01)


@pytest.mark.parametrize("good", [0, 0.01, np.float64(0.01), np.float32(0.01), np.int64(0)])
def test_numeric_controller_outputs_are_accepted(good: object) -> None:
    tr = simulate_plant(P, lambda k, t, y: good, 0.01)
    np.testing.assert_array_equal(tr.T_M, float(good))


def test_bool_controller_output_is_rejected() -> None:
    with pytest.raises(SimulationError, match="step 0"):
        simulate_plant(P, lambda k, t, y: True, 0.01)


@pytest.mark.parametrize(
    "make",
    [
        lambda: simulate_plant(P, lambda k, t, y: 0.0, 0.01, T_Lm="0.1"),
        lambda: simulate_plant(P, lambda k, t, y: 0.0, 0.01, d_L=True),
        lambda: simulate_plant(P, TorqueInput("0.2"), 0.01),
        lambda: simulate_plant(P, VelocityPI(0.2, 2.0, "5"), 0.01),
        lambda: simulate_plant(P, lambda k, t, y: 0.0, 0.01, T_Lm=lambda t: "0.1"),
    ],
    ids=["T_Lm-str", "d_L-bool", "TorqueInput-str", "omega_ref-str", "callable-str"],
)
def test_non_numeric_input_signals_are_rejected(make) -> None:
    with pytest.raises(ParameterError):
        make()


def test_diverging_compiled_loop_raises_naming_the_step() -> None:
    # Positive feedback of 10 N m s/rad on a 1e-3 kg m^2 inertia: e-folding in 0.1 ms.
    with pytest.raises(SimulationError, match=r"VelocityPI.*step \d+ \(t = "):
        simulate_plant(P, VelocityPI(-10.0, 0.0, 1.0), 2.0)


_DIVERGED = r"diverged over step (\d+) \(t = ([\d.e-]+) to [\d.e-]+ s\): omega_M = \S+ rad/s"


@pytest.mark.parametrize("compiled", [True, False])
def test_divergence_stops_at_the_first_step_beyond_the_bounds(compiled: bool) -> None:
    """The named step ``k`` is the first whose end state ``x(t_{k+1})`` leaves
    ``|omega| <= OMEGA_LIMIT``: a run of ``k`` samples stays inside, one of ``k + 1`` stops."""
    # Positive velocity feedback of 1 N m s/rad: e-folding in about 1 ms.
    ctrl = VelocityPI(-1.0, 0.0, 1.0) if compiled else (lambda k, t, y: -(1.0 - y.omega_M))
    with pytest.raises(SimulationError, match=_DIVERGED) as info:
        simulate_plant(P, ctrl, 2.0)
    k_s, t_s = re.search(_DIVERGED, str(info.value)).groups()  # type: ignore[union-attr]
    k = int(k_s)
    assert float(t_s) == pytest.approx(k * DT)
    assert 0 < k < 200  # stopped early: a double would overflow only after ~1e4 steps
    inside = simulate_plant(P, ctrl, k * DT)
    assert np.all(np.abs(inside.omega_M) <= OMEGA_LIMIT)
    with pytest.raises(SimulationError, match=f"step {k} "):
        simulate_plant(P, ctrl, (k + 1) * DT)


def test_an_unstable_fig7_design_stops_with_the_step_time_and_signal() -> None:
    """A forced design with the torque loop faster than the velocity loop (which
    `design_controller` refuses without ``force``): the supervisor stops the drive, or,
    disabled, the divergence guard stops the run; both name the step and the time."""
    with pytest.warns(RuntimeWarning, match="torque PI"):
        bad = design_controller(P, f_vel_Hz=50.0, f_torque_Hz=150.0, force=True)
    linear = P.replace(eps=0.0)
    with pytest.raises(SimulationError, match=r"step \d+ \(t = [\d.e-]+ "):
        simulate(linear, bad, 1.0, 2.0, servo=LoadServo())
    bare = bad.replace(supervisor=Supervisor(enabled=False))
    with pytest.raises(SimulationError, match=f"JointTorqueControl {_DIVERGED}"):
        simulate(linear, bare, 1.0, 2.0, servo=LoadServo())


@pytest.mark.parametrize("duration", [0.00123, 1.00025 + 1e-4, 1e-4])
def test_duration_not_a_multiple_of_dt_is_rejected(duration: float) -> None:
    with pytest.raises(ParameterError, match="duration"):
        simulate_plant(P, lambda k, t, y: 0.0, duration)


@pytest.mark.parametrize("duration", [0.0, -1.0, math.nan])
def test_non_positive_duration_is_rejected(duration: float) -> None:
    with pytest.raises(ParameterError, match="duration"):
        simulate_plant(P, lambda k, t, y: 0.0, duration)


def test_duration_with_rounding_noise_is_accepted() -> None:
    tr = simulate_plant(P, lambda k, t, y: 0.0, 0.1 + 0.2, dt=1e-3)  # 0.30000000000000004
    assert tr.t.size == 300


def test_params_and_controller_types_are_checked() -> None:
    with pytest.raises(ParameterError, match="PlantParams"):
        simulate_plant({"K": 99.0}, lambda k, t, y: 0.0, 0.01)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="controller"):
        simulate_plant(P, 0.5, 0.01)


# --------------------------------------------------------------------------- load-side inputs


@pytest.mark.parametrize("name", ["T_Lm", "d_L"])
def test_constant_load_input_as_float_array_callable_give_same_trace(name: str) -> None:
    value = 0.03
    runs = [
        simulate_plant(P, VelocityPI(0.2, 2.0, W_REF), N * DT, **{name: v})
        for v in (value, np.full(N, value), lambda t: value)
    ]
    assert_same_trace(runs[0], runs[1])
    assert_same_trace(runs[0], runs[2])
    np.testing.assert_array_equal(getattr(runs[0], name), np.full(N, value))
    # The input acts on the plant: the trace differs from the unloaded run.
    free = simulate_plant(P, VelocityPI(0.2, 2.0, W_REF), N * DT)
    assert np.max(np.abs(runs[0].omega_L - free.omega_L)) > 1e-3


def test_time_varying_load_inputs_as_array_and_callable_agree() -> None:
    def f(t):
        return 0.05 * np.sin(2.0 * np.pi * 5.0 * t)

    t = np.arange(N) * DT
    a = simulate_plant(P, pi_controller(W_REF), N * DT, T_Lm=f, d_L=lambda t: 0.5 * f(t))
    b = simulate_plant(P, pi_controller(W_REF), N * DT, T_Lm=f(t), d_L=0.5 * f(t))
    assert_same_trace(a, b)
    np.testing.assert_array_equal(a.T_Lm, f(t))


@pytest.mark.parametrize("name", ["T_Lm", "d_L"])
@pytest.mark.parametrize("shape", [(N - 1,), (N + 1,), (N, 1), (1,)])
def test_wrong_length_load_arrays_are_rejected(name: str, shape: tuple[int, ...]) -> None:
    with pytest.raises(ParameterError, match=rf"{name}.*{N}"):
        simulate_plant(P, lambda k, t, y: 0.0, N * DT, **{name: np.zeros(shape)})


def test_non_finite_load_input_names_the_step() -> None:
    d_L = np.zeros(N)
    d_L[12] = math.nan
    with pytest.raises(ParameterError, match=r"d_L.*step 12"):
        simulate_plant(P, lambda k, t, y: 0.0, N * DT, d_L=d_L)


def test_wrong_length_reference_of_a_builtin_is_rejected() -> None:
    with pytest.raises(ParameterError, match="omega_ref"):
        simulate_plant(P, VelocityPI(0.2, 2.0, np.zeros(N - 1)), N * DT)
    with pytest.raises(ParameterError, match="T_M"):
        simulate_plant(P, TorqueInput(np.zeros(N + 1)), N * DT)


# --------------------------------------------------------------------------- sensors


def test_encoder_quantization_is_what_the_controller_sees() -> None:
    bits = 12
    q = 2.0 * math.pi / 2**bits
    rec = Recorder(pi_controller(W_REF))
    tr = simulate_plant(P, rec, N * DT, sensors=SensorConfig(encoder_bits=bits))
    y = rec.array()
    for i, name in enumerate(("theta_M", "theta_L")):
        true = getattr(tr, name)
        counts = y[:, i] / q
        np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-9)
        assert np.all(np.abs(y[:, i] - true) <= 0.5 * q * (1 + 1e-12))
        np.testing.assert_array_equal(y[:, i], [quantize(v, q) for v in true])
        # Visible: the error spans most of the half count, and the seen angle
        # stays put over samples where the true one moves.
        assert np.max(np.abs(y[:, i] - true)) > 0.4 * q
        stuck = (np.diff(y[:, i]) == 0.0) & (np.diff(true) != 0.0)
        assert np.count_nonzero(stuck) > 50
    # Velocities stay ideal by default.
    np.testing.assert_array_equal(y[:, 2], tr.omega_M)


def test_backward_difference_velocity_is_diff_of_quantized_angles() -> None:
    bits = 16
    q = 2.0 * math.pi / 2**bits
    rec = Recorder(pi_controller(W_REF))
    sensors = SensorConfig(encoder_bits=bits, velocity="backward")
    tr = simulate_plant(P, rec, N * DT, sensors=sensors)
    y = rec.array()
    for i_th, i_w, name in ((0, 2, "theta_M"), (1, 3, "theta_L")):
        np.testing.assert_array_equal(y[:, i_th], [quantize(v, q) for v in getattr(tr, name)])
        assert y[0, i_w] == 0.0  # starts at rest on the first sample
        np.testing.assert_allclose(y[1:, i_w], np.diff(y[:, i_th]) / DT, rtol=1e-15, atol=0.0)
    # The loop runs on the estimate, not on the truth.
    assert np.max(np.abs(y[:, 2] - tr.omega_M)) > 0.1


@pytest.mark.parametrize("bits", [None, 20, 14])
def test_pseudo_velocity_converges_to_a_constant_true_speed(bits: int | None) -> None:
    """Undamped, in the gap, no torque: both sides spin at exactly w.

    Pseudo-differential H(z) = 2/(2 tau + dt) (1 - z^-1)/(1 - a z^-1),
    a = (2 tau - dt)/(2 tau + dt): the ramp's slope is reproduced once the
    start transient a^k has decayed; quantization noise (at most q/2 per
    sample) passes with gain ||h||_1 = 4/(2 tau + dt), so the error is bounded
    by 2 q/(2 tau + dt).
    """
    p = PlantParams(D_M=0.0, D_L=0.0)
    w = 7.3
    f_c = 500.0
    tau = 1.0 / (2.0 * math.pi * f_c)
    a = (2.0 * tau - DT) / (2.0 * tau + DT)
    q = 0.0 if bits is None else 2.0 * math.pi / 2**bits
    rec = Recorder(lambda k, t, y: 0.0)
    sensors = SensorConfig(encoder_bits=bits, velocity="pseudo", velocity_cutoff_Hz=f_c)
    tr = simulate_plant(p, rec, 0.1, x0=(0.0, 0.0, w, w), sensors=sensors)
    np.testing.assert_array_equal(tr.omega_M, w)
    y = rec.array()
    assert y[0, 2] == 0.0  # starts at rest
    k0 = 40  # a^40 < 1e-30
    assert abs(a) ** k0 < 1e-30
    # Rounding of theta ~ 0.7 rad over dt: ~1e-13 rad/s; allow 1e-9 relative.
    bound = 2.0 * q / (2.0 * tau + DT) + 1e-9 * w
    for i in (2, 3):
        assert np.max(np.abs(y[k0:, i] - w)) <= bound


# --------------------------------------------------------------------------- python-control bridge


def _bench_a_pi_tf():
    """BENCH-A's C(z) = K_p + K_i dt / (z - 1) on omega_M, built with python-control."""
    import control

    return control.tf([BENCH_A_KP, BENCH_A_KI * DT - BENCH_A_KP], [1.0, -1.0], DT)


def test_python_control_controller_runs_compiled_and_equals_velocity_pi() -> None:
    """The same C(z) as a TransferFunction, a StateSpace and VelocityPI give the same run.

    Reference: VelocityPI (the forward-rectangular PI of BENCH-A). The realisations
    differ, so agreement is to rounding, not bit for bit.
    """
    import control

    w = bench_a_omega_ref(N)
    ref = simulate_plant(BENCH_A, VelocityPI(BENCH_A_KP, BENCH_A_KI, w), N * DT)
    tf = _bench_a_pi_tf()
    for sys_ in (tf, control.ss(tf)):
        tr = simulate_plant(BENCH_A, LinearController(sys_, reference=w), N * DT)
        np.testing.assert_allclose(tr.T_M, ref.T_M, rtol=0, atol=1e-10 * np.max(np.abs(ref.T_M)))
        np.testing.assert_allclose(tr.T_s, ref.T_s, rtol=0, atol=1e-10 * np.max(np.abs(ref.T_s)))


def test_python_control_system_passed_directly_regulates_to_zero() -> None:
    """simulate_plant accepts the system itself (reference 0): a moving start is braked."""
    tr = simulate_plant(TABLE_I, _bench_a_pi_tf(), 2000 * DT, x0=(0.0, 0.0, 5.0, 5.0))
    assert abs(tr.omega_M[-1]) < 0.05 * 5.0
    assert np.all(np.isfinite(tr.T_M))


def test_named_inputs_select_the_measurement() -> None:
    """A position P controller on theta_L (input named theta_L) holds the load at 0.1 rad."""
    import control

    K = control.ss([], [], [], [[2.0]], DT, inputs=["theta_L"], outputs=["T_M"])
    tr = simulate_plant(TABLE_I.replace(eps=0.0), LinearController(K, reference=0.1), 4000 * DT)
    # Type-0 loop: steady error e = D_total w / K_P is zero at rest; settles near 0.1 rad.
    assert abs(tr.theta_L[-1] - 0.1) < 5e-3


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda c: c.tf([1.0], [1.0, 1.0]), "continuous-time"),
        (lambda c: c.tf([1.0], [1.0, -0.5], 1e-3), "dt = 0.001"),
        (lambda c: c.ss([], [], [], [[1.0], [2.0]], DT), "2 outputs"),
        (
            lambda c: c.frd([1.0, 2.0], [1.0, 10.0]),
            "FrequencyResponseData",
        ),
        (
            lambda c: c.ss([], [], [], [[1.0, 1.0]], DT, inputs=["a", "b"]),
            "named after the measurements",
        ),
    ],
    ids=["continuous", "wrong-dt", "two-outputs", "frd", "unnamed-mimo"],
)
def test_unusable_python_control_objects_get_a_clear_error(make, match: str) -> None:
    import control

    with pytest.raises(ParameterError, match=match):
        simulate_plant(TABLE_I, make(control), 100 * DT)


def test_plant_as_nonlinear_iosystem_equals_the_engine() -> None:
    """control.interconnect(plant_iosystem, C(z), e = r - omega_M) reproduces BENCH-A.

    Reference: simulate_plant with VelocityPI; python-control steps the same
    plant_advance kernel through its own interconnection code.
    """
    import control

    n = 400
    w = bench_a_omega_ref(n)
    ref = simulate_plant(BENCH_A, VelocityPI(BENCH_A_KP, BENCH_A_KI, w), n * DT)
    plant = plant_iosystem(BENCH_A, DT)
    pi = _bench_a_pi_tf()
    C = control.tf(pi.num, pi.den, DT, inputs="e", outputs="T_M", name="C")
    err = control.summing_junction(inputs=["r", "-omega_M"], output="e", dt=DT, name="err")
    loop = control.interconnect(
        [plant, C, err],
        inplist=["r", "plant.T_ext"],
        inputs=["r", "T_ext"],
        outlist=["plant.T_s", "C.T_M"],
        outputs=["T_s", "T_M"],
        dt=DT,
        check_unused=False,
    )
    x0 = np.concatenate([plant_x0(BENCH_A), np.zeros(loop.nstates - 5)])
    res = control.input_output_response(loop, np.arange(n) * DT, np.vstack([w, np.zeros(n)]), X0=x0)
    T_s = np.asarray(res.outputs)[0]
    np.testing.assert_allclose(T_s, ref.T_s, rtol=0, atol=1e-10 * np.max(np.abs(ref.T_s)))


def test_trace_from_log_sets_the_fields_the_dataclass_constructor_sets() -> None:
    # Reference: the dataclass's own __init__ with the log's rows as its columns.
    log = np.arange(8 * 5, dtype=float).reshape(8, 5)
    extra = {"x": np.ones(5)}
    fast = Trace.from_log(log, 0.5, 3, extra)
    cols = dict(zip(("theta_M", "theta_L", "omega_M", "omega_L", "T_s", "T_M", "T_Lm", "d_L"),
                    log, strict=True))  # fmt: skip
    slow = Trace(t=np.arange(5) * 0.5, dt=0.5, events=3, extra=extra, **cols)
    assert vars(fast).keys() == vars(slow).keys() == {f.name for f in dataclasses.fields(Trace)}
    for name in vars(slow):
        a, b = getattr(fast, name), getattr(slow, name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b)
        else:
            assert a == b
    assert Trace.from_log(log, 0.5, 0).extra == {}
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.dt = 1.0  # type: ignore[misc]
