"""Compile the simulator's numba code once, into its on-disk cache, before the tests start.

The compiled pass (``wingstudio.dynamics.kernel``), the downwash (``aero.downwash``) and the
measured wind (``identify.kernel``) are compiled on first use and cached on disk (numba's
``cache=True``). On a fresh clone the cache is empty, and every
process that flies before the first compile has been written compiles the same code again: the
two pytest-xdist workers at once, then a studio server's or a study's worker (about 20 s of CPU
each on CI's machine). ``scripts/test.sh`` runs this beside the type check (mypy takes one core
for about 25 s; this takes the other), so the test processes find the cache written.

It flies what most of the suite flies, through the public API, for a few steps: the sample plane
and the sample glider as configured (the downwash), in 3-D and planar, in still air and in a
wind, with their read-outs, and one measured wind (read, and flown through). What it leaves (a
rotor's ``powertrain``, the per-element formulas a few tests call) is compiled where it is first
used, as before: this only moves work, it changes no result. It builds the two models' tables in
the coefficient cache (``$WINGSTUDIO_CACHE_DIR``), which the tests use next.

    .venv/bin/python scripts/warm_kernels.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    from wingstudio.flight import aircraft_simulation
    from wingstudio.identify.model import MeasuredWind
    from wingstudio.model import Document

    start = time.perf_counter()
    for name in ("plane", "glider"):
        doc = Document.load(ROOT / "sample_models" / name / f"{name}.urdf")
        for planar in (False, True):
            for wind in ((0.0, 0.0, 0.0), (1.0, 0.5, -0.5)):
                sim = aircraft_simulation(doc, planar=planar, wind_W_mps=wind)
                sim.set_input(np.full(len(sim.input_names), 0.5))
                sim.run(0.02)
                sim.element_loads()
                sim.strip_flow()
    wind = MeasuredWind(np.linspace(0.0, 1.0, 11), np.zeros((11, 2)))
    wind.wind_W(0.5, np.zeros((4, 3)))
    plane = Document.load(ROOT / "sample_models" / "plane" / "plane.urdf")
    sim = aircraft_simulation(plane, planar=True, atmosphere=wind)   # the pass's fill in it
    sim.run(0.02)
    print(f"warm_kernels: the compiled code is cached ({time.perf_counter() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
