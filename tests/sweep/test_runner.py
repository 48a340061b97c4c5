"""Sweeps on a real LocalCluster: results equal the paper cases, resume, subsets, the loop scenario.

References: the case runner of `twoinertia.scenarios` (``fig09_sine_invdz``
with the run's settings: the single-run engine and `base.sine_metrics`), the
chunk function run in this process without Dask (`sweep.reference`), and
`twoinertia.design.evaluate_design` called directly.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sweep.reference import EPS_MRAD, N_SMALL, assert_same, in_process
from twoinertia.errors import ParameterError
from twoinertia.params import PlantParams
from twoinertia.scenarios import get_case
from twoinertia.sweep import SweepStore, run_sweep, spec_from_mapping
from twoinertia.sweep.sampling import spread

pytestmark = pytest.mark.slow


def test_sweep_equals_the_paper_cases_and_the_in_process_chunks(
    small_spec, client, tmp_path: Path
) -> None:
    res = run_sweep(small_spec, tmp_path / "out", client=client, progress=False)
    df = pd.read_parquet(tmp_path / "out")
    assert sorted(df["run"]) == list(range(N_SMALL)) and res.n_chunks == 8
    assert res.status == {"ok": N_SMALL} and (tmp_path / "out" / "_summary.html").exists()
    assert_same(df, in_process(small_spec))
    case = get_case("fig09_sine_invdz")
    for run in (0, 47, 119):
        row = df[df["run"] == run].iloc[0]
        eps_mrad = EPS_MRAD[run // 30]
        assert row["eps"] == eps_mrad * 1e-3
        ref = case.run(
            PlantParams(),
            eps_mrad=eps_mrad,
            amplitude_Nm=row["amplitude_Nm"],
            freq_Hz=8.0,
            duration_s=0.25,
            f_pd_Hz=row["f_pd_Hz"],
        )
        assert {k: row[k] for k in ref.metrics} == ref.metrics


def test_resume_after_an_interruption_equals_an_uninterrupted_sweep(
    small_spec, small_doc, client, tmp_path: Path
) -> None:
    def interrupt(chunk: int, done: int) -> None:
        if done == 3:
            raise KeyboardInterrupt

    cut = tmp_path / "cut"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(small_spec, cut, client=client, progress=False, on_chunk=interrupt)
    store = SweepStore(cut)
    assert len(store.done()) == 3 and not list(cut.glob(".*"))  # no half-written file
    with pytest.raises(ParameterError, match="add --resume"):
        run_sweep(small_spec, cut, client=client, progress=False)
    res = run_sweep(small_spec, cut, client=client, progress=False, resume=True)
    assert res.resumed_chunks == 3 and res.n_chunks == 8
    whole = tmp_path / "whole"
    run_sweep(small_spec, whole, client=client, progress=False, summary=False)
    a, b = pd.read_parquet(cut), pd.read_parquet(whole)
    assert a["run"].is_unique and len(a) == N_SMALL
    assert_same(a, b)
    for i in range(8):  # chunk by chunk, the same content
        assert_same(
            pd.read_parquet(store.chunk_path(i)), pd.read_parquet(SweepStore(whole).chunk_path(i))
        )
    other = spec_from_mapping({**small_doc, "chunk_size": 10})
    with pytest.raises(ParameterError, match="holds a different sweep"):
        run_sweep(other, cut, client=client, progress=False, resume=True)


def test_max_runs_runs_an_evenly_spread_subset(small_spec, client, tmp_path: Path) -> None:
    res = run_sweep(small_spec, tmp_path / "o", client=client, progress=False, max_runs=25)
    df = pd.read_parquet(tmp_path / "o")
    assert res.n_runs == 25 and sorted(df["run"]) == list(spread(N_SMALL, 25))
    assert_same(df, in_process(small_spec, max_runs=25))


def test_loop_scenario_matches_evaluate_design(client, tmp_path: Path) -> None:
    from twoinertia.design import evaluate_design
    from twoinertia.scenarios.base import base_design

    spec = spec_from_mapping(
        {
            "scenario": "loop",
            "chunk_size": 2,
            "parameters": {
                "f_torque_Hz": {"values": [10.0, 80.0]},
                "f_ldob_Hz": {"values": [10.0, 30.0]},
            },
        }
    )
    run_sweep(spec, tmp_path / "l", client=client, progress=False)
    df = pd.read_parquet(tmp_path / "l").sort_values("run", ignore_index=True)
    assert list(df["status"]) == ["ok", "ok", "unstable", "unstable"]
    assert df.loc[2:, "Ms_jtc"].isna().all()
    P = PlantParams()
    ev = evaluate_design(base_design(P).replace(f_torque_Hz=10.0, f_ldob_Hz=30.0), P.replace(eps=0))
    row = df.iloc[1]
    assert (row["Ms_jtc"], row["Ms_ltc"], row["Ms_velocity"]) == (
        ev.Ms_jtc,
        ev.Ms_ltc,
        ev.Ms_velocity,
    )
    assert row["overshoot_pct"] == ev.step_bench["overshoot_pct"]
    assert math.isnan(row["t_fail_s"])
    assert np.isfinite(df.loc[:1, "settling_time_s"]).all()
