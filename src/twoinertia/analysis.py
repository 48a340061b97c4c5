"""Linear analysis of the sampled-data Fig. 7 loop: controller model, margins, closed loop.

The linear analysis uses the *implemented* controller: its compiled step is
linear when the backlash compensation is off and the torque is not limited, so
probing it with unit states and inputs gives its exact discrete state-space
model (no second, hand-written model of the controller). The plant is the
zero-order-hold model of `twoinertia.model` (backlash closed), optionally with
the one-sample computation delay and the controller's velocity estimation from
the encoder angles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from twoinertia import model
from twoinertia.controller import N_DYN, STATE_SIZE, ControllerDesign, controller_step
from twoinertia.params import PlantParams
from twoinertia.sensors import SensorConfig

__all__ = ["LoopReport", "controller_ss", "export_control", "loop_report"]


def controller_ss(design: ControllerDesign) -> control.StateSpace:
    """Exact discrete model of the linear controller (compensation off, no torque limit).

    Inputs ``[omega_M, omega_L, T_ref, T_Lm]``, output ``T_M``; dt = design.dt.
    """
    lin = design.replace(compensation="none", T_max=math.inf)
    coef = lin.coef
    n_in = 4

    def run(x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, float]:
        s = np.zeros(STATE_SIZE)
        s[:N_DYN] = x
        y = controller_step(coef, s, u[0], u[1], u[2], u[3])
        return s[:N_DYN].copy(), y

    A = np.zeros((N_DYN, N_DYN))
    B = np.zeros((N_DYN, n_in))
    C = np.zeros((1, N_DYN))
    D = np.zeros((1, n_in))
    zero_u = np.zeros(n_in)
    for i in range(N_DYN):
        e = np.zeros(N_DYN)
        e[i] = 1.0
        A[:, i], C[0, i] = run(e, zero_u)
    for j in range(n_in):
        e = np.zeros(n_in)
        e[j] = 1.0
        B[:, j], D[0, j] = run(np.zeros(N_DYN), e)
    return control.ss(
        A, B, C, D, design.dt, inputs=["omega_M", "omega_L", "T_ref", "T_Lm"], outputs=["T_M"]
    )


@dataclass(frozen=True)
class LoopReport:
    """Linear sampled-data loop analysis (backlash closed)."""

    stable: bool
    max_pole_radius: float
    gain_margin_dB: float
    phase_margin_deg: float
    gain_crossover_Hz: float
    phase_crossover_Hz: float
    sensitivity_peak: float
    poles: np.ndarray
    loop: control.StateSpace
    closed_loop: control.StateSpace

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {
            "stable": self.stable,
            "max_pole_radius": self.max_pole_radius,
            "gain_margin_dB": self.gain_margin_dB,
            "phase_margin_deg": self.phase_margin_deg,
            "gain_crossover_Hz": self.gain_crossover_Hz,
            "phase_crossover_Hz": self.phase_crossover_Hz,
            "sensitivity_peak": self.sensitivity_peak,
            "poles": [[float(z.real), float(z.imag)] for z in self.poles],
        }


def _delay(dt: float) -> control.StateSpace:
    return control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], dt)


def _measured_plant(
    params: PlantParams, dt: float, delay: bool, sensors: SensorConfig | None
) -> tuple[control.StateSpace, np.ndarray]:
    """ZOH plant ``T_M -> [omega_M, omega_L]`` as the controller measures them.

    States ``[theta_M, theta_L, omega_M, omega_L]`` (`twoinertia.model`; + the
    held torque with ``delay``, + the velocity estimators' states). Returns
    the system and the row giving ``T_s`` from its states.
    """
    Ad, Bd = model.zoh_matrices(params, dt)
    Ap, Bp = Ad, Bd[:, :1]
    if delay:  # the command computed at t_k is applied from t_{k+1}
        Ap = np.block([[Ap, Bp], [np.zeros((1, 5))]])
        Bp = np.vstack([np.zeros((4, 1)), [[1.0]]])
    npl = Ap.shape[0]
    sel = np.zeros((4, npl))
    sel[:, :4] = np.eye(4)
    ts_row = model.output_matrix(params, ("T_s",))[0] @ sel
    if sensors is None or sensors.velocity == "ideal":
        return control.ss(Ap, Bp, sel[2:4], np.zeros((2, 1)), dt), ts_row
    # Velocity estimated from the angles, one estimator per side.
    v = control.ss(sensors.estimator.to_control(dt))
    Av = np.kron(np.eye(2), v.A)
    Bv = np.kron(np.eye(2), v.B)
    Cv = np.kron(np.eye(2), v.C)
    Dv = np.kron(np.eye(2), v.D)
    C_ang = sel[0:2]
    nv = Av.shape[0]
    A_m = np.block([[Ap, np.zeros((npl, nv))], [Bv @ C_ang, Av]])
    B_m = np.vstack([Bp, np.zeros((nv, 1))])
    C_m = np.hstack([Dv @ C_ang, Cv])
    return control.ss(A_m, B_m, C_m, np.zeros((2, 1)), dt), np.hstack([ts_row, np.zeros(nv)])


def loop_report(
    design: ControllerDesign,
    params: PlantParams | None = None,
    delay: bool = False,
    sensors: SensorConfig | None = None,
) -> LoopReport:
    """Closed-loop poles and the margins at the motor-torque input.

    Parameters
    ----------
    design : ControllerDesign
        The controller (analysed with compensation off and no torque limit).
    params : PlantParams, optional
        The true plant (default: the design's nominal model).
    delay : bool
        Include a one-sample computation delay.
    sensors : SensorConfig, optional
        Velocity estimation from the angles (backward difference or
        pseudo-differential) in the loop; default ideal velocities.
        Quantization is not linear and is left out.

    Notes
    -----
    The load's absolute angle is an eigenvalue at z = 1 that no torque
    controller sees (nor should regulate); it is removed from the closed-loop
    model (and so from the poles). The plant is the ZOH model with the
    backlash closed.
    """
    params = params or design.nominal
    dt = design.dt
    Pm, ts_row = _measured_plant(params, dt, delay, sensors)
    Cs = controller_ss(design)
    Cw = Cs[0, [0, 1]]  # omega_M, omega_L -> T_M
    L = -control.series(Pm, Cw)  # loop broken at the motor-torque input
    # Closed loop T_ref -> [T_s, T_M]: u = Cw y + C_ref T_ref.
    Ap, Bp, Cpw = Pm.A, Pm.B, Pm.C
    Ac, Bc, Cc, Dc = Cs.A, Cs.B, Cs.C, Cs.D
    A_cl = np.block([[Ap + Bp @ Dc[:, :2] @ Cpw, Bp @ Cc], [Bc[:, :2] @ Cpw, Ac]])
    B_cl = np.vstack([Bp @ Dc[:, 2:3], Bc[:, 2:3]])
    C_cl = np.vstack(
        [np.hstack([ts_row[None, :], np.zeros((1, Ac.shape[0]))]), np.hstack([Dc[:, :2] @ Cpw, Cc])]
    )
    D_cl = np.vstack([[0.0], Dc[:, 2:3]])
    A_cl, B_cl, C_cl = _drop_unobserved_integrator(A_cl, B_cl, C_cl)
    closed = control.ss(A_cl, B_cl, C_cl, D_cl, dt, inputs=["T_ref"], outputs=["T_s", "T_M"])
    poles = np.linalg.eigvals(A_cl)  # idle (switched-off) blocks give poles at 0: harmless
    radius = float(np.max(np.abs(poles)))
    m = _margins(L, dt)
    return LoopReport(
        stable=radius < 1.0 - 1e-9,
        max_pole_radius=radius,
        gain_margin_dB=m["gm_dB"],
        phase_margin_deg=m["pm_deg"],
        gain_crossover_Hz=m["f_gc"],
        phase_crossover_Hz=m["f_pc"],
        sensitivity_peak=m["Ms"],
        poles=poles,
        loop=L,
        closed_loop=closed,
    )


def _drop_unobserved_integrator(
    A: np.ndarray, B: np.ndarray, C: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Remove the load's absolute angle: the eigenvalue z = 1 that no output sees.

    With ``v`` its eigenvector (``A v = v``, ``C v = 0``) and ``T = [v, W]``
    (``W`` an orthonormal basis of the complement), the coordinates along
    ``W`` evolve on their own, so ``(W+ A W, W+ B, C W)`` is the same
    input-output system without that mode (exact, no tolerance-based minreal).
    """
    w, V = np.linalg.eig(A)
    i = int(np.argmin(np.abs(w - 1.0)))
    v = np.real(V[:, i])
    v /= np.linalg.norm(v)
    c_norm = max(1.0, float(np.linalg.norm(C)))
    if abs(w[i] - 1.0) > 1e-6 or float(np.linalg.norm(C @ v)) > 1e-8 * c_norm:
        return A, B, C  # nothing to drop (an observed integrator stays)
    T = np.linalg.qr(np.column_stack([v, np.eye(len(v))]))[0]
    T[:, 0] = v
    Ti = np.linalg.inv(T)
    At, Bt, Ct = Ti @ A @ T, Ti @ B, C @ T
    return At[1:, 1:], Bt[1:], Ct[:, 1:]


def _margins(L: control.StateSpace, dt: float, n: int = 2500) -> dict[str, float]:
    """Gain/phase margins and the sensitivity peak of ``L`` from its frequency response.

    Evaluated with python-control on a log grid up to Nyquist: every crossing
    of |L| = 1 (phase margin) and of the negative real axis (gain margin),
    interpolated linearly; the smallest margins are returned.
    """
    f = np.geomspace(0.01, 0.5 / dt * 0.999, n)
    Lw = np.asarray(L(np.exp(2j * np.pi * f * dt))).ravel()
    mag, ph = np.abs(Lw), np.unwrap(np.angle(Lw))
    out = {
        "gm_dB": math.inf,
        "pm_deg": math.inf,
        "f_gc": math.nan,
        "f_pc": math.nan,
        "Ms": float(np.max(1.0 / np.abs(1.0 + Lw))),
    }
    for i in np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0):
        w = (1.0 - mag[i]) / (mag[i + 1] - mag[i])
        phase = math.degrees(ph[i] + w * (ph[i + 1] - ph[i]))
        pm = (phase + 180.0) % 360.0
        pm = pm - 360.0 if pm > 180.0 else pm
        if abs(pm) < abs(out["pm_deg"]) or out["pm_deg"] == math.inf:
            out["pm_deg"], out["f_gc"] = pm, float(f[i] + w * (f[i + 1] - f[i]))
    im = Lw.imag
    for i in np.flatnonzero(np.diff(np.sign(im)) != 0):
        w = -im[i] / (im[i + 1] - im[i])
        re = Lw.real[i] + w * (Lw.real[i + 1] - Lw.real[i])
        if re < 0.0:
            gm = -20.0 * math.log10(-re)
            if abs(gm) < abs(out["gm_dB"]):
                out["gm_dB"], out["f_pc"] = gm, float(f[i] + w * (f[i + 1] - f[i]))
    return out


def export_control(
    design: ControllerDesign,
    params: PlantParams | None = None,
    delay: bool = False,
    sensors: SensorConfig | None = None,
) -> dict[str, Any]:
    """Every designed block and the loop as python-control discrete systems (dt = design.dt).

    Keys: the linear blocks of `ControllerDesign.to_control` (``C_P``, ``Q_FF``,
    ``DOB``, ``RFOB``, ``LDOB``, ``PD``, ``PI``, ``inv_K``, ``velocity``), then
    ``controller`` (the whole linear controller, inputs
    ``[omega_M, omega_L, T_ref, T_Lm]``), ``plant`` (ZOH, `twoinertia.model`),
    ``loop`` (broken at the motor-torque input) and ``closed_loop``
    (``T_ref -> [T_s, T_M]``), for the plant ``params``, ``delay`` and ``sensors``
    as in `loop_report`.
    """
    params = params or design.nominal
    rep = loop_report(design, params, delay, sensors)
    out = design.to_control()
    out["controller"] = controller_ss(design)
    out["plant"] = model.discretize(params, design.dt, outputs=("omega_M", "omega_L", "T_s"))
    out["loop"] = rep.loop
    out["closed_loop"] = rep.closed_loop
    return out
