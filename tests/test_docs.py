"""`twoinertia._docs.fill_doc`: the reference values are the docstrings written out in full here."""

import pytest

from twoinertia._docs import fill_doc

FRAGMENTS = {"t_y": "t : array_like\n    Times [s].\ny : array_like\n    Response [N m]."}


def test_placeholder_line_is_replaced_with_its_indentation() -> None:
    @fill_doc(FRAGMENTS)
    def f() -> None:
        """Summary.

        Parameters
        ----------
        {{t_y}}
        k : int
            Count.
        """

    assert f.__doc__ == (
        "Summary.\n\n        Parameters\n        ----------\n"
        "        t : array_like\n            Times [s].\n"
        "        y : array_like\n            Response [N m].\n"
        "        k : int\n            Count.\n        "
    )


def test_braces_elsewhere_are_left_alone() -> None:
    @fill_doc(FRAGMENTS)
    def f() -> None:
        """A set {x} and ``{{t_y}}`` inline stay as written."""

    assert f.__doc__ == "A set {x} and ``{{t_y}}`` inline stay as written."


def test_unknown_fragment_fails_at_decoration() -> None:
    with pytest.raises(KeyError, match="unknown fragment"):

        @fill_doc(FRAGMENTS)
        def f() -> None:
            """Summary.

            {{nope}}
            """


def test_a_two_line_fragment_keeps_its_description_indented() -> None:
    # inspect.cleandoc would dedent the second line on its own (it treats the first
    # line apart); the rendered entry must read as numpydoc writes it.
    @fill_doc({"path": "\n    path : str\n        Output file.\n"})
    def f() -> None:
        """Summary.

        {{path}}
        """

    assert f.__doc__ == "Summary.\n\n        path : str\n            Output file.\n        "
