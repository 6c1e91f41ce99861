"""Shared scenes for the Python module's tests: small, so that each test takes seconds."""
import json
import os
import pathlib

import pytest

import caustic

SOURCE_DIR = pathlib.Path(os.environ.get("CAUSTIC_SOURCE_DIR",
                                         pathlib.Path(__file__).resolve().parents[3]))


def water_scene_dict():
    with open(SOURCE_DIR / "samples/water/scene.json") as f:
        d = json.load(f)
    d["render"] = {"samples_per_patch": 64, "splat": "bilinear"}
    d["receiver"]["resolution"] = [32, 32]
    return d


@pytest.fixture
def design_scene(tmp_path):
    """A small refractor whose target is the caustic of the bundled ripple surface."""
    d = water_scene_dict()
    truth = caustic.load_surface(SOURCE_DIR / "samples/water/ripple_surface.json")
    target = caustic.render(caustic.parse_scene(d, tmp_path / "truth.json"), truth, samples=512)
    caustic.write_exr(tmp_path / "target.exr", target)
    d["target"] = {"image": "target.exr"}
    d["optimizer"] = {"method": "spsa", "iterations": 40, "seed": 3}
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(d, indent=1))
    return caustic.load_scene(path)


def collimated_scene(material, aperture, receiver_z, irradiance=0.01):
    """Light straight down (-z) onto a flat surface at z = 0 over `aperture` (x0, x1, y0, y1);
    a 100 x 100 mm receiver of 50 x 50 pixels at receiver_z."""
    x0, x1, y0, y1 = aperture
    return caustic.parse_scene({
        "version": 1,
        "light": {"type": "directional", "direction": [0, 0, -1], "irradiance": irradiance},
        "surface": {"type": "bspline", "aperture": {"x": [x0, x1], "y": [y0, y1]},
                    "control_points": [6, 6], "init": {"type": "plane", "z": 0}},
        "material": material,
        "receiver": {"z": receiver_z, "x": [-50, 50], "y": [-50, 50], "resolution": [50, 50]},
        "render": {"samples_per_patch": 256},
    })
