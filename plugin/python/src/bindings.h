// What the binding files share: conversions between Python objects and the engine's types,
// and the registration function of each part of the module.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "caustic/base/image.h"
#include "caustic/render/renderer.h"
#include "caustic/scene/scene.h"
#include "caustic/scene/scene_io.h"
#include "caustic/scene/surface.h"

namespace caustic::python {

namespace py = pybind11;

// JSON through Python's json module: dicts, lists, numbers, strings, bools and None.
nlohmann::json toJson(py::handle obj);
py::object fromJson(const nlohmann::json& j);

// os.fspath(obj) for str and path-like objects; "" for None.
std::string pathArg(py::handle obj);

// An image as a (height, width) float64 array: row 0 at the receiver's +y edge, columns from
// -x to +x (image.h's layout), values as they are (W/mm^2 for renders).
py::array_t<double> imageToArray(const Image& img);
// A 2-D array (height, width) of finite numbers as an Image; `what` names it in errors.
Image arrayToImage(py::handle array, const std::string& what);

// Control heights as a (ny, nx) array: element [j, i] is control point (i, j), x fastest in
// memory as in the engine. Of a facet grid's parameters, the first block: its heights.
py::array_t<double> heightsToArray(const std::vector<double>& heightsMm, int nx, int ny);

// The surface a call was given (a Surface, or None for the scene's initial surface), checked
// to fit the scene; `what` names it in errors.
Surface surfaceFor(const LoadedScene& scene, py::handle surface, const std::string& what);

// The scene with the render overrides a call was given (samples <= 0, splat "": the scene's).
Scene withRenderOverrides(const Scene& scene, int samplesPerPatch, const std::string& splat);

// The renderer of a call (backend.h): backend "cpu", "cuda" or "auto"; threads for the CPU.
std::unique_ptr<Renderer> makeRenderer(const Scene& scene, const SurfaceGrid& grid,
                                       const RenderSettings& settings, int threads,
                                       const std::string& backend);

// Raised by tolerance() (and any call that cannot keep a partial result) when cancelled.
struct Cancelled {};

void registerErrors(py::module_& m);
void registerScene(py::module_& m);
void registerDesign(py::module_& m);
void registerExport(py::module_& m);
void registerTolerance(py::module_& m);

}  // namespace caustic::python
