"""Start-up and report benchmark: import, ``--help`` and a warm ``twoinertia reproduce``.

    python benchmarks/bench_startup.py [--json] [--runs 5] [--reproduce-runs 3]

Measured in one run, each against a baseline timed in the same run:

* ``python -c "import numpy"``, ``python -c "import twoinertia"`` and
  ``twoinertia --help``: median wall time of ``--runs`` fresh processes each;
  the last two as ratios to the first (target <= 3x);
* ``python -X importtime -c "import twoinertia"``: whether ``matplotlib.pyplot``,
  ``control`` or ``scipy.signal`` is imported (target: none of them);
* ``twoinertia reproduce --out TMPDIR``: one warm-up run (the numba cache and
  the file cache hot), then the median of ``--reproduce-runs`` runs, as a ratio
  to the pure-Python RK4 baseline of BENCH-A (`bench_a.run_python_rk4`, median
  of ``--runs`` calls in this process before each ``reproduce`` run, interleaved
  with them; target <= 60x), with where the time goes (the cases and figures,
  in as many processes as the machine gives, and the rest: interpreter start,
  imports, writing) read from the command's last progress line; the same ratio
  of CPU times (user + system, the worker processes included) is given too, as
  it depends less on the load of a shared machine;
* whether the package's modules have byte code on disk (without it, as in an
  editable install under ``PYTHONDONTWRITEBYTECODE=1``, each start compiles
  them: the README's numbers are measured after ``pip install .``);
* the ``duplicates`` command's count of pairs of repeated code in ``src/``
  (target <= 5).

Progress goes to stderr; ``--json`` prints exactly one JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_a import run_python_rk4  # noqa: E402  (the BENCH-A baseline, not a copy)

HEAVY = ("matplotlib.pyplot", "control", "scipy.signal")
IMPORT_RATIO_MAX = 3.0
REPRODUCE_RATIO_MAX = 60.0
DUPLICATES_MAX = 5
_WORK = re.compile(r"\(cases and figures: ([\d.]+) s in (\d+) process")


def _cli() -> list[str]:
    """The installed ``twoinertia`` script next to this interpreter, else ``python -m``."""
    script = Path(sys.executable).with_name("twoinertia")
    return [str(script)] if script.exists() else [sys.executable, "-m", "twoinertia"]


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _timed(cmd: Sequence[str]) -> tuple[float, float, subprocess.CompletedProcess[str]]:
    """Wall and CPU (user + system) time [s] of one process of ``cmd``, and its output."""
    c0, t0 = _children_cpu(), time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    elapsed, cpu = time.perf_counter() - t0, _children_cpu() - c0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}: {proc.stderr[-1000:]}")
    return elapsed, cpu, proc


def _wall(cmd: Sequence[str]) -> tuple[float, subprocess.CompletedProcess[str]]:
    elapsed, _, proc = _timed(cmd)
    return elapsed, proc


def median_process_time(cmd: Sequence[str], runs: int) -> float:
    """Median wall time [s] of ``runs`` fresh processes of ``cmd`` (after one untimed run)."""
    _wall(cmd)
    return statistics.median(_wall(cmd)[0] for _ in range(runs))


def heavy_imports() -> dict[str, bool]:
    """Which of `HEAVY` ``python -X importtime -c "import twoinertia"`` lists."""
    _, proc = _wall([sys.executable, "-X", "importtime", "-c", "import twoinertia"])
    names = {line.rsplit("|", 1)[-1].strip() for line in proc.stderr.splitlines() if "|" in line}
    return {name: name in names for name in HEAVY}


def reproduce_times(runs: int, baseline: Callable[[], object], per_round: int) -> dict[str, float]:
    """Warm ``twoinertia reproduce`` and the baseline interleaved: medians [s].

    Each round times ``per_round`` calls of ``baseline`` here, then one
    ``reproduce``, so both see the same machine load (timed apart, the
    baseline came out 10-60 % slower than in `bench_a`'s interleaved rounds
    and flattered the ratio). Returns the wall and CPU time of ``reproduce``,
    the wall time of its cases and figures and its process count, and
    ``baseline_s``, ``baseline_cpu_s``.
    """
    out = tempfile.mkdtemp(prefix="bench_startup_")
    try:
        cmd = [*_cli(), "reproduce", "--out", out]
        _wall(cmd)  # warm-up: numba cache, file cache
        baseline()
        totals, cpus, work, procs = [], [], [], []
        base_wall, base_cpu = [], []
        for _ in range(runs):
            for _ in range(per_round):
                c0, t0 = time.process_time(), time.perf_counter()
                baseline()
                base_wall.append(time.perf_counter() - t0)
                base_cpu.append(time.process_time() - c0)
            elapsed, cpu, proc = _timed(cmd)
            m = _WORK.search(proc.stderr)
            totals.append(elapsed)
            cpus.append(cpu)
            work.append(float(m.group(1)) if m else float("nan"))
            procs.append(int(m.group(2)) if m else 0)
    finally:
        shutil.rmtree(out, ignore_errors=True)
    total = statistics.median(totals)
    w = statistics.median(work)
    return {
        "total_s": total,
        "cpu_s": statistics.median(cpus),
        "work_s": w,
        "rest_s": total - w,
        "processes": max(procs),
        "baseline_s": statistics.median(base_wall),
        "baseline_cpu_s": statistics.median(base_cpu),
    }


def bytecode_cached() -> bool:
    """Whether the installed package's modules have byte code on disk (``__pycache__``).

    ``pip install .`` compiles it; an editable install under
    ``PYTHONDONTWRITEBYTECODE=1`` has none, and every start then compiles
    the package's modules again (0.1-0.2 s more for ``reproduce``).
    """
    code = (
        "import importlib.util, os, twoinertia.reproduce as m; "
        "print(os.path.exists(importlib.util.cache_from_source(m.__file__)))"
    )
    return _wall([sys.executable, "-c", code])[1].stdout.strip() == "True"


def duplicate_pairs(src: Path) -> tuple[int | None, str]:
    """The number of pairs the ``duplicates`` command reports for ``src``, and its first line."""
    exe = shutil.which("duplicates")
    if exe is None:
        return None, "duplicates: command not found"
    proc = subprocess.run([exe, "--repo", str(src)], capture_output=True, text=True, check=False)
    first = proc.stdout.strip().splitlines()[0] if proc.stdout.strip() else proc.stderr.strip()
    if first.startswith("no duplicates"):
        return 0, first
    m = re.match(r"(\d+) pairs?", first)
    return (int(m.group(1)) if m else None), first


def run(runs: int, reproduce_runs: int, log: Callable[[str], None]) -> dict[str, Any]:
    """Every measurement of the module docstring, in one run."""
    res: dict[str, Any] = {}
    res["import_numpy_s"] = median_process_time([sys.executable, "-c", "import numpy"], runs)
    log(f"import numpy: {res['import_numpy_s']:.3f} s")
    res["import_twoinertia_s"] = median_process_time(
        [sys.executable, "-c", "import twoinertia"], runs
    )
    log(f"import twoinertia: {res['import_twoinertia_s']:.3f} s")
    res["help_s"] = median_process_time([*_cli(), "--help"], runs)
    log(f"twoinertia --help: {res['help_s']:.3f} s")
    res["import_ratio"] = res["import_twoinertia_s"] / res["import_numpy_s"]
    res["help_ratio"] = res["help_s"] / res["import_numpy_s"]
    res["heavy_imports"] = heavy_imports()
    log(f"importtime: {res['heavy_imports']}")
    res["bytecode_cached"] = bytecode_cached()
    if not res["bytecode_cached"]:
        log(
            "warning: twoinertia has no byte code on disk (an editable install with "
            "PYTHONDONTWRITEBYTECODE?): each start compiles it; measure after `pip install .`"
        )
    res["reproduce"] = reproduce_times(reproduce_runs, run_python_rk4, runs)
    res["rk4_baseline_s"] = res["reproduce"].pop("baseline_s")
    res["rk4_baseline_cpu_s"] = res["reproduce"].pop("baseline_cpu_s")
    log(f"BENCH-A python RK4: {res['rk4_baseline_s']:.4f} s")
    log(f"reproduce: {res['reproduce']}")
    res["reproduce_ratio"] = res["reproduce"]["total_s"] / res["rk4_baseline_s"]
    res["reproduce_cpu_ratio"] = res["reproduce"]["cpu_s"] / res["rk4_baseline_cpu_s"]
    res["duplicates"], res["duplicates_line"] = duplicate_pairs(HERE.parent / "src")
    log(res["duplicates_line"])
    res["targets"] = {
        "import_ratio_max": IMPORT_RATIO_MAX,
        "help_ratio_max": IMPORT_RATIO_MAX,
        "heavy_imports": "none",
        "reproduce_ratio_max": REPRODUCE_RATIO_MAX,
        "duplicates_max": DUPLICATES_MAX,
    }
    res["runs"], res["reproduce_runs"] = runs, reproduce_runs
    return res


def format_table(r: dict[str, Any]) -> str:
    """The result as a table, one line per measurement, with its target."""

    def ok(good: bool) -> str:
        return "ok" if good else "over target"

    def row(label: str, value: str, note: str) -> str:
        return f"{label:<32} {value:>16}  {note}"

    rep = r["reproduce"]
    heavy = ", ".join(name for name, seen in r["heavy_imports"].items() if seen) or "none"
    dup = r["duplicates"]
    imp, hlp, repro = r["import_ratio"], r["help_ratio"], r["reproduce_ratio"]
    return "\n".join(
        [
            f"bench_startup: medians of {r['runs']} fresh processes; ratios in this run",
            row('python -c "import numpy"', f"{r['import_numpy_s']:.3f} s", "baseline"),
            row(
                'python -c "import twoinertia"',
                f"{r['import_twoinertia_s']:.3f} s",
                f"{imp:.1f}x (<= {IMPORT_RATIO_MAX:g}x: {ok(imp <= IMPORT_RATIO_MAX)})",
            ),
            row(
                "twoinertia --help",
                f"{r['help_s']:.3f} s",
                f"{hlp:.1f}x (<= {IMPORT_RATIO_MAX:g}x: {ok(hlp <= IMPORT_RATIO_MAX)})",
            ),
            row("import twoinertia pulls", heavy, f"(of {', '.join(HEAVY)}; target none)"),
            row("BENCH-A pure-Python RK4", f"{r['rk4_baseline_s'] * 1e3:.1f} ms", "baseline"),
            row(
                "warm twoinertia reproduce",
                f"{rep['total_s']:.2f} s",
                f"{repro:.0f}x (<= {REPRODUCE_RATIO_MAX:g}x: {ok(repro <= REPRODUCE_RATIO_MAX)}; "
                f"median of {r['reproduce_runs']} after a warm-up)",
            ),
            row(
                "  CPU time (user + system)",
                f"{rep['cpu_s']:.2f} s",
                f"{r['reproduce_cpu_ratio']:.0f}x the RK4 baseline's CPU time "
                "(less sensitive to the machine's load)",
            ),
            row(
                f"  of which cases and figures ({rep['processes']} processes), rest",
                f"{rep['work_s']:.2f}, {rep['rest_s']:.2f} s",
                "(rest: interpreter start, imports, writing)",
            ),
            row(
                "  byte code of twoinertia on disk",
                "yes" if r["bytecode_cached"] else "NO",
                "(without it every start compiles the package: measure after `pip install .`)",
            ),
            row(
                "duplicates in src/",
                f"{'?' if dup is None else dup} pairs",
                f"(<= {DUPLICATES_MAX}: {ok(dup is not None and dup <= DUPLICATES_MAX)})",
            ),
        ]
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object to stdout")
    parser.add_argument("--runs", type=int, default=5, help="fresh processes per command (5)")
    parser.add_argument(
        "--reproduce-runs", type=int, default=3, help="timed reproduce runs after a warm-up (3)"
    )
    args = parser.parse_args(argv)
    if args.runs < 1 or args.reproduce_runs < 1:
        parser.error("--runs and --reproduce-runs must be >= 1")

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    result = run(args.runs, args.reproduce_runs, log)
    print(json.dumps(result, indent=2) if args.json else format_table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
