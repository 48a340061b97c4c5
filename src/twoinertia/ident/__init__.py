"""System identification from bench logs (paper Section II-B/C).

`read_log` / `write_log_csv` handle measurement files; `estimate_frf` and
`fit_two_inertia` give the two-inertia parameters and modal damping with
their uncertainty (Figs. 4-5, Table I); `identify_backlash` gives the
dead-zone half-width ``eps`` (the unbiased contact estimate with a model,
the paper's eq. (1) beside it, Fig. 6); `identify_bench` does both in one
call. Validation tables: ``docs/identification.md``.
"""

from twoinertia.errors import LogError
from twoinertia.ident.backlash import BacklashEstimate, BacklashResult, identify_backlash
from twoinertia.ident.bench import BenchResult, identify_bench
from twoinertia.ident.fit import FitResult, fit_two_inertia, two_inertia_response
from twoinertia.ident.frf import FRF, estimate_frf
from twoinertia.ident.logs import Log, read_log, require_duration, write_log_csv

__all__ = [
    "FRF",
    "BacklashEstimate",
    "BacklashResult",
    "BenchResult",
    "FitResult",
    "Log",
    "LogError",
    "estimate_frf",
    "fit_two_inertia",
    "identify_backlash",
    "identify_bench",
    "read_log",
    "require_duration",
    "two_inertia_response",
    "write_log_csv",
]
