"""The discrepancy section and the failure reasons are computed, not typed in.

References: `twoinertia.model.resonances` (the undamped antiresonance, checked
here against the closed form sqrt(K/J_L)/(2 pi) written in this test),
`twoinertia.compensation` (the preset's tangent intercept and the tuning
rule), `twoinertia.analysis.loop_report` called directly, and synthetic
metrics (seeded from each metric's name): every number in the prose must follow
the inputs.
"""

from __future__ import annotations

import math
import re
import zlib
from collections.abc import Iterator, Mapping

import numpy as np
import pytest

import twoinertia.scenarios as sc
from twoinertia.analysis import loop_report
from twoinertia.compensation import PAPER_SIGMOID, SigmoidModel
from twoinertia.design import DesignCriteria
from twoinertia.params import PlantParams
from twoinertia.scenarios.base import (
    FINAL_WINDOW_S,
    REVERSAL_HALF_WINDOW_S,
    TRANSIENT_WINDOW_S,
    VIBRATION_DELAY_S,
)
from twoinertia.scenarios.fig04_05 import PAPER_F_ANTIRESONANCE_HZ, value_for_antiresonance
from twoinertia.scenarios.fig07 import DESIGN_LOOPS, QUANTITIES, loop_reports
from twoinertia.scenarios.fig17_18 import RMS_DECIMALS

NUMBER = re.compile(r"(?<![\w.])[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
# Numbers that are names, not values: case ids, figure/section/equation numbers.
NAME_LIKE = re.compile(
    r"fig\d+\w*|Figs?\. [\d, ()a-z-]+|Section [IVX]+(?:-[A-Z])?|eq\. \(\d\)|Tab\. I"
    r"|2 eps|\^\d|slope-1"
)
ROOT_RTOL = 1e-9  # brentq's xtol is 1e-12 on the log of the parameter
MODEL_RTOL = 1e-12


def _g(value: object) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _numbers(text: str) -> list[str]:
    return NUMBER.findall(NAME_LIKE.sub(" ", text))


class _Synthetic(Mapping[str, float]):
    """Metrics of one case: any name gives a value seeded by (render, case, name)."""

    def __init__(self, tag: str) -> None:
        self.tag = tag

    def __getitem__(self, key: str) -> float:
        u = np.random.default_rng(zlib.crc32(f"{self.tag}/{key}".encode())).random()
        return 10.0 ** (3.0 * u - 1.0)  # 0.1 to 100

    def __iter__(self) -> Iterator[str]:
        return iter(())

    def __len__(self) -> int:
        return 0


def _synthetic_metrics(render: int) -> dict[str, Mapping[str, float]]:
    """Every metric of every case, a different value for each ``render``."""
    return {name: _Synthetic(f"{render}/{name}") for name in sc.CASES}


def test_the_antiresonance_inversion_matches_the_closed_form() -> None:
    for p in (PlantParams(), PlantParams(J_L=0.8e-3), PlantParams(K=150.0, J_M=2e-3)):
        w = 2.0 * math.pi * PAPER_F_ANTIRESONANCE_HZ
        assert value_for_antiresonance(p, "J_L", PAPER_F_ANTIRESONANCE_HZ) == pytest.approx(
            p.K / w**2, rel=ROOT_RTOL
        )
        assert value_for_antiresonance(p, "K", PAPER_F_ANTIRESONANCE_HZ) == pytest.approx(
            p.J_L * w**2, rel=ROOT_RTOL
        )


def test_the_model_findings_follow_the_plant() -> None:
    """Table I and a plant with J_L = 0.8e-3 kg m^2, eps = 4 mrad: the texts follow."""
    for p in (PlantParams(), PlantParams(J_L=0.8e-3, K=110.0, eps=4e-3)):
        rows = {r["topic"]: r for r in sc.discrepancies(p, {}, [])}
        res = next(r for t, r in rows.items() if t.startswith("Resonance"))
        w = 2.0 * math.pi * PAPER_F_ANTIRESONANCE_HZ
        f_a = math.sqrt(p.K / p.J_L) / (2.0 * math.pi)  # closed form, undamped
        assert f"{f_a:.1f} Hz" in res["ours"]
        assert f"J_L = {p.K / w**2 * 1e3:.2f}e-3 kg m^2" in res["comment"]
        assert f"K = {p.J_L * w**2:.0f} N m/rad" in res["comment"]
        sig = next(r for t, r in rows.items() if t.startswith("Sigmoid"))
        assert f"eps = {p.eps * 1e3:.1f} mrad" in sig["ours"]
        assert f"K_sig = {SigmoidModel.tuned(p.eps, PAPER_SIGMOID.a).K_sig:.4f}" in sig["ours"]
    default, other = (
        sc.discrepancies(p, {}, [])
        for p in (PlantParams(), PlantParams(J_L=0.8e-3, K=110.0, eps=4e-3))
    )
    assert default != other


def test_no_number_in_the_prose_is_typed_in() -> None:
    """Render every row twice, from different plants and metrics: a number that stays the
    same must be the paper's (the row's own ``paper`` side, the preset, 71/57 Hz) or a
    named constant the text quotes (the failed claim's margin, a metric window, Ms <= 3,
    a finding's case settings)."""
    renders = []
    for render, p in enumerate((PlantParams(), PlantParams(J_L=0.8e-3, K=110.0, eps=4e-3))):
        m = _synthetic_metrics(render)
        claims = sc.check_claims(m, p)
        for c in claims:  # every failure reason, whether or not these metrics fail
            claim = next(k for k in sc.CLAIMS if k.id == c["id"])
            c["why_if_failed"] = claim.why_if_failed(m, p) if claim.why_if_failed else ""
            c["passed"] = False
        renders.append(sc.discrepancies(p, m, claims))
    constants = set(_numbers(f"{PAPER_SIGMOID.K_sig:.3f} {PAPER_SIGMOID.a:g} 71 57"))
    constants |= set(_numbers(f"{PAPER_SIGMOID.intercept * 1e3:.1f}"))  # the preset's own
    constants |= set(_numbers(f"{DesignCriteria().max_Ms:g}"))  # the design criteria
    constants |= set(_numbers(f"{DesignCriteria().max_overshoot_pct:g}"))
    constants |= set(_numbers(f"{REVERSAL_HALF_WINDOW_S * 1e3:g} {VIBRATION_DELAY_S:g}"))
    constants |= set(_numbers(f"{TRANSIENT_WINDOW_S:g} {RMS_DECIMALS} {FINAL_WINDOW_S:g}"))
    margins = {c.id: set(_numbers(c.margin)) for c in sc.CLAIMS}
    settings = [  # a finding may quote the settings its cases ran with
        {n for case in f.cases for v in sc.CASES[case].defaults.values() for n in _numbers(_g(v))}
        for f in sc.FINDINGS
    ]
    assert len(renders[0]) == len(renders[1]) == len(sc.FINDINGS) + len(sc.CLAIMS)
    for i, (a, b) in enumerate(zip(*renders, strict=True)):
        allowed = constants | set(_numbers(a["paper"]))
        allowed |= margins.get(a["topic"].removeprefix("Failed claim "), set())
        allowed |= settings[i] if i < len(settings) else set()
        for key in ("ours", "comment"):
            fixed = set(_numbers(a[key])) & set(_numbers(b[key]))
            assert fixed <= allowed, (a["topic"], key, sorted(fixed - allowed), a[key])


def test_loop_analyses_come_from_the_case_as_loop_report_gives_them() -> None:
    r = sc.CASES["fig07_loops"].run()
    p = PlantParams()
    d = sc.base_design(p)
    linear = p.replace(eps=0.0)
    direct = {
        "jtc_delay": loop_report(d, linear, True),
        "ltc_delay": loop_report(d.replace(mode="ltc"), linear, True),
        "jtc_bench": loop_report(d, linear, True, d.sensors()),
        "ltc_bench": loop_report(d.replace(mode="ltc"), linear, True, d.sensors()),
    }
    got = loop_reports(r)
    assert list(got) == [f"loop_{n}" for n in DESIGN_LOOPS]
    for name, rep in direct.items():
        entry = got[f"loop_{name}"]
        for q in QUANTITIES:
            assert entry[q] == getattr(rep, q), (name, q)
        assert entry["poles"] == [[float(z.real), float(z.imag)] for z in rep.poles]
    probe = loop_report(d.replace(mode="ltc", f_ldob_Hz=d.f_rfob_Hz), linear, True)
    assert r.metrics["ltc_ldob_at_rfob_delay_sensitivity_peak"] == pytest.approx(
        probe.sensitivity_peak, rel=MODEL_RTOL
    )
    if r.metrics["f_ldob_Hz"] == r.metrics["f_rfob_Hz"]:  # the probe is the design's own LTC
        assert r.metrics["ltc_ldob_at_rfob_bench_sensitivity_peak"] == pytest.approx(
            r.metrics["ltc_bench_sensitivity_peak"], rel=MODEL_RTOL
        )
