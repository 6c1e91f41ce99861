#!/usr/bin/env python3
"""Writes the glass table sample (Finckh et al. 2010, Fig. 1 right): a glass table top whose
upper face is the designed surface and whose underside is flat, lit by a small point light
1 m above it, casting the letters E C C V on the floor.

The top: 120 x 120 mm of glass (index 1.5) 15 mm thick, 64 x 64 control points from a flat
start at z = 0, its bottom face the plane z = -15 ("slab", docs/scene-format.md). The light:
a point 1000 mm above the top's centre. The floor: the plane z = -700, covering the flat
start's light spot (the aperture seen from the light, 1.69 times its size on the floor) with a
4% margin, 128 x 128 pixels. The target: white letters on black (DejaVu Sans Bold) in one row
across the floor, a 16-bit linear PNG.

    python3 make_scene.py [OUT_DIR]      (default: this script's folder)

No scene key names an optimizer: `caustic design` designs it with its defaults.
"""
import json
import os
import sys

import numpy as np
from PIL import Image, ImageDraw, ImageFont

FONT = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf"
RES = 128
HALF_MM = 60.0         # the top's half width
THICKNESS_MM = 15.0    # the glass, from the top's flat start down to its bottom face
LIGHT_MM = 1000.0      # the light above the top
FLOOR_MM = -700.0      # the floor below the top
TEXT = "ECCV"
TEXT_WIDTH = 0.92      # the row of letters across this share of the image


def spot_half_mm():
    """Half the flat start's light spot on the floor: a ray from the light through the top's
    edge runs at theta to the vertical outside the glass and at theta' inside it."""
    t = np.arctan(HALF_MM / LIGHT_MM)
    t_in = np.arcsin(np.sin(t) / 1.5)
    return HALF_MM + THICKNESS_MM * np.tan(t_in) + (-FLOOR_MM - THICKNESS_MM) * np.tan(t)


def target():
    # The largest font whose row of letters fits TEXT_WIDTH of the image, centred.
    size = RES
    while True:
        font = ImageFont.truetype(FONT, size)
        x0, _, x1, _ = font.getbbox(TEXT)
        if x1 - x0 <= TEXT_WIDTH * RES:
            break
        size -= 1
    grey = Image.new("L", (RES, RES), 0)
    ImageDraw.Draw(grey).text((RES / 2, RES / 2), TEXT, fill=255, font=font, anchor="mm")
    a = np.asarray(grey, dtype=np.float64) / 255.0
    return Image.fromarray(np.round(a * 65535).astype(np.uint16))


def scene():
    half = round(spot_half_mm() * 1.04, 1)
    return {
        "version": 1, "units": "mm",
        "name": "glass table, E C C V",
        "description": "A glass table top 15 mm thick, its upper face designed and its underside "
                       "flat, lit by a point light 1 m above, casting the letters ECCV on the "
                       "floor 0.7 m below (Finckh et al. 2010, Fig. 1 right).",
        "light": {"type": "point", "position": [0, 0, LIGHT_MM], "intensity": 1000},
        "surface": {"type": "bspline", "aperture": {"x": [-HALF_MM, HALF_MM],
                                                    "y": [-HALF_MM, HALF_MM]},
                    "control_points": [64, 64], "init": {"type": "plane", "z": 0}},
        "material": {"type": "refractive", "ior": 1.5, "slab": {"bottom_z": -THICKNESS_MM}},
        "receiver": {"z": FLOOR_MM, "x": [-half, half], "y": [-half, half],
                     "resolution": [RES, RES]},
        "target": {"image": "target.png"},
        "render": {"samples_per_patch": 256, "splat": "bilinear"},
    }


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    target().save(os.path.join(out, "target.png"))
    with open(os.path.join(out, "scene.json"), "w") as f:
        json.dump(scene(), f, indent=2)
        f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
