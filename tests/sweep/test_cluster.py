"""Sweeps on a separate cluster: ``dask scheduler`` and ``dask worker`` started here on 127.0.0.1.

The scheduler writes its address to a scheduler file, which the client reads
(and waits for, with a timeout); two worker processes under their nannies. The
sweep goes through the command line's ``--scheduler``; a worker killed in the
middle of a sweep is restarted by its nanny while the scheduler reruns its
lost task, and every run must appear exactly once, with the content the chunks
have when computed in this process (`tests/sweep/test_runner.py`'s reference).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest

from sweep.reference import N_SMALL, assert_same, in_process
from twoinertia.cli import main
from twoinertia.sweep import run_sweep, spec_from_mapping

pytestmark = pytest.mark.slow

START_TIMEOUT_S = 120


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    from distributed import Client

    d = tmp_path_factory.mktemp("dask")
    sched_file = d / "scheduler.json"
    dask = [sys.executable, "-m", "dask"]
    common = ["--no-dashboard"]
    procs = [
        subprocess.Popen(
            [
                *dask,
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--scheduler-file",
                str(sched_file),
                *common,
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )  # fmt: skip
    ]
    try:
        with Client(scheduler_file=str(sched_file), timeout=START_TIMEOUT_S) as c:
            address = c.scheduler.address
            procs.append(
                subprocess.Popen(
                    [
                        *dask,
                        "worker",
                        address,
                        "--nworkers",
                        "2",
                        "--nthreads",
                        "1",
                        "--host",
                        "127.0.0.1",
                        *common,
                    ],
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )  # fmt: skip
            )
            c.wait_for_workers(2, timeout=START_TIMEOUT_S)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def _write_spec(tmp_path: Path, doc: dict) -> Path:
    lines = [f"{k} = {json.dumps(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for table in ("settings", "parameters"):
        lines.append(f"[{table}]")
        for k, v in doc[table].items():
            if isinstance(v, dict):
                inner = ", ".join(f"{a} = {json.dumps(b)}" for a, b in v.items())
                lines.append(f"{k} = {{ {inner} }}")
            else:
                lines.append(f"{k} = {json.dumps(v)}")
    p = tmp_path / "small.toml"
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return p


def test_cli_sweep_on_a_running_scheduler(
    scheduler: str, small_doc: dict, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = _write_spec(tmp_path, small_doc)
    out = tmp_path / "out"
    argv = ["sweep", str(spec), "--scheduler", scheduler, "--out", str(out), "--json"]
    assert main(argv) == 0
    cap = capsys.readouterr()
    report = json.loads(cap.out)
    assert report["runs"] == N_SMALL and report["status"] == {"ok": N_SMALL}
    assert report["out"] == str(out) and "8/8 chunks" in cap.err
    df = pd.read_parquet(out)
    assert sorted(df["run"]) == list(range(N_SMALL))


# Linear analyses take tens of milliseconds each: a chunk of four is still running on
# the other worker when the first chunk comes back.
SLOW_DOC = {
    "scenario": "loop",
    "chunk_size": 4,
    "parameters": {
        "f_torque_Hz": {"range": [5, 40], "points": 8},
        "f_ldob_Hz": {"values": [10.0, 30.0, 50.0, 70.0]},
    },
}


def test_a_worker_killed_mid_sweep_every_run_once(scheduler: str, tmp_path: Path) -> None:
    from distributed import Client

    spec = spec_from_mapping(SLOW_DOC, source="slow.toml")

    killed: list[int] = []
    with Client(scheduler) as watcher:
        pids = watcher.run(os.getpid)

        def kill_a_busy_worker(chunk: int, done: int) -> None:
            if killed:
                return
            busy = [w for w, tasks in watcher.call_stack().items() if tasks and w in pids]
            if busy:  # a worker with a task in flight: that task is lost with it
                killed.append(pids[busy[0]])
                os.kill(pids[busy[0]], signal.SIGKILL)

        res = run_sweep(
            spec,
            tmp_path / "o",
            scheduler=scheduler,
            progress=False,
            on_chunk=kill_a_busy_worker,
        )
        assert killed and res.n_chunks - res.resumed_chunks == 8
        watcher.wait_for_workers(2, timeout=START_TIMEOUT_S)  # the nanny restarted it
        assert killed[0] not in watcher.run(os.getpid).values()
    df = pd.read_parquet(tmp_path / "o")
    assert df["run"].is_unique and sorted(df["run"]) == list(range(32))
    assert_same(df, in_process(spec))
