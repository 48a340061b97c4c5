"""Deployment benchmark: the generated C plant step against the compiled Python plant.

    python benchmarks/bench_deploy.py [--runs N] [--json]

Both advance the BENCH-A plant (Table I, eps = 6 mrad, 2 kHz) over the 4000
motor torques the BENCH-A PI produces (recorded once from `simulate_plant`),
so they do the same work, events included:

- ``c_plant_step``: `twoinertia.export.plant_c`'s ``twoinertia_plant_step``
  timed inside a small C driver (compiled here with the project's strict C99,
  -O2, no FMA contraction), median over runs of the time per step;
- ``python_plant_step``: `simulate_plant` with `TorqueInput` (the compiled
  numba loop, logging included), median run time divided by the steps.

Both are measured in the same run, in alternating blocks (the cores are
shared); the ratio is ``python / c``, the median of the blocks' ratios. The driver
also prints its final state, which must equal the Python kernel's to rounding
(``max_rel_diff``). Needs a C compiler.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from twoinertia.engine import TorqueInput, VelocityPI, simulate_plant
from twoinertia.export.compiler import compile_executable
from twoinertia.export.plant_c import PLANT_SOURCE, write_plant_c
from twoinertia.params import PlantParams
from twoinertia.plant import initial_state, plant_advance, plant_table

DT = 5e-4
N = 4000
BENCH_A = PlantParams(J_M=1.05e-3, J_L=1.05e-3, D_M=1.0e-2, D_L=1.0e-2, K=99.0, eps=6.0e-3)

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "twoinertia_plant.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* usage: driver T_M.bin n runs -> one line per run: seconds per step; then
 * "events E" and "state theta_M theta_L omega_M omega_L" after the last run. */
int main(int argc, char **argv)
{
    twoinertia_plant_coef coef;
    twoinertia_plant_state x;
    double *T_M;
    long n, k, events = 0;
    int runs, r;
    FILE *f;
    if (argc != 4) {
        return 2;
    }
    n = atol(argv[2]);
    runs = atoi(argv[3]);
    T_M = malloc((size_t)n * sizeof *T_M);
    f = fopen(argv[1], "rb");
    if (T_M == NULL || f == NULL || fread(T_M, sizeof *T_M, (size_t)n, f) != (size_t)n) {
        return 2;
    }
    fclose(f);
    twoinertia_plant_init(&coef);
    for (r = 0; r < runs; ++r) {
        double t0;
        events = 0;
        twoinertia_plant_reset(&coef, &x, 0.0, 0.0, 0.0, 0.0);
        t0 = now_s();
        for (k = 0; k < n; ++k) {
            const int ev = twoinertia_plant_step(&coef, &x, T_M[k], 0.0);
            if (ev < 0) {
                return 1;
            }
            events += ev;
        }
        printf("%.9e\n", (now_s() - t0) / (double)n);
    }
    printf("events %ld\nstate %.17g %.17g %.17g %.17g\n", events, x.theta_M, x.theta_L,
           x.omega_M, x.omega_L);
    free(T_M);
    return 0;
}
"""


def _bench_a_torques() -> np.ndarray:
    w_ref = 10.0 * np.sin(2.0 * np.pi * 2.0 * np.arange(N) * DT)
    return simulate_plant(BENCH_A, VelocityPI(0.2, 2.0, w_ref), N * DT).T_M


def _build_driver(d: Path, T_M: np.ndarray) -> list[str]:
    """Generate the plant C, compile the driver into ``d``; the command that runs it."""
    write_plant_c(BENCH_A, d, DT)
    (d / "driver.c").write_text(DRIVER, encoding="utf-8")
    exe = compile_executable([d / "driver.c", d / PLANT_SOURCE], d / "driver", include_dirs=[d])
    (d / "T_M.bin").write_bytes(np.ascontiguousarray(T_M, dtype="<f8").tobytes())
    return [str(exe), str(d / "T_M.bin"), str(N)]


def _c_plant(cmd: list[str], runs: int) -> tuple[list[float], int, np.ndarray]:
    out = subprocess.run(
        [*cmd, str(runs)], capture_output=True, text=True, check=True
    ).stdout.split("\n")
    per_step = [float(line) for line in out[:runs]]
    events = int(out[runs].split()[1])
    state = np.array([float(v) for v in out[runs + 1].split()[1:]])
    return per_step, events, state


def _python_plant(T_M: np.ndarray, runs: int) -> list[float]:
    per_step = []
    for _ in range(runs):
        t0 = time.perf_counter()
        simulate_plant(BENCH_A, TorqueInput(T_M), N * DT)
        per_step.append((time.perf_counter() - t0) / N)
    return per_step


def _python_reference(T_M: np.ndarray) -> tuple[int, np.ndarray]:
    tab = plant_table(BENCH_A, DT)
    xs = initial_state(BENCH_A)
    events = sum(plant_advance(tab, xs, float(u), 0.0) for u in T_M)
    return events, xs[:4].copy()


def run(runs: int = 50, blocks: int = 5) -> dict[str, dict[str, float]]:
    """Alternate blocks of C and Python runs; the ratio is the median of the blocks' ratios.

    Alternating keeps both sides under the same machine load (the cores are shared).
    """
    T_M = _bench_a_torques()
    py_events, py_state = _python_reference(T_M)
    simulate_plant(BENCH_A, TorqueInput(T_M), N * DT)  # warm-up (compile or load the cache)
    c_all: list[float] = []
    py_all: list[float] = []
    ratios = []
    with tempfile.TemporaryDirectory(prefix="bench-deploy-") as tmp:
        cmd = _build_driver(Path(tmp), T_M)
        for _ in range(blocks):
            c_times, c_events, c_state = _c_plant(cmd, runs)
            py_times = _python_plant(T_M, runs)
            ratios.append(statistics.median(py_times) / statistics.median(c_times))
            c_all += c_times
            py_all += py_times
    return {
        "c_plant_step": {
            "median_s": statistics.median(c_all),
            "events": c_events,
            "max_rel_diff": float(np.max(np.abs(c_state - py_state) / np.max(np.abs(py_state)))),
        },
        "python_plant_step": {"median_s": statistics.median(py_all), "events": py_events},
        "ratio": {
            "python_over_c": statistics.median(ratios),
            "min": min(ratios),
            "max": max(ratios),
        },
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--runs", type=int, default=50, help="timed runs per block (default 50)")
    ap.add_argument("--blocks", type=int, default=5, help="alternating blocks (default 5)")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.blocks < 1:
        ap.error("--runs and --blocks must be >= 1")
    res = run(args.runs, args.blocks)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    c, py = res["c_plant_step"], res["python_plant_step"]
    print(
        f"BENCH-A plant, {N} steps ({c['events']} events): C step {c['median_s'] * 1e9:.1f} ns, "
        f"compiled Python step (simulate_plant, TorqueInput) {py['median_s'] * 1e9:.1f} ns "
        f"-> Python/C = {res['ratio']['python_over_c']:.2f} "
        f"(blocks {res['ratio']['min']:.2f}-{res['ratio']['max']:.2f}); "
        f"final state max rel. diff {c['max_rel_diff']:.1e}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
