// `caustic export` as a user meets it: every format written, the scene's export section and
// the flags, mesh and facet design folders with the checks of their kind, and bad input
// refused with one line and exit code 2, nothing written.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "cad_fixtures.h"

namespace caustic {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string bin() {
    return CAUSTIC_BIN;
}

std::set<std::string> listing(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
}

json readJson(const fs::path& p) {
    return json::parse(test::slurp(p));
}

void writeJson(const fs::path& p, const json& j) {
    std::ofstream(p) << j.dump(1);
}

TEST(CadCli, ExportsEveryFormatWithAReport) {
    const fs::path dir = test::freshDir();
    const std::string water = test::sourcePath("samples/water/");
    const test::Run r2 = test::runCommand(
        "cd " + dir.string() + " && " + bin() + " export " + water +
            "ripple_surface.json --scene " + water + "scene.json" +
            " --step a.step --iges a.iges --stl a.stl --obj a.obj --ply a.ply --report a.json" +
            " --solid --tool-radius 5",
        dir);
    ASSERT_EQ(r2.code, 0) << r2.err;
    EXPECT_EQ(listing(dir),
              (std::set<std::string>{"a.step", "a.iges", "a.stl", "a.obj", "a.ply", "a.json"}));
    EXPECT_NE(r2.out.find("lens blank"), std::string::npos) << r2.out;
    const json rep = readJson(dir / "a.json");
    EXPECT_EQ(rep["part"]["kind"], "lens blank");
    EXPECT_EQ(rep["part"]["material_side"], "below");
    EXPECT_TRUE(rep["brep"]["valid"].get<bool>());
    EXPECT_EQ(rep["brep"]["solids"], 1);
    EXPECT_TRUE(rep["mesh"]["ok"].get<bool>());
    EXPECT_LE(rep["mesh"]["max_deviation_mm"].get<double>(), 1e-3);
    EXPECT_EQ(rep["mesh"]["boundary_edges"], 0);
    EXPECT_EQ(rep["mesh"]["euler_characteristic"], 2);
    EXPECT_NEAR(rep["brep"]["volume_mm3"].get<double>(), rep["part"]["volume_mm3"].get<double>(),
                1e-9 * rep["part"]["volume_mm3"].get<double>());
    EXPECT_TRUE(rep["min_concave_radius_mm"]["ok"].get<bool>());
    EXPECT_TRUE(rep["warnings"].empty());
    // Binary STL by default: 80-byte header, count, 50 bytes per triangle.
    EXPECT_EQ(fs::file_size(dir / "a.stl"), 84 + 50 * rep["mesh"]["triangles"].get<std::size_t>());
    fs::remove_all(dir);
}

TEST(CadCli, SceneSectionSetsTheExportAndFlagsOverrideIt) {
    const fs::path dir = test::freshDir();
    const std::string refl = test::sourcePath("samples/reflector/");
    const std::string base = "cd " + dir.string() + " && " + bin() + " export " + refl +
                             "surface.json --scene " + refl + "scene.json --report r.json";
    test::Run r = test::runCommand(base, dir);
    ASSERT_EQ(r.code, 0) << r.err;
    json rep = readJson(dir / "r.json");
    EXPECT_EQ(rep["part"]["kind"], "mirror shell");
    EXPECT_EQ(rep["part"]["thickness_mm"], 3.0);  // the scene's "export" section
    EXPECT_EQ(rep["min_concave_radius_mm"]["tool_radius"], 2.0);
    r = test::runCommand(
        base + " --back flat --thickness 16 --tool-radius 90 --ascii-stl --stl a.stl", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    rep = readJson(dir / "r.json");
    EXPECT_EQ(rep["part"]["kind"], "mirror block");
    EXPECT_EQ(rep["part"]["thickness_mm"], 16.0);
    // A tool bigger than the smallest concave radius (83 mm) is a warning, not an error.
    ASSERT_EQ(rep["warnings"].size(), 1u);
    EXPECT_NE(rep["warnings"][0].get<std::string>().find("gouges"), std::string::npos);
    EXPECT_NE(r.out.find("warning"), std::string::npos);
    EXPECT_EQ(test::slurp(dir / "a.stl").rfind("solid", 0), 0u);  // ASCII STL
    fs::remove_all(dir);
}

struct Bad {
    const char* name;
    std::string args;    // after "export"
    std::string expect;  // text the one-line error must contain
};

TEST(CadCli, BadInputExitsWith2WithOneLineAndWritesNothing) {
    const fs::path dir = test::freshDir();
    const std::string water = test::sourcePath("samples/water/");
    const std::string refl = test::sourcePath("samples/reflector/");
    const std::string ripple = water + "ripple_surface.json";
    const std::string scene = water + "scene.json";

    // A surface on another aperture; heights that overflow or are absurd.
    json s = readJson(ripple);
    s["aperture"]["x"] = {-40, 40};
    writeJson(dir / "shifted.json", s);
    s = readJson(ripple);
    s["heights"][5] = 1e300;
    writeJson(dir / "huge.json", s);
    std::string text = test::slurp(ripple);
    text.replace(text.find("-1.850359"), 9, "1e999");
    std::ofstream(dir / "overflow.json") << text;
    // A dome mirror whose scene asks for a shell thicker than the dome's radius (20 mm).
    json dome = {{"type", "bspline"},
                 {"aperture", {{"x", {-10, 10}}, {"y", {-10, 10}}}},
                 {"control_points", {11, 11}}};
    std::vector<double> h;
    for (int j = 0; j < 11; ++j)
        for (int i = 0; i < 11; ++i) {
            const double x = -10 + (i - 1) * 2.5, y = -10 + (j - 1) * 2.5;
            h.push_back(-(x * x + y * y) / 40 + 2.5 * 2.5 / 60);  // the quasi-interpolant
        }
    dome["heights"] = h;
    writeJson(dir / "dome.json", dome);
    json domeScene = readJson(refl + "scene.json");
    domeScene["surface"]["aperture"] = dome["aperture"];
    domeScene["surface"]["control_points"] = {11, 11};
    domeScene["surface"].erase("init");
    domeScene["export"]["thickness"] = 25;
    writeJson(dir / "dome_scene.json", domeScene);
    json badSection = readJson(scene);
    badSection["export"] = {{"colour", "red"}};
    writeJson(dir / "bad_section.json", badSection);
    fs::create_directories(dir / "folder.stl");

    const std::string d = dir.string() + "/";
    const Bad cases[] = {
        {"grid", ripple + " --scene " + water + "scene64.json --step " + d + "out.step",
         "/control_points"},
        {"aperture", d + "shifted.json --scene " + scene + " --step " + d + "out.step",
         "/aperture"},
        {"huge", d + "huge.json --scene " + scene + " --step " + d + "out.step", "/heights/5"},
        {"overflow", d + "overflow.json --scene " + scene + " --step " + d + "out.step",
         "overflow.json"},
        {"cut", ripple + " --scene " + scene + " --solid --thickness 1 --step " + d + "out.step",
         "--thickness"},
        {"fold", d + "dome.json --scene " + d + "dome_scene.json --step " + d + "out.step",
         "/export/thickness"},
        {"section", ripple + " --scene " + d + "bad_section.json --step " + d + "out.step",
         "/export/colour"},
        {"folder",
         ripple + " --scene " + scene + " --step " + d + "out.step --stl " + d + "folder.stl",
         "folder"},
        {"file as folder", ripple + " --scene " + scene + " --step " + d + "out.step/a/out.step",
         "not a folder"},
        {"extension",
         ripple + " --scene " + scene + " --step " + d + "out.step --stl " + d + "out.txt", ".stl"},
        {"twice",
         ripple + " --scene " + scene + " --step " + d + "out.step --iges " + d + "out.step",
         "different files"},
        {"nothing", ripple + " --scene " + scene, "expected at least one output"},
        {"flag", ripple + " --scene " + scene + " --step " + d + "out.step --tool-radius -1",
         "tool-radius"},
    };
    std::ofstream(dir / "out.step") << "precious";
    const std::set<std::string> before = listing(dir);
    for (const Bad& c : cases) {
        const test::Run r = test::runCommand(bin() + " export " + c.args, dir);
        EXPECT_EQ(r.code, 2) << c.name << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.name << ": " << r.err;
        EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.name << ": " << r.err;
        EXPECT_EQ(test::slurp(dir / "out.step"), "precious") << c.name;
        EXPECT_EQ(listing(dir), before) << c.name;
    }
    fs::remove_all(dir);
}

// A design folder for `s`: the water scene with its surface section describing `s`
// (scene.json) and the surface itself, written as `caustic design` writes it (surface.json).
fs::path designFolder(const fs::path& dir, const Surface& s) {
    fs::create_directories(dir);
    json scene = readJson(test::sourcePath("samples/water/scene.json"));
    json section = surfaceToJson(s);
    section.erase("heights");
    section.erase("rise_x");
    section.erase("rise_y");
    section.erase("version");
    section.erase("units");
    section["init"] = scene["surface"]["init"];
    scene["surface"] = section;
    writeJson(dir / "scene.json", scene);
    saveSurface(s, (dir / "surface.json").string());
    return dir;
}

TEST(CadCli, ExportsMeshAndFacetDesignFolders) {
    const fs::path dir = test::freshDir();
    for (const bool mesh : {true, false}) {
        const fs::path d = designFolder(dir / (mesh ? "mesh" : "facets"),
                                        mesh ? test::noisyMesh() : test::randomFacets());
        const test::Run r = test::runCommand(
            "cd " + d.string() + " && " + bin() +
                " export surface.json --scene scene.json --solid --tool-radius 1"
                " --step a.step --iges a.iges --stl a.stl --obj a.obj --ply a.ply --report a.json",
            d);
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_EQ(listing(d),
                  (std::set<std::string>{"scene.json", "surface.json", "a.step", "a.iges", "a.stl",
                                         "a.obj", "a.ply", "a.json"}));
        const json rep = readJson(d / "a.json");
        EXPECT_EQ(rep["surface"]["kind"], mesh ? "mesh" : "facets");
        EXPECT_EQ(rep["part"]["kind"], "lens blank");
        EXPECT_EQ(rep["part"]["back"], "flat");
        // contains() first: a const json's operator[] on a missing key is undefined.
        EXPECT_TRUE(!rep.contains("min_concave_radius_mm") ||
                    rep["min_concave_radius_mm"].is_null());
        EXPECT_TRUE(rep["brep"]["valid"].get<bool>());
        EXPECT_EQ(rep["brep"]["solids"], 1);
        EXPECT_EQ(rep["brep"]["free_edges"], 0);
        EXPECT_EQ(rep["mesh"]["boundary_edges"], 0);
        EXPECT_EQ(rep["mesh"]["non_manifold_vertices"], 0);
        EXPECT_EQ(rep["mesh"]["euler_characteristic"], 2);
        EXPECT_EQ(rep["mesh"]["max_deviation_mm"], 0.0);  // the planar faces themselves
        const double volume = rep["part"]["volume_mm3"].get<double>();
        EXPECT_NEAR(rep["brep"]["volume_mm3"].get<double>(), volume, 1e-9 * volume);
        EXPECT_NEAR(rep["mesh"]["volume_mm3"].get<double>(), volume, 1e-9 * volume);
        EXPECT_EQ(fs::file_size(d / "a.stl"),
                  84 + 50 * rep["mesh"]["triangles"].get<std::size_t>());
        const auto warnings = rep["warnings"].get<std::vector<std::string>>();
        auto warns = [&](const std::string& text) {
            return std::any_of(warnings.begin(), warnings.end(), [&](const std::string& w) {
                return w.find(text) != std::string::npos;
            });
        };
        if (mesh) {
            EXPECT_EQ(rep["checks"], (json{"thickness_mm", "max_slope_deg", "creases"}));
            EXPECT_EQ(rep["surface"]["vertices"], (json{9, 7}));
            EXPECT_EQ(rep["surface"]["shading"], "flat");
            const json& c = rep["creases"];
            EXPECT_EQ(c["edges"], 8 * 6 * 3 - 8 - 6);  // 3 per quad, less the border's
            EXPECT_GT(c["concave_creases"].get<int>(), 0);
            EXPECT_GE(c["max_deg"].get<double>(), c["max_concave_deg"].get<double>());
            // A 1 mm ball leaves r (1 / cos(theta / 2) - 1) in the sharpest concave crease.
            const double half = 0.5 * c["max_concave_deg"].get<double>() * kPi / 180;
            EXPECT_NEAR(c["uncut_mm"].get<double>(), 1 / std::cos(half) - 1, 1e-12);
            EXPECT_EQ(c["ok"], c["uncut_mm"].get<double>() <= 1e-3);
            EXPECT_EQ(warns("concave creases"), !c["ok"].get<bool>());
            EXPECT_NE(r.out.find("creases"), std::string::npos) << r.out;
            EXPECT_TRUE(!rep.contains("facet_steps") || rep["facet_steps"].is_null());
        } else {
            EXPECT_EQ(rep["checks"], (json{"thickness_mm", "max_slope_deg", "facet_steps",
                                           "inside_corners", "facet_size_mm"}));
            EXPECT_EQ(rep["surface"]["facets"], (json{6, 5}));
            const json& st = rep["facet_steps"];
            EXPECT_EQ(st["shared_edges"], 5 * 5 + 6 * 4);
            EXPECT_GT(st["walls"].get<int>(), 0);
            EXPECT_GT(st["split_where_sign_changes"].get<int>(), 0);
            EXPECT_GT(st["saddle_corners"].get<int>(), 0);
            EXPECT_GT(st["max_mm"].get<double>(), 0);
            const json& ic = rep["inside_corners"];
            EXPECT_EQ(ic["count"], st["walls"]);
            EXPECT_EQ(ic["fillet_radius_mm"], 1.0);
            EXPECT_FALSE(ic["ok"].get<bool>());  // a limitation, reported for every step
            EXPECT_TRUE(warns("fillet"));
            EXPECT_EQ(rep["facet_size_mm"]["narrower_than_tool"], 0);  // 5 mm facets, 2 mm tool
            EXPECT_TRUE(rep["facet_size_mm"]["ok"].get<bool>());
            EXPECT_NE(r.out.find("steps"), std::string::npos) << r.out;
            // The part's volume is the design's less the saddle reliefs.
            EXPECT_NEAR(volume + st["relief_volume_mm3"].get<double>(),
                        test::analyticVolume(loadSurface((d / "surface.json").string()),
                                             rep["part"]["back_plane_z_mm"].get<double>(), -1),
                        1e-9 * volume);
        }
    }
    // A tool wider than the facets: every facet is reported too narrow.
    const fs::path d = dir / "facets";
    const test::Run r = test::runCommand(
        "cd " + d.string() + " && " + bin() +
            " export surface.json --scene scene.json --tool-radius 3 --report b.json",
        d);
    ASSERT_EQ(r.code, 0) << r.err;
    const json rep = readJson(d / "b.json");
    EXPECT_EQ(rep["facet_size_mm"]["narrower_than_tool"], 30);
    EXPECT_FALSE(rep["facet_size_mm"]["ok"].get<bool>());
    fs::remove_all(dir);
}

TEST(CadCli, MeshAndFacetBadInputExitsWith2AndWritesNothing) {
    const fs::path dir = test::freshDir();
    const fs::path m = designFolder(dir / "mesh", test::noisyMesh());
    const fs::path f = designFolder(dir / "facets", test::randomFacets());
    // A scene whose export section asks for a shell; a facet grid with an absurd rise.
    json scene = readJson(m / "scene.json");
    scene["export"] = {{"back", "shell"}};
    writeJson(m / "shell_scene.json", scene);
    json surface = readJson(f / "surface.json");
    surface["rise_x"][3] = 1e300;
    writeJson(f / "huge.json", surface);
    const std::string out = " --step " + (dir / "out.step").string();
    const Bad cases[] = {
        {"shell flag",
         (m / "surface.json").string() + " --scene " + (m / "scene.json").string() +
             " --back shell" + out,
         "--back: expected the back \"flat\" for a mesh surface"},
        {"shell section",
         (m / "surface.json").string() + " --scene " + (m / "shell_scene.json").string() + out,
         "/export/back"},
        {"rise", (f / "huge.json").string() + " --scene " + (f / "scene.json").string() + out,
         "/rise_x/3"},
        {"kind", (m / "surface.json").string() + " --scene " + (f / "scene.json").string() + out,
         "/type"},
    };
    std::ofstream(dir / "out.step") << "precious";
    const std::set<std::string> before = listing(dir);
    for (const Bad& c : cases) {
        const test::Run r = test::runCommand(bin() + " export " + c.args, dir);
        EXPECT_EQ(r.code, 2) << c.name << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.name << ": " << r.err;
        EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.name << ": " << r.err;
        EXPECT_EQ(test::slurp(dir / "out.step"), "precious") << c.name;
        EXPECT_EQ(listing(dir), before) << c.name;
    }
    fs::remove_all(dir);
}

}  // namespace
}  // namespace caustic
