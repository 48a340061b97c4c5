"""The linear two-inertia model (paper Fig. 3 with the backlash closed), written once.

State ``x = [theta_M, theta_L, omega_M, omega_L]`` [rad, rad, rad/s, rad/s],
inputs ``u = [T_M, T_ext]`` [N m] with ``T_ext = T_Lm - d_L`` (load-side motor
torque minus load disturbance)::

    J_M domega_M/dt = T_M - D_M omega_M - T_s
    J_L domega_L/dt = T_s - D_L omega_L + T_ext
    T_s = K (theta_M - theta_L) + c (omega_M - omega_L)       in contact
    T_s = 0                                                    free (in the gap)

``c`` is `PlantParams.c_contact` (0 for the paper's pure dead zone). Everything
linear in the package derives from `matrices`: the contact modes of the exact
backlash plant (`twoinertia.plant`), the transfer functions, the FRFs of Figs.
4-5, the resonance and antiresonance with their modal damping ratios, the
zero-order-hold (ZOH) model the loop analysis and the identification fit use.

In contact the transfer functions from the motor torque are::

    theta_M / T_M = (J_L s^2 + (D_L + c) s + K) / Delta(s)
    theta_L / T_M = (c s + K) / Delta(s)
    Delta(s) = s [(J_M s + D_M)(J_L s + D_L) s + (c s + K)((J_M + J_L) s + D_M + D_L)]

so the undamped resonance is ``sqrt(K (1/J_M + 1/J_L))`` and the antiresonance
(the zero of ``theta_M/T_M``) ``sqrt(K / J_L)``: 69.1 Hz and 48.9 Hz for Table
I. The paper's text (Section II-B) says 71 Hz and 57 Hz, which Table I does
not give: 57 Hz would need J_L = 0.77e-3 kg m^2 (or K = 135 N m/rad).

The numbers here are computed from the state-space matrices (eigenvalues,
transmission zeros, ``C (sI - A)^-1 B``), not from the printed polynomials.
python-control and scipy.signal are imported where they are used.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from twoinertia._docs import fill_doc
from twoinertia._plant_docs import PLANT_DOCS
from twoinertia.errors import ParameterError
from twoinertia.params import PlantParams, check_positive, check_type

if TYPE_CHECKING:  # pragma: no cover
    import control

__all__ = [
    "INPUTS",
    "OUTPUTS",
    "STATES",
    "discretize",
    "frf",
    "matrices",
    "output_matrix",
    "resonances",
    "shaft_torque",
    "state_space",
    "summary",
    "zoh_matrices",
]

STATES = ("theta_M", "theta_L", "omega_M", "omega_L")
"""State names, in order [rad, rad, rad/s, rad/s]."""
INPUTS = ("T_M", "T_ext")
"""Input names: motor torque and external load-side torque ``T_Lm - d_L`` [N m]."""
OUTPUTS = ("theta_M", "theta_L", "omega_M", "omega_L", "dtheta", "T_s")
"""Outputs `output_matrix` knows: the states, the torsion angle and the shaft torque."""

_DOCS = {
    **PLANT_DOCS,
    "contact_dt": """
        params : PlantParams
            The plant (in contact).
        dt : float
            Sampling period [s].
        """,
}
"""Docstring fragments shared by this module (`twoinertia._docs.fill_doc`)."""

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]


@fill_doc(_DOCS)
def shaft_torque(params: PlantParams) -> tuple[FloatArray, FloatArray]:
    """How the shaft torque is made and where it acts.

    {{params_section}}

    Returns
    -------
    row : ndarray, shape (4,)
        ``T_s = row @ x`` in contact: ``[K, -K, c, -c]``.
    effect : ndarray, shape (4,)
        ``dx/dt`` per N m of shaft torque: ``[0, 0, -1/J_M, 1/J_L]``.
    """
    p = params
    row = np.array([p.K, -p.K, p.c_contact, -p.c_contact])
    effect = np.array([0.0, 0.0, -1.0 / p.J_M, 1.0 / p.J_L])
    return row, effect


def matrices(params: PlantParams, *, contact: bool = True) -> tuple[FloatArray, FloatArray]:
    """Continuous-time ``dx/dt = A x + B u`` of the two-inertia plant.

    Parameters
    ----------
    params : PlantParams
        The plant (``eps`` is not used: the backlash is closed or open).
    contact : bool
        True: the gear in contact, ``T_s = K dtheta + c domega`` (the linear
        plant of Figs. 4-5). False: free, ``T_s = 0`` (inside the dead zone).

    Returns
    -------
    A : ndarray, shape (4, 4)
    B : ndarray, shape (4, 2)
        Columns for ``T_M`` and ``T_ext`` (see `INPUTS`).
    """
    check_type("params", params, PlantParams)
    p = params
    A = np.zeros((4, 4))
    A[0, 2] = 1.0
    A[1, 3] = 1.0
    A[2, 2] = -p.D_M / p.J_M
    A[3, 3] = -p.D_L / p.J_L
    B = np.zeros((4, 2))
    B[2, 0] = 1.0 / p.J_M
    B[3, 1] = 1.0 / p.J_L
    if contact:
        row, effect = shaft_torque(p)
        A += np.outer(effect, row)
    return A, B


def output_matrix(params: PlantParams, outputs: Sequence[str] = STATES) -> FloatArray:
    """Rows ``y = C x`` for the named outputs (``T_s`` in contact).

    Parameters
    ----------
    params : PlantParams
        The plant.
    outputs : sequence of str
        Names from `OUTPUTS`.

    Returns
    -------
    ndarray, shape (len(outputs), 4)
    """
    rows = []
    for name in outputs:
        if name in STATES:
            r = np.zeros(4)
            r[STATES.index(name)] = 1.0
        elif name == "dtheta":
            r = np.array([1.0, -1.0, 0.0, 0.0])
        elif name == "T_s":
            r = shaft_torque(params)[0]
        else:
            raise ParameterError(f"unknown output {name!r}; known: {list(OUTPUTS)}")
        rows.append(r)
    return np.array(rows, dtype=float).reshape(len(rows), 4)


def _input_columns(inputs: Sequence[str]) -> list[int]:
    cols = []
    for name in inputs:
        if name not in INPUTS:
            raise ParameterError(f"unknown input {name!r}; known: {list(INPUTS)}")
        cols.append(INPUTS.index(name))
    return cols


def state_space(
    params: PlantParams,
    *,
    inputs: Sequence[str] = ("T_M",),
    outputs: Sequence[str] = ("theta_M", "theta_L"),
) -> control.StateSpace:
    """The linear (contact) plant as a continuous python-control system with named signals.

    Parameters
    ----------
    params : PlantParams
        The plant.
    inputs : sequence of str
        Subset of `INPUTS` [N m].
    outputs : sequence of str
        Subset of `OUTPUTS` (angles [rad], velocities [rad/s], ``T_s`` [N m]).
    """
    import control

    A, B = matrices(params)
    C = output_matrix(params, outputs)
    Bu = B[:, _input_columns(inputs)]
    return control.ss(
        A,
        Bu,
        C,
        np.zeros((C.shape[0], Bu.shape[1])),
        inputs=list(inputs),
        outputs=list(outputs),
        states=list(STATES),
    )


@fill_doc(_DOCS)
def zoh_matrices(params: PlantParams, dt: float) -> tuple[FloatArray, FloatArray]:
    """Zero-order-hold discretization ``x[k+1] = Ad x[k] + Bd u[k]`` of `matrices` at ``dt`` [s].

    Exact for inputs held over each period (the plant's timing convention,
    `twoinertia.plant`); computed by `scipy.signal.cont2discrete` (cached per
    plant and ``dt``; the arrays are read-only).

    Parameters
    ----------
    {{contact_dt}}

    Returns
    -------
    Ad : ndarray, shape (4, 4)
    Bd : ndarray, shape (4, 2)
    """
    return _zoh(params, check_positive("dt", dt, "s"))


@functools.lru_cache(maxsize=256)
def _zoh(params: PlantParams, dt: float) -> tuple[FloatArray, FloatArray]:
    from scipy import signal

    A, B = matrices(params)
    Ad, Bd, *_ = signal.cont2discrete((A, B, np.eye(4), np.zeros((4, 2))), dt, method="zoh")
    out = np.array(Ad), np.array(Bd)
    for a in out:
        a.flags.writeable = False
    return out


@fill_doc(_DOCS)
def discretize(
    params: PlantParams,
    dt: float,
    *,
    inputs: Sequence[str] = ("T_M",),
    outputs: Sequence[str] = STATES,
) -> control.StateSpace:
    """The ZOH plant as a discrete python-control system with named signals.

    Parameters
    ----------
    {{contact_dt}}
    inputs : sequence of str
        Subset of `INPUTS` [N m].
    outputs : sequence of str
        Subset of `OUTPUTS`.

    Returns
    -------
    control.StateSpace
        Discrete, period ``dt``.
    """
    import control

    Ad, Bd = zoh_matrices(params, dt)
    C = output_matrix(params, outputs)
    Bu = Bd[:, _input_columns(inputs)]
    return control.ss(
        Ad,
        Bu,
        C,
        np.zeros((C.shape[0], Bu.shape[1])),
        dt,
        inputs=list(inputs),
        outputs=list(outputs),
        states=list(STATES),
    )


def frf(
    params: PlantParams,
    f_Hz: Any,
    *,
    outputs: Sequence[str] = ("theta_M", "theta_L"),
    dt: float | None = None,
    T_d: float = 0.0,
) -> tuple[ComplexArray, ...]:
    """Frequency responses from the motor torque ``T_M`` to ``outputs`` at ``f_Hz``.

    Parameters
    ----------
    params : PlantParams
        The plant (in contact).
    f_Hz : array_like
        Frequencies [Hz].
    outputs : sequence of str
        Subset of `OUTPUTS`; default the angles of Figs. 4-5 [rad/(N m)].
    dt : float, optional
        If given, the response of the sampled system with ``T_M`` held over
        each period ``dt`` [s] (the ZOH model, what sampled data measure), at
        ``z = exp(j 2 pi f dt)``; otherwise the continuous response at
        ``s = j 2 pi f``.
    T_d : float
        Extra pure delay [s], ``exp(-j 2 pi f T_d)``.

    Returns
    -------
    tuple of ndarray of complex
        One response per output, each of the shape of ``f_Hz``.
    """
    f = np.asarray(f_Hz, dtype=float)
    w = 2.0 * np.pi * f.ravel()
    C = output_matrix(params, outputs)
    if dt is None:
        A, B = matrices(params)
        z = 1j * w
        b = B[:, 0]
    else:
        A, Bd = zoh_matrices(params, dt)
        z = np.exp(1j * w * dt)
        b = Bd[:, 0]
    X = np.linalg.solve(
        z[:, None, None] * np.eye(4) - A, np.broadcast_to(b, (z.size, 4))[..., None]
    )
    H = (C @ X[..., 0].T).astype(complex)
    if T_d:
        H = H * np.exp(-1j * w * T_d)
    return tuple(H[i].reshape(f.shape) for i in range(C.shape[0]))


def _oscillatory(roots: np.ndarray) -> complex | None:
    """The root with positive imaginary part of largest modulus (None if all are real)."""
    osc = [r for r in np.atleast_1d(roots) if r.imag > 1e-9 * max(abs(r), 1.0)]
    return max(osc, key=abs) if osc else None


def resonances(params: PlantParams) -> dict[str, float]:
    """Resonance and antiresonance [Hz] with their modal damping ratios [-].

    ``f_resonance_Hz`` and ``zeta_resonance`` are ``|p| / (2 pi)`` and
    ``-Re p / |p|`` of the lightly damped pole pair of the contact plant (an
    eigenvalue of `matrices`); ``f_antiresonance_Hz`` and
    ``zeta_antiresonance`` the same for the zero pair of ``theta_M/T_M``
    (the load side oscillating against a locked motor). ``*_undamped_Hz`` are
    the closed forms ``sqrt(K (1/J_M + 1/J_L))`` and ``sqrt(K/J_L)`` over 2 pi.
    NaN where the pair is overdamped (real roots).

    Parameters
    ----------
    params : PlantParams
        The plant (in contact).

    Returns
    -------
    dict of str to float
    """
    import scipy.linalg

    p = params
    A, B = matrices(p)
    C = output_matrix(p, ("theta_M",))
    # Transmission zeros: the finite generalized eigenvalues of the Rosenbrock pencil.
    M = np.block([[A, B[:, :1]], [C, np.zeros((1, 1))]])
    N = np.zeros((5, 5))
    N[:4, :4] = np.eye(4)
    zeros = scipy.linalg.eigvals(M, N)
    zeros = zeros[np.isfinite(zeros)]
    out = {
        "f_resonance_undamped_Hz": math.sqrt(p.K * (1.0 / p.J_M + 1.0 / p.J_L)) / (2.0 * math.pi),
        "f_antiresonance_undamped_Hz": math.sqrt(p.K / p.J_L) / (2.0 * math.pi),
        "f_resonance_Hz": math.nan,
        "f_antiresonance_Hz": math.nan,
        "zeta_resonance": math.nan,
        "zeta_antiresonance": math.nan,
    }
    pairs = (("resonance", np.linalg.eigvals(A)), ("antiresonance", zeros))
    for key, roots in pairs:
        root = _oscillatory(roots)
        if root is not None:
            out[f"f_{key}_Hz"] = float(abs(root)) / (2.0 * math.pi)
            out[f"zeta_{key}"] = float(-root.real / abs(root))
    return out


@fill_doc(_DOCS)
def summary(params: PlantParams) -> dict[str, object]:
    """Parameters, resonances and the linear plant's poles, JSON-ready (``twoinertia analyze``).

    {{params_section}}

    Returns
    -------
    dict
    """
    A, _ = matrices(params)
    poles = np.linalg.eigvals(A)
    poles = poles[np.argsort(-np.abs(poles), kind="stable")]
    return {
        "params": params.to_dict(),
        "units": PlantParams.units(),
        **resonances(params),
        "poles": [[float(z.real), float(z.imag)] for z in poles],
        "paper_text_Hz": {"f_resonance_Hz": 71.0, "f_antiresonance_Hz": 57.0},
    }
