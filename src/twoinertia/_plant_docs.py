"""Numpydoc fragments for the plant's arguments, shared by the modules that take them.

Used with `twoinertia._docs.fill_doc` by `twoinertia.model`, `twoinertia.limits`
and `twoinertia.engine`, so ``params`` and ``dt`` read the same everywhere and
are changed in one place.
"""

from __future__ import annotations

__all__ = ["PLANT_DOCS"]

PLANT_DOCS = {
    "params_section": """
        Parameters
        ----------
        params : PlantParams
            The plant.
        """,
    "params_dt": """
        params : PlantParams
            The plant.
        dt : float
            Sampling period [s], > 0.
        """,
    "x0": """
        x0 : tuple of 4 floats, optional
            ``(theta_M, theta_L, omega_M, omega_L)`` [rad, rad, rad/s, rad/s]; defaults
            to all zeros: at rest in the middle of the dead zone.
        """,
}
"""``params_section``: the Parameters section of a function of the plant alone;
``params_dt``: the plant and the sampling period; ``x0``: the initial state."""
