"""The ``perch`` command's options, in a module that imports nothing heavy, so that
``wingstudio --help`` registers them without loading CasADi, NumPy or the physics."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_perch_arguments"]


def add_perch_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the ``perch`` options on a sub-command parser that already has ``model``."""
    parser.add_argument("--problem", type=Path, default=None,
                        help="problem TOML, or a bundled problem's name (perching, "
                             "perching-margin; default: perching)")
    parser.add_argument("--out", type=Path, default=None, help="write the plan: .csv or .npz")
    parser.add_argument("--plot", type=Path, default=None, help="plot x, z, pitch, α, elevator")
    parser.add_argument("--monte-carlo", type=int, default=0, metavar="N",
                        help="fly N perturbed starts open loop and with TVLQR")
