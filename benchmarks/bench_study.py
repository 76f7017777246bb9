"""64 simulations of 2 s three ways: 64 `wingstudio simulate` processes, one study in one process,
and the same study on local Ray with every core.

Run::

    .venv/bin/python benchmarks/bench_study.py                  # 64 runs of 2 s
    .venv/bin/python benchmarks/bench_study.py --runs 16 --duration 1 --skip-cli
    .venv/bin/python benchmarks/bench_study.py --runs 1000      # large run mode

Each run is the sample glider in the x-z plane from a launch speed drawn around 7 m/s (a Monte
Carlo study, seed 1), elevator at 0.1 rad. The study is loaded once; the one-process and the Ray
timings are each one :func:`wingstudio.study.run_study` call, as ``wingstudio study run --local``
and ``wingstudio study run`` make it (Ray is not running before: ``run_study`` starts it).

Printed (not asserted), with the core count and the load average (the machine is shared):

- the three wall times;
- Ray's wall time including and excluding its start-up, and its speed-up over the one-process
  study both ways against the target 0.8 × cores. A run's start-up is everything before its
  workers run at their steady pace: per worker, the time its first row came back less the
  median time of its runs (so it holds the worker's first-variant set-up); in one process the
  same (imports, the first variant's set-up). "Excluding" compares the two steady parts;
- Ray's start-up in parts: ``ray.init``, the driver's own preparation (the tables prebuilt, in a
  thread during ``ray.init``), the workers' start and imports, their first variant's set-up
  (configuration and tables from the disk caches, the DART world, numba's cached code);
- Ray's per-task overhead: per worker, the time between two of its rows coming back less the
  second run's own time, averaged; and the driver's CPU time per row;
- the break-even study size: the number of runs at which the speed-up including start-up reaches
  0.8 × cores, from the measured start-ups ``S``, the per-run time ``r`` in one process and the
  steady speed-up ``p``: ``N = (0.8 c S_ray - S_one) / (r (1 - 0.8 c / p))`` (none when ``p`` is
  below 0.8 × cores).

Large run mode: ``--runs N`` sets the study's size. Above 64 runs the CLI loop is left out (one
process a run would take about a second each; ``--cli`` runs it anyway), so ``--runs`` near the
printed break-even measures the speed-up including start-up there directly instead of
extrapolating it (1000 runs take about a minute in one process on 2 free cores).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchlib import machine

from wingstudio.study import StudyReport, load_study, run_study

ROOT = Path(__file__).resolve().parent.parent

GLIDER = ROOT / "sample_models" / "glider" / "glider.urdf"

CLI_RUNS_MAX = 64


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


def timed(study, **options) -> tuple[float, StudyReport, list[tuple[float, dict]]]:
    """Wall time of one ``run_study``, its report, and each row with the time it came back."""
    finishes: list[tuple[float, dict]] = []
    t0 = time.perf_counter()
    report = run_study(study, on_progress=lambda p: finishes.append((time.perf_counter() - t0, p.last)),
                       **options)
    return time.perf_counter() - t0, report, finishes


def by_worker(finishes: list[tuple[float, dict]]) -> dict[int, list[tuple[float, dict]]]:
    out: dict[int, list[tuple[float, dict]]] = {}
    for t, row in finishes:
        out.setdefault(row["worker"], []).append((t, row))
    return out


def startup(finishes: list[tuple[float, dict]]) -> tuple[float, float]:
    """(start-up, first-variant set-up), means over the workers: the time each worker's first row
    came back less the median of its runs (when it began running at its steady pace), and its
    first run's time less that median."""
    ends, setups = [], []
    for rows in by_worker(finishes).values():
        median = statistics.median(r["elapsed_s"] for _, r in rows)
        ends.append(rows[0][0] - median)
        setups.append(rows[0][1]["elapsed_s"] - median)
    return statistics.mean(ends), statistics.mean(setups)


def task_gaps(finishes: list[tuple[float, dict]]) -> list[float]:
    """Per worker, the time between two of its rows coming back less the second run's own time:
    what Ray adds per task (dispatch, transfer, the driver's bookkeeping)."""
    gaps = []
    for rows in by_worker(finishes).values():
        gaps += [t1 - t0 - r1["elapsed_s"] for (t0, _), (t1, r1) in zip(rows, rows[1:], strict=False)]
    return gaps


def break_even(s_ray: float, s_one: float, r: float, p: float, target: float) -> float:
    """Runs at which (s_one + N r) / (s_ray + N r / p) reaches ``target`` (inf if never)."""
    if p <= target:
        return math.inf
    return max(0.0, (target * s_ray - s_one) / (r * (1.0 - target / p)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=64, help="the study's size (default 64)")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated seconds per run")
    parser.add_argument("--skip-cli", action="store_true", help="leave out the CLI processes")
    parser.add_argument("--cli", action="store_true",
                        help=f"time the CLI processes above {CLI_RUNS_MAX} runs too")
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    target = 0.8 * cores
    print(f"{args.runs} simulations of {args.duration:g} s; {machine()}")
    with tempfile.TemporaryDirectory() as tmp:
        study = load_study(study_file(Path(tmp), args.runs, args.duration))
        if not args.skip_cli and (args.runs <= CLI_RUNS_MAX or args.cli):
            t_cli = cli_processes([v["speed"] for v in study.variants], args.duration)
            print(f"CLI processes, sequential      {t_cli:8.2f} s  ({t_cli / args.runs * 1e3:.0f} ms a run)  "
                  f"[{machine()}]")
        else:
            t_cli = math.nan
        t_one, one, one_finishes = timed(study, local=True)
        s_one, setup_one = startup(one_finishes)
        r = (t_one - s_one) / args.runs
        print(f"one process, sequential        {t_one:8.2f} s  ({t_one / args.runs * 1e3:.0f} ms a run; "
              f"start-up {s_one:.2f} s: imports {one.timings['warm_s']:.2f} s, first variant's set-up "
              f"{setup_one:.2f} s)  [{machine()}]")
        if not math.isnan(t_cli):
            print(f"  CLI / one process            {t_cli / t_one:8.2f} x")
        study.results_path.unlink()
        import ray

        assert not ray.is_initialized()
        t_ray, on_ray, finishes = timed(study)
        t0 = time.perf_counter()
        ray.shutdown()
        t_shutdown = time.perf_counter() - t0
        s_ray, setup_ray = startup(finishes)
        tm = on_ray.timings
        print(f"local Ray, {on_ray.workers} workers            {t_ray:8.2f} s  (excluding start-up "
              f"{t_ray - s_ray:.2f} s; then ray.shutdown {t_shutdown:.2f} s)  [{machine()}]")
        print(f"  start-up                     {s_ray:8.2f} s  (until the workers run at their steady pace)")
        print(f"    ray.init                   {tm['ray_s']:8.2f} s")
        print(f"    driver's preparation       {tm.get('prepared_s', math.nan):8.2f} s  (tables prebuilt, "
              f"{on_ray.prebuilt['distinct']} distinct; in a thread during ray.init)")
        print(f"    workers started and warm   {tm['workers_s'] - tm['ray_s']:8.2f} s  (after ray.init; "
              f"their imports {tm['warm_s']:.2f} s)")
        print(f"    first variant's set-up     {setup_ray:8.2f} s  (configuration and tables from the "
              "caches, DART world, numba's cached code)")
        incl, excl = t_one / t_ray, (t_one - s_one) / (t_ray - s_ray)
        print(f"  speed-up including start-up  {incl:8.2f} x  (target 0.8 × {cores} cores = {target:.1f}: "
              f"{'met' if incl >= target else 'not met'})")
        print(f"  speed-up excluding start-up  {excl:8.2f} x  ({'met' if excl >= target else 'not met'}; "
              "the steady parts of both)")
        gaps = task_gaps(finishes)
        overhead = statistics.mean(gaps) if gaps else math.nan
        print(f"  per-task overhead            {overhead * 1e3:8.2f} ms  (between a worker's rows, beyond "
              f"the run; driver CPU {tm['dispatch_cpu_s'] / args.runs * 1e3:.2f} ms a row)")
        n_even = break_even(s_ray, s_one, r, excl, target)
        print(f"  break-even study size        {n_even:8.0f} runs  (speed-up including start-up "
              f"{target:.1f} x; runs of {r * 1e3:.0f} ms)")
        med_ray = statistics.median(row["elapsed_s"] for row in on_ray.rows)
        med_one = statistics.median(row["elapsed_s"] for row in one.rows)
        print(f"  median run time in a worker  {med_ray * 1e3:8.0f} ms  (in one process {med_one * 1e3:.0f} "
              "ms: the machine's load moves both)")
        cpu_ray = statistics.median(row["cpu_s"] for row in on_ray.rows)
        cpu_one = statistics.median(row["cpu_s"] for row in one.rows)
        print(f"  median CPU time of a run     {cpu_ray * 1e3:8.0f} ms  (in one process {cpu_one * 1e3:.0f} "
              "ms: the work a run costs, whatever the load)")
        share_ray = sum(row["cpu_s"] for row in on_ray.rows) / sum(row["elapsed_s"] for row in on_ray.rows)
        share_one = sum(row["cpu_s"] for row in one.rows) / sum(row["elapsed_s"] for row in one.rows)
        print(f"  CPU share during runs        {share_ray:8.2f}    (of a core per worker; one process "
              f"{share_one:.2f}: what the other sessions left us)")
        print(f"  rows identical to one process: "
              f"{_rows(on_ray.rows) == _rows(one.rows)}; all ok: {on_ray.count('ok') == args.runs}")
    print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


def _rows(rows: list[dict]) -> dict:
    """Rows by run without the bookkeeping columns; NaN (a metric with no value, e.g. the glide
    ratio of a flight that climbed) as the text "nan", which compares equal (as in
    tests/test_study.py)."""
    skip = {"worker", "elapsed_s", "cpu_s", "tables_reused", "tables_cached", "tables_built", "_now"}
    return {r["run"]: {k: "nan" if isinstance(v, float) and math.isnan(v) else v
                       for k, v in r.items() if k not in skip} for r in rows}


if __name__ == "__main__":
    main()
