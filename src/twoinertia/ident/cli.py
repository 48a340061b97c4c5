"""Commands ``twoinertia identify {frf,backlash}`` and ``twoinertia experiment {frf,backlash}``.

`register` adds them to the top-level parser of `twoinertia.cli`. Parsing and
printing only: the numerics live in `twoinertia.ident`. Problems with a log
(`LogError`) or a run (`SimulationError`) end as one line
``twoinertia: error: ...`` with exit code 2, like every user error of the CLI.
"""

from __future__ import annotations

import argparse
import functools
import math
from collections.abc import Callable
from typing import Any

from twoinertia.cli import CliError, print_json
from twoinertia.params import PlantParams, load_params, save_params

__all__ = ["register"]


def _user_errors(func: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Turn LogError / SimulationError into CliError (one line, exit 2)."""

    @functools.wraps(func)
    def wrapper(args: argparse.Namespace) -> int:
        from twoinertia.engine import SimulationError
        from twoinertia.errors import LogError

        try:
            return func(args)
        except (LogError, SimulationError) as exc:
            raise CliError(str(exc)) from None

    return wrapper


def _read(args: argparse.Namespace, *, kt: bool = True):
    from twoinertia.ident.logs import read_log

    return read_log(
        args.log,
        col_tau=args.col_tau,
        kt=args.kt if kt else None,
        encoder_bits=args.encoder_bits,
    )


def _fmt(v: float | None) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.5g}"


@_user_errors
def _cmd_identify_frf(args: argparse.Namespace) -> int:
    from twoinertia.ident.fit import fit_two_inertia
    from twoinertia.ident.frf import estimate_frf

    log = _read(args)
    notes: list[str] = []
    if args.period_s is not None:
        if not (math.isfinite(args.period_s) and args.period_s > 0):
            raise CliError(f"--period-s must be a positive number of seconds, got {args.period_s}")
        period = round(args.period_s / log.dt)
        if period < 4 or abs(args.period_s / log.dt - period) > 1e-6 * period:
            raise CliError(
                f"--period-s {args.period_s} s is not a whole number (>= 4) of the log's"
                f" sample steps dt = {log.dt:g} s"
            )
        extra = log.n % period
        if extra:
            notes.append(f"dropped the last {extra} samples to keep whole periods")
            log = log.head(log.n - extra)
        frf = estimate_frf(log, period=period)
    else:
        frf = estimate_frf(log)
    fit = fit_two_inertia(frf)
    eps = PlantParams.eps if args.eps is None else args.eps
    if args.write_params:
        params = fit.to_params(eps=eps)
        save_params(params, args.write_params)
        if args.eps is None:
            notes.append(
                f"eps is not identifiable from the FRF: {args.write_params} holds the"
                f" PlantParams default eps = {PlantParams.eps:g} rad (set it with --eps,"
                " from 'twoinertia identify backlash')"
            )
    if args.plot:
        from twoinertia.ident.plots import plot_frf

        plot_frf(frf, fit, args.plot)
    if args.json:
        out: dict[str, Any] = {"source": log.source}
        out.update(fit.to_dict())
        out["frf_method"] = frf.method
        out["n_averages"] = frf.n_averages
        out["dt"] = frf.dt
        out["notes"] = list(fit.notes) + notes
        if args.write_params:
            out["params_file"] = str(args.write_params)
            out["eps_written"] = eps
        if args.plot:
            out["plot"] = str(args.plot)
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
    for note in list(fit.notes) + notes:
        print(f"  note: {note}")
    if args.write_params:
        print(f"  wrote {args.write_params} (eps = {eps:g} rad)")
    if args.plot:
        print(f"  wrote {args.plot}")
    return 0


@_user_errors
def _cmd_identify_backlash(args: argparse.Namespace) -> int:
    from twoinertia.ident.backlash import identify_backlash

    log = _read(args, kt=False)
    res = identify_backlash(log, method=args.method)
    if args.plot:
        from twoinertia.ident.plots import plot_backlash

        plot_backlash(log, res, args.plot)
    if args.json:
        out = {"source": log.source}
        out.update(res.to_dict())
        if args.plot:
            out["plot"] = str(args.plot)
        print_json(out)
        return 0
    print(f"Backlash of {log.source} (eq. (1), method {res.method!r})")
    print(f"  eps      = {1e3 * res.eps:.4f} mrad  (half-width; total play 2 eps)")
    print(f"  eps_std  = {_fmt(1e3 * res.eps_std)} mrad  (spread of single traversals)")
    print(f"  traversals {res.n_traversals} used, {res.n_rejected} rejected")
    print(f"  contact levels {1e3 * res.levels[0]:.4f} / {1e3 * res.levels[1]:.4f} mrad")
    for note in res.notes:
        print(f"  note: {note}")
    if args.plot:
        print(f"  wrote {args.plot}")
    return 0


def _params(path: str | None) -> PlantParams:
    return PlantParams() if path is None else load_params(path)


def _write(out: str, data: dict[str, Any]) -> None:
    from twoinertia.ident.logs import write_log_csv

    extra = {k: v for k, v in data.items() if k not in ("t", "tau_M", "theta_M", "theta_L")}
    write_log_csv(out, data["t"], data["tau_M"], data["theta_M"], data["theta_L"], extra=extra)


@_user_errors
def _cmd_experiment_frf(args: argparse.Namespace) -> int:
    from twoinertia.ident.experiments import frf_experiment

    params = _params(args.params)
    kw: dict[str, Any] = {"excitation": args.excitation, "seed": args.seed}
    if args.duration is not None:
        kw["duration"] = args.duration
    print(
        f"simulating FRF experiment: {args.excitation} excitation,"
        f" {kw.get('duration', 8.0):g} s, seed {args.seed} ...",
        flush=True,
    )
    data = frf_experiment(params, **kw)
    _write(args.out, data)
    n, dt = data["t"].size, float(data["t"][1] - data["t"][0])
    print(
        f"wrote {args.out}: {n} samples, dt = {dt:g} s, columns {', '.join(data)}"
        f" (tau_M in N m, angles in rad)"
    )
    print(f"identify with: twoinertia identify frf {args.out} --period-s 1")
    return 0


@_user_errors
def _cmd_experiment_backlash(args: argparse.Namespace) -> int:
    import numpy as np

    from twoinertia.ident.experiments import backlash_experiment

    params = _params(args.params)
    kw: dict[str, Any] = {"seed": args.seed}
    if args.duration is not None:
        kw["duration"] = args.duration
    print(
        f"simulating backlash experiment: velocity reversals, {kw.get('duration', 4.0):g} s,"
        f" seed {args.seed} ...",
        flush=True,
    )
    data = backlash_experiment(params, **kw)
    _write(args.out, data)
    n, dt = data["t"].size, float(data["t"][1] - data["t"][0])
    free = float(np.mean(data["T_s"] == 0.0))
    print(
        f"wrote {args.out}: {n} samples, dt = {dt:g} s, columns {', '.join(data)};"
        f" load separated (T_s = 0) {100 * free:.0f} % of the time"
    )
    print(f"identify with: twoinertia identify backlash {args.out}")
    return 0


def _log_options(p: argparse.ArgumentParser, *, kt: bool = True) -> None:
    p.add_argument("log", metavar="LOG", help="measurement log (.csv, .npz or .mat)")
    p.add_argument("--json", action="store_true", help="print JSON (SI units)")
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


def register(subparsers: Any) -> None:
    """Add ``identify`` and ``experiment`` to the top-level subparsers of `twoinertia.cli`."""
    ident = subparsers.add_parser("identify", help="identify the plant from a bench log")
    isub = ident.add_subparsers(dest="identify_command", metavar="WHAT")
    isub.required = True

    p = isub.add_parser("frf", help="FRF and two-inertia fit (Figs. 4-5, Table I)")
    _log_options(p)
    p.add_argument(
        "--period-s",
        type=float,
        metavar="S",
        help="period of a periodic excitation [s]: periodic averaging instead of Welch",
    )
    p.add_argument("--write-params", metavar="FILE.toml", help="write the fitted PlantParams")
    p.add_argument(
        "--eps",
        type=float,
        metavar="EPS",
        help=f"backlash half-width [rad] for --write-params (default {PlantParams.eps:g},"
        " the PlantParams default: the FRF cannot see it)",
    )
    p.set_defaults(func=_cmd_identify_frf)

    p = isub.add_parser("backlash", help="dead-zone half-width eps (eq. (1), Fig. 6)")
    _log_options(p, kt=False)
    p.add_argument(
        "--method",
        choices=("angles", "integral"),
        default="angles",
        help="encoder angles at t1, t2 (default, the paper's way) or the eq. (1) integral",
    )
    p.set_defaults(func=_cmd_identify_backlash)

    exp = subparsers.add_parser("experiment", help="simulate an identification run on the bench")
    esub = exp.add_subparsers(dest="experiment_command", metavar="WHAT")
    esub.required = True

    def common(q: argparse.ArgumentParser) -> None:
        q.add_argument("--out", required=True, metavar="LOG.csv", help="log file to write")
        q.add_argument("--params", metavar="FILE", help="plant parameters (TOML, [plant] table)")
        q.add_argument("--duration", type=float, metavar="S", help="run length [s]")
        q.add_argument("--seed", type=int, default=0, metavar="N", help="random seed (default 0)")

    p = esub.add_parser("frf", help="torque excitation under a weak velocity loop (Figs. 4-5)")
    common(p)
    p.add_argument(
        "--excitation",
        choices=("multisine", "chirp"),
        default="multisine",
        help="periodic excitation, period 1 s (default multisine)",
    )
    p.set_defaults(func=_cmd_experiment_frf)

    p = esub.add_parser("backlash", help="drive-side velocity reversals (Fig. 6)")
    common(p)
    p.set_defaults(func=_cmd_experiment_backlash)
