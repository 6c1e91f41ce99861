// tolerance(): the milling-tolerance Monte Carlo study of a design folder and its report
// (`caustic tolerance DESIGN_DIR -o REPORT_DIR`, docs/tolerance.md).
#include "bindings.h"
#include "caustic/base/error.h"

#if CAUSTIC_HAVE_TOLERANCE
#include "caustic/base/file_util.h"
#include "caustic/design_folder.h"
#include "caustic/tolerance_report.h"
#include "caustic/tolerance_study.h"
#endif

namespace caustic::python {

#if CAUSTIC_HAVE_TOLERANCE

namespace {

py::object tolerance(py::handle designArg, py::handle outputDir, int samples, int threads,
                     const std::string& backend, py::handle progress, py::handle cancel,
                     const py::kwargs& kwargs) {
    const DesignFolder design = loadDesignFolder(pathArg(designArg));
    ToleranceOptions o;
    readToleranceSection(design.loaded.raw, design.scenePath, &o);
    // Keywords use the keys of the scene's "tolerance" section, over it.
    nlohmann::json section = nlohmann::json::object();
    for (const auto& [key, value] : kwargs)
        if (!value.is_none()) section[py::str(key).cast<std::string>()] = toJson(value);
    try {
        readToleranceSection(nlohmann::json{{"tolerance", section}}, "", &o);
    } catch (const InputError& e) {
        std::string key = e.pointer();
        if (key.rfind("/tolerance/", 0) == 0) key = key.substr(11);
        throw InputError("", key, e.expected());
    }
    if (o.sweepMm.empty()) o.sweepTrials = 0;
    o.threads = threads;
    checkStudyBounds(o, design.surface.grid(), design.scenePath);
    const std::string out = pathArg(outputDir);
    // Checked now, made only when the report is written: a cancelled study leaves nothing.
    if (!out.empty()) checkFolderWritable(out);

    // Trials render at twice the design's samples unless told otherwise (as the command).
    const Scene& designScene = design.loaded.scene;
    const int spp = samples > 0             ? samples
                    : o.samplesPerPatch > 0 ? o.samplesPerPatch
                                            : 2 * designScene.render.samplesPerPatch;
    const Scene scene = withRenderOverrides(designScene, spp, "");
    auto renderer = makeRenderer(scene, design.surface.grid(),
                                 RenderSettings::fromScene(scene.render), threads, backend);
    py::object stop = py::none();
    if (!cancel.is_none())
        stop = py::hasattr(cancel, "is_set") ? cancel.attr("is_set")
                                             : py::reinterpret_borrow<py::object>(cancel);
    const py::object onProgress = py::reinterpret_borrow<py::object>(progress);

    // The study calls progress between batches, outside its parallel loops: a callback that
    // raises, or a cancel, unwinds the study from there.
    std::optional<py::error_already_set> failure;
    const ToleranceProgress cb = [&](int done, int total, const char* phase) {
        py::gil_scoped_acquire acquire;
        try {
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            if (!onProgress.is_none()) onProgress(done, total, phase);
            if (!stop.is_none() && py::bool_(stop())) throw Cancelled{};
        } catch (py::error_already_set& e) {
            failure.emplace(std::move(e));
            throw Cancelled{};
        }
    };
    std::optional<ToleranceResult> result;
    try {
        py::gil_scoped_release release;
        result.emplace(runToleranceStudy(*renderer, design, o, cb));
        if (!out.empty()) writeToleranceReport(*result, design, out);
    } catch (const Cancelled&) {
        if (failure) throw std::move(*failure);
        throw;
    }
    return py::module_::import("json").attr("loads")(toleranceReportJson(*result, design));
}

}  // namespace

void registerTolerance(py::module_& m) {
    m.attr("has_tolerance") = true;
    m.def("tolerance", &tolerance, py::arg("design"), py::arg("output_dir") = py::none(),
          py::kw_only(), py::arg("samples") = 0, py::arg("threads") = 0,
          py::arg("backend") = "auto", py::arg("progress") = py::none(),
          py::arg("cancel") = py::none(),
          R"(The milling-tolerance Monte Carlo study of a design folder: `caustic tolerance`.

design: a design folder (as design() or `caustic design` writes it) or its scene file.
output_dir: write the report folder there (report.html, report.json, trials.csv, images/,
  surfaces/). Keywords use the scene's "tolerance" keys (docs/tolerance.md), e.g.
  precision_mm=[0.02], trials=200, model="correlated", correlation_length_mm=10,
  spec=["relrms<=0.1"], sweep_mm=[...], seed=0.
samples: samples per patch of each render (default twice the design's).
progress(done, total, phase): called between batches of renders.
cancel: a callable returning True, or a threading.Event: raises Cancelled (nothing written).
Returns report.json as a dict.)");
}

#else

void registerTolerance(py::module_& m) {
    m.attr("has_tolerance") = false;
    m.def(
        "tolerance",
        [](py::args, py::kwargs) {
            throw InputError("", "tolerance",
                             "this build has no tolerance study (the tolerance/ module)");
        },
        "The milling-tolerance study (not in this build).");
}

#endif

}  // namespace caustic::python
