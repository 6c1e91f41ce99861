// The `caustic` command as a user meets it: exit codes, one-line errors that name the file
// and the key, outputs written only on success and never clobbered on failure.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "caustic/base/npy.h"
#include "caustic/image_io.h"
#include "command.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using caustic::test::slurp;
using Result = caustic::test::CommandResult;

Result run(const std::string& args, const fs::path& dir) {
    return caustic::test::runCommand(std::string(CAUSTIC_BIN) + " " + args, dir);
}

class Cli : public ::testing::Test {
  protected:
    void SetUp() override { dir_ = caustic::test::freshTestDir("caustic_cli_"); }
    void TearDown() override { fs::remove_all(dir_); }

    fs::path writeScene(const json& j, const std::string& name = "scene.json") {
        const fs::path p = dir_ / name;
        std::ofstream(p) << j.dump(2);
        return p;
    }
    static json water() {
        std::ifstream in(std::string(CAUSTIC_SOURCE_DIR) + "/samples/water/scene.json");
        json j = json::parse(in);
        j["render"]["samples_per_patch"] = 256;
        return j;
    }
    fs::path dir_;
};

TEST_F(Cli, HelpOnEveryCommand) {
    for (const char* cmd : {"", "render ", "info ", "export "}) {
        const Result r = run(std::string(cmd) + "--help", dir_);
        EXPECT_EQ(r.code, 0) << cmd;
        EXPECT_NE(r.out.find("Usage"), std::string::npos) << cmd << r.out;
    }
}

TEST_F(Cli, InfoReportsTheFluxBudget) {
    const fs::path scene = writeScene(water());
    const Result r = run("info " + scene.string() + " --json", dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["surface"]["patches"], 81);
    EXPECT_EQ(j["render"]["samples_per_evaluation"], 81 * 256);
    const double analytic = j["flux"]["through_aperture_analytic_w"];
    EXPECT_NEAR(j["flux"]["through_aperture_w"].get<double>() / analytic, 1.0, 1e-3);
    EXPECT_NEAR(j["flux"]["on_receiver_w"].get<double>() / analytic, 1.0, 1e-3);
}

TEST_F(Cli, InfoReadsAnNpyTargetInEveryBuild) {
    // NumPy arrays are targets with or without OpenImageIO (the GPU machine has none).
    caustic::Image target(128, 128, 0.0);
    for (int r = 40; r < 90; ++r)
        for (int c = 30; c < 60; ++c) target.at(c, r) = 1.0;
    caustic::writeNpy((dir_ / "target.npy").string(), target);
    json j = water();
    j["target"] = {{"image", "target.npy"}, {"blur_sigma", 1.0}};
    const fs::path scene = writeScene(j);
    Result r = run("info " + scene.string() + " --json", dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    const json info = json::parse(r.out);
    EXPECT_EQ(info["target"]["sample_format"], "64-bit float");
    EXPECT_EQ(info["target"]["encoding"], "linear");
    EXPECT_EQ(info["target"]["resampled_to"], json::array({128, 128}));
    // A bad array is one line naming the scene, the key and the file.
    std::ofstream(dir_ / "target.npy", std::ios::trunc) << "\x93NUMPY\x01";
    r = run("info " + scene.string(), dir_);
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
    EXPECT_NE(r.err.find("/target/image"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("target.npy"), std::string::npos) << r.err;
}

TEST_F(Cli, RenderAndDesignWithNpyFilesInEveryBuild) {
    // `render -o X.npy` writes the irradiance as a NumPy array, which is then a design's
    // target; the design folder holds EXR and PNG images, or .npy arrays in a build without
    // OpenImageIO, and its own scene reads its target back either way.
    const fs::path base = fs::path(CAUSTIC_SOURCE_DIR) / "tests" / "corpus" / "base" / "design";
    Result r =
        run("render " + (base / "scene.json").string() + " -o " + (dir_ / "t.npy").string(), dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    const caustic::Image t = caustic::readNpy((dir_ / "t.npy").string());
    EXPECT_EQ(t.width, 16);
    EXPECT_EQ(t.height, 16);
    EXPECT_GT(t.sum(), 0.0);
    json s = json::parse(slurp(base / "scene.json"));
    s["surface"]["init"] = {{"type", "plane"}, {"z", 0}};
    s["target"] = {{"image", "t.npy"}, {"values", "irradiance"}};
    const fs::path scene = writeScene(s);
    r = run("design " + scene.string() + " -o " + (dir_ / "d").string() + " --quiet", dir_);
    ASSERT_TRUE(r.code == 0 || r.code == 3) << r.err;  // 3: written, without improvement
    const bool oiio = caustic::imageIoAvailable();
    for (const char* f : {"caustic", "target", "difference"}) {
        EXPECT_EQ(fs::exists(dir_ / "d" / (std::string(f) + ".npy")), !oiio) << f;
        EXPECT_EQ(fs::exists(dir_ / "d" / (std::string(f) + ".exr")), oiio) << f;
    }
    const json folderScene = json::parse(slurp(dir_ / "d" / "scene.json"));
    EXPECT_EQ(folderScene["target"]["image"], oiio ? "target.exr" : "target.npy");
    r = run("info " + (dir_ / "d" / "scene.json").string() + " --json", dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    if (!oiio) {
        EXPECT_TRUE(caustic::readNpy((dir_ / "d" / "target.npy").string()).pixels == t.pixels);
        // Without OpenImageIO an EXR output is refused before anything is rendered.
        r = run("render " + scene.string() + " -o " + (dir_ / "c.exr").string(), dir_);
        EXPECT_EQ(r.code, 2);
        EXPECT_NE(r.err.find("expected an output ending in .npy"), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(dir_ / "c.exr"));
    }
}

TEST_F(Cli, RenderTakesTheSamplerAndItsSeed) {
    // --sampler and --render-seed reach the renderer: the Hammersley set, and random samples
    // of two seeds, are three different images; the same seed is the same image again.
    const fs::path scene =
        fs::path(CAUSTIC_SOURCE_DIR) / "tests" / "corpus" / "base" / "design" / "scene.json";
    auto render = [&](const std::string& flags, const std::string& name) {
        const Result r = run(
            "render " + scene.string() + " " + flags + " -o " + (dir_ / (name + ".npy")).string(),
            dir_);
        EXPECT_EQ(r.code, 0) << r.err;
        return caustic::readNpy((dir_ / (name + ".npy")).string()).pixels;
    };
    const auto hammersley = render("--sampler hammersley", "h");
    const auto random1 = render("--sampler random --render-seed 1", "r1");
    const auto random2 = render("--sampler random --render-seed 2", "r2");
    const auto jittered = render("--sampler jittered --render-seed 1", "j1");
    EXPECT_NE(hammersley, random1);
    EXPECT_NE(random1, random2);
    EXPECT_NE(random1, jittered);
    EXPECT_EQ(random1, render("--sampler random --render-seed 1", "r1again"));
}

TEST_F(Cli, InfoSaysWhatIsModelled) {
    json plain = water();
    Result r = run("info " + writeScene(plain).string() + " --json", dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    json j = json::parse(r.out);
    for (const char* k : {"fresnel", "absorption", "dispersion", "extended_source", "slab"})
        EXPECT_FALSE(j["modelled"][k].get<bool>()) << k;
    const double paperW = j["flux"]["on_receiver_w"];

    json lossy = water();
    lossy["material"]["fresnel"] = true;
    lossy["material"]["absorption"] = 0.001;
    r = run("info " + writeScene(lossy, "lossy.json").string() + " --json", dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    j = json::parse(r.out);
    EXPECT_TRUE(j["modelled"]["fresnel"].get<bool>());
    EXPECT_TRUE(j["modelled"]["absorption"].get<bool>());
    EXPECT_FALSE(j["modelled"]["dispersion"].get<bool>());
    EXPECT_EQ(j["render"]["backend"], "cpu");
    // Water transmits at most 98% (Fresnel) and loses ~10% over the 100 mm to the receiver.
    EXPECT_LT(j["flux"]["on_receiver_w"].get<double>(), 0.9 * paperW);
    r = run("info " + (dir_ / "lossy.json").string(), dir_);
    EXPECT_NE(r.out.find("Fresnel transmission, absorption 0.001 /mm"), std::string::npos) << r.out;

    // A 20 mm plate of water over a flat bottom face: the CPU models it, the CUDA renderer
    // refuses it by name.
    json slab = water();
    slab["material"]["slab"] = {{"bottom_z", -20}};
    const std::string slabScene = writeScene(slab, "slab.json").string();
    r = run("info " + slabScene + " --json", dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    j = json::parse(r.out);
    EXPECT_TRUE(j["modelled"]["slab"].get<bool>());
    EXPECT_EQ(j["modelled"]["slab_bottom_z_mm"], -20);
    EXPECT_EQ(j["modelled"]["slab_ior_below"], 1.0);
    EXPECT_EQ(j["render"]["backend"], "cpu");
    r = run("info " + slabScene, dir_);
    EXPECT_NE(r.out.find("a slab: flat bottom face at z = -20 mm, index 1 below it"),
              std::string::npos)
        << r.out;
    r = run("info " + slabScene + " --backend cuda", dir_);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("slab"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST_F(Cli, InfoPrintsTheTargetEncodingItApplied) {
    if (!CAUSTIC_HAVE_OIIO) GTEST_SKIP() << "built without OpenImageIO";
    // A ramp as an 8-bit PNG (sRGB by the rule) and as an EXR (linear).
    caustic::Image ramp(16, 16);
    for (std::size_t i = 0; i < ramp.pixels.size(); ++i) ramp.pixels[i] = double(i + 1) / 256;
    caustic::writeViewablePng((dir_ / "ramp.png").string(), ramp, 1.0);
    caustic::writeExr((dir_ / "ramp.exr").string(), ramp);
    struct Case {
        json target;
        std::string encoding, from, line;
    };
    const Case cases[] = {
        {{{"image", "ramp.png"}}, "srgb", "sample format", "read as srgb (8-bit image)"},
        {{{"image", "ramp.exr"}}, "linear", "sample format", "read as linear (32-bit float image)"},
        {{{"image", "ramp.png"}, {"encoding", "linear"}},
         "linear",
         "scene",
         "read as linear (target.encoding; 8-bit image)"},
    };
    for (const Case& c : cases) {
        json j = water();
        j["target"] = c.target;
        const fs::path scene = writeScene(j);
        Result r = run("info " + scene.string() + " --json", dir_);
        ASSERT_EQ(r.code, 0) << r.err;
        const json t = json::parse(r.out)["target"];
        EXPECT_EQ(t["encoding"], c.encoding) << c.target;
        EXPECT_EQ(t["encoding_from"], c.from) << c.target;
        r = run("info " + scene.string(), dir_);
        EXPECT_NE(r.out.find(c.line), std::string::npos) << r.out;
    }
    // An unknown encoding names the key.
    json j = water();
    j["target"] = {{"image", "ramp.png"}, {"encoding", "gamma22"}};
    const Result r = run("info " + writeScene(j).string(), dir_);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("/target/encoding"), std::string::npos) << r.err;
}

TEST_F(Cli, QualityPresetsSetTheSamplesPerPatch) {
    const fs::path scene = writeScene(water());
    for (const auto& [q, n] : {std::pair{"draft", 256}, {"standard", 2048}, {"final", 16384}}) {
        const Result r = run("info " + scene.string() + " --json --quality " + q, dir_);
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_EQ(json::parse(r.out)["render"]["samples_per_patch"], n) << q;
    }
    // --samples overrides the preset.
    const Result r = run("info " + scene.string() + " --json --quality final --samples 64", dir_);
    EXPECT_EQ(json::parse(r.out)["render"]["samples_per_patch"], 64);
}

TEST_F(Cli, RenderWritesLinearExrAndViewablePng) {
    if (!CAUSTIC_HAVE_OIIO) GTEST_SKIP() << "built without OpenImageIO";
    const fs::path scene = writeScene(water());
    const Result r = run("render " + scene.string() + " -o " + (dir_ / "c.exr").string(), dir_);
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_TRUE(fs::exists(dir_ / "c.exr"));
    ASSERT_TRUE(fs::exists(dir_ / "c.png"));
    const caustic::Image img = caustic::readImageLuminance((dir_ / "c.exr").string()).image;
    EXPECT_EQ(img.width, 128);
    // Irradiance in W/mm^2: times the pixel area it is the flux, all of it from the aperture.
    const double pixelArea = (150.0 / 128) * (150.0 / 128);
    const double expected =
        1000 * 4 * std::atan(50.0 * 50 / (200 * std::sqrt(2 * 50.0 * 50 + 200 * 200)));
    EXPECT_NEAR(img.sum() * pixelArea / expected, 1.0, 2e-3);
    int w, h;
    EXPECT_EQ(caustic::readImageInfo((dir_ / "c.png").string(), &w, &h), 1);
}

struct Bad {
    const char* name;
    const char* pointer;
    json value;
    const char* expect;  // text the one-line error must contain
};

TEST_F(Cli, BadInputExitsWith2WithOneLineAndWritesNothing) {
    const Bad cases[] = {
        {"ior", "/material/ior", -1, "/material/ior"},
        {"unknown", "/receiver/colour", 1, "/receiver/colour"},
        {"type", "/light/intensity", "x", "/light/intensity"},
        {"inverted", "/surface/aperture/x", json::array({1, 0}), "/surface/aperture/x"},
        {"resolution", "/receiver/resolution", json::array({0, 4}), "/receiver/resolution/0"},
        {"unreachable", "/receiver/y", json::array({900, 1000}), "/receiver"},
        {"missing_surface_file", "/surface/init",
         json::parse(R"({"type":"file","path":"nope.json"})"), "nope.json"},
        {"slab_above_surface", "/material/slab", json::parse(R"({"bottom_z":10})"),
         "/material/slab/bottom_z"},
        {"slab_below_receiver", "/material/slab", json::parse(R"({"bottom_z":-120})"),
         "/material/slab/bottom_z"},
        {"slab_not_a_number", "/material/slab", json::parse(R"({"bottom_z":"thick"})"),
         "/material/slab/bottom_z"},
    };
    for (const Bad& c : cases) {
        json j = water();
        j[json::json_pointer(c.pointer)] = c.value;
        const fs::path scene = writeScene(j, std::string(c.name) + ".json");
        const fs::path out = dir_ / "keep.exr";
        std::ofstream(out) << "precious";
        const Result r = run("render " + scene.string() + " -o " + out.string(), dir_);
        EXPECT_EQ(r.code, 2) << c.name;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.name << ": " << r.err;
        EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.name << ": " << r.err;
        EXPECT_NE(r.err.find(c.name + std::string(".json")), std::string::npos)
            << c.name << ": " << r.err;
        EXPECT_EQ(slurp(out), "precious") << c.name;
        EXPECT_FALSE(fs::exists(dir_ / "keep.png")) << c.name;
    }
}

TEST_F(Cli, CorruptOrMissingFilesAreClearErrors) {
    std::ofstream(dir_ / "broken.json") << "{\"version\": 1,";
    Result r = run("info " + (dir_ / "broken.json").string(), dir_);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("broken.json"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("invalid JSON"), std::string::npos) << r.err;

    r = run("info " + (dir_ / "absent.json").string(), dir_);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("absent.json"), std::string::npos) << r.err;

    // A target image that is not an image.
    std::ofstream(dir_ / "target.png") << "not a png at all";
    json j = water();
    j["target"] = {{"image", "target.png"}};
    const fs::path scene = writeScene(j);
    r = run("info " + scene.string(), dir_);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("/target/image"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;

    // An output path below a file: its folder cannot be made (missing folders are).
    std::ofstream(dir_ / "a_file") << "x";
    r = run("render " + scene.string() + " -o " + (dir_ / "a_file/dir/c.exr").string(), dir_);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("a_file is not a folder"), std::string::npos) << r.err;
    // A wrong output extension.
    r = run("render " + scene.string() + " -o " + (dir_ / "c.jpg").string(), dir_);
    EXPECT_EQ(r.code, 2);
    // An unknown flag.
    r = run("render " + scene.string() + " --bogus", dir_);
    EXPECT_EQ(r.code, 2);
    // render refuses that target as info does, before writing anything.
    r = run("render " + scene.string() + " -o " + (dir_ / "c.exr").string(), dir_);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("/target/image"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "c.exr"));
}

TEST_F(Cli, RenderRefusesAMissingTargetAsInfoAndDesignDo) {
    json j = water();
    j["target"] = {{"image", "nowhere.png"}};
    const fs::path scene = writeScene(j);
    for (const std::string& cmd :
         {"info " + scene.string(), "render " + scene.string() + " -o " + (dir_ / "c.exr").string(),
          "design " + scene.string() + " -o " + (dir_ / "d").string() + " --quiet"}) {
        const Result r = run(cmd, dir_);
        EXPECT_EQ(r.code, 2) << cmd << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << cmd << ": " << r.err;
        EXPECT_NE(r.err.find("/target/image"), std::string::npos) << cmd << ": " << r.err;
        EXPECT_NE(r.err.find("scene.json"), std::string::npos) << cmd << ": " << r.err;
    }
    EXPECT_FALSE(fs::exists(dir_ / "c.exr"));
    EXPECT_FALSE(fs::exists(dir_ / "c.png"));
    EXPECT_FALSE(fs::exists(dir_ / "d"));
    // Rendering the target itself (from a known surface) is what makes it: that is allowed.
    j["target"] = {{"image", "made.exr"}};
    const fs::path making = writeScene(j, "making.json");
    const Result r = run("render " + making.string() + " -o " + (dir_ / "made.exr").string(), dir_);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(dir_ / "made.exr"));
}

}  // namespace
