// What `caustic export` (and every other front end that exports) can be asked for: the
// part to make, the file formats, the manufacturing limits to check, and where to write.
// The scene's optional "export" section holds the same settings (docs/cad-export.md);
// command-line flags override it. No CAD library is needed to read or hold these.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace caustic {

// What lies behind the freeform face.
//  Flat:  a flat back plane parallel to z = 0 and planar side walls (a lens blank, or a
//         mirror milled from a block); thickness is measured along z from the back plane
//         to the farthest point of the face.
//  Shell: the face offset along its normal by the thickness, joined by side walls (a mirror
//         shell of constant normal thickness).
enum class BackKind { Flat, Shell };

enum class StepSchema { AP214, AP242 };

// IGES representation of the B-rep: Faces writes trimmed surfaces (entities 144 around
// 128: what legacy CAM reads), BRep writes a manifold solid B-rep object (entity 186).
// Auto: BRep for a solid, Faces for the face alone.
enum class IgesMode { Auto, Faces, BRep };

// Output paths; an empty path is not written.
struct ExportOutputs {
    std::string step, iges, stl, obj, ply, report;
    bool any() const {
        return !(step.empty() && iges.empty() && stl.empty() && obj.empty() && ply.empty() &&
                 report.empty());
    }
};

struct ExportOptions {
    // The part. STEP and IGES hold the face alone unless `solid`; meshes always describe
    // the closed part (a mesh of an open face is no part a machine can make).
    bool solid = false;
    // Default: Flat for refractors, Shell for mirrors; always Flat for a mesh or a facet grid
    // (a shell is refused for them: the offset of a faceted face is not built).
    std::optional<BackKind> back;
    std::optional<double> thicknessMm;    // default: the thinnest part meeting minThicknessMm
    double minThicknessMm = 2.0;          // a thinner part gets a warning
    std::optional<double> toolRadiusMm;   // ball-end mill radius; checked against curvature
    double maxSlopeDeg = 60.0;            // a steeper face gets a warning
    double chordToleranceMm = 1e-3;       // largest mesh-to-surface distance
    long long maxTriangles = 50'000'000;  // a finer mesh is refused (InputError)

    // Where the thickness came from, for error messages: {file, JSON pointer} for the
    // scene's section, {"", "--thickness"} for the flag, {"", "thickness"} otherwise.
    std::string thicknessFile, thicknessKey = "thickness";
    std::string backFile, backKey = "back";  // likewise for the back

    // Files.
    StepSchema stepSchema = StepSchema::AP214;
    IgesMode igesMode = IgesMode::Auto;
    bool asciiStl = false;
    std::string productName;  // default: the scene's "name", else the surface file's stem

    ExportOutputs outputs;
};

// Reads the scene's "export" section (an object; `file` and the pointer "/export" name it
// in errors) into `options`, leaving unset keys alone. Raises InputError on unknown keys
// and out-of-range values.
void parseExportSection(const nlohmann::json& section, const std::string& file,
                        ExportOptions* options);

// Raises InputError (naming `source`, e.g. "--thickness" or the scene file) unless every
// number is finite and in range.
void validateExportOptions(const ExportOptions& options, const std::string& source);

const char* toString(BackKind back);
const char* toString(StepSchema schema);

}  // namespace caustic
