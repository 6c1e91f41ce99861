#!/usr/bin/env python3
"""Writes ring.png beside this script: a bright ring around a spot on a dim ground, 64 x 64,
the target of the FreeCAD workbench's sample session (tests/plugin/freecad/gui_session.py).

The pattern is linear light (the ground asks for 13% of the peak irradiance); the file is an
8-bit grey PNG, so it stores the pattern sRGB-encoded, which is how caustic reads 8-bit images
(docs/scene-format.md, "Encoding") and how a screen shows them.

    python3 make_target.py [OUT.png]
"""
import os
import sys

import numpy as np
from PIL import Image


def ring_pattern(n=64):
    """The wanted irradiance, relative to its peak: (n, n) floats in (0, 1], row 0 at the top."""
    y, x = np.mgrid[0:n, 0:n]
    r = np.hypot(x - (n - 1) / 2, y - (n - 1) / 2) / (n / 2)
    img = 0.15 + np.exp(-((r - 0.6) / 0.12) ** 2) + 0.8 * np.exp(-(r / 0.18) ** 2)
    return img / img.max()


def srgb_codes(linear):
    """8-bit sRGB codes (IEC 61966-2-1) of linear values in [0, 1]."""
    v = np.clip(linear, 0.0, 1.0)
    e = np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1 / 2.4) - 0.055)
    return np.rint(255 * e).astype(np.uint8)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "ring.png")
    Image.fromarray(srgb_codes(ring_pattern()), mode="L").save(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
