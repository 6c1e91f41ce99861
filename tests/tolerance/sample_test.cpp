// The E-reflector sample stays valid: its target is what its script writes, and its design
// folder loads with the tolerance settings the docs quote.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "caustic/design_folder.h"
#include "caustic/tolerance_study.h"
#include "command.h"

namespace caustic {
namespace {

namespace fs = std::filesystem;
using caustic::test::slurp;

const fs::path kSample = fs::path(CAUSTIC_SOURCE_DIR) / "samples" / "e_reflector";

TEST(EReflectorSample, TargetScriptWritesTheCommittedPng) {
    const fs::path out =
        fs::temp_directory_path() / ("caustic_letter_e_" + std::to_string(::getpid()) + ".png");
    const std::string cmd = std::string(CAUSTIC_PYTHON) + " " +
                            (kSample / "make_letter_e.py").string() + " " + out.string();
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const std::string committed = slurp(kSample / "letter_e.png");
    EXPECT_GT(committed.size(), 100u);
    EXPECT_EQ(slurp(out), committed);
    fs::remove(out);
}

TEST(EReflectorSample, DesignFolderLoadsWithItsToleranceSettings) {
    const DesignFolder d = loadDesignFolder((kSample / "design").string());
    EXPECT_EQ(d.surface.nx(), 64);
    EXPECT_EQ(d.surface.ny(), 64);
    EXPECT_EQ(d.target.width, 256);
    EXPECT_TRUE(d.summary.is_object());
    ToleranceOptions o;
    readToleranceSection(d.loaded.raw, d.scenePath, &o);
    EXPECT_EQ(o.precisionsMm, (std::vector<double>{0.02, 0.2}));
    EXPECT_EQ(o.trials, 200);
    ASSERT_EQ(o.specs.size(), 1u);
    EXPECT_EQ(o.specs[0].text, "relrms_nominal<=0.1");
    // The design is not the parabolic start: its heights moved.
    const Surface start = makeInitialSurface(d.loaded.scene.surface);
    double moved = 0;
    for (std::size_t i = 0; i < start.heightsMm().size(); ++i)
        moved = std::max(moved, std::fabs(start.heightsMm()[i] - d.surface.heightsMm()[i]));
    EXPECT_GT(moved, 0.01);
}

}  // namespace
}  // namespace caustic
