"""File > Open / Import of caustic files (registered in Init.py): a surface file becomes its
B-spline face; a design folder's scene.json (with surface.json beside it) becomes the
inserted design. FreeCAD calls open(path) and insert(path, docname)."""
import builtins
import json
import os

import FreeCAD

import caustic

from . import document, geometry


def _insert(path, doc):
    with builtins.open(path) as f:
        kind = json.load(f).get("type")
    name = os.path.splitext(os.path.basename(path))[0]
    if kind == "bspline":
        obj = doc.addObject("Part::Feature", name)
        obj.Shape = geometry.face(caustic.load_surface(path))
        doc.recompute()
        return obj
    if kind in ("mesh", "facets"):
        # Its part depends on the scene (which side the material lies on, the back plane).
        raise caustic.InputError(path + ": /type: expected a B-spline surface file, got a "
                                 "%s surface: open its design folder's scene.json instead "
                                 "(or export it: caustic export --step)" % kind, path, "/type",
                                 "a B-spline surface")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.exists(os.path.join(folder, "surface.json")):
        raise caustic.InputError(path + ": expected a caustic surface file, or a design "
                                 "folder's scene.json with surface.json beside it", path, "",
                                 "a surface or design scene")
    return document.insert_design(doc, folder)


def open(path):  # noqa: A001 (FreeCAD's importer interface)
    doc = FreeCAD.newDocument(os.path.splitext(os.path.basename(path))[0])
    _insert(path, doc)
    return doc


def insert(path, docname):
    try:
        doc = FreeCAD.getDocument(docname)
    except NameError:
        doc = FreeCAD.newDocument(docname)
    return _insert(path, doc)
