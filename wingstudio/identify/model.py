"""The model under identification: the simulator's own planar aircraft at given parameter values.

:class:`ReplayModel` builds, for any parameter vector, the aircraft simulation
(:func:`wingstudio.flight.aircraft_simulation`, planar, servo-driven joints) of the edited
document, with the configuration analysis and tables of the *original* model (the aerodynamic
set-up is made once: a parameter changes coefficients, masses and thrust, not the geometry the
analysis sees) and the identified corrections applied to its tables as every consumer applies
them (:func:`corrected_tables`); the simulator itself flies a servo's and a control surface's
effectiveness. By
default the downwash flies without its transport lag, as in the plan layer (a multiple-shooting
node carries no α history); with ``downwash_lag=True`` it flies the simulator's lag, its history
started steady at each segment's node (an error for the first l/V of a segment, 48 ms on the
sample plane). A flight that has the lag (another engine's, a real aircraft's) is fitted with it:
a JSBSim flight of the exported sample plane, whose tables carry the lag as α̇ derivatives, misses
its C_m0 change by 11 % without it and by 0.1 % with it (tests/test_identify_jsbsim.py).

Coordinates are the planar simulation's (``q = [z, x, θ, joints]``, θ about +y nose *down*); the
root's six are the fit's node state. :func:`fly` replays a stretch of the log through the
simulator's own step from a node; the measured outputs are read from the states it passes
(:func:`outputs_of`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from wingstudio.constants import GRAVITY_MPS2
from wingstudio.dynamics import Simulation, State
from wingstudio.flight import aircraft_setup, aircraft_simulation
from wingstudio.model import Document

from .params import ParameterSet

__all__ = ["ReplayModel", "MeasuredWind", "corrected_tables", "fly", "outputs_of", "Flown",
           "ROOT_STATE", "mean_accelerations"]

ROOT_STATE = ("z", "x", "theta", "z_rate", "x_rate", "theta_rate")
"""The node state: the planar root's coordinates and rates (DART's, θ nose down)."""


class MeasuredWind:
    """A measured wind history as a frozen field the simulator flies through: ``wind_xz_mps``
    (world x, z; m/s) is the air's velocity at the reference point (the root origin, where the
    air data were taken) at the grid times ``t_s``. By Taylor's hypothesis (as the simulator's
    own Dryden turbulence, docs/atmosphere.md) a point Δx ahead of the reference along the path
    (world +x) meets that air Δx/V earlier than the reference: a tail feels the gust the wing felt
    l/V before.

    The simulator fills a pass's air from it in one compiled call (:meth:`fill_air`) and takes
    the reference where its own kinematics put the root (:meth:`follow`, ``reference_in_pass``):
    each step then hands the field only the airspeed it moves past at (:meth:`set_airspeed`)."""

    steady = False
    reference_in_pass = True

    def __init__(self, t_s: np.ndarray, wind_xz_mps: np.ndarray) -> None:
        self.t_s = np.asarray(t_s, float)
        self.wind = np.asarray(wind_xz_mps, float)
        self._W = np.zeros((len(self.t_s), 3))   # world x, y, z at the grid times
        self._W[:, 0], self._W[:, 2] = self.wind[:, 0], self.wind[:, 1]
        self._wx, self._wz = self.wind[:, 0].copy(), self.wind[:, 1].copy()
        from .kernel import frozen_air, frozen_wind  # numba: loaded when a measured wind is flown
        self._frozen_wind = frozen_wind
        self._frozen_air = frozen_air
        self._x_ref_m = 0.0
        self._speed_mps = 1.0

    def advance(self, t_s: float, dt_s: float, p_W_ref: np.ndarray, airspeed_mps: float) -> None:
        """Keep where the reference point is and how fast the air passes it."""
        self._x_ref_m = float(p_W_ref[0])
        self._speed_mps = max(float(airspeed_mps), 1.0)

    def set_airspeed(self, airspeed_mps: float) -> None:
        """How fast the air passes the reference (the reference itself: :meth:`follow`)."""
        self._speed_mps = max(float(airspeed_mps), 1.0)

    def follow(self, pose: np.ndarray) -> None:
        """Keep the reference where a pass's kinematics put the root: ``pose[0]`` (flat ``X_WB``
        rows of :func:`wingstudio.dynamics.kernel.kinematics`, the translation at 9–11)."""
        self._x_ref_m = float(pose[0, 9])

    def fill_air(self, t_s: float, layout: Any, wind_W_mps: np.ndarray, p_W: np.ndarray,
                 air_W: np.ndarray, air_B: np.ndarray) -> None:
        """The air (this field plus the steady ``wind_W_mps``) at every strip row and body-drag
        point of ``layout`` (a :class:`~wingstudio.dynamics.layout.KernelLayout` whose
        kinematics ran) into its ``row_in[:, :3]`` and ``body_in``, in the bodies' frames; ``p_W``,
        ``air_W``, ``air_B`` are scratch (rows + body points) × 3 (compiled,
        :func:`wingstudio.identify.kernel.frozen_air`)."""
        bank = layout.bank
        self._frozen_air(t_s, self._x_ref_m, self._speed_mps, self.t_s, self._wx, self._wz,
                         wind_W_mps, layout.pose, bank.body, bank.p_BS, layout.row_in,
                         layout.body_i, layout.body_f, layout.body_in, p_W, air_W, air_B)

    def reset(self) -> None:
        """Nothing to reset: the history is given."""

    def rows(self, start: int, stop: int) -> np.ndarray:
        """The wind at the reference (m × 3, world) at grid indices ``start`` ≤ k < ``stop``."""
        rows: np.ndarray = self._W[start:stop].copy()
        return rows

    def at(self, t_s: float | np.ndarray) -> np.ndarray:
        """The wind at the reference at time(s) ``t_s``: (3,) or (n, 3), linear between the grid
        times, held beyond its ends."""
        t = np.asarray(t_s, float)
        out = np.zeros((*t.shape, 3))
        out[..., 0] = np.interp(t, self.t_s, self._wx)
        out[..., 2] = np.interp(t, self.t_s, self._wz)
        return out

    def wind_W(self, t_s: float, p_W: np.ndarray) -> np.ndarray:
        """The wind at the points ``p_W`` ((n, 3) → (n, 3); (3,) → (3,), world) at ``t_s``: the
        reference's, ``Δx/V`` later for a point ``Δx`` ahead (compiled,
        :func:`wingstudio.identify.kernel.frozen_wind`)."""
        p = np.asarray(p_W, float)
        out: np.ndarray = self._frozen_wind(float(t_s), self._x_ref_m, self._speed_mps, self.t_s,
                                            self._wx, self._wz, p.reshape(-1, 3))
        return out[0] if p.ndim == 1 else out


def corrected_tables(tables: Mapping[str, Any], doc: Document) -> dict[str, Any]:
    """The tables of ``doc``'s corrected wings: each wing's predicted table with its
    identified corrections (:meth:`wingstudio.aero.CoefficientTable.corrected`, the one formula
    every consumer flies)."""
    return {w.name: tables[w.name].corrected(w.correction) for w in doc.wings
            if not w.correction.is_identity and w.name in tables}


@dataclass
class Built:
    """One parameter vector's simulation and each input's deflection per unit command (a servoed
    joint's identified effectiveness; 1 for the others): the simulator applies it, the replay
    uses it to place the joints where they hold a command."""

    sim: Simulation
    gains: np.ndarray


class ReplayModel:
    """The aircraft of ``pset`` at any parameter values (see the module docstring)."""

    def __init__(self, pset: ParameterSet, dt_s: float = 1e-3, downwash_lag: bool = False) -> None:
        self.pset = pset
        self.dt_s = dt_s
        self.setup = aircraft_setup(pset.original)
        self.downwash = {n: d if downwash_lag else dataclasses.replace(d, lag_m=0.0)
                         for n, d in self.setup[0].downwash.items()}
        self._cache: dict[tuple[float, ...], Built] = {}
        probe = self.build(pset.initial)
        self.input_names = list(probe.sim.input_names)
        self.position_names = list(probe.sim.position_names)
        lower, upper = probe.sim.input_limits()
        self.input_limits = {n: (float(lo), float(hi)) for n, lo, hi in
                             zip(self.input_names, lower, upper, strict=True)}
        self.joint_inputs = {c.target: i for i, c in enumerate(probe.sim.model.inputs)
                             if c.kind == "joint"}

    def build(self, values: Sequence[float] | np.ndarray, wind: Any = None) -> Built:
        """The simulation at parameter ``values`` in the air ``wind`` (a :class:`MeasuredWind` or
        any atmosphere the simulator takes; cached by value when None)."""
        key = tuple(float(v) for v in values)
        if wind is None and key in self._cache:
            return self._cache[key]
        doc = self.pset.document(values)
        built = self._build(doc, wind)
        if wind is None:
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = built
        return built

    def _build(self, doc: Document, wind: Any) -> Built:
        options: dict[str, Any] = {"downwash": self.downwash, "dt": self.dt_s}
        if wind is not None:
            options["atmosphere"] = wind
        sim = aircraft_simulation(doc, planar=True, setup=self.setup,
                                  tables=corrected_tables(self.setup[1], doc), **options)
        effectiveness = {j.name: j.effectiveness for j in sim.model.joints}
        gains = np.array([effectiveness.get(c.target, 1.0) if c.kind == "joint" else 1.0
                          for c in sim.model.inputs])
        return Built(sim, gains)

    def joint_positions(self, u: np.ndarray, built: Built) -> np.ndarray:
        """The servo joints' positions (URDF, rad) that hold input ``u`` (others at 0)."""
        q = np.zeros(len(self.position_names) - 3)
        for joint, i in self.joint_inputs.items():
            if joint in self.position_names:
                q[self.position_names.index(joint) - 3] = u[i] * built.gains[i]
        return q


@dataclass
class Flown:
    """A replayed stretch: the state at every grid time (``q``, ``v``: m × n) and the root's
    mean accelerations over each grid interval (``a``: m × 3, ``Δv/Δt`` from one grid time to
    the next: what a delta-velocity IMU, or one averaging over its output interval, reads; the
    log carries no turbulence above its rate)."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


def fly(built: Built, t0_s: float, root: np.ndarray, joints_q: np.ndarray, joints_v: np.ndarray,
        U: np.ndarray, dt_grid_s: float) -> Flown:
    """Fly from the root state ``root`` (:data:`ROOT_STATE`) with the joints at ``joints_q`` /
    ``joints_v`` at time ``t0_s``, through the inputs ``U`` (m × n_u, one row per grid time,
    held over its interval); the states at the m grid times and one more."""
    sim = built.sim
    n = int(round(dt_grid_s / sim.dt_s))
    q0 = np.concatenate([root[:3], joints_q])
    v0 = np.concatenate([root[3:], joints_v])
    sim.set_state(State(t0_s, q0, v0))
    if isinstance(sim.atmosphere, MeasuredWind):
        # the field's airspeed where this flight starts (its reference follows the pass's root):
        # its first loads are read before the simulator's first step, which would otherwise find
        # the last flight's
        sim.atmosphere.set_airspeed(float(np.hypot(root[3], root[4])))
    m = len(U)
    Q = np.empty((m + 1, len(q0)))
    V = np.empty((m + 1, len(q0)))
    for k in range(m):
        sim.set_input(U[k])
        state = sim.state
        Q[k], V[k] = state.q, state.v
        for _ in range(n):
            sim.step()
    state = sim.state
    Q[m], V[m] = state.q, state.v
    return Flown(Q, V, mean_accelerations(V[:, :3], n * sim.dt_s))


def mean_accelerations(v: np.ndarray, dt_s: float) -> np.ndarray:
    """Each interval's mean acceleration ``(v[k+1] − v[k]) / dt`` (the last row repeats the one
    before): rows of root velocities in, the same rows out."""
    a = np.empty_like(v)
    if len(v) > 1:
        a[:-1] = np.diff(v, axis=0) / dt_s
        a[-1] = a[-2]
    else:
        a[:] = 0.0
    return a


def outputs_of(flown: Flown, wind_W: np.ndarray | None, names: Sequence[str]
               ) -> dict[str, np.ndarray]:
    """The outputs (names of :data:`wingstudio.identify.mapping.OUTPUTS`, SI, WingStudio signs)
    the sensors would read at the states of ``flown`` in the wind ``wind_W`` (one row per state,
    world, m/s; None: still air)."""
    q, v, a = flown.q, flown.v, flown.a
    pitch = -q[:, 2]
    out: dict[str, np.ndarray] = {}
    if wind_W is not None:
        air_x, air_z = v[:, 1] - wind_W[:, 0], v[:, 0] - wind_W[:, 2]
    else:
        air_x, air_z = v[:, 1], v[:, 0]
    c, s = np.cos(pitch), np.sin(pitch)
    # specific force in body axes (x forward, z up): R_WBᵀ (a_W − g_W)
    ax, az = a[:, 1], a[:, 0] + GRAVITY_MPS2
    table: dict[str, Callable[[], np.ndarray]] = {
        "x": lambda: q[:, 1], "z": lambda: q[:, 0], "vx": lambda: v[:, 1], "vz": lambda: v[:, 0],
        "pitch": lambda: pitch, "pitch_rate": lambda: -v[:, 2],
        "airspeed": lambda: np.hypot(air_x, air_z),
        "alpha": lambda: pitch - np.arctan2(air_z, air_x),
        "accel_x": lambda: c * ax + s * az, "accel_z": lambda: -s * ax + c * az,
    }
    for name in names:
        out[name] = table[name]()
    return out


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles into (−π, π]."""
    wrapped: np.ndarray = (a + math.pi) % (2 * math.pi) - math.pi
    return wrapped
