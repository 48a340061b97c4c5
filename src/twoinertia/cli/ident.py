"""``twoinertia identify {frf,backlash,bench}`` and ``twoinertia experiment {frf,backlash}``.

Identification from bench logs (Section II-B/C: FRF and two-inertia fit with
modal damping and intervals; backlash by the contact estimate with a model,
the paper's eq. (1) beside it; both in one go with ``bench``) and the
simulated bench runs that produce such logs. The numerics are
`twoinertia.ident`; this module parses and prints. ``--col NAME=COLUMN`` maps
any canonical column (``t, tau_M, theta_M, theta_L, r``) to the file's.
"""

from __future__ import annotations

import argparse
import inspect
import math
from collections.abc import Callable
from typing import Any

from twoinertia import limits
from twoinertia.cli._common import (
    Command,
    add_force,
    add_int,
    add_json,
    add_params,
    output_file,
    plant_params,
    print_json,
    progress,
)
from twoinertia.errors import ParameterError
from twoinertia.params import PlantParams, save_params

__all__ = ["COMMANDS"]


def _read(args: argparse.Namespace, path: str | None = None, *, kt: bool = True) -> Any:
    from twoinertia.ident.logs import read_log

    columns = dict(args.col or [])
    if args.col_tau is not None:
        columns.setdefault("tau_M", args.col_tau)
    return read_log(
        args.log if path is None else path,
        columns=columns,
        kt=getattr(args, "kt", None) if kt else None,
        encoder_bits=args.encoder_bits,
        time_unit=args.time_unit,
        angle_unit=args.angle_unit,
    )


def column_pair(text: str) -> tuple[str, str]:
    """argparse type: ``NAME=COLUMN`` with NAME a canonical log column.

    Parameters
    ----------
    text : str
        The option's value.
    """
    from twoinertia.ident.logs import COLUMNS

    name, sep, column = text.partition("=")
    if not sep or not column.strip() or name.strip() not in COLUMNS:
        raise argparse.ArgumentTypeError(
            f"expected NAME=COLUMN with NAME one of {', '.join(COLUMNS)}, got {text!r}"
        )
    return name.strip(), column.strip()


def _ci(lo: float, hi: float, scale: float = 1.0) -> str:
    return f"[{_fmt(scale * lo)}, {_fmt(scale * hi)}]"


def _print_modal(fit: Any) -> None:
    print(f"  {'modal':18s} {'value':>12s} {'std':>10s}  95 % CI")
    for k in ("f_resonance_Hz", "zeta_resonance", "f_antiresonance_Hz", "zeta_antiresonance"):
        print(
            f"  {k:18s} {_fmt(fit.modal[k]):>12s} {_fmt(fit.modal_std[k]):>10s}  {_ci(*fit.ci(k))}"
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
    from twoinertia.ident.logs import require_excitation

    log = _read(args)
    require_excitation(log)
    if args.period_s is None:
        frf = estimate_frf(log)
    else:
        frf = estimate_frf(log, period_s=args.period_s, trim=True)
    fit = fit_two_inertia(frf)
    limits.check_fit(fit, source=log.source)
    notes = list(frf.notes) + list(fit.notes)
    eps = PlantParams.eps if args.eps is None else args.eps
    if written is not None:
        std = {k: fit.std[k] for k in ("J_M", "J_L", "K", "D_M", "D_L")}
        fitted = fit.to_params(eps=eps)
        limits.check_plant(fitted, dt=log.dt, source=f"fit of {log.source}")  # what design reads
        save_params(fitted, written, uncertainty=std)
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
    _print_modal(fit)
    print(f"  {'parameter':10s} {'value':>12s} {'std':>12s}  unit")
    for k in ("J_M", "J_L", "K", "D_M", "D_L"):
        flag = "  (poorly determined)" if k in fit.poorly_determined else ""
        print(
            f"  {k:10s} {_fmt(getattr(fit, k)):>12s} {_fmt(fit.std.get(k)):>12s}  {units[k]}{flag}"
        )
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
    """Identify the dead-zone half-width eps of a log; print every method's estimate.

    The headline eps is ``--method``'s (`twoinertia.ident.identify_backlash`;
    ``contact``, the default when ``--params`` gives the motor-side model, is refused
    without it), printed with its 95 % CI and the spread of single traversals.

    Parameters
    ----------
    args : argparse.Namespace
        ``log``, ``json``, ``plot``, ``col``, ``col_tau``, ``encoder_bits``,
        ``params`` (the motor-side model, with its ``[uncertainty]``),
        ``method``, ``cutoff_hz``.
    """
    plot = None if args.plot is None else output_file(args.plot, "--plot", ".png")
    from twoinertia.ident.backlash import identify_backlash
    from twoinertia.params import load_uncertainty

    model = None if args.params is None else plant_params(args.params)
    std = None if args.params is None else load_uncertainty(args.params)
    if args.method == "contact" and model is None:
        raise ParameterError("--method contact needs the motor-side model: add --params FILE")
    log = _read(args, kt=False)
    model_std = None if std is None else {k: v for k, v in std.items() if k in _MODEL_STD}
    res = identify_backlash(
        log, model=model, model_std=model_std, method=args.method, cutoff_Hz=args.cutoff_hz
    )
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
    print(f"Backlash of {log.source} (method {res.method!r})")
    print(f"  eps      = {1e3 * res.eps:.4f} mrad  (half-width; total play 2 eps)")
    print(f"  95 % CI  = {_ci(*res.eps_ci, scale=1e3)} mrad")
    print(f"  eps_std  = {_fmt(1e3 * res.eps_std)} mrad  (spread of single traversals)")
    print(f"  traversals {res.n_traversals} used, {res.n_rejected} rejected")
    for name, e in res.estimates.items():
        print(
            f"  {name:9s} eps = {1e3 * e.eps:.4f} mrad, 95 % CI {_ci(*e.ci, scale=1e3)} mrad,"
            f" {e.n_traversals} traversals"
        )
    print(f"  contact levels {1e3 * res.levels[0]:.4f} / {1e3 * res.levels[1]:.4f} mrad")
    for note in res.notes:
        print(f"  note: {note}")
    if plot is not None:
        print(f"  wrote {plot}")
    return 0


_MODEL_STD = ("J_M", "D_M", "K", "c_contact")


def run_identify_bench(args: argparse.Namespace) -> int:
    """FRF fit and backlash of one bench, the fitted model feeding the backlash; write both.

    Parameters
    ----------
    args : argparse.Namespace
        ``frf``, ``backlash``, ``write_params``, ``json``, ``plot``, ``period_s``,
        ``c_contact``, ``col``, ``col_tau``, ``kt``, ``encoder_bits``.
    """
    written = output_file(args.write_params, "--write-params", ".toml")
    plot = None if args.plot is None else output_file(args.plot, "--plot", ".png")
    from twoinertia.ident.bench import identify_bench
    from twoinertia.ident.logs import require_excitation

    frf_log = _read(args, args.frf)
    require_excitation(frf_log)
    result = identify_bench(
        frf_log, _read(args, args.backlash), period_s=args.period_s, c_contact=args.c_contact
    )
    limits.check_plant(result.params, dt=frf_log.dt, source=f"bench of {frf_log.source}")
    result.write_params(written)
    if plot is not None:
        from twoinertia.ident.plots import plot_bench

        plot_bench(result, plot)
    if args.json:
        out = result.to_dict()
        out["params_file"] = str(written)
        if plot is not None:
            out["plot"] = str(plot)
        print_json(out)
        return 0
    units = PlantParams.units()
    fit, bl = result.fit, result.backlash
    print(f"Bench identified from {args.frf} (FRF, {result.frf.method}) and {args.backlash}")
    _print_modal(fit)
    print(f"  {'parameter':10s} {'value':>12s} {'std':>12s}  unit")
    for k, v in result.params.to_dict().items():
        flag = "  (poorly determined)" if k in fit.poorly_determined else ""
        std = result.uncertainty.get(k)
        print(f"  {k:10s} {_fmt(v):>12s} {_fmt(std):>12s}  {units[k]}{flag}")
    print(f"  eps by {bl.method}: 95 % CI {_ci(*bl.eps_ci, scale=1e3)} mrad")
    for note in result.to_dict()["notes"]:
        print(f"  note: {note}")
    print(f"  wrote {written} (read it with: twoinertia design --params {written})")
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

    params = plant_params(args.params, dt=_default(run, "dt"))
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


def _log_options(p: argparse.ArgumentParser, *, kt: bool = True, log: bool = True) -> None:
    if log:
        p.add_argument(
            "log", metavar="LOG", help="measurement log (.csv, .npz, .mat incl. v7.3, .parquet)"
        )
    add_json(p)
    p.add_argument("--plot", metavar="FILE.png", help="write a PNG figure")
    p.add_argument(
        "--col",
        type=column_pair,
        action="append",
        metavar="NAME=COLUMN",
        help="file column of a log column, repeatable; NAME one of t, tau_M, theta_M,"
        " theta_L, r (excitation or reference, for the joint FRF estimate)",
    )
    p.add_argument(
        "--col-tau",
        metavar="NAME",
        help="torque column (same as --col tau_M=NAME); a current column with --kt",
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
    p.add_argument(
        "--time-unit",
        choices=("s", "ms", "us"),
        default="s",
        help="unit of the time column (default s)",
    )
    p.add_argument(
        "--angle-unit",
        choices=("rad", "deg"),
        default="rad",
        help="unit of the angle columns (default rad; counts: --encoder-bits)",
    )
    add_force(p, also="implausible log units or a failed fit (then written anyway)")


def _experiment_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, metavar="LOG.csv", help="log file to write")
    add_params(p)
    p.add_argument("--duration", type=float, metavar="S", help="run length [s]")
    add_int(p, "--seed", "random seed (default 0)", lowest=0, default=0)
    add_json(p, "print one JSON object: what was written (the log itself is the CSV)")


def _frf_options(p: argparse.ArgumentParser) -> None:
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


def _backlash_options(p: argparse.ArgumentParser) -> None:
    _log_options(p, kt=False)
    p.add_argument(
        "--params",
        metavar="FILE",
        help="motor-side model J_M, D_M, K (and c_contact) with its [uncertainty], e.g. from"
        " 'identify frf --write-params': enables the unbiased contact estimate",
    )
    p.add_argument(
        "--method",
        choices=("contact", "angles", "integral"),
        help="headline estimate: backlash angle on the contact plateaus (default with"
        " --params), encoder angles at t1, t2 (default without, the paper's way) or the"
        " eq. (1) integral; all that can run are printed",
    )
    p.add_argument(
        "--cutoff-hz",
        type=float,
        metavar="HZ",
        help="smoothing cutoff of the contact estimate [Hz] (default: from the reversal period)",
    )


def _bench_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--frf", required=True, metavar="LOG", help="torque-excitation log")
    p.add_argument("--backlash", required=True, metavar="LOG", help="velocity-reversal log")
    p.add_argument(
        "--write-params",
        required=True,
        metavar="FILE.toml",
        help="parameter file to write ([plant] and [uncertainty]; read by design --params)",
    )
    _log_options(p, log=False)
    p.add_argument(
        "--period-s",
        type=float,
        metavar="S",
        help="period of a periodic excitation [s]: periodic averaging and the"
        " errors-in-variables fit (default Welch)",
    )
    p.add_argument(
        "--c-contact",
        type=float,
        default=0.0,
        metavar="C",
        help="contact damping of the gear [N m s/rad] (default 0: pure dead zone)",
    )


def _excitation_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--excitation",
        choices=("multisine", "chirp"),
        default="multisine",
        help="periodic excitation (default multisine)",
    )


COMMANDS = (
    Command(
        "identify",
        "identify the plant from a bench log",
        "twoinertia identify frf frf.csv --period-s 1 --write-params bench.toml",
        commands=(
            Command(
                "frf",
                "FRF and two-inertia fit (Figs. 4-5, Table I)",
                "twoinertia identify frf frf.csv --period-s 1 --plot frf.png"
                " --write-params bench.toml",
                run=run_identify_frf,
                options=(_frf_options,),
            ),
            Command(
                "backlash",
                "dead-zone half-width eps (contact estimate with a model; eq. (1), Fig. 6)",
                "twoinertia identify backlash bl.csv --params bench.toml --json",
                run=run_identify_backlash,
                options=(_backlash_options,),
            ),
            Command(
                "bench",
                "FRF fit and backlash in one go; writes the parameter file with uncertainties",
                "twoinertia identify bench --frf frf.csv --period-s 1 --backlash bl.csv"
                " --write-params bench.toml",
                run=run_identify_bench,
                options=(_bench_options,),
            ),
        ),
    ),
    Command(
        "experiment",
        "simulate an identification run on the bench",
        "twoinertia experiment frf --out frf.csv",
        commands=(
            Command(
                "frf",
                "torque excitation under a weak velocity loop (Figs. 4-5)",
                "twoinertia experiment frf --out frf.csv --excitation chirp --seed 2",
                run=run_experiment_frf,
                options=(_experiment_options, _excitation_option),
            ),
            Command(
                "backlash",
                "drive-side velocity reversals (Fig. 6)",
                "twoinertia experiment backlash --out bl.csv --duration 4",
                run=run_experiment_backlash,
                options=(_experiment_options,),
            ),
        ),
    ),
)
