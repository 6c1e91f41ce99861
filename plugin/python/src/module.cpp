// The caustic Python module (_caustic; the package caustic re-exports it): scenes, surfaces,
// renders, design runs, CAD export and the tolerance study over the C++ engine. Long calls
// release the GIL; callbacks take it back.
#include <pybind11/eval.h>
#include <pybind11/stl.h>

#include <cmath>

#include "bindings.h"
#include "caustic/base/error.h"
#include "caustic/design/backend.h"
#include "caustic/image_io.h"
#include "caustic/render/scene_check.h"
#include "caustic/target_io.h"

namespace caustic::python {

namespace {

// The Python class of InputError, made once at import (see registerErrors).
PyObject* gInputError = nullptr;
PyObject* gCancelled = nullptr;

const char* kInputErrorClass = R"(
class InputError(ValueError):
    """Bad input: a scene, surface or option the engine cannot use.

    Attributes: file (the file at fault, may be empty), pointer (the JSON pointer of the key
    at fault, such as "/material/ior", or the keyword argument), expected (what would have
    been accepted, and what was found). str(e) is the one line the command line prints.
    """

    def __init__(self, message, file="", pointer="", expected=""):
        super().__init__(message)
        self.file = file
        self.pointer = pointer
        self.expected = expected


class Cancelled(Exception):
    """A run that was cancelled before it had a result to keep."""
)";

}  // namespace

nlohmann::json toJson(py::handle obj) {
    const py::module_ json = py::module_::import("json");
    const std::string text = py::str(json.attr("dumps")(obj, py::arg("allow_nan") = false));
    return parseJsonText(text, "");
}

py::object fromJson(const nlohmann::json& j) {
    return py::module_::import("json").attr("loads")(j.dump());
}

std::string pathArg(py::handle obj) {
    if (obj.is_none()) return {};
    return py::str(py::module_::import("os").attr("fspath")(obj));
}

py::array_t<double> imageToArray(const Image& img) {
    py::array_t<double> a({py::ssize_t(img.height), py::ssize_t(img.width)});
    std::copy(img.pixels.begin(), img.pixels.end(), a.mutable_data());
    return a;
}

Image arrayToImage(py::handle array, const std::string& what) {
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
    if (!a || a.ndim() != 2 || a.shape(0) < 1 || a.shape(1) < 1)
        throw InputError("", what, "expected a 2-D array (height, width) of numbers");
    Image img(int(a.shape(1)), int(a.shape(0)));
    std::copy(a.data(), a.data() + a.size(), img.pixels.begin());
    for (double v : img.pixels)
        if (!std::isfinite(v)) throw InputError("", what, "expected finite values");
    return img;
}

py::array_t<double> heightsToArray(const std::vector<double>& h, int nx, int ny) {
    // The first nx*ny parameters: a facet grid's rises follow its heights (surface.h).
    const std::size_t n = std::size_t(nx) * std::size_t(ny);
    CAUSTIC_CHECK_GE(h.size(), n);
    py::array_t<double> a({py::ssize_t(ny), py::ssize_t(nx)});
    std::copy(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(n), a.mutable_data());
    return a;
}

// A surface's parameters as an array: (ny, nx), or (3, ny, nx) for facets (heights, rises).
py::array_t<double> parametersToArray(const Surface& s) {
    if (s.kind() != SurfaceKind::Facets) return heightsToArray(s.heightsMm(), s.nx(), s.ny());
    py::array_t<double> a({py::ssize_t(3), py::ssize_t(s.ny()), py::ssize_t(s.nx())});
    std::copy(s.heightsMm().begin(), s.heightsMm().end(), a.mutable_data());
    return a;
}

Surface surfaceFor(const LoadedScene& scene, py::handle surface, const std::string& what) {
    if (surface.is_none()) return initialSurface(scene.scene);
    const auto& s = surface.cast<const Surface&>();
    checkSurfaceFitsScene(s, scene.scene, what);
    return s;
}

Scene withRenderOverrides(const Scene& scene, int samplesPerPatch, const std::string& splat) {
    Scene s = scene;
    if (samplesPerPatch > 0) {
        if (samplesPerPatch > (1 << 24))
            throw InputError("", "samples", "expected samples per patch in [1, 16777216]");
        s.render.samplesPerPatch = samplesPerPatch;
        checkSampleBudget(s, samplesPerPatch, "", "samples");
    }
    if (!splat.empty()) {
        if (splat != "nearest" && splat != "bilinear")
            throw InputError("", "splat",
                             "expected \"nearest\" or \"bilinear\", got \"" + splat + "\"");
        s.render.splat = splat == "nearest" ? SplatKind::Nearest : SplatKind::Bilinear;
    }
    return s;
}

std::unique_ptr<Renderer> makeRenderer(const Scene& scene, const SurfaceGrid& grid,
                                       const RenderSettings& settings, int threads,
                                       const std::string& backend) {
    if (threads < 0 || threads > 4096) throw InputError("", "threads", "expected 0 to 4096");
    BackendOptions o;
    o.cpuThreads = threads;
    return caustic::makeRenderer(scene, grid, settings, parseBackend(backend, "backend"), o);
}

void registerErrors(py::module_& m) {
    py::dict ns;
    ns["__builtins__"] = py::module_::import("builtins");
    ns["__name__"] = "caustic";
    py::exec(kInputErrorClass, ns);
    const py::object inputError = ns["InputError"], cancelled = ns["Cancelled"];
    gInputError = inputError.inc_ref().ptr();  // held for the life of the interpreter
    gCancelled = cancelled.inc_ref().ptr();
    m.add_object("InputError", inputError);
    m.add_object("Cancelled", cancelled);
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const InputError& e) {
            const py::object type = py::reinterpret_borrow<py::object>(gInputError);
            const py::object exc = type(e.what(), e.file(), e.pointer(), e.expected());
            PyErr_SetObject(gInputError, exc.ptr());
        } catch (const Cancelled&) {
            PyErr_SetString(gCancelled, "cancelled");
        }
    });
}

namespace {

// Knots (and the poles built on them) describe a B-spline only: a mesh's vertex heights or
// a facet grid's heights and rises made into a B-spline would be another surface.
void requireBSpline(const Surface& s, const char* what) {
    if (s.kind() != SurfaceKind::BSpline)
        throw InputError("", what,
                         std::string("expected a B-spline surface (knots and poles are the "
                                     "B-spline's), got a ") +
                             surfaceKindName(s.kind()) + " surface");
}

}  // namespace

void registerScene(py::module_& m) {
    py::class_<LoadedScene>(m, "Scene", R"(A scene (docs/scene-format.md): light, surface, material,
receiver, target and render settings. Made by load_scene or parse_scene.)")
        .def_property_readonly(
            "path", [](const LoadedScene& s) { return s.scene.path; },
            "the scene file; relative paths in it resolve against its folder")
        .def(
            "to_dict", [](const LoadedScene& s) { return fromJson(s.raw); },
            "the scene as a dict (the file's JSON)")
        .def_property_readonly(
            "aperture",
            [](const LoadedScene& s) {
                const Aperture& a = s.scene.surface.aperture;
                return py::make_tuple(a.x0Mm, a.x1Mm, a.y0Mm, a.y1Mm);
            },
            "(x0, x1, y0, y1) of the surface's aperture, mm")
        .def_property_readonly(
            "control_points",
            [](const LoadedScene& s) {
                return py::make_tuple(s.scene.surface.nx, s.scene.surface.ny);
            },
            "(nx, ny)")
        .def_property_readonly(
            "receiver",
            [](const LoadedScene& s) {
                const Receiver& r = s.scene.receiver;
                const ReceiverAxes a = r.axes();
                auto vec = [](const Vec3d& v) { return py::make_tuple(v.x, v.y, v.z); };
                py::dict d;
                d["z"] = r.oriented ? py::object(py::none()) : py::object(py::float_(r.zMm));
                d["extent"] = py::make_tuple(r.x0Mm, r.x1Mm, r.y0Mm, r.y1Mm);
                d["origin"] = vec(a.originMm);
                d["normal"] = vec(a.normal);
                d["u"] = vec(a.u);
                d["v"] = vec(a.v);
                d["resolution"] = py::make_tuple(r.width, r.height);
                d["pixel_area_mm2"] = r.pixelAreaMm2();
                return d;
            },
            "z (mm; None for an oriented plane), extent (u0, u1, v0, v1) in mm along the plane's "
            "axes from its origin (x0, x1, y0, y1 for a z plane: matplotlib's imshow extent for "
            "the images), origin (mm), normal, u, v (unit vectors), resolution (width, height), "
            "pixel_area_mm2")
        .def_property_readonly("material",
                               [](const LoadedScene& s) {
                                   return s.scene.material.type == MaterialType::Reflective
                                              ? "reflective"
                                              : "refractive";
                               })
        .def_property_readonly("has_target",
                               [](const LoadedScene& s) { return s.scene.target.present; })
        .def(
            "initial_surface",
            [](const LoadedScene& s) {
                Surface b = initialSurface(s.scene);
                return b;
            },
            "the surface the scene starts from (its surface.init)")
        .def("__repr__", [](const LoadedScene& s) {
            return "<caustic.Scene " +
                   (s.scene.path.empty() ? std::string("(no file)") : s.scene.path) + ">";
        });

    m.def(
        "backends",
        [] {
            py::dict d;
            d["cuda_built"] = cudaBackendBuilt();
            d["cuda_usable"] = cudaBackendUsable();
            d["device"] = cudaDeviceDescription();
            return d;
        },
        "What renderers this build has: cuda_built, cuda_usable (a device is present) and the "
        "device's description. Every call that renders takes backend=\"cpu\", \"cuda\" or "
        "\"auto\" (CUDA when usable).");
    m.def(
        "load_scene", [](py::handle path) { return loadScene(pathArg(path)); }, py::arg("path"),
        "Reads a scene file. Raises InputError naming the file and key for anything malformed.");
    m.def(
        "parse_scene",
        [](py::handle scene, py::handle path) {
            const nlohmann::json j = py::isinstance<py::str>(scene)
                                         ? parseJsonText(scene.cast<std::string>(), pathArg(path))
                                         : toJson(scene);
            return parseScene(j, pathArg(path));
        },
        py::arg("scene"), py::arg("path") = py::none(),
        "A scene from a dict (or JSON text). `path` is where it is said to live: relative paths "
        "in it (target image, surface file) resolve against that file's folder.");

    py::class_<Surface>(m, "Surface",
                        R"(A height field z(x, y) in mm (core/include/caustic/scene/surface.h):
a uniform cubic B-spline (the constructor's kind), a triangle mesh over a vertex grid or a grid
of planar facets (read from files or designed from scenes of those kinds; `kind` says which).
A B-spline has nx * ny control heights on a fixed grid over the aperture.
Control point (i, j) sits at (control_x[i], control_y[j]); the knots are uniform and unclamped,
knots_x[k] = x0 + (k - 3) * pitch_x, and the aperture is the parametric domain
[knots_x[3], knots_x[nx]].)")
        .def(
            py::init([](py::handle aperture, py::handle heights) {
                const auto a = aperture.cast<std::vector<double>>();
                if (a.size() != 4)
                    throw InputError("", "aperture", "expected (x0, x1, y0, y1) in mm");
                const auto h =
                    py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(heights);
                if (!h || h.ndim() != 2)
                    throw InputError("", "heights", "expected a 2-D array (ny, nx) in mm");
                nlohmann::json j = {
                    {"type", "bspline"},
                    {"aperture", {{"x", {a[0], a[1]}}, {"y", {a[2], a[3]}}}},
                    {"control_points", {h.shape(1), h.shape(0)}},
                    {"heights", std::vector<double>(h.data(), h.data() + h.size())}};
                return parseSurface(j, "");
            }),
            py::arg("aperture"), py::arg("heights"),
            "aperture (x0, x1, y0, y1) in mm; heights a (ny, nx) array in mm, [j, i] the "
            "height of control point (i, j)")
        .def_property_readonly("nx", &Surface::nx)
        .def_property_readonly("ny", &Surface::ny)
        .def_property_readonly("aperture",
                               [](const Surface& s) {
                                   const Aperture& a = s.aperture();
                                   return py::make_tuple(a.x0Mm, a.x1Mm, a.y0Mm, a.y1Mm);
                               })
        .def_property_readonly(
            "pitch", [](const Surface& s) { return py::make_tuple(s.grid().hxMm, s.grid().hyMm); },
            "(pitch_x, pitch_y) in mm")
        .def_property(
            "heights", [](const Surface& s) { return parametersToArray(s); },
            [](Surface& s, py::handle heights) {
                const auto h =
                    py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(heights);
                const bool facets = s.kind() == SurfaceKind::Facets;
                const std::string shape = (facets ? "(3, " : "(") + std::to_string(s.ny()) + ", " +
                                          std::to_string(s.nx()) + ")";
                if (!h || h.ndim() != (facets ? 3 : 2) || h.size() != s.controlCount() ||
                    h.shape(h.ndim() - 2) != s.ny() || h.shape(h.ndim() - 1) != s.nx())
                    throw InputError("", "heights", "expected a " + shape + " array in mm");
                for (py::ssize_t k = 0; k < h.size(); ++k)
                    if (!std::isfinite(h.data()[k]))
                        throw InputError("", "heights", "expected finite heights");
                std::copy(h.data(), h.data() + h.size(), s.heightsMm().begin());
            },
            "the parameters in mm (a copy; assign to change them): a B-spline's control heights "
            "or a mesh's vertex heights as a (ny, nx) array; a facet grid's (3, ny, nx) array of "
            "centre heights, rises along x and rises along y")
        .def_property_readonly(
            "kind", [](const Surface& s) { return std::string(surfaceKindName(s.kind())); },
            "\"bspline\", \"mesh\" or \"facets\" (docs/scene-format.md)")
        .def_property_readonly(
            "shading", [](const Surface& s) { return std::string(shadingName(s.grid().shading)); },
            "a mesh's shading, \"flat\" or \"smooth\" (\"flat\" for the other kinds)")
        .def_property_readonly(
            "control_x",
            [](const Surface& s) {
                std::vector<double> x(s.nx());
                for (int i = 0; i < s.nx(); ++i) x[i] = s.grid().controlXMm(i);
                return py::array_t<double>(py::ssize_t(x.size()), x.data());
            },
            "x of each control column (Greville abscissae), mm")
        .def_property_readonly(
            "control_y",
            [](const Surface& s) {
                std::vector<double> y(s.ny());
                for (int j = 0; j < s.ny(); ++j) y[j] = s.grid().controlYMm(j);
                return py::array_t<double>(py::ssize_t(y.size()), y.data());
            },
            "y of each control row (Greville abscissae), mm")
        .def_property_readonly(
            "knots_x",
            [](const Surface& s) {
                requireBSpline(s, "knots_x");
                std::vector<double> k(s.nx() + 4);
                for (int i = 0; i < int(k.size()); ++i)
                    k[i] = s.grid().x0Mm + (i - 3) * s.grid().hxMm;
                return py::array_t<double>(py::ssize_t(k.size()), k.data());
            },
            "the nx + 4 uniform unclamped knots along x, mm (each of multiplicity 1)")
        .def_property_readonly(
            "knots_y",
            [](const Surface& s) {
                requireBSpline(s, "knots_y");
                std::vector<double> k(s.ny() + 4);
                for (int i = 0; i < int(k.size()); ++i)
                    k[i] = s.grid().y0Mm + (i - 3) * s.grid().hyMm;
                return py::array_t<double>(py::ssize_t(k.size()), k.data());
            },
            "the ny + 4 uniform unclamped knots along y, mm (each of multiplicity 1)")
        .def(
            "evaluate",
            [](const Surface& s, py::array_t<double> x, py::array_t<double> y) {
                auto f = [&s](double xv, double yv) { return s.heightAt(xv, yv); };
                return py::vectorize(f)(x, y);
            },
            py::arg("x"), py::arg("y"),
            "z(x, y) in mm, elementwise (arrays broadcast); outside the aperture the border "
            "spans are continued")
        .def(
            "gradient",
            [](const Surface& s, double x, double y) {
                const HeightDerivatives d = s.evaluate(x, y);
                return py::make_tuple(d.zx, d.zy);
            },
            py::arg("x"), py::arg("y"), "(dz/dx, dz/dy) at one point")
        .def(
            "save", [](const Surface& s, py::handle path) { saveSurface(s, pathArg(path)); },
            py::arg("path"), "writes a surface file (atomically)")
        .def("to_dict", [](const Surface& s) { return fromJson(surfaceToJson(s)); })
        .def("copy", [](const Surface& s) { return s; })
        .def("__repr__", [](const Surface& s) {
            return "<caustic.Surface " + gridDescription(s.grid()) + ">";
        });

    m.def(
        "load_surface", [](py::handle path) { return loadSurface(pathArg(path)); }, py::arg("path"),
        "Reads a surface file (docs/scene-format.md).");

    m.def(
        "render",
        [](const LoadedScene& scene, py::handle surface, int samples, const std::string& splat,
           int threads, const std::string& backend) {
            const Surface s = surfaceFor(scene, surface, "surface");
            const Scene sc = withRenderOverrides(scene.scene, samples, splat);
            checkSceneWithSurface(sc, s);
            auto renderer =
                makeRenderer(sc, s.grid(), RenderSettings::fromScene(sc.render), threads, backend);
            Image img(sc.receiver.width, sc.receiver.height);
            {
                py::gil_scoped_release release;
                renderer->render(s.heightsMm().data(), 1, img.pixels.data());
            }
            return imageToArray(img);
        },
        py::arg("scene"), py::arg("surface") = py::none(), py::kw_only(), py::arg("samples") = 0,
        py::arg("splat") = "", py::arg("threads") = 0, py::arg("backend") = "auto",
        "The caustic a surface casts on the receiver: a (height, width) array of irradiance in "
        "W/mm^2, row 0 at the receiver's +y edge. surface None: the scene's initial surface. "
        "samples, splat: override the scene's render settings.");

    m.def(
        "load_target",
        [](const LoadedScene& scene) { return imageToArray(loadTarget(scene.scene).image); },
        py::arg("scene"),
        "The scene's target at the receiver's resolution, blurred as the scene says (relative "
        "values: design scales them to the flux the surface delivers).");
    m.def(
        "read_image",
        [](py::handle path, py::handle encoding) {
            ImageEncoding e = ImageEncoding::ByFormat;
            if (!encoding.is_none()) {
                const std::string s = py::isinstance<py::str>(encoding)
                                          ? encoding.cast<std::string>()
                                          : std::string(py::str(encoding));
                if (s != "srgb" && s != "linear")
                    throw InputError("", "encoding",
                                     "expected None, \"srgb\" or \"linear\", got " + s);
                e = s == "srgb" ? ImageEncoding::Srgb : ImageEncoding::Linear;
            }
            return imageToArray(readImageLuminance(pathArg(path), e).image);
        },
        py::arg("path"), py::arg("encoding") = py::none(),
        "An image file as a (height, width) array of linear luminance (row 0 the top of the "
        "picture), decoded as a target is (docs/scene-format.md): encoding None: 8-bit images "
        "are sRGB and are decoded, 16-bit and float ones are linear; \"srgb\" or \"linear\" "
        "override that.");
    m.def(
        "write_png",
        [](py::handle path, py::handle image, double white) {
            return writeViewablePng(pathArg(path), arrayToImage(image, "image"), white);
        },
        py::arg("path"), py::arg("image"), py::arg("white") = 0.0,
        "Writes a (height, width) array as an 8-bit sRGB PNG, as caustic writes its views: "
        "value / white clamped to [0, 1], sRGB-encoded (white <= 0: the 99.9th percentile). "
        "Returns the white used. read_image gives back min(value / white, 1) to within 8-bit "
        "quantisation.");
    m.def(
        "write_exr",
        [](py::handle path, py::handle image) {
            writeExr(pathArg(path), arrayToImage(image, "image"));
        },
        py::arg("path"), py::arg("image"), "Writes a (height, width) array as a float EXR.");
}

}  // namespace caustic::python

PYBIND11_MODULE(_caustic, m) {
    namespace cp = caustic::python;
    m.doc() = "caustic: freeform caustic surfaces (reflectors, refractors) from a target image";
    cp::registerErrors(m);
    cp::registerScene(m);
    cp::registerDesign(m);
    cp::registerExport(m);
    cp::registerTolerance(m);
}
