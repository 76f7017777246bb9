"""Whole tables from real XFOIL and AVL: every Drake and sample wing, the pre-stall combination,
post stall against Sheldahl & Klimas, the stall warning, fallbacks and parallel building."""

import csv
import math
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from wingstudio.aero import AeroInputError, WingSpec, build_table, build_tables

pytestmark = [pytest.mark.xfoil, pytest.mark.avl]

ROOT = Path(__file__).parents[1]
REFERENCE = Path(__file__).parent / "data" / "reference"
MODEL_FILES = sorted((ROOT / "tests" / "data" / "drake").glob("*/*.[uU][rR][dD][fF]")) + sorted(
    (ROOT / "sample_models").glob("*/*.urdf")
)


def urdf_wings(path: Path) -> list[WingSpec]:
    """The wings of a URDF, read directly (independent of wingstudio.model)."""
    specs = []
    root = ET.parse(path).getroot()
    for element in (e for e in root.iter() if _local(e.tag) == "force_element"):
        for wing in list(element):
            if _local(wing.tag) not in ("wing", "wing_with_control_surface"):
                continue
            specs.append(WingSpec(
                profile=wing.get("profile"), chord_m=float(wing.get("chord")),
                span_m=float(wing.get("span")), stall_angle_deg=float(wing.get("stall_angle")),
                nominal_speed_mps=float(wing.get("nominal_speed")), base_dir=path.parent,
                name=f"{path.parent.name}/{element.get('name')}",
            ))
    return specs


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]  # Drake's files use the namespace http://drake.mit.edu


ALL_WINGS = [spec for path in MODEL_FILES for spec in urdf_wings(path)]


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("aero_build_cache")


@pytest.fixture(scope="module")
def all_tables(cache):
    return build_tables(ALL_WINGS, cache)


@pytest.fixture(scope="module")
def naca0012_wing(cache):
    # chord 0.2 m at 72 m/s: Re = 1e6; aspect ratio 8
    return build_table(WingSpec("NACA0012", 0.2, 1.6, 12, 72, name="n0012"), cache)


def test_the_model_files_were_found():
    names = {p.name for p in MODEL_FILES}
    assert {"Plane.URDF", "GliderBalanced.urdf"} <= names
    assert any(s.profile == "ht23.dat" for s in ALL_WINGS)


@pytest.mark.parametrize("spec", ALL_WINGS, ids=lambda s: s.name)
def test_every_wing_is_smooth_and_drag_is_positive(all_tables, spec):
    table = all_tables[spec.name]
    alpha = np.radians(np.arange(-18000, 18001) / 100.0)  # every 0.01°
    for name, values in zip(("CL", "CD", "CM"), table.coefficients(alpha), strict=True):
        worst = np.max(np.abs(np.diff(values)))
        assert worst <= 0.01, f"{spec.name}: {name} jumps by {worst:.4f}"
    assert np.min(table.CD(alpha)) >= 0.0


@pytest.mark.parametrize("spec", [s for s in ALL_WINGS if s.profile != "flat plate"],
                         ids=lambda s: s.name)
def test_airfoil_wings_ran_the_real_programs(all_tables, spec):
    prov = all_tables[spec.name].provenance
    assert prov.stage("section").program == "XFOIL"
    assert prov.stage("finite wing").program == "AVL"
    assert not prov.approximate, prov.warnings


def test_drake_plane_ht23_wings(all_tables):
    table = all_tables["Wingeron/LeftWing_force"]
    fig = table.provenance.figures
    assert fig["reynolds"] == pytest.approx(10 * 0.228 / 1.44e-5)
    assert fig["mach"] == pytest.approx(10 / 341)
    # AR 1.23: lifting-surface theory (Helmbold) gives ≈ 1.75/rad for a thin section
    aspect_ratio = 0.28 / 0.228
    helmbold = 2 * math.pi * aspect_ratio / (2 + math.sqrt(aspect_ratio**2 + 4))
    assert fig["CL_alpha_finite_wing_per_rad"] == pytest.approx(helmbold, rel=0.05)


def test_glider_balanced_stall_181_has_no_moment(all_tables):
    gliders = [s.name for s in ALL_WINGS if s.stall_angle_deg >= 180]
    assert gliders
    for name in gliders:
        assert np.all(all_tables[name].nondimensional_grid()[3] == 0.0)


def test_prestall_combines_avl_slope_with_xfoil_section(naca0012_wing):
    table = naca0012_wing
    fig = table.provenance.figures
    a_wing, a_section, e = (fig["CL_alpha_finite_wing_per_rad"], fig["CL_alpha_section_per_rad"],
                            fig["e"])
    # independent figure: the vortex-lattice slope of an AR 8 flat wing, 4.584/rad
    assert a_wing == pytest.approx(4.5843, rel=0.03)
    assert fig["CL_alpha_wing_per_rad"] == pytest.approx(a_wing, rel=0.05)
    # the documented combination: C_L(α) = c_l(α_e), α_e = α − k C_L, k = 1/a_w − 1/a_s, and
    # C_D = c_d(α_e) + C_L²/(π e AR); checked against the section polar of the real XFOIL
    from wingstudio.aero.airfoils import naca_coordinates
    from wingstudio.aero.xfoil import run_polar

    polar = run_polar(naca_coordinates("0012"), 1e6, 72 / 341, 12.0)
    k = 1 / a_wing - 1 / a_section
    for alpha_deg in (3.0, 6.0, 9.0):
        alpha = math.radians(alpha_deg)
        cl = float(table.CL(alpha))
        alpha_e = math.degrees(alpha - k * cl)
        assert cl == pytest.approx(np.interp(alpha_e, polar.alpha_deg, polar.CL), rel=0.02)
        profile = float(table.CD(alpha)) - cl**2 / (math.pi * e * 8.0)
        assert profile == pytest.approx(np.interp(alpha_e, polar.alpha_deg, polar.CD), rel=0.05)


def _sheldahl() -> np.ndarray:
    path = REFERENCE / "sheldahl_klimas_naca0012_Re3.6e5_m180to180.csv"
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    return np.array([[float(r["alpha_deg"]), float(r["cl"]), float(r["cd"])]
                     for r in csv.DictReader(lines)])


def test_post_stall_against_sheldahl_klimas(naca0012_wing):
    table = naca0012_wing
    assert 1.8 <= float(table.CD(math.radians(90.0))) <= 2.1
    data = _sheldahl()
    band = (data[:, 0] >= 30) & (data[:, 0] <= 150)
    alpha = np.radians(data[band, 0])
    rms_cl = np.sqrt(np.mean((table.CL(alpha) - data[band, 1]) ** 2))
    rms_cd = np.sqrt(np.mean((table.CD(alpha) - data[band, 2]) ** 2))
    # the flat plate (CD90 = 2) against a measured section (CD90 = 1.8, softer lift peak)
    assert rms_cl < 0.25 and rms_cd < 0.2


def test_stall_warning_when_the_section_stalls_early(cache):
    # NACA 0006 at Re 2e5 stalls near 8° in XFOIL; a stall angle of 14° must be flagged
    spec = WingSpec("NACA0006", 0.2, 1.0, 14, 14.4, name="thin")
    table = build_table(spec, cache)
    warning = table.provenance.figures["stall_warning"]
    assert warning and "below the stall angle 14°" in warning
    assert f"stall warning: {warning}" in table.provenance.warnings


def test_avl_off_uses_the_lifting_line(cache):
    spec = WingSpec("NACA2412", 0.2, 1.6, 10, 72, name="w")
    table = build_table(spec, cache, avl=False)
    prov = table.provenance
    assert prov.approximate and prov.stage("finite wing").program == "lifting line"
    assert any(w.startswith("finite-wing stage: AVL switched off") for w in prov.warnings)
    # lifting line for AR 8 (reference table): a few % above AVL
    assert prov.figures["CL_alpha_finite_wing_per_rad"] == pytest.approx(4.84, rel=0.05)


def test_parallel_build_shares_identical_wings_and_caches(tmp_path):
    base = ROOT / "tests" / "data" / "drake" / "Wingeron"
    specs = [WingSpec("ht23.dat", 0.228, 0.28, 10, 10, base_dir=base, name=n)
             for n in ("left", "right")] + [WingSpec("flat plate", 0.07, 0.23, 12, 10, name="tail")]
    start = time.perf_counter()
    tables = build_tables(specs, tmp_path)
    cold_s = time.perf_counter() - start
    assert list(tables) == ["left", "right", "tail"]
    assert tables["left"].provenance.key == tables["right"].provenance.key
    assert tables["right"].name == "right"
    assert cold_s < 20.0  # a sanity bound; the target (2 s per wing, idle machine) is benchmarked
    start = time.process_time()
    again = build_tables(specs, tmp_path)
    assert time.process_time() - start < 0.1
    assert all(t.provenance.cache == "hit" for t in again.values())
    assert (Path(again["left"].provenance.files) / "xfoil" / "p" / "p.txt").is_file()


def test_build_tables_reports_bad_wings_after_building_the_good(tmp_path):
    specs = [WingSpec("flat plate", 0.1, 0.3, 12, 10, name="good"),
             WingSpec("NACA642015", 0.1, 0.3, 12, 10, name="bad")]
    with pytest.raises(AeroInputError, match="wing 'bad'") as info:
        build_tables(specs, tmp_path)
    assert list(info.value.tables) == ["good"]
