"""Live simulation: scene updates a real browser receives, and simulated-to-wall time, at 1×.

Starts ``wingstudio serve`` on a copy of the model in its own process (as the end-to-end tests
do), opens it in headless Chromium (software WebGL: the page renders every frame it gets), and
flies the model like a user: initial height 100 m, elevator and throttle set on their sliders
(the sample plane climbs), "pause at t" set to ``--seconds``, Play. It prints:

- scene updates per second received: websocket frames, decoded, that moved the root link's
  meshes, per second (target ≥ 30), timed by the send stamp viser puts in every frame;
- simulated / wall time (target 1.00: real time kept), from the first and last readouts
  ("t = … s") the page received while the model flew, and their send stamps.

    PYTHONPATH=tests .venv/bin/python benchmarks/bench_live.py [MODEL] [--seconds 10]

(``tests`` on the path for the end-to-end tests' browser helpers, which it shares.) The machine
line (cores, load average) is printed before and after the flight; ``--busy N`` runs N CPU-bound
processes beside it for the whole run, to measure on a loaded machine (the target is stated at
load 2 on 2 cores).
"""

from __future__ import annotations

import argparse
import multiprocessing
import re
import shutil
import tempfile
import time
from pathlib import Path

from benchlib import machine
from e2e.conftest import CHROMIUM, CHROMIUM_ARGS, VIEWPORT, Server  # the e2e tests' helpers
from e2e.pages import row_inputs, show_tab
from e2e.viser_wire import WireLog

ROOT = Path(__file__).resolve().parents[1]

SLIDERS = {"elevator_joint (deg)": "8.5", "propeller": "0.6"}   # the sample plane, climbing
READOUT = re.compile(r"^t = (\d+\.\d+) s ·")


def fill(field, value: str) -> None:
    field.fill(value)
    field.press("Tab")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", nargs="?",
                        default=str(ROOT / "sample_models" / "plane" / "plane.urdf"))
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated time to fly")
    parser.add_argument("--busy", type=int, default=0,
                        help="CPU-bound processes to run beside the studio and the browser")
    args = parser.parse_args()
    print(f"before: {machine()}")
    busy = [multiprocessing.Process(target=_spin, daemon=True) for _ in range(args.busy)]
    for process in busy:
        process.start()
    try:
        run(args)
    finally:
        for process in busy:
            process.terminate()


def _spin() -> None:
    """Keep one core busy (``--busy``)."""
    while True:
        pass


def run(args: argparse.Namespace) -> None:
    model = Path(args.model)
    work = Path(tempfile.mkdtemp(prefix="bench-live-"))
    shutil.copytree(model.parent, work / model.parent.name)
    server = Server(work / model.parent.name / model.name).start()
    from playwright.sync_api import sync_playwright

    try:
        with sync_playwright() as p:
            context = p.chromium.launch_persistent_context(
                str(work / "chromium"), executable_path=CHROMIUM, headless=True,
                args=CHROMIUM_ARGS, viewport={"width": VIEWPORT[0], "height": VIEWPORT[1]})
            wire = WireLog.listen(context)
            page = context.new_page()
            page.goto(server.url)
            page.get_by_text("Convention").wait_for(timeout=60_000)
            page.wait_for_timeout(2000)
            show_tab(page, "Fly")   # the live controls sit in the Fly tab
            fill(page.get_by_label("initial height (m)"), "100")
            fill(page.get_by_label("pause at t (s, 0 = never)"), f"{args.seconds:g}")
            present = [label for label in SLIDERS if page.get_by_text(label, exact=True).count()]
            for label in present:
                fill(row_inputs(page, label).last, SLIDERS[label])
            page.get_by_role("button", name="Step (one time step)").click()   # builds the world
            page.get_by_text("Paused. t = 0.00 s").wait_for(timeout=120_000)
            page.wait_for_timeout(1000)
            since = time.monotonic()
            page.get_by_role("button", name="Play").click()
            page.get_by_text(f"Paused. t = {args.seconds:.2f} s").wait_for(
                timeout=int(1000 * (10 * args.seconds + 60)))
            page.wait_for_timeout(1000)
            moved = wire.frames_moving(f"/visual/{model_root(model)}", since)
            clock = [(sent, float(READOUT.search(text).group(1)))
                     for sent, text in wire.texts(READOUT, since)]
            clock = [(sent, t) for sent, t in clock if 0.0 < t < args.seconds - 1e-3]  # flying
            after = machine()
            context.close()
    finally:
        server.stop()
        shutil.rmtree(work, ignore_errors=True)

    span = moved[-1] - moved[0]
    (sent0, t0), (sent1, t1) = clock[0], clock[-1]
    print(f"model: {model} ({', '.join(present) or 'no sliders set'}), {len(moved)} updates")
    print(f"scene updates received by the browser: {(len(moved) - 1) / span:.1f} per second over "
          f"{span:.2f} s of server time (target ≥ 30)")
    print(f"simulated / wall time: {(t1 - t0) / (sent1 - sent0):.3f} ({t1 - t0:.2f} s simulated "
          f"in {sent1 - sent0:.2f} s, from the readouts the page received; target 1.00)")
    print(f"after the flight ({args.busy} busy processes beside it): {after}")


def model_root(model: Path) -> str:
    from wingstudio.model import Document

    return Document.load(model).simulation_view().root


if __name__ == "__main__":
    main()
