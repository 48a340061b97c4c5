"""Atomic file output: a reader never sees a half-written file.

`atomic_open` is the one implementation (a temporary file in the target's
directory, flushed, synced and renamed over the target with `os.replace` when
the block ends without an error, removed otherwise); `atomic_write` writes a
whole string or bytes object through it. Every writer of the package uses one
of the two.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_open", "atomic_write"]


@contextlib.contextmanager
def atomic_open(
    path: str | os.PathLike[str], mode: str = "w", *, permissions: int = 0o644
) -> Iterator[IO[Any]]:
    """Open a temporary file next to ``path``; renamed over ``path`` only when complete.

    Parameters
    ----------
    path : str or PathLike
        Destination file; its directory must exist.
    mode : {'w', 'wb'}
        Text (UTF-8, no newline translation) or binary.
    permissions : int
        Permission bits of the written file.

    Yields
    ------
    file object
        Write the content to it; on an exception inside the block the
        temporary file is removed and ``path`` is left as it was.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    dest = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    try:
        text = {"encoding": "utf-8", "newline": ""} if mode == "w" else {}
        with os.fdopen(fd, mode, **text) as fh:  # type: ignore[call-overload]
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, permissions)
        os.replace(tmp, dest)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def atomic_write(path: str | os.PathLike[str], data: str | bytes, mode: int = 0o644) -> Path:
    """Write ``data`` to ``path`` through `atomic_open`.

    Parameters
    ----------
    path : str or PathLike
        Destination file; its directory must exist.
    data : str or bytes
        The content (text is written as UTF-8, line ends as given).
    mode : int
        Permission bits of the written file.

    Returns
    -------
    Path
        ``path``.
    """
    raw = data.encode("utf-8") if isinstance(data, str) else data
    with atomic_open(path, "wb", permissions=mode) as fh:
        fh.write(raw)
    return Path(path)
