"""twoinertia: joint torque control and backlash compensation for two-inertia drives.

Implements Yamada, Fujimoto and Terada, "Joint Torque Control for Backlash
Compensation in Two-Inertia System", ISIE 2016: the two-inertia plant with
dead-zone backlash (Fig. 3) and its exact sampled-data simulation, the
controller of Fig. 7 with its design and analysis, identification from bench
logs, the simulated bench and the reproduction of the paper's figures.

The user-level names below are imported on first use (``import twoinertia``
loads none of numpy, numba, scipy, python-control or matplotlib):

======================  ==============================================================
name                    what
======================  ==============================================================
`PlantParams`           Table I + eps (validated); `load_params`, `save_params` (TOML)
`simulate_plant`        the exact plant under any controller (`Trace`, `Measurement`)
`VelocityPI`, ...       built-in compiled controllers (also `TorqueInput`,
                        `LinearController`, `JointTorqueControl`, `LoadServo`)
`ControllerDesign`      the Fig. 7 controller, composed of its blocks
`design_controller`     gains from bandwidths with the loop's margins checked
`simulate`              the Fig. 7 closed loop, compiled
`loop_report`           margins and closed loop of the sampled-data loop
`RealTimeController`    one sample at a time, for deployment
`run_bench`             the simulated Section V bench (`BenchConfig`)
`read_log`, ...         identification: `estimate_frf`, `fit_two_inertia`,
                        `identify_backlash`, `identify_bench`
`TwoInertiaError`       base of every error raised on purpose (and its kinds)
======================  ==============================================================
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.2.0"

_EXPORTS: dict[str, str] = {
    "PlantParams": "twoinertia.params",
    "load_params": "twoinertia.params",
    "save_params": "twoinertia.params",
    "SensorConfig": "twoinertia.sensors",
    "VelocityEstimator": "twoinertia.sensors",
    "Measurement": "twoinertia.engine",
    "Trace": "twoinertia.engine",
    "simulate_plant": "twoinertia.engine",
    "simulate": "twoinertia.engine",
    "TorqueInput": "twoinertia.engine",
    "VelocityPI": "twoinertia.engine",
    "LinearController": "twoinertia.engine",
    "JointTorqueControl": "twoinertia.engine",
    "LoadServo": "twoinertia.engine",
    "ControllerDesign": "twoinertia.controller",
    "design_controller": "twoinertia.design",
    "loop_report": "twoinertia.analysis",
    "RealTimeController": "twoinertia.realtime",
    "BenchConfig": "twoinertia.bench",
    "run_bench": "twoinertia.bench",
    "Log": "twoinertia.ident",
    "read_log": "twoinertia.ident",
    "estimate_frf": "twoinertia.ident",
    "fit_two_inertia": "twoinertia.ident",
    "identify_backlash": "twoinertia.ident",
    "identify_bench": "twoinertia.ident.bench",
    "TwoInertiaError": "twoinertia.errors",
    "ParameterError": "twoinertia.errors",
    "LogError": "twoinertia.errors",
    "SimulationError": "twoinertia.errors",
    "DesignError": "twoinertia.errors",
}

__all__ = [
    "BenchConfig",
    "ControllerDesign",
    "DesignError",
    "JointTorqueControl",
    "LinearController",
    "LoadServo",
    "Log",
    "LogError",
    "Measurement",
    "ParameterError",
    "PlantParams",
    "RealTimeController",
    "SensorConfig",
    "SimulationError",
    "TorqueInput",
    "Trace",
    "TwoInertiaError",
    "VelocityEstimator",
    "VelocityPI",
    "design_controller",
    "estimate_frf",
    "fit_two_inertia",
    "identify_backlash",
    "identify_bench",
    "load_params",
    "loop_report",
    "read_log",
    "run_bench",
    "save_params",
    "simulate",
    "simulate_plant",
]

if TYPE_CHECKING:  # pragma: no cover
    from twoinertia.analysis import loop_report
    from twoinertia.bench import BenchConfig, run_bench
    from twoinertia.controller import ControllerDesign
    from twoinertia.design import design_controller
    from twoinertia.engine import (
        JointTorqueControl,
        LinearController,
        LoadServo,
        Measurement,
        TorqueInput,
        Trace,
        VelocityPI,
        simulate,
        simulate_plant,
    )
    from twoinertia.errors import (
        DesignError,
        LogError,
        ParameterError,
        SimulationError,
        TwoInertiaError,
    )
    from twoinertia.ident import (
        Log,
        estimate_frf,
        fit_two_inertia,
        identify_backlash,
        read_log,
    )
    from twoinertia.ident.bench import identify_bench
    from twoinertia.params import PlantParams, load_params, save_params
    from twoinertia.realtime import RealTimeController
    from twoinertia.sensors import SensorConfig, VelocityEstimator


def __getattr__(name: str) -> Any:
    """Import a user-level name on first use (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'twoinertia' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
