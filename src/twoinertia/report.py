"""The self-contained HTML report of ``twoinertia reproduce`` and its JSON metrics file.

:func:`render_html` writes one HTML page that needs nothing else: figures are
embedded as ``data:image/png;base64`` URIs, styling is an inline ``<style>``, and
there is no script and no external link. All text from the caller is escaped with
:func:`html.escape`. :func:`write_metrics_json` writes the machine-readable twin.

Both write atomically (`twoinertia._files.atomic_write`): the content goes to a
temporary file in the destination directory, which then replaces the destination
with :func:`os.replace`, so a reader never sees a half-written file.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from twoinertia._files import atomic_write
from twoinertia.params import ParameterError

__all__ = ["render_html", "write_metrics_json", "to_jsonable"]

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_GROUP_RE = re.compile(r"^(fig\d+)_")
_CLAIM_KEYS = ("id", "figure", "statement", "passed", "evidence", "margin")
_DISCREPANCY_KEYS = ("topic", "paper", "ours", "comment")
_MAX_COLUMNS = 16  # a figure's metrics table with more columns is shown transposed

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2em auto;
       max-width: 75em; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { border-bottom: 2px solid #444; padding-bottom: .2em; }
h2 { margin-top: 2em; border-bottom: 1px solid #aaa; }
table { border-collapse: collapse; margin: .5em 0 1.5em; font-size: .92em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
td.num { text-align: right; font-variant-numeric: tabular-nums; font-family: monospace; }
.badge { display: inline-block; min-width: 3.5em; text-align: center; font-weight: bold;
         border-radius: .3em; padding: .1em .4em; color: #fff; }
.pass { background: #1a7f37; }
.fail { background: #c62828; }
.summary { font-size: 1.1em; font-weight: bold; }
.standin { font-weight: bold; }
.standin.fails { color: #1a7f37; }
.standin.passes { color: #c62828; }
td ul { margin: 0; padding-left: 1.1em; }
figure { margin: 1.5em 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-style: italic; margin-top: .3em; }
code, .mono { font-family: monospace; }
"""


# --- JSON ------------------------------------------------------------------------------


def to_jsonable(obj: Any) -> Any:
    """Convert ``obj`` to plain JSON types, replacing non-finite floats by ``None``.

    Mappings become dicts with ``str`` keys, sequences and numpy arrays become lists,
    numpy scalars become Python scalars, :class:`pathlib.Path` becomes ``str``. A float
    that is NaN or infinite becomes ``None`` (JSON ``null``), because JSON has no NaN
    or infinity and Python's ``json`` would otherwise write the invalid tokens ``NaN``
    and ``Infinity``. Any other type raises ``TypeError``.

    Parameters
    ----------
    obj : object
        Nested mappings, sequences, numpy arrays and scalars, paths, numbers, strings.
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()] if obj.ndim else to_jsonable(obj.item())
    if isinstance(obj, Mapping):
        return {str(to_jsonable(k)): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    raise TypeError(f"cannot convert {type(obj).__name__} {obj!r} to JSON")


def write_metrics_json(path: str | os.PathLike[str], payload: Any) -> None:
    """Write ``payload`` as strict JSON (UTF-8, indented, keys in insertion order), atomically.

    Parameters
    ----------
    path : str or PathLike
        Destination file; its directory must exist.
    payload : object
        Nested dicts/lists of numbers, strings, numpy scalars and arrays.

    Notes
    -----
    Values are converted by :func:`to_jsonable`: NaN and +-inf are written as
    ``null`` (so a metric that is undefined, e.g. a settling time of a response that
    never settles, reads back as ``None``), numpy types as their Python equivalents.
    The output is valid for any strict JSON parser.
    """
    text = json.dumps(to_jsonable(payload), indent=2, allow_nan=False, ensure_ascii=False)
    atomic_write(path, text + "\n")


# --- HTML ------------------------------------------------------------------------------


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _fmt(v: Any) -> str:
    """Format a table value: 4 significant digits for floats, NaN/inf spelled out."""
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "NaN"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return f"{f:.4g}"
    return str(v)


def _num_td(v: Any) -> str:
    is_num = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
    cls = ' class="num"' if is_num else ""
    return f"<td{cls}>{_e(_fmt(v))}</td>"


def _value_unit(v: Any) -> tuple[Any, str]:
    """Split a parameter entry into (value, unit); see :func:`render_html`."""
    if isinstance(v, Mapping):
        return v.get("value", ""), str(v.get("unit", ""))
    if isinstance(v, (tuple, list)) and len(v) == 2:
        return v[0], str(v[1])
    return v, ""


def _kv_table(rows: Mapping[str, Any], empty: str) -> str:
    if not rows:
        return f"<p>{_e(empty)}</p>"
    out = ["<table><thead><tr><th>name</th><th>value</th><th>unit</th></tr></thead><tbody>"]
    for name, entry in rows.items():
        value, unit = _value_unit(entry)
        out.append(f'<tr><td class="mono">{_e(name)}</td>{_num_td(value)}<td>{_e(unit)}</td></tr>')
    out.append("</tbody></table>")
    return "\n".join(out)


def _group_cases(cases: Mapping[str, Mapping[str, Any]]) -> dict[str, list[str]]:
    groups: dict[str, list[str]] = {}
    for key in cases:
        m = _GROUP_RE.match(key)
        groups.setdefault(m.group(1) if m else "other", []).append(key)

    # fig8 before fig10: sort by figure number, "other" last.
    def order(g: str) -> tuple[int, int]:
        return (1, 0) if g == "other" else (0, int(g[3:]))

    return {g: groups[g] for g in sorted(groups, key=order)}


def _cell(case: Mapping[str, Any], metric: str) -> str:
    return _num_td(case[metric]) if metric in case else "<td></td>"


def _grid(
    corner: str,
    rows: Sequence[str],
    columns: Sequence[str],
    cell: Callable[[str, str], str],
    column_class: str,
) -> str:
    """A table: a header row of ``columns``, then per row its name and ``cell(row, column)``."""
    cls = f' class="{column_class}"' if column_class else ""
    head = "".join(f"<th{cls}>{_e(c)}</th>" for c in columns)
    body = "".join(
        f'<tr><td class="mono">{_e(r)}</td>' + "".join(cell(r, c) for c in columns) + "</tr>"
        for r in rows
    )
    head = f"<thead><tr><th>{_e(corner)}</th>{head}</tr></thead>"
    return f"<table>{head}<tbody>{body}</tbody></table>"


def _cases_html(cases: Mapping[str, Mapping[str, Any]]) -> str:
    if not cases:
        return "<p>No cases.</p>"
    out = []
    for group, keys in _group_cases(cases).items():
        columns: list[str] = []
        for k in keys:
            if not isinstance(cases[k], Mapping):
                raise ParameterError(f"cases[{k!r}] must be a dict of metric name -> value")
            columns.extend(c for c in cases[k] if c not in columns)
        title = f"Fig. {group[3:]}" if group != "other" else "Other cases"
        out.append(f'<h3 id="metrics-{_e(group)}">{_e(title)}</h3>')
        if len(columns) > _MAX_COLUMNS:  # too wide for a page: one row per metric
            out.append(_grid("metric", columns, keys, lambda c, k: _cell(cases[k], c), "mono"))
        else:
            out.append(_grid("case", keys, columns, lambda k, c: _cell(cases[k], c), ""))
    return "\n".join(out)


def _require(kind: str, i: int, item: Any, keys: Sequence[str]) -> None:
    if not isinstance(item, Mapping):
        raise ParameterError(f"{kind}[{i}] must be a dict, got {type(item).__name__}")
    missing = [k for k in keys if k not in item]
    if missing:
        raise ParameterError(f"{kind}[{i}] lacks the key(s) {', '.join(missing)}")


def _stand_ins_html(i: int, stand_ins: Any) -> tuple[str, int]:
    """The stand-in cell of claim ``i`` and how many of its stand-ins pass (none should)."""
    if not isinstance(stand_ins, Sequence) or isinstance(stand_ins, str):
        raise ParameterError(f"claims[{i}]['stand_ins'] must be a list, got {stand_ins!r}")
    items, n_pass = [], 0
    for j, s in enumerate(stand_ins):
        _require(f"claims[{i}]['stand_ins']", j, s, ("what", "passed", "evidence"))
        passed = bool(s["passed"])
        n_pass += passed
        verdict = (
            '<span class="standin passes">PASSES</span> (the claim cannot tell it from nothing)'
            if passed
            else '<span class="standin fails">fails</span>'
        )
        items.append(f'<li title="{_e(s["evidence"])}">{verdict} {_e(s["what"])}</li>')
    return (f"<ul>{''.join(items)}</ul>" if items else "none"), n_pass


def _claims_html(claims: Sequence[Mapping[str, Any]], figure_ids: set[str]) -> str:
    if not claims:
        return "<p>No claims checked.</p>"
    for i, c in enumerate(claims):
        _require("claims", i, c, _CLAIM_KEYS)
        if not isinstance(c["passed"], (bool, np.bool_)):
            raise ParameterError(f"claims[{i}]['passed'] must be a bool, got {c['passed']!r}")
    n_pass = sum(bool(c["passed"]) for c in claims)
    rows, toothless = [], 0
    for i, c in enumerate(claims):
        ok = bool(c["passed"])
        badge = (
            '<span class="badge pass">PASS</span>' if ok else '<span class="badge fail">FAIL</span>'
        )
        fig = str(c["figure"])
        fig_html = f'<a href="#{_e(fig)}">{_e(fig)}</a>' if fig in figure_ids else _e(fig)
        stand_ins, n_stand_in_pass = _stand_ins_html(i, c.get("stand_ins", ()))
        toothless += n_stand_in_pass > 0
        rows.append(
            f'<tr class="claim {"pass" if ok else "fail"}-row"><td>{badge}</td>'
            f'<td class="mono">{_e(c["id"])}</td><td>{fig_html}</td><td>{_e(c["statement"])}</td>'
            f'<td class="mono">{_e(c["evidence"])}</td><td class="mono">{_e(c["margin"])}</td>'
            f"<td>{stand_ins}</td></tr>"
        )
    teeth = (
        "every stand-in fails its claim"
        if not toothless
        else f"{toothless} claim(s) also pass with a stand-in"
    )
    return "\n".join(
        [
            f'<p class="summary" id="claims-summary">{n_pass} of {len(claims)} claims pass; '
            f"{teeth}.</p>",
            "<p>A stand-in replaces what a claim credits by something trivial (the estimate "
            "by the reference, the LDOB feedback off, no compensation, the other "
            "compensation), computed by a run; a claim that passes with its stand-in proves "
            "nothing. The stand-ins' numbers are in metrics.json (hover for them).</p>",
            "<table><thead><tr><th>result</th><th>id</th><th>figure</th><th>claim</th>"
            "<th>evidence</th><th>margin</th><th>stand-ins (each must fail)</th></tr></thead>"
            "<tbody>",
            *rows,
            "</tbody></table>",
        ]
    )


def _discrepancies_html(discrepancies: Sequence[Mapping[str, Any]]) -> str:
    if not discrepancies:
        return "<p>None found.</p>"
    out = [
        "<table><thead><tr><th>topic</th><th>paper</th><th>ours</th><th>comment</th></tr>"
        "</thead><tbody>"
    ]
    for i, d in enumerate(discrepancies):
        _require("discrepancies", i, d, _DISCREPANCY_KEYS)
        out.append("<tr>" + "".join(f"<td>{_e(d[k])}</td>" for k in _DISCREPANCY_KEYS) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def _figure_html(i: int, fig: Any) -> str:
    if not (isinstance(fig, (tuple, list)) and len(fig) == 3):
        raise ParameterError(f"figures[{i}] must be (caption, png_path, figure_id), got {fig!r}")
    caption, png_path, fig_id = fig
    p = Path(png_path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ParameterError(f"figures[{i}] ({fig_id!r}): cannot read {p}: {exc}") from None
    if not data.startswith(_PNG_SIGNATURE):
        raise ParameterError(f"figures[{i}] ({fig_id!r}): {p} is not a PNG file")
    uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
    return (
        f'<figure id="{_e(fig_id)}"><img src="{uri}" alt="{_e(caption)}">'
        f"<figcaption><b>{_e(fig_id)}.</b> {_e(caption)}</figcaption></figure>"
    )


def _meta_value(v: Any) -> str:
    if isinstance(v, Mapping):
        if not v:
            return ""
        items = "".join(
            f'<li><span class="mono">{_e(k)}</span>: {_meta_value(x)}</li>' for k, x in v.items()
        )
        return f"<ul>{items}</ul>"
    return _e(_fmt(v))


def _meta_html(meta: Mapping[str, Any]) -> str:
    if not meta:
        return "<p>No run information.</p>"
    rows = "".join(f"<tr><th>{_e(k)}</th><td>{_meta_value(v)}</td></tr>" for k, v in meta.items())
    return f"<table><tbody>{rows}</tbody></table>"


def render_html(
    path: str | os.PathLike[str],
    *,
    title: str,
    params: Mapping[str, Any],
    design: Mapping[str, Any],
    cases: Mapping[str, Mapping[str, Any]],
    claims: Sequence[Mapping[str, Any]],
    figures: Sequence[tuple[str, str | os.PathLike[str], str]],
    discrepancies: Sequence[Mapping[str, Any]],
    meta: Mapping[str, Any],
) -> None:
    """Write the reproduction report as one self-contained HTML page, atomically.

    Parameters
    ----------
    path : str or PathLike
        Destination ``.html`` file; its directory must exist.
    title : str
        Page title and heading.
    params, design : dict
        Plant parameters and designed gains, one table each, in insertion order. Each
        value is a number or string, a ``(value, unit)`` pair, or a dict with keys
        ``value`` and ``unit``.
    cases : dict of str to dict of str to float
        Metrics per simulated or experimental case. Cases whose key starts with
        ``figNN_`` are grouped into one table per figure (ordered by NN); others go
        to a final "Other cases" table. Columns are the union of metric names in
        order of first appearance (a table of more than 16 columns is transposed:
        one row per metric); a missing metric is an empty cell, NaN is "NaN".
    claims : list of dict
        Checked claims of the paper, each with keys ``id``, ``figure`` (linked when it
        equals a figure id), ``statement``, ``passed`` (bool), ``evidence`` (text with
        the numbers) and ``margin`` (text), and optionally ``stand_ins``: a list of
        dicts with ``what``, ``passed`` (bool; a stand-in must fail) and ``evidence``.
        Shown with a PASS or FAIL badge.
    figures : list of (caption, png_path, figure_id)
        PNG files embedded as base64 data URIs; ``figure_id`` becomes the HTML id.
    discrepancies : list of dict
        Rendered under "Where the paper does not add up"; keys ``topic``, ``paper``,
        ``ours``, ``comment``.
    meta : dict
        Run information (e.g. ``version``, ``date``, ``runtime``, ``settings``); a dict
        value is rendered as a nested list.

    Raises
    ------
    ParameterError
        A malformed claim, discrepancy, figure entry or case, or a figure file that
        is missing or not a PNG. Nothing is written then.

    Notes
    -----
    Every piece of caller text is escaped with :func:`html.escape`. The page loads no
    external resource and contains no script.
    """
    figure_ids = set()
    fig_html = []
    for i, fig in enumerate(figures):
        fig_html.append(_figure_html(i, fig))
        figure_ids.add(str(fig[2]))
    claims_html = _claims_html(claims, figure_ids)
    sections = [
        ("claims", "Claims", claims_html),
        ("figures", "Figures", "\n".join(fig_html) or "<p>No figures.</p>"),
        ("metrics", "Metrics per figure", _cases_html(cases)),
        ("params", "Plant parameters", _kv_table(params, "No parameters.")),
        ("design", "Designed gains", _kv_table(design, "No gains.")),
        ("discrepancies", "Where the paper does not add up", _discrepancies_html(discrepancies)),
        ("meta", "Run", _meta_html(meta)),
    ]
    toc = "".join(f'<li><a href="#{sid}">{_e(name)}</a></li>' for sid, name, _ in sections)
    body = "\n".join(
        f'<section id="{sid}"><h2>{_e(name)}</h2>\n{content}\n</section>'
        for sid, name, content in sections
    )
    page = (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{_e(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        f"<h1>{_e(title)}</h1>\n<nav><ul>{toc}</ul></nav>\n{body}\n</body>\n</html>\n"
    )
    atomic_write(path, page)
