"""The one exception family of twoinertia.

Every error a user can cause derives from `TwoInertiaError`, so a caller (and
the command line, which turns each into one line on stderr and exit code 2)
catches them with one ``except``. The kinds say where the problem lies:

* `ParameterError` -- a value, a setting or a parameter file is wrong;
* `LogError` -- a measurement log cannot be read or is unfit for an analysis;
* `SimulationError` -- a run could not continue (non-finite command, divergence);
* `DesignError` -- a controller design is unstable or has too little margin.

`ParameterError` and `LogError` are also `ValueError`, `SimulationError` a
`RuntimeError`, so code written against the built-in kinds keeps working.
"""

from __future__ import annotations

__all__ = ["DesignError", "LogError", "ParameterError", "SimulationError", "TwoInertiaError"]


class TwoInertiaError(Exception):
    """Base of every error twoinertia raises on purpose (bad input, failed run, weak design)."""


class ParameterError(TwoInertiaError, ValueError):
    """A parameter is out of range, has the wrong type, or a file is malformed."""


class LogError(TwoInertiaError, ValueError):
    """A log file cannot be used: unreadable, malformed, or unfit for the analysis."""


class SimulationError(TwoInertiaError, RuntimeError):
    """A run could not continue (non-finite controller output, diverging state, chatter)."""


class DesignError(ParameterError):
    """The designed loop is unstable or has too little margin."""
