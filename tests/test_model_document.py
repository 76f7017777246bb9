"""The aircraft document: views, lossless export, edits, saving, parameters."""

from __future__ import annotations

import difflib
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import DRAKE_MODELS, GLIDER_URDF, PLANE_URDF, SAMPLE_GLIDER, SAMPLE_PLANE, SAMPLES

from wingstudio.model import Document, Geometry, ModelError, Origin, Thrust, Wing, rpy_matrix
from wingstudio.model.views import matrix_rpy

ALL_MODELS = DRAKE_MODELS + sorted(SAMPLES.glob("*/*.urdf"))


def _diff(a: str, b: str) -> list[str]:
    return [
        ln
        for ln in difflib.unified_diff(a.splitlines(), b.splitlines(), lineterm="", n=0)
        if ln[:1] in "+-" and not ln.startswith(("+++", "---"))
    ]


def test_sample_models_exist() -> None:
    assert SAMPLE_GLIDER.is_file() and SAMPLE_PLANE.is_file()


@pytest.mark.parametrize("path", ALL_MODELS, ids=lambda p: p.name)
def test_unedited_export_is_byte_identical(path: Path, tmp_path: Path) -> None:
    doc = Document.load(path)
    assert doc.to_bytes() == path.read_bytes()
    out = doc.save(tmp_path / "out.urdf")
    assert out.read_bytes() == path.read_bytes()


def test_plane_views_match_the_file() -> None:
    doc = Document.load(PLANE_URDF)
    assert [lk.name for lk in doc.links] == ["Fuselage", "LeftWing", "RightWing", "Elevator", "Rudder"]
    assert [j.type for j in doc.joints] == ["revolute"] * 4
    assert len(doc.transmissions) == 4 and doc.transmissions[0].joints == ("RightWingJoint",)
    left = doc.force_element("LeftWing_force")
    assert isinstance(left, Wing)
    assert (left.profile, left.chord_m, left.span_m, left.stall_angle_deg, left.nominal_speed_mps) == (
        "ht23.dat",
        0.228,
        0.28,
        10.0,
        10.0,
    )
    assert left.origin == Origin((-0.01, 0.18, 0.0), (0.0, 0.0, 0.0))
    thrust = doc.force_element("Propellers")
    assert isinstance(thrust, Thrust)
    assert (thrust.scale_factor, thrust.lower_limit, thrust.upper_limit, thrust.axis) == (
        0.00223,
        0.0,
        300.0,
        (1.0, 0.0, 0.0),
    )
    fus = doc.link("Fuselage")
    assert fus.inertial is not None and fus.inertial.mass_kg == 0.5476
    assert fus.inertial.inertia[1] == 6.3703e-06
    assert fus.collisions[0].geometry == Geometry.box((0.623, 0.063, 0.191))
    rudder = doc.joint("RudderJoint")
    assert rudder.origin.rpy == (1.5708, 0.0, 0.0) and rudder.lower == -0.65
    warnings = [p for p in doc.problems if p.severity == "warning"]
    assert len(warnings) == 1 and "PlaneFuselage.obj" in warnings[0].message
    assert "link 'Fuselage'" in warnings[0].element
    assert not [p for p in doc.problems if p.severity == "error"]


def test_glider_defaults_and_181_trick() -> None:
    doc = Document.load(GLIDER_URDF)
    wing = doc.force_element("Wing_force")
    assert isinstance(wing, Wing) and wing.stall_angle_deg == 181 and wing.visual_geometry
    assert doc.joint("ElevatorHinge").lower == -math.inf  # a limit with effort only: unbounded


def test_moving_one_wing_changes_only_its_lines() -> None:
    doc = Document.load(PLANE_URDF)
    before = doc.to_string()
    doc.update_force_element("LeftWing_force", origin=Origin((-0.02, 0.19, 0.001)))
    diff = _diff(before, doc.to_string())
    assert diff == [
        '-    \t<origin xyz="-.01 .18 0" rpy="0 0 0"/> ',
        '+    \t<origin xyz="-0.02 0.19 0.001" rpy="0 0 0"/> ',
    ]
    assert Document.from_string(doc.to_string()).force_element("LeftWing_force").origin.xyz == (
        -0.02,
        0.19,
        0.001,
    )


def test_attribute_edit_keeps_the_tag_layout() -> None:
    doc = Document.load(PLANE_URDF)
    before = doc.to_string()
    doc.update_force_element("Elevator_force", chord_m=0.12)
    diff = _diff(before, doc.to_string())
    assert diff == [
        '-    <wing chord="0.10" nominal_speed="10" profile="flat plate" span=".254" stall_angle="12"> ',
        '+    <wing chord="0.12" nominal_speed="10" profile="flat plate" span=".254" stall_angle="12"> ',
    ]


def test_collision_edits_follow_in_views_and_text() -> None:
    doc = Document.load(PLANE_URDF)
    i = doc.add_collision("Elevator", Geometry.box((0.1, 0.2, 0.004)), Origin((0.01, 0, 0), (0, 0.1, 0)))
    assert i == 1 and doc.link("Elevator").collisions[1].geometry.size == (0.1, 0.2, 0.004)
    doc.update_collision("Fuselage", 0, geometry=Geometry("sphere", radius=0.05))
    doc.update_collision("LeftWing", 0, origin=Origin((0, 0.21, 0)))
    doc.remove_collision("Rudder", 0)
    again = Document.from_string(doc.to_string(), base_dir=PLANE_URDF.parent)
    assert again.link("Elevator").collisions[1].origin.rpy == (0, 0.1, 0)
    assert again.link("Fuselage").collisions[0].geometry == Geometry("sphere", radius=0.05)
    assert again.link("LeftWing").collisions[0].origin.xyz == (0, 0.21, 0)
    assert again.link("Rudder").collisions == ()
    assert again.links == doc.links


def test_visual_edits_rewrite_only_that_visual_and_keep_its_material() -> None:
    """``update_visual``: an origin written into a visual that had none (the only added line),
    a geometry changed in place, the material kept; a bad index or a non-finite origin is
    refused naming the link and the visual, the text untouched."""
    text = ("<robot name='r'>\n  <link name='a'>\n    <visual>\n      <geometry>\n"
            "        <box size='0.1 0.2 0.3'/>\n      </geometry>\n"
            "      <material name='m'><color rgba='1 0 0 1'/></material>\n    </visual>\n"
            "  </link>\n</robot>\n")
    doc = Document.from_string(text)
    doc.update_visual("a", 0, origin=Origin((0.01, 0, 0), (0, 0.1, 0)))
    assert [ln for ln in _diff(text, doc.to_string()) if ln.startswith("-")] == []
    assert [ln[0] + ln[1:].strip() for ln in _diff(text, doc.to_string())] == [
        '+<origin xyz="0.01 0 0" rpy="0 0.1 0"/>']
    doc.update_visual("a", 0, geometry=Geometry.box((0.1, 0.2, 0.4)))
    again = Document.from_string(doc.to_string())
    visual = again.link("a").visuals[0]
    assert visual.origin == Origin((0.01, 0.0, 0.0), (0.0, 0.1, 0.0))
    assert visual.geometry.size == (0.1, 0.2, 0.4)
    assert visual.rgba == (1.0, 0.0, 0.0, 1.0) and visual.material == "m"
    before = doc.to_string()
    with pytest.raises(ModelError, match="link 'a' has no visual 1"):
        doc.update_visual("a", 1, origin=Origin())
    with pytest.raises(ModelError, match="link 'a' visual 0: origin must be"):
        doc.update_visual("a", 0, origin=Origin((math.nan, 0, 0)))
    assert doc.to_string() == before


def test_force_element_add_remove_rename_parent_axis() -> None:
    doc = Document.load(PLANE_URDF)
    doc.add_force_element(Wing("Canard", "Fuselage", Origin((0.15, 0, 0.01)), "NACA0009", 0.05, 0.2, 12, 10))
    doc.add_force_element(Thrust("Pusher", "Fuselage", Origin((-0.3, 0, 0)), (-1, 0, 0), 0.5, 0, 10))
    doc.update_force_element("Propellers", axis=(2, 0, 0.0), scale_factor=0.003)
    doc.update_force_element("Rudder_force", parent="Fuselage")
    doc.rename_force_element("Elevator_force", "Tail")
    doc.remove_force_element("RightWing_force")
    again = Document.from_string(doc.to_string(), base_dir=PLANE_URDF.parent)
    assert again.force_elements == doc.force_elements
    names = [f.name for f in again.force_elements]
    assert names == ["LeftWing_force", "Tail", "Rudder_force", "Propellers", "Canard", "Pusher"]
    assert again.force_element("Propellers").axis == (1.0, 0.0, 0.0)
    assert again.force_element("Rudder_force").parent == "Fuselage"
    assert again.force_element("Canard").profile == "NACA0009"
    assert not [p for p in again.problems if p.severity == "error"]


@pytest.mark.parametrize(
    "changes",
    [
        {"chord_m": -0.1},
        {"chord_m": float("nan")},
        {"span_m": 0},
        {"stall_angle_deg": 190},
        {"stall_angle_deg": 0},
        {"profile": "NACA123"},
        {"profile": "banana"},
        {"parent": "Nowhere"},
        {"origin": Origin((float("nan"), 0, 0))},
        {"chord_m": "wide"},
        {"no_such_field": 1},
        {"axis": (0, 0, 0)},
    ],
)
def test_invalid_edits_are_refused_and_leave_the_tree(changes: dict) -> None:
    doc = Document.load(PLANE_URDF)
    before, revision = doc.to_string(), doc.revision
    with pytest.raises(ModelError) as err:
        doc.update_force_element("LeftWing_force", **changes)
    assert "Plane.URDF" in str(err.value) and "LeftWing_force" in str(err.value)
    assert doc.to_string() == before and doc.revision == revision


def test_thrust_limits_order_is_checked() -> None:
    doc = Document.load(PLANE_URDF)
    with pytest.raises(ModelError, match="lower_limit"):
        doc.update_force_element("Propellers", lower_limit=400)
    with pytest.raises(ModelError, match="positive"):
        doc.add_collision("Elevator", Geometry.box((0.1, -0.2, 0.1)))


def test_save_is_atomic_and_keeps_a_backup(drake_copy: Path) -> None:
    original = drake_copy.read_bytes()
    doc = Document.load(drake_copy)
    doc.update_force_element("LeftWing_force", chord_m=0.25)
    doc.save()
    assert drake_copy.with_name("Plane.URDF.bak").read_bytes() == original
    assert Document.load(drake_copy).force_element("LeftWing_force").chord_m == 0.25
    assert not list(drake_copy.parent.glob(".Plane.URDF.*.tmp"))


PARAM_URDF = """<?xml version="1.0"?>
<robot name="p">
  <parameter name="c" value="0.2"/>
  <parameter name="half" value="$c/2"/>
  <link name="body"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <force_element name="w">
    <wing profile="flat plate" chord="$c" span="4*$c" stall_angle="12" nominal_speed="10">
      <parent link="body"/>
      <origin xyz="$half 0 -$half" rpy="0 0 0"/>
    </wing>
  </force_element>
</robot>
"""


def test_param_expressions_are_evaluated_and_kept() -> None:
    doc = Document.from_string(PARAM_URDF)
    w = doc.force_element("w")
    assert (w.chord_m, w.span_m, w.origin.xyz) == (0.2, 0.8, (0.1, 0.0, -0.1))
    doc.update_force_element("w", stall_angle_deg=14)
    text = doc.to_string()
    assert 'chord="$c" span="4*$c"' in text and 'xyz="$half 0 -$half"' in text


def test_rpy_matrix_matches_urdf_convention() -> None:
    # URDF: rotation about fixed x (roll), then fixed y (pitch), then fixed z (yaw)
    def rot(axis: int, a: float) -> np.ndarray:
        c, s = math.cos(a), math.sin(a)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        R = np.eye(3)
        R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
        return R

    rpy = (0.3, -0.4, 1.1)
    expected = rot(2, rpy[2]) @ rot(1, rpy[1]) @ rot(0, rpy[0])
    assert np.allclose(rpy_matrix(rpy), expected)
    assert np.allclose(matrix_rpy(expected), rpy)
    # the positive pitch rotation turns the nose (+x) down (-z)
    assert rpy_matrix((0, 0.1, 0))[2, 0] < 0


def test_unknown_tags_comments_and_namespace_survive_edits() -> None:
    text = PLANE_URDF.read_text()
    doc = Document.load(PLANE_URDF)
    doc.add_collision("Fuselage", Geometry.box((0.1, 0.1, 0.1)))
    out = doc.to_string()
    for keep in (
        'xmlns="http://drake.mit.edu"',
        "<!--FORCE ELEMENTS ADDED MANUALLY AFTER SOLIDWORKS EXPORT-->",
        '<transmission name="RudderTorque" type="SimpleTransmission" >',
        '<!-- <sphere radius = ".01"/> -->',
    ):
        assert keep in text and keep in out
    assert "xmlns" not in out.split("<collision>")[2]


def test_profile_classification() -> None:
    from wingstudio.model import classify_profile

    assert classify_profile("flat plate").kind == "flat_plate"
    assert classify_profile("NACA2412").value == "2412"
    assert classify_profile("naca 23012").value == "23012"
    assert classify_profile("naca0010.dat").kind == "dat"  # a file named after its section
    assert classify_profile("profiles/wing.mat").kind == "mat"
    assert classify_profile("NACA012") is None and classify_profile("NACA001234") is None
    assert classify_profile("banana") is None


def test_inertial_and_joint_edits_change_only_their_lines_and_are_validated() -> None:
    """A link's mass and centre of mass and a joint's origin are edits like the others: a refused
    value names the element and leaves the tree as it was."""
    doc = Document.load(SAMPLE_GLIDER)
    before = doc.to_string()
    doc.update_inertial("fuselage", mass_kg=0.2, origin=Origin((-0.01, 0, 0.00282)))
    doc.update_joint("elevator_joint", Origin((-0.35, 0, 0)))
    lines = before.splitlines()
    inertial = next(i for i, line in enumerate(lines) if "<inertial>" in line)   # the fuselage's
    joint = next(i for i, line in enumerate(lines) if 'joint name="elevator_joint"' in line)
    assert _diff(before, doc.to_string()) == [
        "-" + lines[inertial + 1],
        "-" + lines[inertial + 2],
        '+      <origin xyz="-0.01 0 0.00282" rpy="0 0 0"/>',
        '+      <mass value="0.2"/>',
        "-" + lines[joint + 1],
        '+    <origin xyz="-0.35 0 0" rpy="0 0 0"/>',
    ]
    again = Document.from_string(doc.to_string())
    assert again.link("fuselage").inertial.mass_kg == 0.2
    assert again.joint("elevator_joint").origin.xyz == (-0.35, 0, 0)
    edited = doc.to_string()
    for bad in (lambda: doc.update_inertial("fuselage", mass_kg=-1),
                lambda: doc.update_inertial("fuselage", origin=Origin((math.nan, 0, 0))),
                lambda: doc.update_inertial("nosuch", mass_kg=1),
                lambda: doc.update_joint("nosuch", Origin()),
                lambda: doc.update_joint("elevator_joint", Origin((math.inf, 0, 0)))):
        with pytest.raises(ModelError, match="fuselage|nosuch|elevator_joint"):
            bad()
    assert doc.to_string() == edited


def test_joint_type_axis_and_limits_edits_rewrite_only_their_tags_and_refuse_bad_values() -> None:
    """A joint's type, axis and limits are edits: each rewrites only its tag or attribute (the
    axis as typed), reads back through the reader, and a refused value (zero or non-unit axis,
    lower above upper, a negative effort, infinite limits, a limit on a continuous joint, an
    unknown type) names the joint and leaves the text and the revision as they were."""
    doc = Document.load(SAMPLE_GLIDER)
    before = doc.to_string()
    lines = before.splitlines()
    at = next(i for i, line in enumerate(lines) if 'joint name="elevator_joint"' in line)
    doc.update_joint("elevator_joint", axis=(0.6, 0.8, 0), lower=-0.5, effort=0.75)
    assert _diff(before, doc.to_string()) == [
        "-" + lines[at + 4],
        "-" + lines[at + 5],
        '+    <axis xyz="0.6 0.8 0"/>',
        '+    <limit lower="-0.5" upper="0.8" effort="0.75" velocity="10"/>',
    ]
    again = Document.from_string(doc.to_string()).joint("elevator_joint")
    assert (again.axis, again.lower, again.upper, again.effort, again.velocity) == (
        (0.6, 0.8, 0.0), -0.5, 0.8, 0.75, 10.0)
    assert not [p for p in Document.from_string(doc.to_string()).problems if "axis" in str(p)]
    edited, revision = doc.to_string(), doc.revision
    refused = {
        "zero vector": dict(axis=(0, 0, 0)),
        "unit vector .*0.7071068 0.7071068 0": dict(axis=(1, 1, 0)),
        "lower 0.9 is above upper 0.8": dict(lower=0.9),
        "effort must be ≥ 0": dict(effort=-1),
        "upper must be finite": dict(upper=math.inf),
        "velocity must be a number": dict(velocity="fast"),
        "continuous joint has no lower/upper": dict(type="continuous", upper=1.0),
        "type must be one of": dict(type="ball"),
    }
    for reason, changes in refused.items():
        with pytest.raises(ModelError, match=f"joint 'elevator_joint'.*{reason}"):
            doc.update_joint("elevator_joint", **changes)
    assert doc.to_string() == edited and doc.revision == revision

    doc.update_joint("elevator_joint", type="prismatic", lower=-0.01, upper=0.02)
    assert _diff(edited, doc.to_string()) == [
        "-" + lines[at],
        '+  <joint name="elevator_joint" type="prismatic">',
        '-    <limit lower="-0.5" upper="0.8" effort="0.75" velocity="10"/>',
        '+    <limit lower="-0.01" upper="0.02" effort="0.75" velocity="10"/>',
    ]
    wing = doc.update_joint("wing_mount", type="revolute", axis=(0, 1, 0), lower=-0.1, upper=0.1)
    assert (wing.type, wing.axis, wing.lower, wing.upper) == ("revolute", (0, 1, 0), -0.1, 0.1)
    assert not [p for p in Document.from_string(doc.to_string()).check() if "wing_mount" in str(p)]
