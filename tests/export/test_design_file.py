"""Design files (`twoinertia.export.design_file`): exact round trips and one-line errors.

Reference: the `ControllerDesign` written out; read back it must compare equal
and give the same coefficient vector bit for bit (the C export is generated
from that vector), over designs that use every kind of value (inf limit,
prewarp never, sigmoid, LTC, each velocity estimator). Bad files raise one
`ParameterError` naming the file and the key.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from twoinertia.controller import ControllerDesign
from twoinertia.errors import ParameterError
from twoinertia.export.design_file import design_from_mapping, load_design, save_design
from twoinertia.params import PlantParams
from twoinertia.sensors import VelocityEstimator

DESIGNS = {
    "default": ControllerDesign(),
    "sigmoid-ltc-limited": ControllerDesign(
        compensation="sigmoid", K_sig=0.0141, mode="ltc", T_max=5.0, delay=True
    ),
    "prewarp-never-backward": ControllerDesign(
        prewarp_above_Hz=None, velocity=VelocityEstimator("backward"), feedforward=False
    ),
    "ideal-other-plant": ControllerDesign(
        nominal=PlantParams(K=150.0, eps=3e-3, c_contact=0.01),
        velocity=VelocityEstimator("ideal"),
        dt=1e-3,
        f_ff_Hz=400.0,
        f_pd_Hz=10.0,
        ldob_match=False,
    ),
}


@pytest.mark.parametrize("suffix", [".toml", ".json"])
@pytest.mark.parametrize("name", list(DESIGNS))
def test_round_trip_is_exact(tmp_path: Path, name: str, suffix: str) -> None:
    design = DESIGNS[name]
    path = save_design(design, tmp_path / f"design{suffix}", ["a comment"])
    back = load_design(path)
    assert back == design
    np.testing.assert_array_equal(back.coef, design.coef)
    assert list(tmp_path.iterdir()) == [path]  # atomic: no temporary left behind


def test_to_dict_is_a_design_file_and_units_are_accepted_in_nominal() -> None:
    design = DESIGNS["sigmoid-ltc-limited"]
    assert design_from_mapping(design.to_dict()) == design
    # Missing settings take the defaults; the nominal plant takes a parameter file's units.
    d = design_from_mapping({"nominal": {"eps": "6 mrad", "K": "99 N m/rad"}, "T_max": 3})
    assert d == ControllerDesign(T_max=3.0)


def _toml(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "design.toml"
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("f_vel_Hzz = 50.0", "unknown key(s) ['f_vel_Hzz']"),
        ('f_vel_Hz = "fast"', "f_vel_Hz must be a number"),
        ("delay = 1", "delay must be true or false"),
        ("mode = 3", "mode must be a string"),
        ('mode = "position"', "mode must be 'jtc' or 'ltc'"),
        ("f_rfob_Hz = 1500.0", "Nyquist"),
        ("T_max = -1.0", "T_max must be > 0"),
        ("prewarp_above_Hz = true", 'prewarp_above_Hz must be a number (or "none")'),
        ("K_P = 1.0", "K_P = 1.0 is derived"),
        ("[torque_pi]\nK_i = 3.0", "torque_pi.K_i = 3.0 is derived"),
        ("[torque_pi]\nK_d = 3.0", "unknown key(s) ['K_d'] in torque_pi"),
        ('[nominal]\neps = "6 parsecs"', "unit 'parsecs' is not a unit of eps"),
        ("[nominal]\nJ_M = -1.0", "J_M must be > 0"),
        ('[velocity]\nmethod = "kalman"', "velocity must be one of"),
        ("[velocity]\ncutoff = 5.0", "unknown key(s) ['cutoff'] in [velocity]"),
        ("nominal = 3", "nominal must be a table"),
        ("dt = ", "malformed TOML"),
    ],
)
def test_bad_files_are_one_line_errors_naming_file_and_key(
    tmp_path: Path, text: str, expected: str
) -> None:
    path = _toml(tmp_path, text + "\n")
    with pytest.raises(ParameterError) as info:
        load_design(path)
    msg = str(info.value)
    assert expected in msg and str(path) in msg and "\n" not in msg, msg


def test_derived_values_written_by_hand_may_round(tmp_path: Path) -> None:
    design = ControllerDesign()
    data = design.to_dict()
    data["K_P"] = float(f"{design.K_P:.15g}")
    assert design_from_mapping(data) == design
    data["K_P"] = design.K_P * (1.0 + 1e-9)
    with pytest.raises(ParameterError, match="K_P"):
        design_from_mapping(data)


def test_file_names_and_json(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match=r"\.toml or \.json"):
        load_design(tmp_path / "design.yaml")
    with pytest.raises(ParameterError, match="cannot read design file"):
        load_design(tmp_path / "missing.toml")
    with pytest.raises(ParameterError, match=r"\.toml or \.json"):
        save_design(ControllerDesign(), tmp_path / "design.txt")
    with pytest.raises(ParameterError, match="cannot write"):
        save_design(ControllerDesign(), tmp_path / "no" / "design.toml")
    p = tmp_path / "design.json"
    p.write_text(json.dumps({"T_max": None}), encoding="utf-8")
    with pytest.raises(ParameterError, match="T_max must be a number"):
        load_design(p)
    p.write_text(json.dumps({"prewarp_above_Hz": None, "T_max": math.inf}), encoding="utf-8")
    assert load_design(p) == ControllerDesign(prewarp_above_Hz=None)
    p.write_text("[1, 2]", encoding="utf-8")
    with pytest.raises(ParameterError, match="table of settings"):
        load_design(p)
