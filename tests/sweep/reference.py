"""Reference results of the sweep tests: every chunk computed in this process, without Dask.

`SMALL_DOC` is a lean sine sweep (short runs, a few hundred of them, several
chunks) whose runs are also paper cases: ``fig09_sine_invdz`` with
``eps_mrad``, ``amplitude_Nm``, ``freq_Hz``, ``duration_s`` and ``f_pd_Hz`` set.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from twoinertia.sweep import SweepSpec, plan
from twoinertia.sweep.runner import compute_chunk
from twoinertia.sweep.scenarios import ChunkTask, make_context

EPS_MRAD = (0.0, 3.0, 6.0, 9.0)
AMPLITUDES_NM = (0.5, 1.0, 1.5)
SMALL_DOC: dict[str, Any] = {
    "name": "small",
    "scenario": "sine",
    "sampling": "grid",
    "chunk_size": 15,
    "settings": {"duration_s": "0.25 s", "freq_Hz": 8},
    "parameters": {
        "eps": {"values": [f"{e} mrad" for e in EPS_MRAD]},
        "amplitude_Nm": {"values": list(AMPLITUDES_NM)},
        "f_pd_Hz": {"range": [20, 100], "points": 10},
    },
}
"""120 runs of 0.25 s in 8 chunks."""
N_SMALL = 120


def in_process(spec: SweepSpec, max_runs: int | None = None) -> pd.DataFrame:
    """Every chunk of ``spec`` computed here by the chunk function, concatenated."""
    p = plan(spec, max_runs)
    ctx = make_context(spec.scenario, spec.settings)
    parts = [pd.DataFrame(compute_chunk(ChunkTask(i, ctx, *p.chunk(i)))) for i in range(p.n_chunks)]
    return pd.concat(parts, ignore_index=True)


def assert_same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Equal to the last bit, rows in run order (string columns may differ in dtype only)."""
    pd.testing.assert_frame_equal(
        a.sort_values("run", ignore_index=True),
        b.sort_values("run", ignore_index=True),
        check_exact=True,
        check_dtype=False,
    )
