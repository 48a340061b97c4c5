"""Deployment: C99 sources and FMI 2.0 co-simulation FMUs of the models.

Modules, one job each:

* `plant_c` -- the exact backlash plant as ``twoinertia_plant.h/.c`` (tables
  from `twoinertia.plant.plant_tables`, the event location ported);
* `fmu` -- a generic FMI 2.0 co-simulation FMU builder for fixed-step C models
  (modelDescription.xml, the fmi2 wrapper, binary for this platform, sources);
* `plant_fmu` -- the plant as an FMU, on top of the two above;
* `csource` -- exact C literals and the `string.Template` sources in ``templates/``;
* `compiler` -- the system C compiler (strict C99, exact floating point).

All parameters are fixed at generation time (baked into constant tables);
units are SI, and the timing convention is the one of `twoinertia.plant`.
"""

from twoinertia.export.fmu import FmuModel, FmuVariable, build_fmu
from twoinertia.export.plant_c import plant_c_sources, write_plant_c
from twoinertia.export.plant_fmu import build_plant_fmu, plant_fmu_model

__all__ = [
    "FmuModel",
    "FmuVariable",
    "build_fmu",
    "build_plant_fmu",
    "plant_c_sources",
    "plant_fmu_model",
    "write_plant_c",
]
