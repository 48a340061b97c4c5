"""C99 source of the exact backlash plant: ``twoinertia_plant.h`` and ``twoinertia_plant.c``.

The C code is a port of `twoinertia.plant`'s propagation (fast path through
the matrix exponentials, event location on the Taylor polynomial of the mode's
flow, any number of separations per period) over the very tables the compiled
Python kernels use, read through `twoinertia.plant.plant_tables` and written as
exact double literals. The plant parameters and ``dt`` are therefore fixed at
generation time; the header comment lists them with their units and the
timing convention.
"""

from __future__ import annotations

import os
from pathlib import Path

from twoinertia import __version__
from twoinertia.params import PAPER_DT, PlantParams, check_type
from twoinertia.plant import MAX_EVENTS_PER_STEP, TAYLOR_ORDER, PlantTables, plant_tables

from .csource import c_array, c_double, render, write_sources

__all__ = ["PLANT_HEADER", "PLANT_SOURCE", "plant_c_sources", "write_plant_c"]

PLANT_HEADER = "twoinertia_plant.h"
PLANT_SOURCE = "twoinertia_plant.c"
_MODES = ("mode 0: free", "mode 1: positive contact", "mode 2: negative contact")
_LOCATIONS = (
    "location 0: free, |dtheta| <= eps",
    "location 1: positive contact",
    "location 2: negative contact",
    "location 3: free, dtheta > eps",
    "location 4: free, dtheta < -eps",
)


def _tables_initializer(t: PlantTables) -> str:
    """The designated initialiser of ``twoinertia_plant_coef`` (one member a block)."""
    fields = [
        ("Phi", c_array(t.Phi, _MODES, 2)),
        ("M", c_array(t.M, _MODES, 2)),
        ("G", c_array(t.G, _LOCATIONS, 2)),
        ("Gd", c_array(t.Gd, _LOCATIONS, 2)),
        ("G_end", c_array(t.G_end, _LOCATIONS, 2)),
        ("Gd_end", c_array(t.Gd_end, _LOCATIONS, 2)),
        ("next_location", c_array(t.next_location, None, 2)),
        ("mode", c_array(t.mode, None, 2)),
        ("n_guards", c_array(t.n_guards, None, 2)),
        ("eps", c_double(t.eps)),
        ("K", c_double(t.K)),
        ("c_contact", c_double(t.c_contact)),
        ("h", c_double(t.h)),
        ("n_sub", str(t.n_sub)),
        ("dt", c_double(t.dt)),
        ("linear", "1" if t.linear else "0"),
        ("n_terms", str(t.taylor_order + 1)),
    ]
    return ",\n".join(f"    .{name} = {text}" for name, text in fields)


def plant_c_sources(params: PlantParams, dt: float = PAPER_DT) -> dict[str, str]:
    """The plant's C99 header and source for ``params`` sampled at ``dt``.

    Parameters
    ----------
    params : PlantParams
        The plant (paper Fig. 3); every value is baked into the tables.
    dt : float
        Sampling period [s], > 0: the step ``twoinertia_plant_step`` advances.

    Returns
    -------
    dict
        File name -> text: `PLANT_HEADER` (the types and functions, the baked-in
        values and the timing convention in its comment) and `PLANT_SOURCE`
        (the tables and the propagation).
    """
    check_type("params", params, PlantParams)
    tables = plant_tables(params, dt)
    header = render(
        PLANT_HEADER,
        version=__version__,
        **{k: repr(float(v)) for k, v in params.to_dict().items()},
        dt=repr(tables.dt),
        h=repr(tables.h),
        n_sub=tables.n_sub,
        max_terms=TAYLOR_ORDER + 1,
        max_events=MAX_EVENTS_PER_STEP,
    )
    source = render(PLANT_SOURCE, version=__version__, tables=_tables_initializer(tables))
    return {PLANT_HEADER: header, PLANT_SOURCE: source}


def write_plant_c(
    params: PlantParams, out_dir: str | os.PathLike[str], dt: float = PAPER_DT
) -> list[Path]:
    """Generate the plant's C sources (`plant_c_sources`) and write them into ``out_dir``.

    Parameters
    ----------
    params : PlantParams
        The plant.
    out_dir : str or PathLike
        Directory, created if missing; existing files of the same names are replaced.
    dt : float
        Sampling period [s].

    Returns
    -------
    list of Path
        The header and the source file.
    """
    return write_sources(plant_c_sources(params, dt), out_dir)
