"""Place on mesh with snapping, in headless Chromium: the wing's origin snapped to an edge midpoint.

The sample glider's wing is a straight, untapered wing: its leading edge is one sharp line from
root to tip, whose midpoint is (the mesh's largest x, the middle of its span, the leading edge's
height), read here from the mesh file's vertices. A click on the upper surface a few millimetres
behind the leading edge, with *edge midpoint* chosen, must write exactly that point (in the wing
link's frame, to the micrometre the placement rounds to) as the wing's origin, in one undo step.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
import trimesh

from wingstudio.model import Document

from .conftest import ROOT, Camera
from .pages import open_studio, scene_geometry, server_doc, show_tab, wait_until

pytestmark = pytest.mark.browser

GLIDER = ROOT / "sample_models" / "glider" / "glider.urdf"
WING = "wing_force"


def test_place_a_wing_origin_on_the_leading_edges_midpoint(
        browser, model_copy, start_server, shot) -> None:
    model = model_copy(GLIDER)
    opened = Document.load(model)
    wing = opened.force_element(WING)
    visual = opened.link(wing.parent).visuals[0]
    assert visual.origin.matrix() == pytest.approx(np.eye(4))
    vertices_L = trimesh.load(model.parent / visual.geometry.filename, force="mesh").vertices
    x_le = float(vertices_L[:, 0].max())
    leading = vertices_L[np.isclose(vertices_L[:, 0], x_le, atol=1e-7)]
    expected_L = np.array([x_le, (vertices_L[:, 1].min() + vertices_L[:, 1].max()) / 2,
                           (leading[:, 2].min() + leading[:, 2].max()) / 2])

    X_WL, _ = scene_geometry(model)
    X = X_WL[wing.parent]
    click_L = np.array([x_le - 0.006, 0.012, vertices_L[:, 2].max()])
    click_W = X[:3, :3] @ click_L + X[:3, 3]
    camera = Camera(position=click_W + [0.01, 0.0, 0.5], look_at=click_W)
    server = start_server(model)
    page = open_studio(browser, server.url + camera.query())
    page.get_by_label("element").click()
    page.get_by_role("option", name=f"force element {WING}", exact=True).click()
    page.get_by_text("Snapping", exact=True).click()
    page.get_by_label("place: snap to").click()
    page.get_by_role("option", name="edge midpoint", exact=True).click()
    show_tab(page, "File")
    page.get_by_label("collisions", exact=True).uncheck()
    show_tab(page, "Edit")
    page.get_by_role("button", name="Place on mesh").click()
    page.get_by_role("button", name="Cancel placing").wait_for(timeout=30_000)
    page.mouse.click(*camera.project(click_W, page))
    placed = wait_until(
        lambda: server_doc(model).force_element(WING).origin
        if server_doc(model).force_element(WING).origin != wing.origin else None,
        30, "the wing's origin to be placed")
    page.get_by_text(re.compile(r"at the edge midpoint of wing\.stl")).wait_for(timeout=30_000)
    shot(page, "snapped-to-the-leading-edge-midpoint")
    np.testing.assert_allclose(placed.xyz, expected_L, atol=1e-6, rtol=0)
    assert placed.rpy == wing.origin.rpy
    page.get_by_role("button", name="Undo").click()
    wait_until(lambda: server_doc(model).to_string() == opened.to_string(), 30,
               "one undo to give the opened model back")
    page.close()
