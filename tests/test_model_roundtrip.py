"""Round trip of random edit sequences: load → edit → export → load gives the same views."""

from __future__ import annotations

from conftest import GLIDER_URDF, PLANE_URDF
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wingstudio.model import Document, Geometry, ModelError, Origin, Wing

coord = st.floats(-2, 2, allow_nan=False, allow_infinity=False)
positive = st.floats(0.001, 3, allow_nan=False)
xyz = st.tuples(coord, coord, coord)
angle = st.floats(-3.1, 3.1, allow_nan=False)
name = st.text("abcdefgh_", min_size=1, max_size=8)

edit = st.one_of(
    st.tuples(st.just("move"), st.integers(0, 9), xyz),
    st.tuples(st.just("chord"), st.integers(0, 9), positive),
    st.tuples(st.just("stall"), st.integers(0, 9), st.floats(0.5, 181)),
    st.tuples(
        st.just("profile"), st.integers(0, 9), st.sampled_from(["flat plate", "NACA2412", "NACA23012"])
    ),
    st.tuples(st.just("rename"), st.integers(0, 9), name),
    st.tuples(st.just("add_wing"), name, xyz),
    st.tuples(st.just("remove_fe"), st.integers(0, 9)),
    st.tuples(st.just("add_box"), st.integers(0, 9), st.tuples(positive, positive, positive), xyz),
    st.tuples(st.just("move_box"), st.integers(0, 9), xyz, st.tuples(angle, angle, angle)),
    st.tuples(st.just("remove_box"), st.integers(0, 9)),
)


def apply(doc: Document, op: tuple) -> None:
    fes = doc.force_elements
    links = doc.links
    kind = op[0]
    try:
        if kind in ("move", "chord", "stall", "profile", "rename") and fes:
            fe = fes[op[1] % len(fes)]
            if kind == "move":
                doc.update_force_element(fe.name, origin=Origin(op[2]))
            elif kind == "rename":
                doc.rename_force_element(fe.name, op[2])
            elif isinstance(fe, Wing):
                field = {"chord": "chord_m", "stall": "stall_angle_deg", "profile": "profile"}[kind]
                doc.update_force_element(fe.name, **{field: op[2]})
        elif kind == "add_wing":
            doc.add_force_element(Wing(op[1], links[0].name, Origin(op[2]), "flat plate", 0.1, 0.4, 12, 8))
        elif kind == "remove_fe" and fes:
            doc.remove_force_element(fes[op[1] % len(fes)].name)
        elif kind == "add_box":
            doc.add_collision(links[op[1] % len(links)].name, Geometry.box(op[2]), Origin(op[3]))
        elif kind in ("move_box", "remove_box"):
            with_cols = [lk for lk in links if lk.collisions]
            if with_cols:
                lk = with_cols[op[1] % len(with_cols)]
                if kind == "move_box":
                    doc.update_collision(lk.name, 0, origin=Origin(op[2], op[3]))
                else:
                    doc.remove_collision(lk.name, len(lk.collisions) - 1)
    except ModelError:
        pass  # a refused edit (duplicate name) must leave the tree as it was; checked below


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from([PLANE_URDF, GLIDER_URDF]), st.lists(edit, min_size=1, max_size=12))
def test_random_edit_sequences_round_trip(path, ops) -> None:
    doc = Document.load(path)
    for op in ops:
        before = doc.to_string()
        views = (doc.links, doc.force_elements)
        revision = doc.revision
        apply(doc, op)
        if doc.revision == revision:  # refused or a no-op: nothing changed
            assert doc.to_string() == before and (doc.links, doc.force_elements) == views
    text = doc.to_string()
    again = Document.from_string(text, base_dir=path.parent)
    assert again.links == doc.links
    assert again.joints == doc.joints
    assert again.transmissions == doc.transmissions
    assert again.force_elements == doc.force_elements
    assert again.to_string() == text
    assert not [p for p in again.read_problems() if p.severity == "error"]
