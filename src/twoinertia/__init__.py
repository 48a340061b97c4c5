"""twoinertia: joint torque control and backlash compensation for two-inertia drives.

Implements Yamada, Fujimoto and Terada, "Joint Torque Control for Backlash
Compensation in Two-Inertia System", ISIE 2016: the two-inertia plant with
dead-zone backlash (Fig. 3), its exact sampled-data simulation, and (in the
modules named after them) the controller of Fig. 7, identification and the
reproduction of the paper's figures.
"""

from twoinertia.engine import Measurement, SimulationError, Trace, simulate_plant
from twoinertia.params import ParameterError, PlantParams, load_params, save_params
from twoinertia.sensors import SensorConfig

__all__ = [
    "Measurement",
    "ParameterError",
    "PlantParams",
    "SensorConfig",
    "SimulationError",
    "Trace",
    "load_params",
    "save_params",
    "simulate_plant",
]
__version__ = "0.1.0"
