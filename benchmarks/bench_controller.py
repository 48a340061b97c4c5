"""Controller benchmarks: the Fig. 9 closed loop and the real-time step.

    python benchmarks/bench_controller.py [--json]

Times (median of repeated runs after a warm-up, same process):
- ``fig09_closed_loop``: sinusoidal joint-torque reference (1 N m, 2 Hz) with
  eps = 6 mrad, inverse-dead-zone compensation, load-side servo, 2 s at 2 kHz,
  fully compiled (target <= 1 ms);
- ``python_loop_same_case``: the same 4000 samples driven from Python, one
  `RealTimeController.step` and one plant step per sample (the baseline the
  compiled loop is compared with, measured in the same run);
- ``realtime_step``: one `RealTimeController.step` call from Python
  (target <= 5 us median);
- ``supervised_step``: the compiled controller step with its fault
  supervisor (`twoinertia.controller.supervised_step`, what the loops run)
  against the bare `twoinertia.controller.controller_step` (the baseline), per
  sample on the Fig. 9 closed loop's measurements, both inlined in the same
  compiled loop (best of repeated runs).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numba
import numpy as np

from twoinertia import PlantParams
from twoinertia.controller import controller_step, supervised_step
from twoinertia.design import design_controller
from twoinertia.engine import LoadServo, simulate, simulate_plant
from twoinertia.realtime import RealTimeController


def _call_times(fn, runs: int) -> list[float]:
    """Wall times [s] of ``runs`` calls of ``fn`` after one warm-up call."""
    fn()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times


@numba.njit(_nrt=False)
def _bare_loop(coef, state, y, ref):
    acc = 0.0
    state[:] = 0.0
    for k in range(y.shape[1]):
        acc += controller_step(coef, state, y[2, k], y[3, k], ref[k], 0.0)
    return acc


@numba.njit(_nrt=False)
def _supervised_loop(coef, state, y, ref):
    acc = 0.0
    state[:] = 0.0
    for k in range(y.shape[1]):
        acc += supervised_step(coef, state, y[:, k], ref[k], 0.0, 1.0)
    return acc


def run(runs: int = 20) -> dict[str, dict[str, float]]:
    params = PlantParams()
    design = design_controller(params).replace(compensation="inverse_dead_zone")
    t = np.arange(4000) * design.dt
    ref = np.sin(2 * np.pi * 2.0 * t)
    servo = LoadServo()
    compiled = statistics.median(
        _call_times(lambda: simulate(params, design, ref, 2.0, servo=servo), runs)
    )
    tr = simulate(params, design, ref, 2.0, servo=servo)
    y = np.vstack([tr.theta_M, tr.theta_L, tr.omega_M, tr.omega_L])
    coef, state = np.asarray(design.coef), design.initial_state()
    bare = min(_call_times(lambda: _bare_loop(coef, state, y, ref), 10 * runs)) / y.shape[1]
    sup = min(_call_times(lambda: _supervised_loop(coef, state, y, ref), 10 * runs)) / y.shape[1]

    def python_loop() -> None:
        rt = RealTimeController(design)
        simulate_plant(params, lambda k, tk, y: rt.step(y.theta_M, y.theta_L, ref[k]), 2.0)

    py = statistics.median(_call_times(python_loop, max(3, runs // 5)))
    rt = RealTimeController(design)
    rt.step(0.0, 0.0, 0.0)
    n = 20000
    per_call = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            rt.step(1e-3, 0.0, 0.5)
        per_call.append((time.perf_counter() - t0) / n)
    return {
        "fig09_closed_loop": {
            "median_s": compiled,
            "target_s": 1e-3,
            "speedup_vs_python_loop": py / compiled,
        },
        "python_loop_same_case": {"median_s": py},
        "realtime_step": {"median_s": statistics.median(per_call), "target_s": 5e-6},
        "supervised_step": {
            "per_sample_s": sup,
            "bare_per_sample_s": bare,
            "ratio_vs_bare": sup / bare,
        },
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--runs", type=int, default=20)
    args = ap.parse_args(argv)
    res = run(args.runs)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    cl, py = res["fig09_closed_loop"], res["python_loop_same_case"]
    print(
        f"Fig. 9 closed loop, 2 s at 2 kHz, compiled: {cl['median_s'] * 1e3:.3f} ms"
        f" (target 1 ms); Python-driven loop {py['median_s'] * 1e3:.1f} ms"
        f" -> {res['fig09_closed_loop']['speedup_vs_python_loop']:.0f}x"
    )
    print(
        f"RealTimeController.step from Python: {res['realtime_step']['median_s'] * 1e6:.2f} us"
        " median (target 5 us)"
    )
    st = res["supervised_step"]
    print(
        f"controller step with its fault supervisor: {st['per_sample_s'] * 1e9:.1f} ns a sample"
        f" vs {st['bare_per_sample_s'] * 1e9:.1f} ns bare -> {st['ratio_vs_bare']:.2f}x"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
