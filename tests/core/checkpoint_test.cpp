// The checkpoint file (checkpoint.h): what goes in comes back bit for bit, a resume of other
// inputs is refused naming the first key that differs, and the clock says when one is due.
#include "caustic/optimize/checkpoint.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "caustic/base/error.h"

namespace caustic {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(Checkpoint, WhatGoesInComesBackBitForBit) {
    const fs::path dir =
        fs::temp_directory_path() / ("caustic_checkpoint_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    Checkpoint c;
    c.command = "design";
    c.inputs = {{"seed", 3}, {"scene", fnv1a64Hex("abc", 3)}};
    c.state = {{"iteration", 1234}, {"rows", json::array({"a", "b"})}};
    double nanPayload;
    const std::uint64_t bits = 0x7ff8dead0000beefull;
    std::memcpy(&nanPayload, &bits, sizeof bits);
    c.doubles = {0.1,
                 -0.0,
                 std::numeric_limits<double>::infinity(),
                 nanPayload,
                 std::numeric_limits<double>::denorm_min(),
                 1e308};
    const std::string path = (dir / "checkpoint.bin").string();
    writeCheckpoint(path, c);
    const Checkpoint back = readCheckpoint(path, "design");
    EXPECT_EQ(back.inputs, c.inputs);
    EXPECT_EQ(back.state, c.state);
    ASSERT_EQ(back.doubles.size(), c.doubles.size());
    EXPECT_EQ(std::memcmp(back.doubles.data(), c.doubles.data(), c.doubles.size() * 8), 0);
    // Only the checkpoint is left in the folder: the temporary was renamed.
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
    c.doubles.clear();  // an empty payload too
    writeCheckpoint(path, c);
    EXPECT_TRUE(readCheckpoint(path, "design").doubles.empty());
    fs::remove_all(dir);
}

TEST(Checkpoint, OtherInputsAreRefusedNamingTheFirstDifference) {
    Checkpoint c;
    c.command = "tolerance";
    c.inputs = json::parse(R"({"design": {"surface": "ab12"}, "options": {"trials": 200,
                                "precision_mm": [0.02, 0.2]}})");
    requireSameInputs(c, c.inputs, "f");
    json other = c.inputs;
    other["options"]["precision_mm"][1] = 0.1;
    try {
        requireSameInputs(c, other, "f");
        FAIL();
    } catch (const InputError& e) {
        EXPECT_EQ(e.pointer(), "/inputs/options/precision_mm/1");
        EXPECT_NE(e.expected().find("0.2 then, 0.1 now"), std::string::npos) << e.what();
    }
    other = c.inputs;
    other["options"]["seed"] = 1;
    EXPECT_EQ(firstDifference(c.inputs, other), "/options/seed");
    other = c.inputs;
    other["options"]["trials"] = 200.0;  // numbers compare by value
    EXPECT_EQ(firstDifference(c.inputs, other), "");
    requireSameInputs(c, other, "f");
}

TEST(Checkpoint, ClockIsDueAfterItsInterval) {
    CheckpointClock every(0);
    EXPECT_TRUE(every.due());
    CheckpointClock hourly(3600);
    EXPECT_FALSE(hourly.due());
    hourly.mark();
    EXPECT_FALSE(hourly.due());
}

}  // namespace
}  // namespace caustic
