"""What an input may be: the physical plausibility envelope, the size limit, the force switch.

Every check of a value's *plausibility* lives here, so the parameter files,
the engine, the cases and the command line judge a plant by one envelope.
Two kinds of limits:

* **Hard** (never overridable): a value that is not a finite real number, or
  a plant whose model rates overflow float arithmetic (`check_representable`:
  ``1/J``, ``K/J``, ``D/J`` and their squares must be finite and nonzero
  normal numbers, so ``K = 1e300``, ``J_M = 1e-300`` or ``J = 1e300`` fail),
  a run that does not fit in memory (`check_samples`), a negative random seed.
  They raise `ParameterError`.
* **Plausibility** (overridable): values outside the orders of magnitude a
  drive can have, `ENVELOPE`, and a resonance at or above the Nyquist
  frequency ``1/(2 dt)`` of the sampling period. They raise `ParameterError`
  (`LogError` for a log) whose message names the field, the value and the
  envelope and ends with "use --force to override"; with ``force=True``, or
  inside ``with forced():`` (what the command line's ``--force`` does), they
  emit a `PlausibilityWarning` instead and the work goes on.

The envelope (SI units)
-----------------------
=========  =====================  ==============================================
field      plausible range        why
=========  =====================  ==============================================
J_M, J_L   1e-8 .. 1e5 kg m^2     a micro-motor's rotor to a rolling-mill drive
K          1e-2 .. 1e9 N m/rad    a soft lab coupling to a large steel shaft
D_M, D_L   0 .. 1e4 N m s/rad     viscous friction; above it a drive cannot turn
c_contact  0 .. 1e4 N m s/rad     as the friction
eps        0 .. 0.1 rad           dead-zone half-width, well below a revolution
                                  (0.1 rad = 5.7 deg of play each way; a gear
                                  has tens of arc minutes at most)
resonance  below 1/(2 dt)         a sampled controller cannot see a faster mode
=========  =====================  ==============================================

A run of ``n`` samples is refused before anything is allocated when
``n * BYTES_PER_SAMPLE`` exceeds the memory available (`check_samples`).

Logs (checked by `twoinertia.ident.logs.read_log`, plausibility: ``force`` warns)
----------------------------------------------------------------------------------
* the sample step within `LOG_DT` (1e-7 .. 0.1 s): a step of 0.5 s is a time
  column in milliseconds;
* the torsion angle ``theta_M - theta_L`` spanning at most `LOG_MAX_TWIST_SPAN_RAD`
  (0.5 rad: twice the largest plausible eps plus the elastic twist): more is
  angles in degrees or encoder counts;
* angle steps that are whole numbers (counts without ``encoder_bits``) or
  multiples of ``360 / 2**b`` degrees (degrees of a b-bit encoder);
* no two of the columns read holding identical values (a copied column).
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import math
import numbers
import os
import sys
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from twoinertia._docs import fill_doc
from twoinertia._plant_docs import PLANT_DOCS
from twoinertia.errors import ParameterError, TwoInertiaError

if TYPE_CHECKING:  # pragma: no cover
    from twoinertia.params import PlantParams

__all__ = [
    "BYTES_PER_SAMPLE",
    "ENVELOPE",
    "FORCE_HINT",
    "LOG_DT",
    "LOG_MAX_TWIST_SPAN_RAD",
    "MAX_FIT_RESIDUAL",
    "PlausibilityWarning",
    "Range",
    "available_memory",
    "check_fit",
    "check_frequency",
    "check_plant",
    "check_representable",
    "check_resonance",
    "check_samples",
    "check_seed",
    "check_settings",
    "default_dt",
    "forced",
    "implausible",
    "is_forced",
]

FORCE_HINT = "use --force to override (force=True in Python)"

BYTES_PER_SAMPLE = 1024
"""Upper bound of the memory one simulated sample costs [byte]: the engine's log,
the controller's extra signals, the inputs, the trace and the copies the metrics
make. Measured peaks (tracemalloc, 8 s runs): 200-220 B a sample for the closed-loop
cases, 806 B for `twoinertia.ident.experiments.frf_experiment` (multisine synthesis)."""

LOG_MAX_TWIST_SPAN_RAD = 0.5
"""Largest plausible peak-to-peak torsion angle ``theta_M - theta_L`` of a log [rad]."""

MAX_FIT_RESIDUAL = 0.5
"""Largest relative residual of a two-inertia fit taken as a fit [-] (good fits: < 0.1;
a log without usable excitation gives about 1)."""

_RATE_MAX = math.sqrt(sys.float_info.max)  # a rate whose square is still finite


class PlausibilityWarning(UserWarning):
    """An implausible value accepted because the check was forced."""


@dataclass(frozen=True)
class Range:
    """A plausible closed interval ``[lo, hi]`` of one quantity.

    Parameters
    ----------
    lo, hi : float
        Bounds in ``unit``.
    unit : str
        SI unit of the quantity.
    why : str
        What the bounds stand for (shown in the message).
    """

    lo: float
    hi: float
    unit: str
    why: str

    def __contains__(self, value: object) -> bool:
        return isinstance(value, (int, float)) and self.lo <= value <= self.hi

    def text(self) -> str:
        """``[lo, hi] unit``."""
        return f"[{self.lo:g}, {self.hi:g}] {self.unit}"


ENVELOPE: Mapping[str, Range] = {
    "J_M": Range(1e-8, 1e5, "kg m^2", "a micro-motor's rotor to a rolling-mill drive"),
    "J_L": Range(1e-8, 1e5, "kg m^2", "a micro-motor's rotor to a rolling-mill drive"),
    "D_M": Range(0.0, 1e4, "N m s/rad", "viscous friction a drive can turn against"),
    "D_L": Range(0.0, 1e4, "N m s/rad", "viscous friction a drive can turn against"),
    "K": Range(1e-2, 1e9, "N m/rad", "a soft lab coupling to a large steel shaft"),
    "eps": Range(0.0, 0.1, "rad", "dead-zone half-width, well below a revolution"),
    "c_contact": Range(0.0, 1e4, "N m s/rad", "contact damping of a gear"),
}
"""Field of `twoinertia.params.PlantParams` -> its plausible `Range` (module docstring)."""

# Inside `forced`: the messages already warned about (each is shown once per block).
LOG_DT = Range(1e-7, 0.1, "s", "a drive log is sampled between 10 Hz and 10 MHz")
"""Plausible sample step of a measurement log."""

_FORCED: contextvars.ContextVar[set[str] | None] = contextvars.ContextVar(
    "twoinertia_forced", default=None
)


@contextlib.contextmanager
def forced() -> Iterator[None]:
    """Within this block, plausibility checks warn instead of raising (``--force``).

    Hard limits (non-finite values, overflow, memory) still raise. Each
    message is warned about once per block.
    """
    token = _FORCED.set(set())
    try:
        yield
    finally:
        _FORCED.reset(token)


def is_forced(force: bool = False) -> bool:
    """True if ``force`` is set or the call runs inside `forced`.

    Parameters
    ----------
    force : bool
        The caller's own ``force`` argument.
    """
    return bool(force) or _FORCED.get() is not None


def implausible(
    message: str, *, force: bool = False, error: type[TwoInertiaError] = ParameterError
) -> None:
    """Raise ``error(message; use --force ...)``, or warn when forced.

    Parameters
    ----------
    message : str
        One line naming the field, the value and the envelope.
    force : bool
        Warn (`PlausibilityWarning`) instead of raising.
    error : type
        The `TwoInertiaError` kind to raise.
    """
    if not is_forced(force):
        raise error(f"{message}; {FORCE_HINT}")
    seen = _FORCED.get()
    if seen is not None:
        if message in seen:
            return
        seen.add(message)
    warnings.warn(f"{message} (forced: going on)", PlausibilityWarning, stacklevel=3)


# --------------------------------------------------------------------------- the plant


def check_representable(params: PlantParams) -> None:
    """Raise unless the model's rates of ``params`` can be computed in float arithmetic.

    ``1/J``, ``K/J``, ``D/J`` and ``c_contact/J`` (entries of the state
    matrix of `twoinertia.model.matrices`) must have squares that are finite
    and, unless zero, not below the smallest normal float (the exponential,
    the eigenvalues and the FRF multiply them).
    This is a hard limit: no ``force`` overrides it.

    Parameters
    ----------
    params : PlantParams
        The plant (fields already finite and of the right sign).

    Raises
    ------
    ParameterError
        Naming the field whose value overflows, its value and the plausible range.
    """
    p = params
    for J_name in ("J_M", "J_L"):
        J = getattr(p, J_name)
        for name in (None, "K", "D_M", "D_L", "c_contact"):
            num = 1.0 if name is None else getattr(p, name)
            rate = num / J if J > 0 else math.inf
            if num == 0.0 or 1.0 / _RATE_MAX <= rate <= _RATE_MAX:
                continue
            # The inertia is the culprit unless it is plausible and the numerator is not.
            culprit = J_name
            if name is not None and (num not in ENVELOPE[name] or J in ENVELOPE[J_name]):
                culprit = name
            what = f"1/{J_name}" if name is None else f"{name}/{J_name}"
            flow = "overflows" if rate > 1.0 else "underflows"
            raise ParameterError(
                f"{culprit} = {getattr(p, culprit)!r} {ENVELOPE[culprit].unit}: {what} ="
                f" {rate:.3g} {flow} the model's arithmetic (plausible {culprit}:"
                f" {ENVELOPE[culprit].text()}); give the value in SI units"
            )


@functools.lru_cache(maxsize=64)
def _resonance_Hz(params: PlantParams) -> float:
    from twoinertia.model import resonances

    return float(resonances(params)["f_resonance_undamped_Hz"])


@functools.lru_cache(maxsize=256)
def _plausible(params: PlantParams, dt: float) -> bool:
    """Whether `check_plant` has nothing to say about ``params`` at ``dt`` (cached).

    Every simulate_plant call checks its plant: 3 us of a 100 us BENCH-A run.
    """
    return (
        all(getattr(params, name) in rng for name, rng in ENVELOPE.items())
        and 0.0 < dt < math.inf
        and _resonance_Hz(params) < 0.5 / dt
    )


def check_plant(
    params: PlantParams, *, dt: float | None = None, force: bool = False, source: str = ""
) -> None:
    """Check ``params`` against `ENVELOPE` and, given ``dt``, the resonance against Nyquist.

    Parameters
    ----------
    params : PlantParams
        The plant.
    dt : float, optional
        Sampling period [s] the plant is run or controlled at.
    force : bool
        Warn instead of raising for implausible values (see `implausible`).
    source : str
        Where the values come from (a file name), put first in the message.

    Raises
    ------
    ParameterError
        For the first value outside the envelope (unless forced).
    """
    if isinstance(dt, float) and _plausible(params, dt):
        return  # nothing to report: the usual case, answered from a cache
    where = f"{source}: " if source else ""
    for name, rng in ENVELOPE.items():
        value = getattr(params, name)
        if value not in rng:
            implausible(
                f"{where}{name} = {value:g} {rng.unit} is outside the plausible range"
                f" {rng.text()} ({rng.why}); check its unit",
                force=force,
            )
    if dt is not None:
        check_resonance(params, dt, force=force, source=source)


@fill_doc(PLANT_DOCS)
def check_resonance(
    params: PlantParams, dt: float, *, force: bool = False, source: str = ""
) -> None:
    """Check that the resonance of ``params`` lies below the Nyquist frequency ``1/(2 dt)``.

    Parameters
    ----------
    {{params_dt}}
    force : bool
        Warn instead of raising.
    source : str
        Where the values come from, put first in the message.
    """
    from twoinertia.params import check_positive

    where = f"{source}: " if source else ""
    dt = check_positive("dt", dt, "s")
    f_r = _resonance_Hz(params)
    nyquist = 0.5 / dt
    if not f_r < nyquist:
        implausible(
            f"{where}resonance sqrt(K (1/J_M + 1/J_L))/(2 pi) = {f_r:.4g} Hz (K = {params.K:g}"
            f" N m/rad) is not below the Nyquist frequency {nyquist:g} Hz of dt = {dt:g} s;"
            " sample faster (smaller dt) or check K, J_M, J_L",
            force=force,
        )


# --------------------------------------------------------------------------- runs


def available_memory() -> int:
    """Memory available to a new allocation [byte] (``MemAvailable``; 4 GiB if unknown)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return 4 << 30


def _size(n_bytes: float) -> str:
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.3g} {unit}"
    return f"{n_bytes:.0f} B"


# Requests this small are not checked against available_memory (reading
# /proc/meminfo took 9 us, a tenth of a compiled BENCH-A run): a machine that
# cannot give them raises MemoryError in numpy anyway.
_UNCHECKED_BYTES = 64 << 20


def check_samples(
    n: int,
    *,
    what: str | Callable[[], str] = "run",
    bytes_per_sample: int = BYTES_PER_SAMPLE,
    hint: str = "",
) -> int:
    """Return ``n``, or raise before allocating if ``n`` samples do not fit in memory.

    Parameters
    ----------
    n : int
        Number of samples.
    what : str or callable
        What is sized, for the message (e.g. ``"duration = 1e12 s at dt = 5e-4 s"``),
        or a function returning it, called only for the message (a run's set-up
        formats no string it does not print).
    bytes_per_sample : int
        Memory per sample [byte] (default `BYTES_PER_SAMPLE`).
    hint : str
        The fix (default: shorten the run or sample slower).

    Raises
    ------
    ParameterError
        If ``n * bytes_per_sample`` exceeds `available_memory` (a hard limit).
    """
    need = float(n) * bytes_per_sample
    if need <= _UNCHECKED_BYTES:
        return n
    avail = available_memory()
    if need > avail:
        label = what() if callable(what) else what
        raise ParameterError(
            f"{label} is {n:.4g} samples, about {_size(need)} of memory, more than the"
            f" {_size(avail)} available; {hint or 'shorten the run'}"
        )
    return n


def _check_integer(name: str, value: Any, low: int, fix: str) -> int:
    """``value`` as int if it is an integer (not a bool) >= ``low``; else raise with ``fix``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        raise ParameterError(f"{name} = {value!r}: {fix}")
    return int(value)


def check_seed(name: str, seed: Any) -> int:
    """Return ``seed`` as int, or raise unless it is an integer >= 0 (numpy's seeds).

    Parameters
    ----------
    name : str
        The setting or option, for the message; its last word is the key of the
        suggested fix (``"case fig10: setting seed"`` suggests ``seed = 0``).
    seed : int
        The seed (a Python or numpy integer).

    Returns
    -------
    int
    """
    fix = f"a random seed must be an integer >= 0; give e.g. {name.split()[-1]} = 0"
    return _check_integer(name, seed, 0, fix)


def check_count(name: str, value: Any) -> int:
    """Return ``value`` as int, or raise unless it is an integer >= 1 (a number of processes...).

    Parameters
    ----------
    name : str
        The setting or option (e.g. ``"--workers"``), named in the message and
        in its suggested fix ``name = 1``.
    value : int
        The count (a Python or numpy integer).

    Returns
    -------
    int
    """
    return _check_integer(name, value, 1, f"must be an integer >= 1; give e.g. {name} = 1")


def check_frequency(name: str, f_Hz: float, dt: float, *, force: bool = False) -> float:
    """Return ``f_Hz``, or raise unless ``0 < f_Hz < 1/(2 dt)`` (plausibility for the upper bound).

    Parameters
    ----------
    name : str
        The setting, for the message.
    f_Hz : float
        Frequency [Hz].
    dt : float
        Sampling period [s].
    force : bool
        Warn instead of raising for a frequency at or above Nyquist.
    """
    if not f_Hz > 0.0:
        raise ParameterError(f"{name} = {f_Hz!r} Hz must be > 0")
    nyquist = 0.5 / dt
    if not f_Hz < nyquist:
        implausible(
            f"{name} = {f_Hz:g} Hz is not below the Nyquist frequency {nyquist:g} Hz of"
            f" dt = {dt:g} s: it would alias; give {name.split()[-1]} < {nyquist:g}",
            force=force,
        )
    return f_Hz


def default_dt() -> float:
    """The sampling period [s] of the cases and of a default design (`ControllerDesign.dt`)."""
    import dataclasses

    from twoinertia.controller import ControllerDesign

    dt: Any = next(f.default for f in dataclasses.fields(ControllerDesign) if f.name == "dt")
    return float(dt)


def check_settings(case: str, settings: Mapping[str, Any], *, dt: float | None = None) -> None:
    """Check the values of a case's settings (after type conversion) before it runs.

    By name: ``seed`` an integer >= 0; ``duration_s`` a whole number >= 2 of
    ``dt`` and within memory
    (`check_samples`); every ``*_Hz`` in (0, Nyquist); the times ``t_*_s``
    >= 0 and before ``duration_s``; every other ``*_s`` (periods) > 0; ``eps_mrad`` in the
    envelope of ``eps``; ``n_points`` >= 2 and within memory; ``K_sig``, ``a``,
    ``speed_rad_s``, ``x_max_mrad`` > 0. (Also the hook for sweep specs.)

    Parameters
    ----------
    case : str
        The case's name, for the message.
    settings : mapping
        Setting name -> value.
    dt : float, optional
        Sampling period [s] (default: that of `twoinertia.controller.ControllerDesign`).

    Raises
    ------
    ParameterError
        Naming the case, the setting, its value and the fix.
    """
    dt = default_dt() if dt is None else dt
    where = f"case {case}: setting"
    for key, v in settings.items():
        if isinstance(v, (bool, str)):
            continue
        if key == "seed":
            check_seed(f"{where} seed", v)
        elif key == "duration_s":
            n = round(v / dt) if v > 0 else 0
            if n < 2 or abs(v / dt - n) > 1e-6 * n:
                raise ParameterError(
                    f"{where} duration_s = {v!r} s must be a whole number (>= 2) of sampling"
                    f" periods dt = {dt:g} s; give e.g. duration_s = {max(n, 2) * dt:g}"
                )
            check_samples(
                n,
                what=f"{where} duration_s = {v:g} s at dt = {dt:g} s",
                hint="give a shorter duration_s",
            )
        elif key == "n_points":
            if not v >= 2:
                raise ParameterError(f"{where} n_points = {v!r} must be >= 2")
            check_samples(v, what=f"{where} n_points = {v}", hint="give fewer n_points")
        elif key.endswith("_Hz"):
            check_frequency(f"{where} {key}", v, dt)
        elif key.endswith("_s") and not key.startswith("t_"):
            if not v > 0:
                raise ParameterError(f"{where} {key} = {v!r} s must be > 0")
        elif key.endswith("_s"):
            if not v >= 0:
                raise ParameterError(f"{where} {key} = {v!r} s must be >= 0")
            T = settings.get("duration_s")
            if isinstance(T, (int, float)) and not v < T:
                implausible(
                    f"{where} {key} = {v:g} s is not before the end of the run"
                    f" (duration_s = {T:g} s): the event never happens"
                )
        elif key == "eps_mrad":
            rng = ENVELOPE["eps"]
            if not rng.lo <= v * 1e-3 <= rng.hi:
                implausible(
                    f"{where} eps_mrad = {v:g} mrad is outside the plausible dead-zone"
                    f" half-width [{rng.lo * 1e3:g}, {rng.hi * 1e3:g}] mrad ({rng.why})"
                )
        elif key in ("K_sig", "a", "speed_rad_s", "x_max_mrad") and not v > 0:
            raise ParameterError(f"{where} {key} = {v!r} must be > 0")


def check_fit(fit: Any, *, force: bool = False, source: str = "") -> None:
    """Refuse a two-inertia fit that failed or falls outside physics (plausibility).

    A fit passes if its parameters are finite and > 0 (damping >= 0), its
    relative residual is at most `MAX_FIT_RESIDUAL`, and its resonance lies in
    (0, Nyquist) of the log's sampling period.

    Parameters
    ----------
    fit : twoinertia.ident.fit.FitResult
        The fit (``J_M``, ``J_L``, ``K``, ``D_M``, ``D_L``, ``rel_residual``,
        ``f_resonance_Hz``, ``dt``).
    force : bool
        Warn instead of raising.
    source : str
        The log, put first in the message.

    Raises
    ------
    LogError
        Naming what failed, unless forced.
    """
    from twoinertia.errors import LogError

    where = f"{source}: " if source else ""
    problems = []
    values = {k: getattr(fit, k) for k in ("J_M", "J_L", "K", "D_M", "D_L")}
    bad = {k: v for k, v in values.items() if not (math.isfinite(v) and v >= 0.0)}
    if bad or not min(values["J_M"], values["J_L"], values["K"]) > 0.0:
        problems.append(f"parameters not finite and positive ({values})")
    r = fit.rel_residual
    if not r <= MAX_FIT_RESIDUAL:
        problems.append(
            f"relative residual {r:.3g} > {MAX_FIT_RESIDUAL:g} (the model does not fit)"
        )
    f_r = fit.f_resonance_Hz
    nyquist = math.inf if not fit.dt else 0.5 / fit.dt
    if not 0.0 < f_r < nyquist:
        problems.append(f"resonance {f_r:.4g} Hz outside (0, {nyquist:g}) Hz (Nyquist)")
    if problems:
        implausible(
            f"{where}the two-inertia fit failed: {'; '.join(problems)}; check the columns"
            " (signs, units, --col mapping) and that the excitation covers the resonance",
            force=force,
            error=LogError,
        )
