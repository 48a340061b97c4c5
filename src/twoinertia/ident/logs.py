"""Measurement logs: reading, validation and atomic CSV writing.

A log holds uniformly sampled time ``t`` [s], the drive-side torque ``tau_M``
[N m], the encoder angles ``theta_M``, ``theta_L`` [rad] and optionally the
excitation or reference ``r`` the run was driven by. File types: CSV with a
header line (``.csv``, ``.txt``), NumPy archives (``.npz``), MATLAB files
(``.mat``: up to v7 with `scipy.io.loadmat`, v7.3 = HDF5 with h5py, top-level
arrays and the fields of top-level structs as ``struct.field``) and Parquet
(``.parquet``, ``.pq``, pyarrow). ``columns`` maps each canonical name to the
file's column. Conversions to SI happen here, at the edge: a current column
[A] times the torque constant ``kt`` [N m/A], encoder counts times
``2 pi / 2**encoder_bits`` [rad/count], a time column in ``ms`` or ``us`` and
angles in ``deg`` (``time_unit``, ``angle_unit``).

Units are checked for plausibility (`check_units`, envelope in
`twoinertia.limits`): a sample step above 0.1 s (a time column in
milliseconds), a torsion angle spanning more than 0.5 rad or angle steps of
``360/2**b`` (degrees), whole-number angle steps (counts), two columns with
identical values (a copied column). Each raises `LogError` naming the column
and the option that fixes it, or warns under ``force`` /
`twoinertia.limits.forced`. A UTF-8 byte-order mark is accepted; a file
separated by ``;``, tabs or ``|`` is named as such.

CSV is parsed by pyarrow's multithreaded C++ reader from a memory map; on a
400 000-row log `read_log` takes 20x-34x less wall time and 17x-20x less CPU
time than the pure-Python reader, within 5 ms of CPU of pyarrow's parse
alone (``benchmarks/bench_ident.py``, ``docs/identification.md``). If it
refuses the file, or the columns fail validation, the file is read again by
the precise pure-Python reader, which produces the message.

Every problem with a file raises `LogError` with a one-line message that names
the file, and where relevant the column and the data row (1-based, header not
counted; CSV messages also give the line number in the file).
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from twoinertia import limits
from twoinertia._files import atomic_open
from twoinertia.errors import LogError

__all__ = [
    "ANGLE_UNITS",
    "COLUMNS",
    "TIME_UNITS",
    "Log",
    "LogError",
    "check_units",
    "read_log",
    "require_duration",
    "require_excitation",
    "write_log_csv",
]

# Relative tolerance on the sample step: a step differing from the median step
# by more than this fraction (plus float round-off of the time stamps) makes the
# time base non-uniform.
DT_REL_TOL = 1e-3

_STANDARD = ("t", "tau_M", "theta_M", "theta_L")
COLUMNS = (*_STANDARD, "r")
"""Canonical column names: the four a log needs and the optional excitation/reference ``r``."""

TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6}
"""Accepted units of the time column -> factor to seconds."""
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
"""Accepted units of the angle columns -> factor to radians (see also ``encoder_bits``)."""

_DELIMITERS = {";": "';'", "\t": "tab", "|": "'|'"}


def _default_where(i: int) -> str:
    return f"row {i + 1}"


def _validate(
    source: str,
    columns: Mapping[str, NDArray[np.float64]],
    col_t: str,
    where: Callable[[int], str] = _default_where,
) -> float:
    """Check lengths, finiteness and a uniform increasing time base; return dt [s]."""
    lengths = {name: a.shape for name, a in columns.items()}
    for name, a in columns.items():
        if a.ndim != 1:
            raise LogError(
                f"{source}: column {name!r} must be one-dimensional, got shape {a.shape}"
            )
    if len({a.size for a in columns.values()}) != 1:
        raise LogError(f"{source}: columns have different lengths {lengths}")
    n = next(iter(columns.values())).size
    if n == 0:
        raise LogError(f"{source}: empty log: no data rows")
    for name, a in columns.items():
        finite = np.isfinite(a)
        if not finite.all():
            bad = np.flatnonzero(~finite)
            i = int(bad[0])
            raise LogError(
                f"{source}: {where(i)}, column {name!r}: value {float(a[i])!r} is not finite"
                f" ({bad.size} non-finite value(s) in this column)"
            )
    if n < 2:
        raise LogError(f"{source}: log has 1 sample; at least 2 are needed to define the time step")
    t = columns[col_t]
    step = np.diff(t)
    lo, hi = float(step.min()), float(step.max())
    if lo <= 0.0:
        i = int(np.flatnonzero(step <= 0.0)[0]) + 1
        raise LogError(
            f"{source}: time column {col_t!r} is not increasing at {where(i)}:"
            f" t = {float(t[i])!r} s follows t = {float(t[i - 1])!r} s"
        )
    dt = float(np.median(step, overwrite_input=True))  # step is reordered from here on
    # t increases: its largest magnitude is at an end.
    tol = DT_REL_TOL * dt + 8.0 * np.finfo(float).eps * max(abs(float(t[0])), abs(float(t[-1])))
    # Subtracting dt is monotone: the extreme steps decide (no pass over |step - dt|).
    if hi - dt > tol or dt - lo > tol:
        step = np.diff(t)
        off = np.flatnonzero(np.abs(step - dt) > tol)
        i = int(off[0]) + 1
        raise LogError(
            f"{source}: time column {col_t!r} is not uniformly sampled: step at {where(i)}"
            f" (t = {float(t[i])!r} s) is {float(step[i - 1])!r} s, median step {dt!r} s"
            f" ({off.size} step(s) off by more than {DT_REL_TOL:.0e} relative)"
        )
    return dt


@dataclass(frozen=True, eq=False)
class Log:
    """A uniformly sampled measurement record, SI units.

    Parameters
    ----------
    t : array_like
        Sample times [s], strictly increasing with a uniform step.
    tau_M : array_like
        Drive-side (motor) torque [N m] applied over each sample period.
    theta_M : array_like
        Drive-side (motor) encoder angle [rad].
    theta_L : array_like
        Load-side encoder angle [rad].
    r : array_like, optional
        External excitation or reference the run was driven by (a torque
        excitation [N m] or a velocity reference [rad/s]); uncorrelated with
        the noise, it makes the joint input-output FRF estimate possible.
    source : str
        Where the log came from (file name), used in error messages.

    Attributes
    ----------
    dt : float
        Sampling period [s], the median time step.

    Raises
    ------
    LogError
        For arrays of unequal length, non-finite values, or a time base that
        is not strictly increasing and uniform.
    """

    t: NDArray[np.float64]
    tau_M: NDArray[np.float64]
    theta_M: NDArray[np.float64]
    theta_L: NDArray[np.float64]
    r: NDArray[np.float64] | None = None
    source: str = "log"
    dt: float = field(init=False, default=0.0)

    def __post_init__(self) -> None:
        cols = {}
        for name in COLUMNS:
            if name == "r" and self.r is None:
                continue
            a = np.asarray(getattr(self, name), dtype=float)
            if a.flags.writeable:  # a read-only array (a reader's own buffer) is kept as is
                a = a.copy()
                a.setflags(write=False)
            object.__setattr__(self, name, a)
            cols[name] = a
        object.__setattr__(self, "dt", _validate(self.source, cols, "t"))

    @classmethod
    def from_columns(cls, columns: Mapping[str, Any], source: str = "log") -> Log:
        """A log from a mapping with ``t, tau_M, theta_M, theta_L`` and optionally ``r``."""
        return cls(**{name: columns[name] for name in COLUMNS if name in columns}, source=source)

    def head(self, n: int) -> Log:
        """The first ``n`` samples.

        Parameters
        ----------
        n : int
            Number of samples kept.

        Returns
        -------
        Log
        """
        cols = {name: getattr(self, name) for name in COLUMNS if getattr(self, name) is not None}
        return Log.from_columns({k: v[:n] for k, v in cols.items()}, self.source)

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """Record length ``n * dt`` [s]."""
        return self.n * self.dt

    @property
    def dtheta(self) -> NDArray[np.float64]:
        """Torsion angle ``theta_M - theta_L`` [rad]."""
        return self.theta_M - self.theta_L


def require_duration(log: Log, n_samples: int, why: str) -> None:
    """Raise `LogError` unless ``log`` has at least ``n_samples`` samples.

    Parameters
    ----------
    log : Log
        The record.
    n_samples : int
        Minimum number of samples.
    why : str
        What needs them (put in the message, e.g. ``"nperseg=4096 (0.49 Hz)"``).
    """
    if log.n < n_samples:
        raise LogError(
            f"{log.source}: record too short: {log.n} samples ({log.duration:.4g} s);"
            f" {why} needs at least {n_samples} samples ({n_samples * log.dt:.4g} s)"
        )


def require_excitation(log: Log, column: str = "tau_M") -> None:
    """Raise `LogError` if ``column`` of ``log`` is constant (nothing excites the plant).

    Parameters
    ----------
    log : Log
        The record.
    column : str
        The input column (``"tau_M"`` or ``"r"``).
    """
    values = getattr(log, column)
    if values is None:
        raise LogError(f"{log.source}: no column {column!r} in the log")
    if not np.ptp(values) > 0.0:
        raise LogError(
            f"{log.source}: no excitation: column {column!r} is constant ({float(values[0])!r})"
            " over the whole log; an FRF needs a varying torque (e.g. 'twoinertia experiment"
            " frf' runs a multisine)"
        )


def _whole_numbers(a: NDArray[np.float64]) -> bool:
    head = a[:64]  # most logs of radians show it at once, without a pass over the column
    if not np.all(head == np.round(head)):
        return False
    return bool(np.all(a == np.round(a)) and np.any(np.abs(np.diff(a)) >= 1.0))


_QUANTUM_BITS = range(8, 31)  # encoder resolutions looked for [bit/rev]
_QUANTUM_TOL = 1e-4  # a step is a multiple of a quantum within this fraction of it


def _quantum_bits(steps: NDArray[np.float64], full_turn: float) -> int | None:
    """The coarsest b in `_QUANTUM_BITS` whose quantum ``full_turn / 2**b`` divides every step.

    ``steps`` are positive: each must be a whole number (>= 1) of quanta.
    """
    for b in _QUANTUM_BITS:
        r = steps / (full_turn / 2.0**b)
        if np.all(r > 1.0 - _QUANTUM_TOL) and np.all(np.abs(r - np.round(r)) < _QUANTUM_TOL):
            return b
    return None


# Angle steps `_degree_bits` draws its distinct values from: about this many
# per column, spread evenly over the record (all steps when fewer of them move;
# sorting all of a long log's steps was a third of the CSV fast path's checks).
_DEGREE_SAMPLE = 1 << 14


def _degree_bits(angles: list[NDArray[np.float64]]) -> int | None:
    """b if the angle steps are multiples of ``360 / 2**b`` deg but of no radian quantum."""
    parts = []
    for a in angles:
        k = max(1, (a.size - 1) // _DEGREE_SAMPLE)
        steps = np.abs(a[1::k] - a[:-1:k])  # every k-th step
        if k > 1 and np.count_nonzero(steps) < _DEGREE_SAMPLE // 4:
            steps = np.abs(np.diff(a))  # an angle that seldom moves: all its steps
        parts.append(steps[steps > 0.0])
    pos = np.unique(np.concatenate(parts))  # sorted: a sample across the whole range
    pos = pos[np.linspace(0, pos.size - 1, min(pos.size, 200)).astype(int)] if pos.size else pos
    if pos.size == 0 or _quantum_bits(pos, 2.0 * math.pi) is not None:
        return None
    return _quantum_bits(pos, 360.0)


def check_units(
    log: Log,
    raw: Mapping[str, NDArray[np.float64]],
    *,
    counts: bool = False,
    angle_unit: str = "rad",
    force: bool = False,
    names: Mapping[str, str] | None = None,
) -> None:
    """Check that the units of a log are plausible (envelope in `twoinertia.limits`).

    Parameters
    ----------
    log : Log
        The record in SI units.
    raw : mapping of str to ndarray
        Canonical name -> the column as read (before unit conversion).
    counts : bool
        The angles were given as encoder counts (``encoder_bits``).
    angle_unit : str
        Unit the angles were given in.
    force : bool
        Warn instead of raising.
    names : mapping of str to str, optional
        Canonical name -> the file's column name, for the messages.

    Raises
    ------
    LogError
        A sample step outside `twoinertia.limits.LOG_DT`, angles that look like
        counts or degrees, a torsion span beyond
        `twoinertia.limits.LOG_MAX_TWIST_SPAN_RAD`, two identical columns
        (unless forced).
    """
    src = log.source
    col = dict(names or {}).get

    def bad(message: str) -> None:
        limits.implausible(f"{src}: {message}", force=force, error=LogError)

    rng = limits.LOG_DT
    if log.dt not in rng:
        units = [u for u, f in TIME_UNITS.items() if f < 1.0 and log.dt * f in rng]
        fix = (
            f"is the time column in {units[0]}? give --time-unit {units[0]}"
            f" (time_unit={units[0]!r})"
            if units
            else "is the time column in seconds?"
        )
        bad(
            f"sample step dt = {log.dt:g} s of the time column {col('t', 't')!r} is outside"
            f" {rng.text()} ({rng.why}); {fix}"
        )
    angles = [c for c in ("theta_M", "theta_L") if c in raw]
    if not counts:
        for c in angles:
            if _whole_numbers(raw[c]):
                bad(
                    f"angle column {col(c, c)!r} holds whole numbers with steps of 1 or more:"
                    " encoder counts? give --encoder-bits N (encoder_bits=N)"
                )
        if angle_unit == "rad":
            b = _degree_bits([raw[c] for c in angles])
            if b is not None:
                bad(
                    f"the smallest angle step is 360/2**{b}: angles in degrees of a {b}-bit"
                    " encoder? give --angle-unit deg (angle_unit='deg')"
                )
    span = float(np.ptp(log.dtheta))
    if span > limits.LOG_MAX_TWIST_SPAN_RAD:
        bad(
            f"theta_M - theta_L spans {span:.4g} rad, more than the plausible"
            f" {limits.LOG_MAX_TWIST_SPAN_RAD:g} rad (twice the largest eps plus the"
            " elastic twist): angles in degrees (give --angle-unit deg), encoder counts"
            " (give --encoder-bits N) or wrapped at +-pi (unwrap them)?"
        )
    # A column that varies (its ends differ, or else its range is not zero).
    used = [c for c in COLUMNS if c in raw and (raw[c][0] != raw[c][-1] or np.ptp(raw[c]) > 0.0)]
    for i, a in enumerate(used):
        for b_ in used[i + 1 :]:
            if raw[a][0] == raw[b_][0] and np.array_equal(raw[a], raw[b_]):
                bad(
                    f"columns {col(a, a)!r} and {col(b_, b_)!r} hold identical values: one"
                    " column copied into the other? map the right ones with --col NAME=COLUMN"
                )


def _read_csv_fast(path: Path, wanted: list[str], optional: list[str]) -> dict[str, Any] | None:
    """pyarrow's CSV reader; None whenever it cannot give exactly what `_read_csv` would.

    Leading comment and blank lines are skipped; a comment further down makes
    pyarrow fail, and the precise reader takes over.
    """
    import pyarrow as pa
    import pyarrow.csv as pacsv

    try:
        with path.open("rb") as fh:
            head = fh.read(1 << 16)
        lines = head.splitlines()
        skip = 0
        while skip < len(lines) and (not lines[skip].strip() or lines[skip].lstrip()[:1] == b"#"):
            skip += 1
        if skip == len(lines):
            return None
        raw = next(csv.reader([lines[skip].decode("utf-8-sig")]), [])
    except (OSError, UnicodeDecodeError, csv.Error):
        return None
    by_name = {h.strip(): h for h in raw}
    if len(by_name) < len(raw) or any(c not in by_name for c in wanted):
        return None
    names = wanted + [c for c in optional if c in by_name]
    try:
        # Memory-mapped: the parser reads the page cache, no copy of the file.
        with pa.memory_map(str(path), "r") as src:
            table = pacsv.read_csv(
                src,
                read_options=pacsv.ReadOptions(skip_rows=skip),
                convert_options=pacsv.ConvertOptions(
                    include_columns=[by_name[c] for c in names],
                    column_types={by_name[c]: pa.float64() for c in names},
                    null_values=[],
                    strings_can_be_null=False,
                    quoted_strings_can_be_null=False,
                ),
            )
    except (pa.ArrowException, OSError, ValueError):
        return None
    out = {}
    for c in names:
        col = table.column(by_name[c])
        if col.null_count:
            return None
        # One buffer, then a zero-copy read-only view (four times faster than
        # to_numpy's concatenation of the chunks; `Log` keeps it without a copy).
        out[c] = col.combine_chunks().to_numpy()
    return out


def _read_csv(
    path: Path, wanted: list[str], optional: list[str]
) -> tuple[dict[str, NDArray[np.float64]], Callable]:
    source = str(path)
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            lines = [(k + 1, line) for k, line in enumerate(fh)]
    except UnicodeDecodeError as exc:
        raise LogError(
            f"{source}: not a text file (byte {exc.start} is not UTF-8); a CSV log is text"
            " with a header line (or give a .npz, .mat or .parquet file)"
        ) from None
    except OSError as exc:
        raise LogError(f"{source}: cannot read file: {exc.strerror or exc}") from None
    lines = [(no, line) for no, line in lines if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise LogError(f"{source}: empty file: no header line and no data rows")
    try:
        rows = list(csv.reader([line for _, line in lines]))
    except csv.Error as exc:
        raise LogError(f"{source}: malformed CSV: {exc}") from None
    header = [h.strip() for h in rows[0]]
    body = rows[1:]
    line_no = [no for no, _ in lines[1:]]
    if not body:
        raise LogError(f"{source}: empty log: header {header} but no data rows")
    used = wanted + [c for c in optional if c in header]
    twice = [c for c in used if header.count(c) > 1]
    if twice:
        cols = [j + 1 for j, h in enumerate(header) if h == twice[0]]
        raise LogError(
            f"{source}: column {twice[0]!r} appears {len(cols)} times in the header"
            f" (columns {', '.join(map(str, cols))}); keep one, or rename the others"
        )
    missing = [c for c in wanted if c not in header]
    if missing:
        sep = next((name for d, name in _DELIMITERS.items() if any(d in h for h in header)), None)
        if sep is not None:
            raise LogError(
                f"{source}: the header {lines[0][1].strip()!r} is {sep}-separated; a CSV log is"
                " comma-separated: convert the file (e.g. replace the separators by commas)"
            )
        raise LogError(f"{source}: missing column {missing[0]!r}; columns found: {header}")

    def where(i: int) -> str:
        return f"row {i + 1} (line {line_no[i]})"

    index = {c: header.index(c) for c in wanted + [c for c in optional if c in header]}
    out: dict[str, NDArray[np.float64]] = {}
    for c, j in index.items():
        values = np.empty(len(body))
        for i, row in enumerate(body):
            if j >= len(row):
                raise LogError(
                    f"{source}: {where(i)} has {len(row)} cells, header has {len(header)}:"
                    f" column {c!r} is missing"
                )
            cell = row[j].strip()
            try:
                values[i] = float(cell)
            except ValueError:
                raise LogError(
                    f"{source}: {where(i)}, column {c!r}: cannot read a number from {cell!r}"
                ) from None
        out[c] = values
    return out, where


def _numeric_column(source: str, name: str, raw: object) -> NDArray[np.float64]:
    a = np.asarray(raw)
    if a.ndim > 1:
        a = np.squeeze(a)
    if a.ndim == 0:
        a = a.reshape(1)
    if a.dtype.kind in "biuf":
        return a.astype(float)
    if a.dtype.kind == "c":
        raise LogError(f"{source}: column {name!r} is complex; a real number per row is needed")
    flat = a.ravel()
    values = np.empty(flat.size)
    for i, v in enumerate(flat):
        try:
            values[i] = float(v)
        except (TypeError, ValueError):
            raise LogError(
                f"{source}: row {i + 1}, column {name!r}: value {v!r} is not a number"
            ) from None
    return values


def _mat73(path: Path) -> dict[str, Any]:
    """Numeric arrays of a MATLAB v7.3 (HDF5) file: top level and ``struct.field``."""
    import h5py

    found: dict[str, Any] = {}
    with h5py.File(path, "r") as fh:
        for name, obj in fh.items():
            if name.startswith("#"):  # MATLAB's reference store
                continue
            items = obj.items() if isinstance(obj, h5py.Group) else [(None, obj)]
            for sub, ds in items:
                if isinstance(ds, h5py.Dataset):
                    key = name if sub is None else f"{name}.{sub}"
                    cls = ds.attrs.get("MATLAB_class", b"double")
                    cls = cls.decode() if isinstance(cls, bytes) else str(cls)
                    found[key] = ds[()] if cls not in ("char", "cell", "struct") else np.array([])
    return found


def _read_archive(
    path: Path, wanted: list[str], optional: list[str], kind: str
) -> dict[str, NDArray[np.float64]]:
    source = str(path)
    try:
        if kind == "npz":
            # Our own handle: np.load leaves its file open when the archive is truncated.
            with path.open("rb") as fh, np.load(fh, allow_pickle=False) as data:
                found = {k: data[k] for k in data.files}
        elif kind == "parquet":
            import pyarrow.parquet as pq

            table = pq.read_table(path)
            found = {name: table.column(name).to_numpy() for name in table.column_names}
        else:
            import h5py

            if h5py.is_hdf5(path):
                found = _mat73(path)
            else:
                import scipy.io

                mat = scipy.io.loadmat(path)
                found = {k: v for k, v in mat.items() if not k.startswith("__")}
    except (OSError, ValueError, EOFError) as exc:
        # An empty or truncated file ends up here as well as a foreign one.
        if path.exists() and path.stat().st_size == 0:
            raise LogError(f"{source}: empty file") from None
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise LogError(f"{source}: cannot read {kind} file: {msg}") from None
    except Exception as exc:  # scipy.io, h5py and pyarrow raise assorted types on bad files
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise LogError(f"{source}: cannot read {kind} file: {msg}") from None
    if not found:
        raise LogError(f"{source}: empty file: no arrays stored")
    missing = [c for c in wanted if c not in found]
    if missing:
        raise LogError(f"{source}: missing column {missing[0]!r}; columns found: {sorted(found)}")
    names = wanted + [c for c in optional if c in found]
    return {c: _numeric_column(source, c, found[c]) for c in names}


_SUFFIXES = {
    ".csv": "csv",
    ".txt": "csv",
    ".npz": "npz",
    ".mat": "mat",
    ".parquet": "parquet",
    ".pq": "parquet",
}


def read_log(
    path: str | os.PathLike[str],
    *,
    columns: Mapping[str, str] | None = None,
    col_t: str = "t",
    col_tau: str = "tau_M",
    col_theta_M: str = "theta_M",
    col_theta_L: str = "theta_L",
    kt: float | None = None,
    encoder_bits: int | None = None,
    time_unit: str = "s",
    angle_unit: str = "rad",
    force: bool = False,
    fast: bool = True,
) -> Log:
    """Read a measurement log from CSV, ``.npz``, ``.mat`` (any version) or Parquet.

    Parameters
    ----------
    path : str or path-like
        File; its suffix selects the reader (``.csv``/``.txt``, ``.npz``,
        ``.mat``, ``.parquet``/``.pq``).
    columns : mapping of str to str, optional
        File column of each canonical name (`COLUMNS`: ``t``, ``tau_M``,
        ``theta_M``, ``theta_L``, ``r``), e.g. ``{"tau_M": "iq", "r": "exc"}``;
        names left out keep the ``col_*`` arguments. The excitation/reference
        ``r`` is read if mapped (then required) or if the file has a column
        ``r``. Other columns are ignored.
    col_t, col_tau, col_theta_M, col_theta_L : str
        Names of the time [s], torque [N m] (or current [A], see ``kt``),
        motor angle and load angle [rad] (or counts, see ``encoder_bits``)
        columns (the same as ``columns``; kept for compatibility).
    kt : float, optional
        Torque constant [N m/A]. If given, the torque column is a motor current
        [A] and ``tau_M = kt * current``.
    encoder_bits : int, optional
        Encoder resolution [bit/rev]. If given, the angle columns hold integer
        counts, converted with ``2 pi / 2**encoder_bits`` [rad/count].
    time_unit : {'s', 'ms', 'us'}
        Unit of the time column (`TIME_UNITS`).
    angle_unit : {'rad', 'deg'}
        Unit of the angle columns (`ANGLE_UNITS`; not with ``encoder_bits``).
    force : bool
        Warn instead of raising when the units look implausible (`check_units`).
    fast : bool
        CSV: try pyarrow's reader first (False: the pure-Python reader only,
        the baseline of ``benchmarks/bench_ident.py``; same result).

    Returns
    -------
    Log
        The record in SI units.

    Raises
    ------
    LogError
        One-line message naming the problem: unknown file type, unreadable or
        empty file, missing column (with the columns found), non-numeric cell
        (row and column), NaN/inf (row and column), time not increasing or not
        uniform (row and time), non-integer counts with ``encoder_bits``, an
        unknown canonical name in ``columns``, a column named twice, a file
        separated by ``;``/tabs, implausible units (`check_units`).
    """
    p = Path(path)
    source = str(p)
    if kt is not None and not (isinstance(kt, (int, float)) and math.isfinite(kt) and kt > 0):
        raise LogError(f"{source}: kt must be a positive torque constant in N m/A, got {kt!r}")
    if encoder_bits is not None and not (
        isinstance(encoder_bits, int)
        and not isinstance(encoder_bits, bool)
        and 1 <= encoder_bits <= 64
    ):
        raise LogError(
            f"{source}: encoder_bits must be an integer in [1, 64], got {encoder_bits!r}"
        )
    if time_unit not in TIME_UNITS:
        raise LogError(f"{source}: time_unit must be one of {list(TIME_UNITS)}, got {time_unit!r}")
    if angle_unit not in ANGLE_UNITS:
        raise LogError(
            f"{source}: angle_unit must be one of {list(ANGLE_UNITS)}, got {angle_unit!r}"
        )
    if angle_unit != "rad" and encoder_bits is not None:
        raise LogError(f"{source}: give angle_unit or encoder_bits, not both")
    mapping = {"t": col_t, "tau_M": col_tau, "theta_M": col_theta_M, "theta_L": col_theta_L}
    unknown = sorted(set(columns or {}) - set(COLUMNS))
    if unknown:
        raise LogError(
            f"{source}: unknown column name(s) {unknown} in the mapping; known: {list(COLUMNS)}"
        )
    mapping.update(columns or {})
    wanted = [mapping[c] for c in _STANDARD] + ([mapping["r"]] if "r" in mapping else [])
    optional = [] if "r" in mapping else ["r"]
    if len(set(wanted)) < len(wanted):
        raise LogError(f"{source}: one file column mapped to two names: {mapping}")
    mapping.setdefault("r", "r")
    suffix = p.suffix.lower()
    kind = _SUFFIXES.get(suffix)
    if kind is None:
        raise LogError(
            f"{source}: unknown file type {p.suffix!r}; use .csv, .npz, .mat or .parquet"
        )
    if not p.is_file():
        raise LogError(f"{source}: no such file")

    def encoder_check(cols: dict[str, NDArray[np.float64]], where: Callable[[int], str]) -> None:
        if encoder_bits is None:
            return
        for c in (mapping["theta_M"], mapping["theta_L"]):
            frac = np.abs(cols[c] - np.round(cols[c]))
            bad = np.flatnonzero(frac > 1e-6)
            if bad.size:
                i = int(bad[0])
                raise LogError(
                    f"{source}: {where(i)}, column {c!r}: encoder_bits={encoder_bits} given"
                    f" but {float(cols[c][i])!r} is not an integer count"
                )

    def build(cols: dict[str, NDArray[np.float64]], where: Callable[[int], str]) -> Log:
        _validate(source, cols, mapping["t"], where)  # the messages with the file's rows
        encoder_check(cols, where)
        return _as_log(cols)

    def _as_log(cols: dict[str, NDArray[np.float64]]) -> Log:
        def scaled(name: str, factor: float | None) -> NDArray[np.float64]:
            return cols[mapping[name]] if factor is None else cols[mapping[name]] * factor

        if encoder_bits is not None:
            angle_scale: float | None = 2.0 * math.pi / 2.0**encoder_bits
        else:
            angle_scale = None if angle_unit == "rad" else ANGLE_UNITS[angle_unit]
        log = Log(
            t=scaled("t", None if time_unit == "s" else TIME_UNITS[time_unit]),
            tau_M=scaled("tau_M", kt),
            theta_M=scaled("theta_M", angle_scale),
            theta_L=scaled("theta_L", angle_scale),
            r=cols.get(mapping["r"]),
            source=source,
        )
        check_units(
            log,
            {c: cols[mapping[c]] for c in COLUMNS if mapping[c] in cols},
            counts=encoder_bits is not None,
            angle_unit=angle_unit,
            force=force,
            names=mapping,
        )
        return log

    if kind != "csv":
        return build(_read_archive(p, wanted, optional, kind), _default_where)
    cols = _read_csv_fast(p, wanted, optional) if fast else None
    if cols is not None:
        try:
            encoder_check(cols, _default_where)
            return _as_log(cols)  # Log validates the columns
        except LogError:
            pass  # the precise reader below gives the message with the file's line numbers
    slow, where = _read_csv(p, wanted, optional)
    return build(slow, where)


def write_log_csv(
    path: str | os.PathLike[str],
    t: ArrayLike,
    tau_M: ArrayLike,
    theta_M: ArrayLike,
    theta_L: ArrayLike,
    extra: Mapping[str, ArrayLike] | None = None,
) -> Path:
    """Write a log as CSV with a header line, atomically.

    The data go to a temporary file in the target directory, which is renamed
    over ``path`` only when complete, so an error never leaves a partial file.

    Parameters
    ----------
    path : str or path-like
        Target file.
    t : array_like
        Sample times [s].
    tau_M : array_like
        Drive-side torque [N m].
    theta_M, theta_L : array_like
        Motor and load angles [rad].
    extra : mapping of str to array_like, optional
        Further columns (name -> values), written after the standard four.

    Returns
    -------
    pathlib.Path
        The written file.

    Raises
    ------
    LogError
        For columns of unequal length or non-finite values, a time base that
        is not uniform, or a bad extra column name.
    """
    p = Path(path)
    cols: dict[str, NDArray[np.float64]] = {
        "t": np.asarray(t, dtype=float),
        "tau_M": np.asarray(tau_M, dtype=float),
        "theta_M": np.asarray(theta_M, dtype=float),
        "theta_L": np.asarray(theta_L, dtype=float),
    }
    for name, values in (extra or {}).items():
        if name in cols or not name or any(ch in name for ch in ',"\r\n#') or name != name.strip():
            raise LogError(f"{p}: bad or duplicate extra column name {name!r}")
        cols[name] = np.asarray(values, dtype=float)
    _validate(str(p), cols, "t")
    data = np.column_stack(list(cols.values()))
    with atomic_open(p) as fh:
        fh.write(",".join(cols) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.17g")
    return p
