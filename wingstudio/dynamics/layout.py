"""The kernel-array layout of one aircraft: what the compiled per-step pass (:mod:`.kernel`) reads.

Built from the ``SimModel`` and the joint tree (:func:`.kernel.kinematics`'s ``tree_i``/``tree_f``,
which the simulation reads from its DART skeleton), with numpy only: every wing's strips and its
control-surface panel's stacked in one :class:`~.elements.StripBank` (the coefficient tables
looked up or built), the thrusters, the bodies' parasite drag rows, each downwash-feeling row and
its source, each strip's mirror row for the antisymmetric loading and the sidewash, and the
buffers and flags of the pass. No DART: ``Simulation`` composes it with the DART world it owns.
The kernel is imported on first use (it imports numba), as the simulation does. Nothing here is
compiled: the kernel's on-disk cache is keyed by ``kernel.py``'s stamp alone, and an edit to this
module (which only fills the arrays the compiled pass reads) needs no touch of ``kernel.py``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from wingstudio.constants import RHO_KG_M3
from wingstudio.model.kinematics import transform_point
from wingstudio.model.sim import SimModel, SimWing
from wingstudio.model.views import Propellor

from .elements import (
    DragBody,
    SpanLoading,
    StripBank,
    Thruster,
    Wing,
    body_rows,
    drag_bodies,
    make_wing,
    roll_source_rows,
    strips_option,
)
from .errors import SimulationError
from .forces import UniformTable

if TYPE_CHECKING:
    from wingstudio.aero.downwash import Downwash

__all__ = ["KernelLayout", "wing_table_spec"]

MIRROR_TOLERANCE = 0.1
"""How far a strip's mirror image may be from the strip it pairs with, in that strip's width
(the wing's span over its own strips): a tenth, so a pair is the same station of two wings
built a few millimetres apart, never two neighbouring strips."""

_NO_AERO = UniformTable(1.0 / (2 * math.pi), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))


def wing_table_spec(sim_wing: SimWing, base_dir: Path, control_surface: bool,
                    allow_outside: bool = False) -> Any:
    """The ``wingstudio.aero.WingSpec`` a wing's table is built from (with ``control_surface``:
    its deflecting panel, a flat plate of the surface's chord). Raises ``AeroInputError`` for a
    profile no table can come from."""
    from wingstudio.aero import WingSpec

    wing = sim_wing.element
    if control_surface:
        return WingSpec("flat plate", cast(float, wing.control_surface_chord_m), wing.span_m,
                        wing.stall_angle_deg, wing.nominal_speed_mps, base_dir=base_dir,
                        name=f"{wing.name}_control_surface")
    return WingSpec.from_wing(wing, base_dir, allow_outside)


def _default_table(sim_wing: SimWing, base_dir: Path, control_surface: bool,
                   options: Mapping[str, Any], allow_outside: bool = False) -> object:
    from wingstudio.aero import AeroInputError, build_table

    try:
        return build_table(wing_table_spec(sim_wing, base_dir, control_surface, allow_outside),
                           **options)
    except AeroInputError as exc:
        raise SimulationError(f"wing '{sim_wing.element.name}': no coefficient table: {exc}") from exc


class KernelLayout:
    """The packed arrays of one aircraft's per-step pass (layouts in :mod:`.kernel`).

    Args:
        model: the simulation view.
        body_names: the simulated bodies' link names in skeleton order (body ``b`` of the kernel).
        tree_i, tree_f: the joint tree of :func:`.kernel.kinematics` (the root's kind in
            ``tree_i[0, 1]``).
        n_dofs: the length of ``q`` and ``v``.
        dt_s: the time step (s): the strips' implicit pitch-rate damping depends on it.
        tables, table_options, aero, body_drag, strips, passive, span_loading, controls,
        downwash, antisymmetric, sidewash, roll_sidewash, carry_over: as ``Simulation``
            takes them.
        wind_W_mps: the constant wind (world, m/s), read by the pass when no air is given per step.
        air_per_step: the air at the strips is filled in before every pass (an atmosphere or
            propwash).
        ground_effect: the pass applies the ground-effect factors.
    """

    def __init__(self, model: SimModel, body_names: Sequence[str], tree_i: np.ndarray,
                 tree_f: np.ndarray, n_dofs: int, *, dt_s: float, tables: Mapping[str, object],
                 table_options: Mapping[str, Any], aero: bool, body_drag: bool,
                 strips: int | Mapping[str, int] | None, passive: bool,
                 span_loading: Mapping[str, SpanLoading], controls: Mapping[str, Any],
                 downwash: Mapping[str, Downwash], antisymmetric: Mapping[str, float],
                 sidewash: Mapping[str, tuple[str, float]],
                 roll_sidewash: Mapping[str, tuple[str, float]], wind_W_mps: np.ndarray,
                 air_per_step: bool, ground_effect: bool,
                 carry_over: Mapping[str, float] | None = None) -> None:
        self.model = model
        self.body_names = list(body_names)
        self.tree_i, self.tree_f = tree_i, tree_f
        self.n_dofs = n_dofs
        self._aero = aero
        self._table_options = dict(table_options)
        self._controls = {c.element: c for c in controls.values()
                          if getattr(c, "kind", None) == "flap"}
        self.tables: dict[str, UniformTable] = {}
        """The coefficient tables in use by wing name (``"NAME:control_surface"`` for a panel)."""
        self.table_warnings: list[str] = []
        """Warnings the aero layer attached to the tables (fallbacks, stall checks), by wing."""
        self._build_surfaces(tables, strips, passive, span_loading, dt_s, carry_over or {})
        self.thrusters = self._thrusters()
        self._build_bodies(aero and body_drag)
        self._build_downwash(downwash)
        self._build_pass(passive, wind_W_mps, air_per_step, ground_effect)
        self._build_antisymmetric(antisymmetric, sidewash, roll_sidewash)

    def body_index(self, name: str, element: str) -> int:
        """The skeleton index of link ``name``, which carries force element ``element``."""
        if name not in self.body_names:
            raise SimulationError(f"force element '{element}' is on link '{name}', which is not "
                                  "a body of the simulation view")
        return self.body_names.index(name)

    def _table(self, tables: Mapping[str, object], key: str,
               make: Callable[[], object]) -> UniformTable:
        if not self._aero:
            return _NO_AERO
        table = tables[key] if key in tables else make()
        provenance = getattr(table, "provenance", None)
        self.table_warnings += [f"wing '{key}': {w}" for w in getattr(provenance, "warnings", ())]
        try:
            self.tables[key] = UniformTable.from_table(table)
            return self.tables[key]
        except ValueError as exc:
            raise SimulationError(f"wing '{key}': {exc}") from exc

    def _build_surfaces(self, tables: Mapping[str, object],
                        strips: int | Mapping[str, int] | None, passive: bool,
                        loading: Mapping[str, SpanLoading], dt_s: float,
                        carry_over: Mapping[str, float]) -> None:
        """One :class:`~.elements.Wing` per wing (and one per control-surface panel, over the
        wing's own span: no carry-over), stacked in a :class:`~.elements.StripBank`: main wings
        first, in model order, then the panels."""
        self.wings: list[Wing] = []
        panels: list[Wing] = []
        base_dir = Path(self.model.base_dir)
        self.deflection_gain = np.ones(len(self.model.inputs))
        """Per input: the deflection per unit input of a control surface (its wing's identified
        ``effectiveness``, ``model.corrections``), 1 for every other input."""
        channel = {c.target: i for i, c in enumerate(self.model.inputs)
                   if c.kind == "control_surface"}
        for w in self.model.wings:
            name = w.element.name
            b = self.body_index(w.body, name)
            table = self._table(tables, name, functools.partial(_default_table,
                w, base_dir, False, self._table_options, self.model.allow_outside))
            n = strips_option(strips, name)
            wing = _make_wing(name, b, w.X_BW, table, w.element.chord_m, w.element.span_m,
                              n, loading.get(name), carry_over.get(name, 0.0))
            wing.damping_scale = w.element.correction.pitch_damping_scale
            self.wings.append(wing)
            if w.element.kind == "wing_with_control_surface":
                cs = w.element.control_surface_chord_m
                if not (cs and cs > 0):
                    raise SimulationError(f"wing '{name}': a wing_with_control_surface needs a "
                                          "positive control_surface_chord")
                i = channel.get(name)
                if i is None:
                    raise SimulationError(f"wing '{name}' has a control surface but the model "
                                          "has no input channel for it")
                self.deflection_gain[i] = w.element.correction.effectiveness
                if name in self._controls:
                    wing.control, wing.control_input = self._controls[name], i
                    continue
                key = f"{name}:control_surface"
                panel_table = self._table(tables, key,
                                          functools.partial(_default_table,
                                              w, base_dir, True, self._table_options,
                                              self.model.allow_outside))
                wing.panel = _make_wing(name, b, w.X_BW, panel_table, cs, w.element.span_m,
                                        wing.own_strips,
                                        loading.get(name))
                wing.panel_input = i
                panels.append(wing.panel)
        self.bank = StripBank(self.wings + panels if self._aero else [], passive)
        inertia = []
        for strip_wing in self.bank.wings:
            body = self.model.body(self.body_names[strip_wing.body])
            y_B = strip_wing.X_BE[:3, 1]
            inertia.append(float(y_B @ np.asarray(body.I_Bcm_B, float) @ y_B))
        rows = [len(w.eta) for w in self.bank.wings] + [1] * len(self.bank.wings)
        per_row = np.repeat(np.array(inertia + inertia), rows) if inertia else np.zeros(0)
        self.bank.set_implicit_damping(dt_s, per_row)
        self.n_rows = len(self.bank.body)

    def _thrusters(self) -> list[Thruster]:
        """One :class:`~.elements.Thruster` per thrust element, with its input channel."""
        channel = {c.target: i for i, c in enumerate(self.model.inputs)
                   if c.kind in ("thrust", "propellor")}
        thrusters: list[Thruster] = []
        for t in self.model.thrusters:
            e = t.element
            i = channel.get(e.name)
            if i is None:
                raise SimulationError(f"thruster '{e.name}' has no input channel in the model")
            if isinstance(e, Propellor):
                scale_f, scale_m = e.scale_factor_thrust, e.scale_factor_moment
            else:
                scale_f, scale_m = e.scale_factor, 0.0
            axis = np.asarray(t.axis_B, float)
            thrusters.append(Thruster(e.name, self.body_index(t.body, e.name),
                                      np.asarray(t.X_BT, float), axis / np.linalg.norm(axis),
                                      float(scale_f), float(scale_m), i,
                                      getattr(e, "disc_radius_m", None)))
        return thrusters

    def _build_bodies(self, enabled: bool) -> None:
        """The parasite drag of every body and every drag element (:class:`~.elements.DragBody`,
        the rows of :func:`.kernel.body_pass`): none unless ``enabled``."""
        self.body_drags: list[DragBody] = []
        self.body_figures: dict[str, Any] = {}
        """``wingstudio.aero.bodies.BodyDrag`` of every body by element name (``LINK:body``):
        its geometry, Reynolds number, friction, form factor and drag areas."""
        shaped = any(b.collisions for b in self.model.bodies) or self.model.drags
        if enabled and shaped:
            from wingstudio.aero.bodies import body_set

            found = body_set(self.model)
            self.table_warnings += found.warnings
            self.body_drags = drag_bodies(self.model, self.body_index, found)
            self.body_figures = {b.name: b for b in found.bodies}
        self.body_i, self.body_f = body_rows(self.body_drags, RHO_KG_M3)
        self.body_in = np.zeros((len(self.body_drags), 3))
        self.body_out = np.zeros((len(self.body_drags), 6))

    def _build_downwash(self, downwash: Mapping[str, Downwash]) -> None:
        """Rows of each downwash-feeling wing (and its panel) and the source wing's index."""
        from . import kernel as K

        names = [w.name for w in self.wings]
        self.downwash_wings: list[str] = []
        """The wings that feel a downwash, in the order given."""
        entries_i: list[tuple[int, int]] = []
        entries_f: list[tuple[float, float, float]] = []
        self.dw_row = np.full(len(self.bank.body), -1, dtype=np.int64)
        for name, d in downwash.items():
            for label, target in (("surface", name), ("source", getattr(d, "source", None))):
                if target not in names:
                    raise SimulationError(f"downwash on '{name}': its {label} '{target}' is not a "
                                          f"wing of the model ({', '.join(names) or 'none'})")
            k = names.index(name)
            rows = [np.arange(*self.bank.ranges[k])]
            panel = self.wings[k].panel
            if panel is not None:
                rows.append(np.arange(*self.bank.ranges[self.bank.wings.index(panel)]))
            rows.append(np.array([self.bank.refs[k]]))
            self.dw_row[np.concatenate(rows)] = len(entries_i)
            entries_i.append((names.index(d.source), k))
            entries_f.append((float(d.eps0_rad), float(d.deps_dalpha), float(d.lag_m)))
            self.downwash_wings.append(name)
        self.dw_i = np.array(entries_i, dtype=np.int64).reshape(-1, 2)
        self.dw_f = np.array(entries_f, dtype=float).reshape(-1, 3)
        self.refs = np.ascontiguousarray(self.bank.refs[:len(self.wings)], dtype=np.int64)
        """Each wing's reference row (its origin): the α and airspeed reported."""
        rows_history = K.HISTORY_ROWS + 1
        # the α history of the downwash's transport lag (kernel.downwash_angles)
        self.hist_t = np.zeros(rows_history)
        self.hist_a = np.zeros((len(self.wings), rows_history))
        self.hist_n = np.zeros(1, dtype=np.int64)

    def _build_pass(self, passive: bool, wind_W_mps: np.ndarray, air_per_step: bool,
                    ground_effect: bool) -> None:
        """The buffers and flags of the per-step pass (:func:`.kernel.strip_pass`)."""
        from . import kernel as K

        n, rows = len(self.body_names), self.n_rows
        self.pose = np.zeros((n, 12))
        self.rel = np.zeros((n, 12))
        self.vel = np.zeros((n, 6))
        self.wrench = np.zeros((n, 6))
        self.row_in = np.zeros((rows, 7))
        self.row_out = np.zeros((rows, 8))
        self.tau = np.zeros(self.n_dofs)
        self.thrust = np.zeros((n, 6))
        flags = np.zeros(K.FLAG_COUNT, dtype=np.int64)
        flags[K.F_ROOT] = self.tree_i[0, 1]
        flags[K.F_PASSIVE] = passive
        flags[K.F_AIR] = air_per_step
        flags[K.F_WIND] = bool(np.any(wind_W_mps != 0)) and not air_per_step
        flags[K.F_DOWNWASH] = bool(self.downwash_wings)
        flags[K.F_INCREMENTS] = self.bank.has_controls
        flags[K.F_GROUND] = ground_effect
        self.flags = flags
        for lo, hi in self.bank.ranges[:len(self.wings)]:  # the wings' own strips, not panels
            self.bank.row_f[lo:hi, K.R_QS_CHECK] = 1.0
        self.flags_given = flags.copy()
        self.flags_given[K.F_KINEMATICS_GIVEN] = 1
        constants = (self.tree_i, self.tree_f, self.bank.row_i, self.bank.row_f,
                     self.bank.nodes)
        self.pass_fast = (*constants, self.flags)
        """The arguments of :func:`.kernel.strip_pass` before ``q``: the pass runs the kinematics."""
        self.pass_given = (*constants, self.flags_given)
        """The same with the kinematics given (run before the pass, for the air at the strips)."""
        self.pass_buffers = (self.row_in, self.thrust, self.pose, self.rel, self.vel,
                             self.row_out, self.wrench, self.tau, self.refs, self.dw_i,
                             self.dw_f, self.dw_row, wind_W_mps)
        """The arguments of :func:`.kernel.strip_pass` after ``v``, before the time."""
        self.pass_history = (self.hist_t, self.hist_a, self.hist_n)
        self.pass_bodies = (self.body_i, self.body_f, self.body_in, self.body_out)
        self.has_wings = bool(self.bank.wings)
        self.loaded = bool(self.bank.wings or self.thrusters or self.body_drags)
        """Whether any element loads a body (else the pass is skipped)."""

    def _build_antisymmetric(self, antisymmetric: Mapping[str, float],
                             sidewash: Mapping[str, tuple[str, float]],
                             roll_sidewash: Mapping[str, tuple[str, float]]) -> None:
        """Each strip row of a wing in ``antisymmetric`` its mirror row across the root's x-z
        plane (at zero joint positions; the nearest strip of a wing in the mapping, the same
        chord, whose centre mirrors to within :data:`MIRROR_TOLERANCE` of the strip's width) and
        the wing's κ (:func:`.kernel.antisymmetric_angles`). A tolerance, not an exact mirror:
        Drake's Wingeron plane, from its CAD, has its wings' joints 3.5 mm apart in |y|
        (0.04586 and 0.042393 m), and at 1e-6 m its wings had no pairs, so no κ: C_lp 1.55 times
        AVL's, the roll subsidence −64.9 /s against AVL's −41.0."""
        from . import kernel as K

        bank = self.bank
        bank.row_f[:, K.R_MIRROR] = -1.0
        bank.row_f[:, K.R_SIDEWASH_ROW] = bank.row_f[:, K.R_ROLL_ROW] = -1.0
        names = [w.name for w in bank.wings]
        wing_names = [w.name for w in self.wings]
        sources = [source for source, _ in sidewash.values()]
        for label, name in ([("antisymmetric loading on", n) for n in antisymmetric]
                            + [("sidewash on", n) for n in sidewash]
                            + [("sidewash source", n) for n in sources]
                            + [("roll sidewash on", n) for n in roll_sidewash]
                            + [("roll sidewash source", w) for w, _ in roll_sidewash.values()]):
            if name not in wing_names:
                raise SimulationError(f"{label} '{name}': not a wing of the model "
                                      f"({', '.join(wing_names) or 'none'})")
        if not (antisymmetric or sidewash or roll_sidewash):
            return
        rows = [r for k in range(len(names)) for r in range(*bank.ranges[k])]
        n = len(self.body_names)
        pose, rel, vel = np.zeros((n, 12)), np.zeros((n, 12)), np.zeros((n, 6))
        zeros = np.zeros(self.n_dofs)
        K.kinematics(self.tree_i, self.tree_f, int(self.flags[K.F_ROOT]), zeros, zeros, pose,
                     rel, vel)
        if self.model.fixed_base:  # the root body's own frame is the reference, not the world's
            X_WR = np.eye(4)
            X_WR[:3, :3], X_WR[:3, 3] = pose[0, :9].reshape(3, 3), pose[0, 9:12]
            X_RW = np.linalg.inv(X_WR)
        else:
            X_RW = np.eye(4)
        p = np.empty((len(rows), 3))
        for i, r in enumerate(rows):
            P = pose[bank.row_i[r, 0]]
            p_W = P[:9].reshape(3, 3) @ bank.row_f[r, K.R_P:K.R_P + 3] + P[9:12]
            p[i] = transform_point(X_RW, p_W)
        mirrored = p * np.array([1.0, -1.0, 1.0])
        wing_of = {r: names[k] for k in range(len(names)) for r in range(*bank.ranges[k])}
        width = {r: w.span_m / w.own_strips
                 for k, w in enumerate(bank.wings) for r in range(*bank.ranges[k])}
        for i, r in enumerate(rows):
            d = np.linalg.norm(p - mirrored[i], axis=1)
            j = int(np.argmin(d))
            wing = wing_of[r]
            if (wing in antisymmetric and d[j] < MIRROR_TOLERANCE * width[r] and rows[j] != r
                    and wing_of[rows[j]] in antisymmetric
                    and abs(bank.chord[rows[j]] - bank.chord[r]) < 1e-9):
                bank.row_f[r, K.R_MIRROR] = float(rows[j])
                bank.row_f[r, K.R_ANTISYMMETRIC] = float(antisymmetric[wing])
            if wing in sidewash and abs(p[i, 1]) > 1e-9:
                source, gain = sidewash[wing]
                bank.row_f[r, K.R_SIDEWASH_ROW] = float(bank.refs[names.index(source)])
                bank.row_f[r, K.R_SIDEWASH_GAIN] = float(gain) * math.copysign(1.0, p[i, 1])
        for fin, (wing, gain) in roll_sidewash.items():
            found = roll_source_rows(p, np.array([wing_of[r] == wing for r in rows]))
            if found is None:
                continue  # no mirrored strip to read p/V at: none, as no κ
            s, m = found
            lo, hi = bank.ranges[names.index(fin)]
            bank.row_f[lo:hi, K.R_ROLL_ROW:K.R_ROLL_GAIN + 1] = rows[s], rows[m], gain / p[s, 1]
        self.flags[K.F_ANTISYMMETRIC] = self.flags_given[K.F_ANTISYMMETRIC] = bool(
                np.any(bank.row_f[:, K.R_MIRROR] >= 0) or np.any(bank.row_f[:, K.R_SIDEWASH_ROW] >= 0)
                or np.any(bank.row_f[:, K.R_ROLL_ROW] >= 0))


def _make_wing(name: str, body: int, X_BW: np.ndarray, table: UniformTable, chord_m: float,
               span_m: float, strips: int | None, loading: SpanLoading | None,
               carry_m: float = 0.0) -> Wing:
    try:
        return make_wing(name, body, X_BW, table, chord_m, span_m, strips, loading, RHO_KG_M3,
                         carry_m)
    except ValueError as exc:
        raise SimulationError(f"wing '{name}': {exc}") from exc
