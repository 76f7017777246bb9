"""What is selected: a link, a collision of a link, or a force element.

Example::

    sel = Selection.force_element("LeftWing_force")
    sel.label            # "force element LeftWing_force"
    Selection.parse(sel.key) == sel
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from wingstudio.model import Document
from wingstudio.model.views import Collision, ForceElement, Link

SelectionKind = Literal["link", "collision", "force_element"]


@dataclass(frozen=True)
class Selection:
    """``name`` is the link (for a link or a collision) or the element; ``index`` the collision's."""

    kind: SelectionKind
    name: str
    index: int | None = None

    @staticmethod
    def link(name: str) -> Selection:
        return Selection("link", name)

    @staticmethod
    def collision(link: str, index: int) -> Selection:
        return Selection("collision", link, index)

    @staticmethod
    def force_element(name: str) -> Selection:
        return Selection("force_element", name)

    @property
    def key(self) -> str:
        """A one-line text for the tree dropdown, e.g. ``collision Fuselage #0``."""
        if self.kind == "collision":
            return f"collision {self.name} #{self.index}"
        return f"{self.kind.replace('_', ' ')} {self.name}"

    @property
    def label(self) -> str:
        return self.key

    @staticmethod
    def parse(key: str) -> Selection:
        """The inverse of :attr:`key`."""
        if key.startswith("collision "):
            link, _, index = key[len("collision ") :].rpartition(" #")
            return Selection.collision(link, int(index))
        if key.startswith("force element "):
            return Selection.force_element(key[len("force element ") :])
        if key.startswith("link "):
            return Selection.link(key[len("link ") :])
        raise ValueError(f"not a selection key: {key!r}")

    def resolve(self, doc: Document) -> Link | Collision | ForceElement | None:
        """The selected view in ``doc``, or ``None`` when it no longer exists."""
        if self.kind == "force_element":
            return next((f for f in doc.force_elements if f.name == self.name), None)
        link = next((lk for lk in doc.links if lk.name == self.name), None)
        if link is None or self.kind == "link":
            return link
        if self.index is None or not 0 <= self.index < len(link.collisions):
            return None
        return link.collisions[self.index]


def all_selections(doc: Document) -> list[Selection]:
    """Every selectable thing, in tree order: each link, then its collisions; then the elements."""
    out: list[Selection] = []
    for link in doc.links:
        out.append(Selection.link(link.name))
        out.extend(Selection.collision(link.name, c.index) for c in link.collisions)
    out.extend(Selection.force_element(f.name) for f in doc.force_elements)
    return out
