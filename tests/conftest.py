"""Shared paths and fixtures of the test suite, and how it runs on several processes.

The suite runs under pytest-xdist (``scripts/test.sh``: ``-n auto --dist loadgroup``). Every test
is safe to run beside any other: each has its own temporary folder, the coefficient cache is
written atomically by content, XFOIL's virtual display is each process's own, a studio server
reports the port it bound. What must not be split is grouped (see
:func:`pytest_collection_modifyitems`): the browser tests (one Chromium), the tests that start
Ray (one Ray at a time) and the tests of a module that share a module-scoped fixture (built
once, on one worker).
"""

from __future__ import annotations

import fcntl
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

# One BLAS thread per process (unless the caller says otherwise): the suite runs a worker per core
# (xdist), so OpenBLAS's threads (numpy's and the one CasADi's IPOPT and MUMPS link) only contend
# for cores the other worker is using, and spin while they wait. Set before any of them is loaded
# (the controlling process reads this file before it starts the workers, which inherit it; so do
# the programs a test starts). The sample glider's perching plan: 68.7 -> 63.9 CPU s, 4.1 -> 0.4 of
# them system time, the same plan bit for bit.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest  # noqa: E402  (after the environment above)

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
DRAKE = DATA / "drake"
PLANE_URDF = DRAKE / "Wingeron" / "Plane.URDF"
GLIDER_URDF = DRAKE / "Glider" / "GliderBalanced.urdf"
DRAKE_MODELS = [PLANE_URDF, GLIDER_URDF]
SAMPLES = ROOT / "sample_models"
SAMPLE_GLIDER = SAMPLES / "glider" / "glider.urdf"
SAMPLE_PLANE = SAMPLES / "plane" / "plane.urdf"
BUNDLED_MODELS = [SAMPLE_PLANE, SAMPLE_GLIDER, PLANE_URDF, GLIDER_URDF]
"""The models the studio's browser tests open, whose tables :func:`bundled_tables` builds."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Group what one worker must run (``--dist loadgroup``; without xdist nothing changes).

    The browser tests (marker ``browser``) join the group ``browser``: one Chromium for the
    session, and one page rendering WebGL in software at a time, so that a page keeps within its
    tests' waits while the other worker runs everything else. A test that starts Ray (marker
    ``ray``) joins the group ``ray``: one Ray at a time. A test that uses a module- or
    class-scoped fixture joins its module's group, so the fixture is made once (a module's
    perching plans, its tables) rather than once per worker. Every other test goes to whichever
    worker is free. Tests already in a group keep it. (xdist hands out the largest groups first.)"""
    for item in items:
        if item.get_closest_marker("xdist_group") is not None:
            continue
        if item.get_closest_marker("browser") is not None:
            item.add_marker(pytest.mark.xdist_group("browser"))
        elif item.get_closest_marker("ray") is not None:
            item.add_marker(pytest.mark.xdist_group("ray"))
        elif _uses_module_fixture(item):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))


def _uses_module_fixture(item: pytest.Item) -> bool:
    info = getattr(item, "_fixtureinfo", None)
    if info is None:  # not a Python function (a doctest file, a plugin's item)
        return False
    return any(d.scope in ("module", "class", "package") for defs in info.name2fixturedefs.values()
               for d in defs)


_BUSY_S: dict[str, float] = {}
"""Seconds of set-up, call and tear-down run by each worker (``gw0``, …; ``main`` without xdist),
and by the browser and Ray groups, summed in the controlling process."""


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    gateway = getattr(getattr(report, "node", None), "gateway", None)  # xdist's worker, if any
    names = [gateway.id if gateway is not None else "main"]
    names += [f"{group} tests" for group in ("browser", "ray") if group in report.keywords]
    for name in names:
        _BUSY_S[name] = _BUSY_S.get(name, 0.0) + report.duration


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """One line of where the run's time went: each worker's busy seconds (a worker idle at the
    end while the other still runs shows an unbalanced split), the browser and Ray groups'."""
    if _BUSY_S:
        terminalreporter.write_line("busy: " + ", ".join(
            f"{name} {seconds:.0f} s" for name, seconds in sorted(_BUSY_S.items())))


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
    """A TCP port on 127.0.0.1 that was free a moment ago (for a server in this process: viser
    takes the next port if another process took this one meanwhile; a server in another
    process is started on port 0 and says which port it bound, see ``tests/e2e/conftest.py``)."""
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


@contextmanager
def _locked(path: Path, wait: bool = True) -> Iterator[bool]:
    """An exclusive ``flock`` on ``path`` (created) for the block: one process at a time. With
    ``wait=False`` the block runs at once and is told False when another process holds it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _session_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder every worker of this session shares (xdist's workers have their own base
    temporary folders inside one folder of the session)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def build_bundled_tables(model: Path, cache_dir: Path) -> None:
    """Every table and configuration analysis the studio computes for ``model`` as it is, into
    ``cache_dir``: each wing's table (the coefficient plots, ``Simulation``'s default, the static
    stability), the configuration analysis (AVL) and the tables the simulator flies with it
    (``aircraft_setup``: the live flight, the plan, *Will it fly?*), and the rolling aircraft's
    AVL runs that fit the strips' κ and sidewash (``aircraft_simulation``). The wings of one model are
    built in parallel threads (``build_tables``); their XFOIL and AVL runs are processes."""
    from wingstudio.aero import WingSpec, build_tables
    from wingstudio.aero.derivatives import antisymmetric_factors
    from wingstudio.flight import configuration, configured_tables
    from wingstudio.flight.mass import body_poses
    from wingstudio.model import Document

    sim = Document.load(model).simulation_view()
    build_tables([WingSpec.from_wing(w.element, sim.base_dir, sim.allow_outside) for w in sim.wings],
                 cache_dir=cache_dir)
    config = configuration(sim, cache_dir=cache_dir)
    configured_tables(sim, config, simulator_downwash=True, cache_dir=cache_dir)
    if not config.approximate:  # the rolling aircraft's AVL runs behind the strips' κ and sidewash
        antisymmetric_factors(sim, body_poses(sim), config, cache_dir=cache_dir)


@pytest.fixture(scope="session")
def bundled_tables(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A coefficient cache holding :func:`build_bundled_tables` of every model in
    :data:`BUNDLED_MODELS`, built once per session for all workers, and in parallel: each
    worker builds the models no other worker has taken (a lock per model), then waits for the
    ones still being built. Nothing writes to it afterwards: a test that needs a cache of its
    own starts from a copy (:func:`seed_cache`)."""
    folder = _session_folder(tmp_path_factory) / "bundled-tables"

    def build(model: Path, wait: bool) -> None:
        name = f"{model.parent.name}-{model.stem}"
        with _locked(folder / "locks" / name, wait) as mine:
            done = folder / "done" / name
            if mine and not done.exists():
                build_bundled_tables(model, folder / "cache")
                done.parent.mkdir(parents=True, exist_ok=True)
                done.touch()

    for model in BUNDLED_MODELS:  # those no other worker is building...
        build(model, wait=False)
    for model in BUNDLED_MODELS:  # ...then the rest, once their builders are done
        build(model, wait=True)
    return folder / "cache"


@pytest.fixture(scope="session")
def sample_perch_plan(tmp_path_factory: pytest.TempPathFactory):
    """The sample glider's perching plan: the bundled ``perching-sample-glider`` problem solved
    on ``PlanarDynamics`` of the sample glider as it is (default physics, its bodies' drag), once
    per session for all workers. The first worker that asks solves it (a lock), the others read
    what it pickled. Three tests take this plan (the plan tests fly it, the margin problem starts
    from it, a study's perch row is compared with it); each solved it again before, about a
    minute apiece on this machine. IPOPT is deterministic, so the plan is the one each of them
    solved: the same iterations, cost and knots."""
    import pickle

    from wingstudio.model import Document
    from wingstudio.plan import PlanarDynamics, bundled_problem, solve

    folder = _session_folder(tmp_path_factory) / "plans"
    path = folder / "perching-sample-glider.pickle"
    with _locked(folder / "perching-sample-glider.lock"):
        if not path.exists():
            plan = solve(PlanarDynamics(Document.load(SAMPLE_GLIDER)),
                         bundled_problem("perching-sample-glider"))
            part = path.with_suffix(".part")
            part.write_bytes(pickle.dumps(plan))
            part.replace(path)
    return pickle.loads(path.read_bytes())


def seed_cache(source: Path, target: Path) -> Path:
    """``target`` made a coefficient cache that starts with ``source``'s tables, sections'
    polars, configuration analyses and AVL stability runs (hard links where the file system
    allows: the cache replaces a file, never writes into it), without its ``last_run`` program
    files; returns ``target``."""
    for kind in ("tables", "sections", "configurations", "stability"):
        (target / kind).mkdir(parents=True, exist_ok=True)
        for entry in (source / kind).glob("*"):
            try:
                os.link(entry, target / kind / entry.name)
            except FileExistsError:
                pass
            except OSError:  # another file system
                shutil.copy2(entry, target / kind / entry.name)
    return target
