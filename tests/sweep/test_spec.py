"""Sweep specs: units, validation with one-line errors, the built-in specs, the CLI's bad inputs.

Reference values: unit factors by definition (1 mrad = 1e-3 rad, 1 kHz = 1e3 Hz,
1 g cm^2 = 1e-7 kg m^2), Table I (`PlantParams` defaults) for relative ranges.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from twoinertia.cli import main
from twoinertia.errors import ParameterError
from twoinertia.params import PlantParams
from twoinertia.sweep import BUILTIN, load_spec, spec_from_mapping
from twoinertia.sweep import runner as sweep_runner
from twoinertia.sweep.spec import parse_quantity

TABLE_I = PlantParams()


def _doc(**changes):
    doc = {
        "scenario": "sine",
        "sampling": "grid",
        "parameters": {"eps": {"range": ["0 mrad", "12 mrad"], "points": 3}},
    }
    doc.update(changes)
    return doc


def test_units_convert_to_the_parameter_unit() -> None:
    spec = spec_from_mapping(
        _doc(
            parameters={
                "eps": {"values": ["6 mrad", 0.003, "0.5 deg"]},
                "f_pd_Hz": {"values": ["0.01 kHz", 100]},
                "J_L": {"values": ["10500 g cm^2", "-50 %"]},
            },
            settings={"duration_s": "500 ms"},
        )
    )
    eps, f_pd, J_L = spec.axes
    assert eps.values == (6e-3, 0.003, 0.5 * math.pi / 180.0)
    assert f_pd.values == (10.0, 100.0)
    assert J_L.values == pytest.approx((10500e-7, 0.5 * TABLE_I.J_L), rel=1e-15)
    assert spec.settings == {"duration_s": 0.5}


def test_a_relative_range_is_around_the_default() -> None:
    spec = spec_from_mapping(
        _doc(sampling="lhs", n=10, parameters={"K": {"range": ["-30 %", "30 %"]}})
    )
    (k,) = spec.axes
    assert (k.low, k.high) == pytest.approx((0.7 * TABLE_I.K, 1.3 * TABLE_I.K), rel=1e-15)


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"scenrio": "sine"}, r"unknown key\(s\) \['scenrio'\]"),
        ({"scenario": "ramp"}, "scenario 'ramp' does not exist; known scenarios"),
        ({"sampling": "sobol"}, "sampling must be one of"),
        ({"sampling": "random"}, "random sampling needs n ="),
        ({"n": 5}, "n is for random and lhs"),
        ({"parameters": {"epsilon": {"values": [1]}}}, r"\[parameters.epsilon\]: unknown param"),
        ({"parameters": {"eps": {"range": ["0 Hz", "1 Hz"], "points": 2}}}, "unit 'Hz' is not"),
        ({"parameters": {"eps": {"range": ["6 mrad", "6 mrad"], "points": 2}}}, "is empty"),
        ({"parameters": {"eps": {"range": ["6 mrad", "1 mrad"], "points": 2}}}, "is empty"),
        ({"parameters": {"eps": {"values": []}}}, "non-empty list"),
        ({"parameters": {"eps": {"range": [0, 1]}}}, "a grid needs points"),
        ({"parameters": {"eps": {"range": [0, 1], "points": 3, "step": 1}}}, r"'step'"),
        ({"parameters": {"eps": {"range": [0, 1], "points": 3, "scale": "log"}}}, "low > 0"),
        ({"parameters": {"compensation": {"range": [0, 1], "points": 2}}}, "explicit values"),
        ({"parameters": {"compensation": {"values": ["magic"]}}}, "must be one of"),
        ({"parameters": {}}, r"no \[parameters\]"),
        ({"metrics": ["rms"]}, r"unknown metric\(s\) \['rms'\]"),
        ({"settings": {"eps_mrad": 6}}, "unknown setting 'eps_mrad'"),
        ({"settings": {"bench": "yes"}}, "bench must be true or false"),
        ({"settings": {"eps": "6 mrad"}}, "also fixed in"),
        ({"map": {"x": "K"}}, r"\[map\] x = 'K' is not a swept parameter"),
        ({"seed": -1}, "seed must be an integer"),
        ({"chunk_size": 0}, "chunk_size must be an integer"),
    ],
)
def test_bad_specs_give_one_line_errors(changes: dict, match: str) -> None:
    with pytest.raises(ParameterError, match=match) as info:
        spec_from_mapping(_doc(**changes), source="s.toml")
    assert "\n" not in str(info.value) and str(info.value).startswith("s.toml: ")


def test_parse_quantity_rejects_non_numbers() -> None:
    with pytest.raises(ParameterError, match="cannot read a number"):
        parse_quantity("x", "six mrad", "rad")
    with pytest.raises(ParameterError, match="not a number"):
        parse_quantity("x", True, "rad")
    with pytest.raises(ParameterError, match="not finite"):
        parse_quantity("x", "inf rad", "rad")


@pytest.mark.parametrize("name", BUILTIN)
def test_builtin_specs_load(name: str) -> None:
    spec = load_spec(name)
    assert spec.name == name and spec.description
    assert spec.map["x"] in {a.name for a in spec.axes}
    assert len(spec.fingerprint) == 64 and load_spec(name).fingerprint == spec.fingerprint


def test_the_fingerprint_changes_with_the_runs() -> None:
    a = spec_from_mapping(_doc())
    b = spec_from_mapping(_doc(seed=1))
    c = spec_from_mapping(_doc(), source="other.toml")
    assert a.fingerprint != b.fingerprint and a.fingerprint == c.fingerprint


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('scenario = "sine"\n[parameters]\neps = { range = [0, 1e-3], points = 2 }\n', None),
        ("scenario = \n", "malformed TOML"),
        ('scenario = "nope"\n', "does not exist"),
    ],
)
def test_cli_bad_spec_exit_2_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, match: str | None
) -> None:
    spec = _write(tmp_path, text)
    out = tmp_path / "out"
    if match is None:  # a good spec with a bad option: the option is checked first
        argv = ["sweep", str(spec), "--out", str(out), "--scheduler", "localhost:8786"]
        match = "tcp://HOST:PORT"
    else:
        argv = ["sweep", str(spec), "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("twoinertia: error: ") and err.count("\n") == 1 and match in err
    assert not out.exists()


def test_cli_unreachable_scheduler_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import socket

    with socket.socket() as s:  # a port on loopback nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setattr(sweep_runner, "CONNECT_TIMEOUT_S", 1.0)
    out = tmp_path / "out"
    argv = ["sweep", "ksig_vs_eps", "--out", str(out), "--scheduler", f"tcp://127.0.0.1:{port}"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "no dask scheduler answered within 1 s" in err and err.count("\n") == 1
    assert not out.exists()


def test_cli_unknown_spec_name(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "ksig"]) == 2
    assert "neither a .toml file nor a built-in map" in capsys.readouterr().err


def test_cli_list(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "--list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out] == list(BUILTIN)
