"""Path resolution, the fixed-joint merge (simulation view) and transplant."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import PLANE_URDF

from wingstudio.cli import main
from wingstudio.model import Document, PathRefused, Wing, resolve_reference

# --- paths -------------------------------------------------------------------------------------


def test_relative_package_and_file_references(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pkg = tmp_path / "my_plane"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "meshes" / "wing.stl").write_text("solid x\nendsolid x\n")
    base = pkg / "urdf"
    # a folder of that name above the model is not yet a package: reading outside is refused
    with pytest.raises(PathRefused, match="outside the model folder"):
        resolve_reference("package://my_plane/meshes/wing.stl", base)
    (pkg / "package.xml").write_text("<package><name>my_plane</name></package>")
    assert resolve_reference("package://my_plane/meshes/wing.stl", base) == (pkg / "meshes" / "wing.stl").resolve()
    # any folder above, named like a package, must not open everything under it
    with pytest.raises(PathRefused):
        resolve_reference(f"package://{tmp_path.name}/other/secret.stl", base)
    # "~" is not the home folder in a URDF
    assert resolve_reference("~/x.dat", base) == (base / "~" / "x.dat").resolve()
    assert (
        resolve_reference("../meshes/wing.stl", base, allow_outside=True)
        == (pkg / "meshes" / "wing.stl").resolve()
    )
    with pytest.raises(PathRefused, match="outside the model folder"):
        resolve_reference("../meshes/wing.stl", base)
    assert resolve_reference(f"file://{pkg}/urdf/x.stl", base) == (base / "x.stl").resolve()
    with pytest.raises(PathRefused):
        resolve_reference("file:///etc/passwd", base)
    other = tmp_path / "elsewhere" / "shared_parts"
    other.mkdir(parents=True)
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "elsewhere"))
    assert (
        resolve_reference("package://shared_parts/a.stl", base, allow_outside=True)
        == (other / "a.stl").resolve()
    )
    with pytest.raises(PathRefused):
        resolve_reference("package://shared_parts/a.stl", base)
    with pytest.raises(ValueError, match="not found"):
        resolve_reference("package://nothing_here/a.stl", base)


# --- the fixed-joint merge ----------------------------------------------------------------------

MERGE_URDF = """<robot name="m">
  <link name="body">
    <inertial><origin xyz="0 0 0"/><mass value="2"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <link name="mount">
    <inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <collision><origin xyz="0.05 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
  <link name="flap">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <joint name="fix" type="fixed"><origin xyz="0.3 0.2 0" rpy="0 0 1.5707963267948966"/>
    <parent link="body"/><child link="mount"/></joint>
  <joint name="hinge" type="revolute"><origin xyz="0 -0.1 0"/><parent link="mount"/><child link="flap"/>
    <axis xyz="0 1 0"/><limit lower="-0.5" upper="0.5" effort="1" velocity="10"/></joint>
  <force_element name="w"><wing profile="flat plate" chord="0.1" span="0.5" stall_angle="12" nominal_speed="8">
    <parent link="mount"/><origin xyz="0.02 0 0"/></wing></force_element>
  <force_element name="t"><thrust scale_factor="2"><parent link="mount"/><origin xyz="0 0 0"/><axis xyz="1 0 0"/>
    </thrust></force_element>
  <transmission name="tr" type="SimpleTransmission"><joint name="hinge"/><actuator name="servo"/></transmission>
</robot>
"""


def test_fixed_joint_merge_re_expresses_elements_in_the_surviving_body() -> None:
    sim = Document.from_string(MERGE_URDF).simulation_view()
    assert [b.name for b in sim.bodies] == ["body", "flap"]
    body = sim.body("body")
    assert body.merged == ["mount"]
    # mount frame: at (0.3, 0.2, 0), yawed +90°: its x axis is the body's y axis
    wing = sim.wings[0]
    assert wing.body == "body"
    assert np.allclose(wing.X_BW[:3, 3], [0.3, 0.2 + 0.02, 0.0])
    assert np.allclose(wing.X_BW[:3, 0], [0, 1, 0])
    assert np.allclose(sim.thrusters[0].axis_B, [0, 1, 0])
    X_BG, geometry = body.collisions[0]
    assert geometry.kind == "box" and np.allclose(X_BG[:3, 3], [0.3, 0.25, 0])
    # mass properties: 2 kg at the origin, 1 kg at (0.3, 0.3, 0); both point masses
    assert body.mass_kg == pytest.approx(3.0)
    com = np.array([0.1, 0.1, 0.0])
    assert np.allclose(body.p_BoBcm_B, com)
    r0, r1 = -com, np.array([0.3, 0.3, 0.0]) - com
    expected = sum(m * (r @ r * np.eye(3) - np.outer(r, r)) for m, r in ((2, r0), (1, r1)))
    assert np.allclose(body.I_Bcm_B, expected)
    # the hinge hangs from the merged body with the composed transform
    hinge = sim.joints[0]
    assert hinge.parent == "body" and hinge.actuated
    assert np.allclose(hinge.X_PJ[:3, 3], [0.3 + 0.1, 0.2, 0.0])
    assert [(c.name, c.kind) for c in sim.inputs] == [("hinge", "joint"), ("t", "thrust")]
    assert (sim.inputs[0].lower, sim.inputs[0].upper) == (-0.5, 0.5)


def test_simulation_view_refuses_a_model_with_errors() -> None:
    from wingstudio.model import ModelError

    doc = Document.from_string(MERGE_URDF.replace('chord="0.1"', 'chord="-1"'))
    with pytest.raises(ModelError, match="chord must be positive"):
        doc.simulation_view()


def test_plane_input_order_is_drakes() -> None:
    sim = Document.load(PLANE_URDF).simulation_view()
    assert [c.name for c in sim.inputs] == [
        "RightWingJoint",
        "LeftWingJoint",
        "ElevatorJoint",
        "RudderJoint",
        "Propellers",
    ]
    assert (sim.inputs[-1].lower, sim.inputs[-1].upper) == (0.0, 300.0)


# --- transplant -----------------------------------------------------------------------------------


def _stripped_copy(tmp_path: Path) -> Path:
    """Plane.URDF as a CAD re-export gives it back: no collisions, no force elements, and the
    elevator joint moved 4 cm."""
    folder = tmp_path / "new"
    shutil.copytree(PLANE_URDF.parent, folder)
    doc = Document.load(folder / "Plane.URDF")
    for fe in doc.force_elements:
        doc.remove_force_element(fe.name)
    for link in doc.links:
        for c in reversed(link.collisions):
            doc.remove_collision(link.name, c.index)
    text = doc.to_string().replace(
        'xyz="-0.44438 0.00052809 -0.017886"', 'xyz="-0.48438 0.00052809 -0.017886"'
    )
    out = folder / "Plane.URDF"
    out.write_text(text)
    return out


def test_transplant_restores_elements_and_reports_the_moved_joint(tmp_path: Path, capsys) -> None:
    new = _stripped_copy(tmp_path)
    stripped_text = new.read_text()
    assert not Document.load(new).force_elements
    out = tmp_path / "new" / "Plane-transplanted.URDF"
    assert main(["transplant", str(PLANE_URDF), str(new), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert new.read_text() == stripped_text  # the input is never edited
    result = Document.load(out)
    original = Document.load(PLANE_URDF)
    assert result.force_elements == original.force_elements
    for a, b in zip(result.links, original.links, strict=True):
        assert a.collisions == b.collisions
    assert "MOVED: joint 'ElevatorJoint' (link 'Elevator') moved 40.0 mm" in printed
    assert printed.count("MOVED") == 1
    assert result.joint("ElevatorJoint").origin.xyz[0] == pytest.approx(-0.48438)
    assert not [p for p in result.problems if p.severity == "error"]


def test_transplant_reports_what_did_not_match(tmp_path: Path) -> None:
    from wingstudio.model import transplant

    new = _stripped_copy(tmp_path)
    text = new.read_text().replace('name="Rudder"', 'name="Fin"').replace('link="Rudder"', 'link="Fin"')
    new_doc = Document.from_string(text, base_dir=new.parent)
    report = transplant(Document.load(PLANE_URDF), new_doc)
    assert report.unmatched_links == ["Rudder"]
    assert report.unmatched_force_elements == ["Rudder_force"]
    assert {w.name for w in new_doc.wings} == {"LeftWing_force", "RightWing_force", "Elevator_force"}
    assert isinstance(new_doc.force_element("LeftWing_force"), Wing)


def test_transplant_refuses_to_overwrite_its_input(tmp_path: Path, capsys) -> None:
    new = _stripped_copy(tmp_path)
    assert main(["transplant", str(PLANE_URDF), str(new), "-o", str(new)]) == 2
    assert "never edits its inputs" in capsys.readouterr().err


# --- info -----------------------------------------------------------------------------------------


def test_info_on_drakes_plane(capsys) -> None:
    assert main(["info", str(PLANE_URDF)]) == 0
    out = capsys.readouterr()
    text = out.out
    assert "links (5)" in text and "joints (4)" in text and "transmissions (4)" in text
    assert "wings (4)" in text and "thrust (1)" in text
    assert text.count("revolute") == 4
    for value in (
        "0.228 m",
        "0.28 m",
        "ht23.dat",
        "0.00223 N/u",
        "[0, 300]",
        "0.5476 kg",
        "(-0.01, 0.18, 0)",
    ):
        assert value in text
    assert "PlaneFuselage.obj" in out.err and "not found" in out.err


def test_export_command_is_lossless(tmp_path: Path) -> None:
    out = tmp_path / "p.urdf"
    shutil.copytree(PLANE_URDF.parent / "meshes", tmp_path / "meshes")
    assert main(["export", str(PLANE_URDF), "-o", str(out)]) == 0
    assert out.read_bytes() == PLANE_URDF.read_bytes()
    assert math.isclose(Document.load(out).force_element("Propellers").scale_factor, 0.00223)
