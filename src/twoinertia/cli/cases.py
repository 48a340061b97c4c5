"""``twoinertia list``, ``run`` and ``reproduce``: the paper's figures as cases, and the report.

The work is `twoinertia.scenarios` (the cases), `twoinertia.plots` and
`twoinertia.reproduce` (the report); this module parses and prints.
"""

from __future__ import annotations

import argparse
import csv
import gc
import os
from pathlib import Path
from typing import Any

from twoinertia import limits
from twoinertia.cli._common import (
    Command,
    add_int,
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

__all__ = ["COMMANDS", "UNIT_SUFFIXES", "csv_column", "kernels_cold"]


def _overrides(pairs: list[str] | None) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in pairs or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--set expects KEY=VALUE, got {item!r}")
        out[key.strip()] = value.strip()
    return out


# The CSV columns of every case are named ``<name>_<unit>`` (the scheme of the metrics and
# settings: rms_error_Nm, freq_Hz); dimensionless columns (coherence, poles, the
# supervisor's fault code) have no unit.
# Names the cases give without a unit get it from their paper symbol.
UNIT_SUFFIXES = ("_s", "_rad", "_rad_s", "_Nm", "_Hz", "_pct", "_rad_per_Nm")
_SYMBOL_UNITS = {
    "t": "s",
    "theta": "rad",
    "dtheta": "rad",
    "omega": "rad_s",
    "dw": "rad_s",
    "T": "Nm",
    "tau": "Nm",
    "d": "Nm",
    "H": "rad_per_Nm",
}
_DIMENSIONLESS = ("coh", "poles", "code")


def csv_column(name: str) -> str:
    """The CSV column of the signal ``name``: ``<name>_<unit>`` (see `UNIT_SUFFIXES`).

    ``T_s`` -> ``T_s_Nm``, ``theta_M`` -> ``theta_M_rad``, ``H_M_fit_re`` ->
    ``H_M_fit_re_rad_per_Nm``; names already ending in a unit, and
    dimensionless ones (``coh_M``, ``*_poles_re``, ``fault_code``), are kept.

    Parameters
    ----------
    name : str
        A column of `twoinertia.scenarios.CaseResult.table`.

    Raises
    ------
    ParameterError
        For a name whose unit is unknown (a new signal needs its symbol here).
    """
    parts = name.split("_")
    if any(p in _DIMENSIONLESS for p in parts):
        return name
    unit = _SYMBOL_UNITS.get(parts[0])
    if unit is None:  # not a paper symbol: the case named it with its unit
        if not name.endswith(UNIT_SUFFIXES):
            raise ParameterError(f"CSV column {name!r}: no unit known for {parts[0]!r}")
        return name
    # By the symbol first: T_s is a torque (T -> N m), not a time in seconds.
    return name if name.endswith(f"_{unit}") else f"{name}_{unit}"


def _write_csv(path: Path, table: dict[str, Any]) -> None:
    """Write the columns of ``table`` as CSV (shortest round-trip float text), atomically."""
    import numpy as np

    cols = {csv_column(k): np.asarray(v, dtype=float).ravel() for k, v in table.items()}
    n = max(c.size for c in cols.values())
    # Data of unequal lengths (e.g. FRF and per-traversal results): keep the longest.
    cols = {k: c for k, c in cols.items() if c.size == n}
    with atomic_open(path) as fh:
        w = csv.writer(fh)
        w.writerow(list(cols))
        for row in zip(*cols.values(), strict=True):
            w.writerow([repr(float(x)) for x in row])


def kernels_cold(package_dir: Path | None = None) -> bool:
    """True if numba's cache holds no compiled closed loop yet (the first run compiles).

    Cheap: looks for the index file of the engine's loop kernel in the
    package's ``__pycache__`` and under ``NUMBA_CACHE_DIR``.

    Parameters
    ----------
    package_dir : Path, optional
        The installed package (default: that of ``twoinertia``).
    """
    import twoinertia

    package_dir = Path(twoinertia.__file__).parent if package_dir is None else package_dir
    roots = [package_dir / "__pycache__"]
    if os.environ.get("NUMBA_CACHE_DIR"):
        roots.append(Path(os.environ["NUMBA_CACHE_DIR"]))
    return not any(next(r.rglob("engine._run-*.nbi"), None) for r in roots if r.is_dir())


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

    The settings are checked before the kernels load, so a bad ``--set`` fails at
    once; the settings printed are those ``--set`` accepts, then those derived from them.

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
    case.settings(**overrides)  # checked before the kernels load
    if kernels_cold():
        progress("compiling kernels (first run only; later runs load them from the cache) ...")
    result = case.run(params, **overrides)
    if out is not None:
        _write_csv(out, result.table())
    if plot is not None:
        from twoinertia.plots import plot_case, save_png

        save_png(plot_case(result), plot)
    settable = {k: v for k, v in result.settings.items() if k in case.defaults}
    derived = {k: v for k, v in result.settings.items() if k not in case.defaults}
    if args.json:
        payload: dict[str, Any] = {
            "case": result.name,
            "figure": result.figure,
            "metrics": result.metrics,
            "settings": settable,  # exactly what --set accepts
            "derived": derived,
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
    for k, v in settable.items():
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

    Progress goes to stderr. While the kernels are not yet in numba's cache the
    cases run in one process unless ``--workers`` is given (two processes would
    compile the same kernels and write the cache's index over each other).

    Parameters
    ----------
    args : argparse.Namespace
        ``out``, ``only``, ``params``, ``json``, ``strict``, ``workers``.

    Returns
    -------
    int
        0, or with ``strict`` 1 when a claim fails (after the report is written).
    """
    if args.ends_process:
        # `reproduce` pauses Python's cyclic garbage collector and turns it back on at
        # the end, which first costs a pass over all the run made (0.09 s): wasted in
        # a process that ends right after. Off from here, it spares the imports too.
        gc.disable()
    from twoinertia.reproduce import reproduce

    only = None
    if args.only:
        only = [n.strip() for item in args.only for n in item.split(",") if n.strip()]
    params = plant_params(args.params, dt=limits.default_dt())
    out = output_dir(args.out, "--out")

    def tick(done: int, total: int, message: str) -> None:
        progress(f"[{done:>2}/{total}] {message}")

    workers = args.workers
    if kernels_cold():
        progress("compiling kernels (first run only; later runs load them from the cache) ...")
        # One process compiles: two would compile the same kernels twice and
        # write numba's per-function cache index over each other.
        workers = workers or 1

    def started(name: str) -> None:
        progress(f"        running case {name} ...")

    payload = reproduce(
        out, only=only, params=params, progress=tick, started=started, workers=workers
    )
    claims = payload["claims"]
    failed = [c["id"] for c in claims if not c["passed"]]
    report = out / "index.html"
    skipped = _skipped(set(payload["cases"]))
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
                "not_checked": skipped,
            }
        )
    else:
        for c in claims:
            print(f"{'PASS' if c['passed'] else 'FAIL'}  {c['id']}: {c['evidence']}")
        print(f"{len(claims) - len(failed)} of {len(claims)} claims pass; report: {report}")
        if skipped["claims"] or skipped["figures"]:
            print("not checked or drawn: their cases did not run (add them to --only)")
            for kind in ("claims", "figures"):
                for name, missing in skipped[kind].items():
                    print(f"  {kind[:-1]} {name}: needs {', '.join(missing)}")
    return 1 if args.strict and failed else 0


def _skipped(ran: set[str]) -> dict[str, dict[str, list[str]]]:
    """The claims and figures left out of a partial run, each with the cases it still needs."""
    from twoinertia.plots import FIGURES
    from twoinertia.scenarios import CLAIMS

    def missing(items: Any) -> dict[str, list[str]]:
        out = {}
        for item in items:
            need = [c for c in item.cases if c not in ran]
            if need:
                out[item.id] = need
        return out

    return {"claims": missing(CLAIMS), "figures": missing(FIGURES)}


def _list_options(p: argparse.ArgumentParser) -> None:
    add_json(p, "print one JSON object: each case with its figure and default settings")


def _run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("case", metavar="CASE", help="case name (see 'twoinertia list')")
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a setting of the case (repeatable)",
    )
    p.add_argument("--out", metavar="FILE.csv", help="write the main trace (or data) as CSV")
    p.add_argument("--plot", metavar="FILE.png", help="write a quick-look plot")
    add_params(p, force_also="settings (e.g. a frequency above Nyquist)")
    add_json(p)


def _reproduce_options(p: argparse.ArgumentParser) -> None:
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
    add_json(p, "print one JSON object: the claims, the cases' metrics, the report's paths")
    p.add_argument("--strict", action="store_true", help="exit with code 1 when a claim fails")
    add_int(
        p,
        "--workers",
        "processes running the cases and figures (default: the CPUs available;"
        " one on the first run, which compiles the kernels)",
    )


COMMANDS = (
    Command(
        "list",
        "list the paper-figure cases",
        "twoinertia list --json",
        run=run_list,
        options=(_list_options,),
    ),
    Command(
        "run",
        "run one case and print its metrics and settings",
        "twoinertia run fig09_sine_invdz --set f_pd_Hz=10 --plot f.png",
        run=run_run,
        options=(_run_options,),
    ),
    Command(
        "reproduce",
        "run every case, check the claims, write the report",
        "twoinertia reproduce --only fig09_sine_nocomp,fig09_sine_invdz --out rep --strict",
        run=run_reproduce,
        options=(_reproduce_options,),
    ),
)
