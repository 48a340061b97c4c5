"""The paper's figures as named, parameterised cases, with the claims that judge them.

``CASES`` maps a case name (``figNN_...``) to its `Case`; ``CASES[name].run(
params, **overrides)`` returns a `CaseResult` (traces, metrics, settings, data).
``CLAIMS`` holds the paper's statements checked on the case metrics
(`check_claims`), ``FINDINGS`` where the paper does not add up
(`discrepancies`). One module per figure group owns its cases, its claims and
its findings:

========================  ==============================================================
module                    cases
========================  ==============================================================
`fig04_05`                ``fig04_frf``: analytic vs bench-measured FRFs, fitted model
`fig06`                   ``fig06_backlash``: eps identified on the bench
`fig07`                   ``fig07_loops``: loop analysis of the designed controller
`fig08`                   ``fig08_step_free``, ``fig08_step_servo`` (ideal simulation),
                          ``fig08_bandwidth`` (both against the velocity-loop bandwidth)
`fig09`                   ``fig09_sine_nocomp``, ``_invdz``, ``_linear`` (ideal, servo on)
`fig10`                   ``fig10_disturbance_jtc``, ``_ltc``, ``_jtc_ff_only`` (ideal)
`fig11_15`                ``fig11_step_bench``, ``fig12_sine_nocomp_bench``,
                          ``fig13_sine_invdz_bench``, ``fig15_disturbance_{jtc,ltc}_bench``,
                          ``fig15_disturbance_jtc_ff_only_bench``
`fig16`                   ``fig16_models``: compensation model curves
`fig17_18`                ``fig17_sine_sigmoid_{paper,tuned}_bench``
========================  ==============================================================

The settings shared by compared cases (amplitudes, frequencies, the one
controller design) and the metric definitions are in `twoinertia.scenarios.base`,
the claims' margins (derived from the bench's measurement floors) and their
stand-ins in `twoinertia.scenarios.claims`. The ``_ff_only`` cases are
stand-ins: the JTC runs without the joint-torque feedback, which the JTC
claims must tell apart from JTC. Importing this package
does not import matplotlib, python-control or scipy.signal: the cases import
what they run when they run.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from twoinertia.params import ParameterError, PlantParams
from twoinertia.scenarios import claims as _claims
from twoinertia.scenarios import (
    fig04_05,
    fig06,
    fig07,
    fig08,
    fig09,
    fig10,
    fig11_15,
    fig16,
    fig17_18,
)
from twoinertia.scenarios import findings as _findings
from twoinertia.scenarios.base import Case, CaseResult, base_design
from twoinertia.scenarios.claims import Claim, Metrics, StandIn
from twoinertia.scenarios.findings import Finding

__all__ = [
    "CASES",
    "CLAIMS",
    "FINDINGS",
    "Case",
    "CaseResult",
    "Claim",
    "Finding",
    "StandIn",
    "base_design",
    "check_claims",
    "discrepancies",
    "get_case",
]

_MODULES = (fig04_05, fig06, fig07, fig08, fig09, fig10, fig11_15, fig16, fig17_18)

CASES: dict[str, Case] = {c.name: c for module in _MODULES for c in module.CASES}
CLAIMS: tuple[Claim, ...] = tuple(c for module in _MODULES for c in module.CLAIMS)
FINDINGS: tuple[Finding, ...] = tuple(f for module in _MODULES for f in module.FINDINGS)


def get_case(name: str) -> Case:
    """The case called ``name``; `ParameterError` naming the known cases otherwise.

    Parameters
    ----------
    name : str
        A key of `CASES`.
    """
    try:
        return CASES[name]
    except KeyError:
        raise ParameterError(f"unknown case {name!r}; known cases: {', '.join(CASES)}") from None


def check_claims(metrics: Metrics, params: PlantParams | None = None) -> list[dict[str, Any]]:
    """Evaluate every claim of `CLAIMS` whose cases are in ``metrics`` (others are skipped).

    Parameters
    ----------
    metrics : mapping
        ``metrics[case][metric]`` of the cases that ran.
    params : PlantParams, optional
        The plant they ran on (default Table I); the failure reasons use it.
    """
    return _claims.evaluate(CLAIMS, metrics, params)


def discrepancies(
    params: PlantParams, metrics: Metrics, claims: Iterable[Mapping[str, Any]]
) -> list[dict[str, str]]:
    """Where the paper does not add up: the `FINDINGS` whose cases ran, then every failed claim.

    Parameters
    ----------
    params : PlantParams
        The plant the cases ran on.
    metrics : mapping
        ``metrics[case][metric]`` of the cases that ran.
    claims : iterable of dict
        The checked claims (`check_claims`).
    """
    return _findings.rows(FINDINGS, params, metrics, claims)
