// The export options as command-line flags, shared by every command that exports
// (`caustic export`, and `caustic design` when it writes CAD files).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "caustic/export_options.h"
#include "caustic/scene/scene_io.h"

namespace caustic::cli {

struct ExportFlags {
    ExportOutputs outputs;
    bool solid = false, ap242 = false, asciiStl = false;
    double thicknessMm = 0, minThicknessMm = 0, toolRadiusMm = 0, maxSlopeDeg = 0,
           chordToleranceMm = 0;
    std::string back, igesMode, name;
    // The options CLI11 registered, to tell "given" from "default".
    CLI::Option *thickness = nullptr, *minThickness = nullptr, *toolRadius = nullptr,
                *maxSlope = nullptr, *chordTolerance = nullptr;
};

void addExportFlags(CLI::App* cmd, ExportFlags* flags);

// The scene's "export" section, then the flags over it. `surfacePath` names the part when
// neither the flags nor the scene do.
ExportOptions exportOptionsFor(const LoadedScene& scene, const ExportFlags& flags,
                               const std::string& surfacePath);

}  // namespace caustic::cli
