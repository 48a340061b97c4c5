"""Tests of `twoinertia.params`: validation, replace(), TOML round trip and units."""

from __future__ import annotations

import dataclasses
import math
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from twoinertia.limits import ENVELOPE, PlausibilityWarning
from twoinertia.params import ParameterError, PlantParams, load_params, save_params

# Provenance: Table I of the paper; eps = 6.0 mrad from Section II-C.
TABLE_I = {"J_M": 1.05e-3, "J_L": 1.05e-3, "D_M": 1.0e-2, "D_L": 1.0e-2, "K": 99.0}
EPS_PAPER = 6.0e-3
FIELDS = [f.name for f in dataclasses.fields(PlantParams)]
POSITIVE = ("J_M", "J_L", "K")
NONNEGATIVE = ("D_M", "D_L", "eps", "c_contact")
# "6 mrad" is 6 * 1e-3 in floating point: one rounding away from 6e-3.
RTOL_UNIT = 4 * np.finfo(float).eps


def _write(tmp_path: Path, text: str, name: str = "p.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- defaults


def test_defaults_are_table_I_and_paper_eps() -> None:
    p = PlantParams()
    for name, value in TABLE_I.items():
        assert getattr(p, name) == value, name
    assert p.eps == EPS_PAPER
    assert p.c_contact == 0.0
    assert set(FIELDS) == set(TABLE_I) | {"eps", "c_contact"}


def test_params_are_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        PlantParams().K = 1.0  # type: ignore[misc]


def test_numbers_are_stored_as_float() -> None:
    p = PlantParams(K=100, J_M=np.float32(2e-3), eps=np.int64(0))
    assert type(p.K) is float and p.K == 100.0
    assert type(p.J_M) is float
    np.testing.assert_allclose(p.J_M, 2e-3, rtol=1e-7)  # float32 precision
    assert type(p.eps) is float and p.eps == 0.0


# --------------------------------------------------------------------------- validation

BAD_VALUES = [
    pytest.param(math.nan, id="nan"),
    pytest.param(math.inf, id="inf"),
    pytest.param(-math.inf, id="-inf"),
    pytest.param(np.float64(math.nan), id="np-nan"),
    pytest.param("1.0", id="str"),
    pytest.param(True, id="bool"),
    pytest.param(np.bool_(True), id="np-bool"),
    pytest.param(None, id="None"),
    pytest.param(1.0 + 0j, id="complex"),
    pytest.param([1.0], id="list"),
]


@pytest.mark.parametrize("value", BAD_VALUES)
@pytest.mark.parametrize("name", FIELDS)
def test_every_field_rejects_non_finite_and_wrong_types(name: str, value: object) -> None:
    with pytest.raises(ValueError, match=rf"\b{name}\b") as info:
        PlantParams(**{name: value})
    assert isinstance(info.value, ParameterError)


@pytest.mark.parametrize(
    ("name", "value"),
    [(n, v) for n in POSITIVE for v in (0.0, -0.0, -1e-12, -1.0)]
    + [(n, v) for n in NONNEGATIVE for v in (-1e-300, -1.0)],
)
def test_out_of_range_values_are_rejected_naming_the_field(name: str, value: float) -> None:
    with pytest.raises(ParameterError, match=rf"\b{name}\b"):
        PlantParams(**{name: value})


@pytest.mark.parametrize("name", NONNEGATIVE)
def test_zero_is_allowed_where_the_range_is_closed(name: str) -> None:
    assert getattr(PlantParams(**{name: 0.0}), name) == 0.0


def test_replace_changes_one_field_and_validates() -> None:
    p = PlantParams()
    q = p.replace(K=150.0, eps=1e-3)
    assert (q.K, q.eps) == (150.0, 1e-3)
    assert {n: getattr(q, n) for n in FIELDS if n not in ("K", "eps")} == {
        n: getattr(p, n) for n in FIELDS if n not in ("K", "eps")
    }
    assert p.K == 99.0  # the original is untouched
    with pytest.raises(ParameterError, match="J_L"):
        p.replace(J_L=-1.0)
    with pytest.raises(ParameterError, match="stiffness"):
        p.replace(stiffness=1.0)


# --------------------------------------------------------------------------- TOML

# The representable domain (twoinertia.limits.check_representable: rates K/J, D/J with finite,
# normal squares) holds every combination of values within 1e-60 .. 1e60.
positive = st.floats(min_value=1e-60, max_value=1e60, allow_nan=False, allow_infinity=False)
nonnegative = st.one_of(st.just(0.0), positive)


@settings(max_examples=60, deadline=None)
@given(
    J_M=positive,
    J_L=positive,
    D_M=nonnegative,
    D_L=nonnegative,
    K=positive,
    eps=nonnegative,
    c_contact=nonnegative,
)
def test_save_load_round_trip_is_exact(**values: float) -> None:
    p = PlantParams(**values)
    with tempfile.TemporaryDirectory() as d, warnings.catch_warnings():
        # Most drawn plants are implausible (outside limits.ENVELOPE): loaded with force.
        warnings.simplefilter("ignore", PlausibilityWarning)
        path = Path(d) / "plant.toml"
        save_params(p, path)
        q = load_params(path, force=True)
    assert q == p


def test_saved_file_has_one_plant_table(tmp_path: Path) -> None:
    path = tmp_path / "plant.toml"
    save_params(PlantParams(), path)
    text = path.read_text(encoding="utf-8")
    assert text.count("[") == 1 and "[plant]" in text


def test_missing_keys_take_defaults(tmp_path: Path) -> None:
    p = load_params(_write(tmp_path, "[plant]\nK = 150\n"))
    assert p == PlantParams(K=150.0)


@pytest.mark.parametrize(
    ("key", "text", "expected"),
    [
        ("eps", '"6 mrad"', 6e-3),
        ("eps", '"6.0e-3 rad"', 6e-3),
        ("eps", '"6000 urad"', 6e-3),
        ("eps", '"0.5 deg"', 0.5 * math.pi / 180.0),
        ("eps", '"6e-3"', 6e-3),  # a bare number in a string is in the SI unit
        ("J_M", '"1.05e-3 kg m^2"', 1.05e-3),
        ("J_L", '"1.05e4 g cm^2"', 1.05e-3),
        ("K", '"99 Nm/rad"', 99.0),
        ("D_M", '"0.01 N m s/rad"', 1e-2),
        ("c_contact", '"0.02 Nms/rad"', 2e-2),
    ],
)
def test_unit_strings_convert_to_SI(tmp_path: Path, key: str, text: str, expected: float) -> None:
    p = load_params(_write(tmp_path, f"[plant]\n{key} = {text}\n"))
    np.testing.assert_allclose(getattr(p, key), expected, rtol=RTOL_UNIT, atol=0.0)


def test_unknown_key_is_named_with_the_file(tmp_path: Path) -> None:
    path = _write(tmp_path, "[plant]\nK = 99\nstifness = 3\n")
    with pytest.raises(ParameterError, match="stifness") as info:
        load_params(path)
    assert str(path) in str(info.value)


def test_unknown_unit_is_named_with_the_key_and_file(tmp_path: Path) -> None:
    path = _write(tmp_path, '[plant]\neps = "6 furlong"\n')
    with pytest.raises(ParameterError, match="furlong") as info:
        load_params(path)
    msg = str(info.value)
    assert "eps" in msg and str(path) in msg


def test_unit_of_another_quantity_is_rejected(tmp_path: Path) -> None:
    path = _write(tmp_path, '[plant]\nK = "6 mrad"\n')
    with pytest.raises(ParameterError, match=r"\bK\b.*mrad"):
        load_params(path)


def test_unreadable_number_in_a_string_is_named(tmp_path: Path) -> None:
    path = _write(tmp_path, '[plant]\nJ_M = "heavy kg m^2"\n')
    with pytest.raises(ParameterError, match="J_M") as info:
        load_params(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[plant]\nK = -1.0\n", "K"),
        ("[plant]\nJ_L = 0\n", "J_L"),
        ("[plant]\nD_M = true\n", "D_M"),
        ("[plant]\neps = nan\n", "eps"),
        ("[plant]\nc_contact = -inf\n", "c_contact"),
        ('[plant]\nD_L = "-1 N m s/rad"\n', "D_L"),
    ],
)
def test_bad_values_in_a_file_name_the_key_and_file(tmp_path: Path, text: str, key: str) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(ParameterError, match=rf"\b{key}\b") as info:
        load_params(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    ("text", "what"),
    [
        ("[plant\nK = 99\n", "malformed TOML"),
        ("[plant]\nK = = 99\n", "malformed TOML"),
        ("", "no [plant] table"),
        ("# only a comment\n", "no [plant] table"),
        ("plant = 3\n", "no [plant] table"),
        ("[plant]\nK = 99\n[controller]\nK_p = 1\n", "controller"),
        ("K = 99\n[plant]\nJ_M = 1e-3\n", "'K'"),
    ],
    ids=["unclosed", "double-equals", "empty", "comment", "plant-not-table", "extra", "top-key"],
)
def test_file_structure_errors_name_the_file(tmp_path: Path, text: str, what: str) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(ParameterError) as info:
        load_params(path)
    msg = str(info.value)
    assert str(path) in msg
    assert what in msg


def test_missing_file_is_a_parameter_error_naming_it(tmp_path: Path) -> None:
    path = tmp_path / "nope.toml"
    with pytest.raises(ParameterError, match="nope.toml"):
        load_params(path)


def test_uncertainty_table_round_trips_and_is_checked(tmp_path):
    from twoinertia.params import load_uncertainty

    p = PlantParams(K=120.0, eps=4e-3)
    std = {"K": 0.5, "eps": 2e-5}
    path = tmp_path / "u.toml"
    save_params(p, path, uncertainty=std, comments=["from a test"])
    assert load_params(path) == p
    assert load_uncertainty(path) == std
    save_params(p, tmp_path / "plain.toml")
    assert load_uncertainty(tmp_path / "plain.toml") == {}
    for body, what in (
        ("[uncertainty]\nstiffness = 1\n", "stiffness"),
        ("[uncertainty]\nK = -1\n", "K"),
        ('[uncertainty]\neps = "2 parsec"\n', "parsec"),
        ("uncertainty = 3\n", "uncertainty must be a table"),
    ):
        bad = tmp_path / "bad.toml"
        bad.write_text(
            "[plant]\nK = 99\n" + body if body.startswith("[") else body + "[plant]\nK = 99\n"
        )
        with pytest.raises(ParameterError, match=what) as info:
            load_params(bad)
        assert str(bad) in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(ParameterError, match="unknown uncertainty key"):
        save_params(p, path, uncertainty={"stiffness": 1.0})


# --------------------------------------------------------------------------- limits


@pytest.mark.parametrize(
    ("values", "culprit"),
    [
        ({"K": 1e300}, "K"),  # K/J_M = 9.5e302: its square overflows
        ({"J_M": 1e-300}, "J_M"),  # 1/J_M = 1e300
        ({"J_L": 1e-200}, "J_L"),
        ({"J_M": 1e300, "J_L": 1e300}, "J_M"),  # K/J = 1e-298: its square underflows
        ({"D_L": 1e200}, "D_L"),
    ],
)
def test_plants_whose_model_rates_overflow_are_refused(values: dict, culprit: str) -> None:
    with pytest.raises(ParameterError, match=rf"^{culprit} = .*(over|under)flows") as info:
        PlantParams(**values)
    assert "--force" not in str(info.value)  # a hard limit: forcing cannot help


def test_the_edge_of_the_representable_domain() -> None:
    # Provenance: sqrt(max float) = 1.34e154; K/J just below it is kept.
    assert PlantParams(K=1e151, J_M=1e-3, J_L=1e-3).K == 1e151
    with pytest.raises(ParameterError):
        PlantParams(K=1e152, J_M=1e-3, J_L=1e-3)


@pytest.mark.parametrize("name", FIELDS)
def test_files_outside_the_envelope_fail_unless_forced(tmp_path: Path, name: str) -> None:
    rng = ENVELOPE[name]
    value = 10 * rng.hi  # representable for every field at the Table I inertias
    path = _write(tmp_path, f"[plant]\n{name} = {value!r}\n")
    with pytest.raises(ParameterError, match=rf"{name} = .* outside .*--force") as info:
        load_params(path)
    assert str(path) in str(info.value) and rng.text() in str(info.value)
    with pytest.warns(PlausibilityWarning, match=name):
        assert getattr(load_params(path, force=True), name) == value


def test_the_envelope_holds_table_I_and_the_paper_eps(tmp_path: Path) -> None:
    for name, rng in ENVELOPE.items():
        assert getattr(PlantParams(), name) in rng, name
    save_params(PlantParams(), tmp_path / "p.toml")
    assert load_params(tmp_path / "p.toml") == PlantParams()  # no warning: warnings are errors


@pytest.mark.parametrize(
    ("raw", "what"),
    [
        (b"\x89PNG\r\n\x1a\n\x00\x00", "not a text file"),
        (bytes(range(256)), "not a text file"),
        (b"[plant]\nK = 1e999\n", "K"),
        (b"[plant]\nK = 1" + b"0" * 400 + b"\n", "K"),  # an int beyond the float range
        ("\ufeff[plant]\nK = 150\n".encode(), None),  # a byte-order mark is accepted
    ],
    ids=["png", "all-bytes", "inf-literal", "huge-int", "bom"],
)
def test_binary_and_overflowing_files(tmp_path: Path, raw: bytes, what: str | None) -> None:
    path = tmp_path / "p.toml"
    path.write_bytes(raw)
    if what is None:
        assert load_params(path).K == 150.0
        return
    with pytest.raises(ParameterError, match=what) as info:
        load_params(path)
    assert str(path) in str(info.value)
