"""Build a wing's coefficient table: section polar, finite wing, 360° composition, cache.

Stages and their fallbacks (each fallback is a warning naming the stage, and makes the result
``provenance.approximate``):

==============  =========================  ==============================================
stage           program                    fallback
==============  =========================  ==============================================
section         XFOIL (viscous, Re, M)     NeuralFoil if installed, else thin-airfoil theory
finite wing     AVL (optvl)                Prandtl lifting line (Glauert series)
post stall      flat plate, moving x_cp    —
==============  =========================  ==============================================

A ``flat plate`` profile is a real thin plate (:mod:`wingstudio.aero.plate`: skin friction and
base drag, the finite-wing slope, side-edge vortex lift, a soft stall) or, with
``post_stall="drake"``, Drake's analytic plate (C_L = sin 2α, C_D = 2 sin²α); ``.mat`` and
``.csv`` profiles are tables (completed by the post-stall plate where they stop short).

Example::

    >>> spec = WingSpec("NACA2412", chord_m=0.2, span_m=1.0, stall_angle_deg=12,
    ...                 nominal_speed_mps=12)
    >>> table = build_table(spec)
    >>> [(stage.name, stage.program) for stage in table.provenance.stages[:2]]
    [('section', 'XFOIL'), ('finite wing', 'AVL')]
    >>> table.provenance.approximate, round(table.provenance.figures["CL_alpha_wing_per_rad"], 1)
    (False, 4.2)
"""

from __future__ import annotations

import functools
import hashlib
import json
import numbers
import os
import tempfile
import threading
import time
import zipfile
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, cast

import numpy as np

from wingstudio.constants import KINEMATIC_VISCOSITY_M2_S, SPEED_OF_SOUND_MPS
from wingstudio.model.views import WingCorrection

from . import airfoils, compose, plate, tabulated, theory
from . import avl as avl_program
from . import xfoil as xfoil_program
from .table import GRID_POINTS, RHO_KG_M3, CoefficientTable, Provenance, Stage

__all__ = [
    "KINEMATIC_VISCOSITY_M2_S",
    "SPEED_OF_SOUND_MPS",
    "AeroInputError",
    "BuildOptions",
    "WingSpec",
    "build_table",
    "build_tables",
    "default_cache_dir",
]

MAX_SECTION_STALL_DEG = 25.0
"""Sections are analysed to at most this angle; larger stall angles are clipped (warning)."""
MAX_XFOIL_POINTS = 300
"""Coordinate files are thinned to this many points for XFOIL (its buffer holds a few hundred)."""
MODEL_VERSION = "9"
"""Bump when the composition changes, to invalidate cached tables."""
SECTION_STEP_DEG = 0.5
SECTION_SLOPE_WINDOW_DEG = 5.0
"""The section slope is the median slope of the polar within this angle of its least |c_l|."""
POST_STALL_MODELS = (None, "finite", "drake")


class AeroInputError(ValueError):
    """A wing whose inputs cannot make a table (bad profile, missing file, chord ≤ 0, ...).

    ``tables`` holds the tables that were built when several wings were asked for.
    """

    def __init__(self, message: str, tables: dict[str, CoefficientTable] | None = None) -> None:
        super().__init__(message)
        self.tables = tables or {}


@dataclass(frozen=True)
class WingSpec:
    """The inputs of one wing's table, as in Drake's ``<wing>`` element.

    ``profile`` is ``flat plate``, ``NACAxxxx``/``NACAxxxxx``, or a ``.dat``/``.mat``/``.csv``
    path (relative paths against ``base_dir``, the URDF's folder). Lengths in m, stall angle in
    degrees (≥ 180 on a flat plate: no post-stall moment), speed in m/s.
    """

    profile: str
    chord_m: float
    span_m: float
    stall_angle_deg: float
    nominal_speed_mps: float
    base_dir: Path = field(default_factory=Path.cwd)
    name: str = "wing"
    control_surface_chord_m: float | None = None
    wing_slope_per_rad: float | None = None
    """The finite-wing lift slope from the configuration analysis (replaces the wing's own AVL
    run; with a flat plate, the attached flow inside the stall angle gets this slope): None = the
    wing alone, as Drake."""
    span_efficiency: float | None = None
    """The configuration's span efficiency e (C_Di = C_L²/(π e AR)), with ``wing_slope_per_rad``."""
    post_stall: str | None = None
    """``"finite"`` (the default, also None: the finite-wing model; a ``flat plate`` is a real
    thin plate, :mod:`plate`; beyond stall the aspect ratio's broadside drag and reverse flow,
    :class:`compose.FiniteStall`, reached without a lift cliff) or ``"drake"`` (Drake's
    composition: C_L = sin 2α, C_D = 2 sin²α beyond stall, blended over 4°, and the whole ``flat
    plate`` profile exactly so, with C_D = 0 at zero lift)."""
    moment_per_lift: float | None = None
    """The configuration's dC_m/dC_L about the quarter chord (its aerodynamic centre): attached
    C_m = C_m0 + moment_per_lift · C_L, C_m0 the section's at zero lift."""
    thickness_ratio: float | None = None
    """A ``flat plate``'s thickness over chord (its trailing edge's base drag); None:
    :data:`plate.THICKNESS_RATIO` (the URDF does not give it). Other profiles ignore it."""
    correction: WingCorrection | None = None
    """The wing's identified corrections (``wingstudio.model.corrections``), applied to the built
    table by :meth:`CoefficientTable.corrected`; not part of the cache key (the predicted table is
    cached, the correction is arithmetic on it). None: as predicted."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "base_dir", Path(self.base_dir))
        if self.post_stall not in POST_STALL_MODELS:
            raise AeroInputError(
                f"wing '{self.name}': post_stall={self.post_stall!r}; it must be one of "
                + ", ".join(repr(m) for m in POST_STALL_MODELS)
            )
        checks = [
            ("chord", self.chord_m, "m"),
            ("span", self.span_m, "m"),
            ("stall_angle", self.stall_angle_deg, "degrees"),
            ("nominal_speed", self.nominal_speed_mps, "m/s"),
        ]
        for attribute, value, unit in checks:
            if not (isinstance(value, numbers.Real) and np.isfinite(value) and value > 0):
                raise AeroInputError(
                    f"wing '{self.name}': {attribute}={value!r} {unit}; it must be a number > 0 "
                    f"(fix the {attribute} attribute of its <wing> element)"
                )
        t = self.thickness_ratio
        if t is not None and not (isinstance(t, numbers.Real) and 0.0 <= t < 0.5):
            raise AeroInputError(
                f"wing '{self.name}': thickness_ratio={t!r}; it must be a number from 0 to 0.5"
            )

    @property
    def area_m2(self) -> float:
        return self.chord_m * self.span_m

    @property
    def aspect_ratio(self) -> float:
        return self.span_m / self.chord_m

    @property
    def reynolds(self) -> float:
        return self.nominal_speed_mps * self.chord_m / KINEMATIC_VISCOSITY_M2_S

    @property
    def mach(self) -> float:
        return self.nominal_speed_mps / SPEED_OF_SOUND_MPS

    @classmethod
    def from_wing(cls, wing: Any, base_dir: str | Path, allow_outside: bool = False) -> WingSpec:
        """From a ``wingstudio.model.Wing`` view (fields profile, chord_m, span_m, ...).

        A profile file is resolved as the model layer resolves references (relative to the URDF,
        ``package://``, ``file://``) and refused with an :class:`AeroInputError` when it lies
        outside the model's folder, unless ``allow_outside``: a model file must not make WingStudio
        read other files.
        """
        from wingstudio.model import PathRefused, classify_profile, resolve_reference

        profile = wing.profile
        parsed = classify_profile(profile)
        if parsed is not None and parsed.kind in ("dat", "mat", "csv"):
            try:
                path = resolve_reference(parsed.value, Path(base_dir), allow_outside)
            except (PathRefused, ValueError) as exc:
                raise AeroInputError(f"wing '{wing.name}': profile {wing.profile!r}: {exc}") from exc
            if path != (Path(base_dir) / parsed.value).resolve():  # package:// or file://
                profile = str(path)
        return cls(
            profile=profile,
            chord_m=wing.chord_m,
            span_m=wing.span_m,
            stall_angle_deg=wing.stall_angle_deg,
            nominal_speed_mps=wing.nominal_speed_mps,
            base_dir=Path(base_dir),
            name=wing.name,
            control_surface_chord_m=wing.control_surface_chord_m,
            correction=_correction_of(wing),
        )

    @property
    def predicted(self) -> WingSpec:
        """The spec without its identified corrections (what an analysis of the geometry uses)."""
        return replace(self, correction=None) if self.correction is not None else self


def _correction_of(wing: Any) -> WingCorrection | None:
    """A wing view's corrections, None when it has none (or they are the identity)."""
    c = getattr(wing, "correction", None)
    return None if c is None or c.is_identity else cast(WingCorrection, c)


@dataclass(frozen=True)
class BuildOptions:
    """How to build: which programs may run, their limits, where the cache lives."""

    xfoil: bool = True
    avl: bool = True
    neuralfoil: bool = True
    xfoil_timeout_s: float = xfoil_program.DEFAULT_TIMEOUT_S
    xfoil_executable: str | None = None
    cache_dir: Path | None = None
    use_cache: bool = True


def default_cache_dir() -> Path:
    """``$WINGSTUDIO_CACHE_DIR``, else ``$XDG_CACHE_HOME/wingstudio``, else ``~/.cache/wingstudio``."""
    if os.environ.get("WINGSTUDIO_CACHE_DIR"):
        return Path(os.environ["WINGSTUDIO_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "wingstudio"


# ---------------------------------------------------------------------------------------------
# Cache


def _file_digest(path: Path | None) -> str:
    if path is None or not path.is_file():
        return ""
    stat = path.stat()
    return _digest(str(path), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=256)
def _digest(path: str, mtime_ns: int, size: int) -> str:
    """SHA-256 of a file, remembered per (path, modification time, size)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@functools.cache
def _neuralfoil_version() -> str | None:
    from importlib import metadata

    try:
        return metadata.version("neuralfoil")
    except metadata.PackageNotFoundError:
        return None


def cache_key(spec: WingSpec, options: BuildOptions) -> str:
    """Hash of every input that changes the table: the spec (not its name), the profile file's
    bytes (not where the file is: a copy of a model's folder finds its tables), the options, the
    programs' versions, the templates and :data:`MODEL_VERSION`."""
    profile = _profile(spec)
    templates = sorted((xfoil_program.TEMPLATE_DIR).glob("*"))
    payload = {
        "model": MODEL_VERSION,
        "profile": profile.code or profile.kind,
        "file": _file_digest(profile.path),
        "chord_m": spec.chord_m,
        "span_m": spec.span_m,
        "stall_deg": spec.stall_angle_deg,
        "speed_mps": spec.nominal_speed_mps,
        "configuration": [spec.wing_slope_per_rad, spec.span_efficiency, spec.moment_per_lift],
        "post_stall": spec.post_stall,
        "thickness_ratio": spec.thickness_ratio if profile.kind == "flat_plate" else None,
        "xfoil": xfoil_program.xfoil_version(options.xfoil_executable) if options.xfoil else None,
        "xfoil_timeout_s": options.xfoil_timeout_s,
        "avl": avl_program.avl_version() if options.avl else None,
        "neuralfoil": _neuralfoil_version() if options.neuralfoil else None,
        "templates": [_file_digest(t) for t in templates if t.name.startswith(("xfoil", "avl"))],
        "grid": GRID_POINTS,
        "rho": RHO_KG_M3,
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:32]


def _cache_path(options: BuildOptions, key: str) -> Path:
    return (options.cache_dir or default_cache_dir()) / "tables" / f"{key}.npy"


def _store(table: CoefficientTable, path: Path) -> None:
    """Write atomically: the ``.json`` first, then the ``.npy`` whose presence marks the entry."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npy")
    os.close(fd)
    tmp_path = Path(tmp)
    table.save(tmp_path)
    os.replace(tmp_path.with_suffix(".json"), path.with_suffix(".json"))
    os.replace(tmp_path, path)


# ---------------------------------------------------------------------------------------------
# Stages


@dataclass
class _Section:
    """A section polar over α_e (rad) and what made it."""

    alpha_rad: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray
    stage: Stage
    warnings: list[str]
    files: dict[str, str]
    unconverged: int = 0
    mode: str | None = None


def _profile(spec: WingSpec) -> airfoils.Profile:
    try:
        return airfoils.parse_profile(spec.profile, spec.base_dir)
    except airfoils.AirfoilError as exc:
        raise AeroInputError(f"wing '{spec.name}': {exc}") from exc


def _coordinates(spec: WingSpec, profile: airfoils.Profile) -> np.ndarray:
    """Unit-chord Selig coordinates of a NACA or ``.dat`` profile."""
    try:
        if profile.kind == "naca":
            return airfoils.naca_coordinates(profile.code or "")
        if not profile.path or not profile.path.is_file():
            raise airfoils.AirfoilError(
                f"{profile.path}: airfoil file not found (the profile is resolved against "
                f"the URDF's folder {spec.base_dir})"
            )
        xy = airfoils.normalise(airfoils.read_dat(profile.path))
        return airfoils.resample(xy, MAX_XFOIL_POINTS)
    except airfoils.AirfoilError as exc:
        raise AeroInputError(f"wing '{spec.name}': {exc}") from exc


def section_key(coords: np.ndarray, reynolds: float, mach: float, stall_deg: float,
                options: BuildOptions) -> str:
    """Hash of every input of a section's XFOIL polar: the unit-chord coordinates' bytes, the
    Reynolds and Mach numbers, the sweep's end and step, XFOIL's version, iterations and timeout,
    its templates, and :data:`MODEL_VERSION` (the code that runs and reads the sweeps: a change
    there that bumps it runs XFOIL again, as it did before polars were cached). Wings that
    differ only in what the finite-wing and post-stall stages take (a configuration's lift slope
    for a wing that moved, its span) share the polar."""
    templates = sorted((xfoil_program.TEMPLATE_DIR).glob("xfoil*"))
    payload = {
        "model": MODEL_VERSION,
        "coords": hashlib.sha256(np.ascontiguousarray(coords, dtype=float).tobytes()).hexdigest(),
        "reynolds": reynolds,
        "mach": mach,
        "stall_deg": stall_deg,
        "step_deg": SECTION_STEP_DEG,
        "iterations": xfoil_program.DEFAULT_ITERATIONS,
        "xfoil_timeout_s": options.xfoil_timeout_s,
        "xfoil": xfoil_program.xfoil_version(options.xfoil_executable),
        "templates": [_file_digest(t) for t in templates],
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:32]


_POLAR_ARRAYS = ("alpha_deg", "CL", "CD", "CDp", "CM")
_SECTION_LOCKS: dict[str, threading.Lock] = {}
_SECTION_LOCKS_GUARD = threading.Lock()


def _section_polar(spec: WingSpec, coords: np.ndarray, stall_deg: float, options: BuildOptions
                   ) -> tuple[xfoil_program.XfoilPolar, bool]:
    """The section's XFOIL polar and whether it came from the cache (``sections/`` beside
    ``tables/``, by :func:`section_key`, written atomically like a table): a wing's table is
    rebuilt whenever the configuration's figures for it change (the wing, or another, moved),
    and its section, the same airfoil at the same Reynolds number, need not be run again."""
    if not options.use_cache:
        return _run_section_polar(spec, coords, stall_deg, options, None)
    key = section_key(coords, spec.reynolds, spec.mach, stall_deg, options)
    path = (options.cache_dir or default_cache_dir()) / "sections" / f"{key}.npz"
    with _SECTION_LOCKS_GUARD:
        lock = _SECTION_LOCKS.setdefault(str(path), threading.Lock())
    with lock:  # two wings of one model with the same section, built in parallel: one XFOIL run
        if path.is_file():
            try:
                with np.load(path) as data:
                    meta = json.loads(str(data["meta"]))
                    arrays = {name: data[name] for name in _POLAR_ARRAYS}
                return xfoil_program.XfoilPolar(**arrays, **meta), True
            except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile):
                pass  # a damaged entry is run again
        return _run_section_polar(spec, coords, stall_deg, options, path)


def _run_section_polar(spec: WingSpec, coords: np.ndarray, stall_deg: float,
                       options: BuildOptions, path: Path | None
                       ) -> tuple[xfoil_program.XfoilPolar, bool]:
    """XFOIL's polar of the section, stored at ``path`` (``None``: not stored) when every sweep
    ran to its end: a sweep that hung or crashed keeps the angles it converged on and says so
    in ``polar.warnings``, which is for the table built from it, not for every later one."""
    polar = xfoil_program.run_polar(
        coords,
        spec.reynolds,
        spec.mach,
        stall_deg,
        step_deg=SECTION_STEP_DEG,
        timeout_s=options.xfoil_timeout_s,
        executable=options.xfoil_executable,
    )
    if path is not None and not polar.warnings:
        meta = {k: v for k, v in vars(polar).items() if k not in _POLAR_ARRAYS}
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz")
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, meta=np.array(json.dumps(meta)),
                         **{name: getattr(polar, name) for name in _POLAR_ARRAYS})
            os.replace(tmp, path)
        finally:
            Path(tmp).unlink(missing_ok=True)  # gone after the replace; left by a failed write
    return polar, False


def _section_xfoil(
    spec: WingSpec, coords: np.ndarray, stall_deg: float, options: BuildOptions
) -> _Section:
    polar, cached = _section_polar(spec, coords, stall_deg, options)
    detail = (
        f"Re {spec.reynolds:.4g}, M {spec.mach:.3f}, {polar.n_requested} angles, "
        f"{polar.n_unconverged} unconverged dropped; {polar.mode}; " + "; ".join(polar.attempts)
        + (f"; the polar of an earlier run of this section ({polar.elapsed_s:.1f} s), from the "
           "cache" if cached else "")
    )
    stage = Stage("section", "XFOIL", polar.version, 0.0 if cached else polar.elapsed_s, False,
                  detail)
    return _Section(
        np.radians(polar.alpha_deg),
        polar.CL,
        polar.CD,
        polar.CM,
        stage,
        list(polar.warnings),
        {f"xfoil/{k}": v for k, v in polar.files.items()},
        polar.n_unconverged,
        polar.mode,
    )


def _section_neuralfoil(spec: WingSpec, coords: np.ndarray, stall_deg: float) -> _Section:
    import neuralfoil

    start = time.perf_counter()
    alpha_deg = np.arange(-stall_deg, stall_deg + 1e-9, SECTION_STEP_DEG)
    result = neuralfoil.get_aero_from_coordinates(
        coordinates=coords, alpha=alpha_deg, Re=spec.reynolds, model_size="large"
    )
    stage = Stage(
        "section",
        "NeuralFoil",
        _neuralfoil_version() or "",
        time.perf_counter() - start,
        True,
        f"Re {spec.reynolds:.4g}, {len(alpha_deg)} angles",
    )
    return _Section(
        np.radians(alpha_deg),
        np.asarray(result["CL"]),
        np.maximum(np.asarray(result["CD"]), 1e-4),
        np.asarray(result["CM"]),
        stage,
        [],
        {},
    )


def _section_thin(
    spec: WingSpec, coords: np.ndarray, camber: np.ndarray, stall_deg: float
) -> _Section:
    start = time.perf_counter()
    thin = theory.thin_airfoil(camber)
    thickness = float(np.ptp(coords[:, 1])) if len(coords) else 0.0
    alpha = np.radians(np.arange(-stall_deg, stall_deg + 1e-9, SECTION_STEP_DEG))
    cl = thin.cl_alpha_per_rad * (alpha - thin.alpha0_rad)
    cd = np.full_like(alpha, theory.skin_friction_drag(spec.reynolds, thickness))
    cm = np.full_like(alpha, thin.cm_quarter)
    stage = Stage(
        "section",
        "thin-airfoil theory",
        "",
        time.perf_counter() - start,
        True,
        f"alpha0 {np.degrees(thin.alpha0_rad):.2f} deg, cm {thin.cm_quarter:.4f}, "
        f"skin-friction cd {cd[0]:.4f}",
    )
    return _Section(alpha, cl, cd, cm, stage, [], {})


def _section(
    spec: WingSpec,
    coords: np.ndarray,
    camber: np.ndarray,
    stall_deg: float,
    options: BuildOptions,
) -> _Section:
    """XFOIL, else NeuralFoil (if installed and allowed), else thin-airfoil theory."""
    reasons = []
    if options.xfoil:
        try:
            return _section_xfoil(spec, coords, stall_deg, options)
        except xfoil_program.XfoilError as exc:
            reasons.append(str(exc))
    else:
        reasons.append("XFOIL switched off")
    section = None
    if options.neuralfoil and _neuralfoil_version() is not None:
        try:
            section = _section_neuralfoil(spec, coords, stall_deg)
        except Exception as exc:  # a third-party model: any failure means "use the theory"
            reasons.append(f"NeuralFoil failed ({exc})")
    if section is None:
        section = _section_thin(spec, coords, camber, stall_deg)
    section.warnings.append(
        f"section stage: {'; '.join(reasons)}; used {section.stage.program} instead (approximate)"
    )
    return section


@dataclass
class _Wing:
    slope_per_rad: float
    e: float
    stage: Stage
    warnings: list[str]
    files: dict[str, str]
    cm0_avl: float | None = None


def _wing_configuration(spec: WingSpec) -> _Wing:
    """The finite-wing figures the configuration analysis gave this wing."""
    e = spec.span_efficiency if spec.span_efficiency is not None else 1.0
    detail = (
        f"AR {spec.aspect_ratio:.4g}, CL_alpha {spec.wing_slope_per_rad:.4f}/rad, e {e:.4f} "
        "in the presence of the other surfaces"
    )
    stage = Stage("finite wing", "AVL configuration", avl_program.avl_version() or "", 0.0, False, detail)
    return _Wing(float(cast(float, spec.wing_slope_per_rad)), e, stage, [], {})  # called when set


def _wing_avl(
    spec: WingSpec, camber: np.ndarray | None, stall_deg: float, options: BuildOptions
) -> _Wing | str:
    """AVL's lift slope and span efficiency, or the reason it could not run."""
    if spec.wing_slope_per_rad is not None:
        return _wing_configuration(spec)
    if not options.avl:
        return "AVL switched off"
    try:
        result = avl_program.run_avl(spec.chord_m, spec.span_m, stall_deg, camber)
    except avl_program.AvlError as exc:
        return str(exc)
    detail = (
        f"AR {result.aspect_ratio:.4g}, {avl_program.N_CHORD}x{2 * avl_program.N_SPAN} vortices, "
        f"CL_alpha {result.CL_alpha_per_rad:.4f}/rad, e {result.e:.4f}, "
        f"alpha0 {result.alpha0_deg:.2f} deg"
    )
    stage = Stage("finite wing", "AVL", result.version, result.elapsed_s, False, detail)
    cm0 = float(np.interp(0.0, result.alpha_deg, result.CM))
    return _Wing(
        result.CL_alpha_per_rad,
        result.e,
        stage,
        [],
        {f"avl/{k}": v for k, v in result.files.items()},
        cm0,
    )


def _wing_lifting_line(spec: WingSpec, section_slope_per_rad: float, reason: str) -> _Wing:
    start = time.perf_counter()
    line = theory.lifting_line(spec.aspect_ratio, section_slope_per_rad)
    stage = Stage(
        "finite wing",
        "lifting line",
        "",
        time.perf_counter() - start,
        True,
        f"AR {spec.aspect_ratio:.4g}, CL_alpha {line.CL_alpha_per_rad:.4f}/rad, e {line.e:.4f}",
    )
    warning = f"finite-wing stage: {reason}; used lifting-line theory instead (approximate)"
    return _Wing(line.CL_alpha_per_rad, line.e, stage, [warning], {})


def section_slope(alpha_rad: np.ndarray, cl: np.ndarray) -> tuple[float, float]:
    """Lift slope (per rad) and zero-lift angle (rad) of a polar.

    The slope is the median of the point-to-point slopes dc_l/dα whose segments' mid-angles lie
    within :data:`SECTION_SLOPE_WINDOW_DEG` of the angle of least |c_l|; the zero-lift angle is
    where the line of that slope through the point of least |c_l| crosses zero. The median, unlike
    a least-squares line, is the slope of the polar's linear stretches when a laminar-bubble jump
    (XFOIL's NACA 2412 at Re 1.4·10⁵: 16/rad over 1°) or a flat spot takes fewer than half of the
    window's segments (docs/aero.md, "Neutral point")."""
    centre = int(np.argmin(np.abs(cl)))
    slopes = np.diff(cl) / np.diff(alpha_rad)
    mid_rad = 0.5 * (alpha_rad[1:] + alpha_rad[:-1])
    near = np.abs(mid_rad - alpha_rad[centre]) <= np.radians(SECTION_SLOPE_WINDOW_DEG) + 1e-9
    slope = float(np.median(slopes[near] if np.any(near) else slopes))
    return slope, float(alpha_rad[centre] - cl[centre] / slope)


# ---------------------------------------------------------------------------------------------
# Building


def _grid() -> np.ndarray:
    return np.linspace(-np.pi, np.pi, GRID_POINTS)


def _stall_warning(section: _Section, stall_deg: float) -> str | None:
    """Drake's check: α at the section's CL max + 1° below the stall angle."""
    positive = section.alpha_rad >= 0
    if not np.any(positive):
        return None
    i = int(np.argmax(section.cl[positive]))
    alpha_max = float(np.degrees(section.alpha_rad[positive][i]))
    if alpha_max + 1.0 < stall_deg:
        return (
            f"{section.stage.program}'s section CL max "
            f"{section.cl[positive][i]:.3f} is at {alpha_max:g}°, more than 1° below the "
            f"stall angle {stall_deg:g}°; consider a smaller stall_angle"
        )
    return None


ProgressFn = Callable[[str, str], None]
"""A progress callback: ``(wing name, message)``, called from the building threads."""


class _Progress:
    """Tells a :data:`ProgressFn` about one wing's stages as they finish (each once)."""

    def __init__(self, name: str, fn: ProgressFn | None) -> None:
        self.name, self.fn = name, fn
        self._told: set[int] = set()

    def say(self, message: str) -> None:
        if self.fn is not None:
            self.fn(self.name, message)

    def stages(self, stages: list[Stage]) -> None:
        for stage in stages:
            if id(stage) not in self._told:
                self._told.add(id(stage))
                approx = ", approximate" if stage.approximate else ""
                self.say(f"{stage.name}: {stage.program} ({stage.elapsed_s:.2f} s{approx})")


def _build_airfoil(
    spec: WingSpec,
    profile: airfoils.Profile,
    options: BuildOptions,
    prov: Provenance,
    files: dict[str, str],
    progress: _Progress | None = None,
) -> tuple[np.ndarray, ...]:
    coords = _coordinates(spec, profile)
    stall_deg = spec.stall_angle_deg
    if stall_deg > MAX_SECTION_STALL_DEG:
        prov.warnings.append(
            f"stall angle {stall_deg:g}° on an airfoil profile: the section and wing are analysed "
            f"to {MAX_SECTION_STALL_DEG:g}° and the post-stall plate starts there"
            + ("; stall ≥ 180° also switches the post-stall moment off" if stall_deg >= 180 else "")
        )
        stall_deg = MAX_SECTION_STALL_DEG
    camber = airfoils.camber_line(cast(str, profile.code) if profile.kind == "naca" else coords, 161)
    with ThreadPoolExecutor(max_workers=1) as pool:  # XFOIL runs while AVL does
        section_job = pool.submit(_section, spec, coords, camber, stall_deg, options)
        wing = _wing_avl(spec, camber, stall_deg, options)
        if progress is not None and not isinstance(wing, str):
            progress.stages([wing.stage])
        section = section_job.result()
    slope_s, alpha0 = section_slope(section.alpha_rad, section.cl)
    if isinstance(wing, str):
        wing = _wing_lifting_line(spec, slope_s, wing)
    prov.stages += [section.stage, wing.stage]
    if progress is not None:
        progress.stages(prov.stages)
    prov.warnings += section.warnings + wing.warnings
    files.update(section.files)
    files.update(wing.files)
    drake = spec.post_stall == "drake"
    attached = compose.attached_from_section(
        section.alpha_rad,
        section.cl,
        section.cd,
        section.cm,
        slope_s,
        wing.slope_per_rad,
        wing.e,
        spec.aspect_ratio,
        spec.moment_per_lift,
        None if drake else compose.MAX_LIFT_RATE_PER_RAD,
    )
    cd0 = float(section.cd.min())
    finite = None
    if not drake:
        finite = _finite_stall(spec, wing, stall_deg, cd0)
        attached = attached.up_to(np.radians(stall_deg))
    coeffs = _compose(prov, attached, stall_deg, cd0, spec.stall_angle_deg < 180.0, finite,
                      _blend_width(spec, attached, stall_deg, cd0, finite))
    warning = _stall_warning(section, stall_deg)
    if warning:
        prov.warnings.append(f"stall warning: {warning}")
    prov.figures.update(
        {
            "CL_alpha_section_per_rad": slope_s,
            "alpha0_section_deg": float(np.degrees(alpha0)),
            "CL_alpha_finite_wing_per_rad": wing.slope_per_rad,
            "e": wing.e,
            "section_cd_min": cd0,
            "xfoil_unconverged": section.unconverged,
            "Cm0_avl": wing.cm0_avl,
            "xfoil_mode": section.mode,
            "stall_warning": warning,
        }
    )
    return coeffs


def _finite_stall(spec: WingSpec, wing: _Wing, stall_deg: float, cd0: float) -> compose.FiniteStall:
    """The finite-wing post-stall figures of a wing (see :mod:`compose`)."""
    return compose.FiniteStall(
        cd90=compose.hoerner_cd90(spec.aspect_ratio),
        reverse_slope_per_rad=wing.slope_per_rad,
        reverse_stall_rad=float(min(compose.REVERSE_STALL_RAD, np.radians(stall_deg))),
        reverse_cd0=compose.REVERSE_CD0_FACTOR * cd0,
    )


def _blend_width(
    spec: WingSpec, attached: compose.Attached, stall_deg: float, cd0: float,
    finite: compose.FiniteStall | None, min_width_rad: float = compose.BLEND_WIDTH_RAD,
) -> float:
    """Drake's 4° blend, or (the finite-wing model) the soft stall's width
    (:func:`compose.soft_blend_width`)."""
    if finite is None:
        return float(compose.BLEND_WIDTH_RAD)
    return compose.soft_blend_width(attached, float(np.radians(stall_deg)), cd0, finite,
                                    min_width_rad, spec.aspect_ratio)


def _compose(
    prov: Provenance,
    attached: compose.Attached | None,
    stall_deg: float,
    cd0: float,
    moment: bool,
    finite: compose.FiniteStall | None = None,
    width_rad: float = compose.BLEND_WIDTH_RAD,
) -> tuple[np.ndarray, ...]:
    """The 360° composition on the grid, recorded as the "post stall" stage; the model used is
    ``figures["post_stall"]`` (``finite`` or ``drake``), the blend width
    ``figures["blend_width_deg"]``."""
    start = time.perf_counter()
    coeffs = compose.compose(_grid(), attached, np.radians(stall_deg), cd0, moment, finite,
                             width_rad)
    cd90 = compose.CD90 if finite is None else finite.cd90
    detail = (
        f"flat plate beyond {stall_deg:.4g} deg, C1 blend over "
        f"{np.degrees(width_rad):.4g} deg; CD90 {cd90:.4g}, cd0 {cd0:.4g}"
        + ("" if moment else "; no post-stall moment (stall >= 180 deg)")
    )
    if finite is not None:
        detail += (
            f"; finite wing (Hoerner CD90 = 1.11 + 0.018 AR); reverse flow: slope "
            f"{finite.reverse_slope_per_rad:.3f}/rad about 0.75c, stall "
            f"{np.degrees(finite.reverse_stall_rad):g} deg, cd0 {finite.reverse_cd0:.4g}"
        )
    prov.figures["post_stall"] = "drake" if finite is None else "finite"
    prov.figures["CD90"] = cd90
    prov.figures["blend_width_deg"] = float(np.degrees(width_rad))
    prov.stages.append(
        Stage(
            "post stall",
            "flat plate, moving centre of pressure"
            + ("" if finite is None else ", finite wing, reverse flow"),
            "",
            time.perf_counter() - start,
            False,
            detail,
        )
    )
    return coeffs


def _build_flat_plate(
    spec: WingSpec, prov: Provenance, options: BuildOptions, files: dict[str, str]
) -> tuple[np.ndarray, ...]:
    """The real thin plate (:func:`_build_thin_plate`), or with ``post_stall="drake"`` Drake's
    plate exactly as Drake (with a configuration's slope: :func:`_build_configured_plate`)."""
    if spec.post_stall != "drake":
        return _build_thin_plate(spec, prov, options, files)
    stall_rad = np.radians(min(spec.stall_angle_deg, 180.0))
    moment = spec.stall_angle_deg < 180.0
    if spec.stall_angle_deg < 90.0 and spec.wing_slope_per_rad is not None:
        return _build_configured_plate(spec, prov, moment, _wing_configuration(spec))
    detail = "CL = sin 2a, CD = 2 sin^2 a; " + (
        "CM = 0 inside the stall angle" if moment else "stall >= 180 deg: CM = 0 everywhere"
    )
    prov.stages.append(Stage("section", "flat plate (analytic)", "", 0.0, False, detail))
    prov.figures["CL_alpha_section_per_rad"] = compose.CD90  # d(sin 2α)/dα at 0, Drake's plate
    return _compose(prov, None, float(np.degrees(stall_rad)), 0.0, moment=moment)


def _build_thin_plate(
    spec: WingSpec, prov: Provenance, options: BuildOptions, files: dict[str, str]
) -> tuple[np.ndarray, ...]:
    """A real thin plate (:mod:`plate`): the finite-wing slope (the configuration's, else AVL's
    flat wing, else Helmbold's), its profile drag, side-edge vortex lift and soft stall at its own
    stall angle (the URDF's stall angle only switches the post-stall moment off at ≥ 180°, as
    Drake's), then the finite-wing post-stall plate, its reverse flow the plate's own (a plate
    is the same both ways round: reverse c_d0 = c_d0)."""
    if spec.wing_slope_per_rad is not None:
        wing = _wing_configuration(spec)
    else:
        found = _wing_avl(spec, None, min(spec.stall_angle_deg, MAX_SECTION_STALL_DEG), options)
        wing = _wing_helmbold(spec, found) if isinstance(found, str) else found
    prov.warnings += wing.warnings
    files.update(wing.files)
    thickness = plate.THICKNESS_RATIO if spec.thickness_ratio is None else spec.thickness_ratio
    drag = plate.profile_drag(spec.reynolds, thickness)
    stall_deg = float(np.degrees(plate.stall_angle(wing.slope_per_rad)))
    kv = plate.side_edge_vortex_constant(spec.aspect_ratio)
    detail = (
        f"thin plate t/c {thickness:.4g}: cd0 {drag.total:.5f} = skin friction {drag.friction:.5f} "
        f"(Re {spec.reynolds:.4g}, transition at Re_x {plate.TRANSITION_RE:g}) + base drag "
        f"{drag.base:.5f}; section cl = 2 pi sin a_e saturating at {plate.SECTION_CL_MAX:g}; "
        f"side-edge vortex lift Kv {kv:.4g}; suction lost by the stall at {stall_deg:.4g} deg"
    )
    prov.stages += [Stage("section", "flat plate (thin plate)", "", 0.0, False, detail), wing.stage]
    attached = plate.attached(wing.slope_per_rad, wing.e, spec.aspect_ratio, drag.total,
                              spec.moment_per_lift)
    finite = compose.FiniteStall(
        cd90=compose.hoerner_cd90(spec.aspect_ratio),
        reverse_slope_per_rad=wing.slope_per_rad,
        reverse_stall_rad=float(min(compose.REVERSE_STALL_RAD, np.radians(stall_deg))),
        reverse_cd0=drag.total,
    )
    prov.figures.update(
        {
            "CL_alpha_section_per_rad": theory.SECTION_SLOPE_PER_RAD,
            "CL_alpha_finite_wing_per_rad": wing.slope_per_rad,
            "e": wing.e,
            "thickness_ratio": thickness,
            "skin_friction_cd": drag.friction,
            "base_drag_cd": drag.base,
            "plate_stall_deg": stall_deg,
            "side_edge_Kv": kv,
        }
    )
    width = _blend_width(spec, attached, stall_deg, drag.total, finite,
                         plate.BLEND_WIDTH_RAD)
    return _compose(prov, attached, stall_deg, drag.total, spec.stall_angle_deg < 180.0, finite,
                    width)


def _wing_helmbold(spec: WingSpec, reason: str) -> _Wing:
    slope = theory.helmbold_slope(spec.aspect_ratio)
    stage = Stage(
        "finite wing", "Helmbold", "", 0.0, True, f"AR {spec.aspect_ratio:.4g}, CL_alpha {slope:.4f}/rad"
    )
    warning = f"finite-wing stage: {reason}; used Helmbold's slope instead (approximate)"
    return _Wing(slope, 1.0, stage, [warning], {})


def _build_configured_plate(
    spec: WingSpec, prov: Provenance, moment: bool, wing: _Wing
) -> tuple[np.ndarray, ...]:
    """Drake's plate with a configuration's slope (``post_stall="drake"``): inside the stall
    angle its section is the thin-airfoil plate (c_l = 2π sin α_e, c_d = 0) run at the effective
    angle that gives that slope (:func:`compose.attached_from_section`); beyond it Drake's
    post-stall plate."""
    stall = np.radians(spec.stall_angle_deg)
    n = 2 * int(np.ceil(spec.stall_angle_deg / SECTION_STEP_DEG)) + 1
    alpha_e = np.linspace(-stall, stall, n)
    slope_s = theory.SECTION_SLOPE_PER_RAD
    cl = slope_s * np.sin(alpha_e)
    zero = np.zeros_like(cl)
    detail = "thin-airfoil plate cl = 2 pi sin a, cd = 0 inside the stall angle"
    prov.stages += [Stage("section", "flat plate (thin airfoil)", "", 0.0, False, detail), wing.stage]
    attached = compose.attached_from_section(
        alpha_e, cl, zero, zero, slope_s, wing.slope_per_rad, wing.e, spec.aspect_ratio,
        spec.moment_per_lift,
    )
    prov.figures.update(
        {
            "CL_alpha_section_per_rad": slope_s,
            "CL_alpha_finite_wing_per_rad": wing.slope_per_rad,
            "e": wing.e,
        }
    )
    return _compose(prov, attached, spec.stall_angle_deg, 0.0, moment)


def _build_tabulated(
    spec: WingSpec, profile: airfoils.Profile, prov: Provenance
) -> tuple[np.ndarray, ...]:
    path = profile.path
    try:
        if path is None or not path.is_file():
            raise tabulated.TableFileError(
                f"{path}: coefficient file not found (resolved against "
                f"the URDF's folder {spec.base_dir})"
            )
        if profile.kind == "mat":
            table, _ = tabulated.read_mat_splines(path, spec.area_m2, spec.chord_m, RHO_KG_M3)
        else:
            table = tabulated.read_csv_table(path)
    except tabulated.TableFileError as exc:
        raise AeroInputError(f"wing '{spec.name}': {exc}") from exc
    grid = _grid()
    lo, hi = table.alpha_rad[0], table.alpha_rad[-1]
    covered_deg = float(np.degrees(min(-lo, hi)))
    prov.stages.append(
        Stage(
            "section",
            f"{profile.kind} table",
            "",
            0.0,
            False,
            f"{path.name}: {len(table.alpha_rad)} angles, "
            f"{np.degrees(lo):g} to {np.degrees(hi):g} deg",
        )
    )
    if covered_deg >= 179.5:
        coeffs = [np.interp(grid, table.alpha_rad, v) for v in (table.CL, table.CD, table.CM)]
        return coeffs[0], np.maximum(coeffs[1], 0.0), coeffs[2]
    stall_deg = min(spec.stall_angle_deg, covered_deg)
    prov.warnings.append(
        f"{path.name} covers {np.degrees(lo):g} to {np.degrees(hi):g}°: "
        f"post-stall flat plate used beyond ±{stall_deg:g}°"
    )
    attached = compose.Attached(table.alpha_rad, table.CL, table.CD, table.CM)
    cd0 = float(table.CD.min())
    finite = None
    if spec.post_stall != "drake":
        attached = attached.up_to(np.radians(stall_deg))
        finite = compose.FiniteStall(
            cd90=compose.hoerner_cd90(spec.aspect_ratio),
            reverse_slope_per_rad=theory.helmbold_slope(spec.aspect_ratio),
            reverse_stall_rad=float(min(compose.REVERSE_STALL_RAD, np.radians(stall_deg))),
            reverse_cd0=compose.REVERSE_CD0_FACTOR * cd0,
        )
    return _compose(prov, attached, stall_deg, cd0, spec.stall_angle_deg < 180.0, finite,
                    _blend_width(spec, attached, stall_deg, cd0, finite))


def _headline_figures(spec: WingSpec, table: CoefficientTable) -> dict[str, float]:
    """Figures of the finished table: CL max and its angle inside ±α_s (±90° when α_s > 90°; a
    thin plate's α_s its own stall plus its blend), the wing's lift slope at its zero-lift angle,
    CD0 (least CD inside ±α_s)."""
    alpha, cl, cd, _ = table.nondimensional_grid()
    figures = table.provenance.figures
    stall_deg = spec.stall_angle_deg
    if "plate_stall_deg" in figures:  # a thin plate: its own stall and its lift plateau
        stall_deg = float(cast(float, figures["plate_stall_deg"]))
        stall_deg += float(cast(float, figures["blend_width_deg"]))
    window = np.abs(alpha) <= np.radians(min(stall_deg, 90.0)) + 1e-9
    i = int(np.argmax(np.where(window, cl, -np.inf)))
    near = np.abs(alpha) <= np.radians(min(spec.stall_angle_deg, 20.0))
    alpha0 = float(alpha[near][np.argmin(np.abs(cl[near]))])
    h = np.radians(1.0)
    slope = float((table.CL(alpha0 + h) - table.CL(alpha0 - h)) / (2 * h))
    return {
        "reynolds": spec.reynolds,
        "mach": spec.mach,
        "CL_max": float(cl[i]),
        "alpha_CL_max_deg": float(np.degrees(alpha[i])),
        "CL_alpha_wing_per_rad": slope,
        "CD0": float(cd[window].min()),
        "alpha0_wing_deg": float(np.degrees(alpha0)),
    }


def _keep_files(spec: WingSpec, options: BuildOptions, files: dict[str, str]) -> str | None:
    """Write the last run's program inputs/outputs to ``<cache>/last_run/<wing>/``."""
    if not files:
        return None
    safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in spec.name) or "wing"
    folder = (options.cache_dir or default_cache_dir()) / "last_run" / safe
    for name, text in files.items():
        target = folder / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text)
    return str(folder)


def _build_cold(
    spec: WingSpec, options: BuildOptions, key: str, progress: _Progress | None = None
) -> CoefficientTable:
    start = time.perf_counter()
    profile = _profile(spec)
    prov = Provenance(key=key)
    files: dict[str, str] = {}
    if profile.kind == "flat_plate":
        cl, cd, cm = _build_flat_plate(spec, prov, options, files)
    elif profile.kind in ("mat", "csv"):
        cl, cd, cm = _build_tabulated(spec, profile, prov)
    else:
        cl, cd, cm = _build_airfoil(spec, profile, options, prov, files, progress)
    if progress is not None:
        progress.stages(prov.stages)
    cd = np.maximum(cd, 0.0)
    for values in (cl, cd, cm):
        values[-1] = values[0]  # the seam at ±180°: one value
    table = CoefficientTable(cl, cd, cm, spec.area_m2, spec.chord_m, prov, name=spec.name)
    prov.figures.update(_headline_figures(spec, table))
    prov.approximate = any(s.approximate for s in prov.stages)
    prov.files = _keep_files(spec, options, files) if options.use_cache else None
    prov.total_s = time.perf_counter() - start
    return table


def build_table(
    spec: WingSpec,
    cache_dir: str | Path | None = None,
    xfoil: bool = True,
    avl: bool = True,
    **option_overrides: Any,
) -> CoefficientTable:
    """The wing's 360° table, from the cache when its inputs are unchanged.

    Never raises for a buildable wing: a failing XFOIL or AVL is replaced by its fallback with a
    warning. Raises :class:`AeroInputError` for inputs no table can come from (bad profile
    string, unreadable file). ``option_overrides`` are further :class:`BuildOptions` fields
    (``neuralfoil``, ``xfoil_timeout_s``, ``xfoil_executable``, ``use_cache``).
    """
    options = BuildOptions(
        xfoil=xfoil,
        avl=avl,
        cache_dir=Path(cache_dir) if cache_dir is not None else None,
        **option_overrides,
    )
    return _corrected(_build(spec, options), spec)


def _corrected(table: CoefficientTable, spec: WingSpec) -> CoefficientTable:
    """``table`` with ``spec``'s identified corrections (itself when it has none)."""
    return table if spec.correction is None else table.corrected(spec.correction)


def _build(spec: WingSpec, options: BuildOptions, progress: ProgressFn | None = None) -> CoefficientTable:
    start = time.perf_counter()
    tell = _Progress(spec.name, progress)
    key = cache_key(spec, options)
    path = _cache_path(options, key)
    if options.use_cache and path.is_file():
        try:
            table = CoefficientTable.load(path, name=spec.name)
        except (OSError, ValueError, KeyError, TypeError):
            table = None  # a damaged cache file is rebuilt
        if table is not None:
            table.provenance.cache = "hit"
            table.provenance.figures["load_s"] = time.perf_counter() - start
            tell.say(f"cache hit ({table.provenance.figures['load_s']:.2f} s)")
            return table
    tell.say("cache miss: building section, finite wing, post stall")
    table = _build_cold(spec, options, key, tell)
    if options.use_cache:
        table.provenance.cache = "miss"
        _store(table, path)
    tell.say(f"built in {table.provenance.total_s:.2f} s")
    return table


def build_tables(
    specs: list[WingSpec],
    cache_dir: str | Path | None = None,
    xfoil: bool = True,
    avl: bool = True,
    max_workers: int | None = None,
    progress: ProgressFn | None = None,
    **option_overrides: Any,
) -> dict[str, CoefficientTable]:
    """Tables of several wings (a model's), built in parallel threads; wings with the same
    inputs are built once. Keys are the wings' names, in the order given. ``progress`` is told
    ``(wing name, message)`` as each wing's stages finish (from the building threads).

    Raises :class:`AeroInputError` listing every wing that could not be built, after building
    the others (they are in the error's ``tables``).
    """
    options = BuildOptions(
        xfoil=xfoil,
        avl=avl,
        cache_dir=Path(cache_dir) if cache_dir is not None else None,
        **option_overrides,
    )
    unique: dict[str, WingSpec] = {}
    keys: dict[str, str] = {}
    errors: dict[str, str] = {}
    for spec in specs:
        try:
            keys[spec.name] = cache_key(spec, options)
        except AeroInputError as exc:
            errors[spec.name] = str(exc)
            continue
        unique.setdefault(keys[spec.name], spec)
    workers = max_workers or min(len(unique), os.cpu_count() or 2, 4) or 1
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {key: pool.submit(_build, spec, options, progress) for key, spec in unique.items()}
    built: dict[str, CoefficientTable] = {}
    for key, future in futures.items():
        try:
            built[key] = future.result()
        except AeroInputError as exc:
            errors[unique[key].name] = str(exc)
    tables = {}
    for spec in specs:
        key = keys.get(spec.name, "")  # "": no key, its error is recorded
        if key in built:
            tables[spec.name] = _corrected(_renamed(built[key], spec.name), spec)
        elif spec.name not in errors:
            errors[spec.name] = errors.get(unique[key].name, "not built")
    if errors:
        raise AeroInputError("; ".join(errors.values()), tables)
    return tables


def _renamed(table: CoefficientTable, name: str) -> CoefficientTable:
    if table.name == name:
        return table
    _, cl, cd, cm = table.nondimensional_grid()
    return CoefficientTable(
        cl,
        cd,
        cm,
        table.area_m2,
        table.chord_m,
        table.provenance,
        name=name,
        rho_kg_m3=table.rho_kg_m3,
    )
