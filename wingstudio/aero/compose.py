"""Compose a wing's 360° coefficients from its pre-stall curve and the post-stall flat plate.

Conventions: α in radians over [−π, π]; C_L, C_D, C_M non-dimensional on S = c·b (C_M also on c),
C_M about the quarter chord, positive nose up.

The model (docs/aero.md):

- **Attached flow** (inside the stall angle α_s): a section polar (α_e, c_l, c_d, c_m) and the
  finite-wing figures (AVL's lift slope a_w, span efficiency e). The wing at geometric α runs its
  sections at the effective angle α_e = α − k·C_L with k = 1/a_w − 1/a_s (a_s the section's lift
  slope), so the wing's slope is a_w exactly and the section's bend towards stall is kept:
  C_L(α) = c_l(α_e), C_D = c_d(α_e) + C_L²/(π e AR), C_M = c_m(α_e).
- **Post stall**: the flat plate, C_L = sin 2α, C_D = c_d0 + (2 − c_d0) sin²α, and
  C_M = −C_N (x_cp/c − 0.25) with C_N = C_L cos α + C_D sin α and the centre of pressure
  x_cp/c moving smoothly (C¹, see :func:`x_cp`) from 0.25 at α_s through 0.5 at 90° to 0.75
  at 180°.
- **Blend**: weight w = smoothstep((|α| − α_s)/Δ) (C¹), C = (1 − w)·attached + w·post stall.
  Drake's plate: Δ = 4°. The finite-wing model takes the narrowest Δ ≥ 4° that keeps C_L from
  moving more than :data:`MAX_BLEND_STEP_PER_DEG` between neighbouring degrees
  (:func:`soft_blend_width`): a stall without a lift cliff.
- **Lift rate** (the finite-wing model, :func:`attached_from_section` with ``max_rate_per_rad``):
  the attached wing's lift rises and falls at most about that fast: a 2-D laminar-bubble jump
  of the section steeper than it is spread (:func:`_spread_jumps`), a fall after C_L max slower.
- **Finite wing** (:class:`FiniteStall`, the default; ``post_stall="drake"`` keeps the plate
  above): the plate's broadside drag from the aspect ratio,
  C_D(90°) = 1.11 + 0.018·AR (Hoerner, *Fluid-Dynamic Drag*, 1965, ch. 3, as used by Viterna &
  Corrigan, NASA CP-2230, 1982; capped at the 2-D sharp plate's 1.98, Montgomerie FOI-R-1305:
  beyond stall a wing is a plate),
  so the post-stall normal force is C_N ≈ C_D(90°)·sin α; and **reverse flow** near ±180°: the
  trailing edge is the leading edge, the wing at α_r = α ∓ 180° has the thin-airfoil (finite-wing)
  slope about its new quarter chord (x_cp → 0.75 c), its own stall angle
  :data:`REVERSE_STALL_RAD` (a sharp leading edge, hence no leading-edge suction: C_D adds
  C_L·tan α_r) and a base drag :data:`REVERSE_CD0_FACTOR` × c_d0, blended into the plate like the
  forward stall.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = [
    "BLEND_WIDTH_RAD",
    "MAX_BLEND_STEP_PER_DEG",
    "MAX_LIFT_RATE_PER_RAD",
    "SOFT_STALL_ASPECT_RATIO",
    "CD90",
    "REVERSE_CD0_FACTOR",
    "REVERSE_STALL_RAD",
    "Attached",
    "FiniteStall",
    "hoerner_cd90",
    "attached_from_section",
    "blend_weight",
    "compose",
    "flat_plate",
    "post_stall",
    "soft_blend_width",
    "x_cp",
]

CD90 = 2.0
"""Broadside drag coefficient of the post-stall flat plate (2 sin²α at 90°; published 1.8–2.1)."""
EXTRAPOLATION_RAD = np.radians(1.0)
"""Decay length τ of an attached curve's end slope beyond its data."""
MIN_MAPPING_SLOPE = 0.5
"""Lower bound of dα/dα_e: the section's drop after CL max is limited to keep C_L(α) single-valued."""
BLEND_WIDTH_RAD = np.radians(4.0)
"""Width Δ of the blend from attached flow (at α_s) to the post-stall plate (at α_s + Δ)."""
MAX_BLEND_WIDTH_RAD = np.radians(30.0)
"""The widest blend :func:`soft_blend_width` takes."""
MAX_BLEND_STEP_PER_DEG = 0.07
"""The most C_L may change between neighbouring degrees across the finite-wing stall blend of a
wing of aspect ratio up to :data:`SOFT_STALL_ASPECT_RATIO` (issue 23 asks for at most 0.1)."""
SOFT_STALL_ASPECT_RATIO = 10.0
"""Above this aspect ratio the blend's step bound grows in proportion (a 2-D section, AR → ∞,
keeps Drake's 4° blend): a finite wing's stall spreads along its span, over several degrees
(measured low-Re wings: Ananda et al. 2015, Pelletier & Mueller 2000), a section's does not
(Sheldahl & Klimas's NACA 0012 loses 0.4 of its c_l within 2°)."""
MAX_LIFT_RATE_PER_RAD = float(np.degrees(0.098))
"""|dC_L/dα| the finite-wing model's attached curve keeps to where its section jumps or stalls
(0.098 per degree; a wing whose own slope is steeper keeps 1.1 × its slope)."""

CD90_2D_SHARP = 1.98
"""Broadside drag of an infinite sharp-edged plate (Montgomerie FOI-R-1305, 2004, p. 17)."""
REVERSE_STALL_RAD = np.radians(8.0)
"""Stall angle in reverse flow: the sharp trailing edge, now leading, separates early (NACA 0012,
Sheldahl & Klimas: the lift peaks between 170° and 175°, i.e. 5–10° of reversed angle)."""
REVERSE_CD0_FACTOR = 3.0
"""Minimum drag in reverse flow over the forward one: the flow separates from the blunt new
trailing edge (Sheldahl & Klimas, NACA 0012: 0.025 at 180° against 0.0079 at 0°, ratio 3.2)."""


def hoerner_cd90(aspect_ratio: float) -> float:
    """Broadside drag of a finite wing, 1.11 + 0.018·AR (Hoerner 1965; Viterna & Corrigan 1982),
    at most the 2-D plate's :data:`CD90_2D_SHARP`."""
    return float(min(1.11 + 0.018 * aspect_ratio, CD90_2D_SHARP))


@dataclass(frozen=True)
class FiniteStall:
    """The finite-wing post-stall model of a wing: broadside drag ``cd90`` and the reverse-flow
    wing (``reverse_slope_per_rad`` about the new quarter chord, ``reverse_stall_rad``,
    ``reverse_cd0``; its new leading edge is sharp, so there is no leading-edge suction and the
    force is normal to the chord: C_D = c_d0,rev + C_L·tan α_r, Polhamus's no-suction limit)."""

    cd90: float
    reverse_slope_per_rad: float
    reverse_stall_rad: float
    reverse_cd0: float


@dataclass(frozen=True)
class Attached:
    """Pre-stall wing coefficients at increasing ``alpha_rad``; extended linearly beyond."""

    alpha_rad: np.ndarray
    CL: np.ndarray
    CD: np.ndarray
    CM: np.ndarray

    def at(self, alpha_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Coefficients at ``alpha_rad``: monotone-cubic inside the data; outside, the end slope
        s decays over :data:`EXTRAPOLATION_RAD` (C + s·τ·(1 − e^(−Δα/τ))), so the curve is C¹
        at the ends and moves at most s·τ further. C_D never below its smallest value."""
        lo, hi = self.alpha_rad[0], self.alpha_rad[-1]
        inside = np.clip(alpha_rad, lo, hi)
        beyond_lo = np.maximum(lo - alpha_rad, 0.0)
        beyond_hi = np.maximum(alpha_rad - hi, 0.0)
        tau = EXTRAPOLATION_RAD
        out = []
        from scipy.interpolate import PchipInterpolator  # 0.9 s to import: when a table is made

        for values in (self.CL, self.CD, self.CM):
            interp = PchipInterpolator(self.alpha_rad, values)
            value = interp(inside)
            value = value - interp(lo, 1) * tau * (1.0 - np.exp(-beyond_lo / tau))
            value = value + interp(hi, 1) * tau * (1.0 - np.exp(-beyond_hi / tau))
            out.append(value)
        out[1] = np.maximum(out[1], self.CD.min())
        return out[0], out[1], out[2]

    def up_to(self, stall_rad: float) -> Attached:
        """The curve's points inside ±``stall_rad`` (the finite-wing model blends from there: the
        curve's continuation beyond the stall angle, which the effective-angle mapping carries to
        α_s + k·c_l, is not flown)."""
        keep = np.abs(self.alpha_rad) <= stall_rad + 1e-12
        return Attached(self.alpha_rad[keep], self.CL[keep], self.CD[keep], self.CM[keep])


def flat_plate(
    alpha_rad: np.ndarray, cd0: float = 0.0, cd90: float = CD90
) -> tuple[np.ndarray, np.ndarray]:
    """Flat-plate C_L = (C_D90/2)·sin 2α and C_D = c_d0 + (C_D90 − c_d0)·sin²α (Drake's: C_D90 = 2)."""
    cl = 0.5 * cd90 * np.sin(2.0 * alpha_rad)
    cd = cd0 + (cd90 - cd0) * np.sin(alpha_rad) ** 2
    return cl, cd


def _reverse_flow(
    alpha_rad: np.ndarray, cl: np.ndarray, cd: np.ndarray, finite: FiniteStall
) -> tuple[np.ndarray, np.ndarray]:
    """The plate's C_L, C_D with the reverse-flow wing blended in near ±180°."""
    alpha_r = alpha_rad - np.pi * np.sign(alpha_rad)  # reversed angle, 0 at ±180°
    width = BLEND_WIDTH_RAD
    w = blend_weight(alpha_r, finite.reverse_stall_rad, width)
    cl_r = finite.reverse_slope_per_rad * alpha_r
    cd_r = finite.reverse_cd0 + cl_r * np.tan(alpha_r)
    return (1.0 - w) * cl_r + w * cl, (1.0 - w) * cd_r + w * cd


def x_cp(alpha_abs_rad: np.ndarray, stall_rad: float) -> np.ndarray:
    """Centre of pressure x_cp/c after stall, C¹ in α: 0.25 below α_s; from α_s to 90°
    0.25 + 0.25·(1 − (1 − u)^2.5) with u = (|α| − α_s)/(90° − α_s); from 90° to 180°
    0.5 + 0.25·sin²(90°·v) with v = (|α| − 90°)/90°. So 0.25 at α_s, 0.5 at 90°, 0.75 at 180°,
    level at 90° and 180° (hence smooth across ±180°); NACA 0012 wind-tunnel values 0.43 at 45°
    and 0.66 at 150° are met within 0.03. A stall angle beyond 90° runs the first form to 180°."""
    theta = np.abs(np.asarray(alpha_abs_rad, dtype=float))
    half = np.pi / 2
    if stall_rad >= half:
        u = np.clip((theta - stall_rad) / max(np.pi - stall_rad, 1e-9), 0.0, 1.0)
        beyond: np.ndarray = 0.25 + 0.5 * (1.0 - (1.0 - u) ** 2.5)
        return beyond
    u = np.clip((theta - stall_rad) / (half - stall_rad), 0.0, 1.0)
    v = np.clip((theta - half) / half, 0.0, 1.0)
    cp: np.ndarray = np.where(
        theta <= half, 0.25 + 0.25 * (1.0 - (1.0 - u) ** 2.5), 0.5 + 0.25 * np.sin(half * v) ** 2
    )
    return cp


def post_stall(
    alpha_rad: np.ndarray,
    stall_rad: float,
    cd0: float = 0.0,
    moment: bool = True,
    finite: FiniteStall | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Post-stall flat plate C_L, C_D, C_M (C_M = 0 when ``moment`` is False); ``finite`` the
    finite-wing plate with reverse flow, None Drake's plate."""
    if finite is None:
        cl, cd = flat_plate(alpha_rad, cd0)
    else:
        cl, cd = _reverse_flow(alpha_rad, *flat_plate(alpha_rad, cd0, finite.cd90), finite)
    if not moment:
        return cl, cd, np.zeros_like(cl)
    cn = cl * np.cos(alpha_rad) + cd * np.sin(alpha_rad)
    cm = -cn * (x_cp(np.abs(alpha_rad), stall_rad) - 0.25)
    return cl, cd, cm


def blend_weight(
    alpha_rad: np.ndarray, stall_rad: float, width_rad: float = BLEND_WIDTH_RAD
) -> np.ndarray:
    """0 inside ±α_s, 1 beyond ±(α_s + Δ), smoothstep 3t² − 2t³ between (C¹). Written in
    ufuncs (``np.minimum``/``np.maximum``, not ``np.clip``, the same values) so that it also
    takes a float inside numba (the simulator's kernel compiles the control increments)."""
    t: npt.NDArray[np.float64] = np.minimum(np.maximum(
        (np.abs(alpha_rad) - stall_rad) / width_rad, 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t)


def compose(
    alpha_rad: np.ndarray,
    attached: Attached | None,
    stall_rad: float,
    cd0: float = 0.0,
    moment: bool = True,
    finite: FiniteStall | None = None,
    width_rad: float = BLEND_WIDTH_RAD,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 360° C_L, C_D, C_M on ``alpha_rad`` (``finite``: see :class:`FiniteStall`), blended
    over ``width_rad`` past the stall (at most to 180°).

    ``attached`` None means the flat plate in attached flow too (C_M = 0 inside ±α_s), Drake's
    flat-plate profile. ``moment`` False zeroes the post-stall moment (Drake's stall ≥ 180° trick).
    """
    width = min(width_rad, max(np.pi - stall_rad, 1e-6))
    w = blend_weight(alpha_rad, stall_rad, width)
    post = post_stall(alpha_rad, stall_rad, cd0, moment, finite)
    if attached is None:
        cl, cd = flat_plate(alpha_rad, cd0)
        pre = (cl, cd, np.zeros_like(cl))
    else:
        near = w < 1.0
        pre = (np.zeros_like(alpha_rad), np.zeros_like(alpha_rad), np.zeros_like(alpha_rad))
        for arr, value in zip(pre, attached.at(alpha_rad[near]), strict=True):
            arr[near] = value
    return tuple((1.0 - w) * a + w * p for a, p in zip(pre, post, strict=True))


def soft_blend_width(
    attached: Attached,
    stall_rad: float,
    cd0: float,
    finite: FiniteStall | None,
    min_width_rad: float = BLEND_WIDTH_RAD,
    aspect_ratio: float = SOFT_STALL_ASPECT_RATIO,
) -> float:
    """The narrowest blend width (whole degrees from ``min_width_rad`` up to
    :data:`MAX_BLEND_WIDTH_RAD`) across which C_L changes by at most
    :data:`MAX_BLEND_STEP_PER_DEG` × max(1, AR/:data:`SOFT_STALL_ASPECT_RATIO`) between
    neighbouring degrees, on both sides of the stall."""
    max_step = MAX_BLEND_STEP_PER_DEG * max(1.0, aspect_ratio / SOFT_STALL_ASPECT_RATIO)
    step = np.radians(1.0)
    widest = float(min(MAX_BLEND_WIDTH_RAD, np.pi - stall_rad - step))
    width = float(min(min_width_rad, widest))
    while True:
        side = np.arange(stall_rad - 2 * step, stall_rad + width + 2 * step, step)
        alpha = np.concatenate([-side[::-1], side])
        w = blend_weight(alpha, stall_rad, width)
        cl_post = post_stall(alpha, stall_rad, cd0, False, finite)[0]
        cl = (1.0 - w) * attached.at(alpha)[0] + w * cl_post
        jumps = np.abs(np.diff(cl))[np.diff(alpha) < 1.5 * step]
        if float(np.max(jumps)) <= max_step or width >= widest:
            return width
        width = min(width + step, widest)


def attached_from_section(
    alpha_e_rad: np.ndarray,
    cl: np.ndarray,
    cd: np.ndarray,
    cm: np.ndarray,
    section_slope_per_rad: float,
    wing_slope_per_rad: float,
    e: float,
    aspect_ratio: float,
    moment_per_lift: float | None = None,
    max_rate_per_rad: float | None = None,
) -> Attached:
    """The wing's attached-flow curve from a section polar and the finite-wing figures.

    α = α_e + k·c_l(α_e) with k = 1/a_w − 1/a_s (≥ 0), sampled finely in α_e. Where the section's
    lift falls after its maximum faster than dc_l/dα_e = −(1 − MIN_MAPPING_SLOPE)/k, the fall is
    limited (the induced-angle feedback would otherwise fold the curve back on itself); C_D adds
    the induced drag C_L²/(π e AR). ``moment_per_lift`` (a configuration's dC_m/dC_L about c/4)
    replaces the section's moment by C_m = C_m0 + moment_per_lift · C_L, C_m0 the section's at
    zero lift.

    ``max_rate_per_rad`` S (the finite-wing model; None: Drake's composition as above): the wing's
    lift may rise at most max(S, 1.1 a_w) per rad (a steeper section jump is spread by
    :func:`_spread_jumps`) and fall at most S: the section's fall is limited to
    dc_l/dα_e ≥ −S/(1 + k·S), which is dC_L/dα ≥ −S. C_D and C_M keep the section's at α_e.
    """
    k = max(1.0 / wing_slope_per_rad - 1.0 / section_slope_per_rad, 0.0)
    from scipy.interpolate import PchipInterpolator  # 0.9 s to import: when a table is made

    fine = np.linspace(alpha_e_rad[0], alpha_e_rad[-1], 20 * len(alpha_e_rad))
    cl_f, cd_f, cm_f = (PchipInterpolator(alpha_e_rad, v)(fine) for v in (cl, cd, cm))
    if max_rate_per_rad is not None:
        rise = max(max_rate_per_rad, 1.1 * wing_slope_per_rad)
        cl_f = _spread_jumps(fine, cl_f, _section_rate(rise, k))
        cl_f = _limit_fall(fine, cl_f, -max_rate_per_rad / (1.0 + k * max_rate_per_rad))
    elif k > 0.0:
        cl_f = _limit_fall(fine, cl_f, -(1.0 - MIN_MAPPING_SLOPE) / k)
    if moment_per_lift is not None:
        cm_f = cm_f[np.argmin(np.abs(cl_f))] + moment_per_lift * cl_f
    alpha = fine + k * cl_f
    cd_wing = cd_f + cl_f**2 / (np.pi * e * aspect_ratio)
    return Attached(alpha, cl_f, cd_wing, cm_f)


def _section_rate(wing_rate_per_rad: float, k: float) -> float:
    """The section slope dc_l/dα_e at which the wing's dC_L/dα = c_l'/(1 + k·c_l') reaches
    ``wing_rate_per_rad`` (infinite when the induced-angle factor k alone keeps it below)."""
    if k * wing_rate_per_rad >= 1.0:
        return float("inf")
    return wing_rate_per_rad / (1.0 - k * wing_rate_per_rad)


def _spread_jumps(x: np.ndarray, cl: np.ndarray, max_slope: float) -> np.ndarray:
    """``cl`` unchanged where it rises nowhere faster than ``max_slope``; else each run of
    steeper segments (a laminar-bubble jump) is cut to ``max_slope`` and its excess rise given,
    up to ``max_slope``, to the segments next to it on the side away from the wing's flight:
    outward from zero lift for a jump on one side of it (so a symmetric section stays
    symmetric), towards negative lift for a jump through zero lift (a cambered section's bubble
    at low Re; its positive branch, where the wing flies, keeps its values). The values beyond the
    changed stretch are kept: a jump keeps its height, spread over more degrees."""
    if not np.isfinite(max_slope):
        return cl
    h = np.diff(x)
    slopes = np.diff(cl) / h
    steep = slopes > max_slope
    if not np.any(steep):
        return cl
    changed = np.zeros(len(slopes), dtype=bool)
    for first, last in _runs(steep):
        excess = float(np.sum((slopes[first : last + 1] - max_slope) * h[first : last + 1]))
        slopes[first : last + 1] = max_slope
        changed[first : last + 1] = True
        order = range(last + 1, len(slopes)) if cl[first] >= 0.0 else range(first - 1, -1, -1)
        for j in order:
            if excess <= 0.0:
                break
            give = min(max(max_slope - slopes[j], 0.0) * h[j], excess)
            slopes[j] += give / h[j]
            excess -= give
            changed[j] = True
    centre = int(np.argmin(np.abs(cl)))
    anchor = next((i for i in range(centre, len(cl)) if (i == len(slopes) or not changed[i])
                   and (i == 0 or not changed[i - 1])), centre)
    return _rebuild(x, slopes, anchor, float(cl[anchor]))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True in ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))


def _limit_fall(x: np.ndarray, y: np.ndarray, min_slope: float) -> np.ndarray:
    """``y`` with every segment's slope raised to at least ``min_slope``, rebuilt outward from
    the point of least |y| (the zero-lift angle) so the attached part is unchanged."""
    slopes = np.maximum(np.diff(y) / np.diff(x), min_slope)
    centre = int(np.argmin(np.abs(y)))
    return _rebuild(x, slopes, centre, float(y[centre]))


def _rebuild(x: np.ndarray, slopes: np.ndarray, centre: int, y_centre: float) -> np.ndarray:
    """The curve through (x[centre], y_centre) with the segment ``slopes``."""
    steps = slopes * np.diff(x)
    out = np.empty(len(x))
    out[centre] = y_centre
    out[centre + 1 :] = y_centre + np.cumsum(steps[centre:])
    out[:centre] = y_centre - np.cumsum(steps[:centre][::-1])[::-1]
    return out
