"""Shared paths of the test suite."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
DRAKE = DATA / "drake"
PLANE_URDF = DRAKE / "Wingeron" / "Plane.URDF"
GLIDER_URDF = DRAKE / "Glider" / "GliderBalanced.urdf"
DRAKE_MODELS = [PLANE_URDF, GLIDER_URDF]
SAMPLES = ROOT / "sample_models"
SAMPLE_GLIDER = SAMPLES / "glider" / "glider.urdf"
SAMPLE_PLANE = SAMPLES / "plane" / "plane.urdf"


@pytest.fixture
def drake_copy(tmp_path: Path) -> Path:
    """A writable copy of Drake's Wingeron folder; returns the copied Plane.URDF."""
    import shutil

    shutil.copytree(DRAKE / "Wingeron", tmp_path / "Wingeron")
    return tmp_path / "Wingeron" / "Plane.URDF"
