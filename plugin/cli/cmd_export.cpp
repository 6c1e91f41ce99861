// caustic export SURFACE --scene SCENE [--step F] [--iges F] [--stl F] [--obj F] [--ply F]
//   [--solid] [--thickness T] [--tool-radius R] [--ap242] [--ascii-stl] [--report F.json]
#include <cstdio>
#include <memory>
#include <string>

#include "caustic/base/error.h"
#include "commands.h"

#if CAUSTIC_HAVE_CAD
#include "caustic/cad_export.h"
#include "caustic/scene/scene_io.h"
#include "export_flags.h"
#endif

namespace caustic::cli {

#if CAUSTIC_HAVE_CAD

namespace {

struct ExportArgs {
    std::string surface, scene;
    ExportFlags flags;
};

void runExport(const ExportArgs& a) {
    if (!a.flags.outputs.any())
        throw InputError("", "export",
                         "expected at least one output: --step, --iges, --stl, --obj, --ply "
                         "or --report");
    const LoadedScene scene = loadScene(a.scene);
    const Surface surface = loadSurface(a.surface);
    checkSurfaceFitsScene(surface, scene.scene, a.surface);
    checkExportableSurface(surface, a.surface);
    const ExportOptions options = exportOptionsFor(scene, a.flags, a.surface);
    const ManufacturabilityReport r = exportSurface(surface, scene.scene, options);
    std::printf("%s", toText(r).c_str());
    const std::pair<const char*, const std::string*> files[] = {
        {"STEP", &r.files.step}, {"IGES", &r.files.iges}, {"STL", &r.files.stl},
        {"OBJ", &r.files.obj},   {"PLY", &r.files.ply},   {"report", &r.files.report}};
    for (const auto& [what, path] : files)
        if (!path->empty()) std::printf("wrote        %s (%s)\n", path->c_str(), what);
    std::printf("time         %.3f s (analysis %.3f", r.secondsTotal, r.secondsAnalysis);
    if (r.mesh)
        std::printf(", mesh %.3f, mesh files %.3f", r.mesh->secondsBuild, r.mesh->secondsWrite);
    if (r.brep) {
        std::printf(", b-rep %.3f", r.brep->secondsBuild);
        if (!r.files.step.empty()) std::printf(", STEP %.3f", r.brep->secondsStep);
        if (!r.files.iges.empty()) std::printf(", IGES %.3f", r.brep->secondsIges);
    }
    std::printf(")\n");
}

}  // namespace

void addExportCommand(CLI::App& app) {
    auto args = std::make_shared<ExportArgs>();
    CLI::App* cmd =
        app.add_subcommand("export",
                           "write a surface as STEP/IGES (exact B-spline) and meshes, with a "
                           "manufacturability report");
    cmd->add_option("surface", args->surface, "surface file (JSON, docs/scene-format.md)")
        ->required();
    cmd->add_option("--scene", args->scene, "the scene the surface was designed for")->required();
    addExportFlags(cmd, &args->flags);
    cmd->callback([args] { runExport(*args); });
}

#else

void addExportCommand(CLI::App& app) {
    CLI::App* cmd = app.add_subcommand("export", "CAD export (not in this build)");
    cmd->allow_extras();
    cmd->callback([] {
        throw InputError("", "export",
                         "this build has no CAD support (configure with -DCAUSTIC_WITH_CAD=ON: "
                         "OpenCASCADE and OpenMesh)");
    });
}

#endif

}  // namespace caustic::cli
