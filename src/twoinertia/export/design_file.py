"""Controller design files: a `ControllerDesign` as TOML or JSON, read back exactly.

A design file is `ControllerDesign.to_dict` written out (TOML for a ``.toml``
file, JSON for ``.json``): the design's settings at the top level
(``dt``, ``f_vel_Hz``, ..., ``compensation``, ``mode``, ``T_max``, ``delay``), the
nominal plant as the table ``nominal`` (the keys, units and unit spellings of a
parameter file's ``[plant]``, `twoinertia.params`), the velocity
estimator as the table ``velocity`` (``method``, ``cutoff_Hz``) and the fault
supervisor as the table ``supervisor`` (the fields of
`twoinertia.supervisor.Supervisor`)::

    dt = 0.0005                # s
    f_vel_Hz = 50.2377286301916
    compensation = "inverse_dead_zone"
    mode = "jtc"
    T_max = inf                # N m; inf: no limit
    delay = true
    prewarp_above_Hz = 100.0   # Hz; "none" (JSON null): never
    [nominal]
    J_M = 0.00105
    ...
    [velocity]
    method = "pseudo"
    cutoff_Hz = 500.0
    [supervisor]
    enabled = true
    omega_max = 1000.0         # rad/s
    ...

A missing setting takes the `ControllerDesign` default; an unknown key or a
value of the wrong type is an error naming the file and the key, and the
design is validated as `ControllerDesign` validates it. The derived values
``to_dict`` adds (``K_P``, ``tau_p``, the table ``torque_pi``) may be present,
for the reader; they are not inputs, so each must equal what the settings
give (within 1e-12 relative): change the settings instead. `save_design`
writes every number with `repr`, so `load_design` gives back an equal design
with the same coefficient vector bit for bit.
"""

from __future__ import annotations

import json
import math
import os
import sys
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any

from twoinertia._files import atomic_write
from twoinertia.controller import SETTINGS, ControllerDesign
from twoinertia.errors import ParameterError
from twoinertia.params import PlantParams, check_type, params_from_mapping
from twoinertia.sensors import VelocityEstimator
from twoinertia.supervisor import Supervisor

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["design_from_mapping", "design_to_toml", "load_design", "save_design"]

_UNITS = {name: s.unit or "-" for name, s in SETTINGS.items()}
_UNITS["T_max"] += "; inf: no limit"
_UNITS["prewarp_above_Hz"] += '; "none": never'
_TABLES = ("nominal", "velocity", "supervisor")
_SUPERVISOR_UNITS = {"omega_max": "rad/s", "friction_Nm": "N m", "hold_s": "s", "ramp_s": "s"}
_DERIVED_TOL = 1e-12  # relative: K_P, tau_p and torque_pi written by save_design are exact
_NEVER = "none"


def _settings() -> dict[str, Any]:
    """Setting name -> default of the `ControllerDesign` fields a file may hold."""
    out = {}
    for f in fields(ControllerDesign):
        if f.init and f.name not in _TABLES:
            out[f.name] = f.default if f.default is not MISSING else None
    return out


def _value(source: str, key: str, raw: Any, default: Any) -> Any:
    """``raw`` checked against the type of the setting's default."""
    where = f"{source}: {key}"
    if key == "prewarp_above_Hz" and (raw is None or raw == _NEVER):
        return None
    if isinstance(default, bool):
        if not isinstance(raw, bool):
            raise ParameterError(f"{where} must be true or false, got {raw!r}")
        return raw
    if isinstance(default, str):
        if not isinstance(raw, str):
            raise ParameterError(f"{where} must be a string, got {raw!r}")
        return raw
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        never = f' (or "{_NEVER}")' if key == "prewarp_above_Hz" else ""
        raise ParameterError(f"{where} must be a number{never}, got {raw!r}")
    return float(raw)


def _table(source: str, data: dict[str, Any], name: str) -> dict[str, Any]:
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise ParameterError(f"{source}: {name} must be a table ([{name}]), got {table!r}")
    return table


def _check_derived(source: str, design: ControllerDesign, data: dict[str, Any]) -> None:
    """The derived values of `ControllerDesign.to_dict`, if given, must be the design's."""
    expected: dict[str, Any] = {"K_P": design.K_P, "tau_p": design.tau_p}
    given: dict[str, Any] = {k: data[k] for k in expected if k in data}
    pi = _table(source, data, "torque_pi")
    unknown = sorted(set(pi) - set(design.torque_pi))
    if unknown:
        raise ParameterError(
            f"{source}: unknown key(s) {unknown} in torque_pi; known: {list(design.torque_pi)}"
        )
    for k, v in pi.items():
        expected[f"torque_pi.{k}"] = design.torque_pi[k]
        given[f"torque_pi.{k}"] = v
    for key, v in given.items():
        want = expected[key]
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float))
            or not math.isclose(v, want, rel_tol=_DERIVED_TOL)
        ):
            raise ParameterError(
                f"{source}: {key} = {v!r} is derived and the settings give {want!r}; "
                "remove it or change the settings it is computed from"
            )


def design_from_mapping(data: dict[str, Any], *, source: str = "design") -> ControllerDesign:
    """Build a `ControllerDesign` from the mapping of a design file (module docstring).

    Parameters
    ----------
    data : dict
        Settings, the tables ``nominal`` and ``velocity``, optionally the derived values.
    source : str
        Named in error messages (the file).

    Returns
    -------
    ControllerDesign
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: a design file holds a table of settings, got {data!r}")
    settings = _settings()
    known = {*settings, *_TABLES, "K_P", "tau_p", "torque_pi"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ParameterError(
            f"{source}: unknown key(s) {unknown}; known: {sorted(settings)} and the tables "
            f"{list(_TABLES)}"
        )
    kwargs: dict[str, Any] = {
        k: _value(source, k, data[k], settings[k]) for k in settings if k in data
    }
    try:
        kwargs["nominal"] = params_from_mapping(
            _table(source, data, "nominal"), source=f"{source} [nominal]"
        )
        velocity = _table(source, data, "velocity")
        extra = sorted(set(velocity) - {"method", "cutoff_Hz"})
        if extra:
            raise ParameterError(
                f"unknown key(s) {extra} in [velocity]; known: ['method', 'cutoff_Hz']"
            )
        kwargs["velocity"] = VelocityEstimator(**velocity)
        supervisor = _table(source, data, "supervisor")
        known_sup = [f.name for f in fields(Supervisor)]
        extra = sorted(set(supervisor) - set(known_sup))
        if extra:
            raise ParameterError(f"unknown key(s) {extra} in [supervisor]; known: {known_sup}")
        kwargs["supervisor"] = Supervisor(**supervisor)
        design = ControllerDesign(**kwargs)
    except (ParameterError, TypeError) as exc:
        msg = str(exc)
        raise ParameterError(msg if msg.startswith(source) else f"{source}: {msg}") from None
    _check_derived(source, design, data)
    return design


def load_design(path: str | os.PathLike[str]) -> ControllerDesign:
    """Read a design file (``.toml`` or ``.json``; module docstring) into a `ControllerDesign`.

    Parameters
    ----------
    path : str or PathLike
        The file.

    Returns
    -------
    ControllerDesign
    """
    p = Path(path)
    if p.suffix not in (".toml", ".json"):
        raise ParameterError(f"design file {p} must end in .toml or .json")
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError(f"cannot read design file {p}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text) if p.suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, ValueError) as exc:
        kind = "TOML" if p.suffix == ".toml" else "JSON"
        raise ParameterError(f"{p}: malformed {kind}: {exc}") from None
    return design_from_mapping(data, source=str(p))


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string
    if v is None:
        return json.dumps(_NEVER)
    return repr(float(v))  # 'inf' is TOML's infinity


def design_to_toml(design: ControllerDesign, comments: list[str] | None = None) -> str:
    """The design file text of ``design`` (TOML, every number exact).

    Parameters
    ----------
    design : ControllerDesign
        The controller.
    comments : list of str, optional
        Lines written as ``#`` comments at the top.

    Returns
    -------
    str
    """
    d = design.to_dict()
    lines = ["# twoinertia controller design (SI units; twoinertia.export.design_file)"]
    lines += [f"# {c}" for c in comments or []]
    for key in _settings():
        unit = f"  # {_UNITS[key]}" if key in _UNITS else ""
        lines.append(f"{key} = {_toml_value(d[key])}{unit}")
    lines += ["", "# derived from the settings above, for the reader (checked on reading)"]
    lines += [f"K_P = {d['K_P']!r}  # N m s/rad", f"tau_p = {d['tau_p']!r}  # s"]
    units = PlantParams.units()
    lines += ["", "# the nominal plant (keys and units of a parameter file's [plant])", "[nominal]"]
    lines += [f"{k} = {float(v)!r}  # {units[k]}" for k, v in d["nominal"].items()]
    lines += ["", "[velocity]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in d["velocity"].items()]
    lines += ["", "# the fault supervisor (twoinertia.supervisor)", "[supervisor]"]
    for k, v in d["supervisor"].items():
        unit = f"  # {_SUPERVISOR_UNITS[k]}" if k in _SUPERVISOR_UNITS else ""
        text = repr(v) if isinstance(v, int) and not isinstance(v, bool) else _toml_value(v)
        lines.append(f"{k} = {text}{unit}")
    lines += ["", "[torque_pi]  # derived (checked on reading)"]
    lines += [f"{k} = {float(v)!r}" for k, v in d["torque_pi"].items()]
    return "\n".join(lines) + "\n"


def save_design(
    design: ControllerDesign, path: str | os.PathLike[str], comments: list[str] | None = None
) -> Path:
    """Write ``design`` as a design file, atomically: TOML for ``.toml``, JSON for ``.json``.

    Parameters
    ----------
    design : ControllerDesign
        The controller.
    path : str or PathLike
        The file; `load_design` reads it back into an equal design.
    comments : list of str, optional
        Comment lines at the top of a TOML file (JSON has no comments).

    Returns
    -------
    Path
        ``path``.
    """
    check_type("design", design, ControllerDesign)
    p = Path(path)
    if p.suffix == ".toml":
        text = design_to_toml(design, comments)
    elif p.suffix == ".json":
        text = json.dumps(design.to_dict(), indent=2) + "\n"  # inf as Infinity (Python's json)
    else:
        raise ParameterError(f"design file {p} must end in .toml or .json")
    try:
        return atomic_write(p, text)
    except OSError as exc:
        raise ParameterError(f"cannot write {p}: {exc.strerror or exc}") from None
