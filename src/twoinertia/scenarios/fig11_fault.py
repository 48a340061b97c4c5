"""The Fig. 11 bench step under a sensor fault: the supervisor's safe stop (not in the paper).

``fig11_fault_jump_bench`` runs the Fig. 11 step on the simulated bench
(eps = 0, load servo, noise seed 0) and, at ``fault_time_s = 0.3 s`` (the
torque settled at 1 N m), offsets the motor encoder by ``jump_counts = 4096``
counts (a flipped bit 12 of the count word, 24.5 mrad at 20 bits): once with
the design's supervisor (`twoinertia.supervisor`), once without. The jump is
below the speed-limit bound (``omega_max dt`` = 83 000 counts) but far above
the motor-model bound on the second difference (about 250 counts here), so
the supervisor flags ``THETA_M_JUMP`` on the faulty sample, holds the last
good command for ``hold_s`` and ramps it to zero over ``ramp_s``; the
unsupervised controller reads the jump as a one-sample motion at 49 rad/s and
kicks the motor to its torque limit, both ways, before it recovers.

Metrics: ``fault_code`` (the latched `twoinertia.supervisor.FaultCode`),
``detection_delay_s`` (first flagged sample minus the fault time),
``peak_motor_torque_Nm`` (applied, whole run), ``peak_command_after_fault_Nm``
and ``peak_joint_torque_after_fault_Nm`` for both runs (suffix
``_unsupervised``), ``final_command_Nm`` (the command at the end of the run)
and ``T_max_Nm`` (the bench's limit).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import (
    STEP_DEFAULTS,
    Case,
    CaseResult,
    design_for,
    design_settings,
    plant_with_eps,
    step_case_ref,
)
from twoinertia.scenarios.claims import Claim
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS"]

NAME = "fig11_fault_jump_bench"


def _after(t: np.ndarray, x: np.ndarray, t0: float) -> float:
    return float(np.max(np.abs(x[t >= t0 - 1e-12])))


def _run(params: PlantParams, s: dict[str, Any]) -> CaseResult:
    from twoinertia.bench import BenchConfig, run_bench
    from twoinertia.faults import Fault
    from twoinertia.supervisor import Supervisor

    design = design_for(params, s)
    t, ref = step_case_ref(s, design.dt)
    plant = plant_with_eps(params, s["eps_mrad"])
    fault = Fault("jump", s["fault_time_s"], encoder=s["encoder"], counts=s["jump_counts"])
    config = BenchConfig(fault=fault)
    traces = {}
    for key, d in (
        ("response", design),
        ("unsupervised", design.replace(supervisor=Supervisor(enabled=False))),
    ):
        traces[key] = run_bench(plant, d, ref, s["duration_s"], config=config, seed=s["seed"])
    tr, bare = traces["response"], traces["unsupervised"]
    t0 = s["fault_time_s"]
    codes = tr.extra["fault_code"]
    hit = np.flatnonzero(codes)
    m = {
        "fault_code": float(codes[hit[0]]) if hit.size else 0.0,
        "detection_delay_s": float(t[hit[0]] - t0) if hit.size else math.nan,
        "peak_motor_torque_Nm": float(np.max(np.abs(tr.T_M))),
        "final_command_Nm": float(abs(tr.extra["T_M_cmd"][-1])),
        "T_max_Nm": float(min(design.T_max, config.T_max)),
    }
    for key, run in (("", tr), ("_unsupervised", bare)):
        m[f"peak_command_after_fault{key}_Nm"] = _after(t, run.extra["T_M_cmd"], t0)
        m[f"peak_joint_torque_after_fault{key}_Nm"] = _after(t, run.T_s, t0)
    return CaseResult(NAME, "Fig. 11 (fault)", traces, m, {**s, **design_settings(design)})


CASES = (
    Case(
        NAME,
        "Fig. 11 (fault)",
        "bench step (Fig. 11) with a motor-encoder jump at 0.3 s: supervised safe stop "
        "vs the unsupervised controller",
        {
            **STEP_DEFAULTS,
            "duration_s": 0.5,
            "eps_mrad": 0.0,
            "seed": 0,
            "fault_time_s": 0.3,
            "jump_counts": 4096,
            "encoder": "motor",
        },
        _run,
    ),
)
CLAIMS: tuple[Claim, ...] = ()
FINDINGS: tuple[Finding, ...] = ()
