"""Perching by direct collocation: solve time, iterations, cost and violation on each glider, the
plan flown open loop and with TVLQR in DART, and Monte Carlo perch shares from perturbed starts.

Run::

    .venv/bin/python benchmarks/bench_plan.py                  # both gliders, 100 Monte Carlo runs
    .venv/bin/python benchmarks/bench_plan.py --runs 20 --models drake

Monte Carlo: starts perturbed uniformly by ±0.1 m (x, z), ±0.5 m/s (vx, vz), ±3° pitch; a run
perches when at the plan's final time it is within 0.1 m of the perch, pitched up at least 30°
and slower than 2.5 m/s (the issue's criterion, set for Drake's glider). Every model other than
Drake's is also measured with that speed carried over by dynamic similarity (×√ of the wing
loading ratio, `wingstudio.plan.similar_speed_mps`): the sample glider's wing loading is 41 %
higher and no plan of it ends below 2.5 m/s (docs/plan.md); those models also fly the bundled
"perching-margin" problem (final pitch ≥ 34°, started from the perching plan). Times are
wall-clock on a shared machine: the core count and load average are printed with them.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

from benchlib import machine

from wingstudio.model import Document
from wingstudio.plan import (
    PlanarDynamics,
    PlanError,
    bundled_problem,
    fly,
    monte_carlo,
    perched,
    similar_speed_mps,
    solve,
    tvlqr,
    wing_loading_Npm2,
)

ROOT = Path(__file__).resolve().parent.parent

MODELS = {
    "drake": ROOT / "tests" / "data" / "drake" / "Glider" / "GliderBalanced.urdf",
    "sample": ROOT / "sample_models" / "glider" / "glider.urdf",
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--models", nargs="+", default=list(MODELS), choices=list(MODELS))
    args = parser.parse_args()
    print(machine())
    drake = PlanarDynamics(Document.load(MODELS["drake"]))
    for key in args.models:
        dyn = drake if key == "drake" else PlanarDynamics(Document.load(MODELS[key]))
        print(f"{key}: wing loading {wing_loading_Npm2(dyn):.2f} N/m² (Drake's "
              f"{wing_loading_Npm2(drake):.2f})")
        speeds = [2.5] if key == "drake" else [2.5, similar_speed_mps(2.5, drake, dyn)]
        for name in ["perching"] if key == "drake" else ["perching", "perching-margin"]:
            measure(dyn, name, speeds, args.runs)
    return 0


def measure(dyn: PlanarDynamics, name: str, speeds: list[float], runs: int) -> None:
    """Solve the bundled problem ``name``, fly it, and print its Monte Carlo for each speed
    bound of the perching criterion."""
    start = time.perf_counter()
    try:
        plan = solve(dyn, bundled_problem(name))
    except PlanError as exc:
        print(f"  {name}: {time.perf_counter() - start:.1f} s: {exc}")
        return
    end = plan.states[-1]
    print(f"  {name}: solved in {plan.solve_time_s:.1f} s, {plan.iterations} iterations, final "
          f"time {plan.final_time_s:.4f} s, cost {plan.cost:.6g}, violation {plan.violation:.2e}; "
          f"ends at pitch {math.degrees(end[2]):.1f}°, "
          f"{math.hypot(end[dyn.n_q], end[dyn.n_q + 1]):.2f} m/s; load average "
          f"{os.getloadavg()[0]:.2f}")
    gains = tvlqr(dyn, plan)
    for label, result in (("open loop planar", fly(dyn, plan)),
                          ("TVLQR planar", fly(dyn, plan, controller=gains)),
                          ("TVLQR 3-D", fly(dyn, plan, controller=gains, planar=False))):
        print(f"    {label:<17s} miss {result.miss_m:.4f} m, pitch "
              f"{math.degrees(result.pitch_rad):+.1f}°, speed {result.speed_mps:.2f} m/s")
    t0 = time.perf_counter()
    flights = {label: monte_carlo(dyn, plan, runs, c)[1]
               for label, c in (("open loop", None), ("TVLQR", gains))}
    elapsed = time.perf_counter() - t0
    for speed in speeds:
        shares = ", ".join(
            f"{100 * sum(perched(r, speed_max_mps=speed) for r in flown) / len(flown):.0f} % "
            f"{label}" for label, flown in flights.items())
        print(f"    Monte Carlo {runs} runs, speed ≤ {speed:.2f} m/s: perched {shares} "
              f"({elapsed:.1f} s, load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    sys.exit(main())
