"""The summary page's numbers on hand-made results, and the page itself.

References: the Section VI rule (`twoinertia.compensation.tune_K_sig`), the
design criteria (`twoinertia.design.DesignCriteria` defaults), and argmin,
fractions and percentiles computed here with numpy on the same table.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from twoinertia.compensation import tune_K_sig
from twoinertia.design import DesignCriteria
from twoinertia.sweep import SweepStore, spec_from_mapping, write_summary
from twoinertia.sweep.maps import headlines


def _ksig_results() -> tuple[object, pd.DataFrame]:
    spec = spec_from_mapping(
        {
            "scenario": "sine",
            "settings": {"compensation": "sigmoid", "a": 4000},
            "metrics": ["rms_error_Nm", "peak_motor_torque_at_reversal_Nm"],
            "parameters": {
                "eps": {"range": ["0 mrad", "8 mrad"], "points": 5},
                "K_sig": {"range": [0.004, 0.04], "points": 7, "scale": "log"},
            },
            "map": {"x": "eps", "y": "K_sig", "overlay": "ksig_rule"},
        }
    )
    eps, ks = np.meshgrid(np.linspace(0, 8e-3, 5), np.geomspace(0.004, 0.04, 7), indexing="ij")
    rng = np.random.default_rng(5)
    rms = 0.03 + (np.log(ks) - np.log(0.004 + 2.0 * eps)) ** 2 + 1e-3 * rng.random(eps.shape)
    df = pd.DataFrame(
        {
            "run": np.arange(eps.size),
            "eps": eps.ravel(),
            "K_sig": ks.ravel(),
            "status": ["ok"] * (eps.size - 1) + ["diverged"],
            "t_fail_s": np.nan,
            "rms_error_Nm": rms.ravel(),
            "peak_motor_torque_at_reversal_Nm": 1.0 - rms.ravel(),
        }
    )
    df.loc[df.index[-1], "rms_error_Nm"] = np.nan
    return spec, df


def test_ksig_headline_is_the_argmin_per_eps_against_the_rule() -> None:
    spec, df = _ksig_results()
    nums = headlines(spec, df)
    assert nums["status"] == {"ok": 34, "diverged": 1}
    assert nums["fraction_not_ok"] == pytest.approx(1 / 35, rel=1e-12)
    ok = df[df["status"] == "ok"]
    np.testing.assert_allclose(
        nums["metrics"]["rms_error_Nm"]["median"], np.median(ok["rms_error_Nm"]), rtol=1e-12
    )
    rows = nums["ksig_rule"]["per_eps"]
    assert [r["eps_mrad"] for r in rows] == pytest.approx([0, 2, 4, 6, 8], abs=1e-12)
    for r in rows:
        g = ok[np.isclose(ok["eps"], r["eps_mrad"] * 1e-3)]
        assert r["K_sig_best"] == g["K_sig"].to_numpy()[np.argmin(g["rms_error_Nm"].to_numpy())]
        if r["eps_mrad"] > 0:
            assert r["K_sig_rule"] == tune_K_sig(r["eps_mrad"] * 1e-3, 4000.0)
            nearest = g.iloc[np.argmin(np.abs(g["K_sig"] - r["K_sig_rule"]))]
            assert r["rms_at_rule_Nm"] == nearest["rms_error_Nm"]
        else:
            assert np.isnan(r["K_sig_rule"])


def test_ms_region_fractions_follow_the_design_criteria() -> None:
    spec = spec_from_mapping(
        {
            "scenario": "loop",
            "parameters": {
                "f_torque_Hz": {"values": [5.0, 20.0, 40.0]},
                "f_ldob_Hz": {"values": [10.0, 50.0]},
            },
            "map": {"x": "f_torque_Hz", "y": "f_ldob_Hz", "overlay": "ms_region"},
        }
    )
    c = DesignCriteria()
    f_t = np.repeat([5.0, 20.0, 40.0], 2)
    df = pd.DataFrame(
        {
            "run": np.arange(6),
            "f_torque_Hz": f_t,
            "f_ldob_Hz": np.tile([10.0, 50.0], 3),
            "status": ["ok"] * 5 + ["unstable"],
            "t_fail_s": np.nan,
            "Ms_velocity": 1.5,
            "Ms_jtc": [1.1, 1.2, 1.6, 1.7, 2.4, np.nan],
            "Ms_ltc": [1.1, 1.3, 1.9, 2.1, 2.5, np.nan],
            "overshoot_pct": [5.0, 5.0, 15.0, 15.0, 40.0, np.nan],
            "settling_time_s": [0.3, 0.3, 0.05, 0.04, 0.02, np.nan],
            "overshoot_ideal_pct": [4.0, 4.0, 12.0, 25.0, 30.0, np.nan],
            "peak_motor_torque_Nm": 2.0,
        }
    )
    r = headlines(spec, df)["ms_region"]
    ms_max = np.maximum.reduce([df["Ms_velocity"], df["Ms_jtc"], df["Ms_ltc"]])
    assert r["fraction_Ms_inside"] == np.sum(ms_max <= c.max_Ms) / 6 == 3 / 6
    assert r["fraction_meeting_criteria"] == 3 / 6  # run 3 has Ms_ltc 2.1, run 4 too
    assert r["unstable"] == 1
    assert r["fastest_settling_meeting_criteria"]["f_torque_Hz"] == 20.0
    assert r["fastest_settling_meeting_criteria"]["settling_time_s"] == 0.05


def test_summary_page_is_self_contained(tmp_path: Path) -> None:
    spec, df = _ksig_results()
    store = SweepStore(tmp_path)
    page = write_summary(store, spec, df)
    text = page.read_text(encoding="utf-8")
    assert text.count("data:image/png;base64,") == 2
    assert 'src="http' not in text and "href=" not in text and "<script" not in text
    nums = json.loads((tmp_path / "_summary.json").read_text(encoding="utf-8"))
    assert nums["runs"] == 35 and nums["ksig_rule"]["per_eps"][0]["K_sig_rule"] is None


@pytest.mark.parametrize("thinned", [False, True])
def test_maps_draw_the_rule_and_eps_in_mrad(thinned: bool, monkeypatch) -> None:
    """Grid heatmap and the scatter of a grid thinned by --max-runs: the Section VI rule
    (`tune_K_sig` at a = 4000) is drawn on both, eps is labelled in mrad."""
    from twoinertia.sweep import maps

    spec, df = _ksig_results()
    figures = []
    monkeypatch.setattr(maps, "_png", lambda fig: figures.append(fig) or "")
    draw = maps._scatter_figures if thinned else maps._grid_figures
    draw(spec, df.iloc[::2] if thinned else df, "eps", "K_sig")
    assert figures
    ax = figures[0].axes[0]
    rule = [ln for ln in ax.get_lines() if ln.get_label() == "Section VI rule"]
    assert len(rule) == 1
    e, k = rule[0].get_data()
    np.testing.assert_allclose(k, [tune_K_sig(v, 4000.0) for v in e], rtol=1e-12)
    least = [ln for ln in ax.get_lines() if ln.get_label() == "least RMS error"]
    assert len(least) == (0 if thinned else 1)  # a thinned grid has no minimum per eps
    assert ax.get_xlabel() == "eps [mrad]" and ax.get_ylabel() == "K_sig [rad]"
    assert ax.xaxis.get_major_formatter()(6e-3, 0) == "6"
