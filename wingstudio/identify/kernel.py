"""The measured wind's frozen field, compiled (numba): the simulator reads it at every step (at the
strips and at the body-drag points), where numpy's per-call overhead was most of the step's cost
(a 0.5 s segment of the sample plane flew at 0.25 ms a step through a measured wind, 0.046 ms in
still air). :func:`frozen_air` fills a pass's air at the strips and the body-drag points in one
call (the points, the field, the steady wind and the turn into each body's frame), into the
layout's own arrays: the simulator's :class:`~wingstudio.dynamics.air.Air` without its per-step
Python and allocations, the same arithmetic in the same order. Imported by
:class:`wingstudio.identify.model.MeasuredWind` when one is made, so numba is not loaded by
``wingstudio --help``; cached on disk as :mod:`wingstudio.dynamics.kernel` is, keyed by this
file's stamp alone: :func:`frozen_air` compiles the kernel's ``points_W`` and ``in_body_frames``
into itself, so touch this file after editing those (or the kernel's pose layout)."""

from __future__ import annotations

import numpy as np

from wingstudio.dynamics.kernel import _compiled, in_body_frames, points_W

__all__ = ["frozen_wind", "frozen_air"]


@_compiled
def frozen_wind(t_s: float, x_ref_m: float, speed_mps: float, t_grid: np.ndarray,
                wind_x: np.ndarray, wind_z: np.ndarray, p_W: np.ndarray) -> np.ndarray:
    """The wind (n × 3, world, m/s) at the points ``p_W`` (n × 3, world) at time ``t_s``: the
    reference's history (``wind_x``, ``wind_z`` at the times ``t_grid``, linear between them,
    held beyond their ends) read ``Δx/V`` later for a point ``Δx`` ahead of the reference
    (Taylor's hypothesis; :class:`~wingstudio.identify.model.MeasuredWind`)."""
    t = t_s + (p_W[:, 0] - x_ref_m) / speed_mps
    out = np.zeros((p_W.shape[0], 3))
    out[:, 0] = np.interp(t, t_grid, wind_x)
    out[:, 2] = np.interp(t, t_grid, wind_z)
    return out


@_compiled
def frozen_air(t_s: float, x_ref_m: float, speed_mps: float, t_grid: np.ndarray,
               wind_x: np.ndarray, wind_z: np.ndarray, wind_W: np.ndarray, pose: np.ndarray,
               strip_body: np.ndarray, p_BS: np.ndarray, row_in: np.ndarray, body_i: np.ndarray,
               body_f: np.ndarray, body_in: np.ndarray, p_W: np.ndarray, air_W: np.ndarray,
               air_B: np.ndarray) -> None:
    """The air (:func:`frozen_wind` plus the steady ``wind_W``) at every strip row into
    ``row_in[:, :3]`` and at every body-drag point into ``body_in``, each in its body's frame,
    from the poses ``pose`` of the pass's kinematics: the strips' centres ``p_BS`` in the bodies
    ``strip_body``, the body-drag points ``body_f[:, :3]`` in ``body_i[:, 0]``. ``p_W``,
    ``air_W`` and ``air_B`` are scratch (strips + body points) × 3."""
    n_s = strip_body.shape[0]
    n_b = body_in.shape[0]
    points_W(pose, strip_body, p_BS, p_W[:n_s])
    if n_b:
        points_W(pose, body_i[:, 0], body_f[:, :3], p_W[n_s:n_s + n_b])
    wind = frozen_wind(t_s, x_ref_m, speed_mps, t_grid, wind_x, wind_z, p_W[:n_s + n_b])
    for n in range(n_s + n_b):
        for j in range(3):
            air_W[n, j] = wind[n, j] + wind_W[j]
    in_body_frames(pose, strip_body, air_W[:n_s], air_B[:n_s])
    for n in range(n_s):
        for j in range(3):
            row_in[n, j] = air_B[n, j]
    if n_b:
        in_body_frames(pose, body_i[:, 0], air_W[n_s:n_s + n_b], body_in)
