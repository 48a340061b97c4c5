"""Validated, immutable parameter sets and their TOML form.

`PlantParams` holds the two-inertia model of Fig. 3 of the paper with the
identified values of Table I as defaults, plus the backlash dead-zone
half-width ``eps`` (Section II-C: eps = 6.0 mrad). All values are SI.

TOML files hold one table ``[plant]`` whose keys are the field names. A value
may be a plain number in the field's SI unit, or a string ``"<number> <unit>"``
in that unit or one of its listed alternatives (``"6 mrad"``, ``"1.05e-3 kg m^2"``).
An optional table ``[uncertainty]`` holds standard errors of the same fields
(same keys, units and spellings, values >= 0), e.g. from ``twoinertia identify
bench``; `load_params` checks it and leaves it out of `PlantParams`,
`load_uncertainty` returns it. Unknown tables and keys are rejected.

`PlantParams` itself refuses what cannot be computed with: a non-finite value,
a wrong sign, a plant whose model rates overflow (`twoinertia.limits.check_representable`).
`load_params` and `params_from_mapping` also check the physical plausibility
envelope (`twoinertia.limits.ENVELOPE`: e.g. eps <= 0.1 rad), which
``force=True`` turns into a warning; the engine checks it again with the
sampling period (resonance below Nyquist).
"""

from __future__ import annotations

import math
import sys
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, TypeVar

from twoinertia import limits
from twoinertia._docs import fill_doc
from twoinertia._files import atomic_write
from twoinertia.errors import ParameterError
from twoinertia.units import split_quantity, to_unit

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "PAPER_DT",
    "ParameterError",
    "PlantParams",
    "check_finite",
    "check_positive",
    "check_nonnegative",
    "check_type",
    "load_params",
    "load_uncertainty",
    "save_params",
]


PAPER_DT = 5e-4
"""The paper's sampling period [s]: "Controllers are discretized by Tustin conversion
whose sampling frequency is 2 kHz" (Section V). The default ``dt`` everywhere."""


def _as_float(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        # numpy scalars are accepted through __float__ below.
        try:
            import numpy as np

            if isinstance(value, np.generic) and np.issubdtype(type(value), np.number):
                return float(value)
        except ImportError:  # pragma: no cover
            pass
        raise ParameterError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    try:
        return float(value)
    except OverflowError:  # an int beyond the float range
        bits = int(value).bit_length()
        raise ParameterError(f"{name} must be finite, got an integer of {bits} bits") from None


_NAME_VALUE = "name : str\n    The field named in the error.\nvalue : Any\n    The value."
_DOCS = {
    "name_value": _NAME_VALUE,
    "check": (
        f"Parameters\n----------\n{_NAME_VALUE}\n"
        "unit : str\n    Its unit, for the message.\n\n"
        "Returns\n-------\nfloat"
    ),
}
"""Documentation the checks share (`twoinertia._docs.fill_doc`)."""


@fill_doc(_DOCS)
def check_finite(name: str, value: Any) -> float:
    """Return ``value`` as float, or raise naming ``name`` if it is not a finite real.

    Parameters
    ----------
    {{name_value}}

    Returns
    -------
    float
    """
    v = _as_float(name, value)
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {v!r}")
    return v


def _check_from_zero(name: str, value: Any, unit: str, strict: bool) -> float:
    """`check_finite`, then ``value > 0`` (``strict``) or ``value >= 0``."""
    v = check_finite(name, value)
    if not (v > 0.0 if strict else v >= 0.0):
        op, interval = ("> 0", "(0, inf)") if strict else (">= 0", "[0, inf)")
        raise ParameterError(
            f"{name} must be {op} {unit}".rstrip() + f" (allowed range {interval}), got {v!r}"
        )
    return v


@fill_doc(_DOCS)
def check_positive(name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as float, or raise naming ``name`` unless 0 < value < inf.

    {{check}}
    """
    return _check_from_zero(name, value, unit, strict=True)


@fill_doc(_DOCS)
def check_nonnegative(name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as float, or raise naming ``name`` unless 0 <= value < inf.

    {{check}}
    """
    return _check_from_zero(name, value, unit, strict=False)


_T = TypeVar("_T")


def check_type(name: str, value: object, cls: type[_T]) -> _T:
    """Return ``value``, or raise naming ``name`` unless it is a ``cls``.

    For the objects a function takes whole (a `PlantParams`, a
    `twoinertia.controller.ControllerDesign`, ...): a dict or a tuple passed in
    their place fails here with the class it should have been, not later with
    an attribute error.

    Parameters
    ----------
    name : str
        The argument, for the message.
    value : object
        What was passed.
    cls : type
        The class ``value`` must be an instance of (subclasses pass).

    Returns
    -------
    object
        ``value`` itself, typed as ``cls``.
    """
    if not isinstance(value, cls):
        raise ParameterError(f"{name} must be a {cls.__name__}, got {type(value).__name__}")
    return value


# field -> (SI unit, {accepted unit spelling: factor to SI}, positive-only?)
_UNITS: dict[str, tuple[str, bool]] = {
    "J_M": ("kg m^2", True),
    "J_L": ("kg m^2", True),
    "D_M": ("N m s/rad", False),
    "D_L": ("N m s/rad", False),
    "K": ("N m/rad", True),
    "eps": ("rad", False),
    "c_contact": ("N m s/rad", False),
}
"""Field -> its SI unit (a key of `twoinertia.units.UNITS`) and whether it must be > 0."""


@dataclass(frozen=True)
class PlantParams:
    """Two-inertia plant with dead-zone backlash (paper Fig. 3, Table I).

    Parameters
    ----------
    J_M : float
        Motor-side moment of inertia [kg m^2], > 0. Table I: 1.05e-3.
    J_L : float
        Load-side moment of inertia [kg m^2], > 0. Table I: 1.05e-3.
    D_M : float
        Motor-side viscous friction [N m s/rad], >= 0. Table I: 1.00e-2.
    D_L : float
        Load-side viscous friction [N m s/rad], >= 0. Table I: 1.00e-2.
    K : float
        Torsional rigidity [N m/rad], > 0. Table I: 99.0.
    eps : float
        Dead-zone half-width on the torsion angle [rad], >= 0; the total play
        is ``2*eps``. Section II-C: 6.0e-3.
    c_contact : float
        Contact damping [N m s/rad], >= 0, default 0 (the paper's pure dead
        zone). When > 0 the shaft torque in contact is
        ``K*dz(dtheta) + c_contact*domega``, clipped so that it never pulls
        (the Modelica ``ElastoBacklash`` law).

    Notes
    -----
    Resonance ``sqrt(K (1/J_M + 1/J_L))`` and antiresonance ``sqrt(K/J_L)``
    of Table I are 69.1 Hz and 48.9 Hz; the paper's text says 71 Hz and 57 Hz
    (see `twoinertia.analysis`).
    """

    J_M: float = 1.05e-3
    J_L: float = 1.05e-3
    D_M: float = 1.0e-2
    D_L: float = 1.0e-2
    K: float = 99.0
    eps: float = 6.0e-3
    c_contact: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            unit, positive = _UNITS[f.name]
            check = check_positive if positive else check_nonnegative
            object.__setattr__(self, f.name, check(f.name, getattr(self, f.name), unit))
        limits.check_representable(self)

    def replace(self, **changes: Any) -> PlantParams:
        """Return a copy with ``changes`` applied (validated; unknown names raise).

        Parameters
        ----------
        **changes
            Field name -> new value (SI).

        Returns
        -------
        PlantParams
        """
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ParameterError(
                f"unknown PlantParams field(s) {sorted(unknown)}; "
                f"known: {[f.name for f in fields(self)]}"
            )
        return PlantParams(**{**asdict(self), **changes})

    def to_dict(self) -> dict[str, float]:
        """Field name -> SI value."""
        return asdict(self)

    @staticmethod
    def units() -> dict[str, str]:
        """Field name -> SI unit string."""
        return {k: v[0] for k, v in _UNITS.items()}


def _parse_value(key: str, raw: Any) -> float:
    unit = _UNITS[key][0]
    if isinstance(raw, str):
        return to_unit(key, *split_quantity(key, raw, unit), unit)
    return _as_float(key, raw)


def params_from_mapping(
    data: dict[str, Any], *, source: str = "mapping", force: bool = False
) -> PlantParams:
    """Build `PlantParams` from a ``[plant]``-style mapping, checked against the envelope.

    Parameters
    ----------
    data : dict
        Field name -> number [SI] or ``"<number> <unit>"`` string.
    source : str
        Where the mapping comes from, for the messages.
    force : bool
        Warn instead of raising for values outside `twoinertia.limits.ENVELOPE`.

    Raises
    ------
    ParameterError
        Naming the key: unknown keys, unknown units, bad or implausible values.
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: [plant] must be a table, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_UNITS))
    if unknown:
        raise ParameterError(
            f"{source}: unknown key(s) {unknown} in [plant]; known keys: {list(_UNITS)}"
        )
    values = {k: _parse_value(k, v) for k, v in data.items()}
    params = PlantParams(**values)
    limits.check_plant(params, force=force, source=source)
    return params


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ParameterError(f"cannot read parameter file {path}: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ParameterError(
            f"{path}: not a text file (byte {exc.start} is not UTF-8); a parameter file is"
            " TOML text with a [plant] table"
        ) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: malformed TOML: {' '.join(str(exc).split())}") from None
    extra = sorted(set(doc) - {"plant", "uncertainty"})
    if extra:
        raise ParameterError(
            f"{path}: unknown table(s) {extra}; the file holds [plant] and optionally [uncertainty]"
        )
    if "uncertainty" in doc and not isinstance(doc["uncertainty"], dict):
        raise ParameterError(f"{path}: uncertainty must be a table, written [uncertainty]")
    return doc


def _uncertainty(doc: dict[str, Any], path: Path) -> dict[str, float]:
    table = doc.get("uncertainty", {})
    unknown = sorted(set(table) - set(_UNITS))
    if unknown:
        raise ParameterError(
            f"{path}: unknown key(s) {unknown} in [uncertainty]; known keys: {list(_UNITS)}"
        )
    out = {}
    for k, raw in table.items():
        try:
            v = check_nonnegative(k, _parse_value(k, raw), _UNITS[k][0])
        except ParameterError as exc:
            raise ParameterError(f"{path}: [uncertainty] {exc}") from None
        out[k] = v
    return out


def load_params(path: str | Path, *, force: bool = False) -> PlantParams:
    """Load `PlantParams` from a TOML file with a ``[plant]`` table.

    Missing keys take the Table I defaults. An ``[uncertainty]`` table is
    checked (see `load_uncertainty`) but not part of the result. Raises
    `ParameterError` naming the file and key for a binary file, malformed
    TOML, unknown tables or keys, unknown units, bad values or values
    outside the plausibility envelope (`twoinertia.limits.ENVELOPE`).

    Parameters
    ----------
    path : str or Path
        The TOML file (UTF-8, a byte-order mark is accepted).
    force : bool
        Warn instead of raising for implausible values (never for non-finite ones).
    """
    path = Path(path)
    doc = _read_toml(path)
    plant = doc.get("plant")
    if not isinstance(plant, dict):
        raise ParameterError(
            f"{path}: no [plant] table; write [plant] followed by J_M = ..., K = ..."
        )
    _uncertainty(doc, path)
    try:
        return params_from_mapping(plant, source=str(path), force=force)
    except ParameterError as exc:
        msg = str(exc)
        raise ParameterError(msg if msg.startswith(str(path)) else f"{path}: {msg}") from None


def load_uncertainty(path: str | Path) -> dict[str, float]:
    """Standard errors of the ``[uncertainty]`` table of a parameter file (SI; {} if none).

    Parameters
    ----------
    path : str or Path
        TOML parameter file (see the module docstring).
    """
    path = Path(path)
    return _uncertainty(_read_toml(path), path)


def save_params(
    params: PlantParams,
    path: str | Path,
    *,
    uncertainty: dict[str, float] | None = None,
    comments: list[str] | None = None,
) -> None:
    """Write ``params`` as TOML (SI numbers with unit comments), atomically; loads back equal.

    Parameters
    ----------
    params : PlantParams
        The plant.
    path : str or Path
        Target file (written to a temporary file in its directory, then renamed).
    uncertainty : dict of str to float, optional
        Standard errors [SI] written as the ``[uncertainty]`` table.
    comments : list of str, optional
        Lines written as ``#`` comments at the top (e.g. where the values come from).
    """
    units = PlantParams.units()
    unknown = sorted(set(uncertainty or {}) - set(units))
    if unknown:
        raise ParameterError(f"unknown uncertainty key(s) {unknown}; known keys: {list(units)}")
    lines = ["# twoinertia plant parameters (SI units)"]
    lines += [f"# {line}" for c in comments or [] for line in str(c).splitlines() or [""]]
    lines.append("[plant]")
    for k, v in params.to_dict().items():
        lines.append(f"{k} = {float(v)!r}  # {units[k]}")
    if uncertainty:
        lines += ["", "# standard errors of the values above", "[uncertainty]"]
        for k, v in uncertainty.items():
            lines.append(f"{k} = {check_nonnegative(k, v, units[k])!r}  # {units[k]}")
    atomic_write(path, "\n".join(lines) + "\n")
