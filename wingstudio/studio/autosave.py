"""The autosave file kept beside the model, so a crash or a closed tab loses nothing.

Example::

    autosave = Autosave.beside(Path("plane.urdf"))   # plane.autosave.urdf
    autosave.write(doc.to_string())
    if autosave.pending(Path("plane.urdf").read_text()):
        text = autosave.read()
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Autosave:
    """An autosave file at ``path``; every write replaces it atomically."""

    path: Path

    @staticmethod
    def beside(model_path: Path) -> Autosave:
        """The autosave of ``model_path``: ``<stem>.autosave<suffix>`` in the same folder."""
        return Autosave(model_path.with_name(f"{model_path.stem}.autosave{model_path.suffix}"))

    def write(self, text: str) -> None:
        """Replace the autosave with ``text`` (written to a temporary file, then renamed)."""
        fd, tmp = tempfile.mkstemp(prefix=".autosave-", dir=self.path.parent)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            os.replace(tmp, self.path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    def read(self) -> str:
        return self.path.read_text(encoding="utf-8")

    def pending(self, saved_text: str) -> bool:
        """True when an autosave exists and differs from the saved model text."""
        return self.path.is_file() and self.read() != saved_text

    def discard(self) -> None:
        self.path.unlink(missing_ok=True)
