"""export(): the CAD files and the manufacturability report of cad_export."""
import numpy as np
import pytest

import caustic
from conftest import water_scene_dict

pytestmark = pytest.mark.skipif(not caustic.has_cad, reason="built without CAD support")


def test_flat_part_has_the_exact_volume_and_its_files(tmp_path):
    scene = caustic.parse_scene(water_scene_dict())
    surface = scene.initial_surface()
    surface.heights = np.full((12, 12), 5.0)  # a plane z = 5 over 100 x 100 mm
    report = caustic.export(surface, scene, step=tmp_path / "p.step", stl=tmp_path / "p.stl",
                            report=tmp_path / "p.json", solid=True, back="flat", thickness=3)
    assert report["part"]["volume_mm3"] == pytest.approx(100 * 100 * 3, rel=1e-12)
    assert report["mesh"]["boundary_edges"] == 0
    for f in ("p.step", "p.stl", "p.json"):
        assert (tmp_path / f).stat().st_size > 0
    assert (tmp_path / "p.step").read_text().startswith("ISO-10303-21;")


def test_bad_keywords_name_the_keyword_and_write_nothing(tmp_path):
    scene = caustic.parse_scene(water_scene_dict())
    surface = scene.initial_surface()
    with pytest.raises(caustic.InputError) as e:
        caustic.export(surface, scene, step=tmp_path / "p.step", thickness=-1)
    assert e.value.pointer == "thickness"
    with pytest.raises(caustic.InputError) as e:
        caustic.export(surface, scene, step=tmp_path / "p.step", thicknes=3)
    assert "thicknes" in str(e.value)
    assert not (tmp_path / "p.step").exists()


def _scene_of_kind(kind):
    """The water scene with a 9 x 7 vertex mesh or a 6 x 5 facet grid over 45 x 30 mm."""
    s = water_scene_dict()
    s["surface"] = {"type": kind, "aperture": {"x": [-20, 25], "y": [-15, 15]},
                    "init": {"type": "plane", "z": 0}}
    s["surface"]["vertices" if kind == "mesh" else "facets"] = [9, 7] if kind == "mesh" else [6, 5]
    return caustic.parse_scene(s)


@pytest.mark.parametrize("kind", ["mesh", "facets"])
def test_mesh_and_facet_surfaces_export_their_faceted_part(tmp_path, kind):
    scene = _scene_of_kind(kind)
    surface = scene.initial_surface()
    assert surface.kind == kind
    rng = np.random.default_rng(4)
    surface.heights = rng.uniform(-0.5, 0.5, surface.heights.shape)
    report = caustic.export(surface, scene, step=tmp_path / "p.step", stl=tmp_path / "p.stl",
                            solid=True, thickness=4)
    assert report["surface"]["kind"] == kind
    assert report["brep"]["valid"] and report["brep"]["solids"] == 1
    assert report["mesh"]["euler_characteristic"] == 2
    assert report["brep"]["volume_mm3"] == pytest.approx(report["part"]["volume_mm3"], rel=1e-9)
    assert ("creases" if kind == "mesh" else "facet_steps") in report["checks"]
    assert report["min_concave_radius_mm"] is None
    # Knots and poles are a B-spline's: refused, not made up from the vertex heights.
    with pytest.raises(caustic.InputError):
        caustic.bspline_poles(surface)
    with pytest.raises(caustic.InputError) as e:
        surface.knots_x
    assert e.value.pointer == "knots_x"
    # A shell (the offset of a faceted face) is not built: refused, naming the keyword.
    with pytest.raises(caustic.InputError) as e:
        caustic.export(surface, scene, step=tmp_path / "q.step", back="shell")
    assert e.value.pointer == "back"
    assert not (tmp_path / "q.step").exists()
