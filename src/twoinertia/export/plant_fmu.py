"""The exact backlash plant as an FMI 2.0 co-simulation FMU.

Inputs ``T_M`` and ``T_ext = T_Lm - d_L`` [N m] (held over each step);
outputs ``theta_M``, ``theta_L`` [rad], ``omega_M``, ``omega_L`` [rad/s] and
the joint torque ``T_s`` [N m] at each communication point, in the timing
convention of `twoinertia.plant` (the outputs at ``t_k`` are the state
before the step that the inputs set at ``t_k`` drive). The plant starts at
rest in the middle of the dead zone.

``J_M, J_L, D_M, D_L, K, eps, c_contact`` appear as fixed parameters with
their values as start values, for the importing tool to show, but they are
structural: the matrix exponentials and guards are computed in Python at
export and baked into the C tables, so the FMU refuses any other value
(export again with ``--params``). The communication step is the ``dt`` the
tables are exact for; another step size is refused with an ``fmi2Error``.
"""

from __future__ import annotations

import os
from pathlib import Path

from twoinertia import __version__
from twoinertia._docs import fill_doc
from twoinertia.params import PAPER_DT, PlantParams
from twoinertia.plant import plant_tables

from .csource import render
from .fmu import DOCS, FmuModel, FmuVariable, build_fmu
from .plant_c import plant_c_sources

__all__ = ["PLANT_FMU_ID", "build_plant_fmu", "plant_fmu_model"]

PLANT_FMU_ID = "twoinertia_plant"
_ADAPTER = "twoinertia_plant_fmu"
PARAMETER_TEXT = {
    "J_M": "motor-side inertia",
    "J_L": "load-side inertia",
    "D_M": "motor-side viscous friction",
    "D_L": "load-side viscous friction",
    "K": "torsional stiffness",
    "eps": "dead-zone half-width (total play 2 eps)",
    "c_contact": "contact damping (0: the paper's pure dead zone)",
}
"""`PlantParams` field -> its description in the FMUs (the controller's nominal plant too)."""
_IO = (
    FmuVariable("T_M", "input", "N m", "motor torque, held over the step"),
    FmuVariable(
        "T_ext", "input", "N m", "external load-side torque T_Lm - d_L, held over the step"
    ),
    FmuVariable("theta_M", "output", "rad", "motor-side angle"),
    FmuVariable("theta_L", "output", "rad", "load-side angle"),
    FmuVariable("omega_M", "output", "rad/s", "motor-side velocity"),
    FmuVariable("omega_L", "output", "rad/s", "load-side velocity"),
    FmuVariable("T_s", "output", "N m", "joint (shaft) torque K dz(theta_M - theta_L)"),
)


def plant_fmu_model(params: PlantParams, dt: float = PAPER_DT) -> FmuModel:
    """The plant FMU's description for `build_fmu`: variables, sources, step ``dt``.

    Parameters
    ----------
    params : PlantParams
        The plant (baked in as structural parameters).
    dt : float
        Sampling period [s]: the FMU's fixed communication step.

    Returns
    -------
    FmuModel
        Ready for `twoinertia.export.fmu.build_fmu`.
    """
    sources = plant_c_sources(params, dt)  # validates params and dt
    dt = plant_tables(params, dt).dt
    units = PlantParams.units()
    parameters = tuple(
        FmuVariable.structural_parameter(
            name,
            units[name],
            f"{PARAMETER_TEXT[name]} (structural: baked into the tables at export)",
            value,
        )
        for name, value in params.to_dict().items()
    )
    for ext in (".h", ".c"):
        sources[_ADAPTER + ext] = render(_ADAPTER + ext, version=__version__)
    return FmuModel(
        model_identifier=PLANT_FMU_ID,
        description=(
            "Two-inertia plant with dead-zone backlash (Yamada, Fujimoto, Terada, ISIE 2016, "
            f"Fig. 3), exact sampled-data propagation over dt = {dt!r} s"
        ),
        variables=_IO + parameters,
        sources=sources,
        adapter_header=_ADAPTER + ".h",
        step_size=dt,
    )


@fill_doc(DOCS)
def build_plant_fmu(params: PlantParams, out: str | os.PathLike[str], dt: float = PAPER_DT) -> Path:
    """Build the plant FMU (`plant_fmu_model`) and write it to ``out``.

    Parameters
    ----------
    params : PlantParams
        The plant.
    {{out}}
    dt : float
        Sampling period [s], the fixed communication step.

    {{returns_out}}
    """
    return build_fmu(plant_fmu_model(params, dt), out)
