"""BENCH-A: speed and accuracy of the sampled-data two-mass drive with backlash.

Implements /work/shared/BENCH-A.md exactly: the Table I plant with a dead
zone of half-width eps = 6 mrad, a 2 kHz PI on omega_M (forward-rectangular
integral updated after the output), omega_ref = 10 sin(2 pi 2 t_k), 4000
steps, rows logged at t_k before the plant is advanced.

Usage::

    python benchmarks/bench_a.py [--runs 5] [--json] [--out FILE.json]
    python benchmarks/bench_a.py --check-cache

Each implementation is run once to warm up (compilation or numba cache load:
``first_s``), then timed in ``--runs`` interleaved rounds (every row in turn,
fast rows repeated to ~20 ms per round, so that all rows see the same machine
load); the median wall time (``time.perf_counter``) and CPU time
(``time.process_time``, the basis of the speed ratios) of one call are
reported with

    relerr = max_k |T_s[k] - T_s_truth[k]| / max_k |T_s_truth[k]|

against the truth of `twoinertia.reference.simulate_plant_reference`
(DOP853, rtol=1e-11, atol=1e-13, events at dtheta = +-eps).

With ``--json`` stdout holds exactly one JSON object with the four keys
``twoinertia_compiled``, ``twoinertia_callable``, ``scipy_per_period`` and
``python_rk4_10``; progress and the truth's timing go to stderr.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from twoinertia.params import PlantParams
from twoinertia.reference import simulate_plant_reference

# --- BENCH-A definition ------------------------------------------------------
PARAMS = PlantParams(J_M=1.05e-3, J_L=1.05e-3, D_M=1.0e-2, D_L=1.0e-2, K=99.0, eps=6.0e-3)
DT = 5e-4  # [s] controller period (BENCH-A "Ts")
N_STEPS = 4000
DURATION = 2.0  # [s] = N_STEPS * DT
K_P = 0.2  # [N m s/rad]
K_I = 2.0  # [N m/rad]
TRUTH_RTOL = 1e-11
TRUTH_ATOL = 1e-13

NAMES = ("twoinertia_compiled", "twoinertia_callable", "scipy_per_period", "python_rk4_10")
_PROBE_MARKER = "BENCH_A_CACHE_PROBE:"


def omega_ref_samples(n: int = N_STEPS, dt: float = DT) -> np.ndarray:
    """omega_ref(t_k) = 10 sin(2 pi 2 t_k) [rad/s] at t_k = k*dt."""
    return 10.0 * np.sin(2.0 * np.pi * 2.0 * (np.arange(n) * dt))


# The benchmark's input data, sampled once for every row (numpy's sin of 4000
# points takes 25-45 us here: a third of a compiled run, 0.1 % of the RK4 one).
OMEGA_REF = omega_ref_samples()
OMEGA_REF.flags.writeable = False


def make_pi_controller(
    omega_ref: np.ndarray, K_p: float = K_P, K_i: float = K_I, dt: float = DT
) -> Callable[[int, float, Any], float]:
    """Fresh BENCH-A PI ``controller(k, t, y) -> T_M`` (its integral starts at 0).

    ``T_M,k = K_p e_k + K_i I_k`` then ``I_{k+1} = I_k + dt e_k``, with
    ``e_k = omega_ref[k] - y.omega_M``.
    """
    ref = [float(v) for v in omega_ref]
    integral = 0.0

    def controller(k: int, t: float, y: Any) -> float:
        nonlocal integral
        e = ref[k] - y.omega_M
        T_M = K_p * e + K_i * integral
        integral += dt * e
        return T_M

    return controller


def compute_truth(params: PlantParams = PARAMS) -> dict[str, np.ndarray]:
    """The BENCH-A truth trace (event-located solve_ivp, rtol=1e-11, atol=1e-13)."""
    return simulate_plant_reference(
        params,
        make_pi_controller(OMEGA_REF),
        DURATION,
        DT,
        rtol=TRUTH_RTOL,
        atol=TRUTH_ATOL,
    )


def relerr(T_s: np.ndarray, T_s_truth: np.ndarray) -> float:
    """BENCH-A figure of merit: max |T_s - T_s_truth| / max |T_s_truth|."""
    T_s = np.asarray(T_s, dtype=float)
    T_s_truth = np.asarray(T_s_truth, dtype=float)
    if T_s.shape != T_s_truth.shape:
        raise ValueError(f"T_s has shape {T_s.shape}, the truth {T_s_truth.shape}")
    return float(np.max(np.abs(T_s - T_s_truth)) / np.max(np.abs(T_s_truth)))


# --- baselines -----------------------------------------------------------------
def _coefficients(p: PlantParams) -> tuple[float, float, float, float, float, float]:
    return p.J_M, p.J_L, p.D_M, p.D_L, p.K, p.eps


def run_scipy_per_period(params: PlantParams = PARAMS) -> np.ndarray:
    """solve_ivp (RK45, default tolerances, no events) once per control period; returns T_s."""
    J_M, J_L, D_M, D_L, K, eps = _coefficients(params)

    def rhs(t: float, x: np.ndarray, T_M: float) -> list[float]:
        th_M, th_L, w_M, w_L = x.tolist()
        d = th_M - th_L
        T_s = K * (d - eps) if d > eps else (K * (d + eps) if d < -eps else 0.0)
        return [w_M, w_L, (T_M - D_M * w_M - T_s) / J_M, (T_s - D_L * w_L) / J_L]

    ref = OMEGA_REF.tolist()
    x = np.zeros(4)
    integral = 0.0
    T_s_log = np.empty(N_STEPS)
    for k in range(N_STEPS):
        t_k = k * DT
        th_M, th_L, w_M, _ = x.tolist()
        d = th_M - th_L
        T_s_log[k] = K * (d - eps) if d > eps else (K * (d + eps) if d < -eps else 0.0)
        e = ref[k] - w_M
        T_M = K_P * e + K_I * integral
        integral += DT * e
        sol = solve_ivp(rhs, (t_k, (k + 1) * DT), x, method="RK45", args=(T_M,))
        x = sol.y[:, -1]
    return T_s_log


def run_python_rk4(params: PlantParams = PARAMS, substeps: int = 10) -> np.ndarray:
    """Pure-Python fixed-step RK4, ``substeps`` per control period, plain floats; returns T_s."""
    J_M, J_L, D_M, D_L, K, eps = _coefficients(params)
    ref = OMEGA_REF.tolist()
    h = DT / substeps
    h2 = 0.5 * h
    h6 = h / 6.0
    inv_JM = 1.0 / J_M
    inv_JL = 1.0 / J_L

    def deriv(th_M: float, th_L: float, w_M: float, w_L: float, T_M: float) -> tuple[float, float]:
        d = th_M - th_L
        T_s = K * (d - eps) if d > eps else (K * (d + eps) if d < -eps else 0.0)
        return (T_M - D_M * w_M - T_s) * inv_JM, (T_s - D_L * w_L) * inv_JL

    th_M = th_L = w_M = w_L = 0.0
    integral = 0.0
    T_s_log = [0.0] * N_STEPS
    for k in range(N_STEPS):
        d = th_M - th_L
        T_s_log[k] = K * (d - eps) if d > eps else (K * (d + eps) if d < -eps else 0.0)
        e = ref[k] - w_M
        T_M = K_P * e + K_I * integral
        integral += DT * e
        for _ in range(substeps):
            a1M, a1L = deriv(th_M, th_L, w_M, w_L, T_M)
            v2M, v2L = w_M + h2 * a1M, w_L + h2 * a1L
            a2M, a2L = deriv(th_M + h2 * w_M, th_L + h2 * w_L, v2M, v2L, T_M)
            v3M, v3L = w_M + h2 * a2M, w_L + h2 * a2L
            a3M, a3L = deriv(th_M + h2 * v2M, th_L + h2 * v2L, v3M, v3L, T_M)
            v4M, v4L = w_M + h * a3M, w_L + h * a3L
            a4M, a4L = deriv(th_M + h * v3M, th_L + h * v3L, v4M, v4L, T_M)
            th_M += h6 * (w_M + 2.0 * v2M + 2.0 * v3M + v4M)
            th_L += h6 * (w_L + 2.0 * v2L + 2.0 * v3L + v4L)
            w_M += h6 * (a1M + 2.0 * a2M + 2.0 * a3M + a4M)
            w_L += h6 * (a1L + 2.0 * a2L + 2.0 * a3L + a4L)
    return np.array(T_s_log)


# --- twoinertia ------------------------------------------------------------------
def _trace_T_s(trace: Any) -> np.ndarray:
    T_s = trace["T_s"] if isinstance(trace, dict) else trace.T_s
    return np.asarray(T_s, dtype=float)


def run_twoinertia_compiled(params: PlantParams = PARAMS) -> np.ndarray:
    """`twoinertia.simulate_plant` with the compiled built-in `VelocityPI`; returns T_s."""
    from twoinertia import simulate_plant
    from twoinertia.engine import VelocityPI

    controller = VelocityPI(K_p=K_P, K_i=K_I, omega_ref=OMEGA_REF)
    return _trace_T_s(simulate_plant(params, controller, duration=DURATION, dt=DT))


def run_twoinertia_callable(params: PlantParams = PARAMS) -> np.ndarray:
    """`twoinertia.simulate_plant` with the plain Python PI callable; returns T_s."""
    from twoinertia import simulate_plant

    controller = make_pi_controller(OMEGA_REF)
    return _trace_T_s(simulate_plant(params, controller, duration=DURATION, dt=DT))


def _import_error(name: str) -> str | None:
    """None if the twoinertia API of row ``name`` imports, else the error text."""
    try:
        from twoinertia import simulate_plant  # noqa: F401

        if name == "twoinertia_compiled":
            from twoinertia.engine import VelocityPI  # noqa: F401
    except Exception as exc:  # ImportError, or an error raised while importing
        return f"{type(exc).__name__}: {exc}"
    return None


RUNNERS: dict[str, Callable[[PlantParams], np.ndarray]] = {
    "twoinertia_compiled": run_twoinertia_compiled,
    "twoinertia_callable": run_twoinertia_callable,
    "scipy_per_period": run_scipy_per_period,
    "python_rk4_10": lambda params: run_python_rk4(params, substeps=10),
}


# Each round times every row for about this long (fast rows repeat within a round).
ROUND_S = 0.02


def measure_interleaved(
    runs: dict[str, Callable[[], np.ndarray]], rounds: int
) -> dict[str, dict[str, Any]]:
    """Per row: median wall and CPU time of one call, number of calls, last output.

    The rows have been called once (compilation or cache load). After one
    calibration call each, ``rounds`` rounds time every row in turn, a row
    repeating until it has run ~`ROUND_S` (the 0.1 ms compiled row ~200 times,
    the solvers once), so that all rows are timed under the same machine load. The CPU
    time (``time.process_time``) of a call is what the ratios use: on a
    shared machine a 45 ms Python run is preempted by other processes and its
    wall time grows with their load (measured 3x), a 0.1 ms call rarely is;
    wall-time ratios would then flatter the fast rows.
    """
    outs: dict[str, np.ndarray] = {}
    reps: dict[str, int] = {}
    for name, run in runs.items():
        t0 = time.perf_counter()
        outs[name] = run()
        reps[name] = max(1, round(ROUND_S / (time.perf_counter() - t0)))
    wall: dict[str, list[float]] = {name: [] for name in runs}
    cpu: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(rounds):
        for name, run in runs.items():
            for _ in range(reps[name]):
                t0, c0 = time.perf_counter(), time.process_time()
                outs[name] = run()
                c1, t1 = time.process_time(), time.perf_counter()
                wall[name].append(t1 - t0)
                cpu[name].append(c1 - c0)
    return {
        name: {
            "median_s": statistics.median(wall[name]),
            "median_cpu_s": statistics.median(cpu[name]),
            "calls": len(wall[name]),
            "out": outs[name],
        }
        for name in runs
    }


def run_benchmark(
    runs: int = 5, log: Callable[[str], None] | None = None
) -> tuple[dict[str, dict], float]:
    """Run all four rows, interleaved; returns (results keyed by NAMES, truth wall time [s])."""
    log = log or (lambda msg: None)
    t0 = time.perf_counter()
    truth = compute_truth()
    truth_s = time.perf_counter() - t0
    log(f"truth: {truth_s:.3f} s (DOP853, rtol={TRUTH_RTOL:g}, atol={TRUTH_ATOL:g}, events)")
    results: dict[str, dict] = {}
    runners: dict[str, Callable[[], np.ndarray]] = {}
    for name in NAMES:
        err = _import_error(name) if name.startswith("twoinertia") else None
        if err is not None:
            results[name] = {"median_s": None, "relerr": None, "error": f"not available ({err})"}
            log(f"{name}: twoinertia: not available ({err})")
            continue
        t0 = time.perf_counter()
        try:  # a failing row is reported, not fatal
            RUNNERS[name](PARAMS)
        except Exception as exc:
            error = f"failed ({type(exc).__name__}: {exc})"
            results[name] = {"median_s": None, "relerr": None, "error": error}
            log(f"{name}: {results[name]}")
            continue
        results[name] = {"first_s": time.perf_counter() - t0}
        runners[name] = functools.partial(RUNNERS[name], PARAMS)
    for name, m in measure_interleaved(runners, runs).items():
        T_s = m.pop("out")
        results[name].update(m, relerr=relerr(T_s, truth["T_s"]), runs=runs)
        log(f"{name}: {results[name]}")
    results = {name: results[name] for name in NAMES}
    for name in NAMES:
        entry = results[name]
        for base in ("python_rk4_10", "scipy_per_period"):
            num, den = results[base].get("median_cpu_s"), entry.get("median_cpu_s")
            entry[f"speedup_vs_{base}"] = num / den if num and den else None
    return results, truth_s


def format_table(results: dict[str, dict], truth_s: float) -> str:
    lines = [
        f"BENCH-A: {N_STEPS} steps, dt = {DT * 1e3:g} ms; "
        f"truth (reference, events) {truth_s * 1e3:.0f} ms",
        f"{'implementation':<22} {'median ms':>10} {'cpu ms':>9} {'relerr':>10} "
        f"{'x vs rk4_10':>12} {'x vs scipy':>11}",
    ]
    for name in NAMES:
        e = results[name]
        if e.get("median_s") is None:
            prefix = "twoinertia: " if name.startswith("twoinertia") else ""
            lines.append(f"{name:<22} {prefix}{e.get('error')}")
            continue
        lines.append(
            f"{name:<22} {e['median_s'] * 1e3:10.3f} {e['median_cpu_s'] * 1e3:9.3f} "
            f"{e['relerr']:10.2e} "
            f"{e['speedup_vs_python_rk4_10']:12.1f} {e['speedup_vs_scipy_per_period']:11.1f}"
        )
    lines.append("(ratios of the median CPU times of one call, rows interleaved)")
    return "\n".join(lines)


# --- numba cache check -------------------------------------------------------------
def _numba_dispatchers() -> list[tuple[str, Any]]:
    """Numba dispatchers at module level (and in module-level classes) of twoinertia.*."""
    from numba.core.dispatcher import Dispatcher

    found: dict[int, tuple[str, Any]] = {}
    for modname, mod in sorted(sys.modules.items()):
        if mod is None or not (modname == "twoinertia" or modname.startswith("twoinertia.")):
            continue
        for attr, obj in list(vars(mod).items()):
            candidates = [(f"{modname}.{attr}", obj)]
            if isinstance(obj, type) and obj.__module__ == modname:
                for cattr, cobj in vars(obj).items():
                    cobj = getattr(cobj, "__func__", cobj)  # staticmethod / classmethod
                    candidates.append((f"{modname}.{attr}.{cattr}", cobj))
            for qual, cand in candidates:
                if isinstance(cand, Dispatcher) and id(cand) not in found:
                    # Name it where it is defined, not where it was imported.
                    py = cand.py_func
                    qual = f"{py.__module__}.{py.__qualname__}"
                    found[id(cand)] = (qual, cand)
    return sorted(found.values(), key=lambda item: item[0])


def _cache_probe() -> int:
    """Subprocess side of --check-cache: run both twoinertia rows once, report numba stats."""
    t0 = time.perf_counter()
    report: dict[str, Any] = {}
    try:
        run_twoinertia_compiled()
        report["compiled_first_s"] = time.perf_counter() - t0
        t1 = time.perf_counter()
        run_twoinertia_callable()
        report["callable_first_s"] = time.perf_counter() - t1
    except Exception as exc:
        report["error"] = f"{type(exc).__name__}: {exc}"
    report["dispatchers"] = [
        {
            "name": qual,
            "cache_path": d.stats.cache_path,
            "hits": int(sum(d.stats.cache_hits.values())),
            "misses": int(sum(d.stats.cache_misses.values())),
        }
        for qual, d in _numba_dispatchers()
    ]
    print(_PROBE_MARKER + json.dumps(report), flush=True)
    return 0


def check_cache() -> int:
    """Run the probe in two fresh processes; say whether the second one recompiled.

    Returns 0 if the second process compiled nothing, 1 if it did, 2 if the
    check could not be made (twoinertia unavailable, no dispatchers found).
    """
    env = {**os.environ, "NUMBA_DEBUG_CACHE": "1"}
    cmd = [sys.executable, os.path.abspath(__file__), "--_cache-probe"]
    reports = []
    for i in (1, 2):
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
        lines = proc.stdout.splitlines()
        probe = [ln for ln in lines if ln.startswith(_PROBE_MARKER)]
        if proc.returncode != 0 or not probe:
            print(f"process {i}: probe failed (exit {proc.returncode})\n{proc.stderr[-2000:]}")
            return 2
        rep = json.loads(probe[-1][len(_PROBE_MARKER) :])
        rep["debug_saved"] = sum("data saved to" in ln for ln in lines)
        rep["debug_loaded"] = sum("data loaded from" in ln for ln in lines)
        reports.append(rep)
        misses = sum(d["misses"] for d in rep["dispatchers"])
        hits = sum(d["hits"] for d in rep["dispatchers"])
        keys = ("compiled_first_s", "callable_first_s")
        times = ", ".join(f"{k} {rep[k]:.2f} s" for k in keys if k in rep)
        print(
            f"process {i}: {len(rep['dispatchers'])} dispatchers, "
            f"cache hits {hits}, misses {misses}; "
            f"NUMBA_DEBUG_CACHE: {rep['debug_loaded']} loaded, {rep['debug_saved']} saved; {times}"
        )
        if "error" in rep:
            print(f"twoinertia: not available ({rep['error']})")
            return 2
    second = reports[1]["dispatchers"]
    if not second:
        print("no numba dispatchers found in twoinertia.* modules: cannot tell")
        return 2
    recompiled = [d for d in second if d["misses"] > 0]
    for d in recompiled:
        why = "cache disabled" if d["cache_path"] is None else "cache miss"
        print(f"  recompiled in process 2: {d['name']} ({d['misses']} signature(s), {why})")
    print(f"second process recompiled: {'yes' if recompiled else 'no'}")
    return 1 if recompiled else 0


# --- CLI ---------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add = parser.add_argument
    add("--runs", type=int, default=5, help="interleaved timing rounds (default 5)")
    add("--json", action="store_true", help="print one JSON object to stdout")
    add("--out", metavar="FILE.json", help="also write the JSON to this file")
    add("--check-cache", action="store_true", help="does a second process recompile?")
    add("--_cache-probe", dest="cache_probe", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.cache_probe:
        return _cache_probe()
    if args.check_cache:
        return check_cache()
    if args.runs < 1:
        parser.error("--runs must be >= 1")

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    results, truth_s = run_benchmark(args.runs, log if args.json else None)
    text = json.dumps(results, indent=2, allow_nan=False)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
    if args.json:
        print(text)
    else:
        print(format_table(results, truth_s))
    failed = any(str(e.get("error", "")).startswith("failed") for e in results.values())
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
