#include "caustic/export_options.h"

#include <cmath>

#include "caustic/base/error.h"
#include "caustic/base/json_view.h"

namespace caustic {

using detail::JsonView;

void parseExportSection(const nlohmann::json& section, const std::string& file, ExportOptions* o) {
    const JsonView e(section, file, "/export");
    e.onlyKeys({"solid", "back", "thickness", "min_thickness", "tool_radius", "max_slope",
                "chord_tolerance", "step_schema", "iges", "stl", "name"});
    if (e.has("solid")) o->solid = e.at("solid").boolean();
    if (e.has("back")) {
        o->back = e.at("back").oneOf({"flat", "shell"}) == std::string("flat") ? BackKind::Flat
                                                                               : BackKind::Shell;
        o->backFile = file;
        o->backKey = "/export/back";
    }
    if (e.has("thickness")) {
        o->thicknessMm = e.at("thickness").positive("a thickness in mm > 0");
        o->thicknessFile = file;
        o->thicknessKey = "/export/thickness";
    }
    if (e.has("min_thickness"))
        o->minThicknessMm = e.at("min_thickness").number(0, 1e6, "a thickness in mm >= 0");
    if (e.has("tool_radius"))
        o->toolRadiusMm = e.at("tool_radius").positive("a ball-end tool radius in mm > 0");
    if (e.has("max_slope")) {
        const JsonView s = e.at("max_slope");
        o->maxSlopeDeg = s.number(0, 90, "a slope limit in degrees in (0, 90]");
        if (!(o->maxSlopeDeg > 0)) s.fail("expected a slope limit in degrees in (0, 90], got 0");
    }
    if (e.has("chord_tolerance"))
        o->chordToleranceMm =
            e.at("chord_tolerance").number(1e-7, 10, "a tolerance in mm in [1e-7, 10]");
    if (e.has("step_schema"))
        o->stepSchema = e.at("step_schema").oneOf({"AP214", "AP242"}) == std::string("AP214")
                            ? StepSchema::AP214
                            : StepSchema::AP242;
    if (e.has("iges")) {
        const std::string m = e.at("iges").oneOf({"auto", "faces", "brep"});
        o->igesMode = m == "auto"    ? IgesMode::Auto
                      : m == "faces" ? IgesMode::Faces
                                     : IgesMode::BRep;
    }
    if (e.has("stl")) o->asciiStl = e.at("stl").oneOf({"binary", "ascii"}) == std::string("ascii");
    if (e.has("name")) o->productName = e.at("name").string();
}

void validateExportOptions(const ExportOptions& o, const std::string& source) {
    auto fail = [&](const char* key, const std::string& expected, double got) {
        throw InputError(source, key, expected + ", got " + std::to_string(got));
    };
    if (o.thicknessMm && !(std::isfinite(*o.thicknessMm) && *o.thicknessMm > 0))
        fail("thickness", "expected a thickness in mm > 0", *o.thicknessMm);
    if (!(std::isfinite(o.minThicknessMm) && o.minThicknessMm >= 0))
        fail("min_thickness", "expected a thickness in mm >= 0", o.minThicknessMm);
    if (o.toolRadiusMm && !(std::isfinite(*o.toolRadiusMm) && *o.toolRadiusMm > 0))
        fail("tool_radius", "expected a ball-end tool radius in mm > 0", *o.toolRadiusMm);
    if (!(o.maxSlopeDeg > 0 && o.maxSlopeDeg <= 90))
        fail("max_slope", "expected a slope limit in degrees in (0, 90]", o.maxSlopeDeg);
    if (!(o.chordToleranceMm >= 1e-7 && o.chordToleranceMm <= 10))
        fail("chord_tolerance", "expected a tolerance in mm in [1e-7, 10]", o.chordToleranceMm);
    if (o.maxTriangles < 12)
        fail("max_triangles", "expected at least 12 triangles", double(o.maxTriangles));
}

const char* toString(BackKind back) {
    return back == BackKind::Flat ? "flat" : "shell";
}

const char* toString(StepSchema schema) {
    return schema == StepSchema::AP214 ? "AP214" : "AP242";
}

}  // namespace caustic
