#!/usr/bin/env python3
"""Writes the bundled sample surfaces (surface files, docs/scene-format.md).

samples/water/ripple_surface.json: a 12 x 12 control-point water surface over 100 x 100 mm,
a sum of three plane waves of 0.6 to 1.2 mm amplitude, sampled at the control points' Greville
positions. Deterministic: the same file every run.
"""
import json
import math
import os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def ripple(nx=12, ny=12, x0=-50.0, x1=50.0, y0=-50.0, y1=50.0):
    hx, hy = (x1 - x0) / (nx - 3), (y1 - y0) / (ny - 3)
    waves = [(1.2, 0.090, 0.030, 0.3), (0.8, -0.050, 0.110, 1.1), (0.6, 0.130, -0.070, 2.0)]
    heights = []
    for j in range(ny):
        y = y0 + (j - 1) * hy
        for i in range(nx):
            x = x0 + (i - 1) * hx
            heights.append(round(sum(a * math.sin(kx * x + ky * y + p) for a, kx, ky, p in waves), 6))
    return {"type": "bspline", "version": 1, "units": "mm",
            "aperture": {"x": [x0, x1], "y": [y0, y1]},
            "control_points": [nx, ny], "heights": heights}


def main():
    path = os.path.join(ROOT, "samples", "water", "ripple_surface.json")
    with open(path, "w") as f:
        json.dump(ripple(), f, indent=1)
        f.write("\n")
    print("wrote", path)


if __name__ == "__main__":
    main()
