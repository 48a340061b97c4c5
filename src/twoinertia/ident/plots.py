"""Figures of the identification results (paper Figs. 4-6), written as PNG.

matplotlib is imported only inside the functions and drawn with the Agg
canvas on a bare `matplotlib.figure.Figure`, so nothing touches pyplot's global
state or needs a display.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from twoinertia._docs import fill_doc
from twoinertia.ident.backlash import BacklashResult
from twoinertia.ident.bench import BenchResult
from twoinertia.ident.fit import FitResult
from twoinertia.ident.frf import FRF
from twoinertia.ident.logs import Log
from twoinertia.plots.style import save_png

__all__ = ["plot_backlash", "plot_bench", "plot_frf"]

_DOC = {
    "path": """
        path : str or path-like
            PNG file.

        Returns
        -------
        pathlib.Path
            The written file.
        """
}


def _figure(nrows: int, ncols: int, size: tuple[float, float]):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex="col")
    return fig, axes


@fill_doc(_DOC)
def plot_frf(frf: FRF, fit: FitResult, path: str | os.PathLike[str]) -> Path:
    """Bode plots of theta_M/tau_M and theta_L/tau_M, measured vs fitted, with coherence.

    Parameters
    ----------
    frf : FRF
        Measured responses.
    fit : FitResult
        Fitted model; drawn on a dense grid over the measured frequencies.
    {{path}}
    """
    f = frf.f
    fd = np.geomspace(f[0], f[-1], 2000)
    H_fit = fit.response(fd)
    fig, ax = _figure(3, 2, (11.0, 8.0))
    for j, (name, H, coh, Hf) in enumerate(
        (
            ("theta_M / tau_M (Fig. 4)", frf.H_M, frf.coh_M, H_fit[0]),
            ("theta_L / tau_M (Fig. 5)", frf.H_L, frf.coh_L, H_fit[1]),
        )
    ):
        ax[0, j].semilogx(f, 20 * np.log10(np.abs(H)), "r--", lw=1.0, label="measured")
        ax[0, j].semilogx(fd, 20 * np.log10(np.abs(Hf)), "b-", lw=1.2, label="fitted")
        ax[0, j].set_title(name)
        ax[0, j].set_ylabel("magnitude [dB rad/(N m)]")
        ax[0, j].legend(loc="lower left")
        ax[1, j].semilogx(f, np.degrees(np.unwrap(np.angle(H))), "r--", lw=1.0)
        ax[1, j].semilogx(fd, np.degrees(np.unwrap(np.angle(Hf))), "b-", lw=1.2)
        ax[1, j].set_ylabel("phase [deg]")
        ax[2, j].semilogx(f, coh, "k.", ms=2.0)
        ax[2, j].set_ylim(0.0, 1.05)
        ax[2, j].set_ylabel("coherence [-]")
        ax[2, j].set_xlabel("frequency [Hz]")
        for a in ax[:, j]:
            a.axvspan(*fit.band, color="0.9", zorder=0)
            a.grid(True, which="both", lw=0.3)
    fig.suptitle(
        f"two-inertia fit: resonance {fit.f_resonance_Hz:.2f} Hz,"
        f" antiresonance {fit.f_antiresonance_Hz:.2f} Hz ({frf.method}, grey: fitted band)"
    )
    return save_png(fig, path)


@fill_doc(_DOC)
def plot_backlash(log: Log, result: BacklashResult, path: str | os.PathLike[str]) -> Path:
    """Torsion and backlash angle with the settled contacts and the traversals (Fig. 6).

    Parameters
    ----------
    log : Log
        The reversal record.
    result : BacklashResult
        Detected traversals (and the contact estimate's signals, if it ran).
    {{path}}
    """
    fig, ax = _figure(2, 1, (10.0, 6.0))
    _draw_backlash(ax[0, 0], ax[1, 0], log, result)
    return save_png(fig, path)


def _draw_frf(ax_mag, ax_phase, frf: FRF, fit: FitResult) -> None:
    f = frf.f
    fd = np.geomspace(f[0], f[-1], 2000)
    H_fit = fit.response(fd)
    for j, (name, H, Hf) in enumerate(
        (("theta_M / tau_M", frf.H_M, H_fit[0]), ("theta_L / tau_M", frf.H_L, H_fit[1]))
    ):
        color = ("tab:red", "tab:blue")[j]
        ax_mag.semilogx(f, 20 * np.log10(np.abs(H)), ".", ms=2.0, color=color, label=name)
        ax_mag.semilogx(fd, 20 * np.log10(np.abs(Hf)), "-", lw=1.0, color="k")
        ax_phase.semilogx(f, np.degrees(np.unwrap(np.angle(H))), ".", ms=2.0, color=color)
        ax_phase.semilogx(fd, np.degrees(np.unwrap(np.angle(Hf))), "-", lw=1.0, color="k")
    ax_mag.set_ylabel("magnitude [dB rad/(N m)]")
    ax_phase.set_ylabel("phase [deg]")
    ax_phase.set_xlabel("frequency [Hz]")
    ax_mag.legend(loc="lower left")
    m, sd = fit.modal, fit.modal_std
    ax_mag.set_title(
        f"FRF ({frf.method}): f_r = {m['f_resonance_Hz']:.2f} Hz,"
        f" zeta_r = {m['zeta_resonance']:.4f} +- {sd['zeta_resonance']:.2g};"
        f" f_a = {m['f_antiresonance_Hz']:.2f} Hz,"
        f" zeta_a = {m['zeta_antiresonance']:.4f} +- {sd['zeta_antiresonance']:.2g} (std)",
        fontsize=9,
    )
    for a in (ax_mag, ax_phase):
        a.axvspan(*fit.band, color="0.93", zorder=0)
        a.grid(True, which="both", lw=0.3)


def _draw_backlash(ax_phi, ax_T, log: Log, result: BacklashResult) -> None:
    sig = result.signals
    if sig is None:
        ax_phi.plot(log.t, 1e3 * log.dtheta, "k-", lw=0.6, label="theta_M - theta_L")
    else:
        ax_phi.plot(log.t, 1e3 * log.dtheta, "-", color="0.7", lw=0.6, label="theta_M - theta_L")
        ax_phi.plot(sig.t, 1e3 * sig.phi_s, "k-", lw=0.8, label="backlash angle (smoothed)")
        for i, (b, e) in enumerate(sig.windows):
            ax_phi.axvspan(
                sig.t[b], sig.t[e], color="tab:green", alpha=0.25, lw=0,
                label="settled contact" if i == 0 else None,
            )  # fmt: skip
        ax_T.plot(sig.t, sig.T_s_hat, "-", lw=0.8, color="tab:purple")
    ax_T.set_ylabel("T_s_hat [N m]")
    ax_T.set_xlabel("time [s]")
    for i, (t1, t2, _) in enumerate(result.traversals):
        ax_phi.axvspan(
            t1, t2, color="tab:orange", alpha=0.25, lw=0, label="t1..t2" if i == 0 else None
        )
    lo, hi = result.eps_ci
    ax_phi.set_title(
        f"backlash ({result.method}): eps = {1e3 * result.eps:.4f} mrad"
        f" (95 % CI {1e3 * lo:.4f} .. {1e3 * hi:.4f}), {result.n_traversals} traversals",
        fontsize=9,
    )
    ax_phi.set_ylabel("angle [mrad]")
    ax_phi.legend(loc="upper right", fontsize=7)
    for a in (ax_phi, ax_T):
        a.grid(True, lw=0.3)


@fill_doc(_DOC)
def plot_bench(result: BenchResult, path: str | os.PathLike[str]) -> Path:
    """One page with both fits: the FRFs with the fitted model, the backlash angle.

    Parameters
    ----------
    result : BenchResult
        From `twoinertia.ident.identify_bench`.
    {{path}}
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 11.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots(4, 1, gridspec_kw={"height_ratios": [2, 1, 2, 1]})
    ax[0].sharex(ax[1])
    ax[2].sharex(ax[3])
    _draw_frf(ax[0], ax[1], result.frf, result.fit)
    _draw_backlash(ax[2], ax[3], result.backlash_log, result.backlash)
    p = result.params
    fig.suptitle(
        f"bench: J_M = {p.J_M:.4g}, J_L = {p.J_L:.4g} kg m^2, K = {p.K:.4g} N m/rad,"
        f" D_M = {p.D_M:.3g}, D_L = {p.D_L:.3g} N m s/rad, eps = {1e3 * p.eps:.4g} mrad"
    )
    return save_png(fig, path)
