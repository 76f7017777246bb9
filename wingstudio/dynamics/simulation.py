"""Headless flight simulation on DART: wings, control surfaces, thrust, servos, divergence checks.

Example::

    >>> from wingstudio.dynamics import Recorder, Simulation
    >>> from wingstudio.model import Document
    >>> sim = Simulation(Document.load("sample_models/glider/glider.urdf"), planar=False, dt=1e-3)
    >>> sim.reset(sim.initial_state(speed_mps=7.0))             # level at 7 m/s along world +x
    >>> rec = sim.run(2.0, {"elevator_joint": 0.05}, recorder=Recorder(sim))  # or a callable
    >>> rec.to_csv("traj.csv")
    PosixPath('traj.csv')
    >>> len(rec.column("t")), round(float(rec.column("t")[-1]), 9), bool(rec.column("z")[-1] < 0)
    (2001, 2.0, True)
    >>> sorted(sim.element_loads()), sim.alpha_rad.shape, sim.airspeed_mps.shape   # per-step access
    (['elevator_force', 'fuselage:body', 'wing_force'], (2,), (2,))
    >>> sim.run(0.5) is None                                   # without a recorder nothing is kept
    True

Parts
-----
``Simulation`` owns the DART world (skeleton, joints, stepping, the state) and reads the joint
tree from it; it composes the parts that hold no DART: :class:`~.layout.KernelLayout`
(``sim.layout``, the arrays of the compiled pass, built from the ``SimModel``),
:class:`~.inputs.Inputs` (``sim.inputs``: the input vector, servos, thrust, rotors),
:class:`~.air.Air` (``sim.air``: the air and ground effect at the strips) and the functions of
:mod:`.readouts` (element loads, strip flow, energy, the divergence message).

Conventions
-----------
- World W: z up, gravity ``(0, 0, −9.81)`` m/s². Body frames are the URDF link frames.
- Inputs ``u`` in Drake's order (``model.inputs``): actuated joints (radians for the servo, or
  N·m in torque mode), then every force element that takes an input (thrust and propellor in their
  own units, ``wing_with_control_surface`` deflection in radians). Each is clamped to its limits.
- Forces are evaluated at the state at the start of a step and held over it (explicit): one
  ``getPositions`` and one ``getVelocities`` feed one compiled pass (:mod:`.kernel`: kinematics
  along the joint tree, every strip's load, ``Σ Jᵀ·wrench``), and the loads go to DART as one
  generalised force added to the joint forces for the step; ``alpha_rad`` and friends describe
  the current state. The velocities read for the divergence check after a step are the next
  step's: the state changes only through DART's step, :meth:`Simulation.set_state` and
  :meth:`Simulation.reset`.
- Joint servos are DART's joint springs with the rest position at the commanded angle: DART
  integrates joint springs and dampers implicitly, so a stiff servo stays stable at 1 ms even on
  Drake's 1e-5 kg glider elevator (an explicit PD with the same gains would need dt < 0.1 ms).
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, cast

import dartpy as dart
import numpy as np

from wingstudio.model.sim import SimModel
from wingstudio.model.views import Origin, matrix_rpy

from . import readouts
from .air import Air
from .elements import DragBody, Servo, SpanLoading, Thruster, Wing
from .errors import DivergenceError, SimulationError
from .forces import UniformTable
from .inputs import InputLike, Inputs, ServoConfig
from .layout import KernelLayout
from .readouts import ElementLoad
from .world import BuiltWorld, build_world

if TYPE_CHECKING:
    from wingstudio.aero.downwash import Downwash

    from .elements import StripLoad
    from .powertrain import Rotor
    from .recorder import Recorder

__all__ = ["Simulation", "State"]


@dataclass
class State:
    """A full simulation state: time, DART's generalised positions ``q`` and velocities ``v``.

    The order is ``Simulation.position_names`` / ``velocity_names``: the root joint first (3-D:
    rotation vector of ``R_WB`` then ``p_WB``; velocities the angular velocity ``w_WB`` then the
    linear velocity of the root origin, both in world coordinates, as DART 6.20's ``FreeJoint``
    has them; planar: ``z, x, θ`` and their rates, θ about +y), then one entry per moving joint
    in the model's order.
    """

    t_s: float
    q: np.ndarray
    v: np.ndarray

    def copy(self) -> State:
        return State(self.t_s, self.q.copy(), self.v.copy())

    def vector(self) -> np.ndarray:
        """``[q, v]`` as one vector (what a trim or linearisation routine works on)."""
        return np.concatenate([self.q, self.v])

    @staticmethod
    def from_vector(x: np.ndarray, t_s: float = 0.0) -> State:
        """The inverse of :meth:`vector`."""
        x = np.asarray(x, dtype=float)
        n = x.size // 2
        return State(t_s, x[:n].copy(), x[n:].copy())


def _as_sim_model(model: Any, fixed_base: bool = False) -> SimModel:
    if isinstance(model, SimModel):
        return replace(model, fixed_base=True) if fixed_base else model
    view = getattr(model, "simulation_view", None)
    if view is None:
        raise SimulationError(
            f"cannot simulate a {type(model).__name__}; pass a wingstudio.model Document or "
            "SimModel"
        )
    return cast(SimModel, view(fixed_base=fixed_base))  # a Document's simulation_view


class Simulation:
    """A DART simulation of one aircraft with its aerodynamic and thrust elements.

    Args:
        model: a ``Document`` (its ``simulation_view()`` is taken) or a ``SimModel``.
        planar: fly in the world's x-z plane (pitch only) on a planar root joint.
        fixed_base: weld the root to the world (as a ``world`` link with a fixed joint does):
            the state is then the model's own joints only.
        dt: time step (s), 1 ms by default; kept as ``dt_s``.
        tables: coefficient tables by wing name: ``CoefficientTable`` objects (their uniform grid
            is used node for node) or dimensional functions ``alpha_rad -> (cL, cD, cM)``; a
            control surface's panel (a flat plate of the surface's chord) is looked up as
            ``"NAME:control_surface"``. Wings not given are built with ``wingstudio.aero``'s
            ``build_table(spec, **table_options)`` (for example ``{"xfoil": False}``).
        servo: how actuated joints follow their inputs (see :class:`ServoConfig`).
        wind_W_mps: constant wind, the velocity of the air in world (m/s).
        ground_z_m: height of a flat ground the collision geometry hits, or ``None``.
        aero: ``False`` switches every wing off, and the bodies' drag (thrust and servos stay):
            free-fall checks and the bare-DART benchmark.
        body_drag: the parasite drag of every link's collision shapes (``wingstudio.aero.bodies``:
            wetted area, Hoerner's form factor, skin friction, base drag, Allen & Perkins' cross
            flow) and of every drag element (``<drag>``), each at its point with the local air
            (wind, gusts, turbulence, propwash as the strips get it); ``False`` switches them off
            (Drake's physics has none). Their loads are in :meth:`element_loads` (a body's as
            ``LINK:body``), their figures in :attr:`body_figures`.
        strips: spanwise strips per wing (an int, or a ``{wing name: int}`` mapping); ``None``
            takes :func:`~.elements.default_strip_count` from each wing's aspect ratio. One strip
            with ``passive=False`` is the single-point model of aero-model.md §4.
        passive: each strip's normal force at its centre of pressure, sampled there, plus the
            quasi-steady pitch-rate damping (see :mod:`.elements`): a passive aircraft then never
            gains energy from its wings. ``False``: the single-point form of each strip.
        span_loading: ``{wing name: g(η)}``, the spanwise loading shape (mean 1 over η ∈ [−1, 1])
            that scales each strip's coefficients; elliptic where not given.
        downwash: ``{wing name: Downwash}`` (:class:`wingstudio.aero.downwash.Downwash`, the one
            carrier: the configuration analysis's ``config.downwash``) for the surfaces that feel
            the downwash of a surface ahead: the wing's α is lowered by
            ``f·(eps0 + deps_dalpha · α_source(t − lag_m/V))`` (``kernel.downwash_angle``, the
            wake fade ``f`` included).
        atmosphere: an :class:`wingstudio.dynamics.atmosphere.Atmosphere` (wind field, gusts,
            turbulence) sampled at every strip, advanced once per step; adds to ``wind_W_mps``.
        ground: ground effect on each wing from its height above ``ground_z_m`` (0 when no ground
            is given) over its span, at its own aspect ratio (``atmosphere.ground_effect_factors``).
        controls: control derivatives (``wingstudio.aero.config_types.ControlDerivatives``, the
            configuration analysis's ``config.controls``; keyed by anything, matched by their
            ``.element``): a ``wing_with_control_surface`` with ``kind == "flap"`` derivatives
            flies them through ``control_surface_coefficients`` on its own strips (AVL's
            derivatives at small deflections blended into the flat-plate panel at large ones);
            the others keep Drake's deflected flat-plate panel (``"NAME:control_surface"``).
        antisymmetric: ``{wing name: κ}``, the lifting-surface factor on the antisymmetric part
            of the normal velocity of each strip that has a mirror image across the root's x-z
            plane among the given wings' strips (``kernel.antisymmetric_angles``: the induced
            downwash of an antisymmetric loading, e.g. ``wingstudio.aero.derivatives``' factors
            from AVL's rolling aircraft); not given: strip theory (κ = 1).
        sidewash: ``{wing name: (fin name, gain)}``: each strip of the wing (left of the root's
            x-z plane, and opposite on the right) has its α lowered by ``gain`` times the fin's
            flow angle (``kernel.antisymmetric_angles``: the antisymmetric load a fin induces on
            the surface at its root, a tailplane or a flying wing's elevon at its tip fin;
            ``wingstudio.aero.derivatives`` fits it to AVL).
        roll_sidewash: ``{fin name: (wing name, gain_m)}``: each strip of the fin works at
            ``α + gain_m·p/V``, ``p/V`` read from the wing's antisymmetric α at its strip nearest
            half its span left of the root's x-z plane and that strip's mirror (none without
            one, as for κ) (``kernel.antisymmetric_angles``: the sidewash of a rolling wing at a fin;
            ``wingstudio.aero.derivatives.roll_sidewash_factors`` fits it to AVL).
        carry_over: ``{wing name: m}``, a wing's fuselage carry-over: one more strip past its
            +y end (negative: its −y end), that wide along its span, carrying the share of the
            wing's lift its span loading has there (``span_loading``'s end value), where the
            configuration analysis's AVL surface reaches the root's x-z plane across a fuselage
            (``wingstudio.aero.derivatives.carry_over_strips``); none where not given, and
            none on a wing without a span loading or with one strip (``make_wing``).
            ``aircraft_simulation`` fits κ and the sidewash gains to AVL with these strips in
            place: flying its κ with ``carry_over={}`` flies factors fitted for strips it lacks.
        propwash: add each thruster's actuator-disc slipstream (``propwash.slipstream_velocity``)
            to the air at every strip inside it.
        propeller_model: fly a thrust element's ``<propeller>`` (and motor and battery, see
            :mod:`.powertrain`): the input is the throttle, the thrust and reaction torque come
            from the rotor speed solved every step at the disc's airspeed. ``False`` flies
            Drake's ``scale_factor · u`` even where a propeller is given (Drake's own physics).
        max_speed_mps: a root faster than this (m/s) stops the run with a
            :class:`DivergenceError`; so does any rotation or joint rate above ``max_rate_radps``.
    """

    def __init__(
        self,
        model: Any,
        planar: bool = False,
        dt: float = 1e-3,
        *,
        tables: Mapping[str, object] | None = None,
        table_options: Mapping[str, Any] | None = None,
        servo: ServoConfig | None = None,
        wind_W_mps: Sequence[float] = (0.0, 0.0, 0.0),
        ground_z_m: float | None = None,
        aero: bool = True,
        max_speed_mps: float = 300.0,
        max_rate_radps: float = 1e5,
        strips: int | Mapping[str, int] | None = None,
        passive: bool = True,
        span_loading: Mapping[str, SpanLoading] | None = None,
        downwash: Mapping[str, Downwash] | None = None,
        atmosphere: Any = None,
        ground: bool = False,
        propwash: bool = False,
        fixed_base: bool = False,
        controls: Mapping[str, Any] | None = None,
        body_drag: bool = True,
        propeller_model: bool = True,
        antisymmetric: Mapping[str, float] | None = None,
        sidewash: Mapping[str, tuple[str, float]] | None = None,
        roll_sidewash: Mapping[str, tuple[str, float]] | None = None,
        carry_over: Mapping[str, float] | None = None,
    ) -> None:
        self.model: SimModel = _as_sim_model(model, fixed_base)
        self.servo = servo or ServoConfig()
        if self.servo.mode not in ("servo", "torque"):
            raise SimulationError(f"servo mode must be 'servo' or 'torque', not {self.servo.mode!r}")
        self.built: BuiltWorld = build_world(self.model, planar=planar, dt_s=dt,
                                             ground_z_m=ground_z_m)
        self.planar = planar
        self.dt_s = dt
        self.max_speed_mps = max_speed_mps
        self._max_rate_radps = max_rate_radps
        self.wind_W_mps = np.asarray(wind_W_mps, dtype=float)
        self._has_wind = bool(np.any(self.wind_W_mps != 0))
        self._world = self.built.world
        self._skel = self.built.skeleton
        self.body_names: list[str] = list(self.built.bodies)
        self._bodies = [self.built.bodies[n] for n in self.body_names]
        self.wing_names = [w.element.name for w in self.model.wings]
        self.input_names = [c.name for c in self.model.inputs]
        self.position_names = [self._skel.getDof(i).getName() for i in range(self._skel.getNumDofs())]
        self.velocity_names = [f"rate:{n}" for n in self.position_names]
        self.span_loading: dict[str, SpanLoading] = dict(span_loading or {})
        """The spanwise loadings, downwash and control derivatives given (reusable as the
        options of another simulation of the same aircraft)."""
        self.downwash: dict[str, Downwash] = dict(downwash or {})
        self.controls: dict[str, Any] = dict(controls or {})
        self.antisymmetric: dict[str, float] = dict(antisymmetric or {})
        self.sidewash: dict[str, tuple[str, float]] = dict(sidewash or {})
        self.roll_sidewash: dict[str, tuple[str, float]] = dict(roll_sidewash or {})
        self.carry_over: dict[str, float] = dict(carry_over or {})
        self.configuration_program: str | None = None
        """What analysed the configuration (set by ``wingstudio.flight.aircraft_simulation``)."""
        self.configuration: Any = None
        """The configuration analysis it was built with (set by ``aircraft_simulation``)."""
        self.physics: str | None = None
        """The physics mode ``aircraft_simulation`` built it in ("full" or "drake"); None for a
        ``Simulation`` made directly with options of its own."""
        self.atmosphere = atmosphere
        self._field_speed_mps: float | None = None  # m/s the frozen turbulence field moves past
        self._ground_effect = ground
        self.propeller_model = propeller_model
        """Whether thrust elements with a ``<propeller>`` fly it (else Drake's ``scale · u``)."""
        self.warnings: list[str] = []
        """Warnings of this run: where the quasi-steady aerodynamics left their validity."""
        self._warned: set[str] = set()
        try:
            from . import kernel
        except ModuleNotFoundError as exc:
            raise SimulationError(f"the simulator needs {exc.name}, a dependency of wingstudio "
                                  "that is not installed here: pip install 'numba>=0.60'") from exc
        self._kernel = kernel
        self._needs_air = bool(self._has_wind or atmosphere is not None or propwash)
        # the air at the strips filled in before every pass: a field or a slipstream (a steady
        # wind alone, the pass takes from wind_W_mps itself)
        self._air_per_step = bool(atmosphere is not None or propwash)
        # a field whose reference is the root as the pass's kinematics place it (a measured
        # wind: identify.model.MeasuredWind.follow), not DART's pose looked up at each step
        self._reference_in_pass = bool(getattr(atmosphere, "reference_in_pass", False))
        for wanted, module in ((ground, "atmosphere"), (propwash, "propwash")):
            if wanted and importlib.util.find_spec(f"{__package__}.{module}") is None:
                raise SimulationError(f"{'ground effect' if module == 'atmosphere' else module} "
                                      f"needs wingstudio.dynamics.{module}, which is not "
                                      "installed here")
        tree_i, tree_f = self._joint_tree()
        self.layout = KernelLayout(
            self.model, self.body_names, tree_i, tree_f, self._skel.getNumDofs(), dt_s=dt,
            tables=tables or {}, table_options=table_options or {}, aero=aero,
            body_drag=body_drag, strips=strips, passive=passive, span_loading=self.span_loading,
            controls=self.controls, downwash=self.downwash, antisymmetric=self.antisymmetric,
            sidewash=self.sidewash, roll_sidewash=self.roll_sidewash, wind_W_mps=self.wind_W_mps,
            air_per_step=self._air_per_step, ground_effect=ground, carry_over=self.carry_over)
        """The kernel-array layout (:class:`~.layout.KernelLayout`): the strips, the rows and the
        buffers of the compiled pass."""
        self.tables: dict[str, UniformTable] = self.layout.tables
        """The coefficient tables in use by wing name (``"NAME:control_surface"`` for a panel):
        vectorised ``alpha_rad -> (cL, cD, cM)``, reusable as ``tables=`` of another simulation."""
        self.table_warnings: list[str] = self.layout.table_warnings
        """Warnings the aero layer attached to the tables (fallbacks, stall checks), by wing."""
        self.wings: list[Wing] = self.layout.wings
        self.thrusters: list[Thruster] = self.layout.thrusters
        self.body_drags: list[DragBody] = self.layout.body_drags
        self.body_figures: dict[str, Any] = self.layout.body_figures
        """``wingstudio.aero.bodies.BodyDrag`` of every body by element name (``LINK:body``)."""
        self.inputs = Inputs(self.model, self.built.joints, self.layout, self.servo,
                             propeller_model)
        """The inputs and their actuators (:class:`~.inputs.Inputs`)."""
        self.air = Air(self.layout, self._bodies, self.inputs, self.wind_W_mps, atmosphere,
                       propwash, 0.0 if ground_z_m is None else float(ground_z_m))
        """The air at the strips (:class:`~.air.Air`)."""
        self.servos: list[Servo] = self.inputs.servos
        self._springs = [s for s in self.servos if s.stiffness > 0]
        self._mass_kg = float(self._skel.getMass())
        self._gravity_W = self._world.getGravity()
        self.rotors: dict[str, Rotor] = self.inputs.rotors
        """A :class:`~.powertrain.Rotor` for every thruster flying its ``<propeller>``, by name."""
        limit2 = np.full(len(self.position_names), max_rate_radps**2)
        if not self.model.fixed_base:
            limit2[[3, 4, 5] if not planar else [0, 1]] = max_speed_mps**2
        self._inv_limit2 = 1.0 / limit2
        self._loads_valid = False
        self._strip_pass = kernel.strip_pass
        self._v_next: np.ndarray | None = None
        self._have_loads = False
        self._zeros = np.zeros(len(self.wings))
        self.reset()

    # --- construction -------------------------------------------------------------------------

    def _joint_tree(self) -> tuple[np.ndarray, np.ndarray]:
        """The joint tree ``(tree_i, tree_f)`` for :func:`.kernel.kinematics` (layout in
        :mod:`.kernel`), read from the DART skeleton: each body's parent, joint kind, dof,
        ``X_PJ`` and axis."""
        K = self._kernel
        n = len(self._bodies)
        index = {bn.getName(): b for b, bn in enumerate(self._bodies)}
        tree_i = np.zeros((n, 3), dtype=np.int64)
        tree_f = np.zeros((n, 15))
        root = self.built.root_joint
        if self.model.fixed_base:
            kind = K.WELD
            X = root.getTransformFromParentBodyNode().matrix()
            tree_f[0, :9], tree_f[0, 9:12] = X[:3, :3].reshape(-1), X[:3, 3]
        elif self.planar:
            kind = K.PLANAR
            tree_f[0, 0:3] = root.getTranslationalAxis1()
            tree_f[0, 3:6] = root.getTranslationalAxis2()
            tree_f[0, 12:15] = root.getRotationalAxis()
        else:
            kind = K.FREE
        tree_i[0] = (-1, kind, 0)
        for b, bn in enumerate(self._bodies):
            joint = bn.getParentJoint()
            frames = [joint.getTransformFromChildBodyNode().matrix()]
            if b == 0 and kind != K.WELD:
                frames.append(joint.getTransformFromParentBodyNode().matrix())
            if not all(np.array_equal(X, np.eye(4)) for X in frames):
                raise SimulationError(f"link '{bn.getName()}': its joint frame is not the link "
                                      "frame, which the simulator's kinematics assume")
            if b == 0:
                continue
            X = joint.getTransformFromParentBodyNode().matrix()
            joint_kind = {"RevoluteJoint": K.REVOLUTE, "PrismaticJoint": K.PRISMATIC}[
                joint.getType()]
            tree_i[b] = (index[bn.getParentBodyNode().getName()], joint_kind,
                         joint.getIndexInSkeleton(0))
            tree_f[b, :9], tree_f[b, 9:12] = X[:3, :3].reshape(-1), X[:3, 3]
            tree_f[b, 12:15] = joint.getAxis()
        return tree_i, tree_f

    # --- inputs -------------------------------------------------------------------------------

    @property
    def input(self) -> np.ndarray:
        """The current input, clamped to each channel's limits."""
        return self.inputs.u.copy()

    def input_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` of every input, as applied: the channels' limits, or ±effort for a
        torque-driven joint (copies, in ``input_names`` order)."""
        return self.inputs.lower.copy(), self.inputs.upper.copy()

    def set_input(self, u: InputLike) -> None:
        """Apply ``u`` (clamped) without stepping: what :meth:`step` would hold next."""
        self._apply_inputs(self.inputs.vector(u))

    def _apply_inputs(self, u: np.ndarray, force: bool = False) -> None:
        """Clamp and apply ``u`` (:meth:`.inputs.Inputs.apply`); a change makes the loads stale
        and says whether the pass needs its per-row inputs first (:meth:`_prepare_pass`)."""
        if self.inputs.apply(u, self.time_s, force):
            self._loads_valid = False
            self._before_pass = bool(self._air_per_step or self._ground_effect
                                     or self.inputs.rotor_list)

    # --- state --------------------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        return float(self._world.getTime())

    @property
    def state(self) -> State:
        """The current state (a copy)."""
        return State(self.time_s, self._skel.getPositions(), self._skel.getVelocities())

    def initial_state(
        self,
        speed_mps: float = 0.0,
        rpy_rad: Sequence[float] = (0.0, 0.0, 0.0),
        p_WB_m: Sequence[float] = (0.0, 0.0, 0.0),
        v_WB_W_mps: Sequence[float] | np.ndarray | None = None,
        w_WB_W_radps: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
        joint_positions: Mapping[str, float] | None = None,
    ) -> State:
        """A state from a flight condition of the root link (its origin, not its centre of mass).

        ``rpy_rad`` is the root's attitude in URDF fixed-axis roll-pitch-yaw (pitch about +y, so a
        positive pitch is nose *down*); ``v_WB_W_mps`` defaults to ``speed_mps`` along world +x.
        Joints start at ``joint_positions`` (default 0) at rest. Planar models take pitch only.
        """
        v_W = np.array([speed_mps, 0.0, 0.0]) if v_WB_W_mps is None else np.asarray(v_WB_W_mps, float)
        w_W = np.asarray(w_WB_W_radps, float)
        p = np.asarray(p_WB_m, float)
        roll, pitch, yaw = rpy_rad
        if self.planar and max(abs(roll), abs(yaw), abs(p[1]), abs(v_W[1]), abs(w_W[0]),
                               abs(w_W[2])) > 1e-12:
            raise SimulationError("a planar simulation moves in the x-z plane with pitch only: "
                                  "roll, yaw, y and the out-of-plane rates must be zero")
        unknown = set(joint_positions or {}) - set(self.built.joints)
        if unknown:
            raise SimulationError(f"no moving joint named {', '.join(sorted(unknown))}; the "
                                  f"joints are {', '.join(self.built.joints) or '(none)'}")
        saved = self.state
        self._skel.resetPositions()
        self._skel.resetVelocities()
        root = self.built.root_joint
        if self.model.fixed_base:
            pass  # welded at SimModel.X_WR: no root coordinates to set
        elif self.planar:
            root.setPositions(np.array([p[2], p[0], pitch]))
            root.setVelocities(np.array([v_W[2], v_W[0], w_W[1]]))
        else:
            X = Origin((p[0], p[1], p[2]), (roll, pitch, yaw)).matrix()
            root.setTransform(dart.math.Isometry3(X))
            root.setLinearVelocity(v_W)
            root.setAngularVelocity(w_W)
        for name, value in (joint_positions or {}).items():
            self.built.joints[name].setPosition(0, float(value))
        state = State(0.0, self._skel.getPositions(), self._skel.getVelocities())
        self.set_state(saved)
        return state

    def set_state(self, state: State, keep_history: bool = False) -> None:
        """Put the skeleton in ``state`` (time included); the input is unchanged. ``keep_history``:
        the state continues the flight (another engine's next step), so the downwash keeps its α
        history (its transport lag); otherwise it starts afresh (steady downwash)."""
        q = np.asarray(state.q, float)
        v = np.asarray(state.v, float)
        if q.shape != (self._skel.getNumDofs(),) or v.shape != q.shape:
            raise SimulationError(f"state has {q.size} positions and {v.size} velocities; this "
                                  f"model has {self._skel.getNumDofs()} of each "
                                  f"({', '.join(self.position_names)})")
        self._skel.setPositions(q)
        self._skel.setVelocities(v)
        self._world.setTime(float(state.t_s))
        self._loads_valid = False
        self._v_next = None
        self._field_speed_mps = None
        if not keep_history:
            self.layout.hist_n[0] = 0

    def reset(self, state: State | None = None) -> None:
        """Start again from ``state`` (default: at rest at the origin, level), keeping the input;
        the atmosphere, if any, goes back to its start (same seed); ``warnings`` are cleared."""
        self._skel.clearExternalForces()
        if getattr(self, "atmosphere", None) is not None:
            self.atmosphere.reset()
        self.inputs.fill_batteries()
        self.set_state(state if state is not None else self.initial_state())
        self._apply_inputs(self.inputs.u.copy(), force=True)
        self._clear_warnings()

    def _clear_warnings(self) -> None:
        """A new run: no warning of the last one, and each wing checked again."""
        self.warnings.clear()
        self._warned.clear()
        for lo, hi in self.layout.bank.ranges[:len(self.wings)]:
            self.layout.bank.row_f[lo:hi, self._kernel.R_QS_CHECK] = 1.0

    # --- stepping -----------------------------------------------------------------------------

    def _compute_loads(self) -> None:
        """Every strip's load, α and airspeed, and the generalised force ``Σ Jᵀ·wrench`` of the
        strips and thrusters: one ``getPositions`` and one ``getVelocities`` (the divergence
        check's, after a step) into one compiled pass (:func:`.kernel.strip_pass`, which also
        turns the flow by the downwash, keeps its α history and takes the control-derivative
        increments at each strip's α). Wind fields, propwash, rotors and ground effect need the
        strips' poses first: those run the kinematics before the pass."""
        if self._loads_valid:
            return
        if not self.layout.loaded:
            self._generalised_force = None
            self._loads_valid = True
            return
        q = self._skel.getPositions()
        v = self._v_next
        if v is None:
            v = self._skel.getVelocities()
        else:
            self._v_next = None
        time_s = self.time_s
        if self._before_pass:
            self._prepare_pass(q, v, time_s)
            status = self._strip_pass(*self.layout.pass_given, q, v, *self.layout.pass_buffers, time_s,
                                      *self.layout.pass_history, *self.layout.pass_bodies)
        else:
            status = self._strip_pass(*self.layout.pass_fast, q, v, *self.layout.pass_buffers, time_s,
                                      *self.layout.pass_history, *self.layout.pass_bodies)
        self._have_loads = self.layout.has_wings
        self._generalised_force = self.layout.tau
        if status:
            self._pass_status(status)
        self._loads_valid = True

    def _fastest_wing_mps(self) -> float:
        """The largest airspeed at a wing origin in the last loads (m/s); 0 without wings."""
        if not (self._have_loads and self.wings):
            return 0.0
        return float(self._kernel.largest_of_rows(self.layout.row_out, self.layout.refs, 4))

    def _pass_status(self, status: int) -> None:
        """Act on the status bits of a pass: a load that is not finite stops the run, a wing
        beyond the quasi-steady range is said once."""
        K = self._kernel
        if status & K.NOT_FINITE:
            self._raise_bad_load(self._strip_load)
        load = self._strip_load
        if status & K.BEYOND_QUASI_STEADY and load is not None:
            self._warn_quasi_steady(load.q_hat)

    def _prepare_pass(self, q: np.ndarray, v: np.ndarray, time_s: float) -> None:
        """The kinematics, then the per-row inputs that need them: the rotors' thrust, the air
        at every strip (an atmosphere or propwash, the wind included) and the ground-effect
        factors (:class:`~.air.Air`)."""
        K = self._kernel
        L = self.layout
        K.kinematics(L.tree_i, L.tree_f, int(L.flags[K.F_ROOT]), q, v, L.pose, L.rel, L.vel)
        if self._reference_in_pass:
            self.atmosphere.follow(L.pose)
        if self.inputs.rotor_list:
            self.inputs.update_rotors(self.wind_W_mps, self.atmosphere, time_s)
        if self._air_per_step:
            self.air.fill(time_s)
        if self._ground_effect:
            self.air.apply_ground_effect()

    def rotor_points(self) -> dict[str, Any]:
        """Every rotor's :class:`~.powertrain.RotorPoint` (throttle, rpm, thrust, torque, current,
        state of charge) at the current state and input, by element name."""
        self._compute_loads()
        return {self.thrusters[k].name: rotor.point() for k, rotor in self.inputs.rotor_list}

    def set_state_of_charge(self, name: str, state_of_charge: float) -> None:
        """Set a rotor's battery charge (1 full, 0 empty); ``reset`` fills every battery."""
        self.inputs.set_state_of_charge(name, state_of_charge)
        self._loads_valid = False

    def _discharge(self) -> None:
        """Draw each battery's current of the step just taken; say once when one empties."""
        for name in self.inputs.discharge(self.dt_s):
            self._loads_valid = False
            self.warnings.append(f"thruster '{name}': the battery is empty at t = "
                                 f"{self.time_s:.3f} s: no more thrust")

    @property
    def _strip_load(self) -> StripLoad | None:
        """The strip loads of the last pass (copies), ``None`` before the first."""
        return readouts.strip_load(self.layout) if self._have_loads else None

    def _warn_quasi_steady(self, q_hat: np.ndarray) -> None:
        """Say once per wing that its reduced pitch rate left the quasi-steady range."""
        from .kernel import QUASI_STEADY_LIMIT

        for k, (lo, hi) in enumerate(self.layout.bank.ranges[:len(self.wings)]):
            name = self.wings[k].name
            worst = float(q_hat[lo:hi].max())
            if worst > QUASI_STEADY_LIMIT and name not in self._warned:
                self._warned.add(name)
                self.layout.bank.row_f[lo:hi, self._kernel.R_QS_CHECK] = 0.0  # said once
                self.warnings.append(
                    f"wing '{name}': reduced pitch rate ωc/2V = {worst:.2f} at t = "
                    f"{self.time_s:.3f} s exceeds {QUASI_STEADY_LIMIT}: the quasi-steady "
                    "aerodynamics are beyond their validity (a tumbling or very slow wing)")

    def _raise_bad_load(self, load: StripLoad | None) -> None:
        forces = None if load is None else self.layout.bank.forces_B(load)
        for k, (lo, hi) in enumerate(self.layout.bank.ranges):
            if forces is None or not np.all(np.isfinite(forces[lo:hi])):
                raise DivergenceError(self.time_s, f"force element '{self.layout.bank.wings[k].name}'",
                                      "its airspeed or aerodynamic load is not finite: the state "
                                      "is NaN or infinite; reduce the time step or check the "
                                      "inertias")
        for body, out in zip(self.body_drags, self.layout.body_out, strict=True):
            if not np.all(np.isfinite(out)):
                raise DivergenceError(self.time_s, f"the drag of '{body.name}'",
                                      "its airspeed or load is not finite: the state is NaN or "
                                      "infinite; reduce the time step or check the inertias")
        raise DivergenceError(self.time_s, "the thrust elements", "a thrust is not finite")

    def _apply_loads(self) -> np.ndarray | None:
        """Hand DART this state's loads: effort-capped servo targets and the loaded bodies'
        wrenches as one generalised force added to the joint forces (constant thrust-only
        wrenches are already set, see ``_apply_inputs``). Returns the joint forces as they were,
        for :meth:`_restore_joint_forces` once DART has used the loads (``None``: nothing
        added)."""
        if self.inputs.has_capped_servos:
            self.inputs.cap_servos(self._skel.getPositions().tolist())
        self._compute_loads()
        tau = self._generalised_force
        if tau is None:
            return None
        joint_forces: np.ndarray = self._skel.getForces()
        self._skel.setForces(joint_forces + tau)
        return joint_forces

    def _restore_joint_forces(self, joint_forces: np.ndarray | None) -> None:
        """Take the loads back out of the joint forces (torque-driven servos and any force the
        caller set stay as they were)."""
        if joint_forces is not None:
            self._skel.setForces(joint_forces)

    def step(self, u: InputLike = None) -> None:
        """Advance one time step with input ``u`` (held over the step)."""
        if u is not None:
            self._apply_inputs(self.inputs.vector(u))
        if self.atmosphere is not None:
            if self._field_speed_mps is None:  # the first step from a set state: its own airspeed
                self._compute_loads()
                self._field_speed_mps = self._fastest_wing_mps()
            if self._reference_in_pass:  # the field takes the root from the pass's kinematics
                self.atmosphere.set_airspeed(self._field_speed_mps)
            else:
                root = self._bodies[0]
                self.atmosphere.advance(self.time_s, self.dt_s,
                                        root.getWorldTransform().translation(),
                                        self._field_speed_mps)
            self._loads_valid = False
        joint_forces = self._apply_loads()
        if self.atmosphere is not None:
            # the frozen field moves past at the airspeed of this step's own loads, so reading the
            # loads between steps (element_loads, wing_flow) cannot change the next step
            self._field_speed_mps = self._fastest_wing_mps()
        self._world.step(False)
        if joint_forces is not None:
            self._skel.setForces(joint_forces)
        if self.inputs.rotor_list:
            self._discharge()
        self._loads_valid = False
        v = self._skel.getVelocities()
        self._v_next = v  # the next pass's velocities: nothing else moves the state
        if not self._kernel.within_limits(v, self._inv_limit2):
            self._raise_divergence()

    def accelerations(self, state: State | None = None, u: InputLike = None) -> np.ndarray:
        """Generalised accelerations ``dv/dt`` (``velocity_names`` order) at ``state`` (which the
        simulation is put in; default the current state) and input ``u`` (default the current
        one), with every force applied as a step would, without stepping: for trim and
        linearisation. DART evaluates joint springs (the servos) semi-implicitly, so a servoed
        joint's entry includes its ``dt`` terms; contact impulses are not included."""
        if state is not None:
            self.set_state(state)
        if u is not None:
            self._apply_inputs(self.inputs.vector(u))
        joint_forces = self._apply_loads()
        self._skel.computeForwardDynamics()
        dv: np.ndarray = self._skel.getAccelerations()
        self._restore_joint_forces(joint_forces)
        return dv

    def _raise_divergence(self) -> None:
        """Name what ran away: a non-finite coordinate, or the fastest link and the force element
        with the largest load on it (:func:`.readouts.divergence`)."""
        state = np.concatenate([self._skel.getPositions(), self._skel.getVelocities()])
        raise readouts.divergence(self.time_s, state, self.position_names, self._bodies,
                                  self.body_names, self.max_speed_mps, self._max_rate_radps,
                                  self.layout, self._strip_load)

    def run(self, duration_s: float, controller: InputLike | Callable[[Simulation], InputLike]
            = None, recorder: Recorder | None = None) -> Recorder | None:
        """Step for ``duration_s`` with a constant input or ``controller(sim) -> input`` called
        before every step; ``recorder.record()`` is called at the start and after every step."""
        steps = int(round(duration_s / self.dt_s))
        policy = controller if callable(controller) else None
        if policy is None and controller is not None:
            self._apply_inputs(self.inputs.vector(cast(InputLike, controller)))  # not callable
        if recorder is not None:
            recorder.record()
        for _ in range(steps):
            self.step(policy(self) if policy is not None else None)
            if recorder is not None:
                recorder.record()
        return recorder

    @property
    def alpha_rad(self) -> np.ndarray:
        """α of every wing at its origin (rad, ``wing_names`` order), as of the last loads."""
        if not self._have_loads:
            return self._zeros.copy()
        alpha: np.ndarray = self.layout.row_out[self.layout.refs, 3]
        return alpha

    @property
    def airspeed_mps(self) -> np.ndarray:
        """Airspeed of every wing at its origin (m/s), as of the last loads."""
        if not self._have_loads:
            return self._zeros.copy()
        speed: np.ndarray = self.layout.row_out[self.layout.refs, 4]
        return speed

    # --- per-step access ----------------------------------------------------------------------

    def poses(self) -> dict[str, np.ndarray]:
        """``X_WB`` (4×4) of every body by link name."""
        return {n: bn.getWorldTransform().matrix() for n, bn in zip(self.body_names, self._bodies,
                                                                   strict=True)}

    def root_pose(self) -> np.ndarray:
        """``X_WB`` of the root link."""
        X_WB: np.ndarray = self._bodies[0].getWorldTransform().matrix()
        return X_WB

    def root_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """``(w_WB_W, v_WBo_W)`` of the root link: angular velocity and the velocity of its origin,
        in world."""
        root = self._bodies[0]
        return root.getAngularVelocity(), root.getLinearVelocity()

    def root_rpy_rad(self) -> tuple[float, float, float]:
        """URDF fixed-axis roll, pitch, yaw of the root link (pitch about +y: positive nose down)."""
        return matrix_rpy(self.root_pose()[:3, :3])

    def velocities(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """``(w_WB_W, v_WBo_W)`` of every body: angular velocity and the velocity of its origin,
        both in world."""
        return {n: (bn.getAngularVelocity(), bn.getLinearVelocity())
                for n, bn in zip(self.body_names, self._bodies, strict=True)}

    @property
    def downwash_rad(self) -> dict[str, float]:
        """ε (rad) at the origin of every wing that feels a downwash (its reference row), as of
        the last loads: the angle the kernel lowered its α by (``kernel.downwash_angles``)."""
        if not self._have_loads:
            return {n: 0.0 for n in self.layout.downwash_wings}
        names = list(self.wing_names)
        row_in, refs = self.layout.row_in, self.layout.refs
        return {n: float(row_in[refs[names.index(n)], 3]) for n in self.layout.downwash_wings}

    def wing_flow(self) -> dict[str, tuple[float, float]]:
        """``(alpha_rad, airspeed_mps)`` of every wing at the current state."""
        self._compute_loads()
        alpha, speed = self.alpha_rad, self.airspeed_mps
        return {n: (float(alpha[k]), float(speed[k]))
                for k, n in enumerate(self.wing_names)}

    def element_loads(self) -> dict[str, ElementLoad]:
        """Every force element's load at the current state and input, in world
        (:func:`.readouts.element_loads`: a wing's summed over its strips and panel at the wing
        origin, a body's parasite drag as ``LINK:body``)."""
        self._compute_loads()
        X = self.poses()
        return readouts.element_loads(self.layout, [X[n] for n in self.body_names],
                                      self._strip_load, self.alpha_rad, self.inputs.thrust_B)

    def applied_force_W(self) -> np.ndarray | None:
        """The total force every element applies to the aircraft at the current state and input
        (world, N), read from the root's share of the generalised force the simulator applies
        (a planar root: its x-z part); ``None`` for a welded root."""
        self._compute_loads()
        if self.model.fixed_base:
            return None
        return readouts.applied_force_W(self.layout, self._generalised_force, self.planar)

    @property
    def has_moving_air(self) -> bool:
        """Whether the air moves anywhere (wind, an atmosphere, propwash)."""
        return self._needs_air

    def strip_flow(self) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per wing ``(p_W, air_W, force_W)`` of its strips: centres in world (n × 3), the
        velocity of the air there (wind and propwash, world, m/s) and each strip's force (N):
        what the live view draws."""
        self._compute_loads()
        X = self.poses()
        air = self.air.at_strips(self.time_s) if self._needs_air else None
        return readouts.strip_flow(self.layout, [X[n] for n in self.body_names], air,
                                   self._strip_load)

    def in_contact(self) -> bool:
        """Whether the collision geometry touched the ground in the last step."""
        contacts: int = self._world.getLastCollisionResult().getNumContacts()
        return contacts > 0

    def input_matrix(self) -> np.ndarray:
        """The control-affine map ``B(q)`` (n_v × n_u): generalised force per unit input.

        Thrust columns are ``Jᵀ·axis·scale`` (J the translational Jacobian of the element origin,
        plus the rotational Jacobian times the moment axis for a propellor; a rotor's scale is
        its thrust and torque per unit throttle at the current state); a torque-driven joint
        has a unit column, a servoed joint ``stiffness`` at its dof (the spring's pull per radian
        of command). A control-surface deflection acts through the nonlinear aerodynamics and has
        a zero column: linearise it numerically.
        """
        self._compute_loads()
        return self.inputs.input_matrix(self._bodies, self._skel.getNumDofs())

    def mechanical_energy_J(self) -> float:
        """Kinetic plus gravitational energy of the skeleton plus the servo springs' energy
        (about their current rest positions), in J: what a passive aircraft must not gain."""
        return readouts.mechanical_energy_J(self._skel, self._mass_kg, self._gravity_W,
                                            self._springs)
