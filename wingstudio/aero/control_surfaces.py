"""A control surface's increments to its wing's coefficients, as the simulator flies them at run
time: :func:`control_surface_coefficients` (AVL's derivatives for small deflections, the
flat-plate panel for large ones, blended C¹), and Drake's linearised panel (:func:`drake_panel`).

Frames and signs: the increments are on the wing's own area and chord, C_m about its quarter
chord, positive nose up; α and δ in radians, δ positive trailing edge up (right-handed about the
element's +y axis, as the simulator's joints and panels), except where Drake's panel keeps
Drake's signs (docs/dynamics.md, "Physics modes"). The derivatives come from the configuration
analysis (:class:`~wingstudio.aero.config_types.ControlDerivatives`,
:mod:`wingstudio.aero.configuration`). Pure: no AVL here.
"""

from __future__ import annotations

import math

import numpy as np

from . import compose
from .config_types import ControlDerivatives

__all__ = ["LINEAR_DEFLECTION_RAD", "PLATE_DEFLECTION_RAD", "control_surface_coefficients",
           "drake_panel", "flap_increments"]

LINEAR_DEFLECTION_RAD = float(np.radians(10.0))
"""Up to this |δ| a control's increments are AVL's derivatives times δ."""
PLATE_DEFLECTION_RAD = float(np.radians(25.0))
"""From this |δ| on they are the flat-plate panel's (Drake's model); blended C¹ between."""


def drake_panel(channel: str, element: str, flap_chord_ratio: float) -> ControlDerivatives:
    """Drake's control-surface panel (MATLAB Drake's ``RigidBodyWingWithControlSurface``) as the
    increments :func:`control_surface_coefficients` flies: the panel's flat-plate coefficients at
    α + u, linearised about u = 0 and times u, on its wing (``flap_chord_ratio`` c_f/c of the
    main wing's chord, the panel's area over the wing's): see :func:`_drake_panel_increments`.
    The own derivatives are their values at α = 0 (the aircraft ones are not known: nan)."""
    ratio = float(flap_chord_ratio)
    return ControlDerivatives(channel, element, "flap", ratio, 2.0 * ratio, 0.0,
                              (1.0 + ratio) * ratio, math.nan, math.nan, None, drake_panel=True)


def _drake_panel_increments(alpha: np.ndarray, delta: np.ndarray, ratio: np.ndarray | float
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Drake's panel on its wing's area and chord, C_m nose up: Drake's ``flatplate`` of the
    control surface, ½ρS_f·2 sin(α+u)cos(α+u) (lift) and ½ρS_f·2 sin²(α+u) (drag), with the
    moment ρ·r·S_f·sin(α+u)cos(α+u), r = c/2 + c_f/2, differentiated at u = 0 and times u
    (``computeSpatialForce``'s B matrix: lift and drag at the wing origin, the moment a couple
    that pitches the nose up for u > 0): ΔC_L = 2(c_f/c)·cos 2α·u, ΔC_D = 2(c_f/c)·sin 2α·u,
    ΔC_m = (1 + c_f/c)(c_f/c)·cos 2α·u. A positive u raises the panel's angle of attack (its lift
    grows, as a trailing edge going down would make it) and pitches the nose up: Drake's signs,
    which disagree with each other (docs/dynamics.md, "Physics modes")."""
    c2, s2 = np.cos(2.0 * alpha), np.sin(2.0 * alpha)
    return 2.0 * ratio * c2 * delta, 2.0 * ratio * s2 * delta, (1.0 + ratio) * ratio * c2 * delta


def control_surface_coefficients(
    alpha_rad: float | np.ndarray,
    delta_rad: float | np.ndarray,
    derivatives: ControlDerivatives,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Increments (ΔC_L, ΔC_D, ΔC_m) a flap deflected by ``delta_rad`` (positive trailing edge
    up) adds to its wing at ``alpha_rad``; on the wing's own area and chord, C_m about its
    quarter chord, positive nose up. Pure.

    Small deflections: ``derivatives`` (AVL's) times δ. Large ones: the flap as a flat-plate panel
    of chord ratio c_f/c at α − δ, minus the same panel undeflected, its normal force at the
    flap's mid chord (0.75 − c_f/2c chords behind the quarter chord) — the panel model Drake
    used. Blend weight :func:`compose.blend_weight` (smoothstep) from
    :data:`LINEAR_DEFLECTION_RAD` to :data:`PLATE_DEFLECTION_RAD` (:func:`flap_increments`).
    Where ``derivatives.drake_panel`` (per row when the fields are arrays), Drake's linearised
    panel instead, at every deflection (:func:`_drake_panel_increments`).
    """
    alpha = np.asarray(alpha_rad, dtype=float)
    delta = np.asarray(delta_rad, dtype=float)
    ratio = derivatives.flap_chord_ratio
    drake = np.asarray(derivatives.drake_panel, dtype=bool)
    blended = flap_increments(alpha, delta, ratio, derivatives.dCL_ddelta_per_rad,
                              derivatives.dCD_ddelta_per_rad, derivatives.dCm_ddelta_per_rad)
    if not np.any(drake):
        return blended
    panel = _drake_panel_increments(alpha, delta, ratio)
    d_l, d_d, d_m = (np.where(drake, p, b) for p, b in zip(panel, blended, strict=True))
    return d_l, d_d, d_m


def flap_increments(alpha: np.ndarray, delta: np.ndarray, ratio: np.ndarray | float,
                    dCL_ddelta: np.ndarray | float, dCD_ddelta: np.ndarray | float,
                    dCm_ddelta: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`control_surface_coefficients` of a flap that is not Drake's panel, from the
    derivatives' fields (``ratio`` c_f/c, the three derivatives per rad): the linear increments
    ``derivative·δ`` blended into the flat-plate panel's by :func:`compose.blend_weight` of δ.
    Written in operators and NumPy ufuncs only: it takes arrays here, and the simulator's kernel
    compiles it as it is for one strip row at a time (``wingstudio.dynamics.kernel``), so the
    increments the simulator flies at each strip's α are this formula, bit for bit."""
    cl_d, cd_d = compose.flat_plate(alpha - delta)
    cl_0, cd_0 = compose.flat_plate(alpha)
    d_cl, d_cd = ratio * (cl_d - cl_0), ratio * (cd_d - cd_0)
    d_cn = d_cl * np.cos(alpha) + d_cd * np.sin(alpha)
    d_cm = -d_cn * (0.75 - 0.5 * ratio)
    w = compose.blend_weight(delta, LINEAR_DEFLECTION_RAD, PLATE_DEFLECTION_RAD - LINEAR_DEFLECTION_RAD)
    return ((1.0 - w) * (dCL_ddelta * delta) + w * d_cl,
            (1.0 - w) * (dCD_ddelta * delta) + w * d_cd,
            (1.0 - w) * (dCm_ddelta * delta) + w * d_cm)
