"""Linear analysis of the two-inertia plant: FRFs, resonance and antiresonance (Figs. 4-5).

With the backlash closed (eps = 0) the plant of Fig. 3 is linear::

    theta_M / T_M = (J_L s^2 + D_L s + K) / Delta(s)
    theta_L / T_M = K / Delta(s)
    Delta(s) = (J_M s^2 + D_M s + K)(J_L s^2 + D_L s + K) - K^2

The undamped resonance is ``sqrt(K (1/J_M + 1/J_L))`` and the antiresonance
``sqrt(K / J_L)``. For Table I these are 69.1 Hz and 48.9 Hz; the paper's text
(Section II-B) says 71 Hz and 57 Hz, which Table I does not give: 57 Hz would
need J_L = 0.77e-3 kg m^2 (or K = 135 N m/rad) with the other values kept.
"""

from __future__ import annotations

import math

import control
import numpy as np

from twoinertia.params import PlantParams
from twoinertia.plant import POS, mode_matrices

__all__ = ["plant_ss", "plant_tf", "frf", "resonances", "summary"]


def plant_ss(params: PlantParams) -> control.StateSpace:
    """Linear (contact) plant: input T_M [N m]; outputs theta_M, theta_L [rad]."""
    A, B = mode_matrices(params)
    C = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    return control.ss(A[POS], B[POS][:, :1], C, np.zeros((2, 1)))


def plant_tf(params: PlantParams) -> tuple[control.TransferFunction, control.TransferFunction]:
    """Closed-form transfer functions ``(theta_M/T_M, theta_L/T_M)``."""
    p = params
    num_M = [p.J_L, p.D_L, p.K]
    delta = np.polysub(np.polymul([p.J_M, p.D_M, p.K], [p.J_L, p.D_L, p.K]), [p.K**2])
    return control.tf(num_M, delta), control.tf([p.K], delta)


def frf(params: PlantParams, f_Hz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Complex FRFs ``theta_M/T_M`` and ``theta_L/T_M`` [rad/(N m)] at ``f_Hz``."""
    s = 2j * np.pi * np.asarray(f_Hz, dtype=float)
    p = params
    zL = p.J_L * s**2 + p.D_L * s + p.K
    delta = (p.J_M * s**2 + p.D_M * s + p.K) * zL - p.K**2
    return zL / delta, p.K / delta


def resonances(params: PlantParams) -> dict[str, float]:
    """Resonance and antiresonance [Hz], undamped closed forms and damped model values.

    ``f_resonance_Hz`` / ``f_antiresonance_Hz`` are the natural frequencies of
    the lightly damped pole pair of Delta(s) and of the zero pair of
    theta_M/T_M (python-control ``damp``); ``*_undamped_Hz`` the closed forms.
    """
    p = params
    G_M, _ = plant_tf(p)
    poles = [z for z in G_M.poles() if abs(z.imag) > 0]
    zeros = [z for z in G_M.zeros() if abs(z.imag) > 0]
    out = {
        "f_resonance_undamped_Hz": math.sqrt(p.K * (1 / p.J_M + 1 / p.J_L)) / (2 * math.pi),
        "f_antiresonance_undamped_Hz": math.sqrt(p.K / p.J_L) / (2 * math.pi),
        "f_resonance_Hz": float("nan"),
        "f_antiresonance_Hz": float("nan"),
        "zeta_resonance": float("nan"),
        "zeta_antiresonance": float("nan"),
    }
    if poles:
        out["f_resonance_Hz"] = float(abs(poles[0])) / (2 * math.pi)
        out["zeta_resonance"] = float(-poles[0].real / abs(poles[0]))
    if zeros:
        out["f_antiresonance_Hz"] = float(abs(zeros[0])) / (2 * math.pi)
        out["zeta_antiresonance"] = float(-zeros[0].real / abs(zeros[0]))
    return out


def summary(params: PlantParams) -> dict[str, object]:
    """Parameters, resonances and the linear plant's poles, JSON-ready."""
    G_M, _ = plant_tf(params)
    poles = G_M.poles()
    return {
        "params": params.to_dict(),
        "units": PlantParams.units(),
        **resonances(params),
        "poles": [[float(z.real), float(z.imag)] for z in poles],
        "paper_text_Hz": {"f_resonance_Hz": 71.0, "f_antiresonance_Hz": 57.0},
    }
