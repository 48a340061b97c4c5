"""Discrete SISO blocks: gain, PI, PID, low-pass filters, pseudo-differential.

Each block is a frozen, validated design object that computes its discrete
coefficient vector ``coef`` once. Its state lives apart, in a float64 array
from ``initial_state()``. One step is a compiled kernel

    y = kernel(coef, state, u[, freeze])

that returns the output and advances ``state`` in place. The same kernel
serves the Python convenience API (``block.step(state, u)``), the compiled
controller loop (which calls the kernels directly) and the tests.

Timing: ``step`` takes the input sampled at ``t_k = k dt`` and returns the
output for the same instant (the blocks have direct feed-through); holding
that output over ``[t_k, t_k + dt)`` is the caller's business.

Kernels and layouts
-------------------
``tf2_step(coef, state, u)``
    ``coef = [b0, b1, b2, a1, a2]`` (`twoinertia.discretize`), ``state``
    length 2, direct form II transposed.
``p_step(coef, state, u)``
    ``coef = [K_p]``, ``state`` length 0.
``pi_step(coef, state, e, freeze)``
    ``coef = [K_p, K_i dt/2, u_min, u_max]``, ``state = [I, e_prev]``.
``pid_step(coef, state, e, freeze)``
    ``coef = [K_p, K_i dt/2, u_min, u_max, d_b0, d_b1, d_b2, d_a1, d_a2]``
    (the last five: Tustin of ``K_d s/(tau_d s + 1)``),
    ``state = [I, e_prev, d_s0, d_s1]`` (the last two: the derivative's
    `tf2_step` state).

``freeze`` (int) reports a saturation further down the loop: +1 means it
sits at its upper limit, -1 at its lower limit, 0 neither. The integrator
then skips increments that would push further into that limit. This assumes
the downstream signal increases with this block's output.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, cast

import numpy as np

from twoinertia._docs import fill_doc
from twoinertia._jit import kernel
from twoinertia.discretize import N_COEF as TF2_COEF
from twoinertia.discretize import filtered_model, to_control, tustin
from twoinertia.errors import ParameterError
from twoinertia.params import check_finite, check_nonnegative, check_positive

if TYPE_CHECKING:  # pragma: no cover
    import control

__all__ = [
    "Layout",
    "PGain",
    "PI",
    "PID",
    "DiscreteTF",
    "LowPass1",
    "LowPass2",
    "LowPassedModel",
    "PseudoDifferential",
    "tf2_step",
    "p_step",
    "pi_step",
    "pid_step",
]

_DOCS = {
    "K_p_K_i": """
        K_p : float
            Proportional gain, >= 0.
        K_i : float
            Integral gain [1/s times the unit of K_p], >= 0.
        """,
    "limits": """
        u_min, u_max : float
            Output limits, ``u_min < u_max``; either may be infinite.
        """,
    "state_u": """
        state : numpy.ndarray
            Unused (length 0).
        u : float
            Input.
        """,
}
"""Docstring fragments shared by this module (`twoinertia._docs.fill_doc`)."""


# --------------------------------------------------------------------------- kernels


@kernel
def tf2_step(coef: np.ndarray, state: np.ndarray, u: float) -> float:
    """One step of ``H(z) = (b0 + b1 z^-1 + b2 z^-2)/(1 + a1 z^-1 + a2 z^-2)``.

    Parameters
    ----------
    coef : numpy.ndarray
        ``[b0, b1, b2, a1, a2]``.
    state : numpy.ndarray
        Length-2 direct form II transposed state, updated in place.
    u : float
        Input at ``t_k``.

    Returns
    -------
    float
        Output at ``t_k``.
    """
    # The order of the additions is scipy.signal.lfilter's (direct form II
    # transposed), so `_TF2Block.simulate` filters whole signals with lfilter
    # and gets the per-sample results bit for bit.
    y = coef[0] * u + state[0]
    state[0] = state[1] + coef[1] * u - coef[3] * y
    state[1] = coef[2] * u - coef[4] * y
    return y


@kernel
@fill_doc(_DOCS)
def p_step(coef: np.ndarray, state: np.ndarray, u: float) -> float:
    """Static gain ``y = K_p u``.

    Parameters
    ----------
    coef : numpy.ndarray
        ``[K_p]``.
    {{state_u}}

    Returns
    -------
    float
    """
    return coef[0] * u


@kernel
def _integrate_clamped(
    k_half: float,
    u_min: float,
    u_max: float,
    state: np.ndarray,
    e: float,
    u_rest: float,
    freeze: int,
) -> float:
    """Tustin integrator plus ``u_rest``, clamped, with conditional integration.

    ``state = [I, e_prev]``; ``k_half = K_i dt / 2``. Returns
    ``clip(u_rest + I_k, u_min, u_max)``.
    """
    d_int = k_half * (e + state[1])
    state[1] = e
    u_try = u_rest + state[0] + d_int
    # Conditional integration: an increment that deepens a saturation (own clamp
    # or a downstream one reported by freeze) is dropped, so I never winds up.
    if d_int > 0.0 and (freeze > 0 or u_try > u_max):
        d_int = 0.0
    elif d_int < 0.0 and (freeze < 0 or u_try < u_min):
        d_int = 0.0
    state[0] += d_int
    u = u_rest + state[0]
    return min(max(u, u_min), u_max)


@kernel
def pi_step(coef: np.ndarray, state: np.ndarray, e: float, freeze: int) -> float:
    """One step of the clamped PI controller ``C(s) = K_p + K_i/s`` (Tustin).

    Parameters
    ----------
    coef : numpy.ndarray
        ``[K_p, K_i dt/2, u_min, u_max]``.
    state : numpy.ndarray
        ``[I, e_prev]``: integrator output and previous error, updated in place.
    e : float
        Control error at ``t_k``.
    freeze : int
        +1 / -1: a downstream saturation sits at its upper / lower limit;
        0: free.

    Returns
    -------
    float
        ``u_k = clip(K_p e_k + I_k, u_min, u_max)`` with
        ``I_k = I_{k-1} + (K_i dt/2)(e_k + e_{k-1})`` unless that increment
        deepens a saturation.
    """
    return _integrate_clamped(coef[1], coef[2], coef[3], state, e, coef[0] * e, freeze)


@kernel
def pid_step(coef: np.ndarray, state: np.ndarray, e: float, freeze: int) -> float:
    """One step of the clamped parallel PID ``K_p + K_i/s + K_d s/(tau_d s + 1)`` (Tustin).

    Parameters
    ----------
    coef : numpy.ndarray
        ``[K_p, K_i dt/2, u_min, u_max, d_b0, d_b1, d_b2, d_a1, d_a2]``.
    state : numpy.ndarray
        ``[I, e_prev, d_s0, d_s1]``, updated in place.
    e : float
        Control error at ``t_k``.
    freeze : int
        As in `pi_step`.

    Returns
    -------
    float
        ``clip(K_p e_k + I_k + D_k, u_min, u_max)``, same anti-windup as `pi_step`.
    """
    d = tf2_step(coef[4:9], state[2:4], e)
    return _integrate_clamped(coef[1], coef[2], coef[3], state[0:2], e, coef[0] * e + d, freeze)


# --------------------------------------------------------------------------- layout


class Layout:
    """Named, contiguous slices of a flat array, computed once from the parts' sizes.

    A composite block (the Fig. 7 controller) concatenates its parts'
    coefficient arrays (and states) in a fixed order; `Layout` turns the
    ordered ``(name, size)`` list into offsets, so no offset is kept by hand.

    Parameters
    ----------
    parts : sequence of (str, int)
        Part names (unique) and their sizes (>= 0), in storage order.
    """

    def __init__(self, parts: Sequence[tuple[str, int]]) -> None:
        self._slices: dict[str, slice] = {}
        start = 0
        for name, size in parts:
            if name in self._slices or int(size) < 0:
                raise ParameterError(f"layout part {name!r} repeated or of negative size {size}")
            self._slices[name] = slice(start, start + int(size))
            start += int(size)
        self.size = start

    def __getitem__(self, name: str) -> slice:
        return self._slices[name]

    def offset(self, name: str) -> int:
        """First index of a part.

        Parameters
        ----------
        name : str
            The part.

        Returns
        -------
        int
        """
        return int(self._slices[name].start)

    @property
    def names(self) -> tuple[str, ...]:
        """Part names in storage order."""
        return tuple(self._slices)

    def offsets(self) -> Any:
        """The first index of every part as a named tuple (``layout.offsets().DOB``).

        Returns
        -------
        tuple
            A `collections.namedtuple` of ints, fields the part names in storage
            order. As a module constant it is what a compiled kernel indexes with:
            numba compiles the global tuple's ints as constants.
        """
        offsets = collections.namedtuple("Offsets", self._slices)  # type: ignore[misc]
        return offsets(*(sl.start for sl in self._slices.values()))

    def pack(self, parts: dict[str, np.ndarray | Sequence[float]]) -> np.ndarray:
        """Concatenate the parts into one float64 array in storage order.

        Parameters
        ----------
        parts : dict of str to array_like
            One array per part name, of that part's size.

        Returns
        -------
        numpy.ndarray
        """
        out = np.zeros(self.size)
        for name, sl in self._slices.items():
            a = np.asarray(parts[name], dtype=np.float64).ravel()
            if a.size != sl.stop - sl.start:
                raise ParameterError(
                    f"layout part {name!r} needs {sl.stop - sl.start} values, got {a.size}"
                )
            out[sl] = a
        return out


# --------------------------------------------------------------------------- validation


def _check_below_nyquist(name: str, f_Hz: float | None, dt: float) -> float:
    f = check_positive(name, f_Hz, "Hz")
    if not f < 0.5 / dt:
        raise ParameterError(
            f"{name} must be below the Nyquist frequency 1/(2 dt) = {0.5 / dt:g} Hz "
            f"(allowed range (0, {0.5 / dt:g}) Hz), got {f!r}; lower it or reduce dt"
        )
    return f


def _check_limits(u_min: float, u_max: float) -> tuple[float, float]:
    lo, hi = float(u_min), float(u_max)
    if math.isnan(lo) or math.isnan(hi) or not lo < hi:
        raise ParameterError(
            f"output limits need u_min < u_max (either may be infinite), got u_min={u_min!r}, "
            f"u_max={u_max!r}"
        )
    return lo, hi


def _set_dt_cutoff(block: Any) -> tuple[float, float]:
    """Check a frozen block's ``dt`` and ``cutoff_Hz`` (below Nyquist), store them as floats."""
    dt = check_positive("dt", block.dt, "s")
    f = _check_below_nyquist("cutoff_Hz", block.cutoff_Hz, dt)
    object.__setattr__(block, "dt", dt)
    object.__setattr__(block, "cutoff_Hz", f)
    return dt, f


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def _check_state(state: np.ndarray, n: int) -> None:
    # The kernels do not bounds-check; a wrong state array would corrupt memory silently.
    if not (isinstance(state, np.ndarray) and state.dtype == np.float64 and state.shape == (n,)):
        raise ParameterError(
            f"state must be a float64 array of shape ({n},) from initial_state(), got {state!r}"
        )


# --------------------------------------------------------------------------- blocks


@dataclass(frozen=True)
class _Coefficients:
    """Base of the blocks: ``coef``, the discrete coefficients their kernel runs on.

    Set once by each block's ``__post_init__`` (read-only) and left out of
    ``__init__``, ``repr`` and comparisons: the parameters define the block.
    """

    coef: np.ndarray = field(init=False, repr=False, compare=False)


class _TF2Block(_Coefficients):
    """Shared API of blocks that run `tf2_step`; subclasses set ``dt`` and ``coef``."""

    N_COEF: ClassVar[int] = TF2_COEF
    N_STATE: ClassVar[int] = 2
    dt: float

    def initial_state(self) -> np.ndarray:
        """Zero state, shape ``(2,)``."""
        return np.zeros(self.N_STATE)

    def step(self, state: np.ndarray, u: float) -> float:
        """Return the output at ``t_k`` for input ``u`` and advance ``state`` in place."""
        _check_state(state, self.N_STATE)
        return tf2_step(self.coef, state, float(u))

    def simulate(self, u: Sequence[float] | np.ndarray) -> np.ndarray:
        """Response to the input sequence ``u`` from the zero state.

        Computed by `scipy.signal.lfilter` with the block's coefficients, which
        gives exactly (bit for bit) what `tf2_step` gives sample by sample.
        """
        from scipy import signal

        u = np.asarray(u, dtype=np.float64)
        c = self.coef
        return np.asarray(signal.lfilter(c[:3], np.array([1.0, c[3], c[4]]), u))

    def to_control(self) -> control.TransferFunction:
        """The block as a python-control discrete transfer function with period ``dt``."""
        return to_control(self.coef, self.dt)


@dataclass(frozen=True)
class DiscreteTF(_TF2Block):
    """A proper continuous transfer function of order <= 2, discretized by Tustin.

    Parameters
    ----------
    num, den : sequence of float
        Coefficients in descending powers of s; ``deg num <= deg den <= 2``.
    dt : float
        Sampling period [s], > 0.
    prewarp_Hz : float, optional
        Tustin prewarp frequency [Hz], below ``1/(2 dt)``.
    """

    num: tuple[float, ...]
    den: tuple[float, ...]
    dt: float
    prewarp_Hz: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "num", tuple(float(v) for v in np.atleast_1d(self.num)))
        object.__setattr__(self, "den", tuple(float(v) for v in np.atleast_1d(self.den)))
        object.__setattr__(self, "dt", check_positive("dt", self.dt, "s"))
        object.__setattr__(
            self, "coef", _frozen(tustin(self.num, self.den, self.dt, self.prewarp_Hz))
        )


@dataclass(frozen=True)
class LowPass1(_TF2Block):
    """First-order low-pass ``1/(s/w + 1)``, ``w = 2 pi cutoff_Hz``, Tustin.

    Used for the paper's ``Q`` and ``Q_RFOB`` (Fig. 7), the reference filter and
    the torque sensor.

    Parameters
    ----------
    cutoff_Hz : float
        Cut-off frequency [Hz], in (0, 1/(2 dt)).
    dt : float
        Sampling period [s], > 0.
    prewarp : bool
        Prewarp the Tustin map at the cut-off, so that the discrete filter is
        exactly -3 dB there (without, a 400 Hz filter at 2 kHz has its -3 dB
        point at 357 Hz).
    """

    cutoff_Hz: float
    dt: float
    prewarp: bool = False

    def __post_init__(self) -> None:
        dt, f = _set_dt_cutoff(self)
        w = 2.0 * math.pi * f
        coef = tustin([1.0], [1.0 / w, 1.0], dt, f if self.prewarp else None)
        object.__setattr__(self, "coef", _frozen(coef))


@dataclass(frozen=True)
class LowPassedModel(_TF2Block):
    """A first-order model through a first-order low-pass, ``(m1 s + m0) / (s/w + 1)``.

    The observers' ``Q (J_n s + D_n)`` and the velocity feed-forward
    ``Q_FF (J_Mn s + D_Mn)`` of Fig. 7. Discretized by
    `twoinertia.discretize.filtered_model`: with ``prewarp`` only the low-pass
    corner is prewarped and the model's ``s`` keeps its exact low-frequency gain.

    Parameters
    ----------
    m1, m0 : float
        Model coefficients (e.g. ``J_n`` [kg m^2] and ``D_n`` [N m s/rad]).
    cutoff_Hz : float
        Low-pass corner [Hz], in (0, 1/(2 dt)).
    dt : float
        Sampling period [s], > 0.
    prewarp : bool
        Prewarp the corner (see `LowPass1`).
    """

    m1: float
    m0: float
    cutoff_Hz: float
    dt: float
    prewarp: bool = False

    def __post_init__(self) -> None:
        dt, f = _set_dt_cutoff(self)
        m1, m0 = check_finite("m1", self.m1), check_finite("m0", self.m0)
        object.__setattr__(self, "coef", _frozen(filtered_model([m1, m0], f, dt, self.prewarp)))


@dataclass(frozen=True)
class LowPass2(_TF2Block):
    """Second-order low-pass ``w^2/(s^2 + 2 zeta w s + w^2)``, ``w = 2 pi cutoff_Hz``, Tustin.

    Parameters
    ----------
    cutoff_Hz : float
        Natural frequency [Hz], in (0, 1/(2 dt)).
    dt : float
        Sampling period [s], > 0.
    zeta : float
        Damping ratio [-], > 0; default ``1/sqrt(2)`` (Butterworth).
    """

    cutoff_Hz: float
    dt: float
    zeta: float = 1.0 / math.sqrt(2.0)

    def __post_init__(self) -> None:
        dt, f = _set_dt_cutoff(self)
        zeta = check_positive("zeta", self.zeta)
        w = 2.0 * math.pi * f
        object.__setattr__(self, "zeta", zeta)
        object.__setattr__(self, "coef", _frozen(tustin([w * w], [1.0, 2.0 * zeta * w, w * w], dt)))


@dataclass(frozen=True)
class PseudoDifferential(_TF2Block):
    """Pseudo-differential ``s/(tau_p s + 1)``, Tustin (paper Fig. 7, tau_p).

    Give exactly one of ``cutoff_Hz`` and ``tau_p``; the other is filled in
    (``tau_p = 1/(2 pi cutoff_Hz)``). Passing both is accepted only if they
    agree, so `dataclasses.replace` must change them together.

    Parameters
    ----------
    dt : float
        Sampling period [s], > 0.
    cutoff_Hz : float, optional
        Cut-off frequency [Hz], in (0, 1/(2 dt)). Section V uses 10 Hz.
    tau_p : float, optional
        Time constant [s], > dt/pi (cut-off below Nyquist).
    prewarp : bool
        Prewarp the corner of the low-pass factor; the differentiator keeps its
        exact low-frequency gain (`twoinertia.discretize.filtered_model`).
    """

    dt: float
    cutoff_Hz: float | None = None
    tau_p: float | None = None
    prewarp: bool = False

    def __post_init__(self) -> None:
        dt = check_positive("dt", self.dt, "s")
        if self.cutoff_Hz is None and self.tau_p is None:
            raise ParameterError("PseudoDifferential needs exactly one of cutoff_Hz or tau_p")
        if self.tau_p is not None:
            tau = check_positive("tau_p", self.tau_p, "s")
            f_from_tau = 1.0 / (2.0 * math.pi * tau)
            if self.cutoff_Hz is not None and not math.isclose(
                float(self.cutoff_Hz), f_from_tau, rel_tol=1e-12
            ):
                raise ParameterError(
                    "PseudoDifferential needs exactly one of cutoff_Hz or tau_p, got "
                    f"cutoff_Hz={self.cutoff_Hz!r} and tau_p={self.tau_p!r} which disagree"
                )
            if not f_from_tau < 0.5 / dt:
                raise ParameterError(
                    f"tau_p must be > dt/pi = {dt / math.pi:g} s (cut-off below Nyquist), "
                    f"got {tau!r}"
                )
            f = f_from_tau
        else:
            f = _check_below_nyquist("cutoff_Hz", self.cutoff_Hz, dt)
            tau = 1.0 / (2.0 * math.pi * f)
        object.__setattr__(self, "dt", dt)
        object.__setattr__(self, "cutoff_Hz", f)
        object.__setattr__(self, "tau_p", tau)
        object.__setattr__(self, "coef", _frozen(filtered_model([1.0, 0.0], f, dt, self.prewarp)))


@dataclass(frozen=True)
class PGain(_Coefficients):
    """Static gain ``y = K_p u`` (kernel `p_step`), a block for uniformity.

    Parameters
    ----------
    K_p : float
        Gain, finite (unit: output unit per input unit).
    """

    K_p: float
    N_COEF: ClassVar[int] = 1
    N_STATE: ClassVar[int] = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "K_p", check_finite("K_p", self.K_p))
        object.__setattr__(self, "coef", _frozen(np.array([self.K_p])))

    def initial_state(self) -> np.ndarray:
        """Empty state, shape ``(0,)``."""
        return np.zeros(0)

    @fill_doc(_DOCS)
    def step(self, state: np.ndarray, u: float) -> float:
        """Return ``K_p u``.

        Parameters
        ----------
        {{state_u}}

        Returns
        -------
        float
        """
        _check_state(state, 0)
        return p_step(self.coef, state, float(u))

    def simulate(self, u: Sequence[float] | np.ndarray) -> np.ndarray:
        """Response to an input sequence.

        Parameters
        ----------
        u : array_like
            Input samples.

        Returns
        -------
        numpy.ndarray
        """
        u = np.asarray(u, dtype=np.float64)
        state = self.initial_state()
        return np.array([p_step(self.coef, state, uk) for uk in u])

    def to_control(self, dt: float | bool = True) -> control.TransferFunction:
        """The gain as a discrete python-control transfer function.

        Parameters
        ----------
        dt : float or True
            Sampling period [s], or True for an unspecified one.

        Returns
        -------
        control.TransferFunction
        """
        return to_control(np.array([self.K_p, 0.0, 0.0, 0.0, 0.0]), dt)


class _ClampedBlock(_Coefficients):
    """Shared API of PI and PID; subclasses set the fields, ``coef``, ``N_STATE``, ``_kernel``."""

    N_STATE: ClassVar[int]
    dt: float
    u_min: float
    u_max: float

    @staticmethod
    def _kernel(coef: np.ndarray, state: np.ndarray, e: float, freeze: int) -> float:
        raise NotImplementedError

    def _store_gains(self, *gains: tuple[str, str]) -> float:
        """Check and store the ``(name, unit)`` gains (>= 0) and ``dt`` (> 0); return ``dt``."""
        for name, unit in gains:
            object.__setattr__(self, name, check_nonnegative(name, getattr(self, name), unit))
        dt = check_positive("dt", self.dt, "s")
        object.__setattr__(self, "dt", dt)
        return dt

    def _store_limits(self) -> tuple[float, float]:
        """Check and store ``u_min < u_max``; return them."""
        lo, hi = _check_limits(self.u_min, self.u_max)
        object.__setattr__(self, "u_min", lo)
        object.__setattr__(self, "u_max", hi)
        return lo, hi

    def initial_state(self) -> np.ndarray:
        """Zero state (see the module docstring for the layout)."""
        return np.zeros(self.N_STATE)

    def step(self, state: np.ndarray, e: float, freeze: int = 0) -> float:
        """Return the clamped output at ``t_k`` for error ``e``; advance ``state`` in place.

        ``freeze`` is +1 / -1 while a downstream saturation sits at its upper /
        lower limit, else 0.
        """
        _check_state(state, self.N_STATE)
        return self._kernel(self.coef, state, float(e), int(np.sign(freeze)))

    def simulate(
        self, e: Sequence[float] | np.ndarray, freeze: int | Sequence[int] | np.ndarray = 0
    ) -> np.ndarray:
        """Response to the error sequence ``e`` from the zero state.

        ``freeze`` is a scalar or a sequence of the same length as ``e``.
        """
        e = np.asarray(e, dtype=np.float64)
        fr = np.broadcast_to(np.sign(np.asarray(freeze)).astype(np.int64), e.shape)
        state = self.initial_state()
        return np.array(
            [self._kernel(self.coef, state, ek, int(fk)) for ek, fk in zip(e, fr, strict=True)]
        )


def _pi_coef(K_p: float, K_i: float, dt: float, u_min: float, u_max: float) -> np.ndarray:
    return np.array([K_p, 0.5 * K_i * dt, u_min, u_max])


@fill_doc(_DOCS)
@dataclass(frozen=True)
class PI(_ClampedBlock):
    """PI controller ``C(s) = K_p + K_i/s``, Tustin, clamped, with anti-windup.

    Used for the joint-torque feedback (paper Fig. 7, designed by pole
    placement on ``T_s = (K/s) dw``).

    Parameters
    ----------
    {{K_p_K_i}}
    dt : float
        Sampling period [s], > 0.
    {{limits}}

    Notes
    -----
    ``I_k = I_{k-1} + (K_i dt/2)(e_k + e_{k-1})`` and
    ``u_k = clip(K_p e_k + I_k, u_min, u_max)``. Anti-windup by conditional
    integration: the increment is dropped when it would push the unclamped
    output further beyond a limit, or when ``freeze`` reports a downstream
    saturation in that direction. Without limits this is exactly the Tustin
    discretization of ``C(s)`` (`to_control`).
    """

    K_p: float
    K_i: float
    dt: float
    u_min: float = -math.inf
    u_max: float = math.inf
    N_COEF: ClassVar[int] = 4
    N_STATE: ClassVar[int] = 2
    _kernel = staticmethod(pi_step)

    def __post_init__(self) -> None:
        dt = self._store_gains(("K_p", ""), ("K_i", "1/s"))
        lo, hi = self._store_limits()
        object.__setattr__(self, "coef", _frozen(_pi_coef(self.K_p, self.K_i, dt, lo, hi)))

    def section(self) -> np.ndarray:
        """``[b0, b1, b2, a1, a2]`` of the Tustin ``K_p + K_i/s`` (limits ignored)."""
        return tustin([self.K_p, self.K_i], [1.0, 0.0], self.dt)

    def to_control(self) -> control.TransferFunction:
        """Tustin discretization of the linear part ``K_p + K_i/s`` (limits ignored)."""
        return to_control(self.section(), self.dt)


@fill_doc(_DOCS)
@dataclass(frozen=True)
class PID(_ClampedBlock):
    """Parallel PID ``K_p + K_i/s + K_d s/(tau_d s + 1)``, Tustin, clamped, anti-windup.

    Used as the load-side PID position servo (paper Section IV-A).

    Parameters
    ----------
    {{K_p_K_i}}
    K_d : float
        Derivative gain [s times the unit of K_p], >= 0.
    dt : float
        Sampling period [s], > 0.
    tau_d : float, optional
        Derivative filter time constant [s], > dt/pi. Default ``4 dt``: a
        filter pole at ``1/(8 pi dt)`` (80 Hz at 2 kHz), low enough that the
        Tustin pole ``(2 tau_d - dt)/(2 tau_d + dt) = 7/9`` is positive
        (no alternating-sign ringing), high enough not to dominate a servo
        of a few tens of Hz.
    {{limits}}

    Notes
    -----
    The derivative acts on the error, so a reference step gives a derivative
    kick of ``K_d/tau_d`` times the step. Anti-windup as in `PI`.
    """

    K_p: float
    K_i: float
    K_d: float
    dt: float
    tau_d: float | None = None
    u_min: float = -math.inf
    u_max: float = math.inf
    # The PI's coefficients and state, then the derivative's TF2 section (`pid_step`).
    N_COEF: ClassVar[int] = PI.N_COEF + TF2_COEF
    N_STATE: ClassVar[int] = PI.N_STATE + _TF2Block.N_STATE
    _kernel = staticmethod(pid_step)

    def __post_init__(self) -> None:
        dt = self._store_gains(("K_p", ""), ("K_i", "1/s"), ("K_d", "s"))
        tau_d = 4.0 * dt if self.tau_d is None else check_positive("tau_d", self.tau_d, "s")
        if not tau_d > dt / math.pi:
            raise ParameterError(
                f"tau_d must be > dt/pi = {dt / math.pi:g} s (derivative filter cut-off below "
                f"Nyquist), got {tau_d!r}"
            )
        lo, hi = self._store_limits()
        object.__setattr__(self, "tau_d", tau_d)
        d_coef = tustin([self.K_d, 0.0], [tau_d, 1.0], dt)
        coef = np.concatenate((_pi_coef(self.K_p, self.K_i, dt, lo, hi), d_coef))
        object.__setattr__(self, "coef", _frozen(coef))

    def to_control(self) -> control.TransferFunction:
        """Tustin discretization of the linear part (limits ignored)."""
        K_p, K_i, K_d = self.K_p, self.K_i, self.K_d
        tau = cast(float, self.tau_d)  # filled in by __post_init__
        # (K_p + K_i/s + K_d s/(tau s + 1)) over the common denominator s (tau s + 1).
        num = [K_p * tau + K_d, K_p + K_i * tau, K_i]
        return to_control(tustin(num, [tau, 1.0, 0.0], self.dt), self.dt)
