"""Log generators for validating the identification, independent of what they validate.

Shared by the tests in ``tests/ident`` and by ``benchmarks/bench_ident.py``.
Nothing here is imported from `twoinertia.ident` (the estimators) or from
`twoinertia.ident.experiments` (the project's own experiment generators):

`reversal_log` (backlash, paper Fig. 6)
    The exact backlash plant of `twoinertia.plant` (event-located contact
    switches; validated against the solve_ivp simulator of
    `twoinertia.reference` in ``test_generators.py``), advanced one sample at a
    time from a Python loop with a velocity controller written here: a P loop
    on a pseudo-differential velocity, or a PI loop on backward differences,
    both of the quantized encoder angle, optionally with a one-sample
    computation delay. References: triangle or sine velocity. Load Coulomb
    friction, which the exact plant does not have, enters through the plant's
    load disturbance input ``d_L``, computed once per sample from the state
    (a discrete Karnopp model): ``d_L = F_c sign(omega_L)`` while sliding;
    when ``|omega_L| < F_c dt / J_L`` and the other load torques are within
    ``+-F_c``, the friction holds the load, ``d_L`` being the torque that
    stops it within the sample (clipped to ``+-F_c``).

`frf_log` (Figs. 4-5)
    The linear two-inertia plant, its equations written here again (not
    `twoinertia.model`), discretized by `scipy.signal.cont2discrete` (ZOH),
    in closed loop with a light PI velocity loop on backward differences of
    the quantized motor angle, plus a periodic multisine torque excitation
    (random phases, written here). Torque noise is measurement noise on the
    logged ``tau_M`` (not applied: the errors-in-variables case that biases
    H1) and, optionally, process noise (applied and logged).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import scipy.signal

from twoinertia.params import PlantParams
from twoinertia.plant import initial_state, joint_torque, plant_advance, plant_table

__all__ = ["FrfSpec", "ReversalSpec", "frf_log", "reversal_log"]


def _quantize(theta: float, q: float) -> float:
    return q * round(theta / q)


@dataclass(frozen=True)
class ReversalSpec:
    """One cell of the backlash validation matrix.

    Parameters
    ----------
    J_M : float
        Motor inertia [kg m^2].
    ratio : float
        Inertia ratio ``J_L / J_M`` [-].
    K : float
        Torsional rigidity [N m/rad].
    eps : float
        Dead-zone half-width [rad].
    accel : float
        Peak acceleration of the velocity reference [rad/s^2] (the reversal acceleration).
    speed : float
        Peak of the velocity reference [rad/s].
    reference : {"triangle", "sine"}
        Shape of the velocity reference.
    bits : int
        Encoder resolution, both sides [bit/rev].
    torque_noise : float
        RMS of white measurement noise on the logged ``tau_M`` [N m] (not applied).
    F_c : float
        Load-side Coulomb friction [N m].
    c_contact : float
        Contact damping [N m s/rad] (0: the paper's pure dead zone).
    D_M, D_L : float
        Viscous friction [N m s/rad].
    controller : {"PI-backward", "P-pseudo"}
        Velocity loop (see the module docstring).
    delay : bool
        One-sample computation delay in the loop.
    loop_Hz : float
        Velocity-loop bandwidth on the motor inertia [Hz].
    n_crossings : int
        Gap crossings to record (about; plus a settling lead).
    dt : float
        Sampling period [s].
    seed : int
        Noise, encoder offset and start phase.
    """

    J_M: float = 1.05e-3
    ratio: float = 1.0
    K: float = 99.0
    eps: float = 6e-3
    accel: float = 20.0
    speed: float = 1.0
    reference: str = "triangle"
    bits: int = 20
    torque_noise: float = 0.0
    F_c: float = 0.0
    c_contact: float = 0.0
    D_M: float = 1e-2
    D_L: float = 1e-2
    controller: str = "PI-backward"
    delay: bool = False
    loop_Hz: float = 30.0
    n_crossings: int = 10
    dt: float = 5e-4
    seed: int = 0

    @property
    def params(self) -> PlantParams:
        """The true plant."""
        return PlantParams(
            J_M=self.J_M,
            J_L=self.ratio * self.J_M,
            D_M=self.D_M,
            D_L=self.D_L,
            K=self.K,
            eps=self.eps,
            c_contact=self.c_contact,
        )

    @property
    def period(self) -> float:
        """Period of the velocity reference [s] for the given peak speed and acceleration."""
        if self.reference == "triangle":
            return 4.0 * self.speed / self.accel
        return 2.0 * math.pi * self.speed / self.accel

    @property
    def count(self) -> float:
        """One encoder count [rad]."""
        return 2.0 * math.pi / 2.0**self.bits

    def label(self) -> str:
        """A compact description for tables."""
        return (
            f"a={self.accel:g} J_L/J_M={self.ratio:g} K={self.K:g} eps={1e3 * self.eps:g}m"
            f" {self.reference} {self.bits}b n={1e3 * self.torque_noise:g}mNm"
            f" Fc={self.F_c:g} c={self.c_contact:g} {self.controller}"
        )

    def to_dict(self) -> dict[str, object]:
        """Field name -> value."""
        return asdict(self)


def velocity_reference(spec: ReversalSpec, t: np.ndarray) -> np.ndarray:
    """Triangle or sine velocity of peak ``spec.speed`` and period ``spec.period`` [rad/s]."""
    x = t / spec.period
    if spec.reference == "triangle":
        # Starts at +speed, falls at -accel: the first crossing comes half a period in.
        return spec.speed * (1.0 - 4.0 * np.abs(x - np.floor(x + 0.5)))
    if spec.reference == "sine":
        return spec.speed * np.cos(2.0 * math.pi * x)
    raise ValueError(f"reference must be 'triangle' or 'sine', got {spec.reference!r}")


def reversal_log(spec: ReversalSpec) -> dict[str, np.ndarray]:
    """Simulate a drive-side velocity-control reversal run (see the module docstring).

    Returns
    -------
    dict of str to ndarray
        ``t, tau_M, theta_M, theta_L`` (the log: noisy torque, quantized
        angles with an arbitrary encoder offset on the load side) and the
        truth ``T_s`` [N m], ``omega_M, omega_L`` [rad/s], ``d_L`` [N m],
        ``omega_ref`` [rad/s].
    """
    p = spec.params
    dt = spec.dt
    rng = np.random.default_rng(spec.seed)
    lead = 0.3  # s, settling before the first crossing
    # Each period crosses the gap twice; start a random fraction into the period.
    phase = float(rng.uniform(0.0, 0.25)) * spec.period
    duration = lead + (spec.n_crossings / 2.0 + 0.6) * spec.period
    n = int(round(duration / dt))
    t = np.arange(n) * dt
    w_ref = velocity_reference(spec, np.maximum(t - lead, 0.0) + phase)
    q = spec.count
    offset_L = float(rng.uniform(-1.0, 1.0))  # rad, load encoder zero

    tab = plant_table(p, dt)
    # Start on the flank the initial velocity's friction presses on.
    xs = initial_state(p, (p.eps + (p.D_L * w_ref[0] + spec.F_c) / p.K, 0.0, w_ref[0], w_ref[0]))
    out = {k: np.empty(n) for k in ("T_s", "omega_M", "omega_L", "d_L", "tau_M", "th_M", "th_L")}

    w_c = 2.0 * math.pi * spec.loop_Hz
    K_p = p.J_M * w_c
    K_i = K_p * w_c / 4.0 if spec.controller == "PI-backward" else 0.0
    tau_pd = 1.0 / (2.0 * math.pi * 10.0 * spec.loop_Hz)
    a_pd = (2.0 * tau_pd - dt) / (2.0 * tau_pd + dt)
    b_pd = 2.0 / (2.0 * tau_pd + dt)
    integ = 0.0
    y_prev = _quantize(float(xs[0]), q)
    w_hat = w_ref[0]
    held = 0.0
    for k in range(n):
        y = _quantize(float(xs[0]), q)
        if spec.controller == "PI-backward":
            w_hat = (y - y_prev) / dt if k else w_ref[0]
        elif spec.controller == "P-pseudo":
            w_hat = a_pd * w_hat + b_pd * (y - y_prev)
        else:
            raise ValueError(f"unknown controller {spec.controller!r}")
        y_prev = y
        e = w_ref[k] - w_hat
        cmd = K_p * e + K_i * integ + p.D_M * w_ref[k]
        integ += dt * e
        T_M = held if spec.delay else cmd
        held = cmd
        T_s = float(joint_torque(tab, xs))
        w_L = float(xs[3])
        d_L = 0.0
        if spec.F_c > 0.0:
            T_net = T_s - p.D_L * w_L
            if abs(w_L) < spec.F_c * dt / p.J_L and abs(T_net) <= spec.F_c:
                d_L = min(max(T_net + p.J_L * w_L / dt, -spec.F_c), spec.F_c)
            else:
                d_L = math.copysign(spec.F_c, w_L)
        out["T_s"][k] = T_s
        out["omega_M"][k] = xs[2]
        out["omega_L"][k] = w_L
        out["d_L"][k] = d_L
        out["tau_M"][k] = T_M
        out["th_M"][k] = y
        out["th_L"][k] = _quantize(float(xs[1]) + offset_L, q)
        if plant_advance(tab, xs, T_M, -d_L) < 0:
            raise RuntimeError(f"contact chatter at step {k} in {spec.label()}")
    noise = spec.torque_noise * rng.standard_normal(n)
    return {
        "t": t,
        "tau_M": out["tau_M"] + noise,
        "theta_M": out["th_M"],
        "theta_L": out["th_L"],
        "T_s": out["T_s"],
        "omega_M": out["omega_M"],
        "omega_L": out["omega_L"],
        "d_L": out["d_L"],
        "omega_ref": w_ref,
    }


# --------------------------------------------------------------------------- FRF logs


@dataclass(frozen=True)
class FrfSpec:
    """An FRF identification run on the linear plant.

    Parameters
    ----------
    J_M, J_L : float
        Inertias [kg m^2].
    K : float
        Torsional rigidity [N m/rad].
    D_M, D_L : float
        Viscous friction [N m s/rad].
    torque_noise : float
        RMS of white measurement noise on the logged ``tau_M`` [N m] (not applied).
    process_noise : float
        RMS of a white torque disturbance applied to the motor and logged [N m].
    amplitude : float
        RMS of the multisine excitation [N m].
    loop_Hz : float
        Bandwidth of the light PI velocity loop on ``J_M + J_L`` [Hz].
    period : float
        Multisine period [s]; lines every ``1/period`` Hz up to ``f_max``.
    f_max : float
        Highest excited frequency [Hz].
    n_periods : int
        Periods recorded (the first is transient).
    bits : int
        Encoder resolution [bit/rev].
    excitation : {"multisine", "random"}
        Periodic multisine (random phases, flat lines up to ``f_max``) or
        white Gaussian noise of RMS ``amplitude`` (not periodic).
    dt : float
        Sampling period [s].
    seed : int
        Phases and noise.
    """

    J_M: float = 1.05e-3
    J_L: float = 1.05e-3
    K: float = 99.0
    D_M: float = 1e-2
    D_L: float = 1e-2
    torque_noise: float = 2e-3
    process_noise: float = 0.0
    amplitude: float = 0.05
    loop_Hz: float = 3.0
    period: float = 2.0
    f_max: float = 400.0
    n_periods: int = 8
    bits: int = 20
    excitation: str = "multisine"
    dt: float = 5e-4
    seed: int = 0

    @property
    def params(self) -> PlantParams:
        """The true plant (no backlash)."""
        return PlantParams(
            J_M=self.J_M, J_L=self.J_L, D_M=self.D_M, D_L=self.D_L, K=self.K, eps=0.0
        )


def _zoh_plant(s: FrfSpec) -> tuple[np.ndarray, np.ndarray]:
    """Fig. 3 in contact, states [theta_M, theta_L, omega_M, omega_L], written here."""
    A = np.array(
        [
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [-s.K / s.J_M, s.K / s.J_M, -s.D_M / s.J_M, 0.0],
            [s.K / s.J_L, -s.K / s.J_L, 0.0, -s.D_L / s.J_L],
        ]
    )
    B = np.array([[0.0], [0.0], [1.0 / s.J_M], [0.0]])
    Ad, Bd, *_ = scipy.signal.cont2discrete((A, B, np.eye(4), np.zeros((4, 1))), s.dt, "zoh")
    return np.asarray(Ad), np.asarray(Bd)[:, 0]


def frf_log(spec: FrfSpec) -> dict[str, np.ndarray]:
    """Simulate a closed-loop multisine FRF run (see the module docstring).

    Returns
    -------
    dict of str to ndarray
        ``t, tau_M, theta_M, theta_L`` (the log), ``r`` (the excitation
        [N m]) and the true applied torque ``T_M`` [N m].
    """
    rng = np.random.default_rng(spec.seed)
    P = int(round(spec.period / spec.dt))
    lines = np.arange(1, int(spec.f_max * spec.period) + 1)
    tp = np.arange(P) * spec.dt
    phases = rng.uniform(0.0, 2.0 * math.pi, lines.size)
    one = np.cos(2.0 * math.pi * np.outer(tp, lines) / spec.period + phases).sum(axis=1)
    one *= spec.amplitude / one.std()
    n = P * spec.n_periods
    if spec.excitation == "multisine":
        r = np.tile(one, spec.n_periods)
    elif spec.excitation == "random":
        r = spec.amplitude * rng.standard_normal(n)
    else:
        raise ValueError(f"excitation must be 'multisine' or 'random', got {spec.excitation!r}")
    Ad, Bd = _zoh_plant(spec)
    q = 2.0 * math.pi / 2.0**spec.bits
    w_c = 2.0 * math.pi * spec.loop_Hz
    K_p = (spec.J_M + spec.J_L) * w_c
    K_i = K_p * w_c / 4.0
    process = spec.process_noise * rng.standard_normal(n)
    x = np.zeros(4)
    T_M = np.empty(n)
    th = np.empty((n, 2))
    integ = 0.0
    prev = 0.0
    for k in range(n):
        y_M = q * round(x[0] / q)
        th[k, 0] = y_M
        th[k, 1] = q * round(x[1] / q)
        e = -(y_M - prev) / spec.dt if k else 0.0
        prev = y_M
        u = K_p * e + K_i * integ + r[k] + process[k]
        integ += spec.dt * e
        T_M[k] = u
        x = Ad @ x + Bd * u
    return {
        "t": np.arange(n) * spec.dt,
        "tau_M": T_M + spec.torque_noise * rng.standard_normal(n),
        "theta_M": th[:, 0],
        "theta_L": th[:, 1],
        "r": r,
        "T_M": T_M,
    }
