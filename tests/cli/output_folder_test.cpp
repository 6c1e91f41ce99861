// Output folders as a user meets them: a design already in the folder stays unless --force,
// and a run refused on its input leaves no folder behind.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.h"

namespace {

namespace fs = std::filesystem;
using caustic::test::slurp;
using nlohmann::json;
using Result = caustic::test::CommandResult;

class OutputFolder : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = caustic::test::freshTestDir("caustic_output_");
        // A tiny design: the water scene at 32 x 32 pixels against a flat target.
        std::ifstream in(std::string(CAUSTIC_SOURCE_DIR) + "/samples/water/scene.json");
        json j = json::parse(in);
        j["render"] = {{"samples_per_patch", 64}, {"splat", "bilinear"}};
        j["receiver"]["resolution"] = {32, 32};
        j["optimizer"] = {{"method", "spsa"}, {"iterations", 4}, {"seed", 3}};
        std::ofstream(dir_ / "truth.json") << j.dump();
        ASSERT_EQ(
            run("render " + (dir_ / "truth.json").string() + " --surface " + CAUSTIC_SOURCE_DIR +
                "/samples/water/ripple_surface.json -o " + (dir_ / "target.exr").string())
                .code,
            0);
        j["target"] = {{"image", "target.exr"}};
        std::ofstream(dir_ / "scene.json") << j.dump();
        scene_ = (dir_ / "scene.json").string();
    }
    void TearDown() override { fs::remove_all(dir_); }
    Result run(const std::string& args) {
        return caustic::test::runCommand(std::string(CAUSTIC_BIN) + " " + args, dir_);
    }
    std::map<std::string, std::string> contents(const fs::path& folder) {
        std::map<std::string, std::string> m;
        for (const auto& e : fs::recursive_directory_iterator(folder))
            if (e.is_regular_file()) m[e.path().string()] = slurp(e.path());
        return m;
    }
    fs::path dir_;
    std::string scene_;
};

TEST_F(OutputFolder, AnExistingDesignIsKeptUnlessForce) {
    const fs::path out = dir_ / "out";
    ASSERT_EQ(run("design " + scene_ + " -o " + out.string() + " --quiet").code, 0);
    const auto before = contents(out);
    const Result again = run("design " + scene_ + " -o " + out.string() + " --quiet --seed 9");
    EXPECT_EQ(again.code, 2);
    EXPECT_EQ(std::count(again.err.begin(), again.err.end(), '\n'), 1) << again.err;
    EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
    EXPECT_EQ(contents(out), before);
    ASSERT_EQ(run("design " + scene_ + " -o " + out.string() + " --quiet --seed 9 --force").code,
              0);
    EXPECT_NE(slurp(out / "surface.json"), before.at((out / "surface.json").string()));
    // An empty folder is not a design: no --force needed.
    fs::create_directories(dir_ / "empty");
    EXPECT_EQ(run("design " + scene_ + " -o " + (dir_ / "empty").string() + " --quiet").code, 0);
}

TEST_F(OutputFolder, ARefusedRunLeavesNoFolder) {
    json j = json::parse(slurp(scene_));
    j["optimizer"]["iteratons"] = 5;
    std::ofstream(dir_ / "typo.json") << j.dump();
    const Result r = run("design " + (dir_ / "typo.json").string() + " -o " +
                         (dir_ / "new/deeper").string() + " --quiet");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "new"));
    // Parents that do not exist yet are made when the design is written.
    EXPECT_EQ(run("design " + scene_ + " -o " + (dir_ / "new/deeper").string() + " --quiet").code,
              0);
    EXPECT_TRUE(fs::exists(dir_ / "new/deeper/surface.json"));
}

// Outputs relative to the working folder, as a new user names them: every missing parent is
// made (mkdir -p), by every command that writes, on a fresh run and with --resume.
TEST_F(OutputFolder, RelativeOutputsWithMissingParentsAreMade) {
    const auto here = [&](const std::string& args) {
        return caustic::test::runCommand(
            "cd " + dir_.string() + " && " + std::string(CAUSTIC_BIN) + " " + args, dir_);
    };
    Result r = here("design scene.json -o out/a/b --quiet");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::is_regular_file(dir_ / "out/a/b/surface.json"));
    EXPECT_TRUE(fs::is_regular_file(dir_ / "out/a/b/summary.json"));
    r = here("design scene.json -o again/c/d --quiet --resume");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::is_regular_file(dir_ / "again/c/d/surface.json"));
    r = here("render scene.json --surface out/a/b/surface.json -o renders/x/caustic.exr");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::is_regular_file(dir_ / "renders/x/caustic.exr"));
    EXPECT_TRUE(fs::is_regular_file(dir_ / "renders/x/caustic.png"));
    const std::string study = " --precision 0.01 --trials 4 --sweep-trials 2 --no-progress";
    r = here("tolerance out/a/b -o reports/t/u" + study);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::is_regular_file(dir_ / "reports/t/u/report.json"));
    r = here("tolerance out/a/b -o reports/v/w --resume" + study);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::is_regular_file(dir_ / "reports/v/w/report.json"));
#if CAUSTIC_HAVE_CAD
    r = here(
        "export out/a/b/surface.json --scene scene.json --stl parts/p/part.stl"
        " --step parts/q/part.step --report parts/r/report.json");
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* f : {"parts/p/part.stl", "parts/q/part.step", "parts/r/report.json"})
        EXPECT_TRUE(fs::is_regular_file(dir_ / f)) << f;
#endif
}

// A parent that is a file cannot be made into a folder: one line naming it, exit 2, and
// nothing written anywhere, relative or absolute.
TEST_F(OutputFolder, AParentThatIsAFileIsRefused) {
    ASSERT_EQ(run("design " + scene_ + " -o " + (dir_ / "made").string() + " --quiet").code, 0);
    std::ofstream(dir_ / "plain") << "not a folder";
    const auto here = [&](const std::string& args) {
        return caustic::test::runCommand(
            "cd " + dir_.string() + " && " + std::string(CAUSTIC_BIN) + " " + args, dir_);
    };
    const auto before = contents(dir_ / "made");
    const std::vector<std::string> commands = {
        "design scene.json -o plain/x/y --quiet",
        "render scene.json --surface made/surface.json -o plain/x/caustic.exr",
        "tolerance made -o plain/x --precision 0.01 --trials 2 --no-progress",
        "design " + scene_ + " -o " + (dir_ / "plain/z").string() + " --quiet"};
    for (const std::string& args : commands) {
        const Result r = here(args);
        EXPECT_EQ(r.code, 2) << args << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
        EXPECT_NE(r.err.find("plain"), std::string::npos) << args << ": " << r.err;
        EXPECT_NE(r.err.find("not a folder"), std::string::npos) << args << ": " << r.err;
    }
    EXPECT_EQ(slurp(dir_ / "plain"), "not a folder");
    EXPECT_EQ(contents(dir_ / "made"), before);
}

}  // namespace
