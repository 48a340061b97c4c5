"""Identification benchmark (issue 10): validation tables and the CSV reader speed.

    python benchmarks/bench_ident.py [--json FILE] [--cells N] [--skip-csv]

1. Backlash validation matrix: every cell of ``tests/ident/matrix.py`` (logs
   from ``tests/ident/generators.py``, independent of the estimators), the
   bias of the contact estimate (true model) against the requirement
   ``max(2 % eps, one count)``, whether its 95 % interval holds the truth,
   and the bias of the paper's eq. (1) estimators in the same cells.
2. Interval coverage over N random cells (default 200), with the exact model
   and with a model drawn from stated standard errors (handed to the
   estimator as ``model_std``). Failed estimates count as not covered.
3. FRF damping: four plants, closed-loop logs with 2e-3 N m measurement noise
   on the torque, periodic (errors-in-variables fit and the plain ratio fit)
   and random excitation (Welch H1 and the joint estimate with ``r``).
4. CSV: `twoinertia.ident.read_log` with the pyarrow path against the
   pure-Python reader (``fast=False``, the reader before issue 10) on a
   400 000-row log, best of several runs each, measured in this run.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from ident.generators import FrfSpec, frf_log  # noqa: E402
from ident.matrix import evaluate, matrix_cells, random_cells  # noqa: E402
from twoinertia import model  # noqa: E402
from twoinertia.errors import LogError  # noqa: E402
from twoinertia.ident import Log, estimate_frf, fit_two_inertia, read_log, write_log_csv  # noqa: E402

CSV_ROWS = 400_000
FRF_NOISE = 2e-3  # N m
# The same plants under a weak excitation (0.01 N m RMS over all lines): the
# torque noise is felt, and the ratio fit's weights pull J and K.
WEAK = 0.01  # N m
FRF_PLANTS = {
    "Table I": FrfSpec(torque_noise=FRF_NOISE),
    "heavy load": FrfSpec(J_M=2e-3, J_L=5e-3, K=300.0, D_M=5e-3, D_L=2e-2, torque_noise=FRF_NOISE),
    "light load": FrfSpec(
        J_M=1.6e-3, J_L=0.8e-3, K=120.0, D_M=8e-3, D_L=1.5e-2, torque_noise=FRF_NOISE
    ),
    "stiff": FrfSpec(
        J_M=1e-3, J_L=2e-3, K=1000.0, D_M=2e-2, D_L=5e-3, f_max=800.0, torque_noise=FRF_NOISE
    ),
}


def _pct(x: float) -> str:
    return "fail" if not math.isfinite(x) else f"{100 * x:+.2f}"


def backlash_matrix() -> list[dict]:
    rows = []
    print("\n## Backlash: validation matrix (contact estimate with the true model)\n")
    print(
        "| cell | contact bias [% eps] | bias / limit | 95 % CI half [% eps] | CI holds |"
        " angles (eq. 1) [% eps] | integral (eq. 1) [% eps] |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, spec in matrix_cells().items():
        try:
            r = evaluate(spec)
        except LogError as exc:
            r = {"error": str(exc), "ok": False, "covered": False}
            print(f"| {name} | error: {exc} | | | no | | |")
        else:
            print(
                f"| {name} | {_pct(r['rel_contact'])} | {r['bias_contact'] / r['limit']:+.2f} |"
                f" {100 * r['ci_half'] / spec.eps:.2f} | {'yes' if r['covered'] else 'NO'} |"
                f" {_pct(r['rel_angles'])} | {_pct(r['rel_integral'])} |"
            )
        rows.append({"cell": name, "spec": spec.to_dict(), **r})
    ok = sum(bool(r["ok"]) for r in rows)
    print(f"\nwithin max(2 % eps, one count): {ok} of {len(rows)} cells")
    return rows


def coverage(n: int) -> dict:
    out = {}
    print(f"\n## Backlash: 95 % interval coverage over {n} random cells\n")
    print("| model | covered | within the limit | failed | median CI half [% eps] |")
    print("|---|---|---|---|---|")
    for label, error in (("exact", False), ("drawn from model_std", True)):
        covered = within = failed = 0
        halves = []
        for i, spec in enumerate(random_cells(n)):
            try:
                r = evaluate(spec, model_error=error, seed=i)
            except LogError:
                failed += 1
                continue
            covered += r["covered"]
            within += r["ok"]
            halves.append(r["ci_half"] / spec.eps)
        out[label] = {"covered": covered / n, "within": within / n, "failed": failed}
        print(
            f"| {label} | {100 * covered / n:.1f} % | {100 * within / n:.1f} % | {failed} |"
            f" {100 * float(np.nanmedian(halves)):.2f} |"
        )
    return out


def frf_damping() -> list[dict]:
    rows = []
    print("\n## FRF: errors of the fit, 2e-3 N m noise on tau_M, light velocity loop\n")
    print("| plant | estimate | J_M | J_L | K | zeta_r | zeta_a | D_M | D_L | flagged |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    plants = {
        **FRF_PLANTS,
        **{f"{k}, weak": replace(v, amplitude=WEAK) for k, v in FRF_PLANTS.items()},
    }
    for name, spec in plants.items():
        truth = model.resonances(spec.params)
        periodic = frf_log(spec)
        random = frf_log(replace(spec, excitation="random", n_periods=16))
        cases = (
            ("periodic, EIV fit", periodic, {"period_s": spec.period}, True),
            ("periodic, ratio fit", periodic, {"period_s": spec.period}, False),
            ("random, Welch H1", random, {"use_r": False}, True),
            ("random, Welch S_ry/S_ru", random, {"use_r": True}, True),
        )
        for label, d, kw, eiv in cases:
            log = Log(
                t=d["t"], tau_M=d["tau_M"], theta_M=d["theta_M"], theta_L=d["theta_L"], r=d["r"]
            )
            fit = fit_two_inertia(estimate_frf(log, **kw), eiv=eiv)
            e = {
                k: getattr(fit, k) / getattr(spec, k) - 1 for k in ("J_M", "J_L", "K", "D_M", "D_L")
            }
            e["zeta_r"] = fit.modal["zeta_resonance"] / truth["zeta_resonance"] - 1
            e["zeta_a"] = fit.modal["zeta_antiresonance"] / truth["zeta_antiresonance"] - 1
            print(
                f"| {name} | {label} | " + " | ".join(
                    _pct(e[k]) for k in ("J_M", "J_L", "K", "zeta_r", "zeta_a", "D_M", "D_L")
                ) + f" | {', '.join(fit.poorly_determined) or '-'} |"
            )  # fmt: skip
            rows.append({"plant": name, "estimate": label, **e})
    print(
        "\n(errors in %; excitation 0.05 N m RMS, 'weak' 0.01 N m RMS; requirement for the"
        " periodic EIV fit at 0.05: zeta within 10 %, J and K within 1 %)"
    )
    return rows


def _best(f, k: int, clock=time.perf_counter) -> float:
    times = []
    for _ in range(k):
        t0 = clock()
        f()
        times.append(clock() - t0)
    return min(times)


def csv_speed() -> dict:
    """Best-of-N wall time and CPU time (all threads; the machine is shared, CPU time is
    the steadier measure of the work) of both readers on the same file, in this run."""
    rng = np.random.default_rng(0)
    n = CSV_ROWS
    out: dict = {"rows": n}
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "big.csv"
        # A plausible log (`check_units`): the load follows the motor within 1 mrad.
        theta_M = np.cumsum(rng.normal(size=n)) * 1e-3
        write_log_csv(
            path,
            np.arange(n) * 5e-4,
            rng.normal(size=n),
            theta_M,
            theta_M - 1e-3 * rng.normal(size=n),
        )
        read_log(path)  # import pyarrow once
        for label, clock in (("wall", time.perf_counter), ("cpu", time.process_time)):
            fast = _best(lambda: read_log(path), 15, clock)
            slow = _best(lambda: read_log(path, fast=False), 3, clock)
            out[label] = {"slow_s": slow, "fast_s": fast, "ratio": slow / fast}
        a, b = read_log(path), read_log(path, fast=False)
        out["identical"] = all(
            np.array_equal(getattr(a, k), getattr(b, k))
            for k in ("t", "tau_M", "theta_M", "theta_L")
        )
    print(f"\n## CSV reader, {n} rows x 4 columns (t, tau_M, theta_M, theta_L)\n")
    print("| time | pure Python (before) [s] | pyarrow path [s] | ratio |")
    print("|---|---|---|---|")
    for label in ("wall", "cpu"):
        r = out[label]
        print(f"| {label} | {r['slow_s']:.3f} | {r['fast_s']:.4f} | {r['ratio']:.1f}x |")
    print(f"\nidentical arrays: {out['identical']}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    ap.add_argument("--cells", type=int, default=200, help="random cells for the coverage")
    ap.add_argument("--skip-csv", action="store_true", help="skip the CSV speed measurement")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    out = {
        "matrix": backlash_matrix(),
        "coverage": coverage(args.cells),
        "frf": frf_damping(),
    }
    if not args.skip_csv:
        out["csv"] = csv_speed()
    print(f"\n(total {time.perf_counter() - t0:.0f} s)")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
