"""The simulation's read-outs: what a recorder, the live view, a trim or a test reads of a state.

Functions of the kernel-array layout (:class:`~.layout.KernelLayout`, its last pass's ``row_out``
and body rows) and of the bodies' poses ``X_WB`` (4×4, skeleton order) that the simulation hands
in: the strip loads, every element's load in world (:class:`ElementLoad`), the strips' flow, the
root's share of the generalised force, the mechanical energy, and the error that names what ran
away. None imports DART; the energy and the divergence read the DART objects they are given.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .elements import Servo, StripLoad
from .errors import DivergenceError
from .layout import KernelLayout

__all__ = ["ElementLoad", "applied_force_W", "divergence", "element_loads",
           "mechanical_energy_J", "strip_flow", "strip_load"]


@dataclass(frozen=True)
class ElementLoad:
    """One force element's load in world: ``force_W`` (N) applied at ``p_WE`` (its origin, m) and
    ``moment_W`` (N·m) about that point. For a wing, ``drag_W`` is the force's component along
    the flow at its origin (the air's velocity relative to the wing, in the wing's x-z plane) and
    ``lift_W`` the rest, perpendicular to it; for a thruster both are zero."""

    p_WE: np.ndarray
    force_W: np.ndarray
    moment_W: np.ndarray
    lift_W: np.ndarray = field(default_factory=lambda: np.zeros(3))
    drag_W: np.ndarray = field(default_factory=lambda: np.zeros(3))


def strip_load(layout: KernelLayout) -> StripLoad:
    """The strip loads of the layout's last pass (copies of its ``row_out``)."""
    out = layout.row_out
    return StripLoad(out[:, 3].copy(), out[:, 4].copy(), out[:, 5].copy(), out[:, 6].copy(),
                     out[:, 7].copy(), out[:, 2].copy(), layout.bank.chord)


def element_loads(layout: KernelLayout, X_list: Sequence[np.ndarray], load: StripLoad | None,
                  alphas: np.ndarray, thrust_B: Sequence[tuple[np.ndarray, np.ndarray]]
                  ) -> dict[str, ElementLoad]:
    """Every force element's load in world, from the bodies' poses ``X_list`` (``X_WB``), the
    last pass's strip loads ``load`` (``None``: the wings carry none), each wing's α at its origin
    and each thruster's ``(f_B, m_B)``.

    A wing's load is the sum over its strips and its control-surface panel's, moved to the
    wing origin; its lift/drag split is along the flow at the wing origin. A body's parasite
    drag (``LINK:body``) and a drag element act at their points with no moment about them;
    their ``drag_W`` is along the flow there, ``lift_W`` the cross-flow rest.
    """
    bank = layout.bank
    out: dict[str, ElementLoad] = {}
    if load is not None:
        forces, moments = bank.forces_B(load), bank.moments_B(load)
    for k, wing in enumerate(layout.wings):
        R, p = X_list[wing.body][:3, :3], X_list[wing.body][:3, 3]
        p_BE = wing.X_BE[:3, 3]
        f_B = np.zeros(3)
        m_B = np.zeros(3)
        parts = [wing] + ([wing.panel] if wing.panel is not None else [])
        for part in parts:
            if load is None or part not in bank.wings:
                continue
            lo, hi = bank.ranges[bank.wings.index(part)]
            f = forces[lo:hi]
            r = bank.p_BS[lo:hi] - p_BE
            f_B += f.sum(axis=0)
            m_B += (np.cross(r, f) + moments[lo:hi]).sum(axis=0)
        f_W, m_W = R @ f_B, R @ m_B
        a = float(alphas[k])
        R_WS = R @ wing.X_BE[:3, :3]
        d_W = -R_WS @ np.array([math.cos(a), 0.0, -math.sin(a)])  # downstream: along drag
        drag = float(f_W @ d_W) * d_W
        out[wing.name] = ElementLoad(p + R @ p_BE, f_W, m_W, f_W - drag, drag)
    for t, (f_B, m_B) in zip(layout.thrusters, thrust_B, strict=True):
        R, p = X_list[t.body][:3, :3], X_list[t.body][:3, 3]
        out[t.name] = ElementLoad(p + R @ t.X_BE[:3, 3], R @ f_B, R @ m_B)
    for body, row in zip(layout.body_drags, layout.body_out, strict=True):
        R, p = X_list[body.body][:3, :3], X_list[body.body][:3, 3]
        f_W, v_W = R @ row[:3], R @ row[3:]
        speed2 = float(v_W @ v_W)
        drag = (f_W @ v_W) / speed2 * v_W if speed2 > 0 else np.zeros(3)
        out[body.name] = ElementLoad(p + R @ body.p_BC, f_W, np.zeros(3), f_W - drag, drag)
    return out


def strip_flow(layout: KernelLayout, X_list: Sequence[np.ndarray], air: np.ndarray | None,
               load: StripLoad | None) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per wing ``(p_W, air_W, force_W)`` of its strips: centres in world (n × 3), the air's
    velocity there (``air``: every strip row's, in its body frame; ``None``: still air) and each
    strip's force (N), in world; empty without strip loads."""
    bank = layout.bank
    out = {}
    for k, wing in enumerate(layout.wings):
        if load is None:
            break
        lo, hi = bank.ranges[k]
        R, p = X_list[wing.body][:3, :3], X_list[wing.body][:3, 3]
        air_W = np.zeros((hi - lo, 3)) if air is None else air[lo:hi] @ R.T
        out[wing.name] = (bank.p_BS[lo:hi] @ R.T + p, air_W, bank.forces_B(load)[lo:hi] @ R.T)
    return out


def applied_force_W(layout: KernelLayout, tau: np.ndarray | None, planar: bool) -> np.ndarray:
    """The total force on a free or planar root (world, N) from the root's share of the
    generalised force ``tau`` the simulator applies (a planar root: its x-z part; ``None``: no
    element loads the aircraft)."""
    if tau is None:
        return np.zeros(3)
    if planar:
        axes = layout.tree_f[0]
        force: np.ndarray = tau[0] * axes[0:3] + tau[1] * axes[3:6]
        return force
    return np.array(tau[3:6], float)


def mechanical_energy_J(skeleton: Any, mass_kg: float, gravity_W: np.ndarray,
                        springs: Sequence[Servo]) -> float:
    """Kinetic plus gravitational energy of the DART ``skeleton`` (its mass ``mass_kg``, its
    world's gravity ``gravity_W``: constants its simulation reads once) plus the energy of the
    servo springs ``springs`` (the servos with a stiffness, about their current rest positions),
    in J: what a passive aircraft must not gain. Read after every step by an energy audit, so
    in as few DART calls as it takes."""
    q = skeleton.getPositions().tolist()
    spring = sum(s.spring_energy_J(q[s.dof], s.joint.getRestPosition(0)) for s in springs)
    return float(skeleton.computeKineticEnergy() - mass_kg * (gravity_W @ skeleton.getCOM())
                 + spring)


def divergence(time_s: float, state: np.ndarray, position_names: Sequence[str],
               bodies: Sequence[Any], body_names: Sequence[str], max_speed_mps: float,
               max_rate_radps: float, layout: KernelLayout, load: StripLoad | None
               ) -> DivergenceError:
    """The error naming what ran away at ``[q, v]`` = ``state``: a non-finite coordinate, or
    the fastest link (of the DART ``bodies``) and the force element with the largest load on
    it."""
    if not np.all(np.isfinite(state)):
        i = int(np.flatnonzero(~np.isfinite(state))[0]) % len(position_names)
        return DivergenceError(time_s, f"coordinate '{position_names[i]}'",
                               "the state is not finite; reduce the time step or check the "
                               "inertias and coefficients")
    worst, worst_rate, worst_speed, worst_w = 0, -1.0, 0.0, 0.0
    for b, bn in enumerate(bodies):
        speed = float(np.linalg.norm(bn.getLinearVelocity()))
        rate = float(np.linalg.norm(bn.getAngularVelocity()))
        if speed / max_speed_mps + rate / max_rate_radps > worst_rate:
            worst, worst_rate = b, speed / max_speed_mps + rate / max_rate_radps
            worst_speed, worst_w = speed, rate
    culprit = ""
    bank = layout.bank
    loads = [] if load is None else [
        (float(np.linalg.norm(bank.forces_B(load)[lo:hi].sum(axis=0))), w.name)
        for w, (lo, hi) in zip(bank.wings, bank.ranges, strict=True)
        if w.body == worst]
    if loads:
        force, name = max(loads)
        culprit = f"; the largest load on it is force element '{name}' ({force:.3g} N)"
    return DivergenceError(time_s, f"link '{body_names[worst]}'",
                           f"moving at {worst_speed:.4g} m/s and {worst_w:.4g} rad/s, beyond "
                           f"the limits of {max_speed_mps:g} m/s for the root and "
                           f"{max_rate_radps:g} rad/s{culprit}; reduce the time step or "
                           "check the element's inertia and coefficients")
