"""Real-time step API: the Fig. 7 controller one sample at a time, for deployment.

`RealTimeController.step(theta_M, theta_L, T_ref)` takes the two encoder
angles [rad] and the torque reference [N m] of sample ``k`` and returns the
motor torque [N m] to apply over the next period. Velocities are estimated
from the angles by the design's estimator (`ControllerDesign.velocity`, the
pseudo-differential by default, as on the bench). One call
runs one compiled kernel (`rt_step`) on preallocated arrays: no allocation.
The same `twoinertia.controller.controller_step` kernel runs in the simulator.
"""

from __future__ import annotations

import math

import numpy as np

from twoinertia._jit import kernel
from twoinertia.controller import OUT, ControllerDesign, controller_step
from twoinertia.errors import ParameterError
from twoinertia.sensors import sense

__all__ = ["RealTimeController", "rt_step"]


@kernel
def rt_step(sc, ss, coef, cs, buf, theta_M, theta_L, T_ref, T_Lm):
    """Velocity estimation from the angles, then one controller sample."""
    buf[0] = theta_M
    buf[1] = theta_L
    sense(sc, ss, buf, buf[4:8])
    return controller_step(coef, cs, buf[6], buf[7], T_ref, T_Lm)


class RealTimeController:
    """Stateful wrapper around the compiled controller for a real-time loop.

    Parameters
    ----------
    design : ControllerDesign
        The controller; ``design.dt`` must be the loop period, and its
        ``velocity`` estimator ('pseudo' or 'backward') computes omega_M,
        omega_L from the angles.
    """

    def __init__(self, design: ControllerDesign) -> None:
        if not isinstance(design, ControllerDesign):
            raise ParameterError(f"design must be a ControllerDesign, got {type(design).__name__}")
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
        """Back to rest: all filter, observer and integrator states zero."""
        self._ss[:] = 0.0
        self._cs[:] = 0.0
        self._buf[:] = 0.0

    def step(self, theta_M: float, theta_L: float, T_ref: float, T_Lm: float = 0.0) -> float:
        """One sample: angles [rad], reference [N m] -> motor torque [N m]."""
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
        )
        if not math.isfinite(T_M):
            raise ParameterError(
                f"non-finite motor torque from inputs theta_M={theta_M!r}, theta_L={theta_L!r}, "
                f"T_ref={T_ref!r}; call reset() after fixing the inputs"
            )
        return T_M

    @property
    def T_s_hat(self) -> float:
        """Latest RFOB joint-torque estimate [N m]."""
        return float(self._cs[OUT["T_s_hat"]])

    @property
    def d_L_hat(self) -> float:
        """Latest LDOB load-disturbance estimate [N m]."""
        return float(self._cs[OUT["d_L_hat"]])
