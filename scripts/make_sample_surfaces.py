#!/usr/bin/env python3
"""Writes the bundled sample surfaces (surface files, docs/scene-format.md).

samples/water/ripple_surface.json: a 12 x 12 control-point water surface over 100 x 100 mm,
a sum of three plane waves of 0.6 to 1.2 mm amplitude, sampled at the control points' Greville
positions. Deterministic: the same file every run.

samples/water/ripple64_surface.json: the same waves on 64 x 64 control points (the size CAD
export is timed at, docs/cad-export.md).

samples/reflector/surface.json: a 12 x 12 control-point mirror over 80 x 80 mm, the paraboloid
z = r^2 / (4 * 60 mm) (reproduced exactly by the spline's quasi-interpolant) plus a 0.3 mm
ripple.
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


def reflector(n=12, a=40.0, focal=60.0, ripple_mm=0.3):
    h = 2 * a / (n - 3)

    def f(x, y):
        return (x * x + y * y) / (4 * focal) + ripple_mm * math.sin(x / 9.0) * math.cos(y / 13.0)

    # Quasi-interpolant c_i = (-f_{i-1} + 8 f_i - f_{i+1}) / 6 per axis at the Greville points
    # (exact for the paraboloid; core/include/caustic/bspline.h, fitFunction).
    w = (-1.0 / 6, 8.0 / 6, -1.0 / 6)
    heights = []
    for j in range(n):
        y = -a + (j - 1) * h
        for i in range(n):
            x = -a + (i - 1) * h
            c = sum(w[p + 1] * w[q + 1] * f(x + p * h, y + q * h) for p in (-1, 0, 1) for q in (-1, 0, 1))
            heights.append(round(c, 9))
    return {"type": "bspline", "version": 1, "units": "mm",
            "aperture": {"x": [-a, a], "y": [-a, a]},
            "control_points": [n, n], "heights": heights}


def write(surface, *parts):
    path = os.path.join(ROOT, "samples", *parts)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(surface, f, indent=1)
        f.write("\n")
    print("wrote", path)


def main():
    write(ripple(), "water", "ripple_surface.json")
    write(ripple(64, 64), "water", "ripple64_surface.json")
    write(reflector(), "reflector", "surface.json")


if __name__ == "__main__":
    main()
