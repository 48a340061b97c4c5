"""Memoryless backlash nonlinearities and the sigmoid-smoothed inverse (paper III-B, VI).

Backlash is modelled as a dead zone of half-width ``eps`` on the torsion
angle (paper Fig. 3; total play ``2 eps``). The joint-torque feed-forward
(Fig. 7) passes ``T_s*/K`` through an inverse model before the
pseudo-differential: the inverse dead zone (Section III-B) or the smoothed
inverse ``zeta'`` built on the sigmoid ``zeta`` (eq. (4)-(5), Section VI).

Each nonlinearity is one compiled scalar kernel (``*_scalar``) that the
compiled controller calls directly; the public functions (`dead_zone`, ...)
accept a float or an array and loop over that same kernel in compiled code.

The paper's preset and the tuning rule
--------------------------------------
Section VI tunes ``a`` first, then ``K_sig`` so that the intercept of the
slope-1 tangent of ``zeta`` matches the identified dead-zone width. The
paper's values ``K_sig = 0.050``, ``a = 5000`` (`PAPER_SIGMOID`) give an
intercept of about 23.7 mrad, about four times the identified
``eps = 6.0 mrad`` (Section II-C); the tuned ``K_sig`` for ``eps = 6 mrad``,
``a = 5000`` is about 0.0141. The paper does not say which width it matched
(the total play ``2 eps = 12 mrad`` does not explain it either); both sets
are provided and neither is corrected. The numbers, checked by the test
suite:

>>> f"{PAPER_SIGMOID.x1 * 1e3:.4f} mrad, {PAPER_SIGMOID.intercept * 1e3:.4f} mrad"
'1.1027 mrad, 23.6965 mrad'
>>> f"{tune_K_sig(6.0e-3, 5000.0):.6f}"
'0.014096'
>>> f"{SigmoidModel.tuned(6.0e-3).x1 * 1e3:.4f} mrad"
'0.8453 mrad'
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numba
import numpy as np

from twoinertia._docs import fill_doc
from twoinertia.errors import ParameterError
from twoinertia.params import check_nonnegative, check_positive

__all__ = [
    "BacklashCompensation",
    "COMP_INVERSE_DEAD_ZONE",
    "COMP_NONE",
    "COMP_SIGMOID",
    "PAPER_SIGMOID",
    "SigmoidModel",
    "compensation_code",
    "dead_zone",
    "inverse_dead_zone",
    "sigmoid",
    "sigmoid_x1",
    "smoothed_inverse",
    "tangent_intercept",
    "tune_K_sig",
]

_X = "x : float or numpy.ndarray\n    Input [rad]."
_DOCS = {
    "x": _X,
    "x_array": f"Parameters\n----------\n{_X}\n\nReturns\n-------\nfloat or numpy.ndarray",
    "K_sig_a": """
        K_sig : float
            Total gain [rad], > 0.
        a : float
            Steepness [1/rad], > 0; ``K_sig a > 4``.
        """,
}
"""Docstring fragments shared by this module (`twoinertia._docs.fill_doc`)."""

COMP_NONE = 0
"""No compensation: the identity."""
COMP_INVERSE_DEAD_ZONE = 1
"""Inverse dead zone ``x + eps sign(x)`` (Section III-B)."""
COMP_SIGMOID = 2
"""Sigmoid-smoothed inverse ``zeta'`` of eq. (5) (Section VI)."""

_COMP_CODES = {
    "none": COMP_NONE,
    "inverse_dead_zone": COMP_INVERSE_DEAD_ZONE,
    "sigmoid": COMP_SIGMOID,
}

# --------------------------------------------------------------------------- scalar kernels


@numba.njit(cache=True)
def dead_zone_scalar(x: float, eps: float) -> float:
    """Dead zone of half-width ``eps`` (paper Fig. 3): ``x -/+ eps`` outside, 0 inside."""
    if x > eps:
        return x - eps
    if x < -eps:
        return x + eps
    return 0.0 * x  # keeps NaN a NaN


@numba.njit(cache=True)
def inverse_dead_zone_scalar(x: float, eps: float) -> float:
    """Inverse dead zone ``x + eps sign(x)``, 0 at ``x = 0`` (Section III-B)."""
    if x > 0.0:
        return x + eps
    if x < 0.0:
        return x - eps
    return x


@numba.njit(cache=True)
def sigmoid_scalar(x: float, K_sig: float, a: float) -> float:
    """Sigmoid ``zeta(x) = K_sig (1/(1 + exp(-a x)) - 1/2)`` of eq. (4).

    Evaluated as the identical ``(K_sig/2) tanh(a x/2)``, which neither
    overflows for large ``|a x|`` nor cancels near 0.
    """
    return 0.5 * K_sig * math.tanh(0.5 * a * x)


@numba.njit(cache=True)
def sigmoid_x1_scalar(K_sig: float, a: float) -> float:
    """The ``x1 > 0`` with ``zeta'(x1) = 1``; NaN when ``K_sig a <= 4`` (no such point).

    ``dzeta/dx = (K_sig a/4) / cosh^2(a x/2)``, so ``x1 = (2/a) arccosh(sqrt(K_sig a)/2)``,
    the same point as ``s = logistic(a x1) = (1 + sqrt(1 - 4/(K_sig a)))/2``.
    """
    c2 = 0.25 * K_sig * a
    if not c2 >= 1.0:
        return math.nan
    return 2.0 / a * math.acosh(math.sqrt(c2))


@numba.njit(cache=True)
def tangent_intercept_scalar(K_sig: float, a: float) -> float:
    """Intercept ``zeta(x1) - x1`` of the slope-1 tangent at ``x1``; NaN when ``K_sig a <= 4``."""
    x1 = sigmoid_x1_scalar(K_sig, a)
    return sigmoid_scalar(x1, K_sig, a) - x1


@numba.njit(cache=True)
def smoothed_inverse_scalar(x: float, K_sig: float, a: float) -> float:
    """Smoothed inverse dead zone ``zeta'(x)`` of eq. (5)."""
    x1 = sigmoid_x1_scalar(K_sig, a)
    if x > x1:
        return x - x1 + sigmoid_scalar(x1, K_sig, a)
    if x < -x1:
        return x + x1 + sigmoid_scalar(-x1, K_sig, a)
    return sigmoid_scalar(x, K_sig, a)


@numba.njit(cache=True)
def compensate_scalar(code: int, x: float, eps: float, K_sig: float, a: float) -> float:
    """Apply the compensation selected by ``code`` (``COMP_*``) to ``x``.

    ``eps`` is used by `COMP_INVERSE_DEAD_ZONE`, ``K_sig`` and ``a`` by
    `COMP_SIGMOID`; the unused ones are ignored. An unknown code returns NaN
    (validate with `compensation_code` at design time).
    """
    if code == COMP_NONE:
        return x
    if code == COMP_INVERSE_DEAD_ZONE:
        return inverse_dead_zone_scalar(x, eps)
    if code == COMP_SIGMOID:
        return smoothed_inverse_scalar(x, K_sig, a)
    return math.nan


# Compiled loops over the kernels above, so the array API has no second formula.
@numba.njit(cache=True)
def _dead_zone_loop(x: np.ndarray, eps: float) -> np.ndarray:
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = dead_zone_scalar(x[i], eps)
    return out


@numba.njit(cache=True)
def _compensate_loop(x: np.ndarray, code: int, eps: float, K_sig: float, a: float) -> np.ndarray:
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = compensate_scalar(code, x[i], eps, K_sig, a)
    return out


@numba.njit(cache=True)
def _sigmoid_loop(x: np.ndarray, K_sig: float, a: float) -> np.ndarray:
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = sigmoid_scalar(x[i], K_sig, a)
    return out


# --------------------------------------------------------------------------- public API

ArrayLike = float | np.ndarray


def _apply(loop: Callable[..., np.ndarray], x: ArrayLike, *params: float | int) -> ArrayLike:
    """Run a compiled loop over ``x`` (float or array); return a float or an array of its shape."""
    arr = np.asarray(x, dtype=np.float64)
    out = loop(np.ascontiguousarray(arr).reshape(-1), *params).reshape(arr.shape)
    return float(out[()]) if out.ndim == 0 else out


def _check_sigmoid(K_sig: float, a: float) -> tuple[float, float]:
    K_sig = check_positive("K_sig", K_sig)
    a = check_positive("a", a, "1/rad")
    if not 0.25 * K_sig * a > 1.0:
        raise ParameterError(
            f"K_sig * a must be > 4 for the sigmoid slope K_sig a/4 to reach 1, got "
            f"K_sig * a = {K_sig * a:g} (K_sig={K_sig!r}, a={a!r}); raise K_sig or a"
        )
    return K_sig, a


def dead_zone(x: ArrayLike, eps: float) -> ArrayLike:
    """Dead zone of half-width ``eps`` (paper Fig. 3).

    Parameters
    ----------
    x : float or numpy.ndarray
        Input, e.g. the torsion angle [rad].
    eps : float
        Half-width [rad], >= 0; the total play is ``2 eps``.

    Returns
    -------
    float or numpy.ndarray
        ``x - eps`` for ``x > eps``, 0 for ``|x| <= eps``, ``x + eps`` for
        ``x < -eps``; same shape as ``x``.
    """
    return _apply(_dead_zone_loop, x, check_nonnegative("eps", eps, "rad"))


@fill_doc(_DOCS)
def inverse_dead_zone(x: ArrayLike, eps: float) -> ArrayLike:
    """Inverse dead zone ``x + eps sign(x)`` (Section III-B), 0 at 0.

    Parameters
    ----------
    {{x}}
    eps : float
        Dead-zone half-width [rad], >= 0.

    Returns
    -------
    float or numpy.ndarray
        Same shape as ``x``; ``dead_zone(inverse_dead_zone(x, eps), eps) == x``.
    """
    eps = check_nonnegative("eps", eps, "rad")
    return _apply(_compensate_loop, x, COMP_INVERSE_DEAD_ZONE, eps, 1.0, 1.0)


@fill_doc(_DOCS)
def sigmoid(x: ArrayLike, K_sig: float, a: float) -> ArrayLike:
    """Sigmoid ``zeta(x) = K_sig (1/(1 + exp(-a x)) - 1/2)``, eq. (4).

    Parameters
    ----------
    {{x}}
    K_sig : float
        Total gain [rad], > 0 (the range of ``zeta`` is ``(-K_sig/2, K_sig/2)``).
    a : float
        Steepness [1/rad], > 0.

    Returns
    -------
    float or numpy.ndarray
        Same shape as ``x``.
    """
    K_sig = check_positive("K_sig", K_sig)
    a = check_positive("a", a, "1/rad")
    return _apply(_sigmoid_loop, x, K_sig, a)


@fill_doc(_DOCS)
def sigmoid_x1(K_sig: float, a: float) -> float:
    """The point ``x1 > 0`` where ``dzeta/dx = 1`` (Fig. 16(b)).

    The smoothed inverse of eq. (5) is the sigmoid on ``[-x1, x1]`` and its
    slope-1 tangents outside. The sigmoid's steepest slope is ``K_sig a/4`` (at
    0), so ``x1`` exists only for ``K_sig a > 4``; otherwise `ParameterError`.

    Parameters
    ----------
    {{K_sig_a}}

    Returns
    -------
    x1 : float
        The switching point [rad], > 0.

    Notes
    -----
    With ``s = 1/(1 + exp(-a x1))``, ``K_sig a s (1 - s) = 1`` gives
    ``s = (1 + sqrt(1 - 4/(K_sig a)))/2`` and ``x1 = ln(s/(1 - s))/a``,
    evaluated as ``(2/a) arccosh(sqrt(K_sig a)/2)``.
    """
    return float(sigmoid_x1_scalar(*_check_sigmoid(K_sig, a)))


@fill_doc(_DOCS)
def tangent_intercept(K_sig: float, a: float) -> float:
    """Offset ``zeta(x1) - x1`` of the slope-1 tangent, the sigmoid model's ``eps``.

    The tangent at ``x1`` is ``x + (zeta(x1) - x1)``, the branch ``x > x1``
    of eq. (5); it plays the role of ``x + eps`` in the inverse dead zone.

    Parameters
    ----------
    {{K_sig_a}}

    Returns
    -------
    float
        Intercept [rad], > 0.
    """
    K_sig, a = _check_sigmoid(K_sig, a)
    return float(tangent_intercept_scalar(K_sig, a))


@fill_doc(_DOCS)
def smoothed_inverse(x: ArrayLike, K_sig: float, a: float) -> ArrayLike:
    """Sigmoid-smoothed inverse dead zone ``zeta'(x)``, eq. (5).

    Parameters
    ----------
    {{x}}
    {{K_sig_a}}

    Returns
    -------
    float or numpy.ndarray
        ``x + x1 + zeta(-x1)`` for ``x < -x1``, ``zeta(x)`` on ``[-x1, x1]``,
        ``x - x1 + zeta(x1)`` for ``x > x1``; same shape as ``x``. Odd,
        non-decreasing and continuously differentiable.
    """
    K_sig, a = _check_sigmoid(K_sig, a)
    return _apply(_compensate_loop, x, COMP_SIGMOID, 0.0, K_sig, a)


def tune_K_sig(eps: float, a: float) -> float:
    """Section VI tuning rule: the ``K_sig`` whose tangent intercept equals ``eps``.

    Parameters
    ----------
    eps : float
        Identified dead-zone half-width [rad], > 0.
    a : float
        Steepness [1/rad], > 0, tuned first.

    Returns
    -------
    float
        ``K_sig`` [rad] with ``tangent_intercept(K_sig, a) == eps``.

    Notes
    -----
    The intercept rises monotonically from 0 at ``K_sig = 4/a`` (where
    ``x1 = 0``) without bound, roughly like ``K_sig/2``; the bracket starts at
    ``[4/a, 4/a + 2 eps]`` and doubles its upper end until it holds the root.
    """
    eps = check_positive("eps", eps, "rad")
    a = check_positive("a", a, "1/rad")
    k_lo = 4.0 / a

    def residual(K_sig: float) -> float:
        if (
            not 0.25 * K_sig * a > 1.0
        ):  # 4/a itself may round below the domain; intercept is 0 there
            return -eps
        return tangent_intercept_scalar(K_sig, a) - eps

    from scipy import optimize

    width = 2.0 * eps
    while residual(k_lo + width) <= 0.0:
        width *= 2.0
    return float(
        optimize.brentq(
            residual, k_lo, k_lo + width, xtol=1e-15 * k_lo, rtol=4.0 * np.finfo(float).eps
        )
    )


def compensation_code(name: str) -> int:
    """Map a compensation name to its ``COMP_*`` code for `compensate_scalar`.

    Parameters
    ----------
    name : str
        ``'none'``, ``'inverse_dead_zone'`` or ``'sigmoid'``.

    Returns
    -------
    int
        `COMP_NONE`, `COMP_INVERSE_DEAD_ZONE` or `COMP_SIGMOID`.
    """
    try:
        return _COMP_CODES[name]
    except (KeyError, TypeError):
        raise ParameterError(
            f"unknown compensation {name!r}; valid names: {', '.join(map(repr, _COMP_CODES))}"
        ) from None


@dataclass(frozen=True)
class SigmoidModel:
    """Sigmoid backlash-compensation model, eq. (4)-(5).

    Parameters
    ----------
    K_sig : float
        Total gain [rad], > 0.
    a : float
        Steepness [1/rad], > 0; ``K_sig a > 4`` so that the slope reaches 1.
    """

    K_sig: float
    a: float

    def __post_init__(self) -> None:
        K_sig, a = _check_sigmoid(self.K_sig, self.a)
        object.__setattr__(self, "K_sig", K_sig)
        object.__setattr__(self, "a", a)

    @classmethod
    def tuned(cls, eps: float, a: float = 5000.0) -> SigmoidModel:
        """The model with steepness ``a`` [1/rad] whose tangent intercept is ``eps`` [rad]."""
        return cls(K_sig=tune_K_sig(eps, a), a=a)

    @property
    def x1(self) -> float:
        """Point of unit slope [rad] (`sigmoid_x1`)."""
        return sigmoid_x1(self.K_sig, self.a)

    @property
    def intercept(self) -> float:
        """Tangent intercept [rad] (`tangent_intercept`), the model's effective ``eps``."""
        return tangent_intercept(self.K_sig, self.a)

    @fill_doc(_DOCS)
    def sigmoid(self, x: ArrayLike) -> ArrayLike:
        """``zeta(x)``, eq. (4).

        {{x_array}}
        """
        return sigmoid(x, self.K_sig, self.a)

    @fill_doc(_DOCS)
    def smoothed_inverse(self, x: ArrayLike) -> ArrayLike:
        """``zeta'(x)``, eq. (5).

        {{x_array}}
        """
        return smoothed_inverse(x, self.K_sig, self.a)


PAPER_SIGMOID = SigmoidModel(K_sig=0.050, a=5000.0)
"""The paper's values (Section VI): ``K_sig = 0.050``, ``a = 5000``."""


@dataclass(frozen=True)
class BacklashCompensation:
    """The inverse backlash model of the joint-torque feed-forward (Fig. 7), as a block.

    Parameters
    ----------
    kind : {'none', 'inverse_dead_zone', 'sigmoid'}
        Identity, the inverse dead zone (Section III-B) or the smoothed
        inverse ``zeta'`` of eq. (5) (Section VI).
    eps : float
        Dead-zone half-width of the inverse dead zone [rad], >= 0.
    K_sig, a : float
        Sigmoid parameters of eq. (4) [rad, 1/rad]; with ``kind='sigmoid'``
        ``K_sig a > 4`` is required.

    Notes
    -----
    ``coef = [code, eps, K_sig, a]`` is what the compiled controller reads
    (`compensate_scalar`); memoryless, no state.
    """

    kind: str = "none"
    eps: float = 0.0
    K_sig: float = PAPER_SIGMOID.K_sig
    a: float = PAPER_SIGMOID.a
    N_COEF: ClassVar[int] = 4
    N_STATE: ClassVar[int] = 0

    def __post_init__(self) -> None:
        code = compensation_code(self.kind)
        check_nonnegative("eps", self.eps, "rad")
        if self.kind == "sigmoid":
            _check_sigmoid(self.K_sig, self.a)
        else:
            check_positive("K_sig", self.K_sig)
            check_positive("a", self.a, "1/rad")
        c = np.array([float(code), float(self.eps), float(self.K_sig), float(self.a)])
        c.flags.writeable = False
        object.__setattr__(self, "_coef", c)

    @property
    def coef(self) -> np.ndarray:
        """``[code, eps, K_sig, a]`` (read-only)."""
        return self._coef  # type: ignore[attr-defined,no-any-return]

    def apply(self, x: ArrayLike) -> ArrayLike:
        """The compensated value of ``x``.

        Parameters
        ----------
        x : float or numpy.ndarray
            Input, the torsion-angle reference ``T_s*/K`` [rad].

        Returns
        -------
        float or numpy.ndarray
            Same shape as ``x``.
        """
        return _apply(
            _compensate_loop, x, compensation_code(self.kind), self.eps, self.K_sig, self.a
        )
