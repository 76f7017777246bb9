"""WingStudio's element loads in MuJoCo: a control callback that writes ``xfrc_applied`` each step.

MuJoCo applies ``data.xfrc_applied[b] = (force, torque)`` in world coordinates at body b's centre
of mass (``data.xipos``). The callback puts a WingStudio :class:`~wingstudio.dynamics.Simulation`
of the same model (by default :func:`wingstudio.flight.aircraft_simulation`, the aircraft the
simulator flies: configured tables, spanwise strips and loading, downwash at the tails, control
derivatives) in MuJoCo's current state (root pose and spatial velocity, every joint's position and
rate), reads its element loads (``Simulation.element_loads``: each wing's strips and panel summed
at the wing origin, each thruster's force and moment, each body's parasite drag and drag
element's force at its point, in world) and adds each to its body, moved to the body's centre of
mass. So MuJoCo flies WingStudio's own load path, not a copy of it.

The states follow MuJoCo's time (``set_state(..., keep_history=True)``), so the downwash at a
tail keeps its transport lag behind the wing ahead, as in DART.

Example::

    >>> import mujoco
    >>> import numpy as np
    >>> from wingstudio.export.mujoco import export_mujoco
    >>> from wingstudio.export.mujoco_aero import MujocoAero, set_root_state
    >>> from wingstudio.model import Document
    >>> doc = Document.load("sample_models/glider/glider.urdf")
    >>> _ = export_mujoco(doc, "out")                # out/glider.xml and its meshes
    >>> m = mujoco.MjModel.from_xml_path("out/glider.xml")
    >>> d = mujoco.MjData(m)
    >>> aero = MujocoAero(m, doc)                   # doc: the Document the MJCF was exported from
    >>> set_root_state(m, d, np.eye(4), [0.0, 0.0, 0.0], [7.0, 0.0, 0.0])   # level, 7 m/s
    >>> aero.set_input(d, {"elevator_joint": 0.05})  # servo commands (data.ctrl), thrust, deflections
    >>> with aero.installed():                       # mjcb_control = aero, for these steps only
    ...     mujoco.mj_step(m, d, nstep=1000)
    >>> x, z = d.xpos[1][[0, 2]]                     # m, after 0.25 s
    >>> round(d.time, 6), round(float(x), 1), bool(abs(z) < 0.1)  # lift holds it (free fall: z −0.31)
    (0.25, 1.7, True)
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from wingstudio.model.kinematics import cross3
from wingstudio.model.sim import SimModel

from .common import ExportError

if TYPE_CHECKING:
    from wingstudio.dynamics import Simulation

__all__ = ["MujocoAero", "set_root_state"]


class MujocoAero:
    """Applies a model's aerodynamic and thrust loads to a MuJoCo model exported from it.

    Args:
        mj_model: the compiled ``MjModel`` of the MJCF :func:`~wingstudio.export.mujoco.export_mujoco`
            wrote.
        model: the ``Document`` (or its ``SimModel``) it was exported from.
        simulation: the WingStudio simulation whose element loads are applied (3-D, of the same
            model); by default ``aircraft_simulation(model, wind_W_mps=wind_W_mps)``. Its own
            stepping is never used: only its load evaluation at MuJoCo's state.
        wind_W_mps: constant wind, the velocity of the air in world (for the default simulation).
        hold_s: the loads are evaluated at most this often and held in between, as DART holds
            them over its step; by default the simulation's own step ``dt_s`` (1 ms), so MuJoCo
            at a finer step sees the loads DART sees. 0: every MuJoCo step.
        physics: of the default simulation, ``"full"`` or ``"drake"``
            (``wingstudio.flight.aircraft_simulation``).
    """

    def __init__(self, mj_model: mujoco.MjModel, model: Any, simulation: Simulation | None = None,
                 wind_W_mps: Sequence[float] = (0.0, 0.0, 0.0), hold_s: float | None = None,
                 physics: str = "full") -> None:
        from wingstudio.flight import aircraft_simulation

        sim_model: SimModel = model if isinstance(model, SimModel) else model.simulation_view()
        self.sim = simulation or aircraft_simulation(sim_model, physics=physics,
                                                     wind_W_mps=tuple(wind_W_mps))
        if self.sim.planar or sim_model.fixed_base:
            raise ExportError("MujocoAero needs a free-flying 3-D simulation: build it with "
                              "planar=False")
        self.input_names = list(self.sim.input_names)
        self.u = np.zeros(len(self.input_names))
        self._ids: dict[str, int] = {}
        for body in sim_model.bodies:
            i = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, body.name)
            if i < 0:
                raise ExportError(f"the MuJoCo model has no body '{body.name}': export it again "
                                  "from this document")
            self._ids[body.name] = i
        self._element_body = {w.element.name: w.body for w in sim_model.wings}
        self._element_body |= {t.element.name: t.body for t in sim_model.thrusters}
        self._element_body |= {d.name: self.sim.body_names[d.body] for d in self.sim.body_drags}
        self._joints: list[tuple[str, int, int]] = []   # (name, qpos address, dof address)
        for j in sim_model.joints:
            k = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, j.name)
            if k < 0:
                raise ExportError(f"the MuJoCo model has no joint '{j.name}'")
            self._joints.append((j.name, int(mj_model.jnt_qposadr[k]), int(mj_model.jnt_dofadr[k])))
        self._index = {n: self.sim.position_names.index(n) for n, _, _ in self._joints}
        self._root = self._ids[sim_model.root]
        self._actuator = {}
        for k, c in enumerate(sim_model.inputs):
            if c.kind == "joint":
                a = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_ACTUATOR, c.name)
                if a < 0:
                    raise ExportError(f"the MuJoCo model has no actuator '{c.name}'")
                self._actuator[k] = a
        self._velocity = np.zeros(6)
        self._rotvec = np.zeros(3)
        self.hold_s = self.sim.dt_s if hold_s is None else float(hold_s)
        self._evaluated_s: float | None = None

    def set_input(self, data: mujoco.MjData, u: Sequence[float] | Mapping[str, float] | np.ndarray
                  ) -> None:
        """Set the input vector (``model.inputs`` order, or ``{name: value}``): servo commands go
        to ``data.ctrl``; thrust and control-surface deflections go to the simulation's loads."""
        if isinstance(u, Mapping):
            for name, value in u.items():
                if name not in self.input_names:
                    raise ExportError(f"no input named '{name}'; the inputs are "
                                      f"{', '.join(self.input_names) or '(none)'}")
                self.u[self.input_names.index(name)] = float(value)
        else:
            self.u = np.asarray(u, float).reshape(-1).copy()
        for k, a in self._actuator.items():
            data.ctrl[a] = self.u[k]
        self.sim.set_input(self.u)

    def _set_simulation_state(self, mj_model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """The simulation at MuJoCo's state, continuing its flight (the downwash keeps its α
        history): ``State`` in ``Simulation.position_names`` order, the root's rotation vector of
        ``R_WB`` and ``p_WB``, its angular velocity and the velocity of its origin (world), every
        joint's position and rate."""
        from wingstudio.dynamics import State

        i = self._root
        mujoco.mj_objectVelocity(mj_model, data, mujoco.mjtObj.mjOBJ_XBODY, i, self._velocity, 0)
        q = np.zeros(len(self.sim.position_names))
        v = np.zeros(len(q))
        mujoco.mju_quat2Vel(self._rotvec, data.xquat[i], 1.0)    # R_WB's rotation vector
        q[:3] = self._rotvec
        q[3:6] = data.xpos[i]
        v[:6] = self._velocity
        for n, qpos, dof in self._joints:
            q[self._index[n]] = data.qpos[qpos]
            v[self._index[n]] = data.qvel[dof]
        self.sim.set_state(State(float(data.time), q, v), keep_history=True)

    def body_wrenches_W(self, mj_model: mujoco.MjModel, data: mujoco.MjData
                        ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Each loaded body's ``(force_W, moment_W about its centre of mass)`` at the data's state
        (its kinematics and velocities must be current, as they are inside a control callback)."""
        self._set_simulation_state(mj_model, data)
        out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for name, load in self.sim.element_loads().items():
            body = self._element_body[name]
            p_WBcm = data.xipos[self._ids[body]]
            F, M = out.get(body, (np.zeros(3), np.zeros(3)))
            out[body] = (F + load.force_W,
                         M + load.moment_W + cross3(load.p_WE - p_WBcm, load.force_W))
        return out

    def __call__(self, mj_model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """The control callback: write every loaded body's load into ``data.xfrc_applied``, anew
        once ``hold_s`` has passed since the last evaluation (or MuJoCo's time went back), the
        last loads held in between."""
        t = float(data.time)
        last = self._evaluated_s
        if last is not None and last <= t < last + self.hold_s - 1e-9:
            return
        self._evaluated_s = t
        data.xfrc_applied[:] = 0.0
        for name, (F_W, M_Bcm_W) in self.body_wrenches_W(mj_model, data).items():
            i = self._ids[name]
            data.xfrc_applied[i, :3] = F_W
            data.xfrc_applied[i, 3:] = M_Bcm_W

    @contextmanager
    def installed(self) -> Iterator[MujocoAero]:
        """Make this object MuJoCo's (process-wide) control callback for the ``with`` block."""
        previous = mujoco.get_mjcb_control()
        mujoco.set_mjcb_control(self)
        try:
            yield self
        finally:
            mujoco.set_mjcb_control(previous)


def set_root_state(mj_model: mujoco.MjModel, data: mujoco.MjData, X_WB: np.ndarray,
                   w_WB_W: Sequence[float], v_WBo_W: Sequence[float],
                   joint_positions: Mapping[str, float] | None = None) -> None:
    """Put the free-flying root body at pose ``X_WB`` with angular velocity ``w_WB_W`` and
    velocity of its origin ``v_WBo_W`` (both in world), the other joints at rest at
    ``joint_positions`` (rad or m by joint name, default 0).

    MuJoCo's free joint takes the angular velocity in body axes and the linear velocity of the
    body origin in world."""
    from .common import quaternion_wxyz

    mujoco.mj_resetData(mj_model, data)
    data.qpos[:3] = X_WB[:3, 3]
    data.qpos[3:7] = quaternion_wxyz(X_WB[:3, :3])
    data.qvel[:3] = np.asarray(v_WBo_W, float)
    data.qvel[3:6] = X_WB[:3, :3].T @ np.asarray(w_WB_W, float)
    for name, value in (joint_positions or {}).items():
        j = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0:
            raise ExportError(f"the MuJoCo model has no joint '{name}'")
        data.qpos[mj_model.jnt_qposadr[j]] = float(value)
    mujoco.mj_forward(mj_model, data)
