"""The Fig. 7 controller as an FMI 2.0 co-simulation FMU.

Built with the generic builder (`twoinertia.export.fmu`) from the controller's
C source (`twoinertia.export.controller_c`). Inputs, set at each communication
point ``t_k`` (held over the step):

* ``omega_M``, ``omega_L`` [rad/s] when the design's velocity estimator is
  ``'ideal'`` (the velocities are measured), else the encoder readings
  ``theta_M``, ``theta_L`` [rad], from which the FMU estimates them with the
  design's estimator (as `twoinertia.realtime.RealTimeController`);
* ``T_ref`` [N m]: the joint-torque reference (JTC) or the load-side torque
  reference (LTC);
* ``T_Lm`` [N m]: the load-side motor torque applied from ``t_k`` on.

Outputs: ``T_M`` [N m], the motor-torque command for ``[t_k, t_{k+1})``, and
the internal signals of the sample (``T_s_hat``, ``d_L_hat``, ``d_M_hat``,
``omega_M_ref``, ``dw_ff``, ``dw_fb``, ``T_s_ref``; ``omega_M_hat``,
``omega_L_hat`` with an estimator). The outputs depend directly on the inputs
of the same communication point (feedthrough, declared in the model
structure): a master reads the plant at ``t_k``, sets the controller's inputs,
reads ``T_M``, sets it on the plant and steps both, which is the timing
convention of `twoinertia.plant`. A design aligned for a one-sample
computation delay (``ControllerDesign.delay``) assumes the master applies
``T_M`` one step later.

Every setting is fixed at export: the numeric ones appear as structural
parameters (their values as start values, any other value refused), the
rest (mode, compensation, switches, estimator) in the model description; the
communication step is the design's ``dt``.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from twoinertia import __version__
from twoinertia._docs import fill_doc
from twoinertia.controller import OUT, SETTINGS, ControllerDesign
from twoinertia.errors import ParameterError
from twoinertia.params import PlantParams

from .controller_c import controller_c_sources
from .csource import render
from .fmu import DOCS, FmuModel, FmuVariable, build_fmu
from .plant_fmu import PARAMETER_TEXT

__all__ = ["CONTROLLER_FMU_ID", "build_controller_fmu", "controller_fmu_model"]

CONTROLLER_FMU_ID = "twoinertia_controller"
_ADAPTER = "twoinertia_controller_fmu"
_SIGNALS = {
    "T_s_hat": ("N m", "RFOB joint-torque estimate"),
    "d_L_hat": ("N m", "LDOB load-disturbance estimate"),
    "d_M_hat": ("N m", "DOB drive-side disturbance estimate"),
    "omega_M_ref": ("rad/s", "motor-velocity reference omega_M* of eq. (3)"),
    "dw_ff": ("rad/s", "torsional-velocity feed-forward (compensated, pseudo-differentiated)"),
    "dw_fb": ("rad/s", "torsional-velocity feedback of the torque PI"),
    "T_s_ref": ("N m", "joint-torque reference T_s* (T_ref, plus d_L_hat in LTC)"),
}
# Numeric settings shown as structural parameters (`SETTINGS`); the prewarp
# corner may be None and is left out.
_PARAMETERS = tuple(name for name in SETTINGS if name != "prewarp_above_Hz")
_TEXT = {"dt": "sampling period (= the communication step)"}
# The nominal plant as structural parameters: PlantParams field -> parameter name.
_NOMINAL = {"J_M": "J_Mn", "J_L": "J_Ln", "D_M": "D_Mn", "D_L": "D_Ln", "K": "K_n", "eps": "eps_n"}
_STRUCTURAL = "structural: baked into the coefficients at export"


def _describe(design: ControllerDesign) -> str:
    comp = {"none": "no compensation", "inverse_dead_zone": "inverse dead zone"}.get(
        design.compensation, "sigmoid-smoothed inverse (eq. 5)"
    )
    velocity = (
        "velocity inputs"
        if design.velocity.method == "ideal"
        else f"encoder-angle inputs ({design.velocity.method} velocity estimator)"
    )
    delay = "aligned for a one-sample computation delay" if design.delay else "no delay"
    return (
        "Joint-torque controller of Fig. 7 (Yamada, Fujimoto, Terada, ISIE 2016): "
        f"{design.mode.upper()}, {comp}, {delay}, {velocity}, dt = {design.dt!r} s"
    )


def controller_fmu_model(design: ControllerDesign) -> FmuModel:
    """The controller FMU's description for `build_fmu`: variables, sources, step ``dt``.

    Parameters
    ----------
    design : ControllerDesign
        The controller (baked in).

    Returns
    -------
    FmuModel
        Ready for `twoinertia.export.fmu.build_fmu`.
    """
    sources = controller_c_sources(design)  # checks that design is a ControllerDesign
    angles = design.velocity.method != "ideal"
    if angles:
        measured = (
            FmuVariable("theta_M", "input", "rad", "motor-side encoder reading at t_k"),
            FmuVariable("theta_L", "input", "rad", "load-side encoder reading at t_k"),
        )
        call = "twoinertia_controller_step_angles(&model->coef, state, r[FMU_VR_theta_M], "
        call += "r[FMU_VR_theta_L], r[FMU_VR_T_ref], r[FMU_VR_T_Lm], 1)"
    else:
        measured = (
            FmuVariable("omega_M", "input", "rad/s", "motor-side velocity at t_k"),
            FmuVariable("omega_L", "input", "rad/s", "load-side velocity at t_k"),
        )
        call = "twoinertia_controller_step(&model->coef, state, r[FMU_VR_omega_M], "
        call += "r[FMU_VR_omega_L], r[FMU_VR_T_ref], r[FMU_VR_T_Lm])"
    inputs = (
        *measured,
        FmuVariable("T_ref", "input", "N m", "torque reference at t_k (T_s* in JTC, T_L* in LTC)"),
        FmuVariable("T_Lm", "input", "N m", "load-side motor torque applied from t_k on"),
    )
    names = tuple(v.name for v in inputs)

    def output(name: str, unit: str, text: str) -> FmuVariable:
        return FmuVariable(name, "output", unit, text, variability="discrete", depends_on=names)

    outputs = [output("T_M", "N m", "motor-torque command for [t_k, t_k + dt)")]
    if set(OUT) != set(_SIGNALS):
        raise ParameterError(f"the controller's signals {sorted(OUT)} changed; update _SIGNALS")
    outputs += [output(name, *_SIGNALS[name]) for name in OUT]
    lines = [
        f"    r[FMU_VR_{name}] = s[TWOINERTIA_CONTROLLER_STATE_{name.upper()}];" for name in OUT
    ]
    if angles:
        for side in ("M", "L"):
            outputs.append(output(f"omega_{side}_hat", "rad/s", f"estimated omega_{side} at t_k"))
            lines.append(f"    r[FMU_VR_omega_{side}_hat] = next.omega_{side}_hat;")
        outputs.append(
            output(
                "fault_code",
                "",
                "latched fault code of the supervisor (twoinertia.supervisor.FaultCode), 0: none",
            )
        )
        lines.append("    r[FMU_VR_fault_code] = s[TWOINERTIA_CONTROLLER_FAULT_CODE];")
    values = [
        (name, SETTINGS[name].unit, _TEXT.get(name, SETTINGS[name].text), getattr(design, name))
        for name in _PARAMETERS
    ]
    units = PlantParams.units()
    values += [
        (name, units[f], f"nominal {PARAMETER_TEXT[f]}", getattr(design.nominal, f))
        for f, name in _NOMINAL.items()
    ]
    parameters = [
        FmuVariable.structural_parameter(name, unit, f"{text} ({_STRUCTURAL})", value)
        for name, unit, text, value in values
        if math.isfinite(value)  # T_max = inf: no limit, no parameter
    ]
    sources[_ADAPTER + ".h"] = render(_ADAPTER + ".h", version=__version__)
    sources[_ADAPTER + ".c"] = render(
        _ADAPTER + ".c",
        version=__version__,
        inputs=", ".join(names),
        step_call=call,
        signal_outputs="\n".join(lines),
    )
    return FmuModel(
        model_identifier=CONTROLLER_FMU_ID,
        description=_describe(design),
        variables=(*inputs, *outputs, *parameters),
        sources=sources,
        adapter_header=_ADAPTER + ".h",
        step_size=design.dt,
    )


@fill_doc(DOCS)
def build_controller_fmu(design: ControllerDesign, out: str | os.PathLike[str]) -> Path:
    """Build the controller FMU (`controller_fmu_model`) and write it to ``out``.

    Parameters
    ----------
    design : ControllerDesign
        The controller.
    {{out}}

    {{returns_out}}
    """
    return build_fmu(controller_fmu_model(design), out)
