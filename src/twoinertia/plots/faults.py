"""The figure of the sensor-fault case: the supervisor's safe stop against the bare controller.

Same conventions as `twoinertia.plots.paper` (results and an optional ``ax``
in, the `matplotlib.figure.Figure` out, nothing saved, no pyplot).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from twoinertia.plots.paper import _finish
from twoinertia.plots.style import MAIN, OTHER, REF, SHARED_X, subplots

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from twoinertia.plots.style import AxesLike
    from twoinertia.scenarios.base import CaseResult

__all__ = ["plot_fig11_fault"]


def plot_fig11_fault(fault: CaseResult, *, ax: AxesLike = None) -> Figure:
    """The bench step under an encoder fault: joint torque, motor torque, fault flag.

    Supervised run (blue) against the same run with the supervisor disabled
    (red dashed); the fault time is the grey vertical line.

    Parameters
    ----------
    fault : CaseResult
        ``fig11_fault_jump_bench``.
    ax : 3 Axes, optional
        Joint torque, motor torque, fault flag (default: a new figure).
    """
    sup, bare = fault.traces["response"], fault.traces["unsupervised"]
    t, t0 = sup.t, fault.settings["fault_time_s"]
    T_max = fault.metrics["T_max_Nm"]
    what = f"{fault.settings['encoder']} encoder jump of {fault.settings['jump_counts']} counts"
    fig, axes = subplots(ax, (3, 1), (8, 7.5), sharex=True, margins=SHARED_X)
    a, b, c = axes[:, 0]
    a.plot(t, sup.extra["T_ref"], label="reference", **REF)
    a.plot(t, sup.T_s, label="supervised", **MAIN)
    a.plot(t, bare.T_s, label="supervisor disabled", **OTHER)
    _finish(a, f"Bench step with a {what} at {t0:g} s", "joint torque T_s [N m]", None)
    b.plot(t, sup.T_M, label="supervised", **MAIN)
    b.plot(t, bare.T_M, label="supervisor disabled", **OTHER)
    for sign in (1.0, -1.0):
        b.axhline(sign * T_max, label="+-T_max" if sign > 0 else None, **REF)
    _finish(b, None, "motor torque T_M [N m]", None)
    c.step(t, (sup.extra["fault_code"] != 0.0).astype(float), where="post", **MAIN)
    c.set_yticks([0.0, 1.0], ["ok", "fault"])
    c.set_xlabel("time [s]")
    c.set_ylabel("fault flag")
    c.grid(True, alpha=0.3)
    for axis in (a, b, c):
        axis.axvline(t0, color="0.6", linewidth=0.8)
    code = int(fault.metrics["fault_code"])
    if code:
        from twoinertia.supervisor import FaultCode

        names = ", ".join(f.name or "" for f in FaultCode if code & f)
        t_hit = float(t[np.flatnonzero(sup.extra["fault_code"])[0]])
        c.annotate(names, (t_hit, 0.5), xytext=(4, 0), textcoords="offset points")
    return fig
