"""Record the reference trajectories ``single_point.npz`` that ``tests/test_dyn_strips.py`` holds
the strip model with one strip per wing to (1e-9).

Provenance: run on 2026-12-16 on the code of commit 63cde8e (branch main at the time), whose
simulator evaluated each wing at one point (its origin) in an inline loop in
``wingstudio/dynamics/simulation.py``. Re-running it on later code records that code instead, so
do not: the file is the record of the old model. Re-recorded once the same day, when issue 12
changed how a section's lift slope is read from its polar (``aero.build.section_slope``: the
median of the point-to-point slopes, not a least-squares line; airfoil tables changed, so the
old recording no longer flew today's tables): the version of this script at commit aecfb57, run in
a worktree of 63cde8e with only ``section_slope`` replaced by today's (and its ``MODEL_VERSION``
changed, with an empty cache). Run that way with the old ``section_slope`` it reproduces the first
recording bit for bit; with the new one, only the cases with airfoil wings changed (Plane.URDF,
the sample plane). The aero layer of that commit ended every
profile's table with Drake's flat-plate post-stall (``C_L = sin 2α``, ``C_D = 2 sin²α``); since
issue 12 airfoil profiles default to the finite-wing post-stall, so :func:`cases` builds the file
models' tables with ``post_stall="drake"``, the tables the recording flew. Run from the
repository root::

    PYTHONPATH=. .venv/bin/python tests/data/sim_reference/record.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from test_dyn_support import glider, glider_tables, propellor_block, winged_block  # noqa: E402

from wingstudio.dynamics import Simulation  # noqa: E402
from wingstudio.model import Document  # noqa: E402

SAMPLES_THEN = Path(__file__).resolve().parent / "samples_63cde8e"
"""The sample models as they were at commit 63cde8e, when the reference was recorded (the bundled
samples have since been redesigned)."""
DURATION_S = 0.5
EVERY = 10
NO_SOLVERS = {"xfoil": False, "avl": False}


def drake_tables(doc: Document) -> dict:
    """Each wing's table built without XFOIL or AVL and with Drake's flat-plate post-stall."""
    import dataclasses

    from wingstudio.aero import WingSpec, build_table

    sim = doc.simulation_view()
    return {w.element.name: build_table(dataclasses.replace(
        WingSpec.from_wing(w.element, sim.base_dir), post_stall="drake"), **NO_SOLVERS)
        for w in sim.wings}


def cases() -> dict:
    """``{label: (simulation, start state, inputs)}`` for every model the dynamics tests use."""
    from test_dyn_support import flat_plate

    out = {}
    files = {
        "Plane.URDF": (ROOT / "tests/data/drake/Wingeron/Plane.URDF",
                       {"ElevatorJoint": 0.1, "Propellers": 200.0, "LeftWingJoint": 0.05}),
        "GliderBalanced.urdf": (ROOT / "tests/data/drake/Glider/GliderBalanced.urdf",
                                {"ElevatorHinge": -0.05}),
        "sample plane": (SAMPLES_THEN / "plane/plane.urdf",
                         {"propeller": 3.0, "elevator_joint": 0.05}),
        "sample glider": (SAMPLES_THEN / "glider/glider.urdf", {"elevator_joint": 0.05}),
    }
    for label, (path, u) in files.items():
        doc = Document.load(path)
        sim = Simulation(doc, tables=drake_tables(doc), table_options=NO_SOLVERS)
        start = sim.initial_state(speed_mps=9.0, rpy_rad=(0.3, -0.1, 0.2),
                                  w_WB_W_radps=(1.0, -2.0, 0.5),
                                  v_WB_W_mps=(9.0, 1.0, -0.5))
        out[f"{label} 3d"] = (sim, start, u)
        planar = Simulation(sim.model, planar=True, tables=sim.tables)
        out[f"{label} planar"] = (planar, planar.initial_state(
            speed_mps=9.0, rpy_rad=(0.0, -0.1, 0.0), w_WB_W_radps=(0.0, -2.0, 0.0)), u)
    g = Simulation(glider(thrust=True), tables=glider_tables())
    out["glider 3d"] = (g, g.initial_state(speed_mps=7.0, rpy_rad=(0.2, 0.1, 0.0),
                                           w_WB_W_radps=(0.5, 1.0, -0.3)),
                        {"ElevatorHinge": 0.1, "Prop": 20.0})
    cs = Simulation(winged_block(kind="wing_with_control_surface", wing_xyz=(0.1, 0.05, 0.02),
                                 thrust_axis=(1.0, 0.0, 0.0)),
                    tables={"W": flat_plate(0.2), "W:control_surface": flat_plate(0.05)})
    out["control surface block"] = (cs, cs.initial_state(speed_mps=8.0, rpy_rad=(0.1, 0.2, 0.3),
                                                         w_WB_W_radps=(2.0, -1.0, 1.0)),
                                    {"W": 0.3, "T": 5.0})
    p = Simulation(propellor_block())
    out["propellor block"] = (p, p.initial_state(speed_mps=3.0), {"P": 2.0})
    return out


def trajectory(sim: Simulation, start, u) -> np.ndarray:
    """``[t, q, v]`` every ``EVERY`` steps over ``DURATION_S``."""
    sim.reset(start)
    sim.set_input(u)
    rows = [np.concatenate([[sim.time_s], sim.state.vector()])]
    for k in range(int(round(DURATION_S / sim.dt_s))):
        sim.step()
        if (k + 1) % EVERY == 0:
            rows.append(np.concatenate([[sim.time_s], sim.state.vector()]))
    return np.array(rows)


if __name__ == "__main__":
    data = {label: trajectory(*case) for label, case in cases().items()}
    np.savez_compressed(Path(__file__).with_name("single_point.npz"), **data)
    for label, rows in data.items():
        print(f"{label}: {rows.shape}, final speed {np.linalg.norm(rows[-1, -3:]):.3f}")
