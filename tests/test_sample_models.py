"""The bundled sample models: up to date with their generator, closed meshes, fitted collision
boxes, inertials that match the geometry, and a balance that is stable in pitch.

The expected densities and masses below are restated from sample_models/README.md, and the mass
properties, centre of gravity and neutral point are recomputed here from the files, independently
of generate.py's own arithmetic.
"""

from __future__ import annotations

import functools
import importlib.util
import math
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
import trimesh

from wingstudio.aero.airfoils import naca_coordinates, read_dat
from wingstudio.model import Document, Link, Visual

SAMPLES = Path(__file__).resolve().parent.parent / "sample_models"
MODELS = {"glider": SAMPLES / "glider" / "glider.urdf", "plane": SAMPLES / "plane" / "plane.urdf"}

DENSITY_KG_M3 = {  # mesh visuals: uniform solids (README "Conventions")
    ("glider", "fuselage"): 150.0,
    ("glider", "wing"): 35.0,
    ("glider", "elevator"): 35.0,
    ("plane", "fuselage"): 180.0,
    ("plane", "left_wing"): 35.0,
    ("plane", "right_wing"): 35.0,
    ("plane", "elevator"): 35.0,
    ("plane", "rudder"): 35.0,
}
MASS_KG = {  # box and cylinder visuals
    ("glider", "battery"): 0.035,
    ("plane", "battery"): 0.075,
    ("plane", "motor"): 0.050,
}
TOTAL_MASS_RANGE_KG = {"glider": (0.1, 0.2), "plane": (0.5, 0.8)}
WING_SURFACES = {"glider": ["wing_force"], "plane": ["left_wing_force", "right_wing_force"]}
TAIL_SURFACES = {"glider": ["elevator_force"], "plane": ["elevator_force"]}
MESH_OF_WING = {  # force element -> the visual it stands for
    "wing_force": "wing",
    "left_wing_force": "left_wing",
    "right_wing_force": "right_wing",
    "elevator_force": "elevator",
    "rudder_force": "rudder",
}
FIT_TOLERANCE_M = 0.002
MAX_MESH_BYTES = 200_000


@functools.cache
def _load_generator() -> ModuleType:
    """sample_models/generate.py as a module (it is a script, not part of the package)."""
    spec = importlib.util.spec_from_file_location("sample_models_generate", SAMPLES / "generate.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list]:
    """The models written afresh into a temporary folder, and the generator's model objects."""
    out = tmp_path_factory.mktemp("sample_models")
    return out, _load_generator().generate(out)


@pytest.fixture(scope="module", params=sorted(MODELS))
def model(request: pytest.FixtureRequest) -> tuple[str, Document]:
    name = request.param
    return name, Document.load(MODELS[name])


def _model_files(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes()
        for name in MODELS
        for p in sorted((root / name).rglob("*"))
        if p.is_file()
    }


def _mesh(doc: Document, visual: Visual) -> trimesh.Trimesh:
    """A mesh visual's solid in its link frame."""
    mesh = trimesh.load(doc.resolve(visual.geometry.filename), force="mesh")
    return mesh.apply_transform(visual.origin.matrix())


def _mesh_visuals(link: Link) -> list[Visual]:
    return [v for v in link.visuals if v.geometry.kind == "mesh"]


def _link_poses(doc: Document) -> dict[str, np.ndarray]:
    """X_RL of every link in the root link frame R, all joints at zero."""
    children = {j.child for j in doc.joints}
    root = next(link.name for link in doc.links if link.name not in children)
    poses = {root: np.eye(4)}
    pending = list(doc.joints)
    while pending:
        joint = next(j for j in pending if j.parent in poses)
        poses[joint.child] = poses[joint.parent] @ joint.origin.matrix()
        pending.remove(joint)
    return poses


# ---------------------------------------------------------------------------------------------
# The files


def test_committed_files_match_a_fresh_generation(regenerated: tuple[Path, list]) -> None:
    out, _ = regenerated
    committed, fresh = _model_files(SAMPLES), _model_files(out)
    assert sorted(committed) == sorted(fresh), "stale or missing files: run sample_models/generate.py"
    stale = [name for name in fresh if committed[name] != fresh[name]]
    assert not stale, f"out of date, run sample_models/generate.py: {stale}"


def test_generation_is_deterministic(regenerated: tuple[Path, list], tmp_path: Path) -> None:
    out, _ = regenerated
    _load_generator().generate(tmp_path)
    assert _model_files(tmp_path) == _model_files(out)


def test_readme_figures_are_current(regenerated: tuple[Path, list]) -> None:
    _, aircraft = regenerated
    table = _load_generator().figures_markdown(aircraft)
    assert table in (SAMPLES / "README.md").read_text()


def test_urdf_says_it_is_generated(model: tuple[str, Document]) -> None:
    name, _ = model
    head = MODELS[name].read_text().splitlines()[1]
    assert head.startswith("<!--") and "generated by sample_models/generate.py" in head.lower()


def test_models_load_and_check_clean(model: tuple[str, Document]) -> None:
    _, doc = model
    assert doc.problems == []
    assert doc.check() == []


# ---------------------------------------------------------------------------------------------
# Meshes and collision boxes


def test_meshes_are_small_closed_solids(model: tuple[str, Document]) -> None:
    _, doc = model
    visuals = [v for link in doc.links for v in _mesh_visuals(link)]
    assert visuals
    for visual in visuals:
        path = doc.resolve(visual.geometry.filename)
        assert path.stat().st_size < MAX_MESH_BYTES, path
        mesh = _mesh(doc, visual)
        assert mesh.is_watertight and mesh.is_winding_consistent, path
        assert mesh.volume > 0.0, path


def test_every_mesh_has_a_fitted_collision_box(model: tuple[str, Document]) -> None:
    _, doc = model
    for link in doc.links:
        boxes = {c.name: c for c in link.collisions}
        assert len(boxes) == len(_mesh_visuals(link)), link.name
        for visual in _mesh_visuals(link):
            collision = boxes[visual.name]
            assert collision.geometry.kind == "box"
            assert collision.origin.rpy == (0.0, 0.0, 0.0)
            lo, hi = _mesh(doc, visual).bounds
            where = f"{link.name}/{visual.name}"
            np.testing.assert_allclose(collision.geometry.size, hi - lo, atol=FIT_TOLERANCE_M, err_msg=where)
            np.testing.assert_allclose(
                collision.origin.xyz, (lo + hi) / 2, atol=FIT_TOLERANCE_M, err_msg=where
            )


# ---------------------------------------------------------------------------------------------
# Mass properties


def _box_inertia(mass_kg: float, size_m: tuple[float, float, float]) -> np.ndarray:
    a, b, c = size_m
    return mass_kg / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def _cylinder_inertia(mass_kg: float, radius_m: float, length_m: float) -> np.ndarray:
    transverse = mass_kg * (3 * radius_m**2 + length_m**2) / 12.0
    return np.diag([transverse, transverse, mass_kg * radius_m**2 / 2.0])


def _visual_mass_properties(
    model_name: str, doc: Document, visual: Visual
) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and inertia about it of one visual, in the link frame."""
    key = (model_name, visual.name)
    g = visual.geometry
    if g.kind == "mesh":
        mesh = _mesh(doc, visual)
        mesh.density = DENSITY_KG_M3[key]
        return float(mesh.mass), np.array(mesh.center_mass), np.array(mesh.moment_inertia)
    mass = MASS_KG[key]
    if g.kind == "box":
        inertia = _box_inertia(mass, g.size)
    else:
        assert g.kind == "cylinder"
        inertia = _cylinder_inertia(mass, g.radius, g.length)
    X = visual.origin.matrix()
    return mass, X[:3, 3], X[:3, :3] @ inertia @ X[:3, :3].T


def test_inertials_match_the_geometry(model: tuple[str, Document]) -> None:
    name, doc = model
    for link in doc.links:
        parts = [_visual_mass_properties(name, doc, v) for v in link.visuals]
        mass = sum(m for m, _, _ in parts)
        com = sum(m * c for m, c, _ in parts) / mass
        inertia = sum(
            inertia_c + m * ((c - com) @ (c - com) * np.eye(3) - np.outer(c - com, c - com))
            for m, c, inertia_c in parts
        )
        inertial = link.inertial
        assert inertial.origin.rpy == (0.0, 0.0, 0.0)
        assert inertial.mass_kg == pytest.approx(mass, rel=1e-5), link.name
        np.testing.assert_allclose(inertial.origin.xyz, com, atol=2e-6, err_msg=link.name)
        np.testing.assert_allclose(
            inertial.matrix(), inertia, rtol=1e-4, atol=1e-6 * np.trace(inertia), err_msg=link.name
        )


def _centre_of_mass(doc: Document) -> tuple[float, np.ndarray]:
    poses = _link_poses(doc)
    total, moment = 0.0, np.zeros(3)
    for link in doc.links:
        p = poses[link.name] @ np.array([*link.inertial.origin.xyz, 1.0])
        total += link.inertial.mass_kg
        moment += link.inertial.mass_kg * p[:3]
    return total, moment / total


def test_total_masses_are_plausible(model: tuple[str, Document]) -> None:
    name, doc = model
    lo, hi = TOTAL_MASS_RANGE_KG[name]
    assert lo <= _centre_of_mass(doc)[0] <= hi


# ---------------------------------------------------------------------------------------------
# Balance


def _lift_slope(aspect_ratio: float) -> float:
    """Lifting-line slope a0 / (1 + a0 / (π AR)) with a0 = 2π, written as 2π AR / (AR + 2)."""
    return 2.0 * math.pi * aspect_ratio / (aspect_ratio + 2.0)


def _neutral_point_x_m(doc: Document, wing: list[str], tail: list[str]) -> float:
    poses = _link_poses(doc)

    def surface(names: list[str]) -> tuple[float, float, float]:
        elements = [doc.force_element(n) for n in names]
        area = sum(e.area_m2 for e in elements)
        span = sum(e.span_m for e in elements)
        x = sum(e.area_m2 * (poses[e.parent] @ e.origin.matrix())[0, 3] for e in elements) / area
        return area, span**2 / area, x

    s_w, ar_w, x_w = surface(wing)
    s_t, ar_t, x_t = surface(tail)
    a_w = _lift_slope(ar_w)
    tail_lift = _lift_slope(ar_t) * s_t * (1.0 - 2.0 * a_w / (math.pi * ar_w))
    return (a_w * s_w * x_w + tail_lift * x_t) / (a_w * s_w + tail_lift)


def test_centre_of_gravity_is_ahead_of_the_neutral_point(model: tuple[str, Document]) -> None:
    name, doc = model
    _, cg = _centre_of_mass(doc)
    x_np = _neutral_point_x_m(doc, WING_SURFACES[name], TAIL_SURFACES[name])
    chord = doc.force_element(WING_SURFACES[name][0]).chord_m
    margin = (cg[0] - x_np) / chord
    assert 0.05 <= margin <= 0.15, f"{name}: static margin {margin:.3f}"
    assert abs(cg[1]) < 1e-6, "the models are symmetric"


def test_generator_figures_agree_with_the_files(regenerated: tuple[Path, list]) -> None:
    _, aircraft = regenerated
    for a in aircraft:
        doc = Document.load(MODELS[a.name])
        mass, cg = _centre_of_mass(doc)
        assert a.figures.mass_kg == pytest.approx(mass, rel=1e-5)
        np.testing.assert_allclose(a.figures.cg_m, cg, atol=1e-5)
        x_np = _neutral_point_x_m(doc, WING_SURFACES[a.name], TAIL_SURFACES[a.name])
        assert a.figures.np_x_m == pytest.approx(x_np, abs=1e-6)


def test_lift_slope_matches_lifting_line_theory() -> None:
    """2π/(1 + 2/AR) is a0/(1 + a0/(π AR)) for a0 = 2π; AR 6 gives the textbook 4.71 per rad."""
    assert _lift_slope(6.0) == pytest.approx(4.712, abs=1e-3)
    generator = _load_generator()
    assert generator.lift_slope_per_rad(6.0) == pytest.approx(_lift_slope(6.0))


# ---------------------------------------------------------------------------------------------
# Force elements


def test_wings_match_their_meshes(model: tuple[str, Document]) -> None:
    """Chord and span are the mesh's; the origin is the quarter chord at mid-span, no rotation."""
    _, doc = model
    assert doc.wings
    for wing in doc.wings:
        assert wing.origin.rpy == (0.0, 0.0, 0.0), wing.name
        link = doc.link(wing.parent)
        visual = next(v for v in link.visuals if v.name == MESH_OF_WING[wing.name])
        X_WL = np.linalg.inv(wing.origin.matrix())
        v = _mesh(doc, visual).apply_transform(X_WL).vertices
        lo, hi = v.min(axis=0), v.max(axis=0)
        assert hi[0] - lo[0] == pytest.approx(wing.chord_m, abs=1e-3), wing.name
        assert hi[1] - lo[1] == pytest.approx(wing.span_m, abs=1e-3), wing.name
        assert hi[0] == pytest.approx(0.25 * wing.chord_m, abs=1e-3), f"{wing.name}: LE"
        assert (hi[1] + lo[1]) / 2 == pytest.approx(0.0, abs=1e-3), f"{wing.name}: mid-span"
        leading_edge = v[np.argmax(v[:, 0])]
        assert leading_edge[2] == pytest.approx(0.0, abs=1e-3), f"{wing.name}: chord line"


def _section(doc: Document, profile: str) -> np.ndarray | None:
    """Unit-chord coordinates the mesh should be lofted from, or None for a flat plate."""
    if profile.endswith(".dat"):
        return read_dat(doc.resolve(profile))
    if profile.upper().startswith("NACA"):
        return naca_coordinates(profile[4:])
    return None


def test_meshes_use_the_profile_sections(model: tuple[str, Document]) -> None:
    _, doc = model
    for wing in doc.wings:
        xy = _section(doc, wing.profile)
        link = doc.link(wing.parent)
        visual = next(v for v in link.visuals if v.name == MESH_OF_WING[wing.name])
        mesh = _mesh(doc, visual).apply_transform(np.linalg.inv(wing.origin.matrix()))
        if xy is None:  # flat plate: a thin plate, at most 5 % thick
            assert np.ptp(mesh.vertices[:, 2]) <= 0.05 * wing.chord_m, wing.name
            continue
        assert np.ptp(mesh.vertices[:, 2]) == pytest.approx(np.ptp(xy[:, 1]) * wing.chord_m, abs=1e-4), (
            wing.name
        )
        area_m2 = mesh.volume / wing.span_m
        section_area = 0.5 * abs(
            np.dot(xy[:, 0], np.roll(xy[:, 1], 1)) - np.dot(xy[:, 1], np.roll(xy[:, 0], 1))
        )
        assert area_m2 == pytest.approx(section_area * wing.chord_m**2, rel=1e-3), wing.name


def test_dat_profile_is_naca_0010_in_selig_order() -> None:
    xy = read_dat(SAMPLES / "plane" / "naca0010.dat")
    np.testing.assert_allclose(xy, naca_coordinates("0010"), atol=1e-6)
    assert xy[0, 0] == pytest.approx(1.0) and xy[0, 1] > 0.0 > xy[-1, 1]


def test_surface_frames_follow_drake() -> None:
    """Control joints pitch about y; the rudder joint stands its link up (y up), like Plane.URDF."""
    doc = Document.load(MODELS["plane"])
    poses = _link_poses(doc)
    for joint in doc.joints:
        assert joint.type == "revolute" and joint.axis == (0.0, 1.0, 0.0)
        assert joint.lower < 0.0 < joint.upper
    assert doc.joint("rudder_joint").origin.rpy == (1.5708, 0.0, 0.0)
    rudder_y = (poses["rudder"] @ doc.force_element("rudder_force").origin.matrix())[:3, 1]
    np.testing.assert_allclose(rudder_y, (0.0, 0.0, 1.0), atol=1e-4)
    left = poses["left_wing"] @ doc.force_element("left_wing_force").origin.matrix()
    assert left[1, 3] > 0.0 and doc.link("left_wing").inertial.origin.xyz[1] > 0.0


def test_every_joint_is_driven_and_the_plane_has_thrust(model: tuple[str, Document]) -> None:
    name, doc = model
    driven = {j for t in doc.transmissions for j in t.joints}
    assert driven == {j.name for j in doc.joints}
    assert all(t.type == "SimpleTransmission" for t in doc.transmissions)
    if name == "plane":
        (thrust,) = doc.thrusters
        assert thrust.kind == "thrust" and thrust.lower_limit == 0.0 and thrust.upper_limit > 0
        assert thrust.axis == (1.0, 0.0, 0.0) and thrust.scale_factor > 0.0
        assert {w.profile for w in doc.wings} >= {"NACA2412", "naca0010.dat"}
    else:
        assert {w.profile for w in doc.wings} == {"flat plate"}
    sim = doc.simulation_view()
    assert len(sim.inputs) == len(doc.joints) + len(doc.thrusters)


def _avl_surface(doc: Document, label: str, names: list[str]) -> str:
    """An AVL surface (flat, mirrored) for wing elements lumped into one straight wing."""
    poses = _link_poses(doc)
    first = doc.force_element(names[0])
    X_RW = poses[first.parent] @ first.origin.matrix()
    x_le = -(X_RW[0, 3] + 0.25 * first.chord_m)  # AVL's x points aft
    half_span = sum(doc.force_element(n).span_m for n in names) / 2
    sections = "".join(f"SECTION\n{x_le} {y} {X_RW[2, 3]} {first.chord_m} 0.0\n" for y in (0.0, half_span))
    return f"SURFACE\n{label}\n8 1.0 16 -2.0\nYDUPLICATE\n0.0\n{sections}"


@pytest.mark.avl
def test_avl_finds_the_models_stable(model: tuple[str, Document], tmp_path: Path) -> None:
    """Real AVL on the wing and tail: the CG is ahead of its neutral point, by at least as much
    as the estimate says (the far-field downwash 2a/(πAR) overstates the downwash at the tail)."""
    import optvl  # a core dependency: AVL must really run here
    name, doc = model
    _, cg = _centre_of_mass(doc)
    wings = WING_SURFACES[name]
    area = sum(doc.force_element(n).area_m2 for n in wings)
    span = sum(doc.force_element(n).span_m for n in wings)
    chord = doc.force_element(wings[0]).chord_m
    geometry = (
        f"{name}\n0.0\n0 0 0.0\n{area} {chord} {span}\n{-cg[0]} 0.0 {cg[2]}\n"
        + _avl_surface(doc, "Wing", wings)
        + _avl_surface(doc, "Tail", TAIL_SURFACES[name])
    )
    (tmp_path / "model.avl").write_text(geometry)
    solver = optvl.OVLSolver(geo_file=str(tmp_path / "model.avl"))
    solver.set_variable("alpha", 2.0)
    solver.execute_run()
    x_np_avl = -solver.get_stab_derivs()["neutral point"]
    margin_avl = (cg[0] - x_np_avl) / chord
    margin_estimate = (cg[0] - _neutral_point_x_m(doc, wings, TAIL_SURFACES[name])) / chord
    assert margin_estimate - 0.01 <= margin_avl <= 0.30, f"{name}: AVL margin {margin_avl:.3f}"
