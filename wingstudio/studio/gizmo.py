"""The transform gizmo on the selection: wings and thrusters translate, collisions also rotate.

The gizmo sits at the element's world pose, turned like the element's parent link for a
translate-only element so its arrows are the link's x, y, z. A drag is one undo step.

Example::

    gizmo = SelectionGizmo(server.scene, session)
    gizmo.attach(Selection.force_element("LeftWing_force"), X_WL)
    gizmo.moved(position_W, wxyz_W)         # what a drag calls; also used by the benchmark
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
import viser
import viser.transforms as tf

from wingstudio.model import ModelError
from wingstudio.model.views import Collision, Link, Origin

from . import commands
from .kinematics import tidy
from .selection import Selection
from .session import EditSession


class SelectionGizmo:
    """One transform control following the selection; ``snap_m`` > 0 rounds translations."""

    def __init__(
        self,
        scene: viser.SceneApi,
        session: EditSession,
        on_refused: Callable[[str, viser.ClientHandle | None], None],
        scale_m: float = 0.2,
    ) -> None:
        self.scene = scene
        self.session = session
        self.on_refused = on_refused
        self.scale_m = scale_m
        self.snap_m = 0.0
        #: Called with the selection and the drag's undo merge key when a drag ends.
        self.on_drag_end: Callable[[Selection, str], None] | None = None
        self.selection: Selection | None = None
        self._handle: viser.TransformControlsHandle | None = None
        self._rotates = False
        self._X_WP = np.eye(4)
        self._gestures = itertools.count()
        self._gesture = ""

    def attach(self, selection: Selection | None, X_WL: dict[str, np.ndarray]) -> None:
        """Put the gizmo on ``selection`` (or remove it); call after every document change."""
        target = selection.resolve(self.session.doc) if selection is not None else None
        if selection is None or target is None or isinstance(target, Link):
            self._remove()
            self.selection = None
            return
        rotates = isinstance(target, Collision)
        parent = target.link if isinstance(target, Collision) else target.parent
        self._X_WP = X_WL.get(parent, np.eye(4))
        X_WE = self._X_WP @ target.origin.matrix()
        R_WG = X_WE[:3, :3] if rotates else self._X_WP[:3, :3]
        if self._handle is None or rotates != self._rotates or selection != self.selection:
            self._remove()
            self._rotates = rotates
            self._handle = self.scene.add_transform_controls(
                "/gizmo", scale=self.scale_m, disable_rotations=not rotates, depth_test=False,
                wxyz=tf.SO3.from_matrix(R_WG).wxyz, position=X_WE[:3, 3],
            )
            self._handle.on_update(self._dragged)
        else:
            self._handle.wxyz = tf.SO3.from_matrix(R_WG).wxyz
            self._handle.position = X_WE[:3, 3]
        self.selection = selection

    def moved(self, position_W: np.ndarray, wxyz_W: np.ndarray, merge_key: str = "") -> None:
        """Apply a gizmo pose (world) to the selection's origin in its parent link."""
        with self.session.lock:
            target = self.selection.resolve(self.session.doc) if self.selection else None
            if self.selection is None or target is None or isinstance(target, Link):
                return
            X_WG = np.eye(4)
            X_WG[:3, :3] = tf.SO3(np.asarray(wxyz_W)).as_matrix()
            X_WG[:3, 3] = position_W
            X_PG = np.linalg.inv(self._X_WP) @ X_WG
            xyz = X_PG[:3, 3]
            if self.snap_m > 0:
                xyz = np.round(xyz / self.snap_m) * self.snap_m
            rpy = Origin.from_matrix(X_PG).rpy if self._rotates else target.origin.rpy
            origin = Origin(tidy(xyz), tidy(rpy) if self._rotates else rpy)
            commands.set_origin(self.session, self.selection, origin, merge_key or None)

    def _dragged(self, event: viser.TransformControlsEvent) -> None:
        if event.phase == "start":
            self._gesture = f"gizmo-{next(self._gestures)}"
        try:
            self.moved(event.target.position, event.target.wxyz, self._gesture)
            if event.phase == "end" and self.on_drag_end is not None and self.selection:
                self.on_drag_end(self.selection, self._gesture)
        except ModelError as err:
            self.on_refused(str(err), event.client)

    def _remove(self) -> None:
        if self._handle is not None:
            self._handle.remove()
            self._handle = None

