"""Running a sweep: chunks as Dask tasks, each finished chunk written as it arrives.

`run_sweep` does, in this order, so that a bad spec, a bad directory or an
unreachable scheduler fails before any run:

1. sample the parameter space (`twoinertia.sweep.sampling`) and take the
   ``--max-runs`` subset; cut the runs into chunks of ``chunk_size``;
2. check the results directory (`twoinertia.sweep.store`): a new sweep, or
   ``--resume`` of the same spec, whose finished chunks are skipped;
3. connect to the scheduler at ``--scheduler tcp://HOST:PORT`` (started with
   ``dask scheduler`` and ``dask worker``), or start a
   ``dask.distributed.LocalCluster`` on 127.0.0.1 (processes, one thread
   each, as many as cores or ``--workers``);
4. resolve the scenario's starting point (`twoinertia.sweep.scenarios.make_context`:
   the base design) and check every axis's extreme values on it;
5. warm the workers once (`WarmUp`: each worker loads the compiled kernels
   from numba's on-disk cache, or compiles them once into it, before its
   first task; the cache is shared by the workers of a machine: next to the
   installed sources, or ``NUMBA_CACHE_DIR``, which the local workers inherit);
6. submit one task per chunk left; as each finishes, the client writes its
   Parquet file and updates the progress bar on stderr. A worker that dies
   loses its task, which the scheduler reruns elsewhere; the client writes
   each chunk once, so every run appears exactly once.

When all chunks are in, the summary page is written (`twoinertia.sweep.maps`).
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import re
import sys
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from twoinertia import limits
from twoinertia.errors import ParameterError
from twoinertia.sweep.sampling import sample, spread
from twoinertia.sweep.scenarios import SCENARIOS, ChunkTask, Context, make_context, run_inputs
from twoinertia.sweep.spec import SweepSpec
from twoinertia.sweep.store import SweepStore

__all__ = ["Plan", "SweepResult", "WarmUp", "compute_chunk", "plan", "run_sweep", "warm_up"]

CONNECT_TIMEOUT_S = 10.0
_ADDRESS = re.compile(r"^(tcp|tls)://[^\s:/]+:\d{1,5}$")


@dataclass(frozen=True)
class Plan:
    """The runs of a sweep and their chunks.

    Attributes
    ----------
    runs : ndarray of int64
        The run numbers to run (all, or the ``--max-runs`` subset).
    values : dict of str to ndarray
        Each swept parameter's value for each run of ``runs``.
    n_total : int
        Runs in the full sample.
    chunk_size : int
        Runs per chunk.
    """

    runs: np.ndarray
    values: dict[str, np.ndarray]
    n_total: int
    chunk_size: int

    @property
    def n_chunks(self) -> int:
        """Number of chunks."""
        return math.ceil(self.runs.size / self.chunk_size)

    def chunk(self, index: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Run numbers and parameter values of chunk ``index``.

        Chunk ``index`` holds the entries ``index * chunk_size`` up to, not including,
        ``(index + 1) * chunk_size`` of ``runs``; the last chunk holds what remains.

        Parameters
        ----------
        index : int
            Chunk number, ``0 <= index < n_chunks``.

        Returns
        -------
        runs : ndarray of int64
            Its run numbers.
        values : dict of str to ndarray
            Each swept parameter's value for each of those runs.
        """
        sl = slice(index * self.chunk_size, (index + 1) * self.chunk_size)
        return self.runs[sl], {k: v[sl] for k, v in self.values.items()}


def plan(spec: SweepSpec, max_runs: int | None = None) -> Plan:
    """Sample ``spec`` and take the evenly spread subset of ``max_runs``.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    max_runs : int, optional
        Run at most this many (`twoinertia.sweep.sampling.spread`).
    """
    full = sample(spec)
    n_total = len(next(iter(full.values())))
    runs = spread(n_total, max_runs)
    return Plan(runs, {k: v[runs] for k, v in full.items()}, n_total, spec.chunk_size)


@dataclass(frozen=True)
class SweepResult:
    """What `run_sweep` did.

    Attributes
    ----------
    out : Path
        The results directory (``pandas.read_parquet(out)``).
    n_runs : int
        Runs in the sweep (after ``--max-runs``).
    n_chunks : int
        Chunks in the sweep.
    resumed_chunks : int
        Chunks already finished before this call (``--resume``).
    ran : int
        Runs computed by this call.
    seconds : float
        Wall time of the chunks run by this call, after the workers' warm-up [s].
    status : dict of str to int
        Runs per status over the whole sweep.
    summary : Path or None
        The summary page.
    """

    out: Path
    n_runs: int
    n_chunks: int
    resumed_chunks: int
    ran: int
    seconds: float
    status: dict[str, int]
    summary: Path | None


def compute_chunk(task: ChunkTask) -> dict[str, np.ndarray]:
    """Run one chunk (on a worker): the columns of its Parquet file.

    Parameters
    ----------
    task : ChunkTask
        The chunk's run numbers and swept values, and the sweep's resolved
        `Context`; its scenario (`twoinertia.sweep.scenarios.SCENARIOS`) runs it.

    Returns
    -------
    dict of str to ndarray
        ``run``, the swept parameters, ``status``, ``t_fail_s``, the metrics.
    """
    out = SCENARIOS[task.context.scenario].compute(task)
    return {"run": task.runs, **task.values, **out}


def warm_up(task: ChunkTask) -> None:
    """Run the first run of ``task`` and discard it: a chunk then needs nothing more loaded.

    The compiled kernels come from numba's on-disk cache (or are compiled
    once into it by the first worker that needs them).

    Parameters
    ----------
    task : ChunkTask
        A chunk of the sweep (only its first run is run).
    """
    runs, values = task.runs[:1], {k: v[:1] for k, v in task.values.items()}
    compute_chunk(ChunkTask(task.index, task.context, runs, values))


try:
    from distributed.diagnostics.plugin import WorkerPlugin as _WorkerPlugin
except ImportError:  # pragma: no cover - distributed is a dependency
    _WorkerPlugin = object  # type: ignore[assignment,misc]


class WarmUp(_WorkerPlugin):  # type: ignore[misc,valid-type]
    """Worker plugin: `warm_up` once per worker (also a restarted one), before its first task.

    Parameters
    ----------
    task : ChunkTask
        A chunk of the sweep whose first run warms the worker.
    """

    name = "twoinertia-warm-up"

    def __init__(self, task: ChunkTask) -> None:
        self.task = task

    def setup(self, worker: Any) -> None:
        """Called by the worker when the plugin is registered or the worker starts.

        Parameters
        ----------
        worker : distributed.Worker
            The worker.
        """
        warm_up(self.task)


def _check_axes(spec: SweepSpec, ctx: Context) -> None:
    """Build the inputs at each axis's extreme values so that a bad range fails now."""
    for axis in spec.axes:
        ends = axis.values if axis.values is not None else (axis.low, axis.high)
        for value in ends:
            try:
                run_inputs(ctx, {axis.name: value})
            except ParameterError as exc:
                raise ParameterError(
                    f"{spec.source}: [parameters.{axis.name}] = {value!r}: {exc}"
                ) from None


@contextlib.contextmanager
def _connect(scheduler: str | None, workers: int | None) -> Iterator[Any]:
    """A ``distributed.Client``: to ``scheduler``, or to a new LocalCluster."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise ParameterError(
                f"--scheduler {scheduler}: no dask scheduler answered within "
                f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}); start one with `dask scheduler` "
                "and workers with `dask worker ADDRESS`, or leave --scheduler out to run locally"
            ) from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1  # processes, one thread each
    cluster = LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=":0",  # any free port: 8787 may be taken
        silence_logs=logging.ERROR,
    )
    try:
        client = Client(cluster, set_as_default=False)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


class _Progress:
    """A progress bar on stderr (one updated line on a terminal, else a line per 10 %)."""

    def __init__(self, name: str, n_chunks: int, done: int, enabled: bool) -> None:
        self.name, self.total = name, n_chunks
        self.done, self.runs, self.enabled = done, 0, enabled
        self.t0 = time.perf_counter()
        self.tty = sys.stderr.isatty()
        self.shown = -1

    def update(self, runs: int) -> None:
        self.done += 1
        self.runs += runs
        if not self.enabled:
            return
        dt = time.perf_counter() - self.t0
        rate = self.runs / dt if dt > 0 else math.inf
        frac = self.done / self.total
        bar = "#" * round(24 * frac)
        line = f"sweep {self.name}: [{bar:<24}] {self.done}/{self.total} chunks, {rate:,.0f} runs/s"
        if self.tty:
            end = "\n" if self.done == self.total else ""
            print(f"\r{line}", end=end, file=sys.stderr, flush=True)
        elif int(10 * frac) > self.shown or self.done == self.total:
            self.shown = int(10 * frac)
            print(line, file=sys.stderr, flush=True)


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    max_runs: int | None = None,
    client: Any = None,
    progress: bool = True,
    on_chunk: Callable[[int, int], None] | None = None,
    summary: bool = True,
) -> SweepResult:
    """Run ``spec`` on Dask and write its results to ``out`` (module docstring).

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    out : str or Path
        Results directory.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running dask scheduler; default a new LocalCluster.
    workers : int, optional
        Workers of the LocalCluster (default the number of cores).
    resume : bool
        Finish the sweep already in ``out``, skipping its finished chunks.
    max_runs : int, optional
        Run an evenly spread subset of this many runs.
    client : distributed.Client, optional
        Use this client (then ``scheduler`` and ``workers`` are ignored).
    progress : bool
        Show the progress bar on stderr.
    on_chunk : callable, optional
        ``on_chunk(chunk_index, chunks_done)`` after each chunk is written.
    summary : bool
        Write the summary page when the sweep is complete.

    Returns
    -------
    SweepResult
    """
    if workers is not None:
        workers = limits.check_count("--workers", workers)
    if max_runs is not None:
        max_runs = limits.check_count("--max-runs", max_runs)
    p = plan(spec, max_runs)
    store = SweepStore(out)
    manifest = {
        "fingerprint": spec.fingerprint,
        "spec": spec.to_dict(),
        "max_runs": max_runs,
        "n_total": p.n_total,
        "n_runs": int(p.runs.size),
        "chunk_size": p.chunk_size,
        "n_chunks": p.n_chunks,
    }
    if scheduler is not None and not _ADDRESS.match(scheduler):
        raise ParameterError(
            f"--scheduler {scheduler!r}: give the scheduler's address as tcp://HOST:PORT"
        )
    done = store.check(manifest, resume)
    with contextlib.ExitStack() as stack:
        if client is None:
            client = stack.enter_context(_connect(scheduler, workers))
        ctx = make_context(spec.scenario, spec.settings)
        _check_axes(spec, ctx)
        store.begin(manifest)
        todo = [i for i in range(p.n_chunks) if i not in done]
        seconds = 0.0
        ran = sum(p.chunk(i)[0].size for i in todo)
        if todo:
            first = ChunkTask(todo[0], ctx, *p.chunk(todo[0]))
            client.register_plugin(WarmUp(first))  # returns when every worker is warm
            bar = _Progress(spec.name, p.n_chunks, len(done), progress)
            t0 = time.perf_counter()
            _run_chunks(client, spec, ctx, p, todo, store, bar, on_chunk)
            seconds = time.perf_counter() - t0
    df = store.read()
    counts = {str(k): int(v) for k, v in df["status"].value_counts().items()}
    page = None
    if summary:
        from twoinertia.sweep.maps import write_summary

        page = write_summary(store, spec, df)
    return SweepResult(
        store.out, int(p.runs.size), p.n_chunks, len(done), ran, seconds, counts, page
    )


def _run_chunks(
    client: Any,
    spec: SweepSpec,
    ctx: Context,
    p: Plan,
    todo: list[int],
    store: SweepStore,
    bar: _Progress,
    on_chunk: Callable[[int, int], None] | None,
) -> None:
    import pyarrow.parquet  # noqa: F401  (imported before the first result arrives)
    from distributed import as_completed

    # A fresh token per call: a key cancelled by an interrupted call is released by the
    # scheduler asynchronously, and the same key submitted again meanwhile is cancelled too.
    token = uuid.uuid4().hex[:8]
    futures = {}
    for i in todo:
        runs, values = p.chunk(i)
        task = ChunkTask(i, ctx, runs, values)
        key = f"twoinertia-sweep-{spec.fingerprint[:12]}-{token}-{i:05d}"
        futures[client.submit(compute_chunk, task, key=key, pure=False, retries=3)] = i
    written: set[int] = set()
    try:
        # On this client's loop: another client in the process may be the default one.
        for fut in as_completed(futures, loop=client.loop):
            i = futures[fut]
            columns = fut.result()
            if i not in written:  # a chunk is written once, even if its task ran twice
                store.write_chunk(i, columns)
                written.add(i)
                bar.update(len(columns["run"]))
                if on_chunk is not None:
                    on_chunk(i, bar.done)
            fut.release()
    except BaseException:
        client.cancel(list(futures))
        raise
