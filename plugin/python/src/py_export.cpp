// export(): the exact B-spline as STEP/IGES, closed meshes and the manufacturability report,
// through cad_export (the code `caustic export` runs).
#include "bindings.h"
#include "caustic/base/error.h"

#if CAUSTIC_HAVE_CAD
#include "caustic/cad_export.h"
#endif

namespace caustic::python {

#if CAUSTIC_HAVE_CAD

namespace {

py::object exportSurfaceFn(const Surface& surface, const LoadedScene& scene,
                           const py::kwargs& kwargs) {
    ExportOptions o;
    if (scene.raw.contains("export")) parseExportSection(scene.raw["export"], scene.scene.path, &o);
    // Output paths and options come as keywords; options use the scene's "export" keys.
    nlohmann::json section = nlohmann::json::object();
    for (const auto& [key, value] : kwargs) {
        const std::string k = py::str(key);
        std::string* path = k == "step"     ? &o.outputs.step
                            : k == "iges"   ? &o.outputs.iges
                            : k == "stl"    ? &o.outputs.stl
                            : k == "obj"    ? &o.outputs.obj
                            : k == "ply"    ? &o.outputs.ply
                            : k == "report" ? &o.outputs.report
                                            : nullptr;
        if (path)
            *path = pathArg(value);
        else if (!value.is_none())
            section[k] = toJson(value);
    }
    try {
        parseExportSection(section, "", &o);
    } catch (const InputError& e) {
        // Name the keyword, not the scene section the parser thinks it reads.
        std::string key = e.pointer();
        if (key.rfind("/export/", 0) == 0) key = key.substr(8);
        if (key == "/export") key = "options";
        throw InputError("", key,
                         e.expected() +
                             " (keywords: step, iges, stl, obj, ply, report and the scene's "
                             "\"export\" keys)");
    }
    if (section.contains("thickness")) {
        o.thicknessFile.clear();
        o.thicknessKey = "thickness";
    }
    if (section.contains("back")) {
        o.backFile.clear();
        o.backKey = "back";
    }
    if (o.productName.empty() && scene.raw.contains("name") && scene.raw["name"].is_string())
        o.productName = scene.raw["name"].get<std::string>();
    if (o.productName.empty()) o.productName = "caustic surface";
    checkSurfaceFitsScene(surface, scene.scene, "surface");
    checkExportableSurface(surface, "surface");
    ManufacturabilityReport r;
    {
        py::gil_scoped_release release;
        r = exportSurface(surface, scene.scene, o);
    }
    return fromJson(caustic::toJson(r));
}

}  // namespace

void registerExport(py::module_& m) {
    m.attr("has_cad") = true;
    m.def("export", &exportSurfaceFn, py::arg("surface"), py::arg("scene"),
          R"(Writes the surface as CAD files: `caustic export` (docs/cad-export.md).

Keywords: step, iges, stl, obj, ply, report (paths; the report is JSON), and the scene's
"export" keys over its own section: solid (bool), back ("flat" or "shell"), thickness,
min_thickness, tool_radius (mm), max_slope (degrees), chord_tolerance (mm),
step_schema ("AP214" or "AP242"), iges ("auto", "faces", "brep"), stl ("binary", "ascii"),
name. Everything is checked before a file is written; each file is written atomically.
Returns the manufacturability report as a dict.)");
}

#else

void registerExport(py::module_& m) {
    m.attr("has_cad") = false;
    m.def(
        "export",
        [](py::args, py::kwargs) {
            throw InputError("", "export",
                             "this build has no CAD support (configure with "
                             "-DCAUSTIC_WITH_CAD=ON: OpenCASCADE and OpenMesh)");
        },
        "CAD export (not in this build).");
}

#endif

}  // namespace caustic::python
