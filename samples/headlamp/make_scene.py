#!/usr/bin/env python3
"""Writes the headlamp sample's scenes (Finckh et al. 2010, Fig. 3) and their targets.

The lamp: a parabolic mirror (120 x 120 mm, focal length 40 mm) looking along +z, with +y
up, and a small point light near its focus. Its beam is to light an even spot of predefined
shape and nothing else: no hot spot, no light above the spot.

  scene.json   the beam on a wall 25 m ahead (the plane z = 25 m, 4 x 4 m, 128 x 128 pixels):
               a wide, flat-topped rectangle 3 m wide, from 0.1 to 0.9 m below the lamp's
               height (the top edge is the beam's cut-off). 64 x 64 control points; the light
               4 mm inside the focus and 1 mm above the axis, so that the start throws a
               divergent beam a little downwards, over the spot.
  road.json    the beam on the road itself, the oriented plane y = -650 mm (the lamp 650 mm
               above it) seen from above: u = -x (the driver's right), v = +z (down the road),
               10 m wide and 0.5 to 60 m ahead, 80 x 238 pixels. The spot is a trapezoid from
               8 to 30 m ahead, 3 m wide at its near edge and 6 m at its far edge. 32 x 32
               control points; the light 2 mm inside the focus and 3 mm above the axis.

    python3 make_scene.py [OUT_DIR]      (default: this script's folder)

No scene key names an optimizer: `caustic design` designs them with its defaults.
"""
import json
import os
import sys

import numpy as np
from PIL import Image

# Per scene: the receiver (in-plane ranges in mm, resolution) and the spot, a trapezoid
# centred on u = 0 between v0 and v1 with half widths w0 at v0 and w1 at v1 (mm).
SCENES = {
    "scene": {
        "u_range": (-2000.0, 2000.0), "v_range": (-2000.0, 2000.0), "res": (128, 128),
        "spot_v": (-900.0, -100.0), "spot_half_width": (1500.0, 1500.0),
    },
    "road": {
        "u_range": (-5000.0, 5000.0), "v_range": (500.0, 60000.0), "res": (80, 238),
        "spot_v": (8000.0, 30000.0), "spot_half_width": (1500.0, 3000.0),
    },
}
ROAD_HEIGHT_MM = 650.0  # the lamp above the road
WALL_MM = 25000.0       # the wall ahead of the lamp


def spot_mask(name, supersample=4):
    """The spot's coverage of each receiver pixel in [0, 1], row 0 at the +v edge and columns
    from -u to +u, as caustic's images (for the wall u = x, v = y)."""
    c = SCENES[name]
    (u0, u1), (v0, v1), (w, h) = c["u_range"], c["v_range"], c["res"]
    n = supersample
    u = u0 + (np.arange(w * n) + 0.5) / n * (u1 - u0) / w
    v = v1 - (np.arange(h * n) + 0.5) / n * (v1 - v0) / h
    U, V = np.meshgrid(u, v)
    sv0, sv1 = c["spot_v"]
    hw0, hw1 = c["spot_half_width"]
    s = np.clip((V - sv0) / (sv1 - sv0), 0, 1)
    inside = (V >= sv0) & (V <= sv1) & (np.abs(U) <= hw0 + s * (hw1 - hw0))
    return inside.reshape(h, n, w, n).mean(axis=(1, 3))


def base(name, description, light, control_points, samples):
    return {
        "version": 1, "units": "mm", "name": name, "description": description,
        "light": {"type": "point", "position": light, "intensity": 1000},
        "surface": {"type": "bspline", "aperture": {"x": [-60, 60], "y": [-60, 60]},
                    "control_points": [control_points, control_points],
                    "init": {"type": "paraboloid", "vertex_z": 0, "focal_length": 40}},
        "material": {"type": "reflective", "reflectance": 1.0},
        "render": {"samples_per_patch": samples, "splat": "bilinear"},
    }


def wall_scene():
    c = SCENES["scene"]
    s = base("headlamp", "A parabolic headlamp reflector with a small point light near its "
             "focus, casting an even, wide, flat-topped spot on a wall 25 m ahead (Finckh et "
             "al. 2010, Fig. 3). The lamp looks along +z, +y is up.", [0, 1, 36], 64, 256)
    s["receiver"] = {"z": WALL_MM, "x": list(c["u_range"]), "y": list(c["v_range"]),
                     "resolution": list(c["res"])}
    s["target"] = {"image": "target.png", "blur_sigma": 1.0}
    return s


def road_scene():
    c = SCENES["road"]
    s = base("headlamp on the road", "A parabolic headlamp reflector with a small point light "
             "near its focus, casting an even trapezoidal spot on the road 8 to 30 m ahead "
             "(Finckh et al. 2010, Fig. 3). The lamp looks along +z, +y is up; the road is the "
             "plane y = -650 mm.", [0, 3, 38], 32, 2048)
    s["receiver"] = {"origin": [0, -ROAD_HEIGHT_MM, 0], "normal": [0, 1, 0], "u": [-1, 0, 0],
                     "u_range": list(c["u_range"]), "v_range": list(c["v_range"]),
                     "resolution": list(c["res"])}
    s["target"] = {"image": "target_road.png", "blur_sigma": 1.0}
    return s


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    for name, scene, png in (("scene", wall_scene(), "target.png"),
                             ("road", road_scene(), "target_road.png")):
        a = spot_mask(name)
        Image.fromarray(np.round(a * 65535).astype(np.uint16)).save(os.path.join(out, png))
        with open(os.path.join(out, name + ".json"), "w") as f:
            json.dump(scene, f, indent=2)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
