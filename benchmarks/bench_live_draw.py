"""Server-side cost of one live frame, without a browser: what the Fly tab's drawing costs the
live thread beside the physics it draws.

Opens the studio in this process (a real viser server on a free port; the scene messages are
built and queued whether or not a page is connected), builds the world of the sample plane at
100 m with some throttle, and then, frame after frame, steps the simulation by a frame's worth
of simulated time (20 steps of 1 ms: one frame at 50 frames per second, real time) and draws the
frame as the live thread does (``LivePanel._draw``: link poses, arrows, labels, trail, status
text). Prints the median time of a frame's drawing and of its physics, their ratio, the core
count and the load average.

    .venv/bin/python benchmarks/bench_live_draw.py [MODEL] [--frames 300]
"""

from __future__ import annotations

import argparse
import shutil
import socket
import statistics
import tempfile
import time
from pathlib import Path

from benchlib import figure, header

from wingstudio.studio.app import Studio

ROOT = Path(__file__).resolve().parents[1]
STEPS_PER_FRAME = 20


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", nargs="?",
                        default=str(ROOT / "sample_models" / "plane" / "plane.urdf"))
    parser.add_argument("--frames", type=int, default=300)
    args = parser.parse_args()
    model = Path(args.model)
    work = Path(tempfile.mkdtemp(prefix="bench-live-draw-"))
    shutil.copytree(model.parent, work / model.parent.name)
    studio = Studio.open(work / model.parent.name / model.name, port=free_port())
    try:
        live = studio.live
        live._height.value = 100.0
        live.reset().result(timeout=300)
        if "propeller" in live.sim.input_names:
            live.set_input("propeller", 0.6)
        live.step().result(timeout=30)   # the worker is idle from here: this thread draws
        sim = live.sim
        physics, drawing = [], []
        for k in range(args.frames):
            start = time.perf_counter()
            for _ in range(STEPS_PER_FRAME):
                sim.step()
            middle = time.perf_counter()
            live._draw(k % 12 == 0)   # the plots at 4 per second of 50 frames, as when flying
            drawing.append(time.perf_counter() - middle)
            physics.append(middle - start)
    finally:
        studio.stop()
        shutil.rmtree(work, ignore_errors=True)
    header(f"live frame cost: {model.name}, {args.frames} frames of {STEPS_PER_FRAME} steps")
    draw_ms, physics_ms = 1e3 * statistics.median(drawing), 1e3 * statistics.median(physics)
    figure("drawing one frame (median)", draw_ms, "ms")
    figure("physics of one frame (median)", physics_ms, "ms", f"{STEPS_PER_FRAME} steps")
    figure("drawing / physics", draw_ms / physics_ms, "")


if __name__ == "__main__":
    main()
