"""Figures in the paper's style, one function per figure group, each writing one PNG.

Conventions (the paper's): the reference is a dotted black line, the response
of interest a solid blue line, the compared response a dashed red line; a
third response, where there is one, is a dash-dotted green line. Every axis
carries its unit. Functions take `twoinertia.scenarios.CaseResult` objects and
the output path; matplotlib runs on the Agg backend (no display).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from twoinertia.scenarios.base import CaseResult  # noqa: E402

__all__ = [
    "plot_case",
    "plot_fig04_05",
    "plot_fig06",
    "plot_fig08",
    "plot_fig09",
    "plot_fig10",
    "plot_fig11",
    "plot_fig12_13",
    "plot_fig14",
    "plot_fig15",
    "plot_fig16",
    "plot_fig17_18",
    "REF",
    "MAIN",
    "OTHER",
    "THIRD",
]

REF: dict[str, Any] = {"color": "k", "linestyle": ":", "linewidth": 1.4}
MAIN: dict[str, Any] = {"color": "tab:blue", "linestyle": "-", "linewidth": 1.2}
OTHER: dict[str, Any] = {"color": "tab:red", "linestyle": "--", "linewidth": 1.2}
THIRD: dict[str, Any] = {"color": "tab:green", "linestyle": "-.", "linewidth": 1.1}

_DPI = 90
COHERENCE_MIN = 0.9
"""Coherence below which the bench FRF estimate is not drawn (Figs. 4-5)."""
ZOOM_S = (0.95, 1.10)
"""Zoom window [s] around the reversal at 1.0 s of the 2 Hz sine (Figs. 12(b), 13(b), 18)."""


def _save(fig: Any, path: str | os.PathLike[str]) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)


def _torque_axes(ax: Any, title: str, ylabel: str = "joint torque T_s [N m]") -> None:
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")


def _sine_panel(
    ax: Any,
    ref_trace: Any,
    lines: Sequence[tuple[str, np.ndarray, dict]],
    title: str,
    zoom: tuple[float, float] | None = None,
    ylabel: str = "joint torque T_s [N m]",
) -> None:
    t = ref_trace.t
    sel = slice(None) if zoom is None else (t >= zoom[0]) & (t <= zoom[1])
    ax.plot(t[sel], ref_trace.extra["T_ref"][sel], label="reference", **REF)
    for label, y, style in lines:
        ax.plot(t[sel], y[sel], label=label, **style)
    _torque_axes(ax, title, ylabel)


# --------------------------------------------------------------------------- per figure


def plot_fig04_05(frf: CaseResult, path: str | os.PathLike[str]) -> None:
    """Figs. 4-5: |theta_M/T_M| and |theta_L/T_M|, phase below; model, fit and bench estimate.

    The bench estimate is drawn where its coherence is at least `COHERENCE_MIN`
    (above, encoder quantization and torque noise dominate; the report's
    metrics use the fit band only).
    """
    d = frf.data
    f = d["f_Hz"]
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
    for col, side, name in ((0, "M", "theta_M / T_M (Fig. 4)"), (1, "L", "theta_L / T_M (Fig. 5)")):
        mag, ph = axes[0, col], axes[1, col]
        good = d[f"coh_{side}"] >= COHERENCE_MIN
        for key, label, style in (
            (f"H_{side}_model", "Table I model", REF),
            (f"H_{side}_fit", "fitted model", MAIN),
            (f"H_{side}_measured", f"bench estimate (coherence >= {COHERENCE_MIN:g})", OTHER),
        ):
            H = np.asarray(d[key])
            phase = np.degrees(np.unwrap(np.angle(H)))
            if key.endswith("measured"):
                H = np.where(good, H, np.nan)
                phase = np.where(good, phase, np.nan)
            mag.semilogx(f, 20 * np.log10(np.abs(H)), label=label, **style)
            ph.semilogx(f, phase, label=label, **style)
        mag.set_ylabel("magnitude [dB re 1 rad/(N m)]")
        mag.set_title(name, fontsize=10)
        mag.legend(fontsize=8)
        mag.grid(True, which="both", alpha=0.3)
        ph.set_ylabel("phase [deg]")
        ph.set_xlabel("frequency [Hz]")
        ph.grid(True, which="both", alpha=0.3)
    _save(fig, path)


def plot_fig06(bl: CaseResult, path: str | os.PathLike[str]) -> None:
    """Fig. 6: reversals under velocity control, torsion angle with the detected t1/t2."""
    d = bl.data
    t = d["t_s"]
    eps = bl.metrics["eps_true_mrad"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    # Velocities from the encoder angles (what the bench sees), for display.
    ax1.plot(t, d["omega_ref_rad_s"], label="omega_M reference", **REF)
    ax1.plot(t, np.gradient(d["theta_M_rad"], t), label="omega_M (encoder)", **MAIN)
    ax1.plot(t, np.gradient(d["theta_L_rad"], t), label="omega_L (encoder)", **OTHER)
    ax1.set_ylabel("angular velocity [rad/s]")
    ax1.set_title("Fig. 6: drive-side velocity control with reversals", fontsize=10)
    ax1.legend(fontsize=8)
    ax1.grid(True, alpha=0.3)
    ax2.plot(t, 1e3 * d["dtheta_measured_rad"], label="theta_M - theta_L (encoders)", **MAIN)
    for sign in (1, -1):
        ax2.axhline(sign * eps, label="+-eps (true)" if sign > 0 else None, **REF)
    for i, (t1, t2) in enumerate(zip(d["t1_s"], d["t2_s"], strict=True)):
        ax2.axvline(
            t1,
            color="tab:red",
            linestyle="--",
            linewidth=0.8,
            label="t1 separation" if i == 0 else None,
        )
        ax2.axvline(
            t2,
            color="tab:green",
            linestyle="-.",
            linewidth=0.8,
            label="t2 contact" if i == 0 else None,
        )
    title = f"identified eps = {bl.metrics['eps_identified_mrad']:.3f} mrad (true {eps:.1f} mrad)"
    _torque_axes(ax2, title, "torsion angle [mrad]")
    _save(fig, path)


def plot_fig08(free: CaseResult, servo: CaseResult, path: str | os.PathLike[str]) -> None:
    """Fig. 8: step responses without (blue) and with (red) the load-side servo."""
    fig, ax = plt.subplots(figsize=(8, 4))
    tr = free.trace
    ax.plot(tr.t, tr.extra["T_ref"], label="reference (50 Hz LPF)", **REF)
    ax.plot(tr.t, tr.T_s, label="without load-side servo", **MAIN)
    ax.plot(servo.trace.t, servo.trace.T_s, label="with load-side servo", **OTHER)
    _torque_axes(ax, "Fig. 8: joint torque step, ideal simulation (eps = 0)")
    _save(fig, path)


def plot_fig09(
    nocomp: CaseResult, invdz: CaseResult, linear: CaseResult, path: str | os.PathLike[str]
) -> None:
    """Fig. 9: sine with backlash, with (blue) and without (red) compensation, linear (green)."""
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 7))
    lines = [
        ("inverse dead zone", invdz.trace.T_s, MAIN),
        ("no compensation", nocomp.trace.T_s, OTHER),
        ("linear plant (eps = 0)", linear.trace.T_s, THIRD),
    ]
    _sine_panel(a, nocomp.trace, lines, "Fig. 9(a): sinusoidal response, ideal simulation")
    _sine_panel(b, nocomp.trace, lines, "Fig. 9(b): zoom at a reversal", ZOOM_S)
    _save(fig, path)


def _disturbance(
    jtc: CaseResult, ltc: CaseResult, path: str | os.PathLike[str], title: str, with_load: bool
) -> None:
    n = 2 if with_load else 1
    fig, axes = plt.subplots(n, 1, figsize=(9, 3.6 * n), squeeze=False)
    t = jtc.trace.t
    ax = axes[0, 0]
    ax.plot(t, jtc.trace.extra["T_ref"], label="reference", **REF)
    ax.plot(ltc.trace.t, ltc.trace.T_s, label="load-side torque control (LTC)", **MAIN)
    ax.plot(t, jtc.trace.T_s, label="joint torque control (JTC)", **OTHER)
    _torque_axes(ax, f"{title}(a): joint torque T_s")
    if with_load:
        ax = axes[1, 0]
        ax.plot(t, jtc.trace.extra["T_ref"], label="reference", **REF)
        ax.plot(ltc.trace.t, ltc.trace.T_s - ltc.trace.d_L, label="LTC", **MAIN)
        ax.plot(t, jtc.trace.T_s - jtc.trace.d_L, label="JTC", **OTHER)
        _torque_axes(
            ax, f"{title}(b): load-side torque T_L = T_s - d_L", "load-side torque T_L [N m]"
        )
    _save(fig, path)


def plot_fig10(jtc: CaseResult, ltc: CaseResult, path: str | os.PathLike[str]) -> None:
    """Fig. 10: joint (a) and load-side (b) torque under a load disturbance, LTC vs JTC."""
    _disturbance(jtc, ltc, path, "Fig. 10", with_load=True)


def plot_fig11(step: CaseResult, path: str | os.PathLike[str]) -> None:
    """Fig. 11: bench step, RFOB estimate (blue) vs torque sensor (red)."""
    tr = step.trace
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(tr.t, tr.extra["T_ref"], label="reference", **REF)
    ax.plot(tr.t, tr.extra["T_s_hat"], label="estimated (RFOB)", **MAIN)
    ax.plot(tr.t, tr.extra["T_s_measured"], label="measured (torque sensor)", **OTHER)
    _torque_axes(ax, "Fig. 11: joint torque step on the bench")
    _save(fig, path)


def plot_fig12_13(nocomp: CaseResult, invdz: CaseResult, path: str | os.PathLike[str]) -> None:
    """Figs. 12-13: bench sine without / with the inverse dead zone, estimate vs sensor."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 7))
    for row, (res, name) in enumerate(
        ((nocomp, "Fig. 12: no compensation"), (invdz, "Fig. 13: inverse dead zone, FF PD 10 Hz"))
    ):
        tr = res.trace
        lines = [
            ("estimated (RFOB)", tr.extra["T_s_hat"], MAIN),
            ("measured (torque sensor)", tr.extra["T_s_measured"], OTHER),
        ]
        _sine_panel(axes[row, 0], tr, lines, f"{name} (a)")
        _sine_panel(axes[row, 1], tr, lines, f"{name} (b) zoom", ZOOM_S)
    _save(fig, path)


def plot_fig14(
    invdz: CaseResult,
    sigmoid: CaseResult,
    path: str | os.PathLike[str],
    sigmoid_paper: CaseResult | None = None,
) -> None:
    """Fig. 14: motor torque with the inverse dead zone (a) and the sigmoid model (b)."""
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    a.plot(invdz.trace.t, invdz.trace.T_M, label="inverse dead zone", **MAIN)
    a.set_title("Fig. 14(a): motor torque, inverse dead zone (FF PD 10 Hz)", fontsize=10)
    b.plot(sigmoid.trace.t, sigmoid.trace.T_M, label="sigmoid model, tuned K_sig", **MAIN)
    if sigmoid_paper is not None:
        b.plot(
            sigmoid_paper.trace.t,
            sigmoid_paper.trace.T_M,
            label="sigmoid model, paper K_sig = 0.050",
            **OTHER,
        )
    b.set_title("Fig. 14(b): motor torque, sigmoid model (FF PD 10 Hz)", fontsize=10)
    lim = 1.05 * max(float(np.max(np.abs(invdz.trace.T_M))), 1.0)
    for ax in (a, b):
        ax.set_ylim(-lim, lim)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("motor torque T_M [N m]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    _save(fig, path)


def plot_fig15(jtc: CaseResult, ltc: CaseResult, path: str | os.PathLike[str]) -> None:
    """Fig. 15: bench joint torque under a load disturbance, LTC (blue) vs JTC (red)."""
    _disturbance(jtc, ltc, path, "Fig. 15", with_load=False)


def plot_fig16(models: CaseResult, path: str | os.PathLike[str]) -> None:
    """Fig. 16: (a) the sigmoid for several a; (b) inverse dead zone vs the smoothed inverse."""
    d, m = models.data, models.metrics
    x = d["x_rad"] * 1e3
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.6))
    styles = [REF, MAIN, OTHER, THIRD]
    keys = [k for k in d if k.startswith("sigmoid_a")]
    for k, style in zip(keys, styles, strict=False):
        a.plot(x, d[k] * 1e3, label=f"a = {k[len('sigmoid_a') : -len('_rad')]} 1/rad", **style)
    a.set_title(f"Fig. 16(a): sigmoid zeta(x), K_sig = {models.settings['K_sig']:g}", fontsize=10)
    b.plot(
        x,
        d["inverse_dead_zone_rad"] * 1e3,
        label=f"inverse dead zone, eps = {m['eps_mrad']:g} mrad",
        **REF,
    )
    b.plot(
        x,
        d["smoothed_tuned_rad"] * 1e3,
        label=f"smoothed, tuned K_sig = {m['K_sig_tuned']:.4f}",
        **MAIN,
    )
    b.plot(
        x,
        d["smoothed_paper_rad"] * 1e3,
        label=f"smoothed, paper K_sig = {models.settings['K_sig']:g} "
        f"(intercept {m['intercept_paper_mrad']:.1f} mrad)",
        **OTHER,
    )
    b.set_title("Fig. 16(b): inverse model of dead zone and the proposed model", fontsize=10)
    # The models differ only near zero: (a) within a few 1/a, (b) within a few eps.
    a.set_xlim(-5.0, 5.0)
    b.set_xlim(-12.0, 12.0)
    b.set_ylim(-40.0, 40.0)
    for ax in (a, b):
        ax.set_xlabel("input x [mrad]")
        ax.set_ylabel("output [mrad]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    _save(fig, path)


def plot_fig17_18(
    invdz: CaseResult, tuned: CaseResult, paper: CaseResult, path: str | os.PathLike[str]
) -> None:
    """Figs. 17-18: bench sine with the sigmoid model (tuned, paper preset) vs inverse dead zone."""
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 7))
    lines = [
        ("sigmoid model, tuned K_sig", tuned.trace.T_s, MAIN),
        ("inverse dead zone", invdz.trace.T_s, OTHER),
        ("sigmoid model, paper K_sig = 0.050", paper.trace.T_s, THIRD),
    ]
    _sine_panel(a, tuned.trace, lines, "Fig. 17: sinusoidal response on the bench (FF PD 10 Hz)")
    _sine_panel(b, tuned.trace, lines, "Fig. 18: zoom of Fig. 17", ZOOM_S)
    _save(fig, path)


# --------------------------------------------------------------------------- any case


def plot_case(res: CaseResult, path: str | os.PathLike[str]) -> None:
    """A quick look at any case: torques and motor torque of its main trace, or its data.

    The identification and model cases get their figure's own plot.
    """
    own = {"fig04_frf": plot_fig04_05, "fig06_backlash": plot_fig06, "fig16_models": plot_fig16}
    if res.name in own:
        own[res.name](res, path)
        return
    if not res.traces:
        fig, ax = plt.subplots(figsize=(8, 4))
        x_key = next(iter(res.data))
        x = np.asarray(res.data[x_key])
        for k, v in list(res.data.items())[1:]:
            v = np.asarray(v)
            if v.shape == x.shape and not np.iscomplexobj(v):
                ax.plot(x, v, label=k)
        ax.set_xlabel(x_key)
        ax.set_ylabel("value [see legend; SI units]")
        ax.set_title(f"{res.name} ({res.figure})", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        _save(fig, path)
        return
    tr = res.trace
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    if "T_ref" in tr.extra:
        a.plot(tr.t, tr.extra["T_ref"], label="reference", **REF)
    a.plot(tr.t, tr.T_s, label="T_s (true)", **MAIN)
    if "T_s_hat" in tr.extra:
        a.plot(tr.t, tr.extra["T_s_hat"], label="T_s_hat (RFOB)", **OTHER)
    _torque_axes(a, f"{res.name} ({res.figure})", "torque [N m]")
    b.plot(tr.t, tr.T_M, label="T_M (applied)", **MAIN)
    _torque_axes(b, "motor torque", "motor torque T_M [N m]")
    _save(fig, path)
