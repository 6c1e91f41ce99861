"""CausticScene: a document object holding a scene's parameters (scene_params.DEFAULTS) as
properties. Its shape previews the set-up: the aperture at z = 0, the receiver plane and the
light. to_scene_dict() gives the scene file the design runs on."""
import FreeCAD
import Part

from . import scene_params

Vector = FreeCAD.Vector

# property name, type, group, parameter key, tooltip (enumerations list their choices).
PROPERTIES = [
    ("TargetImage", "App::PropertyFile", "Target", "target_image",
     "the pattern the caustic should show (PNG, TIFF, EXR, JPEG)"),
    ("TargetEncoding", "App::PropertyEnumeration", "Target", "target_encoding",
     ["by format", "srgb", "linear"]),
    ("BlurSigma", "App::PropertyFloat", "Target", "blur_sigma_px",
     "Gaussian blur of the target, pixels"),
    ("LightType", "App::PropertyEnumeration", "Light", "light", ["point", "directional"]),
    ("LightZ", "App::PropertyDistance", "Light", "light_z", "point light height above the surface"),
    ("Intensity", "App::PropertyFloat", "Light", "intensity_w_per_sr", "point light, W/sr"),
    ("Irradiance", "App::PropertyFloat", "Light", "irradiance_w_per_mm2",
     "directional light (straight down), W/mm^2 across the beam"),
    ("ApertureWidth", "App::PropertyLength", "Surface", "aperture_width", "along x"),
    ("ApertureHeight", "App::PropertyLength", "Surface", "aperture_height", "along y"),
    ("ControlPoints", "App::PropertyInteger", "Surface", "control_points",
     "control points per axis (4 to 1024)"),
    ("Start", "App::PropertyEnumeration", "Surface", "start", ["plane", "paraboloid"]),
    ("FocalLength", "App::PropertyLength", "Surface", "focal_length", "paraboloid start"),
    ("Material", "App::PropertyEnumeration", "Material", "material", ["refractive", "reflective"]),
    ("IOR", "App::PropertyFloat", "Material", "ior", "index of refraction (refractive)"),
    ("Reflectance", "App::PropertyFloat", "Material", "reflectance", "mirror reflectance"),
    ("ReceiverZ", "App::PropertyDistance", "Receiver", "receiver_z",
     "the receiver plane: below the surface for a refractor, above for a reflector"),
    ("ReceiverWidth", "App::PropertyLength", "Receiver", "receiver_width", "along x"),
    ("ReceiverHeight", "App::PropertyLength", "Receiver", "receiver_height", "along y"),
    ("ResolutionX", "App::PropertyInteger", "Receiver", "resolution_x", "pixels along x"),
    ("ResolutionY", "App::PropertyInteger", "Receiver", "resolution_y", "pixels along y"),
    ("Samples", "App::PropertyInteger", "Design", "samples_per_patch", "light samples per patch"),
    ("Splat", "App::PropertyEnumeration", "Design", "splat", ["bilinear", "nearest"]),
    ("Method", "App::PropertyEnumeration", "Design", "method", scene_params.METHODS),
    ("Iterations", "App::PropertyInteger", "Design", "iterations",
     "optimizer iterations (a gradient method's: at most, per stage)"),
    ("Seed", "App::PropertyInteger", "Design", "seed", "optimizer seed"),
]


def _add_properties(obj, p):
    """Adds the PROPERTIES `obj` lacks, set from the parameters `p`."""
    for name, kind, group, key, doc in PROPERTIES:
        if hasattr(obj, name):
            continue
        if kind == "App::PropertyEnumeration":
            obj.addProperty(kind, name, group, "")
            setattr(obj, name, doc)
        else:
            obj.addProperty(kind, name, group, doc)
        setattr(obj, name, p[key])


def _value(prop):
    return prop.Value if hasattr(prop, "Value") else prop


class SceneProxy:
    """The App side of CausticScene."""

    def __init__(self, obj, params=None):
        obj.Proxy = self
        p = dict(scene_params.DEFAULTS)
        p.update(params or {})
        _add_properties(obj, p)
        obj.addProperty("App::PropertyString", "SceneName", "Target", "the scene's name")
        obj.SceneName = p["name"]

    def execute(self, obj):
        obj.Shape = preview_shape(params_of(obj))

    def onDocumentRestored(self, obj):
        obj.Proxy = self
        # A document saved before a parameter existed gets it at its default. (The target
        # encoding's is the format rule, as for a scene file of that age: an 8-bit target is
        # now read as the sRGB picture it is, not as linear codes.)
        _add_properties(obj, scene_params.DEFAULTS)

    # FreeCAD 0.20 pickles proxies through these (nothing to keep: the properties are it).
    def __getstate__(self):
        return None

    def __setstate__(self, state):
        return None

    dumps, loads = __getstate__, __setstate__


def params_of(obj):
    """The scene parameters an object holds."""
    p = {key: _value(getattr(obj, name)) for name, _, _, key, _ in PROPERTIES}
    p["name"] = obj.SceneName
    for k in ("control_points", "resolution_x", "resolution_y", "samples_per_patch",
              "iterations", "seed"):
        p[k] = int(p[k])
    return p


def to_scene_dict(obj):
    return scene_params.scene_dict(params_of(obj))


def preview_shape(p):
    """The aperture (a face at z = 0), the receiver (a face at receiver_z) and the light (a
    small sphere at light_z, or an arrow pointing down for a directional light)."""
    aw, ah = p["aperture_width"], p["aperture_height"]
    rw, rh = p["receiver_width"], p["receiver_height"]
    aperture = Part.makePlane(aw, ah, Vector(-aw / 2, -ah / 2, 0))
    receiver = Part.makePlane(rw, rh, Vector(-rw / 2, -rh / 2, p["receiver_z"]))
    size = 0.03 * max(aw, ah)
    if p["light"] == "point":
        light = Part.makeSphere(size, Vector(0, 0, p["light_z"]))
    else:
        top = max(p["light_z"], 0.5 * max(aw, ah))
        light = Part.makeCylinder(size / 3, size * 4, Vector(0, 0, top), Vector(0, 0, -1))
    return Part.makeCompound([aperture, receiver, light])


def make_scene(doc, params=None, name="CausticScene"):
    """Adds a CausticScene to `doc` with `params` over the defaults."""
    obj = doc.addObject("Part::FeaturePython", name)
    SceneProxy(obj, params)
    if FreeCAD.GuiUp:
        from .view_providers import SceneViewProvider
        SceneViewProvider(obj.ViewObject)
    doc.recompute()
    return obj


def is_scene(obj):
    return obj is not None and isinstance(getattr(obj, "Proxy", None), SceneProxy)
