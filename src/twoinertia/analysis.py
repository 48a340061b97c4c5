"""Linear analysis of the sampled-data Fig. 7 loop: margins, step response, limit cycles.

The analysis uses the *implemented* controller: its compiled step is linear
when the backlash compensation is off and the torque is not limited, so
probing it with unit states and inputs gives its exact discrete state-space
model (`controller_ss`; no second, hand-written model of the controller). The
plant is the zero-order-hold model of `twoinertia.model` (backlash closed),
with the one-sample computation delay and the controller's velocity
estimation from the encoder angles when asked (`LinearLoop`).

What is computed (`loop_report`):

* closed-loop poles (the load's absolute angle, an unobservable integrator,
  removed) and stability;
* the sensitivity peak ``Ms = max |1 / (1 + L)|`` of the loop broken at the
  motor-torque input, ``L = -K P``;
* the stable range of a gain ``k`` scaling ``L`` (the gain-margin interval
  ``[k_low, k_high]``, from the crossings of the negative real axis, each
  bound checked by the closed-loop eigenvalues just inside and outside it).
  The loop is *conditionally stable* only if some ``k < 1`` is unstable;
* the phase margin at every crossing of ``|L| = 1``;
* the step response of the joint torque (`step_response`);
* the limit cycles that the backlash dead zone can sustain, predicted with its
  describing function (`limit_cycles`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from twoinertia import discretize, model
from twoinertia._docs import fill_doc
from twoinertia._jit import kernel
from twoinertia.controller import COEF, N_DYN, STATE, STATE_SIZE, ControllerDesign, controller_step
from twoinertia.params import PlantParams, check_type
from twoinertia.sensors import SensorConfig

if TYPE_CHECKING:  # pragma: no cover
    import control

__all__ = [
    "LimitCycle",
    "LinearLoop",
    "LoopReport",
    "StepResponse",
    "controller_ss",
    "dead_zone_describing_function",
    "export_control",
    "limit_cycles",
    "linear_loop",
    "loop_report",
    "step_response",
]

STEP_AMPLITUDE_NM = 1.0
"""Amplitude of the paper's joint-torque step [N m] (Section IV-A, Fig. 8)."""
STEP_CUTOFF_HZ = 50.0
"""First-order low-pass the paper passes that step through [Hz] (Section IV-A)."""

_INPUTS = ("omega_M", "omega_L", "T_ref", "T_Lm")
# Frequency grid of the margins: log-spaced up to just below Nyquist, refined at the peak.
_N_FREQ = 800
_F_MIN_HZ = 0.01
_F_DC_HZ = 1e-5  # "zero frequency" for the DC limit of L (z = 1 itself may be a pole)
_STABLE_RADIUS = 1.0 - 1e-9
_DOC = {
    "f_Hz": """
        f_Hz : ndarray
            Frequencies [Hz], below the Nyquist frequency.

        Returns
        -------
        ndarray of complex
        """
}


def _controller_matrices(
    design: ControllerDesign, *, open_pi: bool = False
) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of the linear controller, probed from the compiled step.

    With ``open_pi`` the torque PI's gains are zeroed: its integrator state then
    holds a constant that is added to ``omega_M*`` (an injection point for the
    loop broken at the PI output) and its ``e_prev`` state records the PI's input.
    """
    coef = np.array(design.replace(compensation="none", T_max=math.inf).coef)
    if open_pi:
        pi = COEF["PI"]
        coef[pi.start] = 0.0  # K_p
        coef[pi.start + 1] = 0.0  # K_i dt / 2
    n_in = len(_INPUTS)

    def run(x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, float]:
        s = np.zeros(STATE_SIZE)
        s[:N_DYN] = x
        y = controller_step(coef, s, u[0], u[1], u[2], u[3])
        return s[:N_DYN].copy(), y

    A = np.zeros((N_DYN, N_DYN))
    B = np.zeros((N_DYN, n_in))
    C = np.zeros((1, N_DYN))
    D = np.zeros((1, n_in))
    for i in range(N_DYN):
        e = np.zeros(N_DYN)
        e[i] = 1.0
        A[:, i], C[0, i] = run(e, np.zeros(n_in))
    for j in range(n_in):
        e = np.zeros(n_in)
        e[j] = 1.0
        B[:, j], D[0, j] = run(np.zeros(N_DYN), e)
    return A, B, C, D


def controller_ss(design: ControllerDesign) -> control.StateSpace:
    """Exact discrete model of the linear controller (compensation off, no torque limit).

    Parameters
    ----------
    design : ControllerDesign
        The controller; its compiled step is probed with unit states and
        inputs, with the backlash compensation switched off and the torque
        limit removed (the two nonlinear parts of the step).

    Returns
    -------
    control.StateSpace
        Inputs ``[omega_M, omega_L, T_ref, T_Lm]``, output ``T_M``; dt = design.dt.
    """
    import control

    A, B, C, D = _controller_matrices(design)
    return control.ss(A, B, C, D, design.dt, inputs=list(_INPUTS), outputs=["T_M"])


@functools.lru_cache(maxsize=64)
def _measured_plant(
    params: PlantParams, dt: float, delay: bool, sensors: SensorConfig | None
) -> tuple[np.ndarray, ...]:
    """ZOH plant ``T_M -> [omega_M, omega_L]`` as the controller measures them.

    States ``[theta_M, theta_L, omega_M, omega_L]`` (`twoinertia.model`; + the
    held torque with ``delay``, + the velocity estimators' states). Returns
    ``(A, B, C, ts_row, dtheta_row)``, read-only (cached: a design search
    analyses hundreds of controllers on the same plant): the rows give ``T_s``
    and the torsion angle from the states.
    """
    out = _measured_plant_matrices(params, dt, delay, sensors)
    for a in out:
        a.flags.writeable = False
    return out


def _measured_plant_matrices(
    params: PlantParams, dt: float, delay: bool, sensors: SensorConfig | None
) -> tuple[np.ndarray, ...]:
    Ad, Bd = model.zoh_matrices(params, dt)
    Ap, Bp = Ad, Bd[:, :1]
    if delay:  # the command computed at t_k is applied from t_{k+1}
        Ap = np.block([[Ap, Bp], [np.zeros((1, 5))]])
        Bp = np.vstack([np.zeros((4, 1)), [[1.0]]])
    npl = Ap.shape[0]
    sel = np.zeros((4, npl))
    sel[:, :4] = np.eye(4)
    ts_row = model.output_matrix(params, ("T_s",))[0] @ sel
    dth_row = model.output_matrix(params, ("dtheta",))[0] @ sel
    if sensors is None or sensors.velocity == "ideal":
        return Ap, Bp, sel[2:4], ts_row, dth_row
    # Velocity estimated from the angles, one estimator per side.
    Av, Bv, Cv, Dv = (np.kron(np.eye(2), m) for m in sensors.estimator.state_space(dt))
    C_ang = sel[0:2]
    nv = Av.shape[0]
    A_m = np.block([[Ap, np.zeros((npl, nv))], [Bv @ C_ang, Av]])
    B_m = np.vstack([Bp, np.zeros((nv, 1))])
    C_m = np.hstack([Dv @ C_ang, Cv])
    pad = np.zeros(nv)
    return A_m, B_m, C_m, np.hstack([ts_row, pad]), np.hstack([dth_row, pad])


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


@kernel
def _hessenberg_response(H, b, c, d, z, M, r, out):
    """``c (zI - H)^-1 b + d`` at every ``z`` for an upper Hessenberg ``H`` (O(n^2) per point).

    Gaussian elimination of the single subdiagonal with partial pivoting between
    neighbouring rows, then back substitution; ``M`` (n x n) and ``r`` (n) are
    complex scratch arrays.
    """
    n = H.shape[0]
    for q in range(z.shape[0]):
        for i in range(n):
            for j in range(n):
                M[i, j] = -H[i, j]
            M[i, i] += z[q]
            r[i] = b[i]
        for k in range(n - 1):
            if abs(M[k + 1, k]) > abs(M[k, k]):
                for j in range(k, n):
                    tmp = M[k, j]
                    M[k, j] = M[k + 1, j]
                    M[k + 1, j] = tmp
                tmp = r[k]
                r[k] = r[k + 1]
                r[k + 1] = tmp
            if M[k + 1, k] != 0.0:
                f = M[k + 1, k] / M[k, k]
                for j in range(k, n):
                    M[k + 1, j] -= f * M[k, j]
                r[k + 1] -= f * r[k]
        acc = d + 0.0j
        for i in range(n - 1, -1, -1):
            s = r[i]
            for j in range(i + 1, n):
                s -= M[i, j] * r[j]
            r[i] = s / M[i, i]
            acc += c[i] * r[i]
        out[q] = acc


def _freq_response(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, z: np.ndarray
) -> np.ndarray:
    """``C (zI - A)^-1 B + D`` of a SISO system at every ``z``.

    ``A`` is balanced (a diagonal similarity: the loops mix entries of very
    different size) and reduced once to upper Hessenberg form ``Q^T A Q``
    (scipy), then each point costs one O(n^2) elimination
    (`_hessenberg_response`): robust for the defective matrices the loops have
    (shift registers, idle blocks).
    """
    import scipy.linalg

    Ab, T = scipy.linalg.matrix_balance(np.asarray(A, dtype=float), permute=True)
    Bb = np.linalg.solve(T, B[:, 0])  # Ab = T^-1 A T
    Cb = C[0] @ T
    H, Q = scipy.linalg.hessenberg(Ab, calc_q=True)
    n = H.shape[0]
    out = np.empty(z.size, dtype=complex)
    _hessenberg_response(
        np.ascontiguousarray(H),
        (Q.T @ Bb).astype(complex),
        (Cb @ Q).astype(complex),
        complex(D[0, 0]),
        np.ascontiguousarray(z, dtype=complex),
        np.empty((n, n), dtype=complex),
        np.empty(n, dtype=complex),
        out,
    )
    return out


@dataclass(frozen=True)
class LinearLoop:
    """The sampled-data loop of a design on a linear plant, as matrices (backlash closed).

    Build it with `linear_loop`. The plant part has states of `_measured_plant`
    (angles, velocities, the held torque with delay, the estimators), the
    controller part those of `controller_ss`.

    Attributes
    ----------
    design : ControllerDesign
        The controller.
    params : PlantParams
        The plant.
    delay : bool
        Whether the one-sample computation delay is in the loop.
    sensors : SensorConfig or None
        The velocity estimation in the loop (None: ideal velocities).
    plant, controller : tuple of ndarray
        ``(A, B, C)`` of the measured plant and ``(A, B, C, D)`` of the controller.
    ts_row, dtheta_row : ndarray
        ``T_s`` and the torsion angle from the plant states.
    """

    design: ControllerDesign
    params: PlantParams
    delay: bool
    sensors: SensorConfig | None
    plant: tuple[np.ndarray, np.ndarray, np.ndarray]
    controller: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    ts_row: np.ndarray
    dtheta_row: np.ndarray

    @property
    def dt(self) -> float:
        """Sampling period [s]."""
        return self.design.dt

    def closed_loop(self, gain: float = 1.0) -> tuple[np.ndarray, ...]:
        """``(A, B, C, D)`` of ``T_ref -> [T_s, T_M]``, the controller output scaled by ``gain``.

        Parameters
        ----------
        gain : float
            Factor on the motor torque the plant receives (1: the design).

        Returns
        -------
        tuple of ndarray
            The unobservable absolute angle of the load is removed. At
            ``gain = 1`` computed once per loop and read-only (a design search
            asks for the poles and then the step of the same loop).
        """
        return self._designed_closed_loop if gain == 1.0 else self._closed_loop(gain)

    @functools.cached_property
    def _designed_closed_loop(self) -> tuple[np.ndarray, ...]:
        out = self._closed_loop(1.0)
        for a in out:
            a.flags.writeable = False
        return out

    def _closed_loop(self, gain: float) -> tuple[np.ndarray, ...]:
        Ap, Bp, Cp = self.plant
        Ac, Bc, Cc, Dc = self.controller
        kB = gain * Bp
        A = np.block([[Ap + kB @ Dc[:, :2] @ Cp, kB @ Cc], [Bc[:, :2] @ Cp, Ac]])
        B = np.vstack([kB @ Dc[:, 2:3], Bc[:, 2:3]])
        nc = Ac.shape[0]
        C = np.vstack(
            [
                np.hstack([self.ts_row[None, :], np.zeros((1, nc))]),
                np.hstack([gain * Dc[:, :2] @ Cp, gain * Cc]),
            ]
        )
        D = np.vstack([[0.0], gain * Dc[:, 2:3]])
        A, B, C = _drop_unobserved_integrator(A, B, C)
        return A, B, C, D

    def max_pole_radius(self, gain: float = 1.0) -> float:
        """Largest closed-loop pole modulus with the loop gain scaled by ``gain``.

        Parameters
        ----------
        gain : float
            Loop-gain factor.

        Returns
        -------
        float
            < 1 for a stable loop.
        """
        return float(np.max(np.abs(np.linalg.eigvals(self.closed_loop(gain)[0]))))

    def loop_matrices(self) -> tuple[np.ndarray, ...]:
        """``(A, B, C, D)`` of ``L = -K P``, the loop broken at the motor-torque input."""
        Ap, Bp, Cp = self.plant
        Ac, Bc, Cc, Dc = self.controller
        n_p, n_c = Ap.shape[0], Ac.shape[0]
        A = np.block([[Ap, np.zeros((n_p, n_c))], [Bc[:, :2] @ Cp, Ac]])
        B = np.vstack([Bp, np.zeros((n_c, 1))])
        C = -np.hstack([Dc[:, :2] @ Cp, Cc])
        return A, B, C, np.zeros((1, 1))

    @fill_doc(_DOC)
    def loop_response(self, f_Hz: np.ndarray) -> np.ndarray:
        """``L(exp(j 2 pi f dt))`` at ``f_Hz`` [Hz].

        Parameters
        ----------
        {{f_Hz}}
        """
        z = np.exp(2j * np.pi * np.asarray(f_Hz, dtype=float) * self.dt)
        A, B, C, D = self.loop_matrices()
        return _freq_response(A, B, C, D, z)

    @fill_doc(_DOC)
    def torque_loop_response(self, f_Hz: np.ndarray) -> np.ndarray:
        """The joint-torque loop broken at the torque-PI output, ``L_t = -PI(z) H(z)``.

        ``H`` is the closed loop (velocity loop, observers, plant, and in LTC the
        LDOB feedback) from an injection at the PI's output to its input
        ``e = T_s_ref - T_s_hat``, probed from the compiled step with the PI's
        gains zeroed (`_controller_matrices`); ``PI(z)`` is the PI block.

        Parameters
        ----------
        {{f_Hz}}
        """
        Ap, Bp, Cp = self.plant
        Ac, Bc, Cc, Dc = _controller_matrices(self.design, open_pi=True)
        n_p = Ap.shape[0]
        A = np.block([[Ap + Bp @ Dc[:, :2] @ Cp, Bp @ Cc], [Bc[:, :2] @ Cp, Ac]])
        i_I = n_p + STATE.offset("PI")  # the (frozen) integrator: the injection
        i_e = i_I + 1  # e_prev: after a step it holds this sample's PI input
        keep = np.array([i for i in range(A.shape[0]) if i != i_I])
        A_r = A[np.ix_(keep, keep)]
        b_v = A[keep, i_I][:, None]
        c_e = A[i_e, keep][None, :]
        d_e = np.array([[A[i_e, i_I]]])
        z = np.exp(2j * np.pi * np.asarray(f_Hz, dtype=float) * self.dt)
        H = _freq_response(A_r, b_v, c_e, d_e, z)
        return -discretize.response(self.design.blocks["PI"].section(), z).ravel() * H


def linear_loop(
    design: ControllerDesign,
    params: PlantParams | None = None,
    delay: bool | None = None,
    sensors: SensorConfig | None = None,
) -> LinearLoop:
    """The design's loop on the linear plant ``params`` as matrices (see `LinearLoop`).

    The controller's part is probed from its compiled step (`controller_ss`);
    the plant's is the zero-order-hold model of `twoinertia.model`, with the
    held torque as a state when ``delay`` and the estimators' states when
    ``sensors`` estimate the velocities, cached per plant, ``dt``, delay and
    sensors (a design search analyses hundreds of controllers on one plant).

    Parameters
    ----------
    design : ControllerDesign
        The controller (linearised: compensation off, no torque limit).
    params : PlantParams, optional
        The true plant (default: the design's nominal model); eps is not used.
    delay : bool, optional
        One-sample computation delay in the loop; default ``design.delay``.
    sensors : SensorConfig, optional
        Velocity estimation from the angles in the loop; default ideal
        velocities. Quantization is not linear and is left out.

    Returns
    -------
    LinearLoop
    """
    check_type("design", design, ControllerDesign)
    params = params or design.nominal
    delay = design.delay if delay is None else bool(delay)
    A, B, C, ts_row, dth_row = _measured_plant(params, design.dt, delay, sensors)
    Ac, Bc, Cc, Dc = _controller_matrices(design)
    return LinearLoop(design, params, delay, sensors, (A, B, C), (Ac, Bc, Cc, Dc), ts_row, dth_row)


# --------------------------------------------------------------------------- margins


def _frequency_grid(dt: float) -> np.ndarray:
    return np.geomspace(_F_MIN_HZ, 0.5 / dt * 0.999, _N_FREQ)


def _sensitivity_peak(loop: LinearLoop, f: np.ndarray, Lw: np.ndarray) -> tuple[float, float]:
    """Peak of ``|1/(1 + L)|`` and its frequency, refined around the coarse peak."""
    s = 1.0 / np.abs(1.0 + Lw)
    i = int(np.argmax(s))
    lo, hi = f[max(i - 1, 0)], f[min(i + 1, f.size - 1)]
    fine = np.linspace(lo, hi, 41)
    s_fine = 1.0 / np.abs(1.0 + loop.loop_response(fine))
    j = int(np.argmax(s_fine))
    if s_fine[j] > s[i]:
        return float(s_fine[j]), float(fine[j])
    return float(s[i]), float(f[i])


def _gain_interval(loop: LinearLoop, f: np.ndarray, Lw: np.ndarray) -> dict[str, Any]:
    """The stable range ``[k_low, k_high]`` of a gain on ``L`` around ``k = 1``.

    The closed loop with ``k L`` can only change stability where ``k L`` passes
    ``-1``, i.e. at ``k = 1/|x|`` for each crossing ``x < 0`` of the negative
    real axis by ``L``. Each candidate is confirmed by the eigenvalues of the
    closed loop just inside and outside it (so a tangency or a frequency-grid
    artefact is not reported).
    """
    im = Lw.imag
    cands: list[tuple[float, float]] = []  # (k, f)
    for i in np.flatnonzero(np.diff(np.sign(im)) != 0):
        w = -im[i] / (im[i + 1] - im[i])
        re = Lw.real[i] + w * (Lw.real[i + 1] - Lw.real[i])
        if re < 0.0:
            cands.append((1.0 / -re, float(f[i] + w * (f[i + 1] - f[i]))))
    # At the Nyquist frequency (z = -1) L is real, and near z = 1 it may stay on the
    # real axis (the DOB makes the controller integrate): crossings a grid cannot bracket.
    ends = np.array([0.5 / loop.dt, _F_DC_HZ])
    for f_end, L_end in zip(ends, loop.loop_response(ends), strict=True):
        if L_end.real < 0.0 and abs(L_end.imag) <= 1e-3 * abs(L_end):
            cands.append((1.0 / -L_end.real, float(f_end)))
    # the ends of the stable range: the nearest confirmed boundary above and below 1
    above = sorted(c for c in cands if c[0] > 1.0)
    below = sorted((c for c in cands if c[0] < 1.0), reverse=True)

    def boundary(seq: list[tuple[float, float]], sign: float) -> tuple[float, float] | None:
        for k, f_c in seq:
            inside = loop.max_pole_radius(k / (1.0 + sign * 1e-3)) < _STABLE_RADIUS
            outside = loop.max_pole_radius(k * (1.0 + sign * 1e-3)) >= _STABLE_RADIUS
            if inside and outside:
                return k, f_c
        return None

    hi = boundary(above, 1.0)
    lo = boundary(below, -1.0)
    return {
        "k_high": math.inf if hi is None else hi[0],
        "f_high_Hz": math.nan if hi is None else hi[1],
        "k_low": 0.0 if lo is None else lo[0],
        "f_low_Hz": math.nan if lo is None else lo[1],
    }


def _phase_margins(f: np.ndarray, Lw: np.ndarray) -> list[tuple[float, float]]:
    """``(f, PM)`` at each crossing of ``|L| = 1`` [Hz, deg]; ``PM = 180 + angle L``."""
    mag, ph = np.abs(Lw), np.unwrap(np.angle(Lw))
    out = []
    for i in np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0):
        w = (1.0 - mag[i]) / (mag[i + 1] - mag[i])
        phase = math.degrees(ph[i] + w * (ph[i + 1] - ph[i]))
        pm = (phase + 180.0) % 360.0
        out.append((float(f[i] + w * (f[i + 1] - f[i])), pm - 360.0 if pm > 180.0 else pm))
    return out


@dataclass(frozen=True)
class LoopReport:
    """Linear sampled-data loop analysis (backlash closed); see the module docstring.

    Returned by `loop_report`. Every margin is of the loop broken at the
    motor-torque input, ``L = -K P``; the poles are those of the loop closed
    from ``T_ref``, the load's unobservable absolute angle removed. When
    `loop_report` skips the gain margins, or the loop is unstable,
    ``gain_margin_dB`` and ``phase_crossover_Hz`` are NaN,
    ``gain_margin_low_dB`` is -inf and ``conditionally_stable`` False.

    Attributes
    ----------
    stable : bool
        All closed-loop poles inside the unit circle.
    max_pole_radius : float
        Largest closed-loop pole modulus.
    poles : ndarray
        Closed-loop poles (z-plane).
    sensitivity_peak, sensitivity_peak_Hz : float
        ``Ms`` and where it occurs [Hz].
    gain_margin_dB : float
        Upper gain margin ``20 log10 k_high`` [dB] (inf if none).
    gain_margin_low_dB : float
        Lower gain margin ``20 log10 k_low`` [dB] (-inf if no gain reduction
        destabilizes the loop).
    conditionally_stable : bool
        Some gain ``k < 1`` makes the loop unstable (checked by eigenvalues).
    phase_margins : list of (float, float)
        ``(f [Hz], PM [deg])`` at each crossing of ``|L| = 1``.
    phase_margin_deg, gain_crossover_Hz : float
        The smallest phase margin in magnitude and its crossing.
    phase_crossover_Hz : float
        Where ``L`` crosses the negative real axis at ``k_high`` [Hz].
    loop : LinearLoop
        The matrices (for step responses and python-control export).
    """

    stable: bool
    max_pole_radius: float
    poles: np.ndarray
    sensitivity_peak: float
    sensitivity_peak_Hz: float
    gain_margin_dB: float
    gain_margin_low_dB: float
    conditionally_stable: bool
    phase_margins: list[tuple[float, float]]
    phase_margin_deg: float
    gain_crossover_Hz: float
    phase_crossover_Hz: float
    loop: LinearLoop = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {
            "stable": self.stable,
            "max_pole_radius": self.max_pole_radius,
            "sensitivity_peak": self.sensitivity_peak,
            "sensitivity_peak_Hz": self.sensitivity_peak_Hz,
            "gain_margin_dB": self.gain_margin_dB,
            "gain_margin_interval_dB": [self.gain_margin_low_dB, self.gain_margin_dB],
            "conditionally_stable": self.conditionally_stable,
            "phase_margins": [{"f_Hz": f, "pm_deg": pm} for f, pm in self.phase_margins],
            "phase_margin_deg": self.phase_margin_deg,
            "gain_crossover_Hz": self.gain_crossover_Hz,
            "phase_crossover_Hz": self.phase_crossover_Hz,
            "computation_delay": self.loop.delay,
            "velocity": "ideal" if self.loop.sensors is None else self.loop.sensors.velocity,
            "poles": [[float(z.real), float(z.imag)] for z in self.poles],
        }

    def closed_loop_ss(self) -> control.StateSpace:
        """``T_ref -> [T_s, T_M]`` as a python-control system."""
        import control

        A, B, C, D = self.loop.closed_loop()
        return control.ss(A, B, C, D, self.loop.dt, inputs=["T_ref"], outputs=["T_s", "T_M"])

    def loop_ss(self) -> control.StateSpace:
        """The loop ``L = -K P`` broken at the motor-torque input, as a python-control system."""
        import control

        A, B, C, D = self.loop.loop_matrices()
        return control.ss(A, B, C, D, self.loop.dt, inputs=["T_M_in"], outputs=["T_M_out"])


def loop_report(
    design: ControllerDesign,
    params: PlantParams | None = None,
    delay: bool | None = None,
    sensors: SensorConfig | None = None,
    *,
    gain_margins: bool = True,
) -> LoopReport:
    """Closed-loop poles, sensitivity peak and margins at the motor-torque input.

    ``L`` is evaluated on a log-spaced grid up to just below the Nyquist
    frequency; the sensitivity peak is refined around the grid's largest
    value, the phase margin reported is the smallest in magnitude over all
    crossings of ``|L| = 1``, and each bound of the gain-margin interval is
    confirmed by the closed-loop eigenvalues just inside and outside it.

    Parameters
    ----------
    design : ControllerDesign
        The controller (analysed with compensation off and no torque limit).
    params : PlantParams, optional
        The true plant (default: the design's nominal model).
    delay : bool, optional
        Include the one-sample computation delay; default ``design.delay``.
    sensors : SensorConfig, optional
        Velocity estimation from the angles in the loop; default ideal velocities.
    gain_margins : bool
        Compute the gain-margin interval (eigenvalue checks of its bounds);
        False leaves the margins NaN (faster, for searches on ``Ms``).

    Returns
    -------
    LoopReport
    """
    loop = linear_loop(design, params, delay, sensors)
    A_cl = loop.closed_loop()[0]
    poles = np.linalg.eigvals(A_cl)  # idle (switched-off) blocks give poles at 0: harmless
    radius = float(np.max(np.abs(poles)))
    f = _frequency_grid(loop.dt)
    Lw = loop.loop_response(f)
    ms, f_ms = _sensitivity_peak(loop, f, Lw)
    pms = _phase_margins(f, Lw)
    pm, f_gc = min(
        ((p, fc) for fc, p in pms), key=lambda x: abs(x[0]), default=(math.inf, math.nan)
    )
    stable = radius < _STABLE_RADIUS
    gm = {"k_high": math.nan, "k_low": math.nan, "f_high_Hz": math.nan}
    if gain_margins and stable:
        gm = _gain_interval(loop, f, Lw)
    return LoopReport(
        stable=stable,
        max_pole_radius=radius,
        poles=poles,
        sensitivity_peak=ms,
        sensitivity_peak_Hz=f_ms,
        gain_margin_dB=20.0 * math.log10(gm["k_high"]) if gm["k_high"] > 0 else math.nan,
        gain_margin_low_dB=20.0 * math.log10(gm["k_low"]) if gm["k_low"] > 0 else -math.inf,
        conditionally_stable=bool(gm["k_low"] > 0.0),
        phase_margins=pms,
        phase_margin_deg=pm,
        gain_crossover_Hz=f_gc,
        phase_crossover_Hz=gm["f_high_Hz"],
        loop=loop,
    )


# --------------------------------------------------------------------------- step response


@kernel
def _simulate_siso_input(A, b, C, d, u, x, xn, y):
    """``y[k] = C x + d u[k]``, ``x <- A x + b u[k]`` for every k (x: the start; xn: scratch)."""
    n, m = A.shape[0], C.shape[0]
    for k in range(u.shape[0]):
        for i in range(m):
            acc = d[i] * u[k]
            for j in range(n):
                acc += C[i, j] * x[j]
            y[k, i] = acc
        for i in range(n):
            acc = b[i] * u[k]
            for j in range(n):
                acc += A[i, j] * x[j]
            xn[i] = acc
        for i in range(n):
            x[i] = xn[i]


@dataclass(frozen=True)
class StepResponse:
    """The joint-torque step response of the linear loop.

    Attributes
    ----------
    t : ndarray
        Times [s] from the step.
    T_ref, T_s, T_M : ndarray
        Reference (the filtered step), joint torque and motor torque [N m].
    overshoot_pct : float
        Overshoot of ``T_s`` over the step amplitude [%].
    settling_time_s : float
        2 % settling time of ``T_s`` [s] (NaN if it does not settle).
    peak_T_M_Nm : float
        Largest ``|T_M|`` [N m].
    """

    t: np.ndarray
    T_ref: np.ndarray
    T_s: np.ndarray
    T_M: np.ndarray
    overshoot_pct: float
    settling_time_s: float
    peak_T_M_Nm: float

    def to_dict(self) -> dict[str, float]:
        """The three figures of merit, JSON-ready."""
        return {
            "overshoot_pct": self.overshoot_pct,
            "settling_time_s": self.settling_time_s,
            "peak_T_M_Nm": self.peak_T_M_Nm,
        }


def step_response(
    loop: LinearLoop,
    amplitude_Nm: float = STEP_AMPLITUDE_NM,
    ref_cutoff_Hz: float | None = STEP_CUTOFF_HZ,
    duration_s: float = 0.5,
) -> StepResponse:
    """Response of the linear loop to a joint-torque step (the paper's 50 Hz filtered step).

    Parameters
    ----------
    loop : LinearLoop
        From `linear_loop`.
    amplitude_Nm : float
        Step amplitude [N m].
    ref_cutoff_Hz : float or None
        First-order low-pass on the step [Hz] (Section IV-A: 50 Hz); None: raw step.
    duration_s : float
        Length of the response [s].

    Returns
    -------
    StepResponse
    """
    from twoinertia.blocks import LowPass1
    from twoinertia.metrics import step_metrics

    dt = loop.dt
    n = max(int(round(duration_s / dt)), 4)
    raw = np.full(n, float(amplitude_Nm))
    ref = raw if ref_cutoff_Hz is None else LowPass1(ref_cutoff_Hz, dt).simulate(raw)
    A, B, C, D = loop.closed_loop()
    y = np.empty((n, 2))
    nx = A.shape[0]
    # writable copies for the kernel: the loop's matrices are read-only
    _simulate_siso_input(
        np.array(A, order="C"), B[:, 0].copy(), np.array(C, order="C"), D[:, 0].copy(),
        ref, np.zeros(nx), np.zeros(nx), y,
    )  # fmt: skip
    t = np.arange(n) * dt
    T_s, T_M = y[:, 0], y[:, 1]
    finite = bool(np.all(np.isfinite(y)))
    sm = (
        step_metrics(t, T_s, 0.0, amplitude_Nm, initial_value=0.0)
        if finite
        else {"overshoot_pct": math.inf, "settling_time_s": math.nan}
    )
    return StepResponse(
        t=t,
        T_ref=ref,
        T_s=T_s,
        T_M=T_M,
        overshoot_pct=float(sm["overshoot_pct"]),
        settling_time_s=float(sm["settling_time_s"]),
        peak_T_M_Nm=float(np.max(np.abs(T_M))) if finite else math.inf,
    )


# --------------------------------------------------------------------------- limit cycles


def dead_zone_describing_function(A: Any, eps: float) -> Any:
    """Describing function ``N(A)`` of a dead zone of half-width ``eps`` for amplitude ``A``.

    Parameters
    ----------
    A : float or ndarray
        Amplitude of the sinusoidal input [rad], > 0.
    eps : float
        Dead-zone half-width [rad], >= 0.

    Returns
    -------
    float or ndarray
        ``N(A) = 1 - (2/pi) [asin(r) + r sqrt(1 - r^2)]``, ``r = eps/A``, for
        ``A > eps``; 0 for ``A <= eps``. Real (the dead zone has no phase),
        rising from 0 to 1 (Gelb and Vander Velde, *Multiple-input describing
        functions*, 1968: the dead zone is ``x - sat(x)``).
    """
    a = np.asarray(A, dtype=float)
    r = np.clip(eps / np.where(a > 0, a, np.inf), 0.0, 1.0)
    n = 1.0 - (2.0 / np.pi) * (np.arcsin(r) + r * np.sqrt(1.0 - r * r))
    out = np.where(a > eps, n, 0.0)
    return float(out) if out.ndim == 0 else out


def _dead_zone_amplitude(N: float, eps: float) -> float:
    """The amplitude ``A > eps`` with ``N(A) = N`` (0 < N < 1), by bisection on the monotone N."""
    lo, hi = eps, eps * 2.0
    while dead_zone_describing_function(hi, eps) < N:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if dead_zone_describing_function(mid, eps) < N:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-14 * hi:
            break
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class LimitCycle:
    """A limit cycle predicted by the describing function of the backlash dead zone.

    Attributes
    ----------
    f_Hz : float
        Frequency of the oscillation [Hz].
    amplitude_rad : float
        Amplitude of the torsion angle ``theta_M - theta_L`` [rad] (> eps).
    stable : bool
        Loeb's criterion: a larger amplitude decays back (a cycle one would observe).
    """

    f_Hz: float
    amplitude_rad: float
    stable: bool

    def to_dict(self) -> dict[str, float | bool]:
        """JSON-ready."""
        return {"f_Hz": self.f_Hz, "amplitude_rad": self.amplitude_rad, "stable": self.stable}


def _dead_zone_loop(loop: LinearLoop) -> tuple[np.ndarray, ...]:
    """``G``: the linear loop from the dead-zone output ``w`` to the torsion angle.

    The plant with the gap open (``T_s = K w`` as an input, no contact
    damping) in the loop of the controller (zero reference); the backlash
    closes ``w = dz(theta_M - theta_L)``. Returns ``(A, B, C)`` of ``G``.
    """
    p, dt = loop.params, loop.dt
    A_free, B_in = model.matrices(p, contact=False)
    _, effect = model.shaft_torque(p)
    Bc = np.column_stack([B_in[:, 0], p.K * effect])  # inputs [T_M, w]
    from scipy import signal

    Ad, Bd, *_ = signal.cont2discrete((A_free, Bc, np.eye(4), np.zeros((4, 2))), dt, "zoh")
    Ap, Bu, Bw = Ad, Bd[:, :1], Bd[:, 1:2]
    if loop.delay:
        Ap = np.block([[Ap, Bu], [np.zeros((1, 5))]])
        Bu = np.vstack([np.zeros((4, 1)), [[1.0]]])
        Bw = np.vstack([Bw, [[0.0]]])
    npl = Ap.shape[0]
    sel = np.zeros((4, npl))
    sel[:, :4] = np.eye(4)
    Cm = sel[2:4]
    if loop.sensors is not None and loop.sensors.velocity != "ideal":
        Av, Bv, Cv, Dv = (np.kron(np.eye(2), m) for m in loop.sensors.estimator.state_space(dt))
        nv = Av.shape[0]
        Ap = np.block([[Ap, np.zeros((npl, nv))], [Bv @ sel[0:2], Av]])
        Bu = np.vstack([Bu, np.zeros((nv, 1))])
        Bw = np.vstack([Bw, np.zeros((nv, 1))])
        Cm = np.hstack([Dv @ sel[0:2], Cv])
        sel = np.hstack([sel, np.zeros((4, nv))])
    Ac, Bcc, Cc, Dc = loop.controller
    A = np.block([[Ap + Bu @ Dc[:, :2] @ Cm, Bu @ Cc], [Bcc[:, :2] @ Cm, Ac]])
    B = np.vstack([Bw, np.zeros((Ac.shape[0], 1))])
    C = np.hstack([sel[0:1] - sel[1:2], np.zeros((1, Ac.shape[0]))])
    return A, B, C


def limit_cycles(loop: LinearLoop, eps: float | None = None) -> list[LimitCycle]:
    """Limit cycles of the backlash in the loop, by the dead zone's describing function.

    Parameters
    ----------
    loop : LinearLoop
        The loop (its plant's ``K``, inertias and viscosities; the contact
        damping is left out of the linear part).
    eps : float, optional
        Dead-zone half-width [rad]; default ``loop.params.eps``.

    Returns
    -------
    list of LimitCycle
        Empty when none is predicted.

    Notes
    -----
    With ``G(z)`` the loop from the dead-zone output to the torsion angle
    (`_dead_zone_loop`) and ``N(A)`` in (0, 1), a harmonic balance
    ``G(e^{j w dt}) N(A) = 1`` needs ``G`` real and > 1 at ``w``; then
    ``A = N^-1(1 / G)``. ``N`` rises with ``A``, so the cycle is stable (Loeb)
    when a slightly larger amplitude makes the quasi-linear loop ``N(A) G``
    stable, i.e. the oscillation decays back: checked by the eigenvalues of the
    loop closed with ``N(A (1 + 1e-3))``. The analysis ignores the sampling of the
    nonlinearity (valid for cycles well below the Nyquist frequency) and any
    bias (a nonzero mean torque keeps the gear in contact: no cycle).
    """
    eps = loop.params.eps if eps is None else float(eps)
    if eps <= 0.0:
        return []
    A, B, C = _dead_zone_loop(loop)
    f = _frequency_grid(loop.dt)
    z = np.exp(2j * np.pi * f * loop.dt)
    G = _freq_response(A, B, C, np.zeros((1, 1)), z)
    out = []
    for i in np.flatnonzero(np.diff(np.sign(G.imag)) != 0):
        w = -G.imag[i] / (G.imag[i + 1] - G.imag[i])
        re = G.real[i] + w * (G.real[i + 1] - G.real[i])
        if re <= 1.0:
            continue
        f_c = float(f[i] + w * (f[i + 1] - f[i]))
        amp = _dead_zone_amplitude(1.0 / re, eps)
        n_up = dead_zone_describing_function(amp * 1.001, eps)
        radius = float(np.max(np.abs(np.linalg.eigvals(A + n_up * B @ C))))
        out.append(LimitCycle(f_c, amp, radius < 1.0))
    return out


# --------------------------------------------------------------------------- export


def export_control(
    design: ControllerDesign,
    params: PlantParams | None = None,
    delay: bool | None = None,
    sensors: SensorConfig | None = None,
) -> dict[str, Any]:
    """Every designed block and the loop as python-control discrete systems (dt = design.dt).

    Parameters
    ----------
    design : ControllerDesign
        The controller.
    params : PlantParams, optional
        The plant of the loop (default the nominal model).
    delay : bool, optional
        Computation delay in the loop (default ``design.delay``).
    sensors : SensorConfig, optional
        Velocity estimation in the loop (default ideal).

    Returns
    -------
    dict
        The linear blocks of `ControllerDesign.to_control` (``C_P``, ``Q_FF``,
        ``DOB``, ``RFOB``, ``LDOB``, ``PD``, ``PI``, ``inv_K``, ``velocity``),
        then ``controller`` (inputs ``[omega_M, omega_L, T_ref, T_Lm]``),
        ``plant`` (ZOH, `twoinertia.model`), ``loop`` (broken at the
        motor-torque input) and ``closed_loop`` (``T_ref -> [T_s, T_M]``).
    """
    params = params or design.nominal
    rep = loop_report(design, params, delay, sensors, gain_margins=False)
    out = design.to_control()
    out["controller"] = controller_ss(design)
    out["plant"] = model.discretize(params, design.dt, outputs=("omega_M", "omega_L", "T_s"))
    out["loop"] = rep.loop_ss()
    out["closed_loop"] = rep.closed_loop_ss()
    return out
