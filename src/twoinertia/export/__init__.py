"""Deployment: C99 sources and FMI 2.0 co-simulation FMUs of the models.

Modules, one job each:

* `plant_c` -- the exact backlash plant as ``twoinertia_plant.h/.c`` (tables
  from `twoinertia.plant.plant_tables`, the event location ported);
* `controller_c` -- the Fig. 7 controller as ``twoinertia_controller.h/.c``
  (`ControllerDesign.coef` and the `COEF`/`STATE` layouts of
  `twoinertia.controller`, the kernels ported);
* `fmu` -- a generic FMI 2.0 co-simulation FMU builder for fixed-step C models
  (modelDescription.xml, the fmi2 wrapper, binary for this platform, sources);
* `plant_fmu`, `controller_fmu` -- the two models as FMUs, on top of the above;
* `design_file` -- a `ControllerDesign` as a TOML or JSON file, and back;
* `csource` -- exact C literals and the `string.Template` sources in ``templates/``;
* `compiler` -- the system C compiler (strict C99, exact floating point).

All parameters are fixed at generation time (baked into constant tables);
units are SI, and the timing convention is the one of `twoinertia.plant`.
"""

from twoinertia.export.controller_c import controller_c_sources, write_controller_c
from twoinertia.export.controller_fmu import build_controller_fmu, controller_fmu_model
from twoinertia.export.design_file import load_design, save_design
from twoinertia.export.fmu import FmuModel, FmuVariable, build_fmu
from twoinertia.export.plant_c import plant_c_sources, write_plant_c
from twoinertia.export.plant_fmu import build_plant_fmu, plant_fmu_model

__all__ = [
    "FmuModel",
    "FmuVariable",
    "build_controller_fmu",
    "build_fmu",
    "build_plant_fmu",
    "controller_c_sources",
    "controller_fmu_model",
    "load_design",
    "plant_c_sources",
    "plant_fmu_model",
    "save_design",
    "write_controller_c",
    "write_plant_c",
]
