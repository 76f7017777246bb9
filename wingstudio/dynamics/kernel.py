"""The simulator's compiled per-step pass (numba): kinematics along the joint tree, the strip
formula, the coefficient tables, and the Jacobian-transpose map of the loads to one generalised
force.

This module holds the aerodynamic formula of :func:`wingstudio.dynamics.elements.strip_load` (the
only copy: ``strip_load`` calls :func:`strip_flow_array` and :func:`strip_forces_array`, and the
per-step pass :func:`strip_pass` calls the same scalar :func:`strip_flow` and :func:`strip_row`
for every strip). It imports numba, so
it is imported lazily: by the first ``strip_load`` call or ``Simulation``, never by ``wingstudio
--help``. Compiled code is cached on disk (numba's ``cache=True``): next to this file when that is
writable, else in the user's cache directory (numba's own fallback), else in a ``wingstudio-numba``
directory under the system's temporary directory; ``NUMBA_CACHE_DIR`` overrides all three. The
cache is keyed by this file's stamp alone: the functions it compiles from other modules
(``wingstudio.aero.downwash``, ``wingstudio.aero.control_surfaces`` and the two
``wingstudio.aero.compose`` functions they call) and the constants it takes from them are not in
the key, so touch this file after editing those.

Layouts (all C-contiguous; body ``b`` is DART's body index, parents before children):

- ``tree_i`` (bodies × 3, int64): parent body (−1 for the root), joint kind (:data:`REVOLUTE`,
  :data:`PRISMATIC`; the root's kind is ``flags[F_ROOT]``), index of the joint's dof in ``q``.
- ``tree_f`` (bodies × 15): ``R_PJ`` (row-major), ``p_PJ``, the unit axis ``a`` in the joint
  (= child) frame. The root row holds, for a weld, ``R_WR, p_WR``; for a planar root, its
  translation axes in ``[0:3]`` and ``[3:6]`` and its rotation axis in ``[12:15]``.
- ``pose`` (bodies × 12): ``R_WB`` (row-major) and ``p_WB``; ``rel`` the same for ``X_PB``.
- ``vel`` (bodies × 6): the spatial velocity ``(w_B, v_B)`` of each body in its own frame (DART's
  ``getSpatialVelocity``); ``wrench`` (bodies × 6) a wrench ``(m_B, f_B)`` about the body origin
  in the body frame (the thrust in, summed with the strip loads, then accumulated down the tree).
- ``row_i`` (rows × 3, int64): body, first table node, last valid segment of each strip row.
- ``row_f`` (rows × :data:`ROW_F_COLUMNS`): see the ``R_*`` column indices.
- ``row_in`` (rows × 7): per step, the air's velocity at the row (body frame), the downwash ε, and
  the control-derivative increments ``(ΔcL, ΔcD, ΔcM)`` (dimensional, weighted).
- ``row_out`` (rows × 8): ``vx, vz, ω_y`` (strip frame, air included, before downwash), α, V,
  ``fx, fz, my`` (strip frame, about the strip centre).
- ``nodes`` (6 × nodes): every table's ``cL, cD, cM`` node values, then the steps to the next node.
- bodies (:func:`body_pass`: the parasite drag of the bodies and the drag elements): ``body_i``
  (bodies × 1, int64) each row's DART body; ``body_f`` (bodies × :data:`BODY_F_COLUMNS`), see the
  ``B_*`` column indices; ``body_in`` (bodies × 3) per step with ``flags[F_AIR]`` the air's
  velocity at the row (body frame); ``body_out`` (bodies × 6) the force ``f_B`` (N) and the
  velocity of the point relative to the air (body frame, m/s).
- downwash (:func:`downwash_angles`): ``refs`` each wing's reference row; ``dw_i`` (entries × 2,
  int64) source and feeling wing, ``dw_f`` (entries × 3) ``eps0_rad, deps_dalpha, lag_m``,
  ``dw_row`` (rows, int64) each row's entry or −1; the α history ``hist_t`` (steps),
  ``hist_a`` (wings × steps), ``hist_n`` (1, int64: its length).
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np
from numba.extending import register_jitable

from ..aero import compose as aero_compose
from ..aero import control_surfaces as aero_control_surfaces
from ..aero import downwash as aero_downwash

QUASI_STEADY_LIMIT = 0.5
"""Reduced pitch rate ``|ω_y| c/(2V)`` above which the quasi-steady model is beyond its validity
(the simulator says so in its warnings). Held here, in the kernel that checks it per row, so that
the kernel imports nothing of :mod:`.elements` (which imports the kernel on first use)."""

__all__ = [
    "BODY_F_COLUMNS",
    "FLAG_COUNT",
    "FREE",
    "HISTORY_KEEP",
    "HISTORY_ROWS",
    "PLANAR",
    "PRISMATIC",
    "REVOLUTE",
    "ROW_F_COLUMNS",
    "WELD",
    "antisymmetric_angles",
    "attached_flow",
    "body_forces_array",
    "body_pass",
    "body_row",
    "control_increments",
    "downwash_angle",
    "downwash_angles",
    "generalised_force",
    "induced_tilt",
    "in_body_frames",
    "kinematics",
    "points_W",
    "strip_flow",
    "strip_flow_array",
    "strip_forces_array",
    "strip_pass",
    "strip_row",
    "tilt_share",
    "transport_delay",
    "largest_of_rows",
    "within_limits",
]

F = TypeVar("F", bound=Callable[..., Any])

REVOLUTE, PRISMATIC = 0, 1
FREE, PLANAR, WELD = 0, 1, 2

# columns of row_f
R_P, R_X, R_Y, R_Z = 0, 3, 6, 9
R_CHORD, R_WEIGHT, R_DAMPING, R_IMPLICIT, R_INV_STEP, R_LIFT_FACTOR, R_DRAG_INDUCED = range(12, 19)
R_QS_CHECK = 19  # 1: the row's reduced pitch rate is checked against QUASI_STEADY_LIMIT
R_MIRROR = 20  # the row mirrored across the root's x-z plane (−1: none), see antisymmetric_angles
R_ANTISYMMETRIC = 21  # the lifting-surface factor κ on the antisymmetric normal velocity
R_SIDEWASH_ROW = 22  # the fin's reference row whose flow angle loads this row (−1: none)...
R_SIDEWASH_GAIN = 23  # ...and the angle it adds per rad of it (signed: left and right differ)
R_ROLL_ROW = 24  # a wing's row left of the plane of symmetry whose antisymmetric α loads a fin...
R_ROLL_MIRROR = 25  # ...its mirror row...
R_ROLL_GAIN = 26  # ...and the sidewash per rad of its α over its y (1/m), see antisymmetric_angles
# a row's control surface, whose increments the pass takes at the row's α with flags[F_CONTROL_ALPHA]
# (control_increments): its kind (CONTROL_NONE, CONTROL_FLAP, CONTROL_DRAKE), c_f/c, the three
# derivatives per rad, the dimensional scale ½ρS·w_i, the chord (m) and the deflection δ (rad)
R_CONTROL, R_FLAP_RATIO, R_DCL, R_DCD, R_DCM, R_CONTROL_SCALE, R_CONTROL_CHORD, R_DELTA = \
    range(27, 35)
ROW_F_COLUMNS = 35
CONTROL_NONE, CONTROL_FLAP, CONTROL_DRAKE = 0, 1, 2

# columns of body_f: the point C (body frame), the axis a and the transverse axes e1, e2, then
# ½ρ times the axial drag area C_A, the cross-flow drag areas K1, K2 and a direction-free C_D·A
B_P, B_A, B_E1, B_E2 = 0, 3, 6, 9
B_AXIAL, B_CROSS1, B_CROSS2, B_ISO = 12, 13, 14, 15
BODY_F_COLUMNS = 16

# flags of strip_pass
F_ROOT, F_PASSIVE, F_AIR, F_DOWNWASH, F_INCREMENTS, F_GROUND, F_KINEMATICS_GIVEN = range(7)
F_CONTROL_ALPHA = 7  # the pass writes each controlled row's increments at its α (control_increments)
F_WIND = 8  # the steady wind wind_W (world) moves the air at every strip
F_ANTISYMMETRIC = 9  # the strips' antisymmetric loading, by antisymmetric_angles
FLAG_COUNT = 10

# bits of strip_pass's status
NOT_FINITE, BEYOND_QUASI_STEADY = 1, 2


def _fallback_cache_dir() -> str:
    user = str(os.getuid()) if hasattr(os, "getuid") else "user"
    return os.path.join(tempfile.gettempdir(), f"wingstudio-numba-{user}")


def _compiled(fn: F) -> F:
    """``numba.njit(cache=True)``; numba looks for a writable cache next to the source, then in
    the user cache directory, and raises if neither is: then a private temporary directory."""
    try:
        return cast(F, numba.njit(cache=True)(fn))
    except RuntimeError:  # "cannot cache function ...: no locator available"
        config: Any = numba.config
        config.CACHE_DIR = _fallback_cache_dir()
        return cast(F, numba.njit(cache=True)(fn))


# --- the strip formula (docs/aero-model.md §4; elements module docstring) -----------------------


@_compiled
def _wrap_pi(x: float) -> float:
    """``x`` wrapped into [−π, π): ``%`` is Python's (and numpy's ``mod``), the sign of 2π."""
    return (x + math.pi) % (2.0 * math.pi) - math.pi


@_compiled
def strip_flow(vx: float, vz: float, eps: float, downwash: bool
               ) -> tuple[float, float, float, float]:
    """``(α, V, vx, vz)`` of a strip from its velocity relative to the air in its frame S; with
    ``downwash`` the angle the section works at lowered by ε (V unchanged).

    The downwash (and the antisymmetric loading's induced angle) sets the section's circulation,
    its α, not the direction of its force: the velocity returned is the strip's own relative
    wind, so the lift built from it stays normal to the velocity of its point of application
    and the drag along it, and the strip's power is ``−c_D·U³`` whatever ε is (docs/dynamics.md,
    "Downwash and passivity"). Turning the force with the flow by ε made a tail whose lift and
    ε disagree a source of thrust: the issue-29 energy gain of a tail-first start (ε there was
    the wrapped α of a wing in reverse flow). The one exception is the antisymmetric loading's κ
    part, whose loads :func:`induced_tilt` turns afterwards, pair by pair, by the share that
    does no positive work."""
    V = math.hypot(vx, vz)
    alpha = math.atan2(-vz, vx)
    if downwash:
        alpha = _wrap_pi(alpha - eps)
    return alpha, V, vx, vz


@_compiled
def strip_row(alpha: float, V: float, vx: float, vz: float, cL: float, cD: float, cM: float,
              wy: float, chord: float, damping: float, implicit: float, passive: bool
              ) -> tuple[float, float, float]:
    """``(fx, fz, my)`` of one strip in its frame S (the formula of
    :func:`wingstudio.dynamics.elements.strip_load`, whose docstring states it). A drag below 0
    is taken as 0: a passive section makes no thrust, whatever the increments (a control's drag
    derivative is linear in δ, so negative on one side) or the ground effect's cut subtract."""
    if cD < 0.0:
        cD = 0.0
    V2 = V * V
    if not passive:
        return -V * (cL * vz + cD * vx), V * (cL * vx - cD * vz), -cM * V2
    # cN = cL·cos α + cD·sin α, with (cos α, sin α) = (vx, −vz)/V (strip_flow's α and vx, vz)
    cN = (cL * vx - cD * vz) / V if V > 0.0 else cL * math.cos(alpha) + cD * math.sin(alpha)
    # cM/cN, 0 where the normal force vanishes (the couple then carries all of cM); clipped to
    # the chord (a NaN stays NaN)
    lever = cM * cN / (cN * cN + 1e-300)
    if lever < -0.75 * chord:
        lever = -0.75 * chord
    if lever > 0.25 * chord:
        lever = 0.25 * chord
    # the centre of pressure at lever·x̂ moves at v + ω × lever·x̂: its z part drops by ω_y·lever
    uz = vz - wy * lever
    U = math.hypot(vx, uz)
    fz = U * (cL * vx - cD * uz)
    damping_V = damping * V / (1.0 + implicit * V)
    my = (cN * lever - cM) * V2 - lever * fz - damping_V * wy
    return (cL * uz + cD * vx) * -U, fz, my


@_compiled
def strip_flow_array(vx: np.ndarray, vz: np.ndarray, eps: np.ndarray, downwash: bool
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`strip_flow` of every element of 1-D arrays."""
    n = vx.shape[0]
    alpha, V, ux, uz = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        alpha[i], V[i], ux[i], uz[i] = strip_flow(vx[i], vz[i], eps[i], downwash)
    return alpha, V, ux, uz


@_compiled
def strip_forces_array(alpha: np.ndarray, V: np.ndarray, vx: np.ndarray, vz: np.ndarray,
                       cL: np.ndarray, cD: np.ndarray, cM: np.ndarray, wy: np.ndarray,
                       chord: np.ndarray, damping: np.ndarray, implicit: np.ndarray,
                       passive: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`strip_row` of every element of 1-D arrays."""
    n = alpha.shape[0]
    fx, fz, my = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        fx[i], fz[i], my[i] = strip_row(alpha[i], V[i], vx[i], vz[i], cL[i], cD[i], cM[i], wy[i],
                                        chord[i], damping[i], implicit[i], passive)
    return fx, fz, my


# --- the parasite drag of bodies and drag elements (wingstudio.aero.bodies) -----------------------


@_compiled
def body_row(v0: float, v1: float, v2: float, g: np.ndarray) -> tuple[float, float, float]:
    """The force (body frame, N) of one body row ``g`` (a ``body_f`` row) whose point moves at
    ``v`` relative to the air (body frame, m/s): with ``v_a = v·a``, ``v_i = v·e_i``, ``V = |v|``,
    ``F = −(C_A|v_a| + C V)·v_a·a − (√(K₁²v₁² + K₂²v₂²) + C V)·(v₁e₁ + v₂e₂)`` (each coefficient
    ½ρ times its area: axial, cross flow, direction-free; ``wingstudio.aero.bodies``), whose power
    ``F·v ≤ 0``."""
    va = v0 * g[B_A] + v1 * g[B_A + 1] + v2 * g[B_A + 2]
    w1 = v0 * g[B_E1] + v1 * g[B_E1 + 1] + v2 * g[B_E1 + 2]
    w2 = v0 * g[B_E2] + v1 * g[B_E2 + 1] + v2 * g[B_E2 + 2]
    free = g[B_ISO] * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    axial = (g[B_AXIAL] * abs(va) + free) * va
    cross = math.hypot(g[B_CROSS1] * w1, g[B_CROSS2] * w2) + free
    c1, c2 = cross * w1, cross * w2
    return (-(axial * g[B_A] + c1 * g[B_E1] + c2 * g[B_E2]),
            -(axial * g[B_A + 1] + c1 * g[B_E1 + 1] + c2 * g[B_E2 + 1]),
            -(axial * g[B_A + 2] + c1 * g[B_E1 + 2] + c2 * g[B_E2 + 2]))


@_compiled
def body_forces_array(v: np.ndarray, body_f: np.ndarray) -> np.ndarray:
    """:func:`body_row` of every row: ``v`` (rows × 3) against ``body_f`` (rows × columns)."""
    out = np.empty((v.shape[0], 3))
    for r in range(v.shape[0]):
        out[r, 0], out[r, 1], out[r, 2] = body_row(v[r, 0], v[r, 1], v[r, 2], body_f[r])
    return out


@_compiled
def body_pass(body_i: np.ndarray, body_f: np.ndarray, body_in: np.ndarray, body_out: np.ndarray,
              pose: np.ndarray, vel: np.ndarray, wind_W: np.ndarray, air: bool, wind: bool,
              wrench: np.ndarray) -> int:
    """Every body row's force (:func:`body_row`) at its point from the bodies' velocities
    ``vel`` (the air, in its body frame, ``body_in`` with ``air`` and ``R_WBᵀ·wind_W`` with
    ``wind``), into ``body_out`` and added to ``wrench`` (about the body origin, body frame).
    Returns :data:`NOT_FINITE` when a force is not finite, else 0."""
    status = 0
    for r in range(body_i.shape[0]):
        b = body_i[r, 0]
        g = body_f[r]
        V6 = vel[b]
        p0, p1, p2 = g[B_P], g[B_P + 1], g[B_P + 2]
        s0 = V6[3] + V6[1] * p2 - V6[2] * p1
        s1 = V6[4] + V6[2] * p0 - V6[0] * p2
        s2 = V6[5] + V6[0] * p1 - V6[1] * p0
        if air:
            s0, s1, s2 = s0 - body_in[r, 0], s1 - body_in[r, 1], s2 - body_in[r, 2]
        if wind:
            a0, a1, a2 = _mat_t_vec(pose[b], wind_W[0], wind_W[1], wind_W[2])
            s0, s1, s2 = s0 - a0, s1 - a1, s2 - a2
        f0, f1, f2 = body_row(s0, s1, s2, g)
        out = body_out[r]
        out[0], out[1], out[2], out[3], out[4], out[5] = f0, f1, f2, s0, s1, s2
        if not (math.isfinite(f0) and math.isfinite(f1) and math.isfinite(f2)):
            status |= NOT_FINITE
        W = wrench[b]
        W[0] += p1 * f2 - p2 * f1
        W[1] += p2 * f0 - p0 * f2
        W[2] += p0 * f1 - p1 * f0
        W[3] += f0
        W[4] += f1
        W[5] += f2
    return status


ATTACHED_ALPHA_RAD = math.radians(15.0)
"""Up to this |α| a control's increments act in full..."""
SEPARATED_ALPHA_RAD = math.radians(30.0)
"""...and from this |α| on (stalled, broadside, reverse flow) not at all."""


@_compiled
def attached_flow(alpha: float) -> float:
    """The share of a control's increments a strip at ``alpha`` (rad, wrapped to ±π) gets: AVL's
    derivatives and the deflected-panel increments describe a flap in the attached flow of its
    wing, so they fade (smoothstep) from 1 at 15° to 0 at 30° of |α|. Applied as they were at
    any α, a linear drag derivative made a negative drag and a pitching-moment increment a pure
    couple on a wing in reverse flow: the flying wing started tail-first with its elevons at
    −0.23 rad gained 0.012 J (issue 29's audit)."""
    x = (abs(alpha) - ATTACHED_ALPHA_RAD) / (SEPARATED_ALPHA_RAD - ATTACHED_ALPHA_RAD)
    if x <= 0.0:
        return 1.0
    if x >= 1.0:
        return 0.0
    return 1.0 - x * x * (3.0 - 2.0 * x)


# the aero layer's increments of a deflected control surface, compiled as they are (the one copy
# of the formula: wingstudio.aero.control_surfaces); the two wingstudio.aero.compose functions
# they call are compiled where they are called (numba's register_jitable: plain Python elsewhere)
register_jitable(aero_compose.flat_plate)
register_jitable(aero_compose.blend_weight)
_Increments = Callable[..., tuple[float, float, float]]  # compiled here for one row's floats
flap_increments = cast(_Increments, _compiled(aero_control_surfaces.flap_increments))
"""A flap's increments at one row (:func:`wingstudio.aero.control_surfaces.flap_increments`)."""
drake_panel_increments = cast(_Increments,
                              _compiled(aero_control_surfaces._drake_panel_increments))
"""Drake's linearised panel at one row (``wingstudio.aero.control_surfaces``)."""


@_compiled
def control_increments(g: np.ndarray, alpha: float, out: np.ndarray) -> None:
    """The dimensional control-derivative increments ``(ΔcL, ΔcD, ΔcM)`` of a row with a
    control surface (``g`` its ``row_f``, ``R_CONTROL`` … ``R_DELTA``) at its α into ``out``:
    :func:`wingstudio.aero.control_surfaces.control_surface_coefficients` of its deflection (a
    flap's :func:`flap_increments`, or Drake's panel) times ``½ρS·w_i`` (and the chord for
    ΔcM), as ``StripBank.control_increments`` writes them from the aero layer's arrays."""
    delta, ratio = g[R_DELTA], g[R_FLAP_RATIO]
    if g[R_CONTROL] == CONTROL_DRAKE:
        dL, dD, dM = drake_panel_increments(alpha, delta, ratio)
    else:
        dL, dD, dM = flap_increments(alpha, delta, ratio, g[R_DCL], g[R_DCD], g[R_DCM])
    scale = g[R_CONTROL_SCALE]
    out[0] = dL * scale
    out[1] = dD * scale
    out[2] = dM * scale * g[R_CONTROL_CHORD]


# --- kinematics along the joint tree ------------------------------------------------------------


@_compiled
def _axis_rotation(a: np.ndarray, angle: float, R: np.ndarray) -> None:
    """``R`` (9, row-major) = rotation by ``angle`` about the unit axis ``a`` (Eigen's
    ``AngleAxis``, as DART's revolute joint)."""
    s, c = math.sin(angle), math.cos(angle)
    sx, sy, sz = s * a[0], s * a[1], s * a[2]
    cx, cy, cz = (1.0 - c) * a[0], (1.0 - c) * a[1], (1.0 - c) * a[2]
    R[0], R[4], R[8] = cx * a[0] + c, cy * a[1] + c, cz * a[2] + c
    t = cx * a[1]
    R[1], R[3] = t - sz, t + sz
    t = cx * a[2]
    R[2], R[6] = t + sy, t - sy
    t = cy * a[2]
    R[5], R[7] = t - sx, t + sx


@_compiled
def _exp_rotation(r: np.ndarray, R: np.ndarray) -> None:
    """``R`` (9, row-major) = exp([r]×), DART's exponential map of a rotation vector."""
    theta = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    if theta < 1e-6:
        a, b = 1.0, 0.5
    else:
        a, b = math.sin(theta) / theta, (1.0 - math.cos(theta)) / (theta * theta)
    x, y, z = r[0], r[1], r[2]
    R[0], R[4], R[8] = 1.0 - b * (y * y + z * z), 1.0 - b * (x * x + z * z), 1.0 - b * (x * x + y * y)
    R[1], R[3] = -a * z + b * x * y, a * z + b * x * y
    R[2], R[6] = a * y + b * x * z, -a * y + b * x * z
    R[5], R[7] = -a * x + b * y * z, a * x + b * y * z


@_compiled
def _mat_mul(A: np.ndarray, B: np.ndarray, out: np.ndarray) -> None:
    """``out = A·B`` for 3 × 3 matrices stored row-major in 9-vectors."""
    for i in range(3):
        for j in range(3):
            out[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j]


@_compiled
def _mat_vec(A: np.ndarray, x0: float, x1: float, x2: float) -> tuple[float, float, float]:
    return (A[0] * x0 + A[1] * x1 + A[2] * x2, A[3] * x0 + A[4] * x1 + A[5] * x2,
            A[6] * x0 + A[7] * x1 + A[8] * x2)


@_compiled
def _mat_t_vec(A: np.ndarray, x0: float, x1: float, x2: float) -> tuple[float, float, float]:
    return (A[0] * x0 + A[3] * x1 + A[6] * x2, A[1] * x0 + A[4] * x1 + A[7] * x2,
            A[2] * x0 + A[5] * x1 + A[8] * x2)


@_compiled
def points_W(pose: np.ndarray, body: np.ndarray, p_B: np.ndarray, out: np.ndarray) -> None:
    """``out[n] = R_WB p_B[n] + p_WB`` of body ``body[n]`` (``pose`` of :func:`kinematics`): points
    fixed in their bodies, in world (m)."""
    for n in range(len(body)):
        P = pose[body[n]]
        out[n, 0], out[n, 1], out[n, 2] = _mat_vec(P, p_B[n, 0], p_B[n, 1], p_B[n, 2])
        out[n, 0] += P[9]
        out[n, 1] += P[10]
        out[n, 2] += P[11]


@_compiled
def in_body_frames(pose: np.ndarray, body: np.ndarray, v_W: np.ndarray, out: np.ndarray) -> None:
    """``out[n] = R_WBᵀ v_W[n]`` of body ``body[n]``: world vectors in their bodies' frames."""
    for n in range(len(body)):
        out[n, 0], out[n, 1], out[n, 2] = _mat_t_vec(pose[body[n]], v_W[n, 0], v_W[n, 1],
                                                     v_W[n, 2])


@_compiled
def kinematics(tree_i: np.ndarray, tree_f: np.ndarray, root: int, q: np.ndarray, v: np.ndarray,
               pose: np.ndarray, rel: np.ndarray, vel: np.ndarray) -> None:
    """Every body's pose ``X_WB`` (``pose``), pose in its parent ``X_PB`` (``rel``) and spatial
    velocity in its own frame (``vel``) from DART's generalised positions ``q`` and velocities
    ``v``: the root joint's map (free: ``q = (log R_WB, p_WB)``, ``v = (w_WB_W, v_WB_W)``;
    planar: translations along two axes then a rotation; weld: fixed), then down the tree
    ``X_WC = X_WP·X_PJ·Q(q)`` and ``V_C = Ad(X_CP)·V_P + S·q̇`` (``S = (a, 0)`` revolute,
    ``(0, a)`` prismatic, in the child frame)."""
    P = pose[0]
    if root == FREE:
        _exp_rotation(q[0:3], P[0:9])
        P[9], P[10], P[11] = q[3], q[4], q[5]
        w0, w1, w2 = _mat_t_vec(P, v[0], v[1], v[2])
        u0, u1, u2 = _mat_t_vec(P, v[3], v[4], v[5])
    elif root == PLANAR:
        t1, t2 = tree_f[0, 0:3], tree_f[0, 3:6]
        _axis_rotation(tree_f[0, 12:15], q[2], P[0:9])
        for i in range(3):
            P[9 + i] = t1[i] * q[0] + t2[i] * q[1]
        r = tree_f[0, 12:15]
        w0, w1, w2 = _mat_t_vec(P, r[0] * v[2], r[1] * v[2], r[2] * v[2])
        u0, u1, u2 = _mat_t_vec(P, t1[0] * v[0] + t2[0] * v[1], t1[1] * v[0] + t2[1] * v[1],
                                t1[2] * v[0] + t2[2] * v[1])
    else:
        P[:] = tree_f[0, 0:12]
        w0 = w1 = w2 = u0 = u1 = u2 = 0.0
    rel[0, :] = P
    vel[0, 0], vel[0, 1], vel[0, 2], vel[0, 3], vel[0, 4], vel[0, 5] = w0, w1, w2, u0, u1, u2
    for b in range(1, tree_i.shape[0]):
        parent, kind, k = tree_i[b, 0], tree_i[b, 1], tree_i[b, 2]
        f = tree_f[b]
        a = f[12:15]
        X, Pc = rel[b], pose[b]
        if kind == REVOLUTE:
            _axis_rotation(a, q[k], Pc)  # Q(q), in the row that takes X_WC below
            _mat_mul(f[0:9], Pc, X[0:9])
            X[9], X[10], X[11] = f[9], f[10], f[11]
        else:
            X[0:9] = f[0:9]
            d0, d1, d2 = _mat_vec(f[0:9], a[0] * q[k], a[1] * q[k], a[2] * q[k])
            X[9], X[10], X[11] = f[9] + d0, f[10] + d1, f[11] + d2
        Pp = pose[parent]
        _mat_mul(Pp[0:9], X[0:9], Pc[0:9])
        d0, d1, d2 = _mat_vec(Pp[0:9], X[9], X[10], X[11])
        Pc[9], Pc[10], Pc[11] = Pp[9] + d0, Pp[10] + d1, Pp[11] + d2
        V = vel[parent]
        p0, p1, p2 = X[9], X[10], X[11]
        w0, w1, w2 = _mat_t_vec(X, V[0], V[1], V[2])
        u0, u1, u2 = _mat_t_vec(X, V[3] + V[1] * p2 - V[2] * p1, V[4] + V[2] * p0 - V[0] * p2,
                                V[5] + V[0] * p1 - V[1] * p0)
        rate = v[k]
        if kind == REVOLUTE:
            w0, w1, w2 = w0 + a[0] * rate, w1 + a[1] * rate, w2 + a[2] * rate
        else:
            u0, u1, u2 = u0 + a[0] * rate, u1 + a[1] * rate, u2 + a[2] * rate
        vel[b, 0], vel[b, 1], vel[b, 2], vel[b, 3], vel[b, 4], vel[b, 5] = w0, w1, w2, u0, u1, u2


@_compiled
def generalised_force(tree_i: np.ndarray, tree_f: np.ndarray, root: int, pose: np.ndarray,
                      rel: np.ndarray, wrench: np.ndarray, tau: np.ndarray) -> None:
    """``tau = Σ_b J_bᵀ·wrench_b`` (J_b the body Jacobian of body ``b``, as DART's
    ``getJacobian``), by accumulating the wrenches from the leaves to the root: a joint takes the
    component of its subtree's wrench along its motion, ``S·W``. ``wrench`` is overwritten by the
    subtree sums."""
    for b in range(tree_i.shape[0] - 1, 0, -1):
        parent, kind, k = tree_i[b, 0], tree_i[b, 1], tree_i[b, 2]
        a = tree_f[b, 12:15]
        W = wrench[b]
        if kind == REVOLUTE:
            tau[k] = a[0] * W[0] + a[1] * W[1] + a[2] * W[2]
        else:
            tau[k] = a[0] * W[3] + a[1] * W[4] + a[2] * W[5]
        X = rel[b]
        f0, f1, f2 = _mat_vec(X, W[3], W[4], W[5])
        m0, m1, m2 = _mat_vec(X, W[0], W[1], W[2])
        p0, p1, p2 = X[9], X[10], X[11]
        Wp = wrench[parent]
        Wp[0] += m0 + p1 * f2 - p2 * f1
        Wp[1] += m1 + p2 * f0 - p0 * f2
        Wp[2] += m2 + p0 * f1 - p1 * f0
        Wp[3] += f0
        Wp[4] += f1
        Wp[5] += f2
    W = wrench[0]
    if root == WELD:
        return
    P = pose[0]
    m0, m1, m2 = _mat_vec(P, W[0], W[1], W[2])
    f0, f1, f2 = _mat_vec(P, W[3], W[4], W[5])
    if root == FREE:
        tau[0], tau[1], tau[2], tau[3], tau[4], tau[5] = m0, m1, m2, f0, f1, f2
    else:
        t1, t2, r = tree_f[0, 0:3], tree_f[0, 3:6], tree_f[0, 12:15]
        tau[0] = t1[0] * f0 + t1[1] * f1 + t1[2] * f2
        tau[1] = t2[0] * f0 + t2[1] * f1 + t2[2] * f2
        tau[2] = r[0] * m0 + r[1] * m1 + r[2] * m2


# --- the per-step pass ----------------------------------------------------------------------------


HISTORY_ROWS = 4096  # the α history of the downwash keeps at most this many steps...
HISTORY_KEEP = 2048  # ...then drops its oldest ones down to this many


downwash_angle = _compiled(aero_downwash.downwash_angle_rad)
"""ε of one surface, :func:`wingstudio.aero.downwash.downwash_angle_rad` compiled as it is (the
one copy of the formula, its wake fade included)."""
transport_delay = _compiled(aero_downwash.transport_delay_s)
"""The wake's delay ``lag/V``, :func:`wingstudio.aero.downwash.transport_delay_s` compiled."""


@_compiled
def downwash_angles(row_out: np.ndarray, refs: np.ndarray, dw_i: np.ndarray, dw_f: np.ndarray,
                    dw_row: np.ndarray, t: float, hist_t: np.ndarray, hist_a: np.ndarray,
                    hist_n: np.ndarray, row_in: np.ndarray) -> None:
    """The downwash ε of every strip row into ``row_in[:, 3]`` (docs/dynamics.md, "Forces": the
    one copy of the simulator's downwash): ``ε = f·(eps0 + deps_dalpha · α_source(t − lag/V))``,
    V the feeling wing's airspeed at its reference row, ``α_source`` the source wing's geometric
    α at its reference row (``refs``), now and linearly interpolated (``np.interp``, clamped to
    the oldest step) in the history of earlier steps; ``f`` the wake fade of the feeling wing's
    flow times that of the source's α then (1 in ordinary flight; 0 when the wing ahead is not
    upstream: flying tail-first, backwards, tumbling). The formula is :func:`downwash_angle`
    (``wingstudio.aero.downwash``'s, compiled), the delay :func:`transport_delay`.

    ``row_out[:, 0:2]``: each row's ``vx, vz`` (strip frame, a flow-only pass's). ``dw_i``
    (entries × 2): source and feeling wing; ``dw_f`` (entries × 3): ``eps0_rad, deps_dalpha,
    lag_m``; ``dw_row``: the entry of each row (−1: no downwash, ε = 0). The history — times
    ``hist_t`` (:data:`HISTORY_ROWS` + 1), every wing's α ``hist_a`` (wings × the same) and its
    length ``hist_n[0]`` — first drops the steps at or after ``t`` (a repeated or earlier
    time), then takes this one."""
    n = hist_n[0]
    while n > 0 and hist_t[n - 1] >= t:
        n -= 1
    hist_t[n] = t
    for k in range(refs.shape[0]):
        hist_a[k, n] = math.atan2(-row_out[refs[k], 1], row_out[refs[k], 0])
    n += 1
    if n > HISTORY_ROWS:
        drop = n - HISTORY_KEEP
        hist_t[:HISTORY_KEEP] = hist_t[drop:n].copy()
        hist_a[:, :HISTORY_KEEP] = hist_a[:, drop:n].copy()
        n = HISTORY_KEEP
    hist_n[0] = n
    times = hist_t[:n]
    eps = np.empty(dw_i.shape[0])
    for e in range(dw_i.shape[0]):
        source, k = dw_i[e, 0], dw_i[e, 1]
        vx, vz = row_out[refs[k], 0], row_out[refs[k], 1]
        speed = math.hypot(vx, vz)
        past = np.interp(t - transport_delay(dw_f[e, 2], speed), times, hist_a[source, :n])
        eps[e] = downwash_angle(dw_f[e, 0], dw_f[e, 1], past, vx / speed if speed > 0.0 else 0.0)
    for r in range(dw_row.shape[0]):
        row_in[r, 3] = eps[dw_row[r]] if dw_row[r] >= 0 else 0.0


@_compiled
def antisymmetric_angles(row_out: np.ndarray, row_f: np.ndarray, downwash: bool,
                         row_in: np.ndarray) -> None:
    """The induced angle of the strips' antisymmetric loading, added to ``row_in[:, 3]`` (after
    the downwash, or in its place when there is none): a row r with a mirror m (the strip
    mirrored across the root's x-z plane, ``row_f[r, R_MIRROR]``) has the normal velocity
    ``v_z = S + A`` with ``A = (v_z,r − v_z,m)/2`` its antisymmetric part (a roll rate, a
    sideslip on dihedral), and its section works at the α of ``S + κ·A`` (``κ =
    row_f[r, R_ANTISYMMETRIC]``): strip theory with the wing's own (symmetric) 3-D slope leaves
    out that an antisymmetric loading induces a larger downwash of its own, and κ, from AVL's
    lifting-surface solution of the rolling aircraft (``wingstudio.aero.derivatives``), puts it
    back. A row with a sidewash source (``row_f[r, R_SIDEWASH_ROW]``: a fin's reference row)
    also has its α lowered by ``gain·α_fin`` (``R_SIDEWASH_GAIN``, opposite on the two sides,
    faded by :func:`attached_flow` of the fin's α): the antisymmetric load a fin's root induces
    on the tailplane it stands on, again from AVL. Only α changes here (the force stays on the
    strip's own relative wind, as with the downwash): passive whatever κ and the gain; the
    lift turned by κ's induced angle is :func:`induced_tilt`'s, taken by the share that keeps
    a pair's power non-positive.

    A fin row with a roll source (``row_f[r, R_ROLL_ROW]``, a wing's row at ``y_s`` left of the
    plane of symmetry, and its mirror ``R_ROLL_MIRROR``) has its α lowered by
    ``R_ROLL_GAIN·a_s`` (``R_ROLL_GAIN = gain/y_s``, faded by :func:`attached_flow` of the two
    rows' α): ``a_s``, half the difference of the two rows' α, is the wing's antisymmetric α,
    ``−y_s·p/V`` in a roll at ``p`` (right wing down), so the fin works at ``α + gain·p/V``: the
    sidewash of the rolling wing's antisymmetric loading at the fin (NACA Report 1086), its gain
    from AVL's rolling aircraft (``wingstudio.aero.derivatives.roll_sidewash_factors``)."""
    for r in range(row_out.shape[0]):
        m = int(row_f[r, R_MIRROR])
        eps = 0.0
        if m >= 0:
            vx, vz = row_out[r, 0], row_out[r, 1]
            anti = 0.5 * (vz - row_out[m, 1])
            vz_eff = vz - (1.0 - row_f[r, R_ANTISYMMETRIC]) * anti
            eps += _wrap_pi(math.atan2(-vz, vx) - math.atan2(-vz_eff, vx))
        f = int(row_f[r, R_SIDEWASH_ROW])
        if f >= 0:
            fin = math.atan2(-row_out[f, 1], row_out[f, 0])
            eps -= row_f[r, R_SIDEWASH_GAIN] * attached_flow(fin) * fin
        s = int(row_f[r, R_ROLL_ROW])
        if s >= 0:
            m = int(row_f[r, R_ROLL_MIRROR])
            a_s = math.atan2(-row_out[s, 1], row_out[s, 0])
            a_m = math.atan2(-row_out[m, 1], row_out[m, 0])
            fade = attached_flow(a_s) * attached_flow(a_m)
            eps += row_f[r, R_ROLL_GAIN] * fade * 0.5 * _wrap_pi(a_s - a_m)
        row_in[r, 3] = eps + (row_in[r, 3] if downwash else 0.0)


@_compiled
def tilt_share(own_W: float, tilted_W: float) -> float:
    """The share ``w`` of its turned loads a mirrored pair takes (:func:`induced_tilt`): the
    largest ``w`` in [0, 1] whose blended power ``(1 − w)·own_W + w·tilted_W`` (W, the pair's
    own-wind and turned loads' ``f·v + m_y·ω_y``) is not positive; 0 where none is (own loads
    that already do positive work: the non-passive formula). It is 1 while the turned loads
    do no positive work and falls continuously to 0 as their power rises past 0 (``w →
    own_W/(own_W − tilted_W)``, the blended power held at 0), so the loads have no step where
    the sign of the turned loads' power changes."""
    if tilted_W <= 0.0:
        return 1.0
    if own_W < 0.0:
        return own_W / (own_W - tilted_W)
    return 0.0


@_compiled
def induced_tilt(row_f: np.ndarray, tilted: np.ndarray, row_out: np.ndarray) -> None:
    """Each mirrored pair of rows blends its own-wind loads (``row_out[:, 5:8]``) towards its
    turned loads (``tilted``: ``fx, fz, my``, their power ``f·v + m_y·ω_y`` and the own-wind
    loads' power, NaN for a row without) by the pair's :func:`tilt_share`. κ lowers a row's α
    by the induced angle of the antisymmetric loading (:func:`antisymmetric_angles`);
    lifting-line theory puts the section's force normal to the wind it works in, so the lift is
    turned by that angle as well (back on the wing going down, forward on the one going up:
    the wing's yaw due to roll rate; without it the strips' C_np is 1.7–2.1 times AVL's on the
    bundled models). The turn is antisymmetric, so in a pure roll it works as the antisymmetric
    loading's induced drag and the pair takes it whole; where the turned loads would do
    positive work (a stalled wing, a roll and yaw together) the pair takes only the share that
    keeps its power non-positive: passive whatever the state, and continuous in it (the switch
    between the two loads on the sign of that power, before, was a step in combined roll and
    yaw)."""
    for r in range(tilted.shape[0]):
        m = int(row_f[r, R_MIRROR])
        if m < 0 or not (math.isfinite(tilted[r, 3]) and math.isfinite(tilted[m, 3])):
            continue
        w = tilt_share(tilted[r, 4] + tilted[m, 4], tilted[r, 3] + tilted[m, 3])
        out = row_out[r]
        if w >= 1.0:  # the turned loads as they are (bit for bit where they do no positive work)
            out[5], out[6], out[7] = tilted[r, 0], tilted[r, 1], tilted[r, 2]
        elif w > 0.0:
            for k in range(3):
                out[5 + k] += w * (tilted[r, k] - out[5 + k])


@_compiled
def strip_pass(tree_i: np.ndarray, tree_f: np.ndarray, row_i: np.ndarray, row_f: np.ndarray,
               nodes: np.ndarray, flags: np.ndarray, q: np.ndarray, v: np.ndarray,
               row_in: np.ndarray, thrust: np.ndarray, pose: np.ndarray, rel: np.ndarray,
               vel: np.ndarray, row_out: np.ndarray, wrench: np.ndarray, tau: np.ndarray,
               refs: np.ndarray, dw_i: np.ndarray, dw_f: np.ndarray, dw_row: np.ndarray,
               wind_W: np.ndarray, t: float, hist_t: np.ndarray, hist_a: np.ndarray,
               hist_n: np.ndarray, body_i: np.ndarray, body_f: np.ndarray, body_in: np.ndarray,
               body_out: np.ndarray) -> int:
    """One step's loads: kinematics (unless ``flags[F_KINEMATICS_GIVEN]``), every strip row's
    flow, with ``flags[F_DOWNWASH]`` the downwash angles at time ``t`` into ``row_in[:, 3]`` by
    :func:`downwash_angles` (whose arguments ``refs`` … ``hist_n`` are), each row's α, table
    coefficients, increments (with ``flags[F_CONTROL_ALPHA]`` those of a row with a control
    surface first written into ``row_in[r, 4:7]`` at its α by :func:`control_increments`; else
    as given), ground effect and
    :func:`strip_row` load, the bodies' parasite drag and drag elements (:func:`body_pass` over
    ``body_i`` … ``body_out``), the bodies' wrenches (thrust, strips and drag) and their
    generalised force ``tau``. The air at a row is, in its body frame, ``row_in[:, 0:3]`` with
    ``flags[F_AIR]`` and ``R_WBᵀ·wind_W`` with ``flags[F_WIND]``. Returns the status bits
    :data:`NOT_FINITE` (a load or ``tau`` is not finite) and :data:`BEYOND_QUASI_STEADY` (the
    ``|ω_y|c/2V`` of a row whose ``R_QS_CHECK`` is set exceeds the limit)."""
    root = flags[F_ROOT]
    if not flags[F_KINEMATICS_GIVEN]:
        kinematics(tree_i, tree_f, root, q, v, pose, rel, vel)
    air, downwash, increments = flags[F_AIR] != 0, flags[F_DOWNWASH] != 0, flags[F_INCREMENTS] != 0
    ground, passive = flags[F_GROUND] != 0, flags[F_PASSIVE] != 0
    control_alpha = flags[F_CONTROL_ALPHA] != 0
    wind = flags[F_WIND] != 0
    status = 0
    wrench[:, :] = thrust
    for r in range(row_i.shape[0]):
        b = row_i[r, 0]
        g = row_f[r]
        V6 = vel[b]
        p0, p1, p2 = g[R_P], g[R_P + 1], g[R_P + 2]
        # velocity of the strip centre relative to the body's air: v_B + w_B × p_BS
        s0 = V6[3] + V6[1] * p2 - V6[2] * p1
        s1 = V6[4] + V6[2] * p0 - V6[0] * p2
        s2 = V6[5] + V6[0] * p1 - V6[1] * p0
        if air:
            s0, s1, s2 = s0 - row_in[r, 0], s1 - row_in[r, 1], s2 - row_in[r, 2]
        if wind:
            a0, a1, a2 = _mat_t_vec(pose[b], wind_W[0], wind_W[1], wind_W[2])
            s0, s1, s2 = s0 - a0, s1 - a1, s2 - a2
        vx = s0 * g[R_X] + s1 * g[R_X + 1] + s2 * g[R_X + 2]
        vz = s0 * g[R_Z] + s1 * g[R_Z + 1] + s2 * g[R_Z + 2]
        wy = V6[0] * g[R_Y] + V6[1] * g[R_Y + 1] + V6[2] * g[R_Y + 2]
        out = row_out[r]
        out[0], out[1], out[2] = vx, vz, wy
    if downwash:
        downwash_angles(row_out, refs, dw_i, dw_f, dw_row, t, hist_t, hist_a, hist_n, row_in)
    tilt = flags[F_ANTISYMMETRIC] != 0
    if tilt:
        antisymmetric_angles(row_out, row_f, downwash, row_in)
        downwash = True  # row_in[:, 3] holds every row's angle now
    tilted = np.full((row_i.shape[0] if tilt else 0, 5), np.nan)
    for r in range(row_i.shape[0]):
        g = row_f[r]
        out = row_out[r]
        vx, vz, wy = out[0], out[1], out[2]
        alpha, V, ux, uz = strip_flow(vx, vz, row_in[r, 3], downwash)
        x = (alpha + math.pi) * g[R_INV_STEP]
        if not x >= 0.0:  # α is NaN: the state is not finite
            status |= NOT_FINITE
            out[3:8] = math.nan
            continue
        i = min(int(x), row_i[r, 2])
        j = row_i[r, 1] + i
        frac = x - i
        weight = g[R_WEIGHT]
        cL = (nodes[0, j] + nodes[3, j] * frac) * weight
        cD = (nodes[1, j] + nodes[4, j] * frac) * weight
        cM = (nodes[2, j] + nodes[5, j] * frac) * weight
        if increments:
            if control_alpha and g[R_CONTROL] != CONTROL_NONE:
                control_increments(g, alpha, row_in[r, 4:7])
            attached = attached_flow(alpha)
            cL += attached * row_in[r, 4]
            cD += attached * row_in[r, 5]
            cM += attached * row_in[r, 6]
        if ground:
            cD = cD - g[R_DRAG_INDUCED] * cL * cL
            cL = cL * g[R_LIFT_FACTOR]
        chord = g[R_CHORD]
        fx, fz, my = strip_row(alpha, V, ux, uz, cL, cD, cM, wy, chord, g[R_DAMPING],
                               g[R_IMPLICIT], passive)
        out[3], out[4], out[5], out[6], out[7] = alpha, V, fx, fz, my
        m = int(g[R_MIRROR]) if tilt else -1
        if m >= 0 and g[R_ANTISYMMETRIC] != 1.0:
            # the force on the wind the section works in: turned by the antisymmetric
            # loading's induced angle (the part κ takes off), see induced_tilt below
            uz_t = uz - (1.0 - g[R_ANTISYMMETRIC]) * 0.5 * (vz - row_out[m, 1])
            ft = strip_row(alpha, math.hypot(ux, uz_t), ux, uz_t, cL, cD, cM, wy, chord,
                           g[R_DAMPING], g[R_IMPLICIT], passive)
            tilted[r, 0], tilted[r, 1], tilted[r, 2] = ft
            tilted[r, 3] = ft[0] * vx + ft[1] * vz + ft[2] * wy
            tilted[r, 4] = fx * vx + fz * vz + my * wy
        if g[R_QS_CHECK] != 0.0 and abs(wy) * chord > 2.0 * QUASI_STEADY_LIMIT * V:
            status |= BEYOND_QUASI_STEADY
    if tilt:
        induced_tilt(row_f, tilted, row_out)
    for r in range(row_i.shape[0]):
        b = row_i[r, 0]
        g = row_f[r]
        out = row_out[r]
        if not math.isfinite(out[3]):
            continue
        fx, fz, my = out[5], out[6], out[7]
        p0, p1, p2 = g[R_P], g[R_P + 1], g[R_P + 2]
        # the strip's force f = fx·x̂ + fz·ẑ at p, and its moment my·ŷ
        f0 = fx * g[R_X] + fz * g[R_Z]
        f1 = fx * g[R_X + 1] + fz * g[R_Z + 1]
        f2 = fx * g[R_X + 2] + fz * g[R_Z + 2]
        W = wrench[b]
        W[0] += p1 * f2 - p2 * f1 + my * g[R_Y]
        W[1] += p2 * f0 - p0 * f2 + my * g[R_Y + 1]
        W[2] += p0 * f1 - p1 * f0 + my * g[R_Y + 2]
        W[3] += f0
        W[4] += f1
        W[5] += f2
    status |= body_pass(body_i, body_f, body_in, body_out, pose, vel, wind_W, air, wind, wrench)
    generalised_force(tree_i, tree_f, root, pose, rel, wrench, tau)
    for k in range(tau.shape[0]):
        if not math.isfinite(tau[k]):
            status |= NOT_FINITE
    return status


@_compiled
def largest_of_rows(row_out: np.ndarray, rows: np.ndarray, column: int) -> float:
    """``row_out[rows, column].max()`` without numpy's per-call overhead (a NaN wins, as there):
    the fastest wing's airspeed after every step, for a moving field (``rows`` not empty)."""
    largest: float = row_out[rows[0], column]
    for k in range(1, rows.shape[0]):
        x = row_out[rows[k], column]
        if x > largest or x != x:
            largest = x
    return largest


@_compiled
def within_limits(v: np.ndarray, inv_limit2: np.ndarray) -> bool:
    """``Σ v_i²/limit_i² < 1`` (False for a NaN): the divergence check after every step."""
    total = 0.0
    for i in range(v.shape[0]):
        total += v[i] * v[i] * inv_limit2[i]
    return total < 1.0
