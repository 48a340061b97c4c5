"""The one numba decorator of the project's compiled kernels.

``kernel`` compiles with ``cache=True`` (a second process loads the machine
code from ``__pycache__`` instead of recompiling) and without numba's
reference-counting runtime (``_nrt=False``). Kernels never allocate: their
arrays (tables, states, scratch space, logs) come from the caller. Without the
runtime, passing arrays between kernels costs no atomic reference-count
updates, which otherwise dominate a small per-sample kernel (measured: 45 ns
of a 50 ns sensor step). Only the ``contract`` fast-math flag is set (fused
multiply-add); NaN and inf keep their IEEE meaning, so finiteness checks hold.
Loops that do allocate use plain ``numba.njit``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numba

F = TypeVar("F", bound=Callable)

__all__ = ["kernel"]


def kernel(fn: F) -> F:
    """Compile ``fn`` as an allocation-free, cached numba kernel."""
    return numba.njit(cache=True, _nrt=False, fastmath={"contract"})(fn)  # type: ignore[call-overload,no-any-return]
