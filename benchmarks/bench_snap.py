"""Per-click time of *Place on mesh* with snapping (wingstudio.studio.snapping), server side.

On three meshes of 41k–82k faces (the sample glider's wing subdivided, a subdivided box, an
icosphere stretched into a fuselage), in a turned and moved link: the first click (the ray tree
and the mesh's features are built) and the following ones (cached), for the ray cast alone and
for each snap mode, as the best of a few clicks; and the cast as the studio did before (a world
copy of the mesh per click, so a new ray tree each time) for the ratio. Prints the core count
and the load average.

    .venv/bin/python benchmarks/bench_snap.py
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import trimesh
from benchlib import best_of, figure, header

from wingstudio.studio.snapping import MODES, FeatureCache, pick_surface, snap_hit

ROOT = Path(__file__).resolve().parents[1]
X_WL = {"part": trimesh.transformations.euler_matrix(0.1, -0.2, 0.3)}
X_WL["part"][:3, 3] = (0.4, 0.2, -0.1)


def meshes() -> dict[str, trimesh.Trimesh]:
    wing = trimesh.load(ROOT / "sample_models" / "glider" / "meshes" / "wing.stl", force="mesh")
    box = trimesh.creation.box((0.4, 0.2, 0.1))
    fuselage = trimesh.creation.icosphere(subdivisions=6)
    fuselage.apply_scale((0.4, 0.05, 0.05))
    for _ in range(3):
        wing = wing.subdivide()
    for _ in range(6):
        box = box.subdivide()
    return {"glider wing, subdivided": wing, "box, subdivided": box,
            "icosphere fuselage": fuselage}


def ray_at(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    """A world ray from above onto the mesh's top, at a quarter of its x extent."""
    lo, hi = mesh.bounds
    target = np.array([lo[0] + 0.25 * (hi[0] - lo[0]), 0.3 * hi[1], hi[2] + 0.5])
    R, p = X_WL["part"][:3, :3], X_WL["part"][:3, 3]
    return R @ target + p, R @ np.array([0.0, 0.0, -1.0])


def bench(name: str, mesh: trimesh.Trimesh) -> None:
    """The figures of one mesh."""
    origin_W, direction_W = ray_at(mesh)
    print(f"{name}: {len(mesh.faces)} faces, {len(mesh.vertices)} vertices")
    cache = FeatureCache()
    start = time.perf_counter()
    hit = pick_surface(origin_W, direction_W, {"part": [mesh]}, X_WL)
    assert hit is not None
    first = snap_hit(hit, "any feature", cache.features(mesh), X_WL)
    for mode in MODES:   # builds every feature once
        snap_hit(hit, mode, cache.features(mesh), X_WL)
    figure("first click: ray tree + every feature", 1000 * (time.perf_counter() - start),
           "ms", first.describe())
    cast_s = best_of(lambda: pick_surface(origin_W, direction_W, {"part": [mesh]}, X_WL))
    figure("ray cast (link-frame mesh, tree kept)", 1000 * cast_s, "ms")
    for mode in MODES:
        snap_s = best_of(lambda mode=mode: snap_hit(hit, mode, cache.features(mesh), X_WL))
        figure(f"  + snap '{mode}'", 1000 * snap_s, "ms", f"{snap_s / cast_s:.2f} × the cast")

    def world_copy_cast() -> None:
        world = mesh.copy().apply_transform(X_WL["part"])
        world.ray.intersects_location(origin_W[None, :], direction_W[None, :],
                                      multiple_hits=False)

    before_s = best_of(world_copy_cast, repeat=3)
    figure("cast on a world copy (the studio before)", 1000 * before_s, "ms",
           f"{before_s / cast_s:.1f} × the cast on the kept mesh")


def main() -> None:
    header("Place on mesh with snapping: server-side time per click")
    for name, mesh in meshes().items():
        bench(name, mesh)


if __name__ == "__main__":
    main()
