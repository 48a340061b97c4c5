"""A generic FMI 2.0 co-simulation FMU builder for fixed-step C models.

`build_fmu` takes a model's C sources, its model identifier and its variable
list (`FmuVariable`: name, causality, variability, unit, start) and writes an
FMU archive::

    modelDescription.xml              units, causality, the fixed step, SourceFiles
    binaries/<platform>/<id>.so       compiled here with the system C compiler
    sources/                          every .c and .h, to rebuild on other platforms

The FMI side is the generic wrapper ``templates/fmi2_cosim.c`` over the
vendored, unchanged FMI 2.0.5 headers (``vendor/fmi2/``, BSD-2-Clause, with
their notice). The model side is an *adapter*: a header (``FmuModel.adapter_header``)
defining the C type ``fmu_model`` and sources implementing the three
functions that ``fmu_model.h`` declares (reset, outputs, step; see that
template). Every Real variable lives in one array indexed by its value
reference, which ``fmu_model.h`` names ``FMU_VR_<name>``.

What every FMU built here promises: one fixed communication step
(``FmuModel.step_size``; a master that asks for another gets ``fmi2Error`` and a
logged reason), inputs held over each step (zero-order hold), no rollback, Real
variables only, and structural parameters (baked into the model's constants)
that reject any value but their start value.
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import re
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from twoinertia import __version__
from twoinertia._files import atomic_write
from twoinertia.errors import ParameterError

from .compiler import compile_shared, fmi_platform
from .csource import c_array, c_double, render

__all__ = [
    "FMI2_HEADERS",
    "FMI_UNITS",
    "FmuModel",
    "FmuVariable",
    "build_fmu",
    "fmi2_headers",
    "model_description",
    "wrapper_sources",
]

FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
# Project unit spelling -> (FMI unit name, SI base-unit exponents).
FMI_UNITS: dict[str, tuple[str, dict[str, int]]] = {
    "s": ("s", {"s": 1}),
    "Hz": ("Hz", {"s": -1}),
    "1/rad": ("1/rad", {"rad": -1}),
    "rad": ("rad", {"rad": 1}),
    "rad/s": ("rad/s", {"s": -1, "rad": 1}),
    "N m": ("N.m", {"kg": 1, "m": 2, "s": -2}),
    "N m/rad": ("N.m/rad", {"kg": 1, "m": 2, "s": -2, "rad": -1}),
    "N m s/rad": ("N.m.s/rad", {"kg": 1, "m": 2, "s": -1, "rad": -1}),
    "kg m^2": ("kg.m2", {"kg": 1, "m": 2}),
}
_CAUSALITY = {"parameter": 0, "input": 1, "output": 2}
_VARIABILITY = {
    "parameter": ("fixed",),
    "input": ("discrete", "continuous"),
    "output": ("discrete", "continuous"),
}
_C_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_FILE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*\.[ch]\Z")
_WRAPPER_HEADER = "fmu_model.h"
_WRAPPER_SOURCE = "fmi2_cosim.c"
DOCS = {
    "out": """
        out : str or PathLike
            The ``.fmu`` file (written atomically).
        """,
    "returns_out": """
        Returns
        -------
        Path
            ``out``.
        """,
}
"""Documentation the FMU builders of the models share (`twoinertia._docs.fill_doc`)."""


@dataclass(frozen=True)
class FmuVariable:
    """One Real variable of an FMU.

    Parameters
    ----------
    name : str
        A C identifier (the FMU uses the flat naming convention).
    causality : {"input", "output", "parameter"}
        FMI causality.
    unit : str
        A key of `FMI_UNITS` (the project's spelling, e.g. ``"N m"``) or ``""``.
    description : str
        One line for modelDescription.xml.
    start : float
        Start value of inputs and parameters (outputs are calculated).
    variability : str, optional
        ``"fixed"`` for parameters; ``"discrete"`` (default) or
        ``"continuous"`` for inputs; ``"continuous"`` (default) or
        ``"discrete"`` for outputs.
    structural : bool
        A parameter baked into the model's constants: the FMU refuses any
        other value than ``start``.
    depends_on : tuple of str
        Inputs an output depends on directly at the same communication point
        (feedthrough); empty when it depends on the state only.
    """

    name: str
    causality: str
    unit: str
    description: str
    start: float = 0.0
    variability: str | None = None
    structural: bool = False
    depends_on: tuple[str, ...] = ()

    @classmethod
    def structural_parameter(
        cls, name: str, unit: str, description: str, start: float
    ) -> FmuVariable:
        """A parameter baked into the model's constants: fixed, refusing any value but ``start``.

        Parameters
        ----------
        name, unit, description : str
            As for `FmuVariable`.
        start : float
            The value baked in.

        Returns
        -------
        FmuVariable
        """
        return cls(
            name,
            "parameter",
            unit,
            description,
            start=float(start),
            variability="fixed",
            structural=True,
        )

    def __post_init__(self) -> None:
        if not _C_NAME.match(self.name):
            raise ParameterError(f"FMU variable name {self.name!r} is not a C identifier")
        if self.causality not in _CAUSALITY:
            raise ParameterError(
                f"{self.name}: causality {self.causality!r} is not one of {sorted(_CAUSALITY)}"
            )
        allowed = _VARIABILITY[self.causality]
        if self.variability is None:
            default = "continuous" if self.causality == "output" else allowed[0]
            object.__setattr__(self, "variability", default)
        elif self.variability not in allowed:
            raise ParameterError(
                f"{self.name}: variability {self.variability!r} is not supported for a "
                f"{self.causality}; use one of {list(allowed)}"
            )
        if self.unit and self.unit not in FMI_UNITS:
            raise ParameterError(
                f"{self.name}: unit {self.unit!r} is unknown; use one of {sorted(FMI_UNITS)} or ''"
            )
        if not math.isfinite(float(self.start)):
            raise ParameterError(f"{self.name}: start must be finite, got {self.start!r}")
        if self.structural and self.causality != "parameter":
            raise ParameterError(f"{self.name}: only a parameter can be structural")
        if self.depends_on and self.causality != "output":
            raise ParameterError(f"{self.name}: only an output has dependencies")


@dataclass(frozen=True)
class FmuModel:
    """What `build_fmu` needs: identifier, variables, sources and the fixed step.

    Checked when built, so that `build_fmu` never compiles an inconsistent
    model: an identifier that is a C identifier, unique variable names,
    dependencies that name inputs, plain ``.c``/``.h`` source names other than
    the wrapper's and the FMI headers', the adapter header among the sources,
    at least one ``.c`` file and a positive, finite step; anything else raises
    `ParameterError`.

    Parameters
    ----------
    model_identifier : str
        C identifier; the binary's and the FMU's name.
    description : str
        One line for modelDescription.xml.
    variables : tuple of FmuVariable
        In value-reference order (the first has value reference 0).
    sources : mapping of str to str
        File name -> C text of the model and its adapter (``.c`` and ``.h``).
    adapter_header : str
        The header among ``sources`` that defines the type ``fmu_model``.
    step_size : float
        The fixed communication step [s].
    """

    model_identifier: str
    description: str
    variables: tuple[FmuVariable, ...]
    sources: Mapping[str, str] = field(repr=False)
    adapter_header: str
    step_size: float

    def __post_init__(self) -> None:
        if not _C_NAME.match(self.model_identifier):
            raise ParameterError(
                f"model identifier {self.model_identifier!r} is not a C identifier"
            )
        names = [v.name for v in self.variables]
        if not names or len(set(names)) != len(names):
            raise ParameterError(f"FMU variable names must be unique and non-empty: {names}")
        inputs = {v.name for v in self.variables if v.causality == "input"}
        for v in self.variables:
            bad = sorted(set(v.depends_on) - inputs)
            if bad:
                raise ParameterError(f"{v.name} depends on {bad}, which are not inputs")
        reserved = {_WRAPPER_HEADER, _WRAPPER_SOURCE, *FMI2_HEADERS}
        for name in self.sources:
            if not _FILE_NAME.match(name) or name in reserved:
                raise ParameterError(
                    f"source file name {name!r} must be a plain .c/.h name, "
                    f"not one of {sorted(reserved)}"
                )
        if self.adapter_header not in self.sources:
            raise ParameterError(f"adapter header {self.adapter_header!r} is not among the sources")
        if not any(name.endswith(".c") for name in self.sources):
            raise ParameterError("an FMU needs at least one .c source")
        if not (math.isfinite(self.step_size) and self.step_size > 0.0):
            raise ParameterError(f"step_size must be > 0 s, got {self.step_size!r}")


def fmi2_headers() -> dict[str, bytes]:
    """The three FMI 2.0.5 headers, byte for byte as released (see ``vendor/fmi2/README.md``)."""
    pkg = resources.files("twoinertia.export").joinpath("vendor").joinpath("fmi2")
    return {name: pkg.joinpath(name).read_bytes() for name in FMI2_HEADERS}


def _guid(model: FmuModel) -> str:
    """A GUID that changes whenever the variables, the step or any source changes."""
    h = hashlib.sha256()
    h.update(repr((model.model_identifier, model.step_size, model.variables)).encode())
    for name in sorted(model.sources):
        h.update(name.encode() + b"\0" + model.sources[name].encode() + b"\0")
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "twoinertia:" + h.hexdigest())) + "}"


def wrapper_sources(model: FmuModel, guid: str) -> dict[str, str]:
    """The generic wrapper for ``model``: ``fmu_model.h`` and ``fmi2_cosim.c``.

    Parameters
    ----------
    model : FmuModel
        The model.
    guid : str
        The GUID modelDescription.xml carries (the wrapper checks it at instantiation).

    Returns
    -------
    dict
        File name -> C text.
    """
    refs = "\n".join(f"#define FMU_VR_{v.name} {i}" for i, v in enumerate(model.variables))
    header = render(
        _WRAPPER_HEADER,
        version=__version__,
        model_identifier=model.model_identifier,
        adapter_header=model.adapter_header,
        n_real=len(model.variables),
        step_size=c_double(model.step_size),
        value_references=refs,
    )
    names = ", ".join(f'"{v.name}"' for v in model.variables)
    starts = ", ".join(f'"{c_double(v.start)}"' for v in model.variables)
    source = render(
        _WRAPPER_SOURCE,
        version=__version__,
        model_identifier=model.model_identifier,
        guid=guid,
        start=c_array([float(v.start) for v in model.variables]),
        causality=c_array([_CAUSALITY[v.causality] for v in model.variables]),
        structural=c_array([int(v.structural) for v in model.variables]),
        start_text="{" + starts + "}",
        names="{" + names + "}",
    )
    return {_WRAPPER_HEADER: header, _WRAPPER_SOURCE: source}


def model_description(model: FmuModel, guid: str, source_files: list[str]) -> str:
    """modelDescription.xml of ``model`` (FMI 2.0 co-simulation).

    Parameters
    ----------
    model : FmuModel
        The model.
    guid : str
        Its GUID.
    source_files : list of str
        The ``.c`` files in ``sources/`` that a rebuild compiles.

    Returns
    -------
    str
        The XML document (UTF-8 declaration included).
    """
    ident = model.model_identifier
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": ident,
            "guid": guid,
            "description": model.description,
            "generationTool": f"twoinertia {__version__}",
            "variableNamingConvention": "flat",
            "numberOfEventIndicators": "0",
        },
    )
    cs = ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": ident,
            "needsExecutionTool": "false",
            "canHandleVariableCommunicationStepSize": "false",
            "canInterpolateInputs": "false",
            "maxOutputDerivativeOrder": "0",
            "canRunAsynchronuously": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canNotUseMemoryManagementFunctions": "false",
            "canGetAndSetFMUstate": "false",
            "canSerializeFMUstate": "false",
            "providesDirectionalDerivative": "false",
        },
    )
    files = ET.SubElement(cs, "SourceFiles")
    for name in source_files:
        ET.SubElement(files, "File", {"name": name})
    used = sorted({v.unit for v in model.variables if v.unit})
    if used:
        units = ET.SubElement(root, "UnitDefinitions")
        for unit in used:
            fmi_name, base = FMI_UNITS[unit]
            u = ET.SubElement(units, "Unit", {"name": fmi_name})
            ET.SubElement(u, "BaseUnit", {k: str(e) for k, e in base.items()})
    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", {"name": "logStatusError", "description": "errors"})
    ET.SubElement(
        root, "DefaultExperiment", {"startTime": "0.0", "stepSize": c_double(model.step_size)}
    )
    variables = ET.SubElement(root, "ModelVariables")
    index = {}
    for vr, v in enumerate(model.variables):
        index[v.name] = vr + 1
        attrs = {
            "name": v.name,
            "valueReference": str(vr),
            "description": v.description,
            "causality": v.causality,
            "variability": str(v.variability),
        }
        if v.causality == "parameter":
            attrs["initial"] = "exact"
        sv = ET.SubElement(variables, "ScalarVariable", attrs)
        real = {"unit": FMI_UNITS[v.unit][0]} if v.unit else {}
        if v.causality != "output":
            real["start"] = c_double(v.start)
        ET.SubElement(sv, "Real", real)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in model.variables if v.causality == "output"]
    for tag in ("Outputs", "InitialUnknowns"):
        group = ET.SubElement(structure, tag)
        for v in outputs:
            deps = " ".join(str(index[d]) for d in v.depends_on)
            ET.SubElement(group, "Unknown", {"index": str(index[v.name]), "dependencies": deps})
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, "unicode") + "\n"


def _zip_entry(zf: zipfile.ZipFile, name: str, data: bytes, mode: int = 0o644) -> None:
    # A fixed timestamp: the same inputs give the same archive entries.
    info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
    info.external_attr = mode << 16
    info.compress_type = zipfile.ZIP_DEFLATED
    zf.writestr(info, data)


def build_fmu(model: FmuModel, out: str | os.PathLike[str]) -> Path:
    """Compile ``model`` for this platform and write the FMU archive ``out`` atomically.

    Parameters
    ----------
    model : FmuModel
        Sources, identifier, variables and the fixed step.
    out : str or PathLike
        The ``.fmu`` file; its directory must exist. Replaced only once the
        archive is complete: a failed build leaves no file behind.

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    ParameterError
        Bad output path, no C compiler, a platform FMI 2.0 cannot name, or a
        compile error.
    """
    out = Path(out)
    if out.suffix != ".fmu":
        raise ParameterError(f"the FMU file name must end in .fmu, got {str(out)!r}")
    if not out.parent.is_dir():
        raise ParameterError(f"the directory of {out} does not exist; create it or choose --out")
    if out.is_dir():
        raise ParameterError(f"{out} is a directory; give a file name ending in .fmu")
    platform_dir, suffix = fmi_platform()
    guid = _guid(model)
    sources = {**model.sources, **wrapper_sources(model, guid)}
    c_files = [name for name in sources if name.endswith(".c")]
    headers = fmi2_headers()
    binary = f"{model.model_identifier}{suffix}"
    with tempfile.TemporaryDirectory(prefix="twoinertia-fmu-") as tmp:
        src = Path(tmp) / "sources"
        src.mkdir()
        for name, text in sources.items():
            (src / name).write_text(text, encoding="utf-8")
        for name, raw in headers.items():
            (src / name).write_bytes(raw)
        lib = compile_shared(
            [src / name for name in c_files], Path(tmp) / binary, include_dirs=[src], hidden=True
        )
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as zf:
            xml = model_description(model, guid, c_files)
            _zip_entry(zf, "modelDescription.xml", xml.encode("utf-8"))
            _zip_entry(zf, f"binaries/{platform_dir}/{binary}", lib.read_bytes(), 0o755)
            for name, text in sources.items():
                _zip_entry(zf, f"sources/{name}", text.encode("utf-8"))
            for name, raw in headers.items():
                _zip_entry(zf, f"sources/{name}", raw)
    try:
        return atomic_write(out, buf.getvalue())
    except OSError as exc:
        raise ParameterError(f"cannot write {out}: {exc.strerror or exc}") from None
