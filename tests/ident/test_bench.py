"""identify_bench: FRF and backlash of one bench, the fit feeding the backlash, one file out.

Logs of one plant (not Table I) from ``tests/ident/generators.py``: a
closed-loop multisine run with torque noise on the linear plant (the gear in
contact) and a reversal run on the exact backlash plant. Truth: the
generating parameters.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from ident.generators import FrfSpec, ReversalSpec, frf_log, reversal_log
from twoinertia.cli import main
from twoinertia.errors import ParameterError
from twoinertia.ident import Log, identify_bench
from twoinertia.ident.plots import plot_bench
from twoinertia.params import load_params, load_uncertainty

J_M, J_L, K, D_M, D_L, EPS = 1.6e-3, 0.8e-3, 120.0, 8e-3, 1.5e-2, 4e-3
J_K_RTOL = 0.01
EPS_RTOL = 0.02
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def logs():
    fs = FrfSpec(J_M=J_M, J_L=J_L, K=K, D_M=D_M, D_L=D_L)
    rs = ReversalSpec(J_M=J_M, ratio=J_L / J_M, K=K, D_M=D_M, D_L=D_L, eps=EPS, accel=30.0)
    rs = ReversalSpec(**{**rs.to_dict(), "speed": 2.0})
    d, b = frf_log(fs), reversal_log(rs)
    frf = Log(t=d["t"], tau_M=d["tau_M"], theta_M=d["theta_M"], theta_L=d["theta_L"])
    bl = Log(t=b["t"], tau_M=b["tau_M"], theta_M=b["theta_M"], theta_L=b["theta_L"])
    return fs, frf, bl


@pytest.fixture(scope="module")
def result(logs):
    fs, frf, bl = logs
    return identify_bench(frf, bl, period_s=fs.period)


def test_bench_parameters_are_recovered_with_their_uncertainty(result):
    p = result.params
    for k, v in (("J_M", J_M), ("J_L", J_L), ("K", K)):
        np.testing.assert_allclose(getattr(p, k), v, rtol=J_K_RTOL, err_msg=k)
        assert 0 < result.uncertainty[k] < J_K_RTOL * v
    np.testing.assert_allclose(p.eps, EPS, rtol=EPS_RTOL)
    assert result.backlash.method == "contact"
    lo, hi = result.backlash.eps_ci
    assert lo < EPS < hi
    assert result.uncertainty["eps"] == pytest.approx((hi - lo) / (2 * 1.959964), rel=1e-5)
    d = json.loads(json.dumps(result.to_dict()))
    assert d["params"]["eps"] == p.eps and d["frf"]["method"] == "periodic"


def test_written_parameters_feed_the_design(result, tmp_path, capsys):
    path = result.write_params(tmp_path / "bench.toml")
    assert load_params(path) == result.params
    std = load_uncertainty(path)
    assert set(std) == {"J_M", "J_L", "D_M", "D_L", "K", "eps"}
    np.testing.assert_allclose(std["K"], result.uncertainty["K"], rtol=1e-15)
    assert "[uncertainty]" in path.read_text()
    capsys.readouterr()
    assert main(["design", "--params", str(path), "--json"]) == 0
    design = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(design["design"]["nominal"]["K"], K, rtol=J_K_RTOL)
    assert design["sigmoid"]["eps"] == result.params.eps


def test_plot_page_of_both_fits(result, tmp_path):
    png = plot_bench(result, tmp_path / "bench.png")
    assert png.read_bytes()[:8] == PNG_SIGNATURE and png.stat().st_size > 30_000


def test_bad_period_is_a_parameter_error_and_partial_periods_are_trimmed(logs):
    _, frf, bl = logs
    with pytest.raises(ParameterError, match="not a whole number"):
        identify_bench(frf, bl, period_s=0.00033)
    res = identify_bench(frf.head(frf.n - 123), bl, period_s=2.0)
    assert any("dropped the last" in n for n in res.notes)
