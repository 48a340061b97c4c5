"""Sweep specifications: the TOML file (or built-in name) that says what to run.

A spec names a scenario (`twoinertia.sweep.scenarios`), the parameters it
sweeps and how they are sampled, the metrics kept and a seed::

    name = "ksig_vs_eps"                # optional (default: the file name)
    description = "..."                 # optional
    scenario = "sine"                   # sine | step | disturbance | loop
    sampling = "grid"                   # grid | random | lhs (Latin hypercube)
    n = 2000                            # number of runs (random, lhs)
    seed = 0                            # of the sampling
    chunk_size = 2000                   # runs per task and per Parquet file
    metrics = ["rms_error_Nm"]          # optional: default every metric of the scenario

    [settings]                          # fixed settings of the scenario
    bench = true
    f_pd_Hz = "10 Hz"

    [parameters]                        # the swept parameters
    eps = { range = ["0 mrad", "12 mrad"], points = 25 }          # grid: points, or
    compensation = { values = ["none", "inverse_dead_zone"] }     # grid: explicit values
    J_L = { range = ["-50 %", "50 %"] }                           # random/lhs: range only
    f_torque_Hz = { range = [5, 40], points = 8, scale = "log" }

    [map]                               # optional: what the summary page draws
    x = "eps"
    y = "K_sig"
    overlay = "ksig_rule"               # ksig_rule | ms_region | none

Values are numbers in the parameter's unit (the unit its name ends in, or SI:
`twoinertia.sweep.scenarios.KNOBS`), or strings ``"<number> <unit>"`` in a unit
of the same quantity (``"6 mrad"``, ``"0.5 kHz"``, ``"20 ms"``), or ``"<p> %"``:
the parameter's default times ``1 + p/100``. Every error is one line naming the
file, the table, the key and the fix (`twoinertia.errors.ParameterError`).
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from twoinertia.errors import ParameterError
from twoinertia.units import split_quantity, to_unit

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["Axis", "SweepSpec", "load_spec", "parse_quantity", "spec_from_mapping"]


_TOP_KEYS = (
    "name",
    "description",
    "scenario",
    "sampling",
    "n",
    "seed",
    "chunk_size",
    "metrics",
    "settings",
    "parameters",
    "map",
)
_AXIS_KEYS = ("range", "points", "values", "scale")
_MAP_KEYS = ("x", "y", "overlay")
SAMPLINGS = ("grid", "random", "lhs")
OVERLAYS = ("none", "ksig_rule", "ms_region")
MAX_RUNS = 10_000_000
DEFAULT_CHUNK = 2000


def parse_quantity(
    where: str, raw: Any, unit: str, default: Callable[[], float] | None = None
) -> float:
    """A number in ``unit`` from a spec value (number, ``"<x> <unit>"`` or ``"<p> %"``).

    Parameters
    ----------
    where : str
        Where the value sits, for the message (``"spec.toml: [parameters.eps]"``).
    raw : number or str
        The value as written.
    unit : str
        The parameter's unit (a key of `twoinertia.units.UNITS`).
    default : callable, optional
        Returns the parameter's default; called for ``"%"`` values only.

    Returns
    -------
    float
        The value in ``unit``.
    """
    if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
        raise ParameterError(f'{where}: {raw!r} is not a number; write e.g. 1.0 or "1.0 {unit}"')
    if isinstance(raw, str):
        number, given = split_quantity(where, raw, unit)
        if given == "%":
            if default is None:
                raise ParameterError(f"{where}: {raw!r} is relative but there is no default")
            value = default() * (1.0 + number / 100.0)
        else:
            value = to_unit(where, number, given, unit, also="%")
    else:
        value = float(raw)
    if not math.isfinite(value):
        raise ParameterError(f"{where}: {raw!r} is not finite")
    return value


@dataclass(frozen=True)
class Axis:
    """One swept parameter: an entry of the spec's ``[parameters]`` table.

    Either explicit ``values`` (grid sampling only) or the range ``low`` to
    ``high``, with ``points`` on a grid; `twoinertia.sweep.sampling` turns the
    axes into the runs' values.

    Attributes
    ----------
    name : str
        The parameter (`twoinertia.sweep.scenarios.KNOBS`).
    values : tuple or None
        Explicit values (grid), in the parameter's unit (numbers) or choices (str).
    low, high : float or None
        The range, in the parameter's unit.
    points : int or None
        Grid points over the range.
    scale : {'linear', 'log'}
        Spacing of grid points, or of random/LHS samples.
    """

    name: str
    values: tuple[Any, ...] | None = None
    low: float | None = None
    high: float | None = None
    points: int | None = None
    scale: str = "linear"


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification (module docstring).

    Attributes
    ----------
    name, description : str
        The spec's ``name`` (default: the stem of its file name) and ``description``
        (default empty), the title and text of the summary page; not part of the
        `fingerprint`.
    scenario : str
        The sweep scenario.
    sampling : {'grid', 'random', 'lhs'}
        How the parameter space is sampled.
    n : int or None
        Number of runs of random and LHS sampling.
    seed : int
        Seed of the sampling.
    chunk_size : int
        Runs per task (and per Parquet file).
    metrics : tuple of str
        The metrics kept.
    settings : dict
        Fixed settings (values in the setting's unit).
    axes : tuple of Axis
        The swept parameters.
    map : dict
        ``x``, ``y`` (axis names) and ``overlay`` of the summary page.
    source : str
        Where the spec came from (file or built-in name), for messages.
    """

    name: str
    scenario: str
    sampling: str
    axes: tuple[Axis, ...]
    metrics: tuple[str, ...]
    settings: dict[str, Any] = field(default_factory=dict)
    n: int | None = None
    seed: int = 0
    chunk_size: int = DEFAULT_CHUNK
    description: str = ""
    map: dict[str, str] = field(default_factory=dict)
    source: str = "spec"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (without ``source``)."""
        d = asdict(self)
        d.pop("source")
        d["axes"] = [{k: v for k, v in asdict(a).items() if v is not None} for a in self.axes]
        return d

    @property
    def fingerprint(self) -> str:
        """SHA-256 of what decides the runs and their columns (not the name, text or map)."""
        d = {k: v for k, v in self.to_dict().items() if k not in ("name", "description", "map")}
        text = json.dumps(d, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _int(where: str, raw: Any, lo: int, hi: int = MAX_RUNS) -> int:
    if isinstance(raw, bool) or not isinstance(raw, int) or not lo <= raw <= hi:
        raise ParameterError(f"{where} must be an integer in [{lo}, {hi}], got {raw!r}")
    return raw


def _axis(where: str, name: str, raw: Any, sampling: str, scenario: Any) -> Axis:
    from twoinertia.sweep.scenarios import KNOBS

    knob = KNOBS[name]
    if not isinstance(raw, dict):
        raise ParameterError(
            f"{where}: write a table, e.g. {name} = {{ range = [low, high], points = 5 }}"
        )
    unknown = sorted(set(raw) - set(_AXIS_KEYS))
    if unknown:
        raise ParameterError(f"{where}: unknown key(s) {unknown}; known: {list(_AXIS_KEYS)}")
    scale = raw.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise ParameterError(f"{where}: scale must be 'linear' or 'log', got {scale!r}")

    def default() -> Any:
        return scenario.default(name)

    if "values" in raw:
        if "range" in raw or "points" in raw:
            raise ParameterError(f"{where}: give either values or range (with points), not both")
        if sampling != "grid":
            raise ParameterError(
                f"{where}: explicit values need sampling = 'grid' (random and lhs draw "
                "from a range)"
            )
        vals = raw["values"]
        if not isinstance(vals, list) or not vals:
            raise ParameterError(f"{where}: values must be a non-empty list, got {vals!r}")
        parsed = tuple(knob.parse(f"{where} values", v, default) for v in vals)
        if len(set(parsed)) != len(parsed):
            raise ParameterError(f"{where}: values repeat ({list(vals)}); list each once")
        return Axis(name, values=parsed, scale=scale)
    if knob.kind != "float":
        raise ParameterError(
            f"{where}: {name} takes explicit values on a grid "
            f"(e.g. {name} = {{ values = {list(knob.example)} }})"
        )
    rng = raw.get("range")
    if not (isinstance(rng, list) and len(rng) == 2):
        raise ParameterError(f"{where}: range must be [low, high], got {rng!r}")
    low = knob.parse(f"{where} range", rng[0], default)
    high = knob.parse(f"{where} range", rng[1], default)
    if not low < high:
        raise ParameterError(
            f"{where}: range {rng} is empty (low {low:g} >= high {high:g} {knob.unit}); "
            "give low < high"
        )
    if scale == "log" and low <= 0.0:
        raise ParameterError(f"{where}: a log scale needs low > 0, got {low:g}")
    points = raw.get("points")
    if sampling == "grid":
        if points is None:
            raise ParameterError(f"{where}: a grid needs points = N (>= 2) with the range")
        points = _int(f"{where} points", points, 2)
    elif points is not None:
        raise ParameterError(
            f"{where}: points is for grids; {sampling} sampling draws n = ... runs over the range"
        )
    return Axis(name, low=float(low), high=float(high), points=points, scale=scale)


def spec_from_mapping(doc: dict[str, Any], source: str = "spec") -> SweepSpec:
    """Validate a parsed spec (a TOML document as a dict).

    Parameters
    ----------
    doc : dict
        The document (module docstring).
    source : str
        Its origin, prefixed to every message.

    Returns
    -------
    SweepSpec

    Raises
    ------
    ParameterError
        Any malformed or unknown key, unit, range, scenario, metric or setting.
    """
    from twoinertia.sweep.scenarios import SCENARIOS

    if not isinstance(doc, dict):
        raise ParameterError(f"{source}: a spec is a table of keys, got {type(doc).__name__}")
    unknown = sorted(set(doc) - set(_TOP_KEYS))
    if unknown:
        raise ParameterError(f"{source}: unknown key(s) {unknown}; known keys: {list(_TOP_KEYS)}")
    scen_name = doc.get("scenario")
    if scen_name is None:
        raise ParameterError(f"{source}: no scenario; write scenario = one of {list(SCENARIOS)}")
    if scen_name not in SCENARIOS:
        raise ParameterError(
            f"{source}: scenario {scen_name!r} does not exist; known scenarios: {list(SCENARIOS)}"
        )
    scenario = SCENARIOS[scen_name]
    sampling = doc.get("sampling", "grid")
    if sampling not in SAMPLINGS:
        raise ParameterError(
            f"{source}: sampling must be one of {list(SAMPLINGS)}, got {sampling!r}"
        )
    n = doc.get("n")
    if sampling == "grid":
        if n is not None:
            raise ParameterError(f"{source}: n is for random and lhs sampling; a grid has points")
    else:
        if n is None:
            raise ParameterError(f"{source}: {sampling} sampling needs n = <number of runs>")
        n = _int(f"{source}: n", n, 1)
    seed = _int(f"{source}: seed", doc.get("seed", 0), 0, 2**63 - 1)
    chunk = _int(f"{source}: chunk_size", doc.get("chunk_size", DEFAULT_CHUNK), 1, 1_000_000)
    for key in ("name", "description"):
        if key in doc and not isinstance(doc[key], str):
            raise ParameterError(f"{source}: {key} must be a string, got {doc[key]!r}")

    settings_raw = doc.get("settings", {})
    if not isinstance(settings_raw, dict):
        raise ParameterError(f"{source}: settings must be a table, written [settings]")
    settings = scenario.parse_settings(f"{source}: [settings]", settings_raw)

    params_raw = doc.get("parameters")
    if not isinstance(params_raw, dict) or not params_raw:
        raise ParameterError(
            f"{source}: no [parameters]; sweep at least one of {list(scenario.knobs)}"
        )
    axes = []
    for name, raw in params_raw.items():
        where = f"{source}: [parameters.{name}]"
        if name not in scenario.knobs:
            raise ParameterError(
                f"{where}: unknown parameter for scenario {scen_name!r}; "
                f"known: {', '.join(scenario.knobs)}"
            )
        if name in settings_raw:
            raise ParameterError(f"{where}: {name} is also fixed in [settings]; keep one")
        axes.append(_axis(where, name, raw, sampling, scenario))
    if sampling == "grid":
        total = math.prod(a.points or len(a.values or ()) for a in axes)
        if total > MAX_RUNS:
            raise ParameterError(f"{source}: the grid has {total} runs, more than {MAX_RUNS}")

    metrics = doc.get("metrics", list(scenario.metrics))
    if not (isinstance(metrics, list) and metrics and all(isinstance(m, str) for m in metrics)):
        raise ParameterError(f"{source}: metrics must be a non-empty list of names")
    bad = [m for m in metrics if m not in scenario.metrics]
    if bad:
        raise ParameterError(
            f"{source}: unknown metric(s) {bad} for scenario {scen_name!r}; "
            f"known: {', '.join(scenario.metrics)}"
        )

    map_raw = doc.get("map", {})
    if not isinstance(map_raw, dict):
        raise ParameterError(f"{source}: map must be a table, written [map]")
    unknown = sorted(set(map_raw) - set(_MAP_KEYS))
    if unknown:
        raise ParameterError(f"{source}: [map] unknown key(s) {unknown}; known: {list(_MAP_KEYS)}")
    names = [a.name for a in axes]
    for key in ("x", "y"):
        if key in map_raw and map_raw[key] not in names:
            raise ParameterError(
                f"{source}: [map] {key} = {map_raw[key]!r} is not a swept parameter; use one of "
                f"{names}"
            )
    overlay = map_raw.get("overlay", "none")
    if overlay not in OVERLAYS:
        raise ParameterError(f"{source}: [map] overlay must be one of {list(OVERLAYS)}")
    name = doc.get("name", Path(source).stem)
    return SweepSpec(
        name=name,
        scenario=scen_name,
        sampling=sampling,
        axes=tuple(axes),
        metrics=tuple(dict.fromkeys(metrics)),
        settings=settings,
        n=n,
        seed=seed,
        chunk_size=chunk,
        description=doc.get("description", ""),
        map={k: str(v) for k, v in map_raw.items()},
        source=source,
    )


def load_spec(spec: str | Path) -> SweepSpec:
    """A spec from a TOML file, or a built-in one by name (`twoinertia.sweep.maps.BUILTIN`).

    Parameters
    ----------
    spec : str or Path
        A path to a ``.toml`` file, or the name of a built-in spec.

    Returns
    -------
    SweepSpec
    """
    from twoinertia.sweep.maps import BUILTIN, builtin_path

    text_path = Path(spec)
    if str(spec) in BUILTIN and not text_path.exists():
        text_path = builtin_path(str(spec))
    elif text_path.suffix.lower() != ".toml":
        raise ParameterError(
            f"spec {str(spec)!r} is neither a .toml file nor a built-in map; "
            f"built-in: {', '.join(BUILTIN)} (twoinertia sweep --list)"
        )
    try:
        text = text_path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError(f"cannot read spec {text_path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ParameterError(f"spec {text_path} is not UTF-8 text") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{text_path}: malformed TOML: {exc}") from None
    return spec_from_mapping(doc, source=str(text_path))
