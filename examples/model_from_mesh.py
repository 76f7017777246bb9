"""Start a model from one mesh of the whole airframe: its connected parts become links on fixed
joints, each with a fitted collision box and an inertial at a density, and wings are proposed on
the flat parts (a fin on the vertical one). Then fly it for a moment.

The mesh here is made of trimesh boxes in millimetres (a fuselage, a wing, a tailplane, a fin);
give your own STL or OBJ instead. The unit is guessed from the size unless given.

    python examples/model_from_mesh.py [MESH.stl] [--out FOLDER]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
from _common import arguments

from wingstudio.flight import aircraft_simulation, mass_properties
from wingstudio.model import Document
from wingstudio.model.from_mesh import model_from_mesh


def airframe_mm(path: Path) -> Path:
    """A box airframe in millimetres: fuselage, wing, tailplane, fin (size, centre)."""
    boxes = []
    for size, centre in (((400, 40, 40), (0, 0, 0)), ((150, 1000, 6), (30, 0, 23)),
                         ((80, 300, 3), (-250, 0, 0)), ((100, 4, 120), (-240, 0, 80))):
        box = trimesh.creation.box(size)
        box.apply_translation(centre)
        boxes.append(box)
    trimesh.util.concatenate(boxes).export(path)
    return path


def main() -> None:
    args = arguments(__doc__, model=Path("airframe.stl"))
    out = Path(args.out)
    mesh = Path(args.model)
    if not mesh.is_file():
        mesh = airframe_mm(out / mesh.name)
    made = model_from_mesh(mesh, out / f"{mesh.stem}_model", density_kg_m3=35.0)
    print("\n".join(made.lines()))
    doc = Document.load(made.urdf)
    print(f"problems: {len(doc.problems)}; mass {mass_properties(doc).mass_kg * 1000:.1f} g")
    sim = aircraft_simulation(doc)
    sim.reset(sim.initial_state(speed_mps=10.0))
    x0 = sim.root_pose()[:3, 3].copy()
    sim.run(0.2 if args.short else 1.0)
    moved = sim.root_pose()[:3, 3] - x0
    print(f"after {sim.time_s:.1f} s from 10 m/s: {float(np.linalg.norm(moved)):.2f} m flown")


if __name__ == "__main__":
    main()
