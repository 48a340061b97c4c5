"""Shared fixtures of the export tests: compile generated C and load it with cffi.

The generated code is compiled here with the flags the issue asks for
(``-std=c99 -Wall -Wextra -Werror -pedantic``, plus ``-ffp-contract=off`` for
exact arithmetic), written out in the test rather than taken from
`twoinertia.export.compiler`, so a change of the library's flags cannot relax
what is checked. cffi (ABI mode) reads the declarations from the generated
header itself, run through the C preprocessor, so the structure layouts the
tests see are the compiler's, not a hand-written mirror.
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cffi
import pytest

from twoinertia.errors import ParameterError
from twoinertia.export.compiler import find_compiler

CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-ffp-contract=off")


@pytest.fixture(scope="session")
def cc() -> list[str]:
    """The system C compiler, or skip: without one the generated C cannot be checked."""
    try:
        return find_compiler()
    except ParameterError as exc:
        pytest.skip(f"no C compiler: {exc}")


@pytest.fixture(scope="session")
def load_c(cc: list[str]) -> Callable[[Path, str, list[str]], tuple[Any, Any]]:
    """``load_c(dir, header, sources) -> (ffi, lib)``: compile strictly and dlopen."""

    def load(directory: Path, header: str, sources: list[str]) -> tuple[Any, Any]:
        lib_path = directory / "libexport_test.so"
        cmd = [*cc, *CFLAGS, "-shared", "-fPIC", "-o", str(lib_path)]
        cmd += [str(directory / s) for s in sources] + ["-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        assert proc.returncode == 0, proc.stderr
        decls = subprocess.run(
            [*cc, "-E", "-P", str(directory / header)],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        ffi = cffi.FFI()
        ffi.cdef(decls)
        return ffi, ffi.dlopen(str(lib_path))

    return load
