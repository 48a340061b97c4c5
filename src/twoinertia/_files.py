"""Atomic file output: a reader never sees a half-written file."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write"]


def atomic_write(path: str | os.PathLike[str], data: str | bytes, mode: int = 0o644) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same directory.

    The temporary file is flushed and synced, then renamed over ``path`` with
    `os.replace`; on any error it is removed and ``path`` is left as it was.

    Parameters
    ----------
    path : str or PathLike
        Destination file; its directory must exist.
    data : str or bytes
        The content (text is written as UTF-8 with ``\\n`` line ends).
    mode : int
        Permission bits of the written file.

    Returns
    -------
    Path
        ``path``.
    """
    dest = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, dest)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return dest
