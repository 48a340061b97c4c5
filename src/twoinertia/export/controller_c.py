"""C99 source of the Fig. 7 controller: ``twoinertia_controller.h`` and ``twoinertia_controller.c``.

The C code is a port of `twoinertia.controller.controller_step`,
`twoinertia.controller.supervised_step` and the kernels they call
(`twoinertia.blocks.tf2_step`, `pi_step`, `twoinertia.observers`,
`twoinertia.compensation.compensate_scalar`, `twoinertia.supervisor`) over the
very coefficient vector the compiled Python step reads,
`ControllerDesign.coef`, written as exact double literals. One source of truth:
the offsets of the blocks in that vector and in the state vector are the
layouts `twoinertia.controller.COEF` and `STATE`, emitted as C constants; the
velocity estimator of the real-time API (`twoinertia.realtime`,
`twoinertia.sensors.sense`) is a second entry point on the encoder angles with
the design's `VelocityEstimator` coefficients, supervised as
`twoinertia.realtime.rt_step` is. The supervisor's own coefficient and state
entries (`twoinertia.supervisor.COEF`, ``STATE``) and its fault bits are
emitted from its layouts too (``SC_<NAME>``, ``SS_<NAME>``, ``FAULT_<NAME>``).

The C step implements the blocks named in `PORTED_COEF` and `PORTED_STATE`; a
design whose layouts have other parts (a block added to the Python step)
is refused until the C template implements it, so the C code can never
silently lag behind the Python controller. Porting a block is a small
addition: its kernel as a ``static`` function in
``templates/twoinertia_controller.c`` (the Python kernel's operations in the
same order), one call in ``twoinertia_controller_step`` at the place the
Python step calls it, and its names here (`PORTED_COEF` with a line of text,
`PORTED_STATE`); its offsets (``C_<NAME>``, ``S_<NAME>``) are emitted from the
layouts without further change, and the equality tests on recorded inputs
(tests/export/test_controller_c.py) then cover it.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from twoinertia import __version__
from twoinertia import supervisor as sup
from twoinertia.blocks import Layout
from twoinertia.compensation import COMP_INVERSE_DEAD_ZONE, COMP_NONE, COMP_SIGMOID
from twoinertia.controller import COEF, STATE, ControllerDesign
from twoinertia.errors import ParameterError
from twoinertia.params import check_type
from twoinertia.sensors import SensorConfig

from .csource import c_array, c_double, render, write_sources

__all__ = [
    "CONTROLLER_HEADER",
    "CONTROLLER_SOURCE",
    "PORTED_COEF",
    "PORTED_STATE",
    "controller_c_sources",
    "design_lines",
    "write_controller_c",
]

CONTROLLER_HEADER = "twoinertia_controller.h"
CONTROLLER_SOURCE = "twoinertia_controller.c"
_PREFIX = "TWOINERTIA_CONTROLLER_"

# What each coefficient block is in Fig. 7 (the comments of the emitted vector).
_COEF_TEXT = {
    "C_P": "drive-side velocity P, J_Mn 2 pi f_vel [N m s/rad]",
    "Q_FF": "velocity feed-forward Q_FF (J_Mn s + D_Mn), Tustin [b0, b1, b2, a1, a2]",
    "DOB": "DOB: Q on T_M, Q (J_Mn s + D_Mn) on omega_M (two Tustin sections)",
    "RFOB": "RFOB: Q_RFOB on T_M, Q_RFOB (J_Mn s + D_Mn) on omega_M",
    "LDOB": "LDOB: Q_L on T_s_hat, Q_L Q_RFOB on T_Lm, Q_L Q_RFOB (J_Ln s + D_Ln) on omega_L",
    "PD": "FF pseudo-differential s/(tau_p s + 1), Tustin",
    "PI": "torque PI: [K_p, K_i dt/2, u_min, u_max]",
    "inv_K": "torque -> torsion angle, 1/K_n [rad/(N m)]",
    "comp": "inverse backlash model: [code, eps [rad], K_sig [rad], a [1/rad]]",
    "options": "switches: [ff_on, fb_on, ltc, T_max [N m], delay]",
    "supervisor": "fault supervisor: thresholds and safe stop (twoinertia.supervisor.COEF)",
}
PORTED_COEF = tuple(_COEF_TEXT)
"""The coefficient blocks the C step implements, in `COEF` order."""
PORTED_STATE = (
    "Q_FF",
    "DOB",
    "RFOB",
    "LDOB",
    "PD",
    "PI",
    "T_M_prev",
    "T_M_prev2",
    "T_Lm_prev",
    "sat_prev",
    "sat_prev2",
    "T_s_hat",
    "d_L_hat",
    "d_M_hat",
    "omega_M_ref",
    "dw_ff",
    "dw_fb",
    "T_s_ref",
    "supervisor",
)
"""The state parts the C step implements, in `STATE` order."""
PORTED_SUPERVISOR = (
    (
        "enabled",
        "step_max",
        "J_T",
        "J_K",
        "J_D",
        "J_0",
        "lo",
        "K_hi",
        "F_0",
        "stuck",
        "n_hold",
        "n_ramp",
    ),
    (
        "latched",
        "code",
        "age",
        "T_hold",
        "seen",
        "theta_M1",
        "theta_L1",
        "inc_M1",
        "dtheta1",
        "dtheta2",
        "T_last1",
        "stuck_n",
        "stuck_F",
        "stuck_sign",
    ),
)
"""The supervisor's coefficient and state entries the C kernels use, in layout order."""

# The switches of the "options" block, in the order ControllerDesign packs them; each is
# checked against the design's own fields when the source is generated.
_OPTIONS = ("ff_on", "fb_on", "ltc", "T_max", "delay")
# twoinertia.sensors.sense's state: [started, theta_M prev, theta_L prev, G on theta_M (2),
# G on theta_L (2)] (sensors.py indexes it by hand; its size is checked below).
_VELOCITY_STATE = Layout([("started", 1), ("theta_M", 1), ("theta_L", 1), ("G_M", 2), ("G_L", 2)])


def _c_name(name: str) -> str:
    return name.upper()


def _check_ported(design: ControllerDesign) -> None:
    """Refuse a controller whose layouts the C template does not implement."""
    for what, layout, ported in (("COEF", COEF, PORTED_COEF), ("STATE", STATE, PORTED_STATE)):
        if layout.names != ported:
            missing = [n for n in layout.names if n not in ported]
            raise ParameterError(
                f"the controller's {what} layout {list(layout.names)} differs from the one the "
                f"C template implements {list(ported)} (new: {missing}); port the new blocks to "
                "twoinertia/export/templates/twoinertia_controller.c"
            )
    if COEF["options"].stop - COEF["options"].start != len(_OPTIONS):
        raise ParameterError(
            f"the controller has {COEF['options'].stop - COEF['options'].start} options, the C "
            f"template knows {list(_OPTIONS)}; port the new options"
        )
    opt = design.coef[COEF["options"]]
    expected = (
        float(design.feedforward),
        float(design.feedback),
        float(design.mode == "ltc"),
        design.T_max,
        float(design.delay),
    )
    if tuple(float(v) for v in opt) != expected:
        raise ParameterError(
            f"the design's options {opt.tolist()} are not {list(_OPTIONS)} = {list(expected)}; "
            "the option order of twoinertia.controller changed: update _OPTIONS"
        )
    if (sup.COEF.names, sup.STATE.names) != PORTED_SUPERVISOR:
        raise ParameterError(
            f"the supervisor's layouts {list(sup.COEF.names)}, {list(sup.STATE.names)} differ "
            "from the ones the C template implements; port them to "
            "twoinertia/export/templates/twoinertia_controller.c"
        )
    if SensorConfig.initial_state().size != _VELOCITY_STATE.size:
        raise ParameterError(
            f"twoinertia.sensors.sense has {SensorConfig.initial_state().size} state entries, "
            f"the C template {_VELOCITY_STATE.size}; port the estimator"
        )


def _defines(layout: Layout, prefix: str, what: str) -> list[str]:
    lines = []
    for name in layout.names:
        sl = layout[name]
        size = sl.stop - sl.start
        lines.append(f"#define {prefix}{_c_name(name)} {sl.start} /* {name}: {size} {what} */")
    return lines


def _layouts() -> dict[str, str]:
    coef = _defines(COEF, _PREFIX + "COEF_", "coefficient(s)")
    state = _defines(STATE, _PREFIX + "STATE_", "entry(ies)")
    options = [
        f"#define {_PREFIX}OPT_{_c_name(name)} ({_PREFIX}COEF_OPTIONS + {i})"
        for i, name in enumerate(_OPTIONS)
    ]
    short = [f"#define C_{_c_name(n)} {_PREFIX}COEF_{_c_name(n)}" for n in COEF.names]
    short += [f"#define S_{_c_name(n)} {_PREFIX}STATE_{_c_name(n)}" for n in STATE.names]
    short += [f"#define OPT_{_c_name(n)} {_PREFIX}OPT_{_c_name(n)}" for n in _OPTIONS]
    short += [
        f"#define V_{_c_name(n)} {_VELOCITY_STATE.offset(n)} /* sensors.sense state: {n} */"
        for n in _VELOCITY_STATE.names
    ]
    short += [
        f"#define SC_{_c_name(n)} {sup.COEF.offset(n)} /* supervisor coefficient: {n} */"
        for n in sup.COEF.names
    ]
    short += [
        f"#define SS_{_c_name(n)} {sup.STATE.offset(n)} /* supervisor state: {n} */"
        for n in sup.STATE.names
    ]
    short += [f"#define FAULT_{f.name} {_PREFIX}FAULT_{f.name}" for f in sup.FaultCode]
    short += [
        f"#define COMP_NONE {COMP_NONE}",
        f"#define COMP_INVERSE_DEAD_ZONE {COMP_INVERSE_DEAD_ZONE}",
        f"#define COMP_SIGMOID {COMP_SIGMOID}",
    ]
    faults = [
        f"#define {_PREFIX}FAULT_{f.name} {int(f)} /* {text} */" for f, text in sup.MEANING.items()
    ]
    faults += [
        f"#define {_PREFIX}FAULT_CODE ({_PREFIX}STATE_SUPERVISOR + {sup.STATE.offset('code')})",
        f"#define {_PREFIX}FAULT_LATCHED ({_PREFIX}STATE_SUPERVISOR + "
        f"{sup.STATE.offset('latched')})",
    ]
    names = [ln.split()[1] for ln in coef + state + options + faults + short]
    if len(set(names)) != len(names):  # two parts whose names differ only in case
        raise ParameterError(f"the controller layouts give clashing C names: {sorted(names)}")
    return {
        "coef_layout": "\n".join(coef),
        "state_layout": "\n".join(state),
        "option_layout": "\n".join(options),
        "fault_layout": "\n".join(faults),
        "short_names": "\n".join(short),
    }


def _coef_initializer(coef: np.ndarray) -> str:
    """The coefficient vector, one commented row per block."""
    rows = []
    for name in COEF.names:
        values = ", ".join(c_double(v, allow_infinite=True) for v in coef[COEF[name]])
        rows.append(f"    /* {name}: {_COEF_TEXT[name]} */\n    {values},")
    return "\n".join(rows)


def _on(flag: bool) -> str:
    return "on" if flag else "off"


def design_lines(design: ControllerDesign) -> list[str]:
    """The design's settings, one per line (the header comment, the FMU description).

    Parameters
    ----------
    design : ControllerDesign
        The controller whose settings are listed: mode, compensation, torque
        limit, delay, velocity estimator, ``dt``, nominal plant, gains,
        cutoffs, switches, prewarp and fault supervisor.

    Returns
    -------
    list of str
        ``"label  value"`` lines, numbers written exactly (`repr`).
    """
    n, pi, v = design.nominal, design.torque_pi, design.velocity
    comp = {
        "none": "none (identity)",
        "inverse_dead_zone": f"inverse dead zone, eps_n = {n.eps!r} rad",
        "sigmoid": f"sigmoid zeta' (eq. 5), K_sig = {design.K_sig!r} rad, a = {design.a!r} 1/rad",
    }[design.compensation]
    if v.method == "pseudo":
        vel = f"pseudo-differential s/(tau s + 1), cutoff {v.cutoff_Hz!r} Hz"
    elif v.method == "backward":
        vel = "backward difference (theta_k - theta_{k-1})/dt"
    else:
        vel = "none (velocities measured: no step_angles)"
    mode = {
        "jtc": "JTC: joint-torque control, T_ref = T_s*",
        "ltc": "LTC: load-side torque control, T_ref = T_L*",
    }[design.mode]
    prewarp = (
        "never" if design.prewarp_above_Hz is None else f"above {design.prewarp_above_Hz!r} Hz"
    )
    sv = design.supervisor
    supervision = (
        f"on (angle entry points): omega_max = {sv.omega_max!r} rad/s, "
        f"{sv.encoder_bits}-bit encoders,"
        if sv.enabled
        else "off"
    )
    rows = [
        ("mode", mode),
        ("compensation", comp),
        ("torque limit", f"T_max = {design.T_max!r} N m"),
        (
            "computation delay",
            "aligned for one sample (T_M applied from t_{k+1})"
            if design.delay
            else "none (T_M applied from t_k)",
        ),
        ("velocity estimator", vel),
        ("sampling period", f"dt = {design.dt!r} s"),
        (
            "nominal plant",
            f"J_Mn = {n.J_M!r} kg m^2, J_Ln = {n.J_L!r} kg m^2, K_n = {n.K!r} N m/rad,",
        ),
        ("", f"D_Mn = {n.D_M!r} N m s/rad, D_Ln = {n.D_L!r} N m s/rad"),
        ("velocity P", f"C_P = {design.K_P!r} N m s/rad (f_vel = {design.f_vel_Hz!r} Hz)"),
        (
            "torque PI",
            f"K_p = {pi['K_p']!r} rad/(N m s), K_i = {pi['K_i']!r} rad/(N m s^2)",
        ),
        ("", f"(poles {design.f_torque_Hz!r} Hz, zeta = {design.torque_zeta!r})"),
        (
            "observer cutoffs",
            f"DOB {design.f_dob_Hz!r} Hz, RFOB {design.f_rfob_Hz!r} Hz, "
            f"LDOB {design.f_ldob_Hz!r} Hz",
        ),
        ("", f"(LDOB lag-matched to the RFOB: {_on(design.ldob_match)})"),
        (
            "FF filters",
            f"Q_FF {design.f_ff_Hz!r} Hz, PD {design.f_pd_Hz!r} Hz (tau_p = {design.tau_p!r} s)",
        ),
        ("switches", f"feedforward {_on(design.feedforward)}, feedback {_on(design.feedback)}"),
        ("Tustin prewarp", prewarp),
        ("fault supervisor", supervision),
    ]
    if sv.enabled:
        rows += [
            (
                "",
                f"model error {sv.model_error!r}, friction {sv.friction_Nm!r} N m, "
                f"margin {sv.count_margin} counts,",
            ),
            ("", f"safe stop: hold {sv.hold_s!r} s, ramp to zero over {sv.ramp_s!r} s"),
        ]
    return [f"{label:<20} {value}" for label, value in rows]


def controller_c_sources(design: ControllerDesign) -> dict[str, str]:
    """The controller's C99 header and source for ``design``.

    Parameters
    ----------
    design : ControllerDesign
        The controller; every coefficient is baked into the source.

    Returns
    -------
    dict
        File name -> text: `CONTROLLER_HEADER` and `CONTROLLER_SOURCE`.
    """
    check_type("design", design, ControllerDesign)
    _check_ported(design)
    coef = np.asarray(design.coef)
    if np.isnan(coef).any():
        raise ParameterError("the design's coefficient vector holds NaN; check the design")
    velocity = design.velocity.coefficients(design.dt)
    has_estimator = design.velocity.method != "ideal"
    layouts = _layouts()
    header = render(
        CONTROLLER_HEADER,
        version=__version__,
        design_lines="\n".join(f" *     {ln}" for ln in design_lines(design)),
        coef_layout=layouts["coef_layout"],
        option_layout=layouts["option_layout"],
        state_layout=layouts["state_layout"],
        fault_layout=layouts["fault_layout"],
        n_coef=COEF.size,
        n_state=STATE.size,
        has_estimator=int(has_estimator),
        n_velocity_coef=velocity.size,
        n_velocity_state=_VELOCITY_STATE.size,
    )
    source = render(
        CONTROLLER_SOURCE,
        version=__version__,
        short_names=layouts["short_names"],
        coef=_coef_initializer(coef),
        velocity=c_array(velocity),
    )
    return {CONTROLLER_HEADER: header, CONTROLLER_SOURCE: source}


def write_controller_c(design: ControllerDesign, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Generate the controller's C sources (`controller_c_sources`) and write them into ``out_dir``.

    Parameters
    ----------
    design : ControllerDesign
        The controller.
    out_dir : str or PathLike
        Directory, created if missing; existing files of the same names are replaced
        (each atomically).

    Returns
    -------
    list of Path
        The header and the source file.
    """
    return write_sources(controller_c_sources(design), out_dir)
