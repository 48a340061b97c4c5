"""The full reproduction run, once: files, metrics.json structure, claims, report."""

from __future__ import annotations

import json
import multiprocessing
import re
import sys
import textwrap
from pathlib import Path

import pytest

import twoinertia.reproduce as rp
from conftest import run_python
from twoinertia.params import ParameterError
from twoinertia.plots import FIGURES
from twoinertia.reproduce import reproduce
from twoinertia.scenarios import CASES, CLAIMS
from twoinertia.scenarios.fig07 import loop_reports

PNG = b"\x89PNG\r\n\x1a\n"
METRIC_NAMES = (
    "rms_error_Nm",
    "max_error_after_reversal_Nm",
    "stuck_time_s",
    "peak_motor_torque_Nm",
    "peak_motor_torque_at_reversal_Nm",
    "overshoot_pct",
    "rise_time_s",
    "settling_time_s",
    "rms_load_torque_error_Nm",
    "rms_joint_torque_error_Nm",
    "rms_estimation_error_Nm",
)


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> tuple[Path, dict, list]:
    out = tmp_path_factory.mktemp("reproduction")
    calls: list[tuple[int, int, str]] = []
    payload = reproduce(out, progress=lambda d, t, msg: calls.append((d, t, msg)))
    return out, payload, calls


def test_every_case_figure_and_file_is_written(run) -> None:
    out, payload, _ = run
    assert set(payload["cases"]) == set(CASES)
    for f in FIGURES:
        assert (out / f"{f.id}.png").read_bytes().startswith(PNG)
    assert (out / "index.html").exists()
    on_disk = json.loads((out / "metrics.json").read_text())
    assert set(on_disk) >= {"params", "design", "cases", "claims"}
    assert on_disk["params"]["eps"] == 0.006
    assert on_disk["design"]["f_ldob_Hz"] == payload["design"]["f_ldob_Hz"]
    # The loop analyses are read from the fig07_loops case, not recomputed.
    assert payload["design"] | loop_reports(CASES["fig07_loops"].run()) == payload["design"]


def test_the_brief_s_metric_names_all_appear(run) -> None:
    _, payload, _ = run
    seen = {k for m in payload["cases"].values() for k in m}
    assert set(METRIC_NAMES) <= seen


def test_progress_counts_every_step(run) -> None:
    _, _, calls = run
    total = calls[0][1]
    assert [c[0] for c in calls] == list(range(1, total + 1))
    assert total == len(CASES) + len(FIGURES) + 1


def test_every_claim_is_checked_with_numbers_and_margin(run) -> None:
    _, payload, _ = run
    claims = payload["claims"]
    assert [c["id"] for c in claims] == [c.id for c in CLAIMS]
    for c in claims:
        assert isinstance(c["passed"], bool)
        assert any(ch.isdigit() for ch in c["evidence"])
        assert c["margin"]


def test_failed_claims_are_listed_as_discrepancies(run) -> None:
    out, payload, _ = run
    failed = [c["id"] for c in payload["claims"] if not c["passed"]]
    topics = [d["topic"] for d in payload["discrepancies"]]
    for cid in failed:
        assert f"Failed claim {cid}" in topics
    assert any("71" in d["paper"] and "69.1" in d["ours"] for d in payload["discrepancies"])
    assert any("23.7" in d["ours"] and "0.0141" in d["ours"] for d in payload["discrepancies"])
    html = (out / "index.html").read_text()
    assert "Where the paper does not add up" in html
    assert f"{len(payload['claims']) - len(failed)} of {len(payload['claims'])} claims pass" in html


def test_unknown_or_empty_selection_raises(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="unknown case"):
        reproduce(tmp_path, only=["fig00_nothing"])
    with pytest.raises(ParameterError, match="no case"):
        reproduce(tmp_path, only=[])


def test_subset_skips_figures_and_claims_it_cannot_support(tmp_path: Path) -> None:
    payload = reproduce(tmp_path, only=["fig16_models"])
    assert [c["id"] for c in payload["claims"]] == ["fig16_preset_matches_rule"]
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["fig16.png"]


def test_report_page_renders_every_figure_in_headless_chromium(run, tmp_path: Path) -> None:
    import re

    from test_report import _chromium, _in_ci, dump_dom_with_image_check

    browser = _chromium()
    if browser is None:
        if _in_ci():
            pytest.fail("chromium not found, but CI is set: CI must install chromium")
        pytest.skip("chromium not installed (set CI=true to make this a failure)")
    out, _, _ = run
    page = out / "index.html"
    n_img = page.read_text(encoding="utf-8").count("<img ")
    assert n_img == len(list(out.glob("*.png")))  # one embedded image per figure file
    dom = dump_dom_with_image_check(browser, page, tmp_path)
    assert re.search(rf'data-images-ok="{n_img}/{n_img}"', dom), "a figure did not render"
    assert "Where the paper does not add up" in dom


# Cases and figures run in forked workers (reproduce(workers=...)). Reference: the
# same selection run in one process, workers=1; metrics and files must be equal.
# Each run is in a fresh interpreter: reproduce forks only from a single-threaded
# process, and a test worker may hold threads other tests left (dask's, say).
_THREE_TASKS = ["fig06_backlash", "fig11_step_bench", "fig16_models"]
_needs_fork = pytest.mark.skipif(
    not sys.platform.startswith("linux") or "fork" not in multiprocessing.get_all_start_methods(),
    reason="needs the fork start method",
)
_PRELUDE = f"""
import json, multiprocessing, os, sys
import twoinertia.reproduce as rp
from twoinertia.reproduce import reproduce
ONLY = {_THREE_TASKS!r}

def print_outcome(error_type, **kwargs):
    # reproduce("r", **kwargs): the message of the error_type it raised (or None) and
    # the worker processes left behind, as JSON
    try:
        reproduce("r", **kwargs)
        error = None
    except error_type as exc:
        error = str(exc)
    print(json.dumps({{"error": error, "left": len(multiprocessing.active_children())}}))
"""


def _in_fresh_python(script: str, tmp_path: Path) -> dict:
    """Run ``_PRELUDE + script`` in a new interpreter (cwd ``tmp_path``); its printed JSON."""
    proc = run_python(_PRELUDE + textwrap.dedent(script), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _metrics(out: Path) -> dict:
    return json.loads((out / "metrics.json").read_text())


def test_tasks_keep_the_cases_of_a_figure_together() -> None:
    # Reference: the registry's figure -> cases lists (twoinertia.plots.FIGURES).
    names = list(CASES)
    tasks = rp._tasks(names, FIGURES)
    assert sorted(c for t in tasks for c in t.cases) == sorted(names)
    assert sorted(f.id for t in tasks for f in t.figures) == sorted(f.id for f in FIGURES)
    for t in tasks:
        for f in t.figures:
            assert set(f.cases) <= set(t.cases)
    (sine,) = [t for t in tasks if "fig14" in {f.id for f in t.figures}]
    assert set(sine.cases) == {
        "fig12_sine_nocomp_bench",
        "fig13_sine_invdz_bench",
        "fig17_sine_sigmoid_paper_bench",
        "fig17_sine_sigmoid_tuned_bench",
    }  # linked by fig12_13, fig14 and fig17_18


def test_shared_tasks_start_with_the_largest() -> None:
    # Reference: the same registry; the sine task draws three figures, the most of any,
    # and fig07_loops is the one heavy case (Case.heavy), drawn no figure.
    tasks = rp._tasks(list(CASES), FIGURES)
    order = rp._largest_first(tasks)
    assert sorted(order, key=tasks.index) == tasks  # a permutation
    assert {f.id for f in order[0].figures} == {"fig12_13", "fig14", "fig17_18"}
    assert [c for c in CASES if CASES[c].heavy] == ["fig07_loops"]

    def size(t: rp._Task) -> tuple[int, int]:
        return len(t.figures) + sum(CASES[c].heavy for c in t.cases), len(t.cases)

    sizes = [size(t) for t in order]
    assert sizes == sorted(sizes, reverse=True)
    ones = [t for t in order if size(t) == (1, 1)]
    assert ones == [t for t in tasks if t in ones]  # ties keep the case order
    assert ("fig07_loops",) in [t.cases for t in ones]  # handed out with the one-figure tasks
    assert all(not t.figures for t in order[-2:])  # the light figure-less cases come last


def test_a_process_without_the_design_takes_only_tasks_that_need_none() -> None:
    # Reference: Case.uses_base_design of the registry (fig04_frf, fig06_backlash and
    # fig16_models run no controller of base_design) and the largest-first order.
    tasks = rp._largest_first(rp._tasks(list(CASES), FIGURES))
    taken = [0] * len(tasks)
    free = []
    while (i := rp._next_task(tasks, taken, designed=False)) is not None:
        free.append(tasks[i].cases)
    assert free == [("fig04_frf",), ("fig06_backlash",), ("fig16_models",)]
    rest = []
    while (i := rp._next_task(tasks, taken, designed=True)) is not None:
        rest.append(tasks[i])
    assert rest == [t for t in tasks if t.cases not in free]  # the others, largest first
    assert all(taken)


@_needs_fork
def test_workers_give_the_results_and_files_of_one_process(tmp_path: Path) -> None:
    out = _in_fresh_python(
        """
        reproduce("one", only=ONLY, workers=1)
        calls = []
        there = reproduce("three", only=ONLY, workers=3, progress=lambda d, t, m: calls.append(d))
        print(json.dumps({"calls": calls, "processes": there["meta"]["processes"],
                          "left": len(multiprocessing.active_children())}))
        """,
        tmp_path,
    )
    assert out == {"calls": list(range(1, 3 + 3 + 2)), "processes": 3, "left": 0}
    pngs = sorted(p.name for p in (tmp_path / "one").glob("*.png"))
    assert pngs == ["fig06.png", "fig11.png", "fig16.png"]
    for name in pngs:
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "three" / name).read_bytes()
    here, there = (
        json.loads((tmp_path / d / "metrics.json").read_text()) for d in ["one", "three"]
    )
    for key in ("cases", "claims", "settings", "discrepancies"):
        assert here[key] == there[key], key
    assert list(there["cases"]) == _THREE_TASKS  # in the selection's order


@_needs_fork
def test_a_task_failing_in_a_worker_is_raised_here(tmp_path: Path) -> None:
    # The worker fails only after the parent has taken its task (an event, not a
    # delay), so the failure is the worker's, deterministically.
    out = _in_fresh_python(
        """
        parent, taken = os.getpid(), multiprocessing.get_context("fork").Event()
        run_task = rp._run_task

        def run_or_fail(task, params, out, report):
            if os.getpid() == parent:
                assert taken.wait(timeout=120)
                return run_task(task, params, out, report)
            taken.set()
            raise ValueError("broken case in the worker")

        rp._run_task = run_or_fail
        print_outcome(RuntimeError, only=ONLY[:2], workers=2)
        """,
        tmp_path,
    )
    assert re.search("(?s)worker process.*ValueError: broken case in the worker", out["error"])
    assert out["left"] == 0


@_needs_fork
def test_a_task_failing_here_still_collects_the_workers(tmp_path: Path) -> None:
    out = _in_fresh_python(
        """
        parent, run_task = os.getpid(), rp._run_task
        taken = multiprocessing.get_context("fork").Event()

        def fail_here(task, params, out, report):
            if os.getpid() == parent:
                taken.set()
                raise ValueError("broken case here")
            assert taken.wait(timeout=120)  # the parent surely takes a task, and fails
            return run_task(task, params, out, report)

        rp._run_task = fail_here
        print_outcome(ValueError, only=ONLY, workers=2)
        """,
        tmp_path,
    )
    assert out == {"error": "broken case here", "left": 0}


@_needs_fork
def test_the_workers_are_handed_the_parent_s_design(tmp_path: Path) -> None:
    # Both tasks need the base design; neither process runs its task before the other
    # has taken one (a barrier), so a worker surely runs one. Reference: the design
    # search itself, which must run in the parent alone.
    out = _in_fresh_python(
        """
        import twoinertia.design as design
        parent, both = os.getpid(), multiprocessing.get_context("fork").Barrier(2)
        run_task, design_controller = rp._run_task, design.design_controller

        def counted(*args, **kwargs):
            with open("designed.txt", "a") as f:
                f.write(f"{os.getpid()}\\n")
            return design_controller(*args, **kwargs)

        def run_after_the_worker(task, params, out, report):
            both.wait(timeout=120)
            with open("ran.txt", "a") as f:
                f.write(f"{os.getpid()} {task.cases[0]}\\n")
            return run_task(task, params, out, report)

        design.design_controller = counted
        rp._run_task = run_after_the_worker
        reproduce("r", only=["fig11_step_bench", "fig11_fault_jump_bench"], workers=2)
        print(json.dumps({"parent": parent, "left": len(multiprocessing.active_children())}))
        """,
        tmp_path,
    )
    assert out["left"] == 0
    assert (tmp_path / "designed.txt").read_text().split() == [str(out["parent"])]
    ran = dict(line.split() for line in (tmp_path / "ran.txt").read_text().splitlines())
    assert len(ran) == 2 and str(out["parent"]) in ran  # the parent and one worker


@_needs_fork
def test_a_failed_design_in_the_parent_is_raised_and_ends_the_workers(tmp_path: Path) -> None:
    out = _in_fresh_python(
        """
        from twoinertia.errors import DesignError

        def fail(params):
            raise DesignError("no design for this plant")

        rp.base_design = fail
        print_outcome(DesignError, only=ONLY, workers=2)
        """,
        tmp_path,
    )
    assert out == {"error": "no design for this plant", "left": 0}


def test_workers_must_be_a_positive_integer(tmp_path: Path) -> None:
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ParameterError, match="workers"):
            reproduce(tmp_path / "never", only=["fig16_models"], workers=bad)
    assert not (tmp_path / "never").exists()
