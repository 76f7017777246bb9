"""The simulation's inputs and what they drive: servos, torque drives, control surfaces, thrust.

:class:`Inputs` holds the current input vector (``model.inputs`` order, clamped to each
channel's limits) and applies it: a servoed joint's spring rest position (DART's implicit joint
spring, :class:`ServoConfig`) or a torque drive's joint force, each control-surface panel's pose
and every strip row's deflection in the kernel-array layout, and the thrusters' constant
wrenches; a thruster with a ``<propeller>`` is a :class:`~.powertrain.Rotor` solved every step
at its disc's airspeed. The DART joints come from the simulation's world (``Simulation`` owns
it); this module imports no DART.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wingstudio.constants import RHO_KG_M3
from wingstudio.model.kinematics import cross3, parallel_axis
from wingstudio.model.sim import SimJoint, SimModel

from .elements import Servo, Thruster
from .errors import SimulationError
from .forces import control_surface_pose
from .layout import KernelLayout

if TYPE_CHECKING:
    from .powertrain import Rotor

__all__ = ["InputLike", "Inputs", "ServoConfig"]

InputLike = Sequence[float] | np.ndarray | Mapping[str, float] | None
"""An input: a vector in ``Simulation.input_names`` order, a ``{name: value}`` mapping (missing
names keep their current value), or ``None`` for "unchanged"."""


@dataclass(frozen=True)
class ServoConfig:
    """How actuated joints follow their inputs.

    ``mode="servo"``: the input is the commanded joint position; the joint is pulled to it by an
    implicit spring of ``stiffness`` (N·m/rad, or N/m for a prismatic joint) and damper
    ``damping`` (N·m·s/rad); ``damping=None`` picks critical damping for the child body's inertia
    about the axis. When the joint has a positive finite ``effort``, the spring's pull is capped at
    it. ``per_joint`` overrides ``(stiffness, damping)`` by joint name.

    ``mode="torque"``: the input is the joint torque (N·m), clamped to ±effort when the joint
    has a positive finite effort; the joint's position limits are enforced by DART.
    """

    mode: str = "servo"
    stiffness: float = 50.0
    damping: float | None = None
    per_joint: Mapping[str, tuple[float, float | None]] = field(default_factory=dict)


def _child_axis_inertia(model: SimModel, joint: SimJoint) -> float:
    """The child body's moment of inertia about the joint axis (kg·m²), or its mass (kg) for a
    prismatic joint."""
    body = model.body(joint.child)
    axis = np.asarray(joint.axis_J, float)
    axis = axis / np.linalg.norm(axis)
    if joint.type == "prismatic":
        return float(body.mass_kg)
    I_Jo = parallel_axis(body.I_Bcm_B, body.mass_kg, body.p_BoBcm_B)
    return float(axis @ I_Jo @ axis)


class Inputs:
    """The input vector of one simulation and its actuators.

    Args:
        model: the simulation view (its ``inputs``, joints and thrust elements).
        joints: the moving DART joints by name (``BuiltWorld.joints``).
        layout: the kernel-array layout whose panels, deflections and thrust wrenches the
            inputs set.
        servo: how actuated joints follow their inputs.
        propeller_model: thrust elements with a ``<propeller>`` fly it (else ``scale · u``).
    """

    def __init__(self, model: SimModel, joints: Mapping[str, Any], layout: KernelLayout,
                 servo: ServoConfig, propeller_model: bool) -> None:
        self.model = model
        self.layout = layout
        self.names = [c.name for c in model.inputs]
        self.u = np.zeros(len(model.inputs))
        """The current input, clamped."""
        self.u_list: list[float] = []
        self.increments_per_step = False
        """The control-derivative increments depend on α (a deflection beyond their linear
        range): evaluated before every pass."""
        self._build_rotors(propeller_model)
        self._build_servos(joints, servo)

    # --- construction -------------------------------------------------------------------------

    def _build_rotors(self, propeller_model: bool) -> None:
        """A :class:`~.powertrain.Rotor` for every thruster with a ``<propeller>`` (when
        ``propeller_model``): ``self.rotors`` by element name, ``self.rotor_list`` by thruster
        index. A propeller's disc radius is half its diameter."""
        thrusters = self.layout.thrusters
        self.rotors: dict[str, Rotor] = {}
        self.rotor_list: list[tuple[int, Rotor]] = []
        self.rotor_airspeed: dict[int, float] = {}
        """Each rotor's disc airspeed along its axis in the last pass (m/s), by thruster index."""
        if not propeller_model:
            return
        elements = {t.element.name: t.element for t in self.model.thrusters}
        for k, thruster in enumerate(thrusters):
            element = elements[thruster.name]
            if getattr(element, "propeller", None) is None:
                continue
            from wingstudio.aero.propeller import PropellerDataError

            from .powertrain import rotor_of

            try:
                rotor = rotor_of(element, Path(self.model.base_dir), self.model.allow_outside,
                                 RHO_KG_M3)
            except PropellerDataError as exc:
                raise SimulationError(str(exc)) from exc
            thruster.disc_radius_m = 0.5 * rotor.propeller.diameter_m
            self.rotors[thruster.name] = rotor
            self.rotor_list.append((k, rotor))
        self._rotor_rows: list[tuple[int, Rotor, int, np.ndarray, np.ndarray, int, float, float]] = [
            (k, rotor, thrusters[k].body, np.ascontiguousarray(thrusters[k].X_BE[:3, 3]),
             np.ascontiguousarray(thrusters[k].axis_B), thrusters[k].input_index,
             self._input_limit(thrusters[k], 0), self._input_limit(thrusters[k], 1))
            for k, rotor in self.rotor_list]

    def _input_limit(self, thruster: Thruster, which: int) -> float:
        channel = self.model.inputs[thruster.input_index]
        return float(channel.lower if which == 0 else channel.upper)

    def _build_servos(self, joints: Mapping[str, Any], config: ServoConfig) -> None:
        self.servos: list[Servo] = []
        self.lower = np.array([c.lower for c in self.model.inputs], float)
        self.upper = np.array([c.upper for c in self.model.inputs], float)
        sim_joints = {j.name: j for j in self.model.joints}
        servoed = set()
        for i, c in enumerate(self.model.inputs):
            if c.kind != "joint":
                continue
            j = sim_joints.get(c.target)
            if j is None or c.target not in joints:
                raise SimulationError(f"input '{c.name}' drives joint '{c.target}', which is not a "
                                      "moving joint of the simulation view")
            dj = joints[c.target]
            effort = j.effort if (math.isfinite(j.effort) and j.effort > 0) else math.inf
            if config.mode == "servo":
                kp, kd = config.per_joint.get(c.target, (config.stiffness, config.damping))
                if kd is None:
                    kd = 2.0 * math.sqrt(kp * _child_axis_inertia(self.model, j))
                dj.setSpringStiffness(0, kp)
                dj.setDampingCoefficient(0, kd)
                servoed.add(c.target)
            else:
                kp, kd = 0.0, 0.0
                self.lower[i], self.upper[i] = -effort, effort
            self.servos.append(Servo(c.target, dj, i, dj.getIndexInSkeleton(0), float(kp),
                                     float(kd), effort, float(j.effectiveness)))
        for name, dj in joints.items():
            dj.setLimitEnforcement(name not in servoed and dj.hasPositionLimit(0))
        self._capped_servos = [s for s in self.servos
                               if s.stiffness > 0 and math.isfinite(s.effort)]
        self._cap_active = [True] * len(self._capped_servos)

    # --- the input ----------------------------------------------------------------------------

    def vector(self, u: InputLike) -> np.ndarray:
        """``u`` as a full vector (``None``: the current input; a mapping: the current input with
        the named entries replaced), not yet clamped."""
        if u is None:
            return self.u
        if isinstance(u, Mapping):
            vec = self.u.copy()
            for name, value in u.items():
                if name not in self.names:
                    raise SimulationError(f"no input named '{name}'; the inputs are "
                                          f"{', '.join(self.names) or '(none)'}")
                vec[self.names.index(name)] = float(value)
            return vec
        vec = np.asarray(u, dtype=float).reshape(-1)
        if vec.shape != self.u.shape:
            raise SimulationError(f"input vector has {vec.size} entries; the model takes "
                                  f"{self.u.size}: {', '.join(self.names) or '(none)'}")
        return vec

    def apply(self, u: np.ndarray, time_s: float, force: bool = False) -> bool:
        """Clamp and apply ``u``: servo targets or joint torques, control-surface panel poses,
        thrust. DART keeps joint forces and external forces between steps (``step(False)``), so
        only a change needs work: whether there was one (the loads are then stale)."""
        if np.isnan(u).any():
            bad = [n for n, x in zip(self.names, u, strict=True) if math.isnan(x)]
            raise SimulationError(f"input {', '.join(bad)} is NaN at t = {time_s:.4f} s; "
                                  "check the controller")
        u = np.clip(u, self.lower, self.upper)
        if not force and np.array_equal(u, self.u):
            return False
        self.u = u
        self.u_list = u.tolist()
        self._cap_active = [True] * len(self._capped_servos)
        for servo in self.servos:
            servo.apply(float(u[servo.input_index]))
        layout = self.layout
        deflection = u * layout.deflection_gain
        moved = False
        for wing in layout.wings:
            if wing.panel is not None and wing.panel_input is not None:
                X_ES = control_surface_pose(wing.chord_m, wing.panel.chord_m,
                                            float(deflection[wing.panel_input]))
                wing.panel.X_BE = wing.X_BE @ X_ES
                moved = True
        if moved:
            layout.bank.update_geometry()
        layout.bank.set_deflections(deflection)
        self._set_control_increments()
        self._prepare_constant_wrenches()
        return True

    def _set_control_increments(self) -> None:
        """The control-derivative increments: evaluated here once when no deflection is beyond
        the derivatives' linear range (they do not depend on α there), else by every pass at
        each row's α (``increments_per_step``: the pass's flag ``F_CONTROL_ALPHA``)."""
        from . import kernel as K

        bank = self.layout.bank
        self.increments_per_step = bank.increments_depend_on_alpha()
        self.layout.flags[K.F_CONTROL_ALPHA] = self.layout.flags_given[K.F_CONTROL_ALPHA] = \
            self.increments_per_step
        if bank.has_controls and not self.increments_per_step:
            bank.control_increments(np.zeros(len(bank.body)), self.layout.row_in[:, 4:7])

    def _prepare_constant_wrenches(self) -> None:
        """Thrust per body (``(m_B, f_B)``: moment about the body origin then force, body frame),
        added to the strips' wrenches in every pass."""
        thrust = self.layout.thrust
        thrust[:] = 0.0
        self._thrust_fixed_B: list[tuple[np.ndarray, np.ndarray]] = []
        driven = {k for k, _ in self.rotor_list}
        for k, t in enumerate(self.layout.thrusters):
            f, m = t.load(0.0 if k in driven else float(self.u[t.input_index]))
            p = t.X_BE[:3, 3]
            thrust[t.body, 3:] += f
            thrust[t.body, :3] += cross3(p, f) + m
            self._thrust_fixed_B.append((f, m))
        self._thrust_fixed = thrust.copy()  # the wrenches that do not change with the state

    def cap_servos(self, q: list[float]) -> None:
        """Keep each effort-limited servo's spring stretch within effort/stiffness at the joint
        positions ``q``: the rest position moves only while the joint is farther than that from
        its command."""
        u = self.u_list
        active = self._cap_active
        for k, s in enumerate(self._capped_servos):
            cap = s.effort / s.stiffness
            target = s.gain * u[s.input_index]
            error = target - q[s.dof]
            if error > cap:
                s.joint.setRestPosition(0, q[s.dof] + cap)
                active[k] = True
            elif error < -cap:
                s.joint.setRestPosition(0, q[s.dof] - cap)
                active[k] = True
            elif active[k]:
                s.joint.setRestPosition(0, target)
                active[k] = False

    @property
    def has_capped_servos(self) -> bool:
        """Whether any servo's pull is capped at its joint's effort."""
        return bool(self._capped_servos)

    # --- thrust and rotors --------------------------------------------------------------------

    def update_rotors(self, wind_W_mps: np.ndarray, atmosphere: Any, time_s: float) -> None:
        """Every rotor's operating point at its disc's airspeed along the axis (the kinematics of
        this pass in the layout, the steady wind and the atmosphere at the disc), and its thrust
        and reaction torque into the thrust wrenches (:mod:`.powertrain`, one compiled call a
        rotor)."""
        layout = self.layout
        layout.thrust[:] = self._thrust_fixed
        u = self.u_list
        for k, rotor, b, p_BE, axis_B, i, lower, upper in self._rotor_rows:
            air_W = wind_W_mps
            if atmosphere is not None:
                R_WB = layout.pose[b, :9].reshape(3, 3)
                air_W = air_W + atmosphere.wind_W(time_s, R_WB @ p_BE + layout.pose[b, 9:])
            self.rotor_airspeed[k] = rotor.step_wrench(layout.pose, layout.vel, b, p_BE, axis_B,
                                                       air_W, min(max(u[i], lower), upper),
                                                       layout.thrust)

    @property
    def thrust_B(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Every thruster's ``(f_B, m_B)`` of the last loads: the fixed ones, and each rotor's
        thrust along its axis and reaction torque about it."""
        from .powertrain import O_THRUST, O_TORQUE

        out = list(self._thrust_fixed_B)
        for k, rotor in self.rotor_list:
            axis_B = self.layout.thrusters[k].axis_B
            out[k] = (rotor._out[O_THRUST] * axis_B, -rotor.spin_sign * rotor._out[O_TORQUE] * axis_B)
        return out

    def rotor_slopes(self, step: float = 1e-4) -> dict[int, tuple[float, float]]:
        """Each rotor's thrust and reaction torque per unit throttle (a central difference of the
        rotor solve at the disc airspeed of the last pass)."""
        from .powertrain import O_THRUST, O_TORQUE

        out = {}
        for k, rotor in self.rotor_list:
            t = self.layout.thrusters[k]
            V = self.rotor_airspeed.get(k, 0.0)
            tau = min(max(float(self.u[t.input_index]), 0.0), 1.0)
            ends = [rotor.solve(min(max(tau + d, 0.0), 1.0), V).copy() for d in (step, -step)]
            span = min(tau + step, 1.0) - max(tau - step, 0.0)
            rotor.solve(tau, V)
            d_thrust = float(ends[0][O_THRUST] - ends[1][O_THRUST]) / span
            d_torque = float(ends[0][O_TORQUE] - ends[1][O_TORQUE]) / span
            out[k] = (d_thrust, -rotor.spin_sign * d_torque)
        return out

    def input_matrix(self, bodies: Sequence[Any], n_v: int) -> np.ndarray:
        """The control-affine map ``B(q)`` (n_v × n_u) at the DART ``bodies``' current state and
        the last pass's rotor airspeeds (see ``Simulation.input_matrix``)."""
        B = np.zeros((n_v, len(self.u)))
        slopes = self.rotor_slopes()
        for k, t in enumerate(self.layout.thrusters):
            bn = bodies[t.body]
            J = bn.getWorldJacobian(t.X_BE[:3, 3])
            scales = slopes.get(k)
            if scales is not None:
                t = replace(t, scale_thrust=scales[0], scale_moment=scales[1])
            col = t.input_column(J, bn.getWorldTransform().rotation())
            idx = [bn.getDependentGenCoordIndex(k) for k in range(bn.getNumDependentGenCoords())]
            B[idx, t.input_index] += col
        for servo in self.servos:
            B[:, servo.input_index] += servo.input_column(n_v)
        return B

    def set_state_of_charge(self, name: str, state_of_charge: float) -> None:
        """Set a rotor's battery charge (1 full, 0 empty)."""
        if name not in self.rotors:
            raise SimulationError(f"no rotor named '{name}'; the rotors are "
                                  f"{', '.join(self.rotors) or '(none)'}")
        self.rotors[name].state_of_charge = min(max(float(state_of_charge), 0.0), 1.0)

    def fill_batteries(self) -> None:
        """Every battery full again (a new run)."""
        for _, rotor in self.rotor_list:
            rotor.state_of_charge = 1.0

    def discharge(self, dt_s: float) -> list[str]:
        """Draw each battery's current of the step just taken; the thrusters whose battery
        emptied in it."""
        return [self.layout.thrusters[k].name for k, rotor in self.rotor_list
                if rotor.discharge(dt_s)]
