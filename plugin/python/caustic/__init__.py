"""caustic: freeform caustic surfaces (reflectors, refractors) from a target image.

The engine is C++ (the compiled module caustic._caustic); this package re-exports it.

    import caustic
    scene = caustic.load_scene("samples/water/scene.json")
    image = caustic.render(scene, caustic.load_surface("samples/water/ripple_surface.json"))
    result = caustic.design(scene_with_target, "out/design", optimizer={"iterations": 200},
                            progress=lambda record, heights: print(record["best_mse"]))
    report = caustic.export(result.surface, scene, step="part.step", solid=True)
    study = caustic.tolerance("out/design", "out/tolerance", trials=100)

Images are NumPy arrays of shape (height, width), row 0 at the receiver's +y edge, columns
from -x to +x, in W/mm^2. Control heights are (ny, nx) arrays in mm, [j, i] the height of
control point (i, j). Lengths are millimetres. Bad input raises caustic.InputError, whose
file, pointer and expected attributes name the file, the key and what was expected.
"""

from ._caustic import (  # noqa: F401
    Cancelled,
    DesignResult,
    InputError,
    Scene,
    Surface,
    backends,
    design,
    export,
    has_cad,
    has_tolerance,
    load_scene,
    load_surface,
    load_target,
    parse_scene,
    read_image,
    render,
    tolerance,
    write_exr,
    write_png,
)

__version__ = "0.1.0"


def bspline_poles(surface):
    """The surface as a 3-D B-spline: (poles, knots_x, knots_y).

    poles is an (nx, ny, 3) array, poles[i, j] = (control_x[i], control_y[j], z_ij): the first
    index runs along x (OpenCASCADE's U). The knots are the uniform unclamped ones, each of
    multiplicity 1, degree 3 in both directions; the parametric domain [knots[3], knots[-4]]
    is the aperture, and u = x, v = y exactly (the poles sit at the Greville abscissae).
    Raises InputError for a mesh or a facet grid: their parameters are no poles (export()
    writes their faceted part).
    """
    import numpy as np

    if surface.kind != "bspline":
        raise InputError("surface: expected a B-spline surface (poles and knots are the "
                         "B-spline's), got a %s surface" % surface.kind, "", "kind",
                         "a B-spline surface")
    x, y = surface.control_x, surface.control_y
    poles = np.empty((surface.nx, surface.ny, 3))
    poles[:, :, 0] = x[:, None]
    poles[:, :, 1] = y[None, :]
    poles[:, :, 2] = surface.heights.T
    return poles, surface.knots_x, surface.knots_y


__all__ = [
    "Cancelled", "DesignResult", "InputError", "Scene", "Surface", "backends", "bspline_poles",
    "design", "export", "has_cad", "has_tolerance", "load_scene", "load_surface", "load_target",
    "parse_scene", "read_image", "render", "tolerance", "write_exr", "write_png",
]
