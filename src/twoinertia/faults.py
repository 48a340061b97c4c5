"""Sensor faults injected into a simulated run: what the controller measures goes wrong.

A `Fault` is one failure of one sensor over the samples ``k`` with
``time <= t_k < time + duration``. The engine (`twoinertia.engine.simulate`,
``fault=``) applies it to the angles the controller reads, before its
velocity estimator (`inject`); the simulated bench (`twoinertia.bench.BenchConfig`,
``fault=``) also to its torque sensor. How the controller answers is the
business of `twoinertia.supervisor`.

Kinds
-----
``'nan'``
    The encoder reading is NaN (a broken line read as garbage).
``'dropped'``
    The samples are not received: the controller is told so (``valid = 0``);
    ``encoder`` is ignored.
``'stuck'``
    The encoder reading stays at its value of the first faulty sample.
``'jump'``
    The reading is offset by ``counts`` encoder counts (lost or extra counts;
    a flipped bit ``b`` of the count word is ``2**b`` counts); a duration of
    one period is a one-sample glitch.
``'torque_sensor'``
    The bench's torque sensor reads ``reading_Nm`` (NaN: a dead sensor).
    The controller does not use that sensor (it estimates ``T_s`` with the
    RFOB), so its command is unchanged and no fault is flagged; only the
    logged ``T_s_measured`` shows the failure.

The load-side servo of the bench keeps its own reading of the load angle:
the fault is in the Fig. 7 controller's channel, not in the plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from twoinertia._jit import kernel_inline
from twoinertia.errors import ParameterError
from twoinertia.params import check_nonnegative

__all__ = ["FAULT_KINDS", "Fault", "inject"]

FAULT_KINDS = ("nan", "dropped", "stuck", "jump", "torque_sensor")
"""The kinds of `Fault`, in the order of their codes (1, 2, ...; 0 = no fault)."""
_NAN, _DROPPED, _STUCK, _JUMP = 1, 2, 3, 4
N_COEF = 5  # [kind, first sample, end sample, angle index (0 motor, 1 load), offset rad]
N_STATE = 2  # [frozen, frozen reading]
_ENCODERS = ("motor", "load")


@dataclass(frozen=True)
class Fault:
    """One sensor fault of a simulated run (module docstring for the kinds).

    Parameters
    ----------
    kind : {'nan', 'dropped', 'stuck', 'jump', 'torque_sensor'}
        What goes wrong.
    time : float
        When it starts [s], >= 0.
    duration : float
        How long it lasts [s], > 0 (``math.inf``: to the end of the run).
    encoder : {'motor', 'load'}
        Which encoder ('nan', 'stuck', 'jump').
    counts : int
        Size of a 'jump' in encoder counts, nonzero.
    reading_Nm : float
        What a failed torque sensor reads [N m] ('torque_sensor'; NaN by default).
    """

    kind: str
    time: float
    duration: float = math.inf
    encoder: str = "motor"
    counts: int = 0
    reading_Nm: float = math.nan

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise ParameterError(
                f"fault kind must be one of {list(FAULT_KINDS)}, got {self.kind!r}"
            )
        check_nonnegative("fault time", self.time, "s")
        d = self.duration
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not d > 0.0:
            raise ParameterError(f"fault duration must be > 0 s (inf: to the end), got {d!r}")
        if self.encoder not in _ENCODERS:
            raise ParameterError(f"fault encoder must be 'motor' or 'load', got {self.encoder!r}")
        c = self.counts
        if isinstance(c, bool) or not isinstance(c, int):
            raise ParameterError(f"fault counts must be an integer, got {c!r}")
        if self.kind == "jump" and c == 0:
            raise ParameterError("a 'jump' fault needs counts != 0 (its size in encoder counts)")
        r = self.reading_Nm
        if isinstance(r, bool) or not isinstance(r, (int, float)):
            raise ParameterError(f"fault reading_Nm must be a number [N m], got {r!r}")

    def samples(self, dt: float, n: int) -> tuple[int, int]:
        """``(k0, k1)``: the fault covers samples ``k0 <= k < k1`` of a run of ``n`` at ``dt``.

        Parameters
        ----------
        dt : float
            Sampling period [s].
        n : int
            Number of samples of the run.
        """
        k0 = math.ceil(self.time / dt - 1e-9)
        if k0 >= n:
            raise ParameterError(
                f"fault time = {self.time:g} s is after the run's last sample "
                f"(t = {(n - 1) * dt:g} s); start it earlier or run longer"
            )
        end = self.time + self.duration
        k1 = n if math.isinf(end) else min(n, math.ceil(end / dt - 1e-9))
        if k1 <= k0:
            raise ParameterError(
                f"fault duration = {self.duration:g} s covers no sample at dt = {dt:g} s; "
                "make it at least dt"
            )
        return k0, k1

    def coefficients(self, dt: float, n: int, resolution: float) -> np.ndarray:
        """The coefficient array of `inject` for a run of ``n`` samples.

        Parameters
        ----------
        dt : float
            Sampling period [s].
        n : int
            Number of samples.
        resolution : float
            One encoder count [rad] (of the run's `twoinertia.sensors.SensorConfig`).
        """
        if self.kind == "torque_sensor":
            raise ParameterError(
                "a 'torque_sensor' fault needs the bench's torque sensor: "
                "use twoinertia.bench.run_bench with BenchConfig(fault=...)"
            )
        if self.kind == "jump" and resolution == 0.0:
            raise ParameterError(
                "a 'jump' fault in counts needs encoders: give the run "
                "sensors=SensorConfig(encoder_bits=...)"
            )
        k0, k1 = self.samples(dt, n)
        code = FAULT_KINDS.index(self.kind) + 1
        side = _ENCODERS.index(self.encoder)
        return np.array([code, k0, k1, side, self.counts * resolution], dtype=float)

    @staticmethod
    def initial_state() -> np.ndarray:
        """A fresh state for `inject`."""
        return np.zeros(N_STATE)


@kernel_inline
def inject(f, fs, k, xs, xm):
    """What the controller's encoders see of the plant state ``xs`` at sample ``k``.

    Copies ``xs[:4]`` into ``xm`` and applies the fault ``f`` to its angles.

    Parameters
    ----------
    f : numpy.ndarray
        The fault's coefficients (`Fault.coefficients`).
    fs : numpy.ndarray
        Its state (`Fault.initial_state`), updated in place.
    k : int
        Sample index.
    xs : numpy.ndarray
        Plant state ``[theta_M, theta_L, omega_M, omega_L, ...]``.
    xm : numpy.ndarray
        Output: the state as the encoders read it (4 entries, written).

    Returns
    -------
    float
        0.0 for a dropped sample, else 1.0.
    """
    xm[0] = xs[0]
    xm[1] = xs[1]
    xm[2] = xs[2]
    xm[3] = xs[3]
    if k < f[1] or k >= f[2]:
        return 1.0
    kind = f[0]
    i = int(f[3])
    if kind == _STUCK:
        if fs[0] == 0.0:
            fs[0] = 1.0
            fs[1] = xs[i]
        xm[i] = fs[1]
    elif kind == _JUMP:
        xm[i] = xs[i] + f[4]
    elif kind == _NAN:
        xm[i] = math.nan
    elif kind == _DROPPED:
        return 0.0
    return 1.0
