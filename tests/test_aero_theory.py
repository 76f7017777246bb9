"""Fallback theory against textbook values and the computed reference slopes."""

import csv
from pathlib import Path

import numpy as np
import pytest

from wingstudio.aero.airfoils import camber_line
from wingstudio.aero.theory import lifting_line, skin_friction_drag, thin_airfoil

REFERENCE = Path(__file__).parent / "data" / "reference"


def _slopes() -> list[dict[str, str]]:
    path = REFERENCE / "finite_wing_rectangular_lift_slope_computed.csv"
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    return list(csv.DictReader(lines))


def test_thin_airfoil_naca2412():
    # Anderson, Fundamentals of Aerodynamics, example 4.6: α_L=0 = −2.077°, c_m,c/4 = −0.053
    result = thin_airfoil(camber_line("2412", 801))
    assert np.degrees(result.alpha0_rad) == pytest.approx(-2.077, abs=0.01)
    assert result.cm_quarter == pytest.approx(-0.053, abs=0.001)


def test_thin_airfoil_flat_plate():
    result = thin_airfoil(None)
    assert (result.alpha0_rad, result.cm_quarter, result.cl_alpha_per_rad) == (0.0, 0.0, 2 * np.pi)


@pytest.mark.parametrize("row", _slopes(), ids=lambda r: f"AR{r['AR']}-{r['a0_label']}")
def test_lifting_line_matches_reference(row):
    result = lifting_line(float(row["AR"]), float(row["a0_per_rad"]))
    assert result.CL_alpha_per_rad == pytest.approx(float(row["a_llt_per_rad"]), rel=2e-3)
    assert result.e == pytest.approx(float(row["e_llt"]), abs=2e-3)


def test_skin_friction_drag_is_a_plausible_profile_drag():
    # XFOIL gives 0.0054 for NACA 0012 at Re 1e6 (laminar runs); turbulent both sides is higher
    assert 0.006 < skin_friction_drag(1e6, 0.12) < 0.012
