"""Imports STEP/IGES files into FreeCAD (run by freecadcmd, headless) and checks each is
what it should be: a valid, closed solid of the expected volume, or a valid face.

Reads the cases from the JSON file named by CAUSTIC_FREECAD_CASES:
  [{"path": "...", "shape": "Solid" | "Face", "volume_mm3": V or null, "rel_tol": r}, ...]
and writes one result per case to the JSON file named by CAUSTIC_FREECAD_RESULTS. Exits 0
when every case passes, 1 otherwise (freecadcmd would exit 0 on an exception: the exit
code is set here explicitly).
"""
import json
import os
import sys
import traceback


def check(case):
    import Part

    shape = Part.read(case["path"])
    solids = shape.Solids
    got = {
        "path": case["path"],
        "shape_type": shape.ShapeType,
        "valid": shape.isValid(),
        "closed": shape.isClosed(),
        "solids": len(solids),
        "faces": len(shape.Faces),
        "volume_mm3": shape.Volume if solids else None,
        "bspline_faces": sum(1 for f in shape.Faces
                             if type(f.Surface).__name__ == "BSplineSurface"),
    }
    ok = got["valid"] and got["bspline_faces"] >= 1
    if case["shape"] == "Solid":
        ok = ok and got["shape_type"] == "Solid" and got["closed"] and got["solids"] == 1
        want = case["volume_mm3"]
        ok = ok and got["volume_mm3"] is not None and abs(got["volume_mm3"] - want) <= case["rel_tol"] * want
    else:
        ok = ok and got["solids"] == 0 and got["faces"] == 1
    got["ok"] = bool(ok)
    return got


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
