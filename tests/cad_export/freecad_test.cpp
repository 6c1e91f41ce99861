// A real CAD client: FreeCAD (freecadcmd, headless) imports our STEP and IGES files as valid
// solids of the right volume, and the STL of a mesh or facet part as a closed mesh that makes
// a valid solid. One freecadcmd run per test checks every file.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cad_fixtures.h"
#include "caustic/cad_export.h"

namespace caustic {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Runs freecad_check.py on `cases` in one freecadcmd; returns its results, one per case.
json runFreeCad(const json& cases, const fs::path& dir, int* code) {
    std::ofstream(dir / "cases.json") << cases.dump(1);
    const std::string script = test::sourcePath("tests/cad_export/freecad_check.py");
    const std::string cmd = "CAUSTIC_FREECAD_CASES=" + (dir / "cases.json").string() +
                            " CAUSTIC_FREECAD_RESULTS=" + (dir / "results.json").string() + " " +
                            CAUSTIC_FREECADCMD + " -c \"exec(open('" + script + "').read())\"";
    const test::Run r = test::runCommand(cmd, dir);
    *code = r.code;
    EXPECT_TRUE(fs::exists(dir / "results.json")) << r.out << r.err;
    if (!fs::exists(dir / "results.json")) return json::array();
    return json::parse(test::slurp(dir / "results.json"));
}

void expectAllOk(const json& cases, const json& results) {
    ASSERT_EQ(results.size(), cases.size());
    for (const json& res : results) {
        EXPECT_TRUE(res["ok"].get<bool>()) << res.dump(1);
        std::printf("[ figures  ] FreeCAD %s: %s valid=%d closed=%d volume=%s\n",
                    fs::path(res["path"].get<std::string>()).filename().c_str(),
                    res.value("shape_type", "?").c_str(), res.value("valid", false) ? 1 : 0,
                    res.value("closed", false) ? 1 : 0,
                    res.contains("volume_mm3") ? res["volume_mm3"].dump().c_str() : "-");
    }
}

TEST(CadFreeCad, ImportsOurStepAndIgesAsValidSolids) {
    ASSERT_STRNE(CAUSTIC_FREECADCMD, "")
        << "freecadcmd not found: install freecad (scripts/install-deps.sh)";
    const fs::path dir = test::freshDir();
    json cases = json::array();
    auto add = [&](const char* stem, const Surface& s, const Scene& scene, bool solid,
                   double thickness, StepSchema schema) {
        ExportOptions o;
        o.solid = solid;
        o.thicknessMm = thickness;
        o.stepSchema = schema;
        o.outputs.step = (dir / (std::string(stem) + ".step")).string();
        o.outputs.iges = (dir / (std::string(stem) + ".iges")).string();
        const ManufacturabilityReport r = exportSurface(s, scene, o);
        for (const std::string& path : {o.outputs.step, o.outputs.iges})
            cases.push_back({{"path", path},
                             {"shape", solid ? "Solid" : "Face"},
                             {"volume_mm3", solid ? json(r.volumeMm3) : json(nullptr)},
                             // FreeCAD's Volume integrates a shell's offset face coarsely
                             // (measured: 8e-7 of the volume); flat parts it gets to 2e-7.
                             {"rel_tol", r.part.back == BackKind::Flat ? 1e-6 : 1e-5}});
    };
    add("lens_blank", test::waterSurface(), test::waterScene().scene, true, 6, StepSchema::AP214);
    add("mirror_shell", test::reflectorSurface(), test::reflectorScene().scene, true, 3,
        StepSchema::AP242);
    add("water_face", test::waterSurface(), test::waterScene().scene, false, 6, StepSchema::AP214);
    int code = -1;
    const json results = runFreeCad(cases, dir, &code);
    expectAllOk(cases, results);
    EXPECT_EQ(code, 0);
    fs::remove_all(dir);
}

TEST(CadFreeCad, ImportsMeshAndFacetPartsAsValidSolidsOfTheAnalyticVolume) {
    // STEP, IGES and STL of the 9 x 7 mesh and the 6 x 5 facet grid, the material below and
    // above the face: one valid closed solid of planar faces each, of the analytic volume (the
    // design's, to 1e-6; the saddle reliefs take ~1e-8 of it), and a closed, manifold STL.
    // The face alone (not --solid) is an open shell of planar faces.
    ASSERT_STRNE(CAUSTIC_FREECADCMD, "")
        << "freecadcmd not found: install freecad (scripts/install-deps.sh)";
    const fs::path dir = test::freshDir();
    json cases = json::array();
    auto add = [&](const std::string& stem, const Surface& s, bool above, bool solid) {
        Scene scene = test::sceneFor(s, test::waterScene().scene);
        if (above) {
            scene.material.ior = 1.0;
            scene.material.iorOutside = 1.5;
        }
        ExportOptions o;
        o.solid = solid;
        o.thicknessMm = 6;
        o.outputs.step = (dir / (stem + ".step")).string();
        o.outputs.iges = (dir / (stem + ".iges")).string();
        if (solid) o.outputs.stl = (dir / (stem + ".stl")).string();
        const ManufacturabilityReport r = exportSurface(s, scene, o);
        const double exact = test::analyticVolume(s, r.part.backZMm, r.part.side);
        for (const std::string& path : {o.outputs.step, o.outputs.iges})
            cases.push_back({{"path", path},
                             {"shape", solid ? "Solid" : "Shell"},
                             {"faces", "planar"},
                             {"face_count", r.brep->faces},
                             {"volume_mm3", exact},
                             {"rel_tol", 1e-6}});
        if (solid)
            cases.push_back({{"path", o.outputs.stl},
                             {"shape", "Solid"},
                             {"face_count", r.mesh->triangles},
                             {"volume_mm3", exact},
                             {"rel_tol", 1e-6}});
    };
    add("mesh", test::noisyMesh(), false, true);
    add("mesh_above", test::noisyMesh(), true, true);
    add("facets", test::randomFacets(), false, true);
    add("facets_above", test::randomFacets(), true, true);
    add("mesh_face", test::noisyMesh(), false, false);
    add("facets_face", test::randomFacets(), false, false);
    int code = -1;
    const json results = runFreeCad(cases, dir, &code);
    expectAllOk(cases, results);
    EXPECT_EQ(code, 0);
    fs::remove_all(dir);
}

}  // namespace
}  // namespace caustic
