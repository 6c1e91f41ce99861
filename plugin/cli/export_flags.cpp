#include "export_flags.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "number_checks.h"

namespace caustic::cli {

void addExportFlags(CLI::App* cmd, ExportFlags* f) {
    cmd->add_option("--step", f->outputs.step, "STEP file (AP214 unless --ap242), millimetres");
    cmd->add_option("--iges", f->outputs.iges, "IGES file, millimetres");
    cmd->add_option("--stl", f->outputs.stl, "STL mesh of the part (binary unless --ascii-stl)");
    cmd->add_option("--obj", f->outputs.obj, "OBJ mesh of the part");
    cmd->add_option("--ply", f->outputs.ply, "PLY mesh of the part (binary)");
    cmd->add_option("--report", f->outputs.report, "manufacturability report (JSON)");
    cmd->add_flag("--solid", f->solid,
                  "STEP and IGES hold the closed part, not the face alone (meshes always do)");
    f->thickness = cmd->add_option("--thickness", f->thicknessMm,
                                   "part thickness in mm: flat back, along z from the face's "
                                   "farthest point; shell, along the normal")
                       ->check(realNumber(0, 1e6, true, "a thickness in mm > 0"));
    cmd->add_option("--back", f->back,
                    "flat (a flat back plane) or shell (the face offset along its normal); "
                    "default flat for refractors, shell for mirrors")
        ->check(CLI::IsMember({"flat", "shell"}));
    f->minThickness = cmd->add_option("--min-thickness", f->minThicknessMm,
                                      "warn when the part is thinner (mm, default 2)")
                          ->check(realNumber(0, 1e6, false, "a thickness in mm >= 0"));
    f->toolRadius = cmd->add_option("--tool-radius", f->toolRadiusMm,
                                    "ball-end mill radius in mm, checked against the smallest "
                                    "concave radius of curvature")
                        ->check(realNumber(0, 1e6, true, "a tool radius in mm > 0"));
    f->maxSlope = cmd->add_option("--max-slope", f->maxSlopeDeg,
                                  "warn when the face is steeper (degrees, default 60)")
                      ->check(realNumber(0, 90, true, "a slope in degrees in (0, 90]"));
    f->chordTolerance = cmd->add_option("--chord-tolerance", f->chordToleranceMm,
                                        "largest mesh-to-surface distance in mm (default 0.001)")
                            ->check(realNumber(1e-7, 10, false, "a tolerance in mm in [1e-7, 10]"));
    cmd->add_flag("--ap242", f->ap242, "write STEP AP242 instead of AP214");
    cmd->add_flag("--ascii-stl", f->asciiStl, "write ASCII STL instead of binary");
    cmd->add_option("--iges-mode", f->igesMode,
                    "faces (trimmed surfaces), brep (a solid B-rep) or auto (brep for --solid)")
        ->check(CLI::IsMember({"auto", "faces", "brep"}));
    cmd->add_option("--name", f->name,
                    "product name in the STEP and IGES files (default: the scene's name)");
}

ExportOptions exportOptionsFor(const LoadedScene& scene, const ExportFlags& f,
                               const std::string& surfacePath) {
    ExportOptions o;
    if (scene.raw.contains("export")) parseExportSection(scene.raw["export"], scene.scene.path, &o);
    if (f.solid) o.solid = true;
    if (!f.back.empty()) {
        o.back = f.back == "flat" ? BackKind::Flat : BackKind::Shell;
        o.backFile.clear();
        o.backKey = "--back";
    }
    if (f.thickness->count() > 0) {
        o.thicknessMm = f.thicknessMm;
        o.thicknessFile.clear();
        o.thicknessKey = "--thickness";
    }
    if (f.minThickness->count() > 0) o.minThicknessMm = f.minThicknessMm;
    if (f.toolRadius->count() > 0) o.toolRadiusMm = f.toolRadiusMm;
    if (f.maxSlope->count() > 0) o.maxSlopeDeg = f.maxSlopeDeg;
    if (f.chordTolerance->count() > 0) o.chordToleranceMm = f.chordToleranceMm;
    if (f.ap242) o.stepSchema = StepSchema::AP242;
    if (f.asciiStl) o.asciiStl = true;
    if (!f.igesMode.empty())
        o.igesMode = f.igesMode == "auto"    ? IgesMode::Auto
                     : f.igesMode == "faces" ? IgesMode::Faces
                                             : IgesMode::BRep;
    if (!f.name.empty()) o.productName = f.name;
    if (o.productName.empty() && scene.raw.contains("name") && scene.raw["name"].is_string())
        o.productName = scene.raw["name"].get<std::string>();
    if (o.productName.empty()) o.productName = std::filesystem::path(surfacePath).stem().string();
    o.outputs = f.outputs;
    return o;
}

}  // namespace caustic::cli
