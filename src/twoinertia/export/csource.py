"""C source text: exact double literals, array initialisers, the templates, writing sources.

Numbers are written with `repr`, Python's shortest string that reads back as
the same double (the round trip `%.17g` also guarantees, in fewer digits);
a C compiler rounds decimal literals correctly, so the compiled constant is
bit for bit the Python value. The generated sources are `string.Template`
files in ``templates/`` (``$name`` placeholders; C itself never uses ``$``):
plain C with a few substitutions, readable as they stand, so no template
engine is needed.
"""

from __future__ import annotations

import math
import os
import string
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from twoinertia._files import atomic_write
from twoinertia.errors import ParameterError

__all__ = ["c_double", "c_array", "render", "template_text", "write_sources"]

_WIDTH = 96  # wrap array rows at this many columns


def c_double(x: float, *, allow_infinite: bool = False) -> str:
    """The C99 literal of the double ``x`` that reads back bit for bit.

    Parameters
    ----------
    x : float
        A finite number (or, with ``allow_infinite``, +-inf).
    allow_infinite : bool
        Write +-inf as ``HUGE_VAL`` / ``-HUGE_VAL`` (C99 ``<math.h>``: the
        double infinity under IEEE arithmetic), e.g. an absent limit. NaN is
        always refused.

    Returns
    -------
    str
        E.g. ``"0.5"``, ``"-1e-05"``, ``"-0.0"`` (always with a ``.`` or an exponent).
    """
    v = float(x)
    if allow_infinite and math.isinf(v):
        return "HUGE_VAL" if v > 0.0 else "-HUGE_VAL"
    if not math.isfinite(v):
        raise ParameterError(f"cannot write {v!r} as a C constant: the tables must be finite")
    return repr(v)


def c_array(values: Any, labels: Sequence[str] | None = None, indent: int = 1) -> str:
    """Brace initialiser of a (nested) numeric array, innermost rows wrapped.

    Parameters
    ----------
    values : array_like
        Floats (written with `c_double`) or integers (dtype kind ``i``/``u``/``b``).
    labels : sequence of str, optional
        A comment for each entry of the first axis (e.g. the mode names).
    indent : int
        Indentation level (4 spaces each) of the opening brace's contents.

    Returns
    -------
    str
        ``{...}`` spanning one or more lines.
    """
    arr = np.asarray(values)
    if labels is not None and len(labels) != arr.shape[0]:
        raise ValueError(f"{len(labels)} labels for an axis of length {arr.shape[0]}")
    pad = "    " * indent
    if arr.ndim == 1:
        if arr.dtype.kind in "iub":
            items = [str(int(v)) for v in arr]
        else:
            items = [c_double(v) for v in arr]
        lines, line = [], ""
        for item in items:
            piece = item if not line else f"{line}, {item}"
            if line and len(pad) + len(piece) > _WIDTH:
                lines.append(line + ",")
                line = item
            else:
                line = piece
        lines.append(line)
        if len(lines) == 1:
            return "{" + lines[0] + "}"
        return "{\n" + "\n".join(pad + ln for ln in lines) + "\n" + "    " * (indent - 1) + "}"
    parts = []
    for i, sub in enumerate(arr):
        comment = f"{pad}/* {labels[i]} */\n" if labels is not None else ""
        parts.append(comment + pad + c_array(sub, None, indent + 1))
    return "{\n" + ",\n".join(parts) + "\n" + "    " * (indent - 1) + "}"


def template_text(name: str) -> str:
    """The text of a template shipped in ``twoinertia/export/templates``.

    Parameters
    ----------
    name : str
        File name of the template.

    Returns
    -------
    str
    """
    return resources.files("twoinertia.export").joinpath("templates", name).read_text("utf-8")


def render(name: str, **values: object) -> str:
    """Fill the template ``name`` (every ``$placeholder`` must be given: no leftovers).

    Parameters
    ----------
    name : str
        Template file name in ``twoinertia/export/templates``.
    **values
        Placeholder -> text (converted with `str`).

    Returns
    -------
    str
        The source text.
    """
    return string.Template(template_text(name)).substitute(values)


def write_sources(sources: Mapping[str, str], out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write ``sources`` (file name -> text) into ``out_dir``, each file atomically.

    Parameters
    ----------
    sources : mapping
        File name -> text.
    out_dir : str or PathLike
        Directory, created if missing (with its parents).

    Returns
    -------
    list of Path
        The written files.
    """
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        return [atomic_write(out / name, text) for name, text in sources.items()]
    except OSError as exc:
        raise ParameterError(
            f"cannot write the C sources to {out}: {exc.strerror or exc}; choose a writable --out"
        ) from None
