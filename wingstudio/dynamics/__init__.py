"""Flight dynamics on DART: per-element forces (pure numpy), world builder, simulation, recorder."""

from .forces import UniformTable, WingLoad, control_surface_pose, wing_load
from .recorder import Recorder
from .simulation import (
    DivergenceError,
    ElementLoad,
    ServoConfig,
    Simulation,
    SimulationError,
    State,
)
from .world import BuiltWorld, WorldError, build_world

__all__ = [
    "BuiltWorld",
    "DivergenceError",
    "ElementLoad",
    "Recorder",
    "ServoConfig",
    "Simulation",
    "SimulationError",
    "State",
    "UniformTable",
    "WingLoad",
    "WorldError",
    "build_world",
    "control_surface_pose",
    "wing_load",
]
