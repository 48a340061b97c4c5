"""Parameter sweeps at scale: batched compiled runs on Dask, Parquet results, robustness maps.

``twoinertia sweep SPEC.toml|NAME`` (`twoinertia.cli.sweep`) runs a sweep:

==================  ================================================================
module              job
==================  ================================================================
`spec`              the TOML spec: scenario, parameters with units, sampling, metrics
`scenarios`         the sweep scenarios (sine, step, disturbance, loop) and their knobs
`sampling`          grid, random, Latin hypercube; evenly spread ``--max-runs`` subsets
`runner`            chunks as Dask tasks (LocalCluster or a running scheduler), resume
`store`             the results directory: one atomically written Parquet file per chunk
`maps`              the built-in specs and the summary page (heatmaps, contours)
==================  ================================================================

Results open with ``pandas.read_parquet(DIR)``: one row per run with ``run``
(its number in the full sample), the swept parameters (in their units),
``status``, ``t_fail_s`` and the metrics.
"""

from __future__ import annotations

from twoinertia.sweep.maps import BUILTIN, list_builtin, write_summary
from twoinertia.sweep.runner import SweepResult, plan, run_sweep
from twoinertia.sweep.spec import SweepSpec, load_spec, spec_from_mapping
from twoinertia.sweep.store import SweepStore

__all__ = [
    "BUILTIN",
    "SweepResult",
    "SweepSpec",
    "SweepStore",
    "list_builtin",
    "load_spec",
    "plan",
    "run_sweep",
    "spec_from_mapping",
    "write_summary",
]
