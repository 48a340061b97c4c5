"""The system C compiler: finding it and building shared libraries and programs.

Every build is strict C99 (`STRICT_FLAGS`: ``-std=c99 -Wall -Wextra -Werror
-pedantic``), so a warning in generated code fails the build instead of
passing unnoticed, and IEEE arithmetic as written (`FP_FLAGS`: no fast-math,
no fused multiply-add contraction), so the C results equal the numba kernels',
which run without either. The compiler is ``$CC`` if set, else the first of
``cc``, ``gcc``, ``clang`` on the ``PATH``.
"""

from __future__ import annotations

import os
import platform
import shlex
import shutil
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

from twoinertia.errors import ParameterError

__all__ = [
    "FP_FLAGS",
    "STRICT_FLAGS",
    "compile_executable",
    "compile_shared",
    "find_compiler",
    "fmi_platform",
]

STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
FP_FLAGS = ("-O2", "-ffp-contract=off")
_CANDIDATES = ("cc", "gcc", "clang")


def find_compiler() -> list[str]:
    """The C compiler command (``$CC`` split like a shell would, or ``cc``/``gcc``/``clang``).

    Returns
    -------
    list of str
        The command and its leading arguments (``$CC`` may be e.g. ``"ccache gcc"``).

    Raises
    ------
    ParameterError
        If no compiler is found.
    """
    env = os.environ.get("CC", "").strip()
    if env:
        cmd = shlex.split(env)
        if shutil.which(cmd[0]) is None:
            raise ParameterError(f"CC = {env!r} is not an executable on PATH; fix or unset CC")
        return cmd
    for name in _CANDIDATES:
        path = shutil.which(name)
        if path is not None:
            return [path]
    raise ParameterError(
        "no C compiler found (looked for $CC, cc, gcc, clang on PATH); "
        "install one (e.g. apt-get install gcc) or set CC"
    )


def fmi_platform() -> tuple[str, str]:
    """FMI 2.0 platform folder and shared-library suffix of this machine.

    Returns
    -------
    tuple of str
        ``("linux64", ".so")`` on 64-bit x86 Linux, ``("darwin64", ".dylib")``
        on macOS.

    Raises
    ------
    ParameterError
        On a platform FMI 2.0 has no folder name for, or Windows (not built here).
    """
    machine = platform.machine().lower()
    is_64 = sys.maxsize > 2**32
    if sys.platform.startswith("linux") and is_64 and machine in ("x86_64", "amd64"):
        return "linux64", ".so"
    if sys.platform == "darwin" and is_64:
        return "darwin64", ".dylib"
    raise ParameterError(
        f"building FMU binaries on {sys.platform}/{machine} is not supported "
        "(FMI 2.0 names linux64, darwin64, win64); build on 64-bit x86 Linux or macOS"
    )


def _run(cmd: Sequence[str], what: str) -> None:
    try:
        proc = subprocess.run(list(cmd), capture_output=True, text=True, check=False)
    except OSError as exc:
        raise ParameterError(f"cannot run the C compiler {cmd[0]}: {exc.strerror}") from None
    if proc.returncode != 0:
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        first = next((ln for ln in lines if "error" in ln), lines[0] if lines else "")
        raise ParameterError(
            f"the C compiler failed on {what} (exit {proc.returncode}): {first.strip()}"
        )


def compile_shared(
    sources: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    include_dirs: Sequence[str | os.PathLike[str]] = (),
    hidden: bool = False,
    extra_flags: Sequence[str] = (),
) -> Path:
    """Compile C sources into the shared library ``out`` (strict C99, exact FP).

    Parameters
    ----------
    sources : sequence of path
        The ``.c`` files.
    out : path
        The library to write (``.so``/``.dylib``); replaced if present.
    include_dirs : sequence of path
        ``-I`` directories.
    hidden : bool
        Export only the symbols marked for export (``-fvisibility=hidden``), as
        an FMU binary must (only its ``fmi2*`` functions are visible).
    extra_flags : sequence of str
        Further compiler flags.

    Returns
    -------
    Path
        ``out``.
    """
    flags = ["-shared", "-fPIC", *(["-fvisibility=hidden"] if hidden else [])]
    return _build(sources, out, include_dirs, [*flags, *extra_flags])


def compile_executable(
    sources: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    include_dirs: Sequence[str | os.PathLike[str]] = (),
    extra_flags: Sequence[str] = (),
) -> Path:
    """Compile C sources into the program ``out`` (strict C99, exact FP); see `compile_shared`.

    Parameters
    ----------
    sources : sequence of path
        C source files.
    out : path
        The executable to write.
    include_dirs : sequence of path
        Extra ``-I`` directories.
    extra_flags : sequence of str
        Extra compiler flags.

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    return _build(sources, out, include_dirs, list(extra_flags))


def _build(
    sources: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    include_dirs: Sequence[str | os.PathLike[str]],
    flags: list[str],
) -> Path:
    out = Path(out)
    cmd = [
        *find_compiler(),
        *STRICT_FLAGS,
        *FP_FLAGS,
        *flags,
        *(f"-I{d}" for d in include_dirs),
        "-o",
        str(out),
        *(str(s) for s in sources),
        "-lm",
    ]
    _run(cmd, ", ".join(Path(s).name for s in sources))
    return out
