"""caustic surfaces as native FreeCAD (OpenCASCADE) geometry, built from poles and knots.

The engine's surface is a uniform cubic B-spline with unclamped knots (bspline.h); OCCT takes
it as it is (distinct knots, each of multiplicity 1) and its parametric domain is exactly the
aperture, with u = x and v = y. segment() over that domain converts it, exactly, to the
clamped form CAD systems prefer (end multiplicity 4, the same poles count).

A mesh or a facet grid has no poles (bspline_poles refuses it): its part is the exporter's
faceted B-rep of planar faces (faceted_part), read back from the STEP file it writes.
"""
import os
import tempfile

import FreeCAD
import Part

import caustic

Vector = FreeCAD.Vector


def bspline_surface(surface, clamped=True):
    """A Part.BSplineSurface equal to the caustic.Surface `surface` (degree 3 x 3)."""
    poles, kx, ky = caustic.bspline_poles(surface)
    rows = [[Vector(*map(float, poles[i, j])) for j in range(surface.ny)]
            for i in range(surface.nx)]
    s = Part.BSplineSurface()
    s.buildFromPolesMultsKnots(rows, [1] * len(kx), [1] * len(ky),
                               [float(k) for k in kx], [float(k) for k in ky],
                               False, False, 3, 3)
    if clamped:
        s.segment(*s.bounds())
    return s


def face(surface, clamped=True):
    """The freeform face over the aperture."""
    return Part.Face(bspline_surface(surface, clamped))


def faceted_part(surface, scene, solid=True, thickness=None):
    """A mesh's or a facet grid's part as the exporter makes it (docs/cad-export.md, "Mesh
    and facet parts"): one planar face per triangle or facet, the vertical walls and the flat
    back, read back from a temporary STEP file; solid=False gives the top alone (an open
    shell of the triangles or facets and the steps between them). Returns (shape, part
    spec), the spec as the report's part section."""
    options = {"solid": bool(solid), "back": "flat"}
    if thickness is not None:
        options["thickness"] = float(thickness)
    with tempfile.TemporaryDirectory(prefix="caustic_part_") as folder:
        path = os.path.join(folder, "part.step")
        report = caustic.export(surface, scene, step=path, **options)
        shape = Part.read(path)
    return shape, report["part"]


def part_spec(surface, scene, thickness=None, back="flat"):
    """What the exporter would make of this surface (material side, back plane, thickness),
    as the part section of its manufacturability report: the one place that decides it."""
    options = {"solid": True, "back": back}
    if thickness is not None:
        options["thickness"] = float(thickness)
    return caustic.export(surface, scene, **options)["part"]


def flat_solid(surface, back_z, side, clamped=True):
    """The part with a flat back at z = back_z and vertical walls along the aperture's edges:
    the face extruded towards the material (side -1: below, +1: above) and cut by the slab
    between the back plane and beyond the face."""
    top = face(surface, clamped)
    x0, x1, y0, y1 = surface.aperture
    zmin, zmax = top.BoundBox.ZMin, top.BoundBox.ZMax
    margin = 1.0 + (zmax - zmin)
    if side < 0:
        prism = top.extrude(Vector(0, 0, back_z - zmax - margin))
        slab = Part.makeBox(x1 - x0, y1 - y0, zmax + margin - back_z, Vector(x0, y0, back_z))
    else:
        prism = top.extrude(Vector(0, 0, back_z - zmin + margin))
        slab = Part.makeBox(x1 - x0, y1 - y0, back_z - (zmin - margin),
                            Vector(x0, y0, zmin - margin))
    common = prism.common(slab)
    solids = common.Solids
    if len(solids) != 1:
        raise RuntimeError("the flat-back part is not one solid (%d)" % len(solids))
    return solids[0]


def part_solid(surface, scene, thickness=None, clamped=True):
    """The flat-back part the exporter would write for this scene (its material side and back
    plane), built natively; returns (solid, part spec)."""
    spec = part_spec(surface, scene, thickness, back="flat")
    side = -1 if spec["material_side"] == "below" else 1
    return flat_solid(surface, spec["back_plane_z_mm"], side, clamped), spec


def bspline_faces(shape):
    return [f for f in shape.Faces if isinstance(f.Surface, Part.BSplineSurface)]


def max_deviation(shape, reference_face, n=9):
    """The largest distance (mm) from n x n points spread over the B-spline face of `shape`
    (inside its parameter range) to `reference_face`: a comparison of geometry that does not
    depend on how either is parameterised."""
    (f,) = bspline_faces(shape)
    u0, u1, v0, v1 = f.ParameterRange
    worst = 0.0
    for a in range(n):
        for b in range(n):
            u = u0 + (u1 - u0) * (a + 0.5) / n
            v = v0 + (v1 - v0) * (b + 0.5) / n
            p = f.Surface.value(u, v)
            d = reference_face.distToShape(Part.Vertex(p))[0]
            worst = max(worst, d)
    return worst
