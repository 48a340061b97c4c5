"""The paper's figures as named, parameterised cases.

``CASES`` maps a case name (``figNN_...``) to its `Case`; ``CASES[name].run(
params, **overrides)`` returns a `CaseResult` (traces, metrics, settings). One
module per figure group:

========================  ==============================================================
module                    cases
========================  ==============================================================
`fig04_05`                ``fig04_frf``: analytic vs bench-measured FRFs, fitted model
`fig06`                   ``fig06_backlash``: eps identified on the bench
`fig08`                   ``fig08_step_free``, ``fig08_step_servo`` (ideal simulation)
`fig09`                   ``fig09_sine_nocomp``, ``_invdz``, ``_linear`` (ideal, servo on)
`fig10`                   ``fig10_disturbance_jtc``, ``_ltc`` (ideal)
`fig11_15`                ``fig11_step_bench``, ``fig12_sine_nocomp_bench``,
                          ``fig13_sine_invdz_bench``, ``fig15_disturbance_{jtc,ltc}_bench``
`fig16`                   ``fig16_models``: compensation model curves
`fig17_18`                ``fig17_sine_sigmoid_{paper,tuned}_bench``
========================  ==============================================================

The settings shared by compared cases (amplitudes, frequencies, the one
controller design) and the metric definitions are in `twoinertia.scenarios.base`.
"""

from __future__ import annotations

from twoinertia.params import ParameterError
from twoinertia.scenarios import fig04_05, fig06, fig08, fig09, fig10, fig11_15, fig16, fig17_18
from twoinertia.scenarios.base import Case, CaseResult, base_design

__all__ = ["CASES", "Case", "CaseResult", "base_design", "get_case"]

CASES: dict[str, Case] = {
    c.name: c
    for module in (fig04_05, fig06, fig08, fig09, fig10, fig11_15, fig16, fig17_18)
    for c in module.CASES
}


def get_case(name: str) -> Case:
    """The case called ``name``; `ParameterError` naming the known cases otherwise."""
    try:
        return CASES[name]
    except KeyError:
        raise ParameterError(f"unknown case {name!r}; known cases: {', '.join(CASES)}") from None
