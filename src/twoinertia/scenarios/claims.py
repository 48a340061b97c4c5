"""How the paper's claims are judged: `Claim`, `StandIn`, the margins, the evaluation.

Each figure module (`twoinertia.scenarios.fig04_05`, ...) states the claims
of its figure in ``CLAIMS`` next to the cases they need; `twoinertia.scenarios`
collects them in order. A claim is checked from case metrics
(``m[case][metric]``) against a margin named here, so that the report and the
docs quote the same numbers. Nothing is tuned to make a claim pass.

Margins
-------
Every margin is derived from a measurement floor of the paper's experiment
or from the physics of the case, never from a value measured today; the
derivation is written beside each constant (and, for margins that depend on
a case's settings, in the case that computes them as a metric). The floors
are the defaults of `twoinertia.bench.BenchConfig` (the tests check that they
agree). One rule serves every comparison of two torques: a difference is a
difference when it exceeds the noise of the instrument that would show it
(the torque sensor for ``T_s``, the motor-torque noise for ``T_M``): "larger"
is ``a >= b + floor``, "lower" is ``a <= b - floor``, "not worse" is
``a <= b + floor``.

Stand-ins
---------
A claim must be able to fail. Each claim names its stand-ins (`StandIn`):
the same metrics with the mechanism the claim credits replaced by a trivial
one (the RFOB estimate by the reference itself, the LDOB feedback off, no
compensation, the other compensation), every number of them computed by a
run. `evaluate` judges the claim on each stand-in too; a stand-in that passes
means the claim cannot tell the mechanism from nothing, and the report says so.

A claim that fails says why where the reason is understood
(``why_if_failed``); that text, like the evidence, is computed from the
metrics and the model, never typed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from twoinertia.params import PlantParams
from twoinertia.scenarios.base import SINE_AMPLITUDE_NM, SINE_FREQ_HZ, STUCK_BAND_NM

__all__ = [
    "Claim",
    "Metrics",
    "StandIn",
    "at_least",
    "at_most",
    "evaluate",
    "quantity",
    "versus",
    "within_resolution",
]

Metrics = Mapping[str, Mapping[str, float]]
"""``m[case][metric]``: the metrics of the cases that ran."""

# --- Measurement floors (twoinertia.bench.BenchConfig defaults) -----------------------------
TORQUE_NOISE_NM = 0.01
"""Torque sensor noise, one standard deviation [N m] (``BenchConfig.torque_sensor_noise_Nm``).

The only instrument that shows ``T_s`` on the bench: a joint-torque difference
smaller than the noise of one of its readings is not a visible difference in
a torque figure. The floor of every ``T_s`` comparison (errors, overshoot,
final values, the RFOB's agreement with the sensor)."""
MOTOR_TORQUE_NOISE_NM = 0.005
"""Noise on the applied motor torque, one standard deviation [N m]
(``BenchConfig.motor_torque_noise_Nm``): the floor of every ``T_M`` comparison."""
STANDARD_ERRORS = 3.0
"""An identified parameter agrees with the truth within this many standard errors of its
fit (the estimate's own noise floor; 3 bounds a Gaussian estimate two-sided at 99.7 %)."""
STUCK_EXTRA_S = STUCK_BAND_NM / (2.0 * math.pi * SINE_FREQ_HZ * SINE_AMPLITUDE_NM)
"""Time [s] the sine reference needs to cross the stuck band (``band / (2 pi f A)``, 4.0 ms).

A response that only lags counts about that long as "stuck" per reversal: sticking
(and its shortening) must last longer than the feature that measures it."""

Check = Callable[[Metrics], tuple[bool, str]]
Why = Callable[[Metrics, PlantParams], str]


@dataclass(frozen=True)
class StandIn:
    """The metrics of a claim with the mechanism it credits replaced by a trivial one.

    Parameters
    ----------
    what : str
        What replaces what, e.g. ``"no compensation in place of the inverse dead zone"``.
    cases : mapping of str to str
        Case judged by the claim -> the case run in its place (all its metrics).
    metrics : mapping of str to mapping of str to str
        Case -> {metric judged: metric of the same case that stands in for it}
        (e.g. the reference's error in place of the RFOB's).
    """

    what: str
    cases: Mapping[str, str] = field(default_factory=dict)
    metrics: Mapping[str, Mapping[str, str]] = field(default_factory=dict)

    @property
    def needs(self) -> tuple[str, ...]:
        """The cases whose metrics the stand-in takes."""
        return tuple(self.cases.values()) + tuple(self.metrics)

    def apply(self, m: Metrics) -> dict[str, Mapping[str, float]]:
        """``m`` with the stand-in's cases and metrics in place of the claim's.

        Parameters
        ----------
        m : mapping
            ``m[case][metric]``, with the cases of `needs`.
        """
        out: dict[str, Mapping[str, float]] = dict(m)
        for judged, other in self.cases.items():
            out[judged] = m[other]
        for case, keys in self.metrics.items():
            row = out[case]
            out[case] = _Overlay({k: row[k2] for k, k2 in keys.items()}, row)
        return out


class _Overlay(Mapping[str, float]):
    """``base`` with some of its values replaced (read-only)."""

    def __init__(self, changes: Mapping[str, float], base: Mapping[str, float]) -> None:
        self._changes, self._base = dict(changes), base

    def __getitem__(self, key: str) -> float:
        return self._changes[key] if key in self._changes else self._base[key]

    def __iter__(self) -> Iterator[str]:
        return iter({**dict.fromkeys(self._base), **self._changes})

    def __len__(self) -> int:
        return len({**dict.fromkeys(self._base), **self._changes})


@dataclass(frozen=True)
class Claim:
    """A statement of the paper, checked from case metrics.

    Parameters
    ----------
    id : str
        Stable identifier, ``figNN_...``.
    figure : str
        Id of the figure of `twoinertia.plots.FIGURES` that shows it.
    statement : str
        The paper's statement (its own numbers, where it gives them).
    cases : tuple of str
        The cases whose metrics it needs; it is checked only when all ran.
    margin : str
        The tolerance in words (built from the named margins).
    check : callable
        ``check(m) -> (passed, evidence)``; ``evidence`` quotes the numbers.
    stand_ins : tuple of StandIn
        The trivial replacements of what the claim credits; each must fail it.
    why_if_failed : callable, optional
        ``why_if_failed(m, params) -> str``: the understood reason, shown when
        the claim fails; computed from the metrics and the model.
    """

    id: str
    figure: str
    statement: str
    cases: tuple[str, ...]
    margin: str
    check: Check
    stand_ins: tuple[StandIn, ...] = ()
    why_if_failed: Why | None = None


def quantity(x: float | None, unit: str = "N m", digits: int = 4) -> str:
    """``x`` with ``digits`` significant digits and its unit; ``NaN`` if not finite.

    Parameters
    ----------
    x : float or None
        The value.
    unit : str
        Its unit, appended after a space.
    digits : int
        Significant digits.
    """
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "NaN"
    return f"{x:.{digits}g} {unit}".rstrip()


def versus(a: Mapping[str, float], b: Mapping[str, float], metric: str, unit: str = "N m") -> str:
    """``"<a> vs <b>"``: one metric of two cases, as `quantity` writes them.

    Parameters
    ----------
    a, b : mapping
        The metrics of the two cases.
    metric : str
        The metric's name.
    unit : str
        Its unit.
    """
    return f"{quantity(a[metric], unit)} vs {quantity(b[metric], unit)}"


def within_resolution(value: float, reference: float, resolution: float) -> bool:
    """Whether ``value`` is ``reference`` as far as a measurement of ``resolution`` tells.

    ``|value - reference| <= resolution``: how an identified quantity is judged
    against the one it should equal, with the identification's own resolution
    (`twoinertia.scenarios.fig06.eps_resolution`).

    Parameters
    ----------
    value, reference : float
        The two values, in one unit.
    resolution : float
        The smallest difference the measurement shows, in that unit.
    """
    return abs(value - reference) <= resolution


LABELS: dict[str, tuple[str, str]] = {
    "stuck_time_s": ("stuck time", "s"),
    "rms_error_Nm": ("RMS error", "N m"),
    "max_error_after_reversal_Nm": ("max error after reversal", "N m"),
    "peak_motor_torque_at_reversal_Nm": ("peak |T_M| at reversals", "N m"),
    "peak_motor_torque_Nm": ("peak |T_M|", "N m"),
    "transient_rms_error_Nm": ("transient RMS error", "N m"),
    # fig07_loops: the design against its criteria, as the report's design table shows it
    "Ms_velocity": ("Ms velocity loop (criterion)", "-"),
    "Ms_jtc": ("Ms torque loop, JTC (criterion)", "-"),
    "Ms_ltc": ("Ms torque loop, LTC (criterion)", "-"),
    "jtc_bench_gain_margin_dB": ("gain margin at T_M, JTC, bench loop", "dB"),
    "jtc_bench_phase_margin_deg": ("phase margin at T_M, JTC, bench loop", "deg"),
    "ltc_bench_gain_margin_dB": ("gain margin at T_M, LTC, bench loop", "dB"),
    "ltc_bench_phase_margin_deg": ("phase margin at T_M, LTC, bench loop", "deg"),
    "step_overshoot_bench_pct": ("1 N m step overshoot, bench loop", "%"),
    "step_overshoot_ideal_pct": ("1 N m step overshoot, ideal loop", "%"),
    "step_settling_bench_s": ("1 N m step settling time (2 %), bench loop", "s"),
    "step_peak_T_M_bench_Nm": ("1 N m step peak |T_M|, bench loop", "N m"),
}
"""How the evidence and the report's design table (`twoinertia.reproduce`) name a metric,
and its unit."""


def _compare(
    a: Mapping[str, float],
    b: Mapping[str, float],
    offsets: Mapping[str, float | tuple[str, float]],
    sign: float,
) -> tuple[bool, str]:
    ok, parts = True, []
    for k, off in offsets.items():
        k_b, off_v = off if isinstance(off, tuple) else (k, off)
        x, y = a[k], b[k_b]
        ok = ok and (sign * (x - y - off_v) <= 0.0)
        name, unit = LABELS[k]
        other = "" if k_b == k else f" ({LABELS[k_b][0]})"
        parts.append(f"{name} {quantity(x, unit)} vs {quantity(y, unit)}{other}")
    return ok, "; ".join(parts)


def at_most(
    a: Mapping[str, float],
    b: Mapping[str, float],
    offsets: Mapping[str, float | tuple[str, float]],
) -> tuple[bool, str]:
    """Whether ``a[k] <= b[k] + offset`` for every metric ``k`` of ``offsets``, and the numbers.

    A negative offset asks for "lower by at least", a positive one "not higher than by".

    Parameters
    ----------
    a, b : mapping
        The metrics of the case judged and of the case it is compared with.
    offsets : mapping
        Metric name (a key of `LABELS`) -> the offset in its unit, or
        ``(metric of b, offset)`` to compare with another metric of ``b``.
    """
    return _compare(a, b, offsets, 1.0)


def at_least(
    a: Mapping[str, float],
    b: Mapping[str, float],
    offsets: Mapping[str, float | tuple[str, float]],
) -> tuple[bool, str]:
    """Whether ``a[k] >= b[k] + offset`` for every metric ``k`` of ``offsets``, and the numbers.

    Parameters
    ----------
    a, b : mapping
        The metrics of the case judged and of the case it is compared with.
    offsets : mapping
        As `at_most`.
    """
    return _compare(a, b, offsets, -1.0)


def evaluate(
    claims: Iterable[Claim], metrics: Metrics, params: PlantParams | None = None
) -> list[dict[str, Any]]:
    """Check every claim whose cases are all in ``metrics`` (the others are skipped).

    Parameters
    ----------
    claims : iterable of Claim
        The claims, in report order.
    metrics : mapping
        ``metrics[case][metric]`` of the cases that ran.
    params : PlantParams, optional
        The plant the cases ran on (default Table I); the failure reasons use it.

    Returns
    -------
    list of dict
        One entry per checked claim: ``id``, ``figure``, ``statement``,
        ``passed``, ``evidence``, ``margin``, ``cases``, ``why_if_failed``
        (empty when it passed) and ``stand_ins``: for each stand-in whose
        cases ran, ``what``, ``passed`` (it must not) and ``evidence``.
    """
    params = PlantParams() if params is None else params
    out = []
    for c in claims:
        if not all(k in metrics for k in c.cases):
            continue
        passed, evidence = c.check(metrics)
        why = "" if passed or c.why_if_failed is None else c.why_if_failed(metrics, params)
        stand_ins = []
        for s in c.stand_ins:
            if all(k in metrics for k in s.needs):
                s_passed, s_evidence = c.check(s.apply(metrics))
                stand_ins.append({"what": s.what, "passed": bool(s_passed), "evidence": s_evidence})
        out.append(
            {
                "id": c.id,
                "figure": c.figure,
                "statement": c.statement,
                "passed": bool(passed),
                "evidence": evidence,
                "margin": c.margin,
                "cases": list(c.cases),
                "why_if_failed": why,
                "stand_ins": stand_ins,
            }
        )
    return out
