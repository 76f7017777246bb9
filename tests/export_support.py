"""Shared set-up of the export tests: a trimmed glide as a 3-D starting state."""

from __future__ import annotations

import math

import numpy as np

from wingstudio.dynamics import Simulation
from wingstudio.flight import aircraft_simulation, trim
from wingstudio.model import Document, Origin, Wing


def trimmed_start(doc: Document, nose_up_rad: float = math.radians(4.0),
                  roll_rad: float = math.radians(3.0)) -> tuple[np.ndarray, np.ndarray, dict, dict]:
    """The planar trim (of the aircraft the simulator flies) at the nominal speed, disturbed (the nose ``nose_up_rad`` above its trim
    pitch, banked by ``roll_rad``) so a flight from it is a real response, as a 3-D start: root
    pose, velocity, inputs and the joints' trimmed positions (so no servo starts with a swing)."""
    point = trim(aircraft_simulation(doc, planar=True))
    sim = Simulation(doc)
    v0 = point.speed_mps * np.array([math.cos(point.gamma_rad), 0.0, math.sin(point.gamma_rad)])
    state = sim.initial_state(v_WB_W_mps=v0,
                              rpy_rad=(roll_rad, -point.pitch_rad - nose_up_rad, 0.0))
    sim.reset(state)
    return sim.root_pose(), v0, point.inputs, point.joint_positions


def glider_with_flap(path) -> Document:
    """The glider at ``path`` with a small flat-plate ``wing_with_control_surface`` named ``flap``
    on its fuselage (a 3 cm control surface, ±0.4 rad): the flap input the exporters must carry."""
    doc = Document.load(path)
    doc.add_force_element(Wing("flap", "fuselage", Origin((0.0, 0.0, 0.026)), "flat plate", 0.05, 0.3,
                               15.0, 7.0, kind="wing_with_control_surface", control_surface_chord_m=0.03,
                               control_surface_min_deflection_rad=-0.4,
                               control_surface_max_deflection_rad=0.4))
    return doc
