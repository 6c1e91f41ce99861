#!/usr/bin/env python3
"""Writes the E C C V letters of the paper (Finckh et al. 2010, Fig. 1 and 4): one scene per
letter, each a 120 x 120 mm mirror of 64 x 64 control points from the paraboloid whose focus
(50 mm) holds a small point light, casting its letter on a wall 1.5 m away. The receiver is
the parabolic start's light spot (the collimated beam, 2% margin), 128 x 128 pixels; the
targets are white letters on black (DejaVu Sans Bold), 16-bit linear PNGs. The second C is
smaller and off centre, as the paper's two Cs differ.

    python3 make_scenes.py [OUT_DIR]      (default: this script's folder)

No scene names an optimizer: `caustic design` designs each with its defaults.
"""
import json
import os
import sys

import numpy as np
from PIL import Image, ImageDraw, ImageFont

FONT = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf"
RES = 128
HALF_MM = 60.0    # aperture half width
FOCAL_MM = 50.0   # paraboloid focal length; the light sits at its focus
WALL_MM = 1500.0  # the receiver plane z
# name: (letter, glyph height as a share of the image, centre offset in pixels (right, down))
LETTERS = {
    "e": ("E", 0.55, (0, 0)),
    "c1": ("C", 0.55, (0, 0)),
    "c2": ("C", 0.40, (14, -12)),
    "v": ("V", 0.55, (0, 0)),
}


def target(letter, size, offset):
    grey = Image.new("L", (RES, RES), 0)
    font = ImageFont.truetype(FONT, int(size * RES))
    ImageDraw.Draw(grey).text((RES / 2 + offset[0], RES / 2 + offset[1]), letter, fill=255,
                              font=font, anchor="mm")
    a = np.asarray(grey, dtype=np.float64) / 255.0
    return Image.fromarray(np.round(a * 65535).astype(np.uint16))


def scene(name, letter):
    # The light at the focus: the start reflects a collimated beam, the aperture's square on
    # the wall; the receiver is that square with a 2% margin.
    half = round(HALF_MM * 1.02, 3)
    return {
        "version": 1, "units": "mm",
        "name": "ECCV letter " + letter + " (" + name + ")",
        "description": "A parabolic reflector with a small point light at its focus casting the "
                       "letter " + letter + " on a wall 1.5 m away (Finckh et al. 2010, Fig. 1).",
        "light": {"type": "point", "position": [0, 0, FOCAL_MM], "intensity": 1000},
        "surface": {"type": "bspline", "aperture": {"x": [-HALF_MM, HALF_MM],
                                                    "y": [-HALF_MM, HALF_MM]},
                    "control_points": [64, 64],
                    "init": {"type": "paraboloid", "vertex_z": 0, "focal_length": FOCAL_MM}},
        "material": {"type": "reflective", "reflectance": 1.0},
        "receiver": {"z": WALL_MM, "x": [-half, half], "y": [-half, half],
                     "resolution": [RES, RES]},
        "target": {"image": "target_" + name + ".png"},
        "render": {"samples_per_patch": 256, "splat": "bilinear"},
    }


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    for name, (letter, size, offset) in LETTERS.items():
        target(letter, size, offset).save(os.path.join(out, "target_" + name + ".png"))
        with open(os.path.join(out, "scene_" + name + ".json"), "w") as f:
            json.dump(scene(name, letter), f, indent=2)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
