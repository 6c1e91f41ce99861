// `caustic tolerance` interrupted as a user or a batch system would (Ctrl-C, SIGTERM,
// SIGKILL) and resumed with --resume: it ends with the report of the uninterrupted study,
// byte for byte; the progress bar goes on from where it stopped; a checkpoint is never
// replaced by another study, nor resumed against changed inputs.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "caustic/image_io.h"
#include "command.h"
#include "design_fixture.h"

namespace {

namespace fs = std::filesystem;
using caustic::test::slurp;
using nlohmann::json;

// Long enough to be interrupted three times (hundreds of renders, checkpoints every batch).
const char* kStudy =
    "--precision 0.005 0.02 --sweep 0.01,0.05 --sweep-trials 40 --sensitivity-regions 2 "
    "--sensitivity-trials 2 --noise-floor 1 --threads 2";

std::vector<std::string> words(const std::string& s) {
    std::vector<std::string> out;
    std::istringstream in(s);
    for (std::string w; in >> w;) out.push_back(w);
    return out;
}

class ToleranceResumeCli : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = caustic::test::freshTestDir("caustic_resume_cli_");
        caustic::test::writeDesignFolder(dir_ / "design", caustic::test::smallMirrorScene());
    }
    void TearDown() override { fs::remove_all(dir_); }

    // Starts `caustic tolerance design -o out <study> extra...`, output in dir_/name.out/.err.
    pid_t start(const fs::path& out, const std::vector<std::string>& extra, const std::string& name,
                const std::string& trials = "150") {
        std::vector<std::string> args = {CAUSTIC_BIN, "tolerance",  (dir_ / "design").string(),
                                         "-o",        out.string(), "--trials",
                                         trials};
        for (const std::string& w : words(kStudy)) args.push_back(w);
        args.insert(args.end(), extra.begin(), extra.end());
        const std::string o = (dir_ / (name + ".out")).string(),
                          e = (dir_ / (name + ".err")).string();
        const pid_t pid = fork();
        if (pid == 0) {
            if (!freopen(o.c_str(), "w", stdout) || !freopen(e.c_str(), "w", stderr)) _exit(126);
            std::vector<char*> argv;
            for (std::string& a : args) argv.push_back(a.data());
            argv.push_back(nullptr);
            execv(CAUSTIC_BIN, argv.data());
            _exit(127);
        }
        return pid;
    }
    // Exit code, or 128 + the signal that ended it.
    static int wait(pid_t pid) {
        int status = 0;
        waitpid(pid, &status, 0);
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    int runToEnd(const fs::path& out, const std::vector<std::string>& extra,
                 const std::string& name, const std::string& trials = "150") {
        return wait(start(out, extra, name, trials));
    }
    // Trials recorded in the checkpoint (-1: none yet). The file is replaced atomically, so
    // what is read is always a whole checkpoint.
    static long long checkpointTrials(const fs::path& out) {
        const std::string bytes = slurp(out / "checkpoint.bin");
        const std::size_t a = bytes.find('\n'), b = bytes.find('\n', a + 1);
        if (bytes.empty() || a == std::string::npos || b == std::string::npos) return -1;
        const json h = json::parse(bytes.substr(a + 1, b - a - 1));
        long long n = 0;
        for (const json& r : h["state"]["runs"]) n += r["trials"].get<long long>();
        return n;
    }
    // Waits until the checkpoint holds more than `than` trials; false when `pid` ended first.
    static bool waitForCheckpoint(const fs::path& out, long long than, pid_t pid) {
        for (int i = 0; i < 6000; ++i) {
            if (checkpointTrials(out) > than) return true;
            if (waitpid(pid, nullptr, WNOHANG) == pid) return false;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        return false;
    }
    fs::path dir_;
};

TEST_F(ToleranceResumeCli, InterruptedThreeWaysAndResumedEqualsUninterrupted) {
    ASSERT_EQ(runToEnd(dir_ / "whole", {"--no-progress"}, "whole"), 0) << slurp(dir_ / "whole.err");
    const fs::path out = dir_ / "out";
    long long done = -1;
    int round = 0;
    for (int sig : {SIGINT, SIGTERM, SIGKILL}) {
        const std::string name = "round" + std::to_string(round++);
        const pid_t pid = start(out, {"--checkpoint-interval", "0", "--resume"}, name);
        ASSERT_TRUE(waitForCheckpoint(out, done, pid))
            << "the study ended before it could be interrupted: " << slurp(dir_ / (name + ".err"));
        kill(pid, sig);
        const int code = wait(pid);
        EXPECT_EQ(code, 128 + sig) << slurp(dir_ / (name + ".err"));
        EXPECT_FALSE(fs::exists(out / "report.json"));
        const long long now = checkpointTrials(out);
        EXPECT_GT(now, done) << "each round gets further";
        if (sig != SIGKILL) {
            const std::string err = slurp(dir_ / (name + ".err"));
            EXPECT_NE(err.find("continue it with --resume"), std::string::npos) << err;
        }
        // The progress bar of the next round starts where this one stopped.
        if (round > 1) {
            const std::string err = slurp(dir_ / (name + ".err"));
            long long first = -1, total = 0;
            const std::size_t pct = err.find("% ");
            ASSERT_NE(pct, std::string::npos) << err;
            std::sscanf(err.c_str() + pct + 2, "%lld/%lld", &first, &total);
            EXPECT_GE(first, done + 1) << err;
        }
        done = now;
    }
    ASSERT_EQ(runToEnd(out, {"--resume", "--no-progress"}, "last"), 0) << slurp(dir_ / "last.err");
    EXPECT_FALSE(fs::exists(out / "checkpoint.bin"));
    for (const char* f :
         {"report.json", "trials.csv", "surfaces/p0.005_typical.json", "surfaces/p0.02_worst.json"})
        EXPECT_EQ(slurp(out / f), slurp(dir_ / "whole" / f)) << f;
    EXPECT_FALSE(slurp(out / "report.json").empty());
    // The images' pixels (their files also hold the time they were written).
    for (const char* f :
         {"images/nominal.exr", "images/p0.005_typical.exr", "images/p0.02_worst.exr"})
        EXPECT_TRUE(caustic::readImageLuminance((out / f).string()).image.pixels ==
                    caustic::readImageLuminance((dir_ / "whole" / f).string()).image.pixels)
            << f;
}

TEST_F(ToleranceResumeCli, ReportsAndCheckpointsAreReplacedOnlyWhenAsked) {
    const fs::path out = dir_ / "out";
    const pid_t pid = start(out, {"--checkpoint-interval", "0", "--no-progress"}, "first");
    ASSERT_TRUE(waitForCheckpoint(out, 0, pid)) << slurp(dir_ / "first.err");
    kill(pid, SIGTERM);
    ASSERT_EQ(wait(pid), 128 + SIGTERM);
    const std::string checkpoint = slurp(out / "checkpoint.bin");
    auto oneLine = [&](const std::vector<std::string>& extra, const std::string& needle) {
        const int code = runToEnd(out, extra, "refused");
        const std::string err = slurp(dir_ / "refused.err");
        EXPECT_EQ(code, 2) << err;
        EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
        EXPECT_NE(err.find(needle), std::string::npos) << err;
        EXPECT_EQ(slurp(out / "checkpoint.bin"), checkpoint) << "left as it was";
        EXPECT_FALSE(fs::exists(out / "report.json"));
    };
    // Not continued or replaced unless asked.
    oneLine({}, "--resume");
    oneLine({"--resume", "--force"}, "--force");
    // Changed inputs (here the design's surface, edited since the interruption).
    const std::string surface = slurp(dir_ / "design/surface.json");
    json s = json::parse(surface);
    s["heights"][3] = s["heights"][3].get<double>() + 1e-9;
    std::ofstream(dir_ / "design/surface.json") << s.dump();
    oneLine({"--resume"}, "/inputs/design/surface_fnv1a64");
    std::ofstream(dir_ / "design/surface.json") << surface;
    oneLine({"--resume", "--seed", "3"}, "/inputs/options/seed");
    // --force gives the interrupted study up and runs a new one; a finished report is then
    // replaced only with --force, and --resume has nothing to continue.
    ASSERT_EQ(runToEnd(out, {"--force", "--no-progress"}, "forced", "20"), 0)
        << slurp(dir_ / "forced.err");
    EXPECT_FALSE(fs::exists(out / "checkpoint.bin"));
    const std::string report = slurp(out / "report.json");
    for (const auto& extra : {std::vector<std::string>{}, std::vector<std::string>{"--resume"}}) {
        const int code = runToEnd(out, extra, "again");
        const std::string err = slurp(dir_ / "again.err");
        EXPECT_EQ(code, 2) << err;
        EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
        EXPECT_NE(err.find("--force"), std::string::npos) << err;
        EXPECT_EQ(slurp(out / "report.json"), report);
    }
    // --resume in a new folder simply runs the study.
    EXPECT_EQ(runToEnd(dir_ / "fresh", {"--resume", "--no-progress"}, "fresh", "20"), 0)
        << slurp(dir_ / "fresh.err");
    EXPECT_TRUE(fs::exists(dir_ / "fresh/report.json"));
}

}  // namespace
