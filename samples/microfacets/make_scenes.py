#!/usr/bin/env python3
"""Writes the micro-facet scenes (Finckh et al. 2010, Fig. 5): an almost planar 20 x 20 mm
mirror under light straight down reflecting a target distribution of directions, seen on a
receiver 400 mm above it (240 x 240 mm, 64 x 64 pixels: about 0.5 degrees of reflected
direction per pixel, the mirror itself a 5 px spot). Two surfaces on the same target:
disconnected facets (32 x 32 quads, each its own height and tilt) and a connected, flat-shaded
triangle mesh (33 x 33 vertices, the same pitch). The target is a smiley (a ring, two eyes and
a smile), 16-bit linear, with the minimal Gauss blur the paper added ("a well-defined gradient
to the error function"): 1 px.

    python3 make_scenes.py [OUT_DIR]      (default: this script's folder)

No scene names an optimizer: `caustic design` designs each with its defaults.
"""
import json
import os
import sys

import numpy as np
from PIL import Image, ImageDraw

RES = 64
HALF_MM = 10.0      # mirror half width
RECEIVER_MM = 400.0  # the receiver plane z
RECEIVER_HALF_MM = 120.0


def target():
    s = 8  # drawn 8x larger, then averaged down: soft, antialiased edges
    n = RES * s
    img = Image.new("L", (n, n), 0)
    d = ImageDraw.Draw(img)
    c = n / 2

    def box(cx, cy, r):
        return [cx - r, cy - r, cx + r, cy + r]

    d.ellipse(box(c, c, 0.40 * n), outline=255, width=int(0.06 * n))
    d.ellipse(box(c - 0.14 * n, c - 0.10 * n, 0.055 * n), fill=255)
    d.ellipse(box(c + 0.14 * n, c - 0.10 * n, 0.055 * n), fill=255)
    d.arc(box(c, c + 0.02 * n, 0.22 * n), 25, 155, fill=255, width=int(0.05 * n))
    a = np.asarray(img, dtype=np.float64).reshape(RES, s, RES, s).mean(axis=(1, 3)) / 255.0
    return Image.fromarray(np.round(a * 65535).astype(np.uint16))


def scene(kind):
    surface = {"type": kind, "aperture": {"x": [-HALF_MM, HALF_MM], "y": [-HALF_MM, HALF_MM]},
               "init": {"type": "plane", "z": 0}}
    if kind == "facets":
        surface["facets"] = [32, 32]
    else:
        surface["vertices"] = [33, 33]
        surface["shading"] = "flat"
    return {
        "version": 1, "units": "mm",
        "name": "micro-facet distribution (" + kind + ")",
        "description": "An almost planar mirror under light straight down reflecting a smiley "
                       "distribution of directions (Finckh et al. 2010, Fig. 5), as " +
                       ("disconnected facets." if kind == "facets" else
                        "a connected flat-shaded triangle mesh."),
        "light": {"type": "directional", "direction": [0, 0, -1], "irradiance": 0.01},
        "surface": surface,
        "material": {"type": "reflective", "reflectance": 1.0},
        "receiver": {"z": RECEIVER_MM, "x": [-RECEIVER_HALF_MM, RECEIVER_HALF_MM],
                     "y": [-RECEIVER_HALF_MM, RECEIVER_HALF_MM], "resolution": [RES, RES]},
        "target": {"image": "target.png", "blur_sigma": 1.0},
        "render": {"samples_per_patch": 256, "splat": "bilinear"},
    }


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    os.makedirs(out, exist_ok=True)
    target().save(os.path.join(out, "target.png"))
    for kind in ("facets", "mesh"):
        with open(os.path.join(out, "scene_" + kind + ".json"), "w") as f:
            json.dump(scene(kind), f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    main()
