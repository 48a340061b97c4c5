"""The backlash validation matrix: cells, random cells, and the evaluation of one cell.

Shared by ``tests/ident/test_backlash_matrix.py`` (a representative subset)
and ``benchmarks/bench_ident.py`` (all of it, printed as tables).

Cells vary one factor at a time around a base (Table I inertias and
stiffness, eps = 6 mrad, triangle at 20 rad/s^2, 20-bit encoders), plus
corners of the ranges combined, plus the two logs of issue 10 on which the
paper's eq. (1) fails (``ISSUE_CELLS``). The reversal speed follows from the
acceleration: the period is the longer of `MIN_PERIOD` and `CROSSINGS_PER_PERIOD`
gap-crossing times ``sqrt(4 eps / a)``, so each contact phase has time to settle.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any

import numpy as np

from ident.generators import ReversalSpec, reversal_log
from twoinertia.ident import Log, identify_backlash

__all__ = [
    "BASE",
    "ISSUE_CELLS",
    "LIMIT_REL",
    "MODEL_REL_STD",
    "cell",
    "evaluate",
    "matrix_cells",
    "random_cells",
]

# The requirement: |bias| <= max(LIMIT_REL * eps, one encoder count).
LIMIT_REL = 0.02
MIN_PERIOD = 0.15  # s
CROSSINGS_PER_PERIOD = 12.0
# Model uncertainty for the coverage runs: relative standard errors of the
# motor-side model handed to the estimator (about what an FRF fit gives), and
# the model is drawn from them.
MODEL_REL_STD = {"J_M": 3e-3, "D_M": 0.1, "K": 3e-3}


def cell(**kw: Any) -> ReversalSpec:
    """A spec with the speed derived from the acceleration (see the module docstring)."""
    s = replace(BASE, **kw)
    if "speed" in kw:
        return s
    period = max(MIN_PERIOD, CROSSINGS_PER_PERIOD * math.sqrt(4.0 * s.eps / s.accel))
    shape = 4.0 if s.reference == "triangle" else 2.0 * math.pi
    return replace(s, speed=s.accel * period / shape)


BASE = ReversalSpec()


def damping_for(spec: ReversalSpec, zeta: float) -> float:
    """Contact damping [N m s/rad] giving the contact mode ``K, J_M J_L/(J_M + J_L)`` ``zeta``."""
    J_L = spec.ratio * spec.J_M
    return 2.0 * zeta * math.sqrt(spec.K * spec.J_M * J_L / (spec.J_M + J_L))


ISSUE_CELLS = {
    # +24 % in the issue: Table I bench, free load, triangle +-2 rad/s with
    # tens of rad/s^2 reversals; the torsion overshoots at each impact and rings.
    "issue: impact ringing": replace(BASE, speed=2.0, accel=33.0),
    # +13 %: heavier, stiffer bench, Coulomb friction on the load, sine reference.
    "issue: Coulomb load, sine": replace(
        BASE, J_M=2e-3, ratio=2.5, K=300.0, speed=1.0, accel=26.0, reference="sine", F_c=0.05
    ),
}


def matrix_cells() -> dict[str, ReversalSpec]:
    """Every cell of the printed matrix, by name."""
    cells: dict[str, ReversalSpec] = {"base": cell()}
    for a in (5.0, 100.0, 500.0):
        cells[f"a={a:g}"] = cell(accel=a)
    for r in (0.3, 5.0):
        cells[f"J_L/J_M={r:g}"] = cell(ratio=r)
    for K in (30.0, 300.0, 1000.0):
        cells[f"K={K:g}"] = cell(K=K)
    for eps in (0.5e-3, 2e-3, 10e-3):
        cells[f"eps={1e3 * eps:g}m"] = cell(eps=eps)
    cells["sine"] = cell(reference="sine")
    cells["16 bit"] = cell(bits=16)
    for nz in (1e-3, 5e-3):
        cells[f"noise={1e3 * nz:g}mNm"] = cell(torque_noise=nz)
    for F_c in (0.01, 0.05):
        cells[f"F_c={F_c:g}"] = cell(F_c=F_c)
    cells["damped contact"] = cell(c_contact=damping_for(BASE, 0.2))
    cells["P-pseudo, delay"] = cell(controller="P-pseudo", delay=True)
    # Corners: the extremes of acceleration, inertia ratio, stiffness and width,
    # with the coarse encoder, full noise, friction and damping on half of them.
    for a in (5.0, 500.0):
        for r in (0.3, 5.0):
            for K in (30.0, 1000.0):
                for eps in (0.5e-3, 10e-3):
                    harsh = (a == 5.0) == (K == 30.0)
                    s = cell(accel=a, ratio=r, K=K, eps=eps)
                    if harsh:
                        s = cell(
                            accel=a,
                            ratio=r,
                            K=K,
                            eps=eps,
                            bits=16,
                            torque_noise=5e-3,
                            F_c=0.05,
                            reference="sine",
                            c_contact=damping_for(s, 0.2),
                        )
                    name = f"corner a={a:g} r={r:g} K={K:g} eps={1e3 * eps:g}m"
                    cells[name + (" harsh" if harsh else "")] = s
    cells.update(ISSUE_CELLS)
    return cells


def random_cells(n: int, seed: int = 2016) -> list[ReversalSpec]:
    """``n`` cells drawn over the matrix ranges (log-uniform where the range is wide)."""
    rng = np.random.default_rng(seed)

    def logu(lo: float, hi: float) -> float:
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))

    out = []
    for i in range(n):
        s = cell(
            accel=logu(5.0, 500.0),
            ratio=logu(0.3, 5.0),
            K=logu(30.0, 1000.0),
            eps=logu(0.5e-3, 10e-3),
            reference=str(rng.choice(["triangle", "sine"])),
            bits=int(rng.choice([16, 20])),
            torque_noise=float(rng.uniform(0.0, 5e-3)),
            F_c=float(rng.choice([0.0, rng.uniform(0.0, 0.05)])),
            controller=str(rng.choice(["PI-backward", "P-pseudo"])),
            delay=bool(rng.integers(2)),
            seed=i,
        )
        if rng.integers(2):
            s = replace(s, c_contact=damping_for(s, float(rng.uniform(0.05, 0.3))))
        out.append(s)
    return out


def evaluate(spec: ReversalSpec, *, model_error: bool = False, seed: int = 0) -> dict[str, Any]:
    """Run the estimators on one generated log and compare with the truth.

    Parameters
    ----------
    spec : ReversalSpec
        The cell.
    model_error : bool
        Hand the estimator a model drawn around the truth with `MODEL_REL_STD`
        (and those standard errors as ``model_std``) instead of the exact one.
    seed : int
        Seed of the model draw.

    Returns
    -------
    dict
        ``bias`` [rad] and ``bias_rel`` per method (NaN where a method failed),
        ``limit`` [rad], ``ok`` (contact within the limit), ``covered`` (the
        contact CI contains the truth), ``ci_half`` [rad], ``seconds``.
    """
    data = reversal_log(spec)
    log = Log(t=data["t"], tau_M=data["tau_M"], theta_M=data["theta_M"], theta_L=data["theta_L"])
    truth = spec.params
    model, model_std = truth, None
    if model_error:
        rng = np.random.default_rng(seed)
        model_std = {k: r * getattr(truth, k) for k, r in MODEL_REL_STD.items()}
        model = truth.replace(
            **{
                k: getattr(truth, k) + s * float(rng.standard_normal())
                for k, s in model_std.items()
            }
        )
    t0 = time.perf_counter()
    res = identify_backlash(log, model=model, model_std=model_std)
    seconds = time.perf_counter() - t0
    out: dict[str, Any] = {"limit": max(LIMIT_REL * spec.eps, spec.count), "seconds": seconds}
    for m in ("contact", "angles", "integral"):
        e = res.estimates.get(m)
        bias = e.eps - spec.eps if e is not None else math.nan
        out[f"bias_{m}"] = bias
        out[f"rel_{m}"] = bias / spec.eps
    c = res.estimates["contact"]
    out["ok"] = abs(out["bias_contact"]) <= out["limit"]
    out["covered"] = c.ci[0] <= spec.eps <= c.ci[1]
    out["ci_half"] = 0.5 * (c.ci[1] - c.ci[0])
    out["n"] = c.n_traversals
    out["cutoff_Hz"] = c.details["cutoff_Hz"]
    return out
