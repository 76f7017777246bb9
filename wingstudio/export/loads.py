"""WingStudio's element loads for other engines: the one place the export layer calls the load formula.

Every exporter that applies WingStudio's aerodynamics inside another engine (the pydrake
``TabulatedWing``, the MuJoCo callback, the JSBSim table builder) goes through
:class:`ElementLoads`; the formulas themselves live in :mod:`wingstudio.dynamics`
(``elements.strip_load``, ``forces.wing_load``, ``thrust_force``, ``propellor_wrench``,
``control_surface_pose``, ``elements.DragBody.force_B``) and are called only from
:meth:`ElementLoads.strip_load`, :meth:`ElementLoads.surface_load`,
:meth:`ElementLoads.surface_pose_B`, :meth:`ElementLoads.thruster_wrench_B` and
:meth:`ElementLoads.drag_force_B` below. The bodies' parasite drag and the drag elements
(:class:`LoadDrag`) are the simulator's own (``Simulation.body_drags``), or found as it finds them
(``wingstudio.aero.bodies``).

A surface is flown at one point (its origin, the single-point form of aero-model.md §4) or, when
it carries :class:`LoadStrips`, at the simulator's own spanwise strips: their centres, their
shares of the configuration's span loading and their pitch damping are read from the
simulator's :class:`wingstudio.dynamics.elements.Wing` (:meth:`ElementLoads.from_simulation`),
never laid out again here, and each strip gets its own flow (body rotation included).

Frames (monogram notation): W world (z up), B a body (its link frame), S a lifting surface's wing
frame (quarter chord, x forward, y left, z up), Bo the body origin. ``V_WB = (w_WB_W, v_WBo_W)`` is
a body's angular velocity and the velocity of its origin, both in world. Wind is the velocity of
the air in world.

Example::

    >>> import numpy as np
    >>> from wingstudio.dynamics import Simulation
    >>> from wingstudio.model import Document
    >>> doc = Document.load("sample_models/glider/glider.urdf")
    >>> loads = ElementLoads.from_model(doc.simulation_view())     # one point per surface
    >>> sim = Simulation(doc)
    >>> sim.reset(sim.initial_state(speed_mps=10.0, rpy_rad=(0.0, -0.05, 0.0)))
    >>> sim.step()
    >>> X_WB, V_WB = sim.poses(), sim.velocities()
    >>> F = loads.body_wrenches_W(X_WB, V_WB, sim.input)  # {body: (force_W, moment_W about Bo)}
    >>> sorted(F)
    ['elevator', 'fuselage']
    >>> strips = ElementLoads.from_simulation(sim, passive=False)  # the simulator's own strips
    >>> force_W, moment_W = strips.body_wrenches_W(X_WB, V_WB, sim.input)["fuselage"]
    >>> on_fuselage = sim.element_loads()     # its wing and its own parasite drag: what DART got
    >>> bool(np.allclose(force_W, on_fuselage["wing_force"].force_W + on_fuselage["fuselage:body"].force_W))
    True
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from wingstudio.constants import RHO_KG_M3
from wingstudio.dynamics.elements import DragBody, StripLoad, drag_bodies
from wingstudio.dynamics.elements import strip_load as _strip_load
from wingstudio.dynamics.forces import (
    CoefficientFunction,
    UniformTable,
    WingLoad,
    control_surface_pose,
    propellor_wrench,
    thrust_force,
    wing_load,
)
from wingstudio.model.kinematics import cross3
from wingstudio.model.sim import SimModel
from wingstudio.model.views import Propellor, Thrust

from .common import ExportError

if TYPE_CHECKING:
    from wingstudio.dynamics import Simulation
    from wingstudio.dynamics.elements import Wing

__all__ = ["ElementLoads", "LoadDrag", "LoadStrips", "LoadSurface", "LoadThruster", "resolve_tables"]


@dataclass(frozen=True)
class LoadStrips:
    """A surface's spanwise strips as the simulator flies them (:mod:`wingstudio.dynamics.elements`):
    centres ``p_SoSi_S`` (n × 3) in the surface frame S (quarter chord, along ŷ_S), ``weight``
    (n) each strip's share of the span loading (the surface's table is scaled by it; they sum to
    1), ``chord_m``, ``damping`` (n) each strip's pitch damping per ``V·ω_y`` (``(π/16)ρc³b_i``,
    N·m·s), and ``passive``: the simulator's centre-of-pressure form with that damping (False:
    the single-point form of each strip)."""

    p_SoSi_S: np.ndarray
    weight: np.ndarray
    chord_m: float
    damping: np.ndarray
    passive: bool

    @staticmethod
    def of(wing: Wing, passive: bool) -> LoadStrips:
        """The strips of the simulator's ``wing`` (its ``p_BS``, ``weight`` and ``damping``, moved
        into the wing frame: they then follow a deflected panel's pose)."""
        R_BS, p_BSo = wing.X_BE[:3, :3], wing.X_BE[:3, 3]
        return LoadStrips((np.asarray(wing.p_BS, float) - p_BSo) @ R_BS,
                          np.array(wing.weight, float), float(wing.chord_m),
                          np.array(wing.damping, float), bool(passive))

    @staticmethod
    def single_point() -> LoadStrips:
        """One strip at the surface origin carrying the whole table: aero-model.md §4's
        single-point form."""
        return LoadStrips(np.zeros((1, 3)), np.ones(1), 0.0, np.zeros(1), False)


@dataclass(frozen=True)
class LoadSurface:
    """A lifting surface on a body: a wing (``panel is None``) or the deflected flat-plate panel of
    a ``wing_with_control_surface`` (``panel = (chord_m, control_surface_chord_m)``, its deflection
    the input ``input_index``). ``X_BW`` is the wing's frame in the body; ``key`` names its table
    (``"NAME"`` or ``"NAME:control_surface"``), the whole surface's dimensional coefficients."""

    key: str
    element: str
    body: str
    X_BW: np.ndarray
    table: CoefficientFunction
    panel: tuple[float, float] | None = None
    input_index: int | None = None
    strips: LoadStrips | None = None
    """The simulator's spanwise strips; ``None``: one point at the origin."""


@dataclass(frozen=True)
class LoadThruster:
    """A thrust or propellor element: origin ``p_BT`` and unit axis ``axis_B`` in its body."""

    element: str
    body: str
    p_BT: np.ndarray
    axis_B: np.ndarray
    scale_thrust: float
    scale_moment: float
    lower: float
    upper: float
    input_index: int
    rotor: Any = None
    """The element's ``wingstudio.dynamics.powertrain.Rotor`` when it flies a ``<propeller>``: the
    thrust and reaction torque then come from its rotor solve at the disc's airspeed."""


@dataclass(frozen=True)
class LoadDrag:
    """A body's parasite drag or a drag element on body ``body``: ``drag`` holds its point
    ``p_BC``, axes and drag areas (:class:`wingstudio.dynamics.elements.DragBody`)."""

    element: str
    body: str
    drag: DragBody


def resolve_tables(model: SimModel, tables: Mapping[str, object] | None = None,
                   table_options: Mapping[str, Any] | None = None) -> dict[str, object]:
    """Every surface's coefficient table by key: the given ones as they are (for example an exact
    flat-plate function), the others exactly as the DART simulator builds them."""
    given = dict(tables or {})
    keys = [w.element.name for w in model.wings]
    keys += [f"{w.element.name}:control_surface" for w in model.wings
             if w.element.kind == "wing_with_control_surface"]
    if all(k in given for k in keys):
        return given
    from wingstudio.dynamics import Simulation

    built = Simulation(model, tables=given, table_options=table_options).tables
    return {k: given.get(k, built.get(k)) for k in keys}


class ElementLoads:
    """The aerodynamic surfaces and thrusters of a simulation view, with their tables."""

    def __init__(self, model: SimModel, surfaces: Sequence[LoadSurface],
                 thrusters: Sequence[LoadThruster], drags: Sequence[LoadDrag] = ()) -> None:
        self.model = model
        self.surfaces = list(surfaces)
        self.thrusters = list(thrusters)
        self.drags = list(drags)
        self.input_names = [c.name for c in model.inputs]

    @staticmethod
    def from_model(model: SimModel, tables: Mapping[str, object] | None = None,
                   table_options: Mapping[str, Any] | None = None,
                   body_drag: bool = True) -> ElementLoads:
        """Surfaces, thrusters, bodies and drag elements of ``model`` (``body_drag=False``: no
        bodies, no drag elements, as ``Simulation(body_drag=False)``); ``tables`` as for
        ``Simulation(tables=...)``."""
        resolved = resolve_tables(model, tables, table_options)
        channel = {c.target: i for i, c in enumerate(model.inputs) if c.kind != "joint"}
        surfaces = []
        for w in model.wings:
            e = w.element
            X_BW = np.asarray(w.X_BW, float)
            surfaces.append(LoadSurface(e.name, e.name, w.body, X_BW, _function(resolved[e.name])))
            if e.kind == "wing_with_control_surface":
                key = f"{e.name}:control_surface"
                surfaces.append(LoadSurface(key, e.name, w.body, X_BW, _function(resolved[key]),
                                            (e.chord_m, cast(float, e.control_surface_chord_m)),  # set
                                            channel[e.name]))
        thrusters = []
        for t in model.thrusters:
            te = t.element
            if isinstance(te, Propellor):
                scale_f, scale_m = te.scale_factor_thrust, te.scale_factor_moment
            else:
                scale_f, scale_m = te.scale_factor, 0.0
            axis = np.asarray(t.axis_B, float)
            thrusters.append(LoadThruster(te.name, t.body, np.asarray(t.X_BT, float)[:3, 3].copy(),
                                          axis / np.linalg.norm(axis), scale_f, scale_m,
                                          te.lower_limit, te.upper_limit, channel[te.name],
                                          _rotor(model, te)))
        drags = []
        if body_drag:
            from wingstudio.aero.bodies import body_set

            names = [b.name for b in model.bodies]
            found = drag_bodies(model, lambda body, _element: names.index(body), body_set(model))
            drags = [LoadDrag(d.name, names[d.body], d) for d in found]
        return ElementLoads(model, surfaces, thrusters, drags)

    @staticmethod
    def from_simulation(sim: Simulation, passive: bool,
                        tables: Mapping[str, object] | None = None) -> ElementLoads:
        """Surfaces and thrusters of the simulation ``sim`` flies, each surface with its strips
        (:class:`LoadStrips`, taken from ``sim.wings`` and their control-surface panels) and the
        table ``sim`` flies, or the one ``tables`` gives by key as it is (an exact function);
        ``passive`` as ``sim`` was built with. A wing flying control derivatives on its own
        strips (no panel) is refused: the export carries only the flat-plate panel."""
        given = dict(tables or {})
        loads = ElementLoads.from_model(sim.model, {**sim.tables, **given}, body_drag=False)
        by_key: dict[str, Wing] = {}
        for wing in sim.wings:
            by_key[wing.name] = wing
            if wing.panel is not None:
                by_key[f"{wing.name}:control_surface"] = wing.panel
        surfaces = []
        for s in loads.surfaces:
            if s.key not in by_key:
                raise ExportError(f"{sim.model.base_dir}: model '{sim.model.name}': wing "
                                  f"'{s.element}': the simulation flies its control surface as "
                                  "AVL's flap derivatives on the wing's strips, which the export "
                                  "does not carry (it carries the flat-plate panel: leave the "
                                  "'flap' controls out of the simulation)")
            surfaces.append(dataclasses.replace(s, strips=LoadStrips.of(by_key[s.key], passive)))
        drags = [LoadDrag(d.name, sim.body_names[d.body], d) for d in sim.body_drags]
        return ElementLoads(sim.model, surfaces, loads.thrusters, drags)

    # --- the load formula: the only calls into wingstudio.dynamics' formulas ----------------

    @staticmethod
    def surface_pose_B(surface: LoadSurface, u: Sequence[float] | np.ndarray | None) -> np.ndarray:
        """``X_BS`` of the lifting surface at input ``u`` (a panel moves with its deflection,
        clamped to the model's limits by the caller)."""
        if surface.panel is None:
            return surface.X_BW
        deflection_rad = 0.0 if u is None else float(u[cast(int, surface.input_index)])  # a panel's
        X_BS: np.ndarray = surface.X_BW @ control_surface_pose(surface.panel[0], surface.panel[1],
                                                               deflection_rad)
        return X_BS

    @staticmethod
    def strip_load(surface: LoadSurface, vx_mps: np.ndarray, vz_mps: np.ndarray, wy_radps: float,
                   downwash_rad: float = 0.0) -> StripLoad:
        """The loads of ``surface``'s strips (or its one point) in their strip frames, from each
        strip centre's velocity relative to the air, ``vx_mps``/``vz_mps`` along x̂_S/ẑ_S, and the
        body's rate about ŷ_S (positive pitches nose down): the simulator's strip formula
        (:func:`wingstudio.dynamics.elements.strip_load`) with the surface's table scaled by each
        strip's share of the span loading, its chord and pitch damping, in its form
        (``passive``); ``downwash_rad`` lowers every strip's α (the flow turned by ε)."""
        strips = surface.strips or LoadStrips.single_point()
        table = surface.table

        def coefficients(alpha_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            cL, cD, cM = (np.broadcast_to(c, np.shape(alpha_rad)) for c in table(alpha_rad))
            return cL * strips.weight, cD * strips.weight, cM * strips.weight

        eps = np.full(len(strips.weight), downwash_rad) if downwash_rad else None
        return _strip_load(vx_mps, vz_mps, coefficients, wy_radps=wy_radps,
                           chord_m=strips.chord_m, damping=strips.damping,
                           passive=strips.passive, downwash_rad=eps)

    @staticmethod
    def surface_load(table: CoefficientFunction, R_FS: np.ndarray, v_SoA_F: np.ndarray) -> WingLoad:
        """Lift, drag and pitching moment in frame F of surfaces with orientation ``R_FS``
        (..., 3, 3), their origins moving at ``v_SoA_F`` (..., 3) relative to the air, with
        dimensional coefficients ``table`` (aero-model.md §4): ``wing_load`` is the one-strip,
        single-point adapter of the simulator's strip formula
        (:func:`wingstudio.dynamics.elements.strip_load`), so there is one copy of it."""
        return wing_load(R_FS, v_SoA_F, table)

    @staticmethod
    def thruster_wrench_B(thruster: LoadThruster, u: Sequence[float] | np.ndarray,
                          V_axial_mps: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Force (N) at the thruster origin and moment (N·m), in body axes, at input ``u``: Drake's
        scale factors, or with a rotor its solve at the disc airspeed ``V_axial_mps`` along the
        axis (the simulator's :mod:`wingstudio.dynamics.powertrain`)."""
        value = float(u[thruster.input_index])
        if thruster.rotor is not None:
            from wingstudio.dynamics.powertrain import O_THRUST, O_TORQUE

            out = thruster.rotor.solve(min(max(value, thruster.lower), thruster.upper), V_axial_mps)
            return (float(out[O_THRUST]) * thruster.axis_B,
                    -thruster.rotor.spin_sign * float(out[O_TORQUE]) * thruster.axis_B)
        if thruster.scale_moment != 0.0:
            return propellor_wrench(thruster.axis_B, thruster.scale_thrust, thruster.scale_moment,
                                    value, thruster.lower, thruster.upper)
        return (thrust_force(thruster.axis_B, thruster.scale_thrust, value, thruster.lower,
                             thruster.upper), np.zeros(3))

    @staticmethod
    def drag_force_B(drag: LoadDrag, v_CA_B: np.ndarray) -> np.ndarray:
        """The force (N, body axes) of a body's parasite drag or a drag element whose point moves
        at ``v_CA_B`` (..., 3) relative to the air (body axes): the simulator's formula at the
        tables' density."""
        return drag.drag.force_B(v_CA_B, RHO_KG_M3)

    def drag_wrenches_W(self, X_WB: Mapping[str, np.ndarray],
                        V_WB: Mapping[str, tuple[np.ndarray, np.ndarray]], wind_W: np.ndarray
                        ) -> list[tuple[LoadDrag, np.ndarray, np.ndarray]]:
        """``(drag, p_WC, force_W at C)`` of every body drag and drag element, its body at pose
        ``X_WB`` moving at ``V_WB``, in the constant wind ``wind_W``."""
        out = []
        for d in self.drags:
            X = X_WB[d.body]
            R = X[:3, :3]
            p_WC = X[:3, 3] + R @ d.drag.p_BC
            w_W, v_W = (np.asarray(x, float) for x in V_WB[d.body])
            v_CA_W = v_W + cross3(w_W, p_WC - X[:3, 3]) - np.asarray(wind_W, float)
            out.append((d, p_WC, R @ self.drag_force_B(d, R.T @ v_CA_W)))
        return out

    # --- composed ------------------------------------------------------------------------------

    def clamp(self, u: Sequence[float] | np.ndarray | None) -> np.ndarray:
        """``u`` (default zeros) clamped to every channel's limits."""
        lower = np.array([c.lower for c in self.model.inputs], float)
        upper = np.array([c.upper for c in self.model.inputs], float)
        vec = np.zeros(len(lower)) if u is None else np.asarray(u, float).reshape(-1)
        return np.clip(vec, lower, upper)

    def surface_flow(self, surface: LoadSurface, X_WB: np.ndarray,
                     V_WB: tuple[np.ndarray, np.ndarray], wind_W: np.ndarray) -> tuple[float, float]:
        """``(α rad, airspeed m/s)`` of one surface at its origin, its body at pose ``X_WB``
        moving at ``V_WB``."""
        X_WS = X_WB @ self.surface_pose_B(surface, None)
        v_W = V_WB[1] + cross3(V_WB[0], X_WS[:3, 3] - X_WB[:3, 3]) - wind_W
        load = self.surface_load(surface.table, X_WS[:3, :3], v_W)
        return float(load.alpha_rad), float(load.airspeed_mps)

    def surface_wrenches_W(self, X_WB: Mapping[str, np.ndarray],
                           V_WB: Mapping[str, tuple[np.ndarray, np.ndarray]],
                           u: np.ndarray | None, wind_W: np.ndarray,
                           downwash_rad: float = 0.0
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p_WSi, force_W at Si, moment_W)``, each (rows, 3): every strip Si of every surface
        (a single-point surface's one row at its origin; :meth:`surface_rows` says how many
        each), its body at pose ``X_WB`` moving at ``V_WB`` (its rotation moves every strip at
        its own velocity), in the constant wind ``wind_W``; a ``downwash_rad`` ε turns the flow
        at every strip by ε in its x-z plane (α lowered by ε, lift and drag along the turned
        flow), as the simulator's strips take it."""
        p_all, f_all, m_all = [], [], []
        for s in self.surfaces:
            strips = s.strips or LoadStrips.single_point()
            X = X_WB[s.body]
            X_WS = X @ self.surface_pose_B(s, u)
            R_WS = X_WS[:3, :3]
            p_WSi = X_WS[:3, 3] + strips.p_SoSi_S @ R_WS.T
            w_W, v_W = (np.asarray(x, float) for x in V_WB[s.body])
            v_SiA_W = v_W + np.cross(w_W, p_WSi - X[:3, 3]) - wind_W
            x_hat, y_hat, z_hat = R_WS[:, 0], R_WS[:, 1], R_WS[:, 2]
            load = self.strip_load(s, v_SiA_W @ x_hat, v_SiA_W @ z_hat, float(w_W @ y_hat),
                                   downwash_rad)
            p_all.append(p_WSi)
            f_all.append(load.force(x_hat, z_hat))
            m_all.append(load.moment(y_hat))
        if not p_all:
            return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3))
        return np.concatenate(p_all), np.concatenate(f_all), np.concatenate(m_all)

    def surface_rows(self) -> list[int]:
        """How many rows (strips) each surface has in :meth:`surface_wrenches_W`."""
        return [len((s.strips or LoadStrips.single_point()).weight) for s in self.surfaces]

    def body_wrenches_W(self, X_WB: Mapping[str, np.ndarray],
                        V_WB: Mapping[str, tuple[np.ndarray, np.ndarray]],
                        u: Sequence[float] | np.ndarray | None = None,
                        wind_W_mps: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0)
                        ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Total aerodynamic and thrust load on every loaded body (its surfaces, thrusters, body
        drag and drag elements): ``{body: (force_W, moment_W)}``, the moment about the body
        origin Bo, at input ``u`` (clamped) and constant wind."""
        u_c = self.clamp(u)
        out: dict[str, tuple[np.ndarray, np.ndarray]] = {}

        def add(body: str, p_W: np.ndarray, f_W: np.ndarray, m_W: np.ndarray) -> None:
            F, M = out.get(body, (np.zeros(3), np.zeros(3)))
            out[body] = (F + f_W, M + m_W + cross3(p_W - X_WB[body][:3, 3], f_W))

        if self.surfaces:
            p, f, m = self.surface_wrenches_W(X_WB, V_WB, u_c, np.asarray(wind_W_mps, float))
            rows = np.repeat(np.arange(len(self.surfaces)), self.surface_rows())
            for row, k in enumerate(rows):
                add(self.surfaces[k].body, p[row], f[row], m[row])
        wind = np.asarray(wind_W_mps, float)
        for t in self.thrusters:
            R = X_WB[t.body][:3, :3]
            V_axial = 0.0
            if t.rotor is not None:
                w_W, v_W = V_WB[t.body]
                v_disc = np.asarray(v_W, float) + cross3(np.asarray(w_W, float), R @ t.p_BT) - wind
                V_axial = float(v_disc @ (R @ t.axis_B))
            f_B, m_B = self.thruster_wrench_B(t, u_c, V_axial)
            add(t.body, X_WB[t.body][:3, 3] + R @ t.p_BT, R @ f_B, R @ m_B)
        for d, p_WC, f_W in self.drag_wrenches_W(X_WB, V_WB, np.asarray(wind_W_mps, float)):
            add(d.body, p_WC, f_W, np.zeros(3))
        return out


def _rotor(model: SimModel, element: Thrust | Propellor) -> Any:
    """The element's rotor (``None`` without a ``<propeller>``); a bad propeller file is an
    ``ExportError`` naming the file and line."""
    if getattr(element, "propeller", None) is None:
        return None
    from wingstudio.aero.propeller import PropellerDataError
    from wingstudio.dynamics.powertrain import rotor_of

    try:
        return rotor_of(element, Path(model.base_dir), model.allow_outside, RHO_KG_M3)
    except PropellerDataError as exc:
        raise ExportError(str(exc)) from exc


def _function(table: object) -> CoefficientFunction:
    if hasattr(table, "grid"):  # a CoefficientTable: its uniform grid, node for node, as DART has it
        return UniformTable.from_table(table)
    function = getattr(table, "dimensional", table)
    if not callable(function):
        raise ValueError(f"a {type(table).__name__} is not a coefficient table")
    return function
