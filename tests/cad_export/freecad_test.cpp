// A real CAD client: FreeCAD (freecadcmd, headless) imports our STEP and IGES files as valid
// solids of the right volume. One freecadcmd run checks every file.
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
    std::ofstream(dir / "cases.json") << cases.dump(1);

    const std::string script = test::sourcePath("tests/cad_export/freecad_check.py");
    const std::string cmd = "CAUSTIC_FREECAD_CASES=" + (dir / "cases.json").string() +
                            " CAUSTIC_FREECAD_RESULTS=" + (dir / "results.json").string() + " " +
                            CAUSTIC_FREECADCMD + " -c \"exec(open('" + script + "').read())\"";
    const test::Run r = test::runCommand(cmd, dir);
    ASSERT_TRUE(fs::exists(dir / "results.json")) << r.out << r.err;
    const json results = json::parse(test::slurp(dir / "results.json"));
    ASSERT_EQ(results.size(), cases.size());
    for (const json& res : results) {
        EXPECT_TRUE(res["ok"].get<bool>()) << res.dump(1);
        std::printf("[ figures  ] FreeCAD %s: %s valid=%d volume=%s\n",
                    fs::path(res["path"].get<std::string>()).filename().c_str(),
                    res.value("shape_type", "?").c_str(), res.value("valid", false) ? 1 : 0,
                    res.contains("volume_mm3") ? res["volume_mm3"].dump().c_str() : "-");
    }
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    fs::remove_all(dir);
}

}  // namespace
}  // namespace caustic
