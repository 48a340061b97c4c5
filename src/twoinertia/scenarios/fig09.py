"""Fig. 9: sinusoidal joint-torque reference through backlash, ideal simulation (Section IV-B).

The plant has the identified dead zone eps = 6 mrad and starts in its middle;
the load-side servo is on ("all simulation and experimental results below are
the results with load-side servo"). Three cases with the same 1 N m, 2 Hz
reference: no compensation, the inverse dead zone in the FF (the paper's
method), and the linear plant (eps = 0, no compensation) as the baseline the
compensation tries to recover. The FF pseudo-differential is the design's
100 Hz and the motor torque is not limited (a simulation).
"""

from __future__ import annotations

from twoinertia.scenarios.base import (
    EPS_PAPER_MRAD,
    Case,
    sine_case,
)
from twoinertia.scenarios.claims import (
    STUCK_EXTRA_S,
    TORQUE_NOISE_NM,
    Claim,
    Metrics,
    StandIn,
    at_least,
    at_most,
)
from twoinertia.scenarios.findings import Finding

__all__ = ["CASES", "CLAIMS", "FINDINGS"]


def _make(name: str, compensation: str, eps_mrad: float, what: str) -> Case:
    defaults = {"eps_mrad": eps_mrad, "compensation": compensation, "f_pd_Hz": 100.0, "servo": True}
    return sine_case(name, "Fig. 9", f"sine 1 N m 2 Hz, ideal simulation, {what}", defaults)


NOCOMP, INVDZ, LINEAR = "fig09_sine_nocomp", "fig09_sine_invdz", "fig09_sine_linear"
CASES = (
    _make(NOCOMP, "none", EPS_PAPER_MRAD, "backlash, no compensation"),
    _make(INVDZ, "inverse_dead_zone", EPS_PAPER_MRAD, "backlash, inverse dead zone compensation"),
    _make(LINEAR, "none", 0.0, "linear plant (eps = 0) baseline"),
)


def _c_sticks(m: Metrics) -> tuple[bool, str]:
    ok, numbers = at_least(m[NOCOMP], m[LINEAR], {"stuck_time_s": STUCK_EXTRA_S})
    _, errors = at_least(m[NOCOMP], m[LINEAR], {"max_error_after_reversal_Nm": 0.0})
    return ok, f"no compensation vs linear plant: {numbers}; {errors}"


_IMPROVES = {
    "stuck_time_s": -STUCK_EXTRA_S,
    "rms_error_Nm": -TORQUE_NOISE_NM,
    "max_error_after_reversal_Nm": -TORQUE_NOISE_NM,
}


def _c_invdz(m: Metrics) -> tuple[bool, str]:
    ok, numbers = at_most(m[INVDZ], m[NOCOMP], _IMPROVES)
    return ok, f"inverse dead zone vs none: {numbers}"


CLAIMS = (
    Claim(
        "fig09_nocomp_sticks",
        "fig09",
        "Without compensation T_s sticks at 0 N m after the reversals (Fig. 9)",
        (NOCOMP, LINEAR),
        f"stuck time at least {STUCK_EXTRA_S * 1e3:.2g} ms (the reference's time to cross the "
        "stuck band) longer than on the linear plant",
        _c_sticks,
        (StandIn("the linear plant (no backlash) in place of the backlash", {NOCOMP: LINEAR}),),
    ),
    Claim(
        "fig09_invdz_improves",
        "fig09",
        "The inverse dead zone shortens the sticking and lowers the error (Fig. 9)",
        (NOCOMP, INVDZ),
        f"stuck time at least {STUCK_EXTRA_S * 1e3:.2g} ms shorter; RMS and post-reversal "
        f"error at least {TORQUE_NOISE_NM:g} N m (the torque sensor's noise) lower",
        _c_invdz,
        (StandIn("no compensation in place of the inverse dead zone", {INVDZ: NOCOMP}),),
    ),
)
FINDINGS: tuple[Finding, ...] = ()
