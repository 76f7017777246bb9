"""Visual meshes: loading through the document's reference resolution, box fitting, mass
properties (picking and snapping: ``snapping``).

Example::

    library = MeshLibrary()
    mesh, problem = library.load(doc, visual)      # trimesh in the visual's frame, or a Problem
    origin, size = fit_box([mesh_in_link_frame])
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import numpy as np
import trimesh

from wingstudio.model import Document, ModelError
from wingstudio.model.kinematics import parallel_axis
from wingstudio.model.views import Origin, Problem, Visual


@dataclass(frozen=True)
class Hit:
    """Where a ray met a mesh: ``point_W`` and the unit face ``normal_W`` (world), and its link."""

    link: str
    point_W: np.ndarray
    normal_W: np.ndarray
    distance_m: float


class MeshLibrary:
    """Loads visual mesh files once (keyed by path, modification time and scale).

    The meshes returned are shared: callers copy before changing them.
    """

    def __init__(self) -> None:
        self._cache: dict[tuple[Path, float, tuple[float, float, float]], trimesh.Trimesh] = {}

    def load(self, doc: Document, visual: Visual) -> tuple[trimesh.Trimesh | None, Problem | None]:
        """The visual's mesh, scaled, in the visual frame; or ``None`` and a warning saying why."""
        geometry = visual.geometry
        element = f"link '{visual.link}' visual {visual.index}"
        if geometry.filename is None:
            return None, Problem("warning", "mesh without a filename", element)
        try:
            path = doc.resolve(geometry.filename)
        except ValueError as err:
            return None, Problem("warning", str(err), element)
        if not path.is_file():
            return None, Problem("warning", f"mesh file not found: {path}", element, str(path))
        key = (path, path.stat().st_mtime, geometry.scale)
        if key not in self._cache:
            try:
                loaded = cast(trimesh.Trimesh, trimesh.load(path, force="mesh"))  # force="mesh"
            except (ValueError, OSError) as err:
                return None, Problem("warning", f"cannot read mesh {path}: {err}", element)
            loaded.apply_scale(np.asarray(geometry.scale, dtype=float))
            self._cache[key] = loaded
        return self._cache[key], None


def fit_box(meshes_L: Sequence[trimesh.Trimesh]) -> tuple[Origin, tuple[float, float, float]]:
    """A box around meshes given in the link frame: its origin in the link and its size (m).

    The box is aligned with the link axes unless an oriented bounding box is at least 20 % smaller
    in volume, in which case that box (and its rotation) is used.
    """
    points = np.vstack([m.vertices for m in meshes_L])
    lo, hi = points.min(axis=0), points.max(axis=0)
    aligned = Origin(_mesh_precision((lo + hi) / 2))
    aligned_size = _mesh_precision(hi - lo)
    to_origin, extents = trimesh.bounds.oriented_bounds(points)
    if np.prod(extents) < 0.8 * np.prod(hi - lo):
        X_LB = Origin.from_matrix(np.linalg.inv(to_origin))
        return Origin(_mesh_precision(X_LB.xyz), X_LB.rpy), _mesh_precision(extents)
    return aligned, aligned_size


def _mesh_precision(values: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    """Mesh files hold float32 vertices: a size or centre taken from them is known to float32
    precision, so it is kept as the shortest decimal of its float32 (0.055, not 0.05500000119)."""
    x, y, z = (float(np.format_float_positional(np.float32(v), unique=True, trim="0"))
               for v in values)
    return (x, y, z)



def mesh_mass_properties(doc: Document, link: str, density_kg_m3: float,
                         library: MeshLibrary) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass (kg), centre of mass ``p_LoCm_L`` (m) and inertia about it in the link's axes
    (kg·m², 3×3) of ``link``'s visual meshes as closed solids of uniform density (as
    sample_models/generate.py makes the samples' masses), the parts combined by the parallel-axis
    theorem. Raises ``ModelError`` naming the visual when a mesh is missing or not closed."""
    if not (math.isfinite(density_kg_m3) and density_kg_m3 > 0):
        raise ModelError(f"density must be positive and finite (kg/m³), got {density_kg_m3!r}")
    parts = []
    for visual in doc.link(link).visuals:
        element = f"link '{link}' visual {visual.index}"
        if visual.geometry.kind != "mesh":
            raise ModelError(f"{element}: a {visual.geometry.kind}, not a mesh: its mass is not "
                             "taken from the geometry")
        mesh, problem = library.load(doc, visual)
        if mesh is None:
            raise ModelError(f"{element}: {problem.message if problem else 'no mesh'}")
        if not mesh.is_volume:
            raise ModelError(f"{element}: the mesh is not a closed solid: it has no volume")
        solid = mesh.copy()
        solid.apply_transform(visual.origin.matrix())   # into the link frame
        solid.density = density_kg_m3
        parts.append((float(solid.mass), np.asarray(solid.center_mass, dtype=float),
                      np.asarray(solid.moment_inertia, dtype=float)))
    if not parts:
        raise ModelError(f"link '{link}' has no visual mesh to take a mass from")
    mass_kg = float(sum(m for m, _, _ in parts))
    p_LoCm_L = np.sum([m * p for m, p, _ in parts], axis=0) / mass_kg
    I_Cm = np.sum([parallel_axis(I_part, m, p - p_LoCm_L) for m, p, I_part in parts], axis=0)
    return mass_kg, p_LoCm_L, I_Cm
