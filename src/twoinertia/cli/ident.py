"""``twoinertia identify {frf,backlash}`` and ``twoinertia experiment {frf,backlash}``.

Identification from a bench log (Section II-B/C: FRF and two-inertia fit,
backlash by eq. (1)) and the simulated bench runs that produce such logs. The
numerics are `twoinertia.ident`; this module parses and prints.
"""

from __future__ import annotations

import argparse
import inspect
import math
from collections.abc import Callable
from typing import Any

from twoinertia.cli._common import (
    add_command,
    add_json,
    add_params,
    nonnegative_int,
    output_file,
    plant_params,
    print_json,
    progress,
)
from twoinertia.errors import ParameterError
from twoinertia.params import PlantParams, save_params

__all__ = ["register"]


def _read(args: argparse.Namespace, *, kt: bool = True) -> Any:
    from twoinertia.ident.logs import read_log

    return read_log(
        args.log,
        col_tau=args.col_tau,
        kt=args.kt if kt else None,
        encoder_bits=args.encoder_bits,
    )


def _fmt(v: float | None) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.5g}"


def run_identify_frf(args: argparse.Namespace) -> int:
    """Estimate the FRFs of a log, fit the two-inertia model, print (and write) the fit.

    Parameters
    ----------
    args : argparse.Namespace
        ``log``, ``json``, ``plot``, ``col_tau``, ``kt``, ``encoder_bits``,
        ``period_s``, ``write_params``, ``eps``.
    """
    if args.eps is not None and not args.write_params:
        raise ParameterError("--eps only sets the eps written by --write-params; add that option")
    plot = None if args.plot is None else output_file(args.plot, "--plot", ".png")
    written = (
        None
        if args.write_params is None
        else output_file(args.write_params, "--write-params", ".toml")
    )
    from twoinertia.ident.fit import fit_two_inertia
    from twoinertia.ident.frf import estimate_frf

    log = _read(args)
    if args.period_s is None:
        frf = estimate_frf(log)
    else:
        frf = estimate_frf(log, period_s=args.period_s, trim=True)
    fit = fit_two_inertia(frf)
    notes = list(frf.notes) + list(fit.notes)
    eps = PlantParams.eps if args.eps is None else args.eps
    if written is not None:
        save_params(fit.to_params(eps=eps), written)
        if args.eps is None:
            notes.append(
                f"eps is not identifiable from the FRF: {written} holds the"
                f" PlantParams default eps = {PlantParams.eps:g} rad (set it with --eps,"
                " from 'twoinertia identify backlash')"
            )
    if plot is not None:
        from twoinertia.ident.plots import plot_frf

        plot_frf(frf, fit, plot)
    if args.json:
        out: dict[str, Any] = {"source": log.source}
        out.update(fit.to_dict())
        out.update(frf_method=frf.method, n_averages=frf.n_averages, dt=frf.dt, notes=notes)
        if written is not None:
            out.update(params_file=str(written), eps_written=eps)
        if plot is not None:
            out["plot"] = str(plot)
        print_json(out)
        return 0
    units = PlantParams.units()
    print(f"Two-inertia fit of {log.source} (Fig. 3 without backlash, Table I)")
    print(
        f"  FRF: {frf.method}, {frf.n_averages} averages, {frf.f.size} frequencies;"
        f" fitted band {fit.band[0]:.4g}-{fit.band[1]:.4g} Hz ({fit.n_points} points)"
    )
    print(f"  {'parameter':10s} {'value':>12s} {'std':>12s}  unit")
    for k in ("J_M", "J_L", "K", "D_M", "D_L"):
        print(f"  {k:10s} {_fmt(getattr(fit, k)):>12s} {_fmt(fit.std.get(k)):>12s}  {units[k]}")
    if fit.T_d is not None:
        print(f"  {'T_d':10s} {_fmt(fit.T_d):>12s} {_fmt(fit.std.get('T_d')):>12s}  s")
    print(f"  resonance      {fit.f_resonance_Hz:8.3f} Hz")
    print(f"  antiresonance  {fit.f_antiresonance_Hz:8.3f} Hz")
    print(f"  relative residual {fit.rel_residual:.3g}")
    for note in notes:
        print(f"  note: {note}")
    if written is not None:
        print(f"  wrote {written} (eps = {eps:g} rad)")
    if plot is not None:
        print(f"  wrote {plot}")
    return 0


def run_identify_backlash(args: argparse.Namespace) -> int:
    """Identify the dead-zone half-width eps of a log by eq. (1); print it.

    Parameters
    ----------
    args : argparse.Namespace
        ``log``, ``json``, ``plot``, ``col_tau``, ``encoder_bits``, ``method``.
    """
    plot = None if args.plot is None else output_file(args.plot, "--plot", ".png")
    from twoinertia.ident.backlash import identify_backlash

    log = _read(args, kt=False)
    res = identify_backlash(log, method=args.method)
    if plot is not None:
        from twoinertia.ident.plots import plot_backlash

        plot_backlash(log, res, plot)
    if args.json:
        out = {"source": log.source}
        out.update(res.to_dict())
        if plot is not None:
            out["plot"] = str(plot)
        print_json(out)
        return 0
    print(f"Backlash of {log.source} (eq. (1), method {res.method!r})")
    print(f"  eps      = {1e3 * res.eps:.4f} mrad  (half-width; total play 2 eps)")
    print(f"  eps_std  = {_fmt(1e3 * res.eps_std)} mrad  (spread of single traversals)")
    print(f"  traversals {res.n_traversals} used, {res.n_rejected} rejected")
    print(f"  contact levels {1e3 * res.levels[0]:.4f} / {1e3 * res.levels[1]:.4f} mrad")
    for note in res.notes:
        print(f"  note: {note}")
    if plot is not None:
        print(f"  wrote {plot}")
    return 0


def _default(func: Callable[..., Any], name: str) -> Any:
    """The default of ``func``'s keyword ``name`` (kept in one place: the function)."""
    return inspect.signature(func).parameters[name].default


def _experiment(
    args: argparse.Namespace, kind: str, run: Callable[..., dict[str, Any]], **kw: Any
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run ``run(params, duration=, seed=, **kw)``, write the log; the data and a summary."""
    from twoinertia.ident.logs import write_log_csv

    params = plant_params(args.params)
    out = output_file(args.out, "--out", ".csv")
    duration = _default(run, "duration") if args.duration is None else args.duration
    what = ", ".join(f"{v} {k}" for k, v in kw.items())
    progress(
        f"simulating {kind} experiment: {what + ', ' if what else ''}{duration:g} s,"
        f" seed {args.seed} ..."
    )
    data = run(params, duration=duration, seed=args.seed, **kw)
    std = ("t", "tau_M", "theta_M", "theta_L")
    extra = {k: v for k, v in data.items() if k not in std}
    write_log_csv(out, data["t"], data["tau_M"], data["theta_M"], data["theta_L"], extra=extra)
    summary = {
        "out": str(out),
        "samples": int(data["t"].size),
        "dt": float(data["t"][1] - data["t"][0]),
        "duration_s": duration,
        "seed": args.seed,
        "columns": list(data),
        **kw,
    }
    return data, summary


def run_experiment_frf(args: argparse.Namespace) -> int:
    """Simulate the torque-excitation run of Figs. 4-5 and write its log.

    Parameters
    ----------
    args : argparse.Namespace
        ``out``, ``params``, ``duration``, ``seed``, ``excitation``, ``json``.
    """
    from twoinertia.ident.experiments import frf_experiment

    _, s = _experiment(args, "FRF", frf_experiment, excitation=args.excitation)
    period_s = _default(frf_experiment, "period_s")
    s["period_s"] = period_s
    s["next"] = f"twoinertia identify frf {s['out']} --period-s {period_s:g}"
    if args.json:
        print_json(s)
        return 0
    print(
        f"wrote {s['out']}: {s['samples']} samples, dt = {s['dt']:g} s, columns"
        f" {', '.join(s['columns'])} (tau_M in N m, angles in rad)"
    )
    print(f"identify with: {s['next']}")
    return 0


def run_experiment_backlash(args: argparse.Namespace) -> int:
    """Simulate the velocity reversals of Fig. 6 and write their log.

    Parameters
    ----------
    args : argparse.Namespace
        ``out``, ``params``, ``duration``, ``seed``, ``json``.
    """
    import numpy as np

    from twoinertia.ident.experiments import backlash_experiment

    data, s = _experiment(args, "backlash", backlash_experiment)
    s["separated_fraction"] = float(np.mean(data["T_s"] == 0.0))
    s["next"] = f"twoinertia identify backlash {s['out']}"
    if args.json:
        print_json(s)
        return 0
    print(
        f"wrote {s['out']}: {s['samples']} samples, dt = {s['dt']:g} s, columns"
        f" {', '.join(s['columns'])}; load separated (T_s = 0)"
        f" {100 * s['separated_fraction']:.0f} % of the time"
    )
    print(f"identify with: {s['next']}")
    return 0


def _log_options(p: argparse.ArgumentParser, *, kt: bool = True) -> None:
    p.add_argument("log", metavar="LOG", help="measurement log (.csv, .npz or .mat)")
    add_json(p)
    p.add_argument("--plot", metavar="FILE.png", help="write a PNG figure")
    p.add_argument(
        "--col-tau",
        metavar="NAME",
        default="tau_M",
        help="torque column (default tau_M); a current column with --kt",
    )
    if kt:
        p.add_argument(
            "--kt",
            type=float,
            metavar="KT",
            help="torque constant [N m/A]: the column is a current",
        )
    p.add_argument(
        "--encoder-bits",
        type=int,
        metavar="N",
        help="angle columns hold encoder counts of N bit/rev (default: radians)",
    )


def _experiment_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, metavar="LOG.csv", help="log file to write")
    add_params(p)
    p.add_argument("--duration", type=float, metavar="S", help="run length [s]")
    p.add_argument(
        "--seed", type=nonnegative_int, default=0, metavar="N", help="random seed (default 0)"
    )
    add_json(p, "print one JSON object: what was written (the log itself is the CSV)")


def register(subparsers: Any) -> None:
    """Add ``identify`` and ``experiment`` to the top-level sub-parsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From the top-level parser.
    """
    ident = add_command(
        subparsers,
        "identify",
        "identify the plant from a bench log",
        "twoinertia identify frf frf.csv --period-s 1 --write-params bench.toml",
    )
    isub = ident.add_subparsers(dest="identify_command", metavar="WHAT", required=True)

    p = add_command(
        isub,
        "frf",
        "FRF and two-inertia fit (Figs. 4-5, Table I)",
        "twoinertia identify frf frf.csv --period-s 1 --plot frf.png --write-params bench.toml",
    )
    _log_options(p)
    p.add_argument(
        "--period-s",
        type=float,
        metavar="S",
        help="period of a periodic excitation [s]: periodic averaging instead of Welch "
        "(samples after the last whole period are dropped)",
    )
    p.add_argument("--write-params", metavar="FILE.toml", help="write the fitted PlantParams")
    p.add_argument(
        "--eps",
        type=float,
        metavar="EPS",
        help=f"backlash half-width [rad] for --write-params (default {PlantParams.eps:g},"
        " the PlantParams default: the FRF cannot see it)",
    )
    p.set_defaults(func=run_identify_frf)

    p = add_command(
        isub,
        "backlash",
        "dead-zone half-width eps (eq. (1), Fig. 6)",
        "twoinertia identify backlash bl.csv --json",
    )
    _log_options(p, kt=False)
    p.add_argument(
        "--method",
        choices=("angles", "integral"),
        default="angles",
        help="encoder angles at t1, t2 (default, the paper's way) or the eq. (1) integral",
    )
    p.set_defaults(func=run_identify_backlash)

    exp = add_command(
        subparsers,
        "experiment",
        "simulate an identification run on the bench",
        "twoinertia experiment frf --out frf.csv",
    )
    esub = exp.add_subparsers(dest="experiment_command", metavar="WHAT", required=True)

    p = add_command(
        esub,
        "frf",
        "torque excitation under a weak velocity loop (Figs. 4-5)",
        "twoinertia experiment frf --out frf.csv --excitation chirp --seed 2",
    )
    _experiment_options(p)
    p.add_argument(
        "--excitation",
        choices=("multisine", "chirp"),
        default="multisine",
        help="periodic excitation (default multisine)",
    )
    p.set_defaults(func=run_experiment_frf)

    p = add_command(
        esub,
        "backlash",
        "drive-side velocity reversals (Fig. 6)",
        "twoinertia experiment backlash --out bl.csv --duration 4",
    )
    _experiment_options(p)
    p.set_defaults(func=run_experiment_backlash)
