"""The model for other engines: pydrake (SDFormat, ``TabulatedWing``, a Diagram), JSBSim (an aircraft
folder), MuJoCo (MJCF and an ``xfrc_applied`` callback) and Gazebo (LiftDrag plugin blocks).

Beside ``flight``: reads model, aero, dynamics and flight. Every load applied in another engine is
WingStudio's own, for the aircraft its simulator flies (``wingstudio.flight.aircraft_setup``): the
simulator's ``Simulation.element_loads`` (MuJoCo, the JSBSim tables) or
:class:`wingstudio.export.loads.ElementLoads` (Drake, on the simulator's strips; Gazebo's fit, one
point per surface). The engines are optional
extras (``[drake]``, ``[jsbsim]``, ``[mujoco]``), imported only by the module that needs them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .common import ExportError

__all__ = ["ExportError"]


def __getattr__(name: str) -> Any:
    """``ExportError`` loads with its module on first use (``wingstudio --help`` imports no NumPy)."""
    if name == "ExportError":
        from .common import ExportError

        return ExportError
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
