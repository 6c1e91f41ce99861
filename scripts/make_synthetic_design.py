#!/usr/bin/env python3
"""Writes a synthetic design folder, laid out as `caustic design` writes one, for trying and
benchmarking `caustic tolerance` without running a design.

The surface is the scene's starting surface (plane or paraboloid, control heights from the
cubic B-spline quasi-interpolant, which reproduces both exactly) plus smooth Gaussian bumps
(by default gentle enough that a mirror 1 m from its receiver forms no fold caustics);
the target is that surface's own caustic, rendered by `caustic render` and blurred by the
scene's target blur_sigma when it is loaded. Deterministic for a given seed.

    make_synthetic_design.py SCENE OUT_DIR [--caustic build/bin/caustic] [--bumps 12]
                             [--amplitude 0.08] [--width 15] [--seed 1]
"""
import argparse
import json
import math
import os
import random
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def start_height(init, x, y):
    kind = init.get("type", "plane")
    if kind == "plane":
        return init.get("z", 0.0)
    if kind == "paraboloid":
        vx, vy = init.get("vertex_xy", [0.0, 0.0])
        return init.get("vertex_z", 0.0) + ((x - vx) ** 2 + (y - vy) ** 2) / (4 * init["focal_length"])
    raise SystemExit(f"unsupported surface init for a synthetic design: {kind}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("out")
    ap.add_argument("--caustic", default=os.path.join(ROOT, "build", "bin", "caustic"))
    ap.add_argument("--bumps", type=int, default=12)
    ap.add_argument("--amplitude", type=float, default=0.08, help="largest bump height, mm")
    ap.add_argument("--width", type=float, default=15.0, help="bump sigma, mm")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()

    with open(a.scene) as f:
        scene = json.load(f)
    surf = scene["surface"]
    (x0, x1), (y0, y1) = surf["aperture"]["x"], surf["aperture"]["y"]
    nx, ny = surf["control_points"]
    hx, hy = (x1 - x0) / (nx - 3), (y1 - y0) / (ny - 3)
    init = surf.get("init", {"type": "plane", "z": 0.0})
    rng = random.Random(a.seed)
    bumps = [(rng.uniform(-a.amplitude, a.amplitude), rng.uniform(x0, x1), rng.uniform(y0, y1))
             for _ in range(a.bumps)]

    def f(x, y):
        z = start_height(init, x, y)
        for amp, bx, by in bumps:
            z += amp * math.exp(-((x - bx) ** 2 + (y - by) ** 2) / (2 * a.width ** 2))
        return z

    w = (-1.0 / 6.0, 8.0 / 6.0, -1.0 / 6.0)
    heights = []
    for j in range(ny):
        y = y0 + (j - 1) * hy
        for i in range(nx):
            x = x0 + (i - 1) * hx
            heights.append(sum(w[a_ + 1] * w[b + 1] * f(x + a_ * hx, y + b * hy)
                               for b in (-1, 0, 1) for a_ in (-1, 0, 1)))

    os.makedirs(a.out, exist_ok=True)
    surface = {"type": "bspline", "version": 1, "units": "mm", "aperture": surf["aperture"],
               "control_points": [nx, ny], "heights": heights}
    with open(os.path.join(a.out, "surface.json"), "w") as fh:
        json.dump(surface, fh)
        fh.write("\n")
    design = dict(scene)
    design.pop("tolerance", None)
    design["surface"] = dict(surf, init={"type": "file", "path": "surface.json"})
    blur = scene.get("target", {}).get("blur_sigma", 1.0)
    design["target"] = {"image": "target.exr", "blur_sigma": blur}
    render_scene = dict(design)
    render_scene.pop("target")
    tmp_scene = os.path.join(a.out, ".render_scene.json")
    with open(tmp_scene, "w") as fh:
        json.dump(render_scene, fh, indent=2)
    try:
        subprocess.run([a.caustic, "render", tmp_scene, "-o", os.path.join(a.out, "target.exr")],
                       check=True, stdout=subprocess.DEVNULL)
    finally:
        os.remove(tmp_scene)
    os.remove(os.path.join(a.out, "target.png"))
    with open(os.path.join(a.out, "scene.json"), "w") as fh:
        json.dump(design, fh, indent=2)
        fh.write("\n")
    with open(os.path.join(a.out, "summary.json"), "w") as fh:
        json.dump({"kind": "synthetic", "from_scene": a.scene, "bumps": a.bumps,
                   "amplitude_mm": a.amplitude, "width_mm": a.width, "seed": a.seed}, fh, indent=2)
        fh.write("\n")
    print("wrote", a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
