"""Hand-built simulation views and analytic coefficient tables for the dynamics tests.

The models mirror Drake's GliderBalanced.urdf (read by eye from the file) so the dynamics tests do
not depend on the model layer's reader; tests of whole files use ``Document.simulation_view()``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from wingstudio.model.sim import InputChannel, SimBody, SimJoint, SimModel, SimThruster, SimWing
from wingstudio.model.views import Geometry, Origin, Propellor, Thrust, Wing

RHO = 1.204


def flat_plate(area_m2: float):
    """Drake's flat plate (C_L = 2 sin α cos α, C_D = 2 sin² α, C_M = 0), dimensional."""
    q = 0.5 * RHO * area_m2

    def table(alpha: np.ndarray):
        a = np.asarray(alpha, float)
        return q * 2 * np.sin(a) * np.cos(a), q * 2 * np.sin(a) ** 2, 0.0 * a

    return table


def reference_wing_loads(sim, tables) -> dict:
    """Every wing's load from the pure force function ``wing_load`` at the simulation's state:
    ``{name: (WingLoad in world, v_WoW the wing origin's velocity, X_WW the wing's pose)}``."""
    from wingstudio.dynamics.forces import wing_load

    X = sim.poses()
    vel = sim.velocities()
    out = {}
    for w in sim.model.wings:
        X_WW = X[w.body] @ w.X_BW
        w_W, v_W = vel[w.body]
        v_WoW = v_W + np.cross(w_W, X_WW[:3, 3] - X[w.body][:3, 3])
        out[w.element.name] = (wing_load(X_WW[:3, :3], v_WoW, tables[w.element.name]), v_WoW, X_WW)
    return out


def pose(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    return Origin(tuple(xyz), tuple(rpy)).matrix()


def wing(name: str, parent: str, xyz, chord: float, span: float, rpy=(0.0, 0.0, 0.0),
         kind: str = "wing", cs_chord: float | None = None) -> Wing:
    return Wing(name=name, parent=parent, origin=Origin(tuple(xyz), tuple(rpy)),
                profile="flat plate", chord_m=chord, span_m=span, stall_angle_deg=181.0,
                nominal_speed_mps=7.0, kind=kind, control_surface_chord_m=cs_chord,
                control_surface_min_deflection_rad=-0.5 if cs_chord else None,
                control_surface_max_deflection_rad=0.5 if cs_chord else None)


def glider(elevator_joint: bool = True, thrust: bool = False) -> SimModel:
    """GliderBalanced: fuselage 0.08 kg with a main wing at its origin, a 1e-5 kg elevator hinged
    0.27 m behind on +y, carrying a flat-plate tail 0.022 m behind the hinge."""
    fus = SimBody("fuselage", 0.08, np.zeros(3), np.diag([0.1, 0.0015, 0.1]),
                  collisions=[(pose(), Geometry.box((0.3, 0.1, 0.03)))])
    I_e = np.array([[7.8055e-06, -3.0658e-08, 1.5816e-08], [-3.0658e-08, 8.2729e-07, -9.091e-09],
                    [1.5816e-08, -9.091e-09, 8.6162e-06]])
    elev = SimBody("Elevator", 1e-5, np.array([-0.022, 0, 0]), I_e,
                   collisions=[(pose(), Geometry.box((0.08, 0.1, 0.01)))])
    main = wing("Wing_force", "fuselage", (0, 0, 0), 0.177, 0.5)
    tail = wing("Elevator_force", "Elevator", (-0.022, 0, 0), 0.07, 0.21)
    wings = [SimWing(main, "fuselage", pose())]
    inputs: list[InputChannel] = []
    thrusters: list[SimThruster] = []
    if elevator_joint:
        bodies = [fus, elev]
        joints = [SimJoint("ElevatorHinge", "revolute", "fuselage", "Elevator", pose((-0.27, 0, 0)),
                           np.array([0.0, 1.0, 0.0]), -0.6, 0.6, 100.0, math.inf, True)]
        wings.append(SimWing(tail, "Elevator", pose((-0.022, 0, 0))))
        inputs.append(InputChannel("ElevatorHinge", "joint", "ElevatorHinge", -0.6, 0.6))
    else:  # the elevator fixed to the fuselage, as a fixed-joint merge would leave it
        bodies = [fus]
        joints = []
        wings.append(SimWing(tail, "fuselage", pose((-0.292, 0, 0))))
    if thrust:
        t = Thrust("Prop", "fuselage", Origin((0.1, 0, 0)), (1.0, 0, 0), 0.01, 0.0, 100.0)
        thrusters.append(SimThruster(t, "fuselage", pose((0.1, 0, 0)), np.array([1.0, 0, 0])))
        inputs.append(InputChannel("Prop", "thrust", "Prop", 0.0, 100.0))
    return SimModel("Glider", "fuselage", bodies, joints, wings, thrusters, inputs, Path("."))


def glider_tables() -> dict:
    return {"Wing_force": flat_plate(0.177 * 0.5), "Elevator_force": flat_plate(0.07 * 0.21)}


def block(mass_kg: float = 1.0) -> SimModel:
    """One rigid 1 kg block with nothing on it."""
    body = SimBody("block", mass_kg, np.zeros(3), np.diag([0.01, 0.02, 0.03]),
                   collisions=[(pose(), Geometry.box((0.2, 0.2, 0.2)))])
    return SimModel("block", "block", [body], [], [], [], [], Path("."))


def test_glider_tables_are_drake_flat_plates() -> None:
    cL, cD, cM = flat_plate(1.0)(np.radians([0.0, 45.0, 90.0]))
    np.testing.assert_allclose(cL, [0.0, 0.5 * RHO, 0.0], atol=1e-12)
    np.testing.assert_allclose(cD, [0.0, 0.5 * RHO, RHO], atol=1e-12)
    np.testing.assert_allclose(cM, 0.0)


def winged_block(wing_xyz=(0.0, 0.0, 0.0), kind: str = "wing", thrust_axis=None) -> SimModel:
    """The 1 kg block with one wing ``W`` (chord 0.2 m, span 1 m) and optionally a thruster ``T``
    at its origin (scale 1 N per unit input, input 0–10)."""
    model = block()
    cs = 0.05 if kind == "wing_with_control_surface" else None
    w = wing("W", "block", wing_xyz, 0.2, 1.0, kind=kind, cs_chord=cs)
    model.wings.append(SimWing(w, "block", pose(wing_xyz)))
    if cs:
        model.inputs.append(InputChannel("W", "control_surface", "W", -0.5, 0.5))
    if thrust_axis is not None:
        t = Thrust("T", "block", Origin(), tuple(thrust_axis), 1.0, 0.0, 10.0)
        model.thrusters.append(SimThruster(t, "block", pose(), np.asarray(thrust_axis, float)))
        model.inputs.append(InputChannel("T", "thrust", "T", 0.0, 10.0))
    return model


def propellor_block() -> SimModel:
    """The 1 kg block with a propellor ``P`` 0.1 m ahead of its origin along +x (thrust 2 N and
    moment 0.1 N·m per unit input, input 0–5) and no wing."""
    model = block()
    p = Propellor("P", "block", Origin((0.1, 0, 0)), (1.0, 0, 0), 2.0, 0.1, 0.0, 5.0)
    model.thrusters.append(SimThruster(p, "block", pose((0.1, 0, 0)), np.array([1.0, 0, 0])))
    model.inputs.append(InputChannel("P", "propellor", "P", 0.0, 5.0))
    return model
