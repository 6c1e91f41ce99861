// Reading user JSON (json_file.h): hostile files end in an InputError, never in a crash, a
// hang or an allocation the size of the file's claims.
#include "caustic/base/json_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "caustic/base/error.h"

namespace {

namespace fs = std::filesystem;
using caustic::InputError;
using caustic::kMaxJsonDepth;
using caustic::parseJsonText;
using caustic::readJsonFile;

std::string nested(int depth) {
    return std::string(depth, '[') + std::string(depth, ']');
}

// The InputError `f` raises (fails the test when it raises nothing).
template <typename F>
InputError errorOf(F f) {
    try {
        f();
    } catch (const InputError& e) {
        return e;
    }
    ADD_FAILURE() << "no InputError";
    return InputError("", "", "");
}

class JsonFile : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("caustic_json_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path write(const std::string& name, const std::string& text) {
        std::ofstream(dir_ / name, std::ios::binary) << text;
        return dir_ / name;
    }
    fs::path dir_;
};

TEST(Json, NestingUpToTheLimitParsesOneLevelMoreIsRefused) {
    EXPECT_EQ(parseJsonText(nested(kMaxJsonDepth), "f.json").dump(), nested(kMaxJsonDepth));
    const InputError e = errorOf([] { parseJsonText(nested(kMaxJsonDepth + 1), "f.json"); });
    EXPECT_EQ(e.file(), "f.json");
    EXPECT_NE(e.expected().find("at most 64 levels"), std::string::npos) << e.what();
}

TEST(Json, HundredThousandNestedBracketsAreRefusedNotACrash) {
    const InputError e = errorOf([] { parseJsonText(nested(100000), "deep.json"); });
    EXPECT_NE(e.expected().find("nested"), std::string::npos) << e.what();
    const InputError o = errorOf([] {
        std::string s;
        for (int i = 0; i < 100000; ++i) s += "{\"a\":";
        parseJsonText(s, "deep.json");
    });
    EXPECT_NE(o.expected().find("nested"), std::string::npos) << o.what();
}

TEST(Json, DuplicateKeysAreRefusedWithTheirPointer) {
    InputError e = errorOf([] { parseJsonText(R"({"light": {"a": 1, "b": 2, "a": 3}})", "s"); });
    EXPECT_EQ(e.pointer(), "/light/a");
    EXPECT_NE(e.expected().find("duplicate key"), std::string::npos);
    e = errorOf([] { parseJsonText(R"({"x": [0, {"k": 1}, {"k/~": 1, "k/~": 2}]})", "s"); });
    EXPECT_EQ(e.pointer(), "/x/2/k~1~0");
    // The same key in two objects is fine.
    EXPECT_EQ(parseJsonText(R"([{"k": 1}, {"k": 2}])", "s")[1]["k"], 2);
}

TEST(Json, MalformedTextAndOverflowingNumbersAreRefused) {
    for (const char* text : {"", "{", "{\"a\": 1,", "[1, 2", "\xff\xfe", "{\"a\": NaN}",
                             "[Infinity]", "[1e999]", "[-1e400]", "\"\xc3\""}) {
        const InputError e = errorOf([&] { parseJsonText(text, "f.json"); });
        EXPECT_EQ(e.expected().rfind("invalid JSON (", 0), 0u) << text << ": " << e.what();
        EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
    // Valid JSON followed by binary data (the library would stop at the NUL byte).
    for (const std::string& text : {std::string("{}\0garbage", 10), std::string("[1]\0", 4)}) {
        const InputError e = errorOf([&] { parseJsonText(text, "f.json"); });
        EXPECT_EQ(e.expected().rfind("invalid JSON (", 0), 0u) << text << ": " << e.what();
        EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
}

TEST_F(JsonFile, FoldersPipesDevicesAndMissingFilesAreRefusedWithoutReading) {
    EXPECT_NE(errorOf([&] { readJsonFile(dir_.string()); }).expected().find("got a folder"),
              std::string::npos);
    const fs::path fifo = dir_ / "fifo.json";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    // No writer: a plain open would wait forever.
    EXPECT_NE(errorOf([&] { readJsonFile(fifo.string()); }).expected().find("special file"),
              std::string::npos);
    EXPECT_NE(errorOf([] { readJsonFile("/dev/zero"); }).expected().find("special file"),
              std::string::npos);
    EXPECT_NE(errorOf([&] { readJsonFile((dir_ / "absent.json").string()); })
                  .expected()
                  .find("found nothing"),
              std::string::npos);
}

TEST_F(JsonFile, OversizedFilesAreRefusedBeforeReading) {
    const fs::path big = write("big.json", "[]");
    fs::resize_file(big, caustic::kMaxJsonBytes + 1);  // sparse: nothing is really written
    const InputError e = errorOf([&] { readJsonFile(big.string()); });
    EXPECT_NE(e.expected().find("at most 64 MiB"), std::string::npos) << e.what();
    fs::resize_file(big, caustic::kMaxJsonBytes);  // at the limit: read (and found malformed)
    EXPECT_EQ(errorOf([&] { readJsonFile(big.string()); }).expected().rfind("invalid JSON", 0), 0u);
}

TEST_F(JsonFile, ValidFilesReadAsWritten) {
    const fs::path p = write("ok.json", R"({"a": [1, 2.5, "x", null, true], "b": {"c": -0.0}})");
    const nlohmann::json j = readJsonFile(p.string());
    EXPECT_EQ(j["a"][1], 2.5);
    EXPECT_TRUE(std::signbit(j["b"]["c"].get<double>()));
}

}  // namespace
