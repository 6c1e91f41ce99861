"""render(): the image layout, flux conservation, and the GIL released while it runs."""
import threading
import time

import numpy as np
import pytest

import caustic
from conftest import SOURCE_DIR, collimated_scene

MIRROR = {"type": "reflective", "reflectance": 0.9}
GLASS = {"type": "refractive", "ior": 1.5}


def test_row_0_is_the_plus_y_edge_and_columns_run_from_minus_x():
    # Collimated light through a flat refractor at normal incidence goes straight on: the
    # caustic is the aperture's footprint, here x in [10, 30], y in [20, 40] (receiver
    # [-50, 50]^2 at 2 mm per pixel): rows 5..14 from the top, columns 30..39.
    scene = collimated_scene(GLASS, (10, 30, 20, 40), receiver_z=-100)
    img = caustic.render(scene)
    assert img.shape == (50, 50) and img.dtype == np.float64
    lit = img > 0.5 * img.max()
    rows, cols = np.nonzero(lit)
    assert (rows.min(), rows.max()) == (5, 14)
    assert (cols.min(), cols.max()) == (30, 39)


def test_a_flat_mirror_returns_reflectance_times_the_incident_flux():
    e = 0.01  # W/mm^2
    scene = collimated_scene(MIRROR, (-20, 20, -10, 10), receiver_z=100, irradiance=e)
    img = caustic.render(scene)
    flux = img.sum() * scene.receiver["pixel_area_mm2"]
    assert flux == pytest.approx(0.9 * e * 40 * 20, rel=1e-6)


def test_render_overrides_and_determinism():
    scene = caustic.load_scene(SOURCE_DIR / "samples/water/scene.json")
    surface = caustic.load_surface(SOURCE_DIR / "samples/water/ripple_surface.json")
    a = caustic.render(scene, surface, samples=32, threads=1)
    b = caustic.render(scene, surface, samples=32, threads=2)
    c = caustic.render(scene, surface, samples=64)
    np.testing.assert_array_equal(a, b)  # bit-identical for any thread count
    assert not np.array_equal(a, c)
    with pytest.raises(caustic.InputError) as e:
        caustic.render(scene, surface, splat="gaussian")
    assert e.value.pointer == "splat"


def ticks_during(call):
    """Runs call() in a thread; returns how often the main thread ran Python code while the
    call was inside the engine (from 10 ms after it started to 10 ms before it ended), and
    the call's duration. With the GIL held by the call, the main thread could not run."""
    span = {}

    def worker():
        span["start"] = time.perf_counter()
        call()
        span["end"] = time.perf_counter()

    stamps = []
    t = threading.Thread(target=worker)
    t.start()
    while t.is_alive():
        stamps.append(time.perf_counter())
    t.join()
    start, end = span["start"] + 0.01, span["end"] - 0.01
    return sum(1 for s in stamps if start < s < end), span["end"] - span["start"]


def test_render_releases_the_gil():
    scene = caustic.load_scene(SOURCE_DIR / "samples/water/scene.json")
    surface = caustic.load_surface(SOURCE_DIR / "samples/water/ripple_surface.json")
    samples = 4096
    while True:
        ticks, seconds = ticks_during(lambda: caustic.render(scene, surface, samples=samples))
        if seconds > 0.1 or samples >= 1 << 20:
            break
        samples *= 4
    assert seconds > 0.1
    assert ticks > 100, f"the main thread ran {ticks} times in {seconds:.3f} s"


def test_backends_are_named_and_checked():
    b = caustic.backends()
    assert set(b) == {"cuda_built", "cuda_usable", "device"}
    scene = collimated_scene(MIRROR, (-20, 20, -10, 10), receiver_z=100)
    np.testing.assert_array_equal(caustic.render(scene, backend="cpu"),
                                  caustic.render(scene, backend="cpu", threads=1))
    with pytest.raises(caustic.InputError) as e:
        caustic.render(scene, backend="gpu")
    assert e.value.pointer == "backend"
    if not b["cuda_usable"]:
        with pytest.raises(caustic.InputError):
            caustic.render(scene, backend="cuda")
