"""Flat plate, post-stall model, table evaluation, export, cache and bad input (no XFOIL/AVL)."""

import math

import numpy as np
import pytest
from scipy.io import savemat

from wingstudio.aero import AeroInputError, CoefficientTable, WingSpec, build_table
from wingstudio.aero.compose import Attached, compose, post_stall, x_cp
from wingstudio.aero.tabulated import read_mat_splines

RHO = 1.204


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("aero_cache")


def _plate(cache, stall=12.0, chord=0.1, span=0.254, speed=10.0):
    """Drake's flat plate (``post_stall="drake"``): these tests check Drake's own numbers."""
    return build_table(WingSpec("flat plate", chord, span, stall, speed, name="plate",
                                post_stall="drake"), cache)


def test_flat_plate_lift_and_drag_everywhere(cache):
    table = _plate(cache)
    alpha = np.radians(np.linspace(-180, 180, 7201))
    assert np.allclose(table.CL(alpha), np.sin(2 * alpha), atol=1e-6)
    assert np.allclose(table.CD(alpha), 2 * np.sin(alpha) ** 2, atol=1e-6)


def test_flat_plate_moment_zero_inside_stall_and_minus_half_at_90(cache):
    table = _plate(cache, stall=12.0)
    inside = np.radians(np.linspace(-12, 12, 2401))
    assert np.max(np.abs(table.CM(inside))) < 1e-12
    assert table.CM(math.radians(90.0)) == pytest.approx(-0.5, abs=1e-6)
    assert table.CM(math.radians(-90.0)) == pytest.approx(0.5, abs=1e-6)


def test_no_jump_across_the_180_seam(cache):
    table = _plate(cache)
    eps = 1e-9
    for coefficient in (table.CL, table.CD, table.CM):
        assert abs(coefficient(math.pi - eps) - coefficient(-math.pi + eps)) < 1e-6
        assert abs(coefficient(math.pi) - coefficient(-math.pi)) < 1e-6


def test_stall_181_gives_no_moment(cache):
    table = build_table(WingSpec("flat plate", 0.177, 0.5, 181, 7, name="glider"), cache)
    _, _, _, cm = table.nondimensional_grid()
    assert np.all(cm == 0.0)


def test_centre_of_pressure_migration():
    stall = math.radians(10.0)
    assert x_cp(np.array([stall, math.pi / 2, math.pi]), stall) == pytest.approx([0.25, 0.5, 0.75])
    # monotone in between, and C¹ (no kink at 90°)
    a = np.linspace(stall, math.pi, 2001)
    xs = x_cp(a, stall)
    assert np.all(np.diff(xs) >= 0)
    assert np.max(np.abs(np.diff(xs, 2))) < 1e-5
    # wind-tunnel NACA 0012 (aero-model.md §3): 0.43 at 45°, 0.51 at 90°, 0.66 at 150°
    assert x_cp(np.radians(45.0), stall) == pytest.approx(0.43, abs=0.03)
    assert x_cp(np.radians(90.0), stall) == pytest.approx(0.51, abs=0.03)
    assert x_cp(np.radians(150.0), stall) == pytest.approx(0.66, abs=0.03)


def test_post_stall_moment_is_minus_normal_force_times_arm():
    alpha = np.radians(np.array([30.0, 90.0, 135.0, -60.0]))
    cl, cd, cm = post_stall(alpha, math.radians(12.0))
    cn = cl * np.cos(alpha) + cd * np.sin(alpha)
    assert cm == pytest.approx(-cn * (x_cp(np.abs(alpha), math.radians(12.0)) - 0.25))


def test_blend_is_c1_and_joins_attached_to_post_stall():
    alpha = np.radians(np.linspace(-180, 180, 36001))
    attached = Attached(np.radians(np.linspace(-15, 15, 61)),
                        2 * np.pi * np.radians(np.linspace(-15, 15, 61)),
                        np.full(61, 0.01), np.full(61, -0.05))
    stall = math.radians(10.0)
    cl, cd, cm = compose(alpha, attached, stall, cd0=0.01)
    inside = np.abs(alpha) <= stall
    assert np.allclose(cl[inside], 2 * np.pi * alpha[inside])
    far = np.abs(alpha) >= stall + math.radians(4.0)
    post = post_stall(alpha[far], stall, 0.01)
    assert np.allclose(cl[far], post[0]) and np.allclose(cm[far], post[2])
    slope = np.diff(cl) / np.diff(alpha)
    assert np.max(np.abs(np.diff(slope))) < 0.5  # no kink: slope changes smoothly


def test_dimensional_scaling_and_derivatives(cache):
    spec = WingSpec("flat plate", 0.1, 0.254, 12, 10, name="plate")
    table = _plate(cache)
    q = 0.5 * RHO * spec.area_m2
    alpha = np.radians(np.array([-100.0, -20.0, 5.0, 33.3, 91.0]))
    cl, cd, cm = table.dimensional(alpha)
    assert cl == pytest.approx(q * np.sin(2 * alpha), abs=1e-7)
    assert cd == pytest.approx(q * 2 * np.sin(alpha) ** 2, abs=1e-7)
    assert cm == pytest.approx(q * spec.chord_m * table.CM(alpha), abs=1e-12)
    dcl, dcd, _ = table.derivatives(alpha)
    assert dcl == pytest.approx(q * 2 * np.cos(2 * alpha), rel=1e-3, abs=1e-6)
    assert dcd == pytest.approx(q * 2 * np.sin(2 * alpha), rel=1e-3, abs=1e-5)


def test_scalar_path_agrees_with_vector_and_wraps(cache):
    table = _plate(cache)
    for alpha in (0.3, -2.9, 3.5, 10.0, -7.0, math.pi, -math.pi):
        scalar = table.dimensional(alpha)
        assert all(type(v) is float for v in scalar)
        assert scalar == pytest.approx(tuple(table.dimensional(np.array([alpha]))[i][0]
                                             for i in range(3)), abs=1e-12)


def test_grid_exposes_uniform_nodes(cache):
    table = _plate(cache)
    alpha, cl, cd, cm = table.grid()
    assert alpha[0] == -math.pi and alpha[-1] == math.pi
    assert np.allclose(np.diff(alpha), table.alpha_step_rad)
    assert table.alpha_step_rad <= math.radians(0.01) + 1e-12
    assert np.allclose(table.dimensional(alpha[100:110])[0], cl[100:110])


def test_vectorised_evaluation_equals_the_scalar_one(cache):
    # the speed of both paths is benchmarks/bench_coeffs.py's (printed with the load, not
    # asserted); here they must give the same coefficients
    table = _plate(cache)
    alpha = np.random.default_rng(0).uniform(-math.pi, math.pi, 500)
    vector = np.asarray(table.dimensional(alpha))
    scalar = np.array([table.dimensional(float(a)) for a in alpha]).T
    assert np.allclose(vector, scalar, rtol=0, atol=1e-12)


def test_csv_export(cache, tmp_path):
    table = _plate(cache)
    path = table.to_csv(tmp_path / "t.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == "wing,alpha_deg,CL,CD,CM,cL,cD,cM"
    assert len(lines) == 1 + 721
    row = lines[1 + 360 + 60].split(",")  # α = 30°
    assert row[0] == "plate" and float(row[1]) == 30.0
    assert float(row[2]) == pytest.approx(math.sin(math.radians(60.0)), abs=1e-6)


def test_mat_export_reads_back_as_a_drake_profile(cache, tmp_path):
    table = _plate(cache)
    path = table.to_mat(tmp_path / "plate.mat")
    read, (lo, hi) = read_mat_splines(path, table.area_m2, table.chord_m, RHO)
    assert (math.degrees(lo), math.degrees(hi)) == pytest.approx((-180.0, 180.0))
    assert read.CL == pytest.approx(table.CL(read.alpha_rad), abs=1e-4)
    assert read.CM == pytest.approx(table.CM(read.alpha_rad), abs=1e-3)


def test_mat_profile_round_trip_builds_the_same_table(cache, tmp_path):
    table = _plate(cache)
    table.to_mat(tmp_path / "plate.mat")
    spec = WingSpec("plate.mat", 0.1, 0.254, 12, 10, base_dir=tmp_path, name="m")
    again = build_table(spec, cache)
    alpha = np.radians(np.linspace(-180, 180, 3601))
    assert again.CL(alpha) == pytest.approx(table.CL(alpha), abs=1e-4)
    assert again.provenance.stages[0].program == "mat table"


def test_mat_missing_cmspline_is_a_clear_error(tmp_path):
    pp = {"form": "pp", "breaks": np.array([[-180.0, 0.0, 180.0]]),
          "coefs": np.zeros((2, 4)), "order": 4.0}
    savemat(str(tmp_path / "two.mat"), {"CLSpline": pp, "CDSpline": pp})
    spec = WingSpec("two.mat", 0.2, 1.0, 12, 10, base_dir=tmp_path, name="LeftWing")
    with pytest.raises(AeroInputError, match=r"wing 'LeftWing': .*two\.mat: missing CMSpline"):
        build_table(spec, tmp_path / "cache")


def test_csv_profile_partial_range_is_completed_by_post_stall(tmp_path):
    alpha = np.arange(-20.0, 20.5, 1.0)
    lines = ["alpha_deg,CL,CD,CM"] + [
        f"{a},{0.1 * a},{0.01 + 0.0005 * a * a},{-0.02}" for a in alpha
    ]
    (tmp_path / "polar.csv").write_text("\n".join(lines) + "\n")
    # Drake's completion (``post_stall="drake"``): his plate's 2 sin²α beyond the stall
    spec = WingSpec("polar.csv", 0.2, 1.0, 12, 10, base_dir=tmp_path, name="c", post_stall="drake")
    table = build_table(spec, tmp_path / "cache")
    assert table.CL(math.radians(5.0)) == pytest.approx(0.5, abs=1e-3)
    assert table.CD(math.radians(90.0)) == pytest.approx(2.0, abs=0.02)
    assert any("post-stall flat plate used beyond ±12°" in w for w in table.provenance.warnings)


@pytest.mark.parametrize("field, value", [("chord_m", 0.0), ("chord_m", -0.1), ("span_m", 0.0),
                                          ("nominal_speed_mps", -1.0)])
def test_nonpositive_dimensions_are_clear_errors(field, value):
    args = {"profile": "NACA0012", "chord_m": 0.2, "span_m": 1.0, "stall_angle_deg": 10.0,
            "nominal_speed_mps": 10.0, "name": "RightWing"}
    args[field] = value
    attribute = field.rsplit("_", 1)[0].replace("_mps", "")
    with pytest.raises(AeroInputError, match=f"wing 'RightWing': {attribute}="):
        WingSpec(**args)


def test_bad_naca_code_is_a_clear_error(tmp_path):
    spec = WingSpec("NACA012", 0.2, 1.0, 10, 10, name="Tail")
    with pytest.raises(AeroInputError, match="wing 'Tail': NACA code 'NACA012' has 3 digits"):
        build_table(spec, tmp_path)


def test_missing_dat_file_names_the_folder(tmp_path):
    spec = WingSpec("nope.dat", 0.2, 1.0, 10, 10, base_dir=tmp_path, name="W")
    with pytest.raises(AeroInputError, match=r"nope\.dat: airfoil file not found"):
        build_table(spec, tmp_path / "cache")


def test_cache_hit_is_identical(tmp_path):
    """A cache hit returns the same table (its time is printed by benchmarks/bench_coeffs.py)."""
    spec = WingSpec("flat plate", 0.1, 0.3, 15, 8, name="a")
    first = build_table(spec, tmp_path)
    assert first.provenance.cache == "miss"
    second = build_table(WingSpec("flat plate", 0.1, 0.3, 15, 8, name="b"), tmp_path)
    assert second.provenance.cache == "hit" and second.name == "b"
    assert np.array_equal(first.grid()[1], second.grid()[1])
    changed = build_table(WingSpec("flat plate", 0.1, 0.3, 16, 8, name="a"), tmp_path)
    assert changed.provenance.cache == "miss"


def test_cache_dir_from_environment(tmp_path, monkeypatch):
    from wingstudio.aero import default_cache_dir

    monkeypatch.setenv("WINGSTUDIO_CACHE_DIR", str(tmp_path / "env"))
    assert default_cache_dir() == tmp_path / "env"
    monkeypatch.delenv("WINGSTUDIO_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_dir() == tmp_path / "xdg" / "wingstudio"


def test_table_save_load_keeps_provenance(cache, tmp_path):
    table = _plate(cache)
    table.save(tmp_path / "t.npy")
    again = CoefficientTable.load(tmp_path / "t.npy", name="x")
    assert again.provenance.stages[0].program == table.provenance.stages[0].program
    assert np.array_equal(again.grid()[3], table.grid()[3])


def test_bad_dat_profile_in_a_wing_is_a_clear_error(tmp_path):
    (tmp_path / "t.dat").write_text("T\n1 0\n0.5 0.1\nzero 0\n0.5 -0.1\n1 0\n")
    spec = WingSpec("t.dat", 0.2, 1.0, 10, 10, base_dir=tmp_path, name="Fin")
    with pytest.raises(AeroInputError, match=r"wing 'Fin': .*t\.dat: line 4: 'zero 0'"):
        build_table(spec, tmp_path / "cache")


@pytest.mark.xfoil
def test_a_table_rebuilt_for_another_span_takes_its_sections_polar_from_the_cache(tmp_path):
    """Issue 25: a wing whose section is unchanged (same airfoil, chord and speed: the same
    Reynolds number) but whose table must be rebuilt (another span here; a configuration's new
    lift slope in a design loop) takes the XFOIL polar of the first build from ``sections/``,
    says so in its section stage, and is bit for bit the table XFOIL gives it afresh; a polar
    cut short in the cache is run again."""
    first = build_table(WingSpec("NACA2412", 0.1, 0.5, 10, 10, name="W"), tmp_path / "a",
                        avl=False)
    assert "from the cache" not in first.provenance.stages[0].detail
    entry = next((tmp_path / "a" / "sections").glob("*.npz"))
    wider = WingSpec("NACA2412", 0.1, 0.6, 10, 10, name="W")
    cached = build_table(wider, tmp_path / "a", avl=False)
    fresh = build_table(wider, tmp_path / "b", avl=False)
    assert cached.provenance.cache == fresh.provenance.cache == "miss"
    assert "from the cache" in cached.provenance.stages[0].detail
    assert "from the cache" not in fresh.provenance.stages[0].detail
    assert all(np.array_equal(a, b) for a, b in zip(cached.grid(), fresh.grid(), strict=True))
    entry.write_bytes(entry.read_bytes()[:100])
    again = build_table(WingSpec("NACA2412", 0.1, 0.7, 10, 10, name="W"), tmp_path / "a",
                        avl=False)
    assert "from the cache" not in again.provenance.stages[0].detail
