"""The model tree: the primary selector of the Edit tab.

Each link is a folder nested in its parent link's folder (along the joints, the root first),
holding a button that selects the link, its visuals (listed: a visual is not selectable), a
button per collision and per force element on the link, and a button per joint to a child link
(which selects that child: its inspector edits the joint). A click selects through ``select``,
as a click in the 3-D view does; :meth:`ModelTree.show` marks the selected item's buttons (the
selected colour), so that the tree follows a selection made in 3-D.

Example::

    tree = ModelTree(server.gui, select=studio.select)
    tree.update(doc)                          # after any document change
    tree.show(Selection.link("elevator"))     # after any selection
    tree.click(Selection.link("elevator"))    # what a click on its button does
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import viser

from wingstudio.model import Document
from wingstudio.model.views import Geometry, Link

from .selection import Selection

SELECTED_COLOR: Literal["blue"] = "blue"
"""The colour of the selected item's buttons (the others have viser's default)."""

Select = Callable[[Selection | None, viser.ClientHandle | None], None]


class ModelTree:
    """Folders of buttons for ``doc``'s links, their visuals, collisions, force elements and
    joints, inside ``gui``'s current container."""

    def __init__(self, gui: viser.GuiApi, select: Select) -> None:
        self.gui = gui
        self.select = select
        self._folder = gui.add_folder("Model tree")
        self._handles: list[Any] = []
        self._buttons: dict[Selection, list[viser.GuiButtonHandle]] = {}
        self._structure: tuple[Any, ...] | None = None
        self._shown: Selection | None = None

    def update(self, doc: Document) -> None:
        """Rebuild the tree when the model's structure (links, joints, collisions, visuals,
        force elements) changed; keep the selected item marked."""
        structure = _structure(doc)
        if structure == self._structure:
            return
        self._structure = structure
        for handle in reversed(self._handles):
            handle.remove()
        self._handles, self._buttons = [], {}
        children: dict[str, list[tuple[str, str, str]]] = {}
        for j in doc.joints:
            children.setdefault(j.parent, []).append((j.name, j.type, j.child))
        links = {link.name: link for link in doc.links}
        carried = {j.child for j in doc.joints}
        seen: set[str] = set()
        with self._folder:
            for root in (name for name in links if name not in carried):
                self._add_link(doc, links, children, root, seen)
            for name in links:   # links no root reaches (a cycle, a missing parent)
                self._add_link(doc, links, children, name, seen)
        self.show(self._shown)

    def show(self, selection: Selection | None) -> None:
        """Mark ``selection``'s buttons (a link's: its own and the joint's that carries it)."""
        self._shown = selection
        for item, buttons in self._buttons.items():
            color = SELECTED_COLOR if item == selection else None
            for button in buttons:
                if button.color != color:
                    button.color = color

    def selected_labels(self) -> list[str]:
        """The labels of the marked buttons (what the tree shows as selected)."""
        return [b.label for buttons in self._buttons.values() for b in buttons
                if b.color == SELECTED_COLOR]

    def labels(self) -> list[str]:
        """Every button's label, in tree order."""
        return [h.label for h in self._handles if isinstance(h, viser.GuiButtonHandle)]

    def click(self, label: str, client: viser.ClientHandle | None = None) -> None:
        """Do what a click on the button labelled ``label`` does (for scripts and tests)."""
        for item, buttons in self._buttons.items():
            if any(b.label == label for b in buttons):
                self.select(item, client)
                return
        raise KeyError(f"no button {label!r} in the model tree")

    def _add_link(self, doc: Document, links: dict[str, Link],
                  children: dict[str, list[tuple[str, str, str]]], name: str,
                  seen: set[str]) -> None:
        """``name``'s folder and, inside it, its children's (a joint cycle stops at a link
        already placed: the model's problems name it)."""
        if name in seen or name not in links:
            return
        seen.add(name)
        link = links[name]
        folder = self.gui.add_folder(f"link {name}")
        self._handles.append(folder)
        with folder:
            self._button(f"select link {name}", Selection.link(name))
            for v in link.visuals:
                note = self.gui.add_markdown(f"visual {v.index}: {_shape(v.geometry)}")
                self._handles.append(note)
            for c in link.collisions:
                self._button(f"collision {name} #{c.index}: {_shape(c.geometry)}",
                             Selection.collision(name, c.index))
            for fe in doc.force_elements:
                if fe.parent == name:
                    self._button(f"force element {fe.name} ({fe.kind})",
                                 Selection.force_element(fe.name))
            for joint, jtype, child in children.get(name, []):
                self._button(f"joint {joint} ({jtype}) → {child}", Selection.link(child))
                self._add_link(doc, links, children, child, seen)

    def _button(self, label: str, selection: Selection) -> None:
        button = self.gui.add_button(label)

        def clicked(event: viser.GuiEvent) -> None:
            self.select(selection, event.client)

        button.on_click(clicked)
        self._handles.append(button)
        self._buttons.setdefault(selection, []).append(button)


def _shape(g: Geometry) -> str:
    """``box``, ``mesh wing.stl``…: what a tree row says of a geometry."""
    return f"mesh {g.filename}" if g.kind == "mesh" and g.filename else g.kind


def _structure(doc: Document) -> tuple[Any, ...]:
    """What the tree shows of ``doc``: a change of it rebuilds the tree."""
    return (
        tuple((lk.name, tuple(_shape(v.geometry) for v in lk.visuals),
               tuple(_shape(c.geometry) for c in lk.collisions)) for lk in doc.links),
        tuple((j.name, j.type, j.parent, j.child) for j in doc.joints),
        tuple((fe.kind, fe.name, fe.parent) for fe in doc.force_elements),
    )
