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
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from datetime import datetime, timezone
from multiprocessing.connection import Connection
from pathlib import Path
from typing import TYPE_CHECKING, Any

from twoinertia import limits
from twoinertia.params import ParameterError, PlantParams
from twoinertia.scenarios import CASES, CaseResult, base_design, check_claims, discrepancies

if TYPE_CHECKING:
    from twoinertia.plots.registry import PaperFigure

__all__ = ["reproduce"]

Progress = Callable[[int, int, str], None]


_MARGINS = {  # fig07_loops metric -> (row of the design table, unit)
    "Ms_velocity": ("Ms velocity loop (criterion)", "-"),
    "Ms_jtc": ("Ms torque loop, JTC (criterion)", "-"),
    "Ms_ltc": ("Ms torque loop, LTC (criterion)", "-"),
    "jtc_bench_gain_margin_dB": ("gain margin at T_M, JTC, bench loop", "dB"),
    "jtc_bench_phase_margin_deg": ("phase margin at T_M, JTC, bench loop", "deg"),
    "ltc_bench_gain_margin_dB": ("gain margin at T_M, LTC, bench loop", "dB"),
    "ltc_bench_phase_margin_deg": ("phase margin at T_M, LTC, bench loop", "deg"),
    "step_overshoot_bench_pct": ("1 N m step overshoot, bench loop", "%"),
    "step_overshoot_ideal_pct": ("1 N m step overshoot, ideal loop", "%"),
    "step_settling_bench_s": ("1 N m step settling time (2 %), bench loop", "s"),
    "step_peak_T_M_bench_Nm": ("1 N m step peak |T_M|, bench loop", "N m"),
}


def _design_table(
    params: PlantParams, loops: dict[str, float] | None = None
) -> dict[str, tuple[float, str]]:
    """The gains, and the design's margins and step when ``fig07_loops`` ran (its metrics)."""
    d = base_design(params)
    margins = {row: (loops[k], unit) for k, (row, unit) in _MARGINS.items()} if loops else {}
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
        Processes drawing the figures, >= 1 (default: the CPUs this process may
        use, at most one a figure). More than one needs the ``fork`` start
        method (Linux) and a single-threaded caller; otherwise, and for one
        figure, they are drawn here. The files are the same either way.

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


def _worker_count(workers: int | None, n_figures: int) -> int:
    """Processes to draw ``n_figures`` with: 1 unless several can fork safely."""
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    forkable = (
        sys.platform.startswith("linux")
        and "fork" in multiprocessing.get_all_start_methods()
        and threading.active_count() == 1  # fork copies no other thread's locks
    )
    return max(1, min(workers, n_figures)) if forkable else 1


def _draw_all(
    figures: Sequence[PaperFigure], results: Mapping[str, CaseResult], out: Path, n_proc: int
) -> list[tuple[Path, float]]:
    """Draw and write every figure once: ``(path, seconds)`` in the order given.

    With ``n_proc > 1``, ``n_proc - 1`` forked children share the work with this
    process, each taking the next undrawn figure from a shared counter (the
    results reach them through the fork, nothing is pickled but the answers).
    A figure is written atomically by whoever draws it; a failure in a child
    is raised here with its traceback.
    """
    if n_proc == 1:
        return [_draw_one(f, results, out) for f in figures]
    from twoinertia.plots.style import warm_up

    warm_up()  # inherited by the children
    ctx = multiprocessing.get_context("fork")
    counter = ctx.Value("i", 0)

    def share() -> dict[int, tuple[Path, float]]:
        drawn: dict[int, tuple[Path, float]] = {}
        while True:
            with counter.get_lock():
                i = counter.value
                counter.value += 1
            if i >= len(figures):
                return drawn
            drawn[i] = _draw_one(figures[i], results, out)

    def child(conn: Connection) -> None:
        try:
            conn.send(("ok", share()))
        except BaseException:
            conn.send(("error", traceback.format_exc()))
        finally:
            conn.close()

    pipes, procs = [], []
    for _ in range(n_proc - 1):
        recv, send = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=child, args=(send,), daemon=True)
        proc.start()
        send.close()
        pipes.append(recv)
        procs.append(proc)
    failures: list[str] = []
    drawn: dict[int, tuple[Path, float]] = {}
    try:
        drawn.update(share())
    finally:  # the children are collected even when this process's own figure failed
        for recv, proc in zip(pipes, procs, strict=True):
            try:
                status, answer = recv.recv()
            except EOFError:
                status, answer = "error", f"exit code {proc.exitcode} before answering"
            proc.join()
            if status == "ok":
                drawn.update(answer)
            else:
                failures.append(answer)
    if failures:
        raise RuntimeError("drawing a figure in a worker process failed:\n" + failures[0])
    return [drawn[i] for i in range(len(figures))]


def _draw_one(
    figure: PaperFigure, results: Mapping[str, CaseResult], out: Path
) -> tuple[Path, float]:
    from twoinertia.plots import save_png

    t0 = time.perf_counter()
    path = save_png(figure.draw(results), out / f"{figure.id}.png")
    return path, time.perf_counter() - t0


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
    if not isinstance(params, PlantParams):
        raise ParameterError(f"params must be a PlantParams, got {type(params).__name__}")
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

    results: dict[str, CaseResult] = {}
    for name in names:
        if started is not None:  # a case can take seconds: say so when it starts
            started(name)
        t0 = time.perf_counter()
        results[name] = CASES[name].run(params)
        tick(f"case {name} ({time.perf_counter() - t0:.2f} s)")
    metrics = {n: dict(r.metrics) for n, r in results.items()}
    claims = check_claims(metrics, params)
    t_fig = time.perf_counter()
    n_proc = _worker_count(workers, len(selected))
    drawn = _draw_all(selected, results, out, n_proc)
    t_fig = time.perf_counter() - t_fig
    fig_entries = []
    for k, (f, (path, seconds)) in enumerate(zip(selected, drawn, strict=True), start=1):
        fig_entries.append((f.caption, path, f.id))
        phase = f"; {k} figures in {t_fig:.2f} s, {n_proc} process(es)" if k == len(drawn) else ""
        tick(f"figure {path.name} ({seconds:.2f} s{phase})")
    meta = {
        "package": "twoinertia",
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "cases run": len(names),
        "claims passed": f"{sum(c['passed'] for c in claims)} of {len(claims)}",
        "runtime_s": round(time.perf_counter() - start, 3),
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
    tick("report index.html, metrics.json")
    return payload
