"""`twoinertia._blas`: the CLI asks for one BLAS thread before numpy loads, keeping a user's own.

Reference: OpenBLAS and MKL read ``OPENBLAS_NUM_THREADS`` / ``MKL_NUM_THREADS``
when they load (their documentation), so the variables must be set before the
first ``import numpy``; the probe runs in a fresh interpreter.
"""

from __future__ import annotations

import os

from conftest import run_python

_PROBE = """
import os, sys
import twoinertia.cli
print("numpy" in sys.modules, os.environ["OPENBLAS_NUM_THREADS"], os.environ["MKL_NUM_THREADS"])
"""


def _probe(**env: str) -> list[str]:
    base = {
        k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
    }
    proc = run_python(_PROBE, env={**base, **env}, check=True)
    return proc.stdout.split()


def test_cli_sets_one_blas_thread_before_numpy_loads() -> None:
    assert _probe() == ["False", "1", "1"]


def test_a_users_setting_is_kept() -> None:
    assert _probe(OPENBLAS_NUM_THREADS="2") == ["False", "2", "1"]
