// caustic tolerance DESIGN_DIR -o REPORT_DIR: the milling-tolerance Monte Carlo of a design
// and its report (docs/tolerance.md).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"
#include "caustic/design/backend.h"
#include "caustic/design_folder.h"
#include "caustic/optimize/checkpoint.h"
#include "caustic/tolerance_checkpoint.h"
#include "caustic/tolerance_report.h"
#include "caustic/tolerance_study.h"
#include "cli_common.h"
#include "commands.h"
#include "mpi_ranks.h"
#include "number_checks.h"
#include "progress.h"
#include "stop_signals.h"

namespace caustic::cli {

namespace {

namespace fs = std::filesystem;

struct ToleranceArgs {
    std::string design, output;
    std::vector<double> precisionsMm;
    std::string model;
    double correlationLengthMm = 0;
    int trials = 0;
    long long seed = -1;
    std::vector<std::string> specs;
    std::string sweep;
    bool sweepGiven = false;
    int sweepTrials = -1;
    int sensitivityRegions = -1;
    int sensitivityTrials = 0;
    double yieldGoal = -1;
    double metricBlurPx = -1;
    int noiseFloorRenders = -1;
    bool noProgress = false;
    bool resume = false, force = false;
    double checkpointIntervalS = 30;
    std::string compare;  // another design of the same scene, studied alike
    RenderFlags flags;
};

// The first top-level key (the optimizer aside) in which two scenes differ, "" if none.
std::string firstDifference(const nlohmann::json& a, const nlohmann::json& b) {
    nlohmann::json x = a, y = b;
    x.erase("optimizer");
    y.erase("optimizer");
    for (auto it = x.begin(); it != x.end(); ++it)
        if (!y.contains(it.key()) || y[it.key()] != it.value()) return it.key();
    for (auto it = y.begin(); it != y.end(); ++it)
        if (!x.contains(it.key())) return it.key();
    return "";
}

// "0.005,0.01,0.2" -> values in mm; "none" or "" -> no sweep.
std::vector<double> parseSweep(const std::string& s) {
    std::vector<double> out;
    if (s.empty() || s == "none") return out;
    std::size_t at = 0;
    while (at <= s.size()) {
        const std::size_t comma = std::min(s.find(',', at), s.size());
        const std::string item = s.substr(at, comma - at);
        std::size_t used = 0;
        double v = 0;
        try {
            v = std::stod(item, &used);
        } catch (...) {
            used = 0;
        }
        if (used == 0 || used != item.size() || !std::isfinite(v) || !(v > 0))
            throw InputError("", "--sweep",
                             "expected precisions in mm > 0 separated by commas (e.g. "
                             "0.005,0.01,0.02,0.05,0.1,0.2) or none, got \"" +
                                 s + "\"");
        out.push_back(v);
        at = comma + 1;
    }
    if (out.size() > std::size_t(kMaxSweepPrecisions))
        throw InputError("", "--sweep",
                         "expected at most " + std::to_string(kMaxSweepPrecisions) +
                             " swept precisions, got " + std::to_string(out.size()));
    return out;
}

std::string percent(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f%%", 100 * v);
    return buf;
}

// The files of a finished report, any of which makes the folder "holding a report".
bool holdsReport(const fs::path& folder) {
    std::error_code ec;
    for (const char* f : {"report.json", "trials.csv", "report.html"})
        if (fs::exists(folder / f, ec)) return true;
    return false;
}

void runTolerance(const ToleranceArgs& a) {
    // Under mpirun, the processes share the trials; process 0 writes every file and says what
    // it did (docs/scale-out.md).
    const MpiSession mpi;
    // From here, Ctrl-C or SIGTERM stops the study after its batch, with a checkpoint.
    StopSignals stop;
    // Everything the user gave is checked before the first render.
    const DesignFolder design = loadDesignFolder(a.design);
    std::unique_ptr<DesignFolder> other;
    if (!a.compare.empty()) {
        other = std::make_unique<DesignFolder>(loadDesignFolder(a.compare));
        const std::string key = firstDifference(design.loaded.raw, other->loaded.raw);
        if (!key.empty())
            throw InputError(other->scenePath, "/" + key,
                             "expected a design of the same scene as " + design.scenePath +
                                 " (the same scene but for its optimizer), got another " + key);
        if (other->target.pixels != design.target.pixels)
            throw InputError(other->scenePath, "/target",
                             "expected the target of " + design.scenePath + ", got another");
    }
    ToleranceOptions o;
    readToleranceSection(design.loaded.raw, design.scenePath, &o);
    if (a.precisionsMm.size() > std::size_t(kMaxStudyPrecisions))
        throw InputError("", "--precision",
                         "expected at most " + std::to_string(kMaxStudyPrecisions) +
                             " precisions, got " + std::to_string(a.precisionsMm.size()));
    if (a.specs.size() > std::size_t(kMaxSpecs))
        throw InputError("", "--spec",
                         "expected at most " + std::to_string(kMaxSpecs) + " specs, got " +
                             std::to_string(a.specs.size()));
    if (!a.precisionsMm.empty()) o.precisionsMm = a.precisionsMm;
    for (double p : o.precisionsMm)
        if (!(p >= 0) || !std::isfinite(p))
            throw InputError("", "--precision", "expected precisions in mm >= 0");
    if (!a.model.empty())
        o.model.kind = a.model == "uniform"    ? ErrorModelKind::Uniform
                       : a.model == "gaussian" ? ErrorModelKind::Gaussian
                                               : ErrorModelKind::Correlated;
    if (a.correlationLengthMm > 0) o.model.correlationLengthMm = a.correlationLengthMm;
    if (a.trials > 0) o.trials = a.trials;
    if (a.seed >= 0) o.seed = static_cast<std::uint64_t>(a.seed);
    if (!a.specs.empty()) {
        o.specs.clear();
        for (const std::string& s : a.specs) o.specs.push_back(parseSpec(s, "", "--spec"));
    }
    if (a.sweepGiven) o.sweepMm = parseSweep(a.sweep);
    if (a.sweepTrials >= 0) o.sweepTrials = a.sweepTrials;
    if (o.sweepMm.empty()) o.sweepTrials = 0;
    if (a.sensitivityRegions >= 0) o.sensitivityRegions = a.sensitivityRegions;
    if (a.sensitivityTrials > 0) o.sensitivityTrials = a.sensitivityTrials;
    if (a.yieldGoal >= 0) o.yieldGoal = a.yieldGoal;
    if (a.metricBlurPx >= 0) o.metricBlurPx = a.metricBlurPx;
    if (a.noiseFloorRenders >= 0) o.noiseFloorRenders = a.noiseFloorRenders;
    o.threads = a.flags.threads;
    checkStudyBounds(o, design.surface.grid(), design.scenePath);
    checkFolderWritable(a.output);
    // An interrupted study is continued only when asked, a finished one replaced only when
    // asked (docs/tolerance.md).
    const fs::path out(a.output);
    const std::string checkpointPath = (out / kToleranceCheckpointFile).string();
    std::error_code ec;
    const bool interrupted = fs::exists(checkpointPath, ec);
    if (interrupted && !a.resume && !a.force)
        throw InputError(a.output, "",
                         std::string("expected a new report folder, found an interrupted study in "
                                     "it (") +
                             kToleranceCheckpointFile +
                             "); pass --resume to continue it or --force to start again");
    if (!interrupted && holdsReport(out) && !a.force)
        throw InputError(a.output, "",
                         a.resume ? "expected an interrupted study, found a finished one "
                                    "(report.json) and nothing to resume; pass --force to run "
                                    "it again"
                                  : "expected a new report folder, found a report in it; pass "
                                    "--force to overwrite it");

    // Trials render at twice the design's samples unless told otherwise.
    RenderFlags flags = a.flags;
    // One process per GPU where a host has several: each takes the one of its local rank.
    if (mpi.size() > 1 && cudaDeviceCount() > 0)
        flags.cudaDevice = mpi.localRank() % cudaDeviceCount();
    const Scene& designScene = design.loaded.scene;
    if (flags.samplesPerPatch <= 0)
        flags.samplesPerPatch =
            o.samplesPerPatch > 0 ? o.samplesPerPatch : 2 * designScene.render.samplesPerPatch;
    Scene scene;
    const RenderSettings settings = applyRenderFlags(designScene, flags, &scene);
    auto renderer = makeRenderer(scene, design.surface.grid(), settings, flags);

    // The checkpoint: its inputs are checked before the first render, it is written every
    // interval and when a signal stops the study, and removed once the report is written.
    const nlohmann::json inputs = toleranceCheckpointInputs(design, o, *renderer);
    StudyJournal resumed;
    StudyControl control;
    if (interrupted && a.resume) {
        const Checkpoint c = readCheckpoint(checkpointPath, "tolerance");
        requireSameInputs(c, inputs, checkpointPath);
        resumed = journalFromCheckpoint(c, checkpointPath);
        control.resume = &resumed;
        control.resumeFile = checkpointPath;
    } else if (interrupted && mpi.main()) {
        fs::remove(checkpointPath, ec);  // --force: that study is given up
    }
    mpi.barrier();  // every process has read what it needs of the folder
    CheckpointClock clock(a.checkpointIntervalS);
    // Batches of a quarter interval, 50 ms to 2 s: a signal is answered that soon, and a
    // checkpoint can be written that often.
    control.batchSeconds = std::clamp(a.checkpointIntervalS / 4, 0.05, 2.0);
    control.ranks = mpi.studyRanks();
    control.afterBatch = [&](const StudyJournal& journal) {
        if (mpi.main() && (StopSignals::requested() || clock.due())) {
            ensureDirectory(a.output);
            writeCheckpoint(checkpointPath, toleranceCheckpoint(inputs, journal));
            clock.mark();
        }
        return !StopSignals::requested();
    };

    std::unique_ptr<ProgressBar> bar;  // the study knows its render count once it starts
    const std::optional<ToleranceResult> study = runToleranceStudy(
        *renderer, design, o,
        [&](int done, int total, const char* phase) {
            if (!mpi.main()) return;
            if (!bar)
                bar = std::make_unique<ProgressBar>("tolerance", total, !a.noProgress, 10,
                                                    1 + resumed.trialRenders());
            bar->update(done, std::string("renders, ") + phase);
        },
        control);
    if (!study) {
        if (!mpi.main()) std::exit(StopSignals::exitCode());
        std::fflush(stdout);
        if (bar && !a.noProgress && ::isatty(STDERR_FILENO)) std::fputc('\n', stderr);
        std::fprintf(stderr,
                     "caustic: stopped by signal %d; the study so far is in %s (continue it "
                     "with --resume)\n",
                     StopSignals::signal(), checkpointPath.c_str());
        std::exit(StopSignals::exitCode());
    }
    if (bar) bar->finish("renders");
    // The other design, with the same options, seed and renderer (not checkpointed: a stop
    // during it ends the command, and --resume studies it again).
    std::optional<ToleranceResult> otherStudy;
    if (other) {
        StudyControl c2;
        c2.ranks = mpi.studyRanks();
        c2.batchSeconds = control.batchSeconds;
        c2.afterBatch = [](const StudyJournal&) { return !StopSignals::requested(); };
        std::unique_ptr<ProgressBar> bar2;
        otherStudy = runToleranceStudy(
            *renderer, *other, o,
            [&](int done, int total, const char*) {
                if (!mpi.main()) return;
                if (!bar2)
                    bar2 = std::make_unique<ProgressBar>("compare", total, !a.noProgress, 10, 1);
                bar2->update(done, "renders of " + a.compare);
            },
            c2);
        if (!otherStudy) {
            if (mpi.main())
                std::fprintf(stderr,
                             "caustic: stopped by signal %d while studying %s for the "
                             "comparison; --resume studies it again\n",
                             StopSignals::signal(), a.compare.c_str());
            std::exit(StopSignals::exitCode());
        }
        if (bar2) bar2->finish("renders");
    }
    if (!mpi.main()) return;
    const ToleranceResult& r = *study;
    const auto t0 = std::chrono::steady_clock::now();
    ToleranceComparison comparison;
    if (otherStudy) comparison = {other.get(), &*otherStudy};
    writeToleranceReport(r, design, a.output, comparison);
    fs::remove(checkpointPath, ec);
    const double reportS =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    const SurfaceGrid& g = design.surface.grid();
    const MetricValues& n = r.nominalValues;
    std::printf("tolerance study of %s: %s, %s errors, seed %llu\n", design.scenePath.c_str(),
                gridDescription(g).c_str(), errorModelName(o.model.kind),
                static_cast<unsigned long long>(o.seed));
    auto kindOf = [](const DesignFolder& d) {
        const nlohmann::json rec = robustDesignRecord(d);
        if (rec.is_null()) return std::string("a nominal design");
        char buf[200];
        std::snprintf(buf, sizeof buf, "a robust design (%d perturbations at %g mm)",
                      rec.value("perturbations", 0), rec.value("precision_mm", 0.0));
        return std::string(buf);
    };
    std::printf("design: %s\n", kindOf(design).c_str());
    std::printf("nominal: relrms_target %.4g, ssim_target %.4g, efficiency %.4g\n",
                n[int(Metric::RelRmsTarget)], n[int(Metric::SsimTarget)],
                n[int(Metric::Efficiency)]);
    for (const Study& st : r.studies) {
        const auto& s = st.summaries;
        std::printf(
            "precision %g mm, %zu trials: relrms_nominal mean %.4g p95 %.4g; ssim_target mean "
            "%.4g p95 %.4g; efficiency mean %.4g\n",
            st.precisionMm, st.trials.size(), s[int(Metric::RelRmsNominal)].mean,
            s[int(Metric::RelRmsNominal)].p95, s[int(Metric::SsimTarget)].mean,
            s[int(Metric::SsimTarget)].p95, s[int(Metric::Efficiency)].mean);
        for (std::size_t k = 0; k < r.specs.size(); ++k)
            std::printf("  yield %s: %s (95%% Wilson %s to %s)\n", r.specs[k].text.c_str(),
                        percent(double(st.passes[k]) / double(st.trials.size())).c_str(),
                        percent(st.yields[k].lo).c_str(), percent(st.yields[k].hi).c_str());
    }
    if (otherStudy) {
        std::printf("against %s, %s, the same trials:\n", a.compare.c_str(),
                    kindOf(*other).c_str());
        for (std::size_t k = 0; k < r.studies.size(); ++k) {
            const auto& s = r.studies[k].summaries;
            const auto& t = otherStudy->studies[k].summaries;
            std::printf(
                "  precision %g mm: relrms_nominal mean %.4g (other %.4g); relrms_target "
                "nominal %.4g (other %.4g), mean %.4g (other %.4g)\n",
                r.studies[k].precisionMm, s[int(Metric::RelRmsNominal)].mean,
                t[int(Metric::RelRmsNominal)].mean, n[int(Metric::RelRmsTarget)],
                otherStudy->nominalValues[int(Metric::RelRmsTarget)],
                s[int(Metric::RelRmsTarget)].mean, t[int(Metric::RelRmsTarget)].mean);
        }
    }
    if (!r.sweep.empty()) {
        if (r.requiredPrecisionMm >= 0)
            std::printf("sweep: every spec met by %s of trials up to %g mm\n",
                        percent(o.yieldGoal).c_str(), r.requiredPrecisionMm);
        else
            std::printf("sweep: no swept precision meets every spec in %s of trials\n",
                        percent(o.yieldGoal).c_str());
    }
    std::printf(
        "%d renders of %d patches x %d samples in %.2f s on %s (render %.2f s, errors and "
        "metrics %.2f s); report %.2f s\n",
        r.timing.renders, g.patchCount(), r.samplesPerPatch, r.timing.totalS, r.backend.c_str(),
        r.timing.renderS, r.timing.metricsS, reportS);
    std::printf("wrote %s/report.html, report.json, trials.csv, images/, surfaces/\n",
                a.output.c_str());
}

}  // namespace

void addToleranceCommand(CLI::App& app) {
    auto args = std::make_shared<ToleranceArgs>();
    CLI::App* cmd = app.add_subcommand(
        "tolerance", "Monte Carlo milling-tolerance study of a design, with an HTML report");
    cmd->add_option("design", args->design,
                    "design folder (scene.json, surface.json, target.exr) or its scene file")
        ->required();
    cmd->add_option("-o,--output", args->output, "report folder (created)")->required();
    cmd->add_option("--precision", args->precisionsMm,
                    "machine precision in mm: +-MM (uniform) or sigma (gaussian, correlated); "
                    "several values give several studies (default 0.02)")
        ->check(realNumber(0, HUGE_VAL, false, "a precision in mm >= 0"));
    cmd->add_option("--model", args->model, "error model: uniform (default), gaussian, correlated")
        ->check(CLI::IsMember({"uniform", "gaussian", "correlated"}));
    cmd->add_option("--correlation-length", args->correlationLengthMm,
                    "correlated model: the distance in mm where the correlation falls to 1/e "
                    "(default 10)")
        ->check(realNumber(1e-6, 1e6, false, "a length in mm from 0.000001 to 1000000"));
    cmd->add_option("--trials", args->trials, "trials per precision (default 200)")
        ->check(wholeNumber(1, 1000000));
    cmd->add_option("--seed", args->seed, "seed of the error fields (default 0)")
        ->check(wholeNumber(0, 0x7FFFFFFFFFFFFFFFll));
    cmd->add_option("--spec", args->specs,
                    "spec limit for the yield, e.g. relrms<=0.1 (against the nominal), "
                    "ssim_target>=0.8; repeatable (default relrms<=0.1)");
    cmd->add_option("--sweep", args->sweep,
                    "precisions in mm for the sweep, comma-separated, or none "
                    "(default 0.005,0.01,0.02,0.05,0.1,0.2)")
        ->each([args](const std::string&) { args->sweepGiven = true; });
    cmd->add_option("--sweep-trials", args->sweepTrials, "trials per swept precision (default 32)")
        ->check(wholeNumber(0, 1000000));
    cmd->add_option("--sensitivity-regions", args->sensitivityRegions,
                    "regions per axis of the sensitivity map; 0 turns it off (default 8)")
        ->check(wholeNumber(0, 64));
    cmd->add_option("--sensitivity-trials", args->sensitivityTrials,
                    "trials per region of the sensitivity map (default 2)")
        ->check(wholeNumber(1, 1000));
    cmd->add_option("--yield-goal", args->yieldGoal,
                    "yield that the sweep's required precision must reach (default 0.9)")
        ->check(realNumber(0, 1, false, "a share from 0 to 1"));
    cmd->add_option("--metric-blur", args->metricBlurPx,
                    "Gaussian smoothing in pixels of the renders before the metrics; 0 compares "
                    "them as rendered (default 1)")
        ->check(realNumber(0, 100, false, "a blur in pixels from 0 to 100"));
    cmd->add_option("--noise-floor", args->noiseFloorRenders,
                    "re-renders of the nominal with other samples, for the metrics' noise floor; "
                    "0: none (default 4)")
        ->check(wholeNumber(0, 64));
    cmd->add_flag("--no-progress", args->noProgress, "no progress bar on stderr");
    CLI::Option* resume = cmd->add_flag(
        "--resume", args->resume,
        "continue the study interrupted in the report folder (its checkpoint.bin) to the "
        "result of an uninterrupted one; with no checkpoint, start it");
    cmd->add_flag("--force", args->force,
                  "replace the report, or the interrupted study, in the report folder")
        ->excludes(resume);
    cmd->add_option("--checkpoint-interval", args->checkpointIntervalS,
                    "seconds between checkpoints of the study (default 30; 0: after every "
                    "batch); Ctrl-C and SIGTERM write one too")
        ->check(realNumber(0, 1e6, false, "seconds from 0 to 1000000"));
    cmd->add_option("--compare", args->compare,
                    "another design folder of the same scene (e.g. the nominal design of a "
                    "robust one): studied with the same options and trials, and compared in "
                    "the report");
    addRenderFlags(cmd, &args->flags);
    cmd->get_option("--samples")
        ->description("samples per patch of every render (default: twice the scene's)");
    cmd->callback([args] { runTolerance(*args); });
}

}  // namespace caustic::cli
