// `caustic tolerance` as a user runs it: the report folder, its reproducibility, its page in
// a real browser, and bad input that writes nothing.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "caustic/scene/scene_io.h"
#include "command.h"
#include "design_fixture.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using caustic::test::slurp;
using Result = caustic::test::CommandResult;

Result run(const std::string& command, const fs::path& dir) {
    return caustic::test::runCommand(command, dir);
}

Result tolerance(const std::string& args, const fs::path& dir) {
    return run(std::string(CAUSTIC_BIN) + " tolerance " + args, dir);
}

const char* kStudy =
    " --precision 0.005 0.02 --trials 40 --sweep 0.002,0.01,0.05 --sweep-trials 8"
    " --sensitivity-regions 4 --sensitivity-trials 1";

class ToleranceCli : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        // Per process: other checkouts on the machine may run this suite at the same time.
        root_ = fs::temp_directory_path() / ("caustic_tolerance_cli_" + std::to_string(::getpid()));
        fs::remove_all(root_);
        fs::create_directories(root_);
        caustic::test::writeDesignFolder(root_ / "design", caustic::test::smallMirrorScene());
        const std::string design = (root_ / "design").string();
        first_ = tolerance(
            design + " -o " + (root_ / "a").string() + kStudy + " --no-progress --threads 1",
            root_);
        second_ =
            tolerance(design + " -o " + (root_ / "b").string() + kStudy + " --threads 2", root_);
    }
    static void TearDownTestSuite() { fs::remove_all(root_); }
    void SetUp() override {
        ASSERT_EQ(first_.code, 0) << first_.err;
        ASSERT_EQ(second_.code, 0) << second_.err;
    }
    static fs::path root_;
    static Result first_, second_;
};
fs::path ToleranceCli::root_;
Result ToleranceCli::first_, ToleranceCli::second_;

TEST_F(ToleranceCli, WritesTheReportFolder) {
    const fs::path a = root_ / "a";
    for (const char* f :
         {"report.html", "report.json", "trials.csv", "images/nominal.exr", "images/target.exr",
          "images/p0.02_worst.exr", "surfaces/p0.005_typical.json", "surfaces/p0.02_worst.json"})
        EXPECT_TRUE(fs::is_regular_file(a / f)) << f;
    const json r = json::parse(slurp(a / "report.json"));
    ASSERT_EQ(r["studies"].size(), 2u);
    EXPECT_EQ(r["studies"][1]["trials"], 40);
    EXPECT_EQ(r["sweep"].size(), 3u);
    EXPECT_EQ(r["render"]["samples_per_patch"], 512);  // twice the design's
    EXPECT_EQ(r["design"]["summary"]["kind"], "synthetic");
    // One CSV row per trial: 2 studies of 40, 3 sweep points of 8, and the header.
    const std::string csv = slurp(a / "trials.csv");
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 80 + 24);
    // The worst trial's surface is the nominal plus errors within +-0.02 mm.
    const caustic::Surface nominal = caustic::loadSurface((root_ / "design/surface.json").string());
    const caustic::Surface worst = caustic::loadSurface((a / "surfaces/p0.02_worst.json").string());
    double largest = 0;
    for (std::size_t i = 0; i < worst.heightsMm().size(); ++i)
        largest = std::max(largest, std::fabs(worst.heightsMm()[i] - nominal.heightsMm()[i]));
    EXPECT_LE(largest, 0.02);
    EXPECT_GT(largest, 0.019);
    EXPECT_NE(first_.out.find("renders of 169 patches x 512 samples"), std::string::npos)
        << first_.out;
}

TEST_F(ToleranceCli, SameSeedGivesTheSameReportWhateverTheThreads) {
    EXPECT_EQ(slurp(root_ / "a/report.json"), slurp(root_ / "b/report.json"));
    EXPECT_EQ(slurp(root_ / "a/trials.csv"), slurp(root_ / "b/trials.csv"));
    const Result other = tolerance((root_ / "design").string() + " -o " + (root_ / "c").string() +
                                       kStudy + " --no-progress --seed 7",
                                   root_);
    ASSERT_EQ(other.code, 0) << other.err;
    EXPECT_NE(slurp(root_ / "a/trials.csv"), slurp(root_ / "c/trials.csv"));
}

TEST_F(ToleranceCli, ShowsProgressOnStderr) {
    EXPECT_NE(second_.err.find("100% "), std::string::npos) << second_.err;
    EXPECT_EQ(first_.err, "");  // --no-progress
}

// Opens `page` inside a checker page in headless Chromium and returns what the checker saw:
// "images N decoded K broken B" once the page has loaded.
std::string checkInChromium(const fs::path& page, const fs::path& dir) {
    const fs::path checker = page.parent_path() / ("check_" + page.stem().string() + ".html");
    std::ofstream(checker) << "<html><body><iframe id=\"f\" src=\"" << page.filename().string()
                           << "\" width=\"1300\" height=\"900\"></iframe><pre id=\"r\">no load"
                              "</pre><script>\n"
                              "document.getElementById('f').addEventListener('load', function() {\n"
                              "  var d = this.contentDocument, ok = 0, bad = 0;\n"
                              "  if (!d) { document.getElementById('r').textContent = 'no access';"
                              " return; }\n"
                              "  for (var i of d.images) (i.complete && i.naturalWidth > 0) ? ok++ "
                              ": bad++;\n"
                              "  document.getElementById('r').textContent = 'images ' + "
                              "d.images.length + ' decoded ' + ok + ' broken ' + bad;\n"
                              "});\n</script></body></html>\n";
    const fs::path profile = dir / ("chromium-profile-" + page.stem().string());
    fs::remove_all(profile);
    fs::create_directories(profile);
    const std::string cmd =
        "timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
        "--disable-background-networking --disable-component-update --disable-sync "
        "--allow-file-access-from-files --user-data-dir=" +
        profile.string() + " --dump-dom file://" + checker.string();
    const Result r = run(cmd, dir);
    const std::string open = "<pre id=\"r\">";
    const std::size_t from = r.out.find(open);
    const std::size_t to = from == std::string::npos ? from : r.out.find("</pre>", from);
    if (to == std::string::npos)
        return "chromium printed no result (exit " + std::to_string(r.code) + ")";
    return r.out.substr(from + open.size(), to - from - open.size());
}

TEST_F(ToleranceCli, PageRendersInChromiumWithEveryImage) {
    if (std::system("command -v chromium >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh installs it)";
    const fs::path a = root_ / "a";
    const std::string page = slurp(a / "report.html");
    // Self-contained: every src= and href= is an inline image, nothing is fetched. (Scanned
    // by hand: std::regex recurses per character and overflows on megabyte data URIs.)
    int images = 0;
    for (const std::string attr : {"src=\"", "href=\""})
        for (std::size_t at = page.find(attr); at != std::string::npos;
             at = page.find(attr, at + 1)) {
            const std::string value = page.substr(at + attr.size(), 40);
            EXPECT_EQ(value.rfind("data:image/png;base64,", 0), 0u) << attr << value;
            ++images;
        }
    EXPECT_EQ(page.find("<link"), std::string::npos);
    // 2 studies x (caustics, histograms, sensitivity) + the sweep.
    EXPECT_EQ(images, 7);
    EXPECT_EQ(checkInChromium(a / "report.html", root_), "images 7 decoded 7 broken 0");
    // The checker sees a broken image when there is one.
    std::string broken = page;
    const std::size_t at = broken.find("base64,") + 7;
    broken.replace(at, 200, "AAAA");
    std::ofstream(a / "broken.html") << broken;
    EXPECT_EQ(checkInChromium(a / "broken.html", root_), "images 7 decoded 6 broken 1");
}

class ToleranceCliInput : public ::testing::Test {
  protected:
    void SetUp() override { dir_ = caustic::test::freshTestDir("caustic_tolerance_input_"); }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path dir_;
};

TEST_F(ToleranceCliInput, BadInputStopsWithOneLineAndWritesNothing) {
    caustic::test::writeDesignFolder(dir_ / "design", caustic::test::smallMirrorScene());
    json noTarget = json::parse(slurp(dir_ / "design/scene.json"));
    noTarget.erase("target");
    fs::create_directories(dir_ / "untargeted");
    fs::copy(dir_ / "design/surface.json", dir_ / "untargeted/surface.json");
    std::ofstream(dir_ / "untargeted/scene.json") << noTarget.dump();
    std::ofstream(dir_ / "a_file") << "x";
    const std::string d = (dir_ / "design").string(), out = (dir_ / "out").string();
    struct Case {
        std::string args, needle;
    } cases[] = {
        {d + " -o " + out + " --spec 'relrms=0.1'", "--spec"},
        {d + " -o " + out + " --spec 'colour<=3'", "ssim_target"},
        // Only the documented forms: a strict comparison is refused, naming the ones accepted.
        {d + " -o " + out + " --spec 'relrms<0.1'", "METRIC<=LIMIT or METRIC>=LIMIT"},
        {d + " -o " + out + " --spec 'efficiency>0.45'", "METRIC<=LIMIT or METRIC>=LIMIT"},
        // Numbers read as a person would write the refusal.
        {d + " -o " + out + " --trials -5",
         "--trials: expected a whole number from 1 to 1000000, got -5"},
        {d + " -o " + out + " --trials 2.5",
         "--trials: expected a whole number from 1 to 1000000, got 2.5"},
        {d + " -o " + out + " --yield-goal 2", "--yield-goal: expected a share from 0 to 1, got 2"},
        {d + " -o " + out + " --precision x",
         "--precision: expected a precision in mm >= 0, got x"},
        {d + " -o " + out + " --sweep 0.01,x", "--sweep"},
        {d + " -o " + out + " --model wobbly", "--model"},
        {(dir_ / "missing").string() + " -o " + out, "design folder"},
        {(dir_ / "untargeted").string() + " -o " + out, "/target"},
        {d + " -o " + (dir_ / "a_file").string(), "a_file"},
        {d + " -o " + (dir_ / "a_file/such/folder").string(), "a_file is not a folder"},
    };
    for (const Case& c : cases) {
        const Result r = tolerance(c.args, dir_);
        EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.args << "\n" << r.err;
        EXPECT_NE(r.err.find(c.needle), std::string::npos) << c.args << "\n" << r.err;
        EXPECT_FALSE(fs::exists(out)) << c.args;
    }
}

}  // namespace
