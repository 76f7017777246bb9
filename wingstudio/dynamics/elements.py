"""Force elements as objects: wings split into spanwise strips, thrusters, propellors, servos,
and the parasite drag of bodies and drag elements (:class:`DragBody`).

Each element knows its body, its frame ``X_BE`` in that body, its table or scale factors, its
input, and its column of the control-affine map ``B(q)``. The aerodynamic formula is
:func:`strip_load` (the only copy: :func:`wingstudio.dynamics.forces.wing_load` calls it), written
once as the compiled :func:`wingstudio.dynamics.kernel.strip_row`; the simulator evaluates that
once per step for every strip of every wing on every body in one compiled pass over a
:class:`StripBank`.

Frames and signs as ``docs/aero-model.md`` §4 (x forward, y left, z up; a positive rotation about
+y pitches nose *down*; positive C_m is nose up). A strip frame S is its wing's frame W moved along
W's y axis to the strip centre; ``v`` is the velocity of a point relative to the air.

Strips
------
A wing of span b is cut into n equal strips; strip i spans ``η ∈ [η_i, η_{i+1}]`` (η = 2y/b) and
carries the weight ``w_i = ½∫ g(η) dη`` of the spanwise loading ``g`` (mean 1 over ``[−1, 1]``;
elliptic ``g = (4/π)√(1−η²)`` by default, any callable through ``span_loading``), renormalised so
``Σ w_i = 1``. The strip's dimensional coefficients are ``w_i`` times the wing's table at the
strip's own α, from the strip centre's own velocity (body rotation included). One strip at the
wing origin with weight 1 is the single-point model of aero-model.md §4. A wing with a fuselage
carry-over (``Simulation(carry_over=)``) has one more strip past its inner end, over the
carry-over, taking its share of the same loading (:func:`strip_layout`).

Passive form (``passive=True``, the default of the simulator)
-----------------------------------------------------------
A pure couple ``−c_M V² ŷ`` applied where the velocity is not sampled does work on a spinning wing
(``∮ c_M dα ≠ 0`` pumps energy every turn). The passive form applies the strip's normal force at
its centre of pressure ``d = c_M/c_N`` ahead of the quarter chord (clipped to the chord) and builds
lift and drag from the velocity of *that* point, so the force's power ``f·v_cp = −c_D U³ ≤ 0``;
the part of ``c_M`` the clipped lever cannot carry stays a couple; and a quasi-steady pitch-rate
damping moment ``ΔC_m = −(π/4)·q̂``, ``q̂ = ω_y c/(2V)`` (Theodorsen's non-circulatory term about
the quarter chord), whose power ``−(π/16)ρc³b V ω_y² ≤ 0``. At zero rotation both forms give the
same force and moment.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .forces import UniformTable

__all__ = [
    "DEFAULT_MAX_STRIPS",
    "DragBody",
    "SpanLoading",
    "StripBank",
    "StripLoad",
    "Thruster",
    "Wing",
    "body_rows",
    "default_strip_count",
    "drag_bodies",
    "elliptic_loading",
    "roll_source_rows",
    "strip_load",
    "strip_layout",
]

SpanLoading = Callable[[float], float]
"""``g(η)``, the spanwise loading shape over ``η ∈ [−1, 1]`` (mean 1)."""

DEFAULT_MAX_STRIPS = 8
"""The most strips the default count gives a wing (see :func:`default_strip_count`)."""

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(8)


def roll_source_rows(p_R: np.ndarray, own: np.ndarray) -> tuple[int, int] | None:
    """The strip a fin's roll sidewash reads the wing's antisymmetric α at, and its mirror:
    ``(s, m)``, indices into ``p_R`` (every strip centre, root frame at zero joint positions),
    ``s`` the strip of the wing (``own``, a mask) left of the root's x-z plane nearest half the
    wing's largest y there, ``m`` the strip whose centre mirrors it across that plane (within
    1e-6 m); ``None`` without either."""
    left = np.flatnonzero(own & (p_R[:, 1] > 1e-9))
    if left.size == 0:
        return None
    s = int(left[np.argmin(np.abs(p_R[left, 1] - 0.5 * p_R[left, 1].max()))])
    d = np.linalg.norm(p_R - p_R[s] * np.array([1.0, -1.0, 1.0]), axis=1)
    m = int(np.argmin(d))
    return (s, m) if d[m] < 1e-6 else None


def elliptic_loading(eta: float | np.ndarray) -> float | np.ndarray:
    """The elliptic loading ``(4/π)√(1−η²)``, mean 1 over ``η ∈ [−1, 1]``."""
    e = np.clip(np.asarray(eta, dtype=float), -1.0, 1.0)
    loading: float | np.ndarray = 4.0 / math.pi * np.sqrt(1.0 - e * e)
    return loading


def default_strip_count(span_m: float, chord_m: float) -> int:
    """Two strips per unit of aspect ratio ``b/c``, at least 2, at most ``DEFAULT_MAX_STRIPS``."""
    aspect = span_m / chord_m if chord_m > 0 else 1.0
    return int(min(DEFAULT_MAX_STRIPS, max(2, math.ceil(2.0 * aspect))))


def strip_layout(n: int, loading: SpanLoading | None = None, carry_eta: float = 0.0
                 ) -> tuple[np.ndarray, np.ndarray]:
    """``(eta, weight)`` of ``n`` equal strips: centre η of each and its share of the loading
    (summing to 1). ``loading=None`` is elliptic, integrated in closed form. ``carry_eta`` ≠ 0
    adds one strip of that width (in η) past the end η = −1 (``carry_eta < 0``) or η = 1 (> 0):
    the fuselage carry-over of :class:`Wing`, first or last, its share the loading's there
    (a :class:`wingstudio.aero.config_types.SpanLoading` holds its end value beyond ±1; the
    elliptic one is 0 there)."""
    if n < 1:
        raise ValueError(f"a wing needs at least one strip, not {n}")
    edges = np.linspace(-1.0, 1.0, n + 1)
    if carry_eta < 0.0:
        edges = np.concatenate([[-1.0 + carry_eta], edges])
    elif carry_eta > 0.0:
        edges = np.concatenate([edges, [1.0 + carry_eta]])
    if loading is None:
        e = np.clip(edges, -1.0, 1.0)
        primitive = 2.0 / math.pi * (e * np.sqrt(1.0 - e * e) + np.arcsin(e))
        weight = np.diff(primitive)
    else:
        lo, hi = edges[:-1, None], edges[1:, None]
        eta = 0.5 * (lo + hi) + 0.5 * (hi - lo) * _GAUSS_X
        values = np.vectorize(loading, otypes=[float])(eta)
        weight = (0.5 * (hi - lo) * values * _GAUSS_W).sum(axis=1)
    total = float(weight.sum())
    if not (total > 0 and np.all(np.isfinite(weight))):
        raise ValueError("the span loading must be finite with a positive integral over the span")
    return 0.5 * (edges[:-1] + edges[1:]), weight / total


@dataclass
class StripLoad:
    """Loads of strips in their own frames S: α (rad) and airspeed (m/s) at the reference point
    (quarter chord), the force components ``fx_N`` (along x̂_S) and ``fz_N`` (along ẑ_S; a strip
    force has no spanwise part), the moment ``my_Nm`` about ŷ_S at the reference point, and the
    pitch rate and chord behind the reduced pitch rate ``q_hat = |ω_y| c/(2V)``."""

    alpha_rad: np.ndarray
    airspeed_mps: np.ndarray
    fx_N: np.ndarray
    fz_N: np.ndarray
    my_Nm: np.ndarray
    wy_radps: np.ndarray | float
    chord_m: np.ndarray | float

    @property
    def q_hat(self) -> np.ndarray:
        """Reduced pitch rate ``|ω_y| c/(2V)`` of each strip (0 at zero airspeed)."""
        V = self.airspeed_mps
        rate = np.abs(np.broadcast_to(self.wy_radps, V.shape)) * self.chord_m
        q_hat: np.ndarray = np.divide(rate, 2.0 * V, out=np.zeros(V.shape), where=V > 0)
        return q_hat

    def beyond_quasi_steady(self) -> bool:
        """Whether any strip's ``q̂`` exceeds :data:`.kernel.QUASI_STEADY_LIMIT`."""
        from .kernel import QUASI_STEADY_LIMIT

        return bool(np.any(np.abs(self.wy_radps) * self.chord_m
                           > 2.0 * QUASI_STEADY_LIMIT * self.airspeed_mps))

    def force(self, x_hat: np.ndarray, z_hat: np.ndarray) -> np.ndarray:
        """The force vectors (..., 3) in the frame the strip axes ``x_hat``, ``z_hat`` are in."""
        f: np.ndarray = self.fx_N[..., None] * x_hat + self.fz_N[..., None] * z_hat
        return f

    def moment(self, y_hat: np.ndarray) -> np.ndarray:
        """The moment vectors (..., 3) about the reference points, in the frame of ``y_hat``."""
        m: np.ndarray = self.my_Nm[..., None] * y_hat
        return m


def strip_load(
    vx_mps: np.ndarray,
    vz_mps: np.ndarray,
    coefficients: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    wy_radps: np.ndarray | float = 0.0,
    chord_m: np.ndarray | float = 0.0,
    damping: np.ndarray | float = 0.0,
    damping_implicit: np.ndarray | float = 0.0,
    passive: bool = False,
    downwash_rad: np.ndarray | None = None,
) -> StripLoad:
    """Lift, drag and pitching moment of strips (aero-model.md §4), vectorised, in strip frames.

    Args:
        vx_mps, vz_mps: the x and z components, in each strip's frame S, of the velocity of its
            reference point (quarter chord) relative to the air (m/s); the spanwise component
            plays no part.
        coefficients: ``alpha_rad -> (cL, cD, cM)`` dimensional, one value per strip.
        wy_radps: the strip's (its body's) angular velocity about ŷ_S (positive pitches nose
            down); used when ``passive``.
        chord_m: strip chord (m): the lever limits of the centre of pressure, and ``q̂``.
        damping: ``(π/16)ρc³b`` of each strip: the pitch damping moment is ``−damping·V·ω_y``.
        damping_implicit: ``c`` of the linearly implicit damping ``damping·V/(1 + c·V)`` over a
            time step (0: explicit), see :meth:`StripBank.set_implicit_damping`.
        passive: the normal force at the centre of pressure with the velocity of that point,
            plus the pitch-rate damping (module docstring); ``False`` is the single-point form.
        downwash_rad: downwash ε lowering each strip's α (the angle its section works at; its
            force stays on the strip's own relative wind, see ``kernel.strip_flow``).

    In S, lift ``cL·V·(v_xz × ŷ) = cL·V·(−v_z, 0, v_x)``, drag ``−cD·V·(v_x, 0, v_z)``, moment
    ``−cM·V²`` about ŷ (positive C_m nose up, a rotation about −ŷ).

    The formula itself is the compiled :func:`wingstudio.dynamics.kernel.strip_row` (and
    ``strip_flow`` for α), which the simulator's per-step pass calls for every strip; arguments
    broadcast together, and the results have their shape.
    """
    from . import kernel

    args = [np.asarray(x, dtype=float) for x in (vx_mps, vz_mps, wy_radps, chord_m, damping,
                                                 damping_implicit)]
    eps = np.asarray(0.0 if downwash_rad is None else downwash_rad, dtype=float)
    shape = np.broadcast_shapes(eps.shape, *(a.shape for a in args))

    def flat(x: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), shape)).reshape(-1)

    vx, vz, wy, chord, damp, implicit = (flat(a) for a in args)
    alpha, V, ux, uz = kernel.strip_flow_array(vx, vz, flat(eps), downwash_rad is not None)
    cL, cD, cM = (flat(c) for c in coefficients(alpha.reshape(shape)))
    fx, fz, my = kernel.strip_forces_array(alpha, V, ux, uz, cL, cD, cM, wy, chord, damp, implicit,
                                           passive)
    return StripLoad(alpha.reshape(shape), V.reshape(shape), fx.reshape(shape), fz.reshape(shape),
                     my.reshape(shape), wy_radps, chord_m)


@dataclass(eq=False)  # identity: a wing and its panel share a name, and arrays do not compare
class Wing:
    """A wing (or a control surface's deflected panel) on body ``body``: its strips in the body.

    ``X_BE`` is the wing frame (quarter chord; x forward, y along the span, z up) in the body
    frame; ``table`` the wing's dimensional ``UniformTable``; ``eta``/``weight`` the strip
    layout (:func:`strip_layout`). The strip centres are ``X_BE·(0, η·b/2, 0)``; every strip shares
    the wing's axes. A ``panel`` is the control surface hinged at the trailing edge, a second
    ``Wing`` whose pose follows input ``panel_input`` (Drake's flat-plate panel model); a
    ``control`` is instead the configuration analysis's derivatives of the surface
    (``wingstudio.aero.config_types.ControlDerivatives``): the wing's own strips then carry the
    increments of :func:`wingstudio.aero.control_surfaces.control_surface_coefficients` at their α and
    the deflection of input ``control_input`` (AVL's derivatives at small deflections, blended into
    the same flat-plate panel at large ones), and there is no panel.
    """

    name: str
    body: int
    X_BE: np.ndarray
    table: UniformTable
    chord_m: float
    span_m: float
    eta: np.ndarray
    weight: np.ndarray
    rho_kg_m3: float
    panel: Wing | None = None
    panel_input: int | None = None
    control: object | None = None
    control_input: int | None = None
    damping_scale: float = 1.0
    """The identified factor on the quasi-steady pitch damping (``pitch_damping_scale``,
    ``model.corrections``; positive, so the damping stays dissipative)."""
    carry_eta: float = 0.0
    """The fuselage carry-over (:func:`strip_layout`'s ``carry_eta``): the configuration
    analysis's AVL surface reaches the root's x-z plane past this wing's inner end (a wing on
    each side of a fuselage), and that part of the lift the wing's table carries
    (``avl_area_m2``) flies on one strip there, at the air the carry-over moves in, instead of
    spread over the wing's own span."""

    @property
    def p_BS(self) -> np.ndarray:
        """(n, 3) strip centres in the body frame."""
        p: np.ndarray = self.X_BE[:3, 3] + np.outer(0.5 * self.span_m * self.eta, self.X_BE[:3, 1])
        return p

    @property
    def own_strips(self) -> int:
        """The strips over the wing's own span (all but the carry-over strip, if any)."""
        return len(self.eta) - (self.carry_eta != 0.0)

    @property
    def damping(self) -> np.ndarray:
        """``(π/16)ρc³·b_i`` of each strip (times :attr:`damping_scale`): its pitch damping
        moment per ``V·ω_y``; ``b_i`` the wing's own span over its :attr:`own_strips`, 0 on the
        carry-over strip (the wing's pitch damping is its chord over its own span)."""
        damping = np.full(len(self.eta), self.damping_scale * math.pi / 16.0 * self.rho_kg_m3
                          * self.chord_m**3 * self.span_m / self.own_strips)
        if self.carry_eta != 0.0:  # the carry-over strip, first or last
            damping[0 if self.carry_eta < 0.0 else -1] = 0.0
        return damping

    def coefficients(self, alpha_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The wing table's ``(cL, cD, cM)`` at each strip's α, times the strip weights."""
        cL, cD, cM = self.table(alpha_rad)
        return cL * self.weight, cD * self.weight, cM * self.weight

    def load(self, v_BoA_B: np.ndarray, w_B: np.ndarray, passive: bool = True
             ) -> tuple[np.ndarray, np.ndarray]:
        """This wing's total force and moment about the body origin, in the body frame, from the
        body origin's velocity relative to still air ``v_BoA_B`` and the body rate ``w_B`` (the
        simulator evaluates every wing at once, with wind and propwash, in a :class:`StripBank`)."""
        p = self.p_BS
        v = np.asarray(v_BoA_B, float) + np.cross(np.asarray(w_B, float), p)
        x_hat, y_hat, z_hat = self.X_BE[:3, 0], self.X_BE[:3, 1], self.X_BE[:3, 2]
        load = strip_load(v @ x_hat, v @ z_hat, self.coefficients, wy_radps=float(w_B @ y_hat),
                          chord_m=self.chord_m, damping=self.damping, passive=passive)
        f = load.force(x_hat, z_hat)
        return f.sum(axis=0), (np.cross(p, f) + load.moment(y_hat)).sum(axis=0)


@dataclass(eq=False)  # an element is an object: compared by identity
class Thruster:
    """A thrust or propellor element: force ``scale_thrust·u`` along ``axis_B`` at ``X_BE``'s
    origin and (propellor) moment ``scale_moment·u`` about the axis, ``u`` its clamped input."""

    name: str
    body: int
    X_BE: np.ndarray
    axis_B: np.ndarray
    scale_thrust: float
    scale_moment: float
    input_index: int
    disc_radius_m: float | None = None

    def load(self, u: float) -> tuple[np.ndarray, np.ndarray]:
        """``(f_B, m_B)``: force at the element origin and moment about it, in the body frame."""
        return self.scale_thrust * u * self.axis_B, self.scale_moment * u * self.axis_B

    def input_column(self, J_W: np.ndarray, R_WB: np.ndarray) -> np.ndarray:
        """Generalised force per unit input, from the world Jacobian ``J_W`` (6 × dependent dofs,
        angular rows first) of the element origin."""
        axis_W = R_WB @ self.axis_B
        column: np.ndarray = J_W[3:].T @ axis_W * self.scale_thrust + J_W[:3].T @ axis_W * self.scale_moment
        return column


@dataclass(eq=False)  # an element is an object: compared by identity
class DragBody:
    """A drag that follows its own flow, at point ``p_BC`` of DART body ``body``: the parasite
    drag of a link's shapes (``kind == "body"``, ``wingstudio.aero.bodies``: the axial drag area
    along the axis ``R_BA[:, 0]``, the cross-flow ones along ``R_BA[:, 1]`` and ``R_BA[:, 2]``)
    or a drag element (``kind == "drag"``, its C_D·A in ``free_area_m2``, the same in every
    direction). Areas in m²; the formula is :func:`wingstudio.dynamics.kernel.body_row`."""

    name: str
    kind: str
    body: int
    p_BC: np.ndarray
    R_BA: np.ndarray
    axial_area_m2: float = 0.0
    crossflow_areas_m2: tuple[float, float] = (0.0, 0.0)
    free_area_m2: float = 0.0

    def force_B(self, v_CA_B: np.ndarray, rho_kg_m3: float) -> np.ndarray:
        """The force (N, body frame) with the point moving at ``v_CA_B`` (..., 3) relative to the
        air (body frame, m/s): the compiled formula, row for row."""
        from . import kernel

        v = np.asarray(v_CA_B, float)
        rows = np.ascontiguousarray(v.reshape(-1, 3))
        table = np.repeat(body_rows([self], rho_kg_m3)[1], len(rows), axis=0)
        force: np.ndarray = kernel.body_forces_array(rows, table).reshape(v.shape)
        return force


def drag_bodies(model: Any, body_index: Callable[[str, str], int], found: Any) -> list[DragBody]:
    """The parasite drag of every body in ``found`` (a ``wingstudio.aero.bodies.BodySet`` of
    the ``SimModel`` ``model``) and of every drag element of ``model``, each on the body index
    ``body_index(body name, element name)`` gives."""
    out = [DragBody(b.name, "body", body_index(b.geometry.body, b.name), b.geometry.p_BC,
                    b.geometry.R_BA, b.axial_area_m2, b.crossflow_areas_m2) for b in found.bodies]
    for d in model.drags:
        X = np.asarray(d.X_BD, float)
        out.append(DragBody(d.element.name, "drag", body_index(d.body, d.element.name),
                            X[:3, 3].copy(), X[:3, :3].copy(), free_area_m2=d.element.cd_area_m2))
    return out


def body_rows(bodies: list[DragBody], rho_kg_m3: float) -> tuple[np.ndarray, np.ndarray]:
    """``(body_i, body_f)`` of :func:`wingstudio.dynamics.kernel.body_pass` for ``bodies``."""
    from . import kernel as K

    body_i = np.array([[b.body] for b in bodies], dtype=np.int64).reshape(-1, 1)
    body_f = np.zeros((len(bodies), K.BODY_F_COLUMNS))
    half_rho = 0.5 * rho_kg_m3
    for r, b in enumerate(bodies):
        body_f[r, K.B_P:K.B_P + 3] = b.p_BC
        for column, k in ((K.B_A, 0), (K.B_E1, 1), (K.B_E2, 2)):
            body_f[r, column:column + 3] = b.R_BA[:, k]
        body_f[r, K.B_AXIAL] = half_rho * b.axial_area_m2
        body_f[r, K.B_CROSS1] = half_rho * b.crossflow_areas_m2[0]
        body_f[r, K.B_CROSS2] = half_rho * b.crossflow_areas_m2[1]
        body_f[r, K.B_ISO] = half_rho * b.free_area_m2
    return body_i, body_f


@dataclass(eq=False)  # an element is an object: compared by identity
class Servo:
    """An actuated joint: a servo (implicit spring ``stiffness`` to ``gain`` × the commanded
    angle, damper ``damping``, pull capped at ``effort``) or, with ``stiffness == 0``, a torque
    drive. ``gain`` is the linkage's identified effectiveness (``model.corrections``; 1: the joint
    reaches the command); a torque drive ignores it."""

    name: str
    joint: Any  # a dartpy Joint (dartpy has no stubs)
    input_index: int
    dof: int
    stiffness: float
    damping: float
    effort: float
    gain: float = 1.0

    def apply(self, u: float) -> None:
        """Set the servo's command: the spring's rest position (gain × u), or the joint torque."""
        if self.stiffness > 0:
            self.joint.setRestPosition(0, self.gain * u)
        else:
            self.joint.setForce(0, u)

    def input_column(self, n_v: int) -> np.ndarray:
        """Generalised force per unit input: the spring's pull per radian of command at its dof
        (stiffness × gain), or 1 for a torque drive."""
        col = np.zeros(n_v)
        col[self.dof] = self.stiffness * self.gain if self.stiffness > 0 else 1.0
        return col

    def spring_energy_J(self, q: float, u: float) -> float:
        """Potential energy of the servo spring at joint position ``q`` and command ``u``."""
        return 0.5 * self.stiffness * (q - u) ** 2


@dataclass
class StripBank:
    """Every strip of every wing, stacked in the packed arrays of the compiled per-step pass
    (:func:`wingstudio.dynamics.kernel.strip_pass`; the layouts are in :mod:`.kernel`).

    Rows ``[start, stop)`` of ``ranges[k]`` belong to wing ``wings[k]``; a wing's reference row
    (its origin, weight 0) is ``refs[k]``: the α and airspeed the simulator reports. ``bodies``
    are the loaded bodies (skeleton indices). ``row_i``/``row_f`` hold each row's body, table
    nodes, centre ``p_BS``, axes, chord, weight, damping and ground-effect factors; ``nodes``
    every table's node values and steps.
    """

    wings: list[Wing]
    passive: bool
    body: np.ndarray = field(init=False)
    ranges: list[tuple[int, int]] = field(init=False)
    refs: np.ndarray = field(init=False)
    bodies: list[int] = field(init=False)
    row_i: np.ndarray = field(init=False)
    row_f: np.ndarray = field(init=False)
    nodes: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        from . import kernel as K

        self.ranges = []
        rows = 0
        for w in self.wings:
            self.ranges.append((rows, rows + len(w.eta)))
            rows += len(w.eta)
        self.refs = np.arange(rows, rows + len(self.wings))
        per_wing = [(w, len(w.eta)) for w in self.wings] + [(w, 1) for w in self.wings]

        self.body = np.array([w.body for w, n in per_wing for _ in range(n)], dtype=int)
        self.bodies = sorted(set(self.body.tolist()))
        self.chord = np.array([w.chord_m for w, n in per_wing for _ in range(n)])
        self.weight = np.concatenate([w.weight for w in self.wings] + [np.zeros(len(self.wings))])
        self.damping = np.concatenate([w.damping for w in self.wings] +
                                      [np.zeros(len(self.wings))])
        tables: list[UniformTable] = []
        for w in self.wings:
            if not any(w.table is t for t in tables):
                tables.append(w.table)
        offsets, start = [], 0
        for t in tables:
            offsets.append(start)
            start += t._nodes.shape[1]
        nodes = (np.concatenate([t._nodes for t in tables], axis=1)
                 if tables else np.zeros((3, 2)))
        # node values and the step to the next node
        self.nodes = np.ascontiguousarray(np.vstack([nodes, np.diff(nodes, axis=1,
                                                                    append=nodes[:, -1:])]))
        which = [next(i for i, t in enumerate(tables) if t is w.table) for w in self.wings]
        per_row = [which[k] for k, w in enumerate(self.wings) for _ in w.eta] + which
        n = len(self.body)
        self.row_i = np.zeros((n, 3), dtype=np.int64)
        self.row_i[:, 0] = self.body
        self.row_i[:, 1] = [offsets[i] for i in per_row]
        self.row_i[:, 2] = [tables[i]._nodes.shape[1] - 2 for i in per_row]
        self.row_f = np.zeros((n, K.ROW_F_COLUMNS))
        self.row_f[:, K.R_CHORD] = self.chord
        self.row_f[:, K.R_WEIGHT] = self.weight
        self.row_f[:, K.R_DAMPING] = self.damping
        self.row_f[:, K.R_INV_STEP] = [tables[i].inv_step_per_rad for i in per_row]
        self.row_f[:, K.R_LIFT_FACTOR] = 1.0
        self._build_controls()
        self.update_geometry()

    def _build_controls(self) -> None:
        """Rows of the wings that carry control derivatives, with each row's derivatives, its
        dimensional scale ``½ρS·w_i`` (and ``·c`` for the moment) and its input index."""
        rows, derivs, scale, chord, inputs = [], [], [], [], []
        for k, w in enumerate(self.wings):
            if w.control is None:
                continue
            lo, hi = self.ranges[k]
            rows.append(np.arange(lo, hi))
            derivs += [w.control] * (hi - lo)
            scale.append(0.5 * w.rho_kg_m3 * w.chord_m * w.span_m * w.weight)
            chord += [w.chord_m] * (hi - lo)
            inputs += [w.control_input] * (hi - lo)
        self._control_rows = np.concatenate(rows) if rows else None
        if self._control_rows is None:
            return
        self._control = _StackedControls(
            np.array([d.flap_chord_ratio for d in derivs]),  # type: ignore[attr-defined]
            np.array([d.dCL_ddelta_per_rad for d in derivs]),  # type: ignore[attr-defined]
            np.array([d.dCD_ddelta_per_rad for d in derivs]),  # type: ignore[attr-defined]
            np.array([d.dCm_ddelta_per_rad for d in derivs]),  # type: ignore[attr-defined]
            np.array([getattr(d, "drake_panel", False) for d in derivs]))
        self._control_scale = np.concatenate(scale)
        self._control_chord = np.array(chord)
        self._control_inputs = np.array(inputs, dtype=int)
        self._control_delta = np.zeros(len(self._control_rows))
        from . import kernel as K

        # the same per row for the pass, which takes them at each row's α (kernel.control_increments)
        control = self._control
        f = self.row_f
        f[self._control_rows, K.R_CONTROL] = np.where(control.drake_panel, K.CONTROL_DRAKE,
                                                      K.CONTROL_FLAP)
        for column, values in ((K.R_FLAP_RATIO, control.flap_chord_ratio),
                               (K.R_DCL, control.dCL_ddelta_per_rad),
                               (K.R_DCD, control.dCD_ddelta_per_rad),
                               (K.R_DCM, control.dCm_ddelta_per_rad),
                               (K.R_CONTROL_SCALE, self._control_scale),
                               (K.R_CONTROL_CHORD, self._control_chord)):
            f[self._control_rows, column] = values

    @property
    def has_controls(self) -> bool:
        """Whether some rows carry control-derivative increments."""
        return self._control_rows is not None

    def set_deflections(self, u: np.ndarray) -> None:
        """The deflections (rad) of the derivative-model control surfaces from input vector
        ``u`` (no-op without them)."""
        if self._control_rows is not None:
            from . import kernel as K

            self._control_delta = np.asarray(u, float)[self._control_inputs]
            self.row_f[self._control_rows, K.R_DELTA] = self._control_delta

    def increments_depend_on_alpha(self) -> bool:
        """Whether some derivative-model deflection exceeds
        :data:`~wingstudio.aero.control_surfaces.LINEAR_DEFLECTION_RAD` or deflects Drake's
        linearised panel: up to it the increments of
        :func:`~wingstudio.aero.control_surfaces.control_surface_coefficients` are the derivatives
        times δ, the same at every α (the flat-plate panel's weight is 0); Drake's panel's
        change with α."""
        from wingstudio.aero.control_surfaces import LINEAR_DEFLECTION_RAD

        if self._control_rows is None:
            return False
        delta = np.abs(self._control_delta)
        return bool(np.any(delta > LINEAR_DEFLECTION_RAD)
                    or np.any((delta > 0.0) & self._control.drake_panel))

    def update_geometry(self) -> None:
        """Recompute the strip centres and axes (after a deflection) into ``row_f``."""
        from . import kernel as K

        p = [w.p_BS for w in self.wings] + [w.X_BE[:3, 3][None] for w in self.wings]
        self.p_BS = np.concatenate(p) if p else np.zeros((0, 3))
        R = [np.broadcast_to(w.X_BE[:3, :3], (len(w.eta), 3, 3)) for w in self.wings] + \
            [w.X_BE[:3, :3][None] for w in self.wings]
        R_BS = np.concatenate(R) if R else np.zeros((0, 3, 3))
        self.axes = (R_BS[:, :, 0].copy(), R_BS[:, :, 1].copy(), R_BS[:, :, 2].copy())
        self.row_f[:, K.R_P:K.R_P + 3] = self.p_BS
        for column, axis in zip((K.R_X, K.R_Y, K.R_Z), self.axes, strict=True):
            self.row_f[:, column:column + 3] = axis

    def control_increments(self, alpha_rad: np.ndarray, out: np.ndarray) -> None:
        """Write each controlled row's dimensional share of
        :func:`~wingstudio.aero.control_surfaces.control_surface_coefficients` (the one formula of
        a flap's increments) at the row's α (``alpha_rad``, every row) and its surface's
        deflection into ``out`` (rows × 3: ΔcL, ΔcD, ΔcM): once per input where they do not
        depend on α; where they do, the pass takes the same formula at every row's α itself
        (``kernel.control_increments``, from the columns ``_build_controls`` and
        :meth:`set_deflections` fill)."""
        from wingstudio.aero.control_surfaces import control_surface_coefficients

        rows = self._control_rows
        if rows is None:
            return
        dL, dD, dM = control_surface_coefficients(alpha_rad[rows], self._control_delta,
                                                  self._control)  # type: ignore[arg-type]
        out[rows, 0] = dL * self._control_scale
        out[rows, 1] = dD * self._control_scale
        out[rows, 2] = dM * self._control_scale * self._control_chord

    def set_ground_effect(self, lift_factor: np.ndarray, drag_induced: np.ndarray) -> None:
        """Per-row ground-effect lift factor and the coefficient of ``cL²`` removed from drag
        (``(1 − f_D)/(π·AR·½ρS·w_i)`` per strip)."""
        from . import kernel as K

        self.row_f[:, K.R_LIFT_FACTOR] = lift_factor
        self.row_f[:, K.R_DRAG_INDUCED] = drag_induced

    def set_implicit_damping(self, dt_s: float, inertia_kgm2: np.ndarray) -> None:
        """Integrate the pitch damping linearly implicitly over a step of ``dt_s``: each row's
        damping ``k·V`` becomes ``k·V/(1 + dt·K·V/I)``, ``I`` its body's moment of inertia about
        the strip's ŷ through the centre of mass and ``K`` the summed damping of the body's rows
        (a stiff damper on a 1e-5 kg elevator would otherwise overshoot within one step)."""
        from . import kernel as K

        total = np.zeros(int(self.body.max()) + 1 if len(self.body) else 0)
        np.add.at(total, self.body, self.damping)
        with np.errstate(divide="ignore"):
            self.row_f[:, K.R_IMPLICIT] = dt_s * total[self.body] / np.asarray(inertia_kgm2,
                                                                                dtype=float)

    def forces_B(self, load: StripLoad) -> np.ndarray:
        """(rows, 3) strip forces in their body frames."""
        return load.force(self.axes[0], self.axes[2])

    def moments_B(self, load: StripLoad) -> np.ndarray:
        """(rows, 3) strip moments about their centres, in their body frames."""
        return load.moment(self.axes[1])


@dataclass(frozen=True)
class _StackedControls:
    """Control derivatives stacked per strip row (the fields
    ``control_surface_coefficients`` reads, as arrays)."""

    flap_chord_ratio: np.ndarray
    dCL_ddelta_per_rad: np.ndarray
    dCD_ddelta_per_rad: np.ndarray
    dCm_ddelta_per_rad: np.ndarray
    drake_panel: np.ndarray


def make_wing(name: str, body: int, X_BE: np.ndarray, table: UniformTable, chord_m: float,
              span_m: float, strips: int | None, loading: SpanLoading | None,
              rho_kg_m3: float, carry_m: float = 0.0) -> Wing:
    """A :class:`Wing` with ``strips`` strips (``None``: :func:`default_strip_count`) over its
    span, and one more over its fuselage carry-over ``carry_m`` (m along its y axis past its +y
    end, negative past its −y end; 0: none). The carry-over strip needs a span loading (the
    configuration's, which holds its root value beyond the end: the elliptic default is 0 there
    and would give it no lift) and more than one strip (``strips=1`` is the single-point model
    of aero-model.md §4): without either the wing has none, its table's lift spread over its own
    span as before the carry-over strips."""
    n = default_strip_count(span_m, chord_m) if strips is None else int(strips)
    carry_eta = 2.0 * float(carry_m) / float(span_m) if loading is not None and n > 1 else 0.0
    eta, weight = strip_layout(n, loading, carry_eta)
    return Wing(name, body, np.asarray(X_BE, float), table, float(chord_m), float(span_m), eta,
                weight, float(rho_kg_m3), carry_eta=carry_eta)


def strips_option(strips: int | Mapping[str, int] | None, name: str) -> int | None:
    """The strip count for wing ``name`` from the simulator's ``strips`` option."""
    if isinstance(strips, Mapping):
        return strips.get(name)
    return strips
