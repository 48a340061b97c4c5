"""Batched closed-loop runs: many Fig. 7 runs with their own parameters in one compiled call.

`run_batch` runs N closed loops (the Fig. 7 controller on the exact plant,
ideal or on the simulated bench) whose plant, nominal model, design settings,
reference and disturbance amplitudes and noise seed differ from run to run.
Each run is one call of the engine's own compiled loop
(`twoinertia.engine._run`) from a compiled loop over the runs, so a batched
run is the single run of `twoinertia.engine.simulate` (or
`twoinertia.bench.run_bench`) bit for bit: the same tables, the same
arithmetic, only the set-up moves out of Python.

Per run the Python side only looks up cached tables (`plant.plant_table`,
`ControllerDesign.coef`, the sensor coefficients) and stacks them, a block
of runs at a time. Inside the compiled call each run writes its log into a
scratch array (reused unless ``keep_traces``), then the metrics of its kind
are computed from it with the kernels of `twoinertia.metrics` (the same
functions `twoinertia.scenarios.base` uses on a `Trace`, so the numbers are
equal to the last bit). Metric kinds (`METRICS`), their windows set by
`MetricSpec`:

* ``sine``: ``rms_error_Nm``, ``max_error_after_reversal_Nm``,
  ``stuck_time_s``, ``peak_motor_torque_Nm``, ``peak_motor_torque_at_reversal_Nm``
  (`twoinertia.scenarios.base.sine_metrics`);
* ``step``: ``rms_error_Nm``, ``overshoot_pct``, ``rise_time_s``,
  ``settling_time_s``, ``transient_rms_error_Nm``, ``residual_vibration_Nm``,
  ``peak_motor_torque_Nm``, of a step whose height is the reference's scale
  (`base.step_metrics`);
* ``disturbance``: ``rms_joint_torque_error_Nm``, ``rms_load_torque_error_Nm``,
  ``final_joint_torque_Nm``, ``final_load_torque_Nm``, ``peak_motor_torque_Nm``
  (`base.disturbance_metrics`).

Status of a run (`STATUS`, the codes of `twoinertia.engine` plus two): ``ok``;
``non_finite_command`` (the controller returned NaN/inf); ``chatter`` (more
contact events than allowed in one period); ``non_finite_state`` (the plant
state overflowed or left the engine's divergence bounds,
`twoinertia.engine.OMEGA_LIMIT` and ``THETA_LIMIT``); ``diverged`` (the joint
torque exceeded ``MetricSpec.diverged_Nm``, 1000 N m by default: an unstable
loop can grow for the whole run within the engine's bounds);
``supervisor_stop`` (the controller's fault supervisor stopped the drive,
`twoinertia.supervisor`: no fault is injected in a batch, so the loop
misbehaved or the plant is outside the supervisor's model; `simulate` raises
for the same run). A run that is not ``ok`` has NaN metrics and the step where it
failed in ``BatchResult.step``.

Where it stops holding: the bench's torque-sensor reading
(``extra['T_s_measured']`` of `run_bench`) is not produced (it is not in the
loop and no metric uses it); all runs of a batch share the duration, the
sampling period, the load servo and the bench configuration.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from twoinertia import metrics as tm
from twoinertia._jit import kernel
from twoinertia.bench import BenchConfig, bench_run
from twoinertia.blocks import PID
from twoinertia.controller import ControllerDesign
from twoinertia.engine import EXTRA, FIG7, N_LOG, LoadServo, Trace, _run, input_array, n_steps
from twoinertia.errors import ParameterError
from twoinertia.faults import N_COEF as FAULT_N_COEF
from twoinertia.faults import N_STATE as FAULT_N_STATE
from twoinertia.params import PlantParams, check_type
from twoinertia.plant import initial_state, plant_table
from twoinertia.sensors import SensorConfig

__all__ = ["METRICS", "STATUS", "BatchResult", "MetricSpec", "Run", "Signal", "run_batch"]

METRICS: dict[str, tuple[str, ...]] = {
    "sine": (
        "rms_error_Nm",
        "max_error_after_reversal_Nm",
        "stuck_time_s",
        "peak_motor_torque_Nm",
        "peak_motor_torque_at_reversal_Nm",
    ),
    "step": (
        "rms_error_Nm",
        "overshoot_pct",
        "rise_time_s",
        "settling_time_s",
        "transient_rms_error_Nm",
        "residual_vibration_Nm",
        "peak_motor_torque_Nm",
    ),
    "disturbance": (
        "rms_joint_torque_error_Nm",
        "rms_load_torque_error_Nm",
        "final_joint_torque_Nm",
        "final_load_torque_Nm",
        "peak_motor_torque_Nm",
    ),
}
"""Metric kind -> the metrics a batch of that kind computes, in column order."""

STATUS = ("ok", "non_finite_command", "chatter", "non_finite_state", "diverged", "supervisor_stop")
"""Status names by code (0-3 are `twoinertia.engine`'s OK, BAD_INPUT, ZENO, BAD_STATE)."""
DIVERGED = 4
SUPERVISOR_STOP = 5
_X_FAULT = EXTRA.index("fault_code")
_KINDS = tuple(METRICS)
_N_METRICS = max(len(v) for v in METRICS.values())
# Layout of the metric parameters handed to the kernel.
(
    _P_REV_W,
    _P_REV_H,
    _P_BAND,
    _P_STUCK_W,
    _P_T_STEP,
    _P_TRANS,
    _P_VIB,
    _P_T_DIST,
    _P_FINAL,
    _P_DIV,
) = range(10)


@dataclass(frozen=True)
class MetricSpec:
    """Which metrics a batch computes and their windows (`twoinertia.scenarios.base`).

    Parameters
    ----------
    kind : {'sine', 'step', 'disturbance'}
        The metric set (`METRICS`).
    reversal_window_s : float
        Window after each reversal of the error peak [s] (sine).
    reversal_half_window_s : float
        Half-width around each reversal of the motor-torque peak [s] (sine).
    stuck_band_Nm : float
        Band around 0 N m counted as stuck [N m] (sine).
    stuck_window_s : float
        Window examined after each reversal for sticking [s] (sine).
    t_step_s : float
        Step time [s] (step).
    transient_window_s : float
        The transient's RMS error is taken over this long after the step [s] (step).
    vibration_delay_s : float
        Residual vibration is the RMS error from ``t_step_s`` plus this on [s] (step).
    t_dist_s : float
        Time of the load disturbance [s] (disturbance).
    final_window_s : float
        Final values are means over the last ``final_window_s`` [s] (disturbance).
    diverged_Nm : float
        A run whose joint torque exceeds this [N m] is recorded as ``diverged``.
    """

    kind: str
    reversal_window_s: float = math.nan
    reversal_half_window_s: float = math.nan
    stuck_band_Nm: float = math.nan
    stuck_window_s: float = math.nan
    t_step_s: float = math.nan
    transient_window_s: float = math.nan
    vibration_delay_s: float = math.nan
    t_dist_s: float = math.nan
    final_window_s: float = math.nan
    diverged_Nm: float = 1e3

    _NEEDS = {
        "sine": ("reversal_window_s", "reversal_half_window_s", "stuck_band_Nm", "stuck_window_s"),
        "step": ("t_step_s", "transient_window_s", "vibration_delay_s"),
        "disturbance": ("t_dist_s", "final_window_s"),
    }

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ParameterError(f"metric kind must be one of {list(_KINDS)}, got {self.kind!r}")
        for name in (*self._NEEDS[self.kind], "diverged_Nm"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ParameterError(
                    f"MetricSpec.{name} must be a finite number >= 0 for {self.kind!r} metrics, "
                    f"got {v!r}"
                )

    @property
    def names(self) -> tuple[str, ...]:
        """The metric names, in column order."""
        return METRICS[self.kind]

    def array(self) -> np.ndarray:
        """The parameters in the kernel's layout."""
        return np.array(
            [
                self.reversal_window_s,
                self.reversal_half_window_s,
                self.stuck_band_Nm,
                self.stuck_window_s,
                self.t_step_s,
                self.transient_window_s,
                self.vibration_delay_s,
                self.t_dist_s,
                self.final_window_s,
                self.diverged_Nm,
            ],
            dtype=float,
        )


class Signal(NamedTuple):
    """An input signal as ``scale * shape`` (the product is what the run applies).

    Runs that share a shape share one array (pass the same object).

    Attributes
    ----------
    shape : ndarray, shape (n,)
        The sampled shape at ``t_k = k dt`` (e.g. a unit sine or a filtered unit step).
    scale : float
        Its amplitude [N m].
    """

    shape: np.ndarray
    scale: float = 1.0

    def values(self) -> np.ndarray:
        """``scale * shape`` [N m]: the signal the run applies."""
        return self.scale * self.shape


@dataclass(frozen=True)
class Run:
    """One run of a batch.

    Parameters
    ----------
    plant : PlantParams
        The true plant.
    design : ControllerDesign
        The controller (its ``nominal`` is the model it is designed on; its
        ``delay`` is the run's computation delay unless the batch runs on the bench).
    T_ref : Signal
        Joint-torque (JTC) or load-side torque (LTC) reference [N m].
    d_L : Signal or None
        Load disturbance [N m]; None for none.
    seed : int
        Seed of the bench's noise (ignored off the bench), as `twoinertia.bench.run_bench`.
    """

    plant: PlantParams
    design: ControllerDesign
    T_ref: Signal
    d_L: Signal | None = None
    seed: int = 0


@dataclass(frozen=True)
class BatchResult:
    """What `run_batch` returns, one entry per run in the order given.

    Attributes
    ----------
    status : ndarray of int8
        Status code (`STATUS`).
    step : ndarray of int64
        The number of samples run (``n`` when ``ok``), or the step where the run failed.
    events : ndarray of int64
        Located contact-mode switches.
    metrics : dict of str to ndarray
        Metric name (`MetricSpec.names`) -> values (NaN where the status is not ``ok``).
    dt : float
        The sampling period [s].
    traces : list of Trace or None
        With ``keep_traces``, each run's trace (``extra`` holds `twoinertia.engine.EXTRA`).
    """

    status: np.ndarray
    step: np.ndarray
    events: np.ndarray
    metrics: dict[str, np.ndarray]
    dt: float
    traces: list[Trace] | None = None

    @property
    def status_names(self) -> list[str]:
        """The status of each run by name."""
        return [STATUS[int(c)] for c in self.status]

    @property
    def t_fail(self) -> np.ndarray:
        """Time where each run failed [s] (NaN where ``ok``)."""
        return np.where(self.status == 0, math.nan, self.step * self.dt)


# --------------------------------------------------------------------------- kernels


@kernel
def _metrics(kind, p, t, log, ref, scale, e, revs, per, tmp, out):
    """The metrics of one run from its log into ``out`` (module docstring)."""
    n = t.shape[0]
    T_s = log[4]
    T_M = log[5]
    d_L = log[7]
    if kind == 0:  # sine
        for k in range(n):
            e[k] = T_s[k] - ref[k]
        out[0] = tm.rms_span(t, e, 0, n)
        m = tm.reversals_into(t, ref, revs)
        tm.peaks_in_windows(t, e, revs, m, 0.0, p[_P_REV_W], per)
        out[1] = tm.finite_max(per, m)
        tm.stuck_in_windows(t, T_s, ref, revs, m, p[_P_BAND], p[_P_STUCK_W], per)
        out[2] = tm.finite_mean(per, m)
        out[3] = tm.peak_span(T_M, 0, n)
        tm.peaks_in_windows(t, T_M, revs, m, p[_P_REV_H], p[_P_REV_H], per)
        out[4] = tm.finite_max(per, m)
    elif kind == 1:  # step of height `scale` from 0
        for k in range(n):
            e[k] = T_s[k] - ref[k]
        out[0] = tm.rms_span(t, e, 0, n)
        t_step = p[_P_T_STEP]
        i0, i1 = tm.window_span(t, t_step - tm.edge_slack(t), t[n - 1])
        if scale != 0.0 and i1 - i0 >= 2:
            tm.step_into(t, T_s, i0, t_step, 0.0, scale, 0.02, 0.1 * (t[n - 1] - t[i0]), tmp)
            out[1] = tmp[1]
            out[2] = tmp[0]
            out[3] = tmp[2]
        else:
            out[1] = math.nan
            out[2] = math.nan
            out[3] = math.nan
        i0, i1 = tm.window_span(t, t_step, t_step + p[_P_TRANS])
        out[4] = tm.rms_span(t, e, i0, i1) if i1 - i0 >= 2 else math.nan
        i0, i1 = tm.window_span(t, t_step + p[_P_VIB], t[n - 1])
        out[5] = tm.rms_span(t, e, i0, i1) if i1 - i0 >= 2 else math.nan
        out[6] = tm.peak_span(T_M, 0, n)
    else:  # disturbance
        i0, i1 = tm.window_span(t, p[_P_T_DIST], t[n - 1])
        f0, f1 = tm.window_span(t, t[n - 1] - p[_P_FINAL], t[n - 1])
        for k in range(n):
            e[k] = T_s[k] - ref[k]
        out[0] = tm.rms_span(t, e, i0, i1) if i1 - i0 >= 2 else math.nan
        out[2] = tm.mean_span(T_s, f0, f1)
        for k in range(n):
            e[k] = T_s[k] - d_L[k]
        out[3] = tm.mean_span(e, f0, f1)
        for k in range(n):
            e[k] = e[k] - ref[k]
        out[1] = tm.rms_span(t, e, i0, i1) if i1 - i0 >= 2 else math.nan
        out[4] = tm.peak_span(T_M, 0, n)


@kernel
def _fill(dst, shapes, idx, scale):
    """``dst = scale * shapes[idx]``, or zeros for ``idx < 0``."""
    if idx < 0:
        for k in range(dst.shape[0]):
            dst[k] = 0.0
    else:
        row = shapes[idx]
        for k in range(dst.shape[0]):
            dst[k] = scale * row[k]


@kernel
def _copy(dst, src):
    for k in range(dst.shape[0]):
        dst[k] = src[k]


class _Shared(NamedTuple):
    """Inputs of `_batch` common to every run of a batch."""

    shapes: np.ndarray  # the distinct reference / disturbance shapes, one row each
    servo_coef: np.ndarray
    servo_s0: np.ndarray
    use_servo: bool
    theta_ref: np.ndarray
    s0: np.ndarray  # fresh controller state
    ss0: np.ndarray  # fresh sensor state
    t: np.ndarray
    kind: int  # index into `_KINDS`
    p: np.ndarray  # metric parameters (`MetricSpec.array`)
    keep: bool  # one log per run (else one reused log)


class _Block(NamedTuple):
    """Per-run inputs of one block of runs (row ``i`` for run ``i``)."""

    tabs: np.ndarray
    x0s: np.ndarray
    scs: np.ndarray
    coefs: np.ndarray
    delays: np.ndarray
    ref_idx: np.ndarray  # row of `_Shared.shapes`
    ref_scale: np.ndarray
    dl_idx: np.ndarray  # row of `_Shared.shapes`, -1 for none
    dl_scale: np.ndarray
    noise: np.ndarray  # the block's distinct motor-torque noise rows
    noise_idx: np.ndarray  # row of ``noise``, -1 for none


class _Scratch(NamedTuple):
    """Work arrays of one run, reused by every run of every block (kernels never allocate)."""

    xs: np.ndarray
    ss: np.ndarray
    y: np.ndarray
    s: np.ndarray
    servo_state: np.ndarray
    ref: np.ndarray
    T_Lm: np.ndarray
    d_L: np.ndarray
    T_add: np.ndarray
    e: np.ndarray
    revs: np.ndarray
    per: np.ndarray
    tmp: np.ndarray
    no_fault: np.ndarray
    fault_state: np.ndarray
    xm: np.ndarray


@kernel
def _batch(c, b, w, logs, extras, status, step, events, out):
    """Every run of a block through `twoinertia.engine._run`, then its metrics.

    ``c`` the `_Shared` inputs, ``b`` the `_Block`, ``w`` the `_Scratch`; the
    outputs are rows of `run_batch`'s arrays.
    """
    n = c.t.shape[0]
    for i in range(b.tabs.shape[0]):
        _copy(w.xs, b.x0s[i])
        _copy(w.ss, c.ss0)
        _copy(w.s, c.s0)
        _copy(w.servo_state, c.servo_s0)
        _fill(w.ref[0], c.shapes, b.ref_idx[i], b.ref_scale[i])
        _fill(w.d_L, c.shapes, b.dl_idx[i], b.dl_scale[i])
        _fill(w.T_add, b.noise, b.noise_idx[i], 1.0)
        li = i if c.keep else 0
        log = logs[li]
        st, k, ev = _run(
            FIG7,
            b.tabs[i],
            w.xs,
            b.scs[i],
            w.ss,
            w.y,
            b.coefs[i],
            w.s,
            w.ref,
            w.T_Lm,
            w.d_L,
            w.T_add,
            c.servo_coef,
            w.servo_state,
            c.use_servo,
            c.theta_ref,
            b.delays[i],
            1.0,
            w.no_fault,
            w.fault_state,
            w.xm,
            log,
            extras[li],
        )
        if st == 0:
            fault_code = extras[li][_X_FAULT]
            for j in range(n):
                if fault_code[j] != 0.0:
                    st = SUPERVISOR_STOP
                    k = j
                    break
        if st == 0:
            T_s = log[4]
            for j in range(n):
                if abs(T_s[j]) > c.p[_P_DIV]:
                    st = DIVERGED
                    k = j
                    break
        status[i] = st
        step[i] = k
        events[i] = ev
        row = out[i]
        if st == 0:
            _metrics(
                c.kind, c.p, c.t, log, w.ref[0], b.ref_scale[i], w.e, w.revs, w.per, w.tmp, row
            )
        else:
            for j in range(row.shape[0]):
                row[j] = math.nan


# --------------------------------------------------------------------------- Python side


def _check_signal(name: str, sig: Any, n: int, checked: dict[int, np.ndarray]) -> Signal:
    if not isinstance(sig, Signal):
        raise ParameterError(f"{name} must be a twoinertia.batch.Signal, got {type(sig).__name__}")
    if id(sig.shape) not in checked:
        a = np.ascontiguousarray(sig.shape, dtype=float)
        if a.shape != (n,) or not np.all(np.isfinite(a)):
            raise ParameterError(
                f"{name}.shape must be {n} finite samples (the run's length), got shape {a.shape}"
            )
        checked[id(sig.shape)] = a
    if not (isinstance(sig.scale, (int, float, np.floating)) and math.isfinite(sig.scale)):
        raise ParameterError(f"{name}.scale must be a finite number [N m], got {sig.scale!r}")
    return sig


def _validate(runs: Sequence[Run], dt: float, n: int) -> dict[int, np.ndarray]:
    shapes: dict[int, np.ndarray] = {}
    for i, r in enumerate(runs):
        if not isinstance(r, Run):
            raise ParameterError(f"runs[{i}] must be a twoinertia.batch.Run, got {type(r)}")
        if not isinstance(r.plant, PlantParams):
            raise ParameterError(f"runs[{i}].plant must be a PlantParams")
        if not isinstance(r.design, ControllerDesign):
            raise ParameterError(f"runs[{i}].design must be a ControllerDesign")
        if not math.isclose(r.design.dt, dt, rel_tol=1e-12):
            raise ParameterError(
                f"runs[{i}].design has dt = {r.design.dt} s, the batch dt = {dt} s; "
                "all runs of a batch share one sampling period"
            )
        _check_signal(f"runs[{i}].T_ref", r.T_ref, n, shapes)
        if r.d_L is not None:
            _check_signal(f"runs[{i}].d_L", r.d_L, n, shapes)
    return shapes


def _block(
    part: Sequence[Run],
    dt: float,
    n: int,
    bench: BenchConfig | None,
    shape_row: dict[int, int],
) -> _Block:
    """The stacked per-run tables of one block of runs (cached tables looked up)."""
    B = len(part)
    ideal_sc = SensorConfig().coefficients(dt)
    b = _Block(
        tabs=np.empty((B, *plant_table(part[0].plant, dt).shape)),
        x0s=np.empty((B, initial_state(part[0].plant).size)),
        scs=np.empty((B, ideal_sc.size)),
        coefs=np.empty((B, part[0].design.coef.size)),
        delays=np.empty(B, dtype=np.bool_),
        ref_idx=np.empty(B, dtype=np.int64),
        ref_scale=np.empty(B),
        dl_idx=np.full(B, -1, dtype=np.int64),
        dl_scale=np.zeros(B),
        noise=np.zeros((1, n)),
        noise_idx=np.full(B, -1, dtype=np.int64),
    )
    noise_rows: list[np.ndarray] = []
    for j, r in enumerate(part):
        b.tabs[j] = plant_table(r.plant, dt)
        b.x0s[j] = initial_state(r.plant)
        if bench is not None:
            br = bench_run(r.design, bench, r.seed, n)
            b.coefs[j] = br.design.coef
            b.scs[j] = br.sensors.coefficients(dt)
            b.delays[j] = br.delay
            if br.T_M_noise is not None:
                b.noise_idx[j] = len(noise_rows)
                noise_rows.append(br.T_M_noise)
        else:
            b.coefs[j] = r.design.coef
            b.scs[j] = ideal_sc
            b.delays[j] = r.design.delay
        b.ref_idx[j] = shape_row[id(r.T_ref.shape)]
        b.ref_scale[j] = r.T_ref.scale
        if r.d_L is not None:
            b.dl_idx[j] = shape_row[id(r.d_L.shape)]
            b.dl_scale[j] = r.d_L.scale
    return b._replace(noise=np.stack(noise_rows)) if noise_rows else b


def run_batch(
    runs: Sequence[Run],
    duration: float,
    metrics: MetricSpec,
    *,
    servo: LoadServo | None = None,
    bench: BenchConfig | None = None,
    keep_traces: bool = False,
    block: int = 256,
) -> BatchResult:
    """Run every run of ``runs`` through the compiled loop; metrics without traces.

    Parameters
    ----------
    runs : sequence of Run
        The runs (all designs at the same ``dt``).
    duration : float
        Length of every run [s], a whole number of periods.
    metrics : MetricSpec
        The metric kind and its windows.
    servo : LoadServo, optional
        Load-side servo of the ideal runs (as `twoinertia.engine.simulate`);
        ignored with ``bench`` (the bench has its own).
    bench : BenchConfig, optional
        Run on the simulated bench (as `twoinertia.bench.run_bench` with each
        run's ``seed``); default the ideal Section IV loop (ideal measurements,
        each design's own ``delay``).
    keep_traces : bool
        Keep each run's `Trace` (memory: 16 rows of ``n`` floats per run).
    block : int
        Runs whose tables are stacked per compiled call (memory against calls).

    Returns
    -------
    BatchResult

    Raises
    ------
    ParameterError
        A malformed run, mismatched ``dt`` or signal length, a bad metric spec.
    """
    check_type("metrics", metrics, MetricSpec)
    if bench is not None and not isinstance(bench, BenchConfig):
        raise ParameterError(f"bench must be a BenchConfig or None, got {type(bench).__name__}")
    if servo is not None and not isinstance(servo, LoadServo):
        raise ParameterError(f"servo must be a LoadServo or None, got {type(servo).__name__}")
    if not (isinstance(block, int) and block >= 1):
        raise ParameterError(f"block must be an integer >= 1, got {block!r}")
    N = len(runs)
    if N == 0:
        raise ParameterError("runs is empty; give at least one Run")
    if not (isinstance(runs[0], Run) and isinstance(runs[0].design, ControllerDesign)):
        raise ParameterError("runs[0] must be a twoinertia.batch.Run with a ControllerDesign")
    dt = float(runs[0].design.dt)
    n = n_steps(duration, dt)
    checked = _validate(runs, dt, n)
    shape_ids = list(checked)
    shapes = np.stack([checked[k] for k in shape_ids])
    shape_row = {k: j for j, k in enumerate(shape_ids)}

    t = np.arange(n, dtype=float)
    t *= dt  # as `Trace.t`: the metrics see the same time vector
    servo = bench.servo if bench is not None else servo
    if servo is not None:
        pid = servo.pid(dt)
        servo_coef, servo_s0 = np.array(pid.coef), pid.initial_state()
        theta_ref = input_array("theta_L_ref", servo.theta_L_ref, n, dt)
    else:
        servo_coef, servo_s0, theta_ref = np.zeros(PID.N_COEF), np.zeros(4), np.zeros(n)
    s0 = ControllerDesign.initial_state()
    ss0 = SensorConfig.initial_state()
    p = metrics.array()
    kind = _KINDS.index(metrics.kind)

    status = np.zeros(N, dtype=np.int64)
    step = np.zeros(N, dtype=np.int64)
    events = np.zeros(N, dtype=np.int64)
    out = np.empty((N, _N_METRICS))
    n_log = N if keep_traces else 1
    logs = np.empty((n_log, N_LOG, n))
    extras = np.empty((n_log, len(EXTRA), n))
    c = _Shared(
        shapes, servo_coef, servo_s0, servo is not None, theta_ref, s0, ss0, t, kind, p, keep_traces
    )
    w = _Scratch(
        xs=np.empty_like(initial_state(runs[0].plant)),
        ss=np.empty_like(ss0),
        y=np.empty(4),
        s=np.empty_like(s0),
        servo_state=servo_s0.copy(),
        ref=np.empty((1, n)),
        T_Lm=np.zeros(n),
        d_L=np.empty(n),
        T_add=np.empty(n),
        e=np.empty(n),
        revs=np.empty(n),
        per=np.empty(n),
        tmp=np.empty(4),
        no_fault=np.zeros(FAULT_N_COEF),
        fault_state=np.zeros(FAULT_N_STATE),
        xm=np.empty(4),
    )
    for b0 in range(0, N, block):
        part = runs[b0 : b0 + block]
        sl = slice(b0, b0 + len(part))
        _batch(
            c,
            _block(part, dt, n, bench, shape_row),
            w,
            logs[sl] if keep_traces else logs,
            extras[sl] if keep_traces else extras,
            status[sl],
            step[sl],
            events[sl],
            out[sl],
        )
    names = metrics.names
    traces = None
    if keep_traces:
        traces = [
            Trace.from_log(
                logs[i], dt, int(events[i]), {name: extras[i, j] for j, name in enumerate(EXTRA)}
            )
            for i in range(N)
        ]
    return BatchResult(
        status=status.astype(np.int8),
        step=step,
        events=events,
        metrics={name: out[:, j].copy() for j, name in enumerate(names)},
        dt=dt,
        traces=traces,
    )
