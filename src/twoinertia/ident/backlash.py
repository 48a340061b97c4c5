"""Backlash width from drive-side reversals (paper Section II-C, eq. (1), Fig. 6).

`identify_backlash` reports three estimates of the dead-zone half-width
``eps`` side by side:

``"contact"`` (`twoinertia.ident.contact`, the default when a model is given)
    The backlash angle ``dtheta - (T_s - c domega)/K`` with ``T_s`` from the
    motor-side model (as the RFOB estimates it) sits at ``+-eps`` in contact
    whatever the load torque; ``eps`` is half the distance between its plateau
    levels. Needs ``J_M, D_M, K`` (and ``c_contact``) from a parameter file or
    an FRF fit.
``"angles"``, ``"integral"`` (`twoinertia.ident.eq1`, the paper's eq. (1))
    ``|dtheta(t2) - dtheta(t1)|`` and the integral of the torsion velocity
    between separation and contact, both detected from the angles alone. They
    count elastic deflection: the impact compression ``v_rel sqrt(J_eff/K)``
    and part of ``T_s/K`` at separation. Without a model they are all there is;
    the result's notes then say how large that bias is expected to be.

Validation (``benchmarks/bench_ident.py``; full tables in ``docs/identification.md``)
----------------------------------------------------------------------------------
Reversal logs from generators independent of these estimators
(``tests/ident/generators.py``: the exact backlash plant stepped under P and PI
velocity loops written there, load Coulomb friction by a per-sample Karnopp
model), 38 cells over accelerations 5-500 rad/s^2, J_L/J_M 0.3-5, K 30-1000
N m/rad, eps 0.5-10 mrad, triangle and sine references, 16/20-bit encoders,
torque noise 0-5e-3 N m, load Coulomb friction 0-0.05 N m, pure and damped
contact. Bias in % of eps (contact: true model; requirement max(2 % eps,
one count))::

    cell                           contact   angles (eq. 1)   integral (eq. 1)
    base (Table I, 20 rad/s^2)       +0.00      +10.1             +10.0
    a = 100 rad/s^2                  +0.01      +45.6             +45.3
    a = 500 rad/s^2                  +0.02      no traversal      no traversal
    K = 30 N m/rad                   -0.02      +30.9             +30.9
    K = 1000 N m/rad                 +0.00       +2.6              +2.3
    eps = 0.5 mrad                   +0.09      no traversal      no traversal
    load Coulomb 0.05 N m            -0.00      +20.2             +20.0
    16-bit encoders                  -0.05       -0.1              -0.4
    issue: impact ringing            -0.01      +21.5             +21.4
    issue: Coulomb load, sine        -0.01      +13.0             +12.8
    impact chatter (a=5, J_L/J_M=0.3,
      K=1000, eps=0.5 mrad)          +0.10      -1.3              -2.1

All 38 cells meet the requirement. In the chatter cell the light load never
settles on the flank (the gear is open two thirds of the time in the settled
windows); the contact levels count only the closed samples there (the plain
window means gave -2.79 %). The 95 % interval of the contact estimate covered
the truth in 96.5 % of 200 random cells with the exact model and 94.5 % with
a model drawn from its stated standard errors.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar, overload

from twoinertia.errors import LogError, ParameterError
from twoinertia.ident._stats import two_levels
from twoinertia.ident.contact import ContactSignals, contact_estimate
from twoinertia.ident.eq1 import paper_estimates
from twoinertia.ident.estimates import BacklashEstimate, num
from twoinertia.ident.logs import Log
from twoinertia.params import PlantParams

__all__ = ["METHODS", "BacklashEstimate", "BacklashResult", "identify_backlash"]

METHODS = ("contact", "angles", "integral")


T = TypeVar("T")


class _OfChosen(Generic[T]):
    """Attribute ``name`` of a result's chosen estimate (`BacklashResult.chosen`), read-only."""

    def __init__(self, name: str) -> None:
        self.name = name

    @overload
    def __get__(self, result: None, owner: type) -> _OfChosen[T]: ...
    @overload
    def __get__(self, result: BacklashResult, owner: type) -> T: ...
    def __get__(self, result: BacklashResult | None, owner: type) -> _OfChosen[T] | T:
        return self if result is None else getattr(result.chosen, self.name)


@dataclass(frozen=True, eq=False)
class BacklashResult:
    """Identified backlash: the default estimate, with every method's beside it.

    Attributes
    ----------
    method : str
        The method of the result: ``"contact"``, ``"angles"`` or ``"integral"``.
    levels : (float, float)
        The two contact levels of ``theta_M - theta_L`` [rad] (include ``T_s/K``).
    estimates : dict of str to BacklashEstimate
        Every method that could run (``"contact"`` only with a model), ``method``
        among them.
    notes : list of str
        Remarks, among them the expected bias of the paper's methods.
    signals : ContactSignals or None
        Backlash angle and torque of the contact estimate, for plots.
    chosen : BacklashEstimate
        ``estimates[method]``, whose values the next attributes are.
    eps : float
        Dead-zone half-width by ``method`` [rad].
    eps_std : float
        Standard deviation of one traversal's half-width [rad] (NaN for one traversal).
    eps_ci : (float, float)
        95 % confidence interval of ``eps`` [rad] (see `BacklashEstimate.ci`).
    traversals : list of (float, float, float)
        Per accepted crossing of ``method``: ``t1`` [s], ``t2`` [s], width ``2 eps`` [rad].
    n_traversals, n_rejected : int
        Crossings used and not used by ``method``.
    """

    method: str
    levels: tuple[float, float]
    estimates: dict[str, BacklashEstimate]
    notes: list[str] = field(default_factory=list)
    signals: ContactSignals | None = None

    eps = _OfChosen[float]("eps")
    eps_std = _OfChosen[float]("eps_std")
    eps_ci = _OfChosen[tuple[float, float]]("ci")
    traversals = _OfChosen[list[tuple[float, float, float]]]("traversals")
    n_traversals = _OfChosen[int]("n_traversals")
    n_rejected = _OfChosen[int]("n_rejected")

    def __post_init__(self) -> None:
        if self.method not in self.estimates:
            raise ParameterError(
                f"method {self.method!r} has no estimate; estimates: {', '.join(self.estimates)}"
            )

    @property
    def chosen(self) -> BacklashEstimate:
        """The estimate of ``method``."""
        return self.estimates[self.method]

    def to_dict(self) -> dict[str, Any]:
        """SI floats for JSON (NaN becomes None); every method under ``estimates``."""
        return {
            "eps": num(self.eps),
            "eps_std": num(self.eps_std),
            "eps_ci": [num(v) for v in self.eps_ci],
            "n_traversals": self.n_traversals,
            "n_rejected": self.n_rejected,
            "method": self.method,
            "levels": [num(v) for v in self.levels],
            "traversals": [
                {"t1": num(a), "t2": num(b), "width": num(w)} for a, b, w in self.traversals
            ],
            "estimates": {k: e.to_dict() for k, e in self.estimates.items()},
            "notes": list(self.notes),
        }


def identify_backlash(
    log: Log,
    *,
    model: PlantParams | None = None,
    model_std: Mapping[str, float] | None = None,
    method: str | None = None,
    cutoff_Hz: float | None = None,
    smooth: float = 2.5e-3,
    v_frac: float = 0.05,
) -> BacklashResult:
    """Identify the dead-zone half-width ``eps`` from a log with drive-side reversals.

    Parameters
    ----------
    log : Log
        Record of drive-side velocity control reversing the motor, so that
        ``theta_M - theta_L`` crosses the gap back and forth (Fig. 6).
    model : PlantParams, optional
        Motor-side model and gear (``J_M``, ``D_M``, ``K``, ``c_contact``; its
        ``eps`` is ignored), e.g. from `twoinertia.ident.fit_two_inertia`.
        Enables the unbiased ``"contact"`` method.
    model_std : mapping of str to float, optional
        Standard errors of ``J_M, D_M, K, c_contact`` [SI], propagated into the
        confidence interval of ``"contact"``.
    method : {"contact", "angles", "integral"}, optional
        The method of the headline ``eps``. Default ``"contact"`` with a model,
        else ``"angles"`` (the paper's).
    cutoff_Hz : float, optional
        RFOB low-pass cutoff of the contact method [Hz]; default matched to
        the contact phases (`twoinertia.ident.contact.auto_cutoff`).
    smooth : float
        Savitzky-Golay window of the paper's methods [s].
    v_frac : float
        Velocity threshold of the paper's methods, fraction of the peak [-].

    Returns
    -------
    BacklashResult

    Raises
    ------
    LogError
        If the log has no usable gap crossing (no reversal, no backlash, or
        crossings cut off by the ends of the record), or is too short.
    ParameterError
        For an unknown method, or ``"contact"`` without a model.
    """
    if method is not None and method not in METHODS:
        raise ParameterError(f"method must be one of {list(METHODS)}, got {method!r}")
    if method == "contact" and model is None:
        raise ParameterError(
            "method 'contact' needs the motor-side model: pass model=PlantParams(...)"
        )
    chosen = method or ("contact" if model is not None else "angles")
    estimates: dict[str, BacklashEstimate] = {}
    signals = None
    notes: list[str] = []
    if model is not None:
        estimates["contact"], signals = contact_estimate(
            log, model, model_std=model_std, cutoff_Hz=cutoff_Hz
        )
    try:
        paper, levels, impact = paper_estimates(log, smooth=smooth, v_frac=v_frac)
    except LogError as exc:
        if model is None or method in ("angles", "integral"):
            raise
        notes.append(f"the paper's eq. (1) found no traversal: {exc}")
        levels = _dtheta_levels(log)
    else:
        estimates.update(paper)
        notes += _notes(estimates, levels, impact, model)
    return BacklashResult(
        method=chosen, levels=levels, estimates=estimates, notes=notes, signals=signals
    )


def _dtheta_levels(log: Log) -> tuple[float, float]:
    lo, hi, _ = two_levels(log.dtheta)
    return lo, hi


def _notes(
    estimates: dict[str, BacklashEstimate],
    levels: tuple[float, float],
    impact: dict[str, float],
    model: PlantParams | None,
) -> list[str]:
    notes = []
    for e in estimates.values():
        if e.n_rejected:
            notes.append(f"{e.method}: {e.n_rejected} crossing(s) or plateau(s) not used")
        if e.n_traversals < 2:
            notes.append(f"{e.method}: fewer than two traversals: no spread, no interval")
    eps = estimates["angles"].eps
    v_rel, f_ring = impact["v_rel"], impact["f_ring_Hz"]
    deflection = 0.5 * (levels[1] - levels[0]) - eps
    if model is not None:
        c = estimates["contact"]
        for m in ("angles", "integral"):
            e = estimates[m]
            notes.append(
                f"{m} (paper, eq. (1)): {1e3 * e.eps:.4g} mrad, {100 * (e.eps / c.eps - 1):+.1f} %"
                " against contact: elastic deflection counted at t1/t2"
            )
        return notes
    if math.isfinite(f_ring) and f_ring > 0:
        comp = v_rel / (2.0 * math.pi * f_ring)
        notes.append(
            f"no model: eps from the paper's eq. (1), biased high by the impact compression"
            f" v_rel sqrt(J_eff/K) ~ v_rel / (2 pi f_c) = {1e3 * comp:.3g} mrad"
            f" ({100 * comp / eps:.0f} % of eps; v_rel = {v_rel:.3g} rad/s at contact,"
            f" contact ringing at f_c = {f_ring:.3g} Hz)"
        )
    else:
        notes.append(
            f"no model: eps from the paper's eq. (1), biased high by the impact compression"
            f" v_rel sqrt(J_eff/K) (v_rel = {v_rel:.3g} rad/s at contact; no ringing seen to"
            " estimate sqrt(J_eff/K))"
        )
    notes.append(
        f"and by up to the deflection T_s/K at separation: the contact levels lie"
        f" {1e3 * deflection:.3g} mrad outside +-eps ({100 * deflection / eps:.0f} % of eps);"
        " give the motor-side model (params or an FRF fit) for the unbiased 'contact' estimate"
    )
    return notes
