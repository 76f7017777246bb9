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


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Stop a Ray that a test left running in this process (``run_study`` keeps the Ray it
    started, as a script's next study wants) while the session is still in control, rather than
    in Ray's own ``atexit`` handler during interpreter shutdown."""
    import sys

    ray = sys.modules.get("ray")
    if ray is not None and ray.is_initialized():
        ray.shutdown()


@pytest.fixture
def drake_copy(tmp_path: Path) -> Path:
    """A writable copy of Drake's Wingeron folder; returns the copied Plane.URDF."""
    import shutil

    shutil.copytree(DRAKE / "Wingeron", tmp_path / "Wingeron")
    return tmp_path / "Wingeron" / "Plane.URDF"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def studio_copy(tmp_path: Path):
    """``open(model) -> Studio``: a studio (in this process, no browser) on a copy of a model's
    folder, stopped after the test."""
    import shutil

    from wingstudio.studio.app import Studio

    opened = []

    def open_(model: Path) -> Studio:
        folder = tmp_path / f"{model.parent.name}-{len(opened)}"
        shutil.copytree(model.parent, folder)
        opened.append(Studio.open(folder / model.name, port=free_port()))
        return opened[-1]

    yield open_
    for studio in opened:
        studio.stop()


@pytest.fixture(scope="module")
def local_ray():
    """A local Ray on 2 CPUs, started once per test module (it takes seconds), shut down after."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()
