"""Reproduce the paper: run the cases, check the claims, draw the figures, write the report.

`reproduce` runs the selected cases of `twoinertia.scenarios.CASES`, checks
the claims whose cases ran (`twoinertia.scenarios.check_claims`), draws each
figure of `twoinertia.plots.FIGURES` whose cases ran, once, computes where the
paper does not add up (`twoinertia.scenarios.discrepancies`) and writes into
``out_dir``, every file atomically:

* ``metrics.json`` -- ``{"params", "design", "bench", "cases": {case: {metric:
  value}}, "claims": [...], "discrepancies": [...], "settings": {case: {...}},
  "meta"}``; ``design`` holds the design of every case and, when
  ``fig07_loops`` ran, its loop analyses ``loop_{jtc,ltc}_{delay,bench}``;
* ``figNN....png`` -- one per figure group;
* ``index.html`` -- the self-contained report (`twoinertia.report.render_html`).

This module only runs and writes: the claims, the findings and the loop
analyses are the figure modules' (`twoinertia.scenarios`), the figures
`twoinertia.plots`'. Nothing is tuned to make a claim pass.
"""

from __future__ import annotations

import contextlib
import gc
import multiprocessing
import os
import platform
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from multiprocessing.connection import Connection
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from twoinertia import limits
from twoinertia.params import ParameterError, PlantParams, check_type
from twoinertia.scenarios import CASES, CaseResult, base_design, check_claims, discrepancies
from twoinertia.scenarios.base import adopt_base_design
from twoinertia.scenarios.claims import LABELS

if TYPE_CHECKING:
    from twoinertia.plots.registry import PaperFigure

__all__ = ["reproduce"]

Progress = Callable[[int, int, str], None]


_DESIGN_ROWS = (  # the fig07_loops metrics of the design table, in order (names: LABELS)
    "Ms_velocity",
    "Ms_jtc",
    "Ms_ltc",
    "jtc_bench_gain_margin_dB",
    "jtc_bench_phase_margin_deg",
    "ltc_bench_gain_margin_dB",
    "ltc_bench_phase_margin_deg",
    "step_overshoot_bench_pct",
    "step_overshoot_ideal_pct",
    "step_settling_bench_s",
    "step_peak_T_M_bench_Nm",
)


def _design_table(
    params: PlantParams, loops: dict[str, float] | None = None
) -> dict[str, tuple[float, str]]:
    """The gains, and the design's margins and step when ``fig07_loops`` ran (its metrics)."""
    d = base_design(params)
    margins = {LABELS[k][0]: (loops[k], LABELS[k][1]) for k in _DESIGN_ROWS} if loops else {}
    return {
        "dt": (d.dt, "s"),
        "f_vel_Hz (velocity P bandwidth)": (d.f_vel_Hz, "Hz"),
        "K_P": (d.K_P, "N m s/rad"),
        "f_dob_Hz": (d.f_dob_Hz, "Hz"),
        "f_rfob_Hz": (d.f_rfob_Hz, "Hz"),
        "f_ldob_Hz": (d.f_ldob_Hz, "Hz"),
        "f_ff_Hz (Q_FF)": (d.f_ff_Hz, "Hz"),
        "f_pd_Hz (FF pseudo-differential)": (d.f_pd_Hz, "Hz"),
        "f_torque_Hz (torque PI poles)": (d.f_torque_Hz, "Hz"),
        "torque PI K_p": (d.torque_pi["K_p"], "rad/(N m s)"),
        "torque PI K_i": (d.torque_pi["K_i"], "rad/(N m s^2)"),
        **margins,
    }


def _selection(only: Iterable[str] | None) -> list[str]:
    names = list(CASES) if only is None else list(dict.fromkeys(only))
    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise ParameterError(f"unknown case(s) {', '.join(unknown)}; known: {', '.join(CASES)}")
    if not names:
        raise ParameterError("no case selected")
    return names


def reproduce(
    out_dir: str | os.PathLike[str],
    only: Iterable[str] | None = None,
    params: PlantParams | None = None,
    progress: Progress | None = None,
    started: Callable[[str], None] | None = None,
    workers: int | None = None,
) -> dict[str, Any]:
    """Run the cases, check the claims, write metrics.json, the PNGs and index.html.

    Parameters
    ----------
    out_dir : str or PathLike
        Output directory (created if missing).
    only : iterable of str, optional
        Case names to run (default all); figures, claims and findings whose
        cases did not all run are left out.
    params : PlantParams, optional
        The plant (default Table I, eps = 6 mrad).
    progress : callable, optional
        ``progress(done, total, message)`` after each step.
    started : callable, optional
        ``started(case)`` when a case starts.
    workers : int, optional
        Processes running the cases and drawing the figures, >= 1 (default: the
        CPUs this process may use). More than one needs the ``fork`` start
        method (Linux) and a single-threaded caller; otherwise all runs here.
        Results and files are the same either way.

    Returns
    -------
    dict
        The content of metrics.json.
    """
    if workers is not None:
        workers = limits.check_count("workers", workers)
    with _collector_paused():
        return _reproduce(out_dir, only, params, progress, started, workers)


@contextlib.contextmanager
def _collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector off for the run, back on (if it was) after.

    Its full passes walk every object of the imported numba, scipy,
    python-control and matplotlib: measured 0.6-0.8 s of a 5 s warm run. What a
    run leaves in reference cycles (its figures, a few MB) is collected later.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def _worker_count(workers: int | None, n_tasks: int) -> int:
    """Processes to run ``n_tasks`` with: 1 unless several can fork safely."""
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    forkable = (
        sys.platform.startswith("linux")
        and "fork" in multiprocessing.get_all_start_methods()
        and threading.active_count() == 1  # fork copies no other thread's locks
    )
    return max(1, min(workers, n_tasks)) if forkable else 1


@dataclass(frozen=True)
class _Task:
    """Cases that only figures of their own link, and those figures: run in one process."""

    cases: tuple[str, ...]
    figures: tuple[PaperFigure, ...]


def _tasks(names: Sequence[str], figures: Sequence[PaperFigure]) -> list[_Task]:
    """The selected cases grouped by the figures that draw them together, in case order.

    Two cases are in one task when a figure needs both (the connected groups
    of the case-figure graph), so a task's figures need no other task's results.
    """
    group = {n: i for i, n in enumerate(names)}
    for f in figures:  # figures_for: every case of a figure is selected
        merged = {group[c] for c in f.cases}
        for n in names:
            if group[n] in merged:
                group[n] = group[f.cases[0]]
    order = list(dict.fromkeys(group[n] for n in names))
    return [
        _Task(
            tuple(n for n in names if group[n] == g),
            tuple(f for f in figures if group[f.cases[0]] == g),
        )
        for g in order
    ]


def _largest_first(tasks: Sequence[_Task]) -> list[_Task]:
    """``tasks`` by size, largest first, ties in their order.

    The size is a task's figures and heavy cases (`Case.heavy`), then its
    cases: drawing and encoding a figure (0.1-0.4 s) costs more than most
    cases of the paper (0.01-0.1 s).
    """

    def size(t: _Task) -> tuple[int, int]:
        heavy = sum(CASES[c].heavy for c in t.cases)
        return -(len(t.figures) + heavy), -len(t.cases)

    return sorted(tasks, key=size)


def _uses_base_design(task: _Task) -> bool:
    return any(CASES[c].uses_base_design for c in task.cases)


class _Flags(Protocol):
    """One flag per task (a shared `multiprocessing.Array` of bytes, or a list)."""

    def __getitem__(self, i: int) -> int: ...
    def __setitem__(self, i: int, value: int) -> None: ...


_Designed = Callable[[bool], bool | None]
"""``designed(wait)``: whether this process has the base design (True), has not yet
(False: ``wait`` blocks until it comes), or will not have it (None)."""


def _next_task(tasks: Sequence[_Task], taken: _Flags, designed: bool) -> int | None:
    """Take the first task nobody has taken that this process can run: its index, or None.

    Without the base design (a worker before the parent's arrives), only the
    tasks that need none (`Case.uses_base_design`) can run. ``taken`` holds a
    flag per task, set here; the caller holds its lock.
    """
    for i, task in enumerate(tasks):
        if not taken[i] and (designed or not _uses_base_design(task)):
            taken[i] = 1
            return i
    return None


Report = Callable[[str, str], None]
"""``report(kind, message)``: kind ``"started"`` (a case, by name) or ``"done"``."""


def _run_task(
    task: _Task, params: PlantParams, out: Path, report: Report
) -> tuple[dict[str, CaseResult], dict[str, Path]]:
    """Run the task's cases, then draw and write its figures (each once, atomically)."""
    from twoinertia.plots import save_png

    results: dict[str, CaseResult] = {}
    for name in task.cases:
        report("started", name)
        t0 = time.perf_counter()
        results[name] = CASES[name].run(params)
        report("done", f"case {name} ({time.perf_counter() - t0:.2f} s)")
    paths = {}
    for f in task.figures:
        t0 = time.perf_counter()
        paths[f.id] = save_png(f.draw(results), out / f"{f.id}.png")
        report("done", f"figure {paths[f.id].name} ({time.perf_counter() - t0:.2f} s)")
    return results, paths


def _run_all(
    tasks: Sequence[_Task], params: PlantParams, out: Path, n_proc: int, report: Report
) -> tuple[dict[str, CaseResult], dict[str, Path]]:
    """Every task once: here, or shared with ``n_proc - 1`` forked children.

    Each process takes the next task nobody has taken (`_next_task`, shared
    flags), the largest first (`_largest_first`), so that no process is left
    with a long task at the end while the other waits. The children are
    forked once scipy.signal and matplotlib (with its fonts) are imported
    and numba's compiler is set up, which every process needs: loaded once,
    before the fork, they cost the least CPU. While the parent then computes
    the base design (0.3-0.4 s), the children take the tasks that need none;
    a child takes the others once the parent's design has come, and waits
    for it when only those are left. Each child sends its progress as it
    goes and, at the end, its results (pickled) and paths. A child's
    failure is raised here with its traceback.
    """
    results: dict[str, CaseResult] = {}
    paths: dict[str, Path] = {}
    if n_proc == 1:
        for task in tasks:
            r, p = _run_task(task, params, out, report)
            results.update(r)
            paths.update(p)
        return results, paths
    import scipy.signal  # noqa: F401  (the cases filter and discretize with it)

    from twoinertia._jit import initialise
    from twoinertia.plots.style import warm_up

    initialise()
    warm_up()
    tasks = _largest_first(tasks)
    ctx = multiprocessing.get_context("fork")
    taken = ctx.Array("b", len(tasks))  # 1: a process has the task

    def take(designed: bool) -> int | None:
        with taken.get_lock():
            return _next_task(tasks, taken, designed)

    def share(
        rep: Report, designed: _Designed = lambda wait: True
    ) -> tuple[dict[str, CaseResult], dict[str, Path]]:
        mine: tuple[dict[str, CaseResult], dict[str, Path]] = ({}, {})
        while True:
            have = designed(False)
            i = None if have is None else take(have)
            if i is None and have is False:  # what is left needs the design: wait for it
                have = designed(True)
                i = None if have is None else take(True)
            if i is None:
                return mine
            r, p = _run_task(tasks[i], params, out, rep)
            mine[0].update(r)
            mine[1].update(p)

    def child(conn: Connection, design: Connection) -> None:
        status = ["pending"]  # then "adopted", or "failed": the parent raises its error

        def designed(wait: bool) -> bool | None:
            """True once the parent's design is adopted, False before, None if it failed."""
            if status[0] == "pending" and (wait or design.poll()):
                given = design.recv()
                if given is not None:
                    adopt_base_design(params, given)
                status[0] = "failed" if given is None else "adopted"
            return {"pending": False, "adopted": True, "failed": None}[status[0]]

        try:
            conn.send(("result", share(lambda kind, msg: conn.send((kind, msg)), designed)))
        except BaseException:
            conn.send(("error", traceback.format_exc()))
        finally:
            conn.close()

    pipes, designs, procs = [], [], []
    for _ in range(n_proc - 1):
        recv, send = ctx.Pipe(duplex=False)
        design_recv, design_send = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=child, args=(send, design_recv), daemon=True)
        proc.start()
        send.close()
        design_recv.close()
        pipes.append(recv)
        designs.append(design_send)
        procs.append(proc)
    failures: list[str] = []
    answered: set[int] = set()

    def relay(block: bool) -> None:
        """Pass the children's progress on; collect their answers."""
        for j, recv in enumerate(pipes):
            while j not in answered and (block or recv.poll()):
                try:
                    kind, msg = recv.recv()
                except EOFError:
                    kind, msg = "error", f"exit code {procs[j].exitcode} before answering"
                if kind in ("started", "done"):
                    report(kind, msg)
                    continue
                answered.add(j)
                if kind == "result":
                    results.update(msg[0])
                    paths.update(msg[1])
                else:
                    failures.append(msg)

    def report_here(kind: str, msg: str) -> None:
        relay(block=False)
        report(kind, msg)

    try:
        design = None
        try:
            design = base_design(params)  # every closed-loop case's controller: computed once
        finally:
            for d in designs:
                with contextlib.suppress(BrokenPipeError):  # a child done or failed already
                    d.send(design)
                d.close()
        r, p = share(report_here)
        results.update(r)
        paths.update(p)
    finally:  # the children are collected even when this process's own task failed
        relay(block=True)
        for proc in procs:
            proc.join()
    if failures:
        raise RuntimeError("a case or figure failed in a worker process:\n" + failures[0])
    return results, paths


def _reproduce(
    out_dir: str | os.PathLike[str],
    only: Iterable[str] | None,
    params: PlantParams | None,
    progress: Progress | None,
    started: Callable[[str], None] | None,
    workers: int | None,
) -> dict[str, Any]:
    """`reproduce`'s run (its arguments, its result)."""
    from twoinertia import __version__
    from twoinertia.bench import BenchConfig
    from twoinertia.plots import figures_for
    from twoinertia.report import render_html, write_metrics_json
    from twoinertia.scenarios.fig07 import NAME as LOOPS
    from twoinertia.scenarios.fig07 import loop_reports

    start = time.perf_counter()
    params = PlantParams() if params is None else params
    check_type("params", params, PlantParams)
    names = _selection(only)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    selected = figures_for(names)
    total = len(names) + len(selected) + 1
    done = 0

    def tick(msg: str) -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total, msg)

    def report(kind: str, msg: str) -> None:
        if kind == "started":
            if started is not None:  # a case can take seconds: say so when it starts
                started(msg)
        else:
            tick(msg)

    tasks = _tasks(names, selected)
    n_proc = _worker_count(workers, len(tasks))
    t_work = time.perf_counter()
    ran, paths = _run_all(tasks, params, out, n_proc, report)
    t_work = time.perf_counter() - t_work
    results = {n: ran[n] for n in names}
    metrics = {n: dict(r.metrics) for n, r in results.items()}
    claims = check_claims(metrics, params)
    fig_entries = [(f.caption, paths[f.id], f.id) for f in selected]
    meta = {
        "package": "twoinertia",
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "cases run": len(names),
        "claims passed": f"{sum(c['passed'] for c in claims)} of {len(claims)}",
        "runtime_s": round(time.perf_counter() - start, 3),
        "processes": n_proc,
        "version": __version__,
    }
    loops = loop_reports(results[LOOPS]) if LOOPS in results else {}
    payload: dict[str, Any] = {
        "params": params.to_dict(),
        "design": {**base_design(params).to_dict(), **loops},
        "bench": BenchConfig().to_dict(),
        "cases": metrics,
        "claims": claims,
        "discrepancies": discrepancies(params, metrics, claims),
        "settings": {n: r.settings for n, r in results.items()},
        "meta": meta,
    }
    write_metrics_json(out / "metrics.json", payload)
    units = PlantParams.units()
    render_html(
        out / "index.html",
        title="twoinertia: reproduction of Yamada, Fujimoto, Terada (ISIE 2016)",
        params={k: (v, units[k]) for k, v in params.to_dict().items()},
        design=_design_table(params, metrics.get(LOOPS)),
        cases=metrics,
        claims=[
            {
                k: c[k]
                for k in ("id", "figure", "statement", "passed", "evidence", "margin", "stand_ins")
            }
            for c in claims
        ],
        figures=fig_entries,
        discrepancies=payload["discrepancies"],
        meta=meta,
    )
    tick(
        f"report index.html, metrics.json (cases and figures: {t_work:.2f} s"
        f" in {n_proc} process{'es' if n_proc > 1 else ''})"
    )
    return payload
