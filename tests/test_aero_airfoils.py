"""Airfoil geometry against published section data (Abbott & von Doenhoff) and file layouts."""

from pathlib import Path

import numpy as np
import pytest

from wingstudio.aero.airfoils import (
    AirfoilError,
    camber_line,
    naca_coordinates,
    parse_profile,
    read_dat,
)

DRAKE = Path(__file__).parent / "data" / "drake"


def _thickness_at(xy: np.ndarray, x: float) -> float:
    i_le = int(np.argmin(xy[:, 0]))
    upper, lower = xy[: i_le + 1][::-1], xy[i_le:]
    return float(np.interp(x, upper[:, 0], upper[:, 1]) - np.interp(x, lower[:, 0], lower[:, 1]))


@pytest.mark.parametrize("n_points", [161, 160, 41])
def test_naca_selig_order_and_count(n_points):
    xy = naca_coordinates("2412", n_points)
    assert xy.shape == (n_points, 2)
    i_le = int(np.argmin(xy[:, 0]))
    assert np.allclose(xy[i_le], 0.0, atol=1e-12)
    assert xy[0, 0] == pytest.approx(1.0, abs=1e-3) and xy[-1, 0] == pytest.approx(1.0, abs=1e-3)
    assert np.all(np.diff(xy[: i_le + 1, 0]) < 0)  # upper TE → LE
    assert np.all(np.diff(xy[i_le:, 0]) > 0)  # LE → lower TE
    assert xy[1, 1] > xy[-2, 1]  # upper above lower


def test_naca0012_thickness_matches_abbott():
    # Abbott & von Doenhoff appendix I, NACA 0012: y_t = 4.683 % at 10 %, 6.002 % at 30 %,
    # 2.623 % at 80 % of the chord
    xy = naca_coordinates("0012", 321)
    for x, y_t in ((0.10, 0.04683), (0.30, 0.06002), (0.80, 0.02623)):
        assert _thickness_at(xy, x) / 2 == pytest.approx(y_t, abs=1e-4)
    assert np.ptp(xy[:, 1]) == pytest.approx(0.12, abs=5e-4)


def test_trailing_edge_finite_or_sharp():
    finite = naca_coordinates("0012")
    sharp = naca_coordinates("0012", closed_te=True)
    assert finite[0, 1] - finite[-1, 1] == pytest.approx(0.00252, abs=2e-5)  # 0.21 % · 12 %
    assert np.allclose(sharp[0], sharp[-1], atol=1e-12)


@pytest.mark.parametrize(
    "code, camber, at",
    [
        ("2412", 0.02, 0.40),  # 4-digit: 2 % at 40 %
        ("4415", 0.04, 0.40),
        ("23012", 0.0184, 0.15),  # Abbott: NACA 230 mean line, 1.84 % at 15 %
    ],
)
def test_camber_line_maximum(code, camber, at):
    line = camber_line(code, 801)
    i = int(np.argmax(line[:, 1]))
    assert line[i, 1] == pytest.approx(camber, rel=0.02)
    assert line[i, 0] == pytest.approx(at, abs=0.01)
    assert line[0, 1] == pytest.approx(0.0, abs=1e-12) and line[-1, 1] == pytest.approx(0.0, abs=1e-9)


def test_reflexed_five_digit_mean_lines_have_no_pitching_moment():
    # The reflexed 5-digit mean lines (third digit 1) were designed for C_m,c/4 = 0 (Abbott §6.4);
    # the standard NACA 230 line has C_m,c/4 ≈ −0.013 (thin-airfoil theory, measured −0.012)
    from wingstudio.aero.theory import thin_airfoil

    for code in ("22112", "23112", "24112", "25112"):
        assert abs(thin_airfoil(camber_line(code, 801)).cm_quarter) < 2e-3
    assert thin_airfoil(camber_line("23012", 801)).cm_quarter == pytest.approx(-0.0128, abs=1e-3)


def test_camber_line_from_coordinates_matches_analytic():
    from_coords = camber_line(naca_coordinates("2412", 201), 41)
    analytic = camber_line("2412", 41)
    # averaging the surfaces at equal x is exact but near the leading edge (thickness slope)
    error = np.abs(from_coords[:, 1] - analytic[:, 1])
    assert np.max(error[from_coords[:, 0] > 0.1]) < 6e-4
    assert np.max(error) < 3e-3


def test_read_dat_selig_drake_ht23():
    xy = read_dat(DRAKE / "Wingeron" / "ht23.dat")
    assert xy.shape == (143, 2)
    assert xy[0, 0] == pytest.approx(1.0, abs=1e-4) and xy[-1, 0] == pytest.approx(1.0, abs=1e-4)


def test_read_dat_lednicer_equals_selig(tmp_path):
    xy = naca_coordinates("2412", 61)
    i_le = int(np.argmin(xy[:, 0]))
    upper, lower = xy[: i_le + 1][::-1], xy[i_le:]
    text = ["NACA 2412 Lednicer", f"{len(upper)}.  {len(lower)}.", ""]
    text += [f"{x:.6f} {y:.6f}" for x, y in upper] + [""]
    text += [f"{x:.6f} {y:.6f}" for x, y in lower]
    path = tmp_path / "l.dat"
    path.write_text("\n".join(text) + "\n")
    assert np.allclose(read_dat(path), xy, atol=1e-6)


def test_read_dat_text_among_numbers_names_file_and_line(tmp_path):
    lines = ["MYFOIL"] + [f"{x:.4f} {y:.4f}" for x, y in naca_coordinates("0012", 21)]
    lines[7] = "0.5 oops"
    path = tmp_path / "bad.dat"
    path.write_text("\n".join(lines))
    with pytest.raises(AirfoilError, match=r"bad\.dat: line 8: '0\.5 oops'"):
        read_dat(path)


def test_read_dat_too_few_points(tmp_path):
    path = tmp_path / "few.dat"
    path.write_text("FEW\n1 0\n0.5 0.05\n0 0\n0.5 -0.05\n1 0\n")
    with pytest.raises(AirfoilError, match=r"few\.dat: only 5 coordinate points"):
        read_dat(path)


@pytest.mark.parametrize(
    "text, kind, code",
    [
        ("flat plate", "flat_plate", None),
        ("Flat  Plate", "flat_plate", None),
        ("NACA2412", "naca", "2412"),
        ("naca 23012", "naca", "23012"),
    ],
)
def test_parse_profile_kinds(text, kind, code):
    profile = parse_profile(text)
    assert (profile.kind, profile.code) == (kind, code)


def test_parse_profile_files_resolve_against_base_dir(tmp_path):
    for suffix in ("dat", "mat", "csv"):
        profile = parse_profile(f"foils/x.{suffix}", tmp_path)
        assert profile.kind == suffix and profile.path == tmp_path / "foils" / f"x.{suffix}"


@pytest.mark.parametrize("code", ["NACA012", "NACA642015"])
def test_parse_profile_rejects_3_and_6_digit_codes(code):
    digits = len(code) - 4
    with pytest.raises(AirfoilError, match=f"has {digits} digits; only the 4-digit"):
        parse_profile(code)


def test_parse_profile_unknown():
    with pytest.raises(AirfoilError, match="not understood"):
        parse_profile("clark y")


def test_read_dat_lower_surface_first_is_reversed(tmp_path):
    xy = naca_coordinates("2412", 61)
    path = tmp_path / "cw.dat"
    path.write_text("CLOCKWISE\n" + "\n".join(f"{x:.6f} {y:.6f}" for x, y in xy[::-1]) + "\n")
    assert np.allclose(read_dat(path), xy, atol=1e-6)
    assert camber_line(read_dat(path), 11)[5, 1] > 0.015  # the camber keeps its sign


def test_resample_keeps_ends_and_leading_edge():
    from wingstudio.aero.airfoils import resample

    xy = naca_coordinates("0012", 1001)
    thin = resample(xy, 300)
    assert len(thin) <= 300
    assert np.array_equal(thin[0], xy[0]) and np.array_equal(thin[-1], xy[-1])
    assert np.any(np.all(thin == xy[500], axis=1))  # the leading edge
    assert len(resample(xy[:50], 300)) == 50
