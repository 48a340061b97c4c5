"""The one numba decorator of the project's compiled kernels.

``kernel`` compiles with ``cache=True`` (a second process loads the machine
code from ``__pycache__`` instead of recompiling) and without numba's
reference-counting runtime (``_nrt=False``). Kernels never allocate: their
arrays (tables, states, scratch space, logs) come from the caller. Without the
runtime, passing arrays between kernels costs no atomic reference-count
updates, which otherwise dominate a small per-sample kernel (measured: 45 ns
of a 50 ns sensor step). No fast-math flags: IEEE semantics everywhere (and
the fused multiply-add of ``contract`` measured slower here).
Loops that do allocate use plain ``numba.njit``. Measured on BENCH-A and not
adopted: ``error_model="numpy"`` (no change: the kernels' divisions are few
and guarded), vectorising the plant's guard rows through a loop (numba
disables LLVM's SLP vectoriser; the loop vectoriser's version was no faster).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numba

F = TypeVar("F", bound=Callable)

__all__ = ["initialise", "kernel", "kernel_inline"]


def kernel(fn: F) -> F:
    """Compile ``fn`` as an allocation-free, cached numba kernel."""
    return numba.njit(cache=True, _nrt=False)(fn)  # type: ignore[call-overload,no-any-return]


def kernel_inline(fn: F) -> F:
    """`kernel`, inlined by numba into its callers (for the per-sample step of the loops).

    Measured on BENCH-A: calling `twoinertia.engine.log_and_advance` as a
    function costs 5 ns a sample; inlined into an allocation-free loop it does not.
    Only for kernels whose callers are themselves `kernel`s: inlined into a loop
    that uses the reference-counting runtime, array views become refcounted.
    """
    return numba.njit(cache=True, _nrt=False, inline="always")(fn)  # type: ignore[call-overload,no-any-return]


@kernel
def _identity(x: float) -> float:
    return x


def initialise() -> None:
    """Set numba's compiler up in this process, without loading any kernel of the package.

    The first call of any compiled function in a process builds numba's typing
    and target contexts (measured 0.17 s with the kernels cached), whichever
    function it is. `twoinertia.reproduce` does it through a trivial cached
    kernel before forking its workers, so that they inherit it.
    """
    _identity(0.0)
