"""The simulated motor bench of Section V: what the experiments add to the ideal simulation.

Section IV simulates the controller on the identified model with ideal
measurements. Section V runs the same controller on the bench of Figs. 1-2.
`BenchConfig` lists what differs there, each item a modelling choice stated
with its reason (the paper gives only "20 bit encoders", "2 kHz", "high
bandwidth torque sensor" and "to avoid exceeding maximum motor torque"):

* **Encoders** -- 20 bits per revolution on both sides (6.0 urad per count);
  the controller sees only the quantized angles.
* **Velocities** -- computed from the quantized angles by the controller's
  own estimator (`ControllerDesign.velocity`, by default the
  pseudo-differential ``s/(tau s + 1)`` (Tustin) at
  `twoinertia.sensors.DEFAULT_VELOCITY_CUTOFF_HZ`: 2.5 times the designed
  velocity-loop bandwidth and half the Nyquist frequency). One encoder count
  per sample (6 urad / 0.5 ms = 0.012 rad/s) is the velocity resolution.
* **Computation delay** -- one sample: the motor torque computed at ``t_k`` is
  applied from ``t_{k+1}`` (`twoinertia.engine.simulate` ``delay=True``).
  `twoinertia.design.design_controller` is told about it (``delay=True``).
* **Torque sensor** -- the "measured" shaft torque is the true ``T_s`` passed
  through a first-order low-pass of ``torque_sensor_cutoff_Hz = 500 Hz``
  (`twoinertia.blocks.LowPass1`, Tustin at the controller's ``dt``) plus white
  Gaussian noise of ``torque_sensor_noise_Nm = 0.01 N m`` (1 % of the 1 N m
  references). A 1 kHz sensor would sit at the 2 kHz sampler's Nyquist
  frequency, which a discrete block cannot represent; 500 Hz is still seven
  times the 69 Hz resonance. The sensor is *not* in the loop: the controller
  uses the RFOB estimate, the sensor is only logged (``extra['T_s_measured']``)
  to compare with it (Figs. 11-12).
* **Motor-torque noise** -- white Gaussian ``motor_torque_noise_Nm = 0.005 N m``
  added to the applied motor torque (current ripple; 0.5 % of 1 N m).
* **Torque limit** -- ``T_max = 5 N m``. The paper lowers the FF
  pseudo-differential cutoff to 10 Hz "to avoid exceeding maximum motor
  torque". On this model the inverse dead zone asks for about 2.4 N m at
  10 Hz and about 20 N m at the design's 100 Hz, and the 1 N m step of
  Figs. 8/11 about 3.3 N m; any limit above the step's demand and well below
  20 N m reproduces the paper's statement, 5 N m is one. The limit saturates
  the controller's command (its own anti-windup acts); the effective limit is
  ``min(design.T_max, T_max)``.
* **Load-side servo** -- the load motor holds the load with the PID position
  loop `twoinertia.engine.LoadServo` (its defaults, a 10 Hz loop), as in all
  the paper's results.
* **Faults** -- none by default; ``fault`` injects one sensor fault
  (`twoinertia.faults.Fault`: a NaN, stuck or jumping encoder, dropped
  samples, a failed torque sensor) into what the controller measures, and the
  run shows the supervisor's answer (`twoinertia.supervisor`; the latched
  code is logged as ``extra['fault_code']``). The controller's supervisor
  assumes the bench's ``encoder_bits``.

Noise is drawn from ``numpy.random.default_rng`` streams spawned from the
``seed`` argument of `run_bench`, so a run is reproducible.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from dataclasses import replace as _replace
from typing import Any

import numpy as np

from twoinertia.blocks import LowPass1
from twoinertia.controller import ControllerDesign
from twoinertia.engine import LoadServo, Trace, n_steps, simulate
from twoinertia.faults import Fault
from twoinertia.limits import check_seed
from twoinertia.params import (
    ParameterError,
    PlantParams,
    check_nonnegative,
    check_positive,
    check_type,
)
from twoinertia.sensors import PAPER_ENCODER_BITS, SensorConfig

__all__ = ["BenchConfig", "BenchRun", "bench_run", "run_bench"]


@dataclass(frozen=True)
class BenchConfig:
    """The simulated Section V bench (see the module docstring for each choice).

    Parameters
    ----------
    encoder_bits : int
        Encoder resolution on both sides [bits per revolution]; the paper's
        `twoinertia.sensors.PAPER_ENCODER_BITS` (20).
    delay : bool
        One-sample computation delay.
    torque_sensor_cutoff_Hz : float
        First-order bandwidth of the shaft torque sensor [Hz].
    torque_sensor_noise_Nm : float
        Standard deviation of the sensor's white noise [N m], >= 0.
    motor_torque_noise_Nm : float
        Standard deviation of the white noise on the applied motor torque [N m], >= 0.
    T_max : float
        Motor torque limit [N m], > 0 (``math.inf`` for none).
    servo : LoadServo or None
        Load-side position servo; None leaves the load free.
    fault : Fault or None
        A sensor fault injected into the run (`twoinertia.faults`); None: none.
    """

    encoder_bits: int = PAPER_ENCODER_BITS
    delay: bool = True
    torque_sensor_cutoff_Hz: float = 500.0
    torque_sensor_noise_Nm: float = 0.01
    motor_torque_noise_Nm: float = 0.005
    T_max: float = 5.0
    servo: LoadServo | None = field(default_factory=LoadServo)
    fault: Fault | None = None

    def __post_init__(self) -> None:
        SensorConfig(encoder_bits=self.encoder_bits)  # validates the encoder
        check_positive("torque_sensor_cutoff_Hz", self.torque_sensor_cutoff_Hz, "Hz")
        check_nonnegative("torque_sensor_noise_Nm", self.torque_sensor_noise_Nm, "N m")
        check_nonnegative("motor_torque_noise_Nm", self.motor_torque_noise_Nm, "N m")
        if not (isinstance(self.T_max, (int, float)) and self.T_max > 0):
            raise ParameterError(f"T_max must be > 0 N m (inf for no limit), got {self.T_max!r}")
        if self.servo is not None and not isinstance(self.servo, LoadServo):
            raise ParameterError(
                f"servo must be a LoadServo or None, got {type(self.servo).__name__}"
            )
        if self.fault is not None and not isinstance(self.fault, Fault):
            raise ParameterError(
                f"fault must be a twoinertia.faults.Fault or None, got {type(self.fault).__name__}"
            )

    @property
    def resolution(self) -> float:
        """Angle per encoder count [rad]."""
        return SensorConfig(encoder_bits=self.encoder_bits).resolution

    def replace(self, **changes: Any) -> BenchConfig:
        """A copy with some settings changed.

        Parameters
        ----------
        **changes
            Field names of `BenchConfig` and their new values; validated like
            the constructor's (an unknown name raises a `ConfigError`).

        Returns
        -------
        BenchConfig
        """
        return _replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """All settings, JSON-ready (the servo as its gains, the fault as its fields, or None)."""
        d = asdict(self)
        d["servo"] = None if self.servo is None else asdict(self.servo)
        return d


def _noise(rng: np.random.Generator, sigma: float, n: int) -> np.ndarray | None:
    return None if sigma == 0.0 else sigma * rng.standard_normal(n)


@dataclass(frozen=True)
class BenchRun:
    """What one run on the bench hands the engine (`bench_run`).

    Attributes
    ----------
    design : ControllerDesign
        The design with the bench's torque limit ``min(design.T_max, config.T_max)``.
    sensors : SensorConfig
        The encoders and the design's own velocity estimator.
    delay : bool
        The computation delay.
    servo : LoadServo or None
        The load-side servo.
    T_M_noise : ndarray or None
        Motor-torque noise added to the applied torque [N m] (None: none).
    sensor_rng : numpy.random.Generator
        The stream of the torque sensor's noise.
    """

    design: ControllerDesign
    sensors: SensorConfig
    delay: bool
    servo: LoadServo | None
    T_M_noise: np.ndarray | None
    sensor_rng: np.random.Generator


def bench_run(design: ControllerDesign, config: BenchConfig, seed: int, n: int) -> BenchRun:
    """The engine's inputs for ``n`` samples of ``design`` on the bench ``config``.

    Parameters
    ----------
    design : ControllerDesign
        The controller.
    config : BenchConfig
        The bench.
    seed : int
        Seed of the motor-torque and torque-sensor noise (two spawned streams).
    n : int
        Number of samples.

    Returns
    -------
    BenchRun
    """
    rng_motor, rng_sensor = (
        np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2)
    )
    T_max = min(design.T_max, config.T_max)
    if T_max != design.T_max:
        design = design.replace(T_max=T_max)
    return BenchRun(
        design=design,
        sensors=design.sensors(config.encoder_bits),
        delay=config.delay,
        servo=config.servo,
        T_M_noise=_noise(rng_motor, config.motor_torque_noise_Nm, n),
        sensor_rng=rng_sensor,
    )


def run_bench(
    params: PlantParams,
    design: ControllerDesign,
    T_ref: Any,
    duration: float,
    *,
    d_L: Any = None,
    config: BenchConfig | None = None,
    seed: int = 0,
    x0: tuple[float, float, float, float] | None = None,
) -> Trace:
    """Run the Fig. 7 controller on the simulated bench.

    Parameters
    ----------
    params : PlantParams
        The true plant.
    design : ControllerDesign
        The controller (its ``dt`` is the sampling period).
    T_ref : float, array or callable f(t)
        Joint-torque reference (JTC) or load-side torque reference (LTC) [N m].
    duration : float
        Run length [s], a whole number of periods.
    d_L : float, array or callable, optional
        Load-side disturbance [N m].
    config : BenchConfig, optional
        The bench (default `BenchConfig()`).
    seed : int
        Seed of the motor-torque and torque-sensor noise.
    x0 : 4-tuple, optional
        Initial plant state (default at rest in the middle of the dead zone).

    Returns
    -------
    Trace
        As `twoinertia.engine.simulate`, with ``extra['T_s_measured']`` [N m]
        (torque-sensor reading at ``t_k``) added.

    Raises
    ------
    SimulationError
        As `twoinertia.engine.simulate`: the run diverged, or the supervisor
        stopped the drive before ``config.fault`` started.
    """
    config = BenchConfig() if config is None else config
    check_type("config", config, BenchConfig)
    n = n_steps(duration, design.dt)
    run = bench_run(design, config, check_seed("seed", seed), n)
    fault = config.fault
    sensor_fault = fault if fault is not None and fault.kind == "torque_sensor" else None
    trace = simulate(
        params,
        run.design,
        T_ref,
        duration,
        servo=run.servo,
        d_L=d_L,
        sensors=run.sensors,
        delay=run.delay,
        T_M_noise=run.T_M_noise,
        x0=x0,
        fault=fault if sensor_fault is None else None,
    )
    sensor = LowPass1(config.torque_sensor_cutoff_Hz, design.dt).simulate(trace.T_s)
    noise = _noise(run.sensor_rng, config.torque_sensor_noise_Nm, n)
    if noise is not None:
        sensor = sensor + noise
    if sensor_fault is not None:  # the controller does not read it: only the log changes
        k0, k1 = sensor_fault.samples(design.dt, n)
        sensor[k0:k1] = sensor_fault.reading_Nm
    return _replace(trace, extra={**trace.extra, "T_s_measured": sensor})
