"""``twoinertia analyze``: resonance, antiresonance and poles of the linear plant (Fig. 3)."""

from __future__ import annotations

import argparse
import math
from typing import Any

from twoinertia.cli._common import Command, add_json, add_params, plant_params, print_json
from twoinertia.params import PlantParams

__all__ = ["COMMANDS"]


def run_analyze(args: argparse.Namespace) -> int:
    """Print `twoinertia.model.summary` of the plant (``--json``) or a table.

    Parameters
    ----------
    args : argparse.Namespace
        ``params``, ``json``.
    """
    from twoinertia.model import summary

    params = plant_params(args.params)
    s: dict[str, Any] = summary(params)
    if args.json:
        print_json(s)
        return 0
    units = PlantParams.units()
    paper = s["paper_text_Hz"]
    print("Two-inertia plant (Fig. 3)")
    for k, v in params.to_dict().items():
        print(f"  {k:10s} = {v:<12.6g} {units[k]}")
    for key in ("resonance", "antiresonance"):
        f, zeta = s[f"f_{key}_Hz"], s[f"zeta_{key}"]
        if math.isfinite(f):
            print(f"  {key:14s} {f:8.2f} Hz  (zeta {zeta:.4f})")
        else:  # summary gives NaN for a pair of real roots
            undamped = s[f"f_{key}_undamped_Hz"]
            print(f"  {key:14s}     none: overdamped (real roots; undamped {undamped:.4g} Hz)")
    print(
        f"  paper's text: resonance {paper['f_resonance_Hz']:g} Hz, antiresonance"
        f" {paper['f_antiresonance_Hz']:g} Hz (Table I gives the values above)"
    )
    return 0


COMMANDS = (
    Command(
        "analyze",
        "resonance, antiresonance and poles of the plant (Figs. 3-5)",
        "twoinertia analyze --params bench.toml --json",
        run=run_analyze,
        options=(add_params, add_json),
    ),
)
