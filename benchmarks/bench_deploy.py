"""Deployment benchmark: the generated C plant and controller steps against Python's.

    python benchmarks/bench_deploy.py [--runs N] [--json]

Plant: both advance the BENCH-A plant (Table I, eps = 6 mrad, 2 kHz) over the
4000 motor torques the BENCH-A PI produces (recorded once from
`simulate_plant`), so they do the same work, events included:

- ``c_plant_step``: `twoinertia.export.plant_c`'s ``twoinertia_plant_step``
  timed inside a small C driver (compiled here with the project's strict C99,
  -O2, no FMA contraction), median over runs of the time per step;
- ``python_plant_step``: `simulate_plant` with `TorqueInput` (the compiled
  numba loop, logging included), median run time divided by the steps.

Controller: both run the Fig. 7 controller of the bench (`design_controller`
for Table I: one-sample delay alignment, pseudo-differential velocities from
the encoder angles, inverse dead zone, FF at 10 Hz, T_max = 5 N m, as
Fig. 13) over the 4000 samples a bench run recorded (20-bit encoder
readings, the sine reference, the servo's T_Lm):

- ``c_controller_step``: `twoinertia.export.controller_c`'s
  ``twoinertia_controller_step_angles`` in a C loop (same flags);
- ``python_controller_step``: `RealTimeController.step` called from a Python
  loop, the deployment API (one compiled kernel per call).

Both pairs are measured in the same run, in alternating blocks (the cores are
shared); each ratio is ``python / c``, the median of the blocks' ratios. The
drivers also report their results, which must equal Python's: the plant's
final state to rounding (``max_rel_diff``), every controller command bit for
bit (``max_abs_diff``). Needs a C compiler.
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

from twoinertia.bench import BenchConfig, run_bench
from twoinertia.controller import ControllerDesign
from twoinertia.design import design_controller
from twoinertia.engine import TorqueInput, VelocityPI, simulate_plant
from twoinertia.export.compiler import compile_executable
from twoinertia.export.controller_c import CONTROLLER_SOURCE, write_controller_c
from twoinertia.export.plant_c import PLANT_SOURCE, write_plant_c
from twoinertia.params import PlantParams
from twoinertia.plant import initial_state, plant_advance, plant_table
from twoinertia.realtime import RealTimeController
from twoinertia.sensors import quantize_angles

DT = 5e-4
N = 4000
CONTROLLER_TARGET = 20.0  # issue 12: the C controller step at least 20x the Python step API
BENCH_A = PlantParams(J_M=1.05e-3, J_L=1.05e-3, D_M=1.0e-2, D_L=1.0e-2, K=99.0, eps=6.0e-3)

# The C drivers' common start: the clock and the header of what they time.
_PRELUDE = """#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "{header}"

static double now_s(void)
{{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}}
"""

DRIVER = (
    _PRELUDE.format(header="twoinertia_plant.h")
    + r"""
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
)


CONTROLLER_DRIVER = (
    _PRELUDE.format(header="twoinertia_controller.h")
    + r"""
/* usage: driver inputs.bin n runs out.bin; inputs.bin holds n rows of
 * [theta_M, theta_L, T_ref, T_Lm]. One line per run: seconds per step; the
 * commands of the last run are written to out.bin. */
int main(int argc, char **argv)
{
    twoinertia_controller_coef ctrl;
    twoinertia_controller_state state;
    double *in, *T_M;
    long n, k;
    int runs, r;
    FILE *f;
    if (argc != 5) {
        return 2;
    }
    n = atol(argv[2]);
    runs = atoi(argv[3]);
    in = malloc((size_t)n * 4 * sizeof *in);
    T_M = malloc((size_t)n * sizeof *T_M);
    f = fopen(argv[1], "rb");
    if (in == NULL || T_M == NULL || f == NULL ||
        fread(in, sizeof *in, (size_t)n * 4, f) != (size_t)n * 4) {
        return 2;
    }
    fclose(f);
    twoinertia_controller_init(&ctrl);
    for (r = 0; r < runs; ++r) {
        double t0;
        twoinertia_controller_reset(&state);
        t0 = now_s();
        for (k = 0; k < n; ++k) {
            const double *u = in + 4 * k;
            T_M[k] = twoinertia_controller_step_angles(&ctrl, &state, u[0], u[1], u[2], u[3], 1);
        }
        printf("%.9e\n", (now_s() - t0) / (double)n);
    }
    f = fopen(argv[4], "wb");
    if (f == NULL || fwrite(T_M, sizeof *T_M, (size_t)n, f) != (size_t)n) {
        return 2;
    }
    fclose(f);
    free(in);
    free(T_M);
    return 0;
}
"""
)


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


def _bench_controller() -> tuple[ControllerDesign, np.ndarray]:
    """The bench's Fig. 13 controller and what it saw: rows [theta_M, theta_L, T_ref, T_Lm]."""
    params = PlantParams()
    design = design_controller(params).replace(
        compensation="inverse_dead_zone", f_pd_Hz=10.0, T_max=BenchConfig().T_max
    )
    ref = np.sin(2.0 * np.pi * 2.0 * np.arange(N) * DT)
    tr = run_bench(params, design, ref, N * DT)
    bits = BenchConfig().encoder_bits
    rows = np.column_stack(
        [quantize_angles(tr.theta_M, bits), quantize_angles(tr.theta_L, bits), ref, tr.T_Lm]
    )
    return design, np.ascontiguousarray(rows)


def _build_controller_driver(d: Path, design: ControllerDesign, rows: np.ndarray) -> list[str]:
    write_controller_c(design, d)
    (d / "controller_driver.c").write_text(CONTROLLER_DRIVER, encoding="utf-8")
    exe = compile_executable(
        [d / "controller_driver.c", d / CONTROLLER_SOURCE],
        d / "controller_driver",
        include_dirs=[d],
    )
    (d / "controller_inputs.bin").write_bytes(rows.astype("<f8").tobytes())
    return [str(exe), str(d / "controller_inputs.bin"), str(N)]


def _c_controller(cmd: list[str], runs: int, out: Path) -> tuple[list[float], np.ndarray]:
    lines = subprocess.run(
        [*cmd, str(runs), str(out)], capture_output=True, text=True, check=True
    ).stdout.split()
    return [float(v) for v in lines[:runs]], np.fromfile(out, dtype="<f8")


def _python_controller(
    design: ControllerDesign, rows: np.ndarray, runs: int
) -> tuple[list[float], np.ndarray]:
    rt = RealTimeController(design)
    inputs = rows.tolist()
    per_step, T_M = [], [0.0] * len(inputs)
    for _ in range(runs):
        rt.reset()
        step = rt.step
        t0 = time.perf_counter()
        for k, (theta_M, theta_L, T_ref, T_Lm) in enumerate(inputs):
            T_M[k] = step(theta_M, theta_L, T_ref, T_Lm)
        per_step.append((time.perf_counter() - t0) / len(inputs))
    return per_step, np.array(T_M)


def run(runs: int = 50, blocks: int = 5) -> dict[str, dict[str, float]]:
    """Alternate blocks of C and Python runs; each ratio is the median of the blocks' ratios.

    Alternating keeps both sides under the same machine load (the cores are shared).
    """
    T_M = _bench_a_torques()
    py_events, py_state = _python_reference(T_M)
    simulate_plant(BENCH_A, TorqueInput(T_M), N * DT)  # warm-up (compile or load the cache)
    design, rows = _bench_controller()
    c_all: list[float] = []
    py_all: list[float] = []
    ratios = []
    cc_all: list[float] = []
    pyc_all: list[float] = []
    c_ratios = []
    controller_runs = max(1, runs // 5)  # a Python controller run is ~10x a plant run
    with tempfile.TemporaryDirectory(prefix="bench-deploy-") as tmp:
        cmd = _build_driver(Path(tmp), T_M)
        c_cmd = _build_controller_driver(Path(tmp), design, rows)
        for _ in range(blocks):
            c_times, c_events, c_state = _c_plant(cmd, runs)
            py_times = _python_plant(T_M, runs)
            ratios.append(statistics.median(py_times) / statistics.median(c_times))
            c_all += c_times
            py_all += py_times
            cc_times, c_T_M = _c_controller(c_cmd, runs, Path(tmp) / "controller_T_M.bin")
            pyc_times, py_T_M = _python_controller(design, rows, controller_runs)
            c_ratios.append(statistics.median(pyc_times) / statistics.median(cc_times))
            cc_all += cc_times
            pyc_all += pyc_times
    saturated = int(np.count_nonzero(np.abs(py_T_M) == design.T_max))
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
        "c_controller_step": {
            "median_s": statistics.median(cc_all),
            "max_abs_diff": float(np.max(np.abs(c_T_M - py_T_M))),
            "samples_at_T_max": saturated,
        },
        "python_controller_step": {"median_s": statistics.median(pyc_all)},
        "controller_ratio": {
            "python_over_c": statistics.median(c_ratios),
            "min": min(c_ratios),
            "max": max(c_ratios),
            "target": CONTROLLER_TARGET,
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
    cc, pyc, r = res["c_controller_step"], res["python_controller_step"], res["controller_ratio"]
    print(
        f"BENCH-A plant, {N} steps ({c['events']} events): C step {c['median_s'] * 1e9:.1f} ns, "
        f"compiled Python step (simulate_plant, TorqueInput) {py['median_s'] * 1e9:.1f} ns "
        f"-> Python/C = {res['ratio']['python_over_c']:.2f} "
        f"(blocks {res['ratio']['min']:.2f}-{res['ratio']['max']:.2f}); "
        f"final state max rel. diff {c['max_rel_diff']:.1e}"
    )
    print(
        f"Fig. 7 controller (bench, encoder angles), {N} steps: C step "
        f"{cc['median_s'] * 1e9:.1f} ns, RealTimeController.step from Python "
        f"{pyc['median_s'] * 1e9:.1f} ns -> Python/C = {r['python_over_c']:.1f} "
        f"(blocks {r['min']:.1f}-{r['max']:.1f}; target >= {r['target']:g}); "
        f"commands max |C - Python| {cc['max_abs_diff']:.1e}, "
        f"{cc['samples_at_T_max']} samples at T_max"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
