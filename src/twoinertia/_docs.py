"""Shared numpydoc fragments: a parameter documented once, substituted where it is used.

Sibling functions that take the same arguments (the reversal metrics' ``t, y, ref``,
the CLI's output options, ...) document them in one fragment, as scipy's ``doccer`` and
pandas' ``@doc`` do, so a unit or a meaning is changed in one place. A docstring names a
fragment on a line of its own, ``{{name}}``; `fill_doc` replaces that line by the
fragment, indented like the placeholder. An unknown name fails at import, never
silently in the rendered help.
"""

from __future__ import annotations

import re
import textwrap
from collections.abc import Callable, Mapping
from typing import TypeVar

__all__ = ["fill_doc"]

_T = TypeVar("_T")
_PLACEHOLDER = re.compile(r"^([ \t]*)\{\{(\w+)\}\}[ \t]*$", re.MULTILINE)


def fill_doc(fragments: Mapping[str, str]) -> Callable[[_T], _T]:
    """Decorator substituting ``{{name}}`` lines of a docstring by ``fragments[name]``.

    Parameters
    ----------
    fragments : mapping of str to str
        Fragment texts (numpydoc lines) by name; their common indentation and
        leading and trailing blank lines are removed.

    Returns
    -------
    callable
        The decorator; it returns the decorated object itself with its ``__doc__``
        filled in.

    Raises
    ------
    KeyError
        When a placeholder names a fragment that `fragments` does not hold.
    """

    def fill(obj: _T) -> _T:
        doc = obj.__doc__
        if doc:

            def indent(match: re.Match[str]) -> str:
                pad, name = match.group(1), match.group(2)
                if name not in fragments:
                    raise KeyError(
                        f"docstring of {getattr(obj, '__qualname__', obj)!r} names the "
                        f"unknown fragment {{{{{name}}}}}"
                    )
                text = textwrap.dedent(fragments[name]).strip("\n")
                return "\n".join(pad + line if line else "" for line in text.splitlines())

            obj.__doc__ = _PLACEHOLDER.sub(indent, doc)
        return obj

    return fill
