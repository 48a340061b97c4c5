"""Units of the configuration files: the spellings accepted and ``"<number> <unit>"`` values.

Every number a user writes in a ``[plant]`` table, an ``[uncertainty]`` table
or a sweep specification may be a bare number in the SI unit of its field or a
string ``"<number> <unit>"`` with one of the spellings of `UNITS`.
"""

from __future__ import annotations

import math

from twoinertia.errors import ParameterError

__all__ = ["UNITS", "split_quantity", "to_unit"]

UNITS: dict[str, dict[str, float]] = {
    "rad": {"rad": 1.0, "mrad": 1e-3, "urad": 1e-6, "deg": math.pi / 180.0},
    "Hz": {"Hz": 1.0, "kHz": 1e3},
    "N m": {"N m": 1.0, "Nm": 1.0, "mN m": 1e-3},
    "s": {"s": 1.0, "ms": 1e-3},
    "kg m^2": {"kg m^2": 1.0, "kgm^2": 1.0, "kg*m^2": 1.0, "g cm^2": 1e-7},
    "N m s/rad": {"N m s/rad": 1.0, "Nms/rad": 1.0, "N*m*s/rad": 1.0},
    "N m/rad": {"N m/rad": 1.0, "Nm/rad": 1.0, "N*m/rad": 1.0},
    "1/rad": {"1/rad": 1.0},
    "": {"": 1.0},
}
"""Unit -> the spellings accepted for it and their factor to that unit."""


def split_quantity(where: str, raw: str, unit: str) -> tuple[float, str]:
    """Split ``"<number> <unit>"`` into the number and the unit as written.

    Parameters
    ----------
    where : str
        Where the value sits, for the message (``"plant.toml: J_M"``).
    raw : str
        The value as written; a bare number means ``unit``.
    unit : str
        The field's unit (a key of `UNITS`), named in the message.

    Returns
    -------
    number : float
    given : str
        The unit as written (``unit`` when none is).

    Raises
    ------
    ParameterError
        If no number can be read.
    """
    parts = raw.strip().split(None, 1)
    try:
        number = float(parts[0])
    except (ValueError, IndexError):
        raise ParameterError(
            f'{where}: cannot read a number from {raw!r}; write e.g. 1.0 or "1.0 {unit}"'
        ) from None
    return number, parts[1].strip() if len(parts) > 1 else unit


def to_unit(where: str, number: float, given: str, unit: str, *, also: str = "") -> float:
    """``number`` in unit ``given`` converted to ``unit``.

    Parameters
    ----------
    where : str
        Where the value sits, for the message.
    number : float
        The number as written.
    given : str
        Its unit as written.
    unit : str
        The field's unit (a key of `UNITS`).
    also : str
        Other spellings the caller accepts, named in the message (``"%"``).

    Returns
    -------
    float

    Raises
    ------
    ParameterError
        If ``given`` is not a spelling of ``unit``, listing those that are.
    """
    spellings = UNITS[unit]
    if given not in spellings:
        shown = ", ".join([repr(s) for s in spellings if s] or ["no unit"])
        raise ParameterError(
            f"{where}: unit {given!r} is not a unit of [{unit or '-'}]; use {shown}"
            + (f" or {also}" if also else "")
        )
    return number * spellings[given]
