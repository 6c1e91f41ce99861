// The design folder (docs/design.md), as every front end writes it: `caustic design`, the
// Python module's design() and the FreeCAD workbench all end a run with writeDesignFolder, so
// that `caustic render`, `caustic export` and the tolerance study read any of them the same.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "caustic/base/image.h"
#include "caustic/design/design.h"
#include "caustic/render/renderer.h"
#include "caustic/scene/geometry_error.h"
#include "caustic/scene/scene.h"
#include "caustic/target_io.h"

namespace caustic {

// The files of a design folder, in the order they are written.
const std::vector<std::string>& designFolderFiles();

// The design files (of designFolderFiles()) that `folder` already holds, in that order.
std::vector<std::string> existingDesignFiles(const std::string& folder);

// Raises InputError unless a design can be written to `folder`: a folder that holds no
// design yet (or one, when `overwrite`), or a folder that can be made. Every file of it must
// be writable. Called before a run, so that a long design never ends on an unwritable folder
// and never replaces an earlier design by mistake; creates nothing (writeDesignFolder makes
// the folder), so a run refused on its input leaves nothing behind. `overwriteHint` says in
// the error how to allow the overwrite: "--force", "force=True".
void prepareDesignFolder(const std::string& folder, bool overwrite,
                         const std::string& overwriteHint);

// convergence.csv: the header, and one row per progress record (with the three geometry
// columns when `geometry` is given: reconstruction runs against a known surface).
std::string convergenceCsvHeader(bool withGeometry);
std::string convergenceCsvRow(const ProgressRecord& r, const GeometryError* geometry);

struct DesignFolderContent {
    // The scene file as given: summary.json records it relative to the folder (its target
    // image too), the plot's title names the file.
    const std::string& scenePath;
    const nlohmann::json& rawScene;  // the scene file as read
    const Scene& scene;              // the scene as designed (render flags applied)
    const RenderSettings& settings;
    const DesignConfig& config;
    const DesignOutcome& outcome;
    const LoadedTarget& target;    // how the scene's target was read (summary.json's "target")
    std::string convergenceCsv{};  // the whole file; empty: built from outcome.records
    nlohmann::json extraSummary = nlohmann::json::object();  // merged into summary.json
};

struct DesignFolderWritten {
    Image caustic;           // the best surface's caustic, W/mm^2
    nlohmann::json summary;  // summary.json as written
    bool convergencePlot = false;
    std::string plotOutput;  // the plot script's output when it failed
};

// Renders the best surface with `renderer` (made for content.scene) and writes every file of
// designFolderFiles(), each atomically, making the folder when it is missing. The scene.json
// written is self-contained: its surface.init is surface.json and its target.image is
// target.exr. caustic.png and target.png share one white, the larger of the two images' peaks,
// so neither clips and each reads back as its EXR divided by that white (to within 8-bit
// quantisation).
DesignFolderWritten writeDesignFolder(const std::string& folder, const DesignFolderContent& content,
                                      Renderer& renderer);

}  // namespace caustic
