"""The full reproduction run, once: files, metrics.json structure, claims, report."""

from __future__ import annotations

import json
import multiprocessing
import os
from pathlib import Path

import pytest

import twoinertia.reproduce as rp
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


# Figures drawn in forked workers (reproduce(workers=...)). Reference: the same
# selection drawn in this process, workers=1; the files must be byte for byte equal.
_THREE_FIGURES = ["fig06_backlash", "fig11_step_bench", "fig16_models"]
_needs_fork = pytest.mark.skipif(
    rp._worker_count(2, 2) != 2, reason="needs the fork start method and a single thread"
)


@_needs_fork
def test_figures_drawn_in_workers_equal_those_drawn_here(tmp_path: Path) -> None:
    here = reproduce(tmp_path / "one", only=_THREE_FIGURES, workers=1)
    there = reproduce(tmp_path / "three", only=_THREE_FIGURES, workers=3)
    pngs = sorted(p.name for p in (tmp_path / "one").glob("*.png"))
    assert pngs == ["fig06.png", "fig11.png", "fig16.png"]
    for name in pngs:
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "three" / name).read_bytes()
    assert here["cases"] == there["cases"]
    assert multiprocessing.active_children() == []


@_needs_fork
def test_a_figure_failing_in_a_worker_is_raised_here(tmp_path: Path, monkeypatch) -> None:
    # The worker fails only after this process has taken its figure (an event,
    # not a delay), so the failure is the worker's, deterministically.
    parent, taken = os.getpid(), multiprocessing.get_context("fork").Event()
    draw = rp._draw_one

    def draw_or_fail(figure, results, out):
        if os.getpid() == parent:
            assert taken.wait(timeout=120)
            return draw(figure, results, out)
        taken.set()
        raise ValueError("broken plot in the worker")

    monkeypatch.setattr(rp, "_draw_one", draw_or_fail)
    with pytest.raises(RuntimeError, match="(?s)worker process failed.*broken plot in the worker"):
        reproduce(tmp_path, only=_THREE_FIGURES[:2], workers=2)
    assert multiprocessing.active_children() == []


def test_workers_must_be_a_positive_integer(tmp_path: Path) -> None:
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ParameterError, match="workers"):
            reproduce(tmp_path / "never", only=["fig16_models"], workers=bad)
    assert not (tmp_path / "never").exists()


@_needs_fork
def test_a_figure_failing_here_still_collects_the_workers(tmp_path: Path, monkeypatch) -> None:
    parent = os.getpid()
    draw = rp._draw_one

    def fail_here(figure, results, out):
        if os.getpid() == parent:
            raise ValueError("broken plot here")
        return draw(figure, results, out)

    monkeypatch.setattr(rp, "_draw_one", fail_here)
    with pytest.raises(ValueError, match="broken plot here"):
        reproduce(tmp_path, only=_THREE_FIGURES, workers=2)
    assert multiprocessing.active_children() == []
