"""Shared constants, helpers and fixtures of the test suite.

Provenance of the shared values:

* ``TABLE_I`` -- the paper's Table I with eps = 6.0 mrad (Section II-C), the
  `PlantParams` defaults; the 2 kHz sampling period ``DT`` of Section V.
* ``BENCH_A`` and its PI -- /work/shared/BENCH-A.md (also ../shared/BENCH-A.md
  from the repository): J_M = J_L = 1.05e-3, D = 1e-2, K = 99, eps = 6 mrad,
  PI on omega_M with K_p = 0.2, K_i = 2.0, forward-rectangular integral
  updated after the output, ``omega_ref = 10 sin(2 pi 2 t)``, 4000 samples.
* ``Q20`` -- one count of the paper's 20-bit encoders, 2 pi / 2**20 rad.

The hypothesis profile ``ci`` (derandomized, no deadline) is loaded when the
environment variable ``CI`` is set, so CI runs the same examples every time.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections.abc import Callable

from twoinertia._blas import limit_blas_threads

limit_blas_threads()  # before numpy loads (also in the xdist workers): twoinertia._blas

import numpy as np  # noqa: E402
from hypothesis import settings  # noqa: E402

from twoinertia.engine import Measurement  # noqa: E402
from twoinertia.params import PlantParams  # noqa: E402

settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("dev", deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")

DT = 5e-4  # s, 2 kHz (Section V)
TABLE_I = PlantParams()
Q20 = 2.0 * math.pi / 2**20  # rad per count of a 20-bit encoder

BENCH_A = PlantParams(J_M=1.05e-3, J_L=1.05e-3, D_M=1.0e-2, D_L=1.0e-2, K=99.0, eps=6.0e-3)
BENCH_A_KP = 0.2  # N m s/rad
BENCH_A_KI = 2.0  # N m/rad
BENCH_A_N = 4000


def bench_a_omega_ref(n: int = BENCH_A_N, dt: float = DT) -> np.ndarray:
    """BENCH-A's reference ``10 sin(2 pi 2 t_k)`` [rad/s] at the sample instants."""
    return 10.0 * np.sin(2.0 * np.pi * 2.0 * np.arange(n) * dt)


def bench_a_pi(
    w_ref: np.ndarray, K_p: float = BENCH_A_KP, K_i: float = BENCH_A_KI, dt: float = DT
) -> Callable[[int, float, Measurement], float]:
    """BENCH-A PI as a Python callable: ``e_k = w_ref_k - omega_M,k``,
    ``T_M,k = K_p e_k + K_i I_k``, ``I_{k+1} = I_k + dt e_k`` (written here, independent
    of `twoinertia.engine.VelocityPI`)."""
    integral = [0.0]

    def controller(k: int, t: float, y: Measurement) -> float:
        e = w_ref[k] - y.omega_M
        T_M = K_p * e + K_i * integral[0]
        integral[0] += dt * e
        return T_M

    return controller


FRESH_PYTHON_TIMEOUT_S = 300  # s: a fresh interpreter may compile the numba kernels first


def run_python(
    code: str,
    *args: str,
    cwd: str | os.PathLike[str] | None = None,
    env: dict[str, str] | None = None,
    check: bool = False,
) -> subprocess.CompletedProcess[str]:
    """``python -c code *args`` in a fresh interpreter (this one's), its text output captured."""
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=FRESH_PYTHON_TIMEOUT_S,
        check=check,
    )
