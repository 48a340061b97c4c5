"""``twoinertia sweep``: a parameter sweep on Dask (local by default), Parquet results, maps.

The work is `twoinertia.sweep`; this module parses and prints.
"""

from __future__ import annotations

import argparse
from typing import Any

from twoinertia.cli._common import Command, add_int, add_json, output_dir, print_json

__all__ = ["COMMANDS"]


def run_sweep(args: argparse.Namespace) -> int:
    """Run the sweep of ``args.spec`` (or list the built-in ones with ``--list``).

    Parameters
    ----------
    args : argparse.Namespace
        ``spec``, ``out``, ``scheduler``, ``workers``, ``resume``, ``max_runs``,
        ``list``, ``json``.
    """
    from twoinertia.errors import ParameterError

    if args.list:
        from twoinertia.sweep import list_builtin

        specs = list_builtin()
        if args.json:
            print_json({"builtin": specs})
            return 0
        width = max(len(s["name"]) for s in specs)
        for s in specs:
            print(
                f"{s['name']:<{width}}  {s['scenario']:<6} {s['sampling']:<6} "
                f"{s['runs']:>6} runs  {s['description']}"
            )
        return 0
    if args.spec is None:
        raise ParameterError(
            "give a spec: a .toml file or a built-in name (twoinertia sweep --list)"
        )
    from twoinertia.sweep import load_spec
    from twoinertia.sweep import run_sweep as sweep
    from twoinertia.sweep.maps import headlines

    spec = load_spec(args.spec)
    out = output_dir(args.out or f"sweep-{spec.name}", "--out")
    res = sweep(
        spec,
        out,
        scheduler=args.scheduler,
        workers=args.workers,
        resume=args.resume,
        max_runs=args.max_runs,
    )
    nums = headlines(spec, _read(res.out))
    rate = res.ran / res.seconds if res.seconds > 0 else None
    if args.json:
        print_json(
            {
                "spec": spec.name,
                "out": str(res.out),
                "runs": res.n_runs,
                "chunks": res.n_chunks,
                "resumed_chunks": res.resumed_chunks,
                "ran": res.ran,
                "seconds": res.seconds,
                "runs_per_s": rate,
                "status": res.status,
                "summary": None if res.summary is None else str(res.summary),
                "headlines": nums,
            }
        )
        return 0
    resumed = f" ({res.resumed_chunks} resumed)" if res.resumed_chunks else ""
    speed = f", {rate:,.0f} runs/s" if rate else ""
    print(
        f"sweep {spec.name}: {res.n_runs} runs in {res.n_chunks} chunks{resumed}, "
        f"{res.seconds:.1f} s{speed}"
    )
    print("  status      " + ", ".join(f"{k} {v}" for k, v in res.status.items()))
    for m, s in nums["metrics"].items():
        print(f"  {m:<34} median {s['median']:.4g}  [p05 {s['p05']:.4g}, p95 {s['p95']:.4g}]")
    if "ksig_rule" in nums:
        print("  eps [mrad]  K_sig least RMS (RMS)    K_sig rule (RMS at nearest K_sig)")
        for r in nums["ksig_rule"]["per_eps"]:
            print(
                f"  {r['eps_mrad']:10.2f}  {r['K_sig_best']:.4f} ({r['rms_best_Nm']:.4f} N m)"
                f"    {r['K_sig_rule']:.4f} ({r['rms_at_rule_Nm']:.4f} N m)"
            )
    if "ms_region" in nums:
        r = nums["ms_region"]
        print(
            f"  Ms <= {r['max_Ms']:g} on {r['fraction_Ms_inside']:.3g} of the grid, all criteria "
            f"on {r['fraction_meeting_criteria']:.3g}, {r['unstable']} unstable points"
        )
        if "fastest_settling_meeting_criteria" in r:
            best = ", ".join(
                f"{k} {v:.4g}" for k, v in r["fastest_settling_meeting_criteria"].items()
            )
            print(f"  fastest settling meeting the criteria: {best}")
    print(f"  results     {res.out} (pandas.read_parquet)")
    if res.summary is not None:
        print(f"  summary     {res.summary}")
    return 0


def _read(out: Any) -> Any:
    from twoinertia.sweep import SweepStore

    return SweepStore(out).read()


def _options(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", nargs="?", metavar="SPEC", help="spec file (.toml) or built-in name")
    p.add_argument("--out", metavar="DIR", help="results directory (default ./sweep-NAME)")
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="address of a running dask scheduler (default: start a local cluster)",
    )
    add_int(p, "--workers", "workers of the local cluster (default: one per core)")
    p.add_argument("--resume", action="store_true", help="finish the sweep already in DIR")
    add_int(p, "--max-runs", "run an evenly spread subset of N runs (a quick look)")
    p.add_argument("--list", action="store_true", help="list the built-in sweeps")
    add_json(p, "print one JSON object: the run, its status counts and the headline numbers")


COMMANDS = (
    Command(
        "sweep",
        "run a parameter sweep on Dask: Parquet results and a summary page",
        "twoinertia sweep ksig_vs_eps --out ksig --max-runs 200",
        run=run_sweep,
        options=(_options,),
        description=(
            "Run a parameter sweep: SPEC is a TOML file or a built-in map (--list). Runs on a "
            "local Dask cluster (processes, one thread each), or on a running scheduler given "
            "by --scheduler. One Parquet file per finished chunk in DIR "
            "(pandas.read_parquet(DIR)); DIR/_summary.html holds the maps."
        ),
    ),
)
