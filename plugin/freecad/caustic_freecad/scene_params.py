"""The few parameters a designer gives, and the scene file (docs/scene-format.md) they make.

Conventions: the surface's aperture is centred on the z axis at z = 0; the light sits on the
axis at light_z (a point light) or shines straight down (directional); the receiver is the
plane z = receiver_z, centred on the axis. A refractor has the light above and the receiver
below; a reflector has both above. Lengths in mm.
"""

DEFAULTS = {
    "name": "caustic design",
    "target_image": "",          # any image OpenImageIO reads; relative patterns
    "target_encoding": "by format",  # "by format" (8-bit: sRGB; 16-bit, float: linear),
                                     # "srgb" or "linear" (docs/scene-format.md, "Encoding")
    "blur_sigma_px": 1.0,
    "light": "point",            # "point" or "directional"
    "light_z": 200.0,            # point light height, mm
    "intensity_w_per_sr": 1000.0,
    "irradiance_w_per_mm2": 0.01,
    "aperture_width": 100.0,     # mm, along x
    "aperture_height": 100.0,    # mm, along y
    "control_points": 16,        # per axis
    "material": "refractive",    # "refractive" or "reflective"
    "ior": 1.49,                 # PMMA
    "reflectance": 0.92,
    "start": "plane",            # "plane" or "paraboloid"
    "focal_length": 100.0,       # paraboloid start, mm
    "receiver_z": -100.0,        # mm
    "receiver_width": 150.0,     # mm
    "receiver_height": 150.0,
    "resolution_x": 64,
    "resolution_y": 64,
    "samples_per_patch": 256,
    "splat": "bilinear",
    "method": "auto",            # docs/design.md: auto, gauss-newton, lbfgs, spsa, annealing,
                                 # hybrid
    "iterations": 300,           # at most, per stage of a gradient method
    "seed": 1,
}

METHODS = ["auto", "gauss-newton", "lbfgs", "spsa", "annealing", "hybrid"]


def scene_dict(params):
    """The scene file for `params` (DEFAULTS for what is missing). The engine checks it:
    caustic.parse_scene raises caustic.InputError naming the key at fault."""
    p = dict(DEFAULTS)
    unknown = set(params) - set(DEFAULTS)
    if unknown:
        raise KeyError("unknown scene parameters: " + ", ".join(sorted(unknown)))
    p.update(params)
    ax, ay = p["aperture_width"] / 2, p["aperture_height"] / 2
    rx, ry = p["receiver_width"] / 2, p["receiver_height"] / 2
    if p["light"] == "point":
        light = {"type": "point", "position": [0.0, 0.0, p["light_z"]],
                 "intensity": p["intensity_w_per_sr"]}
    else:
        light = {"type": "directional", "direction": [0.0, 0.0, -1.0],
                 "irradiance": p["irradiance_w_per_mm2"]}
    if p["material"] == "reflective":
        material = {"type": "reflective", "reflectance": p["reflectance"]}
    else:
        material = {"type": "refractive", "ior": p["ior"], "ior_outside": 1.0}
    if p["start"] == "paraboloid":
        init = {"type": "paraboloid", "vertex_z": 0.0, "focal_length": p["focal_length"]}
    else:
        init = {"type": "plane", "z": 0.0}
    scene = {
        "version": 1,
        "units": "mm",
        "name": p["name"],
        "light": light,
        "surface": {"type": "bspline", "aperture": {"x": [-ax, ax], "y": [-ay, ay]},
                    "control_points": [int(p["control_points"])] * 2, "init": init},
        "material": material,
        "receiver": {"z": p["receiver_z"], "x": [-rx, rx], "y": [-ry, ry],
                     "resolution": [int(p["resolution_x"]), int(p["resolution_y"])]},
        "render": {"samples_per_patch": int(p["samples_per_patch"]), "splat": p["splat"]},
        "optimizer": {"method": p["method"], "iterations": int(p["iterations"]),
                      "seed": int(p["seed"])},
    }
    if p["target_image"]:
        scene["target"] = {"image": p["target_image"], "blur_sigma": p["blur_sigma_px"]}
        if p["target_encoding"] != "by format":
            scene["target"]["encoding"] = p["target_encoding"]
    return scene
