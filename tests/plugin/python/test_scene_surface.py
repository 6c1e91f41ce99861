"""Scenes, surfaces and errors: the layout conventions and the error channel."""
import json

import numpy as np
import pytest

import caustic
from conftest import SOURCE_DIR, water_scene_dict


def linear_surface(nx=7, ny=5):
    """A surface whose control heights sample f(x, y) = 0.3 x - 0.7 y + 2 at the control
    points: the cubic B-spline reproduces a linear function exactly."""
    aperture = (-20.0, 20.0, 0.0, 10.0)
    s = caustic.Surface(aperture, np.zeros((ny, nx)))
    x, y = np.meshgrid(s.control_x, s.control_y)  # (ny, nx), [j, i]
    s.heights = 0.3 * x - 0.7 * y + 2
    return s


def test_heights_are_indexed_j_i_and_reproduce_a_linear_function():
    s = linear_surface()
    assert s.heights.shape == (5, 7) and (s.nx, s.ny) == (7, 5)
    x = np.linspace(-20, 20, 13)[:, None]
    y = np.linspace(0, 10, 11)[None, :]
    # A transposed layout would give a different (wrong) surface: the test would fail.
    np.testing.assert_allclose(s.evaluate(x, y), 0.3 * x - 0.7 * y + 2, atol=1e-12)
    assert s.gradient(3.0, 4.0) == pytest.approx((0.3, -0.7), abs=1e-12)


def test_knots_are_uniform_unclamped_with_the_controls_at_their_greville_points():
    s = linear_surface()
    kx, ky = s.knots_x, s.knots_y
    assert len(kx) == s.nx + 4 and len(ky) == s.ny + 4
    assert kx[3] == pytest.approx(-20) and kx[s.nx] == pytest.approx(20)
    assert ky[3] == pytest.approx(0) and ky[s.ny] == pytest.approx(10)
    np.testing.assert_allclose(np.diff(kx), s.pitch[0])
    greville = (kx[1:-3] + kx[2:-2] + kx[3:-1]) / 3
    np.testing.assert_allclose(greville, s.control_x, atol=1e-12)


def test_bspline_poles_run_x_first():
    s = linear_surface()
    poles, kx, ky = caustic.bspline_poles(s)
    assert poles.shape == (7, 5, 3)
    np.testing.assert_array_equal(poles[:, 0, 0], s.control_x)
    np.testing.assert_array_equal(poles[0, :, 1], s.control_y)
    np.testing.assert_array_equal(poles[:, :, 2], s.heights.T)
    np.testing.assert_array_equal(kx, s.knots_x)


def test_surface_files_round_trip_bit_for_bit(tmp_path):
    s = caustic.load_surface(SOURCE_DIR / "samples/water/ripple_surface.json")
    h = s.heights + np.random.default_rng(1).normal(0, 1e-3, s.heights.shape)
    s.heights = h
    s.save(tmp_path / "s.json")
    back = caustic.load_surface(tmp_path / "s.json")
    np.testing.assert_array_equal(back.heights, h)
    assert back.aperture == s.aperture


def test_scene_properties_follow_the_file(tmp_path):
    d = water_scene_dict()
    scene = caustic.parse_scene(d, tmp_path / "scene.json")
    assert scene.aperture == (-50, 50, -50, 50)
    assert scene.control_points == (12, 12)
    assert scene.receiver["resolution"] == (32, 32)
    assert scene.receiver["pixel_area_mm2"] == pytest.approx((150 / 32) ** 2)
    assert scene.material == "refractive" and not scene.has_target
    assert scene.to_dict() == d
    assert np.all(scene.initial_surface().heights == 0)


def test_bad_input_raises_input_error_naming_file_and_key(tmp_path):
    d = water_scene_dict()
    d["material"]["ior"] = -1
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    with pytest.raises(caustic.InputError) as e:
        caustic.load_scene(path)
    assert e.value.file == str(path)
    assert e.value.pointer == "/material/ior"
    assert "got -1" in e.value.expected
    assert str(e.value) == f"{path}: /material/ior: {e.value.expected}"
    assert isinstance(e.value, ValueError)

    with pytest.raises(caustic.InputError) as e:
        caustic.load_surface(tmp_path / "missing.json")
    assert e.value.file == str(tmp_path / "missing.json")


def test_bad_arrays_are_input_errors_not_crashes():
    s = linear_surface()
    with pytest.raises(caustic.InputError, match="heights"):
        s.heights = np.zeros((7, 5))  # transposed
    with pytest.raises(caustic.InputError):
        s.heights = np.full((5, 7), np.nan)
    with pytest.raises(caustic.InputError):
        caustic.Surface((-1, 1, -1, 1), np.zeros((3, 3)))  # fewer than 4 x 4
    with pytest.raises(caustic.InputError):
        caustic.Surface((1, -1, -1, 1), np.zeros((4, 4)))  # empty aperture
    scene = caustic.parse_scene(water_scene_dict())
    with pytest.raises(caustic.InputError, match="aperture|control"):
        caustic.render(scene, s)  # another grid


def kind_scene(surface, tmp_path):
    """The bundled water scene with its surface replaced by `surface` (a scene surface dict)."""
    d = water_scene_dict()
    d["surface"] = surface
    return caustic.parse_scene(d, tmp_path / "scene.json")


def test_mesh_and_facet_surfaces_keep_their_kind_and_parameters(tmp_path):
    ap = {"x": [-20, 20], "y": [-20, 20]}
    mesh = kind_scene({"type": "mesh", "aperture": ap, "vertices": [7, 5], "shading": "smooth",
                       "init": {"type": "plane", "z": 1.5}}, tmp_path)
    facets = kind_scene({"type": "facets", "aperture": ap, "facets": [4, 3],
                         "init": {"type": "plane", "z": 0}}, tmp_path)
    m = caustic.render(mesh)  # the scene's initial surface
    assert m.shape == (32, 32) and m.sum() > 0
    s = caustic.load_surface(_saved(mesh, tmp_path, "mesh.json"))
    assert (s.kind, s.shading, s.heights.shape) == ("mesh", "smooth", (5, 7))
    np.testing.assert_allclose(s.heights, 1.5)
    f = caustic.load_surface(_saved(facets, tmp_path, "facets.json"))
    assert f.kind == "facets" and f.heights.shape == (3, 3, 4)  # heights, rises x, rises y
    p = f.heights
    p[1] = 0.25  # every facet rises 0.25 mm across its width
    f.heights = p
    np.testing.assert_allclose(f.gradient(1.0, 2.0), (0.25 / 10.0, 0.0), atol=1e-12)
    with pytest.raises(caustic.InputError, match="heights"):
        f.heights = np.zeros((3, 4))  # a facet grid's parameters are three blocks
    with pytest.raises(caustic.InputError, match="B-spline"):
        caustic.bspline_poles(f)
    assert "facets" in repr(f) and "vertices" in repr(s)


def _saved(scene, tmp_path, name):
    """The scene's initial surface, written by Surface.save."""
    path = tmp_path / name
    scene.initial_surface().save(path)
    return path


def test_a_facet_grids_rises_survive_an_assignment_of_its_heights(tmp_path):
    # A facet grid holds 3 nx*ny parameters (heights, then rises along x and y), as a
    # (3, ny, nx) array: changing the heights block leaves the rises as they were.
    path = tmp_path / "facets.json"
    n = 6 * 5
    path.write_text(json.dumps({"type": "facets", "aperture": {"x": [-15, 15], "y": [-10, 15]},
                                "facets": [6, 5], "heights": list(range(n)),
                                "rise_x": [0.5] * n, "rise_y": [-0.25] * n}))
    s = caustic.load_surface(path)
    p = s.heights
    assert p.shape == (3, 5, 6)
    np.testing.assert_array_equal(p[0].ravel(), np.arange(n))
    p[0] += 1
    s.heights = p
    s.save(tmp_path / "again.json")
    again = json.loads((tmp_path / "again.json").read_text())
    assert again["heights"] == list(range(1, n + 1))
    assert again["rise_x"] == [0.5] * n and again["rise_y"] == [-0.25] * n
