"""read_image() and write_png(): target files decoded as the scene format says (8-bit sRGB,
16-bit and float linear, an override), PNGs that read back as what was written, and the
samples' targets asking for the patterns they were made for."""
import importlib.util
import json

import numpy as np
import pytest
from PIL import Image

import caustic
from conftest import SOURCE_DIR


def srgb_to_linear(e):
    e = np.asarray(e, dtype=float)
    return np.where(e <= 0.04045, e / 12.92, ((e + 0.055) / 1.055) ** 2.4)


# The largest error of 8-bit sRGB rounding, in linear light: half a code just below white.
WORST_8_BIT = 1 - float(srgb_to_linear(254.5 / 255))


def test_8_bit_is_decoded_from_srgb_and_16_bit_is_linear(tmp_path):
    codes = np.arange(256, dtype=np.uint8).reshape(16, 16)
    Image.fromarray(codes, mode="L").save(tmp_path / "ramp8.png")
    np.testing.assert_allclose(caustic.read_image(tmp_path / "ramp8.png"),
                               srgb_to_linear(codes / 255.0), atol=1e-6)
    wide = (codes.astype(np.uint16) * 257)
    Image.fromarray(wide, mode="I;16").save(tmp_path / "ramp16.png")
    np.testing.assert_allclose(caustic.read_image(tmp_path / "ramp16.png"), codes / 255.0,
                               atol=1e-6)
    # The override: the 8-bit codes as linear values, the 16-bit ones as sRGB.
    np.testing.assert_allclose(caustic.read_image(tmp_path / "ramp8.png", encoding="linear"),
                               codes / 255.0, atol=1e-6)
    np.testing.assert_allclose(caustic.read_image(tmp_path / "ramp16.png", encoding="srgb"),
                               srgb_to_linear(codes / 255.0), atol=1e-6)
    with pytest.raises(caustic.InputError, match="encoding"):
        caustic.read_image(tmp_path / "ramp8.png", encoding="gamma22")


def test_write_png_reads_back_as_the_array_over_its_white(tmp_path):
    y, x = np.mgrid[0:64, 0:64]
    img = 0.02 * (0.2 + np.sin(x / 7.0) ** 2 * np.cos(y / 11.0) ** 2)  # W/mm^2, not [0, 1]
    white = caustic.write_png(tmp_path / "c.png", img, white=img.max())
    assert white == img.max()
    back = caustic.read_image(tmp_path / "c.png")
    assert np.abs(back - img / white).max() <= WORST_8_BIT + 1e-6
    # Taken as codes (the sRGB curve not undone) it is off by the gamma.
    assert np.abs(caustic.read_image(tmp_path / "c.png", encoding="linear")
                  - img / white).max() > 0.2


def test_the_design_folder_records_the_target_encoding(design_scene, tmp_path):
    r = caustic.design(design_scene, tmp_path / "out", optimizer={"iterations": 3})
    target = r.summary["target"]
    assert (target["encoding"], target["encoding_from"], target["sample_format"]) == (
        "linear", "sample format", "32-bit float")
    white = r.summary["png_white_w_per_mm2"]
    assert white == pytest.approx(max(r.caustic.max(), r.target.max()), rel=1e-6)
    for name, exr in (("caustic", r.caustic), ("target", r.target)):
        back = caustic.read_image(tmp_path / "out" / (name + ".png"))
        assert np.abs(back - exr / white).max() <= WORST_8_BIT + 1e-6, name


def _make_target_module():
    spec = importlib.util.spec_from_file_location(
        "make_target", SOURCE_DIR / "samples/freecad/make_target.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_the_samples_targets_ask_for_the_patterns_they_mean():
    # The workbench sample's ring: its generator's linear pattern, stored sRGB-encoded.
    ring = caustic.read_image(SOURCE_DIR / "samples/freecad/ring.png")
    want = _make_target_module().ring_pattern()
    assert ring.shape == want.shape
    assert np.abs(ring - want).max() <= WORST_8_BIT + 1e-6
    # The E: black and white only, the same under either encoding.
    e = caustic.read_image(SOURCE_DIR / "samples/e_reflector/letter_e.png")
    assert set(np.unique(np.round(e, 6))) == {0.0, 1.0}
    np.testing.assert_array_equal(
        e, caustic.read_image(SOURCE_DIR / "samples/e_reflector/letter_e.png", encoding="linear"))
    # The reconstruction targets are float EXRs of irradiance: linear, as stored.
    for case in ("smooth", "rough", "very_rough"):
        scene = json.loads((SOURCE_DIR / "samples/reconstruction" / (case + ".json")).read_text())
        assert scene["target"]["image"].endswith(".exr")
        path = SOURCE_DIR / "samples/reconstruction" / scene["target"]["image"]
        np.testing.assert_array_equal(caustic.read_image(path),
                                      caustic.read_image(path, encoding="linear"))
