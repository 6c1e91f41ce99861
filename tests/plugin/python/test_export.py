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
