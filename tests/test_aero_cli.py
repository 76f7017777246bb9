"""``wingstudio coeffs``: the printed report, the CSV and the plot, on Drake's and sample models."""

import csv
from pathlib import Path

import pytest

from wingstudio.aero.cli import coeffs_main

pytestmark = [pytest.mark.xfoil, pytest.mark.avl]

ROOT = Path(__file__).parents[1]
PLANE = ROOT / "tests" / "data" / "drake" / "Wingeron" / "Plane.URDF"


@pytest.fixture(autouse=True)
def private_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("WINGSTUDIO_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "cli_cache"))


def test_report_csv_and_plot_for_drake_plane(tmp_path, capsys):
    out_csv, out_png = tmp_path / "c.csv", tmp_path / "c.png"
    assert coeffs_main(str(PLANE), None, str(out_csv), str(out_png)) == 0
    text = capsys.readouterr().out
    assert text.count("wing '") == 4
    for needle in ("Re 1.583e+05", "CL max", "stall warning:", "CL_alpha section", "CD0",
                   "section: XFOIL 6.99", "finite wing: AVL optvl", "flat plate (analytic)"):
        assert needle in text
    rows = list(csv.DictReader(out_csv.read_text().splitlines()))
    assert list(rows[0]) == ["wing", "alpha_deg", "CL", "CD", "CM", "cL", "cD", "cM"]
    assert len(rows) == 4 * 721
    alphas = sorted({float(r["alpha_deg"]) for r in rows})
    assert alphas[0] == -180.0 and alphas[-1] == 180.0 and alphas[1] - alphas[0] == 0.5
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_one_wing_of_the_sample_plane(tmp_path, capsys):
    model = ROOT / "sample_models" / "plane" / "plane.urdf"
    out_csv = tmp_path / "one.csv"
    assert coeffs_main(str(model), "left_wing_force", str(out_csv), None) == 0
    text = capsys.readouterr().out
    assert text.count("wing '") == 1 and "NACA2412" in text
    assert {r["wing"] for r in csv.DictReader(out_csv.read_text().splitlines())} == {
        "left_wing_force"}


def test_unknown_wing_is_exit_2_with_the_names(capsys):
    assert coeffs_main(str(PLANE), "nope", None, None) == 2
    err = capsys.readouterr().err
    assert "no wing named 'nope'" in err and "LeftWing_force" in err


def test_unreadable_model_is_exit_2(tmp_path, capsys):
    assert coeffs_main(str(tmp_path / "missing.urdf"), None, None, None) == 2
    assert "missing.urdf" in capsys.readouterr().err


def test_wingspec_from_the_model_layer():
    from wingstudio.aero import WingSpec
    from wingstudio.model import Document

    doc = Document.load(PLANE)
    specs = [WingSpec.from_wing(w, doc.base_dir) for w in doc.wings]
    left = next(s for s in specs if s.name == "LeftWing_force")
    assert (left.profile, left.chord_m, left.span_m, left.stall_angle_deg,
            left.nominal_speed_mps) == ("ht23.dat", 0.228, 0.28, 10.0, 10.0)
    assert (left.base_dir / left.profile).is_file()
    assert left.reynolds == pytest.approx(10 * 0.228 / 1.44e-5)


def test_a_profile_outside_the_model_folder_is_refused(tmp_path, capsys):
    """A model must not make WingStudio read other files: the profile path is resolved as the
    model layer resolves references, and refused outside the model's folder unless allowed."""
    import shutil

    from wingstudio.aero import AeroInputError, WingSpec
    from wingstudio.model import Document

    outside = tmp_path / "elsewhere"
    outside.mkdir()
    shutil.copy(PLANE.parent / "ht23.dat", outside / "ht23.dat")
    folder = tmp_path / "model"
    shutil.copytree(PLANE.parent, folder)
    text = (folder / "Plane.URDF").read_text().replace('profile="ht23.dat"', 'profile="../elsewhere/ht23.dat"')
    (folder / "Plane.URDF").write_text(text)
    doc = Document.load(folder / "Plane.URDF")
    wing = doc.force_element("LeftWing_force")
    with pytest.raises(AeroInputError, match="outside the model folder"):
        WingSpec.from_wing(wing, doc.base_dir)
    spec = WingSpec.from_wing(wing, doc.base_dir, allow_outside=True)
    assert spec.profile == "../elsewhere/ht23.dat"  # as written: it resolves relative to the URDF
    assert coeffs_main(str(folder / "Plane.URDF"), "LeftWing_force", None, None) == 1
    assert "outside the model folder" in capsys.readouterr().err
