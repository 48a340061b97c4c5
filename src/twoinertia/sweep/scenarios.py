"""The sweep scenarios: what one run of a sweep is, its parameters and its metrics.

===============  ==============================================================  ==============
scenario         one run                                                         engine
===============  ==============================================================  ==============
``sine``         the Fig. 9/12/17 sine (1 N m, 2 Hz, 2 s) through the backlash,  `run_batch`
                 ideal (Section IV) or on the bench (Section V)
``step``         the Figs. 8/11 step (1 N m at 0.05 s, 50 Hz filter, 0.5 s)      `run_batch`
``disturbance``  the Figs. 10/15 step, a 0.5 N m load disturbance at 0.3 s       `run_batch`
``loop``         linear analysis only: `twoinertia.design.evaluate_design`       python-control
                 (sensitivity peaks, the step overshoot of the bench and ideal
                 loops)
===============  ==============================================================  ==============

Every run starts from the cases' controller (`twoinertia.scenarios.base`):
`base_design` of Table I (the criteria-based design for the bench's loop);
off the bench its ideal Section IV variant (`ideal_design`: no delay, ideal
velocities, the LDOB refitted). The fixed ``[settings]`` and each run's
parameters then replace fields of it (`KNOBS`):

* **plant** ``J_M, J_L, D_M, D_L, K, eps, c_contact``: the true plant (SI);
* **nominal** ``J_M_n, ... eps_n``: the model the controller is built on. The
  bandwidths stay those of the base design and the gains follow from them
  (``C_P = J_Mn 2 pi f_vel``, the observers on ``J_Mn, J_Ln``, the PI on
  ``K_n``); the criteria-based search is not rerun per run;
* **design** ``f_vel_Hz ... f_torque_Hz, torque_zeta, K_sig, a, compensation, mode``;
* **signals** ``amplitude_Nm``, ``freq_Hz`` (sine), ``d_L_Nm`` (disturbance);
* ``seed``: the bench's noise seed.

Fixed-only settings: ``bench``, ``servo``, ``duration_s``, ``t_step_s``,
``ref_cutoff_Hz``, ``t_dist_s``. The metrics are those of `twoinertia.batch`
with the case windows of `twoinertia.scenarios.base` (so a sweep run equals
the corresponding case's metric bit for bit), plus for ``loop``: ``Ms_velocity``,
``Ms_jtc``, ``Ms_ltc``, ``overshoot_pct`` and ``settling_time_s`` (bench loop),
``overshoot_ideal_pct``, ``peak_motor_torque_Nm`` (of the bench loop's step).

Status per run: those of `twoinertia.batch.STATUS`; ``unstable`` (``loop``:
a linearised loop it analyses -- the bench's JTC or LTC loop, or the ideal
JTC loop of the step -- has a pole on or outside the unit circle; its metrics
are NaN); ``invalid`` (the run's parameters are rejected, e.g. a cutoff
above the Nyquist frequency).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from twoinertia.errors import ParameterError, TwoInertiaError
from twoinertia.params import PlantParams
from twoinertia.sweep.spec import parse_quantity

if TYPE_CHECKING:
    from twoinertia.controller import ControllerDesign

__all__ = ["KNOBS", "SCENARIOS", "ChunkTask", "Context", "Knob", "SweepScenario", "make_context"]

_COMPENSATIONS = ("none", "inverse_dead_zone", "sigmoid")


@dataclass(frozen=True)
class Knob:
    """A parameter a sweep can set.

    Attributes
    ----------
    name : str
        Its name in a spec.
    unit : str
        Unit of bare numbers (a key of `twoinertia.units.UNITS`).
    group : {'plant', 'nominal', 'design', 'signal', 'seed', 'setting'}
        What it changes.
    kind : {'float', 'int', 'choice', 'bool'}
        Value type.
    choices : tuple of str
        Allowed values of a choice.
    """

    name: str
    unit: str
    group: str
    kind: str = "float"
    choices: tuple[str, ...] = ()

    @property
    def field(self) -> str:
        """The `PlantParams` or `ControllerDesign` field it sets."""
        return self.name[:-2] if self.group == "nominal" else self.name

    @property
    def example(self) -> tuple[Any, ...]:
        """Example values for messages."""
        if self.kind == "choice":
            return self.choices
        if self.kind == "bool":
            return (True, False)
        return (0, 1, 2)

    def parse(self, where: str, raw: Any, default: Callable[[], Any] | None = None) -> Any:
        """The value of ``raw`` (as written in a spec) in the knob's unit or type.

        Parameters
        ----------
        where : str
            Location for the message.
        raw : Any
            The value as written.
        default : callable, optional
            Returns the default (called for ``%`` values only).
        """
        if self.kind == "choice":
            if raw not in self.choices:
                raise ParameterError(f"{where}: {self.name} must be one of {list(self.choices)}")
            return str(raw)
        if self.kind == "bool":
            if not isinstance(raw, bool):
                raise ParameterError(f"{where}: {self.name} must be true or false, got {raw!r}")
            return raw
        if self.kind == "int":
            if isinstance(raw, bool) or not isinstance(raw, int) or raw < 0:
                raise ParameterError(f"{where}: {self.name} must be an integer >= 0, got {raw!r}")
            return raw
        return parse_quantity(f"{where}: {self.name}", raw, self.unit, default)


def _plant_knobs(suffix: str, group: str) -> list[Knob]:
    units = PlantParams.units()
    names = [k for k in units if not (group == "nominal" and k == "c_contact")]
    return [Knob(f"{k}{suffix}", units[k], group) for k in names]


KNOBS: dict[str, Knob] = {
    k.name: k
    for k in (
        *_plant_knobs("", "plant"),
        *_plant_knobs("_n", "nominal"),
        *(
            Knob(f"f_{n}_Hz", "Hz", "design")
            for n in ("vel", "dob", "rfob", "ldob", "ff", "pd", "torque")
        ),
        Knob("torque_zeta", "", "design"),
        Knob("K_sig", "rad", "design"),
        Knob("a", "1/rad", "design"),
        Knob("compensation", "", "design", "choice", _COMPENSATIONS),
        Knob("mode", "", "design", "choice", ("jtc", "ltc")),
        Knob("amplitude_Nm", "N m", "signal"),
        Knob("freq_Hz", "Hz", "signal"),
        Knob("d_L_Nm", "N m", "signal"),
        Knob("seed", "", "seed", "int"),
        Knob("bench", "", "setting", "bool"),
        Knob("servo", "", "setting", "bool"),
        Knob("duration_s", "s", "setting"),
        Knob("t_step_s", "s", "setting"),
        Knob("ref_cutoff_Hz", "Hz", "setting"),
        Knob("t_dist_s", "s", "setting"),
    )
}
"""Every parameter a spec may name, by name."""

_PLANT = tuple(k for k, v in KNOBS.items() if v.group == "plant")
_NOMINAL = tuple(k for k, v in KNOBS.items() if v.group == "nominal")
_DESIGN = tuple(k for k, v in KNOBS.items() if v.group == "design")


@functools.lru_cache(maxsize=1)
def _base_design() -> ControllerDesign:
    from twoinertia.scenarios.base import base_design

    return base_design(PlantParams())


@dataclass(frozen=True)
class SweepScenario:
    """A sweep scenario (module docstring).

    Attributes
    ----------
    name, description : str
        Its key in `SCENARIOS` (a spec's ``scenario``) and one line on what a run
        of it is.
    knobs : tuple of str
        The parameters it can sweep.
    defaults : dict
        Its own defaults (the fixed-only settings and knob defaults that differ
        from Table I and the base design).
    metrics : tuple of str
        The metrics one run produces.
    compute : callable
        ``compute(task) -> dict of columns`` for one chunk (runs on a worker).
    """

    name: str
    description: str
    knobs: tuple[str, ...]
    defaults: Mapping[str, Any]
    metrics: tuple[str, ...]
    compute: Callable[[ChunkTask], dict[str, np.ndarray]] = field(repr=False)

    def default(self, name: str) -> Any:
        """The value a knob has when neither ``[settings]`` nor ``[parameters]`` sets it.

        Parameters
        ----------
        name : str
            A knob of this scenario.
        """
        if name in self.defaults:
            return self.defaults[name]
        knob = KNOBS[name]
        if knob.group == "plant":
            return getattr(PlantParams(), name)
        if knob.group == "nominal":
            return getattr(_base_design().nominal, knob.field)
        if knob.group == "design":
            return getattr(_base_design(), name)
        raise ParameterError(f"scenario {self.name} has no default for {name}")

    def parse_settings(self, where: str, raw: Mapping[str, Any]) -> dict[str, Any]:
        """Validated ``[settings]`` (values in each knob's unit).

        Parameters
        ----------
        where : str
            Location for the messages.
        raw : mapping
            The ``[settings]`` table.
        """
        allowed = (*self.knobs, *(k for k in self.defaults if k not in self.knobs))
        out = {}
        for key, value in raw.items():
            if key not in allowed:
                raise ParameterError(
                    f"{where}: unknown setting {key!r} for scenario {self.name!r}; "
                    f"known: {', '.join(allowed)}"
                )
            out[key] = KNOBS[key].parse(
                f"{where} {key}", value, functools.partial(self.default, key)
            )
        return out


@dataclass(frozen=True)
class Context:
    """What every run of a sweep starts from, resolved once on the client and sent to workers.

    `make_context` builds it from the scenario's defaults and the spec's fixed
    settings; `run_inputs` applies one run's swept values to its plant and design.

    Attributes
    ----------
    scenario : str
        The scenario's name.
    settings : dict
        Fixed settings with the scenario's defaults filled in.
    plant : PlantParams
        The true plant before a run's changes.
    design : ControllerDesign
        The controller before a run's changes (ideal variant off the bench).
    """

    scenario: str
    settings: dict[str, Any]
    plant: PlantParams
    design: ControllerDesign


def make_context(scenario: str, settings: Mapping[str, Any]) -> Context:
    """Resolve the starting plant and design of ``scenario`` with the fixed ``settings``.

    Parameters
    ----------
    scenario : str
        A key of `SCENARIOS`.
    settings : mapping
        Validated fixed settings (`SweepScenario.parse_settings`).
    """
    from twoinertia.scenarios.base import ideal_design

    scen = SCENARIOS[scenario]
    s = {k: v for k, v in scen.defaults.items()}
    s.update(settings)
    plant = PlantParams().replace(**{k: s[k] for k in _PLANT if k in s})
    design = _with(_base_design(), s)
    if scen.name != "loop" and not s["bench"]:
        design = ideal_design(PlantParams(), design)
        if "f_ldob_Hz" in settings:  # a fixed LDOB cutoff wins over the refitted one
            design = design.replace(f_ldob_Hz=settings["f_ldob_Hz"])
    if "duration_s" in s:
        from twoinertia.engine import n_steps

        n_steps(s["duration_s"], design.dt)
        for key in ("t_step_s", "t_dist_s"):
            if key in s and not 0.0 <= s[key] < s["duration_s"]:
                raise ParameterError(
                    f"{key} = {s[key]:g} s must lie in the run [0, duration_s = "
                    f"{s['duration_s']:g} s); move it or lengthen the run"
                )
    return Context(scenario, s, plant, design)


def _with(design: ControllerDesign, values: Mapping[str, Any]) -> ControllerDesign:
    """``design`` with the design and nominal knobs of ``values``."""
    changes = {k: values[k] for k in _DESIGN if k in values}
    nominal = {KNOBS[k].field: values[k] for k in _NOMINAL if k in values}
    if nominal:
        changes["nominal"] = design.nominal.replace(**nominal)
    return design.replace(**changes) if changes else design


@dataclass(frozen=True)
class ChunkTask:
    """One task of a sweep: a chunk of runs (what a worker receives).

    Attributes
    ----------
    index : int
        Chunk number, >= 0 (`twoinertia.sweep.runner.Plan.chunk`); the client writes
        its results to `twoinertia.sweep.store.SweepStore.chunk_path` of it.
    context : Context
        The resolved starting point.
    runs : ndarray of int64
        Global run numbers of the chunk.
    values : dict of str to ndarray
        Each swept parameter's value per run (its unit; choices as str).
    """

    index: int
    context: Context
    runs: np.ndarray
    values: dict[str, np.ndarray]


def _run_values(task: ChunkTask, i: int) -> dict[str, Any]:
    return {k: (v[i].item() if hasattr(v[i], "item") else v[i]) for k, v in task.values.items()}


def run_inputs(ctx: Context, values: Mapping[str, Any]) -> tuple[PlantParams, ControllerDesign]:
    """The true plant and the design of one run with the swept ``values``.

    Parameters
    ----------
    ctx : Context
        The resolved starting point.
    values : mapping
        The run's swept parameters.
    """
    plant_changes = {k: values[k] for k in _PLANT if k in values}
    plant = ctx.plant.replace(**plant_changes) if plant_changes else ctx.plant
    return plant, _with(ctx.design, values)


def _columns(status: list[str], t_fail: np.ndarray, metrics: dict[str, np.ndarray]) -> dict:
    return {"status": np.array(status, dtype=object), "t_fail_s": t_fail, **metrics}


def _simulate(task: ChunkTask) -> dict[str, np.ndarray]:
    """A chunk of a time-domain scenario through `twoinertia.batch.run_batch`."""
    from twoinertia import batch
    from twoinertia.bench import BenchConfig
    from twoinertia.engine import LoadServo
    from twoinertia.scenarios import base

    ctx = task.context
    s = ctx.settings
    scen = SCENARIOS[ctx.scenario]
    dt = ctx.design.dt
    t = base.time_vector(s["duration_s"], dt)
    if ctx.scenario == "sine":
        mspec = batch.MetricSpec(
            "sine",
            reversal_window_s=base.REVERSAL_WINDOW_S,
            reversal_half_window_s=base.REVERSAL_HALF_WINDOW_S,
            stuck_band_Nm=base.STUCK_BAND_NM,
            stuck_window_s=base.STUCK_WINDOW_S,
        )
    elif ctx.scenario == "step":
        mspec = batch.MetricSpec(
            "step",
            t_step_s=s["t_step_s"],
            transient_window_s=base.TRANSIENT_WINDOW_S,
            vibration_delay_s=base.VIBRATION_DELAY_S,
        )
    else:
        mspec = batch.MetricSpec(
            "disturbance", t_dist_s=s["t_dist_s"], final_window_s=base.FINAL_WINDOW_S
        )
    if ctx.scenario != "sine":
        step_shape = base.step_reference(t, dt, 1.0, s["t_step_s"], s["ref_cutoff_Hz"])
    if ctx.scenario == "disturbance":
        dist_shape = np.where(t >= s["t_dist_s"] - 1e-12, 1.0, 0.0)
    sines: dict[float, np.ndarray] = {}
    runs: list[batch.Run] = []
    ok = np.ones(task.runs.size, dtype=bool)
    for i in range(task.runs.size):
        swept = _run_values(task, i)
        v = {**s, **swept}
        try:
            plant, design = run_inputs(ctx, swept)
        except TwoInertiaError:
            ok[i] = False
            continue
        if ctx.scenario == "sine":
            f = v["freq_Hz"]
            if f not in sines:
                sines[f] = base.sine_reference(t, 1.0, f)
            ref = batch.Signal(sines[f], v["amplitude_Nm"])
            d_L = None
        else:
            ref = batch.Signal(step_shape, v["amplitude_Nm"])
            d_L = batch.Signal(dist_shape, v["d_L_Nm"]) if ctx.scenario == "disturbance" else None
        runs.append(batch.Run(plant, design, ref, d_L, seed=int(v.get("seed", 0))))
    n = task.runs.size
    metrics = {m: np.full(n, math.nan) for m in scen.metrics}
    status = ["invalid"] * n
    t_fail = np.full(n, math.nan)
    if runs:
        bench = s["bench"]
        res = batch.run_batch(
            runs,
            s["duration_s"],
            mspec,
            servo=LoadServo() if s["servo"] and not bench else None,
            bench=BenchConfig() if bench else None,
        )
        idx = np.flatnonzero(ok)
        names = res.status_names
        for j, k in enumerate(idx):
            status[k] = names[j]
        t_fail[idx] = res.t_fail
        for m in scen.metrics:
            metrics[m][idx] = res.metrics[m]
    return _columns(status, t_fail, metrics)


_LOOP_METRICS = (
    "Ms_velocity",
    "Ms_jtc",
    "Ms_ltc",
    "overshoot_pct",
    "settling_time_s",
    "overshoot_ideal_pct",
    "peak_motor_torque_Nm",
)


def _loop(task: ChunkTask) -> dict[str, np.ndarray]:
    """A chunk of linear analyses (`twoinertia.design.evaluate_design`)."""
    # evaluate_design's stability flags are the bench loop's; its ideal step comes from
    # this loop, whose stability it does not report.
    from twoinertia.design import evaluate_design, ideal_loop

    ctx = task.context
    n = task.runs.size
    metrics = {m: np.full(n, math.nan) for m in _LOOP_METRICS}
    status = ["invalid"] * n
    for i in range(n):
        try:
            plant, design = run_inputs(ctx, _run_values(task, i))
            ev = evaluate_design(design, plant)
        except TwoInertiaError:
            continue
        stable_ideal = ideal_loop(design, plant).max_pole_radius() < 1.0
        if not (ev.meets["stable_jtc"] and ev.meets["stable_ltc"] and stable_ideal):
            status[i] = "unstable"
            continue
        status[i] = "ok"
        row = {
            "Ms_velocity": ev.Ms_velocity,
            "Ms_jtc": ev.Ms_jtc,
            "Ms_ltc": ev.Ms_ltc,
            "overshoot_pct": ev.step_bench["overshoot_pct"],
            "settling_time_s": ev.step_bench["settling_time_s"],
            "overshoot_ideal_pct": ev.step_ideal["overshoot_pct"],
            "peak_motor_torque_Nm": ev.step_bench["peak_T_M_Nm"],
        }
        for m, value in row.items():
            metrics[m][i] = value
    return _columns(status, np.full(n, math.nan), metrics)


_DESIGN_KNOBS = (*_NOMINAL, *_DESIGN)
_SIM_KNOBS = (*_PLANT, *_DESIGN_KNOBS, "amplitude_Nm")
_SIM_DEFAULTS = {"bench": False, "servo": True, "amplitude_Nm": 1.0}


def _scenarios() -> dict[str, SweepScenario]:
    from twoinertia.batch import METRICS

    return {
        "sine": SweepScenario(
            "sine",
            "1 N m 2 Hz sine through the backlash (Figs. 9, 12, 13, 17), ideal or on the bench",
            (*_SIM_KNOBS, "freq_Hz", "seed"),
            {
                **_SIM_DEFAULTS,
                "eps": 6e-3,
                "compensation": "inverse_dead_zone",
                "freq_Hz": 2.0,
                "duration_s": 2.0,
                "seed": 0,
            },
            METRICS["sine"],
            _simulate,
        ),
        "step": SweepScenario(
            "step",
            "1 N m step at 0.05 s through a 50 Hz filter (Figs. 8, 11), ideal or on the bench",
            (*_SIM_KNOBS, "seed"),
            {
                **_SIM_DEFAULTS,
                "eps": 0.0,
                "duration_s": 0.5,
                "t_step_s": 0.05,
                "ref_cutoff_Hz": 50.0,
                "seed": 0,
            },
            METRICS["step"],
            _simulate,
        ),
        "disturbance": SweepScenario(
            "disturbance",
            "step plus a 0.5 N m load disturbance at 0.3 s, JTC or LTC (Figs. 10, 15)",
            (*_SIM_KNOBS, "d_L_Nm", "seed"),
            {
                **_SIM_DEFAULTS,
                "eps": 0.0,
                "duration_s": 0.6,
                "t_step_s": 0.05,
                "ref_cutoff_Hz": 50.0,
                "t_dist_s": 0.3,
                "d_L_Nm": 0.5,
                "seed": 0,
            },
            METRICS["disturbance"],
            _simulate,
        ),
        "loop": SweepScenario(
            "loop",
            "linear analysis of the bench and ideal loops: sensitivity peaks, step overshoot",
            (*_PLANT, *_DESIGN_KNOBS),
            {"eps": 0.0},
            _LOOP_METRICS,
            _loop,
        ),
    }


SCENARIOS: dict[str, SweepScenario] = _scenarios()
"""The sweep scenarios by name."""
