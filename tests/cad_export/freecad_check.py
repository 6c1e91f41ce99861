"""Imports our files into FreeCAD (run by freecadcmd, headless) and checks each is what it
should be: a valid, closed solid of the expected volume, or a valid face (or open shell).

Reads the cases from the JSON file named by CAUSTIC_FREECAD_CASES:
  [{"path": "...", "shape": "Solid" | "Face" | "Shell", "volume_mm3": V or null,
    "rel_tol": r, "faces": "bspline" | "planar", "face_count": n (optional)}, ...]
STEP and IGES files go through Part.read: "bspline" wants at least one B-spline face (the
exact surface), "planar" only planes (the faceted B-rep of a mesh or facet grid). An STL file
(shape "Solid") goes through the Mesh module: a closed, consistently oriented mesh of one
component without non-manifold edges, self-intersections or corrupted facets, made into a
Part solid that is valid and closed, of the expected volume. Writes one result per case to
the JSON file named by CAUSTIC_FREECAD_RESULTS. Exits 0 when every case passes, 1 otherwise
(freecadcmd would exit 0 on an exception: the exit code is set here explicitly).
"""
import json
import os
import sys
import traceback


def close(got, want, rel_tol):
    return got is not None and abs(got - want) <= rel_tol * abs(want)


def check_mesh(case):
    import Mesh
    import Part

    mesh = Mesh.Mesh(case["path"])
    got = {
        "path": case["path"],
        "facets": mesh.CountFacets,
        "points": mesh.CountPoints,
        "closed": mesh.isSolid(),
        "components": mesh.countComponents(),
        "non_manifolds": mesh.hasNonManifolds(),
        "self_intersections": mesh.hasSelfIntersections(),
        "non_uniform_orientation": mesh.hasNonUniformOrientedFacets(),
        "corrupted": mesh.hasCorruptedFacets(),
        "invalid_points": mesh.hasInvalidPoints(),
        "mesh_volume_mm3": mesh.Volume,
    }
    shape = Part.Shape()
    shape.makeShapeFromMesh(mesh.Topology, 1e-6)
    solid = Part.makeSolid(shape)
    got.update({"shape_type": solid.ShapeType, "valid": solid.isValid(),
                "solid_closed": solid.isClosed(), "volume_mm3": solid.Volume})
    ok = (got["closed"] and got["components"] == 1 and not got["non_manifolds"]
          and not got["self_intersections"] and not got["non_uniform_orientation"]
          and not got["corrupted"] and not got["invalid_points"])
    ok = ok and got["shape_type"] == "Solid" and got["valid"] and got["solid_closed"]
    ok = ok and close(got["volume_mm3"], case["volume_mm3"], case["rel_tol"])
    if "face_count" in case:
        ok = ok and got["facets"] == case["face_count"]
    got["ok"] = bool(ok)
    return got


def check_brep(case):
    import Part

    shape = Part.read(case["path"])
    solids = shape.Solids
    kinds = [type(f.Surface).__name__ for f in shape.Faces]
    got = {
        "path": case["path"],
        "shape_type": shape.ShapeType,
        "valid": shape.isValid(),
        "closed": shape.isClosed(),
        "solids": len(solids),
        "faces": len(shape.Faces),
        "volume_mm3": shape.Volume if solids else None,
        "bspline_faces": kinds.count("BSplineSurface"),
        "plane_faces": kinds.count("Plane"),
    }
    ok = got["valid"]
    if case.get("faces", "bspline") == "bspline":
        ok = ok and got["bspline_faces"] >= 1
    else:
        ok = ok and got["plane_faces"] == got["faces"]
    if "face_count" in case:
        ok = ok and got["faces"] == case["face_count"]
    if case["shape"] == "Solid":
        ok = ok and got["shape_type"] == "Solid" and got["closed"] and got["solids"] == 1
        ok = ok and close(got["volume_mm3"], case["volume_mm3"], case["rel_tol"])
    elif case["shape"] == "Shell":
        ok = ok and got["solids"] == 0 and not got["closed"]
    else:
        ok = ok and got["solids"] == 0 and got["faces"] == 1
    got["ok"] = bool(ok)
    return got


def check(case):
    if case["path"].lower().endswith(".stl"):
        return check_mesh(case)
    return check_brep(case)


def main():
    with open(os.environ["CAUSTIC_FREECAD_CASES"]) as f:
        cases = json.load(f)
    results = []
    for case in cases:
        try:
            results.append(check(case))
        except Exception:  # report, do not stop: every case gets a result
            results.append({"path": case["path"], "ok": False, "error": traceback.format_exc()})
    with open(os.environ["CAUSTIC_FREECAD_RESULTS"], "w") as f:
        json.dump(results, f, indent=1)
    return 0 if results and all(r["ok"] for r in results) else 1


sys.exit(main())
