"""Server-side time from a gizmo move to the updated scene and inspector.

Starts the studio (a real viser server on a free port, no browser needed: the scene and GUI
messages are produced either way), selects a wing and replays gizmo moves through the same
handler a drag calls, then commits inspector entries (a wing's span) through the same path a
typed value takes, with the tab layout of issue 16 (Edit / Fly / Analyse / File tabs and the
docked aerodynamics panel), then moves a group (every wing and collision selected) by its
gizmo, one gesture of one undo step. Prints the median and the 95th percentile, the core count and the
load average; target ≤ 50 ms.

    .venv/bin/python benchmarks/bench_studio.py [MODEL]
"""

from __future__ import annotations

import shutil
import socket
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from benchlib import machine

from wingstudio.studio.app import Studio
from wingstudio.studio.selection import Selection

ROOT = Path(__file__).resolve().parents[1]
CANDIDATES = (ROOT / "sample_models" / "plane" / "plane.urdf",
              ROOT / "tests" / "data" / "drake" / "Wingeron" / "Plane.URDF")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> None:
    model = Path(sys.argv[1]) if len(sys.argv) > 1 else next(p for p in CANDIDATES if p.exists())
    work = Path(tempfile.mkdtemp(prefix="bench-studio-"))
    copy = work / model.parent.name
    shutil.copytree(model.parent, copy)
    studio = Studio.open(copy / model.name, port=free_port())
    try:
        wing = studio.session.doc.wings[0]
        studio.select(Selection.force_element(wing.name))
        X_WP = studio.view.X_WL[wing.parent]
        p0 = X_WP[:3, :3] @ np.asarray(wing.origin.xyz) + X_WP[:3, 3]
        wxyz = np.array([1.0, 0.0, 0.0, 0.0])
        times_ms = []
        for i in range(200):
            p = p0 + np.array([0.001 * (i % 20), 0.0, 0.0])
            start = time.perf_counter()
            studio.gizmo.moved(p, wxyz, merge_key="bench")
            times_ms.append(1000 * (time.perf_counter() - start))
        doc_x = studio.session.doc.force_element(wing.name).origin.xyz[0]
        shown = float(studio.inspector.field_value("origin xyz (m)").split()[0])
        assert abs(doc_x - shown) < 1e-9, (doc_x, shown)
        edits_ms = []
        for i in range(100):
            span = f"{wing.span_m + 0.001 * (i % 10 + 1):g}"
            start = time.perf_counter()
            studio.inspector.enter("span (m)", span)
            edits_ms.append(1000 * (time.perf_counter() - start))
        assert studio.inspector.field_value("span (m)") == span
        group_ms, members = _group_moves(studio)
        print(f"model: {model}; {machine()}")
        for what, samples in (("gizmo move", times_ms), ("inspector entry", edits_ms),
                              (f"group move ({members} items)", group_ms)):
            samples.sort()
            print(f"{what} → scene + inspector updated (server side), {len(samples)} times: "
                  f"median {statistics.median(samples):.1f} ms, "
                  f"p95 {samples[int(0.95 * len(samples))]:.1f} ms, max {samples[-1]:.1f} ms "
                  f"(target ≤ 50 ms)")
    finally:
        studio.stop()
        shutil.rmtree(work, ignore_errors=True)


def _group_moves(studio: Studio) -> tuple[list[float], int]:
    """Select every wing and collision, replay 100 moves of one gizmo gesture; the times (ms)
    and the number of items moved."""
    doc = studio.session.doc
    group = [Selection.force_element(w.name) for w in doc.wings] + [
        Selection.collision(lk.name, c.index) for lk in doc.links for c in lk.collisions]
    studio.select(group[0])
    for selection in group[1:]:
        studio.toggle(selection)
    steps = len(studio.session._undo)
    c0 = studio.gizmo.centroid_W.copy()
    wxyz = np.array([1.0, 0.0, 0.0, 0.0])
    times_ms = []
    for i in range(100):
        start = time.perf_counter()
        studio.gizmo.moved(c0 + np.array([0.001 * (i % 20), 0.0, 0.0]), wxyz, merge_key="group")
        times_ms.append(1000 * (time.perf_counter() - start))
    assert len(studio.session._undo) == steps + 1, "a gesture is one undo step"
    return times_ms, len(group)


if __name__ == "__main__":
    main()
