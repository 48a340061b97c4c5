"""Golden traces of a few figure cases (decimated): regression pins against drift.

They are produced by this code itself and say nothing about correctness (see
tests/golden/README.md); they only catch an unintended change of the chain.

The stored files are ``tests/golden/<case>.npz`` (every ``DECIMATE``-th sample of
``t``, ``T_s``, ``T_M`` and, where logged, ``T_s_hat`` and ``T_s_measured``),
produced by this very module. Regenerate after an intended change of the
model, the controller or a case's settings with::

    TWOINERTIA_REGEN_GOLDEN=1 python -m pytest tests/scenarios/test_scenario_golden.py

and say in the commit why the traces changed (see tests/golden/README.md).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from twoinertia.scenarios import CASES

GOLDEN_DIR = Path(__file__).resolve().parent.parent / "golden"
GOLDEN_CASES = (
    "fig08_step_servo",
    "fig09_sine_invdz",
    "fig10_disturbance_ltc",
    "fig13_sine_invdz_bench",
    "fig17_sine_sigmoid_tuned_bench",
)
SIGNALS = ("t", "T_s", "T_M", "T_s_hat", "T_s_measured")
DECIMATE = 10
# Deterministic, seeded runs on the same code: only floating-point reassociation may differ
# (numba's FMA contraction on another CPU). 1e-9 N m is far below every metric's resolution.
ATOL_NM = 1e-9
RTOL = 1e-9
REGEN = os.environ.get("TWOINERTIA_REGEN_GOLDEN") == "1"


def golden_signals(name: str) -> dict[str, np.ndarray]:
    """The decimated signals of case ``name`` run with its defaults."""
    tr = CASES[name].run().trace
    d = tr.to_dict()
    return {k: np.asarray(d[k])[::DECIMATE] for k in SIGNALS if k in d}


def regenerate(names: tuple[str, ...] = GOLDEN_CASES) -> list[Path]:
    """Write the golden files of ``names``; returns their paths."""
    GOLDEN_DIR.mkdir(exist_ok=True)
    out = []
    for name in names:
        path = GOLDEN_DIR / f"{name}.npz"
        np.savez_compressed(path, **golden_signals(name))
        out.append(path)
    return out


@pytest.mark.parametrize("name", GOLDEN_CASES)
def test_case_matches_its_golden_trace(name: str) -> None:
    path = GOLDEN_DIR / f"{name}.npz"
    if REGEN:
        regenerate((name,))
    assert path.exists(), f"missing {path}; regenerate (see tests/golden/README.md)"
    stored = np.load(path)
    now = golden_signals(name)
    assert sorted(stored.files) == sorted(now)
    for k in now:
        np.testing.assert_allclose(
            now[k],
            stored[k],
            rtol=RTOL,
            atol=ATOL_NM,
            err_msg=f"{name}: {k} differs from {path.name}",
        )
