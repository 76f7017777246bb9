"""Whole tables from real XFOIL and AVL: every Drake and sample wing, the pre-stall combination,
post stall against Sheldahl & Klimas, the stall warning, fallbacks and parallel building."""

import csv
import math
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


def test_section_slope_is_the_polars_linear_stretch_not_its_bubble_jump(all_tables):
    """The sample plane's NACA 2412 at Re 1.4·10⁵: XFOIL's polar jumps (laminar bubble) between
    −2° and 0°; the section slope of the composition is the slope of the straight stretch beside
    it (a least-squares line over 0–5°, where the wing flies), not a line through the jump."""
    from wingstudio.aero.airfoils import naca_coordinates
    from wingstudio.aero.xfoil import run_polar

    spec = next(s for s in ALL_WINGS if s.name == "plane/left_wing_force")
    slope = all_tables[spec.name].provenance.figures["CL_alpha_section_per_rad"]
    polar = run_polar(naca_coordinates("2412"), spec.reynolds, spec.mach, 12.0)
    alpha = np.radians(polar.alpha_deg)
    stretch = (polar.alpha_deg >= 0.0) & (polar.alpha_deg <= 5.0)
    assert slope == pytest.approx(np.polyfit(alpha[stretch], polar.CL[stretch], 1)[0], rel=0.03)
    through_jump = np.abs(polar.alpha_deg - polar.alpha_deg[np.argmin(np.abs(polar.CL))]) <= 5.0
    assert np.polyfit(alpha[through_jump], polar.CL[through_jump], 1)[0] > 1.3 * slope  # the jump


def _sheldahl() -> np.ndarray:
    path = REFERENCE / "sheldahl_klimas_naca0012_Re3.6e5_m180to180.csv"
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    return np.array([[float(r["alpha_deg"]), float(r["cl"]), float(r["cd"])]
                     for r in csv.DictReader(lines)])


RANGES_DEG = ((12.0, 90.0), (90.0, 150.0), (150.0, 180.0))


def _rms_by_range(table, data: np.ndarray) -> list[tuple[float, float]]:
    """(RMS C_L, RMS C_D) against the data over each range of |α| (both signs of α)."""
    out = []
    for lo, hi in RANGES_DEG:
        rows = data[(np.abs(data[:, 0]) >= lo) & (np.abs(data[:, 0]) <= hi)]
        alpha = np.radians(rows[:, 0])
        out.append((float(np.sqrt(np.mean((table.CL(alpha) - rows[:, 1]) ** 2))),
                    float(np.sqrt(np.mean((table.CD(alpha) - rows[:, 2]) ** 2)))))
    return out


def test_post_stall_against_sheldahl_klimas_no_worse_than_drakes_plate(cache):
    # Sheldahl & Klimas measured a 2-D section: the wing at AR 200 (Hoerner's C_D90 at its 2-D cap
    # 1.98), NACA 0012 at Re 3.6e5 (chord 0.2 m at 25.92 m/s), stall 12°; today's model is "drake"
    data = _sheldahl()
    specs = {m: WingSpec("NACA0012", 0.2, 40.0, 12, 25.92, post_stall=m, name=m)
             for m in ("drake", "finite")}
    tables = {m: build_table(spec, cache) for m, spec in specs.items()}
    assert tables["finite"].provenance.figures["post_stall"] == "finite"
    assert tables["drake"].provenance.figures["post_stall"] == "drake"
    drake, finite = _rms_by_range(tables["drake"], data), _rms_by_range(tables["finite"], data)
    # stall-90° C_L: the plate's lift amplitude is C_D90/2 = 0.99 against Drake's 1.00, so its RMS
    # is 0.3 % above Drake's (docs/aero.md); every other figure is at most Drake's
    assert finite[0][0] <= 1.005 * drake[0][0]
    assert finite[0][1] <= drake[0][1]
    for (cl_d, cd_d), (cl_f, cd_f) in zip(drake[1:], finite[1:], strict=True):
        assert cl_f <= cl_d and cd_f <= cd_d
    assert finite[2][0] < 0.5 * drake[2][0]  # reverse flow: 0.28 -> 0.12
    # reverse flow at 170° and 180° against the data (−0.85, 0.025)
    assert float(tables["finite"].CL(math.radians(170.0))) < -0.6
    assert float(tables["finite"].CD(math.pi)) == pytest.approx(0.025, abs=0.006)


@pytest.mark.parametrize("aspect_ratio", [2.0, 8.0, 20.0])
def test_broadside_drag_is_hoerners_finite_plate(aspect_ratio, cache):
    table = build_table(WingSpec("NACA0012", 0.2, 0.2 * aspect_ratio, 12, 25.92, name="w"), cache)
    assert float(table.CD(math.pi / 2)) == pytest.approx(1.11 + 0.018 * aspect_ratio, rel=0.05)


def test_montgomerie_3d_broadside_drag_matches_hoerner_at_low_aspect_ratio():
    from wingstudio.aero.compose import hoerner_cd90

    text = (REFERENCE / "flatplate_cd90_and_high_alpha_constants.csv").read_text().splitlines()
    rows = {r["quantity"]: r["value"] for r in csv.DictReader(x for x in text if not x.startswith("#"))}
    rows = {k: float(rows[k]) for k in ("Cd90_3D_sharp_edge", "Cd90_2D_sharp_edge_flat_plate")}
    assert hoerner_cd90(3.0) == pytest.approx(rows["Cd90_3D_sharp_edge"], rel=0.02)
    assert hoerner_cd90(1e3) == pytest.approx(rows["Cd90_2D_sharp_edge_flat_plate"], rel=1e-9)


def test_drake_option_is_drakes_plate_exactly(cache):
    for profile in ("flat plate", "NACA0012"):
        spec = WingSpec(profile, 0.2, 1.0, 181 if profile == "flat plate" else 12, 10.0,
                        post_stall="drake", name="d")
        table = build_table(spec, cache)
        alpha, cl, cd, _ = table.nondimensional_grid()
        post = np.abs(alpha) > math.radians(20.0) if profile != "flat plate" else np.ones_like(alpha, bool)
        cd0 = 0.0 if profile == "flat plate" else table.provenance.figures["section_cd_min"]
        assert np.allclose(cl[post], np.sin(2 * alpha[post]), atol=1e-12, rtol=0)
        assert np.allclose(cd[post], cd0 + (2.0 - cd0) * np.sin(alpha[post]) ** 2, atol=1e-12, rtol=0)
    with pytest.raises(AeroInputError, match="wing 'x': post_stall='hoerner'"):
        WingSpec("flat plate", 0.2, 1.0, 12, 10, post_stall="hoerner", name="x")


@pytest.mark.parametrize(("aspect_ratio", "a_vlm"), [(2.0, 2.4711), (4.0, 3.6092)])
def test_finite_flat_plate_has_the_finite_wing_slope_and_hoerners_drag(aspect_ratio, a_vlm, cache):
    # a_vlm: the reference vortex-lattice slope (finite_wing_rectangular_lift_slope_computed.csv)
    spec = WingSpec("flat plate", 0.1, 0.1 * aspect_ratio, 12, 10, post_stall="finite", name="f")
    table = build_table(spec, cache)
    assert table.provenance.figures["CL_alpha_wing_per_rad"] == pytest.approx(a_vlm, rel=0.05)
    assert float(table.CD(math.pi / 2)) == pytest.approx(1.11 + 0.018 * aspect_ratio, rel=0.01)
    assert table.provenance.figures["post_stall"] == "finite"


def test_helmbold_slope_is_the_reference_tables():
    from wingstudio.aero.theory import helmbold_slope

    assert helmbold_slope(1.0) == pytest.approx(1.4833, abs=1e-4)
    assert helmbold_slope(8.0) == pytest.approx(4.9058, abs=1e-4)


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
    tables = build_tables(specs, tmp_path)  # times: benchmarks/bench_coeffs.py
    assert list(tables) == ["left", "right", "tail"]
    assert tables["left"].provenance.key == tables["right"].provenance.key
    assert tables["right"].name == "right"
    again = build_tables(specs, tmp_path)
    assert all(t.provenance.cache == "hit" for t in again.values())
    assert (Path(again["left"].provenance.files) / "xfoil" / "p" / "p.txt").is_file()


def test_build_tables_reports_bad_wings_after_building_the_good(tmp_path):
    specs = [WingSpec("flat plate", 0.1, 0.3, 12, 10, name="good"),
             WingSpec("NACA642015", 0.1, 0.3, 12, 10, name="bad")]
    with pytest.raises(AeroInputError, match="wing 'bad'") as info:
        build_tables(specs, tmp_path)
    assert list(info.value.tables) == ["good"]
