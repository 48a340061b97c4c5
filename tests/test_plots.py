"""The figures: each plot returns a Figure, draws into given axes, leaves pyplot alone,
and `save_png` draws a figure once and writes a valid PNG atomically.

The results are the cases' own (about 3 s for all of them once compiled).
"""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from conftest import run_python
from twoinertia.params import ParameterError
from twoinertia.plots import FIGURES, faults, paper, save_png
from twoinertia.scenarios import CASES, CaseResult

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def results() -> dict[str, CaseResult]:
    """The results of every case a figure shows (the cases run as the report runs them)."""
    return {name: CASES[name].run() for name in dict.fromkeys(n for f in FIGURES for n in f.cases)}


def _pyplot_state() -> tuple[str, list[int]]:
    import matplotlib
    import matplotlib.pyplot as plt

    return matplotlib.get_backend(), plt.get_fignums()


@pytest.mark.parametrize("spec", FIGURES, ids=[f.id for f in FIGURES])
def test_every_figure_is_a_new_agg_figure_and_pyplot_is_untouched(spec, results) -> None:
    before = _pyplot_state()
    fig = spec.draw(results)
    assert isinstance(fig, Figure)
    assert isinstance(fig.canvas, FigureCanvasAgg)
    assert fig.axes and all(ax.lines or ax.collections for ax in fig.axes)
    assert fig.get_layout_engine() is None  # fixed margins: no second layout draw
    assert _pyplot_state() == before


def test_plots_draw_into_the_given_axes(results) -> None:
    fig = Figure()
    axes = fig.subplots(2, 1)
    out = paper.plot_fig09(
        results["fig09_sine_nocomp"],
        results["fig09_sine_invdz"],
        results["fig09_sine_linear"],
        ax=axes,
    )
    assert out is fig
    assert len(fig.axes) == 2 and all(ax.lines for ax in axes)
    sub = Figure().subfigures(1, 2)[1]  # a panel of a larger figure
    ax = sub.subplots()
    assert paper.plot_fig11(results["fig11_step_bench"], ax=ax) is sub.figure
    assert ax.lines


def test_the_wrong_number_of_axes_is_a_clear_error(results) -> None:
    with pytest.raises(ParameterError, match="ax must be 2 matplotlib Axes"):
        paper.plot_fig09(
            results["fig09_sine_nocomp"],
            results["fig09_sine_invdz"],
            results["fig09_sine_linear"],
            ax=Figure().subplots(),
        )


def test_every_plot_function_takes_ax_and_returns_a_figure() -> None:
    names = [(m, n) for m in (paper, faults) for n in m.__all__ if n.startswith("plot_")]
    assert len(names) == len(FIGURES) + 1  # one per figure group, and plot_case
    for module, name in names:
        sig = inspect.signature(getattr(module, name))
        assert sig.parameters["ax"].default is None, name
        assert sig.parameters["ax"].kind is inspect.Parameter.KEYWORD_ONLY, name
        assert sig.return_annotation == "Figure", name


def test_save_png_draws_once_and_writes_a_png(results, tmp_path: Path) -> None:
    fig = FIGURES[-1].draw(results)
    draws: list[object] = []
    fig.canvas.mpl_connect("draw_event", draws.append)
    path = save_png(fig, tmp_path / "f.png")
    assert len(draws) == 1
    assert path.read_bytes().startswith(PNG)
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left behind


def test_plot_case_covers_traces_and_data(results) -> None:
    for name in ("fig08_step_free", "fig16_models", "fig04_frf", "fig08_bandwidth"):
        assert isinstance(paper.plot_case(results[name]), Figure)
    sweep = paper.plot_case(results["fig08_bandwidth"])  # its own figure: both curves, 2 panels
    assert [len(ax.lines) for ax in sweep.axes] == [3, 3]
    loops = CASES["fig07_loops"]  # data only, no figure of its own: the generic plot
    data_only = CaseResult(
        loops.name, loops.figure, {}, {}, {}, {"x": np.arange(3.0), "y": np.ones(3)}
    )
    assert isinstance(paper.plot_case(data_only), Figure)


def test_importing_the_plots_does_not_import_matplotlib() -> None:
    code = "import sys, twoinertia.plots; print('matplotlib' in sys.modules)"
    # twoinertia's own __init__ may pull python-control, which imports pyplot: only
    # twoinertia.plots' own imports are checked, against a bare package.
    script = (
        "import importlib.util, sys, types\n"
        "spec = importlib.util.find_spec('twoinertia')\n"
        "pkg = types.ModuleType('twoinertia')\n"
        "pkg.__path__ = list(spec.submodule_search_locations)\n"
        f"sys.modules['twoinertia'] = pkg\n{code}\n"
    )
    proc = run_python(script, check=True)
    assert proc.stdout.strip() == "False"
