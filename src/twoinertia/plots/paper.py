"""The paper's figures, one function per figure group, drawn from case results.

Each function takes the `twoinertia.scenarios.CaseResult` objects it shows and
an optional ``ax`` (the axes to draw into, row by row; default: a new figure)
and returns the `matplotlib.figure.Figure`. Nothing is saved here
(`twoinertia.plots.save_png`) and pyplot is never used (`twoinertia.plots.style`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from twoinertia._docs import fill_doc
from twoinertia.plots.style import FOURTH, MAIN, OTHER, REF, SHARED_X, THIRD, subplots
from twoinertia.scenarios.base import TRANSIENT_WINDOW_S

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from twoinertia.engine import Trace
    from twoinertia.plots.style import AxesLike
    from twoinertia.scenarios.base import CaseResult

__all__ = [
    "COHERENCE_MIN",
    "ZOOM_S",
    "plot_case",
    "plot_fig04_05",
    "plot_fig06",
    "plot_fig08",
    "plot_fig08_bandwidth",
    "plot_fig09",
    "plot_fig10",
    "plot_fig11",
    "plot_fig12_13",
    "plot_fig14",
    "plot_fig15",
    "plot_fig16",
    "plot_fig17_18",
]

COHERENCE_MIN = 0.9
"""Coherence below which the bench FRF estimate is not drawn (Figs. 4-5)."""
ZOOM_S = (0.95, 1.10)
"""Zoom window [s] around the reversal at 1.0 s of the 2 Hz sine (Figs. 12(b), 13(b), 18)."""

_DOCS = {
    "ax": """
        ax : Axes, optional
            Where to draw (default: a new figure).
        """,
}
"""Documentation the one-panel figures share (`twoinertia._docs.fill_doc`)."""


def _title(ax: Axes, text: str) -> None:
    # A fixed title height: matplotlib's automatic one measures every tick label first.
    ax.set_title(text, fontsize=10, y=1.0)


def _finish(ax: Axes, title: str | None, ylabel: str, xlabel: str | None = "time [s]") -> None:
    if xlabel:
        ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        _title(ax, title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")


def _sine_panel(
    ax: Axes,
    ref_trace: Trace,
    lines: Sequence[tuple[str, np.ndarray, dict[str, Any]]],
    title: str,
    zoom: tuple[float, float] | None = None,
) -> None:
    t = ref_trace.t
    sel = slice(None) if zoom is None else (t >= zoom[0]) & (t <= zoom[1])
    ax.plot(t[sel], ref_trace.extra["T_ref"][sel], label="reference", **REF)
    for label, y, style in lines:
        ax.plot(t[sel], y[sel], label=label, **style)
    _finish(ax, title, "joint torque T_s [N m]")


def _pd(res: CaseResult) -> str:
    """The FF pseudo-differential cutoff of a case, as the titles write it."""
    return f"FF PD {res.settings['f_pd_Hz']:g} Hz"


# --------------------------------------------------------------------------- per figure


def plot_fig04_05(frf: CaseResult, *, ax: AxesLike = None) -> Figure:
    """Figs. 4-5: |theta_M/T_M| and |theta_L/T_M|, phase below; model, fit and bench estimate.

    The bench estimate is drawn where its coherence is at least `COHERENCE_MIN`
    (above, encoder quantization and torque noise dominate; the report's
    metrics use the fit band only).

    Parameters
    ----------
    frf : CaseResult
        The ``fig04_frf`` case.
    ax : 4 Axes, optional
        Magnitude M, magnitude L, phase M, phase L (default: a new figure).
    """
    d = frf.data
    f = d["f_Hz"]
    fig, axes = subplots(ax, (2, 2), (10, 6.5), sharex=True, margins=SHARED_X)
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
        _title(mag, name)
        mag.legend(fontsize=8)
        mag.grid(True, which="both", alpha=0.3)
        ph.set_ylabel("phase [deg]")
        ph.set_xlabel("frequency [Hz]")
        ph.grid(True, which="both", alpha=0.3)
    return fig


def plot_fig06(bl: CaseResult, *, ax: AxesLike = None) -> Figure:
    """Fig. 6: reversals under velocity control, torsion angle with the detected t1/t2.

    Parameters
    ----------
    bl : CaseResult
        The ``fig06_backlash`` case.
    ax : 2 Axes, optional
        Velocities, torsion angle (default: a new figure).
    """
    d = bl.data
    t = d["t_s"]
    eps = bl.metrics["eps_true_mrad"]
    fig, axes = subplots(ax, (2, 1), (9, 6), sharex=True, margins=SHARED_X)
    ax1, ax2 = axes[:, 0]
    # Velocities from the encoder angles (what the bench sees), for display.
    ax1.plot(t, d["omega_ref_rad_s"], label="omega_M reference", **REF)
    ax1.plot(t, np.gradient(d["theta_M_rad"], t), label="omega_M (encoder)", **MAIN)
    ax1.plot(t, np.gradient(d["theta_L_rad"], t), label="omega_L (encoder)", **OTHER)
    _finish(
        ax1, "Fig. 6: drive-side velocity control with reversals", "angular velocity [rad/s]", None
    )
    ax2.plot(t, 1e3 * d["dtheta_measured_rad"], label="theta_M - theta_L (encoders)", **MAIN)
    for sign in (1, -1):
        ax2.axhline(sign * eps, label="+-eps (true)" if sign > 0 else None, **REF)
    events = (("tab:red", "--", "t1 separation"), ("tab:green", "-.", "t2 contact"))
    for i, times in enumerate(zip(d["t1_s"], d["t2_s"], strict=True)):
        for t_k, (color, linestyle, label) in zip(times, events, strict=True):
            ax2.axvline(
                t_k, color=color, linestyle=linestyle, linewidth=0.8, label=None if i else label
            )
    title = f"identified eps = {bl.metrics['eps_identified_mrad']:.3f} mrad (true {eps:.1f} mrad)"
    _finish(ax2, title, "torsion angle [mrad]")
    return fig


@fill_doc(_DOCS)
def plot_fig08(free: CaseResult, servo: CaseResult, *, ax: AxesLike = None) -> Figure:
    """Fig. 8: step responses without (blue) and with (red) the load-side servo.

    Parameters
    ----------
    free, servo : CaseResult
        ``fig08_step_free`` and ``fig08_step_servo``.
    {{ax}}
    """
    fig, axes = subplots(ax, (1, 1), (8, 4))
    a = axes[0, 0]
    tr = free.trace
    a.plot(
        tr.t,
        tr.extra["T_ref"],
        label=f"reference ({free.settings['ref_cutoff_Hz']:g} Hz LPF)",
        **REF,
    )
    a.plot(tr.t, tr.T_s, label="without load-side servo", **MAIN)
    a.plot(servo.trace.t, servo.trace.T_s, label="with load-side servo", **OTHER)
    title = f"Fig. 8: joint torque step, ideal simulation (eps = {free.settings['eps_mrad']:g})"
    _finish(a, title, "joint torque T_s [N m]")
    return fig


def plot_fig08_bandwidth(sweep: CaseResult, *, ax: AxesLike = None) -> Figure:
    """Overshoot and transient RMS error of the Fig. 8 step against the velocity-loop bandwidth.

    One point per bandwidth the case swept, without and with the load-side servo;
    the vertical line marks the default design's ``f_vel``.

    Parameters
    ----------
    sweep : CaseResult
        ``fig08_bandwidth``.
    ax : 2 Axes, optional
        Overshoot, transient RMS error (default: a new figure).
    """
    d = sweep.data
    f = d["f_vel_Hz"]
    fig, axes = subplots(ax, (2, 1), (8, 6), sharex=True, margins=SHARED_X)
    a, b = axes[:, 0]
    for panel, q in ((a, "overshoot_{}_pct"), (b, "transient_rms_{}_Nm")):
        panel.semilogx(f, d[q.format("free")], marker="o", label="without load-side servo", **MAIN)
        panel.semilogx(f, d[q.format("servo")], marker="s", label="with load-side servo", **OTHER)
        panel.axvline(sweep.metrics["f_vel_design_Hz"], label="default design", **REF)
        panel.set_xticks(f, [f"{x:.0f}" for x in f])
        panel.set_xticks([], minor=True)
    _finish(a, "(a) overshoot of the 1 N m step", "overshoot of T_s [%]", None)
    _finish(
        b,
        f"(b) vibration over the transient (first {TRANSIENT_WINDOW_S:g} s after the step)",
        "RMS of T_s - T_ref [N m]",
        "velocity-loop bandwidth f_vel [Hz]",
    )
    return fig


def plot_fig09(
    nocomp: CaseResult, invdz: CaseResult, linear: CaseResult, *, ax: AxesLike = None
) -> Figure:
    """Fig. 9: sine with backlash, with (blue) and without (red) compensation, linear (green).

    Parameters
    ----------
    nocomp, invdz, linear : CaseResult
        ``fig09_sine_nocomp``, ``fig09_sine_invdz``, ``fig09_sine_linear``.
    ax : 2 Axes, optional
        Whole run, zoom at a reversal (default: a new figure).
    """
    fig, axes = subplots(ax, (2, 1), (9, 7))
    lines = [
        ("inverse dead zone", invdz.trace.T_s, MAIN),
        ("no compensation", nocomp.trace.T_s, OTHER),
        (f"linear plant (eps = {linear.settings['eps_mrad']:g})", linear.trace.T_s, THIRD),
    ]
    a, b = axes[:, 0]
    _sine_panel(a, nocomp.trace, lines, "Fig. 9(a): sinusoidal response, ideal simulation")
    _sine_panel(b, nocomp.trace, lines, "Fig. 9(b): zoom at a reversal", ZOOM_S)
    return fig


def _disturbance(
    jtc: CaseResult, ltc: CaseResult, ax: AxesLike, title: str, with_load: bool
) -> Figure:
    n = 2 if with_load else 1
    fig, axes = subplots(ax, (n, 1), (9, 3.6 * n))
    t = jtc.trace.t
    a = axes[0, 0]
    a.plot(t, jtc.trace.extra["T_ref"], label="reference", **REF)
    a.plot(ltc.trace.t, ltc.trace.T_s, label="load-side torque control (LTC)", **MAIN)
    a.plot(t, jtc.trace.T_s, label="joint torque control (JTC)", **OTHER)
    when = f"load disturbance at {jtc.settings['t_dist_s']:g} s"
    _finish(a, f"{title}(a): joint torque T_s, {when}", "joint torque T_s [N m]")
    if with_load:
        b = axes[1, 0]
        b.plot(t, jtc.trace.extra["T_ref"], label="reference", **REF)
        b.plot(ltc.trace.t, ltc.trace.T_s - ltc.trace.d_L, label="LTC", **MAIN)
        b.plot(t, jtc.trace.T_s - jtc.trace.d_L, label="JTC", **OTHER)
        _finish(b, f"{title}(b): load-side torque T_L = T_s - d_L", "load-side torque T_L [N m]")
    return fig


def plot_fig10(jtc: CaseResult, ltc: CaseResult, *, ax: AxesLike = None) -> Figure:
    """Fig. 10: joint (a) and load-side (b) torque under a load disturbance, LTC vs JTC.

    Parameters
    ----------
    jtc, ltc : CaseResult
        ``fig10_disturbance_jtc`` and ``fig10_disturbance_ltc``.
    ax : 2 Axes, optional
        Joint torque, load-side torque (default: a new figure).
    """
    return _disturbance(jtc, ltc, ax, "Fig. 10", with_load=True)


@fill_doc(_DOCS)
def plot_fig11(step: CaseResult, *, ax: AxesLike = None) -> Figure:
    """Fig. 11: bench step, RFOB estimate (blue) vs torque sensor (red).

    Parameters
    ----------
    step : CaseResult
        ``fig11_step_bench``.
    {{ax}}
    """
    tr = step.trace
    fig, axes = subplots(ax, (1, 1), (8, 4))
    a = axes[0, 0]
    a.plot(tr.t, tr.extra["T_ref"], label="reference", **REF)
    a.plot(tr.t, tr.extra["T_s_hat"], label="estimated (RFOB)", **MAIN)
    a.plot(tr.t, tr.extra["T_s_measured"], label="measured (torque sensor)", **OTHER)
    _finish(a, "Fig. 11: joint torque step on the bench", "joint torque T_s [N m]")
    return fig


def plot_fig12_13(nocomp: CaseResult, invdz: CaseResult, *, ax: AxesLike = None) -> Figure:
    """Figs. 12-13: bench sine without / with the inverse dead zone, estimate vs sensor.

    One row per run: the whole run (a) and the zoom `ZOOM_S` at the reversal at
    1.0 s (b), the RFOB estimate ``T_s_hat`` against the sensor's ``T_s_measured``.

    Parameters
    ----------
    nocomp, invdz : CaseResult
        ``fig12_sine_nocomp_bench`` and ``fig13_sine_invdz_bench``.
    ax : 4 Axes, optional
        Fig. 12 whole and zoom, Fig. 13 whole and zoom (default: a new figure).
    """
    fig, axes = subplots(ax, (2, 2), (12, 7))
    for row, (res, name) in enumerate(
        ((nocomp, "Fig. 12: no compensation"), (invdz, f"Fig. 13: inverse dead zone, {_pd(invdz)}"))
    ):
        tr = res.trace
        lines = [
            ("estimated (RFOB)", tr.extra["T_s_hat"], MAIN),
            ("measured (torque sensor)", tr.extra["T_s_measured"], OTHER),
        ]
        _sine_panel(axes[row, 0], tr, lines, f"{name} (a)")
        _sine_panel(axes[row, 1], tr, lines, f"{name} (b) zoom", ZOOM_S)
    return fig


def plot_fig14(
    invdz: CaseResult,
    sigmoid: CaseResult,
    sigmoid_paper: CaseResult | None = None,
    *,
    ax: AxesLike = None,
) -> Figure:
    """Fig. 14: motor torque with the inverse dead zone (a) and the sigmoid model (b).

    Parameters
    ----------
    invdz : CaseResult
        ``fig13_sine_invdz_bench``.
    sigmoid : CaseResult
        ``fig17_sine_sigmoid_tuned_bench``.
    sigmoid_paper : CaseResult, optional
        ``fig17_sine_sigmoid_paper_bench``, drawn in (b) too.
    ax : 2 Axes, optional
        Inverse dead zone, sigmoid (default: a new figure).
    """
    fig, axes = subplots(ax, (2, 1), (9, 6.5), sharex=True, margins=SHARED_X)
    a, b = axes[:, 0]
    a.plot(invdz.trace.t, invdz.trace.T_M, label="inverse dead zone", **MAIN)
    b.plot(sigmoid.trace.t, sigmoid.trace.T_M, label="sigmoid model, tuned K_sig", **MAIN)
    if sigmoid_paper is not None:
        b.plot(
            sigmoid_paper.trace.t,
            sigmoid_paper.trace.T_M,
            label=f"sigmoid model, paper K_sig = {sigmoid_paper.settings['K_sig']:.3f}",
            **OTHER,
        )
    lim = 1.05 * max(float(np.max(np.abs(invdz.trace.T_M))), 1.0)
    for panel, title in (
        (a, f"Fig. 14(a): motor torque, inverse dead zone ({_pd(invdz)})"),
        (b, f"Fig. 14(b): motor torque, sigmoid model ({_pd(sigmoid)})"),
    ):
        panel.set_ylim(-lim, lim)
        _finish(panel, title, "motor torque T_M [N m]", "time [s]" if panel is b else None)
    return fig


@fill_doc(_DOCS)
def plot_fig15(jtc: CaseResult, ltc: CaseResult, *, ax: AxesLike = None) -> Figure:
    """Fig. 15: bench joint torque under a load disturbance, LTC (blue) vs JTC (red).

    The paper draws the two controllers in separate panels, (a) and (b); here they
    share one, drawn as panel (a) of `plot_fig10`.

    Parameters
    ----------
    jtc, ltc : CaseResult
        ``fig15_disturbance_jtc_bench`` and ``fig15_disturbance_ltc_bench``.
    {{ax}}
    """
    return _disturbance(jtc, ltc, ax, "Fig. 15", with_load=False)


def plot_fig16(models: CaseResult, *, ax: AxesLike = None) -> Figure:
    """Fig. 16: (a) the sigmoid for several a; (b) inverse dead zone vs the smoothed inverse.

    Parameters
    ----------
    models : CaseResult
        ``fig16_models``.
    ax : 2 Axes, optional
        Sigmoids, inverse models (default: a new figure).
    """
    d, m = models.data, models.metrics
    x = d["x_rad"] * 1e3
    fig, axes = subplots(ax, (1, 2), (12, 4.6))
    a, b = axes[0]
    styles = [REF, MAIN, OTHER, THIRD]
    keys = [k for k in d if k.startswith("sigmoid_a")]
    for k, style in zip(keys, styles, strict=False):
        a.plot(x, d[k] * 1e3, label=f"a = {k[len('sigmoid_a') : -len('_rad')]} 1/rad", **style)
    K_sig = models.settings["K_sig"]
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
        label=f"smoothed, paper K_sig = {K_sig:g} (intercept {m['intercept_paper_mrad']:.1f} mrad)",
        **OTHER,
    )
    # The models differ only near zero: (a) within a few 1/a, (b) within a few eps.
    a.set_xlim(-5.0, 5.0)
    b.set_xlim(-12.0, 12.0)
    b.set_ylim(-40.0, 40.0)
    _finish(a, f"Fig. 16(a): sigmoid zeta(x), K_sig = {K_sig:g}", "output [mrad]", "input x [mrad]")
    title_b = "Fig. 16(b): inverse model of dead zone and the proposed model"
    _finish(b, title_b, "output [mrad]", "input x [mrad]")
    return fig


def plot_fig17_18(
    nocomp: CaseResult,
    invdz: CaseResult,
    tuned: CaseResult,
    paper: CaseResult,
    *,
    ax: AxesLike = None,
) -> Figure:
    """Figs. 17-18: bench sine with and without compensation (the sigmoid model, as the paper).

    The sigmoid model with tuned ``K_sig`` and without compensation, as the
    paper draws them, with the inverse dead zone and the paper's preset beside.

    Parameters
    ----------
    nocomp, invdz, tuned, paper : CaseResult
        ``fig12_sine_nocomp_bench``, ``fig13_sine_invdz_bench``,
        ``fig17_sine_sigmoid_tuned_bench``, ``fig17_sine_sigmoid_paper_bench``.
    ax : 2 Axes, optional
        Whole run, zoom (default: a new figure).
    """
    fig, axes = subplots(ax, (2, 1), (9, 7))
    lines = [  # the tuned model last, on top of the inverse dead zone it follows
        ("no compensation", nocomp.trace.T_s, OTHER),
        ("inverse dead zone", invdz.trace.T_s, FOURTH),
        (f"sigmoid model, paper K_sig = {paper.settings['K_sig']:.3f}", paper.trace.T_s, THIRD),
        ("sigmoid model, tuned K_sig", tuned.trace.T_s, MAIN),
    ]
    a, b = axes[:, 0]
    _sine_panel(a, tuned.trace, lines, f"Fig. 17: sinusoidal response on the bench ({_pd(tuned)})")
    _sine_panel(b, tuned.trace, lines, "Fig. 18: zoom of Fig. 17", ZOOM_S)
    return fig


# --------------------------------------------------------------------------- any case


def plot_case(res: CaseResult, *, ax: AxesLike = None) -> Figure:
    """A quick look at any case: torques and motor torque of its main trace, or its data.

    The identification and model cases get their figure's own plot.

    Parameters
    ----------
    res : CaseResult
        Any case's result.
    ax : Axes, optional
        Where to draw: 1 Axes for a data-only case, 2 for a trace (default: a new figure).
    """
    own = {
        "fig04_frf": plot_fig04_05,
        "fig06_backlash": plot_fig06,
        "fig08_bandwidth": plot_fig08_bandwidth,
        "fig16_models": plot_fig16,
    }
    if res.name in own:
        return own[res.name](res, ax=ax)
    if not res.traces:
        fig, axes = subplots(ax, (1, 1), (8, 4))
        a = axes[0, 0]
        x_key = next(iter(res.data))
        x = np.asarray(res.data[x_key])
        for k, v in list(res.data.items())[1:]:
            v = np.asarray(v)
            if v.shape == x.shape and not np.iscomplexobj(v):
                a.plot(x, v, label=k)
        a.set_xlabel(x_key)
        a.set_ylabel("value [see legend; SI units]")
        _title(a, f"{res.name} ({res.figure})")
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
        return fig
    tr = res.trace
    fig, axes = subplots(ax, (2, 1), (9, 6.5), sharex=True, margins=SHARED_X)
    a, b = axes[:, 0]
    if "T_ref" in tr.extra:
        a.plot(tr.t, tr.extra["T_ref"], label="reference", **REF)
    a.plot(tr.t, tr.T_s, label="T_s (true)", **MAIN)
    if "T_s_hat" in tr.extra:
        a.plot(tr.t, tr.extra["T_s_hat"], label="T_s_hat (RFOB)", **OTHER)
    _finish(a, f"{res.name} ({res.figure})", "torque [N m]", None)
    b.plot(tr.t, tr.T_M, label="T_M (applied)", **MAIN)
    _finish(b, "motor torque", "motor torque T_M [N m]")
    return fig
