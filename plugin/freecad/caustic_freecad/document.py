"""Designs in a FreeCAD document: where a scene's runs are kept, and the design folder
(docs/design.md) inserted as a native B-spline face or solid."""
import json
import os
import re
import tempfile

import FreeCAD

import caustic

from . import geometry, scene_object


def work_folder(doc, scene_obj):
    """Where the runs of `scene_obj` go: beside the saved document, <doc>_caustic/<scene>/,
    else in the temporary folder."""
    if doc.FileName:
        base = os.path.splitext(doc.FileName)[0] + "_caustic"
    else:
        base = os.path.join(tempfile.gettempdir(), "caustic_freecad", doc.Name)
    name = re.sub(r"[^A-Za-z0-9_.-]+", "_", scene_obj.Name)
    return os.path.join(base, name)


def write_scene(scene_obj, folder):
    """Writes the scene file of `scene_obj` into `folder` and returns it loaded (the engine
    checks every key: caustic.InputError names the one at fault)."""
    os.makedirs(folder, exist_ok=True)
    d = scene_object.to_scene_dict(scene_obj)
    path = os.path.join(folder, "scene.json")
    scene = caustic.parse_scene(d, path)  # check before writing
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(d, f, indent=1)
    os.replace(tmp, path)
    return scene


def next_design_folder(folder):
    """design_001, design_002, ... inside `folder`."""
    os.makedirs(folder, exist_ok=True)
    n = 1
    while os.path.exists(os.path.join(folder, "design_%03d" % n)):
        n += 1
    return os.path.join(folder, "design_%03d" % n)


def insert_design(doc, design_dir, solid=False, thickness=None, name="CausticSurface"):
    """Adds the design folder's surface to `doc` as a Part::Feature: the B-spline face, or
    with solid=True the flat-back part the exporter would make (its material side and back
    plane; thickness in mm, None for the exporter's default). A mesh or a facet grid comes
    as the exporter's faceted part (geometry.faceted_part): its top alone, or the solid.
    Returns the object."""
    scene = caustic.load_scene(os.path.join(design_dir, "scene.json"))
    surface = caustic.load_surface(os.path.join(design_dir, "surface.json"))
    if surface.kind != "bspline":
        shape, spec = geometry.faceted_part(surface, scene, solid, thickness)
        if not solid:
            spec = None
    elif solid:
        shape, spec = geometry.part_solid(surface, scene, thickness)
    else:
        shape, spec = geometry.face(surface), None
    obj = doc.addObject("Part::Feature", name)
    obj.Shape = shape
    obj.addProperty("App::PropertyPath", "DesignFolder", "Caustic", "the design folder")
    obj.DesignFolder = os.path.abspath(design_dir)
    obj.addProperty("App::PropertyString", "Part", "Caustic", "face, or the part's kind")
    obj.Part = spec["kind"] if spec else "face"
    summary_path = os.path.join(design_dir, "summary.json")
    if os.path.exists(summary_path):
        with open(summary_path) as f:
            summary = json.load(f)
        obj.addProperty("App::PropertyString", "Objective", "Caustic",
                        "the design's MSE against the target, (W/mm^2)^2")
        obj.Objective = "best %.4g (start %.4g)" % (summary.get("best_mse", float("nan")),
                                                    summary.get("initial_mse", float("nan")))
        obj.addProperty("App::PropertyInteger", "Iterations", "Caustic", "")
        obj.Iterations = int(summary.get("iterations", 0))
    doc.recompute()
    return obj


def design_folder_of(obj):
    """The design folder an inserted surface came from, or None."""
    folder = getattr(obj, "DesignFolder", "") if obj is not None else ""
    return folder if folder and os.path.isdir(folder) else None


def scene_objects(doc):
    return [o for o in doc.Objects if scene_object.is_scene(o)]


def place_image(doc, image_path, scene, name):
    """Shows an image on the scene's receiver plane as an Image::ImagePlane, in the receiver's
    orientation (row 0 at +v, seen from the normal's side: +y seen from +z for a z plane).
    Returns the object, or None when FreeCAD cannot show the file (it reads PNG, JPEG, BMP;
    not EXR) or has no Image module."""
    if os.path.splitext(image_path)[1].lower() not in (".png", ".jpg", ".jpeg", ".bmp"):
        return None
    try:
        import Image  # noqa: F401  (registers Image::ImagePlane)
    except ImportError:
        return None
    rc = scene.receiver
    x0, x1, y0, y1 = rc["extent"]  # along the plane's u and v from its origin
    img = doc.addObject("Image::ImagePlane", name)
    img.ImageFile = image_path
    img.XSize, img.YSize = x1 - x0, y1 - y0
    u, v, n = (FreeCAD.Vector(*rc[k]) for k in ("u", "v", "normal"))
    centre = FreeCAD.Vector(*rc["origin"]) + u * ((x0 + x1) / 2) + v * ((y0 + y1) / 2)
    # The image plane's x, y, z axes onto the receiver's u, v and normal (the identity for a
    # z plane).
    img.Placement = FreeCAD.Placement(centre, FreeCAD.Rotation(u, v, n, "ZXY"))
    doc.recompute()
    return img


def place_target_image(doc, scene_obj):
    """The scene's target on its receiver, where the caustic should appear. FreeCAD shows the
    file as a screen does: for an 8-bit target read by the format rule (sRGB) that is the light
    it asks for; with TargetEncoding "linear" the light asked for is brighter in the mid-tones
    than the picture."""
    scene = caustic.parse_scene(scene_object.to_scene_dict(scene_obj), "scene.json")
    return place_image(doc, scene_obj.TargetImage, scene, scene_obj.Name + "Target")


def place_caustic_image(doc, design_dir, name="Caustic"):
    """The design's caustic (caustic.png of the design folder) on the receiver."""
    scene = caustic.load_scene(os.path.join(design_dir, "scene.json"))
    return place_image(doc, os.path.join(design_dir, "caustic.png"), scene, name)
