"""Signs and formulas of the per-element forces (aero-model.md §4), pure numpy, no DART."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wingstudio.dynamics.forces import (
    UniformTable,
    control_surface_pose,
    propellor_wrench,
    thrust_force,
    wing_load,
)
from wingstudio.model.views import rpy_matrix


def linear_table(cl_per_rad: float = 0.5, cd0: float = 0.02, cm: float = 0.0):
    """cL = a·α, cD = cd0 + α², cM constant: simple enough to check by hand."""
    def table(alpha):
        a = np.asarray(alpha, float)
        return cl_per_rad * a, cd0 + a**2, cm + 0 * a
    return table


def test_air_from_below_gives_upward_lift() -> None:
    # level wing moving forward and down: the air comes from below, α > 0
    load = wing_load(np.eye(3), np.array([10.0, 0.0, -1.0]), linear_table(cd0=0.0))
    assert load.alpha_rad == pytest.approx(math.atan2(1.0, 10.0))
    lift_dir = np.cross([10.0, 0.0, -1.0], [0, 1, 0]) / math.hypot(10, 1)
    assert lift_dir[2] > 0 and load.force_F @ lift_dir > 0
    assert load.force_F[2] > 0


def test_lift_is_perpendicular_and_drag_opposes_the_motion() -> None:
    v = np.array([8.0, 0.0, 2.0])
    lift_only = wing_load(np.eye(3), v, lambda a: (0.3 + 0 * a, 0 * a, 0 * a))
    assert lift_only.force_F @ v == pytest.approx(0.0, abs=1e-12)
    drag_only = wing_load(np.eye(3), v, lambda a: (0 * a, 0.1 + 0 * a, 0 * a))
    np.testing.assert_allclose(drag_only.force_F, -0.1 * np.linalg.norm(v) * v)
    assert drag_only.force_F @ v < 0


def test_magnitudes_scale_with_airspeed_squared() -> None:
    table = linear_table(cm=0.01)
    slow = wing_load(np.eye(3), np.array([5.0, 0.0, -0.5]), table)
    fast = wing_load(np.eye(3), np.array([10.0, 0.0, -1.0]), table)
    np.testing.assert_allclose(fast.force_F, 4 * slow.force_F)
    np.testing.assert_allclose(fast.moment_F, 4 * slow.moment_F)


def test_positive_cm_is_a_nose_up_moment_about_minus_y() -> None:
    load = wing_load(np.eye(3), np.array([10.0, 0.0, 0.0]), linear_table(cm=0.02))
    np.testing.assert_allclose(load.moment_F, [0.0, -0.02 * 100.0, 0.0])


def test_spanwise_flow_is_removed() -> None:
    table = linear_table()
    plain = wing_load(np.eye(3), np.array([10.0, 0.0, -1.0]), table)
    sideslip = wing_load(np.eye(3), np.array([10.0, 7.0, -1.0]), table)
    np.testing.assert_allclose(sideslip.force_F, plain.force_F)
    assert sideslip.airspeed_mps == pytest.approx(math.hypot(10, 1))


def test_zero_and_pure_spanwise_airspeed_give_zero_force_not_nan() -> None:
    for v in ([0.0, 0.0, 0.0], [0.0, 5.0, 0.0]):
        load = wing_load(np.eye(3), np.array(v), linear_table(cm=0.1))
        assert np.all(load.force_F == 0) and np.all(load.moment_F == 0)
        assert load.airspeed_mps == 0


def test_rotated_wing_is_the_same_load_rotated() -> None:
    R = rpy_matrix((0.3, -0.2, 1.1))
    v_W = np.array([9.0, 1.0, -2.0])
    in_wing = wing_load(np.eye(3), v_W, linear_table(cm=0.05))
    in_world = wing_load(R, R @ v_W, linear_table(cm=0.05))
    np.testing.assert_allclose(in_world.force_F, R @ in_wing.force_F, atol=1e-12)
    np.testing.assert_allclose(in_world.moment_F, R @ in_wing.moment_F, atol=1e-12)
    assert in_world.alpha_rad == pytest.approx(float(in_wing.alpha_rad))


def test_vectorised_over_wings() -> None:
    R = np.stack([np.eye(3), rpy_matrix((0, 0.1, 0))])
    v = np.array([[10.0, 0, -1], [10.0, 0, 0]])
    load = wing_load(R, v, linear_table())
    assert load.force_F.shape == (2, 3) and load.alpha_rad.shape == (2,)
    # nose pitched down by 0.1 rad (rotation about +y) in level flight: the air comes from above
    assert load.alpha_rad[1] == pytest.approx(-0.1)


def test_uniform_table_interpolates_and_wraps() -> None:
    table = UniformTable.from_function(lambda a: (np.sin(a), np.cos(a) ** 2, a * 0 + 1))
    alpha = np.linspace(-math.pi, math.pi, 1001)
    cL, cD, cM = table(alpha)
    np.testing.assert_allclose(cL, np.sin(alpha), atol=1e-6)
    np.testing.assert_allclose(cD, np.cos(alpha) ** 2, atol=1e-6)
    np.testing.assert_allclose(cM, 1.0)
    np.testing.assert_allclose(table(alpha + 2 * math.pi)[0], np.sin(alpha), atol=1e-6)


def test_uniform_table_refuses_non_finite_values() -> None:
    with pytest.raises(ValueError, match="not finite"):
        UniformTable.from_function(lambda a: (np.where(a > 1.0, np.inf, a), a, a))


def test_thrust_is_along_its_axis_and_clamped() -> None:
    axis = np.array([0.0, 0.6, 0.8])
    np.testing.assert_allclose(thrust_force(axis, 2.0, 3.0, 0.0, 10.0), 6.0 * axis)
    np.testing.assert_allclose(thrust_force(axis, 2.0, 30.0, 0.0, 10.0), 20.0 * axis)
    np.testing.assert_allclose(thrust_force(axis, 2.0, -5.0, 0.0, 10.0), 0.0 * axis)


def test_propellor_adds_a_moment_about_its_axis() -> None:
    f, m = propellor_wrench(np.array([1.0, 0, 0]), 2.0, 0.1, 5.0, 0.0, 4.0)
    np.testing.assert_allclose(f, [8.0, 0, 0])
    np.testing.assert_allclose(m, [0.4, 0, 0])


def test_positive_deflection_raises_the_trailing_edge_and_cuts_the_panel_alpha() -> None:
    X = control_surface_pose(chord_m=0.2, control_surface_chord_m=0.05, deflection_rad=0.3)
    R, p = X[:3, :3], X[:3, 3]
    hinge = np.array([-0.15, 0.0, 0.0])
    trailing_edge = hinge + R @ np.array([-0.05, 0.0, 0.0])
    assert trailing_edge[2] > 0                     # the trailing edge went up
    np.testing.assert_allclose(p, hinge + R @ np.array([-0.0125, 0.0, 0.0]))
    panel = wing_load(R, np.array([10.0, 0.0, 0.0]), linear_table())
    assert panel.alpha_rad == pytest.approx(-0.3)   # in level flight the panel now sees α < 0
    assert panel.force_F[2] < 0                     # so it pushes down: the tail goes down
