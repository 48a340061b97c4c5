"""Fig. 7: the sampled-data loop of the designed controller (Sections III-IV).

One case, ``fig07_loops``: the loop analyses (`twoinertia.analysis.loop_report`)
of the controller that every other case runs (`base_design`), on the linear
plant (eps = 0) with the one-sample computation delay, broken at the
motor-torque input:

* ``jtc_delay``, ``ltc_delay`` -- joint-torque and load-side torque control,
  ideal velocities;
* ``jtc_bench``, ``ltc_bench`` -- the same with the velocities the controller
  estimates itself (`twoinertia.controller.ControllerDesign.sensors`: the
  pseudo-differential the bench and the real-time controller run);
* ``ltc_ldob_at_rfob_delay``, ``ltc_ldob_at_rfob_bench`` -- load-side torque
  control with the LDOB at the RFOB's cutoff (the paper states no LDOB
  cutoff), the candidate `twoinertia.design.design_controller` tries first.

Each analysis ``<loop>`` gives the metrics ``<loop>_<quantity>`` for the
quantities of `twoinertia.analysis.LoopReport.to_dict` (``stable`` as 1 or 0)
and the data array ``<loop>_poles`` (complex closed-loop poles);
`loop_reports` turns a result back into the ``LoopReport.to_dict`` form of
metrics.json's ``design`` block. The paper claims nothing about margins, so
there is no claim; the finding is that the LDOB cutoff must be lowered.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import CaseResult, DataResult, base_design, data_case
from twoinertia.scenarios.claims import Claim, Metrics
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS", "DESIGN_LOOPS", "QUANTITIES", "loop_reports"]

NAME = "fig07_loops"
QUANTITIES = (
    "stable",
    "max_pole_radius",
    "gain_margin_dB",
    "phase_margin_deg",
    "gain_crossover_Hz",
    "phase_crossover_Hz",
    "sensitivity_peak",
)
"""The scalar fields of `twoinertia.analysis.LoopReport.to_dict`, in its order."""
DESIGN_LOOPS = ("jtc_delay", "ltc_delay", "jtc_bench", "ltc_bench")
"""The loops of the design itself (metrics.json ``design`` block, as ``loop_<name>``)."""


def _run(params: PlantParams, s: dict[str, Any]) -> DataResult:
    # The loop analysis is python-control's: imported when the case runs.
    from twoinertia.analysis import loop_report

    design = base_design(params)
    linear = params.replace(eps=0.0)
    ltc = design.replace(mode="ltc")
    probe = ltc.replace(f_ldob_Hz=design.f_rfob_Hz)
    loops = {
        "jtc_delay": (design, None),
        "ltc_delay": (ltc, None),
        "jtc_bench": (design, design.sensors()),
        "ltc_bench": (ltc, ltc.sensors()),
        "ltc_ldob_at_rfob_delay": (probe, None),
        "ltc_ldob_at_rfob_bench": (probe, probe.sensors()),
    }
    metrics: dict[str, float] = {"f_ldob_Hz": design.f_ldob_Hz, "f_rfob_Hz": design.f_rfob_Hz}
    data: dict[str, np.ndarray] = {}
    for name, (d, sensors) in loops.items():
        rep = loop_report(d, linear, True, sensors)
        summary = rep.to_dict()
        metrics.update({f"{name}_{q}": float(summary[q]) for q in QUANTITIES})
        data[f"{name}_poles"] = np.asarray(rep.poles, dtype=complex)
    settings = {**s, "delay": True, "eps_mrad": 0.0}
    return metrics, settings, data


CASES = (
    data_case(
        NAME,
        "Fig. 7",
        "loop analysis of the designed controller (one-sample delay, eps = 0): JTC and LTC, "
        "ideal and pseudo-differential velocities, and LTC with the LDOB at the RFOB cutoff",
        {},
        _run,
    ),
)
CLAIMS: tuple[Claim, ...] = ()


def loop_reports(result: CaseResult) -> dict[str, dict[str, Any]]:
    """The design's loops of a ``fig07_loops`` result, as ``LoopReport.to_dict`` entries.

    Parameters
    ----------
    result : CaseResult
        The result of ``fig07_loops``.

    Returns
    -------
    dict
        ``{"loop_jtc_delay": {...}, ...}`` for `DESIGN_LOOPS`.
    """
    out: dict[str, dict[str, Any]] = {}
    for name in DESIGN_LOOPS:
        entry: dict[str, Any] = {q: result.metrics[f"{name}_{q}"] for q in QUANTITIES}
        entry["stable"] = bool(entry["stable"])
        entry["poles"] = [[float(z.real), float(z.imag)] for z in result.data[f"{name}_poles"]]
        out[f"loop_{name}"] = entry
    return out


def _loop_state(m: Mapping[str, float], name: str) -> str:
    if m[f"{name}_stable"]:
        return f"has Ms {m[f'{name}_sensitivity_peak']:.1f}"
    return f"is unstable (max |pole| {m[f'{name}_max_pole_radius']:.3f})"


def _ldob_finding(params: PlantParams, m: Metrics) -> dict[str, str]:
    from twoinertia.design import MAX_MS

    r = m[NAME]
    probe, f_ldob = r["f_rfob_Hz"], r["f_ldob_Hz"]
    if f_ldob < probe:
        rule = (
            f"design_controller lowers the LDOB to the highest cutoff meeting its rule "
            f"Ms <= {MAX_MS:g} in LTC on the bench's loop, used in both modes."
        )
    else:
        rule = f"that meets design_controller's rule Ms <= {MAX_MS:g}, so the LDOB keeps it."
    return {
        "topic": "LDOB cutoff (Section III-C; not stated)",
        "paper": "not given",
        "ours": f"f_ldob = {f_ldob:g} Hz",
        "comment": f"with a {probe:g} Hz LDOB (the RFOB's cutoff) the LTC loop with the "
        f"one-sample delay {_loop_state(r, 'ltc_ldob_at_rfob_delay')} with ideal velocities "
        f"and {_loop_state(r, 'ltc_ldob_at_rfob_bench')} with the bench's pseudo-differential "
        f"velocities; {rule}",
    }


FINDINGS = (Finding("ldob_cutoff", (NAME,), _ldob_finding),)
