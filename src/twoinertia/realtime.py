"""Real-time step API: the Fig. 7 controller one sample at a time, for deployment.

`RealTimeController.step(theta_M, theta_L, T_ref)` takes the two encoder
angles [rad] and the torque reference [N m] of sample ``k`` and returns the
motor torque [N m] to apply over the next period. Velocities are estimated
from the angles by the design's estimator (`ControllerDesign.velocity`, the
pseudo-differential by default, as on the bench). One call
runs one compiled kernel (`rt_step`) on preallocated arrays: no allocation.
The same `twoinertia.controller.supervised_step` kernel runs in the simulator.

Faults. Every sample passes the checks of `twoinertia.supervisor` (the
design's `ControllerDesign.supervisor`) before the controller runs: a NaN or
inf angle or reference, a sample flagged ``valid=False`` (not received), an
encoder increment beyond the speed limit or the motor model, a motor encoder
stuck while the motor must move. On the first failed check the fault latches
(`RealTimeController.fault_active`, `RealTimeController.fault_code`), the
controller's integrators and observers stop, and `step` returns the last good
command for ``hold_s``, then a linear ramp to zero over ``ramp_s``, then zero:
always a finite torque within ``T_max``, never an exception. `reset` clears
the fault with the rest of the state.
"""

from __future__ import annotations

import math

import numpy as np

from twoinertia._jit import kernel
from twoinertia.controller import FAULT_CODE, FAULT_LATCHED, OUT, ControllerDesign, supervised_step
from twoinertia.errors import ParameterError
from twoinertia.params import check_type
from twoinertia.sensors import sense
from twoinertia.supervisor import FaultCode

__all__ = ["RealTimeController", "rt_step"]


@kernel
def rt_step(sc, ss, coef, cs, buf, theta_M, theta_L, T_ref, T_Lm, valid):
    """Velocity estimation from the angles, then one supervised controller sample.

    The kernel `RealTimeController.step` calls (and the C export reproduces).

    Parameters
    ----------
    sc, ss : numpy.ndarray
        Sensor coefficients and state (`twoinertia.sensors.sense`).
    coef, cs : numpy.ndarray
        Controller coefficients and state (``ControllerDesign.coef``,
        ``ControllerDesign.initial_state()``); the state is updated in place.
    buf : numpy.ndarray
        Scratch of 8 entries: the angles in, the measurements at ``buf[4:8]``.
    theta_M, theta_L : float
        Encoder angles [rad].
    T_ref : float
        Torque reference [N m].
    T_Lm : float
        Measured load torque [N m] (LTC).
    valid : float
        1.0 for a fresh sample, 0.0 for a dropped one.

    Returns
    -------
    float
        The motor torque command T_M [N m].
    """
    buf[0] = theta_M
    buf[1] = theta_L
    y = buf[4:8]
    sense(sc, ss, buf, y)
    return supervised_step(coef, cs, y, T_ref, T_Lm, valid)


class RealTimeController:
    """Stateful wrapper around the compiled controller for a real-time loop.

    Parameters
    ----------
    design : ControllerDesign
        The controller; ``design.dt`` must be the loop period, its
        ``velocity`` estimator ('pseudo' or 'backward') computes omega_M,
        omega_L from the angles, and its ``supervisor`` must assume the
        encoders' resolution (``encoder_bits``).
    """

    def __init__(self, design: ControllerDesign) -> None:
        check_type("design", design, ControllerDesign)
        if design.velocity.method == "ideal":
            raise ParameterError(
                "design.velocity is 'ideal', which a real-time controller cannot measure; "
                "design with VelocityEstimator('pseudo') or ('backward')"
            )
        self.design = design
        cfg = design.sensors()
        self._sc = cfg.coefficients(design.dt)
        self._coef = np.asarray(design.coef)
        self._ss = cfg.initial_state()
        self._cs = design.initial_state()
        self._buf = np.zeros(8)
        self.reset()

    def reset(self) -> None:
        """Back to rest: all filter, observer and integrator states zero, no fault."""
        self._ss[:] = 0.0
        self._cs[:] = 0.0
        self._buf[:] = 0.0

    def step(
        self,
        theta_M: float,
        theta_L: float,
        T_ref: float,
        T_Lm: float = 0.0,
        *,
        valid: bool = True,
    ) -> float:
        """One sample: angles [rad], reference [N m] -> motor torque [N m].

        Parameters
        ----------
        theta_M, theta_L : float
            Encoder angles at ``t_k`` [rad] (ignored when ``valid`` is False).
        T_ref : float
            Joint-torque (JTC) or load-side torque (LTC) reference [N m].
        T_Lm : float
            Load-side motor torque applied from ``t_k`` on [N m].
        valid : bool
            False when the sample was not received (a lost frame): a fault.

        Returns
        -------
        float
            The command, finite and within ``T_max``; after a fault the safe
            stop of the module docstring.

        Raises
        ------
        ParameterError
            Only with the design's supervisor disabled, on a non-finite command.
        """
        T_M = rt_step(
            self._sc,
            self._ss,
            self._coef,
            self._cs,
            self._buf,
            float(theta_M),
            float(theta_L),
            float(T_ref),
            float(T_Lm),
            1.0 if valid else 0.0,
        )
        if not math.isfinite(T_M):  # only with the supervisor disabled
            raise ParameterError(
                f"non-finite motor torque from inputs theta_M={theta_M!r}, theta_L={theta_L!r}, "
                f"T_ref={T_ref!r} with the supervisor disabled; enable it "
                "(Supervisor(enabled=True)) or call reset() after fixing the inputs"
            )
        return T_M

    @property
    def fault_active(self) -> bool:
        """True from the first faulty sample until `reset`."""
        return bool(self._cs[FAULT_LATCHED] != 0.0)

    @property
    def fault_code(self) -> FaultCode:
        """The checks that failed on the sample that latched the fault (0: none)."""
        return FaultCode(int(self._cs[FAULT_CODE]))

    @property
    def T_s_hat(self) -> float:
        """Latest RFOB joint-torque estimate [N m]."""
        return float(self._cs[OUT["T_s_hat"]])

    @property
    def d_L_hat(self) -> float:
        """Latest LDOB load-disturbance estimate [N m]."""
        return float(self._cs[OUT["d_L_hat"]])
