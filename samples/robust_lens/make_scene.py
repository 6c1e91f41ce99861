#!/usr/bin/env python3
"""Writes the robust lens sample: a small glass lens whose upper face is designed to cast a
letter R on a screen below it, with a tolerance section for a machine of +-0.01 mm, for
comparing a nominal design with a robust one (docs/tolerance.md, "Robust design").

The lens: 40 x 40 mm of glass (index 1.5) 5 mm thick, 24 x 24 control points from a flat start
at z = 0, its bottom face the plane z = -5 ("slab", docs/scene-format.md). The light: a point
300 mm above the lens's centre. The screen: the plane z = -400, covering the flat start's light
spot with a 4% margin, 96 x 96 pixels. The target: a white R on black (DejaVu Sans Bold),
blurred by 1 pixel, a 16-bit linear PNG.

    python3 make_scene.py [OUT_DIR]      (default: this script's folder)
"""
import json
import os
import sys

import numpy as np
from PIL import Image, ImageDraw, ImageFont

FONT = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf"
RES = 96
HALF_MM = 20.0        # the lens's half width
THICKNESS_MM = 5.0    # the glass, from the flat start down to its bottom face
LIGHT_MM = 300.0      # the light above the lens
SCREEN_MM = -400.0    # the screen below the lens
IOR = 1.5


def spot_half_mm():
    """Half the flat start's light spot on the screen: a ray from the light through the lens's
    edge runs at theta to the vertical outside the glass and at theta' inside it."""
    t = np.arctan(HALF_MM / LIGHT_MM)
    t_in = np.arcsin(np.sin(t) / IOR)
    return HALF_MM + THICKNESS_MM * np.tan(t_in) + (-SCREEN_MM - THICKNESS_MM) * np.tan(t)


def target():
    grey = Image.new("L", (RES, RES), 0)
    font = ImageFont.truetype(FONT, int(RES * 0.8))
    ImageDraw.Draw(grey).text((RES / 2, RES / 2), "R", fill=255, font=font, anchor="mm")
    a = np.asarray(grey, dtype=np.float64) / 255.0
    return Image.fromarray(np.round(a * 65535).astype(np.uint16))


def scene():
    half = round(spot_half_mm() * 1.04, 1)
    return {
        "version": 1, "units": "mm",
        "name": "robust lens, letter R",
        "description": "A glass lens 40 x 40 mm, 5 mm thick, its upper face designed (24 x 24 "
                       "control points) and its underside flat, lit by a point light 300 mm "
                       "above, casting a letter R on a screen 400 mm below; milled to +-0.01 mm.",
        "light": {"type": "point", "position": [0, 0, LIGHT_MM], "intensity": 1000},
        "surface": {"type": "bspline",
                    "aperture": {"x": [-HALF_MM, HALF_MM], "y": [-HALF_MM, HALF_MM]},
                    "control_points": [24, 24],
                    "init": {"type": "plane", "z": 0}},
        "material": {"type": "refractive", "ior": IOR, "slab": {"bottom_z": -THICKNESS_MM}},
        "receiver": {"z": SCREEN_MM, "x": [-half, half], "y": [-half, half],
                     "resolution": [RES, RES]},
        "target": {"image": "target.png", "blur_sigma": 1.0},
        "render": {"samples_per_patch": 256, "splat": "bilinear"},
        "tolerance": {"precision_mm": 0.01, "model": "uniform", "trials": 200,
                      "spec": "relrms<=0.1"},
    }


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    os.makedirs(out, exist_ok=True)
    target().save(os.path.join(out, "target.png"))
    with open(os.path.join(out, "scene.json"), "w") as f:
        json.dump(scene(), f, indent=2)
        f.write("\n")


if __name__ == "__main__":
    main()
