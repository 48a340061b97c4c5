"""``twoinertia design`` in process.

References: the library called directly (`design_controller` then
`design_summary`: the command must print what the design side computes, not
compute it), the criteria of `twoinertia.design.DesignCriteria`, and the
Section VI tuning rule (tangent intercept of the tuned sigmoid = eps).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from twoinertia.cli import main
from twoinertia.design import (
    DesignCriteria,
    design_controller,
    design_summary,
    pole_placement_summary,
)
from twoinertia.params import PlantParams
from twoinertia.sensors import DEFAULT_VELOCITY_CUTOFF_HZ

# The intercept of the tuned model equals eps by construction of the rule: rounding only.
INTERCEPT_RTOL = 1e-9
# The text prints 4 significant digits.
PRINTED_RTOL = 5e-4


def _strict(obj):
    """NaN and inf as null, as strict JSON prints them."""
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _strict(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_strict(v) for v in obj]
    return obj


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
    design = design_controller(p)
    ref = {**design_summary(design, p), "paper_pole_placement": pole_placement_summary(design, p)}
    assert ref["design"]["T_max"] == np.inf  # no torque limit: strict JSON has null
    assert table_I_json["design"].pop("T_max") is None
    ref["design"].pop("T_max")
    assert table_I_json == _strict(json.loads(json.dumps(ref, default=lambda a: a.tolist())))
    loop = table_I_json["loop"]
    assert loop["stable"] and all(table_I_json["meets"].values())
    assert max(table_I_json["margins"][k] for k in ("Ms_jtc", "Ms_ltc", "Ms_velocity")) <= (
        DesignCriteria().max_Ms
    )
    assert loop["computation_delay"] is True
    assert loop["velocity"] == "pseudo"
    assert loop["velocity_cutoff_Hz"] == DEFAULT_VELOCITY_CUTOFF_HZ
    np.testing.assert_allclose(table_I_json["sigmoid"]["intercept"], p.eps, rtol=INTERCEPT_RTOL)


def test_text_prints_the_same_numbers(table_I_json: dict, capsys) -> None:
    # --sigmoid-a changes only the tuned sigmoid, not the gains.
    assert main(["design", "--sigmoid-a", "2500"]) == 0
    out, err = capsys.readouterr()
    m = table_I_json["margins"]
    assert f"Ms = {m['Ms_actuator']:.2f}" in out
    assert f"torque loop JTC {m['Ms_jtc']:.2f}" in out
    assert f"overshoot {table_I_json['step']['overshoot_pct']:.1f} %" in out
    assert f"C_P = {table_I_json['velocity']['K_P']:.4g} N m s/rad" in out
    assert "velocity pseudo" in out and "delay on" in out
    # A stable loop beside a negative phase margin at a crossing gets its explanation.
    negative = any(p["pm_deg"] < 0 for p in m["phase_margins"])
    assert negative == ("does not make a stable loop unstable" in out)
    assert ("not conditionally stable" in out) == (not m["conditionally_stable"])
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
    assert loop["stable"]
