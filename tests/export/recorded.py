"""What the Python controller saw and did in the reproduction cases, for the C equality tests.

`record(name)` runs the case ``name`` of `twoinertia.scenarios` (Table I,
eps = 6 mrad) and returns its controller inputs sample by sample: the true
velocities of an ideal Section IV run, or the 20-bit encoder readings of a
bench run (the angles of the trace quantized by `twoinertia.sensors.quantize_angles`,
which the bench's controller received), the reference and the load-side motor
torque. The design is rebuilt from the case's settings the way the cases build
it (`twoinertia.scenarios.base.design_for`, `ideal_design`, the bench's torque
limit); `record` checks that the Python controller re-run on the recorded
inputs commands exactly what it commanded in the closed loop, so the rebuilt
design and the inputs are the ones the case ran.

`python_run` is the reference of the tests: the compiled Python step on those
inputs (`twoinertia.controller.controller_step`, or `twoinertia.realtime.rt_step`
from the angles, as `RealTimeController.step` runs it), with the whole state
after every sample.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from twoinertia.bench import BenchConfig
from twoinertia.controller import ControllerDesign, controller_step
from twoinertia.engine import Trace
from twoinertia.params import PlantParams
from twoinertia.realtime import rt_step
from twoinertia.scenarios import CASES
from twoinertia.scenarios.base import base_design, ideal_design, plant_with_eps
from twoinertia.sensors import quantize_angles

PLANT = PlantParams()  # Table I, eps = 6 mrad: the cases' nominal plant
BENCH = BenchConfig()


@dataclass(frozen=True)
class Recording:
    """A case's controller inputs at ``t_k`` and what the controller commanded.

    ``angles``: the controller saw the encoder readings ``theta_M``, ``theta_L``
    (and estimated the velocities); otherwise the velocities ``omega_M``, ``omega_L``.
    ``trace``: the case's closed-loop run (None for a variant) on the true ``plant``.
    """

    name: str
    design: ControllerDesign
    angles: bool
    omega_M: np.ndarray
    omega_L: np.ndarray
    theta_M: np.ndarray
    theta_L: np.ndarray
    T_ref: np.ndarray
    T_Lm: np.ndarray
    T_M_cmd: np.ndarray = field(repr=False)
    trace: Trace | None = field(default=None, repr=False, compare=False)
    plant: PlantParams = PLANT

    @property
    def n(self) -> int:
        return int(self.T_ref.size)

    def with_design(self, name: str, **changes: Any) -> Recording:
        """The same inputs for a changed design (a variant: not closed-loop consistent)."""
        return replace(self, name=name, design=self.design.replace(**changes), trace=None)


@dataclass(frozen=True)
class PythonRun:
    """The Python controller on a recording: T_M and the state after every sample."""

    T_M: np.ndarray
    state: np.ndarray  # (n, STATE_SIZE)
    velocity_state: np.ndarray | None  # (n, 7) of twoinertia.sensors.sense, angles only
    omega_hat: np.ndarray | None  # (n, 2) estimated velocities, angles only


def _design_of(name: str, settings: dict[str, Any]) -> ControllerDesign:
    """The design the case ran (see `twoinertia.scenarios.base`)."""
    keys = ("compensation", "mode", "f_pd_Hz", "K_sig", "a")
    d = base_design(PLANT).replace(**{k: settings[k] for k in keys})
    if name.endswith("_bench"):
        return d.replace(T_max=min(d.T_max, BENCH.T_max))
    return ideal_design(PLANT, d)


@functools.cache
def record(name: str, **overrides: Any) -> Recording:
    """Run the case ``name`` (with setting ``overrides``) and record its controller inputs.

    Parameters
    ----------
    name : str
        A closed-loop case of `twoinertia.scenarios.CASES`.
    **overrides
        Case settings.
    """
    res = CASES[name].run(PLANT, **overrides)
    tr = res.trace
    design = _design_of(name, res.settings)
    bench = name.endswith("_bench")
    changed = ",".join(f"{k}={v}" for k, v in overrides.items())
    rec = Recording(
        name=f"{name}[{changed}]" if changed else name,
        design=design,
        angles=bench,
        omega_M=tr.omega_M,
        omega_L=tr.omega_L,
        theta_M=quantize_angles(tr.theta_M, BENCH.encoder_bits) if bench else tr.theta_M,
        theta_L=quantize_angles(tr.theta_L, BENCH.encoder_bits) if bench else tr.theta_L,
        T_ref=tr.extra["T_ref"],
        T_Lm=tr.T_Lm,
        T_M_cmd=tr.extra["T_M_cmd"],
        trace=tr,
        plant=plant_with_eps(PLANT, res.settings["eps_mrad"]),
    )
    # The rebuilt design on the recorded inputs commands what the case's controller did.
    np.testing.assert_array_equal(python_run(rec).T_M, rec.T_M_cmd, err_msg=rec.name)
    return rec


def python_run(rec: Recording) -> PythonRun:
    """The compiled Python controller on ``rec``'s inputs, sample by sample.

    Parameters
    ----------
    rec : Recording
        Inputs and design.
    """
    design = rec.design
    coef = np.asarray(design.coef)
    cs = design.initial_state()
    n = rec.n
    T_M = np.empty(n)
    state = np.empty((n, cs.size))
    if rec.angles:
        cfg = design.sensors()
        sc, ss, buf = cfg.coefficients(design.dt), cfg.initial_state(), np.zeros(8)
        vstate, omega = np.empty((n, ss.size)), np.empty((n, 2))
        for k in range(n):
            T_M[k] = rt_step(
                sc, ss, coef, cs, buf, rec.theta_M[k], rec.theta_L[k], rec.T_ref[k], rec.T_Lm[k]
            )
            state[k], vstate[k], omega[k] = cs, ss, buf[6:8]
        return PythonRun(T_M, state, vstate, omega)
    for k in range(n):
        T_M[k] = controller_step(
            coef, cs, rec.omega_M[k], rec.omega_L[k], rec.T_ref[k], rec.T_Lm[k]
        )
        state[k] = cs
    return PythonRun(T_M, state, None, None)
