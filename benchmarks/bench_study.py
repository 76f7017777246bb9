"""64 simulations of 2 s three ways: 64 `wingstudio simulate` processes, one study in one process,
and the same study on local Ray with every core.

Run::

    .venv/bin/python benchmarks/bench_study.py                  # 64 runs of 2 s
    .venv/bin/python benchmarks/bench_study.py --runs 16 --duration 1 --skip-cli

Each run is the sample glider in the x-z plane from a launch speed drawn around 7 m/s (a Monte
Carlo study, seed 1), elevator at 0.1 rad. Printed (not asserted): the three wall times; the
speedup of Ray over the in-process study, against the target of 0.8 × the core count; Ray's
start-up (``ray.init`` and the workers' imports: the time to the first row less that run's own
time); and its per-task overhead: per worker, the time between two of its rows coming back less
the second run's own time, averaged. Core count and load average are printed with them: the
machine is shared.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchlib import machine

from wingstudio.study import load_study, run_study

ROOT = Path(__file__).resolve().parent.parent

GLIDER = ROOT / "sample_models" / "glider" / "glider.urdf"


def study_file(folder: Path, runs: int, duration_s: float) -> Path:
    path = folder / "bench.toml"
    path.write_text(f"""model = "{GLIDER.as_posix()}"
[design]
kind = "monte_carlo"
samples = {runs}
seed = 1
[[variables]]
name = "speed"
target = "run.initial.speed_mps"
mean = 7.0
std = 0.5
[run]
compute = ["simulate"]
duration_s = {duration_s}
inputs = {{ elevator_joint = 0.1 }}
""")
    return path


def cli_processes(speeds: list[float], duration_s: float) -> float:
    """Wall time of one `wingstudio simulate` process per run, one after the other."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    start = time.perf_counter()
    for speed in speeds:
        subprocess.run([sys.executable, "-m", "wingstudio.cli", "simulate", str(GLIDER), "--planar",
                        "--duration", str(duration_s), "--speed", repr(speed),
                        "--input", "elevator_joint=0.1"], check=True, env=env, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=64)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated seconds per run")
    parser.add_argument("--skip-cli", action="store_true", help="leave out the 64 CLI processes")
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    print(f"{args.runs} simulations of {args.duration:g} s; {machine()}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        study = load_study(study_file(folder, args.runs, args.duration))
        speeds = [v["speed"] for v in study.variants]
        if not args.skip_cli:
            t_cli = cli_processes(speeds, args.duration)
            print(f"CLI processes, sequential      {t_cli:8.2f} s  ({t_cli / args.runs * 1e3:.0f} ms a run)")
        t0 = time.perf_counter()
        sequential = run_study(study, local=True)
        t_seq = time.perf_counter() - t0
        print(f"one process, sequential        {t_seq:8.2f} s  ({t_seq / args.runs * 1e3:.0f} ms a run)")
        if not args.skip_cli:
            print(f"  CLI / one process            {t_cli / t_seq:8.2f} x")
        study.results_path.unlink()
        import ray

        finishes: list[tuple[float, dict]] = []
        t0 = time.perf_counter()
        ray.init(num_cpus=cores, include_dashboard=False, log_to_driver=False)
        on_ray = run_study(study, on_progress=lambda p: finishes.append((time.perf_counter() - t0, p.last)))
        t_ray = time.perf_counter() - t0
        ray.shutdown()
        startup = finishes[0][0] - finishes[0][1]["elapsed_s"]  # ray.init, the workers' imports
        gaps = task_gaps(finishes)
        overhead = sum(gaps) / len(gaps) if gaps else float("nan")
        print(f"local Ray, {on_ray.workers} workers            {t_ray:8.2f} s  (start-up: ray.init and the "
              f"workers' imports {startup:.2f} s)")
        speedup = t_seq / t_ray
        print(f"  speedup over one process     {speedup:8.2f} x  (target 0.8 × {cores} cores = "
              f"{0.8 * cores:.1f}; {speedup / cores:.2f} per core)")
        mean_run = sum(r["elapsed_s"] for r in on_ray.rows) / len(on_ray.rows)
        mean_seq = sum(r["elapsed_s"] for r in sequential.rows) / len(sequential.rows)
        print(f"  mean run time in a worker    {mean_run * 1e3:8.0f} ms  (in one process "
              f"{mean_seq * 1e3:.0f} ms: the machine's load moves both)")
        share_ray = sum(r["cpu_s"] for r in on_ray.rows) / sum(r["elapsed_s"] for r in on_ray.rows)
        share_seq = sum(r["cpu_s"] for r in sequential.rows) / sum(r["elapsed_s"] for r in sequential.rows)
        print(f"  CPU share during runs        {share_ray:8.2f}    (of a core per worker; one process "
              f"{share_seq:.2f}: what the other sessions left us)")
        print(f"  after start-up               {t_seq / (t_ray - startup):8.2f} x  (one process / Ray less "
              "its start-up)")
        print(f"  per-task overhead            {overhead * 1e3:8.1f} ms  (between a worker's rows, beyond "
              "the run)")
        print(f"  rows identical to one process: "
              f"{_rows(on_ray.rows) == _rows(sequential.rows)}; all ok: {on_ray.count('ok') == args.runs}")
    print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


def task_gaps(finishes: list[tuple[float, dict]]) -> list[float]:
    """Per worker, the time between two of its rows finishing less the second run's own time:
    what Ray adds per task (dispatch, transfer, the driver's bookkeeping)."""
    by_worker: dict[int, list[tuple[float, dict]]] = {}
    for t, row in finishes:
        by_worker.setdefault(row["worker"], []).append((t, row))
    gaps = []
    for rows in by_worker.values():
        gaps += [t1 - t0 - r1["elapsed_s"] for (t0, _), (t1, r1) in zip(rows, rows[1:], strict=False)]
    return gaps


def _rows(rows: list[dict]) -> dict:
    """Rows by run without the bookkeeping columns; NaN (a metric with no value, e.g. the glide
    ratio of a flight that climbed) as the text "nan", which compares equal (as in
    tests/test_study.py)."""
    skip = {"worker", "elapsed_s", "cpu_s", "tables_reused", "tables_cached", "tables_built", "_now"}
    return {r["run"]: {k: "nan" if isinstance(v, float) and math.isnan(v) else v
                       for k, v in r.items() if k not in skip} for r in rows}


if __name__ == "__main__":
    main()
