"""``twoinertia list``, ``run`` and ``reproduce``: the paper's figures as cases, and the report.

The work is `twoinertia.scenarios` (the cases), `twoinertia.plots` and
`twoinertia.reproduce` (the report); this module parses and prints.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
from typing import Any

from twoinertia import limits
from twoinertia.cli._common import (
    add_command,
    add_force,
    add_json,
    add_params,
    atomic_open,
    output_dir,
    output_file,
    plant_params,
    print_json,
    progress,
)
from twoinertia.errors import ParameterError

__all__ = ["register"]


def _overrides(pairs: list[str] | None) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in pairs or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--set expects KEY=VALUE, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def _write_csv(path: Path, table: dict[str, Any]) -> None:
    """Write the columns of ``table`` as CSV (shortest round-trip float text), atomically."""
    import numpy as np

    cols = {k: np.asarray(v, dtype=float).ravel() for k, v in table.items()}
    n = max(c.size for c in cols.values())
    # Data of unequal lengths (e.g. FRF and per-traversal results): keep the longest.
    cols = {k: c for k, c in cols.items() if c.size == n}
    with atomic_open(path) as fh:
        w = csv.writer(fh)
        w.writerow(list(cols))
        for row in zip(*cols.values(), strict=True):
            w.writerow([repr(float(x)) for x in row])


def _fmt(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def run_list(args: argparse.Namespace) -> int:
    """Print the cases: name, figure, description (``--json``: with their defaults).

    Parameters
    ----------
    args : argparse.Namespace
        ``json``.
    """
    from twoinertia.scenarios import CASES

    if args.json:
        print_json(
            {
                n: {"figure": c.figure, "description": c.description, "defaults": dict(c.defaults)}
                for n, c in CASES.items()
            }
        )
        return 0
    width = max(map(len, CASES))
    for n, c in CASES.items():
        print(f"{n:<{width}}  {c.figure:<20} {c.description}")
    return 0


def run_run(args: argparse.Namespace) -> int:
    """Run one case; print its metrics and settings, write ``--out`` CSV and ``--plot`` PNG.

    Parameters
    ----------
    args : argparse.Namespace
        ``case``, ``set``, ``out``, ``plot``, ``params``, ``json``.
    """
    from twoinertia.scenarios import get_case

    case = get_case(args.case)
    params = plant_params(args.params, dt=limits.default_dt())
    overrides = _overrides(args.set)
    out = None if args.out is None else output_file(args.out, "--out", ".csv")
    plot = None if args.plot is None else output_file(args.plot, "--plot", ".png")
    result = case.run(params, **overrides)
    if out is not None:
        _write_csv(out, result.table())
    if plot is not None:
        from twoinertia.plots import plot_case, save_png

        save_png(plot_case(result), plot)
    if args.json:
        payload: dict[str, Any] = {
            "case": result.name,
            "figure": result.figure,
            "metrics": result.metrics,
            "settings": result.settings,
        }
        payload.update({k: str(v) for k, v in (("out", out), ("plot", plot)) if v is not None})
        print_json(payload)
        return 0
    print(f"{result.name} ({result.figure}): {case.description}")
    print("  metrics")
    width = max(map(len, [*result.metrics, *result.settings]), default=0)
    for k, v in result.metrics.items():
        print(f"    {k:<{width}}  {_fmt(v)}")
    print("  settings (change with --set KEY=VALUE)")
    derived = {k: v for k, v in result.settings.items() if k not in case.defaults}
    for k, v in result.settings.items():
        if k not in derived:
            print(f"    {k:<{width}}  {_fmt(v)}")
    if derived:
        print("  derived from the settings")
        for k, v in derived.items():
            print(f"    {k:<{width}}  {_fmt(v)}")
    for what, path in (("trace", out), ("plot", plot)):
        if path is not None:
            print(f"  wrote {path} ({what})")
    return 0


def run_reproduce(args: argparse.Namespace) -> int:
    """Run the cases, check the claims, write the report; list the claims.

    Parameters
    ----------
    args : argparse.Namespace
        ``out``, ``only``, ``params``, ``json``, ``strict``.

    Returns
    -------
    int
        0, or with ``strict`` 1 when a claim fails (after the report is written).
    """
    from twoinertia.reproduce import reproduce

    only = None
    if args.only:
        only = [n.strip() for item in args.only for n in item.split(",") if n.strip()]
    params = plant_params(args.params, dt=limits.default_dt())
    out = output_dir(args.out, "--out")

    def tick(done: int, total: int, message: str) -> None:
        progress(f"[{done:>2}/{total}] {message}")

    payload = reproduce(out, only=only, params=params, progress=tick)
    claims = payload["claims"]
    failed = [c["id"] for c in claims if not c["passed"]]
    report = out / "index.html"
    if args.json:
        print_json(
            {
                "report": str(report),
                "metrics_file": str(out / "metrics.json"),
                "claims_passed": len(claims) - len(failed),
                "claims_total": len(claims),
                "failed": failed,
                "claims": claims,
                "cases": payload["cases"],
            }
        )
    else:
        for c in claims:
            print(f"{'PASS' if c['passed'] else 'FAIL'}  {c['id']}: {c['evidence']}")
        print(f"{len(claims) - len(failed)} of {len(claims)} claims pass; report: {report}")
    return 1 if args.strict and failed else 0


def register(subparsers: Any) -> None:
    """Add ``list``, ``run`` and ``reproduce`` to the top-level sub-parsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From the top-level parser.
    """
    p = add_command(subparsers, "list", "list the paper-figure cases", "twoinertia list --json")
    add_json(p, "print one JSON object: each case with its figure and default settings")
    p.set_defaults(func=run_list)

    p = add_command(
        subparsers,
        "run",
        "run one case and print its metrics and settings",
        "twoinertia run fig09_sine_invdz --set f_pd_Hz=10 --plot f.png",
    )
    p.add_argument("case", metavar="CASE", help="case name (see 'twoinertia list')")
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a setting of the case (repeatable)",
    )
    p.add_argument("--out", metavar="FILE.csv", help="write the main trace (or data) as CSV")
    p.add_argument("--plot", metavar="FILE.png", help="write a quick-look plot")
    add_params(p)
    add_force(p, also="settings (e.g. a frequency above Nyquist)")
    add_json(p)
    p.set_defaults(func=run_run)

    p = add_command(
        subparsers,
        "reproduce",
        "run every case, check the claims, write the report",
        "twoinertia reproduce --only fig09_sine_nocomp,fig09_sine_invdz --out rep --strict",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        default="twoinertia-report",
        help="output directory (default ./twoinertia-report)",
    )
    p.add_argument(
        "--only",
        action="append",
        metavar="CASES",
        help="comma-separated case names (repeatable); default all",
    )
    add_params(p)
    add_force(p)
    add_json(p, "print one JSON object: the claims, the cases' metrics, the report's paths")
    p.add_argument("--strict", action="store_true", help="exit with code 1 when a claim fails")
    p.set_defaults(func=run_reproduce)
