"""``twoinertia design`` in process.

References: the library called directly (`design_controller` then
`design_summary`: the command must print what the design side computes, not
compute it), the design rule ``Ms <= MAX_MS`` of `twoinertia.design`, and the
Section VI tuning rule (tangent intercept of the tuned sigmoid = eps).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from twoinertia.cli import main
from twoinertia.design import MAX_MS, design_controller, design_summary
from twoinertia.params import PlantParams
from twoinertia.sensors import DEFAULT_VELOCITY_CUTOFF_HZ

# The intercept of the tuned model equals eps by construction of the rule: rounding only.
INTERCEPT_RTOL = 1e-9
# The text prints 4 significant digits.
PRINTED_RTOL = 5e-4


@pytest.fixture(scope="module")
def table_I_json() -> dict:
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["design", "--json"]) == 0
    return json.loads(buf.getvalue())


def test_json_is_the_design_summary(table_I_json: dict) -> None:
    p = PlantParams()
    ref = design_summary(design_controller(p), p)
    assert ref["design"]["T_max"] == np.inf  # no torque limit: strict JSON has null
    assert table_I_json["design"].pop("T_max") is None
    ref["design"].pop("T_max")
    assert table_I_json == json.loads(json.dumps(ref, default=lambda a: a.tolist()))
    loop = table_I_json["loop"]
    assert loop["stable"] and loop["sensitivity_peak"] <= MAX_MS
    assert loop["computation_delay"] is True
    assert loop["velocity"] == "pseudo"
    assert loop["velocity_cutoff_Hz"] == DEFAULT_VELOCITY_CUTOFF_HZ
    np.testing.assert_allclose(table_I_json["sigmoid"]["intercept"], p.eps, rtol=INTERCEPT_RTOL)


def test_text_prints_the_same_numbers(table_I_json: dict, capsys) -> None:
    # --sigmoid-a changes only the tuned sigmoid, not the gains.
    assert main(["design", "--sigmoid-a", "2500"]) == 0
    out, err = capsys.readouterr()
    loop = table_I_json["loop"]
    assert f"Ms = {loop['sensitivity_peak']:.2f}" in out
    assert f"C_P = {table_I_json['velocity']['K_P']:.4g} N m s/rad" in out
    assert "velocity pseudo" in out and "delay on" in out
    pm = float(re.search(r"PM = (-?[\d.]+) deg", out).group(1))
    # A stable loop beside a negative crossover phase margin gets its explanation.
    assert (pm < 0) == ("conditionally stable" in out)
    tuned = re.search(
        r"a = 2500: K_sig = ([\d.]+), x1 = [\d.]+ mrad, intercept = ([\d.]+) mrad", out
    )
    assert float(tuned.group(1)) != pytest.approx(
        table_I_json["sigmoid"]["K_sig"], rel=PRINTED_RTOL
    )
    np.testing.assert_allclose(float(tuned.group(2)) * 1e-3, PlantParams().eps, rtol=PRINTED_RTOL)
    assert "paper preset K_sig = 0.05, a = 5000" in out
    assert err == ""


def test_ideal_velocities_without_delay(capsys) -> None:
    assert main(["design", "--velocity", "ideal", "--no-delay", "--json"]) == 0
    loop = json.loads(capsys.readouterr().out)["loop"]
    assert loop["velocity"] == "ideal" and loop["velocity_cutoff_Hz"] is None
    assert loop["computation_delay"] is False
    assert loop["stable"] and loop["sensitivity_peak"] <= MAX_MS
