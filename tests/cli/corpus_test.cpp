// The corpus of bad inputs (tests/corpus/README.md), through the `caustic` command as a user
// would meet it: every scene, surface, image, design folder and checkpoint of the corpus ends
// in exit code 2 with one line on stderr, in time, leaving every file as it was. The inputs
// kept from fuzzing (tests/fuzz/corpus/) may also be accepted (exit 0), but never crash.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "command.h"

namespace {

namespace fs = std::filesystem;
using caustic::test::slurp;
using nlohmann::json;

const fs::path kCorpus = fs::path(CAUSTIC_SOURCE_DIR) / "tests" / "corpus";
const fs::path kBase = kCorpus / "base" / "design";

struct Case {
    std::string kind;  // scene, surface, image, design, checkpoint, fuzz/scene, ...
    fs::path path;
};

std::vector<fs::path> sortedEntries(const fs::path& dir) {
    std::vector<fs::path> entries;
    if (fs::is_directory(dir))
        for (const auto& e : fs::directory_iterator(dir)) entries.push_back(e.path());
    std::sort(entries.begin(), entries.end());
    return entries;
}

// Every input of the corpus; of the fuzzers' kept inputs (tests/fuzz/corpus, unpacked in the
// build folder; hundreds each, all replayed in process by the Fuzz.* tests) a spread of 25
// per parser, by name.
std::vector<Case> corpus() {
    std::vector<Case> cases;
    for (const char* kind : {"scene", "surface", "image", "design", "checkpoint"})
        for (const fs::path& p : sortedEntries(kCorpus / kind)) cases.push_back({kind, p});
    for (const char* target : {"scene", "surface", "image"}) {
        const auto all = sortedEntries(fs::path(CAUSTIC_FUZZ_CORPUS_DIR) / target);
        const std::size_t step = std::max<std::size_t>(1, all.size() / 25);
        for (std::size_t i = 0; i < all.size() && cases.size() < 1000; i += step)
            cases.push_back({std::string("fuzz/") + target, all[i]});
    }
    return cases;
}

// How gtest shows a case: its kind and file.
void PrintTo(const Case& c, std::ostream* os) {
    *os << c.kind << "/" << c.path.filename().string();
}

std::string caseName(const ::testing::TestParamInfo<Case>& info) {
    std::string s = info.param.kind + "_" + info.param.path.filename().string();
    for (char& c : s)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    return s;
}

// Every file under `dir` with its bytes (folders too, as empty entries).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
    std::map<std::string, std::string> m;
    if (!fs::exists(dir)) return m;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        m[fs::relative(e.path(), dir).string()] = e.is_regular_file() ? slurp(e.path()) : "<dir>";
    return m;
}

class Corpus : public ::testing::TestWithParam<Case> {
  protected:
    void SetUp() override {
        root_ = fs::temp_directory_path() /
                ("caustic_corpus_" + caseName({GetParam(), 0}) + "_" + std::to_string(::getpid()));
        fs::remove_all(root_);
        work_ = root_ / "work";
        logs_ = root_ / "logs";
        fs::create_directories(work_);
        fs::create_directories(logs_);
    }
    void TearDown() override { fs::remove_all(root_); }

    // `caustic args`, within two minutes.
    caustic::test::CommandResult run(const std::string& args) {
        return caustic::test::runCommand(
            "timeout -k 5 120 " + std::string(CAUSTIC_BIN) + " " + args, logs_);
    }
    static std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

    // A scene of the base design whose target is `image`.
    fs::path sceneWithTarget(const fs::path& image) {
        json s = json::parse(slurp(kBase / "scene.json"));
        s["surface"]["init"]["path"] = (kBase / "surface.json").string();
        s["target"] = {{"image", image.string()}};
        std::ofstream(work_ / "scene.json") << s.dump(1);
        return work_ / "scene.json";
    }

    // A copy of the base design folder whose scene's target is `image`.
    fs::path designWithTarget(const fs::path& image) {
        const fs::path d = work_ / "design";
        fs::create_directories(d);
        for (const char* f : {"surface.json", "summary.json"}) fs::copy_file(kBase / f, d / f);
        json s = json::parse(slurp(kBase / "scene.json"));
        s["target"]["image"] = image.string();
        std::ofstream(d / "scene.json") << s.dump(1);
        return d;
    }

    // The commands that read this case, as the user would type them.
    std::vector<std::string> commands(const Case& c) {
        const fs::path out = work_ / "out";
        const std::string base = q(kBase / "scene.json");
        std::vector<std::string> v;
        const std::string kind = c.kind.rfind("fuzz/", 0) == 0 ? c.kind.substr(5) : c.kind;
        if (kind == "scene") {
            v = {"info " + q(c.path), "render " + q(c.path) + " -o " + q(out / "c.exr"),
                 "design " + q(c.path) + " -o " + q(out / "d") + " --quiet",
                 "tolerance " + q(c.path) + " -o " + q(out / "t") + " --no-progress"};
        } else if (kind == "surface") {
            v = {"render " + base + " --surface " + q(c.path) + " -o " + q(out / "c.exr"),
                 "design " + base + " --surface " + q(c.path) + " -o " + q(out / "d") + " --quiet"};
            // A surface that is bad only against the scene's receiver (it crosses the plane:
            // nothing to render) is still a part: export takes it.
            const bool onlyTheReceiver = c.path.filename() == "heights_cut_the_receiver.json";
            if (CAUSTIC_HAVE_CAD && !onlyTheReceiver)
                v.push_back("export " + q(c.path) + " --scene " + base + " --stl " +
                            q(out / "p.stl"));
        } else if (kind == "image") {
            const fs::path scene = sceneWithTarget(c.path);
            v = {"info " + q(scene), "render " + q(scene) + " -o " + q(out / "c.exr"),
                 "design " + q(scene) + " -o " + q(out / "d") + " --quiet",
                 "tolerance " + q(designWithTarget(c.path)) + " -o " + q(out / "t") +
                     " --no-progress"};
        } else if (kind == "design") {
            v = {"tolerance " + q(c.path) + " -o " + q(out / "t") + " --no-progress"};
        } else if (kind == "checkpoint") {
            fs::create_directories(out / "t");
            fs::copy_file(c.path, out / "t" / "checkpoint.bin");
            // The options the corpus's checkpoints were written with (make_corpus.py).
            v = {"tolerance " + q(kBase) + " -o " + q(out / "t") +
                 " --resume --trials 2000 --backend cpu --no-progress"};
        }
        if (c.kind.rfind("fuzz/", 0) == 0) v.resize(1);  // the parser the fuzzer drove
        return v;
    }

    fs::path root_, work_, logs_;
};

TEST_P(Corpus, OneLineExitCode2NothingWritten) {
    const Case& c = GetParam();
    const bool fuzz = c.kind.rfind("fuzz/", 0) == 0;
    for (const std::string& cmd : commands(c)) {
        const auto before = snapshot(work_);
        const auto r = run(cmd);
        ASSERT_NE(r.code, 124) << cmd << ": did not finish in 120 s";
        if (fuzz && r.code == 0) {  // a fuzzer's input may be a valid file
            fs::remove_all(work_ / "out");
            continue;
        }
        EXPECT_EQ(r.code, 2) << cmd << "\n" << r.err.substr(0, 2000);
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << cmd << "\n"
                                                                   << r.err.substr(0, 2000);
        EXPECT_EQ(r.err.rfind("caustic: error: ", 0), 0u) << cmd << "\n" << r.err.substr(0, 2000);
        EXPECT_TRUE(snapshot(work_) == before) << cmd << ": files were written or changed";
    }
}

INSTANTIATE_TEST_SUITE_P(Inputs, Corpus, ::testing::ValuesIn(corpus()), caseName);

// Inputs too large or too odd to keep in the repository, made here.
class CorpusMadeHere : public ::testing::Test {
  protected:
    void SetUp() override { dir_ = caustic::test::freshTestDir("caustic_corpus_made_"); }
    void TearDown() override { fs::remove_all(dir_); }
    caustic::test::CommandResult info(const fs::path& scene) {
        return caustic::test::runCommand(
            "timeout -k 5 60 " + std::string(CAUSTIC_BIN) + " info '" + scene.string() + "'", dir_);
    }
    static void expectRefused(const caustic::test::CommandResult& r, const std::string& needle) {
        EXPECT_EQ(r.code, 2) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    }
    fs::path dir_;
};

TEST_F(CorpusMadeHere, OversizedSceneFifoAndDeviceAreRefusedWithoutReading) {
    const fs::path big = dir_ / "big.json";
    std::ofstream(big) << "{}";
    fs::resize_file(big, (std::size_t(64) << 20) + 1);  // sparse
    expectRefused(info(big), "at most 64 MiB");
    const fs::path fifo = dir_ / "fifo.json";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    expectRefused(info(fifo), "special file");  // nobody writes: a plain read would hang
    expectRefused(info("/dev/urandom"), "special file");
}

TEST_F(CorpusMadeHere, FilesThatChangeWhileReadGiveOneLineOrAResult) {
    // The scene and its surface file are rewritten in place (not atomically) over and over,
    // valid and broken by turns, while the command reads them: whatever it reads, it either
    // works or says what is wrong in one line.
    const std::string scene = slurp(kBase / "scene.json");
    const std::string surface = slurp(kBase / "surface.json");
    fs::copy_file(kBase / "target.exr", dir_ / "target.exr");
    const fs::path scenePath = dir_ / "scene.json", surfacePath = dir_ / "surface.json";
    std::ofstream(scenePath) << scene;
    std::ofstream(surfacePath) << surface;
    std::atomic<bool> stop{false};
    std::thread writer([&] {
        const std::string variants[] = {scene.substr(0, scene.size() / 2), "",
                                        std::string(200, '['), scene};
        for (unsigned k = 0; !stop; ++k) {
            std::ofstream(scenePath, std::ios::trunc) << variants[k % 4];
            std::ofstream(surfacePath, std::ios::trunc)
                << (k % 3 == 0 ? surface.substr(0, 40) : surface);
            if (k % 5 == 0) {  // gone for a moment
                fs::remove(surfacePath);
                std::this_thread::sleep_for(std::chrono::microseconds(300));
            }
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
    });
    int ok = 0, refused = 0;
    for (int i = 0; i < 20; ++i) {
        const auto r = info(scenePath);
        if (r.code == 0) {
            ++ok;
            continue;
        }
        ++refused;
        EXPECT_EQ(r.code, 2) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
    stop = true;
    writer.join();
    EXPECT_GT(refused, 0) << "the rewrites were never seen";
}

}  // namespace
