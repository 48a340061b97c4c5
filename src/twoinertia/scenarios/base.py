"""The machinery shared by the figure cases: `Case`, `CaseResult`, references and metrics.

A `Case` is an immutable, named, parameterised run that reproduces one curve
(or one identification) of a paper figure. Its settings are a flat dict of
numbers, booleans and strings with defaults (`Case.defaults`); `Case.run`
takes overrides of those keys (unknown keys raise `ParameterError`) and the
plant (`PlantParams`, default Table I with eps = 6 mrad).

Choices the paper does not state, shared by every compared case
---------------------------------------------------------------
* **Controller.** One design for all cases: `design_controller(params)`, the
  gains chosen by the criteria of `twoinertia.design` for the bench's loop
  (one-sample delay, velocities from the encoder angles; Section V says "the
  conditions in the experiments are the same as those in the simulations"),
  cached per plant. Section IV cases run the same gains without the delay and
  with ideal measurements, the observers aligned for that and the LDOB cutoff
  refitted for that loop (`ideal_design`, `twoinertia.design.ideal_variant`);
  bench cases run the design through `twoinertia.bench.run_bench`.
  The FF pseudo-differential keeps the design's 100 Hz except where the paper
  lowers it to 10 Hz (Figs. 13, 14, 17, 18).
* **Step** (Figs. 8, 10, 11, 15): ``STEP_AMPLITUDE_NM = 1 N m`` at
  ``t = 0.05 s`` through a first-order 50 Hz low-pass (the paper's "step
  reference with low pass filter whose cut off frequency is 50 Hz").
* **Sine** (Figs. 9, 12, 13, 17): ``1 N m`` at ``2 Hz`` for ``2 s`` (seven
  reversals), starting at 0 from rest in the middle of the dead zone.
* **Disturbance** (Figs. 10, 15): a ``0.5 N m`` step of ``d_L`` at 0.30 s
  (Fig. 10) or 0.25 s (Fig. 15) on top of the 1 N m step reference.
* **Backlash.** Section IV-A says its plant has "neither nonlinear elements
  nor modelling errors unless it is clearly stated", and the bench's backlash
  is added by swapping the coupling. So Figs. 8, 10, 11 and 15 use eps = 0
  and Figs. 9, 12-14, 17-18 the identified eps = 6 mrad (setting
  ``eps_mrad``). The controller's nominal eps stays 6 mrad throughout.
* **Load-side servo** on in every case except ``fig08_step_free``.

Metrics (all torques in N m, times in s)
----------------------------------------
Tracking metrics use the true joint torque ``T_s`` (the simulator knows it;
on the bench the sensor reading differs from it by the sensor's lag and noise).

* ``rms_error_Nm``: RMS of ``T_s - T_ref`` over the whole run.
* ``max_error_after_reversal_Nm``: ``max |T_s - T_ref|`` within
  ``REVERSAL_WINDOW_S = 50 ms`` after each zero crossing of the reference.
* ``stuck_time_s``: mean time per reversal, within ``STUCK_WINDOW_S = 0.1 s``,
  that ``|T_s| <= STUCK_BAND_NM = 0.05 N m`` (5 % of the amplitude) while
  ``|T_ref|`` is already above it (`twoinertia.metrics.stuck_time`).
* ``peak_motor_torque_Nm``: ``max |T_M|`` (applied, incl. bench noise).
* ``peak_motor_torque_at_reversal_Nm``: largest ``|T_M|`` within
  ``REVERSAL_HALF_WINDOW_S = 20 ms`` of a reversal (the spike of Fig. 14).
* ``overshoot_pct``, ``rise_time_s`` (10-90 %), ``settling_time_s`` (2 %):
  of ``T_s`` against the step amplitude (`twoinertia.metrics.step_metrics`).
* ``transient_rms_error_Nm``: RMS of ``T_s - T_ref`` over the transient, the first
  ``TRANSIENT_WINDOW_S = 0.1 s`` after the step (the "vibration" of Fig. 8).
* ``residual_vibration_Nm``: RMS of ``T_s - T_ref`` from
  ``VIBRATION_DELAY_S = 0.1 s`` after the step to the end (what is left after it).
* ``rms_joint_torque_error_Nm`` / ``rms_load_torque_error_Nm``: RMS of
  ``T_s - T_ref`` / ``T_L - T_ref`` (``T_L = T_s - d_L``) from the disturbance on.
* ``rms_estimation_error_Nm``: RMS of ``T_s_hat - T_s_measured`` (RFOB vs the
  torque sensor), bench cases.
* ``rms_estimation_error_matched_Nm``: RMS of ``T_s_hat - Q_RFOB T_s_measured``,
  the sensor seen through the RFOB's own low-pass ``Q_RFOB``: the estimate
  is ``Q_RFOB T_s`` by construction, so this compares the two at the same
  bandwidth and leaves the estimate's error (model, encoder, delay) and the
  filtered sensor noise. ``rms_T_ref_error_matched_Nm`` is the same with the
  reference ``T_ref`` in place of ``T_s_hat`` (the stand-in of the RFOB claim).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from twoinertia import limits
from twoinertia import metrics as tm
from twoinertia.analysis import STEP_AMPLITUDE_NM, STEP_CUTOFF_HZ  # the paper's step
from twoinertia.params import ParameterError, PlantParams, check_type

if TYPE_CHECKING:  # the controller and the engine pull python-control: imported where run
    from twoinertia.controller import ControllerDesign
    from twoinertia.engine import Trace
    from twoinertia.ident.logs import Log

__all__ = [
    "Case",
    "CaseResult",
    "adopt_base_design",
    "base_design",
    "data_case",
    "ideal_design",
    "time_vector",
    "step_reference",
    "sine_reference",
    "sine_case",
    "step_case",
    "step_metrics",
    "sine_metrics",
    "disturbance_metrics",
    "estimation_metrics",
    "STEP_DEFAULTS",
    "SINE_DEFAULTS",
]

STEP_TIME_S = 0.05
SINE_AMPLITUDE_NM = 1.0
SINE_FREQ_HZ = 2.0
SINE_DURATION_S = 2.0
DISTURBANCE_NM = 0.5
EPS_PAPER_MRAD = 6.0

REVERSAL_WINDOW_S = 0.05
REVERSAL_HALF_WINDOW_S = 0.02
STUCK_BAND_NM = 0.05
STUCK_WINDOW_S = 0.1
VIBRATION_DELAY_S = 0.1
TRANSIENT_WINDOW_S = 0.1
FINAL_WINDOW_S = 0.05

STEP_DEFAULTS: dict[str, Any] = {
    "amplitude_Nm": STEP_AMPLITUDE_NM,
    "t_step_s": STEP_TIME_S,
    "ref_cutoff_Hz": STEP_CUTOFF_HZ,
}
SINE_DEFAULTS: dict[str, Any] = {
    "amplitude_Nm": SINE_AMPLITUDE_NM,
    "freq_Hz": SINE_FREQ_HZ,
    "duration_s": SINE_DURATION_S,
}

Runner = Callable[[PlantParams, dict[str, Any]], "CaseResult"]


@dataclass(frozen=True)
class CaseResult:
    """What one run of a case produced.

    Attributes
    ----------
    name, figure : str
        The case and the paper figure it reproduces.
    traces : dict of str to Trace
        Time-domain runs (usually one, ``"response"``).
    metrics : dict of str to float
        Scalar results (units in the key suffix: ``_Nm``, ``_s``, ``_pct``, ``_Hz``...).
    settings : dict
        Every setting used, the defaults merged with the overrides, plus derived
        values (e.g. the tuned ``K_sig``).
    data : dict of str to ndarray
        Non-time-domain results (FRFs, model curves), 1-D arrays.
    primary : {'trace', 'data'}
        What `table` exports: the main trace, or the data arrays.
    """

    name: str
    figure: str
    traces: dict[str, Trace]
    metrics: dict[str, float]
    settings: dict[str, Any]
    data: dict[str, np.ndarray] = field(default_factory=dict)
    primary: str = "trace"

    @property
    def trace(self) -> Trace:
        """The main trace (the first one)."""
        if not self.traces:
            raise ParameterError(f"case {self.name} has no time-domain trace")
        return next(iter(self.traces.values()))

    def table(self) -> dict[str, np.ndarray]:
        """Columns for a CSV file: the main trace's signals, or the data arrays.

        The data arrays when ``primary == 'data'`` or there is no trace. Complex
        data arrays become two columns, ``<name>_re`` and ``<name>_im``.
        """
        if self.traces and self.primary == "trace":
            return {k: np.asarray(v) for k, v in self.trace.to_dict().items()}
        cols: dict[str, np.ndarray] = {}
        for k, v in self.data.items():
            a = np.asarray(v)
            if np.iscomplexobj(a):
                cols[f"{k}_re"], cols[f"{k}_im"] = a.real, a.imag
            else:
                cols[k] = a
        return cols


def _coerce(case: str, key: str, value: Any, default: Any) -> Any:
    """``value`` converted to the type of ``default`` (strings parsed, as from the CLI)."""
    where = f"case {case}: setting {key}"
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ("1", "true", "yes", "on"):
            return True
        if isinstance(value, str) and value.strip().lower() in ("0", "false", "no", "off"):
            return False
        raise ParameterError(f"{where} must be true or false, got {value!r}")
    if isinstance(default, int):
        n: int | None
        try:
            n = int(value) if not isinstance(value, float) or value.is_integer() else None
        except (TypeError, ValueError):
            n = None
        if n is None or isinstance(value, bool):
            raise ParameterError(f"{where} must be an integer, got {value!r}")
        return n
    if isinstance(default, float):
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"{where} must be a number, got {value!r}") from None
        if isinstance(value, bool) or not math.isfinite(x):
            raise ParameterError(f"{where} must be a finite number, got {value!r}")
        return x
    if isinstance(default, str):
        return str(value)
    raise ParameterError(f"{where}: unsupported setting type {type(default).__name__}")


@dataclass(frozen=True)
class Case:
    """A named, parameterised reproduction of (part of) a paper figure.

    `run` checks the overrides against ``defaults`` (`settings`) and calls
    ``runner`` on the plant; ``twoinertia run NAME`` runs one case, ``twoinertia
    reproduce`` those of `twoinertia.scenarios.CASES` (all, or its ``--only``).

    Parameters
    ----------
    name : str
        Registry key, ``figNN_...``.
    figure : str
        The paper figure, e.g. ``"Fig. 9"``.
    description : str
        One line: what is run and compared.
    defaults : dict
        Setting name -> default value (float, int, bool or str); the keys are
        the only accepted overrides of `run`.
    runner : callable
        ``runner(params, settings) -> CaseResult``.
    heavy : bool
        It takes about as long as drawing a figure (0.1-0.3 s): `twoinertia.reproduce`
        hands it out with the tasks that draw one.
    uses_base_design : bool
        It runs the controller of `base_design`. `twoinertia.reproduce` hands the
        cases that do not to its workers while it designs that controller.

    ``heavy`` and ``uses_base_design`` only order the work, never change a result.
    """

    name: str
    figure: str
    description: str
    defaults: Mapping[str, Any]
    runner: Runner = field(repr=False, compare=False)
    heavy: bool = field(default=False, compare=False)
    uses_base_design: bool = field(default=True, compare=False)

    def settings(self, **overrides: Any) -> dict[str, Any]:
        """The defaults with ``overrides`` applied and converted to the default's type.

        Parameters
        ----------
        **overrides
            New values for keys of `defaults` (strings are parsed, as from the CLI).
        """
        unknown = sorted(set(overrides) - set(self.defaults))
        if unknown:
            raise ParameterError(
                f"case {self.name}: unknown setting(s) {', '.join(unknown)}; "
                f"known: {', '.join(self.defaults)}"
            )
        out = dict(self.defaults)
        for k, v in overrides.items():
            out[k] = _coerce(self.name, k, v, self.defaults[k])
        limits.check_settings(self.name, out)
        return out

    def run(self, params: PlantParams | None = None, **overrides: Any) -> CaseResult:
        """Run the case.

        Parameters
        ----------
        params : PlantParams, optional
            The plant (and nominal model of the controller); default Table I.
        **overrides
            New values for keys of `defaults`.
        """
        params = PlantParams() if params is None else params
        check_type("params", params, PlantParams)
        return self.runner(params, self.settings(**overrides))


DataResult = tuple[dict[str, float], dict[str, Any], dict[str, np.ndarray]]
"""What a data case computes: its metrics, settings and data arrays."""
DataRun = Callable[[PlantParams, dict[str, Any]], DataResult]


def data_case(
    name: str,
    figure: str,
    description: str,
    defaults: Mapping[str, Any],
    compute: DataRun,
    *,
    heavy: bool = False,
    uses_base_design: bool = True,
) -> Case:
    """A case without time-domain traces: identification, model curves, loop analysis.

    Parameters
    ----------
    name, figure, description : str
        As `Case`.
    defaults : mapping
        As `Case`.
    compute : callable
        ``compute(params, settings) -> (metrics, settings, data)``; the result's
        `CaseResult.table` is the data.
    heavy, uses_base_design : bool
        As `Case`.
    """

    def run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
        metrics, settings, data = compute(params, s)
        return CaseResult(name, figure, {}, metrics, settings, data, primary="data")

    return Case(
        name, figure, description, defaults, run, heavy=heavy, uses_base_design=uses_base_design
    )


# --------------------------------------------------------------------------- helpers


_BASE_DESIGNS: dict[PlantParams, ControllerDesign] = {}
"""`base_design`'s cache: the designs of the last `_N_BASE_DESIGNS` plants, oldest first."""

_N_BASE_DESIGNS = 8


def base_design(params: PlantParams) -> ControllerDesign:
    """The controller of every case (cached per plant): `design_controller(params)`.

    It picks the velocity loop, DOB, torque PI and the LDOB cutoff by the
    criteria of `twoinertia.design` (sensitivity peaks, the step overshoot,
    the settling time) for the bench's loop: one-sample delay and the design's
    pseudo-differential velocities (`ControllerDesign.velocity`).

    Parameters
    ----------
    params : PlantParams
        The nominal plant.

    Returns
    -------
    ControllerDesign
    """
    design = _BASE_DESIGNS.get(params)
    if design is None:
        from twoinertia.design import design_controller

        design = design_controller(params)
        adopt_base_design(params, design)
    return design


def adopt_base_design(params: PlantParams, design: ControllerDesign) -> None:
    """Make ``design`` what `base_design` returns for ``params`` in this process.

    `twoinertia.reproduce` hands its forked workers the design the parent
    computed, instead of each designing it again.

    Parameters
    ----------
    params : PlantParams
        The nominal plant.
    design : ControllerDesign
        ``base_design(params)``, computed in another process.
    """
    from twoinertia.controller import ControllerDesign

    check_type("params", params, PlantParams)
    check_type("design", design, ControllerDesign)
    _BASE_DESIGNS.pop(params, None)
    while len(_BASE_DESIGNS) >= _N_BASE_DESIGNS:
        del _BASE_DESIGNS[next(iter(_BASE_DESIGNS))]
    _BASE_DESIGNS[params] = design


@functools.lru_cache(maxsize=8)
def _ideal_ldob_Hz(params: PlantParams) -> float:
    from twoinertia.design import ideal_variant

    return ideal_variant(base_design(params), params).f_ldob_Hz


def ideal_design(params: PlantParams, design: ControllerDesign) -> ControllerDesign:
    """``design`` for the ideal Section IV loop: no delay, ideal velocities, its own LDOB.

    Parameters
    ----------
    params : PlantParams
        The nominal plant (of `base_design`).
    design : ControllerDesign
        `base_design` with a case's changes (compensation, FF cutoff, mode).

    Returns
    -------
    ControllerDesign
        The same gains with the observers aligned for no delay, ideal velocity
        measurement and the LDOB cutoff `twoinertia.design.ideal_variant` fits.
    """
    from twoinertia.sensors import VelocityEstimator

    return design.replace(
        delay=False, velocity=VelocityEstimator("ideal"), f_ldob_Hz=_ideal_ldob_Hz(params)
    )


def plant_with_eps(params: PlantParams, eps_mrad: float) -> PlantParams:
    """The true plant with the dead-zone half-width ``eps_mrad`` [mrad]."""
    return params.replace(eps=eps_mrad * 1e-3)


def time_vector(duration: float, dt: float) -> np.ndarray:
    """Sample times ``k dt`` of a run of ``duration`` [s].

    Parameters
    ----------
    duration, dt : float
        Length of the run and sampling period [s].
    """
    return np.arange(int(round(duration / dt))) * dt


def step_reference(
    t: np.ndarray, dt: float, amplitude: float, t_step: float, cutoff_Hz: float
) -> np.ndarray:
    """Step of ``amplitude`` [N m] at ``t_step`` [s] through a first-order low-pass [Hz].

    Parameters
    ----------
    t : ndarray
        Sample times [s].
    dt : float
        Sampling period [s].
    amplitude : float
        Step height [N m].
    t_step : float
        Step time [s].
    cutoff_Hz : float
        Cutoff of the low-pass [Hz].
    """
    from twoinertia.blocks import LowPass1

    raw = np.where(t >= t_step - 1e-12, amplitude, 0.0)
    return LowPass1(cutoff_Hz, dt).simulate(raw)


def sine_reference(t: np.ndarray, amplitude: float, freq_Hz: float) -> np.ndarray:
    """``amplitude sin(2 pi f t)`` [N m].

    Parameters
    ----------
    t : ndarray
        Sample times [s].
    amplitude : float
        Amplitude [N m].
    freq_Hz : float
        Frequency [Hz].
    """
    return amplitude * np.sin(2.0 * np.pi * freq_Hz * t)


def step_metrics(tr: Trace, t_step: float, amplitude: float) -> dict[str, float]:
    """Step-response metrics of ``T_s`` (module docstring).

    Parameters
    ----------
    tr : Trace
        The run (with ``extra["T_ref"]``).
    t_step : float
        Step time [s].
    amplitude : float
        Step height [N m].
    """
    t, ref = tr.t, tr.extra["T_ref"]
    sm = tm.step_metrics(t, tr.T_s, t_step, amplitude, initial_value=0.0)
    return {
        "rms_error_Nm": tm.rms_error(t, tr.T_s, ref),
        "overshoot_pct": sm["overshoot_pct"],
        "rise_time_s": sm["rise_time_s"],
        "settling_time_s": sm["settling_time_s"],
        "transient_rms_error_Nm": tm.rms_after(
            t, tr.T_s - ref, t_step, t_step + TRANSIENT_WINDOW_S
        ),
        "residual_vibration_Nm": tm.rms_after(t, tr.T_s - ref, t_step + VIBRATION_DELAY_S),
        "peak_motor_torque_Nm": tm.peak_abs(t, tr.T_M),
    }


def sine_metrics(tr: Trace) -> dict[str, float]:
    """Reversal metrics of a sinusoidal joint-torque response (module docstring).

    Parameters
    ----------
    tr : Trace
        The run (with ``extra["T_ref"]``).
    """
    t, ref = tr.t, tr.extra["T_ref"]
    at_rev = tm.peak_abs_around_reversals(t, tr.T_M, ref, REVERSAL_HALF_WINDOW_S)
    return {
        "rms_error_Nm": tm.rms_error(t, tr.T_s, ref),
        "max_error_after_reversal_Nm": tm.max_error_after_reversal(
            t, tr.T_s, ref, REVERSAL_WINDOW_S
        ),
        "stuck_time_s": tm.stuck_time(t, tr.T_s, ref, STUCK_BAND_NM, STUCK_WINDOW_S),
        "peak_motor_torque_Nm": tm.peak_abs(t, tr.T_M),
        "peak_motor_torque_at_reversal_Nm": (
            float(np.nanmax(at_rev)) if np.any(np.isfinite(at_rev)) else math.nan
        ),
    }


def disturbance_metrics(tr: Trace, t_dist: float) -> dict[str, float]:
    """Joint- and load-side torque errors after a load disturbance (module docstring).

    Parameters
    ----------
    tr : Trace
        The run (with ``extra["T_ref"]`` and ``d_L``).
    t_dist : float
        Time of the disturbance step [s].
    """
    t, ref = tr.t, tr.extra["T_ref"]
    T_L = tr.T_s - tr.d_L
    t_final = float(t[-1]) - FINAL_WINDOW_S
    return {
        "rms_joint_torque_error_Nm": tm.rms_after(t, tr.T_s - ref, t_dist),
        "rms_load_torque_error_Nm": tm.rms_after(t, T_L - ref, t_dist),
        "final_joint_torque_Nm": tm.mean_over(t, tr.T_s, t_final),
        "final_load_torque_Nm": tm.mean_over(t, T_L, t_final),
        "peak_motor_torque_Nm": tm.peak_abs(t, tr.T_M),
    }


def estimation_metrics(tr: Trace, design: ControllerDesign) -> dict[str, float]:
    """RFOB estimate against the bench's torque sensor, raw and at the RFOB's bandwidth.

    Parameters
    ----------
    tr : Trace
        A bench run (with ``extra["T_s_hat"]``, ``extra["T_s_measured"]``, ``extra["T_ref"]``).
    design : ControllerDesign
        The controller that ran (its RFOB low-pass, ``f_rfob_Hz``, as discretized there).
    """
    from twoinertia.blocks import LowPass1

    f = design.f_rfob_Hz
    matched = LowPass1(f, design.dt, prewarp=design.prewarped(f)).simulate(tr.extra["T_s_measured"])
    return {
        "rms_estimation_error_Nm": tm.rms_estimation_error(
            tr.t, tr.extra["T_s_hat"], tr.extra["T_s_measured"]
        ),
        "rms_estimation_error_matched_Nm": tm.rms_estimation_error(
            tr.t, tr.extra["T_s_hat"], matched
        ),
        "rms_T_ref_error_matched_Nm": tm.rms_estimation_error(tr.t, tr.extra["T_ref"], matched),
    }


def design_for(params: PlantParams, s: Mapping[str, Any], **changes: Any) -> ControllerDesign:
    """`base_design` with the settings ``f_pd_Hz`` (if present) and ``changes`` applied."""
    d = base_design(params)
    if "f_pd_Hz" in s:
        changes.setdefault("f_pd_Hz", s["f_pd_Hz"])
    return d.replace(**changes) if changes else d


def run_loop(
    params: PlantParams,
    s: Mapping[str, Any],
    design: ControllerDesign,
    T_ref: np.ndarray,
    *,
    bench: bool = False,
    d_L: np.ndarray | None = None,
) -> Trace:
    """Run the closed loop on the true plant with the dead zone ``s['eps_mrad']``.

    ``bench=False``: a Section IV run, ideal measurements, no delay (the
    design's `ideal_design`), load servo per ``s['servo']``. ``bench=True``: a
    Section V run on `twoinertia.bench.BenchConfig()` with the noise seed
    ``s['seed']``.
    """
    plant = plant_with_eps(params, s["eps_mrad"])
    if bench:
        from twoinertia.bench import BenchConfig, run_bench

        return run_bench(
            plant, design, T_ref, s["duration_s"], d_L=d_L, config=BenchConfig(), seed=s["seed"]
        )
    from twoinertia.engine import LoadServo, simulate

    servo = LoadServo() if s.get("servo", True) else None
    ideal = ideal_design(params, design)
    return simulate(plant, ideal, T_ref, s["duration_s"], servo=servo, d_L=d_L)


def bench_experiment(
    experiment: Callable[..., dict[str, np.ndarray]],
    params: PlantParams,
    s: Mapping[str, Any],
    keys: tuple[str, ...],
    dt: float,
    source: str,
    **extra: Any,
) -> tuple[dict[str, np.ndarray], Log]:
    """Run an identification experiment on the bench's encoders: the run and its `Log`.

    ``experiment`` (`twoinertia.ident.experiments`) runs on ``params`` for
    ``s['duration_s']`` with the seed ``s['seed']``, its angles quantized to
    the encoders of `twoinertia.bench.BenchConfig()`; its other arguments are
    the settings ``s[k]`` of ``keys`` and ``extra``. ``source`` names the log.
    """
    from twoinertia.bench import BenchConfig
    from twoinertia.ident.logs import Log

    run = experiment(
        params,
        duration=s["duration_s"],
        dt=dt,
        encoder_bits=BenchConfig().encoder_bits,
        seed=s["seed"],
        **{k: s[k] for k in keys},
        **extra,
    )
    return run, Log.from_columns(run, source=source)


def step_case_ref(s: Mapping[str, Any], dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample times and the low-passed step reference of a step case's settings."""
    t = time_vector(s["duration_s"], dt)
    return t, step_reference(t, dt, s["amplitude_Nm"], s["t_step_s"], s["ref_cutoff_Hz"])


def design_settings(design: ControllerDesign) -> dict[str, Any]:
    """The design fields a case varies, for `CaseResult.settings`."""
    return {
        "compensation": design.compensation,
        "mode": design.mode,
        "f_pd_Hz": design.f_pd_Hz,
        "K_sig": design.K_sig,
        "a": design.a,
        "f_vel_Hz": design.f_vel_Hz,
        "f_torque_Hz": design.f_torque_Hz,
    }


def sine_case(
    name: str,
    figure: str,
    description: str,
    defaults: dict[str, Any],
    *,
    bench: bool = False,
    tuned: bool = False,
) -> Case:
    """A case of the paper's sine reference (`SINE_DEFAULTS`, eps 6 mrad unless set).

    The design (`design_for`, with the case's ``compensation`` and, when set,
    ``K_sig`` and ``a``) follows the sine through the dead zone in `run_loop`:
    the ideal Section IV loop (Fig. 9), or the bench (Figs. 12, 13, 17), whose
    cases also take the noise ``seed`` (default 0) and report the RFOB's
    `estimation_metrics` beside `sine_metrics`.

    Parameters
    ----------
    name, figure, description : str
        The case's name, paper figure and one-line description.
    defaults : dict
        Settings on top of the sine's (``compensation``, ``f_pd_Hz``, ``eps_mrad``...).
    bench : bool
        Run on the simulated bench instead of the ideal loop.
    tuned : bool
        Tune ``K_sig`` to the nominal eps (`ControllerDesign.with_tuned_sigmoid`).

    Returns
    -------
    Case
    """

    def run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
        changes = {k: s[k] for k in ("compensation", "K_sig", "a") if k in s}
        design = design_for(params, s, **changes)
        if tuned:
            design = design.with_tuned_sigmoid(s["a"])
        t = time_vector(s["duration_s"], design.dt)
        ref = sine_reference(t, s["amplitude_Nm"], s["freq_Hz"])
        tr = run_loop(params, s, design, ref, bench=bench)
        m = sine_metrics(tr)
        if bench:
            m.update(estimation_metrics(tr, design))
        return CaseResult(name, figure, {"response": tr}, m, {**s, **design_settings(design)})

    noise = {"seed": 0} if bench else {}
    full = {**SINE_DEFAULTS, "eps_mrad": EPS_PAPER_MRAD, **noise, **defaults}
    return Case(name, figure, description, full, run)


def step_case(
    name: str, figure: str, description: str, defaults: dict[str, Any], *, bench: bool = False
) -> Case:
    """A case of the paper's filtered step (`STEP_DEFAULTS`), on the ideal loop or the bench.

    The base design follows the step in `run_loop` and is judged by
    `step_metrics`: on the ideal Section IV loop (Fig. 8, free or servo-held
    load per ``servo``), or on the bench (Fig. 11), whose cases also report
    the RFOB's `estimation_metrics`.

    Parameters
    ----------
    name, figure, description : str
        The case's name, paper figure and one-line description.
    defaults : dict
        Settings on top of the step's (``duration_s``, ``eps_mrad``, ``servo``, ``seed``...).
    bench : bool
        Run on the simulated bench instead of the ideal loop.

    Returns
    -------
    Case
    """

    def run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
        design = design_for(params, s)
        _, ref = step_case_ref(s, design.dt)
        tr = run_loop(params, s, design, ref, bench=bench)
        m = step_metrics(tr, s["t_step_s"], s["amplitude_Nm"])
        if bench:
            m.update(estimation_metrics(tr, design))
        return CaseResult(name, figure, {"response": tr}, m, {**s, **design_settings(design)})

    return Case(name, figure, description, {**STEP_DEFAULTS, **defaults}, run)
