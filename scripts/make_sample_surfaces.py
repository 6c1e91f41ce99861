#!/usr/bin/env python3
"""Writes the bundled sample surfaces (surface files, docs/scene-format.md).

samples/water/ripple_surface.json: a 12 x 12 control-point water surface over 100 x 100 mm,
a sum of three plane waves of 0.6 to 1.2 mm amplitude, sampled at the control points' Greville
positions. samples/water/ripple64_surface.json: the same waves on 64 x 64 control points (the
size CAD export is timed at, docs/cad-export.md).

samples/reflector/surface.json: a 12 x 12 control-point mirror over 80 x 80 mm, the paraboloid
z = r^2 / (4 * 60 mm) (reproduced exactly by the spline's quasi-interpolant) plus a 0.3 mm
ripple.

samples/reconstruction/{smooth,rough,very_rough}_truth.json: the ground-truth water surfaces
of the reconstruction benchmark (docs/reconstruction.md), 12 x 12 control points over
100 x 100 mm like the paper's: smooth (two long waves, 1.6 and 2.0 mm), rough (five shorter waves, 0.35 to 0.8 mm), very rough
(independent control heights, the finest detail the grid holds).

Deterministic: the same files every run.
"""
import json
import math
import os
import random

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def surface(heights, nx=12, ny=12, x0=-50.0, x1=50.0, y0=-50.0, y1=50.0, digits=6):
    return {"type": "bspline", "version": 1, "units": "mm",
            "aperture": {"x": [x0, x1], "y": [y0, y1]},
            "control_points": [nx, ny], "heights": [round(h, digits) for h in heights]}


def waves(waves, nx=12, ny=12, x0=-50.0, x1=50.0, y0=-50.0, y1=50.0):
    """Plane waves (amplitude mm, kx, ky rad/mm, phase) sampled at the Greville points."""
    hx, hy = (x1 - x0) / (nx - 3), (y1 - y0) / (ny - 3)
    heights = []
    for j in range(ny):
        y = y0 + (j - 1) * hy
        for i in range(nx):
            x = x0 + (i - 1) * hx
            heights.append(sum(a * math.sin(kx * x + ky * y + p) for a, kx, ky, p in waves))
    return surface(heights, nx, ny, x0, x1, y0, y1)


def random_heights(std, seed, nx=12, ny=12):
    rng = random.Random(seed)
    return surface([rng.gauss(0.0, std) for _ in range(nx * ny)], nx, ny)


def reflector(n=12, a=40.0, focal=60.0, ripple_mm=0.3):
    h = 2 * a / (n - 3)

    def f(x, y):
        return (x * x + y * y) / (4 * focal) + ripple_mm * math.sin(x / 9.0) * math.cos(y / 13.0)

    # Quasi-interpolant c_i = (-f_{i-1} + 8 f_i - f_{i+1}) / 6 per axis at the Greville points
    # (exact for the paraboloid; core/include/caustic/scene/bspline.h, fitFunction).
    w = (-1.0 / 6, 8.0 / 6, -1.0 / 6)
    heights = []
    for j in range(n):
        y = -a + (j - 1) * h
        for i in range(n):
            x = -a + (i - 1) * h
            heights.append(sum(w[p + 1] * w[q + 1] * f(x + p * h, y + q * h)
                               for p in (-1, 0, 1) for q in (-1, 0, 1)))
    return surface(heights, n, n, -a, a, -a, a, digits=9)


def write(rel, doc):
    path = os.path.join(ROOT, *rel.split("/"))
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    print("wrote", path)


def main():
    ripple = [(1.2, 0.090, 0.030, 0.3), (0.8, -0.050, 0.110, 1.1), (0.6, 0.130, -0.070, 2.0)]
    write("samples/water/ripple_surface.json", waves(ripple))
    write("samples/water/ripple64_surface.json", waves(ripple, 64, 64))
    write("samples/reflector/surface.json", reflector())
    write("samples/reconstruction/smooth_truth.json",
          waves([(2.0, 0.060, 0.025, 0.4), (1.6, -0.030, 0.065, 1.9)]))
    write("samples/reconstruction/rough_truth.json",
          waves([(0.8, 0.090, 0.035, 0.3), (0.6, -0.060, 0.100, 1.1), (0.5, 0.140, -0.080, 2.0),
                 (0.4, 0.030, -0.160, 0.7), (0.35, -0.170, -0.050, 2.6)]))
    write("samples/reconstruction/very_rough_truth.json", random_heights(0.35, 2010))


if __name__ == "__main__":
    main()
