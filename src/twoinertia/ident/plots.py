"""Figures of the identification results (paper Figs. 4-6), written as PNG.

matplotlib is imported only inside the functions and drawn with the Agg
canvas on a bare `matplotlib.figure.Figure`, so nothing touches pyplot's global
state or needs a display.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from twoinertia.ident.backlash import BacklashResult
from twoinertia.ident.fit import FitResult
from twoinertia.ident.frf import FRF
from twoinertia.ident.logs import Log

__all__ = ["plot_backlash", "plot_frf"]


def _figure(nrows: int, ncols: int, size: tuple[float, float]):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex="col")
    return fig, axes


def plot_frf(frf: FRF, fit: FitResult, path: str | os.PathLike[str]) -> Path:
    """Bode plots of theta_M/tau_M and theta_L/tau_M, measured vs fitted, with coherence.

    Parameters
    ----------
    frf : FRF
        Measured responses.
    fit : FitResult
        Fitted model; drawn on a dense grid over the measured frequencies.
    path : str or path-like
        PNG file.

    Returns
    -------
    pathlib.Path
        The written file.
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
    p = Path(path)
    fig.savefig(p, dpi=100, format="png")
    return p


def plot_backlash(log: Log, result: BacklashResult, path: str | os.PathLike[str]) -> Path:
    """Torsion angle over time with the detected separations and contacts (Fig. 6).

    Parameters
    ----------
    log : Log
        The reversal record.
    result : BacklashResult
        Detected traversals.
    path : str or path-like
        PNG file.

    Returns
    -------
    pathlib.Path
        The written file.
    """
    fig, ax = _figure(2, 1, (10.0, 6.0))
    a0, a1 = ax[0, 0], ax[1, 0]
    a0.plot(log.t, 1e3 * log.dtheta, "k-", lw=0.8, label="theta_M - theta_L")
    for lvl in result.levels:
        a0.axhline(1e3 * lvl, color="0.6", lw=0.6, ls=":")
    for i, (t1, t2, _) in enumerate(result.traversals):
        a0.axvspan(t1, t2, color="tab:orange", alpha=0.3, lw=0, label="t1..t2" if i == 0 else None)
    a0.set_ylabel("torsion angle [mrad]")
    a0.legend(loc="upper right")
    a0.set_title(
        f"backlash ({result.method}): eps = {1e3 * result.eps:.3f} mrad,"
        f" {result.n_traversals} traversals"
    )
    a1.plot(log.t, log.theta_M, lw=0.8, label="theta_M")
    a1.plot(log.t, log.theta_L, lw=0.8, label="theta_L")
    a1.set_ylabel("angle [rad]")
    a1.set_xlabel("time [s]")
    a1.legend(loc="upper right")
    for a in (a0, a1):
        a.grid(True, lw=0.3)
    p = Path(path)
    fig.savefig(p, dpi=100, format="png")
    return p
