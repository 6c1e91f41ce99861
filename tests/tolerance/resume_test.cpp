// An interrupted tolerance study, resumed from its checkpoint, ends with bit for bit the
// result of the uninterrupted study: stopped at many points, through the checkpoint file,
// with other batch sizes on the way. A checkpoint of other inputs, or a damaged one, is
// refused with an InputError that names the file and the key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "caustic/base/error.h"
#include "caustic/optimize/checkpoint.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/tolerance_checkpoint.h"
#include "caustic/tolerance_report.h"
#include "caustic/tolerance_study.h"
#include "command.h"
#include "design_fixture.h"

namespace caustic {
namespace {

namespace fs = std::filesystem;

// Every phase of a study: two precisions, the sensitivity map, a sweep that reuses one
// precision's trials, the noise floor; small batches, so that there are many places to stop.
ToleranceOptions studyOptions() {
    ToleranceOptions o;
    o.precisionsMm = {0.005, 0.02};
    o.trials = 24;
    o.sweepMm = {0.002, 0.02, 0.05};
    o.sweepTrials = 10;
    o.sensitivityRegions = 2;
    o.sensitivityTrials = 1;
    o.noiseFloorRenders = 2;
    o.batch = 5;
    return o;
}

// The CPU renderer, counting the images it renders.
class CountingRenderer final : public Renderer {
  public:
    CountingRenderer(const Scene& s, const SurfaceGrid& g)
        : cpu_(s, g, RenderSettings::fromScene(s.render), 2) {}
    void render(const double* h, int batch, double* out) override {
        images += batch;
        cpu_.render(h, batch, out);
    }
    void mse(const double* h, int batch, const double* t, double* m) override {
        cpu_.mse(h, batch, t, m);
    }
    void setSampleSeed(std::uint32_t seed) override { cpu_.setSampleSeed(seed); }
    void jacobianVector(const double* h, const double* v, double* jv) override {
        cpu_.jacobianVector(h, v, jv);
    }
    void jacobianTransposeVector(const double* h, const double* w, double* jtw) override {
        cpu_.jacobianTransposeVector(h, w, jtw);
    }
    std::string name() const override { return cpu_.name(); }
    const Scene& scene() const override { return cpu_.scene(); }
    const SurfaceGrid& grid() const override { return cpu_.grid(); }
    const RenderSettings& settings() const override { return cpu_.settings(); }
    long long images = 0;

  private:
    CpuRenderer cpu_;
};

struct Study {
    DesignFolder design = test::makeDesign(test::smallMirrorScene());
    Scene scene;
    std::unique_ptr<CountingRenderer> renderer;
    Study() {
        scene = design.loaded.scene;
        scene.render.samplesPerPatch = 128;
        renderer = std::make_unique<CountingRenderer>(scene, design.surface.grid());
    }
    // Runs until `stopAfter` batches have been rendered in this call (< 0: to the end).
    std::optional<ToleranceResult> run(const ToleranceOptions& o, const StudyJournal* resume,
                                       int stopAfter, StudyJournal* journal) {
        StudyControl c;
        c.resume = resume;
        c.resumeFile = "checkpoint.bin";
        int batches = 0;
        c.afterBatch = [&](const StudyJournal& j) {
            *journal = j;
            return stopAfter < 0 || ++batches < stopAfter;
        };
        renderer->images = 0;
        return runToleranceStudy(*renderer, design, o, {}, c);
    }
};

// Everything a result holds that a file or the command shows, as bytes.
std::string fingerprintOf(const ToleranceResult& r, const DesignFolder& d) {
    std::string s = toleranceReportJson(r, d) + toleranceTrialsCsv(r);
    auto add = [&](const std::vector<double>& v) {
        s.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
    };
    add(r.nominal.pixels);
    for (const auto& st : r.studies) {
        add(st.typical.pixels);
        add(st.worst.pixels);
        add(st.typicalHeightsMm);
        add(st.worstHeightsMm);
        add(st.sensitivity.mseNominal);
    }
    s.append(reinterpret_cast<const char*>(r.noiseFloor.data()), sizeof r.noiseFloor);
    return s;
}

class ToleranceResume : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("caustic_resume_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    // The journal through the checkpoint file and back.
    StudyJournal throughFile(const Study& s, const ToleranceOptions& o, const StudyJournal& j) {
        const std::string path = (dir_ / kToleranceCheckpointFile).string();
        const nlohmann::json inputs = toleranceCheckpointInputs(s.design, o, *s.renderer);
        writeCheckpoint(path, toleranceCheckpoint(inputs, j));
        const Checkpoint c = readCheckpoint(path, "tolerance");
        requireSameInputs(c, inputs, path);
        return journalFromCheckpoint(c, path);
    }
    fs::path dir_;
};

TEST_F(ToleranceResume, ResumedAnywhereEqualsUninterruptedBitForBit) {
    Study s;
    const ToleranceOptions o = studyOptions();
    StudyJournal full;
    const auto whole = s.run(o, nullptr, -1, &full);
    ASSERT_TRUE(whole);
    const long long wholeImages = s.renderer->images;
    const std::string expected = fingerprintOf(*whole, s.design);
    // 2 x (24 trials + 4 regions) + the sweep's 10 + 10 new trials, in batches of 5 or fewer.
    int batches = 0;
    for (const auto& r : full.runs) batches += (int(r.records.size()) + 4) / 5;
    ASSERT_GT(batches, 15);
    for (int stop : {1, 2, 3, 5, 6, 7, 9, batches / 2, batches - 2, batches - 1}) {
        StudyJournal j;
        ASSERT_FALSE(s.run(o, nullptr, stop, &j)) << stop;
        const StudyJournal back = throughFile(s, o, j);
        EXPECT_EQ(back.trialRenders(), j.trialRenders());
        StudyJournal end;
        const auto resumed = s.run(o, &back, -1, &end);
        ASSERT_TRUE(resumed) << stop;
        EXPECT_EQ(fingerprintOf(*resumed, s.design), expected) << "stopped after batch " << stop;
        // The recorded trials were taken, not rendered again.
        EXPECT_EQ(s.renderer->images, wholeImages - back.trialRenders()) << stop;
    }
    // And their values are what the resumed result is made of: a changed record shows.
    StudyJournal j;
    ASSERT_FALSE(s.run(o, nullptr, 3, &j));
    j.runs[0].records[2].values[int(Metric::RelRmsNominal)] *= 1.5;
    StudyJournal end;
    EXPECT_NE(fingerprintOf(*s.run(o, &j, -1, &end), s.design), expected);
}

TEST_F(ToleranceResume, InterruptedAgainAndAgainWithOtherBatchesEqualsUninterrupted) {
    Study s;
    ToleranceOptions o = studyOptions();
    StudyJournal full;
    const std::string expected = fingerprintOf(*s.run(o, nullptr, -1, &full), s.design);
    StudyJournal j;
    ASSERT_FALSE(s.run(o, nullptr, 3, &j));
    int rounds = 0;
    for (int batch : {1, 7, 3, 256, 2, 11}) {
        o.batch = batch;  // images are the same bits in batches of any size
        const StudyJournal back = throughFile(s, o, j);
        StudyJournal next;
        if (s.run(o, &back, 4, &next)) break;
        EXPECT_GT(next.trialRenders(), back.trialRenders());
        j = next;
        ++rounds;
    }
    EXPECT_GE(rounds, 3);
    const auto last = s.run(o, &j, -1, &full);
    ASSERT_TRUE(last);
    EXPECT_EQ(fingerprintOf(*last, s.design), expected);
}

TEST_F(ToleranceResume, CheckpointOfOtherInputsIsRefusedNamingTheKey) {
    Study s;
    ToleranceOptions o = studyOptions();
    StudyJournal j;
    ASSERT_FALSE(s.run(o, nullptr, 2, &j));
    const std::string path = (dir_ / kToleranceCheckpointFile).string();
    writeCheckpoint(path,
                    toleranceCheckpoint(toleranceCheckpointInputs(s.design, o, *s.renderer), j));
    const Checkpoint c = readCheckpoint(path, "tolerance");
    auto refusal = [&](const ToleranceOptions& other, const DesignFolder& d) {
        try {
            requireSameInputs(c, toleranceCheckpointInputs(d, other, *s.renderer), path);
        } catch (const InputError& e) {
            EXPECT_EQ(e.file(), path);
            return e.pointer();
        }
        return std::string("accepted");
    };
    ToleranceOptions seed = o;
    seed.seed = 7;
    EXPECT_EQ(refusal(seed, s.design), "/inputs/options/seed");
    ToleranceOptions trials = o;
    trials.trials = 25;
    EXPECT_EQ(refusal(trials, s.design), "/inputs/options/trials");
    DesignFolder changed = s.design;
    changed.surface.heightsMm()[17] += 1e-12;  // a surface file edited since the interruption
    EXPECT_EQ(refusal(o, changed), "/inputs/design/surface_fnv1a64");
    ToleranceOptions threads = o;
    threads.threads = 1;  // changes no number
    threads.batch = 3;
    EXPECT_EQ(refusal(threads, s.design), "accepted");
}

TEST_F(ToleranceResume, DamagedCheckpointsAreInputErrors) {
    Study s;
    const ToleranceOptions o = studyOptions();
    StudyJournal j;
    ASSERT_FALSE(s.run(o, nullptr, 4, &j));
    const fs::path path = dir_ / kToleranceCheckpointFile;
    writeCheckpoint(path.string(),
                    toleranceCheckpoint(toleranceCheckpointInputs(s.design, o, *s.renderer), j));
    const std::string good = test::slurp(path);
    const std::size_t header = good.find('\n', good.find('\n') + 1) + 1;
    auto pointerFor = [&](const std::string& bytes, const char* command = "tolerance") {
        std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
        try {
            journalFromCheckpoint(readCheckpoint(path.string(), command), path.string());
        } catch (const InputError& e) {
            EXPECT_EQ(e.file(), path.string());
            EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
            return e.pointer();
        }
        return std::string("accepted");
    };
    EXPECT_EQ(pointerFor(good), "accepted");
    EXPECT_EQ(pointerFor(good, "design"), "/command");
    EXPECT_EQ(pointerFor(good.substr(0, good.size() - 3)), "/payload/doubles");
    EXPECT_EQ(pointerFor(good.substr(0, header / 2)), "");
    std::string flipped = good;
    flipped[header + 100] ^= 0x10;
    EXPECT_EQ(pointerFor(flipped), "/payload/fnv1a64");
    std::string version = good;
    version[std::strlen("caustic-checkpoint ")] = '9';
    EXPECT_EQ(pointerFor(version), "");
    EXPECT_EQ(pointerFor(""), "");
    EXPECT_EQ(pointerFor(std::string(5000, '\x7f')), "");
    // A state whose offsets point past the payload.
    std::string state = good;
    const std::size_t at = state.find("\"offset\":0");
    ASSERT_NE(at, std::string::npos);
    state.replace(at, 10, "\"offset\":9999999");
    EXPECT_EQ(pointerFor(state), "/state/runs/0/offset");
}

TEST_F(ToleranceResume, AJournalOfAnotherPlanIsRefusedNamingTheRun) {
    Study s;
    const ToleranceOptions o = studyOptions();
    StudyJournal j;
    ASSERT_FALSE(s.run(o, nullptr, 8, &j));
    ASSERT_GE(j.runs.size(), 2u);
    for (int k : {0, 1}) {
        StudyJournal bad = j;
        bad.runs[k].precisionMm = 0.03;
        StudyJournal ignored;
        try {
            s.run(o, &bad, -1, &ignored);
            ADD_FAILURE() << "run " << k << " of another precision was accepted";
        } catch (const InputError& e) {
            EXPECT_EQ(e.file(), "checkpoint.bin");
            EXPECT_EQ(e.pointer(), "/state/runs/" + std::to_string(k));
        }
    }
    StudyJournal partial = j;  // a run cut short before the last one
    partial.runs[0].records.pop_back();
    StudyJournal ignored;
    EXPECT_THROW(s.run(o, &partial, -1, &ignored), InputError);
}

}  // namespace
}  // namespace caustic
