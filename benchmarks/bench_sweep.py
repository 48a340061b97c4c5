"""Sweep benchmarks: the batched engine against single runs, Dask against the in-process batch.

    python benchmarks/bench_sweep.py [--json] [--runs N] [--repeat R]

All ratios are measured in one run of this script (the machine may be shared):

- ``batched_vs_single``: per-run cost of the Fig. 9 closed loop (1 N m, 2 Hz
  sine, eps = 6 mrad, inverse dead zone, load servo, 2 s at 2 kHz, ideal
  Section IV loop) inside `twoinertia.batch.run_batch` (40 runs, metrics
  computed, no traces) divided by one `twoinertia.engine.simulate` call;
  CPU time, interleaved slices of 10 single runs and one batch of 40.
  Target <= 1.2.
- ``dask_overhead``: the same ``--runs`` (2,000) Fig. 9 runs (a sweep over the
  true eps and the amplitude) through `twoinertia.sweep.run_sweep` on a
  LocalCluster of one worker (chunks of 500, Parquet files written) against
  the same chunks computed in this process: ``t_dask / t_in_process - 1``
  (target <= 0.15). Cluster start-up and the workers' warm-up are excluded
  (reported separately); the in-process, one-worker and two-worker sweeps are
  interleaved ``--repeat`` times and the best of each kept.
  ``dask_overhead_cpu`` is the same ratio of CPU time (client, scheduler and
  worker processes against this process), which other load disturbs less.
- ``two_vs_one_worker``: the sweep's time on one worker over its time on two
  (target >= 1.7 on an idle two-core machine).
- ``runs_per_s``: runs per second of the sweep on two workers.

``OPENBLAS_NUM_THREADS=1`` is set for this process, as Dask sets it for its
workers (multi-threaded BLAS makes the small matrix exponentials of new plant
tables tens of times slower on a loaded machine). The load average before and
after is printed (``os.getloadavg``).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


def _spec(n_runs: int):
    from twoinertia.sweep import spec_from_mapping

    n_eps = 40
    return spec_from_mapping(
        {
            "name": "bench_fig09",
            "scenario": "sine",
            "chunk_size": 500,
            "parameters": {
                "eps": {"range": ["0 mrad", "12 mrad"], "points": n_eps},
                "amplitude_Nm": {"range": [0.5, 1.5], "points": max(1, n_runs // n_eps)},
            },
        },
        source="bench_sweep",
    )


def batched_vs_single(repeat: int) -> dict[str, float]:
    from twoinertia import PlantParams
    from twoinertia.batch import MetricSpec, Run, Signal, run_batch
    from twoinertia.engine import LoadServo, simulate
    from twoinertia.scenarios import base

    p = PlantParams()
    design = base.ideal_design(p, base.base_design(p).replace(compensation="inverse_dead_zone"))
    shape = base.sine_reference(base.time_vector(2.0, design.dt), 1.0, 2.0)
    spec = MetricSpec(
        "sine",
        reversal_window_s=base.REVERSAL_WINDOW_S,
        reversal_half_window_s=base.REVERSAL_HALF_WINDOW_S,
        stuck_band_Nm=base.STUCK_BAND_NM,
        stuck_window_s=base.STUCK_WINDOW_S,
    )
    servo = LoadServo()
    n = 40
    runs = [Run(p, design, Signal(shape, 1.0))] * n
    run_batch(runs[:2], 2.0, spec, servo=servo)
    simulate(p, design, shape, 2.0, servo=servo)
    # Interleaved in small slices, so both see the same load; CPU time of this
    # (single-threaded) process, which other processes on the machine disturb less.
    single = batched = 0.0
    for _ in range(10 * repeat):
        t0 = time.process_time()
        for _ in range(10):
            simulate(p, design, shape, 2.0, servo=servo)
        single += (time.process_time() - t0) / 10
        t0 = time.process_time()
        run_batch(runs, 2.0, spec, servo=servo)
        batched += (time.process_time() - t0) / n
    s, b = single / (10 * repeat), batched / (10 * repeat)
    return {"single_s": s, "batched_per_run_s": b, "batched_vs_single": b / s}


def _in_process(spec) -> tuple[float, float]:
    """Wall and CPU time of every chunk computed in this process."""
    from twoinertia.sweep import plan
    from twoinertia.sweep.runner import compute_chunk
    from twoinertia.sweep.scenarios import ChunkTask, make_context

    p = plan(spec)
    ctx = make_context(spec.scenario, spec.settings)
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(p.n_chunks):
        compute_chunk(ChunkTask(i, ctx, *p.chunk(i)))
    return time.perf_counter() - t0, time.process_time() - c0


def _cluster(workers: int):
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=":0",  # any free port: 8787 may be taken
        silence_logs=logging.ERROR,
    )


def _on_cluster(spec, client) -> tuple[float, float]:
    """Wall time of the sweep and CPU time of this process (client and scheduler) and workers."""
    from twoinertia.sweep import run_sweep

    w0, c0 = client.run(time.process_time), time.process_time()
    with tempfile.TemporaryDirectory() as d:
        res = run_sweep(spec, Path(d) / "o", client=client, progress=False, summary=False)
    w1, c1 = client.run(time.process_time), time.process_time()
    return res.seconds, c1 - c0 + sum(w1[w] - w0[w] for w in w1)


def run(n_runs: int, repeat: int) -> dict[str, float]:
    from distributed import Client

    load_before = os.getloadavg()
    out = batched_vs_single(repeat)
    spec = _spec(n_runs)
    t0 = time.perf_counter()
    with _cluster(1) as c1, _cluster(2) as c2:
        with Client(c1, set_as_default=False) as one, Client(c2, set_as_default=False) as two:
            one.wait_for_workers(1)
            two.wait_for_workers(2)
            start = time.perf_counter() - t0
            _in_process(spec)  # warm, as the workers are
            times: dict[str, list[tuple[float, float]]] = {"in": [], "one": [], "two": []}
            for _ in range(repeat):  # interleaved: the three see the same load
                times["in"].append(_in_process(spec))
                times["one"].append(_on_cluster(spec, one))
                times["two"].append(_on_cluster(spec, two))
    t_in, t1, t2 = (min(w for w, _ in times[k]) for k in ("in", "one", "two"))
    cpu_in, cpu1 = (min(c for _, c in times[k]) for k in ("in", "one"))
    n = len(next(iter(_sample(spec).values())))
    out.update(
        {
            "runs": n,
            "in_process_s": t_in,
            "dask_1_worker_s": t1,
            "dask_2_workers_s": t2,
            "cluster_start_s": start,
            "dask_overhead": t1 / t_in - 1.0,
            "dask_overhead_cpu": cpu1 / cpu_in - 1.0,
            "two_vs_one_worker": t1 / t2,
            "runs_per_s": n / t2,
            "load_before": load_before[0],
            "load_after": os.getloadavg()[0],
            "cores": os.cpu_count() or 0,
        }
    )
    return out


def _sample(spec) -> dict[str, np.ndarray]:
    from twoinertia.sweep.sampling import sample

    return sample(spec)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--runs", type=int, default=2000, help="runs of the Dask comparison")
    ap.add_argument("--repeat", type=int, default=5, help="repetitions (the best is kept)")
    args = ap.parse_args(argv)
    res = run(args.runs, args.repeat)
    if args.json:
        keys = ("batched_vs_single", "two_vs_one_worker", "dask_overhead", "runs_per_s")
        print(json.dumps({k: res[k] for k in keys} | {"detail": res}, indent=2))
        return 0
    print(f"load average {res['load_before']:.2f} before, {res['load_after']:.2f} after "
          f"({res['cores']} cores)")  # fmt: skip
    r = res
    print(
        f"batched vs single   {r['batched_vs_single']:.3f}  (batch "
        f"{r['batched_per_run_s'] * 1e3:.3f} ms/run, single {r['single_s'] * 1e3:.3f} ms CPU;"
        " target <= 1.2)"
    )
    print(
        f"dask overhead       {r['dask_overhead']:+.3f}  (1 worker {r['dask_1_worker_s']:.2f} s, "
        f"in process {r['in_process_s']:.2f} s, {r['runs']} runs; target <= 0.15; "
        f"CPU time {r['dask_overhead_cpu']:+.3f})"
    )
    print(
        f"2 vs 1 worker       {r['two_vs_one_worker']:.2f}x (2 workers "
        f"{r['dask_2_workers_s']:.2f} s; target >= 1.7)"
    )
    print(f"runs per second     {res['runs_per_s']:,.0f}  (2 workers; cluster start "
          f"{res['cluster_start_s']:.1f} s, excluded)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
