"""The registries are complete: every claim, finding and figure names cases that exist.

Reference: the registries themselves (`twoinertia.scenarios.CASES`, ``CLAIMS``,
``FINDINGS``, `twoinertia.plots.FIGURES`) and the figure modules' own lists;
nothing is run here except the import-lightness check in a fresh interpreter.
"""

from __future__ import annotations

import importlib
import pkgutil

import twoinertia.scenarios as sc
from conftest import run_python
from twoinertia.plots import FIGURES

FIGURE_MODULES = sorted(
    m.name for m in pkgutil.iter_modules(sc.__path__) if m.name.startswith("fig")
)
HEAVY = ("matplotlib", "control", "scipy.signal")


def test_every_figure_module_is_collected_with_its_cases_claims_and_findings() -> None:
    cases, claims, findings = [], [], []
    for name in FIGURE_MODULES:
        module = importlib.import_module(f"twoinertia.scenarios.{name}")
        cases += [c.name for c in module.CASES]
        claims += [c.id for c in module.CLAIMS]
        findings += [f.id for f in module.FINDINGS]
    assert sorted(cases) == sorted(sc.CASES)
    assert sorted(claims) == sorted(c.id for c in sc.CLAIMS)
    assert sorted(findings) == sorted(f.id for f in sc.FINDINGS)
    assert len(set(claims)) == len(claims) and len(set(findings)) == len(findings)


def test_every_claim_names_existing_cases_and_a_figure_of_the_report() -> None:
    figure_ids = {f.id for f in FIGURES}
    for c in sc.CLAIMS:
        assert c.cases, c.id
        assert set(c.cases) <= set(sc.CASES), c.id
        assert c.stand_ins, c.id
        for s in c.stand_ins:
            assert s.what and set(s.needs) <= set(sc.CASES), (c.id, s.what)
            assert set(s.cases) | set(s.metrics) <= set(c.cases), (c.id, s.what)
        assert c.figure in figure_ids, c.id
        assert c.margin and c.statement


def test_every_finding_and_figure_names_existing_cases() -> None:
    for f in sc.FINDINGS:
        assert set(f.cases) <= set(sc.CASES), f.id
    ids = [f.id for f in FIGURES]
    assert len(set(ids)) == len(ids)
    for f in FIGURES:
        assert f.cases and set(f.cases) <= set(sc.CASES), f.id
        assert f.caption


def test_every_figure_case_is_shown_or_is_an_analysis_or_a_stand_in() -> None:
    shown = {c for f in FIGURES for c in f.cases}
    stand_ins = {k for c in sc.CLAIMS for s in c.stand_ins for k in s.needs}
    judged = {k for c in sc.CLAIMS for k in c.cases}
    # The loop analysis has no plot; a stand-in run is only there to fail its claim.
    assert set(sc.CASES) - shown == {"fig07_loops"} | (stand_ins - judged)
    assert stand_ins - judged == {
        "fig10_disturbance_jtc_ff_only",
        "fig15_disturbance_jtc_ff_only_bench",
    }


def test_the_figure_modules_import_without_matplotlib_control_or_scipy_signal() -> None:
    """Import the modules with the parent package's ``__init__`` skipped and the heavy
    libraries blocked: only what these modules import themselves is checked."""
    script = f"""
import importlib.abc, importlib.util, sys, types
spec = importlib.util.find_spec("twoinertia")
pkg = types.ModuleType("twoinertia")
pkg.__path__ = list(spec.submodule_search_locations)
sys.modules["twoinertia"] = pkg
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if any(name == h or name.startswith(h + ".") for h in {HEAVY!r}):
            raise ImportError("imported at import time: " + name)
sys.meta_path.insert(0, Block())
import twoinertia.scenarios, twoinertia.plots, twoinertia.report, twoinertia.reproduce
"""
    proc = run_python(script)
    assert proc.returncode == 0, proc.stderr[-2000:]
