"""A model from one mesh (``wingstudio.model.from_mesh``, ``wingstudio new --from-mesh``): an
airframe of trimesh boxes of known size in millimetres — a fuselage (with a small screw on it), a
thin wing plate, a thin tailplane plate and a vertical fin plate — against the closed forms: the
boxes' extents, the plates' chord, span and quarter chord, the fin's 90° roll, the masses
(density × volume) and a box's inertia m(b² + c²)/12; the unit detection; bad meshes refused in
one line naming the file; and the model flying 0.5 s in ``aircraft_simulation``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from wingstudio.cli import build_parser, main
from wingstudio.model import Document, ModelError
from wingstudio.model.from_mesh import DENSITY_KG_M3, UNITS_M, model_from_mesh

# (size mm, centre mm) of each box of the airframe, in the mesh's axes (x forward, y left, z up)
FUSELAGE = ((400.0, 40.0, 40.0), (0.0, 0.0, 0.0))
SCREW = ((5.0, 5.0, 5.0), (150.0, 0.0, -22.5))      # touches the fuselage's belly: merged into it
WING = ((150.0, 1000.0, 6.0), (30.0, 0.0, 23.0))
TAIL = ((80.0, 300.0, 3.0), (-250.0, 0.0, 0.0))
FIN = ((100.0, 4.0, 120.0), (-240.0, 0.0, 80.0))
PARTS = {"body": FUSELAGE, "wing": WING, "wing_2": TAIL, "fin": FIN}
DENSITY = 50.0


def airframe(scale: float = 1.0) -> trimesh.Trimesh:
    boxes = []
    for size, centre in (FUSELAGE, SCREW, WING, TAIL, FIN):
        box = trimesh.creation.box(np.array(size) * scale)
        box.apply_translation(np.array(centre) * scale)
        boxes.append(box)
    return trimesh.util.concatenate(boxes)


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory):
    folder = tmp_path_factory.mktemp("from_mesh")
    airframe().export(folder / "airframe.stl")
    result = model_from_mesh(folder / "airframe.stl", folder / "model", density_kg_m3=DENSITY)
    return result, Document.load(result.urdf)


def m(values: tuple[float, ...]) -> np.ndarray:
    return np.array(values) / 1000.0


def X_ML(doc: Document, link: str) -> np.ndarray:
    """The link's pose in the mesh's frame (its fixed joint's origin; the root's is identity)."""
    return np.eye(4) if link == "body" else doc.joint(f"{link}_mount").origin.matrix()


def in_mesh_frame(doc: Document, link: str, p_L: tuple[float, float, float]) -> np.ndarray:
    return (X_ML(doc, link) @ np.array([*p_L, 1.0]))[:3]


def test_links_boxes_and_joints_are_the_parts(made) -> None:
    result, doc = made
    assert result.unit == "mm" and result.unit_assumed and result.merged == 1
    assert [link.name for link in doc.links] == ["body", "wing", "wing_2", "fin"]
    assert doc.problems == []
    for name, (size, centre) in PARTS.items():
        link = doc.link(name)
        assert len(link.visuals) == 1 and (result.urdf.parent / f"meshes/{name}.stl").is_file()
        (box,) = link.collisions
        if name == "body":   # the box takes the screw under the belly in: 2.5 mm deeper
            size, centre = (400.0, 40.0, 45.0), (0.0, 0.0, -2.5)
        else:
            assert doc.joint(f"{name}_mount").type == "fixed"
            np.testing.assert_allclose(X_ML(doc, name)[:3, 3], m(centre), atol=1e-9)
        R_MB = X_ML(doc, name)[:3, :3] @ box.origin.matrix()[:3, :3]
        np.testing.assert_allclose(np.abs(R_MB) @ np.array(box.geometry.size), m(size), atol=1e-9)
        np.testing.assert_allclose(in_mesh_frame(doc, name, box.origin.xyz), m(centre), atol=1e-9)
    assert doc.joint("fin_mount").origin.rpy == (math.pi / 2, 0.0, 0.0)   # as Drake's rudder
    np.testing.assert_allclose(doc.link("fin").collisions[0].geometry.size, m((100, 120, 4)),
                               atol=1e-9)                                # in the fin's own axes


def test_wings_on_the_flat_parts_with_their_chord_span_and_quarter_chord(made) -> None:
    result, doc = made
    assert result.wings == ["wing_force", "wing_2_force"] and result.fins == ["fin_force"]
    for name, ((length, width, _), centre) in (("wing", WING), ("wing_2", TAIL),
                                               ("fin", ((FIN[0][0], FIN[0][2], 0), FIN[1]))):
        wing = doc.force_element(f"{name}_force")
        assert wing.parent == name and wing.profile == "flat plate" and wing.origin.rpy == (0, 0, 0)
        assert wing.chord_m == pytest.approx(length / 1000, abs=1e-9)
        assert wing.span_m == pytest.approx(width / 1000, abs=1e-9)
        leading_edge_x = centre[0] + length / 2
        np.testing.assert_allclose(in_mesh_frame(doc, name, wing.origin.xyz),
                                   m((leading_edge_x - length / 4, 0.0, centre[2])), atol=1e-9)
    R_MW = X_ML(doc, "fin")[:3, :3] @ doc.force_element("fin_force").origin.matrix()[:3, :3]
    np.testing.assert_allclose(R_MW[:, 1], (0.0, 0.0, 1.0), atol=1e-12)  # the fin's span: up
    np.testing.assert_allclose(R_MW[:, 0], (1.0, 0.0, 0.0), atol=1e-12)  # its chord: along x


def test_masses_are_density_times_volume(made) -> None:
    _, doc = made
    for name, (size, _) in PARTS.items():
        volume_m3 = float(np.prod(m(size)))
        if name == "body":
            volume_m3 += float(np.prod(m(SCREW[0])))
        inertial = doc.link(name).inertial
        assert inertial is not None
        assert inertial.mass_kg == pytest.approx(DENSITY * volume_m3, rel=1e-6)
    a, c, b = m(FIN[0])   # a solid box: I_xx = m (b² + c²) / 12 about its centre (fin axes: y up)
    fin = doc.link("fin").inertial
    assert fin is not None
    np.testing.assert_allclose(np.diag(fin.matrix()),
                               fin.mass_kg / 12 * np.array([b*b + c*c, a*a + c*c, a*a + b*b]),
                               rtol=1e-5)
    np.testing.assert_allclose(fin.origin.xyz, (0.0, 0.0, 0.0), atol=1e-9)


def test_units_detected_from_the_size_or_given(tmp_path: Path) -> None:
    airframe(scale=0.001).export(tmp_path / "metres.stl")
    in_m = model_from_mesh(tmp_path / "metres.stl", tmp_path / "a")
    assert (in_m.unit, in_m.unit_assumed) == ("m", True)
    assert "at most 5" in in_m.lines()[1]
    wing = Document.load(in_m.urdf).force_element("wing_force")
    assert wing.span_m == pytest.approx(1.0, abs=1e-9)
    airframe().export(tmp_path / "mm.stl")
    given = model_from_mesh(tmp_path / "mm.stl", tmp_path / "b", units="mm", name="my plane!")
    assert (given.unit, given.unit_assumed, given.urdf.name) == ("mm", False, "my_plane.urdf")
    assert Document.load(given.urdf).force_element("wing_force").span_m == pytest.approx(1.0)
    assert set(build_parser().parse_args(["new", "x", "--from-mesh", "y.stl"]).__dict__) >= {
        "units", "density", "name"}
    for unit in UNITS_M:
        assert build_parser().parse_args(["new", "x", "--from-mesh", "y", "--units", unit]).units


def open_box() -> trimesh.Trimesh:
    box = trimesh.creation.box((100.0, 20.0, 20.0))
    return trimesh.Trimesh(box.vertices, box.faces[:-1], process=False)   # one face missing


@pytest.mark.parametrize("case", ["text", "empty", "suffix", "open"])
def test_bad_meshes_are_one_line_errors_naming_the_file(case: str, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture) -> None:
    path = tmp_path / ("part.txt" if case == "suffix" else "part.stl")
    if case == "open":
        open_box().export(path)
    else:
        path.write_bytes(b"" if case == "empty" else b"not a mesh at all\n")
    expected = {"text": "holds no triangles", "empty": "holds no triangles",
                "suffix": "not a mesh file", "open": "not a closed solid"}[case]
    with pytest.raises(ModelError, match=expected) as refused:
        model_from_mesh(path, tmp_path / "out")
    assert str(path) in str(refused.value) and "\n" not in str(refused.value)
    assert not (tmp_path / "out").exists()       # nothing half-made left behind
    assert main(["new", "--from-mesh", str(path), str(tmp_path / "out2")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and expected in err and "Traceback" not in err


def test_an_existing_folder_is_not_overwritten(made, capsys: pytest.CaptureFixture) -> None:
    result, _ = made
    before = result.urdf.read_bytes()
    mesh = result.urdf.parent.parent / "airframe.stl"
    assert main(["new", "--from-mesh", str(mesh), str(result.urdf.parent)]) == 2
    assert "not an empty folder" in capsys.readouterr().err
    assert result.urdf.read_bytes() == before


def test_the_cli_prints_what_it_made_and_the_density_default(tmp_path: Path,
                                                            capsys: pytest.CaptureFixture) -> None:
    airframe().export(tmp_path / "a.stl")
    assert main(["new", "--from-mesh", str(tmp_path / "a.stl"), str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "units: mm (assumed" in out and "wing_force, wing_2_force" in out and "fin_force" in out
    body = Document.load(tmp_path / "out" / "a.urdf").link("wing").inertial
    assert body is not None
    assert body.mass_kg == pytest.approx(DENSITY_KG_M3 * float(np.prod(m(WING[0]))), rel=1e-6)
    with pytest.raises(SystemExit):
        main(["new", "--help"])
    assert f"default {DENSITY_KG_M3:g}" in capsys.readouterr().out


def test_the_model_flies_half_a_second(made) -> None:
    """The whole model in aircraft_simulation (AVL on its three surfaces): its mass is the
    closed-form total, and 0.5 s from 10 m/s level carries it about 5 m forward."""
    from wingstudio.flight import aircraft_simulation, mass_properties

    _, doc = made
    volume_m3 = sum(float(np.prod(m(size))) for size, _ in (FUSELAGE, SCREW, WING, TAIL, FIN))
    assert mass_properties(doc).mass_kg == pytest.approx(DENSITY * volume_m3, rel=1e-6)
    sim = aircraft_simulation(doc)
    sim.reset(sim.initial_state(speed_mps=10.0))
    x0 = sim.root_pose()[:3, 3].copy()
    sim.run(0.5)
    assert sim.time_s == pytest.approx(0.5)
    assert np.all(np.isfinite(sim.state.vector()))
    assert sim.root_pose()[0, 3] - x0[0] == pytest.approx(5.0, rel=0.2)


def test_a_tapered_flying_wing_gets_its_mean_chord_and_root_quarter_chord(tmp_path: Path) -> None:
    """A lone tapered plate (a flying wing: every part flat, so it is the root): root chord
    200 mm at y = 0, tip chord 100 mm at y = ±500 mm, straight leading edge at x = 100 mm, 6 mm
    thick. Mean chord = area / span = (200 + 100) / 2 = 150 mm; the mid-span section is the root,
    so the quarter chord is at x = 100 − 200/4 = 50 mm."""
    planform = [(100, -500), (100, 500), (0, 500), (-100, 0), (0, -500)]
    plate = trimesh.convex.convex_hull([(x, y, z) for x, y in planform for z in (-3.0, 3.0)])
    plate.export(tmp_path / "flying_wing.stl")
    made = model_from_mesh(tmp_path / "flying_wing.stl", tmp_path / "out")
    doc = Document.load(made.urdf)
    assert [link.name for link in doc.links] == ["body"] and made.wings == ["body_force"]
    wing = doc.force_element("body_force")
    assert wing.chord_m == pytest.approx(0.15, abs=1e-9)
    assert wing.span_m == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(wing.origin.xyz, (0.05, 0.0, 0.0), atol=1e-9)
    inertial = doc.link("body").inertial
    assert inertial is not None
    assert inertial.mass_kg == pytest.approx(DENSITY_KG_M3 * 0.15 * 0.006, rel=1e-6)


def test_parts_far_apart_are_each_a_link(tmp_path: Path) -> None:
    """Two 10 mm cubes a metre apart: each is small against the whole, neither against the
    largest part, so both are links (and the cube's mass is ρ a³)."""
    cubes = [trimesh.creation.box((10.0, 10.0, 10.0)) for _ in range(2)]
    cubes[1].apply_translation((-1000.0, 0.0, 0.0))
    trimesh.util.concatenate(cubes).export(tmp_path / "two.stl")
    made = model_from_mesh(tmp_path / "two.stl", tmp_path / "out", density_kg_m3=DENSITY)
    doc = Document.load(made.urdf)
    assert made.links == ["body", "part"] and made.merged == 0 and made.wings == []
    for link in doc.links:
        assert link.inertial is not None
        assert link.inertial.mass_kg == pytest.approx(DENSITY * 0.01**3, rel=1e-6)
