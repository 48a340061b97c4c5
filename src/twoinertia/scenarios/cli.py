"""Commands ``twoinertia list``, ``twoinertia run`` and ``twoinertia reproduce``.

Argument parsing and printing only; the work is `twoinertia.scenarios` and
`twoinertia.reproduce`. `register` adds the three sub-commands to the
parser of `twoinertia.cli` (through its ``_EXTRA_COMMANDS`` list). User errors
(an unknown case or setting, a bad value, an unreadable file) raise
`twoinertia.cli.CliError` or `ParameterError`, which the CLI prints as one
line with exit code 2.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["register"]


def _params(path: str | None) -> Any:
    from twoinertia.params import PlantParams, load_params

    return PlantParams() if path is None else load_params(path)


def _overrides(pairs: list[str] | None) -> dict[str, str]:
    from twoinertia.cli import CliError

    out: dict[str, str] = {}
    for item in pairs or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise CliError(f"--set expects key=value, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def _case(name: str) -> Any:
    from twoinertia.cli import CliError
    from twoinertia.scenarios import CASES

    if name not in CASES:
        raise CliError(f"unknown case {name!r}; run 'twoinertia list' for the {len(CASES)} cases")
    return CASES[name]


def _write_csv(path: str, table: dict[str, np.ndarray]) -> None:
    from twoinertia.cli import CliError

    lengths = {np.asarray(v).size for v in table.values()}
    if len(lengths) != 1:
        # Data of unequal lengths (e.g. FRF and per-traversal results): keep the longest.
        n = max(lengths)
        table = {k: v for k, v in table.items() if np.asarray(v).size == n}
    keys = list(table)
    cols = [np.asarray(table[k], dtype=float).ravel() for k in keys]
    try:
        with open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(keys)
            for row in zip(*cols, strict=True):
                w.writerow([repr(float(x)) for x in row])
    except OSError as exc:
        raise CliError(f"cannot write {path}: {exc.strerror}") from None


def _cmd_list(args: argparse.Namespace) -> int:
    from twoinertia.cli import print_json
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


def _cmd_run(args: argparse.Namespace) -> int:
    from twoinertia.cli import print_json

    case = _case(args.case)
    result = case.run(_params(args.params), **_overrides(args.set))
    if args.out:
        _write_csv(args.out, result.table())
    if args.plot:
        from twoinertia.plots import plot_case, save_png

        save_png(plot_case(result), args.plot)
    print_json(
        {
            "case": result.name,
            "figure": result.figure,
            "metrics": result.metrics,
            "settings": result.settings,
        }
    )
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from twoinertia.reproduce import reproduce

    only = None
    if args.only:
        only = [n.strip() for item in args.only for n in item.split(",") if n.strip()]

    def progress(done: int, total: int, message: str) -> None:
        print(f"[{done:>2}/{total}] {message}", file=sys.stderr, flush=True)

    payload = reproduce(Path(args.out), only=only, params=_params(args.params), progress=progress)
    claims = payload["claims"]
    n_pass = sum(c["passed"] for c in claims)
    for c in claims:
        print(f"{'PASS' if c['passed'] else 'FAIL'}  {c['id']}: {c['evidence']}")
    print(f"{n_pass} of {len(claims)} claims pass; report: {Path(args.out) / 'index.html'}")
    return 0


def register(subparsers: Any) -> None:
    """Add ``list``, ``run`` and ``reproduce`` to the CLI's sub-parsers."""
    p = subparsers.add_parser("list", help="list the paper-figure cases")
    p.add_argument("--json", action="store_true", help="print JSON (with defaults)")
    p.set_defaults(func=_cmd_list)

    p = subparsers.add_parser("run", help="run one case and print its metrics (JSON)")
    p.add_argument("case", metavar="CASE", help="case name (see 'twoinertia list')")
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a setting of the case (repeatable)",
    )
    p.add_argument("--out", metavar="FILE.csv", help="write the main trace (or data) as CSV")
    p.add_argument("--plot", metavar="FILE.png", help="write a quick-look plot")
    p.add_argument("--params", metavar="FILE", help="plant parameters (TOML, [plant] table)")
    p.set_defaults(func=_cmd_run)

    p = subparsers.add_parser(
        "reproduce", help="run every case, check the claims, write the report"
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
    p.add_argument("--params", metavar="FILE", help="plant parameters (TOML, [plant] table)")
    p.set_defaults(func=_cmd_reproduce)
