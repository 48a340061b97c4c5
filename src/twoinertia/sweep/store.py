"""The results directory of a sweep: one Parquet file per finished chunk, a manifest, the summary.

Layout of ``DIR``::

    part-00000.parquet ...   one file per finished chunk: run, parameters, status, metrics
    _sweep.json              the manifest: the spec, its fingerprint, --max-runs, chunking
    _summary.html            the summary page (`twoinertia.sweep.maps`), _summary.json

Each chunk is written to a temporary file (``.part-....tmp``) and renamed when
complete (`twoinertia._files.atomic_write`), so a chunk file is either whole
or absent; ``--resume`` runs the chunks without a file and never a run twice.
Files whose names begin with ``.`` or ``_`` are skipped by Arrow's dataset
discovery, so ``pandas.read_parquet(DIR)`` reads exactly the chunks.
"""

from __future__ import annotations

import io
import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from twoinertia._files import atomic_write
from twoinertia.errors import ParameterError

__all__ = ["MANIFEST", "SweepStore"]

MANIFEST = "_sweep.json"
_PART = re.compile(r"^part-(\d{5,})\.parquet$")
FORMAT = 1


class SweepStore:
    """The results directory ``out`` of one sweep.

    Parameters
    ----------
    out : str or Path
        The directory (created when the sweep starts).
    """

    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)

    @property
    def manifest_path(self) -> Path:
        """``DIR/_sweep.json``."""
        return self.out / MANIFEST

    def chunk_path(self, index: int) -> Path:
        """``DIR/part-NNNNN.parquet``: where chunk ``index`` is written (`write_chunk`).

        Parameters
        ----------
        index : int
            Chunk number, >= 0 (`twoinertia.sweep.runner.Plan.chunk`), zero-padded to
            five digits in the name, as `done` reads it back.

        Returns
        -------
        pathlib.Path
        """
        return self.out / f"part-{index:05d}.parquet"

    def done(self) -> set[int]:
        """Chunks whose file exists."""
        if not self.out.is_dir():
            return set()
        return {int(m.group(1)) for p in self.out.iterdir() if (m := _PART.match(p.name))}

    def read_manifest(self) -> dict[str, Any] | None:
        """The manifest, or None if the directory holds no sweep."""
        try:
            text = self.manifest_path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return None
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ParameterError(f"{self.manifest_path}: not a sweep manifest ({exc})") from None
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise ParameterError(f"{self.manifest_path}: not a sweep manifest of this version")
        return doc

    def check(self, manifest: dict[str, Any], resume: bool) -> set[int]:
        """Check ``DIR`` for the sweep ``manifest``; return the chunks already done.

        Writes nothing.

        Parameters
        ----------
        manifest : dict
            ``fingerprint``, ``spec``, ``max_runs``, ``chunk_size``, ``n_chunks``, ...
        resume : bool
            Finish a sweep already in ``DIR`` (same spec and ``--max-runs``).

        Raises
        ------
        ParameterError
            ``DIR`` is a file, holds other files, holds another sweep, or holds
            this sweep without ``resume``.
        """
        if self.out.exists() and not self.out.is_dir():
            raise ParameterError(f"--out {self.out} is a file; give a directory")
        old = self.read_manifest()
        if old is None:
            if self.out.is_dir() and any(self.out.iterdir()):
                raise ParameterError(
                    f"--out {self.out} is not empty and holds no sweep; give a new directory"
                )
            return set()
        if not resume:
            raise ParameterError(
                f"--out {self.out} already holds a sweep ({old['spec']['name']}); add --resume to "
                "finish it, or give another directory"
            )
        if any(old.get(k) != manifest[k] for k in ("fingerprint", "max_runs", "chunk_size")):
            raise ParameterError(
                f"--resume: {self.out} holds a different sweep ({old['spec']['name']}, max_runs "
                f"{old.get('max_runs')}); resume it with the same spec and --max-runs, or give "
                "another directory"
            )
        return {i for i in self.done() if i < manifest["n_chunks"]}

    def begin(self, manifest: dict[str, Any]) -> None:
        """Create ``DIR`` and write the manifest (atomically).

        Parameters
        ----------
        manifest : dict
            As `check`.
        """
        self.out.mkdir(parents=True, exist_ok=True)
        doc = {"format": FORMAT, **manifest}
        atomic_write(self.manifest_path, json.dumps(doc, indent=2, sort_keys=True))

    def write_chunk(self, index: int, columns: dict[str, np.ndarray]) -> Path:
        """Write chunk ``index`` as one Parquet file, atomically.

        Parameters
        ----------
        index : int
            Chunk number.
        columns : dict of str to ndarray
            Column name -> values (float, int or str).
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table({k: pa.array(v) for k, v in columns.items()})
        buf = io.BytesIO()
        pq.write_table(table, buf, compression="zstd")
        return atomic_write(self.chunk_path(index), buf.getvalue())

    def read(self) -> Any:
        """All finished chunks as one ``pandas.DataFrame``, sorted by run."""
        import pandas as pd

        if not self.done():
            raise ParameterError(f"{self.out} holds no finished chunk")
        return pd.read_parquet(self.out).sort_values("run", ignore_index=True)
