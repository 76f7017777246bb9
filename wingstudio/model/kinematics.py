"""The two kinematic laws every layer shares: poses along a joint tree, and the parallel-axis
theorem. Studio (link poses), model (the fixed-joint merge), flight (mass properties at joint
angles) and dynamics (a servo's inertia about its axis) call these; nobody writes them again.

Example::

    >>> import numpy as np
    >>> X_AB = np.eye(4); X_AB[:3, 3] = (1.0, 0.0, 0.0)          # B 1 m ahead of A
    >>> X_BC = np.eye(4); X_BC[:3, 3] = (0.0, 0.5, 0.0)          # C 0.5 m left of B
    >>> X_WL = tree_poses(["C"], {"B": ("A", X_AB), "C": ("B", X_BC)})   # A, the root, at identity
    >>> sorted(X_WL), X_WL["C"][:3, 3]
    (['A', 'B', 'C'], array([1. , 0.5, 0. ]))
    >>> parallel_axis(np.zeros((3, 3)), 2.0, np.array([0.0, 0.0, 0.5]))  # 2 kg, 0.5 m below O
    array([[0.5, 0. , 0. ],
           [0. , 0.5, 0. ],
           [0. , 0. , 0. ]])
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
import numpy.typing as npt

__all__ = ["cross3", "parallel_axis", "tree_poses"]


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` of two 3-vectors, the same bits as ``np.cross`` (the same products and
    differences), which is slow on single vectors (its axis handling costs tens of µs)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def tree_poses(names: Iterable[str], parent_of: Mapping[str, tuple[str, np.ndarray]]
               ) -> dict[str, np.ndarray]:
    """``X_WF`` (4×4) of every frame along a tree: ``X_WC = X_WP · X_PC`` for each entry
    ``parent_of[C] = (P, X_PC)``; a frame without a parent entry (a root) is at the identity, and
    so is a frame on a cycle or below a missing parent. ``names`` lists the frames wanted; every
    ancestor is returned too."""
    poses: dict[str, np.ndarray] = {}
    limit = len(parent_of)

    def pose(name: str, depth: int) -> np.ndarray:
        if name in poses:
            return poses[name]
        entry = parent_of.get(name)
        X = np.eye(4) if entry is None or depth > limit else pose(entry[0], depth + 1) @ entry[1]
        poses[name] = X
        return X

    for name in names:
        pose(name, 0)
    return poses


def parallel_axis(I_Cm: np.ndarray, mass_kg: float, d: np.ndarray) -> np.ndarray:
    """The inertia (kg·m²) about a point O of a body whose inertia about its centre of mass is
    ``I_Cm``, with ``d`` the vector between the centre of mass and O (either sense), all in the
    same axes: ``I_O = I_Cm + m(|d|²·1 − d dᵀ)``."""
    d = np.asarray(d, dtype=float)
    I_O: np.ndarray = np.asarray(I_Cm, dtype=float) + mass_kg * (
        float(d @ d) * np.eye(3) - np.outer(d, d))
    return I_O


def transform_point(X_AB: npt.ArrayLike, p_B: npt.ArrayLike) -> np.ndarray:
    """``p_A = R_AB · p_B + p_ABo``: the point ``p_B`` (measured in frame B) measured in frame A,
    with ``X_AB`` the 4×4 pose of B in A. The one place a pose moves a point."""
    X = np.asarray(X_AB, dtype=float)
    return np.asarray(X[:3, :3] @ np.asarray(p_B, dtype=float) + X[:3, 3], dtype=float)
