"""The air at the strips: what the simulation writes into the kernel's per-row inputs before a pass.

:class:`Air` fills the kernel-array layout's ``row_in`` (and ``body_in``) from the air's velocity
at every strip and body-drag point (the steady wind, an :class:`~.atmosphere.Atmosphere`'s gusts
and turbulence, each thruster's slipstream, :mod:`.propwash`) and sets the ground-effect
factors from each wing's height. It reads the poses of the layout's last kinematics and, for
the slipstream, the DART bodies it is given (the simulation owns them); it imports no DART.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from wingstudio.constants import RHO_KG_M3
from wingstudio.model.kinematics import transform_point

from .inputs import Inputs
from .layout import KernelLayout

__all__ = ["Air"]


def _frame_with_x(x_W: np.ndarray) -> np.ndarray:
    """A rotation ``R_WE`` whose first column is the unit vector ``x_W``."""
    x = x_W / np.linalg.norm(x_W)
    helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


class Air:
    """The air one simulation flies in, sampled at its strips and body-drag points.

    Args:
        layout: the kernel-array layout (its poses, strip rows and body rows).
        bodies: the DART body nodes in skeleton order (the thrusters' discs move with them).
        inputs: the inputs (each thruster's thrust, for its slipstream).
        wind_W_mps: the constant wind (world, m/s).
        atmosphere: an :class:`~.atmosphere.Atmosphere` or ``None``; adds to the wind.
        propwash: add each thruster's actuator-disc slipstream.
        ground_z_m: the ground's height for the ground effect (m).
    """

    def __init__(self, layout: KernelLayout, bodies: Sequence[Any], inputs: Inputs,
                 wind_W_mps: np.ndarray, atmosphere: Any, propwash: bool,
                 ground_z_m: float) -> None:
        from . import kernel

        self._kernel = kernel
        self.layout = layout
        self._bodies = bodies
        self._inputs = inputs
        self.wind_W_mps = wind_W_mps
        self.atmosphere = atmosphere
        self.propwash = propwash
        self.ground_z_m = ground_z_m
        # an atmosphere that fills a pass's air in one call of its own (a measured wind's
        # compiled field, wingstudio.identify.model.MeasuredWind.fill_air) and its scratch
        self._fill_air = None if propwash else getattr(atmosphere, "fill_air", None)
        n = len(layout.bank.body) + len(layout.body_drags) if self._fill_air is not None else 0
        self._scratch = (np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)))

    def _points_W(self, body: np.ndarray, p_B: np.ndarray) -> np.ndarray:
        """The points ``p_B`` fixed in the bodies ``body``, in world (m), from the kinematics of
        the current pass (the simulation runs them first)."""
        p_W = np.empty((len(body), 3))
        self._kernel.points_W(self.layout.pose, body, p_B, p_W)
        return p_W

    def _strip_points_W(self) -> np.ndarray:
        """Every strip row's centre in world (m)."""
        return self._points_W(self.layout.bank.body, self.layout.bank.p_BS)

    def at_strips(self, time_s: float) -> np.ndarray:
        """Velocity of the air at every strip row (wind, gusts, turbulence, propwash), each in its
        body frame (m/s)."""
        return self._in_body_frames(self.layout.bank.body, self._strip_points_W(), time_s)

    def _at_bodies(self, time_s: float) -> np.ndarray:
        """Velocity of the air at every body-drag point (wind, gusts, turbulence, propwash), each
        in its body frame (m/s), from the kinematics of the current pass."""
        body = self.layout.body_i[:, 0]
        return self._in_body_frames(body, self._points_W(body, self.layout.body_f[:, :3]),
                                    time_s)

    def _in_body_frames(self, body: np.ndarray, p_W: np.ndarray, time_s: float) -> np.ndarray:
        """The air's velocity at the world points ``p_W`` fixed in the bodies ``body`` (wind,
        gusts, turbulence, propwash), each in its body's frame (m/s)."""
        air_W: np.ndarray
        if self.atmosphere is not None:
            air_W = self.atmosphere.wind_W(time_s, p_W) + self.wind_W_mps
        else:
            air_W = np.tile(self.wind_W_mps, (len(p_W), 1))
        if self.propwash:
            air_W += self._slipstream_W(p_W)
        air_B = np.empty_like(air_W)
        self._kernel.in_body_frames(self.layout.pose, body, air_W, air_B)
        return air_B

    def _slipstream_W(self, p_W: np.ndarray) -> np.ndarray:
        """Every thruster's slipstream at the points ``p_W`` (world, m/s): the air inside the
        contracted actuator-disc cylinder moves backwards along the thrust axis."""
        from .propwash import DEFAULT_DISC_RADIUS_M, slipstream_velocity

        out = np.zeros_like(p_W)
        for t, (f_B, _m) in zip(self.layout.thrusters, self._inputs.thrust_B, strict=True):
            bn = self._bodies[t.body]
            X_WB = bn.getWorldTransform().matrix()
            R_WE_x = X_WB[:3, :3] @ t.axis_B
            p_WE = transform_point(X_WB, t.X_BE[:3, 3])
            thrust = float(f_B @ t.axis_B)
            if thrust <= 0:
                continue
            w_W, v_W = bn.getAngularVelocity(), bn.getLinearVelocity()
            v_disc = v_W + np.cross(w_W, p_WE - X_WB[:3, 3]) - self.wind_W_mps
            R_WE = _frame_with_x(R_WE_x)
            p_E = (p_W - p_WE) @ R_WE
            radius = t.disc_radius_m or DEFAULT_DISC_RADIUS_M
            induced = slipstream_velocity(p_E, thrust, float(v_disc @ R_WE_x), radius, RHO_KG_M3)
            out -= np.outer(induced, R_WE_x)
        return out

    def fill(self, time_s: float) -> None:
        """The air at every strip row and body-drag point into the pass's ``row_in`` and
        ``body_in`` (the kinematics of this pass run first)."""
        layout = self.layout
        if self._fill_air is not None:
            self._fill_air(time_s, layout, self.wind_W_mps, *self._scratch)
            return
        layout.row_in[:, :3] = self.at_strips(time_s)
        if layout.body_drags:
            layout.body_in[:] = self._at_bodies(time_s)

    def apply_ground_effect(self) -> None:
        """Per-row lift factor and induced-drag reduction from each wing's height over span, at
        the wing's own aspect ratio. In ground effect the induced drag is ``φ·C_L,g²/(πA)`` at
        the lift there, ``C_L,g = k_L·C_L``, where the table has ``C_L²/(πA)``: the pass
        subtracts ``(1 − φ·k_L²)·C_L²/(πA)`` (its coefficient per row here; the free-air C_L
        with ``1 − φ`` understated the cut by the lift's rise)."""
        from .atmosphere import ground_effect_factors

        bank = self.layout.bank
        p_W = self._strip_points_W()
        lift = np.ones(len(bank.body))
        drag = np.zeros(len(bank.body))
        for k, wing in enumerate(bank.wings):
            lo, hi = bank.ranges[k]
            ref = bank.refs[k]
            height = np.array([p_W[ref, 2] - self.ground_z_m])
            aspect = wing.span_m / wing.chord_m
            f_L, f_D = ground_effect_factors(np.maximum(height, 0.0), wing.span_m,
                                             aspect_ratio=aspect)
            k_L, phi = float(f_L[0]), float(f_D[0])
            qS = 0.5 * RHO_KG_M3 * wing.span_m * wing.chord_m
            lift[lo:hi] = k_L
            weight = np.asarray(wing.weight, float)
            drag[lo:hi] = np.divide(1.0 - phi * k_L * k_L, math.pi * aspect * qS * weight,
                                    out=np.zeros_like(weight), where=weight > 0.0)
        bank.set_ground_effect(lift, drag)
