"""The planar model a plan is made on: the simulator's own accelerations in plan coordinates.

Plan state ``x`` (user signs, world W: x forward, z up):
``[x, z, pitch, <every moving joint angle>, vx, vz, pitch_rate, <every passive joint rate>]``,
with ``pitch`` nose UP positive (the URDF/DART planar angle θ about +y is nose *down* positive, so
``pitch = −θ``) and a joint about +y likewise counted nose up (``angle = −q``; a joint about −y
keeps ``q``). Plan input ``u``: ``[<every servo-driven joint's rate>, <every other input channel>]``.

A servo-driven joint is *kinematically prescribed*: its angle is a plan state driven by its rate
``u``, and within a collocation interval its angular acceleration is the constant
``A = (u_{k+1} − u_k)/h`` (the rate is piecewise linear). The rigid-body accelerations are the
simulator's: :meth:`Simulation.accelerations` on a torque-driven twin of the planar simulation
(same world, force elements and tables), called at zero hinge torque and at a probe torque per
servoed joint. Forward dynamics is affine in the hinge torque, so the two calls give the torque
that produces the prescribed hinge acceleration and the rigid accelerations that go with it
exactly, whatever the servo's stiffness: ``f(x, u, A) = f0(x, u) + S(x, u)·A``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from wingstudio.dynamics import ServoConfig, Simulation, State
from wingstudio.flight import aircraft_setup, aircraft_simulation

__all__ = ["PlanarDynamics", "DynamicsSample"]


@dataclass
class DynamicsSample:
    """``f0`` (P×n_x) and ``S`` (P×n_x×n_a) at P points; with ``jacobian=True`` also their
    derivatives with respect to ``z = [x, u]``: ``f0_z`` (P×n_x×n_z), ``S_z`` (P×n_x×n_a×n_z).
    ``D`` (P×n_q×n_a): each point's accelerations per unit hinge torque, which a Jacobian at the
    same points starts from (:meth:`PlanarDynamics.sample`'s ``base``)."""

    f0: np.ndarray
    S: np.ndarray
    f0_z: np.ndarray | None = None
    S_z: np.ndarray | None = None
    D: np.ndarray | None = None

    def f(self, A: np.ndarray) -> np.ndarray:
        """``f0 + S·A`` with ``A`` (P×n_a) the prescribed joint accelerations."""
        f: np.ndarray = self.f0 + np.einsum("pij,pj->pi", self.S, A)
        return f

    def f_z(self, A: np.ndarray) -> np.ndarray:
        assert self.f0_z is not None and self.S_z is not None
        f_z: np.ndarray = self.f0_z + np.einsum("pijk,pj->pik", self.S_z, A)
        return f_z


class PlanarDynamics:
    """The planar simulation of ``model`` seen in plan coordinates (see the module docstring).

    Args:
        model: a ``Document`` or ``SimModel``.
        tables: coefficient tables by wing name (as :class:`Simulation` takes them); default built.
        table_options: passed to the table builder for wings not in ``tables``.
        setup: ``(configuration, tables)`` made already (a study's); default
            :func:`wingstudio.flight.aircraft_setup`'s (``physics="drake"``: Drake's tables).
        physics: ``"full"`` or ``"drake"`` (:func:`wingstudio.flight.aircraft_simulation`), in
            planning and in the DART runs alike.
        body_drag: the bodies' parasite drag and the drag elements (``Simulation``'s option; off
            in ``physics="drake"`` whatever this says), in planning and in the DART runs alike.
    """

    def __init__(self, model: Any, tables: dict[str, Any] | None = None,
                 table_options: dict[str, Any] | None = None,
                 setup: tuple[Any, Any] | None = None, physics: str = "full",
                 body_drag: bool = True) -> None:
        self.physics = physics
        self.body_drag = body_drag
        self._setup = setup if setup or physics == "drake" else aircraft_setup(model)
        # the plan's dynamics are a function of the state: the downwash without its transport
        # lag (a delay the collocation cannot carry), in planning and in the DART runs alike
        self.downwash = {name: dataclasses.replace(d, lag_m=0.0)
                         for name, d in (self._setup[0].downwash.items()
                                         if self._setup and self._setup[0] else ())}
        self.sim = aircraft_simulation(model, planar=True, physics=physics, tables=tables,
                                       setup=self._setup, table_options=table_options,
                                       downwash=self.downwash, servo=ServoConfig(mode="torque"),
                                       body_drag=body_drag)
        sim = self.sim
        self.tables = dict(sim.tables)
        joints = {j.name: j for j in sim.model.joints}
        self.joint_names = list(sim.position_names[3:])
        self.joint_sign = np.array([1.0 if float(np.asarray(joints[n].axis_J)[1]) < 0 else -1.0
                                    for n in self.joint_names])
        channels = {c.name: c for c in sim.model.inputs}
        self.servo_inputs = [i for i, n in enumerate(sim.input_names)
                             if channels[n].kind == "joint"]
        self.direct_inputs = [i for i in range(len(sim.input_names)) if i not in self.servo_inputs]
        servo_joints = [channels[sim.input_names[i]].target for i in self.servo_inputs]
        self.servo_joint_index = [self.joint_names.index(n) for n in servo_joints]
        self.passive_joint_index = [k for k in range(len(self.joint_names))
                                    if k not in self.servo_joint_index]
        nj = len(self.joint_names)
        self.position_names = ["x", "z", "pitch", *self.joint_names]
        self.state_names = [*self.position_names, "vx", "vz", "pitch_rate",
                            *[f"{self.joint_names[k]}_rate" for k in self.passive_joint_index]]
        self.input_names = [*[f"{n}_rate" for n in servo_joints],
                            *[sim.input_names[i] for i in self.direct_inputs]]
        self.n_q = 3 + nj
        self.n_x = len(self.state_names)
        self.n_a = len(self.servo_inputs)
        self.n_u = len(self.input_names)
        lower, upper = sim.input_limits()
        effort = np.minimum(-lower[self.servo_inputs], upper[self.servo_inputs])
        self._probe_Nm = np.where(np.isfinite(effort) & (effort > 0), 0.5 * np.minimum(effort, 1.0),
                                  1.0)
        # one twin per servo joint, each holding its probe torque: an input that does not change
        # between calls costs the simulator nothing
        self._probes = [self.simulation(servo=ServoConfig(mode="torque"))
                        for _ in self.servo_inputs]
        self._u_sim = np.zeros((1 + self.n_a, len(sim.input_names)))
        for j, i in enumerate(self.servo_inputs):
            self._u_sim[1 + j, i] = self._probe_Nm[j]
        self._kinematic_rows = np.zeros((self.n_q, self.n_x + self.n_u))
        for i in range(3):
            self._kinematic_rows[i, self.n_q + i] = 1.0
        for k in self.passive_joint_index:
            self._kinematic_rows[3 + k, self.n_q + 3 + self.passive_joint_index.index(k)] = 1.0
        for j, k in enumerate(self.servo_joint_index):
            self._kinematic_rows[3 + k, self.n_x + j] = 1.0
        self._constant_columns: set[int] = set()
        if self._translation_invariant():
            self._constant_columns = {0, 1}

    def simulation(self, planar: bool = True, **options: Any) -> Simulation:
        """Another simulation of this aircraft with the same tables, downwash (without its lag),
        spanwise loading, control derivatives and body drag
        (:func:`wingstudio.flight.aircraft_simulation`); ``options`` go to ``Simulation``
        (``dt``, ``servo``...)."""
        return aircraft_simulation(self.sim.model, planar=planar, physics=self.physics,
                                   tables=self.tables, setup=self._setup,
                                   downwash=self.downwash,
                                   **{"body_drag": self.body_drag, **options})

    # --- coordinates --------------------------------------------------------------------------

    def joint_bounds(self) -> dict[str, tuple[float, float]]:
        """Each moving joint's URDF position limits in plan (nose-up) signs."""
        out = {}
        joints = {j.name: j for j in self.sim.model.joints}
        for n, s in zip(self.joint_names, self.joint_sign, strict=True):
            lo, hi = s * joints[n].lower, s * joints[n].upper
            out[n] = (float(min(lo, hi)), float(max(lo, hi)))
        return out

    def joint_rate_limits(self) -> dict[str, float]:
        """Each servo-driven joint's URDF velocity limit (rad/s), by plan input name."""
        joints = {j.name: j for j in self.sim.model.joints}
        return {f"{self.joint_names[k]}_rate": float(joints[self.joint_names[k]].velocity)
                for k in self.servo_joint_index}

    def sim_state(self, x: np.ndarray, u: np.ndarray, t_s: float = 0.0) -> State:
        """The planar simulation state (URDF signs) of plan state ``x`` with servo rates ``u``."""
        nj = len(self.joint_names)
        q = np.empty(self.n_q)
        q[0], q[1], q[2] = x[1], x[0], -x[2]
        q[3:] = self.joint_sign * x[3:3 + nj]
        v = np.empty(self.n_q)
        base = self.n_q
        v[0], v[1], v[2] = x[base + 1], x[base], -x[base + 2]
        rates = np.zeros(nj)
        rates[self.passive_joint_index] = x[base + 3:]
        rates[self.servo_joint_index] = u[:self.n_a]
        v[3:] = self.joint_sign * rates
        return State(t_s, q, v)

    def plan_state(self, state: State) -> np.ndarray:
        """The plan state of a planar simulation state (servo joint rates are dropped)."""
        q, v = np.asarray(state.q), np.asarray(state.v)
        joints = self.joint_sign * q[3:]
        rates = self.joint_sign * v[3:]
        return np.concatenate([[q[1], q[0], -q[2]], joints, [v[1], v[0], -v[2]],
                               rates[self.passive_joint_index]])

    def servo_command(self, x: np.ndarray) -> np.ndarray:
        """The servo commands (URDF joint angles, rad) that hold the plan's joint angles."""
        k = self.servo_joint_index
        u: np.ndarray = self.joint_sign[k] * x[3:3 + len(self.joint_names)][k]
        return u

    def sim_input(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The servo-mode simulation's input vector for plan state ``x`` and input ``u``."""
        out = np.zeros(len(self.sim.input_names))
        out[self.servo_inputs] = self.servo_command(x)
        out[self.direct_inputs] = u[self.n_a:]
        return out

    # --- dynamics -----------------------------------------------------------------------------

    def _response(self, state: State, a0: np.ndarray) -> np.ndarray:
        """``D`` (n_q×n_a): the accelerations per unit hinge torque of each servo joint (a
        function of the configuration only: the inverse mass matrix's columns)."""
        D = np.empty((self.n_q, self.n_a))
        for j, probe in enumerate(self._probes):
            D[:, j] = (probe.accelerations(state, self._u_sim[1 + j]) - a0) / self._probe_Nm[j]
        return D

    def _point(self, x: np.ndarray, u: np.ndarray,
               D: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``f0`` (n_x), ``S`` (n_x×n_a) and ``D`` at one point (``D`` reused when given)."""
        state = self.sim_state(x, u)
        self._u_sim[:, self.direct_inputs] = u[self.n_a:]
        a0 = self.sim.accelerations(state, self._u_sim[0])
        if D is None:
            D = self._response(state, a0)
        nj = len(self.joint_names)
        dofs = [3 + k for k in self.servo_joint_index]
        sign_a = self.joint_sign[self.servo_joint_index]
        if self.n_a:
            M = np.linalg.solve(D[dofs].T, D.T).T      # D·D_a⁻¹ (n_q×n_a)
            acc0 = a0 - M @ a0[dofs]
            accS = M * sign_a
        else:
            acc0, accS = a0, np.zeros((self.n_q, 0))
        base = self.n_q
        f0 = np.empty(self.n_x)
        S = np.zeros((self.n_x, self.n_a))
        f0[0], f0[1], f0[2] = x[base], x[base + 1], x[base + 2]
        joint_rates = np.zeros(nj)
        joint_rates[self.passive_joint_index] = x[base + 3:]
        joint_rates[self.servo_joint_index] = u[:self.n_a]
        f0[3:base] = joint_rates
        f0[base], f0[base + 1], f0[base + 2] = acc0[1], acc0[0], -acc0[2]
        S[base], S[base + 1], S[base + 2] = accS[1], accS[0], -accS[2]
        pj = [3 + k for k in self.passive_joint_index]
        f0[base + 3:] = self.joint_sign[self.passive_joint_index] * acc0[pj]
        S[base + 3:] = self.joint_sign[self.passive_joint_index][:, None] * accS[pj]
        return f0, S, D

    def _translation_invariant(self) -> bool:
        """Whether the accelerations are the same at another root x, z (uniform air, no
        ground in the accelerations): then their x and z columns are zero, not differenced."""
        x = np.zeros(self.n_x)
        x[self.n_q] = 7.0
        x[2] = 0.1
        u = np.zeros(self.n_u)
        f_a, _, _ = self._point(x, u)
        x[0], x[1] = 3.0, -2.0
        f_b, _, _ = self._point(x, u)
        return bool(np.array_equal(f_a[self.n_q:], f_b[self.n_q:]))

    def sample(self, X: np.ndarray, U: np.ndarray, jacobian: bool = False,
               base: DynamicsSample | None = None) -> DynamicsSample:
        """``f0``, ``S`` (and with ``jacobian`` their forward-difference derivatives in ``[x, u]``)
        at the rows of ``X`` (P×n_x) and ``U`` (P×n_u). ``base``: a sample made at these same
        points already (their ``f0``, ``S`` and ``D`` are taken from it, not flown again: the
        simulator's accelerations are a function of the state and input, so they are the same
        figures)."""
        P = len(X)
        f0 = np.empty((P, self.n_x))
        S = np.empty((P, self.n_x, self.n_a))
        Ds = np.empty((P, self.n_q, self.n_a))
        nz = self.n_x + self.n_u
        f0_z = np.zeros((P, self.n_x, nz)) if jacobian else None
        S_z = np.zeros((P, self.n_x, self.n_a, nz)) if jacobian else None
        columns = [k for k in range(nz) if k not in self._constant_columns]
        for p in range(P):
            z = np.concatenate([X[p], U[p]])
            if base is not None and base.D is not None:
                f0[p], S[p], D = base.f0[p], base.S[p], base.D[p]
            else:
                f0[p], S[p], D = self._point(X[p], U[p])
            Ds[p] = D
            if f0_z is None or S_z is None:  # no jacobian
                continue
            for k in columns:
                d = 1e-7 * max(1.0, abs(z[k]))
                zk = z.copy()
                zk[k] += d
                # the mass matrix (so D) depends on the configuration only: pitch and joints
                fk, Sk, _ = self._point(zk[:self.n_x], zk[self.n_x:],
                                        None if 2 <= k < self.n_q else D)
                f0_z[p, :, k] = (fk - f0[p]) / d
                S_z[p, :, :, k] = (Sk - S[p]) / d
            # the kinematic rows are exact: d(position)/dt is the rate
            f0_z[p, :self.n_q, :] = self._kinematic_rows
        return DynamicsSample(f0, S, f0_z, S_z, Ds)
