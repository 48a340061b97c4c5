"""System identification from bench logs (paper Section II-B/C).

`read_log` / `write_log_csv` handle measurement files; `estimate_frf` and
`fit_two_inertia` give the two-inertia parameters (Figs. 4-5, Table I);
`identify_backlash` gives the dead-zone half-width ``eps`` (eq. (1), Fig. 6).
"""

from twoinertia.errors import LogError
from twoinertia.ident.backlash import BacklashResult, identify_backlash
from twoinertia.ident.fit import FitResult, fit_two_inertia, two_inertia_response
from twoinertia.ident.frf import FRF, estimate_frf
from twoinertia.ident.logs import Log, read_log, require_duration, write_log_csv

__all__ = [
    "FRF",
    "BacklashResult",
    "FitResult",
    "Log",
    "LogError",
    "estimate_frf",
    "fit_two_inertia",
    "identify_backlash",
    "read_log",
    "require_duration",
    "two_inertia_response",
    "write_log_csv",
]
