"""Robustness maps: the built-in sweeps and the summary page of any sweep.

Built-in specs (`BUILTIN`, TOML files shipped in ``twoinertia/sweep/specs``;
``twoinertia sweep --list``):

* ``ksig_vs_eps`` -- the sigmoid model on the bench over the true eps
  (0-12 mrad) and K_sig (0.005-0.06): RMS error and peak motor torque at the
  reversals, with the Section VI rule's K_sig (`twoinertia.compensation.tune_K_sig`)
  drawn on it and, per eps, the K_sig of least RMS error;
* ``mismatch`` -- Monte Carlo (Latin hypercube) over J_L +-50 %, K +-30 %,
  D_M, D_L +-50 %, eps +-50 % with the default design: fraction not ``ok``
  (unstable), the distribution of the RMS error;
* ``design_grid`` -- torque-PI pole x LDOB cutoff: sensitivity peaks and the
  step overshoot, with the region where every loop has ``Ms <= 2``.

`write_summary` writes ``DIR/_summary.html`` (one self-contained page: the
headline numbers, heatmaps with contours of a grid over the ``[map]`` axes,
or scatter plots and histograms of random samples; figures drawn on
matplotlib ``Figure`` objects with the Agg canvas, embedded as PNG) and
``DIR/_summary.json`` (the headline numbers). Cells of runs that are not
``ok`` are left blank in the maps.
"""

from __future__ import annotations

import base64
import html
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from twoinertia._files import atomic_write
from twoinertia.errors import ParameterError
from twoinertia.sweep.spec import SweepSpec
from twoinertia.sweep.store import SweepStore

__all__ = ["BUILTIN", "builtin_path", "headlines", "list_builtin", "write_summary"]

BUILTIN = ("ksig_vs_eps", "mismatch", "design_grid")
"""The shipped specs, by name."""
_MS = ("Ms_velocity", "Ms_jtc", "Ms_ltc")


def _criteria() -> Any:
    from twoinertia.design import DesignCriteria

    return DesignCriteria()


def builtin_path(name: str) -> Path:
    """The TOML file of the built-in spec ``name``.

    Parameters
    ----------
    name : str
        One of `BUILTIN`.
    """
    if name not in BUILTIN:
        raise ParameterError(f"no built-in sweep {name!r}; built-in: {', '.join(BUILTIN)}")
    return Path(str(resources.files("twoinertia.sweep") / "specs" / f"{name}.toml"))


def list_builtin() -> list[dict[str, Any]]:
    """Name, scenario, sampling, number of runs and description of each built-in spec."""
    from twoinertia.sweep.spec import load_spec

    out = []
    for name in BUILTIN:
        spec = load_spec(name)
        n = spec.n if spec.n is not None else math.prod(a.points or 0 for a in spec.axes)
        out.append(
            {
                "name": name,
                "scenario": spec.scenario,
                "sampling": spec.sampling,
                "runs": n,
                "parameters": [a.name for a in spec.axes],
                "description": spec.description,
                "path": str(builtin_path(name)),
            }
        )
    return out


# --------------------------------------------------------------------------- numbers


def _ok(df: Any) -> Any:
    return df[df["status"] == "ok"]


def _stats(values: np.ndarray) -> dict[str, float]:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return {"min": math.nan, "p05": math.nan, "median": math.nan, "p95": math.nan}
    p05, med, p95 = np.percentile(v, [5, 50, 95])
    return {"min": float(v.min()), "p05": p05, "median": med, "p95": p95, "max": float(v.max())}


def _ksig_rule(spec: SweepSpec, df: Any) -> dict[str, Any]:
    """Per eps: the K_sig of least RMS error against the Section VI rule's."""
    from twoinertia.compensation import tune_K_sig
    from twoinertia.sweep.scenarios import SCENARIOS

    x, y = spec.map.get("x", "eps"), spec.map.get("y", "K_sig")
    a = spec.settings.get("a", SCENARIOS[spec.scenario].default("a"))
    ok = _ok(df)
    rows = []
    for eps, group in ok.groupby(x):
        best = group.loc[group["rms_error_Nm"].idxmin()]
        rule = tune_K_sig(eps, a) if eps > 0 else math.nan
        near = group.iloc[(np.abs(group[y] - rule)).argsort()[:1]] if eps > 0 else None
        rows.append(
            {
                "eps_mrad": 1e3 * float(eps),
                "K_sig_best": float(best[y]),
                "rms_best_Nm": float(best["rms_error_Nm"]),
                "peak_at_reversal_best_Nm": float(best["peak_motor_torque_at_reversal_Nm"]),
                "K_sig_rule": rule,
                "rms_at_rule_Nm": math.nan if near is None else float(near["rms_error_Nm"].iloc[0]),
                "peak_at_reversal_at_rule_Nm": (
                    math.nan
                    if near is None
                    else float(near["peak_motor_torque_at_reversal_Nm"].iloc[0])
                ),
            }
        )
    return {"a": a, "per_eps": rows}


def _meets(data: Any) -> Any:
    """``Ms_max`` (the largest sensitivity peak) and whether each run meets the design criteria."""
    c = _criteria()
    data = data.copy()
    data["Ms_max"] = data[list(_MS)].max(axis=1)
    data["meets_criteria"] = (
        (data["Ms_max"] <= c.max_Ms)
        & (data["overshoot_pct"] <= c.max_overshoot_pct)
        & (data["overshoot_ideal_pct"] <= c.max_overshoot_pct)
    )
    return data


def _ms_region(spec: SweepSpec, df: Any) -> dict[str, Any]:
    """Where every loop has Ms <= max_Ms, where all criteria hold, and the fastest step there."""
    c = _criteria()
    ok = _meets(_ok(df))
    inside = ok[ok["Ms_max"] <= c.max_Ms]
    meets = ok[ok["meets_criteria"]]
    x, y = spec.map.get("x"), spec.map.get("y")
    out: dict[str, Any] = {
        "max_Ms": c.max_Ms,
        "max_overshoot_pct": c.max_overshoot_pct,
        "fraction_Ms_inside": len(inside) / max(len(df), 1),
        "fraction_meeting_criteria": len(meets) / max(len(df), 1),
        "unstable": int((df["status"] == "unstable").sum()),
    }
    if len(inside) and x and y:
        out["largest_x_with_Ms_inside"] = float(inside[x].max())
    if len(meets) and x and y:
        best = meets.loc[meets["settling_time_s"].idxmin()]
        keys = (x, y, "settling_time_s", "overshoot_pct", "overshoot_ideal_pct", "Ms_max")
        out["fastest_settling_meeting_criteria"] = {k: float(best[k]) for k in keys}
    return out


def headlines(spec: SweepSpec, df: Any) -> dict[str, Any]:
    """The summary's numbers: status counts, metric statistics and the overlay's findings.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    df : pandas.DataFrame
        Its results (`twoinertia.sweep.store.SweepStore.read`).

    Returns
    -------
    dict
        ``runs``, ``status`` (counts), ``fraction_not_ok``, ``metrics`` (per metric
        min/p05/median/p95/max over ``ok`` runs), ``worst`` (the run of the
        largest first metric), and ``ksig_rule`` or ``ms_region`` for those overlays.
    """
    counts = {str(k): int(v) for k, v in df["status"].value_counts().items()}
    ok = _ok(df)
    out: dict[str, Any] = {
        "runs": len(df),
        "status": counts,
        "fraction_not_ok": 1.0 - counts.get("ok", 0) / max(len(df), 1),
        "metrics": {m: _stats(ok[m].to_numpy(dtype=float)) for m in spec.metrics},
    }
    first = spec.metrics[0]
    if len(ok) and ok[first].notna().any():
        worst = ok.loc[ok[first].idxmax()]
        out["worst"] = {k: _plain(worst[k]) for k in ("run", *(a.name for a in spec.axes), first)}
    overlay = spec.map.get("overlay", "none")
    if overlay == "ksig_rule":
        out["ksig_rule"] = _ksig_rule(spec, df)
    elif overlay == "ms_region":
        out["ms_region"] = _ms_region(spec, df)
    return out


def _plain(v: Any) -> Any:
    return v.item() if hasattr(v, "item") else v


# --------------------------------------------------------------------------- figures


def _png(fig: Any) -> str:
    from twoinertia.plots.style import png_bytes

    return base64.b64encode(png_bytes(fig)).decode("ascii")


def _grid_figures(spec: SweepSpec, df: Any, x: str, y: str) -> list[tuple[str, str]]:
    from twoinertia.plots.style import Margins, subplots

    axes = {a.name: a for a in spec.axes}
    data = _meets(df) if spec.map.get("overlay") == "ms_region" else df.copy()
    metrics = list(spec.metrics) + (["Ms_max"] if "Ms_max" in data else [])
    data.loc[data["status"] != "ok", metrics] = np.nan
    xs = np.sort(data[x].unique())
    ys = np.sort(data[y].unique())
    out = []
    for m in metrics:
        # Mean over the other swept parameters, if any.
        Z = data.groupby([y, x])[m].mean().unstack().reindex(index=ys, columns=xs).to_numpy()
        fig, ax = subplots(None, (1, 1), (6.4, 4.6), margins=Margins(left=0.9, right=1.2))
        a = ax[0, 0]
        mesh = a.pcolormesh(xs, ys, Z, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=a, label=m)
        if np.isfinite(Z).sum() > 3 and np.nanmax(Z) > np.nanmin(Z):
            cs = a.contour(xs, ys, Z, levels=6, colors="w", linewidths=0.6)
            a.clabel(cs, fontsize=7, fmt="%.3g")
        _overlay(spec, a, data, x, y, xs, ys, m)
        _style_axes(a, axes, x, y)
        a.set_title(f"{spec.name}: {m}", fontsize=9)
        out.append((m, _png(fig)))
    return out


def _overlay(
    spec: SweepSpec,
    ax: Any,
    data: Any,
    x: str,
    y: str,
    xs: Any,
    ys: Any,
    m: str,
    least: bool = True,
) -> None:
    """Draw the spec's ``[map] overlay`` (``least``: the K_sig of least error per eps too)."""
    overlay = spec.map.get("overlay", "none")
    if overlay == "ksig_rule":
        from twoinertia.compensation import tune_K_sig
        from twoinertia.sweep.scenarios import SCENARIOS

        a = spec.settings.get("a", SCENARIOS[spec.scenario].default("a"))
        e = np.linspace(max(xs[0], 1e-6), xs[-1], 100)
        rule = np.array([tune_K_sig(v, a) for v in e])
        keep = (rule >= ys[0]) & (rule <= ys[-1])
        ax.plot(e[keep], rule[keep], "r-", lw=1.5, label="Section VI rule")
        ok = data[data["rms_error_Nm"].notna()]
        if least and len(ok):
            best = ok.loc[ok.groupby(x)["rms_error_Nm"].idxmin()]
            ax.plot(best[x], best[y], "wo", ms=3.5, mec="k", mew=0.5, label="least RMS error")
        ax.legend(loc="upper left", fontsize=7)
    elif overlay == "ms_region":
        c = _criteria()

        def grid(col: str) -> np.ndarray:
            g = data.groupby([y, x])[col].mean().unstack().reindex(index=ys, columns=xs)
            return np.asarray(g.to_numpy(dtype=float))

        ms, meets = grid("Ms_max"), grid("meets_criteria")
        if np.isfinite(ms).any() and np.nanmin(ms) <= c.max_Ms <= np.nanmax(ms):
            ax.contour(xs, ys, ms, levels=[c.max_Ms], colors="r", linewidths=1.6)
        if np.nansum(meets) > 0:
            ax.contourf(xs, ys, meets, levels=[0.5, 1.5], colors="none", hatches=["//"])
        from twoinertia.sweep.scenarios import SCENARIOS

        scen = SCENARIOS[spec.scenario]
        ax.plot(scen.default(x), scen.default(y), "r*", ms=11, mec="w", label="default design")
        ax.legend(loc="upper left", fontsize=7)
        ax.set_title(
            f"{m}: red Ms = {c.max_Ms:g}; hatched: all criteria met "
            f"(Ms <= {c.max_Ms:g}, overshoot <= {c.max_overshoot_pct:g} %)",
            fontsize=8,
        )


def _scatter_figures(spec: SweepSpec, df: Any, x: str, y: str) -> list[tuple[str, str]]:
    from twoinertia.plots.style import Margins, subplots

    ok = _ok(df)
    bad = df[df["status"] != "ok"]
    out = []
    for m in spec.metrics:
        fig, ax = subplots(None, (1, 2), (10.0, 4.2), margins=Margins(right=1.0, wgap=1.4))
        sc = ax[0, 0].scatter(ok[x], ok[y], c=ok[m], s=6, cmap="viridis")
        if len(bad):
            ax[0, 0].scatter(bad[x], bad[y], marker="x", c="r", s=14, label="not ok")
            ax[0, 0].legend(fontsize=7)
        fig.colorbar(sc, ax=ax[0, 0], label=m)
        if spec.map.get("overlay") == "ksig_rule":  # the rule is a line: drawn here too
            xs, ys = np.sort(df[x].unique()), np.sort(df[y].unique())
            _overlay(spec, ax[0, 0], ok, x, y, xs, ys, m, least=False)
        _style_axes(ax[0, 0], {a.name: a for a in spec.axes}, x, y)
        values = ok[m].to_numpy(dtype=float)
        values = values[np.isfinite(values)]
        ax[0, 1].hist(values, bins=40, color="tab:blue")
        ax[0, 1].set_xlabel(m)
        ax[0, 1].set_ylabel("runs")
        ax[0, 0].set_title(f"{spec.name}: {m}", fontsize=9)
        out.append((m, _png(fig)))
    return out


def _extent(axis: Any) -> float:
    """Largest magnitude an axis of numbers spans (its values, or its range)."""
    ends = axis.values if axis.values is not None else (axis.low, axis.high)
    return max(abs(float(v)) for v in ends)


def _style_axes(ax: Any, axes: dict[str, Any], x: str, y: str) -> None:
    """Scales, ticks and labels of a map's axes.

    Log axes at 1-2-5 with plain labels; small angles (a linear axis in rad
    below 0.1 rad, e.g. eps) in mrad; other linear axes in SI values with
    scientific labels.
    """
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, ScalarFormatter

    from twoinertia.sweep.scenarios import KNOBS

    for name, which, axis in ((x, "x", ax.xaxis), (y, "y", ax.yaxis)):
        unit = KNOBS[name].unit
        spec_axis = axes[name]
        if spec_axis.scale == "log":
            (ax.set_xscale if which == "x" else ax.set_yscale)("log")
            axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(ScalarFormatter())
            axis.set_minor_formatter(NullFormatter())
        elif unit == "rad" and _extent(spec_axis) < 0.1:
            axis.set_major_formatter(FuncFormatter(lambda v, _: f"{1e3 * v:g}"))
            unit = "mrad"
        else:
            ax.ticklabel_format(axis=which, style="sci", scilimits=(-2, 3))
        shown = unit and not name.endswith(("_Hz", "_Nm", "_s"))
        axis.set_label_text(f"{name} [{unit}]" if shown else name)


# --------------------------------------------------------------------------- page

_CSS = (
    "body{font-family:system-ui,sans-serif;margin:2em auto;max-width:70em;padding:0 1em;"
    "color:#222}table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #ccc;"
    "padding:0.2em 0.5em;text-align:right}th{background:#f3f3f3}img{max-width:100%}"
    ".mono{font-family:monospace}"
)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "NaN" if math.isnan(v) else f"{v:.4g}"
    return html.escape(str(v))


def _table(rows: list[dict[str, Any]]) -> str:
    if not rows:
        return "<p>none</p>"
    head = "".join(f"<th>{html.escape(k)}</th>" for k in rows[0])
    body = "".join(
        "<tr>" + "".join(f"<td>{_fmt(v)}</td>" for v in r.values()) + "</tr>" for r in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _strict(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): _strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_strict(v) for v in obj]
    return _plain(obj)


def write_summary(store: SweepStore, spec: SweepSpec, df: Any) -> Path:
    """Write ``_summary.html`` and ``_summary.json`` into the sweep's directory.

    Parameters
    ----------
    store : SweepStore
        The results directory.
    spec : SweepSpec
        The sweep.
    df : pandas.DataFrame
        Its results.

    Returns
    -------
    Path
        The HTML page.
    """
    nums = headlines(spec, df)
    names = [a.name for a in spec.axes]
    x = spec.map.get("x", names[0])
    y = spec.map.get("y", names[1] if len(names) > 1 else None)
    figures: list[tuple[str, str]] = []
    if y is not None and x != y and all(df[n].dtype.kind == "f" for n in (x, y)):
        # A grid thinned by --max-runs leaves holes: scatter it.
        full = df[x].nunique() * df[y].nunique() == len(df.drop_duplicates([x, y]))
        draw = _grid_figures if spec.sampling == "grid" and full else _scatter_figures
        figures = draw(spec, df, x, y)
    parts = [
        f"<h1>Sweep {html.escape(spec.name)}</h1>",
        f"<p>{html.escape(spec.description)}</p>",
        f"<p>scenario <b>{html.escape(spec.scenario)}</b>, {spec.sampling} sampling, "
        f"{nums['runs']} runs; status: "
        + ", ".join(f"{html.escape(k)} {v}" for k, v in nums["status"].items())
        + f" (fraction not ok {nums['fraction_not_ok']:.4g}).</p>",
        "<h2>Metrics over the ok runs</h2>",
        _table([{"metric": m, **s} for m, s in nums["metrics"].items()]),
    ]
    if "worst" in nums:
        parts += ["<h2>Worst run</h2>", _table([nums["worst"]])]
    if "ksig_rule" in nums:
        parts += [
            f"<h2>K_sig of least RMS error against the Section VI rule (a = "
            f"{nums['ksig_rule']['a']:g})</h2>",
            _table(nums["ksig_rule"]["per_eps"]),
        ]
    if "ms_region" in nums:
        r = nums["ms_region"]
        parts += [
            f"<h2>Region with every loop at Ms &le; {r['max_Ms']:g}</h2>",
            f"<p>{r['fraction_Ms_inside']:.3g} of the grid has Ms &le; {r['max_Ms']:g}; "
            f"{r['fraction_meeting_criteria']:.3g} also keeps the step overshoot (bench and "
            f"ideal) &le; {r['max_overshoot_pct']:g} %; {r['unstable']} unstable points. "
            "Fastest settling among those meeting every criterion:</p>",
        ]
        if "fastest_settling_meeting_criteria" in r:
            parts.append(_table([r["fastest_settling_meeting_criteria"]]))
    for m, png in figures:
        parts.append(f'<figure><img alt="{html.escape(m)}" src="data:image/png;base64,{png}">')
        parts.append(f"<figcaption>{html.escape(m)}; blank: runs not ok</figcaption></figure>")
    parts += [
        "<h2>Spec</h2>",
        f'<pre class="mono">{html.escape(json.dumps(_strict(spec.to_dict()), indent=1))}</pre>',
    ]
    page = (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>sweep {html.escape(spec.name)}</title><style>{_CSS}</style></head><body>\n"
        + "\n".join(parts)
        + "\n</body></html>\n"
    )
    atomic_write(store.out / "_summary.json", json.dumps(_strict(nums), indent=2))
    return atomic_write(store.out / "_summary.html", page)
