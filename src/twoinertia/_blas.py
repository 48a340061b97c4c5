"""One BLAS thread for the command line and the test suite, set before numpy loads.

Every matrix the package factors or exponentiates is at most a few dozen rows,
where a multithreaded BLAS only spins its threads. Measured on a 2-core machine
under load: ``scipy.linalg.expm`` of a 6 x 6 matrix took 12.6 ms with OpenBLAS's
default threads and 0.06 ms with one, a warm ``twoinertia reproduce`` 12.9 s and
6.7 s. Dask's nanny sets the same for its workers
(``distributed.nanny.pre-spawn-environ``). This module imports nothing heavy.
"""

from __future__ import annotations

import os

__all__ = ["BLAS_THREAD_VARIABLES", "limit_blas_threads"]

BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def limit_blas_threads() -> None:
    """Ask for one BLAS thread, unless the user set the variables.

    Effective only before numpy is first imported (BLAS reads them when it
    loads); afterwards harmless and without effect.
    """
    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
