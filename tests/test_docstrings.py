"""Every public function and method has a numpydoc docstring with a Parameters section.

"Public" is what a module lists in ``__all__`` (and the public methods of the
classes listed there). A callable that takes arguments must document them in a
``Parameters`` section (a class may list its fields under ``Attributes``); one
without arguments needs a docstring only.
The convention comes from numpydoc (and python-control's doc/develop.rst).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

import twoinertia

MODULES = sorted(
    m.name
    for m in pkgutil.walk_packages(twoinertia.__path__, prefix="twoinertia.")
    if not m.name.split(".")[-1].startswith("_")
)


def _callables(module_name: str):
    mod = importlib.import_module(module_name)
    for name in getattr(mod, "__all__", ()):
        obj = getattr(mod, name)
        fn = getattr(obj, "py_func", obj)  # numba dispatchers document their Python function
        if inspect.isclass(obj):
            yield f"{module_name}.{name}", obj
            for meth_name, meth in vars(obj).items():
                if meth_name.startswith("_") or not callable(meth):
                    continue
                if isinstance(meth, (staticmethod, classmethod)):
                    meth = meth.__func__
                yield f"{module_name}.{name}.{meth_name}", meth
        elif inspect.isfunction(fn):
            yield f"{module_name}.{name}", fn


def _takes_arguments(fn) -> bool:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return False
    return any(p for p in sig.parameters if p not in ("self", "cls"))


CASES = [(qual, obj) for m in MODULES for qual, obj in _callables(m)]


def test_the_public_api_is_not_empty() -> None:
    assert len(CASES) > 50


@pytest.mark.parametrize(("qual", "obj"), CASES, ids=[q for q, _ in CASES])
def test_public_callable_has_a_numpydoc_docstring(qual: str, obj) -> None:
    doc = inspect.getdoc(obj)
    assert doc, f"{qual} has no docstring"
    if inspect.isclass(obj):
        init = obj.__dict__.get("__init__")
        fields = getattr(obj, "__dataclass_fields__", {})
        has_args = bool([f for f in fields.values() if f.init]) or (
            init is not None and _takes_arguments(init)
        )
    else:
        has_args = _takes_arguments(obj)
    if not has_args:
        return
    if inspect.isclass(obj):  # a result type may list its fields as Attributes instead
        assert "Parameters\n----------" in doc or "Attributes\n----------" in doc, (
            f"{qual} documents neither Parameters nor Attributes"
        )
    else:
        assert "Parameters\n----------" in doc, f"{qual} documents no Parameters section"
